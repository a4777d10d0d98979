//! Probes: the columns of `series.csv` (method outputs at points, levels,
//! fronts, body forces, spudcan quantities), each with a `name [unit]` header.
//!
//! Point values are Shepard interpolations over real particles within the
//! kernel support (NaN where the phase is absent, never a made-up value).

use crate::physics::drucker_prager::invariants;
use crate::scene::{Component, Geometry, Phase, ProbeKind, SpudcanQuantity, StressMeasure};
use crate::sim::Simulation;

/// Unit of a probe's value.
pub fn unit(sim: &Simulation, kind: &ProbeKind) -> &'static str {
    let plane = sim.cfg().geometry == Geometry::PlaneStrain;
    match kind {
        ProbeKind::PorePressure { .. }
        | ProbeKind::ExcessPorePressure { .. }
        | ProbeKind::EffectiveStress { .. }
        | ProbeKind::BodyStress { .. }
        | ProbeKind::MaxExcessPorePressure {} => "Pa",
        ProbeKind::Velocity { .. } => "m/s",
        ProbeKind::FreeSurfaceLevel { .. }
        | ProbeKind::LevelDifference { .. }
        | ProbeKind::FrontPosition { .. }
        | ProbeKind::BodyDisplacement { .. } => "m",
        ProbeKind::BodyForce { .. } => {
            if plane {
                "N/m"
            } else {
                "N"
            }
        }
        ProbeKind::Spudcan { quantity, .. } => match quantity {
            SpudcanQuantity::TipDepth | SpudcanQuantity::Penetration => "m",
            SpudcanQuantity::PenetrationOverDiameter => "-",
            SpudcanQuantity::ResistanceForce => "N",
            SpudcanQuantity::Resistance | SpudcanQuantity::PorePressureBase | SpudcanQuantity::ExcessPorePressureBase => "Pa",
            SpudcanQuantity::Velocity => "m/s",
        },
    }
}

/// `name [unit]` of every probe, in scene order.
pub fn headers(sim: &Simulation) -> Vec<String> {
    sim.scene().probes.iter().map(|p| format!("{} [{}]", p.name, unit(sim, &p.kind))).collect()
}

/// Current values of every probe, in scene order.
pub fn values(sim: &Simulation) -> Vec<f64> {
    sim.scene().probes.iter().map(|p| value(sim, &p.kind)).collect()
}

/// Hydrostatic pressure of still water at elevation z [Pa], for the model's
/// compressible water (Tait), from `water.reference_level_m`.
pub fn hydrostatic_pa(sim: &Simulation, z: f64) -> f64 {
    match sim.water_params() {
        Some(wp) => crate::scene::hydrostatic_pressure(wp.tait.rho0, wp.tait.c0, sim.cfg().gravity, (wp.reference_level - z).max(0.0)),
        None => 0.0,
    }
}

/// Shepard interpolation of a water quantity at (x, z).
pub fn water_at(sim: &Simulation, x: f64, z: f64, f: impl Fn(usize) -> f64) -> f64 {
    let (Some(w), Some(pts)) = (sim.water(), sim.water_points()) else { return f64::NAN };
    if pts.pts.len() != w.len() {
        return f64::NAN;
    }
    let k = sim.cfg().kernel;
    let (mut num, mut den) = (0.0, 0.0);
    ctx(sim).for_neighbours(pts, x, z, |a, p, _, _, r2| {
        let wgt = p.area * k.w(r2.sqrt());
        num += wgt * f(a);
        den += wgt;
    });
    if den > 0.0 {
        num / den
    } else {
        f64::NAN
    }
}

/// Shepard interpolation of a soil quantity at (x, z).
pub fn soil_at(sim: &Simulation, x: f64, z: f64, f: impl Fn(usize) -> f64) -> f64 {
    let (Some(s), Some(pts)) = (sim.soil(), sim.soil_points()) else { return f64::NAN };
    if pts.pts.len() != s.len() {
        return f64::NAN;
    }
    let k = sim.cfg().kernel;
    let (mut num, mut den) = (0.0, 0.0);
    ctx(sim).for_neighbours(pts, x, z, |i, p, _, _, r2| {
        let wgt = p.area * k.w(r2.sqrt());
        num += wgt * f(i);
        den += wgt;
    });
    if den > 0.0 {
        num / den
    } else {
        f64::NAN
    }
}

fn ctx(sim: &Simulation) -> crate::physics::points::Ctx<'_> {
    sim.cfg().ctx()
}

/// Spacing of free water (the surface probes' half-particle offset) [m].
fn free_water_spacing(sim: &Simulation) -> f64 {
    sim.cfg().spacing_m * sim.scene().water.as_ref().and_then(|w| w.free_water_spacing_ratio).unwrap_or(1.0)
}

/// Elevation of the water surface in the column |x_a − x| < Δd [m].
pub fn surface_level(sim: &Simulation, x: f64) -> f64 {
    let Some(w) = sim.water() else { return f64::NAN };
    let dd = sim.cfg().spacing_m;
    let top = (0..w.len()).filter(|&a| (w.x[a] - x).abs() < dd).map(|a| w.z[a]).fold(f64::NEG_INFINITY, f64::max);
    if top.is_finite() {
        top + 0.5 * free_water_spacing(sim)
    } else {
        f64::NAN
    }
}

/// Largest excess pore pressure over all water particles and, in undrained
/// soil, over the soil particles [Pa].
pub fn max_excess_pore_pressure(sim: &Simulation) -> f64 {
    let water = sim.water().map(|w| (0..w.len()).map(|a| w.pressure[a] - hydrostatic_pa(sim, w.z[a])).fold(f64::NEG_INFINITY, f64::max));
    // drained soil has no excess pore pressure: its maximum is 0
    let drained = sim.soil_params().is_some_and(|sp| sp.drainage == crate::scene::Drainage::Drained);
    let soil = sim.soil().map(|s| s.excess_pore_pressure.iter().cloned().fold(if drained { 0.0 } else { f64::NEG_INFINITY }, f64::max));
    match (water, soil) {
        (Some(w), Some(s)) if s.is_finite() => w.max(s),
        (_, Some(s)) if s.is_finite() => s,
        (Some(w), _) => w,
        _ => f64::NAN,
    }
}

/// Pore pressure and excess pore pressure at (x, z) [Pa]: in drained and
/// undrained soil (soil within the kernel support), the still water's
/// pressure plus the soil's excess (Shepard mean; 0 when drained); elsewhere
/// the Shepard mean over the water within the support; where there is none
/// either, the still water's hydrostatic pressure and no excess. So the value
/// is always finite in a scene with water.
pub fn pore_pressure_at(sim: &Simulation, x: f64, z: f64) -> (f64, f64) {
    let hyd = hydrostatic_pa(sim, z);
    if let (Some(sp), Some(s)) = (sim.soil_params(), sim.soil()) {
        if sp.drainage.single_phase() {
            let pe = if s.excess_pore_pressure.is_empty() { soil_at(sim, x, z, |_| 0.0) } else { soil_at(sim, x, z, |i| s.excess_pore_pressure[i]) };
            if pe.is_finite() {
                return (hyd + pe, pe);
            }
        }
    }
    if let Some(w) = sim.water() {
        let p = water_at(sim, x, z, |a| w.pressure[a]);
        if p.is_finite() {
            return (p, water_at(sim, x, z, |a| w.pressure[a] - hydrostatic_pa(sim, w.z[a])));
        }
    }
    if sim.water_params().is_some() {
        (hyd, 0.0)
    } else {
        (f64::NAN, f64::NAN)
    }
}

fn stress_measure(sim: &Simulation, i: usize, m: StressMeasure) -> f64 {
    let s = sim.soil().expect("soil");
    let sig = crate::tensor::Sym3 { xx: s.sxx[i], zz: s.szz[i], xz: s.sxz[i], hh: s.shh[i] };
    match m {
        StressMeasure::Xx => sig.xx,
        StressMeasure::Zz => sig.zz,
        StressMeasure::Xz => sig.xz,
        StressMeasure::Hoop => sig.hh,
        StressMeasure::Mean => -(sig.xx + sig.zz + sig.hh) / 3.0,
        StressMeasure::Deviatoric => 3f64.sqrt() * invariants(&sig).sqrt_j2,
    }
}

/// The spudcan quantities of a body (issue 3's outputs).
pub fn spudcan(sim: &Simulation, body: usize, q: SpudcanQuantity) -> f64 {
    let b = &sim.bodies()[body];
    let Some(dims) = b.spudcan else { return f64::NAN };
    let tip = dims.tip_z0_m + b.offset_m[1];
    let mudline = sim.mudline_m().unwrap_or(f64::NAN);
    let dd = sim.cfg().spacing_m;
    let base = (0.5 * dd, tip - dd);
    match q {
        SpudcanQuantity::TipDepth => mudline - tip,
        SpudcanQuantity::Penetration => mudline - (tip + dims.underside_height_m),
        SpudcanQuantity::PenetrationOverDiameter => (mudline - (tip + dims.underside_height_m)) / dims.diameter_m,
        SpudcanQuantity::ResistanceForce => b.mean_force_n()[1],
        SpudcanQuantity::Resistance => b.mean_force_n()[1] / (std::f64::consts::PI * 0.25 * dims.diameter_m * dims.diameter_m),
        SpudcanQuantity::PorePressureBase => pore_pressure_at(sim, base.0, base.1).0,
        SpudcanQuantity::ExcessPorePressureBase => pore_pressure_at(sim, base.0, base.1).1,
        SpudcanQuantity::Velocity => -b.velocity_m_s[1],
    }
}

pub fn value(sim: &Simulation, kind: &ProbeKind) -> f64 {
    let body_index = |name: &str| sim.bodies().iter().position(|b| b.name == name);
    match kind {
        ProbeKind::PorePressure { x_m, z_m } => pore_pressure_at(sim, *x_m, *z_m).0,
        ProbeKind::ExcessPorePressure { x_m, z_m } => pore_pressure_at(sim, *x_m, *z_m).1,
        ProbeKind::EffectiveStress { x_m, z_m, measure } => soil_at(sim, *x_m, *z_m, |i| stress_measure(sim, i, *measure)),
        ProbeKind::Velocity { x_m, z_m, phase, component } => match phase {
            Phase::Water => {
                let w = sim.water().expect("water");
                water_at(sim, *x_m, *z_m, |a| if *component == Component::X { w.vx[a] } else { w.vz[a] })
            }
            Phase::Soil => {
                let s = sim.soil().expect("soil");
                soil_at(sim, *x_m, *z_m, |i| if *component == Component::X { s.vx[i] } else { s.vz[i] })
            }
        },
        ProbeKind::FreeSurfaceLevel { x_m } => surface_level(sim, *x_m),
        ProbeKind::LevelDifference { x_left_m, x_right_m } => surface_level(sim, *x_left_m) - surface_level(sim, *x_right_m),
        ProbeKind::FrontPosition { below_z_m } => {
            let Some(w) = sim.water() else { return f64::NAN };
            let zmax = below_z_m.unwrap_or(f64::INFINITY);
            let front = (0..w.len()).filter(|&a| w.z[a] < zmax).map(|a| w.x[a]).fold(f64::NEG_INFINITY, f64::max);
            front + 0.5 * free_water_spacing(sim)
        }
        ProbeKind::BodyForce { body, component } => match body_index(body) {
            Some(b) => sim.bodies()[b].mean_force_n()[if *component == Component::X { 0 } else { 1 }],
            None => f64::NAN,
        },
        ProbeKind::BodyStress { body } => match body_index(body) {
            Some(b) => sim.bodies()[b].mean_force_n()[1] / sim.bodies()[b].projected_area_m2,
            None => f64::NAN,
        },
        ProbeKind::BodyDisplacement { body } => match body_index(body) {
            Some(b) => sim.bodies()[b].offset_m[1],
            None => f64::NAN,
        },
        ProbeKind::Spudcan { body, quantity } => match body_index(body) {
            Some(b) => spudcan(sim, b, *quantity),
            None => f64::NAN,
        },
        ProbeKind::MaxExcessPorePressure {} => max_excess_pore_pressure(sim),
    }
}
