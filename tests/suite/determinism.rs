//! The same scene run on 1, 2 and 4 threads gives byte-identical `series.csv`.
//!
//! The scene (`tests/scenes/determinism/box-2800.toml`) has 2800 grains, so three
//! 1024-particle chunks, falling into a bed in a closed box: several thousand
//! persistent contacts by the end, whose forces are summed across chunks.

use crate::common;

use common::{column, hydem, read_series, read_summary, scenes};
use std::time::Instant;

#[test]
fn series_is_identical_on_1_2_and_4_threads() {
    let scene = scenes("determinism").join("box-2800.toml");
    let tmp = common::tempdir().unwrap();
    let mut outputs = Vec::new();
    for threads in [1, 2, 4] {
        let out = tmp.path().join(format!("j{threads}"));
        let t0 = Instant::now();
        hydem(120)
            .args([
                "run",
                scene.to_str().unwrap(),
                "-j",
                &threads.to_string(),
                "-o",
                out.to_str().unwrap(),
            ])
            .assert()
            .success();
        println!("-j {threads}: {:.1} s", t0.elapsed().as_secs_f64());
        let summary = read_summary(&out.join("summary.json"));
        assert_eq!(
            summary["threads"].as_u64(),
            Some(threads),
            "the run did not use the requested thread count"
        );
        let particles = summary["particles"].as_u64().unwrap();
        assert!(particles > 2 * 1024, "{particles} particles: fewer than three chunks");
        let bytes = std::fs::read(out.join("series.csv")).unwrap();
        outputs.push((threads, out, bytes));
    }

    // The run must have something to get wrong: a bed with many contacts.
    let (_, out1, bytes1) = &outputs[0];
    let (header, rows) = read_series(&out1.join("series.csv"));
    let last = rows.last().unwrap();
    let contacts = last[column(&header, "contacts")];
    let wall_contacts = last[column(&header, "wall_contacts")];
    assert!(
        contacts > 1000.0 && wall_contacts > 100.0,
        "too few contacts at the end ({contacts} particle-particle, {wall_contacts} \
         particle-wall): the scene no longer tests summation order"
    );
    assert!(rows.len() > 10, "only {} rows", rows.len());

    for (threads, _, bytes) in &outputs[1..] {
        if bytes != bytes1 {
            let a = String::from_utf8_lossy(bytes1);
            let b = String::from_utf8_lossy(bytes);
            let (k, (la, lb)) = a
                .lines()
                .zip(b.lines())
                .enumerate()
                .find(|(_, (x, y))| x != y)
                .unwrap_or((0, ("(length differs)", "")));
            panic!(
                "series.csv differs between -j 1 and -j {threads}, first at line {}:\n\
                 -j 1: {la}\n-j {threads}: {lb}",
                k + 1
            );
        }
    }
}
