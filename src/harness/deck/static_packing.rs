//! Decks of a static confined packing for the throughput benchmark (`hydem-bench
//! --codes`): the packing of a plain scene between axis-aligned plane walls, run for a
//! number of steps with the scene's contact law and the Rust run's time step, no
//! damping (LIGGGHTS has no local damping; the same work in every code).

use super::{
    check_common, kn, ks, material, packing_data, packing_text, render, unsupported, BoxCtx, Code, Deck, DeckError,
};
use crate::compile::packing::PackingRow;
use crate::compile::scene::{Scene, StiffnessRule, WallCfg};
use serde::Serialize;

const YADE_STATIC: &str = include_str!("../../../reference-scripts/yade/static.py.j2");
const LIGGGHTS_STATIC: &str = include_str!("../../../reference-scripts/liggghts/in.static.j2");

#[derive(Serialize)]
struct StaticWall {
    axis: &'static str,
    axis_index: usize,
    position: f64,
    sense: i32,
}

#[derive(Serialize)]
struct StaticCtx {
    scene: String,
    count: usize,
    steps: u64,
    warmup: u64,
    dt: f64,
    skin: f64,
    #[serde(rename = "box")]
    bounds: BoxCtx,
    density: f64,
    kn: f64,
    ks: f64,
    kn_contact: f64,
    ks_contact: f64,
    kn_wall_body: f64,
    ks_wall_body: f64,
    kn_wall: f64,
    ks_wall: f64,
    friction: f64,
    friction_wall: f64,
    walls: Vec<StaticWall>,
    packing_data: &'static str,
    packing_text: &'static str,
}

/// The deck of a static packing: the grains of `rows` (all of the scene's packing
/// material), the scene's plane walls (normals along x, y or z), `warmup` then `steps`
/// steps of `dt` (s), skin `skin` (m).
pub fn static_packing(
    code: Code,
    scene: &Scene,
    rows: &[PackingRow],
    dt: f64,
    skin: f64,
    steps: u64,
    warmup: u64,
) -> Result<Deck, DeckError> {
    check_common(code, scene)?;
    let d = &scene.damping;
    if d.local > 0.0 || d.normal_gamma.is_some() || d.shear_gamma.is_some() {
        return Err(unsupported(
            code,
            "damping in a static-packing deck (the benchmark runs undamped)",
        ));
    }
    if scene.contact.stiffness_rule != StiffnessRule::Ball {
        return Err(unsupported(
            code,
            "contact.stiffness_rule other than \"ball\" in a static-packing deck",
        ));
    }
    let pk = scene
        .packing
        .as_ref()
        .ok_or_else(|| unsupported(code, "a static-packing deck needs the scene's grains in [packing]"))?;
    if !scene.particles.is_empty() || scene.generate.is_some() || scene.triaxial.is_some() {
        return Err(unsupported(
            code,
            "[[particles]], [generate] or [triaxial] in a static-packing deck",
        ));
    }
    if rows
        .iter()
        .any(|r| r.material.as_deref().is_some_and(|m| m != pk.material))
    {
        return Err(unsupported(
            code,
            "more than one grain material in a static-packing deck",
        ));
    }
    let grain = material(scene, &pk.material);
    let mut walls = Vec::new();
    let mut wall_material = None;
    for (i, w) in scene.walls.iter().enumerate() {
        let WallCfg::Plane(p) = w else {
            return Err(unsupported(
                code,
                format!("walls[{i}]: only plane walls in a static-packing deck"),
            ));
        };
        let Some(k) = (0..3).find(|&k| p.normal[k] != 0.0 && (0..3).all(|j| j == k || p.normal[j] == 0.0)) else {
            return Err(unsupported(
                code,
                format!("walls[{i}]: a plane whose normal is not along x, y or z"),
            ));
        };
        if p.velocity.iter().any(|v| *v != 0.0) {
            return Err(unsupported(
                code,
                format!("walls[{i}]: a moving wall in a static-packing deck"),
            ));
        }
        if wall_material.is_some_and(|m: &str| m != p.material) {
            return Err(unsupported(
                code,
                "walls of more than one material in a static-packing deck",
            ));
        }
        wall_material = Some(p.material.as_str());
        walls.push(StaticWall {
            axis: ["x", "y", "z"][k],
            axis_index: k,
            position: p.point[k],
            sense: if p.normal[k] > 0.0 { 1 } else { -1 },
        });
    }
    let wall = material(scene, wall_material.unwrap_or(&pk.material));
    // Box: the walls where there are some, the grains (with a margin) elsewhere.
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for r in rows {
        for k in 0..3 {
            lo[k] = lo[k].min(r.pos[k] - 2.0 * r.r);
            hi[k] = hi[k].max(r.pos[k] + 2.0 * r.r);
        }
    }
    for w in &walls {
        let k = w.axis_index;
        let span = (hi[k] - lo[k]).abs().max(1e-9);
        lo[k] = lo[k].min(w.position - 0.01 * span);
        hi[k] = hi[k].max(w.position + 0.01 * span);
    }
    let series = |a: f64, b: f64| if a + b > 0.0 { a * b / (a + b) } else { 0.0 };
    let ctx = StaticCtx {
        scene: scene.name.clone().unwrap_or_default(),
        count: rows.len(),
        steps,
        warmup,
        dt,
        skin,
        bounds: BoxCtx {
            xlo: lo[0],
            xhi: hi[0],
            ylo: lo[1],
            yhi: hi[1],
            zlo: lo[2],
            zhi: hi[2],
        },
        density: grain.density,
        kn: kn(grain),
        ks: ks(grain),
        kn_contact: series(kn(grain), kn(grain)),
        ks_contact: series(ks(grain), ks(grain)),
        kn_wall_body: kn(wall),
        ks_wall_body: ks(wall),
        kn_wall: series(kn(grain), kn(wall)),
        ks_wall: series(ks(grain), ks(wall)),
        friction: grain.friction,
        friction_wall: grain.friction.min(wall.friction),
        walls,
        packing_data: "packing.data",
        packing_text: "packing.txt",
    };
    let mut files = Vec::new();
    match code {
        Code::Rust => return Err(super::no_deck()),
        Code::Yade => {
            files.push((
                crate::harness::deck::deck_file(code).into(),
                render(code, "yade/static.py.j2", YADE_STATIC, &ctx)?,
            ));
            files.push((ctx.packing_text.into(), packing_text(rows)));
        }
        Code::Liggghts => {
            files.push((
                crate::harness::deck::deck_file(code).into(),
                render(code, "liggghts/in.static.j2", LIGGGHTS_STATIC, &ctx)?,
            ));
            let data = packing_data(
                &format!("the packing of {}", ctx.scene),
                &ctx.bounds,
                grain.density,
                rows,
            );
            files.push((ctx.packing_data.into(), data));
        }
    }
    Ok(Deck { code, files })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::V3;

    fn scene(dir: &std::path::Path, local: f64) -> (Scene, Vec<PackingRow>) {
        let rows: Vec<PackingRow> = (0..8)
            .map(|k| PackingRow {
                pos: V3::new(
                    (k % 2) as f64 * 1e-3,
                    ((k / 2) % 2) as f64 * 1e-3,
                    (k / 4) as f64 * 1e-3,
                ),
                r: 0.5e-3,
                material: None,
                line: k as u64 + 2,
            })
            .collect();
        crate::compile::packing::write(&dir.join("p.csv"), &rows).unwrap();
        let mut text = format!(
            "[simulation]\nduration = 1e-4\n[damping]\nlocal = {local}\n\
             [[materials]]\nname = \"grain\"\ndensity = 2650.0\nkn = 1e7\nks = 8e6\nfriction = 0.5\n\
             [[materials]]\nname = \"wall\"\nkn = 2e7\nks = 2e7\nfriction = 0.3\n\
             [packing]\nfile = \"p.csv\"\nmaterial = \"grain\"\n"
        );
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            for (lo, sign, side) in [(-0.5e-3, 1.0, "min"), (1.5e-3, -1.0, "max")] {
                let mut point = [0.0; 3];
                point[k] = lo;
                let mut normal = [0.0; 3];
                normal[k] = sign;
                text += &format!(
                    "[[walls]]\ntype = \"plane\"\nname = \"{axis}{side}\"\npoint = {point:?}\nnormal = {normal:?}\nmaterial = \"wall\"\n"
                );
            }
        }
        (crate::compile::scene::parse(&text, "test").unwrap(), rows)
    }

    #[test]
    fn both_decks_carry_the_scene_s_contacts_walls_and_grains() {
        let dir = crate::testdir::tempdir().unwrap();
        let (s, rows) = scene(dir.path(), 0.0);
        // LIGGGHTS's deck is of the scene in its terms (the tangential spring projected).
        let (projected, _) = crate::harness::deck::in_terms_of(Code::Liggghts, &s).unwrap();
        let lig = static_packing(Code::Liggghts, &projected, &rows, 1e-7, 1e-5, 2000, 100).unwrap();
        let deck = &lig.files[0].1;
        // Ball rule: 1e7 and 1e7 in series between grains, 1e7 and 2e7 with a wall.
        assert!(
            deck.contains("kn peratomtypepair 2 5000000.0 6666666.666666667 6666666.666666667"),
            "{deck}"
        );
        assert!(
            deck.contains("coefficientFriction peratomtypepair 2 0.5 0.3 0.3 0.3"),
            "{deck}"
        );
        assert_eq!(deck.matches("primitive type 2").count(), 6);
        assert!(
            deck.contains("xplane -0.0005") && deck.contains("zplane 0.0015"),
            "{deck}"
        );
        assert!(lig.files[1].1.contains("8 atoms"));
        let yade = static_packing(Code::Yade, &s, &rows, 1e-7, 1e-5, 2000, 100).unwrap();
        let deck = &yade.files[0].1;
        assert!(
            deck.contains("kn=10000000.0, ks=8000000.0") && deck.contains("kn=20000000.0"),
            "{deck}"
        );
        assert_eq!(deck.matches("utils.wall(").count(), 6);
        assert!(
            deck.contains("sense=-1") && deck.contains("O.run(2000, True)"),
            "{deck}"
        );
        assert_eq!(yade.files[1].1.lines().count(), 9, "header and 8 grains");
    }

    #[test]
    fn a_damped_scene_is_refused_by_name() {
        let dir = crate::testdir::tempdir().unwrap();
        let (s, rows) = scene(dir.path(), 0.3);
        for code in [Code::Yade, Code::Liggghts] {
            let err = static_packing(code, &s, &rows, 1e-7, 1e-5, 10, 1)
                .unwrap_err()
                .to_string();
            assert!(err.contains("damping"), "{err}");
        }
    }
}
