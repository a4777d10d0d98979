//! Half-pair sweeps: each real pair (a, b) of a symmetric pair term is
//! evaluated once, at the lower index a, and its two shares are added to a
//! and to b. That halves the square roots, divisions and most of the flops
//! of a pass over the full lists.
//!
//! Why it is race-free without locks or per-thread copies: particles are in
//! cell order and a list entry b > a lies in a's cell row or the row above
//! (the lists reach one cell in each direction). So the pairs of the
//! particles of row r write only into rows r and r + 1. The rows are swept in
//! two phases, even rows in parallel and then odd rows in parallel; in a phase
//! the rows r, r + 2, r + 4 … own the disjoint slices rows [r, r + 2), which
//! the recursion splits off safely. The order of every addition is fixed by
//! the rows, not by the thread count, so results are bitwise the same on any
//! number of threads.

use std::ops::Range;

/// Per-particle accumulators a sweep can split at a particle index: a slice,
/// or a pair of splittable things (nest pairs for more arrays).
pub trait Split: Send + Sized {
    fn split_at(self, i: usize) -> (Self, Self);
}

impl<T: Send> Split for &mut [T] {
    #[inline]
    fn split_at(self, i: usize) -> (Self, Self) {
        self.split_at_mut(i)
    }
}

impl<S: Split> Split for Option<S> {
    #[inline]
    fn split_at(self, i: usize) -> (Self, Self) {
        match self {
            Some(s) => {
                let (a, b) = s.split_at(i);
                (Some(a), Some(b))
            }
            None => (None, None),
        }
    }
}

impl<A: Split, B: Split> Split for (A, B) {
    #[inline]
    fn split_at(self, i: usize) -> (Self, Self) {
        let (a0, a1) = self.0.split_at(i);
        let (b0, b1) = self.1.split_at(i);
        ((a0, b0), (a1, b1))
    }
}

/// Cell rows of a cell-ordered particle set: `starts` is its `CellIndex::start`
/// (cell c holds particles start[c]..start[c + 1]), `nx` cells per row.
#[derive(Clone, Copy)]
pub struct Rows<'a> {
    pub starts: &'a [u32],
    pub nx: usize,
}

impl Rows<'_> {
    fn count(&self) -> usize {
        (self.starts.len() - 1) / self.nx
    }

    /// First particle of row r (the end of the set for r ≥ rows).
    fn begin(&self, r: usize) -> usize {
        self.starts[(r * self.nx).min(self.starts.len() - 1)] as usize
    }
}

/// Runs `f(particles of one row, base, acc)` for the cell rows of one
/// parity (0: rows 0, 2, 4, …; 1: rows 1, 3, …), where `acc` holds the
/// accumulators of particles base.. and covers at least that row and the
/// next. `f` may write the accumulators of its row's particles and of their
/// upper neighbours b > a only. A sweep is parity 0, then parity 1.
pub fn sweep_phase<S: Split, F>(rows: Rows, parity: usize, acc: S, f: &F)
where
    F: Fn(Range<usize>, usize, &mut S) + Sync,
{
    let n = rows.count();
    if n > parity {
        phase(rows, parity, (n - parity).div_ceil(2), acc, 0, f);
    }
}

/// Fewer particles than this under one task are swept sequentially.
const MIN_TASK: usize = 512;

/// Rows first, first + 2, … (count of them), `acc` starting at particle `base`.
fn phase<S: Split, F>(rows: Rows, first: usize, count: usize, acc: S, base: usize, f: &F)
where
    F: Fn(Range<usize>, usize, &mut S) + Sync,
{
    let last = first + 2 * (count - 1);
    if count == 1 || rows.begin(last + 1) - rows.begin(first) < MIN_TASK {
        let mut acc = acc;
        for k in 0..count {
            let r = first + 2 * k;
            f(rows.begin(r)..rows.begin(r + 1), base, &mut acc);
        }
        return;
    }
    // split where half the particles are (rows differ: free surfaces, empty rows)
    let target = (rows.begin(first) + rows.begin(last + 1)) / 2;
    let (mut lo, mut hi) = (1, count - 1);
    while lo < hi {
        let k = (lo + hi) / 2;
        if rows.begin(first + 2 * k) < target {
            lo = k + 1;
        } else {
            hi = k;
        }
    }
    let half = lo;
    let mid = first + 2 * half;
    let split = rows.begin(mid);
    let (lo, hi) = acc.split_at(split - base);
    rayon::join(|| phase(rows, first, half, lo, base, f), || phase(rows, mid, count - half, hi, split, f));
}

/// A per-pair cache that splits with the particles: particle i owns slots
/// upper[i]..upper[i + 1] ([`crate::neighbours::Neighbours::upper`]).
pub struct Slots<'a, T> {
    pub upper: &'a [u32],
    /// First particle whose slots `data` starts with.
    pub first: usize,
    pub data: &'a mut [T],
}

impl<T: Send> Split for Slots<'_, T> {
    #[inline]
    fn split_at(self, i: usize) -> (Self, Self) {
        let at = self.first + i;
        let cut = (self.upper[at] - self.upper[self.first]) as usize;
        let (lo, hi) = self.data.split_at_mut(cut);
        (Slots { upper: self.upper, first: self.first, data: lo }, Slots { upper: self.upper, first: at, data: hi })
    }
}

impl<T> Slots<'_, T> {
    /// The cache entry of a global slot number.
    #[inline(always)]
    pub fn at(&mut self, slot: usize) -> &mut T {
        &mut self.data[slot - self.upper[self.first] as usize]
    }

    /// The `len` cache entries from global slot `slot` on (one particle's).
    #[inline(always)]
    pub fn run(&mut self, slot: usize, len: usize) -> &mut [T] {
        let at = slot - self.upper[self.first] as usize;
        &mut self.data[at..at + len]
    }
}
