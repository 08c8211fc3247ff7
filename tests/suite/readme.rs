//! The README's two commands, exactly as written there, in a fresh copy of the tree.
//!
//! The block under "## The two commands" is read from README.md (so an edit of the
//! README is what is tested), the files of the checkout (`git ls-files`: tracked and
//! not ignored) are copied into `target/readme-check/tree`, and each command runs there
//! through `sh -c`, with none of the outer cargo's environment and its own target
//! directory (`target/readme-check/target`) for the final artifacts; the intermediate
//! ones go to the outer build directory (cargo's `build.build-dir`), so the third-party
//! crates compiled for this run are reused and only hydem itself is compiled from the
//! copy. The main job must write its summary; the test command must build every test
//! harness and start it. The harnesses it builds are started with `--list` (a cargo
//! runner), not run a second time: this run of the suite runs them.

use crate::common;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The commands of the README's two-command block, comments stripped.
fn readme_commands() -> Vec<String> {
    let text = std::fs::read_to_string(common::root().join("README.md")).expect("README.md");
    let section = text
        .split("## The two commands")
        .nth(1)
        .expect("README.md has a section `## The two commands`");
    let block = section
        .split("```sh")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a ```sh block in that section");
    block
        .lines()
        .map(|l| l.split(" #").next().unwrap_or("").trim().to_string())
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .collect()
}

/// The files of the checkout: tracked and untracked-but-not-ignored (what a commit of
/// the working tree would hold), relative to the root.
fn tree_files(root: &Path) -> Vec<PathBuf> {
    let o = Command::new("git")
        .args(["ls-files", "-z", "--cached", "--others", "--exclude-standard"])
        .current_dir(root)
        .output();
    match o {
        Ok(o) if o.status.success() => o
            .stdout
            .split(|&b| b == 0)
            .filter(|s| !s.is_empty())
            .map(|s| PathBuf::from(String::from_utf8_lossy(s).to_string()))
            .filter(|p| root.join(p).is_file())
            .collect(),
        // Not a git checkout (a source archive): every file but the build outputs.
        _ => {
            let mut out = Vec::new();
            let mut stack = vec![PathBuf::new()];
            while let Some(rel) = stack.pop() {
                for e in std::fs::read_dir(root.join(&rel)).expect("list the tree").flatten() {
                    let name = e.file_name().to_string_lossy().to_string();
                    if rel.as_os_str().is_empty() && (name == "target" || name == ".git" || name == "hydem-run") {
                        continue;
                    }
                    let p = rel.join(&name);
                    if e.path().is_dir() {
                        stack.push(p);
                    } else {
                        out.push(p);
                    }
                }
            }
            out
        }
    }
}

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
fn the_readme_commands_work_as_written_in_a_fresh_copy() {
    let commands = readme_commands();
    assert_eq!(
        commands,
        ["cargo run --release -- run", "cargo test --release"],
        "the README's two commands changed: update this test with them"
    );
    let root = common::root();
    let outer_target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let work = outer_target.join("readme-check");
    let tree = work.join("tree");
    let _ = std::fs::remove_dir_all(&tree);
    // The copy's build shares the outer build directory, and cargo gives both trees'
    // artifacts the same names: the copy's test binary (whose sources are in `tree`)
    // replaces the outer one. With `tree` gone when this test ends, the next outer
    // `cargo test` finds that binary's sources missing and rebuilds it from its own.
    let _cleanup = RemoveOnDrop(tree.clone());
    for f in tree_files(&root) {
        let dst = tree.join(&f);
        std::fs::create_dir_all(dst.parent().unwrap()).unwrap();
        std::fs::copy(root.join(&f), &dst).unwrap_or_else(|e| panic!("copy {}: {e}", f.display()));
    }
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
    for cmd in &commands {
        let mut c = Command::new("sh");
        c.arg("-c").arg(cmd).current_dir(&tree);
        // A shell of its own: none of the outer cargo's variables.
        for (k, _) in std::env::vars_os() {
            let k = k.to_string_lossy().to_string();
            if (k.starts_with("CARGO_") && k != "CARGO_HOME") || k.starts_with("RUST_") || k == "RUSTFLAGS" {
                c.env_remove(&k);
            }
        }
        c.env("CARGO_TARGET_DIR", work.join("target"));
        c.env("CARGO_BUILD_BUILD_DIR", &outer_target);
        if cmd.starts_with("cargo test") {
            c.env(&runner_var, &runner);
        }
        let t0 = std::time::Instant::now();
        let o = c.output().expect("sh -c");
        let stdout = String::from_utf8_lossy(&o.stdout);
        let stderr = String::from_utf8_lossy(&o.stderr);
        println!(
            "`{cmd}`: {:.0} s, exit {:?}",
            t0.elapsed().as_secs_f64(),
            o.status.code()
        );
        assert!(
            o.status.success(),
            "`{cmd}` failed in a fresh copy of the tree:\n{stdout}\n{}",
            stderr
                .lines()
                .rev()
                .take(40)
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect::<Vec<_>>()
                .join("\n")
        );
        if cmd.starts_with("cargo run") {
            assert!(stdout.contains("dense-1mpa-small"), "{stdout}");
            let s = common::read_summary(&tree.join("hydem-run").join("summary.json"));
            assert_eq!(s["scene"], "dense-1mpa-small");
            assert!(s["metrics"]["peak_q"].as_f64().unwrap() > 0.0);
        } else {
            // Every harness was built and started: the suite lists this very test.
            assert!(
                stdout.contains("readme::the_readme_commands_work_as_written_in_a_fresh_copy: test"),
                "{stdout}"
            );
        }
    }
}

/// Removes a directory when dropped (also when the test panics).
struct RemoveOnDrop(PathBuf);

impl Drop for RemoveOnDrop {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
