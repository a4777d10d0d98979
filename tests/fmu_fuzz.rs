//! Random call sequences through the FMU's C ABI (the built Spudcan.so): a
//! hostile master calling any function in any state with random values,
//! NULL arrays, wrong types, and corrupted state bytes. Asserts, over every
//! sequence, 0 crashes (a panic is fmi2Fatal; an abort or a segfault ends the
//! test), 0 hangs (a watchdog), 0 calls accepted in a state where FMI 2.0
//! (§4.2.4, the co-simulation state table, written here from the standard)
//! does not allow them, and 0 non-finite outputs with fmi2OK.
//!
//! Fixed seed; `FMU_FUZZ_SEQUENCES` (default 200) and `FMU_FUZZ_SEED` change
//! the campaign (`scripts/fuzz-fmu` runs thousands).

#![allow(unsafe_code)]

mod fmu_abi;
mod fmu_support;

use fmu_abi::{library, logger, resource_uri, unpacked, Log};
use fmu_support::{payload_range, reseal, Lcg};
use mudline::fmi::fmi2 as sys;
use mudline::fmi::variables::{Causality, Type, VARIABLES};
use std::ffi::{c_char, c_void, CString};
use std::ptr::{null, null_mut};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

const OK: u32 = sys::fmi2Status_fmi2OK;
const WARNING: u32 = sys::fmi2Status_fmi2Warning;
const DISCARD: u32 = sys::fmi2Status_fmi2Discard;
const ERROR: u32 = sys::fmi2Status_fmi2Error;
const FATAL: u32 = sys::fmi2Status_fmi2Fatal;

/// The slave states a master can tell apart (stepFailed, stepCanceled and
/// stepInProgress never occur: fmi2DoStep is synchronous and never returns
/// fmi2Discard). `Unknown`: after a state of unknown origin was set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum M {
    Instantiated,
    Init,
    StepComplete,
    Terminated,
    Error,
    Unknown,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Op {
    SetDebugLogging,
    Setup,
    Enter,
    Exit,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetState,
    SetState,
    FreeState,
    Bytes,
    DoStep,
    CancelStep,
    GetStatus,
    Derivative,
}

const OPS: &[(Op, u32)] = &[
    (Op::SetDebugLogging, 3),
    (Op::Setup, 5),
    (Op::Enter, 6),
    (Op::Exit, 6),
    (Op::Terminate, 2),
    (Op::Reset, 2),
    (Op::GetReal, 8),
    (Op::GetInteger, 2),
    (Op::GetBoolean, 2),
    (Op::GetString, 2),
    (Op::SetReal, 10),
    (Op::SetInteger, 1),
    (Op::SetBoolean, 2),
    (Op::SetString, 1),
    (Op::GetState, 4),
    (Op::SetState, 4),
    (Op::FreeState, 2),
    (Op::Bytes, 4),
    (Op::DoStep, 14),
    (Op::CancelStep, 1),
    (Op::GetStatus, 2),
    (Op::Derivative, 1),
];

/// Whether FMI 2.0's co-simulation state table allows the call in state `m`.
fn allowed(op: Op, m: M) -> bool {
    use M::*;
    match op {
        Op::SetDebugLogging | Op::Reset | Op::GetState | Op::SetState | Op::FreeState | Op::Bytes => true,
        Op::Setup | Op::Enter => m == Instantiated,
        Op::Exit => m == Init,
        Op::Terminate | Op::DoStep => m == StepComplete,
        Op::GetReal | Op::GetInteger | Op::GetBoolean | Op::GetString => matches!(m, Init | StepComplete | Terminated | Error),
        Op::SetReal | Op::SetInteger | Op::SetBoolean | Op::SetString => matches!(m, Instantiated | Init | StepComplete),
        Op::CancelStep => false,
        Op::GetStatus => matches!(m, StepComplete | Terminated),
        Op::Derivative => matches!(m, Init | StepComplete | Terminated | Error),
    }
}

#[derive(Default, Debug)]
struct Tally {
    sequences: usize,
    calls: usize,
    ok: usize,
    errors: usize,
    fatal: Vec<String>,
    wrong_state: Vec<String>,
    nan_ok: Vec<String>,
    wrong_time: Vec<String>,
    steps: usize,
    states_refused: usize,
    states_taken: usize,
}

/// A state the fuzzer holds: the FMU's pointer, and the model state and time it was taken in (None: unknown origin).
struct Held {
    ptr: sys::fmi2FMUstate,
    taken: Option<(M, f64)>,
}

struct Seq<'a> {
    rng: &'a mut Lcg,
    c: sys::fmi2Component,
    m: M,
    time: f64,
    stop: Option<f64>,
    states: Vec<Held>,
    good_bytes: Option<(Vec<u8>, M, f64)>,
    log: Arc<Log>,
    tally: &'a mut Tally,
    trace: Vec<String>,
}

fn pick_op(rng: &mut Lcg) -> Op {
    let total: u32 = OPS.iter().map(|o| o.1).sum();
    let mut k = rng.below(total as usize) as u32;
    for (op, w) in OPS {
        if k < *w {
            return *op;
        }
        k -= w;
    }
    unreachable!()
}

fn hostile_real(rng: &mut Lcg) -> f64 {
    match rng.below(12) {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => -1.0,
        3 => 1e30,
        4 => 0.0,
        5 => -1e30,
        6 => f64::MIN_POSITIVE,
        _ => rng.unit() * 10f64.powi(rng.below(12) as i32 - 4),
    }
}

impl Seq<'_> {
    fn record(&mut self, op: Op, what: String, s: u32) {
        self.tally.calls += 1;
        self.trace.push(format!("{op:?} {what} -> {s}"));
        if s == FATAL {
            let last = self.log.lock().unwrap().iter().rev().take(3).cloned().collect::<Vec<_>>();
            self.tally.fatal.push(format!("{:?}: {what}; log {last:?}; trace {:?}", op, self.trace));
        }
        if self.m != M::Unknown && !allowed(op, self.m) && matches!(s, OK | WARNING | DISCARD) {
            self.tally.wrong_state.push(format!("{op:?} {what} in {:?} returned {s}", self.m));
        }
        if s == ERROR {
            self.tally.errors += 1;
            self.m = M::Error;
        } else if s <= WARNING {
            self.tally.ok += 1;
        }
    }

    fn real_vrs(&mut self) -> Vec<u32> {
        let n = 1 + self.rng.below(4);
        (0..n)
            .map(|_| {
                if self.rng.below(20) == 0 {
                    9999
                } else {
                    VARIABLES[self.rng.below(VARIABLES.len())].vr
                }
            })
            .collect()
    }

    fn step(&mut self) {
        let lib = library();
        // mostly a call the state allows (so that runs get going), else any call;
        // out of the error state by fmi2Reset or fmi2SetFMUstate now and then
        let progress = match self.m {
            M::Instantiated => Some(Op::Enter),
            M::Init => Some(Op::Exit),
            M::StepComplete => Some(Op::DoStep),
            _ => None,
        };
        let op = if progress.is_some() && self.rng.below(2) == 0 {
            progress.unwrap()
        } else if self.m == M::Error && self.rng.below(3) == 0 {
            if self.rng.below(2) == 0 { Op::Reset } else { Op::SetState }
        } else if self.rng.below(10) < 7 {
            let mut op = pick_op(self.rng);
            for _ in 0..20 {
                if allowed(op, self.m) {
                    break;
                }
                op = pick_op(self.rng);
            }
            op
        } else {
            pick_op(self.rng)
        };
        let c = self.c;
        // SAFETY (all calls below): `c` is a live instance; arrays are passed with
        // their own lengths, or NULL on purpose with n > 0 where the FMU must refuse.
        unsafe {
            match op {
                Op::SetDebugLogging => {
                    let names = ["logEvents", "logFmiCalls", "logStatusError", "logEverything", ""];
                    let cs: Vec<CString> = (0..self.rng.below(3)).map(|_| CString::new(names[self.rng.below(names.len())]).unwrap()).collect();
                    let ps: Vec<*const c_char> = cs.iter().map(|c| c.as_ptr()).collect();
                    let on = self.rng.below(2) as i32;
                    let s = (lib.fmi2SetDebugLogging)(c, on, ps.len(), ps.as_ptr());
                    self.record(op, format!("{cs:?}"), s);
                }
                Op::Setup => {
                    let start = if self.rng.below(4) == 0 { hostile_real(self.rng) } else { 0.0 };
                    let stop_defined = self.rng.below(3) == 0;
                    let stop = if stop_defined { start + self.rng.unit() } else { 0.0 };
                    let s = (lib.fmi2SetupExperiment)(c, 0, 0.0, start, stop_defined as i32, stop);
                    self.record(op, format!("start {start} stop {stop_defined}:{stop}"), s);
                    if s == OK {
                        self.time = start;
                        self.stop = stop_defined.then_some(stop);
                    }
                }
                Op::Enter => {
                    let s = (lib.fmi2EnterInitializationMode)(c);
                    self.record(op, String::new(), s);
                    if s == OK {
                        self.m = M::Init;
                    }
                }
                Op::Exit => {
                    // mostly a coarse spacing, so that building the simulation is quick
                    if self.m == M::Init && self.rng.below(5) != 0 {
                        let vr = [mudline::fmi::variables::by_name("spacing").unwrap().vr];
                        let dd = [[0.5, 1.0, 0.75][self.rng.below(3)]];
                        let s = (lib.fmi2SetReal)(c, vr.as_ptr(), 1, dd.as_ptr());
                        self.record(Op::SetReal, format!("spacing {}", dd[0]), s);
                    }
                    let s = (lib.fmi2ExitInitializationMode)(c);
                    self.record(op, String::new(), s);
                    if s <= WARNING && self.m != M::Error {
                        self.m = M::StepComplete;
                    }
                }
                Op::Terminate => {
                    let s = (lib.fmi2Terminate)(c);
                    self.record(op, String::new(), s);
                    if s == OK {
                        self.m = M::Terminated;
                    }
                }
                Op::Reset => {
                    let s = (lib.fmi2Reset)(c);
                    self.record(op, String::new(), s);
                    if s == OK {
                        self.m = M::Instantiated;
                        self.time = 0.0;
                        self.stop = None;
                    }
                }
                Op::GetReal => {
                    let vrs = self.real_vrs();
                    let mut out = vec![0.0; vrs.len()];
                    let is_null = self.rng.below(30) == 0;
                    let p = if is_null { null_mut() } else { out.as_mut_ptr() };
                    let s = (lib.fmi2GetReal)(c, vrs.as_ptr(), vrs.len(), p);
                    self.record(op, format!("{vrs:?} null {is_null}"), s);
                    if s <= WARNING && out.iter().any(|x| !x.is_finite()) {
                        self.tally.nan_ok.push(format!("fmi2GetReal {vrs:?} = {out:?} with status {s}"));
                    }
                }
                Op::GetInteger => {
                    let vrs = self.real_vrs();
                    let mut out = vec![0; vrs.len()];
                    let s = (lib.fmi2GetInteger)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr());
                    self.record(op, format!("{vrs:?}"), s);
                }
                Op::GetBoolean => {
                    let vrs = self.real_vrs();
                    let mut out = vec![0; vrs.len()];
                    let s = (lib.fmi2GetBoolean)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr());
                    self.record(op, format!("{vrs:?}"), s);
                }
                Op::GetString => {
                    let vrs = self.real_vrs();
                    let mut out = vec![null(); vrs.len()];
                    let s = (lib.fmi2GetString)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr());
                    self.record(op, format!("{vrs:?}"), s);
                }
                Op::SetReal => {
                    // mostly an input at a plain value, else anything
                    let (vrs, vals) = if self.rng.below(4) != 0 {
                        let vr = mudline::fmi::variables::by_name(["velocity", "load"][self.rng.below(2)]).unwrap().vr;
                        (vec![vr], vec![2.0 * self.rng.unit() - 0.5])
                    } else {
                        let vrs = self.real_vrs();
                        let vals = vrs.iter().map(|_| hostile_real(self.rng)).collect();
                        (vrs, vals)
                    };
                    let is_null = self.rng.below(30) == 0;
                    let p = if is_null { null() } else { vals.as_ptr() };
                    let s = (lib.fmi2SetReal)(c, vrs.as_ptr(), vrs.len(), p);
                    self.record(op, format!("{vrs:?} = {vals:?} null {is_null}"), s);
                    // a fixed parameter changed after initialisation must be refused
                    let fixed = vrs.iter().any(|vr| VARIABLES.iter().any(|v| v.vr == *vr && v.causality == Causality::Parameter));
                    if fixed && matches!(self.m, M::StepComplete) && s == OK {
                        self.tally.wrong_state.push(format!("fmi2SetReal of a fixed parameter {vrs:?} = {vals:?} after initialisation returned OK"));
                    }
                }
                Op::SetInteger => {
                    let vrs = self.real_vrs();
                    let vals = vec![7; vrs.len()];
                    let s = (lib.fmi2SetInteger)(c, vrs.as_ptr(), vrs.len(), vals.as_ptr());
                    self.record(op, format!("{vrs:?}"), s);
                }
                Op::SetBoolean => {
                    let vrs: Vec<u32> = VARIABLES.iter().filter(|v| v.ty == Type::Boolean).map(|v| v.vr).chain([9999]).collect();
                    let vr = [vrs[self.rng.below(vrs.len())]];
                    let b = [self.rng.below(2) as i32];
                    let s = (lib.fmi2SetBoolean)(c, vr.as_ptr(), 1, b.as_ptr());
                    self.record(op, format!("{vr:?} = {b:?}"), s);
                }
                Op::SetString => {
                    let vr = self.real_vrs();
                    let txt = CString::new(["sand", "clay", "no_such", "/nonexistent.toml", ""][self.rng.below(5)]).unwrap();
                    let ps = vec![txt.as_ptr(); vr.len()];
                    let s = (lib.fmi2SetString)(c, vr.as_ptr(), vr.len(), ps.as_ptr());
                    self.record(op, format!("{vr:?} = {txt:?}"), s);
                }
                Op::GetState => {
                    let mut st: sys::fmi2FMUstate = null_mut();
                    let s = (lib.fmi2GetFMUstate)(c, &mut st);
                    let (m, t) = (self.m, self.time);
                    self.record(op, String::new(), s);
                    if s == OK {
                        self.states.push(Held { ptr: st, taken: Some((m, t)) });
                    }
                }
                Op::SetState => {
                    if self.states.is_empty() {
                        let s = (lib.fmi2SetFMUstate)(c, null_mut());
                        self.record(op, "NULL".into(), s);
                        return;
                    }
                    let k = self.rng.below(self.states.len());
                    let (ptr, taken) = (self.states[k].ptr, self.states[k].taken);
                    let s = (lib.fmi2SetFMUstate)(c, ptr);
                    self.record(op, format!("state {k} taken in {taken:?}"), s);
                    if s == OK {
                        match taken {
                            Some((m, t)) => {
                                self.m = m;
                                self.time = t;
                            }
                            None => self.m = M::Unknown,
                        }
                    }
                }
                Op::FreeState => {
                    if !self.states.is_empty() {
                        let k = self.rng.below(self.states.len());
                        let mut p = self.states.swap_remove(k).ptr;
                        let s = (lib.fmi2FreeFMUstate)(c, &mut p);
                        self.record(op, format!("state {k}"), s);
                    }
                }
                Op::Bytes => self.bytes(),
                Op::DoStep => {
                    let t = if self.rng.below(8) == 0 { hostile_real(self.rng) } else { self.time };
                    // short steps, and the hostile ones (a huge step must be refused, not taken)
                    let h = match self.rng.below(14) {
                        0 => f64::NAN,
                        1 => f64::INFINITY,
                        2 => 1e30,
                        3 => 1e-300,
                        4 => 0.0,
                        5 => -0.01,
                        _ => 0.001 + 0.03 * self.rng.unit(),
                    };
                    let s = (lib.fmi2DoStep)(c, t, h, 0);
                    self.record(op, format!("t {t} h {h}"), s);
                    if s == OK {
                        self.tally.steps += 1;
                        if (t - self.time).abs() > 1e-9 * (1.0 + self.time.abs()) {
                            self.tally.wrong_time.push(format!("fmi2DoStep(t = {t}) accepted at time {}", self.time));
                        }
                        self.time = t + h;
                    }
                }
                Op::CancelStep => {
                    let s = (lib.fmi2CancelStep)(c);
                    self.record(op, String::new(), s);
                }
                Op::GetStatus => {
                    let mut r = 0.0;
                    let mut b = 0;
                    let (s1, s2) = if self.rng.below(2) == 0 {
                        ((lib.fmi2GetRealStatus)(c, sys::fmi2StatusKind_fmi2LastSuccessfulTime, &mut r), OK)
                    } else {
                        ((lib.fmi2GetBooleanStatus)(c, sys::fmi2StatusKind_fmi2Terminated, &mut b), OK)
                    };
                    let _ = s2;
                    self.record(op, String::new(), s1);
                    if s1 == OK && !r.is_finite() {
                        self.tally.nan_ok.push(format!("fmi2GetRealStatus = {r}"));
                    }
                }
                Op::Derivative => {
                    let s = (lib.fmi2GetDirectionalDerivative)(c, null(), 0, null(), 0, null(), null_mut());
                    self.record(op, String::new(), s);
                }
            }
        }
    }

    /// Serialize a held state, then read back the bytes as they are, damaged,
    /// or damaged and re-sealed; a state read back joins the held states.
    fn bytes(&mut self) {
        let lib = library();
        let c = self.c;
        // SAFETY: as in `step`.
        unsafe {
            if let Some(h) = self.states.last() {
                let (ptr, taken) = (h.ptr, h.taken);
                let mut size = 0usize;
                let s = (lib.fmi2SerializedFMUstateSize)(c, ptr, &mut size);
                self.record(Op::Bytes, "size".into(), s);
                if s == OK {
                    let mut buf = vec![0u8; size];
                    let s = (lib.fmi2SerializeFMUstate)(c, ptr, buf.as_mut_ptr() as *mut sys::fmi2Byte, size);
                    self.record(Op::Bytes, "serialize".into(), s);
                    if s == OK {
                        if let Some((m, t)) = taken {
                            self.good_bytes = Some((buf, m, t));
                        }
                    }
                }
            }
            let Some((good, m, t)) = self.good_bytes.clone() else { return };
            let mut bytes = good;
            let how = self.rng.below(4);
            let known = how == 0;
            if how >= 1 {
                let r = payload_range(&bytes);
                for _ in 0..1 + self.rng.below(3) {
                    let at = r.start + self.rng.below(r.len().saturating_sub(8).max(1));
                    let v = hostile_real(self.rng).to_le_bytes();
                    let end = (at + 8).min(r.end);
                    bytes[at..end].copy_from_slice(&v[..end - at]);
                }
                if how >= 2 {
                    reseal(&mut bytes);
                }
            }
            let len = if self.rng.below(10) == 0 { bytes.len() / 2 } else { bytes.len() };
            let mut st: sys::fmi2FMUstate = null_mut();
            let s = (lib.fmi2DeSerializeFMUstate)(c, bytes.as_ptr() as *const sys::fmi2Byte, len, &mut st);
            self.record(Op::Bytes, format!("deserialize how {how} len {len}/{}", bytes.len()), s);
            if s == OK {
                self.tally.states_taken += 1;
                self.states.push(Held { ptr: st, taken: known.then_some((m, t)) });
            } else {
                self.tally.states_refused += 1;
            }
        }
    }
}

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

#[test]
fn random_call_sequences_through_the_c_abi() {
    let sequences = env("FMU_FUZZ_SEQUENCES", 200) as usize;
    let seed = env("FMU_FUZZ_SEED", 0x0f00_d22e);
    let lib = library();
    let guid = CString::new(unpacked().guid.clone()).unwrap();
    let res = resource_uri();
    let progress = Arc::new(AtomicU64::new(0));
    let current = Arc::new(Mutex::new(String::new()));
    {
        // no call may take this long: a hang ends the test process with the sequence that hung
        let (progress, current) = (progress.clone(), current.clone());
        std::thread::spawn(move || {
            let mut last = (u64::MAX, Instant::now());
            loop {
                std::thread::sleep(Duration::from_millis(500));
                let p = progress.load(Ordering::Relaxed);
                if p != last.0 {
                    last = (p, Instant::now());
                } else if last.1.elapsed() > Duration::from_secs(60) {
                    eprintln!("fuzz: no progress for 60 s (hang) in {}", current.lock().unwrap());
                    std::process::abort();
                }
            }
        });
    }
    let mut rng = Lcg(seed);
    let mut tally = Tally::default();
    let t0 = Instant::now();
    for q in 0..sequences {
        let log: Arc<Log> = Arc::new(Mutex::new(Vec::new()));
        // SAFETY: the FMU calls the logger with its five fixed arguments only (see fmu_abi::Slave).
        let cb: sys::fmi2CallbackLogger = Some(unsafe {
            std::mem::transmute::<
                unsafe extern "C" fn(sys::fmi2ComponentEnvironment, sys::fmi2String, sys::fmi2Status, sys::fmi2String, sys::fmi2String),
                unsafe extern "C" fn(sys::fmi2ComponentEnvironment, sys::fmi2String, sys::fmi2Status, sys::fmi2String, sys::fmi2String, ...),
            >(logger)
        });
        let callbacks = sys::fmi2CallbackFunctions {
            logger: cb,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: Arc::as_ptr(&log) as *mut c_void,
        };
        let name = CString::new(format!("fuzz-{q}")).unwrap();
        // SAFETY: valid strings and callbacks that outlive the instance.
        let c = unsafe { (lib.fmi2Instantiate)(name.as_ptr(), sys::fmi2Type_fmi2CoSimulation, guid.as_ptr(), res.as_ptr(), &callbacks, 0, (rng.below(4) == 0) as i32) };
        assert!(!c.is_null(), "fmi2Instantiate: {:?}", log.lock().unwrap());
        let mut seq = Seq {
            rng: &mut rng,
            c,
            m: M::Instantiated,
            time: 0.0,
            stop: None,
            states: Vec::new(),
            good_bytes: None,
            log: log.clone(),
            tally: &mut tally,
            trace: Vec::new(),
        };
        let calls = 20 + seq.rng.below(40);
        for k in 0..calls {
            *current.lock().unwrap() = format!("sequence {q}, call {k}: {:?}", seq.trace.last());
            seq.step();
            progress.fetch_add(1, Ordering::Relaxed);
            if seq.m == M::Unknown {
                // a state of unknown origin was taken: back to a known state
                // SAFETY: live instance.
                let s = unsafe { (lib.fmi2Reset)(c) };
                seq.record(Op::Reset, "resync".into(), s);
                seq.m = if s == OK { M::Instantiated } else { M::Unknown };
            }
            log.lock().unwrap().clear();
        }
        for h in std::mem::take(&mut seq.states) {
            let mut p = h.ptr;
            // SAFETY: a state this instance returned, freed once.
            let s = unsafe { (lib.fmi2FreeFMUstate)(c, &mut p) };
            seq.record(Op::FreeState, "at the end".into(), s);
        }
        // SAFETY: freed once; no call on `c` follows.
        unsafe { (lib.fmi2FreeInstance)(c) };
        tally.sequences += 1;
    }
    eprintln!(
        "fuzz: {} sequences, {} calls ({} OK/warning, {} errors, {} steps; {} states read back, {} refused) in {:.1} s; \
         fatal {}, accepted in a wrong state {}, non-finite with OK {}, wrong communication point {}",
        tally.sequences,
        tally.calls,
        tally.ok,
        tally.errors,
        tally.steps,
        tally.states_taken,
        tally.states_refused,
        t0.elapsed().as_secs_f64(),
        tally.fatal.len(),
        tally.wrong_state.len(),
        tally.nan_ok.len(),
        tally.wrong_time.len()
    );
    assert!(tally.fatal.is_empty(), "fmi2Fatal: {:#?}", &tally.fatal[..tally.fatal.len().min(3)]);
    assert!(tally.wrong_state.is_empty(), "accepted in a wrong state: {:#?}", &tally.wrong_state[..tally.wrong_state.len().min(5)]);
    assert!(tally.nan_ok.is_empty(), "non-finite with fmi2OK: {:#?}", &tally.nan_ok[..tally.nan_ok.len().min(5)]);
    assert!(tally.wrong_time.is_empty(), "{:#?}", tally.wrong_time);
    assert!(tally.steps > sequences / 4, "the sequences must reach stepping: {} steps", tally.steps);
}
