//! Issue 22, item 6: a simulation too large for the memory the process can
//! get is refused with fmi2Error (naming `spacing`, the estimate and the
//! limit) before anything is allocated, instead of the allocation failure
//! aborting the master's process. And the per-particle figure the estimate
//! uses stays above what a simulation really takes.

mod fmu_support;

use fmu_support::Fmu;
use mudline::fmi::machine::{State, Status};
use mudline::fmi::memory::{check_fits_in, particle_bound, BYTES_PER_PARTICLE};
use mudline::{Scene, Simulation};

fn scene(name: &str, spacing: f64) -> Scene {
    let mut s = Scene::from_file(&fmu_support::root().join("examples/scenes").join(name)).unwrap();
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
    let s = scene("spudcan_clay.toml", 0.25);
    let before = status_bytes("VmRSS:");
    // first, before the other builds raise the peak
    let mut sim = Simulation::new(s).unwrap();
    for _ in 0..20 {
        sim.step(None).unwrap();
    }
    let n = sim.particle_count() as f64;
    let per = (status_bytes("VmHWM:") - before) / n;
    eprintln!("clay at 0.25 m: {n} particles, peak resident growth {per:.0} B per particle, bytes_per_particle {:.0}", sim.bytes_per_particle());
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

#[test]
fn the_refusal_names_spacing_the_estimate_and_the_limit() {
    let s = scene("spudcan_sand.toml", 0.003);
    let e = check_fits_in(&s, 3.0e9, "a 3 GB test limit").unwrap_err();
    // 12 m x 10 m of water and 12 m x 7 m of soil at 3 mm: 2.27e7 sites
    assert!(e.starts_with("spacing (scene key simulation.spacing_m) = 0.003 m: the simulation would need about 46."), "{e}");
    assert!(e.contains("more than the 3.00 GB this process can still allocate (a 3 GB test limit)"), "{e}");
    assert!(e.contains("a spacing of at least 0.0"), "{e}");
    let fits: f64 = e.rsplit("at least ").next().unwrap().split(' ').next().unwrap().parse().unwrap();
    assert!(check_fits_in(&scene("spudcan_sand.toml", fits), 3.0e9, "x").is_ok());
    assert!(check_fits_in(&scene("spudcan_sand.toml", 0.25), 3.0e9, "x").is_ok());
}

/// fmi2ExitInitializationMode with spacing = 0.003 m returns fmi2Error with
/// the estimate in the log. Run as it is, and by
/// `the_host_survives_under_a_3_gb_address_space_limit` in a child process
/// under `ulimit -v` (MUDLINE_MEMORY_CHILD set), which prints a marker.
#[test]
fn a_too_fine_spacing_is_an_error_not_an_abort() {
    let mut f = Fmu::new("memory");
    assert_eq!(f.init(0.003), Status::Error);
    assert_eq!(f.inst.state(), State::Error);
    assert!(f.logged("spacing (scene key simulation.spacing_m) = 0.003 m: the simulation would need about"), "{:#?}", f.log);
    assert!(f.logged("this process can still allocate"), "{:#?}", f.log);
    if std::env::var_os("MUDLINE_MEMORY_CHILD").is_some() {
        println!("MEMORY-CHILD-REFUSED: {}", f.log.last().unwrap());
    }
}

#[test]
fn the_host_survives_under_a_3_gb_address_space_limit() {
    let exe = std::env::current_exe().unwrap();
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 3000000 && exec \"$0\" --exact a_too_fine_spacing_is_an_error_not_an_abort --nocapture --test-threads 1")
        .arg(&exe)
        .env("MUDLINE_MEMORY_CHILD", "1")
        .output()
        .expect("sh");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "the child died ({}):\n{stdout}\n{stderr}", out.status);
    assert!(stdout.contains("MEMORY-CHILD-REFUSED: "), "{stdout}\n{stderr}");
    assert!(stdout.contains("the address-space limit (ulimit -v)"), "the limit that applies is the child's ulimit: {stdout}");
}
