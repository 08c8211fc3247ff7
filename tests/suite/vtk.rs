//! VTK snapshots: files, counts, exact values, collections and XML well-formedness.

use hydem::compile::build::build_engine;
use hydem::harness::verify::{material, plane, scene, sphere};
use hydem::record::vtk::VtkWriter;
use hydem::solver::engine::Engine;
use std::path::Path;

/// Four spheres of radius 0.5 mm in a row, each pressed slightly into the next,
/// resting on the plane z = 0 under gravity.
fn engine() -> Box<dyn Engine> {
    let r = 0.5e-3;
    let particles = (0..4)
        .map(|k| {
            sphere(
                [k as f64 * 1.99 * r, 0.0, 0.999 * r],
                r * (1.0 + 1e-3 * k as f64),
                [0.0; 3],
                "grain",
            )
        })
        .collect();
    let mut s = scene(
        vec![material("grain", 1e7, 1e7, 0.5), material("wall", 2e7, 2e7, 0.3)],
        particles,
        vec![plane([0.0; 3], [0.0, 0.0, 1.0], [0.0; 3], "wall")],
        1e-8,
        1.0,
    );
    s.simulation.gravity = [0.0, 0.0, -9.81];
    hydem::compile::scene::validate(&s).expect("valid scene");
    build_engine(&s, Path::new(".")).expect("engine builds")
}

/// Panics unless every tag is closed in order: skips `<?...?>` and comments, checks
/// that attribute values are quoted, and that there is exactly one root element.
fn assert_balanced(xml: &str, what: &str) {
    let mut stack: Vec<String> = Vec::new();
    let mut roots = 0;
    let mut rest = xml;
    while let Some(start) = rest.find('<') {
        assert!(!rest[..start].contains('>'), "{what}: stray '>'");
        rest = &rest[start..];
        if let Some(body) = rest.strip_prefix("<?") {
            let end = body.find("?>").unwrap_or_else(|| panic!("{what}: unclosed <?"));
            rest = &body[end + 2..];
            continue;
        }
        if let Some(body) = rest.strip_prefix("<!--") {
            let end = body.find("-->").unwrap_or_else(|| panic!("{what}: unclosed comment"));
            rest = &body[end + 3..];
            continue;
        }
        let end = rest.find('>').unwrap_or_else(|| panic!("{what}: unclosed tag"));
        let tag = &rest[1..end];
        rest = &rest[end + 1..];
        assert!(!tag.contains('<'), "{what}: '<' inside tag <{tag}>");
        assert_eq!(tag.matches('"').count() % 2, 0, "{what}: unbalanced quotes in <{tag}>");
        if let Some(name) = tag.strip_prefix('/') {
            let open = stack
                .pop()
                .unwrap_or_else(|| panic!("{what}: </{name}> with nothing open"));
            assert_eq!(open, name.trim(), "{what}: </{name}> closes <{open}>");
            continue;
        }
        let name = tag
            .split_whitespace()
            .next()
            .unwrap_or("")
            .trim_end_matches('/')
            .to_string();
        assert!(
            name.chars().next().is_some_and(|c| c.is_ascii_alphabetic()),
            "{what}: bad tag <{tag}>"
        );
        if stack.is_empty() {
            roots += 1;
        }
        if !tag.ends_with('/') {
            stack.push(name);
        }
    }
    assert!(rest.trim().is_empty(), "{what}: text after the root");
    assert!(stack.is_empty(), "{what}: unclosed {stack:?}");
    assert_eq!(roots, 1, "{what}: expected one root element");
}

/// The value of attribute `attr` in the first tag named `tag`.
fn attribute<'a>(xml: &'a str, tag: &str, attr: &str) -> &'a str {
    let start = xml.find(&format!("<{tag} ")).unwrap_or_else(|| panic!("no <{tag}>"));
    let end = start + xml[start..].find('>').unwrap();
    let t = &xml[start..end];
    let key = format!(" {attr}=\"");
    let a = t.find(&key).unwrap_or_else(|| panic!("<{tag}> has no {attr}")) + key.len();
    &t[a..a + t[a..].find('"').unwrap()]
}

/// The whitespace-separated values of the DataArray named `name`.
fn array<'a>(xml: &'a str, name: &str) -> Vec<&'a str> {
    let key = format!("Name=\"{name}\"");
    let at = xml.find(&key).unwrap_or_else(|| panic!("no DataArray {name}"));
    let body = at + xml[at..].find('>').unwrap() + 1;
    let end = body + xml[body..].find("</DataArray>").unwrap();
    xml[body..end].split_whitespace().collect()
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn snapshots_and_collections() {
    let dir = crate::common::tempdir().unwrap();
    let mut e = engine();
    let mut w = VtkWriter::new(dir.path()).unwrap();
    assert!(dir.path().join("vtk").is_dir());

    let mut steps = Vec::new();
    for _ in 0..2 {
        for _ in 0..4 {
            e.step();
        }
        // Contact forces are current only after compute_forces (a fused step writes
        // the slots of shared particles alone); the snapshot's step then advances.
        e.compute_forces();
        w.snapshot(e.as_ref()).unwrap();
        let world = e.world();
        let p = &world.particles;
        let pp: Vec<_> = e.contacts().into_iter().filter(|c| c.b.is_some()).collect();
        assert_eq!(pp.len(), 3, "the row of four spheres has three contacts");
        steps.push((world.step, world.time));

        let vtu = read(&dir.path().join(format!("vtk/particles_{:06}.vtu", world.step)));
        assert_balanced(&vtu, "vtu");
        assert_eq!(attribute(&vtu, "VTKFile", "type"), "UnstructuredGrid");
        assert_eq!(attribute(&vtu, "Piece", "NumberOfPoints"), p.len().to_string());
        assert_eq!(attribute(&vtu, "Piece", "NumberOfCells"), p.len().to_string());
        let radius: Vec<f64> = array(&vtu, "radius").iter().map(|s| s.parse().unwrap()).collect();
        assert_eq!(radius, p.radius, "radii round-trip exactly");
        let ids: Vec<u32> = array(&vtu, "id").iter().map(|s| s.parse().unwrap()).collect();
        assert_eq!(ids, p.id);
        let mut sorted = ids.clone();
        sorted.sort();
        assert_eq!(sorted, vec![0, 1, 2, 3]);
        let force: Vec<f64> = array(&vtu, "force").iter().map(|s| s.parse().unwrap()).collect();
        let expected: Vec<f64> = p.force.iter().flat_map(|f| [f.x, f.y, f.z]).collect();
        assert_eq!(force, expected);
        assert_eq!(array(&vtu, "velocity").len(), 3 * p.len());
        assert_eq!(array(&vtu, "material").len(), p.len());
        assert_eq!(array(&vtu, "types"), vec!["1"; p.len()]);
        assert_eq!(array(&vtu, "offsets").last().unwrap(), &p.len().to_string());
        let time: f64 = array(&vtu, "TimeValue")[0].parse().unwrap();
        assert_eq!(time, world.time);

        let vtp = read(&dir.path().join(format!("vtk/contacts_{:06}.vtp", world.step)));
        assert_balanced(&vtp, "vtp");
        assert_eq!(attribute(&vtp, "VTKFile", "type"), "PolyData");
        assert_eq!(attribute(&vtp, "Piece", "NumberOfLines"), pp.len().to_string());
        assert_eq!(array(&vtp, "connectivity").len(), 2 * pp.len());
        assert_eq!(array(&vtp, "offsets").len(), pp.len());
        let fn_: Vec<f64> = array(&vtp, "normal_force").iter().map(|s| s.parse().unwrap()).collect();
        let expected: Vec<f64> = pp.iter().map(|c| -c.force.dot(&c.normal)).collect();
        assert_eq!(fn_, expected);
        assert!(fn_.iter().all(|&f| f > 0.0), "overlapping spheres push apart: {fn_:?}");
        assert_eq!(array(&vtp, "force").len(), 3 * pp.len());
        if steps.len() < 2 {
            // (The last snapshot is repeated at its step below.)
            e.advance();
        }
    }
    assert!(steps[1].0 > steps[0].0);

    for (name, ext) in [("particles", "vtu"), ("contacts", "vtp")] {
        let pvd = read(&dir.path().join(format!("{name}.pvd")));
        assert_balanced(&pvd, "pvd");
        assert_eq!(attribute(&pvd, "VTKFile", "type"), "Collection");
        let sets: Vec<&str> = pvd
            .lines()
            .filter(|l| l.trim_start().starts_with("<DataSet "))
            .collect();
        assert_eq!(sets.len(), 2, "{pvd}");
        let times: Vec<f64> = sets
            .iter()
            .map(|l| attribute(l, "DataSet", "timestep").parse().unwrap())
            .collect();
        assert!(times[0] < times[1], "{times:?}");
        assert_eq!(times, vec![steps[0].1, steps[1].1]);
        for (l, (step, _)) in sets.iter().zip(&steps) {
            let file = attribute(l, "DataSet", "file");
            assert_eq!(file, format!("vtk/{name}_{step:06}.{ext}"));
            assert!(dir.path().join(file).is_file());
        }
    }
    assert_eq!(w.entries().len(), 2);

    // A repeated snapshot at the same step replaces its entry.
    w.snapshot(e.as_ref()).unwrap();
    assert_eq!(w.entries().len(), 2);

    // No temporary files are left behind.
    for d in [dir.path().to_path_buf(), dir.path().join("vtk")] {
        for f in std::fs::read_dir(&d).unwrap() {
            let name = f.unwrap().file_name().into_string().unwrap();
            assert!(!name.ends_with(".tmp"), "left over: {name}");
        }
    }
}

#[test]
fn empty_contacts_are_valid() {
    // One sphere in free fall: no contacts, an empty but well-formed PolyData.
    let mut s = scene(
        vec![material("grain", 1e7, 1e7, 0.5)],
        vec![sphere([0.0, 0.0, 1.0], 0.5e-3, [0.0; 3], "grain")],
        vec![],
        1e-8,
        1.0,
    );
    s.simulation.gravity = [0.0, 0.0, -9.81];
    let mut e = build_engine(&s, Path::new(".")).unwrap();
    e.step();
    let dir = crate::common::tempdir().unwrap();
    let mut w = VtkWriter::new(dir.path()).unwrap();
    w.snapshot(e.as_ref()).unwrap();
    let vtp = read(&dir.path().join("vtk/contacts_000001.vtp"));
    assert_balanced(&vtp, "vtp");
    assert_eq!(attribute(&vtp, "Piece", "NumberOfLines"), "0");
    assert!(array(&vtp, "connectivity").is_empty());
    let vtu = read(&dir.path().join("vtk/particles_000001.vtu"));
    assert_balanced(&vtu, "vtu");
    assert_eq!(attribute(&vtu, "Piece", "NumberOfPoints"), "1");
}
