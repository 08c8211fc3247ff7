//! Broad phase: a cell grid with a Verlet skin.
//!
//! [`sphere_pairs`] lists every pair `(i, j)`, `i < j`, whose gap is below the skin,
//! sorted by `i` then `j` whatever the thread count. The engine rebuilds the list
//! only when some particle has moved (or grown) by more than half the skin since the
//! last build, so a pair can never come into contact unseen. Cost O(N): a counting
//! sort into cells of edge `2 r_max + skin`, then a scan of the 27 neighbouring cells.

use crate::V3;
use rayon::prelude::*;

/// Particles per parallel task; fixed so that results do not depend on threads.
pub const CHUNK: usize = 512;

/// Reusable buffers of the cell grid.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    cell_start: Vec<u32>,
    sorted: Vec<u32>,
    cell_of: Vec<u32>,
    dims: [usize; 3],
    lo: V3,
    inv_cell: f64,
}

impl CellGrid {
    /// Bytes held by the grid's buffers.
    pub fn bytes(&self) -> usize {
        (self.cell_start.capacity() + self.sorted.capacity() + self.cell_of.capacity()) * 4
    }

    fn bin(&mut self, pos: &[V3], cell: f64) {
        let n = pos.len();
        let mut lo = V3::repeat(f64::INFINITY);
        let mut hi = V3::repeat(f64::NEG_INFINITY);
        // Bounds of the finite positions only: a state blowing up (infinite or NaN
        // positions, caught by the run guards at the next check) must not break the
        // binning; such particles land in the edge cells.
        for x in pos.iter().filter(|x| x.iter().all(|c| c.is_finite())) {
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        if !(lo.iter().all(|c| c.is_finite()) && hi.iter().all(|c| c.is_finite())) {
            lo = V3::zeros();
            hi = V3::zeros();
        }
        // Cap the number of cells at about 8 per particle: a dilute gas or a particle far
        // away enlarges the cells instead of exhausting memory.
        let mut cell = cell;
        loop {
            let d: Vec<usize> = (0..3)
                .map(|k| ((hi[k] - lo[k]) / cell).floor().clamp(0.0, 1e12) as usize + 1)
                .collect();
            let total = d[0] as f64 * d[1] as f64 * d[2] as f64;
            if total <= (8 * n.max(8)) as f64 {
                self.dims = [d[0], d[1], d[2]];
                break;
            }
            cell *= (total / (8 * n.max(8)) as f64).cbrt().max(1.01);
        }
        self.lo = lo;
        self.inv_cell = 1.0 / cell;
        let ncell = self.dims[0] * self.dims[1] * self.dims[2];
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        self.cell_of.clear();
        self.cell_of.reserve(n);
        for x in pos {
            let c = self.cell_index(x);
            self.cell_of.push(c as u32);
            self.cell_start[c + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.sorted.clear();
        self.sorted.resize(n, 0);
        let mut fill: Vec<u32> = self.cell_start[..ncell].to_vec();
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.sorted[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
    }

    #[inline]
    fn coords(&self, x: &V3) -> [usize; 3] {
        let mut c = [0usize; 3];
        for k in 0..3 {
            c[k] = (((x[k] - self.lo[k]) * self.inv_cell) as usize).min(self.dims[k] - 1);
        }
        c
    }

    #[inline]
    fn cell_index(&self, x: &V3) -> usize {
        let c = self.coords(x);
        (c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2]
    }
}

/// All pairs `(i, j)`, `i < j`, with `|xi - xj| < ri + rj + skin`, sorted.
pub fn sphere_pairs(grid: &mut CellGrid, pos: &[V3], radius: &[f64], skin: f64, out: &mut Vec<[u32; 2]>) {
    out.clear();
    let n = pos.len();
    if n < 2 {
        return;
    }
    let rmax = radius.iter().cloned().fold(0.0, f64::max);
    grid.bin(pos, 2.0 * rmax + skin);
    let grid = &*grid;
    let chunks: Vec<Vec<[u32; 2]>> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut local = Vec::new();
            let mut cand: Vec<u32> = Vec::new();
            for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                cand.clear();
                let [cx, cy, cz] = grid.coords(&pos[i]);
                let (xi, ri) = (pos[i], radius[i]);
                for gx in cx.saturating_sub(1)..=(cx + 1).min(grid.dims[0] - 1) {
                    for gy in cy.saturating_sub(1)..=(cy + 1).min(grid.dims[1] - 1) {
                        for gz in cz.saturating_sub(1)..=(cz + 1).min(grid.dims[2] - 1) {
                            let id = (gx * grid.dims[1] + gy) * grid.dims[2] + gz;
                            let (a, b) = (grid.cell_start[id] as usize, grid.cell_start[id + 1] as usize);
                            for &j in &grid.sorted[a..b] {
                                if (j as usize) <= i {
                                    continue;
                                }
                                let reach = ri + radius[j as usize] + skin;
                                if (pos[j as usize] - xi).norm_squared() < reach * reach {
                                    cand.push(j);
                                }
                            }
                        }
                    }
                }
                cand.sort_unstable();
                local.extend(cand.iter().map(|&j| [i as u32, j]));
            }
            local
        })
        .collect();
    out.reserve(chunks.iter().map(Vec::len).sum());
    for c in chunks {
        out.extend_from_slice(&c);
    }
}

/// The same list by checking every pair: O(N^2), for tests.
pub fn brute_force_pairs(pos: &[V3], radius: &[f64], skin: f64) -> Vec<[u32; 2]> {
    let mut out = Vec::new();
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let reach = radius[i] + radius[j] + skin;
            if (pos[j] - pos[i]).norm_squared() < reach * reach {
                out.push([i as u32, j as u32]);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::rng::Rng;

    fn random_packing(n: usize, ratio: f64, seed: u64) -> (Vec<V3>, Vec<f64>) {
        let mut rng = Rng::new(seed);
        let rmax = 0.41e-3;
        let side = (n as f64).cbrt() * 1.6 * rmax;
        let pos = (0..n)
            .map(|_| V3::new(rng.range(0.0, side), rng.range(0.0, side), rng.range(0.0, side)))
            .collect();
        let radius = (0..n)
            .map(|_| if rng.uniform() < 0.5 { rmax } else { rmax / ratio })
            .collect();
        (pos, radius)
    }

    #[test]
    fn grid_matches_brute_force_up_to_4_to_1() {
        for (seed, ratio) in [(1, 1.0), (2, 2.0), (3, 0.41 / 0.11), (4, 4.0)] {
            let (pos, radius) = random_packing(3000, ratio, seed);
            let skin = 0.05e-3;
            let mut grid = CellGrid::default();
            let mut got = Vec::new();
            sphere_pairs(&mut grid, &pos, &radius, skin, &mut got);
            let want = brute_force_pairs(&pos, &radius, skin);
            assert!(!want.is_empty());
            assert_eq!(got, want, "ratio {ratio}");
        }
    }

    #[test]
    fn grid_survives_outliers_and_duplicates() {
        let (mut pos, mut radius) = random_packing(200, 2.0, 9);
        pos.push(V3::new(1e3, -1e3, 5e2)); // one particle far away
        radius.push(1e-4);
        pos.push(pos[0]); // a duplicate position
        radius.push(radius[0]);
        let mut grid = CellGrid::default();
        let mut got = Vec::new();
        sphere_pairs(&mut grid, &pos, &radius, 1e-5, &mut got);
        assert_eq!(got, brute_force_pairs(&pos, &radius, 1e-5));
    }
}
