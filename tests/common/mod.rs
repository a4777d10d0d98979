//! Helpers shared by the solver's integration tests (each test file includes
//! this module with `mod common;`; not every file uses every helper).
#![allow(dead_code)]

use mudline::output::Series;
use mudline::{Scene, Simulation};
use std::path::{Path, PathBuf};

/// `examples/scenes/<name>`.
pub fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes").join(name)
}

/// A scene of `examples/scenes`, parsed and validated.
pub fn scene(name: &str) -> Scene {
    Scene::from_file(&scene_path(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Deterministic pseudo-random numbers in [0, 1) (64-bit LCG, top 53 bits).
pub struct Lcg(pub u64);

impl Lcg {
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [−a, a).
    pub fn sym(&mut self, a: f64) -> f64 {
        a * (2.0 * self.next() - 1.0)
    }
}

/// Advances `sim` to `t_end_s`, sampling every probe every `interval_s` (and at
/// t = 0 and at the end) into a [`Series`], as `mudline run` would write it.
pub fn run_series(sim: &mut Simulation, t_end_s: f64, interval_s: f64) -> Series {
    let mut s = Series::new(mudline::probes::headers(sim));
    s.push(sim.time_s(), &mudline::probes::values(sim));
    let mut k = 1u64;
    while sim.time_s() < t_end_s - 1e-12 {
        let next = (k as f64 * interval_s).min(t_end_s);
        sim.advance_to(next).unwrap_or_else(|e| panic!("run stopped: {e}"));
        s.push(sim.time_s(), &mudline::probes::values(sim));
        k += 1;
    }
    s
}

/// Runs `steps` solver steps, sampling the probes every `every` steps.
pub fn run_steps(sim: &mut Simulation, steps: u64, every: u64) -> Series {
    let mut s = Series::new(mudline::probes::headers(sim));
    s.push(sim.time_s(), &mudline::probes::values(sim));
    for k in 1..=steps {
        sim.step(None).unwrap_or_else(|e| panic!("step {k}: {e}"));
        if k % every == 0 || k == steps {
            s.push(sim.time_s(), &mudline::probes::values(sim));
        }
    }
    s
}

/// The `evaluate` function of a registered verification case.
pub fn evaluate(case: &str, scene: &Scene, series: &Series) -> mudline::verify::Evaluation {
    let c = mudline::verify::cases::registry()
        .into_iter()
        .find(|c| c.name == case)
        .unwrap_or_else(|| panic!("no verification case `{case}`"));
    (c.evaluate)(scene, series).unwrap_or_else(|e| panic!("{case}: evaluation failed: {e}"))
}
