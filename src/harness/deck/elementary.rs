//! The few-body decks of `hydem verify --codes` (its two-body checks in YADE and
//! LIGGGHTS).

use super::*;

#[derive(Serialize)]
struct ElemMaterial {
    index: usize,
    name: String,
    density: f64,
    kn: f64,
    ks: f64,
    friction: f64,
}

#[derive(Serialize)]
struct ElemPair {
    i: usize,
    j: usize,
    kn: f64,
    ks: f64,
    friction: f64,
}

#[derive(Serialize)]
struct ElemSphere {
    id: usize,
    x: f64,
    y: f64,
    z: f64,
    r: f64,
    vx: f64,
    vy: f64,
    vz: f64,
    wx: f64,
    wy: f64,
    wz: f64,
    material: usize,
    fixed: bool,
}

#[derive(Serialize)]
struct ElemPlane {
    id: usize,
    position: f64,
    normal: i32,
    material: usize,
}

#[derive(Serialize)]
struct ElementaryCtx {
    title: String,
    dt: f64,
    steps: u64,
    output_every: u64,
    materials: Vec<ElemMaterial>,
    pairs: Vec<ElemPair>,
    spheres: Vec<ElemSphere>,
    planes: Vec<ElemPlane>,
    /// Check (g): bonds between spheres (YADE only).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    bonds: Vec<ElemBond>,
}

/// A cohesive bond of a few-body deck: sphere ids (1-based, as `spheres`), whole-bond
/// stiffnesses N/m and strengths as forces N.
#[derive(Serialize)]
struct ElemBond {
    a: usize,
    b: usize,
    kn: f64,
    ks: f64,
    normal_adhesion: f64,
    shear_adhesion: f64,
}

/// The deck of a few-body scene (the elementary checks of `hydem verify`): explicit
/// spheres and planes normal to z, run for `steps` steps of the scene's `dt`, writing
/// `trajectory.csv` every `output_every` steps.
pub fn elementary(code: Code, title: &str, scene: &Scene, steps: u64, output_every: u64) -> Result<Deck, DeckError> {
    let ctx = elementary_context(code, title, scene, steps, output_every)?;
    render_elementary(code, &ctx)
}

/// The few-body deck of check (g): spheres 1 and 2 of `scene` joined by a cohesive bond
/// `[kn A, ks A, normal strength, shear strength]` (N/m, N) made before the first step
/// (YADE's CohFrictMat; LIGGGHTS has no breakable bond: refused).
pub fn elementary_bonded(
    code: Code,
    title: &str,
    scene: &Scene,
    bond: [f64; 4],
    steps: u64,
    output_every: u64,
) -> Result<Deck, DeckError> {
    if code != Code::Yade {
        return Err(unsupported(
            code,
            "a cohesive bond in a few-body deck (only YADE's CohFrictMat has one)",
        ));
    }
    if scene.particles.len() != 2 || !scene.walls.is_empty() {
        return Err(unsupported(
            code,
            "a bonded few-body deck of other than two spheres and no wall",
        ));
    }
    let mut ctx = elementary_context(code, title, scene, steps, output_every)?;
    ctx.bonds.push(ElemBond {
        a: 1,
        b: 2,
        kn: bond[0],
        ks: bond[1],
        normal_adhesion: bond[2],
        shear_adhesion: bond[3],
    });
    render_elementary(code, &ctx)
}

fn render_elementary(code: Code, ctx: &ElementaryCtx) -> Result<Deck, DeckError> {
    let text = match code {
        Code::Rust => return Err(no_deck()),
        Code::Yade => render(code, "yade/elementary.py.j2", YADE_ELEMENTARY, ctx)?,
        Code::Liggghts => render(code, "liggghts/in.elementary.j2", LIGGGHTS_ELEMENTARY, ctx)?,
    };
    Ok(Deck {
        code,
        files: vec![(deck_file(code).into(), text)],
    })
}

fn elementary_context(
    code: Code,
    title: &str,
    scene: &Scene,
    steps: u64,
    output_every: u64,
) -> Result<ElementaryCtx, DeckError> {
    check_common(code, scene)?;
    if scene.damping.local > 0.0 || scene.damping.normal_gamma.is_some() || scene.damping.shear_gamma.is_some() {
        return Err(unsupported(
            code,
            "damping in a few-body deck (the elementary decks are undamped)",
        ));
    }
    if scene.generate.is_some() || scene.packing.is_some() || scene.triaxial.is_some() {
        return Err(unsupported(
            code,
            "generate, packing or triaxial in a few-body deck (explicit [[particles]] only)",
        ));
    }
    let dt = scene
        .simulation
        .dt
        .ok_or_else(|| unsupported(code, "simulation.dt absent (a few-body deck needs an explicit step)"))?;
    let index = |name: &str| scene.materials.iter().position(|m| m.name == name).map_or(0, |i| i + 1);
    let wall_materials: Vec<&str> = scene
        .walls
        .iter()
        .map(|w| match w {
            WallCfg::Plane(p) => p.material.as_str(),
            WallCfg::Cylinder(c) => c.material.as_str(),
        })
        .collect();
    let is_wall = |m: &MaterialCfg| wall_materials.contains(&m.name.as_str());
    let materials = scene
        .materials
        .iter()
        .enumerate()
        .map(|(i, m)| ElemMaterial {
            index: i + 1,
            name: m.name.clone(),
            density: m.density,
            kn: kn(m),
            ks: ks(m),
            friction: m.friction,
        })
        .collect();
    let mut pairs = Vec::new();
    for (i, a) in scene.materials.iter().enumerate() {
        for (j, b) in scene.materials.iter().enumerate().skip(i) {
            let rule = scene.contact.stiffness_rule;
            pairs.push(ElemPair {
                i: i + 1,
                j: j + 1,
                kn: combine(rule, kn(a), kn(b), is_wall(a), is_wall(b)),
                ks: combine(rule, ks(a), ks(b), is_wall(a), is_wall(b)),
                friction: a.friction.min(b.friction),
            });
        }
    }
    let spheres = scene
        .particles
        .iter()
        .enumerate()
        .map(|(i, p)| ElemSphere {
            id: i + 1,
            x: p.position[0],
            y: p.position[1],
            z: p.position[2],
            r: p.radius,
            vx: p.velocity[0],
            vy: p.velocity[1],
            vz: p.velocity[2],
            wx: p.angular_velocity[0],
            wy: p.angular_velocity[1],
            wz: p.angular_velocity[2],
            material: index(&p.material),
            fixed: p.fixed,
        })
        .collect();
    let mut planes = Vec::new();
    for (i, w) in scene.walls.iter().enumerate() {
        match w {
            WallCfg::Plane(p) if p.normal[0] == 0.0 && p.normal[1] == 0.0 && p.velocity == [0.0; 3] => {
                planes.push(ElemPlane {
                    id: i + 1,
                    position: p.point[2],
                    normal: if p.normal[2] > 0.0 { 1 } else { -1 },
                    material: index(&p.material),
                })
            }
            WallCfg::Plane(_) => {
                return Err(unsupported(
                    code,
                    format!("walls[{i}]: a moving plane or one not normal to z in a few-body deck"),
                ))
            }
            WallCfg::Cylinder(_) => {
                return Err(unsupported(code, format!("walls[{i}]: a cylinder in a few-body deck")));
            }
        }
    }
    Ok(ElementaryCtx {
        title: title.into(),
        dt,
        steps,
        output_every: output_every.max(1),
        materials,
        pairs,
        spheres,
        planes,
        bonds: Vec::new(),
    })
}
