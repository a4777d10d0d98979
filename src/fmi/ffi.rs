//! The exported FMI 2.0 Co-Simulation functions: the crate's only `extern "C"`
//! and `unsafe` code.
//!
//! Every entry runs under [`guard`] (`catch_unwind`: a panic never crosses the
//! ABI; it turns into fmi2Fatal), checks its instance pointer, turns raw
//! arrays into slices once, and hands them to the safe
//! [`Instance`](super::instance::Instance) through [`with_instance`], which
//! checks the call against the state machine. Signatures are checked at
//! compile time against the standard's function types ([`super::fmi2`], and
//! with the `check-fmi-sys` feature also against `fmi-sys`).

#![allow(unsafe_code)]
#![allow(non_snake_case)]
#![deny(unsafe_op_in_unsafe_fn)]

use super::instance::{variable_name, FmuState, Instance, InstantiateArgs, Message};
use super::machine::{Call, Status};
use super::fmi2 as sys;
use std::borrow::Cow;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr::null_mut;
use std::sync::Mutex;

const INSTANCE_TAG: u64 = 0x6d75_646c_696e_6549; // "mudlineI"
const STATE_TAG: u64 = 0x6d75_646c_696e_6553; // "mudlineS"

/// The master's logger, copied from `fmi2CallbackFunctions` at instantiation.
struct Logger {
    callback: sys::fmi2CallbackLogger,
    env: sys::fmi2ComponentEnvironment,
    name: CString,
}

impl Logger {
    fn emit(&self, m: &Message) {
        let Some(cb) = self.callback else { return };
        // The logger is printf-like: '%' is doubled so that a master that formats
        // prints it once; no variadic arguments are passed.
        let text = CString::new(m.text.replace('\0', " ").replace('%', "%%")).unwrap_or_default();
        let category = CString::new(m.category.name()).unwrap_or_default();
        // SAFETY: `cb` is the logger the master gave to fmi2Instantiate, called with
        // the environment pointer it gave and NUL-terminated strings that outlive
        // the call; the format string has no conversion specifications, so no
        // variadic arguments are read.
        unsafe { cb(self.env, self.name.as_ptr(), status_code(m.status), category.as_ptr(), text.as_ptr()) }
    }
}

/// What an `fmi2Component` points to.
struct Handle {
    tag: u64,
    logger: Logger,
    inner: Mutex<Instance>,
}

/// What an `fmi2FMUstate` points to.
struct StateBox {
    tag: u64,
    state: FmuState,
}

fn status_code(s: Status) -> sys::fmi2Status {
    match s {
        Status::Ok => sys::fmi2Status_fmi2OK,
        Status::Warning => sys::fmi2Status_fmi2Warning,
        Status::Discard => sys::fmi2Status_fmi2Discard,
        Status::Error => sys::fmi2Status_fmi2Error,
        Status::Fatal => sys::fmi2Status_fmi2Fatal,
    }
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".into()
    }
}

/// Runs an entry's body; a panic that escapes it returns `fallback`.
fn guard<T>(fallback: T, f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(fallback)
}

/// The handle behind an instance pointer, if it looks like one of ours.
///
/// # Safety
/// `c` is null or a pointer returned by our `fmi2Instantiate` and not yet
/// passed to `fmi2FreeInstance` (the FMI contract of every instance function).
unsafe fn handle<'a>(c: sys::fmi2Component) -> Option<&'a Handle> {
    if c.is_null() || !(c as *const Handle).is_aligned() {
        return None;
    }
    // SAFETY: by the function's contract `c` is a live leaked `Box<Handle>`; only
    // shared access is taken (the instance itself sits behind a Mutex); the tag
    // check catches some misuse.
    let h = unsafe { &*(c as *const Handle) };
    (h.tag == INSTANCE_TAG).then_some(h)
}

/// Locks the instance, runs `f` through the state machine under
/// `catch_unwind`, then hands the messages to the master's logger.
fn with_instance(
    c: sys::fmi2Component,
    call: Call,
    args: impl FnOnce() -> String,
    f: impl FnOnce(&mut Instance) -> Status,
) -> sys::fmi2Status {
    guard(sys::fmi2Status_fmi2Fatal, || {
        // SAFETY: `c` is the master's instance pointer (contract of every entry).
        let Some(h) = (unsafe { handle(c) }) else { return sys::fmi2Status_fmi2Error };
        let mut inst = h.inner.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        let status = match catch_unwind(AssertUnwindSafe(|| inst.call(call, args, f))) {
            Ok(s) => s,
            Err(p) => inst.fatal(call, &panic_text(p.as_ref())),
        };
        let messages = inst.take_messages();
        drop(inst);
        for m in &messages {
            h.logger.emit(m);
        }
        status_code(status)
    })
}

/// A C array as a slice: `Some(&[])` for n = 0, `None` for NULL (or
/// misaligned) with n > 0.
///
/// # Safety
/// A non-null `p` points to `n` initialised elements of `T` that stay valid
/// and unwritten for the call (the FMI argument contract).
unsafe fn slice_in<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() || !p.is_aligned() {
        return None;
    }
    // SAFETY: guaranteed by the function's contract.
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

/// A C output array as a mutable slice (as [`slice_in`]).
///
/// # Safety
/// A non-null `p` points to `n` writable elements of `T`, not aliased by any
/// other argument of the call.
unsafe fn slice_out<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() || !p.is_aligned() {
        return None;
    }
    // SAFETY: guaranteed by the function's contract.
    Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// A C string as text (lossy), `None` for NULL.
///
/// # Safety
/// A non-null `p` is a NUL-terminated string valid for the call.
unsafe fn text<'a>(p: *const c_char) -> Option<Cow<'a, str>> {
    if p.is_null() {
        return None;
    }
    // SAFETY: guaranteed by the function's contract.
    Some(unsafe { CStr::from_ptr(p) }.to_string_lossy())
}

/// A C string as UTF-8 text, `None` for NULL or invalid UTF-8.
///
/// # Safety
/// As [`text`].
unsafe fn utf8<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        return None;
    }
    // SAFETY: guaranteed by the function's contract.
    unsafe { CStr::from_ptr(p) }.to_str().ok()
}

/// The state box behind an `fmi2FMUstate`, if it looks like one of ours.
///
/// # Safety
/// `s` is null or a pointer returned by our `fmi2GetFMUstate` /
/// `fmi2DeSerializeFMUstate` and not yet freed, not used concurrently.
unsafe fn state_box<'a>(s: sys::fmi2FMUstate) -> Option<&'a mut StateBox> {
    if s.is_null() || !(s as *const StateBox).is_aligned() {
        return None;
    }
    // SAFETY: guaranteed by the function's contract; the tag check catches some misuse.
    let b = unsafe { &mut *(s as *mut StateBox) };
    (b.tag == STATE_TAG).then_some(b)
}

fn shown<T: std::fmt::Debug>(vals: &Option<T>) -> String {
    vals.as_ref().map(|v| format!("{v:?}")).unwrap_or_else(|| "NULL".into())
}

fn names(vrs: Option<&[u32]>) -> String {
    match vrs {
        Some(v) => v.iter().map(|r| format!("{r}:{}", variable_name(*r))).collect::<Vec<_>>().join(", "),
        None => "NULL".into(),
    }
}

// ---- compile-time signature checks against the standard's types ----------

/// Each exported function, assigned to the standard's function type `$t::<name>TYPE`.
macro_rules! check_signatures {
    ($t:path) => {
        const _: () = {
            use $t as t;
            let _: t::fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
            let _: t::fmi2GetVersionTYPE = Some(fmi2GetVersion);
            let _: t::fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
            let _: t::fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
            let _: t::fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
            let _: t::fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
            let _: t::fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
            let _: t::fmi2TerminateTYPE = Some(fmi2Terminate);
            let _: t::fmi2ResetTYPE = Some(fmi2Reset);
            let _: t::fmi2GetRealTYPE = Some(fmi2GetReal);
            let _: t::fmi2GetIntegerTYPE = Some(fmi2GetInteger);
            let _: t::fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
            let _: t::fmi2GetStringTYPE = Some(fmi2GetString);
            let _: t::fmi2SetRealTYPE = Some(fmi2SetReal);
            let _: t::fmi2SetIntegerTYPE = Some(fmi2SetInteger);
            let _: t::fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
            let _: t::fmi2SetStringTYPE = Some(fmi2SetString);
            let _: t::fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
            let _: t::fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
            let _: t::fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
            let _: t::fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
            let _: t::fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
            let _: t::fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
            let _: t::fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
            let _: t::fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
            let _: t::fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
            let _: t::fmi2DoStepTYPE = Some(fmi2DoStep);
            let _: t::fmi2CancelStepTYPE = Some(fmi2CancelStep);
            let _: t::fmi2GetStatusTYPE = Some(fmi2GetStatus);
            let _: t::fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
            let _: t::fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
            let _: t::fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
            let _: t::fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);
        };
    };
}
check_signatures!(super::fmi2);
const _: sys::fmi2InstantiateTYPE = Some(fmi2Instantiate);
#[cfg(feature = "check-fmi-sys")]
check_signatures!(fmi_sys::fmi2);
// fmi2Instantiate's callback struct is a type of each crate: same layout and constants.
#[cfg(feature = "check-fmi-sys")]
const _: () = {
    use fmi_sys::fmi2 as f;
    use std::mem::{align_of, offset_of, size_of};
    type Ours = sys::fmi2CallbackFunctions;
    type Theirs = f::fmi2CallbackFunctions;
    assert!(size_of::<Ours>() == size_of::<Theirs>() && align_of::<Ours>() == align_of::<Theirs>());
    assert!(offset_of!(Ours, logger) == offset_of!(Theirs, logger));
    assert!(offset_of!(Ours, allocateMemory) == offset_of!(Theirs, allocateMemory));
    assert!(offset_of!(Ours, freeMemory) == offset_of!(Theirs, freeMemory));
    assert!(offset_of!(Ours, stepFinished) == offset_of!(Theirs, stepFinished));
    assert!(offset_of!(Ours, componentEnvironment) == offset_of!(Theirs, componentEnvironment));
    let _: f::fmi2CallbackLogger = None::<unsafe extern "C" fn(sys::fmi2ComponentEnvironment, sys::fmi2String, sys::fmi2Status, sys::fmi2String, sys::fmi2String, ...)>;
    assert!(sys::fmi2Status_fmi2OK == f::fmi2Status_fmi2OK && sys::fmi2Status_fmi2Warning == f::fmi2Status_fmi2Warning);
    assert!(sys::fmi2Status_fmi2Discard == f::fmi2Status_fmi2Discard && sys::fmi2Status_fmi2Error == f::fmi2Status_fmi2Error);
    assert!(sys::fmi2Status_fmi2Fatal == f::fmi2Status_fmi2Fatal && sys::fmi2Status_fmi2Pending == f::fmi2Status_fmi2Pending);
    assert!(sys::fmi2Type_fmi2CoSimulation == f::fmi2Type_fmi2CoSimulation);
    assert!(sys::fmi2StatusKind_fmi2LastSuccessfulTime == f::fmi2StatusKind_fmi2LastSuccessfulTime);
    assert!(sys::fmi2StatusKind_fmi2Terminated == f::fmi2StatusKind_fmi2Terminated);
    assert!(sys::fmi2True == f::fmi2True && sys::fmi2False == f::fmi2False);
};

// ---- common functions -------------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    sys::fmi2TypesPlatform.as_ptr() as *const c_char
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    sys::fmi2Version.as_ptr() as *const c_char
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: sys::fmi2Component,
    loggingOn: sys::fmi2Boolean,
    nCategories: usize,
    categories: *const sys::fmi2String,
) -> sys::fmi2Status {
    guard(sys::fmi2Status_fmi2Fatal, || {
        // SAFETY: FMI contract: `categories` holds nCategories strings valid for the call.
        let cats: Option<Vec<Option<&str>>> =
            unsafe { slice_in(categories, nCategories) }.map(|s| s.iter().map(|p| unsafe { utf8(*p) }).collect());
        let on = loggingOn != 0;
        with_instance(
            c,
            Call::SetDebugLogging,
            || format!("loggingOn = {on}, categories = {}", shown(&cats)),
            |inst| match &cats {
                Some(v) => inst.set_debug_logging(on, v),
                None => inst.null_argument("fmi2SetDebugLogging", "categories"),
            },
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: sys::fmi2String,
    fmuType: sys::fmi2Type,
    fmuGUID: sys::fmi2String,
    fmuResourceLocation: sys::fmi2String,
    functions: *const sys::fmi2CallbackFunctions,
    visible: sys::fmi2Boolean,
    loggingOn: sys::fmi2Boolean,
) -> sys::fmi2Component {
    let _ = visible; // no user interface
    guard(null_mut(), || {
        let callbacks = if functions.is_null() || !functions.is_aligned() {
            None
        } else {
            // SAFETY: a non-null `functions` points to the master's callback struct
            // (FMI contract); it is copied, so later changes by the master do not matter.
            Some(unsafe { *functions })
        };
        // SAFETY: FMI contract: the string arguments are NULL or NUL-terminated.
        let name = unsafe { text(instanceName) };
        let logger = Logger {
            callback: callbacks.and_then(|f| f.logger),
            env: callbacks.map(|f| f.componentEnvironment).unwrap_or(null_mut()),
            name: CString::new(name.as_deref().unwrap_or("?").replace('\0', "")).unwrap_or_default(),
        };
        // SAFETY: as for instanceName.
        let guid = unsafe { text(fmuGUID) };
        // SAFETY: as for instanceName.
        let resources = unsafe { text(fmuResourceLocation) };
        let args = InstantiateArgs {
            instance_name: name.as_deref(),
            co_simulation: fmuType == sys::fmi2Type_fmi2CoSimulation,
            guid: guid.as_deref(),
            resource_location: resources.as_deref(),
            logging_on: loggingOn != 0,
        };
        match Instance::instantiate(&args) {
            Ok(mut inst) => {
                let messages = inst.take_messages();
                for m in &messages {
                    logger.emit(m);
                }
                let h = Box::new(Handle { tag: INSTANCE_TAG, logger, inner: Mutex::new(inst) });
                Box::into_raw(h) as sys::fmi2Component
            }
            Err(text) => {
                logger.emit(&Message {
                    status: Status::Error,
                    category: super::variables::LogCategory::StatusError,
                    text,
                });
                null_mut()
            }
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: sys::fmi2Component) {
    guard((), || {
        // SAFETY: `c` is the master's instance pointer.
        if unsafe { handle(c) }.is_none() {
            return;
        }
        // SAFETY: `handle` accepted `c`, so it is our leaked Box<Handle>; the master
        // gives up the pointer with this call, so ownership is taken back once.
        let mut h = unsafe { Box::from_raw(c as *mut Handle) };
        h.tag = 0;
        let mut inst = h.inner.lock().unwrap_or_else(|p| p.into_inner());
        if inst.state() != super::machine::State::Fatal {
            // logs the call; freeing goes ahead in every state
            let _ = inst.call(Call::FreeInstance, String::new, |_| Status::Ok);
        }
        let messages = inst.take_messages();
        drop(inst);
        for m in &messages {
            h.logger.emit(m);
        }
        drop(h);
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: sys::fmi2Component,
    toleranceDefined: sys::fmi2Boolean,
    tolerance: sys::fmi2Real,
    startTime: sys::fmi2Real,
    stopTimeDefined: sys::fmi2Boolean,
    stopTime: sys::fmi2Real,
) -> sys::fmi2Status {
    let tol = (toleranceDefined != 0).then_some(tolerance);
    let stop = (stopTimeDefined != 0).then_some(stopTime);
    with_instance(
        c,
        Call::SetupExperiment,
        || format!("tolerance = {tol:?}, startTime = {startTime}, stopTime = {stop:?}"),
        |inst| inst.setup_experiment(tol, startTime, stop),
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: sys::fmi2Component) -> sys::fmi2Status {
    with_instance(c, Call::EnterInitializationMode, String::new, |inst| inst.enter_initialization_mode())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: sys::fmi2Component) -> sys::fmi2Status {
    with_instance(c, Call::ExitInitializationMode, String::new, |inst| inst.exit_initialization_mode())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: sys::fmi2Component) -> sys::fmi2Status {
    with_instance(c, Call::Terminate, String::new, |inst| inst.terminate())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: sys::fmi2Component) -> sys::fmi2Status {
    with_instance(c, Call::Reset, String::new, |inst| inst.reset())
}

// ---- getters and setters ----------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *mut sys::fmi2Real,
) -> sys::fmi2Status {
    guard(sys::fmi2Status_fmi2Fatal, || {
        // SAFETY: FMI contract: vr holds nvr references and value has room for nvr values.
        let vrs = unsafe { slice_in(vr, nvr) };
        // SAFETY: as above.
        let out = unsafe { slice_out(value, nvr) };
        with_instance(c, Call::GetReal, || names(vrs), |inst| match (vrs, out) {
            (Some(v), Some(o)) => inst.get_real(v, o),
            (None, _) => inst.null_argument("fmi2GetReal", "vr[]"),
            (_, None) => inst.null_argument("fmi2GetReal", "value[]"),
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *mut sys::fmi2Integer,
) -> sys::fmi2Status {
    guard(sys::fmi2Status_fmi2Fatal, || {
        // SAFETY: FMI contract: vr holds nvr references and value has room for nvr values.
        let vrs = unsafe { slice_in(vr, nvr) };
        // SAFETY: as above.
        let out = unsafe { slice_out(value, nvr) };
        with_instance(c, Call::GetInteger, || names(vrs), |inst| match (vrs, out) {
            (Some(v), Some(o)) => inst.get_integer(v, o),
            (None, _) => inst.null_argument("fmi2GetInteger", "vr[]"),
            (_, None) => inst.null_argument("fmi2GetInteger", "value[]"),
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *mut sys::fmi2Boolean,
) -> sys::fmi2Status {
    guard(sys::fmi2Status_fmi2Fatal, || {
        // SAFETY: FMI contract: vr holds nvr references and value has room for nvr values.
        let vrs = unsafe { slice_in(vr, nvr) };
        // SAFETY: as above.
        let out = unsafe { slice_out(value, nvr) };
        with_instance(c, Call::GetBoolean, || names(vrs), |inst| match (vrs, out) {
            (Some(v), Some(o)) => {
                let mut b = vec![false; v.len()];
                let s = inst.get_boolean(v, &mut b);
                if s <= Status::Warning {
                    for (o, b) in o.iter_mut().zip(b) {
                        *o = if b { sys::fmi2True as sys::fmi2Boolean } else { sys::fmi2False as sys::fmi2Boolean };
                    }
                }
                s
            }
            (None, _) => inst.null_argument("fmi2GetBoolean", "vr[]"),
            (_, None) => inst.null_argument("fmi2GetBoolean", "value[]"),
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *mut sys::fmi2String,
) -> sys::fmi2Status {
    guard(sys::fmi2Status_fmi2Fatal, || {
        // SAFETY: FMI contract: vr holds nvr references and value has room for nvr values.
        let vrs = unsafe { slice_in(vr, nvr) };
        // SAFETY: as above.
        let out = unsafe { slice_out(value, nvr) };
        with_instance(c, Call::GetString, || names(vrs), |inst| match (vrs, out) {
            (Some(v), Some(o)) => inst.get_string(v, o),
            (None, _) => inst.null_argument("fmi2GetString", "vr[]"),
            (_, None) => inst.null_argument("fmi2GetString", "value[]"),
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *const sys::fmi2Real,
) -> sys::fmi2Status {
    guard(sys::fmi2Status_fmi2Fatal, || {
        // SAFETY: FMI contract: vr and value hold nvr elements each.
        let vrs = unsafe { slice_in(vr, nvr) };
        // SAFETY: as above.
        let vals = unsafe { slice_in(value, nvr) };
        with_instance(
            c,
            Call::SetReal,
            || format!("{} = {}", names(vrs), shown(&vals)),
            |inst| match (vrs, vals) {
                (Some(v), Some(x)) => inst.set_real(v, x),
                (None, _) => inst.null_argument("fmi2SetReal", "vr[]"),
                (_, None) => inst.null_argument("fmi2SetReal", "value[]"),
            },
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *const sys::fmi2Integer,
) -> sys::fmi2Status {
    guard(sys::fmi2Status_fmi2Fatal, || {
        // SAFETY: FMI contract: vr and value hold nvr elements each.
        let vrs = unsafe { slice_in(vr, nvr) };
        // SAFETY: as above.
        let vals = unsafe { slice_in(value, nvr) };
        with_instance(
            c,
            Call::SetInteger,
            || format!("{} = {}", names(vrs), shown(&vals)),
            |inst| match (vrs, vals) {
                (Some(v), Some(x)) => inst.set_integer(v, x),
                (None, _) => inst.null_argument("fmi2SetInteger", "vr[]"),
                (_, None) => inst.null_argument("fmi2SetInteger", "value[]"),
            },
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *const sys::fmi2Boolean,
) -> sys::fmi2Status {
    guard(sys::fmi2Status_fmi2Fatal, || {
        // SAFETY: FMI contract: vr and value hold nvr elements each.
        let vrs = unsafe { slice_in(vr, nvr) };
        // SAFETY: as above.
        let vals: Option<Vec<bool>> = unsafe { slice_in(value, nvr) }.map(|s| s.iter().map(|b| *b != 0).collect());
        with_instance(
            c,
            Call::SetBoolean,
            || format!("{} = {}", names(vrs), shown(&vals)),
            |inst| match (vrs, &vals) {
                (Some(v), Some(x)) => inst.set_boolean(v, x),
                (None, _) => inst.null_argument("fmi2SetBoolean", "vr[]"),
                (_, None) => inst.null_argument("fmi2SetBoolean", "value[]"),
            },
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *const sys::fmi2String,
) -> sys::fmi2Status {
    guard(sys::fmi2Status_fmi2Fatal, || {
        // SAFETY: FMI contract: vr and value hold nvr elements each, the strings NUL-terminated.
        let vrs = unsafe { slice_in(vr, nvr) };
        // SAFETY: as above.
        let vals: Option<Vec<Option<&str>>> =
            unsafe { slice_in(value, nvr) }.map(|s| s.iter().map(|p| unsafe { utf8(*p) }).collect());
        with_instance(
            c,
            Call::SetString,
            || format!("{} = {}", names(vrs), shown(&vals)),
            |inst| match (vrs, &vals) {
                (Some(v), Some(x)) => inst.set_string(v, x),
                (None, _) => inst.null_argument("fmi2SetString", "vr[]"),
                (_, None) => inst.null_argument("fmi2SetString", "value[]"),
            },
        )
    })
}

// ---- FMU state -------------------------------------------------------------

/// Stores `st` in `*slot`: reuses the state box there (a state returned before
/// and not freed) or allocates a new one.
fn store_state(inst: &mut Instance, f: &str, slot: *mut sys::fmi2FMUstate, st: FmuState) -> Status {
    if slot.is_null() || !slot.is_aligned() {
        return inst.null_argument(f, "FMUstate");
    }
    // SAFETY: `slot` is the master's non-null, aligned fmi2FMUstate* out-argument.
    let current = unsafe { *slot };
    if current.is_null() {
        let b = Box::new(StateBox { tag: STATE_TAG, state: st });
        // SAFETY: as above; the new box is leaked to the master until fmi2FreeFMUstate.
        unsafe { *slot = Box::into_raw(b) as sys::fmi2FMUstate };
        return Status::Ok;
    }
    // SAFETY: a non-null *slot is a state this FMU returned before (FMI contract of
    // fmi2GetFMUstate: "points to a previously returned FMUstate").
    match unsafe { state_box(current) } {
        Some(b) => {
            b.state = st;
            Status::Ok
        }
        None => inst.bad_state_pointer(f),
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: sys::fmi2Component, FMUstate: *mut sys::fmi2FMUstate) -> sys::fmi2Status {
    with_instance(c, Call::GetFmuState, String::new, |inst| {
        let st = inst.get_fmu_state();
        store_state(inst, "fmi2GetFMUstate", FMUstate, st)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: sys::fmi2Component, FMUstate: sys::fmi2FMUstate) -> sys::fmi2Status {
    with_instance(c, Call::SetFmuState, String::new, |inst| {
        if FMUstate.is_null() {
            return inst.null_argument("fmi2SetFMUstate", "FMUstate");
        }
        // SAFETY: FMI contract: FMUstate was returned by this FMU and not freed.
        match unsafe { state_box(FMUstate) } {
            Some(b) => inst.set_fmu_state(&b.state),
            None => inst.bad_state_pointer("fmi2SetFMUstate"),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: sys::fmi2Component, FMUstate: *mut sys::fmi2FMUstate) -> sys::fmi2Status {
    with_instance(c, Call::FreeFmuState, String::new, |inst| {
        if FMUstate.is_null() || !FMUstate.is_aligned() {
            return Status::Ok; // nothing to free
        }
        // SAFETY: `FMUstate` is the master's non-null, aligned fmi2FMUstate* argument.
        let current = unsafe { *FMUstate };
        if current.is_null() {
            return Status::Ok;
        }
        // SAFETY: FMI contract: *FMUstate was returned by this FMU and not freed.
        if unsafe { state_box(current) }.is_none() {
            return inst.bad_state_pointer("fmi2FreeFMUstate");
        }
        // SAFETY: `state_box` accepted the pointer, so it is our leaked Box<StateBox>;
        // the master gives it up with this call and its slot is cleared below.
        let mut b = unsafe { Box::from_raw(current as *mut StateBox) };
        b.tag = 0;
        drop(b);
        // SAFETY: as above.
        unsafe { *FMUstate = null_mut() };
        Status::Ok
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: sys::fmi2Component,
    FMUstate: sys::fmi2FMUstate,
    size: *mut usize,
) -> sys::fmi2Status {
    with_instance(c, Call::SerializedFmuStateSize, String::new, |inst| {
        // SAFETY: FMI contract: FMUstate was returned by this FMU and not freed.
        let Some(b) = (unsafe { state_box(FMUstate) }) else {
            return inst.bad_state_pointer("fmi2SerializedFMUstateSize");
        };
        // SAFETY: FMI contract: size points to one writable size_t.
        let Some(out) = (unsafe { slice_out(size, 1) }) else {
            return inst.null_argument("fmi2SerializedFMUstateSize", "size");
        };
        match inst.serialize_fmu_state(&b.state) {
            Ok(bytes) => {
                out[0] = bytes.len();
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: sys::fmi2Component,
    FMUstate: sys::fmi2FMUstate,
    serializedState: *mut sys::fmi2Byte,
    size: usize,
) -> sys::fmi2Status {
    with_instance(c, Call::SerializeFmuState, || format!("size = {size}"), |inst| {
        // SAFETY: FMI contract: FMUstate was returned by this FMU and not freed.
        let Some(b) = (unsafe { state_box(FMUstate) }) else { return inst.bad_state_pointer("fmi2SerializeFMUstate") };
        let bytes = match inst.serialize_fmu_state(&b.state) {
            Ok(v) => v,
            Err(s) => return s,
        };
        if size != bytes.len() {
            return inst.error_size("fmi2SerializeFMUstate", size, bytes.len());
        }
        // SAFETY: FMI contract: serializedState has room for `size` bytes.
        let Some(out) = (unsafe { slice_out(serializedState as *mut u8, size) }) else {
            return inst.null_argument("fmi2SerializeFMUstate", "serializedState");
        };
        out.copy_from_slice(&bytes);
        Status::Ok
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: sys::fmi2Component,
    serializedState: *const sys::fmi2Byte,
    size: usize,
    FMUstate: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    with_instance(c, Call::DeSerializeFmuState, || format!("size = {size}"), |inst| {
        // SAFETY: FMI contract: serializedState holds `size` bytes.
        let Some(bytes) = (unsafe { slice_in(serializedState as *const u8, size) }) else {
            return inst.null_argument("fmi2DeSerializeFMUstate", "serializedState");
        };
        match inst.deserialize_fmu_state(bytes) {
            Ok(st) => store_state(inst, "fmi2DeSerializeFMUstate", FMUstate, st),
            Err(s) => s,
        }
    })
}

// ---- derivatives (not provided) ------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: sys::fmi2Component,
    vUnknown_ref: *const sys::fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const sys::fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const sys::fmi2Real,
    dvUnknown: *mut sys::fmi2Real,
) -> sys::fmi2Status {
    let _ = (vUnknown_ref, vKnown_ref, dvKnown, dvUnknown);
    with_instance(c, Call::GetDirectionalDerivative, || format!("nUnknown = {nUnknown}, nKnown = {nKnown}"), |inst| {
        inst.not_supported("fmi2GetDirectionalDerivative: not provided by this FMU (providesDirectionalDerivative = false)".into())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    order: *const sys::fmi2Integer,
    value: *const sys::fmi2Real,
) -> sys::fmi2Status {
    let _ = (vr, order, value);
    with_instance(c, Call::SetRealInputDerivatives, || format!("nvr = {nvr}"), |inst| {
        inst.not_supported(
            "fmi2SetRealInputDerivatives: this FMU holds inputs constant over a step and does not take input \
             derivatives (canInterpolateInputs = false)"
                .into(),
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    order: *const sys::fmi2Integer,
    value: *mut sys::fmi2Real,
) -> sys::fmi2Status {
    let _ = (vr, order, value);
    with_instance(c, Call::GetRealOutputDerivatives, || format!("nvr = {nvr}"), |inst| {
        inst.not_supported("fmi2GetRealOutputDerivatives: not provided by this FMU (maxOutputDerivativeOrder = 0)".into())
    })
}

// ---- stepping ----------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: sys::fmi2Component,
    currentCommunicationPoint: sys::fmi2Real,
    communicationStepSize: sys::fmi2Real,
    noSetFMUStatePriorToCurrentPoint: sys::fmi2Boolean,
) -> sys::fmi2Status {
    let _ = noSetFMUStatePriorToCurrentPoint; // states are owned by the master; nothing to drop
    with_instance(
        c,
        Call::DoStep,
        || format!("t = {currentCommunicationPoint}, H = {communicationStepSize}"),
        |inst| inst.do_step(currentCommunicationPoint, communicationStepSize),
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: sys::fmi2Component) -> sys::fmi2Status {
    with_instance(c, Call::CancelStep, String::new, |inst| {
        inst.not_supported("fmi2CancelStep: fmi2DoStep runs synchronously, so there is no step to cancel".into())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: sys::fmi2Component,
    s: sys::fmi2StatusKind,
    value: *mut sys::fmi2Status,
) -> sys::fmi2Status {
    let _ = value;
    with_instance(c, Call::GetStatus, || format!("kind = {s}"), |inst| {
        inst.status_not_available("fmi2GetStatus", &format!("status kind {s}"))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: sys::fmi2Component,
    s: sys::fmi2StatusKind,
    value: *mut sys::fmi2Real,
) -> sys::fmi2Status {
    with_instance(c, Call::GetRealStatus, || format!("kind = {s}"), |inst| {
        if s != sys::fmi2StatusKind_fmi2LastSuccessfulTime {
            return inst.status_not_available("fmi2GetRealStatus", &format!("status kind {s}"));
        }
        // SAFETY: FMI contract: value points to one writable fmi2Real.
        match unsafe { slice_out(value, 1) } {
            Some(o) => {
                o[0] = inst.last_successful_time();
                Status::Ok
            }
            None => inst.null_argument("fmi2GetRealStatus", "value"),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: sys::fmi2Component,
    s: sys::fmi2StatusKind,
    value: *mut sys::fmi2Integer,
) -> sys::fmi2Status {
    let _ = value;
    with_instance(c, Call::GetIntegerStatus, || format!("kind = {s}"), |inst| {
        inst.status_not_available("fmi2GetIntegerStatus", &format!("status kind {s}"))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: sys::fmi2Component,
    s: sys::fmi2StatusKind,
    value: *mut sys::fmi2Boolean,
) -> sys::fmi2Status {
    with_instance(c, Call::GetBooleanStatus, || format!("kind = {s}"), |inst| {
        if s != sys::fmi2StatusKind_fmi2Terminated {
            return inst.status_not_available("fmi2GetBooleanStatus", &format!("status kind {s}"));
        }
        // SAFETY: FMI contract: value points to one writable fmi2Boolean.
        match unsafe { slice_out(value, 1) } {
            Some(o) => {
                o[0] = sys::fmi2False as sys::fmi2Boolean; // the FMU never asks to end the simulation
                Status::Ok
            }
            None => inst.null_argument("fmi2GetBooleanStatus", "value"),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: sys::fmi2Component,
    s: sys::fmi2StatusKind,
    value: *mut sys::fmi2String,
) -> sys::fmi2Status {
    let _ = value;
    with_instance(c, Call::GetStringStatus, || format!("kind = {s}"), |inst| {
        inst.status_not_available("fmi2GetStringStatus", &format!("status kind {s}"))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_fatal_and_only_free_remains() {
        let g = CString::new(super::super::model_description::guid()).unwrap();
        let n = CString::new("panics").unwrap();
        // SAFETY: valid strings; NULL resources and callbacks are allowed.
        let c = unsafe {
            fmi2Instantiate(n.as_ptr(), sys::fmi2Type_fmi2CoSimulation, g.as_ptr(), std::ptr::null(), std::ptr::null(), 0, 0)
        };
        assert!(!c.is_null());
        let s = with_instance(c, Call::SetupExperiment, String::new, |_| panic!("boom"));
        assert_eq!(s, sys::fmi2Status_fmi2Fatal);
        // SAFETY: `c` is live until fmi2FreeInstance below.
        unsafe {
            assert_eq!(fmi2EnterInitializationMode(c), sys::fmi2Status_fmi2Fatal);
            assert_eq!(fmi2Reset(c), sys::fmi2Status_fmi2Fatal);
            fmi2FreeInstance(c);
        }
    }
}
