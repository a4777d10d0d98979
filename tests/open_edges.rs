//! Particles that pass an open edge leave the domain: they are removed and
//! counted (count and mass per phase), the run goes on, and an FMU state
//! taken after they left restores exactly (issue 22, item 9).
//!
//! The case: the sand scene's coupled mixture at Δd 1.0 m, the spudcan pulled
//! up from the mudline at 0.2 m/s for 24 s; the water it lifts reaches the open
//! top (z 12 m) between 19 and 20 s; the spudcan itself leaves at 25 s.

mod common;
mod fmu_support;

use fmu_support::Fmu;
use mudline::fmi::machine::{Call, Status};
use mudline::scene::{Drainage, MotionSection};
use mudline::Simulation;

fn pulled_up() -> mudline::Scene {
    let mut scene = common::scene("spudcan_sand.toml");
    scene.set_drainage(Drainage::Coupled).unwrap();
    scene.simulation.spacing_m = 1.0;
    scene.output.snapshot_interval_s = 0.0;
    scene.bodies[0].motion = MotionSection::Velocity { table: vec![[0.0, 0.0, 0.2]] };
    scene
}

fn water_mass(sim: &Simulation) -> f64 {
    sim.water().map_or(0.0, |w| w.mass.iter().sum())
}

#[test]
fn water_leaving_the_open_top_is_removed_and_counted() {
    let mut sim = Simulation::new(pulled_up()).unwrap();
    let (n0, m0) = (sim.water().unwrap().len(), water_mass(&sim));
    sim.advance_to(24.0).unwrap_or_else(|e| panic!("the pull-out stopped: {e}"));
    let w = sim.water().unwrap();
    let (gone, gone_mass) = sim.left_domain()[0];
    eprintln!("{gone} of {n0} water particles left through the open top ({gone_mass:.1} kg)");
    assert!(gone > 0, "no water reached the open top");
    assert_eq!(w.len() as u64 + gone, n0 as u64);
    assert!((water_mass(&sim) + gone_mass - m0).abs() <= 1e-12 * m0, "water mass {} + {gone_mass} kg against {m0} kg", water_mass(&sim));
    assert_eq!(sim.left_domain()[1].0, 0, "no soil left");
    assert!(w.z.iter().all(|&z| z <= sim.scene().domain.z_max_m));
    for q in [mudline::scene::SpudcanQuantity::PorePressureBase, mudline::scene::SpudcanQuantity::ResistanceForce] {
        assert!(mudline::probes::spudcan(&sim, 0, q).is_finite(), "{q:?}");
    }
}

/// Through the FMU: a state taken after particles left, restored later into
/// the same instance, continues with the same outputs bit for bit.
#[test]
fn a_state_after_particles_left_restores_exactly() {
    let mut f = Fmu::new("open_edges");
    assert_eq!(f.set_string("drainage", "coupled"), Status::Ok);
    assert_eq!(f.set_real("velocity", -0.2), Status::Ok);
    assert_eq!(f.init(1.0), Status::Ok, "{:#?}", f.log);
    let events = [Some(mudline::fmi::variables::LogCategory::Events.name())];
    assert_eq!(f.call(Call::SetDebugLogging, |i| i.set_debug_logging(true, &events)), Status::Ok);
    let n0 = f.integer("particle_count");
    let mut t = 0.0;
    while t < 21.0 - 1e-9 {
        assert_eq!(f.step(t, 1.0), Status::Ok, "{:#?}", f.log);
        t += 1.0;
    }
    let n = f.integer("particle_count");
    assert!(n < n0, "no particle left by t = 21 s ({n} of {n0})");
    assert_eq!(f.integer("particles_left_domain"), n0 - n);
    assert!(f.logged("left the domain through an open edge and were removed"), "{:#?}", f.log);
    let st = f.inst.get_fmu_state();
    let then = f.outputs();
    for k in 0..2 {
        assert_eq!(f.step(21.0 + k as f64, 1.0), Status::Ok, "{:#?}", f.log);
    }
    let later = f.outputs();
    assert_eq!(f.call(Call::SetFmuState, |i| i.set_fmu_state(&st)), Status::Ok, "{:#?}", f.log);
    assert_eq!(f.integer("particle_count"), n);
    assert_eq!(f.outputs(), then);
    for k in 0..2 {
        assert_eq!(f.step(21.0 + k as f64, 1.0), Status::Ok, "{:#?}", f.log);
    }
    assert_eq!(f.outputs(), later);
}

/// A body pulled out through the top stops the run with that diagnosis (it
/// used to go on with zero forces, the spudcan far above the domain).
#[test]
fn a_body_leaving_the_domain_stops_the_run_saying_so() {
    let mut scene = common::scene("spudcan_sand.toml");
    scene.simulation.spacing_m = 1.0;
    scene.output.snapshot_interval_s = 0.0;
    scene.bodies[0].motion = MotionSection::Velocity { table: vec![[0.0, 0.0, 1.0]] };
    let mut sim = Simulation::new(scene).unwrap();
    let e = sim.advance_to(15.0).expect_err("the spudcan leaves at about 5 s");
    eprintln!("{e}");
    assert!(e.to_string().contains("body `spudcan` left the domain through the top"), "{e}");
    assert!(sim.time_s() > 4.0 && sim.time_s() < 6.0, "stopped at t = {} s", sim.time_s());
}
