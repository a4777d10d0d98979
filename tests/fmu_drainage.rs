//! The FMU's `drainage` parameter: its start value is the packaged scene's
//! model, a master can choose another model before initialisation, a bad
//! value is refused naming the allowed ones, and the choice travels with an
//! FMU state.

mod fmu_support;

use fmu_support::Fmu;
use mudline::fmi::machine::{Call, Status};

const SPACING: f64 = 1.0;

/// In initialisation mode (the first state fmi2GetString is allowed in).
fn in_init(mut f: Fmu) -> Fmu {
    assert_eq!(f.call(Call::SetupExperiment, |i| i.setup_experiment(None, 0.0, None)), Status::Ok);
    assert_eq!(f.set_real("spacing", SPACING), Status::Ok);
    assert_eq!(f.call(Call::EnterInitializationMode, |i| i.enter_initialization_mode()), Status::Ok);
    f
}

#[test]
fn the_start_value_is_the_scenes_model() {
    assert_eq!(in_init(Fmu::new("drainage_start_sand")).string("drainage"), "drained");
    assert_eq!(in_init(Fmu::of_scene("drainage_start_clay", "clay", "spudcan_clay.toml")).string("drainage"), "undrained");
}

/// The sand FMU run coupled fills the pores with water particles; run with
/// its own model written explicitly it builds the same particles as unset.
#[test]
fn a_master_chooses_the_model() {
    let mut as_shipped = Fmu::new("drainage_shipped");
    assert_eq!(as_shipped.init(SPACING), Status::Ok, "{:#?}", as_shipped.log);
    let n_drained = as_shipped.integer("particle_count");

    let mut written = Fmu::new("drainage_written");
    assert_eq!(written.set_string("drainage", "drained"), Status::Ok);
    assert_eq!(written.init(SPACING), Status::Ok, "{:#?}", written.log);
    assert_eq!(written.integer("particle_count"), n_drained);

    let mut coupled = Fmu::new("drainage_coupled");
    assert_eq!(coupled.set_string("drainage", "coupled"), Status::Ok);
    assert_eq!(coupled.init(SPACING), Status::Ok, "{:#?}", coupled.log);
    assert_eq!(coupled.string("drainage"), "coupled");
    let n_coupled = coupled.integer("particle_count");
    assert!(n_coupled > n_drained, "coupled {n_coupled} particles, drained {n_drained}");
    assert_eq!(coupled.set_real("velocity", 0.2), Status::Ok);
    assert_eq!(coupled.step(0.0, 0.5), Status::Ok, "{:#?}", coupled.log);
    assert!(coupled.outputs().iter().all(|x| x.is_finite()));

    // the clay FMU drained: no excess pore pressure anywhere
    let mut drained_clay = Fmu::of_scene("drainage_clay_drained", "clay", "spudcan_clay.toml");
    assert_eq!(drained_clay.set_string("drainage", "drained"), Status::Ok);
    assert_eq!(drained_clay.init(SPACING), Status::Ok, "{:#?}", drained_clay.log);
    assert_eq!(drained_clay.set_real("velocity", 0.5), Status::Ok);
    assert_eq!(drained_clay.step(0.0, 0.5), Status::Ok, "{:#?}", drained_clay.log);
    assert_eq!(drained_clay.real("excess_pore_pressure_base"), 0.0);
    assert_eq!(drained_clay.real("max_excess_pore_pressure"), 0.0);
}

#[test]
fn a_bad_model_is_refused_naming_the_allowed_ones() {
    let mut f = Fmu::new("drainage_bad");
    assert_eq!(f.set_string("drainage", "wet"), Status::Error);
    assert!(f.logged("`drainage` = \"wet\": must be one of coupled, drained, undrained"), "{:#?}", f.log);
}

#[test]
fn the_model_travels_with_a_state() {
    let mut f = Fmu::new("drainage_state");
    assert_eq!(f.set_string("drainage", "undrained"), Status::Ok);
    assert_eq!(f.init(SPACING), Status::Ok, "{:#?}", f.log);
    let st = f.inst.get_fmu_state();
    let bytes = f.inst.serialize_fmu_state(&st).expect("serialized");
    let mut g = Fmu::new("drainage_state_copy");
    assert_eq!(g.init(SPACING), Status::Ok, "{:#?}", g.log);
    assert_eq!(g.string("drainage"), "drained");
    let st = g.inst.deserialize_fmu_state(&bytes).expect("the state reads back");
    assert_eq!(g.call(Call::SetFmuState, |i| i.set_fmu_state(&st)), Status::Ok, "{:#?}", g.log);
    assert_eq!(g.string("drainage"), "undrained");
}
