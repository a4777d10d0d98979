//! The simulation and its step loop.
//!
//! One step is a symplectic (staggered) leapfrog, method.md §4: positions and
//! field variables (density, stress, porosity) at full steps t_n, velocities at
//! half steps. Forces use the fields at t_n; field rates use the new velocity
//! v_{n+½}, which keeps acoustic and elastic waves stable at the CFL limit
//! (advancing both from one evaluation, or with the predictor of Liu & Liu
//! 2004, makes undamped waves grow).
//!
//! ```text
//! [sorted, packed, ghosts mirrored, porosity and pressure at t_n]
//!   → forces (water, soil, pore-pressure coupling, drag coefficients)
//!   → CFL step → contact with bodies → body control
//!   → kick v_{n+½} = v_{n−½} + τ a_n (τ = (Δt_prev + Δt)/2) → semi-implicit drag
//!   → field rates from v_{n+½} (continuity, strain rate, stress rate)
//!   → fields to t_{n+1} (+ stress return) → drift → wall reflections
//!   → sort into cells, pack, mirror, porosity, pressure → finite/range checks
//! ```
//!
//! Parallel stages run on the simulation's own rayon pool (never the global
//! one), so several simulations can live in one process.

use crate::grid::{CellGrid, CellIndex};
use crate::neighbours::Neighbours;
use crate::kernel::Wendland2D;
use crate::particles::{Soil, Water};
use crate::physics::darcy_drag::{drag_kick, soil_motion_at_particles, water_motion_at_particles, volume_coefficient, DragRefine, DragVelocities, Relative};
use crate::physics::drucker_prager::{moduli, DruckerPrager};
use crate::physics::gradient_correction;
use crate::physics::points::{refresh_velocities, Ctx, PointSet, SoilParams, SoilPoint, WaterParams, WaterPoint};
use crate::physics::porosity::{soil_water_cover, water_porosity};
use crate::physics::soil_rates::{soil_forces, soil_strain_rates, SoilRatesOut, SoilStressIn};
use crate::physics::walls::{MirrorParams, Walls};
use crate::physics::water_rates::{density_gradient, mixture_velocity, water_continuity, water_forces, PairCache};
use crate::scene::{Geometry, MotionSection, Scene, SceneError, ShapeSection};
use crate::structures::body::SpudcanDims;
use crate::structures::contact::{contact_force, ContactStep, Normal};
use crate::structures::{spudcan_profile, Body, Motion, Polygon};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// Verlet skin of the neighbour lists, per smoothing length.
const SKIN_PER_H: f64 = 0.3;

/// Everything that evolves: the state saved and restored by the FMU.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SimState {
    pub water: Option<Water>,
    pub soil: Option<Soil>,
    pub bodies: Vec<Body>,
    pub time_s: f64,
    pub step: u64,
    /// Previous step Δt_{n−1} [s] (0 before the first step).
    pub dt_prev_s: f64,
    /// CFL step of the last force evaluation [s].
    pub dt_cfl_s: f64,
    /// Particles reflected back after crossing a wall.
    pub wall_crossings: u64,
    /// Particles that left through an open edge (removed): count and mass
    /// [kg] per phase (water, soil).
    pub left_domain: [(u64, f64); 2],
    /// Neighbour lists and ghost layout of the last rebuild (part of the state
    /// so a restored run sums in the same order and continues bit-identically).
    pub nbr: NeighbourState,
}

/// What the last neighbour-list rebuild fixed until the next one.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct NeighbourState {
    /// Cell starts of the real particle arrays (sorted at the rebuild).
    pub water_cells: Vec<u32>,
    pub soil_cells: Vec<u32>,
    /// Ghosts as (source, mirror), in cell order, and their cell starts.
    pub water_ghosts: Vec<[u32; 2]>,
    pub soil_ghosts: Vec<[u32; 2]>,
    pub water_ghost_cells: Vec<u32>,
    pub soil_ghost_cells: Vec<u32>,
    pub ww: Neighbours,
    pub ss: Neighbours,
    pub ws: Neighbours,
    pub sw: Neighbours,
    /// Bound on how far particles (and ghost images) moved since the rebuild [m].
    pub drift_m: f64,
    /// Rebuilds so far.
    pub rebuilds: u64,
}

/// Fixed configuration derived from the scene.
#[derive(Clone, Debug)]
pub struct Config {
    pub geometry: Geometry,
    pub spacing_m: f64,
    pub kernel: Wendland2D,
    pub grid: CellGrid,
    pub gravity: f64,
    pub cfl: f64,
    pub walls: Walls,
    pub water: Option<WaterParams>,
    pub soil: Option<SoilParams>,
    pub mirror: MirrorParams,
    pub max_steps: Option<u64>,
    /// Verlet skin of the neighbour lists [m].
    pub skin_m: f64,
    /// Drag refinement: (largest velocity residual [m/s], most iterations); None: pair formula only.
    pub drag_refine: Option<(f64, usize)>,
    /// The relative velocity of the drag (`soil.drag_velocity`).
    pub drag_velocity: crate::scene::DragVelocity,
    /// Sub-intervals of each kick and drag (`soil.drag_substeps`; 1 without soil or water).
    pub drag_substeps: usize,
    /// The force pass keeps (1/r) dW/dr of each water pair for the continuity
    /// pass: water-only scenes (with soil a particle holds ~1 KiB without the
    /// cache, and the water passes are a small part of the step).
    pub pair_cache: bool,
}

/// Wall time spent per stage [s], for reports.
#[derive(Clone, Debug, Default, Serialize)]
pub struct StageTimers {
    pub sort_s: f64,
    pub prepare_s: f64,
    pub rates_s: f64,
    pub contact_s: f64,
    pub drag_s: f64,
    pub integrate_s: f64,
}

impl StageTimers {
    pub fn total_s(&self) -> f64 {
        self.sort_s + self.prepare_s + self.rates_s + self.contact_s + self.drag_s + self.integrate_s
    }
}

/// Why a run stopped: what went wrong, where and when.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{message}")]
pub struct StepError {
    pub message: String,
}

/// Scratch buffers reused every step (no allocation in the loop after warm-up).
#[derive(Default)]
struct Work {
    water_pts: Option<PointSet<WaterPoint>>,
    water_ghost: Option<PointSet<WaterPoint>>,
    soil_pts: Option<PointSet<SoilPoint>>,
    soil_ghost: Option<PointSet<SoilPoint>>,
    f64s: Vec<f64>,
    f64s2: Vec<f64>,
    u32s: Vec<u32>,
    /// Particles leaving through an open edge in this step's drift.
    leaving: Vec<usize>,
    wscratch: Vec<WaterPoint>,
    sscratch: Vec<SoilPoint>,
    dv: [Vec<f64>; 4],
    corr: Vec<[f64; 3]>,
    drag: DragRefine,
    /// The soil's smoothed velocity at each soil and water particle (corrected drag).
    soil_motion: (Vec<[f64; 2]>, Vec<[f64; 2]>),
    /// The water's smoothed velocity at each water particle (smoothed drag).
    water_motion: Vec<[f64; 2]>,
    /// Renormalised density gradients (linear δ-SPH).
    rho_grad: Vec<[f64; 2]>,
    /// dρ/dt of the water (the continuity sweep's accumulator).
    rho_rate: Vec<[f64; 2]>,
    /// Kernel factors of the water pairs, from the force pass to the continuity pass.
    pair_cache: PairCache,
    /// Interpolation sums of the water's wall particles.
    wall_sums: Vec<[f64; 3]>,
}

pub struct Simulation {
    pub scene: Scene,
    pub cfg: Config,
    /// Elevation of the initial soil surface (top of the highest soil particle + Δd/2) [m].
    pub mudline_m: Option<f64>,
    pub state: SimState,
    pub timers: StageTimers,
    work: Work,
    pool: Arc<rayon::ThreadPool>,
    /// The state passed `check` (false after a restore): an injected bad value
    /// is then diagnosed where it is, before a step spreads it to neighbours.
    checked: bool,
}

impl Config {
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

impl Simulation {
    /// Reads a scene file and builds the simulation.
    pub fn from_file(path: &Path) -> Result<Self, SceneError> {
        let scene = Scene::from_file(path)?;
        Self::new(scene).map_err(|e| e.in_file(path))
    }

    /// Builds a simulation (validating the scene first).
    pub fn new(scene: Scene) -> Result<Self, SceneError> {
        scene.validate()?;
        let s = &scene.simulation;
        let d = &scene.domain;
        let dd = s.spacing_m;
        let h = scene.smoothing_length_m();
        let kernel = Wendland2D::new(h);
        // Lists reach the support plus a skin; cells are that wide so a 3 × 3
        // block still holds every neighbour of a particle that moved less than
        // the skin since the arrays were sorted.
        let skin = SKIN_PER_H * h;
        let reach = kernel.support() + skin;
        let grid = CellGrid::new(d.x_min_m - reach, d.x_max_m + reach, d.z_min_m - reach, d.z_max_m + reach, reach);
        let mut walls =
            Walls::new(d.x_min_m, d.x_max_m, d.z_min_m, d.z_max_m, [d.left, d.right, d.bottom, d.top], reach);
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
        let water = scene.water.as_ref().map(|w| WaterParams {
            tait: w.tait(),
            viscosity: w.viscosity_pa_s,
            delta: w.delta_sph,
            // (no gradient pass when δ-SPH is off)
            delta_linear: w.delta_sph > 0.0 && w.delta_sph_form == crate::scene::DeltaSphForm::Linear,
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
            mixture_continuity: w.continuity == crate::scene::WaterContinuity::Mixture && scene.soil.is_some(),
        });
        let soil = scene.soil.as_ref().map(|so| SoilParams {
            grain_density: so.grain_density_kg_m3,
            dp: DruckerPrager::with_flow_rule(so.friction_angle_deg, so.dilatancy_angle_deg, so.poisson_ratio, so.flow_rule),
            permeability: so.permeability_m_s,
            av_alpha: so.artificial_viscosity,
            av_beta: so.artificial_viscosity_beta,
            drainage: so.drainage,
            still_water: scene.water.as_ref().filter(|_| so.drainage.single_phase()).map(|w| w.still_water(s.gravity_m_s2)),
            pore_bulk_modulus: match so.drainage {
                crate::scene::Drainage::Undrained => so.pore_fluid_bulk_modulus_pa.unwrap_or_else(|| {
                    let w = scene.water.as_ref().expect("validated: undrained soil without its Kf has a [water] section");
                    w.density_kg_m3 * w.sound_speed_m_s * w.sound_speed_m_s
                }),
                _ => 0.0,
            },
        });
        let mirror = MirrorParams {
            tait: water.map(|w| w.tait),
            artificial_pressure: water.map(|w| w.ap_eps).unwrap_or(0.0),
            water_density: water.map(|w| w.tait.rho0).unwrap_or(0.0),
            gravity: s.gravity_m_s2,
            axisymmetric: s.geometry == Geometry::Axisymmetric,
        };
        let cfg = Config {
            geometry: s.geometry,
            spacing_m: dd,
            kernel,
            grid,
            gravity: s.gravity_m_s2,
            cfl: s.cfl,
            walls,
            water,
            soil,
            mirror,
            max_steps: s.max_steps,
            skin_m: skin,
            drag_refine: match (&scene.soil, &scene.water) {
                (Some(so), Some(_)) if so.drag_iterations > 0 && !so.drainage.single_phase() => {
                    Some((so.drag_tolerance * so.permeability_m_s, so.drag_iterations as usize))
                }
                _ => None,
            },
            drag_velocity: scene.soil.as_ref().map(|so| so.drag_velocity).unwrap_or_default(),
            drag_substeps: match (&scene.soil, &scene.water) {
                (Some(so), Some(_)) if !so.drainage.single_phase() => so.drag_substeps as usize,
                _ => 1,
            },
            pair_cache: scene.soil.is_none(),
        };
        let threads = s.threads.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("mudline-{i}"))
            .build()
            .map_err(|e| SceneError::new("simulation.threads", format!("cannot start the thread pool: {e}")))?;

        let init = crate::scene::build_particles(&scene)?;
        // the top of the soil as built (the lattice is fitted to the regions)
        let mudline_m = init.report.mudline_m;
        let bodies = build_bodies(&scene)?;
        let mut work = Work::default();
        if init.water.is_some() {
            work.water_pts = Some(PointSet::empty(&cfg.grid));
            work.water_ghost = Some(PointSet::empty(&cfg.grid));
        }
        if init.soil.is_some() {
            work.soil_pts = Some(PointSet::empty(&cfg.grid));
            work.soil_ghost = Some(PointSet::empty(&cfg.grid));
        }
        let state = SimState {
            water: init.water,
            soil: init.soil,
            bodies,
            time_s: 0.0,
            step: 0,
            dt_prev_s: 0.0,
            dt_cfl_s: 0.0,
            wall_crossings: 0,
            left_domain: [(0, 0.0); 2],
            nbr: NeighbourState::default(),
        };
        let mut sim = Simulation { scene, cfg, mudline_m, state, timers: StageTimers::default(), work, pool: Arc::new(pool), checked: false };
        sim.initialise_water().map_err(|e| SceneError::new("scene", e.message))?;
        Ok(sim)
    }

    /// Sets water masses and apparent densities from the hydrostatic intrinsic
    /// density (held in `rho` by the builder) and the porosity each particle
    /// sees, so the initial state is at rest.
    fn initialise_water(&mut self) -> Result<(), StepError> {
        let pool = self.pool.clone();
        pool.install(|| -> Result<(), StepError> {
            self.rebuild()?;
            self.prepare()?;
            self.initial_correction();
            self.prepare()?;
            if let (Some(w), Some(ws)) = (&mut self.state.water, &self.scene.water) {
                // the builder's mass is ρ0 × site area × ring
                let inv_rho0 = 1.0 / ws.density_kg_m3;
                for k in 0..w.len() {
                    w.rho[k] *= w.porosity[k];
                    w.mass[k] *= w.rho[k] * inv_rho0;
                }
            }
            self.prepare()?;
            Ok(())
        })
    }

    pub fn time_s(&self) -> f64 {
        self.state.time_s
    }

    pub fn end_time_s(&self) -> f64 {
        self.scene.simulation.end_time_s
    }

    pub fn steps(&self) -> u64 {
        self.state.step
    }

    pub fn water_count(&self) -> usize {
        self.state.water.as_ref().map(|w| w.len()).unwrap_or(0)
    }

    pub fn soil_count(&self) -> usize {
        self.state.soil.as_ref().map(|s| s.len()).unwrap_or(0)
    }

    pub fn particle_count(&self) -> usize {
        self.water_count() + self.soil_count()
    }

    /// Ghost particles of the last evaluation.
    pub fn ghost_count(&self) -> usize {
        self.work.water_ghost.as_ref().map(|g| g.pts.len()).unwrap_or(0)
            + self.work.soil_ghost.as_ref().map(|g| g.pts.len()).unwrap_or(0)
    }

    /// CFL step of the last evaluation [s] (0 before the first step).
    pub fn stable_time_step_s(&self) -> f64 {
        self.state.dt_cfl_s
    }

    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Bytes held per particle: state, derived and packed arrays, ghosts,
    /// scratch and the neighbour lists.
    pub fn bytes_per_particle(&self) -> f64 {
        let n = self.particle_count().max(1) as f64;
        let w = self.water_count() as f64;
        let s = self.soil_count() as f64;
        let packed = w * std::mem::size_of::<WaterPoint>() as f64 + s * std::mem::size_of::<SoilPoint>() as f64;
        let ghosts = self.work.water_ghost.as_ref().map(|g| g.pts.capacity() * std::mem::size_of::<WaterPoint>()).unwrap_or(0)
            + self.work.soil_ghost.as_ref().map(|g| g.pts.capacity() * std::mem::size_of::<SoilPoint>()).unwrap_or(0);
        // sort keys and permutation (8 B), scratch of the largest record for sorting
        let scratch = (self.work.f64s.capacity() + self.work.f64s2.capacity()) * 8
            + self.work.u32s.capacity() * 4
            + self.work.wscratch.capacity() * std::mem::size_of::<WaterPoint>()
            + self.work.sscratch.capacity() * std::mem::size_of::<SoilPoint>()
            + self.work.dv.iter().map(|v| v.capacity() * 8).sum::<usize>()
            + (self.work.rho_grad.capacity() + self.work.soil_motion.0.capacity() + self.work.soil_motion.1.capacity() + self.work.water_motion.capacity()) * 16
            + self.work.rho_rate.capacity() * 16
            + self.work.corr.capacity() * 24
            + self.work.pair_cache.slots.capacity() * 8;
        let nb = &self.state.nbr;
        let lists = nb.ww.bytes() + nb.ss.bytes() + nb.ws.bytes() + nb.sw.bytes();
        let state = self.state.water.as_ref().map_or(0, Water::bytes) + self.state.soil.as_ref().map_or(0, Soil::bytes);
        (state as f64 + packed + 8.0 * n
            + ghosts as f64
            + lists as f64
            + scratch as f64)
            / n
    }

    /// Sets how body `body` moves from now on (a master's velocity or load
    /// input, a test's change of schedule).
    pub fn set_body_motion(&mut self, body: usize, motion: Motion) {
        self.state.bodies[body].motion = motion;
    }

    /// A copy of the evolving state (for FMU get/set state).
    pub fn save_state(&self) -> SimState {
        self.state.clone()
    }

    /// Restores a state saved from this simulation (same scene); the run then
    /// continues bit-identically.
    pub fn restore_state(&mut self, state: &SimState) -> Result<(), StepError> {
        // the same scene: the same particles, counting those that left the domain
        let all = |st: &SimState| {
            (
                st.water.as_ref().map(|w| w.len() as u64 + st.left_domain[0].0),
                st.soil.as_ref().map(|s| s.len() as u64 + st.left_domain[1].0),
                st.bodies.len(),
            )
        };
        let same = all(state) == all(&self.state);
        if !same {
            return Err(StepError { message: "state belongs to a different scene (particle or body counts differ)".into() });
        }
        self.state = state.clone();
        self.checked = false;
        self.load_layout();
        let pool = self.pool.clone();
        pool.install(|| self.prepare())
    }


    /// Advances one step of at most `dt_limit_s` (and at most the CFL step).
    pub fn step(&mut self, dt_limit_s: Option<f64>) -> Result<f64, StepError> {
        let pool = self.pool.clone();
        pool.install(|| self.step_inner(dt_limit_s))
    }

    /// Advances exactly to `t_end_s` in CFL-limited steps; the last steps are
    /// evened out so none is much shorter than the others.
    /// Contact forces reported by probes are averaged over this interval.
    pub fn advance_to(&mut self, t_end_s: f64) -> Result<(), StepError> {
        if self.state.time_s < t_end_s {
            for b in &mut self.state.bodies {
                b.impulse_ns = [0.0, 0.0];
                b.impulse_time_s = 0.0;
            }
        }
        while self.state.time_s < t_end_s {
            let remaining = t_end_s - self.state.time_s;
            if remaining <= 1e-12 * t_end_s.abs().max(1.0) {
                self.state.time_s = t_end_s;
                break;
            }
            let cfl = if self.state.dt_cfl_s > 0.0 { self.state.dt_cfl_s } else { remaining };
            let n = (remaining / cfl).ceil().max(1.0);
            let dt = if n <= 1.0 { remaining } else { remaining / n };
            let taken = self.step(Some(dt))?;
            if n <= 1.0 && taken >= remaining * (1.0 - 1e-12) {
                self.state.time_s = t_end_s;
            }
        }
        Ok(())
    }

    /// Re-sorts the particles into cells, lays out the ghosts (within the
    /// support plus the skin of a wall) and builds the neighbour lists.
    fn rebuild(&mut self) -> Result<(), StepError> {
        let t0 = Instant::now();
        let time = self.state.time_s;
        let outside = |phase: &str, id: u32, x: f64, z: f64| StepError {
            message: format!(
                "{phase} particle {id} left the grid at ({x:.4}, {z:.4}) m, t = {time:.6} s: the run is unstable \
                 (non-finite or runaway position)"
            ),
        };
        {
            let grid = &self.cfg.grid;
            if let (Some(w), Some(pts)) = (&mut self.state.water, &mut self.work.water_pts) {
                pts.idx.sort(grid, &w.x, &w.z).map_err(|e| outside("water", w.id[e.index], e.x, e.z))?;
                w.reorder(&pts.idx, &mut self.work.f64s, &mut self.work.u32s);
            }
            if let (Some(s), Some(pts)) = (&mut self.state.soil, &mut self.work.soil_pts) {
                pts.idx.sort(grid, &s.x, &s.z).map_err(|e| outside("soil", s.id[e.index], e.x, e.z))?;
                s.reorder(&pts.idx, &mut self.work.f64s, &mut self.work.u32s);
            }
        }
        self.move_walls();
        self.pack_soil();
        self.pack_water();
        let grid = &self.cfg.grid;
        let mirror = self.cfg.mirror;
        let ctx = self.cfg.ctx();
        let w = &mut self.work;
        let nbr = &mut self.state.nbr;
        let lr = self.cfg.kernel.support() + self.cfg.skin_m;
        if let (Some(pts), Some(ghost)) = (&w.soil_pts, &mut w.soil_ghost) {
            self.cfg.walls.soil_ghosts(&pts.pts, &mut ghost.pts, &mirror);
            ghost
                .sort(grid, &mut w.f64s, &mut w.f64s2, &mut w.sscratch)
                .map_err(|e| StepError { message: format!("soil ghost outside the grid at ({:.4}, {:.4}) m", e.x, e.z) })?;
            nbr.soil_ghosts = ghost.pts.iter().map(|g| [g.src, g.mirror]).collect();
            nbr.soil_ghost_cells = ghost.idx.start.clone();
            nbr.soil_cells = pts.idx.start.clone();
            let s = self.state.soil.as_ref().expect("soil");
            nbr.ss.build(grid, &s.x, &s.z, pts, Some(&*ghost), lr);
        }
        if let (Some(pts), Some(ghost)) = (&w.water_pts, &mut w.water_ghost) {
            self.cfg.walls.water_ghosts(&pts.pts, &mut ghost.pts, &ctx, &mirror);
            ghost
                .sort(grid, &mut w.f64s, &mut w.f64s2, &mut w.wscratch)
                .map_err(|e| StepError { message: format!("water ghost outside the grid at ({:.4}, {:.4}) m", e.x, e.z) })?;
            nbr.water_ghosts = ghost.pts.iter().map(|g| [g.src, g.mirror]).collect();
            nbr.water_ghost_cells = ghost.idx.start.clone();
            nbr.water_cells = pts.idx.start.clone();
            let wa = self.state.water.as_ref().expect("water");
            nbr.ww.build(grid, &wa.x, &wa.z, pts, Some(&*ghost), lr);
        }
        if let (Some(wp), Some(wg), Some(sp), Some(sg)) = (&w.water_pts, &w.water_ghost, &w.soil_pts, &w.soil_ghost) {
            let wa = self.state.water.as_ref().expect("water");
            let so = self.state.soil.as_ref().expect("soil");
            nbr.ws.build(grid, &wa.x, &wa.z, sp, Some(sg), lr);
            nbr.sw.build(grid, &so.x, &so.z, wp, Some(wg), lr);
        }
        nbr.drift_m = 0.0;
        nbr.rebuilds += 1;
        self.timers.sort_s += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Restores the cell layout of the last rebuild from the state (after
    /// `restore_state`), so the run continues with the same lists and ghosts.
    fn load_layout(&mut self) {
        let nbr = &self.state.nbr;
        let w = &mut self.work;
        if let Some(p) = &mut w.water_pts {
            p.idx.start.clone_from(&nbr.water_cells);
        }
        if let Some(p) = &mut w.soil_pts {
            p.idx.start.clone_from(&nbr.soil_cells);
        }
        if let Some(g) = &mut w.water_ghost {
            g.idx.start.clone_from(&nbr.water_ghost_cells);
            g.pts.clear();
            g.pts.extend(nbr.water_ghosts.iter().map(|d| WaterPoint { src: d[0], mirror: d[1], ..Default::default() }));
            self.cfg.walls.place_wall_particles(&mut g.pts);
        }
        if let Some(g) = &mut w.soil_ghost {
            g.idx.start.clone_from(&nbr.soil_ghost_cells);
            g.pts.clear();
            g.pts.extend(nbr.soil_ghosts.iter().map(|d| SoilPoint { src: d[0], mirror: d[1], ..Default::default() }));
        }
    }

    /// The gradient correction of the initial positions (later steps get it
    /// from the field-rate pass of the step before).
    fn initial_correction(&mut self) {
        let ctx = self.cfg.ctx();
        let walls = &self.cfg.walls;
        let w = &mut self.work;
        if let (Some(s), Some(pts), Some(ghost)) = (&mut self.state.soil, &mut w.soil_pts, &mut w.soil_ghost) {
            gradient_correction::update(&ctx, pts, ghost, &mut w.corr, &walls.mirrors, &self.state.nbr.ss);
            for (k, p) in s.kgc.iter_mut().zip(&pts.pts) {
                *k = [p.m11, p.m12, p.m22];
            }
        }
        if let (Some(wa), Some(pts), Some(ghost)) = (&mut self.state.water, &mut w.water_pts, &mut w.water_ghost) {
            gradient_correction::update(&ctx, pts, ghost, &mut w.corr, &walls.mirrors, &self.state.nbr.ww);
            for (k, p) in wa.kgc.iter_mut().zip(&pts.pts) {
                *k = [p.m11, p.m12, p.m22];
            }
        }
    }

    /// Moving ghost-walled bodies: mirrors at the current shape and velocity.
    fn move_walls(&mut self) {
        for k in 0..self.cfg.walls.polygons.len() {
            let bi = self.cfg.walls.polygons[k].body as usize;
            let b = &self.state.bodies[bi];
            if !matches!(b.motion, Motion::Fixed) {
                let (shape, v) = (b.current_shape(), b.velocity_m_s);
                self.cfg.walls.move_polygon(k, shape, v);
            }
        }
    }

    /// Packed soil points from the state (interpolated pore pressure set later).
    fn pack_soil(&mut self) {
        let ctx = self.cfg.ctx();
        if let (Some(s), Some(sp), Some(pts)) = (&self.state.soil, &self.cfg.soil, &mut self.work.soil_pts) {
            let rho_s = sp.grain_density;
            let poisson = sp.dp.poisson;
            let sp = *sp;
            pts.pts.clear();
            pts.pts.par_extend((0..s.len()).into_par_iter().with_min_len(512).map(|i| {
                let n = s.porosity[i];
                let rho = (1.0 - n) * rho_s;
                let wr = ctx.ring(s.x[i]);
                let (g, k) = moduli(s.youngs[i], poisson);
                // undrained soil carries total stress σ' − p_e I; drained and
                // undrained soil move with their pore water. c is the skeleton's
                // P-wave speed, the artificial viscosity's (the CFL step adds the
                // undrained Kf/n: with it in the viscosity, a viscous 9–12 % of the
                // clay spudcan's resistance at 0.5 m/s vanished at rest)
                let (sigma_xx, sigma_zz, c) = if sp.drainage.single_phase() {
                    let pe = s.excess_pore_pressure.get(i).copied().unwrap_or(0.0);
                    let (saturated, _) = sp.mixture(n, s.z[i]);
                    (s.sxx[i] - pe, s.szz[i] - pe, ((k + 4.0 * g / 3.0) / (rho * saturated)).sqrt())
                } else {
                    (s.sxx[i], s.szz[i], ((k + 4.0 * g / 3.0) / rho).sqrt())
                };
                SoilPoint {
                    x: s.x[i],
                    z: s.z[i],
                    vx: s.vx[i],
                    vz: s.vz[i],
                    m: s.mass[i],
                    rho,
                    n,
                    w: wr,
                    txx: wr * sigma_xx,
                    tzz: wr * sigma_zz,
                    txz: wr * s.sxz[i],
                    area: s.mass[i] / (wr * rho),
                    c,
                    s_real: s.water_sum[i],
                    p_bar: 0.0,
                    m11: s.kgc[i][0],
                    m12: s.kgc[i][1],
                    m22: s.kgc[i][2],
                    src: i as u32,
                    mirror: u32::MAX,
                }
            }));
        }
    }

    /// Packed water points from the state (porosity and pressure as last computed).
    fn pack_water(&mut self) {
        let ctx = self.cfg.ctx();
        let g = self.cfg.gravity;
        if let (Some(wa), Some(wp), Some(pts)) = (&self.state.water, &self.cfg.water, &mut self.work.water_pts) {
            let tait = wp.tait;
            let eps = wp.ap_eps;
            let k_vol = self.cfg.soil.map(|sp| (sp.permeability, wp.tait.rho0));
            let Water { x, z, vx, vz, mass, rho, porosity, pressure, soil_sum, coupling_g, mixture, kgc, .. } = wa;
            // written in place (collecting built each 216-byte record on the
            // stack and copied it with memmove)
            pts.pts.resize(x.len(), WaterPoint::default());
            pts.pts.par_iter_mut().enumerate().with_min_len(1024).for_each(|(a, out)| {
                let n = porosity[a];
                let rho = rho[a];
                let rho_i = rho / n;
                let p = pressure[a];
                let wr = ctx.ring(x[a]);
                let c = tait.sound_speed(rho_i);
                *out = WaterPoint {
                    x: x[a],
                    z: z[a],
                    vx: vx[a],
                    vz: vz[a],
                    m: mass[a],
                    rho,
                    rho_i,
                    p,
                    n,
                    pw: wr * p,
                    ap: if p < 0.0 { eps * wr * p.abs() } else { 0.0 },
                    w: wr,
                    c,
                    area: mass[a] / (wr * rho),
                    inv_rho: 1.0 / rho,
                    hyd: rho_i * g / (c * c),
                    gx: 0.0,
                    gz: 0.0,
                    k_drag: k_vol.map(|(k, rho0)| volume_coefficient(n, rho0, g, k)).unwrap_or(0.0),
                    s_real: soil_sum[a],
                    chi: mixture[a],
                    ph: if mixture[a] > 0.0 {
                        mixture[a] * wr * crate::scene::hydrostatic_pressure(tait.rho0, tait.c0, g, (wp.background_level - z[a]).max(0.0))
                    } else {
                        0.0
                    },
                    g11: coupling_g[a][0],
                    g12: coupling_g[a][1],
                    g22: coupling_g[a][2],
                    m11: kgc[a][0],
                    m12: kgc[a][1],
                    m22: kgc[a][2],
                    src: a as u32,
                    mirror: u32::MAX,
                };
            });
        }
    }

    /// Fields at t_n for the passes: packed points, ghosts refreshed from their
    /// sources, porosity and pressure at water particles, gradient corrections,
    /// coverage sums and interpolated pore pressure.
    fn prepare(&mut self) -> Result<(), StepError> {
        let t0 = Instant::now();
        self.move_walls();
        let mirror = self.cfg.mirror;
        self.pack_soil();
        {
            let ctx = self.cfg.ctx();
            let walls = &self.cfg.walls;
            let w = &mut self.work;
            if let (Some(pts), Some(ghost)) = (&mut w.soil_pts, &mut w.soil_ghost) {
                let real = &pts.pts;
                ghost.pts.par_iter_mut().with_min_len(1024).for_each(|g| *g = walls.refresh_soil(g, &real[g.src as usize], &mirror));
                let _ = &ctx;
            }
        }
        if let Some(wa) = &mut self.state.water {
            let ctx = self.cfg.ctx();
            let w = &self.work;
            match (&w.soil_pts, &w.soil_ghost) {
                (Some(sp), Some(sg)) => water_porosity(
                    &ctx,
                    sp,
                    sg,
                    &wa.x,
                    &wa.z,
                    &mut wa.porosity,
                    &mut wa.soil_sum,
                    &mut wa.coupling_g,
                    &mut wa.mixture,
                    &self.state.nbr.ws,
                    // (not while the initial state is built, nor for a restored one)
                    (self.cfg.water.is_some_and(|p| p.mixture_continuity) && self.state.step > 0).then_some(&mut wa.rho[..]),
                ),
                _ => {
                    wa.porosity.iter_mut().for_each(|n| *n = 1.0);
                    wa.soil_sum.iter_mut().for_each(|s| *s = 0.0);
                    wa.mixture.iter_mut().for_each(|c| *c = 0.0);
                }
            }
            if let Some(wp) = &self.cfg.water {
                let tait = wp.tait;
                let Water { rho, porosity, pressure, .. } = wa;
                pressure.par_iter_mut().enumerate().with_min_len(1024).for_each(|(a, p)| {
                    *p = tait.pressure(rho[a] / porosity[a]);
                });
            }
        }
        self.pack_water();
        {
            let ctx = self.cfg.ctx();
            let walls = &self.cfg.walls;
            let w = &mut self.work;
            if let (Some(pts), Some(ghost)) = (&mut w.water_pts, &mut w.water_ghost) {
                let real = &pts.pts;
                ghost.pts.par_iter_mut().with_min_len(1024).for_each(|g| {
                    if !walls.is_wall_particle(g.mirror) {
                        *g = walls.refresh_water(g, &real[g.src as usize], &mirror)
                    }
                });
                walls.wall_particle_fields(real, &mut ghost.pts, &self.state.nbr.ww, &self.cfg.kernel, &mirror, &mut w.wall_sums);
            }
            // soil: coverage by real water (drag normalisation) and interpolated pore pressure
            if let (Some(s), Some(sp), Some(sg), Some(wpts), Some(wg)) =
                (&mut self.state.soil, &mut w.soil_pts, &mut w.soil_ghost, &w.water_pts, &w.water_ghost)
            {
                let pbar = &mut w.f64s;
                pbar.resize(s.len(), 0.0);
                soil_water_cover(&ctx, wpts, wg, &s.x, &s.z, &mut s.water_sum, pbar, &self.state.nbr.sw);
                sp.pts.par_iter_mut().zip((s.water_sum.par_iter(), pbar.par_iter())).with_min_len(1024).for_each(|(p, (&c, &pb))| {
                    p.s_real = c;
                    p.p_bar = pb;
                });
                let real = &sp.pts;
                sg.pts.par_iter_mut().with_min_len(1024).for_each(|g| {
                    let r = real[g.src as usize];
                    walls.refresh_soil_ghost(g, &r, &mirror);
                });
            }
        }
        self.timers.prepare_s += t0.elapsed().as_secs_f64();
        Ok(())
    }

    fn step_inner(&mut self, dt_limit: Option<f64>) -> Result<f64, StepError> {
        if let Some(max) = self.cfg.max_steps {
            if self.state.step >= max {
                return Err(StepError {
                    message: format!("step limit simulation.max_steps = {max} reached at t = {:.6} s", self.state.time_s),
                });
            }
        }
        if !self.checked {
            self.check()?;
            self.checked = true;
        }
        // forces at t_n
        let t0 = Instant::now();
        let ctx = self.cfg.ctx();
        let wpts = self.work.water_pts.as_ref().zip(self.work.water_ghost.as_ref());
        let spts = self.work.soil_pts.as_ref().zip(self.work.soil_ghost.as_ref());
        if let (Some(wa), Some(wp), Some((pts, ghost))) = (&mut self.state.water, &self.cfg.water, wpts) {
            let Water { ax, az, drag_total, ghost_force, ghost_body, .. } = wa;
            let nbr = &self.state.nbr;
            let cache = self.cfg.pair_cache.then_some(&mut self.work.pair_cache);
            water_forces(&ctx, wp, pts, ghost, spts, &self.cfg.walls.mirrors, ax, az, drag_total, ghost_force, ghost_body, &nbr.ww, spts.map(|_| &nbr.ws), cache);
        }
        if let (Some(so), Some(sp), Some((pts, ghost))) = (&mut self.state.soil, &self.cfg.soil, spts) {
            let Soil { ax, az, drag_total, shh, excess_pore_pressure, .. } = so;
            let nbr = &self.state.nbr;
            soil_forces(&ctx, sp, pts, ghost, wpts, shh, excess_pore_pressure, ax, az, drag_total, &nbr.ss, wpts.map(|_| &nbr.sw));
        }
        self.timers.rates_s += t0.elapsed().as_secs_f64();

        // stable step (before contact, whose penalty is scaled to it)
        let dt_cfl = self.cfl_step()?;
        self.state.dt_cfl_s = dt_cfl;
        let dt = dt_limit.map(|l| l.min(dt_cfl)).unwrap_or(dt_cfl);
        if !(dt > 0.0) || !dt.is_finite() {
            return Err(StepError { message: format!("invalid time step {dt} s at t = {:.6} s", self.state.time_s) });
        }

        let tau = if self.state.step == 0 { 0.5 * dt } else { 0.5 * (self.state.dt_prev_s + dt) };
        let t1 = Instant::now();
        self.contact(ContactStep { dt_contact: dt_cfl, tau });
        self.timers.contact_s += t1.elapsed().as_secs_f64();

        let t = self.state.time_s;
        for b in &mut self.state.bodies {
            b.update_velocity(t, dt, tau, dt_cfl);
            let f = b.force_n();
            b.impulse_ns[0] += f[0] * dt;
            b.impulse_ns[1] += f[1] * dt;
            b.impulse_time_s += dt;
        }

        self.kick(tau);
        self.advance_fields(dt);
        self.drift(dt)?;
        for b in &mut self.state.bodies {
            b.drift(dt);
        }
        self.check_bodies_in_domain(self.state.time_s + dt)?;
        self.state.time_s += dt;
        self.state.dt_prev_s = dt;
        self.state.step += 1;
        if self.state.nbr.drift_m > 0.5 * self.cfg.skin_m {
            self.rebuild()?;
        }
        self.prepare()?;
        self.check()?;
        Ok(dt)
    }

    /// Δt = min(C h/(c + |v|), 0.25 √(h/|a|), 0.125 h² ρ/μ) over all particles.
    fn cfl_step(&self) -> Result<f64, StepError> {
        let h = self.cfg.kernel.h;
        let c = self.cfg.cfl;
        let mut dt = f64::INFINITY;
        if let Some(pts) = &self.work.water_pts {
            let wa = self.state.water.as_ref().expect("water");
            let m = pts
                .pts
                .par_iter()
                .zip(wa.ax.par_iter().zip(wa.az.par_iter()))
                .with_min_len(1024)
                .map(|(p, (ax, az))| {
                    let v = (p.vx * p.vx + p.vz * p.vz).sqrt();
                    let a = (ax * ax + az * az).sqrt();
                    (c * h / (p.c + v)).min(0.25 * (h / a).sqrt())
                })
                .reduce(|| f64::INFINITY, f64::min);
            dt = dt.min(m);
            if let Some(wp) = &self.cfg.water {
                if wp.viscosity > 0.0 {
                    dt = dt.min(0.125 * h * h * wp.tait.rho0 / wp.viscosity);
                }
            }
        }
        if let (Some(pts), Some(sp)) = (&self.work.soil_pts, &self.cfg.soil) {
            let so = self.state.soil.as_ref().expect("soil");
            // undrained soil: the pore fluid stiffens the P wave, c² + Kf/(n ρ_sat)
            let kf = sp.pore_bulk_modulus;
            let m = pts
                .pts
                .par_iter()
                .zip(so.ax.par_iter().zip(so.az.par_iter()))
                .with_min_len(1024)
                .map(|(p, (ax, az))| {
                    let v = (p.vx * p.vx + p.vz * p.vz).sqrt();
                    let a = (ax * ax + az * az).sqrt();
                    let cp = if kf > 0.0 { (p.c * p.c + kf / (p.n * p.rho * sp.mixture(p.n, p.z).0)).sqrt() } else { p.c };
                    (c * h / (cp + v)).min(0.25 * (h / a).sqrt())
                })
                .reduce(|| f64::INFINITY, f64::min);
            dt = dt.min(m);
        }
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(self.diagnose("the stable time step is not positive and finite"));
        }
        Ok(dt)
    }

    /// Frictional contact of particles with every body (sequential: few particles, deterministic sums).
    /// `ax`, `az` hold every other force's acceleration here: the stick force
    /// cancels its tangential part over the kick `tau` (relative to the body's
    /// current velocity; a body's own change of speed over the step is left out).
    fn contact(&mut self, step: ContactStep) {
        let grid = &self.cfg.grid;
        let d_default = 0.5 * self.cfg.spacing_m;
        // drained and undrained soil particles move with their pore water: the
        // contact stops that mass
        let soil_inertia = &mut self.work.f64s2;
        soil_inertia.clear();
        if let (Some(s), Some(sp)) = (&self.state.soil, &self.cfg.soil) {
            if sp.drainage.single_phase() {
                soil_inertia.extend((0..s.len()).map(|i| s.mass[i] * sp.mixture(s.porosity[i], s.z[i]).0));
            }
        }
        for b in &mut self.state.bodies {
            b.force_soil_n = [0.0, 0.0];
            b.force_water_n = [0.0, 0.0];
            b.contact_mass_kg = 0.0;
            b.near_mass_kg = 0.0;
            b.contact_count = 0;
            let shape = b.current_shape();
            let d0 = if b.contact_distance_m > 0.0 { b.contact_distance_m } else { d_default };
            let reach = 2.0 * d0;
            // cells were assigned at the last rebuild: widen the search by the skin
            let search = reach + self.cfg.skin_m;
            let (c0x, c0z) = grid.coords_clamped(shape.bbox[0] - search, shape.bbox[1] - search);
            let (c1x, c1z) = grid.coords_clamped(shape.bbox[2] + search, shape.bbox[3] + search);
            let vb = b.velocity_m_s;
            let damping = b.contact_damping;
            let stick = b.stick;
            let normal_form = b.normal;
            #[allow(clippy::too_many_arguments)]
            let each = |d0: f64, idx: &CellIndex, x: &[f64], z: &[f64], vx: &[f64], vz: &[f64], m: &[f64], ax: &mut [f64], az: &mut [f64], friction: f64, acc: &mut ([f64; 2], f64, f64, usize)| {
                for cz in c0z..=c1z {
                    let lo = idx.start[cz * grid.nx + c0x] as usize;
                    let hi = idx.start[cz * grid.nx + c1x + 1] as usize;
                    for i in lo..hi {
                        if x[i] < shape.bbox[0] - reach || x[i] > shape.bbox[2] + reach || z[i] < shape.bbox[1] - reach || z[i] > shape.bbox[3] + reach {
                            continue;
                        }
                        if let Some((sd, n)) = shape.signed_distance(x[i], z[i]) {
                            if sd < 2.0 * d0 {
                                acc.2 += m[i];
                            }
                            // the predictor normal also catches a particle about to cross d0
                            if sd < d0 || (normal_form == Normal::Predictor && sd < 2.0 * d0) {
                                let f = contact_force(m[i], sd, n, [vx[i] - vb[0], vz[i] - vb[1]], [ax[i], az[i]], d0, damping, friction, step, normal_form, stick);
                                if f != [0.0, 0.0] {
                                    ax[i] += f[0] / m[i];
                                    az[i] += f[1] / m[i];
                                    acc.0[0] -= f[0];
                                    acc.0[1] -= f[1];
                                    acc.1 += m[i];
                                    acc.3 += 1;
                                }
                            }
                        }
                    }
                }
            };
            if b.contacts_soil {
                if let (Some(s), Some(p)) = (&mut self.state.soil, &self.work.soil_pts) {
                    let mut acc = ([0.0, 0.0], 0.0, 0.0, 0usize);
                    let m = if soil_inertia.is_empty() { &s.mass } else { &*soil_inertia };
                    each(d0, &p.idx, &s.x, &s.z, &s.vx, &s.vz, m, &mut s.ax, &mut s.az, b.soil_friction, &mut acc);
                    b.force_soil_n = acc.0;
                    b.contact_mass_kg += acc.1;
                    b.near_mass_kg += acc.2;
                    b.contact_count += acc.3;
                }
            }
            if b.contacts_water {
                if let (Some(w), Some(p)) = (&mut self.state.water, &self.work.water_pts) {
                    // with mirrored ghosts the water's contact is only a backstop at d0/2
                    let d0w = if b.ghost_walls { 0.5 * d0 } else { d0 };
                    let mut acc = ([0.0, 0.0], 0.0, 0.0, 0usize);
                    each(d0w, &p.idx, &w.x, &w.z, &w.vx, &w.vz, &w.mass, &mut w.ax, &mut w.az, b.water_friction, &mut acc);
                    b.force_water_n = acc.0;
                    b.contact_mass_kg += acc.1;
                    b.near_mass_kg += acc.2;
                    b.contact_count += acc.3;
                }
            }
        }
        // Soil against the domain's solid edges: the mirrored ghosts carry it, but
        // their push ∝ ∇W(2d) fades as a particle squeezed towards the wall closes
        // on its own image (d → 0), so a backstop lands it at Δd/4 (outside the
        // Δd/2 it starts at, where the ghosts hold it unaided). Measured without
        // it: the sand spudcan at d/D 0.67 (Δd 0.25 m) pressed a bottom particle
        // from z = 0.125 to 0.004 m, at porosity 0.12 and σ'zz = −17.7 MPa.
        if let Some(s) = &mut self.state.soil {
            let d0 = 0.25 * self.cfg.spacing_m;
            let walls = &self.cfg.walls;
            let m = if soil_inertia.is_empty() { &s.mass } else { &*soil_inertia };
            for i in 0..s.len() {
                walls.solid_edges_within(s.x[i], s.z[i], 2.0 * d0, |sd, n| {
                    let f = contact_force(m[i], sd, n, [s.vx[i], s.vz[i]], [s.ax[i], s.az[i]], d0, 0.0, 0.0, step, Normal::Predictor, crate::structures::contact::Stick::Velocity);
                    if f != [0.0, 0.0] {
                        s.ax[i] += f[0] / m[i];
                        s.az[i] += f[1] / m[i];
                    }
                });
            }
        }
        // the reaction of ghost-walled bodies' mirrored water
        if let Some(w) = &self.state.water {
            for a in 0..w.len() {
                let k = w.ghost_body[a];
                if k != crate::physics::walls::NONE {
                    let b = &mut self.state.bodies[k as usize];
                    b.force_water_n[0] -= w.ghost_force[a][0];
                    b.force_water_n[1] -= w.ghost_force[a][1];
                }
            }
            // and the hydrostatic pore pressure those pairs leave out
            if let (Some(wp), Some(pts), true) = (&self.cfg.water, &self.work.water_pts, self.cfg.soil.is_some()) {
                let ctx = self.cfg.ctx();
                let (rho0, c0, g, level) = (wp.tait.rho0, wp.tait.c0, self.cfg.gravity, wp.background_level);
                let p_hyd = |z: f64| crate::scene::hydrostatic_pressure(rho0, c0, g, (level - z).max(0.0));
                for b in self.state.bodies.iter_mut().filter(|b| b.ghost_walls && b.contacts_water) {
                    let share = crate::structures::buried_faces::mixture_share(&ctx, pts, &w.mixture);
                    let f = crate::structures::buried_faces::hydrostatic_face_force(&ctx, &b.current_shape(), p_hyd, share);
                    b.force_water_n[0] += f[0];
                    b.force_water_n[1] += f[1];
                }
            }
        }
        // drained and undrained soil: the still water stands around the body,
        // in the soil's pores and above it, to its level
        if let Some(still) = self.cfg.soil.and_then(|sp| sp.still_water) {
            let ctx = self.cfg.ctx();
            for b in self.state.bodies.iter_mut().filter(|b| b.contacts_water) {
                let f = crate::structures::buried_faces::hydrostatic_face_force(&ctx, &b.current_shape(), |z| still.pressure(z), |_, _| Some(1.0));
                b.force_water_n[0] += f[0];
                b.force_water_n[1] += f[1];
            }
        }
    }

    /// v_{n+½} = v_{n−½} + τ a_n with the semi-implicit drag, in
    /// `drag_substeps` equal sub-intervals (kick, then drag, in each).
    fn kick(&mut self, tau: f64) {
        let n = self.cfg.drag_substeps;
        for _ in 0..n {
            self.kick_interval(tau / n as f64);
        }
    }

    /// v += τ a, then the semi-implicit drag over τ.
    fn kick_interval(&mut self, tau: f64) {
        let t0 = Instant::now();
        let kick2 = |vx: &mut [f64], vz: &mut [f64], ax: &[f64], az: &[f64]| {
            (vx, vz).into_par_iter().zip((ax, az)).with_min_len(2048).for_each(|((vx, vz), (ax, az))| {
                *vx += tau * ax;
                *vz += tau * az;
            })
        };
        if let Some(w) = &mut self.state.water {
            kick2(&mut w.vx, &mut w.vz, &w.ax, &w.az);
        }
        if let Some(s) = &mut self.state.soil {
            kick2(&mut s.vx, &mut s.vz, &s.ax, &s.az);
        }
        self.timers.integrate_s += t0.elapsed().as_secs_f64();

        if let (Some(s), Some(w), Some(sp), Some(wp)) =
            (&mut self.state.soil, &mut self.state.water, &self.work.soil_pts, &self.work.water_pts)
        {
            let t1 = Instant::now();
            let ctx = self.cfg.ctx();
            let [d0, d1, d2, d3] = &mut self.work.dv;
            d0.resize(s.len(), 0.0);
            d1.resize(s.len(), 0.0);
            d2.resize(w.len(), 0.0);
            d3.resize(w.len(), 0.0);
            let v = DragVelocities { soil_vx: &s.vx, soil_vz: &s.vz, water_vx: &w.vx, water_vz: &w.vz };
            let nb = &self.state.nbr;
            use crate::scene::DragVelocity;
            let (at_s, at_w) = &mut self.work.soil_motion;
            let relative = match self.cfg.drag_velocity {
                DragVelocity::Particle => Relative::Raw,
                DragVelocity::Corrected => {
                    at_s.resize(s.len(), [0.0; 2]);
                    at_w.resize(w.len(), [0.0; 2]);
                    soil_motion_at_particles(sp, wp, &v, &ctx.kernel, &nb.ss, &nb.ws, Some(&mut at_s[..]), at_w);
                    Relative::Corrected { at_soil: &at_s[..], at_water: &at_w[..] }
                }
                form @ (DragVelocity::WaterSlip | DragVelocity::Smoothed) => {
                    at_w.resize(w.len(), [0.0; 2]);
                    soil_motion_at_particles(sp, wp, &v, &ctx.kernel, &nb.ss, &nb.ws, None, at_w);
                    if form == DragVelocity::Smoothed {
                        let ww_at_w = &mut self.work.water_motion;
                        ww_at_w.resize(w.len(), [0.0; 2]);
                        water_motion_at_particles(wp, &v, &ctx.kernel, &nb.ww, ww_at_w);
                        Relative::Smoothed { at_water: &at_w[..], water_at_water: &ww_at_w[..] }
                    } else {
                        Relative::WaterSlip { at_water: &at_w[..] }
                    }
                }
            };
            drag_kick(&ctx, tau, sp, wp, &s.drag_total, &w.drag_total, &v, (d0, d1), (d2, d3), &nb.sw, &nb.ws, relative);
            if let Some((tol, iterations)) = self.cfg.drag_refine {
                let refine = &mut self.work.drag;
                refine.solve(&ctx, tau, sp, wp, &s.drag_total, &w.drag_total, &v, (d0, d1), (d2, d3), &nb.sw, &nb.ws, tol, iterations);
            }
            (&mut s.vx, &mut s.vz).into_par_iter().zip((&*d0, &*d1)).with_min_len(2048).for_each(|((vx, vz), (a, b))| {
                *vx += a;
                *vz += b;
            });
            (&mut w.vx, &mut w.vz).into_par_iter().zip((&*d2, &*d3)).with_min_len(2048).for_each(|((vx, vz), (a, b))| {
                *vx += a;
                *vz += b;
            });
            self.timers.drag_s += t1.elapsed().as_secs_f64();
        }
    }

    /// Field rates from v_{n+½} at x_n, then density, porosity and stress to
    /// t_{n+1} with the Drucker–Prager return.
    fn advance_fields(&mut self, dt: f64) {
        let t0 = Instant::now();
        let ctx = self.cfg.ctx();
        // mixture continuity: the divergence is of v_mix = n v_f + (1 − n) ŝ
        let mut mixture = false;
        if let (Some(s), Some(w), Some(sp), Some(wpts), true) =
            (&self.state.soil, &self.state.water, &self.work.soil_pts, &self.work.water_pts, self.cfg.water.is_some_and(|p| p.mixture_continuity))
        {
            let v = DragVelocities { soil_vx: &s.vx, soil_vz: &s.vz, water_vx: &w.vx, water_vz: &w.vz };
            let at_w = &mut self.work.soil_motion.1;
            at_w.resize(w.len(), [0.0; 2]);
            soil_motion_at_particles(sp, wpts, &v, &ctx.kernel, &self.state.nbr.ss, &self.state.nbr.ws, None, at_w);
            let [_, _, bx, bz] = &mut self.work.dv;
            bx.resize(w.len(), 0.0);
            bz.resize(w.len(), 0.0);
            mixture_velocity(&w.porosity, &w.vx, &w.vz, at_w, bx, bz);
            mixture = true;
        }
        if let (Some(w), Some(wp), Some(pts), Some(ghost)) =
            (&mut self.state.water, &self.cfg.water, &mut self.work.water_pts, &mut self.work.water_ghost)
        {
            let (vx, vz) = if mixture { (&self.work.dv[2][..], &self.work.dv[3][..]) } else { (&w.vx[..], &w.vz[..]) };
            refresh_velocities(&mut pts.pts, &mut ghost.pts, vx, vz, &self.cfg.walls.mirrors);
            if wp.delta_linear {
                density_gradient(&ctx, pts, ghost, &mut self.work.rho_grad, &mut self.work.corr, &self.cfg.walls.mirrors, &self.state.nbr.ww);
            }
            water_continuity(&ctx, wp, pts, ghost, &mut w.rho, dt, &mut w.kgc, &mut self.work.rho_rate, &self.state.nbr.ww, wp.packing_relax / dt, self.cfg.pair_cache.then_some(&self.work.pair_cache), wp.delta_linear.then_some(&self.work.corr[..]));
        }
        if let (Some(s), Some(sp), Some(pts), Some(ghost)) =
            (&mut self.state.soil, &self.cfg.soil, &mut self.work.soil_pts, &mut self.work.soil_ghost)
        {
            refresh_velocities(&mut pts.pts, &mut ghost.pts, &s.vx, &s.vz, &self.cfg.walls.mirrors);
            let dp = sp.dp;
            let Soil { z, porosity, sxx, szz, sxz, shh, plastic_strain, dn, dsxx, dszz, dsxz, dshh, lambda_dot, cohesion, youngs, kgc, excess_pore_pressure, .. } = s;
            soil_strain_rates(
                &ctx,
                sp,
                pts,
                ghost,
                SoilStressIn { sxx, szz, sxz, shh, youngs, cohesion },
                SoilRatesOut { dn, dsxx, dszz, dsxz, dshh, lambda_dot, kgc },
                &self.state.nbr.ss,
                &self.cfg.walls.mirrors,
            );
            if !excess_pore_pressure.is_empty() {
                // undrained: dp_e/dt = −(Kf/n) ∇·v, with ∇·v = (dn/dt)/(1 − n), the
                // volumetric rate σ' sees too; the pore water cavitates rather than
                // fall below its vapour pressure (still water + p_e ≥ p_min)
                let kf = sp.pore_bulk_modulus;
                let still = sp.still_water;
                (&mut *excess_pore_pressure, &*porosity, &*dn, &*z).into_par_iter().with_min_len(1024).for_each(|(pe, n, dn, z)| {
                    let floor = still.map_or(f64::NEG_INFINITY, |w| w.tait.p_min - w.pressure(*z));
                    *pe = (*pe - dt * kf * dn / (n * (1.0 - n))).max(floor);
                });
            }
            (porosity, sxx, szz, sxz, shh, plastic_strain).into_par_iter().enumerate().with_min_len(1024).for_each(
                |(i, (n, a, b, c, d, ep))| {
                    *n += dt * dn[i];
                    let mut sig = [*a + dt * dsxx[i], *b + dt * dszz[i], *c + dt * dsxz[i], *d + dt * dshh[i]];
                    let before = crate::physics::drucker_prager::invariants(&sig).sqrt_j2;
                    let drop = dp.return_map(&mut sig, cohesion[i]);
                    // equivalent plastic strain: λ̇/√3 from the flow rule plus the scaled-back part
                    let (g, _) = moduli(youngs[i], dp.poisson);
                    *ep += dt * lambda_dot[i] / 3f64.sqrt() + drop * before / (3f64.sqrt() * g);
                    *a = sig[0];
                    *b = sig[1];
                    *c = sig[2];
                    *d = sig[3];
                },
            );
        }
        self.timers.integrate_s += t0.elapsed().as_secs_f64();
    }

    /// x_{n+1} = x_n + Δt v_{n+½}, with reflection of particles that crossed a wall.
    fn drift(&mut self, dt: f64) -> Result<(), StepError> {
        let t0 = Instant::now();
        let (time, step) = (self.state.time_s, self.state.step);
        let mut vmax: f64 = 0.0;
        // a particle through an open edge, within the kernel's reach, leaves
        let margin = self.cfg.kernel.support();
        let leaving = &mut self.work.leaving;
        let mut removed = false;
        if let Some(w) = &mut self.state.water {
            let v = (&mut w.x, &mut w.z, &w.vx, &w.vz).into_par_iter().with_min_len(2048).map(|(x, z, vx, vz)| {
                *x += dt * vx;
                *z += dt * vz;
                vx * vx + vz * vz
            });
            vmax = vmax.max(v.reduce(|| 0.0, f64::max).sqrt());
            match self.cfg.walls.reflect_crossings(&mut w.x, &mut w.z, &mut w.vx, &mut w.vz, margin, leaving) {
                Ok(n) => self.state.wall_crossings += n,
                Err(i) => return Err(left_domain("water", w.id[i], w.x[i], w.z[i], time, step)),
            }
            if !leaving.is_empty() {
                let m = w.remove(leaving);
                let gone = &mut self.state.left_domain[0];
                *gone = (gone.0 + leaving.len() as u64, gone.1 + m);
                removed = true;
            }
        }
        if let Some(s) = &mut self.state.soil {
            let v = (&mut s.x, &mut s.z, &s.vx, &s.vz).into_par_iter().with_min_len(2048).map(|(x, z, vx, vz)| {
                *x += dt * vx;
                *z += dt * vz;
                vx * vx + vz * vz
            });
            vmax = vmax.max(v.reduce(|| 0.0, f64::max).sqrt());
            match self.cfg.walls.reflect_crossings(&mut s.x, &mut s.z, &mut s.vx, &mut s.vz, margin, leaving) {
                Ok(n) => self.state.wall_crossings += n,
                Err(i) => return Err(left_domain("soil", s.id[i], s.x[i], s.z[i], time, step)),
            }
            if !leaving.is_empty() {
                let m = s.remove(leaving);
                let gone = &mut self.state.left_domain[1];
                *gone = (gone.0 + leaving.len() as u64, gone.1 + m);
                removed = true;
            }
        }
        // Pairs approach at most 2 vmax dt; a moving wall's ghosts move twice
        // as fast as the wall relative to their sources.
        let vbody = self.state.bodies.iter().map(|b| b.velocity_m_s[0].hypot(b.velocity_m_s[1])).fold(0.0, f64::max);
        self.state.nbr.drift_m += dt * (vmax + if self.cfg.walls.polygons.is_empty() { 0.0 } else { 2.0 * vbody });
        if removed {
            // the lists index the removed particles: rebuild them
            self.state.nbr.drift_m = f64::INFINITY;
        }
        self.timers.integrate_s += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// A moving body wholly outside the domain meets no soil or water again:
    /// the run stops and says where the body went.
    fn check_bodies_in_domain(&self, time_s: f64) -> Result<(), StepError> {
        let d = &self.scene.domain;
        for b in self.state.bodies.iter().filter(|b| !matches!(b.motion, Motion::Fixed)) {
            // (the shape's box moved with the body: no polygon copy per step)
            let ([x0, z0, x1, z1], [dx, dz]) = (b.shape.bbox, b.offset_m);
            let (x0, z0, x1, z1) = (x0 + dx, z0 + dz, x1 + dx, z1 + dz);
            let side = if z0 > d.z_max_m {
                Some(format!("through the top: its lowest point is at z = {z0:.3} m, above z_max = {} m", d.z_max_m))
            } else if z1 < d.z_min_m {
                Some(format!("through the bottom: its highest point is at z = {z1:.3} m, below z_min = {} m", d.z_min_m))
            } else if x0 > d.x_max_m || x1 < d.x_min_m {
                Some(format!("sideways: it spans x = {x0:.3} to {x1:.3} m, outside {} to {} m", d.x_min_m, d.x_max_m))
            } else {
                None
            };
            if let Some(side) = side {
                return Err(StepError {
                    message: format!(
                        "body `{}` left the domain {side} at t = {:.6} s: it meets no soil or water any more; end the run \
                         earlier, stop the body's motion, or enlarge the domain",
                        b.name, time_s
                    ),
                });
            }
        }
        Ok(())
    }

    /// Finite and physical-range checks after a step; the first offending
    /// particle is named.
    fn check(&self) -> Result<(), StepError> {
        if let (Some(w), Some(wp)) = (&self.state.water, &self.cfg.water) {
            let rho0 = wp.tait.rho0;
            let vmax = 10.0 * wp.tait.c0;
            let bad = first_where(w.len(), |a| {
                let ratio = w.rho[a] / (w.porosity[a] * rho0);
                !(w.x[a].is_finite() && w.z[a].is_finite() && w.vx[a].abs() < vmax && w.vz[a].abs() < vmax && ratio > 0.5 && ratio < 1.5)
            });
            if let Some(a) = bad {
                let ratio = w.rho[a] / (w.porosity[a] * rho0);
                return Err(self.unstable(
                    "water",
                    w.id[a],
                    w.x[a],
                    w.z[a],
                    &format!(
                        "velocity ({:.3e}, {:.3e}) m/s, intrinsic density ρ̃/ρ̃0 = {ratio:.4} (allowed 0.5–1.5, |v| < 10 cf)",
                        w.vx[a], w.vz[a]
                    ),
                ));
            }
        }
        if let Some(s) = &self.state.soil {
            let bad = first_where(s.len(), |i| {
                !(s.x[i].is_finite()
                    && s.z[i].is_finite()
                    && s.vx[i].is_finite()
                    && s.vz[i].is_finite()
                    && s.sxx[i].is_finite()
                    && s.szz[i].is_finite()
                    && s.sxz[i].is_finite()
                    && s.shh[i].is_finite()
                    && s.excess_pore_pressure.get(i).is_none_or(|p| p.is_finite())
                    && s.porosity[i] > 0.01
                    && s.porosity[i] < 0.99)
            });
            if let Some(i) = bad {
                return Err(self.unstable(
                    "soil",
                    s.id[i],
                    s.x[i],
                    s.z[i],
                    &format!(
                        "velocity ({:.3e}, {:.3e}) m/s, porosity {:.4} (allowed 0.01–0.99), σ'zz = {:.3e} Pa",
                        s.vx[i], s.vz[i], s.porosity[i], s.szz[i]
                    ),
                ));
            }
        }
        Ok(())
    }

    fn unstable(&self, phase: &str, id: u32, x: f64, z: f64, what: &str) -> StepError {
        StepError {
            message: format!(
                "unstable at t = {:.6} s (step {}, Δt = {:.3e} s): {phase} particle {id} at ({x:.4}, {z:.4}) m: {what}. \
                 Try a smaller simulation.cfl, a finer spacing, or a slower structure",
                self.state.time_s, self.state.step, self.state.dt_prev_s
            ),
        }
    }

    fn diagnose(&self, what: &str) -> StepError {
        StepError { message: format!("unstable at t = {:.6} s (step {}): {what}", self.state.time_s, self.state.step) }
    }

    /// Read access to the last evaluation's packed points (probes, output).
    pub fn water_points(&self) -> Option<&PointSet<WaterPoint>> {
        self.work.water_pts.as_ref()
    }
    pub fn soil_points(&self) -> Option<&PointSet<SoilPoint>> {
        self.work.soil_pts.as_ref()
    }
    /// Ghost particles of the last evaluation (walls and axis).
    pub fn water_ghosts(&self) -> Option<&PointSet<WaterPoint>> {
        self.work.water_ghost.as_ref()
    }
    pub fn soil_ghosts(&self) -> Option<&PointSet<SoilPoint>> {
        self.work.soil_ghost.as_ref()
    }
    /// Neighbour lists of the last rebuild (water–water, soil–soil, water→soil, soil→water).
    pub fn neighbour_lists(&self) -> &NeighbourState {
        &self.state.nbr
    }
    /// Re-sorts the particles and rebuilds ghosts and neighbour lists now, as
    /// the step does when particles have drifted half the skin (for tools and
    /// tests that move particles by hand).
    pub fn rebuild_neighbours(&mut self) -> Result<(), StepError> {
        let pool = self.pool.clone();
        pool.install(|| {
            self.rebuild()?;
            self.prepare()
        })
    }
    /// The last step's drag refinement: (iterations, largest velocity residual
    /// before and after [m/s]); zeros when the scene does not refine.
    pub fn drag_refine_stats(&self) -> (usize, f64, f64) {
        let d = &self.work.drag;
        (d.iterations, d.residual_start_m_s, d.residual_end_m_s)
    }
    /// Runs `f` on this simulation's thread pool.
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        self.pool.install(f)
    }
}

/// The first index i < n with `bad(i)`, scanned in parallel blocks with a
/// plain loop inside each (rayon's per-item `find_first` costs more than the
/// checks themselves: 3 % of a dam-break step).
fn first_where(n: usize, bad: impl Fn(usize) -> bool + Sync) -> Option<usize> {
    const BLOCK: usize = 2048;
    (0..n.div_ceil(BLOCK)).into_par_iter().find_map_first(|b| (b * BLOCK..((b + 1) * BLOCK).min(n)).find(|&i| bad(i)))
}

fn left_domain(phase: &str, id: u32, x: f64, z: f64, time: f64, step: u64) -> StepError {
    StepError {
        message: format!(
            "{phase} particle {id} left the domain at ({x:.4}, {z:.4}) m at t = {time:.6} s (step {step}): \
             enlarge the domain past open edges, or the run is unstable (reduce simulation.cfl)"
        ),
    }
}

/// The polygon of a body's shape section.
pub fn body_polygon(shape: &ShapeSection, axisymmetric: bool) -> Polygon {
    let points = match shape {
        ShapeSection::Polygon { points_m } => points_m.clone(),
        ShapeSection::Spudcan { diameter_m, underside_height_m, widest_height_m, upper_height_m, leg_radius_m, leg_length_m, tip_z_m } => {
            spudcan_profile(*diameter_m, *underside_height_m, *widest_height_m, *upper_height_m, *leg_radius_m, *leg_length_m, *tip_z_m)
        }
    };
    Polygon::new(&points, axisymmetric)
}

/// Rigid bodies of a scene.
fn build_bodies(scene: &Scene) -> Result<Vec<Body>, SceneError> {
    let axi = scene.simulation.geometry == Geometry::Axisymmetric;
    let mut out = Vec::new();
    for b in &scene.bodies {
        let shape = body_polygon(&b.shape, axi);
        let spudcan = match &b.shape {
            ShapeSection::Polygon { .. } => None,
            ShapeSection::Spudcan { diameter_m, underside_height_m, tip_z_m, .. } => {
                Some(SpudcanDims { diameter_m: *diameter_m, tip_z0_m: *tip_z_m, underside_height_m: *underside_height_m })
            }
        };
        let width = shape.bbox[2] - shape.bbox[0];
        let projected = if axi { std::f64::consts::PI * shape.bbox[2] * shape.bbox[2] } else { width };
        let motion = match &b.motion {
            MotionSection::Fixed {} => Motion::Fixed,
            MotionSection::Velocity { table } => Motion::Velocity { table: table.clone() },
            MotionSection::Load { table, method, gain, mass_kg, damping_n_s_m, max_speed_m_s } => Motion::Load {
                table: table.clone(),
                method: *method,
                gain: *gain,
                mass_kg: *mass_kg,
                damping_n_s_m: *damping_n_s_m,
                max_speed_m_s: *max_speed_m_s,
            },
        };
        out.push(Body {
            name: b.name.clone(),
            shape,
            offset_m: [0.0, 0.0],
            velocity_m_s: [0.0, 0.0],
            motion,
            soil_friction: b.soil_friction,
            water_friction: b.water_friction,
            contacts_soil: b.contacts_soil,
            contacts_water: b.contacts_water,
            // 0 means Δd/2
            contact_distance_m: b.contact_distance_m.unwrap_or(0.0),
            ghost_walls: b.ghost_walls,
            contact_damping: b.contact_damping,
            stick: b.stick,
            normal: b.normal,
            projected_area_m2: projected,
            spudcan,
            force_soil_n: [0.0, 0.0],
            force_water_n: [0.0, 0.0],
            contact_mass_kg: 0.0,
            near_mass_kg: 0.0,
            contact_count: 0,
            impulse_ns: [0.0, 0.0],
            impulse_time_s: 0.0,
        });
    }
    Ok(out)
}
