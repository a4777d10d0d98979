//! Diffusion of the undrained excess pore pressure's particle-scale noise
//! (`soil.undrained_diffusion`, method.md §3.4).
//!
//! Each undrained soil particle integrates its own volumetric strain rate into
//! p_e with the stiff Kf/n, so a particle-scale velocity mode the kernel
//! gradient barely sees leaves a particle-scale p_e that nothing evens out
//! (in the clay spudcan 184 kPa between rim particles 0.28 m apart, relaxed by
//! a slip once the spudcan stops). The term is δ-SPH's linear form on p_e:
//!
//! dp_e,i/dt = δ h Σ_j c̄_ij A_j 2 ψ_ij (−F_ij) r²/(r² + η²),
//! ψ_ij = p_e,j − p_e,i − ½ (∇p_e,i + ∇p_e,j)·(x_j − x_i),
//!
//! ∇p_e the renormalised gradient, F the kernel's grad factor, c̄ the pair's
//! mean undrained P-wave speed √(c² + Kf/(n ρ_sat)). ψ vanishes for a linear
//! field, so a smooth p_e is touched only at fourth order, while a mode at the
//! particle scale decays at a rate of order δ c̄ / h. Pairs exchange equal and
//! opposite shares A_i A_j (·): Σ A p_e is kept (plane measure).

use super::points::{Ctx, PointSet, SoilPoint};
use super::walls::Mirror;
use crate::half_pairs::{sweep_phase, Rows};
use crate::neighbours::{Neighbours, GHOST};
use rayon::prelude::*;
use std::ops::Range;

/// η² / h² of the pair weight r²/(r² + η²).
const ETA2: f64 = 0.01;

/// The largest decay of any mode between two runs of [`diffuse`] [-]. At
/// 1 % (133 steps in the clay) each run was a jolt the yielding clay felt: under
/// load control it crept at 3.5 mm/s after 88 s, and the pull-out's suction
/// stopped 5.7 kPa short of cavitation; at 0.1 % both are as at every step.
const MAX_DECAY: f64 = 0.001;

/// Steps between two runs of [`diffuse`], each over the time since the last:
/// the most after which no mode has decayed by more than 0.1 %, so running it
/// less often changes p_e by a small part of what it removes. Per step a mode
/// decays by at most 2 δ h c̄ Δt Σ_j A_j 2 (−F_ij) r²/(r² + η²) (Gershgorin,
/// the odd-even mode's bound), with c̄ Δt ≤ C h (the CFL step of undrained
/// soil is C h over the largest c̄) and the sum over the lattice of Δd. At the
/// clay's δ = 3e-5, C = 0.3 and h = 1.2 Δd that is 7.5e-5 per step: 13 steps.
pub fn steps_between(delta: f64, cfl: f64, k: &crate::kernel::Wendland2D, dd: f64) -> u64 {
    let eta2 = ETA2 * k.h * k.h;
    let sum = k.lattice_sum(dd, |r| if r > 0.0 { dd * dd * 2.0 * (-k.grad_factor(r)) * r * r / (r * r + eta2) } else { 0.0 });
    let per_step = 2.0 * delta * cfl * k.h * k.h * sum;
    let n = (MAX_DECAY / per_step).floor();
    // δ = 0 (off) or a decay above 0.1 % per step: every step
    if n.is_finite() && n >= 1.0 {
        n.min(u32::MAX as f64) as u64
    } else {
        1
    }
}

/// Scratch of [`diffuse`]: per particle the gradient, the undrained speed
/// and the rate; per ghost its speed and its mirrored gradient (computed once
/// per point rather than once per pair).
#[derive(Default)]
pub struct DiffusionWork {
    grad: Vec<[f64; 2]>,
    speed: Vec<f64>,
    rate: Vec<f64>,
    ghost_grad: Vec<[f64; 2]>,
    ghost_speed: Vec<f64>,
}

impl DiffusionWork {
    pub fn bytes(&self) -> usize {
        (self.grad.capacity() + self.ghost_grad.capacity()) * 16
            + (self.speed.capacity() + self.rate.capacity() + self.ghost_speed.capacity()) * 8
    }
}

/// The undrained P-wave speed of a soil point [m/s] for pore fluid modulus Kf.
#[inline(always)]
fn undrained_speed(p: &SoilPoint, kf: f64) -> f64 {
    (p.c * p.c + kf / (p.n * p.rho * p.sat)).sqrt()
}

/// Advances p_e over Δt by the diffusion of coefficient δ. `kf` is the pore
/// fluid's bulk modulus [Pa]; `lists` the soil–soil list with the pair
/// distances of these positions (negative: beyond the support). Soil ghosts
/// carry their source's p_e (no flux through walls and the axis).
#[allow(clippy::too_many_arguments)]
pub fn diffuse(
    ctx: &Ctx,
    soil: &PointSet<SoilPoint>,
    ghost: &PointSet<SoilPoint>,
    (ss, pairs): (&Neighbours, &[f64]),
    mirrors: &[Mirror],
    pe: &mut [f64],
    (kf, delta, dt): (f64, f64, f64),
    work: &mut DiffusionWork,
) {
    let k = ctx.kernel;
    let eta2 = ETA2 * k.h * k.h;
    let rows = Rows {
        starts: &soil.idx.start,
        nx: ctx.grid.nx,
    };
    let n = soil.pts.len();
    let DiffusionWork {
        grad,
        speed,
        rate,
        ghost_grad,
        ghost_speed,
    } = work;
    speed.clear();
    speed.par_extend(soil.pts.par_iter().map(|p| undrained_speed(p, kf)));
    ghost_speed.clear();
    ghost_speed.extend(ghost.pts.iter().map(|g| undrained_speed(g, kf)));
    grad.clear();
    grad.resize(n, [0.0; 2]);
    {
        let pe = &*pe;
        // Σ_j A_j (p_j − p_i) ∇_i W: the same vector (p_j − p_i) F x_ij for both
        let one = |range: Range<usize>, base: usize, acc: &mut &mut [[f64; 2]]| {
            for i in range {
                let pi = &soil.pts[i];
                let mut own = [0.0; 2];
                let (slot0, upper, nreal) = ss.upper_entries(i);
                for (idx, (&e, &r)) in upper.iter().zip(&pairs[slot0..]).enumerate() {
                    if r < 0.0 {
                        continue;
                    }
                    let is_ghost = idx >= nreal;
                    let j = (e & !GHOST) as usize;
                    let pj = if is_ghost {
                        &ghost.pts[j]
                    } else {
                        &soil.pts[j]
                    };
                    let pj_e = if is_ghost { pe[pj.src as usize] } else { pe[j] };
                    let d = (pj_e - pe[i]) * k.grad_factor(r);
                    let t = [d * (pi.x - pj.x), d * (pi.z - pj.z)];
                    own[0] += pj.area * t[0];
                    own[1] += pj.area * t[1];
                    if !is_ghost {
                        let o = &mut acc[j - base];
                        o[0] += pi.area * t[0];
                        o[1] += pi.area * t[1];
                    }
                }
                let o = &mut acc[i - base];
                o[0] += own[0];
                o[1] += own[1];
            }
        };
        for parity in 0..2 {
            sweep_phase(rows, parity, &mut grad[..], &one);
        }
    }
    soil.pts
        .par_iter()
        .zip(grad.par_iter_mut())
        .with_min_len(1024)
        .for_each(|(p, g)| {
            *g = [p.m11 * g[0] + p.m12 * g[1], p.m12 * g[0] + p.m22 * g[1]];
        });
    ghost_grad.clear();
    ghost_grad.extend(ghost.pts.iter().map(|g| {
        let s = grad[g.src as usize];
        if g.mirror == u32::MAX {
            return s;
        }
        let (x, z) = mirrors[g.mirror as usize].q.apply(s[0], s[1]);
        [x, z]
    }));
    rate.clear();
    rate.resize(n, 0.0);
    {
        let (pe, grad, speed) = (&*pe, &*grad, &*speed);
        let (ghost_grad, ghost_speed) = (&*ghost_grad, &*ghost_speed);
        let one = |range: Range<usize>, base: usize, acc: &mut &mut [f64]| {
            for i in range {
                let pi = &soil.pts[i];
                let ci = speed[i];
                let gi = grad[i];
                let mut own = 0.0;
                let (slot0, upper, nreal) = ss.upper_entries(i);
                for (idx, (&e, &r)) in upper.iter().zip(&pairs[slot0..]).enumerate() {
                    if r < 0.0 {
                        continue;
                    }
                    let is_ghost = idx >= nreal;
                    let j = (e & !GHOST) as usize;
                    let pj = if is_ghost {
                        &ghost.pts[j]
                    } else {
                        &soil.pts[j]
                    };
                    let (pj_e, gj, cj) = if is_ghost {
                        (pe[pj.src as usize], ghost_grad[j], ghost_speed[j])
                    } else {
                        (pe[j], grad[j], speed[j])
                    };
                    let (dx, dz) = (pi.x - pj.x, pi.z - pj.z);
                    // dx = x_i − x_j, so −½ ḡ·(x_j − x_i) = +½ ḡ·(dx, dz)
                    let psi = pj_e - pe[i] + 0.5 * ((gi[0] + gj[0]) * dx + (gi[1] + gj[1]) * dz);
                    let r2 = r * r;
                    let s = 0.5 * (ci + cj) * 2.0 * psi * (-k.grad_factor(r)) * r2 / (r2 + eta2);
                    own += pj.area * s;
                    if !is_ghost {
                        acc[j - base] -= pi.area * s;
                    }
                }
                acc[i - base] += own;
            }
        };
        for parity in 0..2 {
            sweep_phase(rows, parity, &mut rate[..], &one);
        }
    }
    let c = dt * delta * k.h;
    pe.par_iter_mut()
        .zip(rate.par_iter())
        .with_min_len(1024)
        .for_each(|(p, r)| *p += c * r);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::CellGrid;
    use crate::kernel::Wendland2D;

    const DD: f64 = 0.1;
    const N: usize = 32;

    /// An N × N lattice of spacing DD (no ghosts) with its lists, pair
    /// distances and gradient corrections.
    struct Patch {
        grid: CellGrid,
        soil: PointSet<SoilPoint>,
        ghost: PointSet<SoilPoint>,
        ss: Neighbours,
        pairs: Vec<f64>,
    }

    fn patch() -> Patch {
        let kernel = Wendland2D::new(1.2 * DD);
        let reach = 2.0 * kernel.h;
        let side = N as f64 * DD;
        let grid = CellGrid::new(-reach, side + reach, -reach, side + reach, reach);
        let mut soil = PointSet::empty(&grid);
        for i in 0..N {
            for j in 0..N {
                let (x, z) = ((i as f64 + 0.5) * DD, (j as f64 + 0.5) * DD);
                soil.pts.push(SoilPoint {
                    x,
                    z,
                    area: DD * DD,
                    c: 100.0,
                    n: 0.5,
                    rho: 1000.0,
                    sat: 1.0,
                    m11: 1.0,
                    m22: 1.0,
                    ..Default::default()
                });
            }
        }
        soil.sort(&grid, &mut Vec::new(), &mut Vec::new(), &mut Vec::new())
            .unwrap();
        let ghost = PointSet::empty(&grid);
        let (xs, zs): (Vec<f64>, Vec<f64>) = soil.pts.iter().map(|p| (p.x, p.z)).unzip();
        let mut ss = Neighbours::default();
        ss.build(&grid, &xs, &zs, &soil, Some(&ghost), reach);
        let mut pairs = Vec::new();
        for i in 0..soil.pts.len() {
            let (_, upper, _) = ss.upper_entries(i);
            for &e in upper {
                let p = &soil.pts[(e & !GHOST) as usize];
                let r = (soil.pts[i].x - p.x).hypot(soil.pts[i].z - p.z);
                pairs.push(if r < reach { r } else { -1.0 });
            }
        }
        let ms: Vec<[f64; 3]> = (0..soil.pts.len())
            .map(|i| {
                let pi = soil.pts[i];
                let mut l = [0.0; 3];
                ss.each(
                    i,
                    &soil.pts,
                    &ghost.pts,
                    [pi.x, pi.z],
                    kernel.support_sq,
                    |_, _, pj, dx, dz, r2| {
                        let f = -pj.area * kernel.grad_factor(r2.sqrt());
                        l = [l[0] + f * dx * dx, l[1] + f * dx * dz, l[2] + f * dz * dz];
                    },
                );
                super::super::gradient_correction::correction_from(l.into()).array()
            })
            .collect();
        for (p, m) in soil.pts.iter_mut().zip(ms) {
            [p.m11, p.m12, p.m22] = m;
        }
        Patch {
            grid,
            soil,
            ghost,
            ss,
            pairs,
        }
    }

    /// p_e after one step of Δt with δ = 0.1 from the field `f(x, z)`.
    fn step(p: &Patch, f: impl Fn(f64, f64) -> f64, dt: f64) -> (Vec<f64>, Vec<f64>) {
        step_with(p, f, dt, 0.1)
    }

    /// p_e after one run of Δt with δ `delta` from the field `f(x, z)`.
    fn step_with(p: &Patch, f: impl Fn(f64, f64) -> f64, dt: f64, delta: f64) -> (Vec<f64>, Vec<f64>) {
        let ctx = Ctx {
            kernel: Wendland2D::new(1.2 * DD),
            grid: &p.grid,
            axisymmetric: false,
            gravity: 9.81,
            spacing: DD,
        };
        let before: Vec<f64> = p.soil.pts.iter().map(|q| f(q.x, q.z)).collect();
        let mut pe = before.clone();
        diffuse(
            &ctx,
            &p.soil,
            &p.ghost,
            (&p.ss, &p.pairs),
            &[],
            &mut pe,
            (0.0, delta, dt),
            &mut DiffusionWork::default(),
        );
        (before, pe)
    }

    /// Points at least `d` from every edge of the patch.
    fn interior(p: &Patch, d: f64) -> impl Iterator<Item = usize> + '_ {
        let side = N as f64 * DD;
        (0..p.soil.pts.len()).filter(move |&i| {
            let q = &p.soil.pts[i];
            q.x.min(side - q.x).min(q.z).min(side - q.z) > d
        })
    }

    #[test]
    fn leaves_a_linear_field_alone_and_keeps_the_area_sum() {
        let p = patch();
        let (before, after) = step(&p, |x, z| 5.0e4 + 3.0e4 * x - 2.0e4 * z, 1.0e-4);
        // where the neighbours' gradients are exact (full supports)
        let mut n = 0;
        for i in interior(&p, 4.0 * 1.2 * DD) {
            assert!(
                (after[i] - before[i]).abs() < 1e-9 * before[i],
                "point {i}: {} → {}",
                before[i],
                after[i]
            );
            n += 1;
        }
        assert!(n > 100);
        // any field: pairs exchange equal and opposite shares
        let (before, after) = step(
            &p,
            |x, z| (17.0 * x).sin() * (11.0 * z + x * x).cos() * 1e5,
            1.0e-4,
        );
        let (s0, s1): (f64, f64) = (before.iter().sum(), after.iter().sum());
        let moved: f64 = before.iter().zip(&after).map(|(a, b)| (a - b).abs()).sum();
        assert!(moved > 1.0, "the field changed ({moved:.3e})");
        assert!(
            (s1 - s0).abs() < 1e-12 * before.iter().map(|v| v.abs()).sum::<f64>(),
            "Σ A p_e {s0} → {s1}"
        );
    }

    /// The clay's δ = 3e-5 at C = 0.3, h = 1.2 Δd runs every 13 steps (the
    /// bound 2 δ C h² Σ = 7.51e-5 per step); 0.1 % or more per step, or δ = 0,
    /// every step. The odd-even mode's measured decay over those 13 CFL steps
    /// (c̄ Δt = C h) stays within the 0.1 %.
    #[test]
    fn steps_between_bounds_the_decay_per_run() {
        let k = Wendland2D::new(1.2 * 0.5);
        assert_eq!(steps_between(3.0e-5, 0.3, &k, 0.5), 13);
        assert_eq!(steps_between(0.0, 0.3, &k, 0.5), 1);
        assert_eq!(steps_between(3.0e-3, 0.3, &k, 0.5), 1);
        // the patch's c_u = √(c² + Kf/(n ρ sat)) with Kf = 0: 100 m/s
        let p = patch();
        let (delta, cfl) = (3.0e-5, 0.3);
        let every = steps_between(delta, cfl, &Wendland2D::new(1.2 * DD), DD) as f64;
        let dt = cfl * 1.2 * DD / 100.0;
        let (before, after) = step_with(&p, |x, z| if ((x / DD) as i64 + (z / DD) as i64) % 2 == 0 { 1.0 } else { -1.0 }, every * dt, delta);
        let decay = interior(&p, 4.0 * 1.2 * DD).map(|i| 1.0 - after[i] / before[i]).fold(0.0, f64::max);
        assert!(decay > 0.5 * MAX_DECAY && decay <= MAX_DECAY, "odd-even mode: {decay:.4e} over {every} steps");
    }

    /// Decay per step of a mode of wavelength λ along x in the interior:
    /// particle-scale noise decays fast, a smooth field only at fourth order
    /// (halving the wavenumber divides the rate by about 16).
    #[test]
    fn damps_the_particle_scale_and_spares_smooth_fields() {
        let p = patch();
        let dt = 1.0e-4;
        let rate = |lambda: f64| {
            let k = 2.0 * std::f64::consts::PI / lambda;
            let (before, after) = step(&p, |x, _| (k * (x - 0.5 * DD)).cos(), dt);
            // at the crests: relative loss per second
            let (mut s, mut n) = (0.0, 0);
            for i in interior(&p, 4.0 * 1.2 * DD) {
                if before[i].abs() > 0.99 {
                    s += (before[i] - after[i]) / (before[i] * dt);
                    n += 1;
                }
            }
            s / n as f64
        };
        let (r2, r8, r16) = (rate(2.0 * DD), rate(8.0 * DD), rate(16.0 * DD));
        eprintln!("decay rates: {r2:.4e} {r8:.4e} {r16:.4e} per s");
        // δ c_u / h = 0.1 × 100 / 0.12 = 83 s⁻¹
        assert!(r2 > 50.0, "odd-even mode: {r2:.3} per s");
        assert!(
            r8 > 0.0 && r8 < 0.1 * r2,
            "λ = 8 Δd: {r8:.3e} per s against {r2:.3} for the odd-even mode"
        );
        let order = (r8 / r16).log2();
        assert!(
            (order - 4.0).abs() < 0.5,
            "λ 8 Δd → 16 Δd: rate {r8:.3e} → {r16:.3e}, order {order:.2}"
        );
    }
}
