//! One FMU instance, in safe Rust: parameters, inputs, the simulation, the
//! cached outputs, the state machine and the pending log messages. The C ABI
//! ([`super::ffi`]) turns raw arguments into slices and calls these methods
//! through [`Instance::call`], which checks the state against the standard's
//! table and moves the state by the returned status.
//!
//! Outputs are computed once per communication point (after initialisation
//! and after each `fmi2DoStep`) and cached; they are part of the FMU state, so
//! after `fmi2SetFMUstate` the getters return exactly what they returned when
//! the state was taken, and stepping on is bit-identical.

use super::machine::{after, Call, State, Status};
use super::model_description::guid;
use super::setup::{configure, describe, effective_damping, load_scene, Control, Overrides, SpudcanScene};
use super::variables::{by_vr, outputs, start_value, Causality, Id, LogCategory, Type, Value, Variable};
use super::{memory, snapshot, uri, FmuConfig, FMU_CONFIG_FILE};
use crate::probes;
use crate::scene::SpudcanQuantity;
use crate::sim::{SimState, Simulation, StepError};
use serde::{Deserialize, Serialize};
use std::ffi::{c_char, CString};
use std::path::PathBuf;
use std::time::Instant;

/// A log message waiting to be handed to the master's logger.
#[derive(Clone, Debug)]
pub struct Message {
    pub status: Status,
    pub category: LogCategory,
    pub text: String,
}

/// The running simulation and what belongs to it.
struct Run {
    sim: Simulation,
    control: Control,
    body: usize,
    /// Output values at the current communication point, in table order.
    outputs: Vec<f64>,
    /// The scene and parameters the run was built from.
    built_from: (String, Overrides),
}

/// Everything an FMU state holds (`fmi2GetFMUstate`): the state machine,
/// parameters, inputs, time, and the simulation with its cached outputs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FmuState {
    machine: State,
    scene_name: String,
    overrides: Overrides,
    velocity: f64,
    load: f64,
    start_time: f64,
    stop_time: Option<f64>,
    time: f64,
    run: Option<RunState>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
struct RunState {
    sim: SimState,
    control: Control,
    outputs: Vec<f64>,
}

/// Solver steps one `fmi2DoStep` may take (a day or more of computing time
/// at any spacing): a longer step is refused instead of blocking the master.
pub const MAX_SOLVER_STEPS_PER_DO_STEP: f64 = 1e8;

pub struct Instance {
    name: String,
    resources: Option<PathBuf>,
    state: State,
    /// Enabled log categories (bits of [`LogCategory::bit`]).
    categories: u8,
    messages: Vec<Message>,
    /// The scene this FMU runs (named by its resources/fmu.toml).
    scene_name: String,
    base: Result<SpudcanScene, String>,
    overrides: Overrides,
    velocity: f64,
    load: f64,
    start_time: f64,
    stop_time: Option<f64>,
    time: f64,
    run: Option<Run>,
    /// Strings handed out by the last `fmi2GetString` (valid until the next call).
    strings: Vec<CString>,
}

/// What `fmi2Instantiate` was given, already checked for null pointers and UTF-8.
pub struct InstantiateArgs<'a> {
    pub instance_name: Option<&'a str>,
    pub co_simulation: bool,
    pub guid: Option<&'a str>,
    pub resource_location: Option<&'a str>,
    pub logging_on: bool,
}

impl Instance {
    /// `fmi2Instantiate`. The error is the message to log; the instance is not created.
    pub fn instantiate(a: &InstantiateArgs) -> Result<Instance, String> {
        let name = match a.instance_name {
            Some(n) if !n.is_empty() => n.to_string(),
            _ => return Err("fmi2Instantiate: instanceName must be a non-empty string".into()),
        };
        if !a.co_simulation {
            return Err("fmi2Instantiate: this FMU supports Co-Simulation only (fmuType = fmi2CoSimulation)".into());
        }
        let want = guid();
        match a.guid {
            Some(g) if g == want => {}
            Some(g) => {
                return Err(format!(
                    "fmi2Instantiate: fmuGUID = \"{g}\" does not match this binary's GUID \"{want}\" (modelDescription.xml \
                     and binaries/ come from different builds)"
                ))
            }
            None => return Err("fmi2Instantiate: fmuGUID must not be NULL".into()),
        }
        let mut inst = Instance {
            name,
            resources: None,
            state: State::Instantiated,
            categories: 0,
            messages: Vec::new(),
            scene_name: super::DEFAULT_SCENE.to_string(),
            base: Err(String::new()),
            overrides: Overrides::default(),
            velocity: 0.0,
            load: 0.0,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            run: None,
            strings: Vec::new(),
        };
        // Errors and warnings are always reported; debug categories follow loggingOn.
        for c in LogCategory::ALL {
            let status_category = !matches!(c, LogCategory::Events | LogCategory::Calls);
            if status_category || a.logging_on {
                inst.categories |= c.bit();
            }
        }
        match a.resource_location.map(uri::resource_path) {
            Some(Ok(p)) => {
                // Some masters pass the FMU's root instead of its resources folder.
                let p = if !p.join(super::DEFAULT_SCENE_FILE).is_file()
                    && !p.join(FMU_CONFIG_FILE).is_file()
                    && p.join("resources").is_dir()
                {
                    p.join("resources")
                } else {
                    p
                };
                inst.resources = Some(p);
            }
            Some(Err(e)) => inst.warn(format!("fmi2Instantiate: {e}; built-in scenes are not available")),
            None => inst.warn("fmi2Instantiate: fmuResourceLocation is NULL; built-in scenes are not available".into()),
        }
        if let Some(res) = &inst.resources {
            let cfg = res.join(FMU_CONFIG_FILE);
            if cfg.is_file() {
                match std::fs::read_to_string(&cfg).map_err(|e| e.to_string()).and_then(|t| FmuConfig::from_toml(&t)) {
                    Ok(c) => inst.scene_name = c.scene,
                    Err(e) => inst.warn(format!("fmi2Instantiate: {}: {e}", cfg.display())),
                }
            }
        }
        inst.set_defaults();
        inst.event(format!(
            "instantiated; resources {}; scene \"{}\"",
            inst.resources.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "(none)".into()),
            inst.scene_name
        ));
        Ok(inst)
    }

    /// Parameters and inputs back to their start values (the scene's).
    fn set_defaults(&mut self) {
        self.base = load_scene(&self.scene_name, self.resources.as_deref());
        if let Err(e) = &self.base {
            let e = e.clone();
            self.warn(format!("the FMU's scene: {e}"));
        }
        self.overrides = Overrides::default();
        self.velocity = self.input_start(Id::Velocity);
        self.load = self.input_start(Id::Load);
        self.start_time = 0.0;
        self.stop_time = None;
        self.time = 0.0;
        self.run = None;
    }

    fn input_start(&self, id: Id) -> f64 {
        match &self.base {
            Ok(s) => match start_value(id, s) {
                Some(Value::Real(v)) => v,
                _ => 0.0,
            },
            Err(_) => 0.0,
        }
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn state(&self) -> State {
        self.state
    }

    /// Messages to hand to the logger, oldest first.
    pub fn take_messages(&mut self) -> Vec<Message> {
        std::mem::take(&mut self.messages)
    }

    pub fn logs(&self, c: LogCategory) -> bool {
        self.categories & c.bit() != 0
    }

    fn log(&mut self, status: Status, category: LogCategory, text: String) {
        if self.logs(category) {
            self.messages.push(Message { status, category, text });
        }
    }

    fn error(&mut self, text: String) -> Status {
        self.log(Status::Error, LogCategory::StatusError, text);
        Status::Error
    }

    /// The status of a solver failure, by one policy: every failure is
    /// fmi2Error. The step did not complete and the solver is deterministic,
    /// so the same step fails again (fmi2Discard would invite a retry that
    /// cannot succeed); the instance then answers getters, fmi2SetFMUstate
    /// and fmi2Reset (`machine::after`). A panic inside a call is fmi2Fatal
    /// (`fatal`). The match is exhaustive so a new failure gets a decision.
    fn status_of(&mut self, e: &StepError, text: String) -> Status {
        match e {
            StepError::Unstable { .. }
            | StepError::NoStableStep { .. }
            | StepError::LeftGrid { .. }
            | StepError::GhostOutsideGrid { .. }
            | StepError::LeftDomain { .. }
            | StepError::BodyLeftDomain { .. }
            | StepError::StepLimit { .. }
            | StepError::BadTimeStep { .. }
            | StepError::DifferentScene => self.error(text),
        }
    }

    fn warn(&mut self, text: String) {
        self.log(Status::Warning, LogCategory::StatusWarning, text);
    }

    fn discard(&mut self, text: String) -> Status {
        self.log(Status::Discard, LogCategory::StatusDiscard, text);
        Status::Discard
    }

    fn event(&mut self, text: String) {
        self.log(Status::Ok, LogCategory::Events, text);
    }

    /// Records a caught panic: the instance is unusable from here on.
    pub fn fatal(&mut self, call: Call, what: &str) -> Status {
        self.state = State::Fatal;
        self.log(Status::Fatal, LogCategory::StatusFatal, format!("{}: internal error (panic): {what}", call.name()));
        Status::Fatal
    }

    /// Runs one FMI call: checks that the state allows it, then moves the
    /// state by the returned status (fmi2Error → error, fmi2Fatal → fatal).
    pub fn call(&mut self, call: Call, args: impl FnOnce() -> String, f: impl FnOnce(&mut Self) -> Status) -> Status {
        if self.logs(LogCategory::Calls) {
            let a = args();
            self.log(Status::Ok, LogCategory::Calls, format!("{}({a})", call.name()));
        }
        if self.state == State::Fatal {
            self.log(
                Status::Fatal,
                LogCategory::StatusFatal,
                format!("{}: the instance had a fatal error; only fmi2FreeInstance is possible", call.name()),
            );
            return Status::Fatal;
        }
        if !call.allowed_in(self.state) {
            let allowed: Vec<&str> = [
                State::Instantiated,
                State::InitializationMode,
                State::StepComplete,
                State::StepInProgress,
                State::StepFailed,
                State::StepCanceled,
                State::Terminated,
                State::Error,
            ]
            .into_iter()
            .filter(|s| call.allowed_in(*s))
            .map(|s| s.name())
            .collect();
            let msg = format!(
                "{}: illegal call sequence: the instance is in state {}; the call is allowed in: {}",
                call.name(),
                self.state.name(),
                allowed.join(", ")
            );
            let s = self.error(msg);
            self.state = after(self.state, s);
            return s;
        }
        let s = f(self);
        self.state = after(self.state, s);
        s
    }

    // ---- mode changes ----------------------------------------------------

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Status {
        let _ = tolerance; // the solver's step is CFL-limited; no tolerance applies
        if !start.is_finite() {
            return self.error(format!("fmi2SetupExperiment: startTime = {start}: must be finite"));
        }
        if let Some(t) = stop {
            if !(t.is_finite() && t >= start) {
                return self.error(format!("fmi2SetupExperiment: stopTime = {t}: must be finite and ≥ startTime = {start}"));
            }
        }
        self.start_time = start;
        self.stop_time = stop;
        self.time = start;
        Status::Ok
    }

    pub fn enter_initialization_mode(&mut self) -> Status {
        self.state = State::InitializationMode;
        Status::Ok
    }

    pub fn exit_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.ensure_run("fmi2ExitInitializationMode") {
            return s;
        }
        self.time = self.start_time;
        self.state = State::StepComplete;
        Status::Ok
    }

    pub fn terminate(&mut self) -> Status {
        self.state = State::Terminated;
        Status::Ok
    }

    pub fn reset(&mut self) -> Status {
        self.set_defaults();
        self.state = State::Instantiated;
        self.event("reset to the start values".into());
        Status::Ok
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[Option<&str>]) -> Status {
        if categories.is_empty() {
            for c in LogCategory::ALL {
                self.set_category(c, on);
            }
            return Status::Ok;
        }
        // an undeclared category is ignored with a warning (FMI 2.0 §2.1.5 lets the
        // FMU ignore categories it does not know); the others are applied
        let mut status = Status::Ok;
        for (i, c) in categories.iter().enumerate() {
            match c.and_then(LogCategory::from_name) {
                Some(cat) => self.set_category(cat, on),
                None => {
                    let names: Vec<&str> = LogCategory::ALL.iter().map(|c| c.name()).collect();
                    self.warn(format!(
                        "fmi2SetDebugLogging: categories[{i}] = {:?} is not a log category of this FMU ({}); ignored",
                        c.unwrap_or("NULL"),
                        names.join(", ")
                    ));
                    status = Status::Warning;
                }
            }
        }
        status
    }

    fn set_category(&mut self, c: LogCategory, on: bool) {
        if on {
            self.categories |= c.bit();
        } else {
            self.categories &= !c.bit();
        }
    }

    /// Builds the simulation from the current scene and parameters if it is
    /// missing or stale, and computes the outputs.
    fn ensure_run(&mut self, f: &str) -> Result<(), Status> {
        let key = (self.scene_name.clone(), self.overrides.clone());
        if self.run.as_ref().is_some_and(|r| r.built_from == key) {
            return Ok(());
        }
        self.run = None;
        let run = match &self.base {
            Ok(base) => build_run(base, key, self.velocity, self.load),
            Err(e) => Err(e.clone()),
        };
        match run {
            Ok((run, msg)) => {
                self.run = Some(run);
                self.event(msg);
                Ok(())
            }
            Err(e) => Err(self.error(format!("{f}: {e}"))),
        }
    }

    // ---- stepping --------------------------------------------------------

    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        if !t.is_finite() || !h.is_finite() {
            return self.error(format!(
                "fmi2DoStep: currentCommunicationPoint = {t}, communicationStepSize = {h}: both must be finite"
            ));
        }
        if h <= 0.0 {
            return self.error(format!("fmi2DoStep: communicationStepSize = {h}: must be > 0"));
        }
        let tol = 1e-9 * (1.0 + self.time.abs());
        if (t - self.time).abs() > tol {
            return self.error(format!(
                "fmi2DoStep: currentCommunicationPoint = {t} s does not match the FMU's time {} s (allowed difference \
                 {tol:.1e} s); the time moves only by fmi2DoStep and fmi2SetFMUstate",
                self.time
            ));
        }
        let target = t + h;
        if let Some(stop) = self.stop_time {
            if target > stop + 1e-9 * (1.0 + stop.abs()) {
                return self.error(format!(
                    "fmi2DoStep: t + H = {target} s is past stopTime = {stop} s of fmi2SetupExperiment"
                ));
            }
        }
        let (velocity, load, start) = (self.velocity, self.load, self.start_time);
        let Some(run) = self.run.as_mut() else {
            return self.error("fmi2DoStep: no simulation (internal state lost)".into());
        };
        // the solver steps this would take, at least (the scene's largest CFL
        // step until one has been measured): bound the loop a master asks for
        let dt = Some(run.sim.stable_time_step_s()).filter(|d| *d > 0.0).or_else(|| snapshot::largest_cfl_step(&run.sim));
        if let Some(dt) = dt {
            let n = h / dt;
            if n > MAX_SOLVER_STEPS_PER_DO_STEP {
                return self.error(format!(
                    "fmi2DoStep: communicationStepSize = {h} s needs about {n:.1e} solver steps of {dt:.2e} s, more than \
                     the {MAX_SOLVER_STEPS_PER_DO_STEP:.0e} one call may take; use shorter communication steps"
                ));
            }
        }
        run.sim.set_body_motion(run.body, run.control.motion(velocity, load));
        let steps0 = run.sim.steps();
        let left0 = run.sim.left_domain();
        let t0 = Instant::now();
        let result = run.sim.advance_to(target - start);
        let steps = run.sim.steps() - steps0;
        let left = run.sim.left_domain();
        let gone: Vec<String> = [("water", 0), ("soil", 1)]
            .iter()
            .filter(|(_, k)| left[*k].0 > left0[*k].0)
            .map(|(phase, k)| format!("{} {phase} particles ({:.3e} kg)", left[*k].0 - left0[*k].0, left[*k].1 - left0[*k].1))
            .collect();
        if !gone.is_empty() {
            let now = run.sim.particle_count();
            self.event(format!(
                "step to t = {target} s: {} left the domain through an open edge and were removed; {now} particles remain",
                gone.join(" and ")
            ));
        }
        let Some(run) = self.run.as_mut() else {
            return self.error("fmi2DoStep: no simulation (internal state lost)".into());
        };
        if let Err(e) = result {
            let text = format!("fmi2DoStep from t = {t} s to {target} s: the solver failed after {steps} completed solver steps: {e}");
            return self.status_of(&e, text);
        }
        let outputs = compute_outputs(&run.sim, run.body);
        if let Err(e) = check_outputs(&outputs) {
            return self.error(format!("fmi2DoStep from t = {t} s to {target} s: {e}"));
        }
        run.outputs = outputs;
        self.time = target;
        if self.logs(LogCategory::Events) {
            let pen = self.output(Id::Penetration);
            let res = self.output(Id::ResistanceForce);
            self.event(format!(
                "step to t = {target} s: {steps} solver steps in {:.3} s; penetration {pen:.4} m, resistance force {res:.4e} N",
                t0.elapsed().as_secs_f64()
            ));
        }
        Status::Ok
    }

    fn output(&self, id: Id) -> f64 {
        let k = outputs().position(|v| v.id == id).expect("an output");
        self.run.as_ref().map(|r| r.outputs[k]).unwrap_or(f64::NAN)
    }

    // ---- getters and setters ---------------------------------------------

    fn lookup(&mut self, f: &str, vr: u32, ty: Type) -> Result<&'static Variable, Status> {
        match by_vr(vr) {
            Some(v) if v.ty == ty => Ok(v),
            Some(v) => Err(self.error(format!(
                "{f}: value reference {vr} is `{}`, a {} variable, not {}",
                v.name,
                v.ty.xml_name(),
                ty.xml_name()
            ))),
            None => Err(self.error(format!("{f}: value reference {vr} is not a variable of this FMU"))),
        }
    }

    fn parameter_value(&mut self, f: &str, v: &Variable) -> Result<Value, Status> {
        match (v.id, v.ty) {
            (Id::LoadControl, _) if self.overrides.load_control.is_some() => {
                return Ok(Value::Boolean(self.overrides.load_control.unwrap_or(false)))
            }
            (Id::Drainage, _) if self.overrides.drainage.is_some() => {
                return Ok(Value::String(self.overrides.drainage.map(|d| d.name()).unwrap_or_default().to_string()))
            }
            (_, Type::Real) => {
                if let Some(x) = self.overrides.reals.get(&v.vr) {
                    return Ok(Value::Real(*x));
                }
            }
            _ => {}
        }
        match &self.base {
            Ok(s) if v.id == Id::SpudcanDamping => Ok(Value::Real(effective_damping(s, &self.overrides))),
            Ok(s) => Ok(start_value(v.id, s).expect("parameters have start values")),
            Err(e) => {
                let e = e.clone();
                Err(self.error(format!("{f}: `{}` takes its value from the scene, which is not available: {e}", v.name)))
            }
        }
    }

    /// Value of any variable (outputs are computed on demand in initialisation mode).
    fn value(&mut self, f: &str, v: &'static Variable) -> Result<Value, Status> {
        match v.causality {
            Causality::Parameter | Causality::CalculatedParameter => self.parameter_value(f, v),
            Causality::Input => Ok(Value::Real(if v.id == Id::Velocity { self.velocity } else { self.load })),
            Causality::Output => {
                if self.state == State::InitializationMode {
                    self.ensure_run(f)?;
                }
                let Some(run) = &self.run else {
                    return Err(self.error(format!("{f}: `{}` is not available before initialisation", v.name)));
                };
                let k = outputs().position(|o| o.id == v.id).expect("an output");
                let x = run.outputs[k];
                Ok(if v.ty == Type::Integer { Value::Integer(x as i32) } else { Value::Real(x) })
            }
        }
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            let v = match self.lookup("fmi2GetReal", *vr, Type::Real) {
                Ok(v) => v,
                Err(s) => return s,
            };
            match self.value("fmi2GetReal", v) {
                Ok(Value::Real(x)) => *o = x,
                Ok(_) => unreachable!("type checked"),
                Err(s) => return s,
            }
        }
        Status::Ok
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            let v = match self.lookup("fmi2GetInteger", *vr, Type::Integer) {
                Ok(v) => v,
                Err(s) => return s,
            };
            match self.value("fmi2GetInteger", v) {
                Ok(Value::Integer(x)) => *o = x,
                Ok(_) => unreachable!("type checked"),
                Err(s) => return s,
            }
        }
        Status::Ok
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Status {
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            let v = match self.lookup("fmi2GetBoolean", *vr, Type::Boolean) {
                Ok(v) => v,
                Err(s) => return s,
            };
            match self.value("fmi2GetBoolean", v) {
                Ok(Value::Boolean(x)) => *o = x,
                Ok(_) => unreachable!("type checked"),
                Err(s) => return s,
            }
        }
        Status::Ok
    }

    /// Writes pointers to NUL-terminated strings owned by the instance; they
    /// stay valid until the next `fmi2GetString` or `fmi2FreeInstance`.
    pub fn get_string(&mut self, vrs: &[u32], out: &mut [*const c_char]) -> Status {
        let mut strings = Vec::with_capacity(vrs.len());
        for vr in vrs {
            let v = match self.lookup("fmi2GetString", *vr, Type::String) {
                Ok(v) => v,
                Err(s) => return s,
            };
            match self.value("fmi2GetString", v) {
                Ok(Value::String(x)) => strings.push(CString::new(x.replace('\0', "")).unwrap_or_default()),
                Ok(_) => unreachable!("type checked"),
                Err(s) => return s,
            }
        }
        self.strings = strings;
        for (o, s) in out.iter_mut().zip(&self.strings) {
            *o = s.as_ptr();
        }
        Status::Ok
    }

    /// Checks that `v` may be set now to `new`: `Ok(true)` to set it,
    /// `Ok(false)` for a fixed parameter set after initialisation to the value
    /// it has (nothing to do: logged, fmi2Warning); a changed fixed parameter
    /// after initialisation is an error (its value stays).
    fn settable(&mut self, f: &str, v: &'static Variable, new: &Value) -> Result<bool, Status> {
        match v.causality {
            Causality::Output => Err(self.error(format!("{f}: `{}` is an output and cannot be set", v.name))),
            Causality::CalculatedParameter => Err(self.error(format!(
                "{f}: `{}` is a calculated parameter (computed from the parameters) and cannot be set{}",
                v.name,
                if v.id == Id::SpudcanDamping { "; set spudcan_damping_ratio" } else { "" }
            ))),
            Causality::Parameter if !matches!(self.state, State::Instantiated | State::InitializationMode) => {
                let now = self.parameter_value(f, v)?;
                if &now == new {
                    self.warn(format!(
                        "{f}: `{}` is a fixed parameter, set after initialisation to the value it has ({}); nothing changes",
                        v.name,
                        now.xml()
                    ));
                    return Ok(false);
                }
                Err(self.error(format!(
                    "{f}: `{}` is a fixed parameter: it can be changed only before fmi2ExitInitializationMode (state is \
                     {}; it stays {}, {} was asked)",
                    v.name,
                    self.state.name(),
                    now.xml(),
                    new.xml()
                )))
            }
            _ => Ok(true),
        }
    }

    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        let mut status = Status::Ok;
        for (vr, x) in vrs.iter().zip(values) {
            let v = match self.lookup("fmi2SetReal", *vr, Type::Real) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if !x.is_finite() {
                return self.error(format!("fmi2SetReal: `{}` = {x}: must be a finite number", v.name));
            }
            match self.settable("fmi2SetReal", v, &Value::Real(*x)) {
                Ok(true) => {}
                Ok(false) => {
                    status = Status::Warning;
                    continue;
                }
                Err(s) => return s,
            }
            match v.id {
                Id::Velocity => self.velocity = *x,
                Id::Load => self.load = *x,
                _ => {
                    self.overrides.reals.insert(v.vr, *x);
                }
            }
        }
        status
    }

    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        for (vr, x) in vrs.iter().zip(values) {
            let v = match self.lookup("fmi2SetInteger", *vr, Type::Integer) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if let Err(s) = self.settable("fmi2SetInteger", v, &Value::Integer(*x)) {
                return s;
            }
        }
        Status::Ok
    }

    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Status {
        let mut status = Status::Ok;
        for (vr, x) in vrs.iter().zip(values) {
            let v = match self.lookup("fmi2SetBoolean", *vr, Type::Boolean) {
                Ok(v) => v,
                Err(s) => return s,
            };
            match self.settable("fmi2SetBoolean", v, &Value::Boolean(*x)) {
                Ok(true) => {}
                Ok(false) => {
                    status = Status::Warning;
                    continue;
                }
                Err(s) => return s,
            }
            if v.id == Id::LoadControl {
                self.overrides.load_control = Some(*x);
            }
        }
        status
    }

    /// `values[i]` is `None` for a NULL pointer or text that is not UTF-8.
    pub fn set_string(&mut self, vrs: &[u32], values: &[Option<&str>]) -> Status {
        let mut status = Status::Ok;
        for (vr, x) in vrs.iter().zip(values) {
            let v = match self.lookup("fmi2SetString", *vr, Type::String) {
                Ok(v) => v,
                Err(s) => return s,
            };
            let Some(x) = x else {
                return self.error(format!("fmi2SetString: `{}`: the value is NULL or not UTF-8 text", v.name));
            };
            match self.settable("fmi2SetString", v, &Value::String(x.to_string())) {
                Ok(true) => {}
                Ok(false) => {
                    status = Status::Warning;
                    continue;
                }
                Err(s) => return s,
            }
            if v.id == Id::Drainage {
                let Some(d) = crate::scene::Drainage::from_name(x.trim()) else {
                    let allowed: Vec<&str> = crate::scene::Drainage::ALL.iter().map(|d| d.name()).collect();
                    return self.error(format!("fmi2SetString: `drainage` = {x:?}: must be one of {}", allowed.join(", ")));
                };
                self.overrides.drainage = Some(d);
            }
        }
        status
    }

    // ---- status queries --------------------------------------------------

    pub fn last_successful_time(&self) -> f64 {
        self.time
    }

    pub fn status_not_available(&mut self, f: &str, what: &str) -> Status {
        self.discard(format!("{f}: {what} is not available: fmi2DoStep runs synchronously and never returns fmi2Pending"))
    }

    pub fn not_supported(&mut self, what: String) -> Status {
        self.error(what)
    }

    // ---- FMU state -------------------------------------------------------

    pub fn get_fmu_state(&mut self) -> FmuState {
        FmuState {
            machine: self.state,
            scene_name: self.scene_name.clone(),
            overrides: self.overrides.clone(),
            velocity: self.velocity,
            load: self.load,
            start_time: self.start_time,
            stop_time: self.stop_time,
            time: self.time,
            run: self.run.as_ref().map(|r| RunState {
                sim: r.sim.save_state(),
                control: r.control,
                outputs: r.outputs.clone(),
            }),
        }
    }

    /// `fmi2SetFMUstate`: the state is checked in full (against a simulation
    /// of its scene and parameters) before anything of the instance changes;
    /// a state that fails a check leaves the instance as it was.
    pub fn set_fmu_state(&mut self, st: &FmuState) -> Status {
        const F: &str = "fmi2SetFMUstate";
        if let Err(e) = check_fmu_state(st) {
            return self.error(format!("{F}: the state is refused: {e}"));
        }
        if st.scene_name != self.scene_name {
            return self.error(format!(
                "{F}: the state is refused: it is a state of the FMU of scene `{}`; this FMU runs scene `{}`",
                st.scene_name, self.scene_name
            ));
        }
        let base = if self.base.is_ok() {
            None
        } else {
            match load_scene(&st.scene_name, self.resources.as_deref()) {
                Ok(s) => Some(s),
                Err(e) => return self.error(format!("{F}: {e}")),
            }
        };
        // the simulation to restore into: this instance's when it was built from
        // the same scene and parameters, else a new one
        let key = (st.scene_name.clone(), st.overrides.clone());
        let mut fresh = None;
        if let Some(rs) = &st.run {
            // (a run that lost particles through an open edge no longer holds
            // every particle a state may have: build anew)
            let reuse = base.is_none()
                && self.run.as_ref().is_some_and(|r| r.built_from == key && r.sim.left_domain().iter().all(|l| l.0 == 0));
            if !reuse {
                let b = base.as_ref().or(self.base.as_ref().ok()).expect("a scene is loaded");
                match build_run(b, key.clone(), st.velocity, st.load) {
                    Ok((run, msg)) => {
                        self.event(msg);
                        fresh = Some(run);
                    }
                    Err(e) => return self.error(format!("{F}: the state's parameters: {e}")),
                }
            }
            let run = fresh.as_ref().or(self.run.as_ref()).expect("built or reused");
            let checked = if rs.control != run.control {
                Err(format!("its control law {:?} is not the one its parameters give, {:?}", rs.control, run.control))
            } else {
                snapshot::check_sim_state(&rs.sim, &run.sim)
            };
            if let Err(e) = checked {
                return self.error(format!("{F}: the state is refused: {e}"));
            }
        }
        // from here on the state is taken
        if let Some(b) = base {
            self.base = Ok(b);
        }
        if fresh.is_some() {
            self.run = fresh;
        }
        self.overrides = st.overrides.clone();
        self.velocity = st.velocity;
        self.load = st.load;
        self.start_time = st.start_time;
        self.stop_time = st.stop_time;
        self.time = st.time;
        match &st.run {
            None => self.run = None,
            Some(rs) => {
                let run = self.run.as_mut().expect("built or reused above");
                if let Err(e) = run.sim.restore_state(&rs.sim) {
                    self.run = None;
                    return self.status_of(&e, format!("{F}: {e}"));
                }
                run.outputs = rs.outputs.clone();
            }
        }
        self.state = st.machine;
        self.event(format!("FMU state restored: t = {} s, state {}", self.time, self.state.name()));
        Status::Ok
    }

    /// The byte form of an FMU state (see [`snapshot`]).
    pub fn serialize_fmu_state(&mut self, st: &FmuState) -> Result<Vec<u8>, Status> {
        snapshot::to_bytes(st, &guid()).map_err(|e| self.error(format!("fmi2SerializeFMUstate: {e}")))
    }

    /// Reads the byte form: header, checksum, decoding, and the checks that
    /// need no simulation ([`check_fmu_state`]); the rest is checked when the
    /// state is set.
    pub fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<FmuState, Status> {
        const F: &str = "fmi2DeSerializeFMUstate";
        match snapshot::from_bytes::<FmuState>(bytes, &guid()).and_then(|s| check_fmu_state(&s).map(|_| s)) {
            Ok(s) => Ok(s),
            Err(e) => Err(self.error(format!("{F}: {e}"))),
        }
    }

    pub fn error_size(&mut self, f: &str, size: usize, want: usize) -> Status {
        self.error(format!("{f}: size = {size}: expected {want} bytes, as fmi2SerializedFMUstateSize returned"))
    }

    pub fn null_argument(&mut self, f: &str, arg: &str) -> Status {
        self.error(format!("{f}: argument {arg} must not be NULL"))
    }

    pub fn bad_state_pointer(&mut self, f: &str) -> Status {
        self.error(format!("{f}: FMUstate is not a state returned by this FMU (or was already freed)"))
    }
}

/// A simulation built from a scene with parameters applied, its outputs
/// computed, and the log line saying what was built.
fn build_run(base: &SpudcanScene, key: (String, Overrides), velocity: f64, load: f64) -> Result<(Run, String), String> {
    let (mut scene, control) = configure(base, &key.1, velocity, load).map_err(|e| format!("bad parameter: {e}"))?;
    let (threads, threads_from) = scene.solver_threads()?;
    scene.simulation.threads = Some(threads);
    memory::check_fits(&scene)?;
    let t0 = Instant::now();
    let body = base.body;
    let source = base.source.clone();
    let sim = Simulation::new(scene).map_err(|e| describe(&e, body, &source))?;
    let outputs = compute_outputs(&sim, body);
    check_outputs(&outputs).map_err(|e| format!("at the initial state {e}"))?;
    let msg = format!(
        "simulation built from {} in {:.3} s: {} particles, spacing {} m, {} control, {} solver threads ({threads_from})",
        source.display(),
        t0.elapsed().as_secs_f64(),
        sim.particle_count(),
        sim.cfg().spacing_m,
        if matches!(control, Control::Velocity) { "velocity" } else { "load" },
        sim.threads()
    );
    Ok((Run { sim, control, body, outputs, built_from: key }, msg))
}

/// The checks of an FMU state that need no simulation: its machine state,
/// times, parameters, inputs and cached outputs.
fn check_fmu_state(st: &FmuState) -> Result<(), String> {
    if matches!(st.machine, State::Fatal | State::StepInProgress) {
        return Err(format!("the state was taken in state {}, where fmi2GetFMUstate is not allowed", st.machine.name()));
    }
    for (name, v) in [("velocity", st.velocity), ("load", st.load), ("startTime", st.start_time), ("time", st.time)] {
        if !v.is_finite() {
            return Err(format!("{name} = {v} is not finite"));
        }
    }
    if let Some(stop) = st.stop_time {
        if !(stop.is_finite() && stop >= st.start_time) {
            return Err(format!("stopTime = {stop} is not finite and ≥ startTime = {}", st.start_time));
        }
    }
    if st.time < st.start_time {
        return Err(format!("time = {} s is before startTime = {} s", st.time, st.start_time));
    }
    for (vr, x) in &st.overrides.reals {
        match by_vr(*vr) {
            Some(v) if v.causality == Causality::Parameter && v.ty == Type::Real => {
                if !x.is_finite() {
                    return Err(format!("parameter `{}` = {x} is not finite", v.name));
                }
            }
            _ => return Err(format!("value reference {vr} among the set parameters is not a Real parameter")),
        }
    }
    let stepped = matches!(st.machine, State::StepComplete | State::StepFailed | State::StepCanceled | State::Terminated);
    match &st.run {
        None if stepped => Err(format!("state {} without a simulation", st.machine.name())),
        None => Ok(()),
        Some(rs) => {
            let n = outputs().count();
            if rs.outputs.len() != n {
                return Err(format!("{} output values, the FMU has {n} outputs", rs.outputs.len()));
            }
            check_outputs(&rs.outputs)?;
            // the simulation's clock runs from startTime
            let t = rs.sim.time_s + st.start_time;
            if !(rs.sim.time_s.is_finite() && (t - st.time).abs() <= 1e-9 * (1.0 + st.time.abs())) {
                return Err(format!(
                    "the simulation's time {} s + startTime {} s is not the FMU's time {} s",
                    rs.sim.time_s, st.start_time, st.time
                ));
            }
            Ok(())
        }
    }
}

/// Outputs of the current state, in table order.
fn compute_outputs(sim: &Simulation, body: usize) -> Vec<f64> {
    use SpudcanQuantity as Q;
    outputs()
        .map(|v| match v.id {
            Id::Penetration => probes::spudcan(sim, body, Q::Penetration),
            Id::PenetrationOverDiameter => probes::spudcan(sim, body, Q::PenetrationOverDiameter),
            Id::TipDepth => probes::spudcan(sim, body, Q::TipDepth),
            Id::ResistanceForce => probes::spudcan(sim, body, Q::ResistanceForce),
            Id::Resistance => probes::spudcan(sim, body, Q::Resistance),
            Id::ResistanceForceNow => sim.bodies()[body].force_n()[1],
            Id::ResistanceNow => {
                let d = sim.bodies()[body].spudcan.map_or(f64::NAN, |s| s.diameter_m);
                sim.bodies()[body].force_n()[1] / (std::f64::consts::PI * 0.25 * d * d)
            }
            Id::PorePressureBase => probes::spudcan(sim, body, Q::PorePressureBase),
            Id::ExcessPorePressureBase => probes::spudcan(sim, body, Q::ExcessPorePressureBase),
            Id::MaxExcessPorePressure => probes::max_excess_pore_pressure(sim),
            Id::SpudcanVelocity => probes::spudcan(sim, body, Q::Velocity),
            Id::StableTimeStep => sim.stable_time_step_s(),
            Id::ParticleCount => sim.particle_count() as f64,
            Id::ParticlesLeftDomain => sim.left_domain().iter().map(|l| l.0).sum::<u64>() as f64,
            _ => unreachable!("outputs only"),
        })
        .collect()
}

/// Outputs must be finite: a non-finite output is reported, never returned with fmi2OK.
fn check_outputs(values: &[f64]) -> Result<(), String> {
    let bad: Vec<String> =
        outputs().zip(values).filter(|(_, x)| !x.is_finite()).map(|(v, x)| format!("{} = {x}", v.name)).collect();
    if bad.is_empty() {
        Ok(())
    } else {
        Err(format!("outputs are not finite: {}", bad.join(", ")))
    }
}

/// Name of a value reference, for logging calls ("?" if unknown).
pub fn variable_name(vr: u32) -> &'static str {
    by_vr(vr).map(|v| v.name).unwrap_or("?")
}

/// Instances move between the master's threads.
const _: fn() = || {
    fn is_send<T: Send>() {}
    is_send::<Instance>();
};
