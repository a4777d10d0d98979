//! Uniform cell grid for the neighbour search.
//!
//! Cells are at least one support radius (2h) wide, so every neighbour of a
//! particle lies in the 3 × 3 block of cells around it. Particle arrays are kept
//! in cell order (a stable counting sort each step), so each row of the 3 × 3 block
//! is one contiguous index range and the inner loops read memory sequentially.

use rayon::prelude::*;
use std::ops::Range;

/// Geometry of the cell grid: fixed for a simulation (it covers the domain plus a
/// margin of one support radius for ghost particles).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CellGrid {
    pub x0_m: f64,
    pub z0_m: f64,
    pub cell_m: f64,
    inv_cell: f64,
    pub nx: usize,
    pub nz: usize,
}

impl CellGrid {
    /// A grid covering [x_min, x_max] × [z_min, z_max] with cells of at least `min_cell_m`.
    pub fn new(x_min: f64, x_max: f64, z_min: f64, z_max: f64, min_cell_m: f64) -> Self {
        let nx = (((x_max - x_min) / min_cell_m).floor() as usize).max(1);
        let nz = (((z_max - z_min) / min_cell_m).floor() as usize).max(1);
        // Stretch cells so the grid spans the box exactly; each stays ≥ min_cell_m.
        let cell = ((x_max - x_min) / nx as f64).min((z_max - z_min) / nz as f64).max(min_cell_m);
        let nx = ((x_max - x_min) / cell).ceil().max(1.0) as usize;
        let nz = ((z_max - z_min) / cell).ceil().max(1.0) as usize;
        Self { x0_m: x_min, z0_m: z_min, cell_m: cell, inv_cell: 1.0 / cell, nx, nz }
    }

    pub fn cell_count(&self) -> usize {
        self.nx * self.nz
    }

    /// Cell coordinates of a point, or None outside the grid (or non-finite).
    #[inline(always)]
    pub fn coords(&self, x: f64, z: f64) -> Option<(usize, usize)> {
        let fx = (x - self.x0_m) * self.inv_cell;
        let fz = (z - self.z0_m) * self.inv_cell;
        // Written so NaN fails the test.
        if !(fx >= 0.0 && fz >= 0.0 && fx < self.nx as f64 && fz < self.nz as f64) {
            return None;
        }
        Some((fx as usize, fz as usize))
    }

    /// Clamped cell coordinates (for points known to be near the grid).
    #[inline(always)]
    pub fn coords_clamped(&self, x: f64, z: f64) -> (usize, usize) {
        let fx = ((x - self.x0_m) * self.inv_cell).max(0.0) as usize;
        let fz = ((z - self.z0_m) * self.inv_cell).max(0.0) as usize;
        (fx.min(self.nx - 1), fz.min(self.nz - 1))
    }
}

/// Cell-sorted index of one particle set: `start[c]..start[c + 1]` are the
/// particles of cell c after [`CellIndex::sort`] has reordered the arrays.
#[derive(Clone, Debug, Default)]
pub struct CellIndex {
    pub start: Vec<u32>,
    keys: Vec<u32>,
    pub perm: Vec<u32>,
    count: Vec<u32>,
    identity: bool,
}

/// A point outside the grid met while sorting (its index and coordinates).
#[derive(Clone, Copy, Debug)]
pub struct OutsideGrid {
    pub index: usize,
    pub x: f64,
    pub z: f64,
}

impl CellIndex {
    /// Computes the cell order of the points (xs, zs). Afterwards `perm[k]` is the
    /// old index of the particle that goes to place k; call [`CellIndex::permute`]
    /// on every per-particle array (or nothing, if [`CellIndex::is_identity`]).
    pub fn sort(&mut self, grid: &CellGrid, xs: &[f64], zs: &[f64]) -> Result<(), OutsideGrid> {
        let n = xs.len();
        let nc = grid.cell_count();
        self.keys.resize(n, 0);
        let bad = self
            .keys
            .par_iter_mut()
            .enumerate()
            .with_min_len(1024)
            .map(|(i, k)| match grid.coords(xs[i], zs[i]) {
                Some((cx, cz)) => {
                    *k = (cz * grid.nx + cx) as u32;
                    usize::MAX
                }
                None => i,
            })
            .min()
            .unwrap_or(usize::MAX);
        if bad != usize::MAX {
            return Err(OutsideGrid { index: bad, x: xs[bad], z: zs[bad] });
        }
        self.count.clear();
        self.count.resize(nc + 1, 0);
        for &k in &self.keys {
            self.count[k as usize + 1] += 1;
        }
        for c in 0..nc {
            self.count[c + 1] += self.count[c];
        }
        self.start.clear();
        self.start.extend_from_slice(&self.count);
        self.perm.resize(n, 0);
        let mut identity = true;
        for (i, &k) in self.keys.iter().enumerate() {
            let slot = &mut self.count[k as usize];
            self.perm[*slot as usize] = i as u32;
            identity &= *slot as usize == i;
            *slot += 1;
        }
        self.identity = identity;
        Ok(())
    }

    /// An index that keeps the particles `keep` (ascending), dropping the
    /// others, for [`CellIndex::permute`] (cell starts are not set: a sort
    /// must follow).
    pub fn selection(keep: Vec<u32>) -> Self {
        Self { perm: keep, identity: false, ..Default::default() }
    }

    /// True when the last sort left every particle in place.
    pub fn is_identity(&self) -> bool {
        self.identity
    }

    /// Reorders one per-particle array by the last sort, using `scratch` as buffer.
    pub fn permute<T: Copy + Send + Sync>(&self, v: &mut Vec<T>, scratch: &mut Vec<T>) {
        if self.identity {
            return;
        }
        debug_assert!(self.perm.iter().all(|&p| (p as usize) < v.len()));
        scratch.clear();
        scratch.reserve(v.len());
        let src = &v[..];
        scratch.par_extend(self.perm.par_iter().with_min_len(2048).map(|&p| src[p as usize]));
        std::mem::swap(v, scratch);
    }

    /// Sets up an empty index (no particles) for a grid.
    pub fn empty(grid: &CellGrid) -> Self {
        Self { start: vec![0; grid.cell_count() + 1], identity: true, ..Default::default() }
    }

    /// The three contiguous index ranges (rows cz−1, cz, cz+1 of columns cx−1..=cx+1)
    /// that hold every candidate neighbour of a point in cell (cx, cz).
    #[inline(always)]
    pub fn ranges(&self, grid: &CellGrid, cx: usize, cz: usize) -> [Range<usize>; 3] {
        let x_lo = cx.saturating_sub(1);
        let x_hi = (cx + 1).min(grid.nx - 1);
        let row = |r: isize| -> Range<usize> {
            if r < 0 || r as usize >= grid.nz {
                return 0..0;
            }
            let base = r as usize * grid.nx;
            self.start[base + x_lo] as usize..self.start[base + x_hi + 1] as usize
        };
        let cz = cz as isize;
        [row(cz - 1), row(cz), row(cz + 1)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cell search finds exactly the neighbours an O(N²) search finds.
    #[test]
    fn matches_naive_search() {
        let grid = CellGrid::new(0.0, 1.0, 0.0, 0.7, 0.1);
        assert!(grid.cell_m >= 0.1);
        let mut s = 12345u64;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 600;
        let mut xs: Vec<f64> = (0..n).map(|_| rnd()).collect();
        let mut zs: Vec<f64> = (0..n).map(|_| 0.7 * rnd()).collect();
        let mut ids: Vec<u32> = (0..n as u32).collect();
        let (x_orig, z_orig) = (xs.clone(), zs.clone());
        let mut idx = CellIndex::default();
        idx.sort(&grid, &xs, &zs).unwrap();
        let mut sf = Vec::new();
        let mut su = Vec::new();
        idx.permute(&mut xs, &mut sf);
        idx.permute(&mut zs, &mut sf);
        idx.permute(&mut ids, &mut su);
        let r2 = 0.1 * 0.1;
        for i in 0..n {
            let (cx, cz) = grid.coords(xs[i], zs[i]).unwrap();
            let mut found: Vec<u32> = Vec::new();
            for rg in idx.ranges(&grid, cx, cz) {
                for j in rg {
                    let (dx, dz) = (xs[i] - xs[j], zs[i] - zs[j]);
                    if dx * dx + dz * dz < r2 {
                        found.push(ids[j]);
                    }
                }
            }
            found.sort();
            let oi = ids[i] as usize;
            let naive: Vec<u32> = (0..n)
                .filter(|&j| {
                    let (dx, dz) = (x_orig[oi] - x_orig[j], z_orig[oi] - z_orig[j]);
                    dx * dx + dz * dz < r2
                })
                .map(|j| j as u32)
                .collect();
            assert_eq!(found, naive, "particle {oi}");
        }
        // A second sort of sorted data is the identity.
        idx.sort(&grid, &xs, &zs).unwrap();
        assert!(idx.is_identity());
    }

    #[test]
    fn outside_points_are_reported() {
        let grid = CellGrid::new(0.0, 1.0, 0.0, 1.0, 0.25);
        let mut idx = CellIndex::default();
        let e = idx.sort(&grid, &[0.5, 1.5], &[0.5, 0.5]).unwrap_err();
        assert_eq!(e.index, 1);
        assert!(idx.sort(&grid, &[0.5, f64::NAN], &[0.5, 0.5]).is_err());
    }
}
