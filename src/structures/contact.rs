//! Frictional sliding contact between a particle and a rigid surface
//! (method.md §3, Eqs. 44–46, after Wang et al. 2013).
//!
//! Normal: F_n = (1 − ς) (2m/Δt²) (d0 + G·n) n when the particle is within d0
//! (G·n = −signed distance). Tangential trial (stick), capped at ξ |F_n|
//! (Coulomb), in one of two forms ([`Stick`], per body):
//! - `velocity` (default): the slip velocity removed within the kick,
//!   F'_τ = −(m/τ) v_τ, blind to the particle's other forces. The paper
//!   prints −(2m/Δt²) Δu_τ: the force that cancels the displacement
//!   Δu_τ = v_τ Δt over a step of constant acceleration (v Δt + F Δt²/2m = 0).
//!   In leapfrog the step's displacement is Δt v_{n+½}, and the same
//!   condition gives m/τ (τ = Δt but in a first or landing step), not
//!   2m/Δt: the factor 2 sends v_τ to −v_τ every step, an undamped
//!   period-2 mode (measured: with the `smoothed` drag, which does not damp
//!   it, the U-tube roof's top soil row flipped its velocity each step,
//!   growing 4 % per step from ±0.05 to ±2.6 m/s). A particle under a steady
//!   tangential push F below the cap slides on at F τ/m, so nothing is held
//!   by static friction;
//! - `predictor`: the force that makes the tangential relative displacement
//!   over the coming step zero given the particle's other forces ("no
//!   sliding permitted", the predictor of Wang et al. 2013): with the
//!   staggered velocity v_{n−½}, the kick τ and the relative acceleration a
//!   from every other force, F'_τ = −m (v_τ/τ + a_τ). Static friction holds.
//!   Not the default yet: under the sand spudcan past d/D 0.6 the stiffer
//!   base it gives squeezes bottom-wall soil particles into the wall
//!   (docs/spudcan.md).
//!
//! Normal force, in one of two forms ([`Normal`], per body):
//! - `penalty` (default): the paper's Eq. 44, F_n = (1 − ς)(2m/Δt²) pen, a
//!   nearly elastic spring: a particle that meets the surface at v leaves at
//!   about 0.9 v;
//! - `predictor`: the kinematic non-penetration of Wang et al. 2013's
//!   predictor-corrector. The particle's position is predicted a step of
//!   the contact time scale Δt ahead from its velocity and its other forces;
//!   if that lies within d0 (whether or not the particle is within d0 now),
//!   the force makes it end the step exactly at d0: with the kick τ,
//!   v_n + τ (a_n + F_n/m) = pen/Δt, so F_n = m ((pen/Δt − v_n)/τ − a_n),
//!   positive exactly when the predicted penetration is. The approach
//!   velocity is taken out in one step (no restitution) and a particle
//!   resting at d0 stays in contact and carries exactly its load (a test at
//!   the current position only would let it fall in every other step).
//!   Δt is the CFL step, not a step shortened to land on an output time,
//!   which would demand the whole penetration back within it (measured: with
//!   the drift step there the drained sand scene went unstable at its 4 s output).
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
    /// F'_τ = −(m/τ) v_τ (the paper's printed form, in leapfrog).
    #[default]
    Velocity,
    /// F'_τ = −m (v_τ/τ + a_τ) (Wang et al. 2013's predictor).
    Predictor,
}

/// The normal force's form (see the module notes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Normal {
    /// F_n = (1 − ς)(2m/Δt²) pen (the paper's Eq. 44).
    #[default]
    Penalty,
    /// F_n = m ((pen/Δt − v_n)/τ − a_n), ≥ 0 (lands the particle at d0).
    Predictor,
}

/// The step a contact force is computed for: `dt_contact` is the contact
/// time scale (the CFL step of the state), `tau` the coming kick [s].
#[derive(Clone, Copy, Debug)]
pub struct ContactStep {
    pub dt_contact: f64,
    pub tau: f64,
}

/// What a surface applies to every particle it touches: the same for all of
/// them in one contact pass.
#[derive(Clone, Copy, Debug)]
pub struct ContactLaw {
    /// Contact distance d0 [m].
    pub d0: f64,
    /// Damping ς of the normal penalty.
    pub damping: f64,
    /// Coulomb friction coefficient ξ.
    pub friction: f64,
    /// The forms of the normal and of the tangential trial force.
    pub normal_form: Normal,
    pub stick: Stick,
}

/// A particle against the surface: mass [kg], signed distance [m], the
/// surface's unit normal, and its velocity and acceleration relative to the
/// surface (`a_rel`, from every other force, enters the `predictor` forms only).
#[derive(Clone, Copy, Debug)]
pub struct ContactParticle {
    pub mass: f64,
    pub signed_distance: f64,
    pub normal: [f64; 2],
    pub v_rel: [f64; 2],
    pub a_rel: [f64; 2],
}

/// Contact force on a particle [N] (ring force in axisymmetric scenes), or
/// [0, 0] when it is farther than d0 (`penalty`) or will not be within d0
/// after the step (`predictor`).
#[inline]
pub fn contact_force(law: &ContactLaw, particle: &ContactParticle, step: ContactStep) -> [f64; 2] {
    let ContactLaw { d0, damping, friction, normal_form, stick } = *law;
    let ContactParticle { mass, signed_distance, normal, v_rel, a_rel } = *particle;
    let ContactStep { dt_contact, tau } = step;
    let pen = d0 - signed_distance;
    let k = 2.0 * mass / (dt_contact * dt_contact);
    let fn_mag = match normal_form {
        Normal::Penalty => (1.0 - damping) * k * pen,
        Normal::Predictor => {
            let vn = v_rel[0] * normal[0] + v_rel[1] * normal[1];
            let an = a_rel[0] * normal[0] + a_rel[1] * normal[1];
            mass * ((pen / dt_contact - vn) / tau - an)
        }
    };
    if fn_mag <= 0.0 {
        return [0.0, 0.0];
    }
    let tangential = |v: [f64; 2]| {
        let vn = v[0] * normal[0] + v[1] * normal[1];
        [v[0] - vn * normal[0], v[1] - vn * normal[1]]
    };
    let vt = tangential(v_rel);
    let mut ft = match stick {
        // v_τ,n+½ = v_τ + τ F'_τ/m = 0
        Stick::Velocity => [-mass * vt[0] / tau, -mass * vt[1] / tau],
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
        let st = ContactStep { dt_contact: dt, tau };
        let law = ContactLaw { d0: 0.05, damping: 0.05, friction: 0.5, normal_form: Normal::Penalty, stick: Stick::Predictor };
        let on = |mass, signed_distance, v_rel, a_rel| ContactParticle { mass, signed_distance, normal: n, v_rel, a_rel };
        assert_eq!(contact_force(&law, &on(1.0, 0.06, [0.0, -1.0], [0.0; 2]), st), [0.0, 0.0]);
        // penetration 0.01 m, no tangential motion
        let f = contact_force(&law, &on(2.0, 0.04, [0.0, -0.1], [0.0, -9.81]), st);
        assert!((f[1] - 0.95 * 2.0 * 2.0 / 1e-6 * 0.01).abs() < 1e-6 && f[0] == 0.0);
        // sliding fast: tangential force capped at ξ|F_n| and opposes the slip
        let f = contact_force(&law, &on(2.0, 0.04, [30.0, 0.0], [0.0; 2]), st);
        assert!((f[0] + 0.5 * f[1]).abs() < 1e-6 * f[1]);
        // slow slip under a steady tangential push below the cap: the stick
        // force stops the slip within the kick and holds the push (static
        // friction), v_τ + τ (a_τ + F_τ/m) = 0
        let (v, a) = (1e-5, 3.0);
        let f = contact_force(&law, &on(2.0, 0.04, [v, 0.0], [a, -9.81]), st);
        assert!((v + tau * (a + f[0] / 2.0)).abs() < 1e-15);
        // at rest under that push: the stick force is the push, −m a_τ
        let f = contact_force(&law, &on(2.0, 0.04, [0.0, 0.0], [a, 0.0]), st);
        assert!((f[0] + 2.0 * a).abs() < 1e-12);
        // the velocity form: the slip stopped within the kick, −m v/τ, blind to
        // the push (not reversed: the printed 2m/Δt sent v to −v every step)
        let f = contact_force(&ContactLaw { stick: Stick::Velocity, ..law }, &on(2.0, 0.04, [v, 0.0], [a, 0.0]), st);
        assert!((f[0] + 2.0 * v / tau).abs() < 1e-12);
        assert!((v + tau * f[0] / 2.0).abs() < 1e-15);
        // frictionless (water): purely normal
        let f = contact_force(&ContactLaw { friction: 0.0, ..law }, &on(2.0, 0.04, [3.0, 0.0], [1.0, 0.0]), st);
        assert_eq!(f[0], 0.0);
    }

    #[test]
    fn predictor_normal_lands_the_particle_at_the_contact_distance() {
        let n = [0.6, 0.8];
        let (m, d0, sd) = (3.0, 0.05, 0.03);
        let st = ContactStep { dt_contact: 1e-3, tau: 0.8e-3 };
        let law = ContactLaw { d0, damping: 0.05, friction: 0.0, normal_form: Normal::Predictor, stick: Stick::Velocity };
        let on = |signed_distance, v_rel, a_rel| ContactParticle { mass: m, signed_distance, normal: n, v_rel, a_rel };
        // approaching (at 2 and 0.54 m/s) or at rest, pushed into the surface:
        // after the kick and the drift it stands exactly at d0, whatever it brought
        for (v, a) in [([-1.2, -1.6], [-3.0, -4.0]), ([0.3, -0.9], [5.0, -20.0]), ([0.0, 0.0], [0.0, -9.81])] {
            let f = contact_force(&law, &on(sd, v, a), st);
            let vn = |u: [f64; 2]| u[0] * n[0] + u[1] * n[1];
            let vn_after = vn(v) + st.tau * (vn(a) + vn(f) / m);
            let sd_after = sd + vn_after * st.dt_contact;
            assert!((sd_after - d0).abs() < 1e-15, "ends at {sd_after} m, not d0 = {d0} m");
            // frictionless: purely normal
            assert!((f[0] * n[1] - f[1] * n[0]).abs() < 1e-12 * vn(f).abs());
        }
        // leaving faster than pen/Δt (50 against 20 m/s): the contact never pulls
        let f = contact_force(&law, &on(sd, [30.0, 40.0], [0.0; 2]), st);
        assert_eq!(f, [0.0, 0.0]);
        // outside d0 and staying outside over the step: nothing
        let f = contact_force(&law, &on(0.06, [-3.0, -4.0], [0.0; 2]), st);
        assert_eq!(f, [0.0, 0.0]);
        // outside d0 but crossing it within the step (20 m/s covers 0.02 m
        // in 1 ms): caught, and landed at d0 like the rest
        let (v, a) = ([-12.0, -16.0], [0.0, -9.81]);
        let f = contact_force(&law, &on(0.06, v, a), st);
        let vn_after = -20.0 + st.tau * (-9.81 * 0.8 + (f[0] * n[0] + f[1] * n[1]) / m);
        assert!((0.06 + vn_after * st.dt_contact - d0).abs() < 1e-15);
        // resting exactly at d0 under its weight: stays in contact, carries it
        let f = contact_force(&law, &on(d0, [0.0; 2], a), st);
        assert!(((f[0] * n[0] + f[1] * n[1]) - m * 9.81 * 0.8).abs() < 1e-12);
        // the Coulomb cap scales with this normal force
        let f = contact_force(&ContactLaw { friction: 0.5, ..law }, &on(sd, [10.0, -7.5], [0.0; 2]), st);
        let fnm = f[0] * n[0] + f[1] * n[1];
        let ftm = (f[0] * n[1] - f[1] * n[0]).abs();
        assert!(fnm > 0.0 && (ftm - 0.5 * fnm).abs() < 1e-9 * fnm);
    }
}
