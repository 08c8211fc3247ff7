//! The README's two commands, exactly as written there, in this checkout, reusing the
//! build under test.
//!
//! The block under "## The two commands" is read from README.md (so an edit of the
//! README is what is tested), and each command runs through `sh -c` from a scratch
//! directory inside the checkout (`target/readme-check/<main|test>`): cargo finds the
//! checkout's Cargo.toml above it, and the main job writes its `hydem-run/` there. Both
//! use the target directory of this test run, so they rebuild nothing (the test fails if
//! cargo compiles anything: that would be a second build of the crate in CI's time).
//! That a fresh clone has every file the commands need is what CI itself checks: it runs
//! the test command on one. The main job runs once per test binary
//! ([`common::main_job`]) and its output serves the other tests of the default scene. The
//! test command builds every test harness and starts each with `--list` (a cargo
//! runner), not a second run of the suite.

use crate::common;
use std::process::Command;

fn host_triple() -> String {
    let o = Command::new("rustc").arg("-vV").output().expect("rustc -vV");
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("host: "))
        .expect("rustc -vV names the host")
        .trim()
        .to_string()
}

#[test]
fn the_readme_commands_work_as_written_and_rebuild_nothing() {
    let commands = common::readme_commands();
    assert_eq!(
        commands,
        ["cargo run --release -- run", "cargo test --release"],
        "the README's two commands changed: update this test with them"
    );
    // The main job (shared with the tests of the default scene).
    let main = common::main_job();
    assert!(
        main.success,
        "`{}` failed:\n{}\n{}",
        commands[0], main.stdout, main.stderr
    );
    assert!(main.stdout.contains("dense-1mpa-small"), "{}", main.stdout);
    assert!(
        !main.stderr.contains("Compiling"),
        "`{}` rebuilt the crate instead of reusing this test run's build:\n{}",
        commands[0],
        main.stderr
    );
    let s = common::read_summary(&main.dir.join("summary.json"));
    assert_eq!(s["scene"], "dense-1mpa-small");
    assert!(s["metrics"]["peak_q"].as_f64().unwrap() > 0.0);

    // The test command: every harness built (nothing rebuilt) and listed.
    let work = common::readme_scratch("test");
    let runner = work.join("list-runner.sh");
    std::fs::write(
        &runner,
        "#!/bin/sh\n# Start a test harness and list its tests.\nexec \"$@\" --list\n",
    )
    .unwrap();
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&runner, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let runner_var = format!(
        "CARGO_TARGET_{}_RUNNER",
        host_triple().to_uppercase().replace(['-', '.'], "_")
    );
    let mut c = common::readme_shell(&commands[1], &work);
    c.env(&runner_var, &runner);
    let t0 = std::time::Instant::now();
    let o = c.output().expect("sh -c");
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    println!(
        "`{}`: {:.0} s, exit {:?}",
        commands[1],
        t0.elapsed().as_secs_f64(),
        o.status.code()
    );
    assert!(o.status.success(), "`{}` failed:\n{stdout}\n{stderr}", commands[1]);
    assert!(
        !stderr.contains("Compiling"),
        "`{}` rebuilt the crate instead of reusing this test run's build:\n{stderr}",
        commands[1]
    );
    // Every harness was built and started: the suite lists this very test.
    assert!(
        stdout.contains("readme::the_readme_commands_work_as_written_and_rebuild_nothing: test"),
        "{stdout}"
    );
}
