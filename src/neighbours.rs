//! Verlet neighbour lists: for each particle, the indices of every particle of
//! a target set (real particles and ghosts) within the support radius plus a
//! skin, found once by the cell search and reused for several steps.
//!
//! The lists are rebuilt when any particle (or a moving wall) has travelled
//! more than half the skin since the last build, so no pair that comes within
//! the support in between is missed; each pass still tests the current
//! distance. Storage is a fixed stride per particle (the largest count found),
//! filled in parallel without locks.

use crate::grid::{CellGrid, CellIndex};
use crate::physics::points::{HasPos, PointSet};
use rayon::prelude::*;

/// Entry flag: the neighbour is a ghost (index into the ghost set).
pub const GHOST: u32 = 1 << 31;

/// Calls `f(j, point, dx, dz, r²)` for the entries of one kind (all real or
/// all ghost: the flag is masked off) whose point `pts[j]` is within the
/// support of `at` = (x, z) (r² < r2max); dx = x − x_j.
#[inline(always)]
fn within<P: HasPos>(entries: &[u32], pts: &[P], at: [f64; 2], r2max: f64, mut f: impl FnMut(usize, &P, f64, f64, f64)) {
    let [x, z] = at;
    for &e in entries {
        let j = (e & !GHOST) as usize;
        let p = &pts[j];
        let dx = x - p.x();
        let dz = z - p.z();
        let r2 = dx * dx + dz * dz;
        if r2 < r2max {
            f(j, p, dx, dz, r2);
        }
    }
}

#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Neighbours {
    pub stride: usize,
    /// Entries of each particle, and how many of them (the first ones) are real.
    pub count: Vec<u32>,
    pub count_real: Vec<u32>,
    pub entries: Vec<u32>,
    /// Half-pair sweeps: particle i's entries above it (real j > i, then its
    /// ghosts) are its last upper[i + 1] − upper[i] entries, and those are the
    /// slots upper[i].. of a per-pair cache ([`Neighbours::each_upper`]).
    pub upper: Vec<u32>,
}

impl Neighbours {
    /// Lists, for each query point (xs[i], zs[i]), the points of `real` and
    /// `ghost` within `radius` (real ones only if `ghost` is None).
    pub fn build<P: HasPos + Sync, Q: HasPos + Sync>(
        &mut self,
        grid: &CellGrid,
        xs: &[f64],
        zs: &[f64],
        real: &PointSet<P>,
        ghost: Option<&PointSet<Q>>,
        radius: f64,
    ) {
        let n = xs.len();
        let r2 = radius * radius;
        let count_in = |idx: &CellIndex, pos: &dyn Fn(usize) -> (f64, f64), x: f64, z: f64| -> u32 {
            let (cx, cz) = grid.coords_clamped(x, z);
            let mut c = 0;
            for range in idx.ranges(grid, cx, cz) {
                for j in range {
                    let (px, pz) = pos(j);
                    let (dx, dz) = (x - px, z - pz);
                    if dx * dx + dz * dz < r2 {
                        c += 1;
                    }
                }
            }
            c
        };
        let real_pos = |j: usize| (real.pts[j].x(), real.pts[j].z());
        self.count.resize(n, 0);
        self.count.par_iter_mut().enumerate().with_min_len(512).for_each(|(i, c)| {
            let mut k = count_in(&real.idx, &real_pos, xs[i], zs[i]);
            if let Some(g) = ghost {
                let gp = |j: usize| (g.pts[j].x(), g.pts[j].z());
                k += count_in(&g.idx, &gp, xs[i], zs[i]);
            }
            *c = k;
        });
        self.stride = self.count.iter().copied().max().unwrap_or(0) as usize;
        let stride = self.stride;
        self.entries.clear();
        self.entries.resize(n * stride, 0);
        self.count_real.resize(n, 0);
        if stride == 0 {
            self.count_real.iter_mut().for_each(|c| *c = 0);
            self.upper.clear();
            self.upper.resize(n + 1, 0);
            return;
        }
        self.entries.par_chunks_mut(stride).zip(self.count_real.par_iter_mut()).enumerate().with_min_len(256).for_each(|(i, (out, nreal))| {
            let (x, z) = (xs[i], zs[i]);
            let (cx, cz) = grid.coords_clamped(x, z);
            let mut k = 0;
            for range in real.idx.ranges(grid, cx, cz) {
                for j in range {
                    let p = &real.pts[j];
                    let (dx, dz) = (x - p.x(), z - p.z());
                    if dx * dx + dz * dz < r2 {
                        out[k] = j as u32;
                        k += 1;
                    }
                }
            }
            *nreal = k as u32;
            if let Some(g) = ghost {
                for range in g.idx.ranges(grid, cx, cz) {
                    for j in range {
                        let p = &g.pts[j];
                        let (dx, dz) = (x - p.x(), z - p.z());
                        if dx * dx + dz * dz < r2 {
                            out[k] = j as u32 | GHOST;
                            k += 1;
                        }
                    }
                }
            }
        });
        self.index_upper();
    }

    /// Computes [`Neighbours::upper`] from the entries.
    pub fn index_upper(&mut self) {
        let n = self.count.len();
        self.upper.clear();
        self.upper.reserve(n + 1);
        self.upper.push(0);
        let mut total = 0u32;
        for i in 0..n {
            let s = i * self.stride;
            let nr = self.count_real[i] as usize;
            let above = self.entries[s..s + nr].partition_point(|&j| (j as usize) <= i);
            total += self.count[i] - above as u32;
            self.upper.push(total);
        }
    }

    /// The entries of particle i.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        let s = i * self.stride;
        &self.entries[s..s + self.count[i] as usize]
    }

    /// Calls `f(j, is_ghost, point, dx, dz, r²)` for the listed neighbours of i
    /// still within the support (r² < r2max) of `at` = (x, z); dx = x − x_j.
    #[inline(always)]
    pub fn each<P: HasPos>(&self, i: usize, real: &[P], ghost: &[P], at: [f64; 2], r2max: f64, mut f: impl FnMut(usize, bool, &P, f64, f64, f64)) {
        let [x, z] = at;
        // one loop (one call site, so `f` inlines); real entries come first
        let s = i * self.stride;
        let nr = self.count_real[i] as usize;
        for (k, &e) in self.entries[s..s + self.count[i] as usize].iter().enumerate() {
            let is_ghost = k >= nr;
            let j = (e & !GHOST) as usize;
            let p = if is_ghost { &ghost[j] } else { &real[j] };
            let dx = x - p.x();
            let dz = z - p.z();
            let r2 = dx * dx + dz * dz;
            if r2 < r2max {
                f(j, is_ghost, p, dx, dz, r2);
            }
        }
    }

    /// As [`each`](Self::each), over the real neighbours only.
    #[inline(always)]
    pub fn each_real<P: HasPos>(&self, i: usize, real: &[P], at: [f64; 2], r2max: f64, f: impl FnMut(usize, &P, f64, f64, f64)) {
        let s = i * self.stride;
        within(&self.entries[s..s + self.count_real[i] as usize], real, at, r2max, f);
    }

    /// For half-pair sweeps ([`crate::half_pairs`]): calls `f(slot, j,
    /// is_ghost, point, dx, dz, r²)` for the real neighbours j > i within the
    /// support of `at` = (x, z) (so each real pair once over all i), then for the ghosts; `slot`
    /// numbers these upper entries over all particles (for a per-pair cache,
    /// [`Neighbours::upper`]). Real entries are in ascending order (the cell
    /// rows are listed in order).
    #[inline(always)]
    pub fn each_upper<P: HasPos>(&self, i: usize, real: &[P], ghost: &[P], at: [f64; 2], r2max: f64, mut f: impl FnMut(usize, usize, bool, &P, f64, f64, f64)) {
        let [x, z] = at;
        self.each_upper_slot(i, real, ghost, |slot, j, is_ghost, p| {
            let (dx, dz) = (x - p.x(), z - p.z());
            let r2 = dx * dx + dz * dz;
            if r2 < r2max {
                f(slot, j, is_ghost, p, dx, dz, r2);
            }
        });
    }

    /// Particle i's upper entries, as [`Neighbours::each_upper`] numbers them:
    /// (the slot of the first, the entries, how many of them are real). The
    /// real ones (j > i) come first, then the ghosts, flagged [`GHOST`].
    #[inline(always)]
    pub fn upper_entries(&self, i: usize) -> (usize, &[u32], usize) {
        let s = i * self.stride;
        let (nr, n) = (self.count_real[i] as usize, self.count[i] as usize);
        let slot0 = self.upper[i] as usize;
        let above = n - (self.upper[i + 1] as usize - slot0);
        (slot0, &self.entries[s + above..s + n], nr - above)
    }

    /// The upper entries of i with their slots, as [`Neighbours::each_upper`],
    /// without the distance test: `f(slot, j, is_ghost, point)`.
    #[inline(always)]
    pub fn each_upper_slot<P: HasPos>(&self, i: usize, real: &[P], ghost: &[P], mut f: impl FnMut(usize, usize, bool, &P)) {
        let (slot0, upper, nreal) = self.upper_entries(i);
        // one loop (one call site, so `f` inlines), as in `each`
        for (k, &e) in upper.iter().enumerate() {
            let is_ghost = k >= nreal;
            let j = (e & !GHOST) as usize;
            f(slot0 + k, j, is_ghost, if is_ghost { &ghost[j] } else { &real[j] });
        }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        (self.entries.capacity() + self.count.capacity() + self.count_real.capacity() + self.upper.capacity()) * 4
    }
}
