//! Narrow phase: sphere-sphere, sphere-plane and sphere-inside-cylinder geometry.
//!
//! Every function returns `None` when the bodies do not overlap. The contact point
//! lies on the normal at `arm` from the sphere centre, `arm = r - overlap / 2`.

use crate::V3;

/// Contact geometry before kinematics: unit normal from A to B, overlap, and the
/// lever arms from each centre to the contact point (m).
#[derive(Clone, Copy, Debug)]
pub struct Touch {
    /// Unit normal from A to B.
    pub normal: V3,
    /// Overlap, m (> 0).
    pub overlap: f64,
    /// Distance from A's centre to the contact point, m.
    pub arm_a: f64,
    /// Distance from B's centre to the contact point, m (zero for walls).
    pub arm_b: f64,
}

/// Sphere A at `xa` (radius `ra`) against sphere B at `xb` (radius `rb`).
#[inline(always)]
pub fn sphere_sphere(xa: &V3, ra: f64, xb: &V3, rb: f64) -> Option<Touch> {
    let d = xb - xa;
    let sum = ra + rb;
    let d2 = d.norm_squared();
    if d2 >= sum * sum || d2 == 0.0 {
        return None;
    }
    let dist = d2.sqrt();
    let overlap = sum - dist;
    Some(Touch {
        normal: d * (1.0 / dist),
        overlap,
        arm_a: ra - 0.5 * overlap,
        arm_b: rb - 0.5 * overlap,
    })
}

/// Sphere against an infinite plane through `point` whose unit `normal` points
/// towards the side where particles live.
#[inline(always)]
pub fn sphere_plane(x: &V3, r: f64, point: &V3, normal: &V3) -> Option<Touch> {
    let dist = (x - point).dot(normal);
    let overlap = r - dist;
    if overlap <= 0.0 {
        return None;
    }
    Some(Touch {
        normal: -normal,
        overlap,
        arm_a: r - 0.5 * overlap,
        arm_b: 0.0,
    })
}

/// Sphere inside a cylinder of radius `radius` with axis through `center` along the
/// unit vector `axis`.
#[inline(always)]
pub fn sphere_in_cylinder(x: &V3, r: f64, center: &V3, axis: &V3, radius: f64) -> Option<Touch> {
    let rel = x - center;
    let rho = rel - axis * rel.dot(axis);
    let rho_n = rho.norm();
    let overlap = r + rho_n - radius;
    if overlap <= 0.0 || rho_n == 0.0 {
        return None;
    }
    Some(Touch {
        normal: rho * (1.0 / rho_n),
        overlap,
        arm_a: r - 0.5 * overlap,
        arm_b: 0.0,
    })
}

/// Signed gap (m) between a sphere and a plane: distance minus radius.
#[inline]
pub fn plane_gap(x: &V3, r: f64, point: &V3, normal: &V3) -> f64 {
    (x - point).dot(normal) - r
}

/// Signed gap (m) between a sphere and the inside of a cylinder.
#[inline]
pub fn cylinder_gap(x: &V3, r: f64, center: &V3, axis: &V3, radius: f64) -> f64 {
    let rel = x - center;
    let rho = rel - axis * rel.dot(axis);
    radius - rho.norm() - r
}
