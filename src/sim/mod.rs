//! The simulation and its step loop.
//!
//! One step is a symplectic (staggered) leapfrog, docs/method.md §4: positions
//! and field variables (density, stress, porosity) at full steps t_n,
//! velocities at half steps. Forces use the fields at t_n; field rates use the
//! new velocity v_{n+½}, which keeps acoustic and elastic waves stable at the
//! CFL limit (advancing both from one evaluation, or with the predictor of
//! Liu & Liu 2004, makes undamped waves grow).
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
//! Each phase is one bundle (`phases`): its state, parameters, packed points
//! and ghosts. The stages live in files named after what they compute:
//! `layout` (cells, ghosts, lists), `prepare` (fields at t_n), `forces` (and
//! the CFL step), `contact` (the inputs of `structures::body_contact`),
//! `integrate` (kick, drag, fields, drift), `checks`.
//!
//! Parallel stages run on the simulation's own rayon pool (never the global
//! one), so several simulations can live in one process.

mod checks;
mod config;
mod contact;
mod error;
mod forces;
mod integrate;
mod layout;
mod memory;
mod phases;
mod prepare;
mod setup;
mod state;

pub use config::Config;
pub use error::{Phase, StepError};
pub use state::{NeighbourState, SimState};

use crate::particles::{Soil, Water};
use crate::physics::darcy_drag::DragRefine;
use crate::physics::points::{PointSet, SoilParams, SoilPoint, WaterParams, WaterPoint};
use crate::physics::water_rates::PairCache;
use crate::physics::soil_rates::{SoilPairs, StrainSums};
use crate::scene::Scene;
use crate::structures::contact::ContactStep;
use crate::structures::{Body, Motion};
use phases::{SoilPhase, WaterPhase};
use serde::Serialize;
use state::{Clock, Losses};
use std::sync::Arc;

/// Wall time spent per stage [s], for reports.
#[derive(Clone, Debug, Default, Serialize)]
pub struct StageTimers {
    pub sort_s: f64,
    pub prepare_s: f64,
    pub forces_s: f64,
    pub contact_s: f64,
    pub drag_s: f64,
    /// The soil's strain-rate sweep and stress rates (part of the field update).
    pub strain_s: f64,
    pub integrate_s: f64,
}

impl StageTimers {
    pub fn total_s(&self) -> f64 {
        self.sort_s + self.prepare_s + self.forces_s + self.contact_s + self.drag_s + self.strain_s + self.integrate_s
    }
}

/// Scratch buffers reused every step (no allocation in the loop after warm-up).
#[derive(Default)]
struct Work {
    f64s: Vec<f64>,
    f64s2: Vec<f64>,
    /// p̂ at the water ghosts (the coupling's Shepard pressure).
    ghost_hydro: Vec<f64>,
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
    /// The soil's strain-rate sweep sums.
    strain_sums: Vec<StrainSums>,
    /// The undrained excess pore pressure's diffusion: gradients and rates.
    pe_diffusion: crate::physics::pore_pressure_diffusion::DiffusionWork,
    /// Distances of the soil pairs, from the force pass to the strain rates.
    soil_pairs: SoilPairs,
}

/// A scene being run: the phases it declares, its bodies, and the step loop.
pub struct Simulation {
    scene: Scene,
    cfg: Config,
    water: Option<WaterPhase>,
    soil: Option<SoilPhase>,
    /// The scene's `[water]` as parameters: the water particles' (their
    /// bundle holds a copy) and the still water's under drained and undrained
    /// soil, which has no water particles.
    water_params: Option<WaterParams>,
    bodies: Vec<Body>,
    clock: Clock,
    losses: Losses,
    /// Neighbour lists and ghost layout of the last rebuild.
    nbr: NeighbourState,
    /// Elevation of the initial soil surface, as built [m].
    mudline_m: Option<f64>,
    timers: StageTimers,
    work: Work,
    pool: Arc<rayon::ThreadPool>,
    /// The state passed `check` (false after a restore): an injected bad value
    /// is then diagnosed where it is, before a step spreads it to neighbours.
    checked: bool,
}

impl Simulation {
    /// Advances one step of at most `dt_limit_s` (and at most the CFL step).
    pub fn step(&mut self, dt_limit_s: Option<f64>) -> Result<f64, StepError> {
        let pool = self.pool.clone();
        pool.install(|| self.step_inner(dt_limit_s))
    }

    fn step_inner(&mut self, dt_limit: Option<f64>) -> Result<f64, StepError> {
        self.check_step_limit()?;
        if !self.checked {
            self.check()?;
            self.checked = true;
        }
        self.forces();
        // the stable step comes before contact, whose penalty is scaled to it
        let dt_cfl = self.cfl_step()?;
        self.clock.dt_cfl_s = dt_cfl;
        let dt = dt_limit.map(|l| l.min(dt_cfl)).unwrap_or(dt_cfl);
        if !(dt > 0.0) || !dt.is_finite() {
            return Err(StepError::BadTimeStep { dt_s: dt, time_s: self.clock.time_s });
        }
        let tau = if self.clock.step == 0 { 0.5 * dt } else { 0.5 * (self.clock.dt_prev_s + dt) };
        self.contact(ContactStep { dt_contact: dt_cfl, tau });
        self.drive_bodies(dt, tau, dt_cfl);
        self.kick(tau);
        self.advance_fields(dt);
        self.drift(dt)?;
        for b in &mut self.bodies {
            b.drift(dt);
        }
        self.check_bodies_in_domain(self.clock.time_s + dt)?;
        self.clock.time_s += dt;
        self.clock.dt_prev_s = dt;
        self.clock.step += 1;
        if self.nbr.drift_m > 0.5 * self.cfg.skin_m {
            self.rebuild()?;
        }
        self.prepare()?;
        self.check()?;
        Ok(dt)
    }

    /// Body control (velocity table, load servo or Newton's law) over the
    /// step, and each body's impulse for the interval's mean force.
    fn drive_bodies(&mut self, dt: f64, tau: f64, dt_cfl: f64) {
        let t = self.clock.time_s;
        for b in &mut self.bodies {
            b.update_velocity(t, dt, tau, dt_cfl);
            let f = b.force_n();
            b.impulse_ns[0] += f[0] * dt;
            b.impulse_ns[1] += f[1] * dt;
            b.impulse_time_s += dt;
        }
    }

    /// Takes `n` CFL steps (the benchmark's loop), on the pool once for all of them.
    pub fn run_steps(&mut self, n: u64) -> Result<(), StepError> {
        let pool = self.pool.clone();
        pool.install(|| (0..n).try_for_each(|_| self.step_inner(None).map(|_| ())))
    }

    /// Advances exactly to `t_end_s` in CFL-limited steps; the last steps are
    /// evened out so none is much shorter than the others.
    /// Contact forces reported by probes are averaged over this interval.
    /// The steps run on the pool in one call: handing each step to it
    /// separately blocks the caller's thread and wakes a worker every step.
    pub fn advance_to(&mut self, t_end_s: f64) -> Result<(), StepError> {
        let pool = self.pool.clone();
        pool.install(|| self.advance_to_inner(t_end_s))
    }

    fn advance_to_inner(&mut self, t_end_s: f64) -> Result<(), StepError> {
        if self.clock.time_s < t_end_s {
            for b in &mut self.bodies {
                b.impulse_ns = [0.0, 0.0];
                b.impulse_time_s = 0.0;
            }
        }
        while self.clock.time_s < t_end_s {
            let remaining = t_end_s - self.clock.time_s;
            if remaining <= 1e-12 * t_end_s.abs().max(1.0) {
                self.clock.time_s = t_end_s;
                break;
            }
            let cfl = if self.clock.dt_cfl_s > 0.0 { self.clock.dt_cfl_s } else { remaining };
            let n = (remaining / cfl).ceil().max(1.0);
            let dt = if n <= 1.0 { remaining } else { remaining / n };
            let taken = self.step_inner(Some(dt))?;
            if n <= 1.0 && taken >= remaining * (1.0 - 1e-12) {
                self.clock.time_s = t_end_s;
            }
        }
        Ok(())
    }

    /// Sets how body `body` moves from now on (a master's velocity or load
    /// input, a test's change of schedule).
    pub fn set_body_motion(&mut self, body: usize, motion: Motion) {
        self.bodies[body].motion = motion;
    }

    /// A copy of the evolving state (for FMU get/set state).
    pub fn save_state(&self) -> SimState {
        SimState {
            water: self.water.as_ref().map(|w| w.state.clone()),
            soil: self.soil.as_ref().map(|s| s.state.clone()),
            bodies: self.bodies.clone(),
            time_s: self.clock.time_s,
            step: self.clock.step,
            dt_prev_s: self.clock.dt_prev_s,
            dt_cfl_s: self.clock.dt_cfl_s,
            pe_diffusion_pending_s: self.clock.pe_diffusion_pending_s,
            wall_crossings: self.losses.wall_crossings,
            left_domain: self.losses.left_domain,
            nbr: self.nbr.clone(),
        }
    }

    /// Restores a state saved from this simulation (same scene); the run then
    /// continues bit-identically.
    pub fn restore_state(&mut self, state: &SimState) -> Result<(), StepError> {
        // the same scene: the same particles, counting those that left the domain
        let left = &self.losses.left_domain;
        let ours = (
            self.water.as_ref().map(|w| w.state.len() as u64 + left[0].0),
            self.soil.as_ref().map(|s| s.state.len() as u64 + left[1].0),
            self.bodies.len(),
        );
        let theirs = (
            state.water.as_ref().map(|w| w.len() as u64 + state.left_domain[0].0),
            state.soil.as_ref().map(|s| s.len() as u64 + state.left_domain[1].0),
            state.bodies.len(),
        );
        if ours != theirs {
            return Err(StepError::DifferentScene);
        }
        if let (Some(w), Some(st)) = (&mut self.water, &state.water) {
            w.state.clone_from(st);
        }
        if let (Some(s), Some(st)) = (&mut self.soil, &state.soil) {
            s.state.clone_from(st);
        }
        self.bodies.clone_from(&state.bodies);
        self.clock = Clock {
            time_s: state.time_s,
            step: state.step,
            dt_prev_s: state.dt_prev_s,
            dt_cfl_s: state.dt_cfl_s,
            pe_diffusion_pending_s: state.pe_diffusion_pending_s,
        };
        self.losses = Losses { wall_crossings: state.wall_crossings, left_domain: state.left_domain };
        self.nbr.clone_from(&state.nbr);
        self.checked = false;
        self.load_layout();
        let pool = self.pool.clone();
        pool.install(|| self.prepare())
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

    /// Runs `f` on this simulation's thread pool.
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        self.pool.install(f)
    }

    /// Clears the stage timers (the benchmark times a window of steps).
    pub fn reset_timers(&mut self) {
        self.timers = StageTimers::default();
    }
}

/// Read access (probes, output, the FMU, tests): nothing outside the module
/// writes into a running simulation except through `set_body_motion`,
/// `restore_state` and `step`.
impl Simulation {
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    pub fn cfg(&self) -> &Config {
        &self.cfg
    }
    pub fn water(&self) -> Option<&Water> {
        self.water.as_ref().map(|w| &w.state)
    }
    pub fn soil(&self) -> Option<&Soil> {
        self.soil.as_ref().map(|s| &s.state)
    }
    /// The scene's water (particles or still water), if it has a `[water]` section.
    pub fn water_params(&self) -> Option<&WaterParams> {
        self.water_params.as_ref()
    }
    pub fn soil_params(&self) -> Option<&SoilParams> {
        self.soil.as_ref().map(|s| &s.params)
    }
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// Particles that left through an open edge: count and mass [kg] per phase (water, soil).
    pub fn left_domain(&self) -> [(u64, f64); 2] {
        self.losses.left_domain
    }
    /// Particles reflected back after crossing a wall.
    pub fn wall_crossings(&self) -> u64 {
        self.losses.wall_crossings
    }
    /// Elevation of the initial soil surface (the top of the soil regions as built) [m].
    pub fn mudline_m(&self) -> Option<f64> {
        self.mudline_m
    }
    pub fn timers(&self) -> &StageTimers {
        &self.timers
    }
    pub fn time_s(&self) -> f64 {
        self.clock.time_s
    }
    pub fn end_time_s(&self) -> f64 {
        self.scene.simulation.end_time_s
    }
    pub fn steps(&self) -> u64 {
        self.clock.step
    }
    pub fn water_count(&self) -> usize {
        self.water.as_ref().map_or(0, |w| w.state.len())
    }
    pub fn soil_count(&self) -> usize {
        self.soil.as_ref().map_or(0, |s| s.state.len())
    }
    pub fn particle_count(&self) -> usize {
        self.water_count() + self.soil_count()
    }
    /// Ghost particles of the last evaluation.
    pub fn ghost_count(&self) -> usize {
        self.water.as_ref().map_or(0, |w| w.ghost.pts.len()) + self.soil.as_ref().map_or(0, |s| s.ghost.pts.len())
    }
    /// CFL step of the last evaluation [s] (0 before the first step).
    pub fn stable_time_step_s(&self) -> f64 {
        self.clock.dt_cfl_s
    }
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }
    /// The last evaluation's packed points.
    pub fn water_points(&self) -> Option<&PointSet<WaterPoint>> {
        self.water.as_ref().map(|w| &w.pts)
    }
    pub fn soil_points(&self) -> Option<&PointSet<SoilPoint>> {
        self.soil.as_ref().map(|s| &s.pts)
    }
    /// Ghost particles of the last evaluation (walls and axis).
    pub fn water_ghosts(&self) -> Option<&PointSet<WaterPoint>> {
        self.water.as_ref().map(|w| &w.ghost)
    }
    pub fn soil_ghosts(&self) -> Option<&PointSet<SoilPoint>> {
        self.soil.as_ref().map(|s| &s.ghost)
    }
    /// Neighbour lists of the last rebuild (water–water, soil–soil, water→soil, soil→water).
    pub fn neighbour_lists(&self) -> &NeighbourState {
        &self.nbr
    }
    /// The last step's drag refinement: (iterations, largest velocity residual
    /// before and after [m/s]); zeros when the scene does not refine.
    pub fn drag_refine_stats(&self) -> (usize, f64, f64) {
        let d = &self.work.drag;
        (d.iterations, d.residual_start_m_s, d.residual_end_m_s)
    }
}
