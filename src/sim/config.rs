//! The fixed configuration a scene gives the step: kernel, cell grid, walls,
//! time-step and drag settings, and each phase's parameters.

use crate::grid::CellGrid;
use crate::kernel::Wendland2D;
use crate::physics::drucker_prager::DruckerPrager;
use crate::physics::pore_pressure_diffusion::steps_between;
use crate::physics::points::{Ctx, SoilParams, WaterParams};
use crate::physics::walls::{MirrorParams, Walls};
use crate::scene::{DeltaSphForm, Drainage, DragVelocity, Geometry, MotionSection, Scene, WaterContinuity};
use crate::structures::body_polygon;

/// Verlet skin of the neighbour lists, per smoothing length.
const SKIN_PER_H: f64 = 0.3;

/// Fixed configuration derived from the scene (the walls move with their bodies).
#[derive(Clone, Debug)]
pub struct Config {
    pub geometry: Geometry,
    pub spacing_m: f64,
    pub kernel: Wendland2D,
    pub grid: CellGrid,
    pub gravity: f64,
    pub cfl: f64,
    pub walls: Walls,
    pub mirror: MirrorParams,
    pub max_steps: Option<u64>,
    /// Verlet skin of the neighbour lists [m].
    pub skin_m: f64,
    /// Drag refinement: (largest velocity residual [m/s], most iterations); None: pair formula only.
    pub drag_refine: Option<(f64, usize)>,
    /// The relative velocity of the drag (`soil.drag_velocity`).
    pub drag_velocity: DragVelocity,
    /// Sub-intervals of each kick and drag (`soil.drag_substeps`; 1 without soil or water).
    pub drag_substeps: usize,
    /// The force pass keeps (1/r) dW/dr of each water pair for the continuity
    /// pass: water-only scenes (with soil a particle holds ~1 KiB without the
    /// cache, and the water passes are a small part of the step).
    pub pair_cache: bool,
}

impl Config {
    /// The configuration of a validated scene; `water` is the water's
    /// parameters (the mirrors need its equation of state).
    pub(super) fn new(scene: &Scene, water: Option<&WaterParams>) -> Config {
        let s = &scene.simulation;
        let d = &scene.domain;
        let h = scene.smoothing_length_m();
        let kernel = Wendland2D::new(h);
        // Lists reach the support plus a skin; cells are that wide so a 3 × 3
        // block still holds every neighbour of a particle that moved less than
        // the skin since the arrays were sorted.
        let skin = SKIN_PER_H * h;
        let reach = kernel.support() + skin;
        let grid = CellGrid::new(d.x_min_m - reach, d.x_max_m + reach, d.z_min_m - reach, d.z_max_m + reach, reach);
        let two_phase = |so: &crate::scene::SoilSection| scene.water.is_some() && !so.drainage.single_phase();
        Config {
            geometry: s.geometry,
            spacing_m: s.spacing_m,
            kernel,
            grid,
            gravity: s.gravity_m_s2,
            cfl: s.cfl,
            walls: walls(scene, &kernel, reach),
            mirror: MirrorParams {
                tait: water.map(|w| w.tait),
                artificial_pressure: water.map(|w| w.ap_eps).unwrap_or(0.0),
                water_density: water.map(|w| w.tait.rho0).unwrap_or(0.0),
                gravity: s.gravity_m_s2,
                axisymmetric: s.geometry == Geometry::Axisymmetric,
                // (read by the r–z form only)
                background: water
                    .filter(|_| scene.soil.is_some() && s.geometry == Geometry::Axisymmetric)
                    .map(|w| w.background(s.gravity_m_s2)),
            },
            max_steps: s.max_steps,
            skin_m: skin,
            drag_refine: scene
                .soil
                .as_ref()
                .filter(|so| two_phase(so) && so.drag_iterations > 0)
                .map(|so| (so.drag_tolerance * so.permeability_m_s, so.drag_iterations as usize)),
            drag_velocity: scene.soil.as_ref().map(|so| so.drag_velocity).unwrap_or_default(),
            drag_substeps: scene.soil.as_ref().filter(|so| two_phase(so)).map_or(1, |so| so.drag_substeps as usize),
            pair_cache: scene.soil.is_none(),
        }
    }

    /// The context the neighbour loops share.
    pub fn ctx(&self) -> Ctx<'_> {
        Ctx {
            kernel: self.kernel,
            grid: &self.grid,
            axisymmetric: self.geometry == Geometry::Axisymmetric,
            gravity: self.gravity,
            spacing: self.spacing_m,
        }
    }
}

/// The domain's edges and the ghost-walled bodies' polygons (with their wall
/// particles).
fn walls(scene: &Scene, kernel: &Wendland2D, reach: f64) -> Walls {
    let (s, d) = (&scene.simulation, &scene.domain);
    let mut walls = Walls::new(d.x_min_m, d.x_max_m, d.z_min_m, d.z_max_m, [d.left, d.right, d.bottom, d.top], reach);
    for (bi, b) in scene.bodies.iter().enumerate().filter(|(_, b)| b.ghost_walls) {
        // a moving body mirrors water only; soil keeps the frictional contact
        let fixed = matches!(b.motion, MotionSection::Fixed {});
        walls.add_polygon(
            body_polygon(&b.shape, s.geometry == Geometry::Axisymmetric),
            b.contacts_water && scene.water.is_some(),
            fixed && b.contacts_soil && scene.soil.is_some(),
            b.water_friction > 0.0,
            b.soil_friction > 0.0,
            bi as u32,
        );
        if b.water_wall_particles && scene.water.is_some() {
            // on the free water's lattice, as deep as the kernel reaches
            let dw = scene.water.as_ref().and_then(|w| w.free_water_spacing_ratio).unwrap_or(1.0) * s.spacing_m;
            let k = walls.polygons.len() - 1;
            walls.add_wall_particles(k, dw, kernel.support());
        }
    }
    walls
}

/// The water's parameters, if the scene has water.
pub(super) fn water_params(scene: &Scene) -> Option<WaterParams> {
    let dd = scene.simulation.spacing_m;
    let kernel = Wendland2D::new(scene.smoothing_length_m());
    scene.water.as_ref().map(|w| WaterParams {
        tait: w.tait(),
        viscosity: w.viscosity_pa_s,
        delta: w.delta_sph,
        // (no gradient pass when δ-SPH is off)
        delta_linear: w.delta_sph > 0.0 && w.delta_sph_form == DeltaSphForm::Linear,
        av_alpha: w.artificial_viscosity,
        av_beta: w.artificial_viscosity_beta,
        ap_eps: w.artificial_pressure,
        ap_exponent: kernel.w(0.0) / kernel.w(dd),
        inv_w_dd: 1.0 / kernel.w(dd),
        reference_level: w.reference_level_m,
        background_level: w.background_level_m(),
        packing_relax: w.packing_relaxation,
        lattice_coverage: kernel.lattice_coverage(dd),
        inv_lattice_divergence: 1.0 / kernel.lattice_divergence(dd),
        mixture_continuity: w.continuity == WaterContinuity::Mixture && scene.soil.is_some(),
    })
}

/// The soil's parameters, if the scene has soil.
pub(super) fn soil_params(scene: &Scene) -> Option<SoilParams> {
    let g = scene.simulation.gravity_m_s2;
    scene.soil.as_ref().map(|so| {
        let undrained_diffusion = if so.drainage == Drainage::Undrained { so.undrained_diffusion } else { 0.0 };
        let kernel = Wendland2D::new(scene.smoothing_length_m());
        SoilParams {
            grain_density: so.grain_density_kg_m3,
            dp: DruckerPrager::with_flow_rule(so.friction_angle_deg, so.dilatancy_angle_deg, so.poisson_ratio, so.flow_rule),
            permeability: so.permeability_m_s,
            av_alpha: so.artificial_viscosity,
            av_beta: so.artificial_viscosity_beta,
            drainage: so.drainage,
            still_water: scene.water.as_ref().filter(|_| so.drainage.single_phase()).map(|w| w.still_water(g)),
            pore_bulk_modulus: match so.drainage {
                Drainage::Undrained => so.pore_fluid_bulk_modulus_pa.unwrap_or_else(|| {
                    let w = scene.water.as_ref().expect("validated: undrained soil without its Kf has a [water] section");
                    w.density_kg_m3 * w.sound_speed_m_s * w.sound_speed_m_s
                }),
                _ => 0.0,
            },
            local_damping: so.local_damping,
            undrained_diffusion,
            undrained_diffusion_every: steps_between(undrained_diffusion, scene.simulation.cfl, &kernel, scene.simulation.spacing_m),
        }
    })
}
