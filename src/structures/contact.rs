//! Frictional sliding contact between a particle and a rigid surface
//! (method.md §3, Eqs. 44–46, after Wang et al. 2013).
//!
//! Normal: F_n = (1 − ς) (2m/Δt²) (d0 + G·n) n when the particle is within d0
//! (G·n = −signed distance). Tangential trial (stick), capped at ξ |F_n|
//! (Coulomb), in one of two forms ([`Stick`], per body):
//! - `velocity` (default): the paper's printed form F'_τ = −(2m/Δt²) Δu_τ
//!   with Δu_τ = v_τ Δt from the slip velocity alone, F'_τ = −(2m/Δt) v_τ. A
//!   damper on the slip: a particle under a steady tangential push F below
//!   the cap slides on at F Δt/(2m) (centimetres per second under a loaded
//!   spudcan), so nothing is held by static friction;
//! - `predictor`: the force that makes the tangential relative displacement
//!   over the coming step zero given the particle's other forces ("no
//!   sliding permitted", the predictor of Wang et al. 2013): with the
//!   staggered velocity v_{n−½}, the kick τ and the relative acceleration a
//!   from every other force, F'_τ = −m (v_τ/τ + a_τ). Static friction holds.
//!   Not the default yet: under the sand spudcan past d/D 0.6 the stiffer
//!   base it gives squeezes bottom-wall soil particles into the wall
//!   (docs/spudcan.md).
//!
//! The body receives the opposite force.
//!
//! Δt of the normal penalty is the contact time scale: the CFL step of the
//! state, not a step shortened to land on an output time, so a short landing
//! step cannot inflate the penalty.

use serde::{Deserialize, Serialize};

/// The tangential trial force's form (see the module notes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stick {
    /// F'_τ = −(2m/Δt) v_τ (the paper's printed form).
    #[default]
    Velocity,
    /// F'_τ = −m (v_τ/τ + a_τ) (Wang et al. 2013's predictor).
    Predictor,
}

/// Contact force on a particle [N] (ring force in axisymmetric scenes), or
/// [0, 0] when it is farther than d0. `a_rel` (the acceleration from every
/// other force) and `tau` (the coming kick) enter the `predictor` stick only.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn contact_force(
    mass: f64,
    signed_distance: f64,
    normal: [f64; 2],
    v_rel: [f64; 2],
    a_rel: [f64; 2],
    d0: f64,
    damping: f64,
    friction: f64,
    dt_contact: f64,
    tau: f64,
    stick: Stick,
) -> [f64; 2] {
    let pen = d0 - signed_distance;
    if pen <= 0.0 {
        return [0.0, 0.0];
    }
    let k = 2.0 * mass / (dt_contact * dt_contact);
    let fn_mag = (1.0 - damping) * k * pen;
    let tangential = |v: [f64; 2]| {
        let vn = v[0] * normal[0] + v[1] * normal[1];
        [v[0] - vn * normal[0], v[1] - vn * normal[1]]
    };
    let vt = tangential(v_rel);
    let mut ft = match stick {
        // Δu_τ = v_τ Δt, so F'_τ = −(2m/Δt) v_τ
        Stick::Velocity => [-k * dt_contact * vt[0], -k * dt_contact * vt[1]],
        Stick::Predictor => {
            // v_τ,n+½ = v_τ + τ (a_τ + F'_τ/m) = 0
            let at = tangential(a_rel);
            [-mass * (vt[0] / tau + at[0]), -mass * (vt[1] / tau + at[1])]
        }
    };
    let ft_mag = (ft[0] * ft[0] + ft[1] * ft[1]).sqrt();
    let cap = friction * fn_mag;
    if ft_mag > cap {
        let s = if ft_mag > 0.0 { cap / ft_mag } else { 0.0 };
        ft = [ft[0] * s, ft[1] * s];
    }
    [fn_mag * normal[0] + ft[0], fn_mag * normal[1] + ft[1]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_penalty_and_coulomb_cap() {
        let n = [0.0, 1.0];
        // outside d0: nothing
        let (dt, tau) = (1e-3, 0.9e-3);
        const P: Stick = Stick::Predictor;
        assert_eq!(contact_force(1.0, 0.06, n, [0.0, -1.0], [0.0; 2], 0.05, 0.05, 0.5, dt, tau, P), [0.0, 0.0]);
        // penetration 0.01 m, no tangential motion
        let f = contact_force(2.0, 0.04, n, [0.0, -0.1], [0.0, -9.81], 0.05, 0.05, 0.5, dt, tau, P);
        assert!((f[1] - 0.95 * 2.0 * 2.0 / 1e-6 * 0.01).abs() < 1e-6 && f[0] == 0.0);
        // sliding fast: tangential force capped at ξ|F_n| and opposes the slip
        let f = contact_force(2.0, 0.04, n, [30.0, 0.0], [0.0; 2], 0.05, 0.05, 0.5, dt, tau, P);
        assert!((f[0] + 0.5 * f[1]).abs() < 1e-6 * f[1]);
        // slow slip under a steady tangential push below the cap: the stick
        // force stops the slip within the kick and holds the push (static
        // friction), v_τ + τ (a_τ + F_τ/m) = 0
        let (v, a) = (1e-5, 3.0);
        let f = contact_force(2.0, 0.04, n, [v, 0.0], [a, -9.81], 0.05, 0.05, 0.5, dt, tau, P);
        assert!((v + tau * (a + f[0] / 2.0)).abs() < 1e-15);
        // at rest under that push: the stick force is the push, −m a_τ
        let f = contact_force(2.0, 0.04, n, [0.0, 0.0], [a, 0.0], 0.05, 0.05, 0.5, dt, tau, P);
        assert!((f[0] + 2.0 * a).abs() < 1e-12);
        // the velocity form: a damper on the slip, −2m v/Δt, blind to the push
        let f = contact_force(2.0, 0.04, n, [v, 0.0], [a, 0.0], 0.05, 0.05, 0.5, dt, tau, Stick::Velocity);
        assert!((f[0] + 2.0 * 2.0 * v / dt).abs() < 1e-12);
        // frictionless (water): purely normal
        let f = contact_force(2.0, 0.04, n, [3.0, 0.0], [1.0, 0.0], 0.05, 0.05, 0.0, dt, tau, P);
        assert_eq!(f[0], 0.0);
    }
}
