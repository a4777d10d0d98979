//! Rates of the water phase (method.md §2, Eqs. 31, 32, 47–49; §6 planar form).
//!
//! [`water_forces`] (fields at t_n): the water phase feels −n∇p̃ per unit
//! mixture volume, written as −∇p̃ between water pairs in volume form,
//! m_a a_a = −Σ_b A_a A_b (w p̃|_a + w p̃|_b − 2 χ_a w p̂|_a + f^ϑ (w R|_a + w R|_b)) ∇W − Σ_b m_a m_b Π/w̄ ∇W
//! (symmetric and momentum-conserving in free water, χ = 0; inside the soil,
//! χ = 1, the hydrostatic background p̂ is taken in consistent difference form)
//! (A = m/(wρ); the volume form stays consistent where the apparent density
//! jumps from n ρ̃ to ρ̃ at the mudline, where m/ρ² forms create spurious forces), plus
//! +(1 − n_a)∇p̃ from the soil pairs,
//! F_{a←i} = w̄ A_a A_i (1 − n_a) (p̄_i − p̄_a) G_a ∇_a W_ai (p̄ the Shepard means of the
//! pore pressure at i and at a), whose opposite the soil receives (every pair
//! conserves momentum). G_a, the inverse soil moment matrix
//! around a, makes Σ_i F_{a←i} = A_a (1 − n_a)∇p̃ exactly, also where the soil's
//! kernel is cut at the mudline; with a plain sum the water there is left with
//! an unbalanced 0.75 g. Continuum-equal to the paper's −∇(np̃) + p̃∇n.
//! Laminar viscosity in Morris' form,
//! the hoop term p̃/(ρ r) in r–z, and gravity; the soil loop also sums the pair
//! drag coefficients C_ia of the semi-implicit drag.
//!
//! [`water_continuity`] (velocities at t_{n+½}): continuity of the apparent
//! density ρ = n ρ̃ in volume form (planar: dη_a/dt = η_a Σ_b A_b v_ab·∇W, ρ = η/w;
//! consistent across the density jump at the mudline), with δ-SPH
//! diffusion applied to the intrinsic density ρ̃ minus its hydrostatic part
//! (Fourtakas et al. 2019, with the Tait equation's local stiffness), never to η.

use super::artificial_viscosity::monaghan_inv;
use super::darcy_drag::pair_coefficient;
use super::points::{corrected_pair, Ctx, PointSet, SoilPoint, WaterParams, WaterPoint};
use crate::half_pairs::{sweep_phase, Rows, Slots};
use crate::neighbours::Neighbours;
use std::ops::Range;
use rayon::prelude::*;

/// Pore-pressure coupling of a pair per A_a A_i: the vector c with
/// F_{a←i} = A_a A_i c and F_{i←a} = −A_a A_i c, for ∇_a W_ai = (gx, gz).
#[inline(always)]
pub fn coupling(ctx: &Ctx, pa: &WaterPoint, pi: &SoilPoint, gx: f64, gz: f64) -> (f64, f64) {
    let wbar = if ctx.axisymmetric { 0.5 * (pa.w + pi.w) } else { 1.0 };
    let s = wbar * (1.0 - pa.n) * (pi.p_bar - pa.p_shepard);
    (s * (pa.g11 * gx + pa.g12 * gz), s * (pa.g12 * gx + pa.g22 * gz))
}

/// Momentum rate of every real water particle and its total drag coefficient.
/// Water–water pairs in a half-pair sweep ([`crate::half_pairs`]): each pair
/// force once, added to both particles.
pub fn water_forces(e: &WaterForcesIn<'_>, out: WaterForcesOut<'_>, cache: Option<&mut PairCache>) {
    let WaterForcesIn { ctx, wp, water, ww, .. } = *e;
    let WaterForcesOut { ax, az, drag_total, body_force, body_of } = out;
    // The terms that are off for a whole run (plane strain: w̄ = 1; no viscosity;
    // no artificial pressure) are compiled out of the pair loop rather than
    // tested per pair.
    let one: fn(&WaterForcesIn, Range<usize>, usize, &mut ForceAcc) = match (ctx.axisymmetric, wp.viscosity > 0.0, wp.ap_eps > 0.0) {
        (false, false, false) => forces_on::<false, false, false>,
        (false, false, true) => forces_on::<false, false, true>,
        (false, true, false) => forces_on::<false, true, false>,
        (false, true, true) => forces_on::<false, true, true>,
        (true, false, false) => forces_on::<true, false, false>,
        (true, false, true) => forces_on::<true, false, true>,
        (true, true, false) => forces_on::<true, true, false>,
        (true, true, true) => forces_on::<true, true, true>,
    };
    (&mut *ax, &mut *az).into_par_iter().with_min_len(4096).for_each(|(x, z)| (*x, *z) = (0.0, 0.0));
    let rows = Rows { starts: &water.idx.start, nx: ctx.grid.nx };
    let mut cache = cache;
    if let Some(c) = cache.as_deref_mut() {
        // every slot is written by the sweep
        c.slots.resize(*ww.upper.last().unwrap_or(&0) as usize, 0.0);
    }
    for parity in 0..2 {
        let pairs = cache.as_deref_mut().map(|c| Slots { upper: &ww.upper, first: 0, data: &mut c.slots[..] });
        let acc: ForceAcc = (((&mut *ax, &mut *az), (&mut *drag_total, (&mut *body_force, &mut *body_of))), pairs);
        sweep_phase(rows, parity, acc, &|range, base, acc: &mut ForceAcc| one(e, range, base, acc));
    }
    // the sweep sums forces: per unit mass
    (ax, az).into_par_iter().zip(water.pts.par_iter()).with_min_len(4096).for_each(|((x, z), p)| {
        let inv_m = 1.0 / p.m;
        *x *= inv_m;
        *z *= inv_m;
    });
}

/// Accumulators of [`water_forces`]' sweep: (force x, force z), the
/// particle's own drag coefficient, body force and body, and the pair cache
/// ([`PairCache`]) if one is kept.
type ForceAcc<'a> = (((&'a mut [f64], &'a mut [f64]), (&'a mut [f64], (&'a mut [[f64; 2]], &'a mut [u32]))), Option<Slots<'a, f64>>);

/// (1/r) dW/dr of each upper pair of the water–water lists (slots of
/// `Neighbours::upper`), as the force pass found it at x_n; the continuity
/// pass, at the same positions, reads it instead of taking the square root
/// and the kernel again (measured: +15–20 % particle-steps/s on the dam
/// break; caching 1/(r² + η²) as well gained nothing more). 0 for entries
/// beyond the support.
#[derive(Default)]
pub struct PairCache {
    pub slots: Vec<f64>,
}

/// Inputs of [`water_forces`]: the water's points and ghosts with its list,
/// the soil's (points, ghosts, water→soil list) when the scene has soil.
#[derive(Clone, Copy)]
pub struct WaterForcesIn<'a> {
    pub ctx: &'a Ctx<'a>,
    pub wp: &'a WaterParams,
    pub water: &'a PointSet<WaterPoint>,
    pub ghost: &'a PointSet<WaterPoint>,
    pub soil: Option<((&'a PointSet<SoilPoint>, &'a PointSet<SoilPoint>), &'a Neighbours)>,
    pub mirrors: &'a [super::walls::Mirror],
    pub ww: &'a Neighbours,
}

/// Outputs of [`water_forces`], per water particle: acceleration [m/s²],
/// total drag coefficient, and the force from a ghost-walled body's mirrored
/// water with that body's index.
pub struct WaterForcesOut<'a> {
    pub ax: &'a mut [f64],
    pub az: &'a mut [f64],
    pub drag_total: &'a mut [f64],
    pub body_force: &'a mut [[f64; 2]],
    pub body_of: &'a mut [u32],
}

/// Pair force of water pair (a, b): F_ab = A_a A_b (B_ab + f^ϑ (w R|_a + w R|_b)) ∇W
///      + m_a m_b Π/w̄ ∇W − m_a m_b μ (n_a + n_b)/(ρ_a ρ_b w̄) x·∇W/(r² + η²) v_ab,
/// with, for Q = w p̂ and E = w p̃ − χ Q, B_ab = E_a + E_b + (χ_b Q_b − χ_a Q_a)
/// (plane strain) or E_a + E_b + (χ_b − χ_a) Q_b (r–z, where `forces_on`
/// adds χ_a ∇Q exactly): a receives −F_ab; b receives F_ab plus B_ba − B_ab
/// (returned third: the background terms are one-sided). The geometry comes
/// from the caller, which caches f for the continuity pass.
#[inline(always)]
fn water_pair<const AXI: bool, const VISC: bool, const AP: bool>(
    k: &crate::kernel::Wendland2D,
    wp: &WaterParams,
    pa: &WaterPoint,
    pb: &WaterPoint,
    geometry: PairGeometry,
) -> (f64, f64, f64, f64) {
    let PairGeometry { dx, dz, r2, r, f, inv_r2e } = geometry;
    let h = k.h;
    let mu = wp.viscosity;
    let (gx, gz) = corrected_pair([pa.m11, pa.m12, pa.m22], [pb.m11, pb.m12, pb.m22], f * dx, f * dz);
    let (dvx, dvz) = (pa.vx - pb.vx, pa.vz - pb.vz);
    // ×1 in plane strain is exact, so one expression serves both forms
    let inv_wbar = if AXI { 2.0 / (pa.w + pb.w) } else { 1.0 };
    let vdotx = dvx * dx + dvz * dz;
    let pi = monaghan_inv(wp.av_alpha, wp.av_beta, h, 0.5 * (pa.c + pb.c), 0.5 * (pa.inv_rho + pb.inv_rho), vdotx, inv_r2e);
    // Inside the soil only the rest of the pressure, w p − χ w p̂, goes in
    // the symmetric, momentum-conserving form. Its zeroth-order term
    // p_a Σ A ∇W regularises free water, but in the soil the drag stops the
    // particles from relaxing and with the full p it drives spurious seepage
    // (2–3 × Darcy in the U-tube). p̂ stands at the scene's lowest
    // still-water level, so p − p̂ starts ≥ 0: where it is negative this term
    // pulls the pore water into clumps (the U-tube's pores emptied with p̂
    // from its mean level). The background χ w p̂ itself:
    // - plane strain: in consistent difference form, χ_b w p̂_b − χ_a w p̂_a;
    // - r–z: that difference is off by O(ρ g δ) at a particle displaced by δ
    //   (no first-order gradient is exact for w p̂ = 2πr p̂), a negative
    //   stiffness under which weakly dragged pore water at the axis left
    //   rest at about 2 √(g/Δd) (method.md §2.12). Its part χ_a (w p̂_b −
    //   w p̂_a) sums to χ_a ∇(w p̂) wherever the water's own kernel is full,
    //   the mudline included, so `forces_on` applies that gradient exactly
    //   and only χ's rise across the mudline, (χ_b − χ_a) w p̂_b, stays here.
    let mut pres = if AXI {
        (pa.pw - pa.chi * pa.wph) + (pb.pw - pb.chi * pb.wph) + (pb.chi - pa.chi) * pb.wph
    } else {
        pa.pw + pb.pw - 2.0 * (pa.chi * pa.wph)
    };
    if AP {
        let rr = pa.ap + pb.ap;
        if rr > 0.0 {
            pres += (k.w(r) * wp.inv_w_dd).powf(wp.ap_exponent) * rr;
        }
    }
    let mm = pa.m * pb.m;
    let aa = pa.area * pb.area;
    let coef = aa * pres + mm * pi * inv_wbar;
    let (mut fx, mut fz) = (coef * gx, coef * gz);
    if VISC {
        // x_ab·∇W / (r² + η²) ≤ 0: damps the relative velocity
        let visc = mm * mu * (pa.n + pb.n) * f * r2 * inv_r2e * pa.inv_rho * pb.inv_rho * inv_wbar;
        fx -= visc * dvx;
        fz -= visc * dvz;
    }
    // b's coefficient less a's (r–z: b's is E_a + E_b + (χ_a − χ_b) w p̂_a)
    let dph = if AXI { aa * (pa.chi - pb.chi) * (pa.wph + pb.wph) } else { 2.0 * aa * (pa.chi * pa.wph - pb.chi * pb.wph) };
    (fx, fz, dph * gx, dph * gz)
}

/// Geometry of a water pair (a, b) within the support, for [`water_pair`].
#[derive(Clone, Copy)]
struct PairGeometry {
    /// x_a − x_b, z_a − z_b [m].
    dx: f64,
    dz: f64,
    /// r² and r.
    r2: f64,
    r: f64,
    /// f = (1/r) dW/dr.
    f: f64,
    /// 1/(r² + η²).
    inv_r2e: f64,
}

/// Forces on the water particles of `range` and their shares on upper
/// neighbours (accumulators of particle b at b − base). AXI: axisymmetric
/// (w̄ ≠ 1, hoop term); VISC: μ > 0; AP: artificial pressure on (ε > 0; with
/// ε = 0 every R is 0).
#[inline(always)]
fn forces_on<const AXI: bool, const VISC: bool, const AP: bool>(e: &WaterForcesIn, range: Range<usize>, base: usize, acc: &mut ForceAcc) {
    let (ctx, wp, water, ghost) = (e.ctx, e.wp, e.water, e.ghost);
    let k = ctx.kernel;
    let r2max = k.support_sq;
    let eta2 = 0.01 * k.h * k.h;
    let g = ctx.gravity;
    let background = wp.background(g);
    let (((fx_acc, fz_acc), (drag_acc, (bf_acc, bo_acc))), cache) = acc;
    for a in range {
        let pa = &water.pts[a];
        let (mut fx, mut fz) = (0.0, 0.0);
        // ghosts of a body's surface: their push is that body's reaction force
        let (mut bfx, mut bfz, mut bo) = (0.0, 0.0, super::walls::NONE);
        e.ww.each_upper_slot(a, &water.pts, &ghost.pts, |slot, j, is_ghost, pb| {
            let (dx, dz) = (pa.x - pb.x, pa.z - pb.z);
            let r2 = dx * dx + dz * dz;
            if r2 >= r2max {
                // beyond the support: marked for the continuity pass
                if let Some(c) = cache.as_mut() {
                    *c.at(slot) = 0.0;
                }
                return;
            }
            let r = r2.sqrt();
            let f = k.grad_factor(r);
            let inv_r2e = 1.0 / (r2 + eta2);
            if let Some(c) = cache.as_mut() {
                *c.at(slot) = f;
            }
            let (x, z, dpx, dpz) = water_pair::<AXI, VISC, AP>(&k, wp, pa, pb, PairGeometry { dx, dz, r2, r, f, inv_r2e });
            fx -= x;
            fz -= z;
            if is_ghost {
                // (less the hydrostatic p̂ of the difference form: the body gets
                // that from `structures::buried_faces`)
                let body = e.mirrors[pb.mirror as usize].body;
                if body != super::walls::NONE && (bo == super::walls::NONE || bo == body) {
                    bo = body;
                    bfx -= x;
                    bfz -= z;
                }
            } else {
                fx_acc[j - base] += x + dpx;
                fz_acc[j - base] += z + dpz;
            }
        });

        // per unit mass from here
        let (mut ax, mut az) = (0.0, 0.0);
        let mut drag = 0.0;
        if let Some(((s_real, s_ghost), ws)) = e.soil {
            let inv_eta_a = 1.0 / (pa.w * pa.rho);
            let mut coupling = |pi: &SoilPoint, dx: f64, dz: f64, r2: f64, real: bool| {
                let (wai, f) = k.w_and_grad(r2.sqrt());
                let (cx, cz) = coupling(ctx, pa, pi, f * dx, f * dz);
                ax += pi.area * cx * inv_eta_a;
                az += pi.area * cz * inv_eta_a;
                if real && pa.k_drag > 0.0 {
                    drag += pair_coefficient(ctx, pi, pa, wai);
                }
            };
            ws.each(a, &s_real.pts, &s_ghost.pts, [pa.x, pa.z], r2max, |_, g, pi, dx, dz, r2| coupling(pi, dx, dz, r2, !g));
        }
        az -= g;
        if AXI {
            // the pores' hydrostatic background, −χ ∇(w p̂)/(w ρ), exact, so
            // a particle's place does not change it; its radial part,
            // −χ p̂/(ρ r), goes with the hoop term (w p̂ ≠ 0 implies w ≠ 0)
            let mut p_hoop = pa.p;
            if pa.chi > 0.0 && pa.wph != 0.0 {
                az += pa.chi * background.density(pa.z) * g / pa.rho;
                p_hoop -= pa.chi * (pa.wph / pa.w);
            }
            let r = pa.x.abs().max(0.25 * ctx.spacing);
            ax += p_hoop / (pa.rho * r);
        }
        let i = a - base;
        fx_acc[i] += fx + pa.m * ax;
        fz_acc[i] += fz + pa.m * az;
        drag_acc[i] = drag;
        bf_acc[i] = [bfx, bfz];
        bo_acc[i] = bo;
    }
}

/// Apparent density of every real water particle advanced over Δt by its
/// rate from the velocities held in the points (refreshed to t_{n+½}).
/// Also returns, in `kgc`, the gradient correction of the current positions
/// for the next step (one pass fewer per step than a separate correction pass).
/// Water–water pairs in a half-pair sweep; `rate` is scratch (dρ/dt).
pub fn water_continuity(e: &ContinuityIn<'_>, rho: &mut [f64], dt: f64, kgc: &mut [[f64; 3]], rate: &mut Vec<[f64; 2]>) {
    let ContinuityIn { ctx, wp, water, relax_per_s, moments, .. } = *e;
    // packing relaxation and δ-SPH are fixed for a run: compiled out of the
    // pair loop when off
    let delta_on = wp.delta * ctx.kernel.h * wp.tait.c0 > 0.0;
    let one: fn(&ContinuityIn, Range<usize>, usize, &mut ContinuityAcc) = match (relax_per_s > 0.0, delta_on, wp.delta_linear) {
        (false, false, _) => continuity_of::<false, false, false>,
        (false, true, false) => continuity_of::<false, true, false>,
        (false, true, true) => continuity_of::<false, true, true>,
        (true, false, _) => continuity_of::<true, false, false>,
        (true, true, false) => continuity_of::<true, true, false>,
        (true, true, true) => continuity_of::<true, true, true>,
    };
    rate.clear();
    rate.resize(rho.len(), [0.0; 2]);
    kgc.par_iter_mut().with_min_len(4096).for_each(|l| *l = [0.0; 3]);
    let rows = Rows { starts: &water.idx.start, nx: ctx.grid.nx };
    for parity in 0..2 {
        let acc: ContinuityAcc = (&mut rate[..], &mut *kgc);
        sweep_phase(rows, parity, acc, &|range, base, acc: &mut ContinuityAcc| one(e, range, base, acc));
    }
    // The plain divergence of a linear velocity field is m0 = 0.964 of the
    // true one where the support is full (`Wendland2D::lattice_divergence`):
    // divided by m0 there, or a uniform compression changes ρ 3.6 % less than
    // the soil's (corrected) porosity and the consolidation column stored 5 %
    // more water than its fluxes carried. Ramped off as ½ tr L / m0 falls from
    // 0.97 to 0.90 (free surfaces), where the truncated sum is no divergence
    // of the flow and dividing it only deepens the surface's tension.
    let inv_m0 = wp.inv_lattice_divergence;
    let m0 = 1.0 / inv_m0;
    (rho, kgc).into_par_iter().zip(rate.par_iter()).enumerate().with_min_len(2048).for_each(|(a, ((rho, l), d))| {
        let lm = moments.map_or(*l, |m| m[a]);
        let full = full_support(0.5 * (lm[0] + lm[2]) / m0);
        *rho += dt * (d[0] + (1.0 + full * (inv_m0 - 1.0)) * d[1]);
        *l = super::gradient_correction::correction_from(lm.into()).array();
    });
}

/// 1 where a particle's kernel support is full, 0 at a free surface, ramped
/// as `ratio` (its kernel sum over the full lattice's) falls from 0.97 to 0.90:
/// the packing relaxation's and the lattice normalisation's one criterion.
#[inline(always)]
fn full_support(ratio: f64) -> f64 {
    ((ratio - 0.90) / 0.07).clamp(0.0, 1.0)
}

/// Accumulators of [`water_continuity`]' sweep: dρ/dt and the moment matrix L.
type ContinuityAcc<'a> = (&'a mut [[f64; 2]], &'a mut [[f64; 3]]);
/// ρ̃_b − ρ̃_a less the hydrostatic difference ρ̃ g/c² (z_a − z_b) (pair mean of
/// ρ̃ g/c²): the dynamic density difference both δ-SPH forms diffuse and the
/// linear form's gradient is taken of (one definition, or a quadratic field
/// would no longer be left alone).
#[inline(always)]
fn dynamic_difference(pa: &WaterPoint, pb: &WaterPoint) -> f64 {
    pb.rho_i - pa.rho_i - 0.5 * (pa.hyd + pb.hyd) * (pa.z - pb.z)
}

/// Renormalised gradient of the dynamic part of ρ̃ (ρ̃ less its hydrostatic
/// profile) at each water particle, L⁻¹ Σ_b A_b (ρ̃_b − ρ̃_a − ρ̃ g/c² (z_a − z_b)) ∇_a W_ab,
/// for the linear δ-SPH form; written into the points, mirrored onto the ghosts.
/// Water–water pairs in a half-pair sweep (both the sum and L are symmetric
/// in the pair); `out` and `moments` are scratch.
pub fn density_gradient(
    ctx: &Ctx,
    water: &mut PointSet<WaterPoint>,
    ghost: &mut PointSet<WaterPoint>,
    out: &mut Vec<[f64; 2]>,
    moments: &mut Vec<[f64; 3]>,
    mirrors: &[super::walls::Mirror],
    ww: &Neighbours,
) {
    let k = ctx.kernel;
    let r2max = k.support_sq;
    let n = water.pts.len();
    out.clear();
    out.resize(n, [0.0; 2]);
    moments.clear();
    moments.resize(n, [0.0; 3]);
    {
        let (water, ghost) = (&*water, &*ghost);
        let rows = Rows { starts: &water.idx.start, nx: ctx.grid.nx };
        type Acc<'a> = (&'a mut [[f64; 2]], &'a mut [[f64; 3]]);
        let one = |range: Range<usize>, base: usize, acc: &mut Acc| {
            let (g_acc, l_acc) = acc;
            for a in range {
                let pa = &water.pts[a];
                let (mut g, mut l) = ([0.0; 2], [0.0; 3]);
                ww.each_upper(a, &water.pts, &ghost.pts, [pa.x, pa.z], r2max, |_, j, is_ghost, pb, dx, dz, r2| {
                    let f = k.grad_factor(r2.sqrt());
                    let ldx = [-f * dx * dx, -f * dx * dz, -f * dz * dz];
                    // f d (x_a − x_b): the same for b (both factors change sign)
                    let d = f * dynamic_difference(pa, pb);
                    let dd = [d * dx, d * dz];
                    for (gk, x) in g.iter_mut().zip(dd) {
                        *gk += pb.area * x;
                    }
                    for (lk, x) in l.iter_mut().zip(ldx) {
                        *lk += pb.area * x;
                    }
                    if !is_ghost {
                        let i = j - base;
                        for (gk, x) in g_acc[i].iter_mut().zip(dd) {
                            *gk += pa.area * x;
                        }
                        for (lk, x) in l_acc[i].iter_mut().zip(ldx) {
                            *lk += pa.area * x;
                        }
                    }
                });
                let i = a - base;
                for (gk, x) in g_acc[i].iter_mut().zip(g) {
                    *gk += x;
                }
                for (lk, x) in l_acc[i].iter_mut().zip(l) {
                    *lk += x;
                }
            }
        };
        for parity in 0..2 {
            sweep_phase(rows, parity, (&mut out[..], &mut moments[..]), &one);
        }
    }
    water.pts.par_iter_mut().zip(out.par_iter_mut().zip(moments.par_iter())).with_min_len(2048).for_each(|(p, (g, l))| {
        let m = super::gradient_correction::correction_from((*l).into()).array();
        let (gx, gz) = (g[0], g[1]);
        *g = [m[0] * gx + m[1] * gz, m[1] * gx + m[2] * gz];
        [p.gx, p.gz] = *g;
    });
    ghost.pts.par_iter_mut().with_min_len(2048).for_each(|g| {
        let [sx, sz] = out.get(g.src as usize).copied().unwrap_or([0.0, 0.0]);
        (g.gx, g.gz) = mirrors[g.mirror as usize].q.apply(sx, sz);
    });
}

/// Inputs of [`water_continuity`]: the water's points and ghosts with its list.
#[derive(Clone, Copy)]
pub struct ContinuityIn<'a> {
    pub ctx: &'a Ctx<'a>,
    pub wp: &'a WaterParams,
    pub water: &'a PointSet<WaterPoint>,
    pub ghost: &'a PointSet<WaterPoint>,
    pub ww: &'a Neighbours,
    /// Rate of the packing relaxation [1/s] (0: off).
    pub relax_per_s: f64,
    /// The slots of the force pass's [`PairCache`] of these positions, if it ran.
    pub cache: Option<&'a [f64]>,
    /// The moment matrices L of these positions, if [`density_gradient`]
    /// summed them already (the same sums in the same order): not summed again.
    pub moments: Option<&'a [[f64; 3]]>,
}

/// dρ/dt and the moment matrix L of the particles of `range`, and their
/// shares of upper neighbours' (at b − base). RELAX: packing relaxation on;
/// DELTA: δ-SPH diffusion on; LINEAR: its linear form.
#[inline(always)]
fn continuity_of<const RELAX: bool, const DELTA: bool, const LINEAR: bool>(e: &ContinuityIn, range: Range<usize>, base: usize, acc: &mut ContinuityAcc) {
    let (ctx, wp, water, ghost, relax_per_s) = (e.ctx, e.wp, e.water, e.ghost, e.relax_per_s);
    let k = ctx.kernel;
    let r2max = k.support_sq;
    let h = k.h;
    let eta2 = 0.01 * h * h;
    let c0_cov = wp.lattice_coverage;
    let c0 = wp.tait.c0;
    let delta_hc = wp.delta * h * c0;
    // the density the velocity divergence acts on: ρ̃ under the mixture
    // continuity (the points' velocities are then v_mix), else ρ = n ρ̃
    let dens = |p: &WaterPoint| if wp.mixture_continuity { p.rho_i } else { p.rho };
    let (rate_acc, l_acc) = acc;
    let own_l = e.moments.is_none();
    for a in range {
        let pa = &water.pts[a];
        let (mut d, mut dv) = (0.0, 0.0);
        let mut l = [0.0; 3];
        let mut pair = |j: usize, is_ghost: bool, pb: &WaterPoint, dx: f64, dz: f64, r2: f64, f: f64, inv_r2e: f64| {
            let ldx = [-f * dx * dx, -f * dx * dz, -f * dz * dz];
            // Plain kernel gradient on purpose: then dρ/dt is the rate of the
            // kernel-sum packing and density stays tied to particle spacing; with
            // the per-particle correction the two drift apart in flow and the
            // water slowly overcompacts (30 % in 20 s of U-tube flow). Summed
            // apart, to be divided by the lattice moment where the support is
            // full (see `water_continuity`).
            let q = f * ((pa.vx - pb.vx) * dx + (pa.vz - pb.vz) * dz);
            // δ-SPH share c: a gains A_b δhc c, b loses A_a δhc c
            let mut c = 0.0;
            if DELTA {
                // Laplacian of the dynamic part of ρ̃: x_ab·∇W/(r² + η²) ≤ 0.
                // Hydrostatic difference ρ̃_b − ρ̃_a = (ρ̃ g / c²)|pair (z_a − z_b) with
                // the Tait sound speed c = c0 (ρ̃/ρ0)³ of each particle (the linear
                // ρ0 g/c0² drains density at depth when p/B is not small).
                let mut psi = 2.0 * dynamic_difference(pa, pb);
                if LINEAR {
                    // minus the renormalised gradients' share (Antuono et al.
                    // 2010): a quadratic ρ̃ field is not diffused. In pore water
                    // the plain form's diffusion is a flow Darcy does not know
                    // of, an extra permeability of about n δ h g / c0 (2.6e-3 m/s
                    // in the clay scene, k = 2e-7 m/s).
                    psi += (pa.gx + pb.gx) * dx + (pa.gz + pb.gz) * dz;
                }
                // the pair's mean porosity: what a gains, b loses (water conserved)
                c = -delta_hc * 0.5 * (pa.n + pb.n) * psi * f * r2 * inv_r2e;
            }
            d += pb.area * c;
            dv += pb.area * dens(pa) * q;
            if own_l {
                for (lk, x) in l.iter_mut().zip(ldx) {
                    *lk += pb.area * x;
                }
            }
            if !is_ghost {
                let i = j - base;
                rate_acc[i][0] -= pa.area * c;
                rate_acc[i][1] += pa.area * dens(pb) * q;
                if own_l {
                    for (lk, x) in l_acc[i].iter_mut().zip(ldx) {
                        *lk += pa.area * x;
                    }
                }
            }
        };
        match e.cache {
            Some(cache) => e.ww.each_upper_slot(a, &water.pts, &ghost.pts, |slot, j, is_ghost, pb| {
                let f = cache[slot];
                // 0: beyond the support
                if f != 0.0 {
                    let (dx, dz) = (pa.x - pb.x, pa.z - pb.z);
                    let r2 = dx * dx + dz * dz;
                    pair(j, is_ghost, pb, dx, dz, r2, f, 1.0 / (r2 + eta2));
                }
            }),
            None => e.ww.each_upper(a, &water.pts, &ghost.pts, [pa.x, pa.z], r2max, |_, j, is_ghost, pb, dx, dz, r2| {
                pair(j, is_ghost, pb, dx, dz, r2, k.grad_factor(r2.sqrt()), 1.0 / (r2 + eta2));
            }),
        }
        if RELAX {
            // (the list holds the particle itself) relax towards the packing
            // density where the support is full (ramped off between 0.97 and
            // 0.90 C0: free surfaces)
            let mut cov = 0.0;
            e.ww.each(a, &water.pts, &ghost.pts, [pa.x, pa.z], r2max, |_, _, pb, _, _, r2| cov += pb.area * k.w(r2.sqrt()));
            let full = full_support(cov / c0_cov);
            d += full * relax_per_s * pa.rho * (cov / c0_cov - 1.0);
        }
        if ctx.axisymmetric {
            d -= dens(pa) * pa.vx / pa.x.abs().max(0.25 * ctx.spacing);
        }
        let i = a - base;
        rate_acc[i][0] += d;
        rate_acc[i][1] += dv;
        for (lk, x) in l_acc[i].iter_mut().zip(l) {
            *lk += x;
        }
    }
}

/// The mixture's volume-flux velocity at every real water particle,
/// v_mix = n_a v_a + (1 − n_a) ŝ(x_a), ŝ the soil's Shepard velocity there
/// (`at_water`, from [`super::darcy_drag::soil_motion_at_particles`]): the
/// velocity the mixture continuity (method.md §2.6) takes the divergence of.
/// Continuous across the soil surface where v_f itself jumps from the pore
/// velocity to the free water's; v_a itself in free water (n_a = 1).
pub fn mixture_velocity(porosity: &[f64], vx: &[f64], vz: &[f64], at_water: &[[f64; 2]], out_x: &mut [f64], out_z: &mut [f64]) {
    (out_x, out_z).into_par_iter().enumerate().with_min_len(2048).for_each(|(a, (ox, oz))| {
        let n = porosity[a];
        if n >= 1.0 {
            (*ox, *oz) = (vx[a], vz[a]);
        } else {
            *ox = n * vx[a] + (1.0 - n) * at_water[a][0];
            *oz = n * vz[a] + (1.0 - n) * at_water[a][1];
        }
    });
}
