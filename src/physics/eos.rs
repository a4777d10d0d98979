//! Tait equation of state for weakly compressible water (method.md §1, Eq. 12):
//! p̃ = B [(ρ̃/ρ̃0)^χ − 1], χ = 7, B = ρ̃0 cf² / χ, bounded below by the
//! cavitation pressure (water cannot carry a pressure below its vapour
//! pressure; gauge pressures here, 0 at the atmosphere).

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tait {
    /// Reference intrinsic density ρ̃0 [kg/m³].
    pub rho0: f64,
    /// Numerical sound speed cf [m/s].
    pub c0: f64,
    /// B = ρ̃0 cf² / 7 [Pa].
    pub b: f64,
    /// Lowest pressure (gauge): vapour pressure less atmospheric [Pa];
    /// −∞ where the scene does not bound it.
    pub p_min: f64,
}

impl Tait {
    pub fn new(rho0: f64, c0: f64) -> Self {
        Self { rho0, c0, b: rho0 * c0 * c0 / 7.0, p_min: f64::NEG_INFINITY }
    }

    /// The same water cavitating at gauge pressure `p_min` [Pa].
    pub fn with_cavitation(self, p_min: f64) -> Self {
        Self { p_min, ..self }
    }

    /// Pressure [Pa] of intrinsic density ρ̃ [kg/m³].
    #[inline(always)]
    pub fn pressure(&self, rho_intrinsic: f64) -> f64 {
        let r = rho_intrinsic / self.rho0;
        let r2 = r * r;
        let r3 = r2 * r;
        (self.b * (r3 * r3 * r - 1.0)).max(self.p_min)
    }

    /// Intrinsic density [kg/m³] at pressure p [Pa] (inverse of [`Tait::pressure`]).
    #[inline]
    pub fn density(&self, p: f64) -> f64 {
        // exactly ρ̃0 at p = 0 (pow(1, y) = 1): the soil ghosts of drained and
        // undrained scenes, refreshed every step, skip the powf
        if p == 0.0 {
            return self.rho0;
        }
        self.rho0 * (1.0 + p / self.b).max(1e-12).powf(1.0 / 7.0)
    }

    /// Sound speed at intrinsic density ρ̃: c² = dp/dρ̃ = cf² (ρ̃/ρ̃0)⁶ [m/s].
    #[inline]
    pub fn sound_speed(&self, rho_intrinsic: f64) -> f64 {
        let r = rho_intrinsic / self.rho0;
        self.c0 * r * r * r
    }
}

/// Still water below the level `level_m`, in equilibrium with the Tait
/// equation: the pore water of drained soil, and the background of the
/// undrained soil's excess pore pressure (gauge; 0 above the level).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StillWater {
    pub tait: Tait,
    /// |g| [m/s²].
    pub gravity: f64,
    /// Elevation of the still-water surface [m].
    pub level_m: f64,
}

impl StillWater {
    /// Hydrostatic pressure at elevation z [Pa].
    #[inline]
    pub fn pressure(&self, z: f64) -> f64 {
        crate::scene::hydrostatic_pressure(self.tait.rho0, self.tait.c0, self.gravity, (self.level_m - z).max(0.0))
    }

    /// Intrinsic density at elevation z [kg/m³]: −dp/dz = ρ̃ g. Tait's
    /// density at [`pressure`](Self::pressure) in closed form,
    /// ρ̃0 (1 + 6 ρ̃0 g d / (7B))^{1/6} at depth d, one square and one cube
    /// root instead of two powers (every drained or undrained soil particle
    /// takes it once a step).
    #[inline]
    pub fn density(&self, z: f64) -> f64 {
        let t = &self.tait;
        let d = (self.level_m - z).max(0.0);
        t.rho0 * (1.0 + 6.0 * t.rho0 * self.gravity * d / (7.0 * t.b)).sqrt().cbrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn still_water_density_is_taits_at_the_hydrostatic_pressure() {
        let w = StillWater { tait: Tait::new(1000.0, 97.5), gravity: 9.81, level_m: 10.0 };
        for z in [11.0, 10.0, 9.5, 5.0, 0.0, -40.0, -500.0] {
            let (closed, composed) = (w.density(z), w.tait.density(w.pressure(z)));
            assert!((closed - composed).abs() <= 4.0 * f64::EPSILON * composed, "z {z}: {closed} against {composed}");
        }
        assert_eq!(w.density(12.0), 1000.0);
    }
    #[test]
    fn inverse_and_stiffness() {
        let t = Tait::new(1000.0, 97.5);
        for &p in &[-2.0e4, 0.0, 1.0e4, 3.0e5] {
            let rho = t.density(p);
            assert!((t.pressure(rho) - p).abs() < 1e-6 * (1.0 + p.abs()));
        }
        // Bulk modulus at ρ0 is ρ0 cf².
        let e = 1e-6;
        let k = (t.pressure(1000.0 + e) - t.pressure(1000.0 - e)) / (2.0 * e) * 1000.0;
        assert!((k / (1000.0 * 97.5 * 97.5) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn pressure_stops_at_the_cavitation_pressure() {
        let t = Tait::new(1000.0, 97.5).with_cavitation(-99_000.0);
        assert_eq!(t.pressure(0.5 * 1000.0), -99_000.0);
        let rho = t.density(-50_000.0);
        assert!((t.pressure(rho) + 50_000.0).abs() < 1e-6 * 5e4, "above the floor the equation is unchanged");
        assert_eq!(Tait::new(1000.0, 97.5).pressure(500.0), Tait::new(1000.0, 97.5).b * (0.5f64.powi(7) - 1.0));
    }

    /// Still water is in equilibrium: −dp/dz = ρ̃(z) g to the finite-difference error.
    #[test]
    fn still_water_balances_its_weight() {
        let w = StillWater { tait: Tait::new(1000.0, 97.5), gravity: 9.81, level_m: 10.0 };
        for z in [-20.0, 0.0, 5.0, 9.0] {
            let e = 1e-4;
            let dpdz = (w.pressure(z + e) - w.pressure(z - e)) / (2.0 * e);
            assert!((-dpdz / (w.density(z) * 9.81) - 1.0).abs() < 1e-7, "z = {z}");
        }
        assert_eq!(w.pressure(10.5), 0.0);
    }
}
