//! A rigid body (translation only) and the laws that drive it.

use super::Polygon;
use crate::scene::{interpolate_table, LoadMethod};
use serde::{Deserialize, Serialize};

/// How a body moves.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub enum Motion {
    Fixed,
    /// Rows (t [s], vx [m/s], vz [m/s]), piecewise linear.
    Velocity { table: Vec<[f64; 3]> },
    /// Rows (t [s], downward load [N]), piecewise linear.
    Load { table: Vec<[f64; 2]>, method: LoadMethod, gain: f64, mass_kg: f64, damping_n_s_m: f64, max_speed_m_s: f64 },
}

/// Kicks over which a Newton body's added mass follows its contact mass: long
/// against the step-scale ringing it damps (so it does not follow it and bias
/// the carried load), short against the seconds over which a penetrating
/// spudcan's contact grows.
pub const ADDED_MASS_KICKS: f64 = 50.0;

/// Spudcan dimensions kept for the penetration outputs.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct SpudcanDims {
    pub diameter_m: f64,
    /// Tip elevation at the start [m].
    pub tip_z0_m: f64,
    /// Height of the lowest point of the widest section above the tip (Lb) [m].
    pub underside_height_m: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Body {
    pub name: String,
    /// Shape at the start; the current shape is this translated by `offset_m`.
    pub shape: Polygon,
    pub offset_m: [f64; 2],
    /// Velocity over the current step (half-step value in the leapfrog) [m/s].
    pub velocity_m_s: [f64; 2],
    pub motion: Motion,
    pub soil_friction: f64,
    pub water_friction: f64,
    pub contacts_soil: bool,
    pub contacts_water: bool,
    pub contact_distance_m: f64,
    /// Water sees mirrored ghosts of the surface; its contact is a backstop at d0/2.
    #[serde(default)]
    pub ghost_walls: bool,
    pub contact_damping: f64,
    #[serde(default)]
    pub stick: super::contact::Stick,
    #[serde(default)]
    pub normal: super::contact::Normal,
    /// Projected area for stresses: width (plane strain, per metre) or π R² [m²].
    pub projected_area_m2: f64,
    pub spudcan: Option<SpudcanDims>,
    /// Contact force exerted on the body by soil and by water at the last evaluation [N].
    pub force_soil_n: [f64; 2],
    pub force_water_n: [f64; 2],
    /// Mass of the particles in contact at the last evaluation [kg].
    pub contact_mass_kg: f64,
    /// Mass of the particles within 2 d0 of the surface (in contact or about
    /// to be): the servo's Σm before contact is made [kg].
    pub near_mass_kg: f64,
    /// Particles in contact at the last evaluation.
    pub contact_count: usize,
    /// The contact mass averaged over the last ADDED_MASS_KICKS kicks, added to a
    /// Newton body's inertia against the predictor contact [kg].
    #[serde(default)]
    pub added_mass_kg: f64,
    /// Contact impulse [N s] and time [s] accumulated since the current
    /// `advance_to` began: penalty contact transfers momentum in spikes (a ring
    /// particle in contact for one step gives mega-newtons), so reported forces
    /// are impulse averages over the output interval.
    #[serde(default)]
    pub impulse_ns: [f64; 2],
    #[serde(default)]
    pub impulse_time_s: f64,
}

impl Body {
    /// Total contact force on the body [N] (N/m in plane strain).
    pub fn force_n(&self) -> [f64; 2] {
        [self.force_soil_n[0] + self.force_water_n[0], self.force_soil_n[1] + self.force_water_n[1]]
    }

    /// Contact force averaged over the current output interval (the last
    /// evaluation's force if no step has been taken in it) [N].
    pub fn mean_force_n(&self) -> [f64; 2] {
        if self.impulse_time_s > 0.0 {
            [self.impulse_ns[0] / self.impulse_time_s, self.impulse_ns[1] / self.impulse_time_s]
        } else {
            self.force_n()
        }
    }

    /// The body's shape at its current position.
    pub fn current_shape(&self) -> Polygon {
        self.shape.translated(self.offset_m[0], self.offset_m[1])
    }

    /// Prescribed downward load at time t [N], if load controlled.
    pub fn target_load_n(&self, t: f64) -> Option<f64> {
        match &self.motion {
            Motion::Load { table, .. } => Some(interpolate_table(table, t)),
            _ => None,
        }
    }

    /// Sets the body's velocity for the step [t, t + dt] from its motion law,
    /// given the contact force of the evaluation at t. `kick_s` is the leapfrog
    /// kick interval and `dt_contact_s` the contact time scale of Eq. 44/52.
    pub fn update_velocity(&mut self, t: f64, dt: f64, kick_s: f64, dt_contact_s: f64) {
        match &self.motion {
            Motion::Fixed => self.velocity_m_s = [0.0, 0.0],
            Motion::Velocity { table } => {
                let tm = t + 0.5 * dt;
                let col = |c: usize| {
                    let rows: Vec<[f64; 2]> = table.iter().map(|r| [r[0], r[c]]).collect();
                    interpolate_table(&rows, tm)
                };
                self.velocity_m_s = [col(1), col(2)];
            }
            Motion::Load { table, method, gain, mass_kg, damping_n_s_m, max_speed_m_s } => {
                let load = interpolate_table(table, t);
                // Net upward force: contact reaction minus the downward load.
                let up = self.force_n()[1] - load;
                let vz = match method {
                    LoadMethod::Servo => {
                        // Eq. 52 with σ's times A: v = α Δt (F_g − F_m) / (2 Σ m), downward positive.
                        // Σm of Eq. 52; before contact, the particles about to touch
                        let m = if self.contact_mass_kg > 0.0 { self.contact_mass_kg } else { self.near_mass_kg };
                        if m > 0.0 {
                            gain * dt_contact_s * up / (2.0 * m)
                        } else {
                            // nothing near yet: approach (or leave) at the speed limit
                            -max_speed_m_s * load.signum() * (load != 0.0) as i32 as f64
                        }
                    }
                    LoadMethod::Newton => {
                        let v = self.velocity_m_s[1];
                        // The predictor normal makes the touching particles follow the body
                        // over a kick, so the reaction answers a change of its velocity with
                        // about −m_c/τ: explicit, a body lighter than its contact mass
                        // alternates and one lighter than half of it rings at the step
                        // scale (method.md §4.4). Taking an added mass m_a
                        // in the kick damps that; m_a is the contact mass averaged over
                        // many kicks, so the momentum it adds over a step-scale swing sums
                        // to nothing and the steady state stays c v = F − L. The damping is
                        // implicit too: stable for any coefficient.
                        let ma = if self.normal == super::contact::Normal::Predictor {
                            self.added_mass_kg += (self.contact_mass_kg - self.added_mass_kg) / ADDED_MASS_KICKS;
                            self.added_mass_kg
                        } else {
                            0.0
                        };
                        let m = mass_kg + ma;
                        (v + kick_s * up / m) / (1.0 + kick_s * damping_n_s_m / m)
                    }
                };
                self.velocity_m_s = [0.0, vz.clamp(-max_speed_m_s, *max_speed_m_s)];
            }
        }
    }

    /// Moves the body over a step.
    pub fn drift(&mut self, dt: f64) {
        self.offset_m[0] += dt * self.velocity_m_s[0];
        self.offset_m[1] += dt * self.velocity_m_s[1];
    }
}
