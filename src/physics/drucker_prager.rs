//! Drucker–Prager elastoplasticity with non-associated flow and the Jaumann
//! stress rate (method.md §1, Eqs. 13–20, after Bui et al. 2008).
//!
//! σ̇ = σ·ω̇ᵀ + ω̇·σ (Jaumann) + 2G ė + K ε̇kk δ − λ̇ [3Kβ δ + (G/√J2) s],
//! λ̇ = [3αφ K ε̇kk + (G/√J2) s:ε̇] / [9 αφ β K + G] on the yield surface,
//! f = αφ I1 + √J2 − kc with I1 the trace (the paper's "/3" is a typo),
//! αφ = tanφ/√(9 + 12 tan²φ), kc = 3c/√(9 + 12 tan²φ), plastic potential
//! g = β I1 + √J2.
//!
//! β: with the paper's printed form (9K sinψ, 27αφK sinψ) β = 3 sinψ, nine
//! times the Drucker–Prager potential matched to ψ the way αφ is to φ,
//! β = αψ = tanψ/√(9 + 12 tan²ψ) (Bui et al. 2008). With β = 3 sinψ the
//! paper's sand (ψ = 4.5°) dilates like a matched ψ of about 50°: under a
//! spudcan it locks (2 MPa at d/D = 0.04) and the pore water cavitates. The
//! matched form is the default ([`FlowRule::Matched`]); the printed one stays
//! selectable.
//! After each update, states beyond the apex are shifted to it (tension
//! cracking) and states outside the cone are scaled back onto it.
//!
//! Stress is tension positive, a [`Sym3`] whose hh is the out-of-plane
//! (plane strain) or hoop (axisymmetric) component.

use crate::tensor::Sym3;
use serde::{Deserialize, Serialize};

/// How the dilatancy angle enters the plastic potential g = β I1 + √J2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FlowRule {
    /// β = tanψ/√(9 + 12 tan²ψ), matched like αφ (Bui et al. 2008).
    #[default]
    Matched,
    /// β = 3 sinψ, as printed in Wu et al. (2018) Eq. 13/18.
    PaperSin,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DruckerPrager {
    /// αφ [-].
    pub alpha_phi: f64,
    /// kc / c = 3/√(9 + 12 tan²φ) [-].
    pub kc_per_cohesion: f64,
    /// β of the plastic potential g = β I1 + √J2 [-].
    pub beta: f64,
    /// Poisson's ratio (moduli follow each particle's E).
    pub poisson: f64,
}

/// Invariants of a stress state.
#[derive(Clone, Copy, Debug)]
pub struct Invariants {
    /// I1 = trace [Pa].
    pub i1: f64,
    /// √J2 [Pa].
    pub sqrt_j2: f64,
    /// Deviator.
    pub s: Sym3,
}

#[inline(always)]
pub fn invariants(sig: &Sym3) -> Invariants {
    let i1 = sig.trace();
    let m = i1 / 3.0;
    let s = Sym3 { xx: sig.xx - m, zz: sig.zz - m, xz: sig.xz, hh: sig.hh - m };
    let j2 = 0.5 * (s.xx * s.xx + s.zz * s.zz + s.hh * s.hh) + s.xz * s.xz;
    Invariants { i1, sqrt_j2: j2.max(0.0).sqrt(), s }
}

/// Shear and bulk modulus from E and ν (Eqs. 16, 17).
#[inline(always)]
pub fn moduli(youngs: f64, poisson: f64) -> (f64, f64) {
    (youngs / (2.0 * (1.0 + poisson)), youngs / (3.0 * (1.0 - 2.0 * poisson)))
}

impl DruckerPrager {
    pub fn new(friction_angle_deg: f64, dilatancy_angle_deg: f64, poisson: f64) -> Self {
        Self::with_flow_rule(friction_angle_deg, dilatancy_angle_deg, poisson, FlowRule::Matched)
    }

    pub fn with_flow_rule(friction_angle_deg: f64, dilatancy_angle_deg: f64, poisson: f64, rule: FlowRule) -> Self {
        let t = friction_angle_deg.to_radians().tan();
        let d = (9.0 + 12.0 * t * t).sqrt();
        let psi = dilatancy_angle_deg.to_radians();
        let beta = match rule {
            FlowRule::Matched => psi.tan() / (9.0 + 12.0 * psi.tan() * psi.tan()).sqrt(),
            FlowRule::PaperSin => 3.0 * psi.sin(),
        };
        Self { alpha_phi: t / d, kc_per_cohesion: 3.0 / d, beta, poisson }
    }

    /// Yield function f = αφ I1 + √J2 − kc [Pa].
    #[inline(always)]
    pub fn yield_function(&self, sig: &Sym3, cohesion: f64) -> f64 {
        let inv = invariants(sig);
        self.alpha_phi * inv.i1 + inv.sqrt_j2 - self.kc_per_cohesion * cohesion
    }

    /// Stress rate and plastic multiplier rate for strain rate `eps`
    /// and spin ω̇^xz = ½(∂vx/∂z − ∂vz/∂x).
    #[inline(always)]
    pub fn stress_rate(&self, sig: &Sym3, eps: &Sym3, spin_xz: f64, youngs: f64, cohesion: f64) -> (Sym3, f64) {
        let (g, k) = moduli(youngs, self.poisson);
        let tr = eps.trace();
        let m = tr / 3.0;
        let e = Sym3 { xx: eps.xx - m, zz: eps.zz - m, xz: eps.xz, hh: eps.hh - m };
        let w = spin_xz;
        let mut rate = Sym3 {
            xx: 2.0 * sig.xz * w + 2.0 * g * e.xx + k * tr,
            zz: -2.0 * sig.xz * w + 2.0 * g * e.zz + k * tr,
            xz: (sig.zz - sig.xx) * w + 2.0 * g * e.xz,
            hh: 2.0 * g * e.hh + k * tr,
        };
        let inv = invariants(sig);
        let kc = self.kc_per_cohesion * cohesion;
        let f = self.alpha_phi * inv.i1 + inv.sqrt_j2 - kc;
        let scale = inv.sqrt_j2.abs() + (self.alpha_phi * inv.i1).abs() + kc;
        let mut lambda_dot = 0.0;
        if inv.sqrt_j2 > 0.0 && f >= -1e-9 * scale {
            let s = &inv.s;
            let s_eps = s.xx * eps.xx + s.zz * eps.zz + s.hh * eps.hh + 2.0 * s.xz * eps.xz;
            let g_over = g / inv.sqrt_j2;
            let num = 3.0 * self.alpha_phi * k * tr + g_over * s_eps;
            let den = 9.0 * self.alpha_phi * k * self.beta + g;
            let l = num / den;
            if l > 0.0 {
                lambda_dot = l;
                let iso = 3.0 * k * self.beta * l;
                rate.xx -= iso + g_over * s.xx * l;
                rate.zz -= iso + g_over * s.zz * l;
                rate.xz -= g_over * s.xz * l;
                rate.hh -= iso + g_over * s.hh * l;
            }
        }
        (rate, lambda_dot)
    }

    /// Returns a drifted stress to the admissible region: tension cracking past
    /// the apex, then scaling of the deviator back to the cone. Returns the
    /// relative drop of √J2 (0 when the state was admissible).
    #[inline(always)]
    pub fn return_map(&self, sig: &mut Sym3, cohesion: f64) -> f64 {
        let kc = self.kc_per_cohesion * cohesion;
        let mut inv = invariants(sig);
        if self.alpha_phi > 0.0 && self.alpha_phi * inv.i1 - kc > 0.0 {
            let shift = (inv.i1 - kc / self.alpha_phi) / 3.0;
            sig.xx -= shift;
            sig.zz -= shift;
            sig.hh -= shift;
            inv = invariants(sig);
        }
        let limit = kc - self.alpha_phi * inv.i1;
        if inv.sqrt_j2 > limit.max(0.0) {
            let r = if inv.sqrt_j2 > 0.0 { (limit.max(0.0) / inv.sqrt_j2).clamp(0.0, 1.0) } else { 0.0 };
            let m = inv.i1 / 3.0;
            sig.xx = m + r * inv.s.xx;
            sig.zz = m + r * inv.s.zz;
            sig.xz = r * inv.s.xz;
            sig.hh = m + r * inv.s.hh;
            return 1.0 - r;
        }
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    /// A state outside the cone returns exactly onto it; one beyond the apex
    /// lands on the apex; an admissible one is untouched.
    #[test]
    fn return_lands_on_surface_and_apex() {
        let dp = DruckerPrager::new(31.5, 4.5, 0.3);
        let c = 5.0e3;
        let kc = dp.kc_per_cohesion * c;
        let mut seed = 7;
        let mut outside = 0;
        for _ in 0..2000 {
            let mut s = Sym3::from([lcg(&mut seed) * 1e5, lcg(&mut seed) * 1e5, lcg(&mut seed) * 5e4, lcg(&mut seed) * 1e5]);
            let f0 = dp.yield_function(&s, c);
            let before = s;
            let inv0 = invariants(&s);
            let drop = dp.return_map(&mut s, c);
            let f = dp.yield_function(&s, c);
            let inv = invariants(&s);
            if f0 <= 0.0 {
                assert_eq!(s, before);
                assert_eq!(drop, 0.0);
            } else {
                outside += 1;
                assert!(f.abs() <= 1e-9 * 1e5, "f = {f} after return from f0 = {f0}");
                if dp.alpha_phi * inv0.i1 > kc {
                    // beyond the apex: lands on the apex (no deviator, I1 = kc/αφ)
                    assert!(inv.sqrt_j2 <= 1e-9 * 1e5);
                    assert!((inv.i1 - kc / dp.alpha_phi).abs() <= 1e-9 * 1e5);
                } else {
                    // radial return keeps I1 and the direction of the deviator
                    assert!((inv.i1 - inv0.i1).abs() <= 1e-9 * 1e5);
                    let r = inv.sqrt_j2 / inv0.sqrt_j2;
                    for (a, b) in inv.s.array().into_iter().zip(inv0.s.array()) {
                        assert!((a - r * b).abs() <= 1e-9 * 1e5);
                    }
                }
            }
        }
        assert!(outside > 100);
    }

    /// Cohesionless soil: the apex is I1 = 0, tension is cut off.
    #[test]
    fn cohesionless_apex_at_zero_stress() {
        let dp = DruckerPrager::new(30.0, 0.0, 0.3);
        let mut s = Sym3::from([1.0e3, 2.0e3, 5.0e2, 1.0e3]);
        dp.return_map(&mut s, 0.0);
        for v in s.array() {
            assert!(v.abs() < 1e-9);
        }
    }

    /// On the surface with λ̇ > 0 the plastic rate satisfies consistency:
    /// ∂f/∂σ : σ̇ = 0 (without spin).
    #[test]
    fn consistency_condition() {
        let dp = DruckerPrager::new(23.0, 0.0, 0.33);
        let c = 1.0e3;
        let mut s = Sym3::from([-8.0e4, -2.0e5, 3.0e4, -9.0e4]);
        // put it on the surface
        let inv = invariants(&s);
        let r = (dp.kc_per_cohesion * c - dp.alpha_phi * inv.i1) / inv.sqrt_j2 * 1.2;
        let m = inv.i1 / 3.0;
        s = Sym3 { xx: m + r * inv.s.xx, zz: m + r * inv.s.zz, xz: r * inv.s.xz, hh: m + r * inv.s.hh };
        dp.return_map(&mut s, c);
        assert!(dp.yield_function(&s, c).abs() < 1e-6);
        let eps = Sym3::from([1e-3, -2e-3, 5e-4, 0.0]);
        let (rate, l) = dp.stress_rate(&s, &eps, 0.0, 6.5e6, c);
        assert!(l > 0.0);
        let inv = invariants(&s);
        let df = dp.alpha_phi * rate.trace()
            + (inv.s.xx * rate.xx + inv.s.zz * rate.zz + inv.s.hh * rate.hh + 2.0 * inv.s.xz * rate.xz) / (2.0 * inv.sqrt_j2);
        let scale = rate.array().iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(df.abs() < 1e-10 * scale, "df/dt = {df}, |σ̇| ~ {scale}");
    }

    /// Objectivity: under a rigid rotation (spin only) the Jaumann rate turns the
    /// stress with the body: after a quarter turn σ = R σ0 Rᵀ, invariants unchanged.
    #[test]
    fn jaumann_objective_under_rigid_rotation() {
        let dp = DruckerPrager::new(30.0, 0.0, 0.3);
        let s0 = [-3.0e4, -1.0e5, 2.0e4, -5.0e4];
        let omega = 2.0; // rad/s, counter-clockwise: vx = −Ω z, vz = Ω x
        let spin = 0.5 * (-omega - omega); // ½(∂vx/∂z − ∂vz/∂x)
        let t_end = std::f64::consts::FRAC_PI_2 / omega;
        let n = 4000;
        let dt = t_end / n as f64;
        let zero = Sym3::default();
        let f = |s: &[f64; 4]| dp.stress_rate(&Sym3::from(*s), &zero, spin, 1e7, 1e9).0.array();
        let mut s = s0;
        for _ in 0..n {
            // classical RK4
            let k1 = f(&s);
            let a: [f64; 4] = std::array::from_fn(|i| s[i] + 0.5 * dt * k1[i]);
            let k2 = f(&a);
            let b: [f64; 4] = std::array::from_fn(|i| s[i] + 0.5 * dt * k2[i]);
            let k3 = f(&b);
            let c: [f64; 4] = std::array::from_fn(|i| s[i] + dt * k3[i]);
            let k4 = f(&c);
            for i in 0..4 {
                s[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        // quarter turn: xx ↔ zz swap, shear changes sign
        let expect = [s0[1], s0[0], -s0[2], s0[3]];
        for i in 0..4 {
            assert!((s[i] - expect[i]).abs() < 1e-6 * 1e5, "component {i}: {} vs {}", s[i], expect[i]);
        }
        let (a, b) = (invariants(&Sym3::from(s)), invariants(&Sym3::from(s0)));
        assert!((a.i1 - b.i1).abs() < 1e-6 && (a.sqrt_j2 - b.sqrt_j2).abs() < 1e-6);
    }

    /// Elastic rates: uniaxial strain gives σ̇zz = (K + 4G/3) ε̇zz and σ̇xx = (K − 2G/3) ε̇zz.
    #[test]
    fn elastic_rate_matches_hooke() {
        let dp = DruckerPrager::new(30.0, 0.0, 0.25);
        let (g, k) = moduli(1e7, 0.25);
        let (rate, l) = dp.stress_rate(&Sym3::from([-1e4, -1e4, 0.0, -1e4]), &Sym3::from([0.0, -1e-3, 0.0, 0.0]), 0.0, 1e7, 1e6);
        assert_eq!(l, 0.0);
        assert!((rate.zz - (k + 4.0 * g / 3.0) * -1e-3).abs() < 1e-6);
        assert!((rate.xx - (k - 2.0 * g / 3.0) * -1e-3).abs() < 1e-6);
        assert!((rate.hh - rate.xx).abs() < 1e-9 && rate.xz == 0.0);
    }
}
