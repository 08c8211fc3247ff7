//! Regression tests for bugs found while writing the integration tests (all fixed).

use crate::common;

use common::{hydem, one_line_error_problem, read_series};

const SPHERE: &str = r#"
[simulation]
duration = 1e-5
output_interval = 1

[[materials]]
name = "sand"
kn = 1e5
"#;

/// Packing errors must give the file's line number. The `csv` crate's record positions
/// are off after a blank line (BurntSushi/rust-csv#208) and after every CRLF line end,
/// so `line N` points at the line before the bad one.
#[test]
fn packing_error_line_counts_blank_lines_and_crlf() {
    let tmp = common::tempdir().unwrap();
    let scene = tmp.path().join("s.toml");
    std::fs::write(
        &scene,
        format!("{SPHERE}\n[packing]\nfile = \"p.csv\"\nmaterial = \"sand\"\n"),
    )
    .unwrap();
    // `zero` is on line 6 (LF, one blank line before it) and on line 3 (CRLF).
    for (csv, line) in [
        ("# comment\n# another\nx,y,z,r\n0,0,0,1e-3\n\n0.01,zero,0,1e-3\n", 6),
        ("x,y,z,r\r\n0,0,0,1e-3\r\n0.01,zero,0,1e-3\r\n", 3),
    ] {
        std::fs::write(tmp.path().join("p.csv"), csv).unwrap();
        let o = hydem(30).args(["check", scene.to_str().unwrap()]).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success());
        assert!(stderr.contains(&format!("line {line}: column y")), "{csv:?}: {stderr}");
    }
}

/// I/O errors print the OS error once, not `...: File exists (os error 17): File
/// exists (os error 17)` (`source` is both in the Display and in the error chain that
/// `{:#}` prints).
#[test]
fn io_errors_print_the_os_error_once() {
    let tmp = common::tempdir().unwrap();
    let file = tmp.path().join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let scene = common::scenes("good").join("two-spheres.toml");
    let o = hydem(30)
        .args(["run", scene.to_str().unwrap(), "-o", file.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    // Named for what it is (issue 38) rather than by the OS's "File exists"; an OS
    // error, where one is shown, at most once.
    assert!(stderr.contains("is a file, not a directory"), "{stderr}");
    assert!(stderr.matches("(os error").count() <= 1, "{stderr}");

    // A scene path that is a directory: `cannot read scene file`.
    let dir = tmp.path().join("dir.toml");
    std::fs::create_dir(&dir).unwrap();
    let o = hydem(30).args(["check", dir.to_str().unwrap()]).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(stderr.matches("(os error").count(), 1, "{stderr}");
}

/// `[generate]` places grains "without overlap", but ignores the particles already
/// given by `[[particles]]` or `[packing]`.
#[test]
fn generated_grains_do_not_overlap_given_particles() {
    let tmp = common::tempdir().unwrap();
    let scene = tmp.path().join("s.toml");
    std::fs::write(
        &scene,
        format!(
            "{SPHERE}\n[[particles]]\nposition = [2e-3, 2e-3, 2e-3]\nradius = 1.5e-3\n\
             material = \"sand\"\n\n[generate]\ncount = 100\nmaterial = \"sand\"\n\
             diameter_min = 0.5e-3\ndiameter_max = 0.5e-3\n\
             region = {{ shape = \"box\", lo = [0.0, 0.0, 0.0], hi = [4e-3, 4e-3, 4e-3] }}\n"
        ),
    )
    .unwrap();
    let out = tmp.path().join("out");
    let o = hydem(30)
        .args(["run", scene.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .output()
        .unwrap();
    if !o.status.success() {
        // Refusing the combination with a clear message is also acceptable.
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(one_line_error_problem(&stderr).is_none(), "{stderr}");
        return;
    }
    let (header, rows) = read_series(&out.join("series.csv"));
    let c = common::column(&header, "contacts");
    assert_eq!(rows[0][c], 0.0, "generated grains overlap the given one at step 0");
}
