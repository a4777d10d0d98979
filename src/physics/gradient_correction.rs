//! Kernel gradient correction (Bonet & Lok 1999), symmetrised so that pair
//! forces stay equal and opposite.
//!
//! With h = 1.2 Δd the Wendland C2 kernel's discrete gradient is not first-order
//! consistent: on a square lattice Σ_b A_b (x_b − x_a) ⊗ ∇_a W_ab = 0.964 I, so
//! every gradient (pressure, stress divergence, strain rate, continuity) is 3.6 %
//! short and a column at rest cannot hold its hydrostatic state. Each particle
//! gets L_a = Σ_b A_b (x_b − x_a) ⊗ ∇_a W_ab over its own phase (ghosts included)
//! and M_a = L_a⁻¹; pair terms use ½(M_a + M_b) ∇W (antisymmetric, so momentum is
//! conserved), the soil's strain rate uses M_a ∇W; water continuity keeps the
//! plain gradient (see `water_rates`). Where the kernel is cut by a free
//! surface L is nearly singular; there M blends to the identity as the smaller
//! eigenvalue of L falls from 0.85 to 0.6.

use super::points::{Ctx, HasCorrection, HasVel, PointSet};
use crate::tensor::Sym2;
use rayon::prelude::*;

const LAMBDA_FULL: f64 = 0.85;
const LAMBDA_NONE: f64 = 0.6;

/// M from L, blended to I where L is poorly conditioned.
#[inline]
pub fn correction_from(l: Sym2) -> Sym2 {
    let (mean, dev) = l.mean_and_deviation();
    let lmin = mean - dev;
    let t = ((lmin - LAMBDA_NONE) / (LAMBDA_FULL - LAMBDA_NONE)).clamp(0.0, 1.0);
    let beta = t * t * (3.0 - 2.0 * t);
    if beta == 0.0 {
        return Sym2::IDENTITY;
    }
    let inv = l.inverse();
    Sym2 { xx: beta * inv.xx + (1.0 - beta), xz: beta * inv.xz, zz: beta * inv.zz + (1.0 - beta) }
}

/// Computes M for the real points of `set` (neighbours: `set` and `ghost`), then
/// copies it to the ghosts (M' = Q M Qᵀ with the mirror's Q).
pub fn update<P: HasCorrection + HasVel + Copy + Send + Sync>(
    ctx: &Ctx,
    set: &mut PointSet<P>,
    ghost: &mut PointSet<P>,
    scratch: &mut Vec<[f64; 3]>,
    mirrors: &[super::walls::Mirror],
    list: &crate::neighbours::Neighbours,
) {
    let k = ctx.kernel;
    let r2max = k.support_sq;
    scratch.clear();
    {
        let (set, ghost) = (&*set, &*ghost);
        scratch.par_extend(set.pts.par_iter().enumerate().with_min_len(512).map(|(a, pa)| {
            let mut l = [0.0; 3];
            let mut add = |pb: &P, dx: f64, dz: f64, r2: f64| {
                // (x_b − x_a) ⊗ ∇_a W = −F x_ab ⊗ x_ab
                let f = -pb.area() * k.grad_factor(r2.sqrt());
                l[0] += f * dx * dx;
                l[1] += f * dx * dz;
                l[2] += f * dz * dz;
            };
            list.each(a, &set.pts, &ghost.pts, [pa.x(), pa.z()], r2max, |_, _, pb, dx, dz, r2| add(pb, dx, dz, r2));
            correction_from(l.into()).array()
        }));
    }
    set.pts.par_iter_mut().zip(scratch.par_iter()).with_min_len(2048).for_each(|(p, m)| p.set_m(*m));
    let real = &set.pts;
    ghost.pts.par_iter_mut().with_min_len(2048).for_each(|g| {
        let m = real.get(g.src()).map_or([1.0, 0.0, 1.0], |r| r.m());
        g.set_m(mirrors[g.mirror()].q.congruence(m.into()).array());
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_in_the_bulk_identity_at_a_free_surface() {
        let m = correction_from([0.9638, 0.0, 0.9638].into()).array();
        assert!((m[0] * 0.9638 - 1.0).abs() < 1e-12 && m[1] == 0.0);
        let l = [0.98, 0.05, 0.95];
        let m = correction_from(l.into()).array();
        // M L = I
        assert!((m[0] * l[0] + m[1] * l[1] - 1.0).abs() < 1e-12);
        assert!((m[0] * l[1] + m[1] * l[2]).abs() < 1e-12);
        assert_eq!(correction_from([0.5, 0.0, 0.96].into()), Sym2::IDENTITY);
    }
}
