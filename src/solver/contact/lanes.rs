//! Four contacts at once: vectors stored by component across [`LANES`] lanes, so the
//! compiler can put each operation of four contacts into one vector instruction.
//!
//! Every operation here is lane by lane exactly the arithmetic of the `nalgebra`
//! operation it stands for (`dot` as `(x x' + y y') + z z'`, `cross` term by term, no
//! fused multiply-add), so a law's lanes give bitwise the results of its scalar
//! [`super::ContactLaw::force`]; the conformance suite checks that
//! ([`super::conformance`]).

use crate::V3;

/// Contacts per group.
pub const LANES: usize = 4;

/// One number per lane.
pub type L4 = [f64; LANES];

/// `f(l)` for every lane.
#[inline(always)]
pub fn lanes<T>(f: impl Fn(usize) -> T) -> [T; LANES] {
    [f(0), f(1), f(2), f(3)]
}

/// One vector per lane, by component.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V3x4 {
    /// x of every lane.
    pub x: L4,
    /// y of every lane.
    pub y: L4,
    /// z of every lane.
    pub z: L4,
}

impl V3x4 {
    /// The vectors `f(l)` of the lanes.
    #[inline(always)]
    pub fn gather(f: impl Fn(usize) -> V3) -> Self {
        let v = [f(0), f(1), f(2), f(3)];
        V3x4 {
            x: lanes(|l| v[l].x),
            y: lanes(|l| v[l].y),
            z: lanes(|l| v[l].z),
        }
    }
    /// Lane `l` as a vector.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> V3 {
        V3::new(self.x[l], self.y[l], self.z[l])
    }
    /// Component by component `f(a, b)`.
    #[inline(always)]
    fn zip(&self, o: &Self, f: impl Fn(f64, f64) -> f64) -> Self {
        V3x4 {
            x: lanes(|l| f(self.x[l], o.x[l])),
            y: lanes(|l| f(self.y[l], o.y[l])),
            z: lanes(|l| f(self.z[l], o.z[l])),
        }
    }
    /// `self + o`.
    #[inline(always)]
    pub fn add(&self, o: &Self) -> Self {
        self.zip(o, |a, b| a + b)
    }
    /// `self - o`.
    #[inline(always)]
    pub fn sub(&self, o: &Self) -> Self {
        self.zip(o, |a, b| a - b)
    }
    /// `-self`.
    #[inline(always)]
    pub fn neg(&self) -> Self {
        V3x4 {
            x: lanes(|l| -self.x[l]),
            y: lanes(|l| -self.y[l]),
            z: lanes(|l| -self.z[l]),
        }
    }
    /// `self * s`, lane by lane.
    #[inline(always)]
    pub fn scale(&self, s: &L4) -> Self {
        V3x4 {
            x: lanes(|l| self.x[l] * s[l]),
            y: lanes(|l| self.y[l] * s[l]),
            z: lanes(|l| self.z[l] * s[l]),
        }
    }
    /// `self . o` as `nalgebra` computes it.
    #[inline(always)]
    pub fn dot(&self, o: &Self) -> L4 {
        lanes(|l| self.x[l] * o.x[l] + self.y[l] * o.y[l] + self.z[l] * o.z[l])
    }
    /// `|self|^2` as `nalgebra` computes it.
    #[inline(always)]
    pub fn norm_squared(&self) -> L4 {
        self.dot(self)
    }
    /// `self x o` as `nalgebra` computes it.
    #[inline(always)]
    pub fn cross(&self, o: &Self) -> Self {
        V3x4 {
            x: lanes(|l| self.y[l] * o.z[l] - self.z[l] * o.y[l]),
            y: lanes(|l| self.z[l] * o.x[l] - self.x[l] * o.z[l]),
            z: lanes(|l| self.x[l] * o.y[l] - self.y[l] * o.x[l]),
        }
    }
    /// Lane by lane `if m { a } else { b }`.
    #[inline(always)]
    pub fn select(m: &[bool; LANES], a: &Self, b: &Self) -> Self {
        V3x4 {
            x: select(m, &a.x, &b.x),
            y: select(m, &a.y, &b.y),
            z: select(m, &a.z, &b.z),
        }
    }
}

/// Lane by lane `if m { a } else { b }`.
#[inline(always)]
pub fn select(m: &[bool; LANES], a: &L4, b: &L4) -> L4 {
    lanes(|l| if m[l] { a[l] } else { b[l] })
}

/// The geometry and kinematics of four contacts ([`super::ContactGeom`] by lanes).
#[derive(Clone, Copy, Debug, Default)]
pub struct ContactGeom4 {
    /// Unit normal from A to B.
    pub normal: V3x4,
    /// Overlap, m.
    pub overlap: L4,
    /// Velocity of A relative to B at the contact point, m/s.
    pub vrel: V3x4,
    /// Angular velocity of A, rad/s.
    pub omega_a: V3x4,
    /// Angular velocity of B, rad/s.
    pub omega_b: V3x4,
}

impl ContactGeom4 {
    /// Lane `l` as one contact.
    pub fn lane(&self, l: usize) -> super::ContactGeom {
        super::ContactGeom {
            normal: self.normal.lane(l),
            overlap: self.overlap[l],
            vrel: self.vrel.lane(l),
            omega_a: self.omega_a.lane(l),
            omega_b: self.omega_b.lane(l),
        }
    }
}

/// What a law returns for four contacts ([`super::ContactForce`] by lanes).
#[derive(Clone, Copy, Debug, Default)]
pub struct ContactForce4 {
    /// Force on A, N.
    pub force: V3x4,
    /// Pure moment on A, N m.
    pub moment: V3x4,
    /// Energy dissipated in the step, J.
    pub dissipated: L4,
}
