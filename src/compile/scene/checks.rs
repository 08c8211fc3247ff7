//! Validation: every field against its allowed range, named in the message.

use super::*;
use crate::V3;

pub(super) fn finite3(field: &str, v: &[f64; 3]) -> Result<(), SceneError> {
    for (k, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(invalid(format!("{field}[{k}]"), x, "a finite number"));
        }
    }
    Ok(())
}

pub(super) fn unit3(field: &str, v: &[f64; 3]) -> Result<(), SceneError> {
    finite3(field, v)?;
    let n2: f64 = v.iter().map(|x| x * x).sum();
    if n2 == 0.0 {
        return Err(invalid(field, format!("{v:?}"), "a non-zero vector"));
    }
    Ok(())
}

pub(super) fn range(
    field: &str,
    x: f64,
    lo: f64,
    hi: f64,
    lo_open: bool,
    hi_open: bool,
    unit: &str,
) -> Result<(), SceneError> {
    let ok_lo = if lo_open { x > lo } else { x >= lo };
    let ok_hi = if hi_open { x < hi } else { x <= hi };
    if x.is_finite() && ok_lo && ok_hi {
        return Ok(());
    }
    let (l, h) = (if lo_open { "(" } else { "[" }, if hi_open { ")" } else { "]" });
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    Err(invalid(
        field,
        x,
        format!("in {l}{}, {}{h}{unit}", bound(lo), bound(hi)),
    ))
}

/// The spread of a truncated Gaussian, bounded so that its sampling ends: diameters are
/// drawn until one falls in [min, max], and a spread of more than
/// [`MAX_STD_PER_RANGE`] times the range would make that a long search (at that bound
/// one draw in 25 falls inside; wider is a uniform distribution in all but name).
fn diameter_std(section: &str, std: Option<f64>, lo: f64, hi: f64) -> Result<(), SceneError> {
    let Some(sd) = std else { return Ok(()) };
    let field = format!("{section}.diameter_std");
    range(&field, sd, 0.0, 1.0, true, false, "m")?;
    let most = MAX_STD_PER_RANGE * (hi - lo);
    if sd > most {
        return Err(invalid(
            field,
            sd,
            format!(
                "at most {MAX_STD_PER_RANGE} x (diameter_max - diameter_min) = {most:.3e} m (a wider spread is \
                 distribution = \"uniform\")"
            ),
        ));
    }
    Ok(())
}

/// The widest Gaussian spread, in units of the diameter range.
pub const MAX_STD_PER_RANGE: f64 = 10.0;

/// Check every field of a scene that does not depend on the particles' data.
pub fn validate(s: &Scene) -> Result<(), SceneError> {
    let sim = &s.simulation;
    range("simulation.duration", sim.duration, 0.0, 1e6, true, false, "s")?;
    if let Some(dt) = sim.dt {
        range("simulation.dt", dt, 0.0, 1.0, true, false, "s")?;
    }
    range("simulation.dt_factor", sim.dt_factor, 0.0, 1.0, true, false, "")?;
    if sim.output_interval == 0 {
        return Err(invalid("simulation.output_interval", 0, "at least 1 step"));
    }
    finite3("simulation.gravity", &sim.gravity)?;
    if let Some(skin) = sim.skin {
        range("simulation.skin", skin, 0.0, 1.0, true, false, "m")?;
    }
    let d = &s.damping;
    range("damping.local", d.local, 0.0, 1.0, false, true, "")?;
    if let Some(b) = d.normal_ratio {
        range("damping.normal_ratio", b, 0.0, 1.0, false, true, "")?;
    }
    if let Some(b) = d.shear_ratio {
        range("damping.shear_ratio", b, 0.0, 1.0, false, true, "")?;
    }
    for (field, g, other) in [
        ("damping.normal_gamma", d.normal_gamma, d.normal_ratio.or(d.restitution)),
        ("damping.shear_gamma", d.shear_gamma, d.shear_ratio),
    ] {
        if let Some(g) = g {
            range(field, g, 0.0, 1e9, false, false, "1/s")?;
            if other.is_some() {
                return Err(invalid(
                    field,
                    g,
                    "absent when the damping ratio (or restitution) of the same direction is given",
                ));
            }
        }
    }
    if let Some(e) = d.restitution {
        range("damping.restitution", e, 0.0, 1.0, true, false, "")?;
        if d.normal_ratio.is_some() {
            return Err(invalid(
                "damping.restitution",
                e,
                "absent when damping.normal_ratio is given (give one of the two)",
            ));
        }
    }
    if s.materials.is_empty() {
        return Err(invalid("materials", "[]", "at least one [[materials]] entry"));
    }
    for (i, m) in s.materials.iter().enumerate() {
        let f = |k: &str| format!("materials[{i}].{k}");
        if m.name.is_empty() {
            return Err(invalid(f("name"), "\"\"", "a non-empty name"));
        }
        if s.materials[..i].iter().any(|o| o.name == m.name) {
            return Err(invalid(f("name"), &m.name, "unique among materials"));
        }
        range(&f("density"), m.density, 0.0, 1e6, true, false, "kg/m^3")?;
        range(&f("friction"), m.friction, 0.0, 10.0, false, false, "")?;
        if let Some(k) = m.kn {
            range(&f("kn"), k, 0.0, 1e15, true, false, "N/m")?;
        }
        if let Some(k) = m.ks {
            range(&f("ks"), k, 0.0, 1e15, false, false, "N/m")?;
        }
        if let Some(y) = m.young {
            range(&f("young"), y, 0.0, 1e15, true, false, "Pa")?;
        }
        if let Some(nu) = m.poisson {
            range(&f("poisson"), nu, -1.0, 0.5, true, true, "")?;
        }
    }
    let has_material = |name: &str| s.materials.iter().any(|m| m.name == name);
    let names = || {
        s.materials
            .iter()
            .map(|m| m.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    for (i, p) in s.particles.iter().enumerate() {
        finite3(&format!("particles[{i}].position"), &p.position)?;
        finite3(&format!("particles[{i}].velocity"), &p.velocity)?;
        finite3(&format!("particles[{i}].angular_velocity"), &p.angular_velocity)?;
        range(&format!("particles[{i}].radius"), p.radius, 0.0, 1.0, true, false, "m")?;
        // Speeds of a granular test, with room: 1 km/s (as generate.speed), and a spin
        // whose surface speed is at most that.
        let speed = V3::from(p.velocity).norm();
        range(
            &format!("particles[{i}].velocity (its magnitude)"),
            speed,
            0.0,
            1e3,
            false,
            false,
            "m/s",
        )?;
        let spin = V3::from(p.angular_velocity).norm();
        range(
            &format!("particles[{i}].angular_velocity (its magnitude)"),
            spin,
            0.0,
            1e3 / p.radius,
            false,
            false,
            "rad/s (1 km/s at the surface)",
        )?;
        if !has_material(&p.material) {
            return Err(invalid(
                format!("particles[{i}].material"),
                &p.material,
                format!("one of: {}", names()),
            ));
        }
    }
    if let Some(p) = &s.packing {
        if !has_material(&p.material) {
            return Err(invalid("packing.material", &p.material, format!("one of: {}", names())));
        }
    }
    if let Some(g) = &s.generate {
        if g.count == 0 || g.count > 100_000_000 {
            return Err(invalid("generate.count", g.count, "in [1, 100000000]"));
        }
        if !has_material(&g.material) {
            return Err(invalid(
                "generate.material",
                &g.material,
                format!("one of: {}", names()),
            ));
        }
        range("generate.diameter_min", g.diameter_min, 0.0, 1.0, true, false, "m")?;
        range(
            "generate.diameter_max",
            g.diameter_max,
            g.diameter_min,
            1.0,
            false,
            false,
            "m",
        )?;
        diameter_std("generate", g.diameter_std, g.diameter_min, g.diameter_max)?;
        range("generate.speed", g.speed, 0.0, 1e3, false, false, "m/s")?;
        if g.max_attempts == 0 {
            return Err(invalid("generate.max_attempts", 0, "at least 1"));
        }
        match &g.region {
            RegionCfg::Box { lo, hi } => {
                finite3("generate.region.lo", lo)?;
                finite3("generate.region.hi", hi)?;
                for k in 0..3 {
                    if hi[k] <= lo[k] {
                        return Err(invalid(
                            format!("generate.region.hi[{k}]"),
                            hi[k],
                            format!("> lo[{k}] = {}", lo[k]),
                        ));
                    }
                }
            }
            RegionCfg::Cylinder {
                center,
                radius,
                z_min,
                z_max,
            } => {
                finite3("generate.region.center", center)?;
                range("generate.region.radius", *radius, 0.0, 1e3, true, false, "m")?;
                range("generate.region.z_min", *z_min, -1e3, 1e3, false, false, "m")?;
                range("generate.region.z_max", *z_max, *z_min, 1e3, true, false, "m")?;
            }
        }
    }
    if let Some(t) = &s.triaxial {
        if !s.particles.is_empty() || s.packing.is_some() || s.generate.is_some() || !s.walls.is_empty() {
            return Err(invalid(
                "triaxial",
                "given with particles or walls",
                "alone: the protocol creates the grains and the walls (remove [[particles]], [packing], [generate], [[walls]])",
            ));
        }
        range("triaxial.diameter", t.diameter, 0.0, 10.0, true, false, "m")?;
        range("triaxial.height", t.height, 0.0, 10.0, true, false, "m")?;
        match (t.count, t.porosity) {
            (Some(c), None) => {
                if c == 0 || c > 100_000_000 {
                    return Err(invalid("triaxial.count", c, "in [1, 100000000]"));
                }
            }
            (None, Some(n)) => range("triaxial.porosity", n, 0.26, 1.0, false, true, "")?,
            _ => {
                return Err(invalid(
                    "triaxial.count",
                    match (t.count, t.porosity) {
                        (Some(c), Some(n)) => format!("{c} with porosity = {n}"),
                        _ => "missing, with porosity missing too".into(),
                    },
                    "exactly one of count and porosity",
                ))
            }
        }
        for (f, m) in [
            ("material", &t.material),
            ("platen_material", &t.platen_material),
            ("wall_material", &t.wall_material),
        ] {
            if !has_material(m) {
                return Err(invalid(format!("triaxial.{f}"), m, format!("one of: {}", names())));
            }
        }
        range(
            "triaxial.diameter_min",
            t.diameter_min,
            0.0,
            t.diameter,
            true,
            false,
            "m",
        )?;
        range(
            "triaxial.diameter_max",
            t.diameter_max,
            t.diameter_min,
            t.diameter,
            false,
            false,
            "m",
        )?;
        diameter_std("triaxial", t.diameter_std, t.diameter_min, t.diameter_max)?;
        range("triaxial.initial_scale", t.initial_scale, 0.0, 1.0, true, false, "")?;
        range(
            "triaxial.growth_friction",
            t.growth_friction,
            0.0,
            10.0,
            false,
            false,
            "",
        )?;
        range("triaxial.confining", t.confining, 0.0, 1e10, true, false, "Pa")?;
        range(
            "triaxial.servo_interval",
            t.servo_interval as f64,
            1.0,
            1e4,
            false,
            false,
            "steps",
        )?;
        range("triaxial.servo_integral", t.servo_integral, 0.0, 0.1, false, false, "")?;
        range("triaxial.growth_stress", t.growth_stress, 0.0, 1e10, true, false, "Pa")?;
        if let Some(mu) = t.consolidation_friction {
            range("triaxial.consolidation_friction", mu, 0.0, 10.0, false, false, "")?;
        }
        range("triaxial.servo_gain", t.servo_gain, 0.0, 1.0, true, true, "")?;
        if let Some(g) = t.servo_velocity_gain {
            range("triaxial.servo_velocity_gain", g, 0.0, 1.0, true, false, "m/s/Pa")?;
        }
        range(
            "triaxial.servo_max_velocity",
            t.servo_max_velocity,
            0.0,
            1e3,
            true,
            false,
            "m/s",
        )?;
        range("triaxial.tolerance", t.tolerance, 0.0, 1.0, true, true, "")?;
        range("triaxial.unbalanced", t.unbalanced, 0.0, 1.0, true, true, "")?;
        range("triaxial.axial_strain", t.axial_strain, 0.0, 0.9, true, false, "")?;
        range(
            "triaxial.output_strain",
            t.output_strain,
            0.0,
            t.axial_strain,
            true,
            false,
            "",
        )?;
        match (t.inertial_number, t.strain_rate) {
            (Some(i), None) => range("triaxial.inertial_number", i, 0.0, 1.0, true, false, "")?,
            (None, Some(r)) => range("triaxial.strain_rate", r, 0.0, 1e6, true, false, "1/s")?,
            _ => {
                return Err(invalid(
                    "triaxial.inertial_number",
                    match (t.inertial_number, t.strain_rate) {
                        (Some(i), Some(r)) => format!("{i} with strain_rate = {r}"),
                        _ => "missing, with strain_rate missing too".into(),
                    },
                    "exactly one of inertial_number and strain_rate",
                ))
            }
        }
    }
    range(
        "guards.overlap",
        s.guards.overlap,
        0.0,
        2.0,
        true,
        false,
        "(fraction of the smaller radius)",
    )?;
    range(
        "guards.motion",
        s.guards.motion,
        0.0,
        1.0,
        true,
        false,
        "(fraction of the radius per step)",
    )?;
    let material_names: Vec<&str> = s.materials.iter().map(|m| m.name.as_str()).collect();
    hydrate::validate(
        s.hydrate.as_ref(),
        s.dissociation.as_ref(),
        &material_names,
        s.triaxial.is_some(),
    )?;
    if s.particles.is_empty() && s.packing.is_none() && s.generate.is_none() && s.triaxial.is_none() {
        return Err(invalid(
            "particles",
            "[]",
            "at least one particle ([[particles]], [packing] or [generate])",
        ));
    }
    for (i, w) in s.walls.iter().enumerate() {
        let (name, material) = match w {
            WallCfg::Plane(p) => {
                finite3(&format!("walls[{i}].point"), &p.point)?;
                unit3(&format!("walls[{i}].normal"), &p.normal)?;
                finite3(&format!("walls[{i}].velocity"), &p.velocity)?;
                (&p.name, &p.material)
            }
            WallCfg::Cylinder(c) => {
                finite3(&format!("walls[{i}].center"), &c.center)?;
                unit3(&format!("walls[{i}].axis"), &c.axis)?;
                range(&format!("walls[{i}].radius"), c.radius, 0.0, 1e3, true, false, "m")?;
                range(
                    &format!("walls[{i}].radial_velocity"),
                    c.radial_velocity,
                    -1e3,
                    1e3,
                    false,
                    false,
                    "m/s",
                )?;
                (&c.name, &c.material)
            }
        };
        if !has_material(material) {
            return Err(invalid(
                format!("walls[{i}].material"),
                material,
                format!("one of: {}", names()),
            ));
        }
        if let Some(n) = name {
            if n.is_empty() || !n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
                return Err(invalid(
                    format!("walls[{i}].name"),
                    n,
                    "a non-empty name of letters, digits, _ and -",
                ));
            }
        }
    }
    Ok(())
}
