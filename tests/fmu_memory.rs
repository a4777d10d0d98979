//! Issue 22, item 6: a simulation too large for the memory the process can
//! get is refused with fmi2Error (naming `spacing`, the estimate and the
//! limit) before anything is allocated, instead of the allocation failure
//! aborting the master's process. (fmu_memory_peak.rs checks the
//! per-particle figure against what a simulation really takes.)

mod fmu_support;

use fmu_support::Fmu;
use mudline::fmi::machine::{State, Status};
use mudline::fmi::memory::check_fits_in;
use mudline::Scene;

fn scene(name: &str, spacing: f64) -> Scene {
    let mut s = Scene::from_file(&fmu_support::root().join("examples/scenes").join(name)).unwrap();
    s.simulation.spacing_m = spacing;
    s
}

#[test]
fn the_refusal_names_spacing_the_estimate_and_the_limit() {
    let s = scene("spudcan_sand.toml", 0.003);
    let e = check_fits_in(&s, 3.0e9, "a 3 GB test limit").unwrap_err();
    // 12 m x 7 m of drained soil at 3 mm: 9.34e6 sites
    assert!(e.starts_with("spacing (scene key simulation.spacing_m) = 0.003 m: the simulation would need about 19."), "{e}");
    assert!(e.contains("more than the 3.00 GB this process can still allocate (a 3 GB test limit)"), "{e}");
    assert!(e.contains("a spacing of at least 0.0"), "{e}");
    let fits: f64 = e.rsplit("at least ").next().unwrap().split(' ').next().unwrap().parse().unwrap();
    assert!(check_fits_in(&scene("spudcan_sand.toml", fits), 3.0e9, "x").is_ok());
    assert!(check_fits_in(&scene("spudcan_sand.toml", 0.25), 3.0e9, "x").is_ok());
}

/// fmi2ExitInitializationMode with a spacing too fine for the memory returns
/// fmi2Error with the estimate in the log. In a child process under
/// `ulimit -v 3000000` (`the_host_survives_under_a_3_gb_address_space_limit`,
/// MUDLINE_MEMORY_CHILD set) the spacing is issue 22's 0.003 m (19 GB) and the
/// child prints a marker; run as it is, 0.001 m (418 GB), too fine for any
/// machine this runs on (and still within the scene check's 2e8 lattice sites).
#[test]
fn a_too_fine_spacing_is_an_error_not_an_abort() {
    let child = std::env::var_os("MUDLINE_MEMORY_CHILD").is_some();
    let dd = if child { 0.003 } else { 0.001 };
    let mut f = Fmu::new("memory");
    assert_eq!(f.init(dd), Status::Error);
    assert_eq!(f.inst.state(), State::Error);
    assert!(f.logged(&format!("spacing (scene key simulation.spacing_m) = {dd} m: the simulation would need about")), "{:#?}", f.log);
    assert!(f.logged("this process can still allocate"), "{:#?}", f.log);
    if child {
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
