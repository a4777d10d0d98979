//! The FMU's variable table: the one place that defines value references,
//! names, types, causality, variability, initial, units, ranges, start values
//! and descriptions. `modelDescription.xml`, the FMU documentation and the
//! getters/setters of [`super::instance`] are all derived from it.
//!
//! Each FMU runs the one scene it was packaged with (`fmu-build` makes one FMU
//! per scene); parameters take their start values from that scene
//! ([`start_value`]), so a parameter left unset and one set to its start value
//! give the same run.

use super::setup::SpudcanScene;

/// FMI 2.0 base type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    Real,
    Integer,
    Boolean,
    String,
}

impl Type {
    pub fn xml_name(self) -> &'static str {
        match self {
            Type::Real => "Real",
            Type::Integer => "Integer",
            Type::Boolean => "Boolean",
            Type::String => "String",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    /// Computed from parameters; readable, never set (initial = calculated).
    CalculatedParameter,
    Input,
    Output,
}

impl Causality {
    pub fn xml_name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Set before initialisation, constant afterwards.
    Fixed,
    /// Changes only at communication points (Integer outputs).
    Discrete,
    Continuous,
}

impl Variability {
    pub fn xml_name(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// Every variable of the FMU, by role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Id {
    // parameters
    LoadControl,
    Spacing,
    Diameter,
    SpudcanMass,
    SpudcanDampingRatio,
    FrictionAngle,
    DilatancyAngle,
    Cohesion,
    YoungsModulus,
    PoissonRatio,
    Porosity,
    Permeability,
    GrainDensity,
    InterfaceFriction,
    Drainage,
    // calculated parameters
    SpudcanDamping,
    // inputs
    Velocity,
    Load,
    // outputs
    Penetration,
    PenetrationOverDiameter,
    TipDepth,
    ResistanceForce,
    Resistance,
    ResistanceForceNow,
    ResistanceNow,
    PorePressureBase,
    ExcessPorePressureBase,
    MaxExcessPorePressure,
    SpudcanVelocity,
    StableTimeStep,
    ParticleCount,
    ParticlesLeftDomain,
}

/// One row of the table.
#[derive(Clone, Copy, Debug)]
pub struct Variable {
    pub id: Id,
    pub name: &'static str,
    pub vr: u32,
    pub ty: Type,
    pub causality: Causality,
    pub variability: Variability,
    /// Unit name, declared in `UnitDefinitions` ([`UNITS`]); `None` for dimensionless.
    pub unit: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// The scene key a parameter sets (named in error messages and the docs).
    pub scene_key: Option<&'static str>,
    pub description: &'static str,
}

impl Variable {
    /// The `initial` attribute written to the model description.
    pub fn initial(&self) -> Option<&'static str> {
        match self.causality {
            Causality::Parameter => Some("exact"),
            Causality::CalculatedParameter => Some("calculated"),
            Causality::Input => None,
            Causality::Output => Some("calculated"),
        }
    }

    /// Whether the model description carries a start value.
    pub fn has_start(&self) -> bool {
        matches!(self.causality, Causality::Parameter | Causality::Input)
    }
}

/// A unit of `UnitDefinitions`: name, SI base-unit exponents (kg, m, s, rad)
/// and the factor to the base unit.
#[derive(Clone, Copy, Debug)]
pub struct Unit {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub rad: i32,
    pub factor: f64,
}

pub const UNITS: &[Unit] = &[
    Unit { name: "m", kg: 0, m: 1, s: 0, rad: 0, factor: 1.0 },
    Unit { name: "m/s", kg: 0, m: 1, s: -1, rad: 0, factor: 1.0 },
    Unit { name: "s", kg: 0, m: 0, s: 1, rad: 0, factor: 1.0 },
    Unit { name: "kg", kg: 1, m: 0, s: 0, rad: 0, factor: 1.0 },
    Unit { name: "kg/m3", kg: 1, m: -3, s: 0, rad: 0, factor: 1.0 },
    Unit { name: "N", kg: 1, m: 1, s: -2, rad: 0, factor: 1.0 },
    Unit { name: "Pa", kg: 1, m: -1, s: -2, rad: 0, factor: 1.0 },
    Unit { name: "N.s/m", kg: 1, m: 0, s: -1, rad: 0, factor: 1.0 },
    Unit { name: "deg", kg: 0, m: 0, s: 0, rad: 1, factor: std::f64::consts::PI / 180.0 },
];

/// Log categories the FMU's logger honours (`fmi2SetDebugLogging`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogCategory {
    Events,
    Calls,
    StatusWarning,
    StatusDiscard,
    StatusError,
    StatusFatal,
}

impl LogCategory {
    pub const ALL: [LogCategory; 6] = [
        LogCategory::Events,
        LogCategory::Calls,
        LogCategory::StatusWarning,
        LogCategory::StatusDiscard,
        LogCategory::StatusError,
        LogCategory::StatusFatal,
    ];

    pub fn name(self) -> &'static str {
        match self {
            LogCategory::Events => "logEvents",
            LogCategory::Calls => "logFmiCalls",
            LogCategory::StatusWarning => "logStatusWarning",
            LogCategory::StatusDiscard => "logStatusDiscard",
            LogCategory::StatusError => "logStatusError",
            LogCategory::StatusFatal => "logStatusFatal",
        }
    }

    pub fn description(self) -> &'static str {
        match self {
            LogCategory::Events => "Mode changes, scene and parameters applied at initialisation, step summaries",
            LogCategory::Calls => "Every FMI function call with its arguments",
            LogCategory::StatusWarning => "Messages of calls that return fmi2Warning",
            LogCategory::StatusDiscard => "Messages of calls that return fmi2Discard",
            LogCategory::StatusError => "Messages of calls that return fmi2Error (bad arguments, bad parameters, solver failures)",
            LogCategory::StatusFatal => "Messages of calls that return fmi2Fatal (internal errors)",
        }
    }

    pub fn from_name(name: &str) -> Option<LogCategory> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    pub fn bit(self) -> u8 {
        1 << (self as u8)
    }
}

macro_rules! var {
    ($id:ident, $name:literal, $vr:literal, $ty:ident, $caus:ident, $var:ident, $unit:expr, $min:expr, $max:expr, $key:expr, $desc:literal) => {
        Variable {
            id: Id::$id,
            name: $name,
            vr: $vr,
            ty: Type::$ty,
            causality: Causality::$caus,
            variability: Variability::$var,
            unit: $unit,
            min: $min,
            max: $max,
            scene_key: $key,
            description: $desc,
        }
    };
}

/// The table, in model-description order. Retired value references, never to
/// be reused: 0 (`scene`, a String parameter choosing the scene; each FMU
/// runs the scene it is packaged with).
#[rustfmt::skip]
pub const VARIABLES: &[Variable] = &[
    var!(LoadControl, "load_control", 1, Boolean, Parameter, Fixed, None, None, None, Some("bodies[spudcan].motion"),
        "false: the spudcan follows the input velocity; true: it is driven by the input load (Newton's law with spudcan_mass)"),
    var!(Spacing, "spacing", 2, Real, Parameter, Fixed, Some("m"), None, None, Some("simulation.spacing_m"),
        "Initial particle spacing"),
    var!(Diameter, "diameter", 3, Real, Parameter, Fixed, Some("m"), None, None, Some("bodies[spudcan].shape.diameter_m"),
        "Spudcan diameter; the spudcan's heights and leg radius are scaled in proportion"),
    var!(SpudcanMass, "spudcan_mass", 4, Real, Parameter, Fixed, Some("kg"), None, None, Some("bodies[spudcan].motion.mass_kg"),
        "Mass of the spudcan in load control (Newton's law); a spudcan lighter than the soil it touches swings at the step scale, and a dead-weight preload is the load's mass, load / g"),
    var!(SpudcanDampingRatio, "spudcan_damping_ratio", 15, Real, Parameter, Fixed, None, Some(0.0), None, Some("bodies[spudcan].motion.damping_n_s_m"),
        "Damping of the spudcan in load control (Newton's law) as a fraction of critical damping 2 sqrt(E D m) of spudcan_mass against the soil's elastic stiffness youngs_modulus x diameter; start: the scene's damping over that, or 1 when the scene gives none"),
    var!(FrictionAngle, "friction_angle", 5, Real, Parameter, Fixed, Some("deg"), Some(0.0), Some(90.0), Some("soil.friction_angle_deg"),
        "Soil friction angle"),
    var!(DilatancyAngle, "dilatancy_angle", 6, Real, Parameter, Fixed, Some("deg"), Some(0.0), Some(90.0), Some("soil.dilatancy_angle_deg"),
        "Soil dilatancy angle (at most the friction angle)"),
    var!(Cohesion, "cohesion", 7, Real, Parameter, Fixed, Some("Pa"), Some(0.0), None, Some("soil.cohesion_pa"),
        "Soil cohesion at the soil surface (the scene's increase with depth is kept)"),
    var!(YoungsModulus, "youngs_modulus", 8, Real, Parameter, Fixed, Some("Pa"), None, None, Some("soil.youngs_modulus_pa"),
        "Soil Young's modulus at the soil surface (the scene's increase with depth is kept)"),
    var!(PoissonRatio, "poisson_ratio", 9, Real, Parameter, Fixed, None, Some(-1.0), Some(0.5), Some("soil.poisson_ratio"),
        "Soil Poisson's ratio"),
    var!(Porosity, "porosity", 10, Real, Parameter, Fixed, None, Some(0.0), Some(1.0), Some("soil.porosity"),
        "Initial soil porosity"),
    var!(Permeability, "permeability", 11, Real, Parameter, Fixed, Some("m/s"), Some(0.0), Some(1.0), Some("soil.permeability_m_s"),
        "Soil hydraulic conductivity (Darcy)"),
    var!(GrainDensity, "grain_density", 12, Real, Parameter, Fixed, Some("kg/m3"), None, None, Some("soil.grain_density_kg_m3"),
        "Density of the soil grains"),
    var!(InterfaceFriction, "interface_friction", 13, Real, Parameter, Fixed, None, Some(0.0), None, Some("bodies[spudcan].soil_friction"),
        "Coulomb friction coefficient tan(delta) between spudcan and soil"),
    var!(Drainage, "drainage", 16, String, Parameter, Fixed, None, None, None, Some("soil.drainage"),
        "Drainage model of the soil: coupled (the two-phase mixture, water particles in the pores), drained (effective stress under still hydrostatic pore water) or undrained (excess pore pressure from the skeleton's volumetric strain, no relative flow); start: the scene's model"),
    var!(SpudcanDamping, "spudcan_damping", 14, Real, CalculatedParameter, Fixed, Some("N.s/m"), None, None, None,
        "Linear damping of the spudcan in load control: spudcan_damping_ratio x 2 sqrt(youngs_modulus x diameter x spudcan_mass)"),
    var!(Velocity, "velocity", 20, Real, Input, Continuous, Some("m/s"), None, None, None,
        "Spudcan velocity, downward positive (velocity control); held over each communication step"),
    var!(Load, "load", 21, Real, Input, Continuous, Some("N"), None, None, None,
        "Vertical load on the spudcan, downward positive (load control); held over each communication step"),
    var!(Penetration, "penetration", 30, Real, Output, Continuous, Some("m"), None, None, None,
        "Depth of the lowest point of the spudcan's widest section below the original mudline"),
    var!(PenetrationOverDiameter, "penetration_over_diameter", 42, Real, Output, Continuous, None, None, None, None,
        "penetration over the spudcan's diameter, d/D"),
    var!(TipDepth, "tip_depth", 31, Real, Output, Continuous, Some("m"), None, None, None,
        "Depth of the spudcan tip below the original mudline"),
    var!(ResistanceForce, "resistance_force", 32, Real, Output, Continuous, Some("N"), None, None, None,
        "Vertical force of soil and water on the spudcan, upward positive, averaged over the last communication step (its impulse over the step divided by the step's length), so it depends on the step size; resistance_force_now is the value at the communication point"),
    var!(Resistance, "resistance", 33, Real, Output, Continuous, Some("Pa"), None, None, None,
        "resistance_force over the spudcan's plan area pi D^2/4 (averaged over the last communication step)"),
    var!(ResistanceForceNow, "resistance_force_now", 40, Real, Output, Continuous, Some("N"), None, None, None,
        "Vertical force of soil and water on the spudcan, upward positive, at the communication point: the force of the last solver step (at most one stable_time_step before the point); penalty contact makes it spiky"),
    var!(ResistanceNow, "resistance_now", 41, Real, Output, Continuous, Some("Pa"), None, None, None,
        "resistance_force_now over the spudcan's plan area pi D^2/4"),
    var!(PorePressureBase, "pore_pressure_base", 34, Real, Output, Continuous, Some("Pa"), None, None, None,
        "Pore water pressure (gauge) one particle spacing below the spudcan tip: in drained and undrained soil the still water's pressure plus the soil's excess there (Shepard mean over the soil particles within the kernel support); in the coupled model the Shepard mean over the water particles there; with neither near, the still water's hydrostatic pressure. Always finite"),
    var!(ExcessPorePressureBase, "excess_pore_pressure_base", 35, Real, Output, Continuous, Some("Pa"), None, None, None,
        "Excess (above hydrostatic) pore pressure one particle spacing below the spudcan tip (pore_pressure_base less the still water's pressure there; 0 in drained soil and where no soil or water is near)"),
    var!(MaxExcessPorePressure, "max_excess_pore_pressure", 36, Real, Output, Continuous, Some("Pa"), None, None, None,
        "Largest excess pore pressure: over the water particles (coupled), over the soil particles (undrained; 0 when drained)"),
    var!(SpudcanVelocity, "spudcan_velocity", 37, Real, Output, Continuous, Some("m/s"), None, None, None,
        "Spudcan velocity over the last solver step, downward positive"),
    var!(StableTimeStep, "stable_time_step", 38, Real, Output, Continuous, Some("s"), None, None, None,
        "CFL-stable solver time step of the last evaluation (0 before the first step)"),
    var!(ParticleCount, "particle_count", 39, Integer, Output, Discrete, None, None, None, None,
        "Number of soil and water particles in the domain (particles passing an open edge leave it and are removed; the log says how many)"),
    var!(ParticlesLeftDomain, "particles_left_domain", 43, Integer, Output, Discrete, None, None, None, None,
        "Number of soil and water particles that have left the domain through an open edge since the start"),
];

/// The row of a value reference, if any.
pub fn by_vr(vr: u32) -> Option<&'static Variable> {
    VARIABLES.iter().find(|v| v.vr == vr)
}

/// The row of a variable.
pub fn by_id(id: Id) -> &'static Variable {
    VARIABLES.iter().find(|v| v.id == id).expect("every Id has a row in VARIABLES")
}

/// The row of a variable name.
pub fn by_name(name: &str) -> Option<&'static Variable> {
    VARIABLES.iter().find(|v| v.name == name)
}

/// 1-based index in `ModelVariables` (for `ModelStructure`).
pub fn index_of(id: Id) -> usize {
    1 + VARIABLES.iter().position(|v| v.id == id).expect("every Id has a row in VARIABLES")
}

/// The outputs, in table order.
pub fn outputs() -> impl Iterator<Item = &'static Variable> {
    VARIABLES.iter().filter(|v| v.causality == Causality::Output)
}

/// A value of any of the four base types.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl Value {
    /// The value as written in a model description's `start` attribute.
    pub fn xml(&self) -> String {
        match self {
            // Rust's `{}` for f64 is the shortest text that reads back to the same number.
            Value::Real(v) => format!("{v}"),
            Value::Integer(v) => format!("{v}"),
            Value::Boolean(v) => if *v { "true".into() } else { "false".into() },
            Value::String(s) => s.clone(),
        }
    }
}

/// Start value of a parameter or input, taken from the FMU's scene; `None`
/// for calculated parameters and outputs (their `initial` is `calculated`).
pub fn start_value(id: Id, s: &SpudcanScene) -> Option<Value> {
    use Value::*;
    Some(match id {
        Id::LoadControl => Boolean(s.load_controlled()),
        Id::Spacing => Real(s.scene.simulation.spacing_m),
        Id::Diameter => Real(s.diameter_m()),
        Id::SpudcanMass => Real(s.spudcan_mass_kg()),
        Id::SpudcanDampingRatio => Real(s.spudcan_damping_ratio()),
        Id::FrictionAngle => Real(s.soil().friction_angle_deg),
        Id::DilatancyAngle => Real(s.soil().dilatancy_angle_deg),
        Id::Cohesion => Real(s.soil().cohesion_pa),
        Id::YoungsModulus => Real(s.soil().youngs_modulus_pa),
        Id::PoissonRatio => Real(s.soil().poisson_ratio),
        Id::Porosity => Real(s.soil().porosity),
        Id::Permeability => Real(s.soil().permeability_m_s),
        Id::GrainDensity => Real(s.soil().grain_density_kg_m3),
        Id::InterfaceFriction => Real(s.body().soil_friction),
        Id::Drainage => String(s.soil().drainage.name().to_string()),
        Id::Velocity => Real(s.start_velocity_m_s()),
        Id::Load => Real(s.start_load_n()),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn names_and_value_references_are_unique() {
        let names: HashSet<_> = VARIABLES.iter().map(|v| v.name).collect();
        let vrs: HashSet<_> = VARIABLES.iter().map(|v| v.vr).collect();
        let ids: HashSet<_> = VARIABLES.iter().map(|v| v.id).collect();
        assert_eq!(names.len(), VARIABLES.len());
        assert_eq!(vrs.len(), VARIABLES.len());
        assert_eq!(ids.len(), VARIABLES.len());
    }

    #[test]
    fn units_are_declared_and_combinations_are_legal() {
        for v in VARIABLES {
            if let Some(u) = v.unit {
                assert!(UNITS.iter().any(|d| d.name == u), "{}: unit {u} not in UNITS", v.name);
                assert_eq!(v.ty, Type::Real, "{}: only Real variables carry units", v.name);
            }
            match v.causality {
                Causality::Parameter | Causality::CalculatedParameter => assert_eq!(v.variability, Variability::Fixed, "{}", v.name),
                Causality::Input => assert_eq!(v.variability, Variability::Continuous, "{}", v.name),
                Causality::Output => {
                    let want = if v.ty == Type::Real { Variability::Continuous } else { Variability::Discrete };
                    assert_eq!(v.variability, want, "{}", v.name);
                }
            }
        }
    }
}
