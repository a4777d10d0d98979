//! Rates of the soil phase (method.md §2, Eqs. 29, 33, 41, 42; §6 planar form).
//!
//! [`soil_forces`] (stress at t_n): momentum in volume form,
//! (1/η_i) Σ_j A_j (T_i + T_j)·∇W − Σ_j m_j Π/w̄ ∇W − σ'_θθ/(ρ r) e_r + g with
//! T = w σ' and η = w ρ (the m/η² form is poor near the axis, where η ∝ r), and the
//! pore-pressure force ≈ −(1 − n)∇p̃ as the opposite of the water's coupling pairs
//! (`water_rates::coupling`). The difference form (p̄_i and p̄_a the water
//! pressure interpolated at i and at a) matters: with p̄_a alone a uniform pressure pushes
//! each soil particle off the water particle it sits on (the Shepard sum peaks
//! there) and the lattices separate where the pore pressure is high. The water
//! loop also sums the pair drag coefficients.
//!
//! [`soil_strain_rates`] (velocities at t_{n+½}): velocity gradient
//! L = Σ_j A_j (v_j − v_i) ⊗ ∇W (strain and spin rates, Eqs. 41–42), hoop rate
//! v_r/r in r–z, porosity rate (1 − n) ∇·v (Eq. 29), and the Drucker–Prager
//! stress rate.

use super::artificial_viscosity::monaghan;
use super::darcy_drag::pair_coefficient;
use super::water_rates::coupling;
use super::drucker_prager::DruckerPrager;
use super::points::{corrected_own, corrected_pair, Ctx, PhasePoints, PointSet, SoilParams, SoilPoint, WaterPoint};
use crate::half_pairs::{sweep_phase, Rows, Slots};
use crate::neighbours::GHOST;
use crate::neighbours::Neighbours;
use std::ops::Range;
use crate::tensor::Sym3;
use rayon::prelude::*;

/// Inputs of [`soil_forces`]: the soil's points and ghosts with its list,
/// the out-of-plane stress, the undrained soil's excess pore pressure (empty
/// otherwise), and the water's (points, ghosts, soil→water list) when the
/// scene has water particles.
#[derive(Clone, Copy)]
pub struct SoilForcesIn<'a> {
    pub ctx: &'a Ctx<'a>,
    pub sp: &'a SoilParams,
    pub soil: &'a PointSet<SoilPoint>,
    pub ghost: &'a PointSet<SoilPoint>,
    pub shh: &'a [f64],
    pub excess: &'a [f64],
    pub ss: &'a Neighbours,
    pub water: Option<((&'a PointSet<WaterPoint>, &'a PointSet<WaterPoint>), &'a Neighbours)>,
}

/// Outputs of [`soil_forces`], per soil particle: acceleration [m/s²] and
/// total drag coefficient; and the distance of each soil–soil pair, for the
/// strain rates at the same positions.
pub struct SoilForcesOut<'a> {
    pub ax: &'a mut [f64],
    pub az: &'a mut [f64],
    pub drag_total: &'a mut [f64],
    pub pairs: &'a mut SoilPairs,
}

/// The distance r of each upper entry of the soil–soil lists (the slots of
/// `Neighbours::upper`), as the force pass found it at x_n; the strain rates,
/// at the same positions, read it instead of testing the distance and taking
/// the square root again. −1 marks an entry beyond the support.
pub type SoilPairs = Vec<f64>;

/// The mark of a [`SoilPairs`] entry beyond the support.
const BEYOND: f64 = -1.0;

/// Momentum rate of every real soil particle and its total drag coefficient.
/// Soil–soil pairs in a half-pair sweep ([`crate::half_pairs`]): each pair
/// once, F_i = Σ_j (A_j (T_i + T_j) − η_i m_j Π/w̄ I)·∇W summed into `ax`,
/// `az` and divided by η_i after; then the water, gravity and hoop terms per
/// particle.
pub fn soil_forces(e: &SoilForcesIn<'_>, out: SoilForcesOut<'_>) {
    let SoilForcesIn { ctx, sp, soil, ghost, shh, excess, ss, water } = *e;
    let (water, sw) = (water.map(|(w, _)| w), water.map(|(_, l)| l));
    let SoilForcesOut { ax, az, drag_total, pairs } = out;
    let k = ctx.kernel;
    let r2max = k.support_sq;
    let g = ctx.gravity;
    let axi = ctx.axisymmetric;
    let single = sp.drainage.single_phase();
    soil_stress_sweep(ctx, sp, PhasePoints { real: soil, ghost }, ss, (&mut *ax, &mut *az), pairs);
    (ax, az, drag_total).into_par_iter().enumerate().with_min_len(128).for_each(|(i, (ax_o, az_o, drag_o))| {
        let pi = &soil.pts[i];
        let eta_i = pi.w * pi.rho;
        let (mut ax, mut az) = (*ax_o / eta_i, *az_o / eta_i);
        let mut drag = 0.0;
        if let (Some((w_real, w_ghost)), Some(sw)) = (water, sw) {
            let mut coupling = |pa: &WaterPoint, dx: f64, dz: f64, r2: f64, real: bool| {
                let (wia, f) = k.w_and_grad(r2.sqrt());
                // ∇_a W_ai = −(f dx, f dz) here (dx = x_i − x_a)
                let (cx, cz) = coupling(ctx, pa, pi, -f * dx, -f * dz);
                ax -= pa.area * cx / eta_i;
                az -= pa.area * cz / eta_i;
                if real && pa.k_drag > 0.0 {
                    drag += pair_coefficient(ctx, pi, pa, wia);
                }
            };
            sw.each(i, &w_real.pts, &w_ghost.pts, [pi.x, pi.z], r2max, |_, g, pa, dx, dz, r2| coupling(pa, dx, dz, r2, !g));
        }
        if single {
            // the particle carries its pore water: buoyant weight, saturated inertia,
            // total hoop stress σ'θθ − p_e
            let (saturated, buoyancy) = (pi.sat, pi.buoy);
            az -= g * (1.0 - buoyancy);
            if axi {
                ax -= (shh[i] - excess.get(i).copied().unwrap_or(0.0)) / (pi.rho * pi.x.abs().max(0.25 * ctx.spacing));
            }
            ax /= saturated;
            az /= saturated;
        } else {
            az -= g;
            if axi {
                ax -= shh[i] / (pi.rho * pi.x.abs().max(0.25 * ctx.spacing));
            }
        }
        *ax_o = ax;
        *az_o = az;
        *drag_o = drag;
    });
}

/// The soil–soil part of [`soil_forces`] before the division by η_i: the
/// pair of (i, j) adds (A_j S − η_i m_j Π/w̄ I)·G to i and −(A_i S − η_j
/// m_i Π/w̄ I)·G to j, with S = T_i + T_j and G the pair's corrected kernel
/// gradient ∇_i W (both symmetric in the pair but for the sign of G); a
/// ghost adds to i only. `acc` and `pairs` are overwritten.
fn soil_stress_sweep(ctx: &Ctx, sp: &SoilParams, points: PhasePoints<SoilPoint>, ss: &Neighbours, acc: (&mut [f64], &mut [f64]), pairs: &mut SoilPairs) {
    let PhasePoints { real: soil, ghost } = points;
    let k = ctx.kernel;
    let (r2max, h, axi) = (k.support_sq, k.h, ctx.axisymmetric);
    let (fx_all, fz_all) = acc;
    (&mut *fx_all, &mut *fz_all).into_par_iter().with_min_len(4096).for_each(|(x, z)| (*x, *z) = (0.0, 0.0));
    // every slot is written by the sweep (reserved exactly: the lists' size
    // moves a little from rebuild to rebuild, and doubling would hold twice)
    let slots = *ss.upper.last().unwrap_or(&0) as usize;
    pairs.reserve_exact(slots.saturating_sub(pairs.len()));
    pairs.resize(slots, BEYOND);
    let rows = Rows { starts: &soil.idx.start, nx: ctx.grid.nx };
    type Acc<'a> = ((&'a mut [f64], &'a mut [f64]), Slots<'a, f64>);
    let one = |range: Range<usize>, base: usize, acc: &mut Acc| {
        let ((fx_acc, fz_acc), pairs) = acc;
        for i in range {
            let pi = &soil.pts[i];
            let eta_i = pi.w * pi.rho;
            let (mut fx, mut fz) = (0.0, 0.0);
            let (slot0, upper, nreal) = ss.upper_entries(i);
            let (real_r, ghost_r) = pairs.run(slot0, upper.len()).split_at_mut(nreal);
            // the pair's S·G and Π/w̄ G (None beyond the support), its distance cached
            let pair = |pj: &SoilPoint, r_cached: &mut f64| {
                let (dx, dz) = (pi.x - pj.x, pi.z - pj.z);
                let r2 = dx * dx + dz * dz;
                if r2 >= r2max {
                    *r_cached = BEYOND;
                    return None;
                }
                let r = r2.sqrt();
                *r_cached = r;
                let f = k.grad_factor(r);
                let (gx, gz) = corrected_pair([pi.m11, pi.m12, pi.m22], [pj.m11, pj.m12, pj.m22], f * dx, f * dz);
                let wbar = if axi { 0.5 * (pi.w + pj.w) } else { 1.0 };
                let vdotx = (pi.vx - pj.vx) * dx + (pi.vz - pj.vz) * dz;
                let av = monaghan(sp.av_alpha, sp.av_beta, h, 0.5 * (pi.c + pj.c), 0.5 * (pi.rho + pj.rho), vdotx, r2) / wbar;
                // volume form with T = w σ' (odd across the axis)
                let (sxx, szz, sxz) = (pi.txx + pj.txx, pi.tzz + pj.tzz, pi.txz + pj.txz);
                Some((sxx * gx + sxz * gz, sxz * gx + szz * gz, av * gx, av * gz))
            };
            // real neighbours, then ghosts (the lists' order): separate loops test no kind per pair
            for (&j, r_cached) in upper[..nreal].iter().zip(real_r) {
                let (j, pj) = (j as usize, &soil.pts[j as usize]);
                let Some((sgx, sgz, pgx, pgz)) = pair(pj, r_cached) else { continue };
                fx += pj.area * sgx - eta_i * pj.m * pgx;
                fz += pj.area * sgz - eta_i * pj.m * pgz;
                let eta_j = pj.w * pj.rho;
                fx_acc[j - base] -= pi.area * sgx - eta_j * pi.m * pgx;
                fz_acc[j - base] -= pi.area * sgz - eta_j * pi.m * pgz;
            }
            for (&e, r_cached) in upper[nreal..].iter().zip(ghost_r) {
                let pj = &ghost.pts[(e & !GHOST) as usize];
                let Some((sgx, sgz, pgx, pgz)) = pair(pj, r_cached) else { continue };
                fx += pj.area * sgx - eta_i * pj.m * pgx;
                fz += pj.area * sgz - eta_i * pj.m * pgz;
            }
            fx_acc[i - base] += fx;
            fz_acc[i - base] += fz;
        }
    };
    for parity in 0..2 {
        let slots = Slots { upper: &ss.upper, first: 0, data: &mut pairs[..] };
        sweep_phase(rows, parity, ((&mut *fx_all, &mut *fz_all), slots), &one);
    }
}

/// Outputs of [`soil_strain_rates`], one entry per real soil particle.
pub struct SoilRatesOut<'a> {
    pub dn: &'a mut [f64],
    pub dsxx: &'a mut [f64],
    pub dszz: &'a mut [f64],
    pub dsxz: &'a mut [f64],
    pub dshh: &'a mut [f64],
    pub lambda_dot: &'a mut [f64],
    /// Gradient correction of the current positions, for the next step.
    pub kgc: &'a mut [[f64; 3]],
    /// Scratch: the half-pair sweep's per-particle sums.
    pub sums: &'a mut Vec<StrainSums>,
}

/// Per-particle stress inputs at t_n: [xx, zz, xz, hh], E and c.
pub struct SoilStressIn<'a> {
    pub sxx: &'a [f64],
    pub szz: &'a [f64],
    pub sxz: &'a [f64],
    pub shh: &'a [f64],
    pub youngs: &'a [f64],
    pub cohesion: &'a [f64],
}

/// [`StrainSums`] of the real soil pairs in a half-pair sweep: the pair
/// (i, j) adds A_j (·) to i's sums and A_i (·) to j's, (v_j − v_i) ⊗ ∇_i W
/// being the same for both (both factors change sign); the self pair adds
/// only to the kernel sums. `AVG_VR`: the real pairs' shares of the
/// kernel-averaged v_r sums (7 and 8), which only the r–z hoop rate of drained
/// and coupled soil reads; without it this sweep leaves them 0 and evaluates no
/// W (as `add_ghost_terms` does for the ghosts' shares).
fn strain_sweep<const AVG_VR: bool>(ctx: &Ctx, soil: &PointSet<SoilPoint>, ss: &Neighbours, pairs: &[f64], sums: &mut Vec<StrainSums>) {
    let k = ctx.kernel;
    sums.clear();
    sums.resize(soil.pts.len(), [0.0; 9]);
    let rows = Rows { starts: &soil.idx.start, nx: ctx.grid.nx };
    let one = |range: Range<usize>, base: usize, acc: &mut &mut [StrainSums]| {
        for i in range {
            let pi = &soil.pts[i];
            // the particle's own term (its list holds it; the upper entries do not)
            let mut own = [0.0; 9];
            if AVG_VR {
                let w0 = k.w(0.0);
                (own[7], own[8]) = (pi.area * w0 * pi.vx, pi.area * w0);
            }
            let (slot0, upper, nreal) = ss.upper_entries(i);
            for (&e, &r) in upper[..nreal].iter().zip(&pairs[slot0..]) {
                if r < 0.0 {
                    continue;
                }
                let (wk, f) = if AVG_VR { k.w_and_grad(r) } else { (0.0, k.grad_factor(r)) };
                let j = e as usize;
                let pj = &soil.pts[j];
                let (dx, dz) = (pi.x - pj.x, pi.z - pj.z);
                let (gx, gz) = (f * dx, f * dz);
                let (vx, vz) = (pj.vx - pi.vx, pj.vz - pi.vz);
                let t = [vx * gx, vx * gz, vz * gx, vz * gz, -f * dx * dx, -f * dx * dz, -f * dz * dz];
                for (o, x) in own.iter_mut().zip(t) {
                    *o += pj.area * x;
                }
                let other = &mut acc[j - base];
                for (o, x) in other.iter_mut().zip(t) {
                    *o += pi.area * x;
                }
                if AVG_VR {
                    own[7] += pj.area * wk * pj.vx;
                    own[8] += pj.area * wk;
                    other[7] += pi.area * wk * pi.vx;
                    other[8] += pi.area * wk;
                }
            }
            for (o, x) in acc[i - base].iter_mut().zip(own) {
                *o += x;
            }
        }
    };
    for parity in 0..2 {
        sweep_phase(rows, parity, &mut sums[..], &one);
    }
}

/// Per soil particle, the sums of [`soil_strain_rates`]' real pairs:
/// U = Σ_j A_j (v_j − v_i) ⊗ ∇W (uncorrected: xx, xz, zx, zz), the moment
/// matrix Σ_j −A_j f x ⊗ x (xx, xz, zz), Σ_j A_j W v_x,j and Σ_j A_j W.
pub type StrainSums = [f64; 9];

/// Adds the ghost neighbours of soil particle i to its [`StrainSums`] and
/// returns the no-slip images' normal-derivative terms of L, already
/// corrected (xx, xz, zx, zz). `AVG_VR` as for [`strain_sweep`].
#[inline(always)]
fn add_ghost_terms<const AVG_VR: bool>(
    ctx: &Ctx,
    soil: &PointSet<SoilPoint>,
    ghost: &PointSet<SoilPoint>,
    (ss, pairs): (&Neighbours, &[f64]),
    mirrors: &[super::walls::Mirror],
    i: usize,
    sum: &mut StrainSums,
) -> [f64; 4] {
    let pi = &soil.pts[i];
    let (mut cxx, mut cxz, mut czx, mut czz) = (0.0, 0.0, 0.0, 0.0);
    let (slot0, upper, nreal) = ss.upper_entries(i);
    for (&e, &r) in upper[nreal..].iter().zip(&pairs[slot0 + nreal..]) {
        if r < 0.0 {
            continue;
        }
        let (wk, f) = if AVG_VR { ctx.kernel.w_and_grad(r) } else { (0.0, ctx.kernel.grad_factor(r)) };
        let pj = &ghost.pts[(e & !GHOST) as usize];
        let (dx, dz) = (pi.x - pj.x, pi.z - pj.z);
        let ml = -pj.area * f;
        sum[4] += ml * dx * dx;
        sum[5] += ml * dx * dz;
        sum[6] += ml * dz * dz;
        if AVG_VR {
            sum[7] += pj.area * wk * pj.vx;
            sum[8] += pj.area * wk;
        }
        let (gx, gz) = (f * dx, f * dz);
        let mi = (pj.mirror != u32::MAX).then(|| &mirrors[pj.mirror as usize]).filter(|m| m.v != m.q);
        if let Some(m) = mi {
            // A no-slip image reverses the tangential velocity: right for the
            // shear ∂v_t/∂n across the wall, wrong for ∂v_t/∂t along it, where
            // the wall row would see a lateral extension cancelled by its
            // images and squeeze up (the bottom row under the sand spudcan at
            // d/D 0.67, Δd 0.25 m: 8–10 MPa and porosity 0.28 against 1.3 MPa
            // and 0.46 one row up). So the tangential derivatives take the
            // free-slip image Q v, the normal ones the no-slip image:
            // L = Σ A [(Q v − v_i) ⊗ g + (V v − Q v) ⊗ (n n·g)], n nᵀ = (I − Q)/2.
            let src = &soil.pts[pj.src as usize];
            let (fx, fz) = m.q.apply(src.vx, src.vz);
            let (ax_, az_) = (fx - pi.vx, fz - pi.vz);
            sum[0] += pj.area * ax_ * gx;
            sum[1] += pj.area * ax_ * gz;
            sum[2] += pj.area * az_ * gx;
            sum[3] += pj.area * az_ * gz;
            let (gcx, gcz) = corrected_own([pi.m11, pi.m12, pi.m22], gx, gz);
            let q = &m.q.0;
            let (nx, nz) = (0.5 * ((1.0 - q[0]) * gcx - q[1] * gcz), 0.5 * (-q[2] * gcx + (1.0 - q[3]) * gcz));
            let (bx, bz) = (pj.vx - fx, pj.vz - fz);
            cxx += pj.area * bx * nx;
            cxz += pj.area * bx * nz;
            czx += pj.area * bz * nx;
            czz += pj.area * bz * nz;
        } else {
            let (vjx, vjz) = (pj.vx - pi.vx, pj.vz - pi.vz);
            sum[0] += pj.area * vjx * gx;
            sum[1] += pj.area * vjx * gz;
            sum[2] += pj.area * vjz * gx;
            sum[3] += pj.area * vjz * gz;
        }
    }
    [cxx, cxz, czx, czz]
}

/// Porosity and stress rates from the velocities held in the points (t_{n+½}).
/// The real pairs go in a half-pair sweep into `out.sums` (scratch): each of
/// their terms is symmetric in the pair, and the velocity gradient's
/// correction is applied after, L = U M_i (M symmetric). The ghosts, whose
/// no-slip images need the corrected gradient, are added per particle.
/// `lists` is the soil–soil list with the pair distances [`soil_forces`]
/// found in it at these positions.
pub fn soil_strain_rates(
    ctx: &Ctx,
    sp: &SoilParams,
    points: PhasePoints<SoilPoint>,
    stress: SoilStressIn,
    out: SoilRatesOut,
    lists: (&Neighbours, &[f64]),
    mirrors: &[super::walls::Mirror],
) {
    let PhasePoints { real: soil, ghost } = points;
    let axi = ctx.axisymmetric;
    let dp: DruckerPrager = sp.dp;
    let own_hoop = sp.drainage == crate::scene::Drainage::Undrained;
    let SoilRatesOut { dn, dsxx, dszz, dsxz, dshh, lambda_dot, kgc, sums } = out;
    let (ss, pairs) = lists;
    let avg_vr = axi && !own_hoop;
    if avg_vr {
        strain_sweep::<true>(ctx, soil, ss, pairs, sums);
    } else {
        strain_sweep::<false>(ctx, soil, ss, pairs, sums);
    }
    let sums = &sums[..];
    let ghost_terms = if avg_vr { add_ghost_terms::<true> } else { add_ghost_terms::<false> };
    (dn, dsxx, dszz, dsxz, dshh, lambda_dot, kgc).into_par_iter().enumerate().with_min_len(128).for_each(
        |(i, (dn_o, dxx_o, dzz_o, dxz_o, dhh_o, lam_o, kgc_o))| {
            let pi = &soil.pts[i];
            let mut sum = sums[i];
            let [cxx, cxz, czx, czz] = ghost_terms(ctx, soil, ghost, lists, mirrors, i, &mut sum);
            let [uxx, uxz, uzx, uzz, l0, l1, l2, vr_sum, w_sum] = sum;
            let l = [l0, l1, l2];
            // L = U M + the corrected terms (rows: velocity component, columns: gradient)
            let (m11, m12, m22) = (pi.m11, pi.m12, pi.m22);
            let lxx = uxx * m11 + uxz * m12 + cxx;
            let lxz = uxx * m12 + uxz * m22 + cxz;
            let lzx = uzx * m11 + uzz * m12 + czx;
            let lzz = uzx * m12 + uzz * m22 + czz;
            // Hoop strain rate v_r/r from the kernel-averaged v_r (its limit ∂v_r/∂r
            // on the axis): with the particle's own v_r, an odd-even radial mode that
            // the kernel gradient cannot see still drives the hoop stress, and grows.
            // Undrained soil takes its own v_r/r, the rate its hoop force p_e/(ρ r)
            // does work against: with the averaged rate there its stiff Kf/n drove a
            // mode at the axis that grew ×3 per 0.25 s (clay column at rest), and
            // with the averaged rate for σ' only, σ' and p_e saw different volumetric
            // strains (the clay's p' under the spudcan doubled where it should hold).
            let ehh = if axi {
                if pi.x.abs() > 0.25 * ctx.spacing {
                    if own_hoop {
                        pi.vx / pi.x
                    } else {
                        (vr_sum / w_sum) / pi.x
                    }
                } else {
                    lxx
                }
            } else {
                0.0
            };
            let sig = Sym3 { xx: stress.sxx[i], zz: stress.szz[i], xz: stress.sxz[i], hh: stress.shh[i] };
            let eps = Sym3 { xx: lxx, zz: lzz, xz: 0.5 * (lxz + lzx), hh: ehh };
            let spin = 0.5 * (lxz - lzx);
            let (rate, lambda) = dp.stress_rate(&sig, &eps, spin, stress.youngs[i], stress.cohesion[i]);
            *dn_o = (1.0 - pi.n) * (lxx + lzz + ehh);
            (*dxx_o, *dzz_o, *dxz_o, *dhh_o) = (rate.xx, rate.zz, rate.xz, rate.hh);
            *lam_o = lambda;
            *kgc_o = super::gradient_correction::correction_from(l.into()).array();
        },
    );
}
