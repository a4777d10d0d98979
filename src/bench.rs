//! `mudline bench`: throughput of the step loop on a scene, variants side by
//! side in one run (the speed bar of the developers' guide is the 2-D water
//! dam break at ~13k particles, h = 1.2 Δd).
//!
//! A benchmark, not a test: it prints particle-steps per second, bytes per
//! particle (every array the run holds, neighbour lists included) and wall
//! time, and the share of each stage.

use crate::{Scene, Simulation};
use std::path::Path;
use std::time::Instant;

/// One measured variant.
#[derive(Clone, Debug)]
pub struct BenchRow {
    pub variant: String,
    pub particles: usize,
    pub steps: u64,
    pub wall_s: f64,
    pub particle_steps_per_s: f64,
    pub bytes_per_particle: f64,
    /// (stage, share of the timed stage total).
    pub stages: Vec<(&'static str, f64)>,
}

/// What to run: the scene at `spacing_m`, `warmup` untimed steps then
/// `steps` timed ones, once per thread count.
pub struct BenchOptions<'a> {
    pub scene: &'a Path,
    pub spacing_m: Option<f64>,
    pub warmup: u64,
    pub steps: u64,
    pub threads: &'a [usize],
}

pub fn run(opts: &BenchOptions, mut log: impl FnMut(&str)) -> Result<Vec<BenchRow>, String> {
    let mut scene = Scene::from_file(opts.scene).map_err(|e| e.to_string())?;
    if let Some(dd) = opts.spacing_m {
        scene.simulation.spacing_m = dd;
    }
    scene.simulation.end_time_s = f64::MAX;
    scene.simulation.max_steps = None;
    let mut rows = Vec::new();
    for &threads in opts.threads {
        let mut sc = scene.clone();
        sc.simulation.threads = Some(threads);
        let mut sim = Simulation::new(sc).map_err(|e| e.to_string())?;
        let variant = format!("{threads} thread{}", if threads == 1 { "" } else { "s" });
        log(&format!("{variant}: {} particles, {} warm-up + {} timed steps", sim.particle_count(), opts.warmup, opts.steps));
        sim.run_steps(opts.warmup).map_err(|e| e.to_string())?;
        sim.reset_timers();
        let t0 = Instant::now();
        sim.run_steps(opts.steps).map_err(|e| e.to_string())?;
        let wall_s = t0.elapsed().as_secs_f64();
        let t = sim.timers();
        let total = t.total_s().max(1e-12);
        let stages = vec![
            ("sort+lists", t.sort_s / total),
            ("prepare", t.prepare_s / total),
            ("forces", t.forces_s / total),
            ("contact", t.contact_s / total),
            ("drag", t.drag_s / total),
            ("strain", t.strain_s / total),
            ("integrate", t.integrate_s / total),
        ];
        let particles = sim.particle_count();
        rows.push(BenchRow {
            variant,
            particles,
            steps: opts.steps,
            wall_s,
            particle_steps_per_s: particles as f64 * opts.steps as f64 / wall_s,
            bytes_per_particle: sim.bytes_per_particle(),
            stages,
        });
    }
    Ok(rows)
}

/// The rows as a fixed-width table.
pub fn table(rows: &[BenchRow]) -> String {
    let mut s = String::from("variant      particles  steps   wall [s]  particle-steps/s  bytes/particle  stage shares\n");
    for r in rows {
        let shares: Vec<String> = r.stages.iter().filter(|(_, f)| *f > 0.0).map(|(n, f)| format!("{n} {:.0}%", 100.0 * f)).collect();
        s += &format!(
            "{:<12} {:>9} {:>6} {:>10.3} {:>17.3e} {:>15.0}  {}\n",
            r.variant,
            r.particles,
            r.steps,
            r.wall_s,
            r.particle_steps_per_s,
            r.bytes_per_particle,
            shares.join(", ")
        );
    }
    s
}
