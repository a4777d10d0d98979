//! Spudcan vertical bearing capacity (gross, no backflow or buoyancy terms)
//! after the ISO 19905-1 / SNAME T&R 5-5A bearing-capacity formulations, for
//! comparison with the penetration resistance of the SPH spudcan cases.
//!
//! Sources: ISO 19905-1:2016 *Site-specific assessment of mobile offshore
//! units — Part 1: Jackups*, A.9.3.2 (spudcan capacity in sand and clay);
//! SNAME T&R Bulletin 5-5A (2008), §6.2; Brinch Hansen (1970) and Vesic
//! (1973) for the factors below; Skempton (1951) for the clay depth factor.
//! The standard's text could not be consulted here: the factors are the ones
//! written below, which is the form those documents are commonly quoted in.
//! Where ISO 19905-1 goes further (Houlsby & Martin 2003 Nc for clay strength
//! increasing with depth, backflow, soil plug) this module does not.
//!
//! Sand (drained), B the diameter in contact, D the depth of the widest section
//! below the mudline, γ' the submerged unit weight, p'0 = γ' D:
//!   q = 0.5 γ' B Nγ sγ dγ + p'0 Nq sq dq,
//!   Nq = e^{π tanφ} tan²(45° + φ/2), Nγ = 2 (Nq + 1) tanφ,
//!   sq = 1 + tanφ, sγ = 0.6 (circular, B/L = 1),
//!   dq = 1 + 2 tanφ (1 − sinφ)² arctan(D/B) (arctan in radians), dγ = 1.
//! ISO advises also evaluating φ − 5° (lower estimate, for compressibility and
//! crushing): [`sand_iso_pair`].
//!
//! Clay (undrained), su given by the caller as a linear profile; this module
//! takes su at the depth D of the widest section:
//!   q = su Nc sc dc + p'0, Nc = 5.14 (Prandtl), sc = 1.2 (circular),
//!   dc = 1 + 0.2 D/B ≤ 1.5 (Skempton).
//!
//! All arguments SI (angles in degrees where named `_deg`), results in Pa.

use std::f64::consts::PI;

/// Nq = e^{π tanφ} tan²(45° + φ/2).
pub fn nq(phi_deg: f64) -> f64 {
    let phi = phi_deg.to_radians();
    (PI * phi.tan()).exp() * (PI / 4.0 + phi / 2.0).tan().powi(2)
}

/// Nγ = 2 (Nq + 1) tanφ (Vesic 1973).
pub fn n_gamma(phi_deg: f64) -> f64 {
    2.0 * (nq(phi_deg) + 1.0) * phi_deg.to_radians().tan()
}

/// The terms of a sand capacity.
#[derive(Clone, Copy, Debug)]
pub struct SandCapacity {
    /// 0.5 γ' B Nγ sγ dγ [Pa].
    pub self_weight_pa: f64,
    /// p'0 Nq sq dq [Pa].
    pub surcharge_pa: f64,
    pub nq: f64,
    pub n_gamma: f64,
    pub sq: f64,
    pub s_gamma: f64,
    pub dq: f64,
    pub d_gamma: f64,
}

impl SandCapacity {
    /// Unit bearing capacity q [Pa].
    pub fn q_pa(&self) -> f64 {
        self.self_weight_pa + self.surcharge_pa
    }
}

/// Sand: φ [deg], γ' [N/m³], B [m] (diameter in contact), D [m] (depth of the
/// widest section below the mudline, ≥ 0).
pub fn sand(phi_deg: f64, gamma_eff_n_m3: f64, b_m: f64, depth_m: f64) -> SandCapacity {
    let phi = phi_deg.to_radians();
    let (nq, ng) = (nq(phi_deg), n_gamma(phi_deg));
    let sq = 1.0 + phi.tan();
    let s_gamma = 0.6;
    let d = depth_m.max(0.0);
    let dq = 1.0 + 2.0 * phi.tan() * (1.0 - phi.sin()).powi(2) * (d / b_m).atan();
    let d_gamma = 1.0;
    let p0 = gamma_eff_n_m3 * d;
    SandCapacity {
        self_weight_pa: 0.5 * gamma_eff_n_m3 * b_m * ng * s_gamma * d_gamma,
        surcharge_pa: p0 * nq * sq * dq,
        nq,
        n_gamma: ng,
        sq,
        s_gamma,
        dq,
        d_gamma,
    }
}

/// (q with φ, q with φ − 5°) [Pa], the pair ISO 19905-1 advises for sand.
pub fn sand_iso_pair(phi_deg: f64, gamma_eff_n_m3: f64, b_m: f64, depth_m: f64) -> (f64, f64) {
    (sand(phi_deg, gamma_eff_n_m3, b_m, depth_m).q_pa(), sand(phi_deg - 5.0, gamma_eff_n_m3, b_m, depth_m).q_pa())
}

/// A linear profile su(depth) = su0 + gradient · depth [Pa].
#[derive(Clone, Copy, Debug)]
pub struct LinearProfile {
    pub at_mudline_pa: f64,
    pub gradient_pa_m: f64,
}

impl LinearProfile {
    pub fn at(&self, depth_m: f64) -> f64 {
        self.at_mudline_pa + self.gradient_pa_m * depth_m.max(0.0)
    }
}

/// Clay: Nc = 5.14.
pub const NC: f64 = 5.14;
/// Clay: circular shape factor.
pub const SC: f64 = 1.2;

/// Skempton depth factor dc = 1 + 0.2 D/B, at most 1.5.
pub fn dc(b_m: f64, depth_m: f64) -> f64 {
    (1.0 + 0.2 * depth_m.max(0.0) / b_m).min(1.5)
}

/// Clay unit bearing capacity q = su(D) Nc sc dc + γ' D [Pa].
pub fn clay(su: LinearProfile, gamma_eff_n_m3: f64, b_m: f64, depth_m: f64) -> f64 {
    let d = depth_m.max(0.0);
    su.at(d) * NC * SC * dc(b_m, d) + gamma_eff_n_m3 * d
}

/// Soil for [`penetration_curve`].
#[derive(Clone, Copy, Debug)]
pub enum Soil {
    Sand { phi_deg: f64, gamma_eff_n_m3: f64 },
    Clay { su: LinearProfile, gamma_eff_n_m3: f64 },
}

/// One point of a penetration curve.
#[derive(Clone, Copy, Debug)]
pub struct PenetrationSample {
    /// d / D: depth of the widest section's lowest point below the mudline
    /// over the spudcan diameter (negative while only the cone is in).
    pub d_over_diameter: f64,
    /// Diameter in contact with the soil B [m].
    pub contact_diameter_m: f64,
    /// Unit capacity on the contact area π B²/4 [Pa].
    pub q_pa: f64,
    /// Force over the full area π D²/4 [Pa] (what the SPH `resistance` probe reports).
    pub resistance_pa: f64,
}

/// Capacity against penetration for a spudcan of diameter D [m] whose
/// underside is a cone of height Lb [m]: at penetration d (widest section
/// below the mudline) B = D and the depth is d; while d < 0 only the cone is
/// in, B = D (d + Lb)/Lb at the mudline and the depth is 0.
pub fn penetration_curve(diameter_m: f64, cone_height_m: f64, soil: Soil, d_over_diameter: &[f64]) -> Vec<PenetrationSample> {
    d_over_diameter
        .iter()
        .filter_map(|&r| {
            let d = r * diameter_m;
            let tip = d + cone_height_m;
            if tip <= 0.0 {
                return None;
            }
            let (b, depth) = if d < 0.0 { (diameter_m * tip / cone_height_m, 0.0) } else { (diameter_m, d) };
            let q = match soil {
                Soil::Sand { phi_deg, gamma_eff_n_m3 } => sand(phi_deg, gamma_eff_n_m3, b, depth).q_pa(),
                Soil::Clay { su, gamma_eff_n_m3 } => clay(su, gamma_eff_n_m3, b, depth),
            };
            Some(PenetrationSample {
                d_over_diameter: r,
                contact_diameter_m: b,
                q_pa: q,
                resistance_pa: q * (b / diameter_m).powi(2),
            })
        })
        .collect()
}

/// Undrained strength of a Drucker–Prager (Mohr–Coulomb matched) soil from
/// its geostatic state: su = c cos φ + p'0 sin φ, the Mohr–Coulomb radius at
/// the initial mean effective stress p'0 = (1 + 2 K0)/3 · γ' z (an undrained
/// path of a non-dilatant perfectly plastic soil keeps p' until failure),
/// with the cohesion's own gradient. Linear in depth.
pub fn su_from_geostatic(cohesion_pa: f64, cohesion_gradient_pa_m: f64, phi_deg: f64, k0: f64, gamma_eff_n_m3: f64) -> LinearProfile {
    let (s, c) = (phi_deg.to_radians().sin(), phi_deg.to_radians().cos());
    LinearProfile {
        at_mudline_pa: cohesion_pa * c,
        gradient_pa_m: cohesion_gradient_pa_m * c + s * (1.0 + 2.0 * k0) / 3.0 * gamma_eff_n_m3,
    }
}

/// ISO 19905-1 curves of a spudcan scene (its first spudcan body, its soil
/// and water): columns named with units, and a sentence on how each was
/// derived. Sand (k ≥ 1e-6 m/s, drained) gives q with φ and with φ − 5°;
/// clay (k < 1e-6 m/s, undrained) gives q = su Nc sc dc + γ' D with su of
/// [`su_from_geostatic`].
pub fn scene_curves(scene: &crate::Scene, d_over_diameter: &[f64]) -> Result<(Vec<String>, Vec<Vec<f64>>, String), String> {
    let so = scene.soil.as_ref().ok_or("the scene has no soil")?;
    let rho_w = scene.water.as_ref().map(|w| w.density_kg_m3).unwrap_or(0.0);
    let gamma_eff = (1.0 - so.porosity) * (so.grain_density_kg_m3 - rho_w) * scene.simulation.gravity_m_s2;
    let (diameter_m, lb) = scene
        .bodies
        .iter()
        .find_map(|b| match b.shape {
            crate::scene::ShapeSection::Spudcan { diameter_m, underside_height_m, .. } => Some((diameter_m, underside_height_m)),
            _ => None,
        })
        .ok_or("the scene has no spudcan body")?;
    let curve = |soil: Soil| -> Vec<f64> {
        let c = penetration_curve(diameter_m, lb, soil, d_over_diameter);
        d_over_diameter.iter().map(|r| c.iter().find(|p| p.d_over_diameter == *r).map(|p| p.resistance_pa).unwrap_or(0.0)).collect()
    };
    let phi = so.friction_angle_deg;
    if so.permeability_m_s >= 1e-6 {
        let names = vec![format!("iso_phi_{phi}deg [Pa]"), format!("iso_phi_{}deg [Pa]", phi - 5.0)];
        let cols = vec![
            curve(Soil::Sand { phi_deg: phi, gamma_eff_n_m3: gamma_eff }),
            curve(Soil::Sand { phi_deg: phi - 5.0, gamma_eff_n_m3: gamma_eff }),
        ];
        let how = format!(
            "drained sand: q = 0.5 γ' B Nγ sγ dγ + p'0 Nq sq dq with φ = {phi}° and φ − 5° = {}°, γ' = {gamma_eff:.0} N/m³, \
             D = {diameter_m} m, B the diameter in contact while the cone enters; resistance = q B²/D²",
            phi - 5.0
        );
        Ok((names, cols, how))
    } else {
        let k0 = so.k0.unwrap_or(1.0 - phi.to_radians().sin());
        let su = su_from_geostatic(so.cohesion_pa, so.cohesion_gradient_pa_m, phi, k0, gamma_eff);
        let names = vec!["iso_clay [Pa]".to_string(), "su_at_depth [Pa]".to_string()];
        let su_col = d_over_diameter.iter().map(|r| su.at(r * diameter_m)).collect();
        let how = format!(
            "undrained clay: q = su(d) Nc sc dc + γ' d, Nc = {NC}, sc = {SC}, dc = 1 + 0.2 d/B ≤ 1.5; \
             su = c cos φ + sin φ (1 + 2K0)/3 γ' z = {:.0} Pa + {:.0} Pa/m · z (c = {} Pa, φ = {phi}°, K0 = {k0:.3}, \
             γ' = {gamma_eff:.0} N/m³); resistance = q B²/D²",
            su.at_mudline_pa, su.gradient_pa_m, so.cohesion_pa
        );
        Ok((names, vec![curve(Soil::Clay { su, gamma_eff_n_m3: gamma_eff }), su_col], how))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_match_published_tables() {
        // Vesic (1973) table, also in most textbooks: φ = 30°: Nq 18.40, Nγ 22.40; φ = 35°: 33.30, 48.03
        assert!((nq(30.0) - 18.40).abs() < 0.01);
        assert!((n_gamma(30.0) - 22.40).abs() < 0.01);
        assert!((nq(35.0) - 33.30).abs() < 0.01);
        assert!((n_gamma(35.0) - 48.03).abs() < 0.01);
        assert!((nq(0.0) - 1.0).abs() < 1e-12);
        assert!(n_gamma(0.0).abs() < 1e-12);
    }

    #[test]
    fn su_from_geostatic_by_hand() {
        // c = 1 kPa, φ = 30°, K0 = 0.5, γ' = 6 kN/m³: su = 866 Pa + 0.5 · (2/3) · 6000 z = 866 + 2000 z
        let su = su_from_geostatic(1000.0, 0.0, 30.0, 0.5, 6000.0);
        assert!((su.at_mudline_pa - 866.0254).abs() < 1e-3);
        assert!((su.gradient_pa_m - 2000.0).abs() < 1e-9);
    }

    #[test]
    fn sand_by_hand() {
        // φ = 30°, γ' = 9 kN/m³, B = 6 m, D = 3 m, worked by hand:
        // Nq = e^{π/√3}·3 = 18.4011, Nγ = 2·19.4011/√3 = 22.4025, sq = 1.57735, sγ = 0.6,
        // dq = 1 + 2(1/√3)(0.25)·atan(0.5) = 1.1338435, p'0 = 27 kPa
        let c = sand(30.0, 9000.0, 6.0, 3.0);
        assert!((c.sq - 1.577350).abs() < 1e-6);
        assert!((c.dq - 1.1338435).abs() < 1e-7);
        let sw = 0.5 * 9000.0 * 6.0 * 22.4025 * 0.6;
        let sur = 27000.0 * 18.4011 * 1.577350 * 1.1338435;
        assert!((c.self_weight_pa - sw).abs() < 1e-4 * sw, "{} vs {sw}", c.self_weight_pa);
        assert!((c.surcharge_pa - sur).abs() < 1e-4 * sur, "{} vs {sur}", c.surcharge_pa);
        // at the mudline only the self-weight term is left
        let s0 = sand(30.0, 9000.0, 6.0, 0.0);
        assert_eq!(s0.surcharge_pa, 0.0);
        assert!((s0.dq - 1.0).abs() < 1e-15);
        // φ − 5° gives less
        let (a, b) = sand_iso_pair(30.0, 9000.0, 6.0, 3.0);
        assert!(b < a);
        assert!((b - sand(25.0, 9000.0, 6.0, 3.0).q_pa()).abs() < 1e-9);
    }

    #[test]
    fn clay_by_hand() {
        // su = 10 kPa + 2 kPa/m, γ' = 6 kN/m³, B = 12.5 m, D = 5 m:
        // su(5) = 20 kPa, dc = 1 + 0.2·0.4 = 1.08, q = 20·5.14·1.2·1.08 + 30 = 133.2288 + 30 kPa
        let su = LinearProfile { at_mudline_pa: 10e3, gradient_pa_m: 2e3 };
        assert!((clay(su, 6000.0, 12.5, 5.0) - 163_228.8).abs() < 1e-6);
        // dc is capped at 1.5 (D/B ≥ 2.5)
        assert_eq!(dc(1.0, 10.0), 1.5);
        assert!((dc(1.0, 2.5) - 1.5).abs() < 1e-15);
    }

    #[test]
    fn penetration_curve_geometry() {
        let soil = Soil::Sand { phi_deg: 31.5, gamma_eff_n_m3: 9000.0 };
        let pts = penetration_curve(6.0, 0.54, soil, &[-0.2, -0.045, 0.0, 0.1, 0.3]);
        // d/D = −0.2 is above the mudline: no contact
        assert_eq!(pts.len(), 4);
        // half the cone in: B = D/2, resistance over the full area is a quarter of q
        let p = pts[0];
        assert!((p.contact_diameter_m - 3.0).abs() < 1e-9);
        assert!((p.resistance_pa - p.q_pa / 4.0).abs() < 1e-9 * p.q_pa);
        // fully in: B = D and resistance = q; the capacity grows with depth
        assert!((pts[1].contact_diameter_m - 6.0).abs() < 1e-12);
        assert!(pts.windows(2).all(|w| w[1].resistance_pa > w[0].resistance_pa));
        let q = sand(31.5, 9000.0, 6.0, 1.8).q_pa();
        assert!((pts[3].q_pa - q).abs() < 1e-9 * q);
    }
}
