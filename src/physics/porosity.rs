//! Porosity seen by water particles and the cross-phase sums
//! (method.md §2, Eq. 30 and its note).
//!
//! n_a = Σ_i A_i n_i W_ai / Σ_i A_i W_ai (Shepard-normalised, so particle
//! disorder inside the soil does not show up as porosity noise), blended to 1
//! as the soil's kernel coverage S = Σ_i A_i W_ai falls from 0.75 to 0.25 above
//! the soil surface (free water has n = 1). Ghost soil particles complete the
//! sums next to walls. The same loop builds the soil moment matrix around each
//! water particle, L^s = Σ_i A_i (x_i − x_a) ⊗ ∇_a W_ai, whose inverse makes the
//! pore-pressure coupling give the water exactly (1 − n_a)∇p̃ even where the
//! soil's kernel is cut at the mudline (see `water_rates`).

use super::points::{Ctx, PhasePoints, SoilPoint, WaterPoint};
use crate::neighbours::Neighbours;
use crate::tensor::Sym2;
use rayon::prelude::*;

/// Coverage below which water is taken as free (n = 1), and above which the
/// Shepard value is used unchanged.
const COVER_FREE: f64 = 0.25;
const COVER_FULL: f64 = 0.75;

#[inline(always)]
fn blend(cover: f64) -> f64 {
    let t = ((cover - COVER_FREE) / (COVER_FULL - COVER_FREE)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Eigenvalue floor of L^s (relative to the lattice value 0.964) below which
/// the inverse is limited: only water with almost no soil around (and n ≈ 1)
/// gets there.
const MOMENT_FLOOR: f64 = 0.2;

/// Inverse of a symmetric 2×2 moment matrix with its eigenvalues floored.
#[inline]
pub fn floored_inverse(l: Sym2) -> Sym2 {
    let (a, b, c) = (l.xx, l.xz, l.zz);
    let (mean, dev) = l.mean_and_deviation();
    let floor = MOMENT_FLOOR * 0.964;
    let (l1, l2) = ((mean + dev).max(floor), (mean - dev).max(floor));
    // eigenvector of l1: (b, l1 − a) or (l1 − c, b)
    let (mut ex, mut ez) = if b.abs() > 1e-300 { (b, mean + dev - a) } else if a >= c { (1.0, 0.0) } else { (0.0, 1.0) };
    let norm = (ex * ex + ez * ez).sqrt();
    ex /= norm;
    ez /= norm;
    // G = (1/l1) e eᵀ + (1/l2) (I − e eᵀ)
    let (i1, i2) = (1.0 / l1, 1.0 / l2);
    Sym2 { xx: i2 + (i1 - i2) * ex * ex, xz: (i1 - i2) * ex * ez, zz: i2 + (i1 - i2) * ez * ez }
}

/// What [`water_porosity`] writes, per water particle.
pub struct WaterPorosityOut<'a> {
    /// Porosity n_a.
    pub porosity: &'a mut [f64],
    /// Real-soil coverage S_a (the drag's normalisation).
    pub s_real: &'a mut [f64],
    /// Inverse soil moment matrix G_a, [xx, xz, zz].
    pub coupling_g: &'a mut [[f64; 3]],
    /// Blend weight χ_a of the Shepard porosity (0 in free water).
    pub mixture: &'a mut [f64],
    /// The apparent densities ρ_a = n_a ρ̃_a, under the mixture continuity of
    /// method.md §2.6: each rescaled by n_a,new / n_a,old, so the intrinsic
    /// density ρ̃ and the pressure do not change when the soil moves past the
    /// particle (a particle leaving the soil takes its free-water volume m/ρ̃
    /// at once, and only the divergence of the mixture's volume flux changes ρ̃).
    pub keep_intrinsic: Option<&'a mut [f64]>,
}

/// Porosity n_a, the real-soil coverage S_a and the inverse soil moment matrix
/// at each water particle at (x, z), from the soil's points and ghosts in the
/// water→soil `list`.
pub fn water_porosity(ctx: &Ctx, soil: PhasePoints<SoilPoint>, (x, z): (&[f64], &[f64]), out: WaterPorosityOut, list: &Neighbours) {
    let WaterPorosityOut { porosity, s_real, coupling_g, mixture, keep_intrinsic } = out;
    let k = ctx.kernel;
    let r2max = k.support_sq;
    let mut empty: [f64; 0] = [];
    let (keep, rho) = match keep_intrinsic {
        Some(r) => (true, r),
        None => (false, &mut empty[..]),
    };
    let run = |(a, (n_out, s_out, g_out, chi)): (usize, (&mut f64, &mut f64, &mut [f64; 3], &mut f64)), rho: Option<&mut f64>| {
        let (xa, za) = (x[a], z[a]);
        let wa = ctx.ring(xa);
        let (mut num, mut den, mut real) = (0.0, 0.0, 0.0);
        let mut l = [0.0; 3];
        let mut add = |p: &SoilPoint, dx: f64, dz: f64, r2: f64| {
            let (wk, f) = k.w_and_grad(r2.sqrt());
            let w = p.area * wk;
            num += w * p.n;
            den += w;
            // the coupling pairs carry w̄/w_a (axisymmetric): weight the moment alike
            let m = -p.area * f * ctx.pair_ring(wa, p.w) / if ctx.axisymmetric { wa } else { 1.0 };
            l[0] += m * dx * dx;
            l[1] += m * dx * dz;
            l[2] += m * dz * dz;
        };
        list.each(a, &soil.real.pts, &soil.ghost.pts, [xa, za], r2max, |_, ghost, p, dx, dz, r2| {
            if !ghost {
                real += p.area * k.w(r2.sqrt()) * ctx.pair_ring(wa, p.w) / if ctx.axisymmetric { wa } else { 1.0 };
            }
            add(p, dx, dz, r2)
        });
        *s_out = real;
        *chi = if den > 0.0 { blend(den) } else { 0.0 };
        let n_new = if den > 0.0 { 1.0 - *chi * (1.0 - num / den) } else { 1.0 };
        if let Some(r) = rho {
            if *n_out > 0.0 {
                *r *= n_new / *n_out;
            }
        }
        *n_out = n_new;
        *g_out = floored_inverse(l.into()).array();
    };
    if keep {
        (porosity, s_real, coupling_g, mixture, rho).into_par_iter().enumerate().with_min_len(256).for_each(|(a, (n, s, g, c, r))| run((a, (n, s, g, c)), Some(r)));
    } else {
        (porosity, s_real, coupling_g, mixture).into_par_iter().enumerate().with_min_len(256).for_each(|(a, t)| run((a, t), None));
    }
}

/// Real-water coverage S_i = Σ_a A_a W_ia at each soil particle at (x, z), and the water
/// pressure interpolated there, p̄_i = Σ A_a p̃_a W / Σ A_a W (ghosts included).
pub fn soil_water_cover(ctx: &Ctx, water: PhasePoints<WaterPoint>, (x, z): (&[f64], &[f64]), s_real: &mut [f64], p_bar: &mut [f64], list: &Neighbours) {
    let k = ctx.kernel;
    let r2max = k.support_sq;
    (s_real, p_bar).into_par_iter().enumerate().with_min_len(256).for_each(|(i, (s, pb))| {
        let (mut sum, mut all, mut psum) = (0.0, 0.0, 0.0);
        let wi = ctx.ring(x[i]);
        list.each(i, &water.real.pts, &water.ghost.pts, [x[i], z[i]], r2max, |_, ghost, p, _, _, r2| {
            let w = p.area * k.w(r2.sqrt());
            if !ghost {
                // drag pairs carry w̄/w_i (axisymmetric): weight the coverage alike
                sum += w * ctx.pair_ring(wi, p.w) / if ctx.axisymmetric { wi } else { 1.0 };
            }
            all += w;
            psum += w * p.p;
        });
        *s = sum;
        *pb = if all > 0.0 { psum / all } else { 0.0 };
    });
}

/// Shepard mean of the pressure around each real water particle, itself and
/// its ghosts included, of the part above the still water's hydrostatic p̂:
/// p̂(z_a) + Σ_b A_b W_ab (p̃_b − p̂_b) / Σ_b A_b W_ab. The pore-pressure
/// coupling takes it on the water side as the soil side takes p̄_i, so both
/// ends of a coupling pair see a smoothed field: with the particle's own p̃_a
/// an odd–even pattern of the pore pressure, which the kernel gradient cannot
/// see, turned into a force wherever the soil around the water particle is
/// one-sided (the mudline). p̂ is taken out so that a kernel cut by a body or
/// a free surface does not shift the hydrostatic part (a plain Shepard mean
/// of ρ̃ g (L − z) there is off by ρ̃ g times the offset of the kernel's
/// centroid). Free water (n = 1, which the coupling multiplies by 1 − n = 0)
/// keeps its own p̃. `hydro` is scratch for p̂ at the real points and ghosts.
pub fn water_pressure_shepard(
    ctx: &Ctx,
    water: PhasePoints<WaterPoint>,
    list: &Neighbours,
    still: &super::eos::StillWater,
    hydro: (&mut Vec<f64>, &mut Vec<f64>),
    out: &mut [f64],
) {
    let k = ctx.kernel;
    let (r2max, w0) = (k.support_sq, k.w(0.0));
    let (pts, ghosts) = (&water.real.pts, &water.ghost.pts);
    let (hr, hg) = hydro;
    hr.resize(pts.len(), 0.0);
    hg.resize(ghosts.len(), 0.0);
    hr.par_iter_mut().zip(pts.par_iter()).with_min_len(1024).for_each(|(h, p)| *h = still.pressure(p.z));
    hg.par_iter_mut().zip(ghosts.par_iter()).with_min_len(1024).for_each(|(h, p)| *h = still.pressure(p.z));
    let (hr, hg) = (&hr[..], &hg[..]);
    out.par_iter_mut().enumerate().with_min_len(256).for_each(|(a, o)| {
        let pa = &pts[a];
        if pa.n == 1.0 {
            *o = pa.p;
            return;
        }
        let own = pa.area * w0;
        let (mut all, mut psum) = (own, own * (pa.p - hr[a]));
        list.each(a, pts, ghosts, [pa.x, pa.z], r2max, |j, ghost, pb, _, _, r2| {
            let w = pb.area * k.w(r2.sqrt());
            all += w;
            psum += w * (pb.p - if ghost { hg[j] } else { hr[j] });
        });
        *o = hr[a] + psum / all;
    });
}

#[cfg(test)]
mod tests {
    use super::floored_inverse;

    #[test]
    fn floored_inverse_is_the_inverse_when_well_conditioned() {
        for l in [[0.964, 0.0, 0.964], [0.8, 0.1, 0.5], [0.5, -0.2, 0.9], [0.3, 0.0, 0.9]] {
            let g = floored_inverse(l.into()).array();
            let p = [g[0] * l[0] + g[1] * l[1], g[0] * l[1] + g[1] * l[2], g[1] * l[1] + g[2] * l[2]];
            assert!((p[0] - 1.0).abs() < 1e-12 && p[1].abs() < 1e-12 && (p[2] - 1.0).abs() < 1e-12, "{l:?} → {p:?}");
        }
        // no soil around: bounded
        let g = floored_inverse([0.0, 0.0, 0.0].into()).array();
        assert!(g[0].is_finite() && g[0] > 0.0 && g[1] == 0.0);
    }
}
