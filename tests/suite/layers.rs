//! The crate's layers (docs/architecture.md): each layer imports only the layers
//! below it, and no two modules import each other, directly or around a circle.
//!
//! Read from the source text: every `crate::<layer>::<module>` path in code (comments
//! and the unit-test modules after `#[cfg(test)]`, and `tests.rs` files, are test
//! scaffolding and may use a higher layer's helpers).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers, lowest first.
const LAYERS: [&str; 5] = ["solver", "compile", "record", "study", "harness"];

/// `src/` and every Rust file under it, sorted.
fn src_files() -> (PathBuf, Vec<PathBuf>) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    (src, files)
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The code of a file without comments and without its unit-test module.
fn code_of(text: &str) -> String {
    let body = text.split("#[cfg(test)]").next().unwrap_or("");
    body.lines()
        .map(|l| match l.find("//") {
            Some(k) => &l[..k],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// `(layer, module)` of a file under `src/`, e.g. `src/solver/contact/linear.rs` ->
/// `("solver", "contact")`; `None` for files outside the layers.
fn module_of(src: &Path, file: &Path) -> Option<(String, String)> {
    let rel: Vec<String> = file
        .strip_prefix(src)
        .ok()?
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if rel.len() < 2 || !LAYERS.contains(&rel[0].as_str()) {
        return None;
    }
    let module = rel[1].trim_end_matches(".rs").to_string();
    Some((rel[0].clone(), module))
}

/// Every `crate::<layer>::<module>` named in `code`.
fn references(code: &str) -> BTreeSet<(String, String)> {
    let mut out = BTreeSet::new();
    for (k, _) in code.match_indices("crate::") {
        let rest = &code[k + "crate::".len()..];
        let mut parts = rest.splitn(3, "::");
        let layer = parts.next().unwrap_or("");
        let layer: String = layer.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
        if !LAYERS.contains(&layer.as_str()) {
            continue;
        }
        let module: String = parts
            .next()
            .unwrap_or("")
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        out.insert((layer, module));
    }
    out
}

#[test]
fn layers_import_only_downwards_and_modules_form_no_circle() {
    let (src, files) = src_files();
    let rank = |layer: &str| LAYERS.iter().position(|l| *l == layer).unwrap();
    let mut upward = Vec::new();
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut seen_layers = BTreeSet::new();
    for file in &files {
        let Some((layer, module)) = module_of(&src, file) else {
            continue;
        };
        seen_layers.insert(layer.clone());
        if file.file_name().is_some_and(|n| n == "tests.rs") {
            continue;
        }
        let code = code_of(&std::fs::read_to_string(file).unwrap());
        let from = format!("{layer}::{module}");
        graph.entry(from.clone()).or_default();
        for (l, m) in references(&code) {
            if rank(&l) > rank(&layer) {
                upward.push(format!(
                    "{} -> crate::{l}::{m}",
                    file.strip_prefix(&src).unwrap().display()
                ));
            }
            let to = format!("{l}::{m}");
            if to != from && !m.is_empty() {
                graph.entry(from.clone()).or_default().insert(to);
            }
        }
    }
    assert_eq!(
        seen_layers.len(),
        LAYERS.len(),
        "every layer has a folder under src/: {seen_layers:?}"
    );
    assert!(upward.is_empty(), "imports from a higher layer:\n{}", upward.join("\n"));

    // Circles: a depth-first search that reports each back edge's circle.
    let mut circles = Vec::new();
    let mut state: BTreeMap<&str, u8> = BTreeMap::new(); // 1 on the path, 2 done
    fn visit<'a>(
        n: &'a str,
        graph: &'a BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<&'a str, u8>,
        path: &mut Vec<&'a str>,
        circles: &mut Vec<String>,
    ) {
        state.insert(n, 1);
        path.push(n);
        for m in graph.get(n).into_iter().flatten() {
            match state.get(m.as_str()) {
                Some(1) => {
                    let start = path.iter().position(|p| *p == m).unwrap();
                    circles.push(format!("{} -> {m}", path[start..].join(" -> ")));
                }
                Some(_) => {}
                None => visit(m, graph, state, path, circles),
            }
        }
        path.pop();
        state.insert(n, 2);
    }
    for n in graph.keys() {
        if !state.contains_key(n.as_str()) {
            visit(n, &graph, &mut state, &mut Vec::new(), &mut circles);
        }
    }
    assert!(
        circles.is_empty(),
        "import circles between modules:\n{}",
        circles.join("\n")
    );
}

#[test]
fn the_reader_sees_imports() {
    // The checker itself: a path in code counts, one in a comment or a test module not.
    let text = "use crate::study::run::X;\n// crate::harness::deck\nfn f() { crate::record::plot::g(); }\n#[cfg(test)]\nmod tests { use crate::harness::verify; }";
    let refs = references(&code_of(text));
    let names: Vec<String> = refs.iter().map(|(l, m)| format!("{l}::{m}")).collect();
    assert_eq!(names, ["record::plot", "study::run"]);
}

/// The lines of docs/architecture.md's source tree (the block that starts with `src/`).
fn architecture_tree() -> Vec<String> {
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/architecture.md")).unwrap();
    let start = doc
        .find("```\nsrc/\n")
        .expect("docs/architecture.md has a ```src/ tree")
        + 4;
    let end = start + doc[start..].find("```").expect("the tree block ends");
    doc[start..end].lines().map(str::to_string).collect()
}

/// The entry a tree line starts (`harness/`, `conformance.rs`), if any, and its indent.
fn entry(line: &str) -> Option<(usize, &str)> {
    let indent = line.len() - line.trim_start().len();
    let first = line.split_whitespace().next()?.trim_end_matches(',');
    (first.ends_with('/') || first.ends_with(".rs")).then_some((indent, first))
}

/// Where a file of `src/` is named in the tree: its folders each an entry inside the
/// one above (or, below the last folder that has one, named in its text), and the file
/// named in the text of its innermost folder's entry; a folder's `mod.rs` is its entry.
/// `Err` says what is missing.
fn named_in(tree: &[String], rel: &[String]) -> Result<(), String> {
    // The block of lines an entry covers: up to the next entry at its indent or less.
    let block = |lines: &[String], at: usize| -> (usize, usize) {
        let indent = entry(&lines[at]).map_or(0, |e| e.0);
        let end = (at + 1..lines.len())
            .find(|&k| entry(&lines[k]).is_some_and(|e| e.0 <= indent))
            .unwrap_or(lines.len());
        (at, end)
    };
    let (mut lo, mut hi) = (0, tree.len());
    let (dirs, file) = rel.split_at(rel.len() - 1);
    let mut path = String::from("src/");
    for d in dirs {
        let want = format!("{d}/");
        let text = tree[lo..hi].join("\n");
        // The first entry of that name below this block's own line.
        match (lo + 1..hi).find(|&k| entry(&tree[k]).is_some_and(|e| e.1 == want)) {
            Some(k) => (lo, hi) = block(tree, k),
            None if text.contains(&want) => {}
            None => return Err(format!("{path}{want} is not named")),
        }
        path += &want;
    }
    let file = &file[0];
    if file == "mod.rs" || file == "tests.rs" {
        return Ok(());
    }
    let text = tree[lo..hi].join("\n");
    if text
        .split(|c: char| !(c.is_alphanumeric() || c == '_' || c == '.'))
        .any(|w| w == file)
    {
        Ok(())
    } else {
        Err(format!("{path}{file} is not named"))
    }
}

/// docs/architecture.md names every module of the tree (each folder and file of
/// `src/`, `tests.rs` scaffolding aside), so a new module cannot go undocumented.
#[test]
fn the_architecture_document_names_every_module() {
    let (src, files) = src_files();
    let tree = architecture_tree();
    let missing: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let rel: Vec<String> = f
                .strip_prefix(&src)
                .unwrap()
                .iter()
                .map(|c| c.to_string_lossy().into_owned())
                .collect();
            named_in(&tree, &rel).err()
        })
        .collect();
    assert!(
        missing.is_empty(),
        "docs/architecture.md does not name {} module(s):\n{}",
        missing.len(),
        missing.join("\n")
    );
}

/// The reader of the tree finds a file in its folder's entry or text, and misses one
/// named elsewhere.
#[test]
fn the_tree_reader_finds_files_in_their_folder_only() {
    let tree: Vec<String> = "src/\n  a/      the a folder: x.rs\n    b/    holds y.rs\n  c/      z.rs\n  top.rs  w.rs"
        .lines()
        .map(str::to_string)
        .collect();
    let rel = |p: &str| p.split('/').map(str::to_string).collect::<Vec<_>>();
    assert!(named_in(&tree, &rel("a/x.rs")).is_ok());
    assert!(named_in(&tree, &rel("a/b/y.rs")).is_ok());
    assert!(named_in(&tree, &rel("a/b/mod.rs")).is_ok());
    assert!(named_in(&tree, &rel("top.rs")).is_ok());
    assert!(named_in(&tree, &rel("a/z.rs")).is_err(), "z.rs is c's");
    assert!(named_in(&tree, &rel("a/b/x.rs")).is_err(), "x.rs is a's, not b's");
    assert!(named_in(&tree, &rel("d/mod.rs")).is_err(), "no folder d/");
}
