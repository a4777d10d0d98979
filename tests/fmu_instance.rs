//! The FMU's safe layer (`mudline::fmi::instance::Instance`) without the C ABI:
//! parameters, call order, time checks, FMU state. The same behaviour through
//! the exported C functions is tested in fmu_master.rs and tests/python.

use mudline::fmi::instance::{Instance, InstantiateArgs};
use mudline::fmi::machine::{Call, State, Status};
use mudline::fmi::model_description::guid;
use mudline::fmi::variables::{by_name, outputs};
use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A resources folder holding only sand.toml (a copy of the packaged scene).
fn resources(tag: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fmu_instance_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(root().join("examples/scenes/spudcan_sand.toml"), dir.join("sand.toml")).unwrap();
    dir
}

fn uri(p: &Path) -> String {
    // a space-free path in these tests; the percent-decoding is tested in src/fmi/uri.rs
    format!("file://{}", p.display())
}

fn vr(name: &str) -> u32 {
    by_name(name).unwrap_or_else(|| panic!("no variable {name}")).vr
}

struct Fmu {
    inst: Instance,
    log: Vec<String>,
}

impl Fmu {
    fn new(tag: &str) -> Fmu {
        let res = uri(&resources(tag));
        let g = guid();
        let inst = Instance::instantiate(&InstantiateArgs {
            instance_name: Some("test"),
            co_simulation: true,
            guid: Some(&g),
            resource_location: Some(&res),
            logging_on: false,
        })
        .expect("instantiate");
        let mut f = Fmu { inst, log: Vec::new() };
        f.drain();
        f
    }

    fn drain(&mut self) {
        for m in self.inst.take_messages() {
            self.log.push(format!("[{}] {}", m.status.name(), m.text));
        }
    }

    fn call(&mut self, c: Call, f: impl FnOnce(&mut Instance) -> Status) -> Status {
        let s = self.inst.call(c, String::new, f);
        self.drain();
        s
    }

    fn set_real(&mut self, name: &str, x: f64) -> Status {
        let v = vr(name);
        self.call(Call::SetReal, |i| i.set_real(&[v], &[x]))
    }

    fn real(&mut self, name: &str) -> f64 {
        let v = vr(name);
        let mut out = [f64::NAN];
        assert_eq!(self.call(Call::GetReal, |i| i.get_real(&[v], &mut out)), Status::Ok, "{:?}", self.log);
        out[0]
    }

    fn outputs(&mut self) -> Vec<f64> {
        let vrs: Vec<u32> = outputs().filter(|v| v.ty == mudline::fmi::variables::Type::Real).map(|v| v.vr).collect();
        let mut out = vec![f64::NAN; vrs.len()];
        assert_eq!(self.call(Call::GetReal, |i| i.get_real(&vrs, &mut out)), Status::Ok, "{:?}", self.log);
        out
    }

    /// setup, coarse spacing, initialisation.
    fn init(&mut self, spacing: f64) -> Status {
        assert_eq!(self.call(Call::SetupExperiment, |i| i.setup_experiment(None, 0.0, None)), Status::Ok);
        assert_eq!(self.set_real("spacing", spacing), Status::Ok);
        assert_eq!(self.call(Call::EnterInitializationMode, |i| i.enter_initialization_mode()), Status::Ok);
        self.call(Call::ExitInitializationMode, |i| i.exit_initialization_mode())
    }

    fn step(&mut self, t: f64, h: f64) -> Status {
        self.call(Call::DoStep, |i| i.do_step(t, h))
    }

    fn logged(&self, needle: &str) -> bool {
        self.log.iter().any(|l| l.contains(needle))
    }
}

#[test]
fn start_values_come_from_the_scene() {
    let scene = mudline::Scene::from_file(&root().join("examples/scenes/spudcan_sand.toml")).unwrap();
    let soil = scene.soil.as_ref().unwrap();
    let body = &scene.bodies[scene.body_index("spudcan").unwrap()];
    let diameter = match body.shape {
        mudline::scene::ShapeSection::Spudcan { diameter_m, .. } => diameter_m,
        _ => panic!("spudcan shape"),
    };
    let velocity = match &body.motion {
        mudline::scene::MotionSection::Velocity { table } => -table[0][2],
        _ => panic!("the sand scene is velocity-driven"),
    };
    let mut f = Fmu::new("start");
    assert_eq!(f.call(Call::EnterInitializationMode, |i| i.enter_initialization_mode()), Status::Ok);
    assert_eq!(f.real("spacing"), scene.simulation.spacing_m);
    assert_eq!(f.real("friction_angle"), soil.friction_angle_deg);
    assert_eq!(f.real("youngs_modulus"), soil.youngs_modulus_pa);
    assert_eq!(f.real("diameter"), diameter);
    assert_eq!(f.real("velocity"), velocity);
    assert_eq!(f.real("interface_friction"), body.soil_friction);
    // the damping is a calculated parameter: the ratio (start 1, critical) times
    // 2 sqrt(E D m), following the parameters it depends on
    let e = soil.youngs_modulus_pa;
    assert_eq!(f.real("spudcan_damping_ratio"), 1.0);
    assert_eq!(f.real("spudcan_damping"), 2.0 * (e * diameter * 1.0e5).sqrt());
    assert_eq!(f.set_real("spudcan_mass", 4.0e5), Status::Ok);
    assert_eq!(f.real("spudcan_damping"), 2.0 * (e * diameter * 4.0e5).sqrt());
    assert_eq!(f.set_real("spudcan_damping_ratio", 0.5), Status::Ok);
    assert_eq!(f.real("spudcan_damping"), 0.5 * 2.0 * (e * diameter * 4.0e5).sqrt());
    assert_eq!(f.set_real("spudcan_damping", 1.0e6), Status::Error);
    assert!(f.logged("`spudcan_damping` is a calculated parameter (computed from the parameters) and cannot be set; set spudcan_damping_ratio"), "{:#?}", f.log);
}

#[test]
fn negative_spacing_is_an_error_naming_the_variable_and_range() {
    let mut f = Fmu::new("spacing");
    assert_eq!(f.init(-0.4), Status::Error);
    assert_eq!(f.inst.state(), State::Error);
    assert!(f.logged("spacing (scene key simulation.spacing_m) = -0.4: must be > 0"), "{:#?}", f.log);
}

#[test]
fn out_of_range_soil_parameters_name_variable_and_range() {
    for (name, value, want) in [
        ("friction_angle", 95.0, "friction_angle (scene key soil.friction_angle_deg) = 95: must be in [0, 90)"),
        ("dilatancy_angle", 40.0, "dilatancy_angle (scene key soil.dilatancy_angle_deg) = 40"),
        ("porosity", 1.5, "porosity (scene key soil.porosity) = 1.5: must be in (0, 1)"),
        ("diameter", 30.0, "diameter (scene key bodies[0].shape.diameter_m) = 30: D/2 must not exceed"),
        ("spudcan_mass", -1.0, "spudcan_mass (scene key bodies[0].motion.mass_kg) = -1: must be > 0"),
        ("spudcan_damping_ratio", -1.0, "spudcan_damping_ratio (scene key bodies[0].motion.damping_n_s_m) = -1: must be ≥ 0"),
    ] {
        let mut f = Fmu::new("range");
        assert_eq!(f.set_real(name, value), Status::Ok);
        assert_eq!(f.init(0.4), Status::Error, "{name}");
        assert!(f.logged(want), "{name}: want {want:?} in {:#?}", f.log);
    }
}

#[test]
fn wrong_call_order_is_an_error_and_reset_recovers() {
    let mut f = Fmu::new("order");
    assert_eq!(f.step(0.0, 0.01), Status::Error);
    assert!(f.logged("fmi2DoStep: illegal call sequence: the instance is in state instantiated"), "{:#?}", f.log);
    assert_eq!(f.inst.state(), State::Error);
    // in error, only getters, state functions, reset and free are allowed
    assert_eq!(f.call(Call::EnterInitializationMode, |i| i.enter_initialization_mode()), Status::Error);
    assert_eq!(f.call(Call::Reset, |i| i.reset()), Status::Ok);
    assert_eq!(f.inst.state(), State::Instantiated);
    assert_eq!(f.init(0.4), Status::Ok, "{:#?}", f.log);
}

#[test]
fn fixed_parameters_cannot_change_after_initialisation() {
    let mut f = Fmu::new("fixed");
    assert_eq!(f.init(0.4), Status::Ok, "{:#?}", f.log);
    assert_eq!(f.set_real("friction_angle", 30.0), Status::Error);
    assert!(f.logged("`friction_angle` is a fixed parameter"), "{:#?}", f.log);
    assert!(f.logged("it stays 31.5, 30 was asked"), "{:#?}", f.log);
}

/// Issue 22, item 8: a master that writes its parameters again after
/// initialisation (the values they have) gets fmi2Warning, not the error
/// state; a changed value is still fmi2Error, and a state taken before
/// brings the instance back.
#[test]
fn a_fixed_parameter_set_again_to_its_value_is_a_warning() {
    let mut f = Fmu::new("fixed_same");
    assert_eq!(f.init(0.4), Status::Ok, "{:#?}", f.log);
    assert_eq!(f.step(0.0, 0.02), Status::Ok, "{:#?}", f.log);
    assert_eq!(f.set_real("friction_angle", 31.5), Status::Warning, "{:#?}", f.log);
    assert!(f.logged("`friction_angle` is a fixed parameter, set after initialisation to the value it has (31.5); nothing changes"), "{:#?}", f.log);
    assert_eq!(f.set_real("spacing", 0.4), Status::Warning, "{:#?}", f.log);
    let r = f.real("spudcan_damping_ratio");
    assert_eq!(f.set_real("spudcan_damping_ratio", r), Status::Warning, "{:#?}", f.log);
    let lc = vr("load_control");
    assert_eq!(f.call(Call::SetBoolean, |i| i.set_boolean(&[lc], &[false])), Status::Warning, "{:#?}", f.log);
    assert_eq!(f.inst.state(), State::StepComplete);
    let saved = f.inst.get_fmu_state();
    assert_eq!(f.step(0.02, 0.02), Status::Ok, "{:#?}", f.log);
    // a changed value: fmi2Error (FMI 2.0 §2.1.3: the instance is then in the error state) ...
    assert_eq!(f.set_real("friction_angle", 30.0), Status::Error);
    assert_eq!(f.inst.state(), State::Error);
    assert_eq!(f.real("friction_angle"), 31.5, "the value stays");
    // ... from which a state taken before recovers it
    assert_eq!(f.call(Call::SetFmuState, |i| i.set_fmu_state(&saved)), Status::Ok, "{:#?}", f.log);
    assert_eq!(f.step(0.02, 0.02), Status::Ok, "{:#?}", f.log);
}

#[test]
fn communication_point_and_step_size_are_checked() {
    let mut f = Fmu::new("time");
    assert_eq!(f.init(0.4), Status::Ok, "{:#?}", f.log);
    assert_eq!(f.step(0.5, 0.01), Status::Error);
    assert!(f.logged("currentCommunicationPoint = 0.5 s does not match the FMU's time 0 s"), "{:#?}", f.log);

    let mut f = Fmu::new("time2");
    assert_eq!(f.init(0.4), Status::Ok);
    assert_eq!(f.step(0.0, 0.0), Status::Error);
    assert!(f.logged("communicationStepSize = 0: must be > 0"), "{:#?}", f.log);

    let mut f = Fmu::new("time3");
    assert_eq!(f.call(Call::SetupExperiment, |i| i.setup_experiment(None, 0.0, Some(0.01))), Status::Ok);
    assert_eq!(f.set_real("spacing", 0.4), Status::Ok);
    assert_eq!(f.call(Call::EnterInitializationMode, |i| i.enter_initialization_mode()), Status::Ok);
    assert_eq!(f.call(Call::ExitInitializationMode, |i| i.exit_initialization_mode()), Status::Ok);
    assert_eq!(f.step(0.0, 0.02), Status::Error);
    assert!(f.logged("past stopTime = 0.01 s"), "{:#?}", f.log);
}

#[test]
fn inputs_must_be_finite() {
    let mut f = Fmu::new("nan");
    assert_eq!(f.set_real("velocity", f64::NAN), Status::Error);
    assert!(f.logged("`velocity` = NaN: must be a finite number"), "{:#?}", f.log);
}

/// A resources folder as fmu-build packs the clay FMU: clay.toml and an fmu.toml naming it.
fn clay_resources(tag: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fmu_instance_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(root().join("examples/scenes/spudcan_clay.toml"), dir.join("clay.toml")).unwrap();
    let cfg = mudline::fmi::FmuConfig { scene: "clay.toml".into() }.to_toml();
    std::fs::write(dir.join(mudline::fmi::FMU_CONFIG_FILE), cfg).unwrap();
    dir
}

fn clay(tag: &str) -> Fmu {
    let res = uri(&clay_resources(tag));
    let g = guid();
    let inst = Instance::instantiate(&InstantiateArgs {
        instance_name: Some("clay"),
        co_simulation: true,
        guid: Some(&g),
        resource_location: Some(&res),
        logging_on: false,
    })
    .expect("instantiate");
    let mut f = Fmu { inst, log: Vec::new() };
    f.drain();
    f
}

/// Issue 22, item 7: the FMU runs the scene its fmu.toml names, and every
/// start value is that scene's: writing them all gives the run of writing none.
#[test]
fn every_start_value_written_gives_the_scenes_own_run() {
    let path = root().join("examples/scenes/spudcan_clay.toml");
    let s = mudline::fmi::setup::SpudcanScene::new(mudline::Scene::from_file(&path).unwrap(), path).unwrap();
    let mut a = clay("clay_a");
    assert_eq!(a.call(Call::EnterInitializationMode, |i| i.enter_initialization_mode()), Status::Ok);
    assert_eq!(a.real("diameter"), 12.5);
    assert_eq!(a.real("friction_angle"), 23.0);
    assert_eq!(a.real("velocity"), 0.5);
    let mut b = clay("clay_b");
    for v in mudline::fmi::variables::VARIABLES.iter().filter(|v| v.has_start()) {
        let st = mudline::fmi::variables::start_value(v.id, &s).unwrap();
        let r = match st {
            mudline::fmi::variables::Value::Real(x) => b.call(Call::SetReal, |i| i.set_real(&[v.vr], &[x])),
            mudline::fmi::variables::Value::Boolean(x) => b.call(Call::SetBoolean, |i| i.set_boolean(&[v.vr], &[x])),
            mudline::fmi::variables::Value::String(x) => b.call(Call::SetString, |i| i.set_string(&[v.vr], &[Some(x.as_str())])),
            other => panic!("{}: {other:?}", v.name),
        };
        assert_eq!(r, Status::Ok, "{}: {:#?}", v.name, b.log);
    }
    for f in [&mut a, &mut b] {
        if f.inst.state() == State::Instantiated {
            assert_eq!(f.call(Call::EnterInitializationMode, |i| i.enter_initialization_mode()), Status::Ok);
        }
        assert_eq!(f.call(Call::ExitInitializationMode, |i| i.exit_initialization_mode()), Status::Ok, "{:#?}", f.log);
    }
    let mut t = 0.0;
    for _ in 0..3 {
        assert_eq!(a.step(t, 0.05), Status::Ok, "{:#?}", a.log);
        assert_eq!(b.step(t, 0.05), Status::Ok, "{:#?}", b.log);
        t += 0.05;
        assert_eq!(bits(&[a.outputs()]), bits(&[b.outputs()]));
    }
}

/// A state of the sand FMU is refused by the clay FMU, which goes on.
#[test]
fn a_state_of_another_scenes_fmu_is_refused() {
    let mut sand = Fmu::new("sand_state");
    assert_eq!(sand.init(0.5), Status::Ok, "{:#?}", sand.log);
    let st = sand.inst.get_fmu_state();
    let bytes = sand.inst.serialize_fmu_state(&st).unwrap();
    let mut c = clay("clay_state");
    assert_eq!(c.init(1.0), Status::Ok, "{:#?}", c.log);
    let own = c.inst.get_fmu_state();
    let st = c.inst.deserialize_fmu_state(&bytes).expect("well-formed bytes");
    assert_eq!(c.call(Call::SetFmuState, |i| i.set_fmu_state(&st)), Status::Error);
    assert!(c.logged("it is a state of the FMU of scene `sand`; this FMU runs scene `clay.toml`"), "{:#?}", c.log);
    assert_eq!(c.call(Call::SetFmuState, |i| i.set_fmu_state(&own)), Status::Ok, "{:#?}", c.log);
    assert_eq!(c.step(0.0, 0.05), Status::Ok, "{:#?}", c.log);
    assert_eq!(c.real("diameter"), 12.5);
}

/// Issue 22, item 8: an undeclared log category is ignored with fmi2Warning
/// and a log line; the declared ones of the same call are applied and the
/// instance goes on.
#[test]
fn an_unknown_log_category_is_ignored_with_a_warning() {
    let mut f = Fmu::new("log");
    assert_eq!(f.call(Call::SetDebugLogging, |i| i.set_debug_logging(true, &[Some("logEvents")])), Status::Ok);
    assert_eq!(
        f.call(Call::SetDebugLogging, |i| i.set_debug_logging(true, &[Some("logEverything"), Some("logFmiCalls"), None])),
        Status::Warning
    );
    assert!(f.logged("categories[0] = \"logEverything\" is not a log category of this FMU"), "{:#?}", f.log);
    assert!(f.logged("categories[2] = \"NULL\" is not a log category of this FMU"), "{:#?}", f.log);
    assert!(f.logged("; ignored"), "{:#?}", f.log);
    assert_eq!(f.inst.state(), State::Instantiated);
    assert!(f.inst.logs(mudline::fmi::variables::LogCategory::Calls), "logFmiCalls of the same call is on");
    assert_eq!(f.init(0.4), Status::Ok, "{:#?}", f.log);
}

#[test]
fn rollback_and_serialized_state_continue_bit_identically() {
    let mut f = Fmu::new("state");
    assert_eq!(f.init(0.4), Status::Ok, "{:#?}", f.log);
    let h = 0.02;
    let mut t = 0.0;
    for _ in 0..2 {
        assert_eq!(f.step(t, h), Status::Ok, "{:#?}", f.log);
        t += h;
    }
    let saved = f.inst.get_fmu_state();
    let at_save = f.outputs();
    let t_save = t;
    let run = |f: &mut Fmu, mut t: f64| -> Vec<Vec<f64>> {
        let mut rows = Vec::new();
        for _ in 0..3 {
            assert_eq!(f.step(t, h), Status::Ok, "{:#?}", f.log);
            t += h;
            rows.push(f.outputs());
        }
        rows
    };
    let first = run(&mut f, t_save);
    assert_ne!(first[2], at_save, "the run must move");

    // roll back in the same instance
    assert_eq!(f.call(Call::SetFmuState, |i| i.set_fmu_state(&saved)), Status::Ok, "{:#?}", f.log);
    assert_eq!(f.outputs(), at_save, "outputs right after fmi2SetFMUstate");
    let again = run(&mut f, t_save);
    assert_eq!(bits(&again), bits(&first));

    // through bytes, into a fresh instance initialised with other parameters:
    // the state brings its parameters along and the simulation is rebuilt
    let bytes = f.inst.serialize_fmu_state(&saved).unwrap();
    let mut g = Fmu::new("state2");
    assert_eq!(g.init(0.3), Status::Ok);
    let st = g.inst.deserialize_fmu_state(&bytes).expect("deserialize");
    assert_eq!(g.call(Call::SetFmuState, |i| i.set_fmu_state(&st)), Status::Ok, "{:#?}", g.log);
    assert_eq!(g.real("spacing"), 0.4);
    assert_eq!(g.outputs(), at_save);
    let third = run(&mut g, t_save);
    assert_eq!(bits(&third), bits(&first));

    // corrupted bytes are refused with a message
    let mut bad = bytes.clone();
    bad[0] ^= 0xff;
    assert!(g.inst.deserialize_fmu_state(&bad).is_err());
    let mut short = bytes.clone();
    short.truncate(bytes.len() - 1);
    assert!(g.inst.deserialize_fmu_state(&short).is_err());
    g.drain();
    assert!(g.logged("not a serialized state of this FMU"), "{:#?}", g.log);
    assert!(g.logged("does not match the recorded length"), "{:#?}", g.log);
}

fn bits(rows: &[Vec<f64>]) -> Vec<Vec<u64>> {
    rows.iter().map(|r| r.iter().map(|x| x.to_bits()).collect()).collect()
}
