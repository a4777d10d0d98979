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
//! F_{a←i} = w̄ A_a A_i (1 − n_a) (p̄_i − p̃_a) G_a ∇_a W_ai, whose opposite the soil
//! receives (every pair conserves momentum). G_a, the inverse soil moment matrix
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
use crate::neighbours::Neighbours;
use rayon::prelude::*;

/// Pore-pressure coupling of a pair per A_a A_i: the vector c with
/// F_{a←i} = A_a A_i c and F_{i←a} = −A_a A_i c, for ∇_a W_ai = (gx, gz).
#[inline(always)]
pub fn coupling(ctx: &Ctx, pa: &WaterPoint, pi: &SoilPoint, gx: f64, gz: f64) -> (f64, f64) {
    let wbar = if ctx.axisymmetric { 0.5 * (pa.w + pi.w) } else { 1.0 };
    let s = wbar * (1.0 - pa.n) * (pi.p_bar - pa.p);
    (s * (pa.g11 * gx + pa.g12 * gz), s * (pa.g12 * gx + pa.g22 * gz))
}

/// Momentum rate of every real water particle and its total drag coefficient.
pub fn water_forces(
    ctx: &Ctx,
    wp: &WaterParams,
    water: &PointSet<WaterPoint>,
    ghost: &PointSet<WaterPoint>,
    soil: Option<(&PointSet<SoilPoint>, &PointSet<SoilPoint>)>,
    mirrors: &[super::walls::Mirror],
    ax: &mut [f64],
    az: &mut [f64],
    drag_total: &mut [f64],
    body_force: &mut [[f64; 2]],
    body_of: &mut [u32],
    ww: &Neighbours,
    ws: Option<&Neighbours>,
) {
    let e = ForcesIn { ctx, wp, water, ghost, soil: soil.zip(ws), mirrors, ww };
    // The terms that are off for a whole run (plane strain: w̄ = 1; no viscosity;
    // no artificial pressure) are compiled out of the pair loop rather than
    // tested per pair; each variant computes the same values bitwise.
    let one: fn(&ForcesIn, usize) -> ParticleForce = match (ctx.axisymmetric, wp.viscosity > 0.0, wp.ap_eps > 0.0) {
        (false, false, false) => forces_on::<false, false, false>,
        (false, false, true) => forces_on::<false, false, true>,
        (false, true, false) => forces_on::<false, true, false>,
        (false, true, true) => forces_on::<false, true, true>,
        (true, false, false) => forces_on::<true, false, false>,
        (true, false, true) => forces_on::<true, false, true>,
        (true, true, false) => forces_on::<true, true, false>,
        (true, true, true) => forces_on::<true, true, true>,
    };
    (ax, az, drag_total, body_force, body_of).into_par_iter().enumerate().with_min_len(128).for_each(|(a, (ax_o, az_o, drag_o, bf_o, bo_o))| {
        let r = one(&e, a);
        *ax_o = r.ax;
        *az_o = r.az;
        *drag_o = r.drag;
        *bf_o = r.body_force;
        *bo_o = r.body;
    });
}

/// Inputs of [`water_forces`].
struct ForcesIn<'a> {
    ctx: &'a Ctx<'a>,
    wp: &'a WaterParams,
    water: &'a PointSet<WaterPoint>,
    ghost: &'a PointSet<WaterPoint>,
    soil: Option<((&'a PointSet<SoilPoint>, &'a PointSet<SoilPoint>), &'a Neighbours)>,
    mirrors: &'a [super::walls::Mirror],
    ww: &'a Neighbours,
}

/// What [`water_forces`] returns for one particle.
struct ParticleForce {
    ax: f64,
    az: f64,
    drag: f64,
    body_force: [f64; 2],
    body: u32,
}

/// Forces on water particle a. AXI: axisymmetric (w̄ ≠ 1, hoop term); VISC:
/// μ > 0; AP: artificial pressure on (ε > 0; with ε = 0 every R is 0).
#[inline(always)]
fn forces_on<const AXI: bool, const VISC: bool, const AP: bool>(e: &ForcesIn, a: usize) -> ParticleForce {
    let (ctx, wp, water, ghost) = (e.ctx, e.wp, e.water, e.ghost);
    let k = ctx.kernel;
    let r2max = k.support_sq;
    let h = k.h;
    let eta2 = 0.01 * h * h;
    let g = ctx.gravity;
    let mu = wp.viscosity;

    let pa = &water.pts[a];
    let eta_a = pa.w * pa.rho;
    let inv_eta_a = 1.0 / eta_a;
    let pair = |pb: &WaterPoint, dx: f64, dz: f64, r2: f64| -> (f64, f64) {
        let (mut ax, mut az) = (0.0, 0.0);
        let r = r2.sqrt();
        let f = k.grad_factor(r);
        let (gx, gz) = corrected_pair([pa.m11, pa.m12, pa.m22], [pb.m11, pb.m12, pb.m22], f * dx, f * dz);
        let (dvx, dvz) = (pa.vx - pb.vx, pa.vz - pb.vz);
        // ×1 in plane strain is exact, so one expression serves both forms
        let inv_wbar = if AXI { 2.0 / (pa.w + pb.w) } else { 1.0 };
        let vdotx = dvx * dx + dvz * dz;
        let inv_r2e = 1.0 / (r2 + eta2);
        let pi = monaghan_inv(wp.av_alpha, wp.av_beta, h, 0.5 * (pa.c + pb.c), 0.5 * (pa.inv_rho + pb.inv_rho), vdotx, inv_r2e);
        // Inside the soil the hydrostatic background p̂ goes in consistent
        // difference form (p̂_b − p̂_a) and only the rest p − p̂ in the symmetric,
        // momentum-conserving form: (p_a − p̂_a) + (p_b − p̂_b) + (p̂_b − p̂_a).
        // The symmetric form's zeroth-order term p_a Σ A ∇W regularises free
        // water, but in the soil the drag stops the particles from relaxing and
        // with the full p it drives spurious seepage (2–3 × Darcy in the U-tube).
        let mut pres = pa.pw + pb.pw - 2.0 * pa.ph;
        if AP {
            let rr = pa.ap + pb.ap;
            if rr > 0.0 {
                pres += (k.w(r) * wp.inv_w_dd).powf(wp.ap_exponent) * rr;
            }
        }
        // per unit mass: A_b (·) / η_a for the pressure, m_b Π / w̄ for viscosity
        let coef = pb.area * pres * inv_eta_a + pb.m * pi * inv_wbar;
        ax -= coef * gx;
        az -= coef * gz;
        if VISC {
            // x_ab·∇W / (r² + η²) ≤ 0: damps the relative velocity
            let visc = pb.m * mu * (pa.n + pb.n) * f * r2 * inv_r2e * pa.inv_rho * pb.inv_rho * inv_wbar;
            ax += visc * dvx;
            az += visc * dvz;
        }
        (ax, az)
    };
    let (mut ax, mut az) = (0.0, 0.0);
    // ghosts of a body's surface: their push is that body's reaction force
    let (mut bfx, mut bfz, mut bo) = (0.0, 0.0, super::walls::NONE);
    e.ww.each(a, &water.pts, &ghost.pts, pa.x, pa.z, r2max, |_, is_ghost, pb, dx, dz, r2| {
        let (x, z) = pair(pb, dx, dz, r2);
        ax += x;
        az += z;
        if is_ghost {
            let body = e.mirrors[pb.mirror as usize].body;
            if body != super::walls::NONE && (bo == super::walls::NONE || bo == body) {
                bo = body;
                bfx += x;
                bfz += z;
            }
        }
    });
    let body_force = [pa.m * bfx, pa.m * bfz];

    let mut drag = 0.0;
    if let Some(((s_real, s_ghost), ws)) = e.soil {
        let mut coupling = |pi: &SoilPoint, dx: f64, dz: f64, r2: f64, real: bool| {
            let (wai, f) = k.w_and_grad(r2.sqrt());
            let (cx, cz) = coupling(ctx, pa, pi, f * dx, f * dz);
            ax += pi.area * cx * inv_eta_a;
            az += pi.area * cz * inv_eta_a;
            if real && pa.k_drag > 0.0 {
                drag += pair_coefficient(ctx, pi, pa, wai);
            }
        };
        ws.each(a, &s_real.pts, &s_ghost.pts, pa.x, pa.z, r2max, |_, g, pi, dx, dz, r2| coupling(pi, dx, dz, r2, !g));
    }
    az -= g;
    if AXI {
        let r = pa.x.abs().max(0.25 * ctx.spacing);
        ax += pa.p / (pa.rho * r);
    }
    ParticleForce { ax, az, drag, body_force, body: bo }
}

/// Apparent density of every real water particle advanced over Δt by its
/// rate from the velocities held in the points (refreshed to t_{n+½}).
/// Also returns, in `kgc`, the gradient correction of the current positions
/// for the next step (one pass fewer per step than a separate correction pass).
pub fn water_continuity(
    ctx: &Ctx,
    wp: &WaterParams,
    water: &PointSet<WaterPoint>,
    ghost: &PointSet<WaterPoint>,
    rho: &mut [f64],
    dt: f64,
    kgc: &mut [[f64; 3]],
    ww: &Neighbours,
    relax_per_s: f64,
) {
    let e = ContinuityIn { ctx, wp, water, ghost, ww, relax_per_s };
    // packing relaxation and δ-SPH are fixed for a run: compiled out of the
    // pair loop when off (same values bitwise)
    let delta_on = wp.delta * ctx.kernel.h * wp.tait.c0 > 0.0;
    let one: fn(&ContinuityIn, usize) -> (f64, [f64; 3]) = match (relax_per_s > 0.0, delta_on, wp.delta_linear) {
        (false, false, _) => continuity_of::<false, false, false>,
        (false, true, false) => continuity_of::<false, true, false>,
        (false, true, true) => continuity_of::<false, true, true>,
        (true, false, _) => continuity_of::<true, false, false>,
        (true, true, false) => continuity_of::<true, true, false>,
        (true, true, true) => continuity_of::<true, true, true>,
    };
    (rho, kgc).into_par_iter().enumerate().with_min_len(256).for_each(|(a, (rho_o, kgc_o))| {
        let (d, m) = one(&e, a);
        *rho_o += dt * d;
        *kgc_o = m;
    });
}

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
pub fn density_gradient(
    ctx: &Ctx,
    water: &mut PointSet<WaterPoint>,
    ghost: &mut PointSet<WaterPoint>,
    out: &mut Vec<[f64; 2]>,
    mirrors: &[super::walls::Mirror],
    ww: &Neighbours,
) {
    let k = ctx.kernel;
    let r2max = k.support_sq;
    out.resize(water.pts.len(), [0.0; 2]);
    {
        let (water, ghost) = (&*water, &*ghost);
        out.par_iter_mut().enumerate().with_min_len(256).for_each(|(a, o)| {
            let pa = &water.pts[a];
            let (mut gx, mut gz) = (0.0, 0.0);
            let mut l = [0.0; 3];
            ww.each(a, &water.pts, &ghost.pts, pa.x, pa.z, r2max, |_, _, pb, dx, dz, r2| {
                let f = k.grad_factor(r2.sqrt());
                let ml = -pb.area * f;
                l[0] += ml * dx * dx;
                l[1] += ml * dx * dz;
                l[2] += ml * dz * dz;
                let d = pb.area * f * dynamic_difference(pa, pb);
                gx += d * dx;
                gz += d * dz;
            });
            let m = super::gradient_correction::correction_from(l);
            *o = [m[0] * gx + m[1] * gz, m[1] * gx + m[2] * gz];
        });
    }
    water.pts.par_iter_mut().zip(out.par_iter()).with_min_len(2048).for_each(|(p, g)| [p.gx, p.gz] = *g);
    ghost.pts.par_iter_mut().with_min_len(2048).for_each(|g| {
        let [sx, sz] = out[g.src as usize];
        let q = &mirrors[g.mirror as usize].q;
        (g.gx, g.gz) = (q[0] * sx + q[1] * sz, q[2] * sx + q[3] * sz);
    });
}

/// Inputs of [`water_continuity`].
struct ContinuityIn<'a> {
    ctx: &'a Ctx<'a>,
    wp: &'a WaterParams,
    water: &'a PointSet<WaterPoint>,
    ghost: &'a PointSet<WaterPoint>,
    ww: &'a Neighbours,
    relax_per_s: f64,
}

/// dρ/dt of particle a and its gradient correction. RELAX: packing
/// relaxation on; DELTA: δ-SPH diffusion on.
#[inline(always)]
fn continuity_of<const RELAX: bool, const DELTA: bool, const LINEAR: bool>(e: &ContinuityIn, a: usize) -> (f64, [f64; 3]) {
    let (ctx, wp, water, ghost, relax_per_s) = (e.ctx, e.wp, e.water, e.ghost, e.relax_per_s);
    let k = ctx.kernel;
    let r2max = k.support_sq;
    let h = k.h;
    let eta2 = 0.01 * h * h;
    let c0_cov = wp.lattice_coverage;
    let c0 = wp.tait.c0;
    let delta_hc = wp.delta * h * c0;
    let pa = &water.pts[a];
    let mut deta = 0.0;
    let mut lap = 0.0;
    let mut cov = 0.0;
    let mut l = [0.0; 3];
    let mut pair = |pb: &WaterPoint, dx: f64, dz: f64, r2: f64| {
        let r = r2.sqrt();
        let f = k.grad_factor(r);
        if RELAX {
            cov += pb.area * k.w(r);
        }
        let ml = -pb.area * f;
        l[0] += ml * dx * dx;
        l[1] += ml * dx * dz;
        l[2] += ml * dz * dz;
        // Plain kernel gradient on purpose: then dρ/dt is the rate of the
        // kernel-sum packing and density stays tied to particle spacing; with
        // the per-particle correction the two drift apart in flow and the
        // water slowly overcompacts (30 % in 20 s of U-tube flow).
        deta += pb.area * f * ((pa.vx - pb.vx) * dx + (pa.vz - pb.vz) * dz);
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
            lap -= 0.5 * (pa.n + pb.n) * pb.area * psi * f * r2 / (r2 + eta2);
        }
    };
    e.ww.each(a, &water.pts, &ghost.pts, pa.x, pa.z, r2max, |_, _, pb, dx, dz, r2| pair(pb, dx, dz, r2));
    let mut d = pa.rho * deta + delta_hc * lap;
    if RELAX {
        // (the list holds the particle itself) relax towards the packing
        // density where the support is full (ramped off between 0.97 and
        // 0.90 C0: free surfaces)
        let full = ((cov / c0_cov - 0.90) / 0.07).clamp(0.0, 1.0);
        d += full * relax_per_s * pa.rho * (cov / c0_cov - 1.0);
    }
    if ctx.axisymmetric {
        d -= pa.rho * pa.vx / pa.x.abs().max(0.25 * ctx.spacing);
    }
    (d, super::gradient_correction::correction_from(l))
}
