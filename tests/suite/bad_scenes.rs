//! Every scene in `tests/scenes/bad/` must be refused by `hydem check` and `hydem run`
//! with a non-zero exit and a one-line message naming the problem.
//!
//! Each file starts with one or more lines `# expect: <text>`; every such text must
//! appear in the message. Two more cases are written here as bytes: a zero-byte file
//! and a file of pure binary garbage.

use crate::common;

use common::{hydem, one_line_error_problem, scenes, toml_files};
use std::path::{Path, PathBuf};

const PREFIX: &[u8] = b"# expect: ";

/// The `# expect:` lines at the top of a file (read as bytes: some files are binary).
fn expectations(path: &Path) -> Vec<String> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    bytes
        .split(|&b| b == b'\n')
        .take_while(|line| line.starts_with(PREFIX))
        .map(|line| {
            String::from_utf8(line[PREFIX.len()..].to_vec())
                .expect("`# expect:` line is UTF-8")
                .trim()
                .to_string()
        })
        .collect()
}

/// Run `hydem <args>` and describe what is wrong with its failure, if anything.
fn check_refused(what: &str, args: &[&str], expect: &[String], out: Option<&Path>) -> Vec<String> {
    let o = hydem(60).args(args).output().expect("run hydem");
    let stderr = String::from_utf8_lossy(&o.stderr);
    let mut problems = Vec::new();
    if o.status.success() {
        problems.push(format!("{what}: exit code 0, expected an error"));
    } else if o.status.code().is_none() {
        problems.push(format!("{what}: killed by a signal or timed out"));
    }
    if let Some(p) = one_line_error_problem(&stderr) {
        problems.push(format!("{what}: {p}"));
    }
    for e in expect {
        if !stderr.contains(e.as_str()) {
            problems.push(format!(
                "{what}: stderr does not contain `{e}`; it is: {}",
                stderr.trim_end()
            ));
        }
    }
    if let Some(dir) = out {
        if dir.join("summary.json").exists() {
            problems.push(format!("{what}: wrote summary.json for a refused scene"));
        }
    }
    problems
}

#[test]
fn every_bad_scene_is_refused_with_a_one_line_message() {
    let mut cases: Vec<(PathBuf, Vec<String>)> = Vec::new();
    for f in toml_files(&scenes("bad")) {
        let e = expectations(&f);
        assert!(
            !e.is_empty() && e.iter().all(|s| !s.is_empty()),
            "{}: must start with a non-empty `# expect: <substring>` line",
            f.display()
        );
        cases.push((f, e));
    }
    assert!(cases.len() >= 16, "only {} bad scenes in tests/scenes/bad", cases.len());

    // Files that cannot carry an `# expect:` line.
    let tmp = common::tempdir().unwrap();
    let zero = tmp.path().join("zero-bytes.toml");
    std::fs::write(&zero, b"").unwrap();
    cases.push((zero, vec!["missing field `simulation`".into()]));
    let garbage = tmp.path().join("garbage.toml");
    let bytes: Vec<u8> = (0u32..512)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8 | 0x80)
        .collect();
    std::fs::write(&garbage, bytes).unwrap();
    cases.push((garbage, vec!["is not UTF-8 text".into()]));

    let mut failures = Vec::new();
    for (k, (file, expect)) in cases.iter().enumerate() {
        let name = file.file_name().unwrap().to_string_lossy().to_string();
        let path = file.to_str().expect("UTF-8 path");
        failures.extend(check_refused(
            &format!("{name}: hydem check"),
            &["check", path],
            expect,
            None,
        ));
        let out = tmp.path().join(format!("out-{k}"));
        failures.extend(check_refused(
            &format!("{name}: hydem run"),
            &["run", path, "-o", out.to_str().unwrap()],
            expect,
            Some(&out),
        ));
    }
    assert!(
        failures.is_empty(),
        "{} problem(s) over {} bad scenes:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    println!("{} bad scenes refused as expected", cases.len());
}
