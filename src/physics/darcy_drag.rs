//! Darcy drag between soil and water, integrated semi-implicitly and
//! momentum-conserving (method.md §1 Eq. 9, §2 Eq. 38, §4 note).
//!
//! Per unit mixture volume fd = n² ρ̃f g (vf − vs) / k. Between a soil particle
//! i and a water particle a the pair coefficient is
//! C_ia = w̄ A_i A_a K_a W_ia / max(S_i, S_a)   [kg/s],   K_a = n_a² ρ̃f g / k,
//! (A = particle area, w̄ the pair's mean ring weight, S the Shepard sums of the
//! other phase, which restore the drag per unit volume where kernels are cut by walls).
//!
//! Explicit drag is stable only for Δt < ρ k / (n² ρ̃f g), ~10⁴ times below the
//! CFL step for clay. Instead each pair exchanges the impulse of an implicit
//! (backward Euler) relaxation of its relative velocity, linearised with the
//! particles' total coefficients C_i = Σ_a C_ia, C_a = Σ_i C_ia:
//!
//! J_ia = τ C_ia (v_a − v_i) / (1 + τ (C_i/m_i + C_a/m_a)),   Δv_i += J/m_i, Δv_a −= J/m_a,
//!
//! with velocities already kicked by all other forces. Pairs exchange equal and
//! opposite impulses (momentum is conserved to round-off); every new velocity is a
//! convex combination of the old ones (no overshoot, monotone, stable for any τ);
//! for uniform fields it is exactly backward Euler, whose fixed point is the Darcy
//! terminal velocity Δv = Δa / (K/ρs + K/ρf).
//!
//! The relative velocity of a pair is by default not the raw v_a − v_i but
//! (v_a − ŝ(x_a)) − (v_i − ŝ(x_i)), ŝ the soil velocity interpolated at each
//! particle ([`soil_motion_at_particles`]): two particles up to 2h apart differ
//! in velocity wherever a motion the phases share varies in space, and on the
//! raw difference the stiff drag turned that into a viscosity of order K h².
//! The soil term v_i − ŝ(x_i) in turn makes the stiff drag hold each soil
//! particle to its neighbours' mean, a viscosity on the skeleton's non-affine
//! motion (the clay spudcan ~30 % stronger and rate-dependent); the
//! `water_slip` form, v_a − ŝ(x_a) alone, leaves it out (`soil.drag_velocity`,
//! measured in docs/spudcan.md). Summed over a water particle's pairs, that
//! form dissipates about C_a |v_a − ŝ(x_a)|² (C_ia ∝ A_i W_ia, the weights of ŝ):
//! every particle-scale rearrangement of the pore water relative to the
//! skeleton's smoothed motion, which large deformation needs, is dragged. The
//! `smoothed` form acts on ŵ(x_a) − ŝ(x_a), ŵ the water's own smoothed
//! velocity: the relative velocity of Darcy's law, a field quantity, and
//! neither phase's particle-scale deviation from it.

/// Impulse J [kg m/s] added to the soil particle of the pair (the water particle
/// receives −J), for kick interval τ [s], pair coefficient C_ia [kg/s],
/// relative velocity v_a − v_i, and the two particles' total-coefficient rates
/// C_i/m_i and C_a/m_a [1/s].
#[inline(always)]
pub fn pair_impulse(c_ia: f64, tau: f64, v_water_minus_soil: f64, rate_soil: f64, rate_water: f64) -> f64 {
    tau * c_ia * v_water_minus_soil / (1.0 + tau * (rate_soil + rate_water))
}

/// Drag coefficient per unit mixture volume K = n² ρ̃f g / k [kg/(m³ s)].
#[inline(always)]
pub fn volume_coefficient(porosity: f64, water_density: f64, gravity: f64, permeability: f64) -> f64 {
    porosity * porosity * water_density * gravity / permeability
}

/// One semi-implicit drag update of a bipartite set of pairs (soil index, water
/// index, C_ia), in one velocity component: the reference form used by tests;
/// the solver applies the same [`pair_impulse`] with pairs found on the fly.
pub fn relax_pairs(pairs: &[(usize, usize, f64)], tau: f64, m_s: &[f64], m_f: &[f64], v_s: &mut [f64], v_f: &mut [f64]) {
    let mut c_s = vec![0.0; m_s.len()];
    let mut c_f = vec![0.0; m_f.len()];
    for &(i, a, c) in pairs {
        c_s[i] += c;
        c_f[a] += c;
    }
    let mut dp_s = vec![0.0; m_s.len()];
    let mut dp_f = vec![0.0; m_f.len()];
    for &(i, a, c) in pairs {
        let j = pair_impulse(c, tau, v_f[a] - v_s[i], c_s[i] / m_s[i], c_f[a] / m_f[a]);
        dp_s[i] += j;
        dp_f[a] -= j;
    }
    for i in 0..m_s.len() {
        v_s[i] += dp_s[i] / m_s[i];
    }
    for a in 0..m_f.len() {
        v_f[a] += dp_f[a] / m_f[a];
    }
}

use super::points::{Ctx, PointSet, SoilPoint, WaterPoint};
use rayon::prelude::*;

/// Pair coefficient C_ia [kg/s], written once so that both sides of a pair
/// compute it bit-identically.
#[inline(always)]
pub fn pair_coefficient(ctx: &Ctx, s: &SoilPoint, a: &WaterPoint, w_ia: f64) -> f64 {
    let wbar = if ctx.axisymmetric { 0.5 * (s.w + a.w) } else { 1.0 };
    wbar * s.area * a.area * a.k_drag * w_ia / a.s_real.max(s.s_real)
}

/// Velocities of both phases, already kicked by every other force.
pub struct DragVelocities<'a> {
    pub soil_vx: &'a [f64],
    pub soil_vz: &'a [f64],
    pub water_vx: &'a [f64],
    pub water_vz: &'a [f64],
}

/// Calls f(a, water point, C_ia) for every real water neighbour a of soil
/// particle i that takes drag. With [`water_pairs`] the one definition of the
/// drag pairs, shared by the kick and the refinement's Laplacian.
#[inline(always)]
fn soil_pairs(
    ctx: &Ctx,
    soil: &PointSet<SoilPoint>,
    water: &PointSet<WaterPoint>,
    sw: &crate::neighbours::Neighbours,
    i: usize,
    mut f: impl FnMut(usize, &WaterPoint, f64),
) {
    let k = ctx.kernel;
    let s = &soil.pts[i];
    sw.each_real(i, &water.pts, [s.x, s.z], k.support_sq, |a, pa, _, _, r2| {
        if pa.k_drag > 0.0 {
            f(a, pa, pair_coefficient(ctx, s, pa, k.w(r2.sqrt())));
        }
    });
}

/// Calls f(i, soil point, C_ia) for every real soil neighbour i of water
/// particle a, if a takes drag.
#[inline(always)]
fn water_pairs(
    ctx: &Ctx,
    soil: &PointSet<SoilPoint>,
    water: &PointSet<WaterPoint>,
    ws: &crate::neighbours::Neighbours,
    a: usize,
    mut f: impl FnMut(usize, &SoilPoint, f64),
) {
    let k = ctx.kernel;
    let pa = &water.pts[a];
    if pa.k_drag > 0.0 {
        ws.each_real(a, &soil.pts, [pa.x, pa.z], k.support_sq, |i, s, _, _, r2| f(i, s, pair_coefficient(ctx, s, pa, k.w(r2.sqrt()))));
    }
}

/// The soil velocity interpolated (Shepard, real soil) at every soil and every
/// water particle, ŝ(x). The drag of a pair then acts on
/// (v_a − ŝ(x_a)) − (v_i − ŝ(x_i)): the raw v_a − v_i less the increment of the
/// soil's smooth motion between the two particles. A motion both phases share
/// leaves nothing (exactly for a quadratic field on a common lattice: the
/// interpolation error is the same at every site), a uniform relative velocity
/// is taken whole, and so is a particle's own slip. On the raw v_a − v_i the
/// drag also resists a shared motion wherever it varies within a kernel, a
/// viscosity of order n² ρ̃f g h² / k (10⁹ Pa·s for the clay) that the pair
/// formula caps at about ρ h²/τ and backward Euler makes exact (it locks).
pub fn soil_motion_at_particles(
    soil: &PointSet<SoilPoint>,
    water: &PointSet<WaterPoint>,
    v: &DragVelocities,
    kernel: &crate::kernel::Wendland2D,
    ss: &crate::neighbours::Neighbours,
    ws: &crate::neighbours::Neighbours,
    out: SoilMotion<'_>,
) {
    let SoilMotion { at_soil, at_water } = out;
    // the soil's Shepard mean in particle k's list `nbr` (its own velocity if the list holds no soil)
    let interpolate = |nbr: &crate::neighbours::Neighbours, k: usize, at: [f64; 2], own: [f64; 2]| {
        shepard_velocity(nbr, k, &soil.pts, |q| q.area, (v.soil_vx, v.soil_vz), at, kernel).unwrap_or(own)
    };
    if let Some(at_soil) = at_soil {
        at_soil.par_iter_mut().enumerate().with_min_len(128).for_each(|(i, out)| {
            let s = &soil.pts[i];
            *out = interpolate(ss, i, [s.x, s.z], [v.soil_vx[i], v.soil_vz[i]]);
        });
    }
    at_water.par_iter_mut().enumerate().with_min_len(128).for_each(|(a, out)| {
        let pa = &water.pts[a];
        let own = [v.water_vx[a], v.water_vz[a]];
        *out = if pa.k_drag > 0.0 { interpolate(ws, a, [pa.x, pa.z], own) } else { own };
    });
}

/// Where [`soil_motion_at_particles`] writes ŝ: at each soil particle (if
/// asked for; only [`Relative::Corrected`] reads it) and at each water particle.
pub struct SoilMotion<'a> {
    pub at_soil: Option<&'a mut [[f64; 2]]>,
    pub at_water: &'a mut [[f64; 2]],
}

/// The relative velocity the drag of a pair (i, a) acts on (`soil.drag_velocity`),
/// with ŝ the soil velocity interpolated by [`soil_motion_at_particles`].
#[derive(Clone, Copy)]
pub enum Relative<'a> {
    /// v_a − v_i.
    Raw,
    /// (v_a − ŝ(x_a)) − (v_i − ŝ(x_i)).
    Corrected { at_soil: &'a [[f64; 2]], at_water: &'a [[f64; 2]] },
    /// v_a − ŝ(x_a): the water particle's slip past the skeleton's smoothed
    /// motion; a soil particle's own deviation from it takes no drag.
    WaterSlip { at_water: &'a [[f64; 2]] },
    /// ŵ(x_a) − ŝ(x_a): the two phases' smoothed motions at the water
    /// particle ([`water_motion_at_particles`]), the relative velocity of
    /// Darcy's law; neither phase's particle-scale deviation takes drag.
    Smoothed { at_water: &'a [[f64; 2]], water_at_water: &'a [[f64; 2]] },
}

/// Shepard mean Σ A_j W_kj v_j / Σ A_j W_kj of the velocities (vx, vz) of
/// the real points `pts` in the list `nbr` of particle k at `at`, or None if
/// the list holds none of them.
#[inline]
fn shepard_velocity<P: super::points::HasPos>(
    nbr: &crate::neighbours::Neighbours,
    k: usize,
    pts: &[P],
    area: impl Fn(&P) -> f64,
    (vx, vz): (&[f64], &[f64]),
    at: [f64; 2],
    kernel: &crate::kernel::Wendland2D,
) -> Option<[f64; 2]> {
    let (mut sw, mut sx, mut sz) = (0.0, 0.0, 0.0);
    nbr.each_real(k, pts, at, kernel.support_sq, |j, q, _, _, r2| {
        let w = area(q) * kernel.w(r2.sqrt());
        (sw, sx, sz) = (sw + w, sx + w * vx[j], sz + w * vz[j]);
    });
    (sw > 0.0).then(|| [sx / sw, sz / sw])
}

/// The water velocity interpolated (Shepard over the real water, the
/// particle itself included: a list within one set holds its own particle)
/// at every water particle that takes drag, ŵ(x_a); a particle without drag
/// keeps its own velocity.
pub fn water_motion_at_particles(
    water: &PointSet<WaterPoint>,
    v: &DragVelocities,
    kernel: &crate::kernel::Wendland2D,
    ww: &crate::neighbours::Neighbours,
    out: &mut [[f64; 2]],
) {
    out.par_iter_mut().enumerate().with_min_len(128).for_each(|(a, o)| {
        let pa = &water.pts[a];
        let own = [v.water_vx[a], v.water_vz[a]];
        *o = if pa.k_drag > 0.0 { shepard_velocity(ww, a, &water.pts, |q| q.area, (v.water_vx, v.water_vz), [pa.x, pa.z], kernel).unwrap_or(own) } else { own };
    });
}

/// What the drag of a step acts between: the packed points, each particle's
/// total drag coefficient from the force pass, the velocities kicked by every
/// other force, and the soil→water and water→soil lists.
#[derive(Clone, Copy)]
pub struct DragPairs<'a> {
    pub ctx: &'a Ctx<'a>,
    pub soil: &'a PointSet<SoilPoint>,
    pub water: &'a PointSet<WaterPoint>,
    pub soil_drag_total: &'a [f64],
    pub water_drag_total: &'a [f64],
    pub v: &'a DragVelocities<'a>,
    pub sw: &'a crate::neighbours::Neighbours,
    pub ws: &'a crate::neighbours::Neighbours,
}

/// The velocity changes the drag computes [m/s]: (x, z) of each soil and
/// each water particle.
pub struct DragChange<'a> {
    pub soil: (&'a mut [f64], &'a mut [f64]),
    pub water: (&'a mut [f64], &'a mut [f64]),
}

/// Velocity changes of one semi-implicit drag update over τ, gathered pair by
/// pair from both sides (real particles only; ghosts exchange no drag).
pub fn drag_kick(pairs: &DragPairs<'_>, tau: f64, out: DragChange<'_>, relative: Relative) {
    let DragPairs { ctx, soil, water, soil_drag_total, water_drag_total, v, sw, ws } = *pairs;
    let DragChange { soil: soil_dv, water: water_dv } = out;
    // relative velocity of the pair (the same value from both sides)
    let dv = |i: usize, a: usize| match relative {
        Relative::Raw => (v.water_vx[a] - v.soil_vx[i], v.water_vz[a] - v.soil_vz[i]),
        Relative::Corrected { at_soil: si, at_water: sa } => (
            (v.water_vx[a] - sa[a][0]) - (v.soil_vx[i] - si[i][0]),
            (v.water_vz[a] - sa[a][1]) - (v.soil_vz[i] - si[i][1]),
        ),
        Relative::WaterSlip { at_water: sa } => (v.water_vx[a] - sa[a][0], v.water_vz[a] - sa[a][1]),
        Relative::Smoothed { at_water: sa, water_at_water: wa } => (wa[a][0] - sa[a][0], wa[a][1] - sa[a][1]),
    };
    (soil_dv.0, soil_dv.1).into_par_iter().enumerate().with_min_len(128).for_each(|(i, (dvx, dvz))| {
        let s = &soil.pts[i];
        let rate_s = soil_drag_total[i] / s.m;
        let (mut jx, mut jz) = (0.0, 0.0);
        soil_pairs(ctx, soil, water, sw, i, |a, pa, c| {
            let rate_a = water_drag_total[a] / pa.m;
            let (rx, rz) = dv(i, a);
            jx += pair_impulse(c, tau, rx, rate_s, rate_a);
            jz += pair_impulse(c, tau, rz, rate_s, rate_a);
        });
        *dvx = jx / s.m;
        *dvz = jz / s.m;
    });
    (water_dv.0, water_dv.1).into_par_iter().enumerate().with_min_len(128).for_each(|(a, (dvx, dvz))| {
        let pa = &water.pts[a];
        if pa.k_drag <= 0.0 {
            *dvx = 0.0;
            *dvz = 0.0;
            return;
        }
        let rate_a = water_drag_total[a] / pa.m;
        let (mut jx, mut jz) = (0.0, 0.0);
        water_pairs(ctx, soil, water, ws, a, |i, s, c| {
            let rate_s = soil_drag_total[i] / s.m;
            let (rx, rz) = dv(i, a);
            jx += pair_impulse(c, tau, rx, rate_s, rate_a);
            jz += pair_impulse(c, tau, rz, rate_s, rate_a);
        });
        *dvx = -jx / pa.m;
        *dvz = -jz / pa.m;
    });
}

/// The pair formula above is exact for relative velocities that are uniform
/// over a kernel, but damps a particle-scale mode only by a factor of about
/// C_a/m_a / (C_i/m_i + C_a/m_a) per step, so under stiff drag a residual of
/// order τ Δa survives where Darcy allows Δa m/C. [`DragRefine`] removes it:
/// preconditioned conjugate gradients on the backward-Euler system
///
///   (M + τ L) v' = M v*,   (L v)_i = Σ_a C_ia (v_i − v_a),  (L v)_a = Σ_i C_ia (v_a − v_i),
///
/// started from the pair formula's result (smooth modes already exact),
/// Jacobi-preconditioned by M + τ C, with the search directions projected so
/// that Σ m Δv = 0 (momentum is conserved to round-off at every iteration, not
/// only at convergence). L is symmetric because both sides of a pair compute
/// C_ia bit-identically.
#[derive(Clone, Debug, Default)]
pub struct DragRefine {
    // soil entries first, then water; two velocity components each
    m: Vec<f64>,
    d: Vec<f64>,
    vx: Vec<f64>,
    vz: Vec<f64>,
    rx: Vec<f64>,
    rz: Vec<f64>,
    zx: Vec<f64>,
    zz: Vec<f64>,
    px: Vec<f64>,
    pz: Vec<f64>,
    qx: Vec<f64>,
    qz: Vec<f64>,
    /// Iterations of the last solve.
    pub iterations: usize,
    /// Largest |z| (preconditioned residual, m/s) at the start and at the end of the last solve.
    pub residual_start_m_s: f64,
    pub residual_end_m_s: f64,
}

/// y = L v (both components, soil entries first, then water), L the drag
/// Laplacian of the real soil–water pairs.
fn drag_laplacian(pairs: &DragPairs<'_>, (vx, vz): (&[f64], &[f64]), (yx, yz): (&mut [f64], &mut [f64])) {
    let DragPairs { ctx, soil, water, sw, ws, .. } = *pairs;
    let ns = soil.pts.len();
    let (ysx, ywx) = yx.split_at_mut(ns);
    let (ysz, ywz) = yz.split_at_mut(ns);
    (ysx, ysz).into_par_iter().enumerate().with_min_len(128).for_each(|(i, (ox, oz))| {
        let (mut ax, mut az) = (0.0, 0.0);
        soil_pairs(ctx, soil, water, sw, i, |a, _, c| {
            ax += c * (vx[i] - vx[ns + a]);
            az += c * (vz[i] - vz[ns + a]);
        });
        *ox = ax;
        *oz = az;
    });
    (ywx, ywz).into_par_iter().enumerate().with_min_len(128).for_each(|(a, (ox, oz))| {
        let (mut ax, mut az) = (0.0, 0.0);
        water_pairs(ctx, soil, water, ws, a, |i, _, c| {
            ax += c * (vx[ns + a] - vx[i]);
            az += c * (vz[ns + a] - vz[i]);
        });
        *ox = ax;
        *oz = az;
    });
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.par_iter().zip(b).with_min_len(4096).map(|(x, y)| x * y).sum()
}

fn max_abs(a: &[f64]) -> f64 {
    a.par_iter().with_min_len(4096).map(|x| x.abs()).reduce(|| 0.0, f64::max)
}

impl DragRefine {
    /// Refines the velocity changes `soil_dv`, `water_dv` of [`drag_kick`]
    /// (velocities `v` already kicked by every other force) towards the
    /// backward-Euler solution, until the preconditioned residual is below
    /// `tol_m_s` or after `max_iterations`.
    pub fn solve(&mut self, pairs: &DragPairs<'_>, tau: f64, out: DragChange<'_>, tol_m_s: f64, max_iterations: usize) {
        let DragPairs { soil, water, soil_drag_total, water_drag_total, v, .. } = *pairs;
        let DragChange { soil: soil_dv, water: water_dv } = out;
        let (ns, nw) = (soil.pts.len(), water.pts.len());
        let n = ns + nw;
        for b in [&mut self.m, &mut self.d, &mut self.vx, &mut self.vz, &mut self.rx, &mut self.rz, &mut self.zx, &mut self.zz, &mut self.px, &mut self.pz, &mut self.qx, &mut self.qz] {
            b.resize(n, 0.0);
        }
        for i in 0..ns {
            self.m[i] = soil.pts[i].m;
            self.d[i] = soil.pts[i].m + tau * soil_drag_total[i];
            self.vx[i] = v.soil_vx[i] + soil_dv.0[i];
            self.vz[i] = v.soil_vz[i] + soil_dv.1[i];
        }
        for a in 0..nw {
            let m = water.pts[a].m;
            self.m[ns + a] = m;
            self.d[ns + a] = m + if water.pts[a].k_drag > 0.0 { tau * water_drag_total[a] } else { 0.0 };
            self.vx[ns + a] = v.water_vx[a] + water_dv.0[a];
            self.vz[ns + a] = v.water_vz[a] + water_dv.1[a];
        }
        let total_mass: f64 = self.m.iter().sum();
        // r = M v* − (M + τL) v' = −M δ − τ L v'
        drag_laplacian(pairs, (&self.vx, &self.vz), (&mut self.qx, &mut self.qz));
        for k in 0..n {
            let (dx, dz) = if k < ns { (soil_dv.0[k], soil_dv.1[k]) } else { (water_dv.0[k - ns], water_dv.1[k - ns]) };
            self.rx[k] = -self.m[k] * dx - tau * self.qx[k];
            self.rz[k] = -self.m[k] * dz - tau * self.qz[k];
        }
        let precondition = |r: &[f64], z: &mut [f64], m: &[f64], d: &[f64]| {
            z.par_iter_mut().zip(r).zip(d).with_min_len(4096).for_each(|((z, r), d)| *z = r / d);
            // project out the momentum: Σ m z = 0
            let mean = dot(m, z) / total_mass;
            z.par_iter_mut().with_min_len(4096).for_each(|z| *z -= mean);
        };
        precondition(&self.rx, &mut self.zx, &self.m, &self.d);
        precondition(&self.rz, &mut self.zz, &self.m, &self.d);
        self.residual_start_m_s = max_abs(&self.zx).max(max_abs(&self.zz));
        self.residual_end_m_s = self.residual_start_m_s;
        self.iterations = 0;
        if self.residual_start_m_s <= tol_m_s {
            return;
        }
        self.px.copy_from_slice(&self.zx);
        self.pz.copy_from_slice(&self.zz);
        let (mut rzx, mut rzz) = (dot(&self.rx, &self.zx), dot(&self.rz, &self.zz));
        while self.iterations < max_iterations {
            self.iterations += 1;
            // q = (M + τ L) p
            drag_laplacian(pairs, (&self.px, &self.pz), (&mut self.qx, &mut self.qz));
            for k in 0..n {
                self.qx[k] = self.m[k] * self.px[k] + tau * self.qx[k];
                self.qz[k] = self.m[k] * self.pz[k] + tau * self.qz[k];
            }
            let (pqx, pqz) = (dot(&self.px, &self.qx), dot(&self.pz, &self.qz));
            let ax = if pqx > 0.0 { rzx / pqx } else { 0.0 };
            let az = if pqz > 0.0 { rzz / pqz } else { 0.0 };
            for k in 0..n {
                self.vx[k] += ax * self.px[k];
                self.vz[k] += az * self.pz[k];
                self.rx[k] -= ax * self.qx[k];
                self.rz[k] -= az * self.qz[k];
            }
            precondition(&self.rx, &mut self.zx, &self.m, &self.d);
            precondition(&self.rz, &mut self.zz, &self.m, &self.d);
            self.residual_end_m_s = max_abs(&self.zx).max(max_abs(&self.zz));
            if self.residual_end_m_s <= tol_m_s {
                break;
            }
            let (nx, nz) = (dot(&self.rx, &self.zx), dot(&self.rz, &self.zz));
            let (bx, bz) = (if rzx > 0.0 { nx / rzx } else { 0.0 }, if rzz > 0.0 { nz / rzz } else { 0.0 });
            (rzx, rzz) = (nx, nz);
            for k in 0..n {
                self.px[k] = self.zx[k] + bx * self.px[k];
                self.pz[k] = self.zz[k] + bz * self.pz[k];
            }
        }
        for i in 0..ns {
            soil_dv.0[i] = self.vx[i] - v.soil_vx[i];
            soil_dv.1[i] = self.vz[i] - v.soil_vz[i];
        }
        for a in 0..nw {
            water_dv.0[a] = self.vx[ns + a] - v.water_vx[a];
            water_dv.1[a] = self.vz[ns + a] - v.water_vz[a];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A random bipartite neighbourhood of soil and water particles on a line.
    fn setup(seed: &mut u64, n: usize) -> (Vec<(usize, usize, f64)>, Vec<f64>, Vec<f64>) {
        let m_s: Vec<f64> = (0..n).map(|_| 1.0 + lcg(seed)).collect();
        let m_f: Vec<f64> = (0..n).map(|_| 0.3 + 0.4 * lcg(seed)).collect();
        let mut pairs = Vec::new();
        for i in 0..n {
            for a in i.saturating_sub(3)..(i + 4).min(n) {
                let d = (i as f64 - a as f64).abs() / 3.5;
                pairs.push((i, a, (1.0 - d).powi(4) * (4.0 * d + 1.0) * (0.5 + lcg(seed))));
            }
        }
        (pairs, m_s, m_f)
    }

    /// Δt·C/ρ = 1e4: the update conserves momentum to round-off, respects the
    /// maximum principle (no new extremes) and relaxes monotonically.
    #[test]
    fn stiff_drag_is_stable_monotone_and_conservative() {
        let mut seed = 99;
        let (pairs, m_s, m_f) = setup(&mut seed, 40);
        // scale coefficients so that τ C_i / m_i ≈ 1e4
        let mut c_s = vec![0.0; m_s.len()];
        for &(i, _, c) in &pairs {
            c_s[i] += c;
        }
        let mean_rate: f64 = c_s.iter().zip(&m_s).map(|(c, m)| c / m).sum::<f64>() / m_s.len() as f64;
        let tau = 1.0e-3;
        let scale = 1.0e4 / (tau * mean_rate);
        let pairs: Vec<_> = pairs.iter().map(|&(i, a, c)| (i, a, c * scale)).collect();
        let mut v_s: Vec<f64> = (0..40).map(|_| lcg(&mut seed) - 0.5).collect();
        let mut v_f: Vec<f64> = (0..40).map(|_| 2.0 * lcg(&mut seed) - 1.0).collect();
        let p0: f64 = v_s.iter().zip(&m_s).map(|(v, m)| v * m).sum::<f64>()
            + v_f.iter().zip(&m_f).map(|(v, m)| v * m).sum::<f64>();
        let scale_p: f64 = m_s.iter().chain(&m_f).sum::<f64>();
        let mut spread_prev = f64::INFINITY;
        for step in 0..50 {
            let lo = v_s.iter().chain(&v_f).cloned().fold(f64::INFINITY, f64::min);
            let hi = v_s.iter().chain(&v_f).cloned().fold(f64::NEG_INFINITY, f64::max);
            relax_pairs(&pairs, tau, &m_s, &m_f, &mut v_s, &mut v_f);
            let lo2 = v_s.iter().chain(&v_f).cloned().fold(f64::INFINITY, f64::min);
            let hi2 = v_s.iter().chain(&v_f).cloned().fold(f64::NEG_INFINITY, f64::max);
            assert!(lo2 >= lo - 1e-14 && hi2 <= hi + 1e-14, "step {step}: new extreme");
            assert!(hi2 - lo2 <= spread_prev + 1e-14, "spread grew");
            spread_prev = hi2 - lo2;
            let p: f64 = v_s.iter().zip(&m_s).map(|(v, m)| v * m).sum::<f64>()
                + v_f.iter().zip(&m_f).map(|(v, m)| v * m).sum::<f64>();
            assert!((p - p0).abs() < 1e-13 * scale_p, "momentum drift {}", p - p0);
        }
        // relative velocity of every pair ends small and without sign flips
        for &(i, a, _) in &pairs {
            assert!((v_f[a] - v_s[i]).abs() < 0.2);
        }
    }

    /// `soil.drag_substeps`: a water particle pushed by a force its soil
    /// neighbours do not feel keeps a steady slip of order τ Δa under stiff
    /// drag (the pair formula's locality); N sub-intervals of kick and drag
    /// divide it by N, and uniform fields keep the Darcy terminal velocity.
    #[test]
    fn substeps_divide_the_particle_scale_slip() {
        let mut seed = 7;
        let n = 40;
        let (pairs, m_s, m_f) = setup(&mut seed, n);
        let mut c_s = vec![0.0; n];
        for &(i, _, c) in &pairs {
            c_s[i] += c;
        }
        let tau = 1.0e-3;
        let mean_rate: f64 = c_s.iter().zip(&m_s).map(|(c, m)| c / m).sum::<f64>() / n as f64;
        let pairs: Vec<_> = pairs.iter().map(|&(i, a, c)| (i, a, c * 1.0e4 / (tau * mean_rate))).collect();
        let pushed = n / 2;
        let push = 10.0; // extra acceleration of one water particle [m/s²]
        let slip = |substeps: usize| {
            let (mut v_s, mut v_f) = (vec![0.0; n], vec![0.0; n]);
            for _ in 0..200 {
                for _ in 0..substeps {
                    let t = tau / substeps as f64;
                    v_f[pushed] += t * push;
                    relax_pairs(&pairs, t, &m_s, &m_f, &mut v_s, &mut v_f);
                }
            }
            // against the mass-weighted mean of its soil neighbours
            let (mut sw, mut sv) = (0.0, 0.0);
            for &(i, a, c) in &pairs {
                if a == pushed {
                    sw += c;
                    sv += c * v_s[i];
                }
            }
            v_f[pushed] - sv / sw
        };
        let (s1, s4) = (slip(1), slip(4));
        // Darcy for this push is push m_f / C_a ≈ 1e-7 × τ push: the pair formula's slip is of order τ push
        assert!(s1 > 0.1 * tau * push && s1 < tau * push, "one interval: slip {s1:.3e} m/s, τ Δa = {:.3e}", tau * push);
        assert!((s4 / s1 - 0.25).abs() < 0.05, "four intervals: slip {s4:.3e} against {s1:.3e} m/s (ratio {:.3})", s4 / s1);

        // uniform fields: N sub-intervals still end on the Darcy terminal velocity
        let (ks, kf) = (5.0e4, 2.0e5);
        let (ms, mf) = (2.0f64, 0.5f64);
        let c = ks * ms;
        let (mut vs, mut vf) = (0.0f64, 0.0f64);
        for _ in 0..200 {
            for _ in 0..4 {
                let t = tau / 4.0;
                vs -= t;
                vf += 3.0 * t;
                let j = pair_impulse(c, t, vf - vs, c / ms, c / mf);
                vs += j / ms;
                vf -= j / mf;
            }
        }
        let expected = 4.0 / (ks + kf);
        assert!(((vf - vs) - expected).abs() < 1e-12, "{} vs {expected}", vf - vs);
    }

    /// Uniform fields: exactly backward Euler, so a constant difference of other
    /// accelerations gives the Darcy terminal relative velocity at any τ.
    #[test]
    fn terminal_velocity_is_darcy() {
        let (ks, kf) = (5.0e4, 2.0e5); // C/m of soil and water [1/s]
        let tau = 1.0e-3; // τ·C/m = 50 and 200
        let (a_s, a_f) = (-1.0, 3.0); // other accelerations [m/s²]
        let (mut vs, mut vf) = (0.0f64, 0.0f64);
        let (ms, mf) = (2.0f64, 0.5f64);
        let c = ks * ms;
        assert!((c - kf * mf).abs() < 1e-9);
        for _ in 0..200 {
            vs += tau * a_s;
            vf += tau * a_f;
            let j = pair_impulse(c, tau, vf - vs, c / ms, c / mf);
            vs += j / ms;
            vf -= j / mf;
        }
        let expected = (a_f - a_s) / (ks + kf);
        assert!(((vf - vs) - expected).abs() < 1e-12, "{} vs {expected}", vf - vs);
    }
}
