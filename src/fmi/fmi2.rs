//! The FMI 2.0 C interface as Rust types: the platform types of
//! `fmi2TypesPlatform.h` and the function types of `fmi2FunctionTypes.h`
//! (FMI 2.0.x, Modelica Association), spelled as bindgen spells them so that
//! `fmi-sys` (the fmi-rs bindings, generated from the standard's headers)
//! can check them: `cargo check --features check-fmi-sys` compiles every
//! exported function against both this file and `fmi-sys` (it needs libclang;
//! `.ci/run` runs it). The FMI 2.0 ABI is frozen, so the build itself needs
//! no code generation.

#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]

use std::ffi::{c_char, c_double, c_int, c_uint, c_void};

pub type fmi2Component = *mut c_void;
pub type fmi2ComponentEnvironment = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
pub type fmi2Real = c_double;
pub type fmi2Integer = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2Char = c_char;
pub type fmi2String = *const fmi2Char;
pub type fmi2Byte = c_char;

pub const fmi2True: u32 = 1;
pub const fmi2False: u32 = 0;
pub const fmi2TypesPlatform: &[u8; 8] = b"default\0";
pub const fmi2Version: &[u8; 4] = b"2.0\0";

pub type fmi2Status = c_uint;
pub const fmi2Status_fmi2OK: fmi2Status = 0;
pub const fmi2Status_fmi2Warning: fmi2Status = 1;
pub const fmi2Status_fmi2Discard: fmi2Status = 2;
pub const fmi2Status_fmi2Error: fmi2Status = 3;
pub const fmi2Status_fmi2Fatal: fmi2Status = 4;
pub const fmi2Status_fmi2Pending: fmi2Status = 5;

pub type fmi2Type = c_uint;
pub const fmi2Type_fmi2ModelExchange: fmi2Type = 0;
pub const fmi2Type_fmi2CoSimulation: fmi2Type = 1;

pub type fmi2StatusKind = c_uint;
pub const fmi2StatusKind_fmi2DoStepStatus: fmi2StatusKind = 0;
pub const fmi2StatusKind_fmi2PendingStatus: fmi2StatusKind = 1;
pub const fmi2StatusKind_fmi2LastSuccessfulTime: fmi2StatusKind = 2;
pub const fmi2StatusKind_fmi2Terminated: fmi2StatusKind = 3;

pub type fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        componentEnvironment: fmi2ComponentEnvironment,
        instanceName: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    ),
>;
pub type fmi2CallbackAllocateMemory = Option<unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void>;
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(obj: *mut c_void)>;
pub type fmi2StepFinished = Option<unsafe extern "C" fn(componentEnvironment: fmi2ComponentEnvironment, status: fmi2Status)>;

#[repr(C)]
#[derive(Debug, Copy, Clone)]
pub struct fmi2CallbackFunctions {
    pub logger: fmi2CallbackLogger,
    pub allocateMemory: fmi2CallbackAllocateMemory,
    pub freeMemory: fmi2CallbackFreeMemory,
    pub stepFinished: fmi2StepFinished,
    pub componentEnvironment: fmi2ComponentEnvironment,
}

type C = fmi2Component;
type Vr = *const fmi2ValueReference;
type St = fmi2Status;

pub type fmi2GetTypesPlatformTYPE = Option<unsafe extern "C" fn() -> *const c_char>;
pub type fmi2GetVersionTYPE = Option<unsafe extern "C" fn() -> *const c_char>;
pub type fmi2SetDebugLoggingTYPE = Option<unsafe extern "C" fn(C, fmi2Boolean, usize, *const fmi2String) -> St>;
pub type fmi2InstantiateTYPE = Option<
    unsafe extern "C" fn(fmi2String, fmi2Type, fmi2String, fmi2String, *const fmi2CallbackFunctions, fmi2Boolean, fmi2Boolean) -> C,
>;
pub type fmi2FreeInstanceTYPE = Option<unsafe extern "C" fn(C)>;
pub type fmi2SetupExperimentTYPE = Option<unsafe extern "C" fn(C, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> St>;
pub type fmi2EnterInitializationModeTYPE = Option<unsafe extern "C" fn(C) -> St>;
pub type fmi2ExitInitializationModeTYPE = Option<unsafe extern "C" fn(C) -> St>;
pub type fmi2TerminateTYPE = Option<unsafe extern "C" fn(C) -> St>;
pub type fmi2ResetTYPE = Option<unsafe extern "C" fn(C) -> St>;
pub type fmi2GetRealTYPE = Option<unsafe extern "C" fn(C, Vr, usize, *mut fmi2Real) -> St>;
pub type fmi2GetIntegerTYPE = Option<unsafe extern "C" fn(C, Vr, usize, *mut fmi2Integer) -> St>;
pub type fmi2GetBooleanTYPE = Option<unsafe extern "C" fn(C, Vr, usize, *mut fmi2Boolean) -> St>;
pub type fmi2GetStringTYPE = Option<unsafe extern "C" fn(C, Vr, usize, *mut fmi2String) -> St>;
pub type fmi2SetRealTYPE = Option<unsafe extern "C" fn(C, Vr, usize, *const fmi2Real) -> St>;
pub type fmi2SetIntegerTYPE = Option<unsafe extern "C" fn(C, Vr, usize, *const fmi2Integer) -> St>;
pub type fmi2SetBooleanTYPE = Option<unsafe extern "C" fn(C, Vr, usize, *const fmi2Boolean) -> St>;
pub type fmi2SetStringTYPE = Option<unsafe extern "C" fn(C, Vr, usize, *const fmi2String) -> St>;
pub type fmi2GetFMUstateTYPE = Option<unsafe extern "C" fn(C, *mut fmi2FMUstate) -> St>;
pub type fmi2SetFMUstateTYPE = Option<unsafe extern "C" fn(C, fmi2FMUstate) -> St>;
pub type fmi2FreeFMUstateTYPE = Option<unsafe extern "C" fn(C, *mut fmi2FMUstate) -> St>;
pub type fmi2SerializedFMUstateSizeTYPE = Option<unsafe extern "C" fn(C, fmi2FMUstate, *mut usize) -> St>;
pub type fmi2SerializeFMUstateTYPE = Option<unsafe extern "C" fn(C, fmi2FMUstate, *mut fmi2Byte, usize) -> St>;
pub type fmi2DeSerializeFMUstateTYPE = Option<unsafe extern "C" fn(C, *const fmi2Byte, usize, *mut fmi2FMUstate) -> St>;
pub type fmi2GetDirectionalDerivativeTYPE =
    Option<unsafe extern "C" fn(C, Vr, usize, Vr, usize, *const fmi2Real, *mut fmi2Real) -> St>;
pub type fmi2SetRealInputDerivativesTYPE = Option<unsafe extern "C" fn(C, Vr, usize, *const fmi2Integer, *const fmi2Real) -> St>;
pub type fmi2GetRealOutputDerivativesTYPE = Option<unsafe extern "C" fn(C, Vr, usize, *const fmi2Integer, *mut fmi2Real) -> St>;
pub type fmi2DoStepTYPE = Option<unsafe extern "C" fn(C, fmi2Real, fmi2Real, fmi2Boolean) -> St>;
pub type fmi2CancelStepTYPE = Option<unsafe extern "C" fn(C) -> St>;
pub type fmi2GetStatusTYPE = Option<unsafe extern "C" fn(C, fmi2StatusKind, *mut fmi2Status) -> St>;
pub type fmi2GetRealStatusTYPE = Option<unsafe extern "C" fn(C, fmi2StatusKind, *mut fmi2Real) -> St>;
pub type fmi2GetIntegerStatusTYPE = Option<unsafe extern "C" fn(C, fmi2StatusKind, *mut fmi2Integer) -> St>;
pub type fmi2GetBooleanStatusTYPE = Option<unsafe extern "C" fn(C, fmi2StatusKind, *mut fmi2Boolean) -> St>;
pub type fmi2GetStringStatusTYPE = Option<unsafe extern "C" fn(C, fmi2StatusKind, *mut fmi2String) -> St>;
