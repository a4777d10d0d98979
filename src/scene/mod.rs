//! Scene files: what a simulation contains, read from TOML.
//!
//! A scene declares the domain and its walls, the phases it uses (a phase that is
//! not declared is neither allocated nor computed), particle regions, rigid bodies
//! and how each is driven, probes, and output intervals. Unknown keys are
//! rejected; every value is checked against its allowed range and an error names
//! the file, the key and the range ([`SceneError`]).
//!
//! Units are SI and carried in the key names (`spacing_m`, `cohesion_pa`).

mod build;
mod validate;

pub use build::{
    build_particles, build_report, hydrostatic_pressure, lattice_axes, thin_features, AxisPiece, BodyFill, BuildReport, InitialParticles,
    RegionFill, ThinFeature,
};

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// An error in a scene: which file, which key, what is wrong and what is allowed.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{}{key}: {message}", file.as_ref().map(|f| format!("{}: ", f.display())).unwrap_or_default())]
pub struct SceneError {
    pub file: Option<PathBuf>,
    /// Dotted key path, e.g. `soil.porosity` or `bodies[0].motion.gain`.
    pub key: String,
    pub message: String,
}

impl SceneError {
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self { file: None, key: key.into(), message: message.into() }
    }
    pub fn in_file(mut self, file: &Path) -> Self {
        self.file = Some(file.to_path_buf());
        self
    }
}

/// Plane strain (x, z) or axisymmetric (r, z) with the axis at x = 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Geometry {
    #[default]
    PlaneStrain,
    Axisymmetric,
}

/// What a domain edge is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallKind {
    /// Mirrored ghost particles with reversed velocity.
    NoSlip,
    /// Mirrored ghost particles with reversed normal velocity.
    FreeSlip,
    /// No wall: particles that leave the domain stop the run with a diagnosis.
    Open,
    /// Symmetry axis of an axisymmetric scene (mirrored, free-slip); left edge only.
    Axis,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub simulation: SimulationSection,
    pub domain: DomainSection,
    pub water: Option<WaterSection>,
    pub soil: Option<SoilSection>,
    #[serde(default)]
    pub bodies: Vec<BodySection>,
    #[serde(default)]
    pub probes: Vec<ProbeSection>,
    #[serde(default)]
    pub output: OutputSection,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSection {
    /// Free text shown in reports.
    #[serde(default)]
    pub description: String,
    #[serde(default)]
    pub geometry: Geometry,
    /// Initial particle spacing Δd [m].
    pub spacing_m: f64,
    /// h / Δd (method.md: 1.2).
    #[serde(default = "default_smoothing_ratio")]
    pub smoothing_ratio: f64,
    /// Simulated time at which `mudline run` stops [s].
    pub end_time_s: f64,
    /// Courant number C of Δt ≤ C h / c (Eq. 50).
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// Magnitude of gravity, acting in −z [m/s²].
    #[serde(default = "default_gravity")]
    pub gravity_m_s2: f64,
    /// Worker threads of this simulation's own pool (default: all cores).
    #[serde(default)]
    pub threads: Option<usize>,
    /// Stop with an error after this many steps (a guard for runaway runs).
    #[serde(default)]
    pub max_steps: Option<u64>,
}

fn default_smoothing_ratio() -> f64 {
    1.2
}
fn default_cfl() -> f64 {
    0.3
}
fn default_gravity() -> f64 {
    9.81
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSection {
    pub x_min_m: f64,
    pub x_max_m: f64,
    pub z_min_m: f64,
    pub z_max_m: f64,
    pub left: WallKind,
    pub right: WallKind,
    pub bottom: WallKind,
    pub top: WallKind,
}

/// Hydrostatic reference level of a water region: one elevation, or a
/// piecewise-linear table of (x [m], level [m]).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(untagged)]
pub enum LevelSpec {
    Constant(f64),
    Table(Vec<[f64; 2]>),
}

impl LevelSpec {
    pub fn at(&self, x: f64) -> f64 {
        match self {
            LevelSpec::Constant(l) => *l,
            LevelSpec::Table(t) => interpolate_table(t, x),
        }
    }

    /// The lowest level it gives anywhere (a table is linear between its rows).
    pub fn lowest(&self) -> f64 {
        match self {
            LevelSpec::Constant(l) => *l,
            LevelSpec::Table(t) => t.iter().map(|row| row[1]).fold(f64::INFINITY, f64::min),
        }
    }
}

/// Linear interpolation in a table of (key, value) rows sorted by key, held
/// constant outside it.
pub fn interpolate_table(t: &[[f64; 2]], key: f64) -> f64 {
    if t.is_empty() {
        return 0.0;
    }
    if key <= t[0][0] {
        return t[0][1];
    }
    for w in t.windows(2) {
        if key <= w[1][0] {
            let s = if w[1][0] > w[0][0] { (key - w[0][0]) / (w[1][0] - w[0][0]) } else { 1.0 };
            return w[0][1] + s * (w[1][1] - w[0][1]);
        }
    }
    t[t.len() - 1][1]
}

/// A region filled with particles on the scene's lattice (centres at
/// x_min + (i + ½)Δd): a rectangle (`x_m`, `z_m`) or a polygon (`polygon_m`).
#[derive(Clone, Debug, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// [x_min, x_max] of a rectangle [m].
    #[serde(default)]
    pub x_m: Option<[f64; 2]>,
    /// [z_min, z_max] of a rectangle [m].
    #[serde(default)]
    pub z_m: Option<[f64; 2]>,
    /// Vertices (x, z) of a simple polygon [m].
    #[serde(default)]
    pub polygon_m: Option<Vec<[f64; 2]>>,
    /// Water only: level from which the initial pressure is hydrostatic
    /// (default: the region's top) [m].
    #[serde(default)]
    pub hydrostatic_level_m: Option<LevelSpec>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaterSection {
    /// Reference intrinsic density ρ̃f0 [kg/m³].
    #[serde(default = "default_water_density")]
    pub density_kg_m3: f64,
    /// Numerical sound speed cf of the Tait equation [m/s].
    pub sound_speed_m_s: f64,
    /// Dynamic viscosity μ [Pa·s].
    #[serde(default = "default_water_viscosity")]
    pub viscosity_pa_s: f64,
    /// δ of the δ-SPH density diffusion (0 switches it off).
    #[serde(default = "default_delta")]
    pub delta_sph: f64,
    /// Form of the δ-SPH term: "linear" (default) subtracts the renormalised
    /// density gradients (Antuono et al. 2010), so only particle-scale noise is
    /// diffused; "hydrostatic" diffuses ρ̃ less its hydrostatic profile, which
    /// in pore water is a drainage of its own (an extra permeability of about
    /// n δ h g / c0) and costs one neighbour sweep less.
    #[serde(default)]
    pub delta_sph_form: DeltaSphForm,
    /// What the water's density rate is the divergence of (method.md §2.6):
    /// "mixture" advances the intrinsic density ρ̃ by the divergence
    /// of the mixture's volume flux, dρ̃/dt = −(ρ̃/n) ∇·(n v_f + (1 − n) v_s),
    /// and n_a moving with the soil leaves ρ̃ unchanged; "water" advances the
    /// apparent density n ρ̃ by −n ρ̃ ∇·v_f and takes ρ̃ = n ρ̃ / n_a with the
    /// n_a of the particle's place, so a particle leaving the soil (n_a from
    /// n to 1) must be compressed by the factor 1/n, which seals the soil
    /// surface to outflow. "water" is the default: "mixture" moves the coarse
    /// rest state of hydrostatic.toml (Δd 0.2 m, σ'zz 2.2 % → 3.0 % off
    /// geostatic, tolerance 2 %).
    #[serde(default)]
    pub continuity: WaterContinuity,
    /// Fraction per step by which each density relaxes towards the value its
    /// neighbours' packing implies, ρ Σ_b A_b W_ab / C0 (C0 the coverage of the
    /// initial square lattice), where the kernel support is full. The
    /// continuity density does not see particles drifting closer together
    /// (measured: +9.5 % over-packing in 50 s of a U-tube at rest); 0 = off.
    #[serde(default)]
    pub packing_relaxation: f64,
    /// Spacing of the water sites outside the soil regions over spacing_m,
    /// Δd_w/Δd [-] (default 1). Pore water is filled at spacing_m with mass n ρ̃ Δd²,
    /// free water at this spacing with mass ρ̃ Δd_w²; with Δd_w = √n Δd the two
    /// masses agree, and free water that seeps into the soil spreads to the
    /// soil's spacing instead of to Δd/√n (1.5 Δd for n = 0.45), where the
    /// kernel (h = 1.2 Δd) no longer resolves it.
    #[serde(default)]
    pub free_water_spacing_ratio: Option<f64>,
    /// Artificial viscosity αΠ.
    #[serde(default = "default_water_av")]
    pub artificial_viscosity: f64,
    /// Artificial viscosity βΠ.
    #[serde(default)]
    pub artificial_viscosity_beta: f64,
    /// Artificial pressure ε (Eq. 48; the paper's value is 0.2). Off by default:
    /// where water goes into tension at a free surface (a dam-break tip, water
    /// following a descending spudcan) its repulsion feeds the tension it answers
    /// and the particles blow apart.
    #[serde(default = "default_art_pressure")]
    pub artificial_pressure: f64,
    /// Vapour pressure of the water, absolute [Pa] (default 2,340 Pa, fresh
    /// water at 20 °C; sea water at 5–15 °C is 0.9–1.7 kPa): the water
    /// cavitates rather than carry a lower pressure.
    #[serde(default = "default_vapour_pressure")]
    pub vapour_pressure_pa: f64,
    /// Atmospheric pressure at the water's surface [Pa] (default 101,325 Pa):
    /// pressures in the solver are gauge, so the water cavitates at
    /// vapour_pressure_pa − atmospheric_pressure_pa. A scene whose still-water
    /// level stands for deeper water adds the water above to this.
    #[serde(default = "default_atmospheric_pressure")]
    pub atmospheric_pressure_pa: f64,
    /// Still-water level used as reference for excess pore pressure [m].
    pub reference_level_m: f64,
    pub regions: Vec<Region>,
}

fn default_vapour_pressure() -> f64 {
    2340.0
}

fn default_atmospheric_pressure() -> f64 {
    101_325.0
}

impl WaterSection {
    /// The water's equation of state, cavitating at the vapour pressure.
    pub fn tait(&self) -> crate::physics::eos::Tait {
        crate::physics::eos::Tait::new(self.density_kg_m3, self.sound_speed_m_s).with_cavitation(self.cavitation_pressure_pa())
    }

    /// Gauge pressure at which the water cavitates [Pa].
    pub fn cavitation_pressure_pa(&self) -> f64 {
        self.vapour_pressure_pa - self.atmospheric_pressure_pa
    }

    /// The still water of the scene (level `reference_level_m`): the pore
    /// water of drained and undrained soil.
    pub fn still_water(&self, gravity_m_s2: f64) -> crate::physics::eos::StillWater {
        crate::physics::eos::StillWater {
            tait: self.tait(),
            gravity: gravity_m_s2,
            level_m: self.reference_level_m,
        }
    }

    /// Level of the hydrostatic background p̂ that the pore water's pressure
    /// term takes in difference form (`physics::water_rates`): the lowest
    /// still-water level the scene starts from (its regions' initial levels
    /// and `reference_level_m`). The symmetric term then acts on p − p̂ ≥ 0 at
    /// the start; from a higher level the remainder is negative in part of the
    /// pores and pulls the pore water into clumps (measured in the U-tube: its
    /// block's pores lost their water particles; CHANGELOG.md, 07f6ed8). Scenes with one level
    /// get `reference_level_m`.
    pub fn background_level_m(&self) -> f64 {
        let mut level = self.reference_level_m;
        for r in &self.regions {
            level = level.min(r.lowest_level_m());
        }
        level
    }
}

/// See [`WaterSection::continuity`].
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum WaterContinuity {
    Mixture,
    #[default]
    Water,
}

/// See [`WaterSection::delta_sph_form`].
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum DeltaSphForm {
    Hydrostatic,
    #[default]
    Linear,
}

fn default_water_density() -> f64 {
    1000.0
}
fn default_water_viscosity() -> f64 {
    1.0e-3
}
fn default_delta() -> f64 {
    0.1
}
fn default_water_av() -> f64 {
    0.01
}
fn default_art_pressure() -> f64 {
    0.0
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SoilSection {
    /// Grain (solid) density ρ̃s [kg/m³].
    pub grain_density_kg_m3: f64,
    /// Initial porosity n0 [-].
    pub porosity: f64,
    /// Young's modulus E at the soil surface [Pa].
    pub youngs_modulus_pa: f64,
    /// Increase of E per metre of depth below the soil surface [Pa/m].
    #[serde(default)]
    pub youngs_modulus_gradient_pa_m: f64,
    /// Poisson's ratio ν [-].
    pub poisson_ratio: f64,
    /// Friction angle φ [deg].
    pub friction_angle_deg: f64,
    /// Dilatancy angle ψ [deg].
    pub dilatancy_angle_deg: f64,
    /// How ψ enters the plastic potential: "matched" (β = tanψ/√(9 + 12 tan²ψ),
    /// default) or "paper_sin" (β = 3 sinψ as printed in Wu et al. 2018).
    #[serde(default)]
    pub flow_rule: crate::physics::drucker_prager::FlowRule,
    /// Cohesion c at the soil surface [Pa].
    #[serde(default)]
    pub cohesion_pa: f64,
    /// Increase of c per metre of depth below the soil surface [Pa/m].
    #[serde(default)]
    pub cohesion_gradient_pa_m: f64,
    /// Hydraulic conductivity k [m/s] (Darcy, Eq. 9).
    pub permeability_m_s: f64,
    /// Earth pressure at rest; default 1 − sin φ.
    #[serde(default)]
    pub k0: Option<f64>,
    /// Which relative velocity the drag of a soil–water pair acts on:
    /// `"corrected"` (default), (v_a − ŝ(x_a)) − (v_i − ŝ(x_i)), ŝ the soil's
    /// smoothed velocity; `"water_slip"`, the water particle's slip alone,
    /// v_a − ŝ(x_a): the corrected form's soil term holds every soil particle
    /// to its neighbours' mean motion under stiff drag, a viscosity on the
    /// skeleton's non-affine motion (the clay spudcan ~30 % stronger and
    /// rate-dependent with it; not yet the default: docs/spudcan.md);
    /// `"smoothed"`, ŵ(x_a) − ŝ(x_a), both phases' smoothed motion at the
    /// water particle (Darcy's flux, not either phase's particle-scale
    /// rearrangement; docs/spudcan.md); or
    /// `"particle"`, the raw v_a − v_i, which also resists a motion the phases
    /// share wherever it varies within a kernel (a spurious viscosity of order
    /// n² ρ̃f g h² / k).
    #[serde(default)]
    pub drag_velocity: DragVelocity,
    /// Largest number of conjugate-gradient iterations that refine the
    /// semi-implicit drag towards backward Euler each step (0: the pair formula
    /// alone, exact only for relative velocities uniform over a kernel). Only
    /// with `drag_velocity = "particle"`; it makes that form's spurious
    /// viscosity exact and locks a stiff mixture.
    #[serde(default = "default_drag_iterations")]
    pub drag_iterations: u32,
    /// Sub-intervals of each step's kick and drag [-]. The pair formula damps a
    /// particle-scale slip only by ρs(1−n)/(ρs(1−n) + ρf n) per update, so under
    /// stiff drag a force one phase feels and its neighbours do not (a wall, a
    /// pressure jump) leaves a steady slip of about τ Δa per step where Darcy
    /// allows Δa ρ/K; N sub-intervals divide that by N at N times the drag's cost.
    /// They also raise the pair formula's cap on the drag's spurious viscosity
    /// (a shared motion that is not smooth within a kernel, e.g. at the spudcan),
    /// about ρ h² N/τ: in the clay spudcan the resistance then grows with N and
    /// with speed (docs/spudcan.md), so 1 stays the default.
    #[serde(default = "default_drag_substeps")]
    pub drag_substeps: u32,
    /// The refinement stops when the largest velocity residual is below this
    /// fraction of k (the Darcy seepage speed at unit hydraulic gradient) [-].
    #[serde(default = "default_drag_tolerance")]
    pub drag_tolerance: f64,
    /// How the pore water is modelled (`"coupled"`, `"drained"` or
    /// `"undrained"`, [`Drainage`]).
    #[serde(default)]
    pub drainage: Drainage,
    /// Undrained: bulk modulus Kf of the pore fluid [Pa]; the excess pore
    /// pressure rises by (Kf/n) per unit of volumetric compression. Default
    /// ρ̃f0 cf² of the scene's water, the stiffness of the coupled model's
    /// weakly compressible water (so that the two models share their
    /// undrained limit).
    #[serde(default)]
    pub pore_fluid_bulk_modulus_pa: Option<f64>,
    /// Local (Cundall) damping α [-], 0 ≤ α < 1: each soil particle's
    /// acceleration component loses α |a| against the direction it moves,
    /// a damping that vanishes at equilibrium and does not depend on the
    /// speed, as quasi-static explicit codes (FLAC, Anura3D) use it.
    /// 0 (default) switches it off (method.md §4.1).
    #[serde(default)]
    pub local_damping: f64,
    /// Undrained: δ of the excess pore pressure's diffusion [-], 0 ≤ δ ≤ 0.1,
    /// δ-SPH's linear form on p_e with D = δ h c_u (c_u the undrained P-wave
    /// speed): it evens out p_e's particle-scale noise at a rate of order
    /// δ c_u / h and leaves linear fields alone. 0 (default) switches it off;
    /// the other drainage models do not read it (method.md §8).
    #[serde(default)]
    pub undrained_diffusion: f64,
    /// Artificial viscosity αΠ.
    #[serde(default = "default_soil_av")]
    pub artificial_viscosity: f64,
    /// Artificial viscosity βΠ.
    #[serde(default = "default_soil_av_beta")]
    pub artificial_viscosity_beta: f64,
    pub regions: Vec<Region>,
}

/// The pore water's model (`soil.drainage`), as mature geotechnical codes
/// offer them.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Drainage {
    /// The two-phase mixture (Wu et al. 2018): water particles in the pores,
    /// coupled to the skeleton by pore pressure and Darcy drag.
    #[default]
    Coupled,
    /// Pore water in hydrostatic equilibrium, always: the skeleton carries
    /// effective stress under its buoyant weight; no water particles inside
    /// the soil.
    Drained,
    /// No flow relative to the skeleton: the excess pore pressure follows the
    /// skeleton's volumetric strain with the pore fluid's stiffness Kf/n; no
    /// water particles inside the soil.
    Undrained,
}

impl Drainage {
    pub const ALL: [Drainage; 3] = [Drainage::Coupled, Drainage::Drained, Drainage::Undrained];

    /// The name the scene key `soil.drainage` (and the FMU's `drainage`) uses.
    pub fn name(self) -> &'static str {
        match self {
            Drainage::Coupled => "coupled",
            Drainage::Drained => "drained",
            Drainage::Undrained => "undrained",
        }
    }

    pub fn from_name(name: &str) -> Option<Drainage> {
        Self::ALL.into_iter().find(|d| d.name() == name)
    }

    /// Drained and undrained soil: one set of particles carries the mixture.
    pub fn single_phase(self) -> bool {
        self != Drainage::Coupled
    }
}

/// The relative velocity of the Darcy drag (see `SoilSection::drag_velocity`).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum DragVelocity {
    #[default]
    Corrected,
    Particle,
    WaterSlip,
    Smoothed,
}

fn default_drag_iterations() -> u32 {
    0
}

fn default_drag_substeps() -> u32 {
    1
}

fn default_drag_tolerance() -> f64 {
    0.01
}

fn default_soil_av() -> f64 {
    0.1
}
fn default_soil_av_beta() -> f64 {
    1.0
}

/// Shape of a rigid body.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSection {
    /// A closed polygon, vertices (x, z) [m] in either orientation.
    Polygon { points_m: Vec<[f64; 2]> },
    /// Axisymmetric spudcan (method.md §7), tip on the axis at `tip_z_m`.
    Spudcan {
        /// Diameter of the widest section D [m].
        diameter_m: f64,
        /// Height of the conical underside Lb [m].
        underside_height_m: f64,
        /// Height of the cylindrical widest section Lm [m].
        widest_height_m: f64,
        /// Height of the upper cone Lt [m].
        upper_height_m: f64,
        /// Radius of the leg above the upper cone [m].
        leg_radius_m: f64,
        /// Length of leg modelled above the upper cone [m].
        leg_length_m: f64,
        /// Initial elevation of the tip [m].
        tip_z_m: f64,
    },
}

/// How a rigid body moves.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MotionSection {
    /// Does not move.
    Fixed {},
    /// Prescribed velocity, piecewise linear in time: rows (t [s], vx [m/s], vz [m/s]).
    Velocity { table: Vec<[f64; 3]> },
    /// Prescribed downward load, piecewise linear in time: rows (t [s], load [N]
    /// (N/m in plane strain)); the body moves vertically so that the contact
    /// force balances it.
    Load {
        table: Vec<[f64; 2]>,
        #[serde(default)]
        method: LoadMethod,
        /// Servo gain α_cs of Eq. 52 [-].
        #[serde(default = "default_servo_gain")]
        gain: f64,
        /// Newton: mass of the body [kg] (kg/m in plane strain).
        #[serde(default)]
        mass_kg: f64,
        /// Newton: linear damping that keeps settlement quasi-static [N·s/m].
        #[serde(default)]
        damping_n_s_m: f64,
        /// Speed limit of the body [m/s].
        #[serde(default = "default_max_speed")]
        max_speed_m_s: f64,
    },
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum LoadMethod {
    /// Velocity servo of Eq. 52–53.
    #[default]
    Servo,
    /// Newton's law with the body's mass (plus optional damping).
    Newton,
}

fn default_servo_gain() -> f64 {
    0.01
}
fn default_max_speed() -> f64 {
    1.0
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySection {
    pub name: String,
    pub shape: ShapeSection,
    pub motion: MotionSection,
    /// Coulomb friction coefficient ξ against soil (tan δ) [-].
    #[serde(default)]
    pub soil_friction: f64,
    /// Coulomb friction coefficient ξ against water (0 = free slip) [-].
    #[serde(default)]
    pub water_friction: f64,
    /// Whether the body is in contact with soil / water (a drained plate lets water through).
    #[serde(default = "yes")]
    pub contacts_soil: bool,
    #[serde(default = "yes")]
    pub contacts_water: bool,
    /// Contact distance d0 (default Δd/2) [m].
    #[serde(default)]
    pub contact_distance_m: Option<f64>,
    /// ς of Eq. 44 [-].
    #[serde(default = "default_contact_damping")]
    pub contact_damping: f64,
    /// The body's surface also mirrors ghost particles, closing the kernel at
    /// the wall (contact stays as a backstop at d0 = Δd/4). A fixed body
    /// mirrors water and soil; a moving body water only (soil keeps the
    /// frictional contact). The body must be convex.
    #[serde(default)]
    pub ghost_walls: bool,
    /// The body starts inside the soil (a foundation already installed): the
    /// soil it covers at t = 0 is removed, and the build report says how
    /// many particles. Without it a body that covers soil is refused.
    #[serde(default)]
    pub embedded: bool,
    /// Water meets fixed wall particles inside the body (Adami et al. 2012:
    /// pressure interpolated from the water around each, extrapolated
    /// hydrostatically) instead of mirror images; soil still gets images.
    /// For a fixed ghost-walled body in plane strain: mirror images leave a
    /// convex corner's wedge ill-filled and pump energy into the water there.
    #[serde(default)]
    pub water_wall_particles: bool,
    /// Form of the tangential stick force against soil and water: "velocity"
    /// (default, the paper's printed form in leapfrog: the slip stopped
    /// within the kick, blind to other forces) or
    /// "predictor" (holds static friction; structures::contact).
    #[serde(default)]
    pub stick: crate::structures::contact::Stick,
    /// Form of the normal contact force: "penalty" (default, the paper's
    /// Eq. 44, nearly elastic) or "predictor" (lands the particle at d0 with
    /// no restitution; structures::contact).
    #[serde(default)]
    pub normal: crate::structures::contact::Normal,
}

fn yes() -> bool {
    true
}
fn default_contact_damping() -> f64 {
    0.05
}

/// Which phase a probe reads.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    Soil,
    Water,
}

/// A component of a 2-D vector.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Component {
    X,
    Z,
}

/// A component or invariant of effective stress.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum StressMeasure {
    Xx,
    Zz,
    Xz,
    /// Out of plane (plane strain) or hoop (axisymmetric).
    Hoop,
    /// Mean effective stress p' = −I1/3 (compression positive).
    Mean,
    /// Deviatoric stress q = √(3 J2).
    Deviatoric,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ProbeKind {
    /// Water pressure p̃ at a point [Pa].
    PorePressure { x_m: f64, z_m: f64 },
    /// p̃ minus hydrostatic pressure from `water.reference_level_m` [Pa].
    ExcessPorePressure { x_m: f64, z_m: f64 },
    /// Effective stress at a point [Pa].
    EffectiveStress { x_m: f64, z_m: f64, measure: StressMeasure },
    /// Velocity of one phase at a point [m/s].
    Velocity { x_m: f64, z_m: f64, phase: Phase, component: Component },
    /// Elevation of the water surface in the column around x [m].
    FreeSurfaceLevel { x_m: f64 },
    /// Surface level at x_left minus level at x_right [m].
    LevelDifference { x_left_m: f64, x_right_m: f64 },
    /// Largest x reached by water below `below_z_m` [m].
    FrontPosition {
        #[serde(default)]
        below_z_m: Option<f64>,
    },
    /// Contact force that soil and water exert on a body [N] (N/m in plane strain).
    BodyForce { body: String, component: Component },
    /// Mean contact stress on a body's projected area (servo's σm) [Pa].
    BodyStress { body: String },
    /// Vertical displacement of a body from its start [m].
    BodyDisplacement { body: String },
    /// The spudcan outputs of issue 3, for a spudcan-shaped body.
    Spudcan { body: String, quantity: SpudcanQuantity },
    /// Largest excess pore pressure over the whole domain [Pa].
    MaxExcessPorePressure {},
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SpudcanQuantity {
    TipDepth,
    Penetration,
    PenetrationOverDiameter,
    ResistanceForce,
    Resistance,
    PorePressureBase,
    ExcessPorePressureBase,
    Velocity,
}

/// One probe: `name` plus the keys of its `kind`. (Read through a TOML table
/// because serde cannot combine `flatten` with `deny_unknown_fields`.)
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(try_from = "toml::Table", into = "toml::Table")]
pub struct ProbeSection {
    /// Column name in series.csv (the unit is added).
    pub name: String,
    pub kind: ProbeKind,
}

impl TryFrom<toml::Table> for ProbeSection {
    type Error = String;
    fn try_from(mut t: toml::Table) -> Result<Self, String> {
        let name = match t.remove("name") {
            Some(toml::Value::String(s)) => s,
            Some(_) => return Err("`name` must be a string".into()),
            None => return Err("missing field `name`".into()),
        };
        let kind = ProbeKind::deserialize(toml::Value::Table(t))
            .map_err(|e| format!("probe `{name}`: {}", e.message()))?;
        Ok(Self { name, kind })
    }
}

impl From<ProbeSection> for toml::Table {
    fn from(p: ProbeSection) -> toml::Table {
        let mut t = match toml::Value::try_from(&p.kind) {
            Ok(toml::Value::Table(t)) => t,
            _ => toml::Table::new(),
        };
        t.insert("name".into(), toml::Value::String(p.name));
        t
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Interval of rows in series.csv [s].
    #[serde(default = "default_series_interval")]
    pub series_interval_s: f64,
    /// Interval of VTK particle snapshots [s] (0 = none).
    #[serde(default)]
    pub snapshot_interval_s: f64,
}

fn default_series_interval() -> f64 {
    0.01
}

impl Default for OutputSection {
    fn default() -> Self {
        Self { series_interval_s: default_series_interval(), snapshot_interval_s: 0.0 }
    }
}

/// Most solver threads a run may ask for.
pub const MAX_THREADS: u64 = 1024;

impl Scene {
    /// Parses and validates a scene from TOML text.
    pub fn from_toml(text: &str) -> Result<Scene, SceneError> {
        let scene: Scene = toml::from_str(text).map_err(|e| {
            let key = e.span().map(|s| format!("line {}", 1 + text[..s.start].matches('\n').count()));
            SceneError::new(key.unwrap_or_else(|| "scene".into()), e.message().to_string())
        })?;
        scene.validate()?;
        Ok(scene)
    }

    /// Reads, parses and validates a scene file.
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SceneError::new("file", format!("cannot read: {e}")).in_file(path))?;
        Self::from_toml(&text).map_err(|e| e.in_file(path))
    }

    /// The solver's thread count and what set it: `RAYON_NUM_THREADS` (0:
    /// all cores), else `simulation.threads`, else every core the process may
    /// use. The CLI's `--threads` comes before all of these; the FMU uses
    /// this rule as it is.
    pub fn solver_threads(&self) -> Result<(usize, &'static str), String> {
        let all = || std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
        if let Some(v) = std::env::var_os("RAYON_NUM_THREADS").filter(|v| !v.is_empty()) {
            let text = v.to_string_lossy();
            return match text.trim().parse::<u64>() {
                Ok(0) => Ok((all(), "RAYON_NUM_THREADS = 0: all cores")),
                Ok(n) if n <= MAX_THREADS => Ok((n as usize, "RAYON_NUM_THREADS")),
                _ => Err(format!(
                    "RAYON_NUM_THREADS = `{text}`: must be a whole number of threads from 0 (all cores) to {MAX_THREADS}, or unset"
                )),
            };
        }
        Ok(match self.simulation.threads {
            Some(n) => (n, "simulation.threads"),
            None => (all(), "all cores"),
        })
    }

    /// Smoothing length h [m].
    pub fn smoothing_length_m(&self) -> f64 {
        self.simulation.smoothing_ratio * self.simulation.spacing_m
    }

    /// Sets the soil's drainage model and lays out the water to match: the
    /// coupled model's pore water is particles, so a scene without water
    /// regions gets one filling the domain's width from its bottom to
    /// `water.reference_level_m` (the soil's pores and the free water above
    /// it); drained and undrained soil hold their pore water as still water,
    /// so their water regions are emptied (no water particles).
    pub fn set_drainage(&mut self, drainage: Drainage) -> Result<(), SceneError> {
        let Some(so) = self.soil.as_mut() else {
            return Err(SceneError::new("soil.drainage", "the scene has no [soil]"));
        };
        so.drainage = drainage;
        if drainage != Drainage::Undrained {
            so.pore_fluid_bulk_modulus_pa = None;
        }
        if let Some(w) = self.water.as_mut() {
            if drainage.single_phase() {
                w.regions.clear();
            } else if w.regions.is_empty() {
                let d = &self.domain;
                w.regions.push(Region {
                    x_m: Some([d.x_min_m, d.x_max_m]),
                    z_m: Some([d.z_min_m, w.reference_level_m.min(d.z_max_m)]),
                    ..Default::default()
                });
            }
        }
        self.validate()
    }

    /// Body index by name.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }
}
