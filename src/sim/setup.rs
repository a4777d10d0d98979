//! Building a simulation from a scene.

use super::config::{soil_params, water_params, Config};
use super::phases::{SoilPhase, WaterPhase};
use super::state::{Clock, Losses, NeighbourState};
use super::{Simulation, StageTimers, StepError, Work};
use crate::physics::points::PointSet;
use crate::scene::{Scene, SceneError};
use crate::structures::bodies_of;
use std::path::Path;
use std::sync::Arc;

impl Simulation {
    /// Reads a scene file and builds the simulation.
    pub fn from_file(path: &Path) -> Result<Self, SceneError> {
        let scene = Scene::from_file(path)?;
        Self::new(scene).map_err(|e| e.in_file(path))
    }

    /// Builds a simulation (validating the scene first): the phases the scene
    /// declares, its bodies, and the water initialised at rest.
    pub fn new(scene: Scene) -> Result<Self, SceneError> {
        scene.validate()?;
        let water_params = water_params(&scene);
        let soil_params = soil_params(&scene);
        let cfg = Config::new(&scene, water_params.as_ref());
        let s = &scene.simulation;
        let threads = s.threads.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("mudline-{i}"))
            .build()
            .map_err(|e| SceneError::new("simulation.threads", format!("cannot start the thread pool: {e}")))?;

        let init = crate::scene::build_particles(&scene)?;
        let water = init.water.map(|state| WaterPhase {
            state,
            params: water_params.expect("water particles come from a [water] section"),
            pts: PointSet::empty(&cfg.grid),
            ghost: PointSet::empty(&cfg.grid),
        });
        let soil = init.soil.map(|state| SoilPhase {
            state,
            params: soil_params.expect("soil particles come from a [soil] section"),
            pts: PointSet::empty(&cfg.grid),
            ghost: PointSet::empty(&cfg.grid),
        });
        let mut sim = Simulation {
            bodies: bodies_of(&scene),
            scene,
            cfg,
            water,
            soil,
            water_params,
            clock: Clock::default(),
            losses: Losses::default(),
            nbr: NeighbourState::default(),
            // the top of the soil as built (the lattice is fitted to the regions)
            mudline_m: init.report.mudline_m,
            timers: StageTimers::default(),
            work: Work::default(),
            pool: Arc::new(pool),
            checked: false,
        };
        sim.initialise_water().map_err(|e| SceneError::new("scene", e.to_string()))?;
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
            if let (Some(w), Some(ws)) = (&mut self.water, &self.scene.water) {
                // the builder's mass is ρ0 × site area × ring
                let inv_rho0 = 1.0 / ws.density_kg_m3;
                let w = &mut w.state;
                for k in 0..w.len() {
                    w.rho[k] *= w.porosity[k];
                    w.mass[k] *= w.rho[k] * inv_rho0;
                }
            }
            self.prepare()?;
            Ok(())
        })
    }
}
