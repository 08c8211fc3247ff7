//! A seeded mutation fuzzer over the scene and packing parsers: no input, however
//! broken, makes them panic; every refusal is an error value with a message.
//!
//! Seeds are every scene file of the project (presets, good and bad test scenes) and
//! the packing files of the tests plus a generated one. Each case applies one to four
//! mutations (flip, insert or delete bytes, cut the tail, repeat or drop or swap lines,
//! put an extreme number in place of a number: 0, -0, 1e308, -1e308, 5e-324, nan, inf,
//! 18446744073709551616, -1, a long digit string), then runs `scene::parse` and
//! `scene::validate` (and, for a valid plain scene of at most a few thousand particles,
//! compiles it into an engine, as `hydem check` does), or `io::packing::parse`. A panic
//! is caught, the input written to `target/fuzz-failures/`, and the test fails.

use std::panic::{catch_unwind, AssertUnwindSafe};

/// xorshift64*: deterministic, no dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const EXTREMES: &[&str] = &[
    "0",
    "-0",
    "1e308",
    "-1e308",
    "5e-324",
    "nan",
    "inf",
    "-inf",
    "18446744073709551616",
    "-1",
    "99999999999999999999999999999",
    "\"text\"",
    "[]",
    "{}",
    "true",
];

fn mutate(rng: &mut Rng, input: &[u8]) -> Vec<u8> {
    let mut b = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = b.len().max(1);
        match rng.below(8) {
            0 => {
                let i = rng.below(len);
                if i < b.len() {
                    b[i] ^= 1 << rng.below(8);
                }
            }
            1 => {
                let i = rng.below(len + 1).min(b.len());
                let n = 1 + rng.below(8);
                let bytes: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
                b.splice(i..i, bytes);
            }
            2 => {
                let i = rng.below(len).min(b.len());
                let j = (i + 1 + rng.below(64)).min(b.len());
                b.drain(i..j);
            }
            3 => b.truncate(rng.below(len)),
            4 | 5 => {
                // Replace a number (a run of digits, signs, dots, e) by an extreme.
                let starts: Vec<usize> = (0..b.len())
                    .filter(|&i| b[i].is_ascii_digit() && (i == 0 || !b[i - 1].is_ascii_alphanumeric()))
                    .collect();
                if !starts.is_empty() {
                    let i = starts[rng.below(starts.len())];
                    let mut j = i;
                    while j < b.len() && (b[j].is_ascii_alphanumeric() || b"+-.".contains(&b[j])) {
                        j += 1;
                    }
                    let x = EXTREMES[rng.below(EXTREMES.len())].as_bytes().to_vec();
                    b.splice(i..j, x);
                }
            }
            _ => {
                // Line surgery: repeat, drop or swap lines.
                let text = String::from_utf8_lossy(&b).into_owned();
                let mut lines: Vec<&str> = text.lines().collect();
                if lines.len() >= 2 {
                    let (i, j) = (rng.below(lines.len()), rng.below(lines.len()));
                    match rng.below(3) {
                        0 => lines.insert(j, lines[i]),
                        1 => {
                            lines.remove(i);
                        }
                        _ => lines.swap(i, j),
                    }
                }
                b = lines.join("\n").into_bytes();
            }
        }
    }
    b
}

fn seeds(dirs: &[std::path::PathBuf], ext: &str) -> Vec<Vec<u8>> {
    let mut v = Vec::new();
    for d in dirs {
        let mut files: Vec<_> = std::fs::read_dir(d)
            .unwrap_or_else(|e| panic!("{}: {e}", d.display()))
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == ext))
            .collect();
        files.sort();
        v.extend(files.iter().map(|f| std::fs::read(f).unwrap()));
    }
    assert!(v.len() >= 5, "too few seeds of .{ext}");
    v
}

/// The scene path `hydem check` takes: parse, validate, and for a small plain scene
/// compile (a triaxial specimen or thousands of generated grains would take seconds).
/// Returns how deep the input went: 0 refused (not text, not TOML, not a scene, or
/// invalid: `parse` validates), 2 valid, 3 valid and compiled.
fn check_scene(bytes: &[u8]) -> usize {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return 0;
    };
    let Ok(scene) = hydem::compile::scene::parse(text, "fuzz") else {
        return 0;
    };
    if hydem::compile::scene::validate(&scene).is_err() {
        return 1;
    }
    let small = scene.triaxial.is_none()
        && scene.packing.is_none()
        && scene.generate.as_ref().is_none_or(|g| g.count <= 2000)
        && scene.particles.len() <= 2000;
    if small {
        let _ = hydem::compile::build::build_engine(&scene, std::path::Path::new("."));
        return 3;
    }
    2
}

/// Run `cases` mutated inputs through `target`; returns how many reached each depth.
fn fuzz(name: &str, seeds: &[Vec<u8>], cases: usize, seed: u64, target: fn(&[u8]) -> usize) -> [usize; 4] {
    let mut rng = Rng(seed);
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let mut failures = Vec::new();
    let mut depth = [0usize; 4];
    for case in 0..cases {
        let input = mutate(&mut rng, &seeds[case % seeds.len()]);
        match catch_unwind(AssertUnwindSafe(|| target(&input))) {
            Ok(d) => depth[d.min(3)] += 1,
            Err(_) => failures.push(input),
        }
    }
    std::panic::set_hook(hook);
    if !failures.is_empty() {
        let dir = crate::common::root().join("target").join("fuzz-failures");
        std::fs::create_dir_all(&dir).unwrap();
        for (k, f) in failures.iter().enumerate() {
            std::fs::write(dir.join(format!("{name}-{k}.txt")), f).unwrap();
        }
        panic!(
            "{} of {cases} {name} inputs panicked; written to {}",
            failures.len(),
            dir.display()
        );
    }
    depth
}

#[test]
fn no_scene_input_makes_the_parser_panic() {
    let root = crate::common::root();
    let dirs = [
        root.join("scenes"),
        crate::common::scenes("good"),
        crate::common::scenes("bad"),
        crate::common::scenes("guards"),
    ];
    let depth = fuzz("scene", &seeds(&dirs, "toml"), 40_000, 0x5eed_0001, check_scene);
    // The mutations must reach past the TOML parser, or the test would only fuzz it.
    println!("scene inputs by depth (refused, -, valid, valid and compiled): {depth:?}");
    assert!(depth[2] + depth[3] > 1000 && depth[3] > 100, "{depth:?}");
}

#[test]
fn no_packing_input_makes_the_parser_panic() {
    let mut s = seeds(&[crate::common::scenes("bad").join("data")], "csv");
    let mut gen = String::from("# generated\nx,y,z,r,material\n");
    for k in 0..50 {
        let f = k as f64;
        gen += &format!(
            "{:e},{:e},{:e},{:e},sand\n",
            f * 1e-3,
            -f * 2e-4,
            0.5 + f,
            3e-4 + f * 1e-6
        );
    }
    s.push(gen.into_bytes());
    let depth = fuzz("packing", &s, 100_000, 0x5eed_0002, |b| {
        usize::from(hydem::compile::packing::parse(b).is_ok())
    });
    println!("packing inputs refused, read: {:?}", &depth[..2]);
    assert!(depth[1] > 5000, "too few mutated packings still read: {depth:?}");
}
