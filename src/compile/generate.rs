//! Seeded random placement of non-overlapping spheres in a box or a cylinder (with the
//! crate's generator, [`crate::solver::rng::Rng`]).

use crate::compile::scene::{invalid, GenerateCfg, RegionCfg, SceneError, SizeDistribution};
use crate::solver::rng::Rng;
use crate::V3;

/// Draw a diameter from the configured distribution, m.
pub fn draw_diameter(cfg: &GenerateCfg, rng: &mut Rng) -> f64 {
    let (lo, hi) = (cfg.diameter_min, cfg.diameter_max);
    if hi <= lo {
        return lo;
    }
    match cfg.distribution {
        SizeDistribution::Uniform => rng.range(lo, hi),
        SizeDistribution::Gaussian => {
            let mean = 0.5 * (lo + hi);
            let std = cfg.diameter_std.unwrap_or((hi - lo) / 4.0);
            // Bounded: the scene's check keeps the spread within ten times the range,
            // where one draw in 25 falls inside, so 10,000 draws all outside do not
            // happen (the clamp below is never reached by a checked scene).
            for _ in 0..10_000 {
                let d = mean + std * rng.normal();
                if d >= lo && d <= hi {
                    return d;
                }
            }
            mean
        }
    }
}

/// Random non-overlapping spheres: `(centre, radius, velocity)`, in a fixed order for a
/// given seed.
/// Spheres already present (`existing`: centre, radius) are obstacles.
pub fn place(cfg: &GenerateCfg, field: &str, existing: &[(V3, f64)]) -> Result<Vec<(V3, f64, V3)>, SceneError> {
    let mut rng = Rng::new(cfg.seed);
    let radii: Vec<f64> = (0..cfg.count).map(|_| 0.5 * draw_diameter(cfg, &mut rng)).collect();
    let rmax = radii.iter().cloned().fold(0.0, f64::max);
    let rmax_old = existing.iter().map(|e| e.1).fold(0.0, f64::max);
    let (lo, hi) = region_bounds(&cfg.region);
    // Any overlapping pair lies within one cell of each other.
    let cell = 2.0 * rmax.max(0.5 * (rmax + rmax_old));
    let dims: Vec<usize> = (0..3)
        .map(|k| (((hi[k] - lo[k]) / cell).ceil() as usize).max(1))
        .collect();
    let ncell = dims[0].saturating_mul(dims[1]).saturating_mul(dims[2]);
    if ncell > 50_000_000 {
        return Err(invalid(
            format!("{field}.region"),
            "too large",
            "a region at most 50 million cells of the largest diameter",
        ));
    }
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); ncell];
    let cell_of = |x: &V3| -> [usize; 3] {
        let mut c = [0usize; 3];
        for k in 0..3 {
            c[k] = (((x[k] - lo[k]) / cell).floor().max(0.0) as usize).min(dims[k] - 1);
        }
        c
    };
    let mut out: Vec<(V3, f64, V3)> = Vec::with_capacity(cfg.count);
    // Obstacles: the existing spheres near the region, then the placed ones.
    let reach = rmax + rmax_old;
    let mut all: Vec<(V3, f64)> = existing
        .iter()
        .filter(|(x, _)| (0..3).all(|k| x[k] > lo[k] - reach && x[k] < hi[k] + reach))
        .cloned()
        .collect();
    for (k, (x, _)) in all.iter().enumerate() {
        let c = cell_of(x);
        grid[(c[0] * dims[1] + c[1]) * dims[2] + c[2]].push(k as u32);
    }
    for (idx, &r) in radii.iter().enumerate() {
        let mut placed = false;
        for _ in 0..cfg.max_attempts {
            let x = sample_in(&cfg.region, r, &mut rng);
            let Some(x) = x else { continue };
            let c = cell_of(&x);
            let mut ok = true;
            'search: for dx in -1i64..=1 {
                for dy in -1i64..=1 {
                    for dz in -1i64..=1 {
                        let (i, j, k) = (c[0] as i64 + dx, c[1] as i64 + dy, c[2] as i64 + dz);
                        if i < 0 || j < 0 || k < 0 || i >= dims[0] as i64 || j >= dims[1] as i64 || k >= dims[2] as i64
                        {
                            continue;
                        }
                        let id = (i as usize * dims[1] + j as usize) * dims[2] + k as usize;
                        for &o in &grid[id] {
                            let (xo, ro) = &all[o as usize];
                            if (x - xo).norm_squared() < (r + ro) * (r + ro) {
                                ok = false;
                                break 'search;
                            }
                        }
                    }
                }
            }
            if ok {
                let id = (c[0] * dims[1] + c[1]) * dims[2] + c[2];
                grid[id].push(all.len() as u32);
                all.push((x, r));
                let v = if cfg.speed > 0.0 {
                    rng.unit_vector() * rng.range(0.0, cfg.speed)
                } else {
                    V3::zeros()
                };
                out.push((x, r, v));
                placed = true;
                break;
            }
        }
        if !placed {
            return Err(invalid(
                format!("{field}.count"),
                cfg.count,
                format!(
                    "small enough to place without overlap: particle {} of {} found no free place in {} attempts (lower the count or enlarge the region)",
                    idx + 1,
                    cfg.count,
                    cfg.max_attempts
                ),
            ));
        }
    }
    Ok(out)
}

fn region_bounds(r: &RegionCfg) -> (V3, V3) {
    match r {
        RegionCfg::Box { lo, hi } => (V3::from(*lo), V3::from(*hi)),
        RegionCfg::Cylinder {
            center,
            radius,
            z_min,
            z_max,
        } => (
            V3::new(center[0] - radius, center[1] - radius, *z_min),
            V3::new(center[0] + radius, center[1] + radius, *z_max),
        ),
    }
}

fn sample_in(region: &RegionCfg, r: f64, rng: &mut Rng) -> Option<V3> {
    match region {
        RegionCfg::Box { lo, hi } => {
            let mut x = V3::zeros();
            for k in 0..3 {
                if hi[k] - lo[k] < 2.0 * r {
                    return None;
                }
                x[k] = rng.range(lo[k] + r, hi[k] - r);
            }
            Some(x)
        }
        RegionCfg::Cylinder {
            center,
            radius,
            z_min,
            z_max,
        } => {
            let rr = radius - r;
            if rr <= 0.0 || z_max - z_min < 2.0 * r {
                return None;
            }
            let (u, v) = loop {
                let (u, v) = (rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
                if u * u + v * v <= 1.0 {
                    break (u, v);
                }
            };
            Some(V3::new(
                center[0] + rr * u,
                center[1] + rr * v,
                rng.range(z_min + r, z_max - r),
            ))
        }
    }
}
