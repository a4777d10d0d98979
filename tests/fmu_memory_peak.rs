//! The per-particle figure of the FMU's memory estimate
//! (`mudline::fmi::memory::BYTES_PER_PARTICLE`) stays above what a
//! simulation takes, and the particle bound above what the builder fills.
//! Alone in its test binary: the resident-set peak it reads is the process's.

use mudline::fmi::memory::{particle_bound, BYTES_PER_PARTICLE};
use mudline::{Scene, Simulation};

fn scene(name: &str, spacing: f64) -> Scene {
    let mut s = Scene::from_file(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes").join(name)).unwrap();
    s.simulation.spacing_m = spacing;
    s
}

fn status_bytes(key: &str) -> f64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap();
    let line = s.lines().find(|l| l.starts_with(key)).unwrap();
    line.split_whitespace().nth(1).unwrap().parse::<f64>().unwrap() * 1024.0
}

/// The estimate bounds the particles from above, and a simulation's peak
/// resident memory per particle (building it and 20 steps) is below
/// BYTES_PER_PARTICLE.
#[test]
fn the_estimate_bounds_what_a_simulation_takes() {
    // the coupled clay: both phases, the most memory per particle
    let mut s = scene("spudcan_clay.toml", 0.25);
    s.set_drainage(mudline::scene::Drainage::Coupled).unwrap();
    let before = status_bytes("VmRSS:");
    // first, before the other builds raise the peak
    let mut sim = Simulation::new(s).unwrap();
    for _ in 0..20 {
        sim.step(None).unwrap();
    }
    let n = sim.particle_count() as f64;
    let per = (status_bytes("VmHWM:") - before) / n;
    eprintln!("coupled clay at 0.25 m: {n} particles, peak resident growth {per:.0} B per particle, bytes_per_particle {:.0}", sim.bytes_per_particle());
    assert!(n > 10_000.0);
    assert!(per < BYTES_PER_PARTICLE, "{per} B per particle measured, BYTES_PER_PARTICLE = {BYTES_PER_PARTICLE}");
    assert!(sim.bytes_per_particle() < BYTES_PER_PARTICLE);
    for (name, dd) in [("spudcan_sand.toml", 0.5), ("spudcan_sand.toml", 0.25), ("spudcan_clay.toml", 1.0), ("spudcan_clay.toml", 0.5)] {
        let s = scene(name, dd);
        let bound = particle_bound(&s);
        let n = Simulation::new(s).unwrap().particle_count() as f64;
        assert!(bound >= n && bound < 1.5 * n, "{name} at {dd} m: bound {bound}, built {n}");
    }
}

