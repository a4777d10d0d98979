//! The built Spudcan.fmu, unpacked once per test process, its binary loaded
//! with libloading (each function under the standard's function type,
//! `mudline::fmi::fmi2`), and one instance driven only through the exported C
//! functions (`mod fmu_abi;` in fmu_master.rs and fmu_fuzz.rs).
//!
//! Needs the FMU: `cargo run --release -p fmu-build` (the README's test command
//! builds it first). A stale FMU (GUID differs from this build's table) fails.
#![allow(dead_code)]
#![allow(unsafe_code)]

use mudline::fmi::fmi2 as sys;
use mudline::fmi::variables::by_name;
use std::ffi::{c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::ptr::null_mut;
use std::sync::{Arc, Mutex, OnceLock};

pub const OK: sys::fmi2Status = sys::fmi2Status_fmi2OK;
pub const ERROR: sys::fmi2Status = sys::fmi2Status_fmi2Error;

/// The FMU, unpacked once per test process.
pub struct Unpacked {
    pub dir: PathBuf,
    pub guid: String,
}

pub fn fmu_path() -> PathBuf {
    if let Some(p) = std::env::var_os("SPUDCAN_FMU") {
        return PathBuf::from(p);
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let target = std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"));
    let target = if target.is_absolute() { target } else { root.join(target) };
    target.join("fmu/Spudcan.fmu")
}

pub fn unpacked() -> &'static Unpacked {
    static U: OnceLock<Unpacked> = OnceLock::new();
    U.get_or_init(|| {
        let fmu = fmu_path();
        let file = std::fs::File::open(&fmu)
            .unwrap_or_else(|e| panic!("{}: {e}: build it with `cargo run --release -p fmu-build`", fmu.display()));
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fmu_master_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        zip::ZipArchive::new(file).expect("Spudcan.fmu is a zip").extract(&dir).expect("unzip");
        let md = std::fs::read_to_string(dir.join("modelDescription.xml")).expect("modelDescription.xml");
        let g = md.split("guid=\"").nth(1).and_then(|s| s.split('"').next()).expect("guid attribute").to_string();
        assert_eq!(
            g,
            mudline::fmi::model_description::guid(),
            "{} is stale (its GUID differs from this build's variable table): rebuild it with `cargo run --release -p fmu-build`",
            fmu.display()
        );
        Unpacked { dir, guid: g }
    })
}

/// The function type inside a standard `fmi2…TYPE` (an `Option` of it).
pub trait FnType {
    type F: Copy;
}
impl<F: Copy> FnType for Option<F> {
    type F = F;
}

/// The FMU's exported functions the tests call, resolved by name.
macro_rules! binding {
    ($($f:ident: $t:ident,)*) => {
        #[allow(non_snake_case)]
        pub struct Fmi2Binding {
            _lib: libloading::Library,
            $(pub $f: <sys::$t as FnType>::F,)*
        }
        #[allow(non_snake_case)]
        impl Fmi2Binding {
            /// SAFETY: as `libloading::Library::new`; each symbol is declared with
            /// the standard's type for its name.
            unsafe fn new(path: &Path) -> Result<Self, libloading::Error> {
                let lib = unsafe { libloading::Library::new(path) }?;
                $(let $f = *unsafe { lib.get::<<sys::$t as FnType>::F>(concat!(stringify!($f), "\0").as_bytes()) }?;)*
                Ok(Self { _lib: lib, $($f,)* })
            }
        }
    };
}
binding! {
    fmi2CancelStep: fmi2CancelStepTYPE,
    fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE,
    fmi2DoStep: fmi2DoStepTYPE,
    fmi2EnterInitializationMode: fmi2EnterInitializationModeTYPE,
    fmi2ExitInitializationMode: fmi2ExitInitializationModeTYPE,
    fmi2FreeFMUstate: fmi2FreeFMUstateTYPE,
    fmi2FreeInstance: fmi2FreeInstanceTYPE,
    fmi2GetBoolean: fmi2GetBooleanTYPE,
    fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE,
    fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE,
    fmi2GetFMUstate: fmi2GetFMUstateTYPE,
    fmi2GetInteger: fmi2GetIntegerTYPE,
    fmi2GetIntegerStatus: fmi2GetIntegerStatusTYPE,
    fmi2GetReal: fmi2GetRealTYPE,
    fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE,
    fmi2GetRealStatus: fmi2GetRealStatusTYPE,
    fmi2GetStatus: fmi2GetStatusTYPE,
    fmi2GetString: fmi2GetStringTYPE,
    fmi2GetStringStatus: fmi2GetStringStatusTYPE,
    fmi2GetTypesPlatform: fmi2GetTypesPlatformTYPE,
    fmi2GetVersion: fmi2GetVersionTYPE,
    fmi2Instantiate: fmi2InstantiateTYPE,
    fmi2Reset: fmi2ResetTYPE,
    fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE,
    fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE,
    fmi2SetBoolean: fmi2SetBooleanTYPE,
    fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE,
    fmi2SetFMUstate: fmi2SetFMUstateTYPE,
    fmi2SetInteger: fmi2SetIntegerTYPE,
    fmi2SetReal: fmi2SetRealTYPE,
    fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE,
    fmi2SetString: fmi2SetStringTYPE,
    fmi2SetupExperiment: fmi2SetupExperimentTYPE,
    fmi2Terminate: fmi2TerminateTYPE,
}

pub fn library() -> &'static Fmi2Binding {
    static L: OnceLock<Fmi2Binding> = OnceLock::new();
    L.get_or_init(|| {
        let so = unpacked().dir.join("binaries/linux64/Spudcan.so");
        // SAFETY: loading the FMU's shared library; its initialisers are Rust's, with no side effects.
        unsafe { Fmi2Binding::new(&so) }.unwrap_or_else(|e| panic!("{}: {e}", so.display()))
    })
}

pub fn resource_uri() -> CString {
    let res = unpacked().dir.join("resources");
    CString::new(format!("file://{}", res.display()).replace(' ', "%20")).unwrap()
}

/// Messages the FMU logged, reached through componentEnvironment.
pub type Log = Mutex<Vec<String>>;

pub unsafe extern "C" fn logger(
    env: sys::fmi2ComponentEnvironment,
    _name: sys::fmi2String,
    status: sys::fmi2Status,
    category: sys::fmi2String,
    message: sys::fmi2String,
) {
    // SAFETY: env is the &Log given at instantiation; the strings are the FMU's, valid for the call.
    let log = unsafe { &*(env as *const Log) };
    let cat = unsafe { CStr::from_ptr(category) }.to_string_lossy();
    let msg = unsafe { CStr::from_ptr(message) }.to_string_lossy();
    log.lock().unwrap().push(format!("{status} {cat}: {msg}"));
}

/// One instance, driven only through the C API.
pub struct Slave {
    pub lib: &'static Fmi2Binding,
    pub c: sys::fmi2Component,
    pub log: Arc<Log>,
    _callbacks: Box<sys::fmi2CallbackFunctions>,
    pub time: f64,
}

// SAFETY: an FMI 2.0 instance may be used from any one thread at a time; Slave is moved, not shared.
unsafe impl Send for Slave {}

impl Slave {
    pub fn new(name: &str) -> Slave {
        Self::try_new(name, sys::fmi2Type_fmi2CoSimulation, &unpacked().guid).expect("fmi2Instantiate returned NULL")
    }

    pub fn try_new(name: &str, kind: sys::fmi2Type, guid: &str) -> Result<Slave, Vec<String>> {
        let lib = library();
        let log: Arc<Log> = Arc::new(Mutex::new(Vec::new()));
        // SAFETY: the FMU calls the logger with exactly the five fixed arguments
        // and no variadic ones; on x86-64 SysV the non-variadic definition is
        // call-compatible.
        let cb: sys::fmi2CallbackLogger = Some(unsafe {
            std::mem::transmute::<
                unsafe extern "C" fn(sys::fmi2ComponentEnvironment, sys::fmi2String, sys::fmi2Status, sys::fmi2String, sys::fmi2String),
                unsafe extern "C" fn(sys::fmi2ComponentEnvironment, sys::fmi2String, sys::fmi2Status, sys::fmi2String, sys::fmi2String, ...),
            >(logger)
        });
        let callbacks = Box::new(sys::fmi2CallbackFunctions {
            logger: cb,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: Arc::as_ptr(&log) as *mut c_void,
        });
        let n = CString::new(name).unwrap();
        let g = CString::new(guid).unwrap();
        let r = resource_uri();
        // SAFETY: valid C strings and callbacks that outlive the instance (kept in Slave).
        let c = unsafe { (lib.fmi2Instantiate)(n.as_ptr(), kind, g.as_ptr(), r.as_ptr(), &*callbacks, 0, 0) };
        if c.is_null() {
            return Err(log.lock().unwrap().clone());
        }
        Ok(Slave { lib, c, log, _callbacks: callbacks, time: 0.0 })
    }

    pub fn logged(&self, needle: &str) -> bool {
        self.log.lock().unwrap().iter().any(|l| l.contains(needle))
    }

    pub fn messages(&self) -> Vec<String> {
        self.log.lock().unwrap().clone()
    }

    pub fn set_real(&self, name: &str, x: f64) -> sys::fmi2Status {
        let vr = [by_name(name).unwrap().vr];
        // SAFETY: one reference, one value.
        unsafe { (self.lib.fmi2SetReal)(self.c, vr.as_ptr(), 1, [x].as_ptr()) }
    }

    pub fn get_reals(&self, names: &[&str]) -> Vec<f64> {
        let vrs: Vec<u32> = names.iter().map(|n| by_name(n).unwrap().vr).collect();
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: arrays of equal length.
        let s = unsafe { (self.lib.fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        assert_eq!(s, OK, "fmi2GetReal: {:#?}", self.messages());
        out
    }

    /// Setup, spacing, initialisation.
    pub fn init(&mut self, spacing: f64) -> sys::fmi2Status {
        // SAFETY: plain calls on a live instance.
        unsafe {
            assert_eq!((self.lib.fmi2SetupExperiment)(self.c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(self.set_real("spacing", spacing), OK);
            assert_eq!((self.lib.fmi2EnterInitializationMode)(self.c), OK);
            (self.lib.fmi2ExitInitializationMode)(self.c)
        }
    }

    pub fn step(&mut self, h: f64) -> sys::fmi2Status {
        // SAFETY: plain call on a live instance.
        let s = unsafe { (self.lib.fmi2DoStep)(self.c, self.time, h, 1) };
        if s == OK {
            self.time += h;
        }
        s
    }

    /// Steps n times by h and records OUTPUTS after each step.
    pub fn run(&mut self, n: usize, h: f64) -> Vec<Vec<f64>> {
        (0..n)
            .map(|_| {
                assert_eq!(self.step(h), OK, "fmi2DoStep at t = {}: {:#?}", self.time, self.messages());
                self.get_reals(OUTPUTS)
            })
            .collect()
    }

    pub fn get_state(&self) -> sys::fmi2FMUstate {
        let mut st: sys::fmi2FMUstate = null_mut();
        // SAFETY: out-pointer to a NULL state: the FMU allocates.
        assert_eq!(unsafe { (self.lib.fmi2GetFMUstate)(self.c, &mut st) }, OK);
        st
    }

    pub fn serialize(&self, st: sys::fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        // SAFETY: st came from this FMU; the buffer has the size it asked for.
        unsafe {
            assert_eq!((self.lib.fmi2SerializedFMUstateSize)(self.c, st, &mut size), OK);
            let mut buf = vec![0u8; size];
            assert_eq!((self.lib.fmi2SerializeFMUstate)(self.c, st, buf.as_mut_ptr() as *mut sys::fmi2Byte, size), OK);
            buf
        }
    }

    pub fn free_state(&self, mut st: sys::fmi2FMUstate) {
        // SAFETY: st came from this FMU and is freed once.
        assert_eq!(unsafe { (self.lib.fmi2FreeFMUstate)(self.c, &mut st) }, OK);
        assert!(st.is_null());
    }
}

impl Drop for Slave {
    fn drop(&mut self) {
        // SAFETY: the instance is freed once, here.
        unsafe { (self.lib.fmi2FreeInstance)(self.c) };
    }
}


/// The Real outputs `Slave::run` records.
pub const OUTPUTS: &[&str] = &[
    "penetration",
    "tip_depth",
    "resistance_force",
    "resistance",
    "pore_pressure_base",
    "excess_pore_pressure_base",
    "max_excess_pore_pressure",
    "spudcan_velocity",
    "stable_time_step",
];

pub fn bits(rows: &[Vec<f64>]) -> Vec<Vec<u64>> {
    rows.iter().map(|r| r.iter().map(|x| x.to_bits()).collect()).collect()
}
