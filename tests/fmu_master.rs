//! A minimal FMI 2.0 co-simulation master in Rust: unpacks the built
//! `Spudcan.fmu`, loads `binaries/linux64/Spudcan.so` with libloading (each
//! function under the standard's function type, `mudline::fmi::fmi2`), and
//! drives it only through the exported C functions: two instances on two
//! threads, serialize/deserialize, bad calls.
//!
//! Needs the FMU: `cargo run --release -p fmu-build` (the README's test command
//! builds it first). A stale FMU (GUID differs from this build's table) fails.

#![allow(unsafe_code)]

use mudline::fmi::fmi2 as sys;
use mudline::fmi::variables::by_name;
use std::ffi::{c_char, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};
use std::sync::{Arc, Mutex, OnceLock};

const OK: sys::fmi2Status = sys::fmi2Status_fmi2OK;
const ERROR: sys::fmi2Status = sys::fmi2Status_fmi2Error;

/// The FMU, unpacked once per test process.
struct Unpacked {
    dir: PathBuf,
    guid: String,
}

fn fmu_path() -> PathBuf {
    if let Some(p) = std::env::var_os("SPUDCAN_FMU") {
        return PathBuf::from(p);
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let target = std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"));
    let target = if target.is_absolute() { target } else { root.join(target) };
    target.join("fmu/Spudcan.fmu")
}

fn unpacked() -> &'static Unpacked {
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
trait FnType {
    type F: Copy;
}
impl<F: Copy> FnType for Option<F> {
    type F = F;
}

/// The FMU's exported functions the tests call, resolved by name.
macro_rules! binding {
    ($($f:ident: $t:ident,)*) => {
        #[allow(non_snake_case)]
        struct Fmi2Binding {
            _lib: libloading::Library,
            $($f: <sys::$t as FnType>::F,)*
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
    fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE,
    fmi2DoStep: fmi2DoStepTYPE,
    fmi2EnterInitializationMode: fmi2EnterInitializationModeTYPE,
    fmi2ExitInitializationMode: fmi2ExitInitializationModeTYPE,
    fmi2FreeFMUstate: fmi2FreeFMUstateTYPE,
    fmi2FreeInstance: fmi2FreeInstanceTYPE,
    fmi2GetBoolean: fmi2GetBooleanTYPE,
    fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE,
    fmi2GetFMUstate: fmi2GetFMUstateTYPE,
    fmi2GetInteger: fmi2GetIntegerTYPE,
    fmi2GetReal: fmi2GetRealTYPE,
    fmi2GetString: fmi2GetStringTYPE,
    fmi2GetTypesPlatform: fmi2GetTypesPlatformTYPE,
    fmi2GetVersion: fmi2GetVersionTYPE,
    fmi2Instantiate: fmi2InstantiateTYPE,
    fmi2Reset: fmi2ResetTYPE,
    fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE,
    fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE,
    fmi2SetFMUstate: fmi2SetFMUstateTYPE,
    fmi2SetReal: fmi2SetRealTYPE,
    fmi2SetupExperiment: fmi2SetupExperimentTYPE,
}

fn library() -> &'static Fmi2Binding {
    static L: OnceLock<Fmi2Binding> = OnceLock::new();
    L.get_or_init(|| {
        let so = unpacked().dir.join("binaries/linux64/Spudcan.so");
        // SAFETY: loading the FMU's shared library; its initialisers are Rust's, with no side effects.
        unsafe { Fmi2Binding::new(&so) }.unwrap_or_else(|e| panic!("{}: {e}", so.display()))
    })
}

fn resource_uri() -> CString {
    let res = unpacked().dir.join("resources");
    CString::new(format!("file://{}", res.display()).replace(' ', "%20")).unwrap()
}

/// Messages the FMU logged, reached through componentEnvironment.
type Log = Mutex<Vec<String>>;

unsafe extern "C" fn logger(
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
struct Slave {
    lib: &'static Fmi2Binding,
    c: sys::fmi2Component,
    log: Arc<Log>,
    _callbacks: Box<sys::fmi2CallbackFunctions>,
    time: f64,
}

// SAFETY: an FMI 2.0 instance may be used from any one thread at a time; Slave is moved, not shared.
unsafe impl Send for Slave {}

impl Slave {
    fn new(name: &str) -> Slave {
        Self::try_new(name, sys::fmi2Type_fmi2CoSimulation, &unpacked().guid).expect("fmi2Instantiate returned NULL")
    }

    fn try_new(name: &str, kind: sys::fmi2Type, guid: &str) -> Result<Slave, Vec<String>> {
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

    fn logged(&self, needle: &str) -> bool {
        self.log.lock().unwrap().iter().any(|l| l.contains(needle))
    }

    fn messages(&self) -> Vec<String> {
        self.log.lock().unwrap().clone()
    }

    fn set_real(&self, name: &str, x: f64) -> sys::fmi2Status {
        let vr = [by_name(name).unwrap().vr];
        // SAFETY: one reference, one value.
        unsafe { (self.lib.fmi2SetReal)(self.c, vr.as_ptr(), 1, [x].as_ptr()) }
    }

    fn get_reals(&self, names: &[&str]) -> Vec<f64> {
        let vrs: Vec<u32> = names.iter().map(|n| by_name(n).unwrap().vr).collect();
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: arrays of equal length.
        let s = unsafe { (self.lib.fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        assert_eq!(s, OK, "fmi2GetReal: {:#?}", self.messages());
        out
    }

    /// Setup, spacing, initialisation.
    fn init(&mut self, spacing: f64) -> sys::fmi2Status {
        // SAFETY: plain calls on a live instance.
        unsafe {
            assert_eq!((self.lib.fmi2SetupExperiment)(self.c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(self.set_real("spacing", spacing), OK);
            assert_eq!((self.lib.fmi2EnterInitializationMode)(self.c), OK);
            (self.lib.fmi2ExitInitializationMode)(self.c)
        }
    }

    fn step(&mut self, h: f64) -> sys::fmi2Status {
        // SAFETY: plain call on a live instance.
        let s = unsafe { (self.lib.fmi2DoStep)(self.c, self.time, h, 1) };
        if s == OK {
            self.time += h;
        }
        s
    }

    /// Steps n times by h and records OUTPUTS after each step.
    fn run(&mut self, n: usize, h: f64) -> Vec<Vec<f64>> {
        (0..n)
            .map(|_| {
                assert_eq!(self.step(h), OK, "fmi2DoStep at t = {}: {:#?}", self.time, self.messages());
                self.get_reals(OUTPUTS)
            })
            .collect()
    }

    fn get_state(&self) -> sys::fmi2FMUstate {
        let mut st: sys::fmi2FMUstate = null_mut();
        // SAFETY: out-pointer to a NULL state: the FMU allocates.
        assert_eq!(unsafe { (self.lib.fmi2GetFMUstate)(self.c, &mut st) }, OK);
        st
    }

    fn serialize(&self, st: sys::fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        // SAFETY: st came from this FMU; the buffer has the size it asked for.
        unsafe {
            assert_eq!((self.lib.fmi2SerializedFMUstateSize)(self.c, st, &mut size), OK);
            let mut buf = vec![0u8; size];
            assert_eq!((self.lib.fmi2SerializeFMUstate)(self.c, st, buf.as_mut_ptr() as *mut sys::fmi2Byte, size), OK);
            buf
        }
    }

    fn free_state(&self, mut st: sys::fmi2FMUstate) {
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

const OUTPUTS: &[&str] = &[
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

fn bits(rows: &[Vec<f64>]) -> Vec<Vec<u64>> {
    rows.iter().map(|r| r.iter().map(|x| x.to_bits()).collect()).collect()
}

const SPACING: f64 = 0.4;
const H: f64 = 0.02;
const STEPS: usize = 5;

#[test]
fn exports_exactly_the_fmi_functions() {
    let so = unpacked().dir.join("binaries/linux64/Spudcan.so");
    let out = std::process::Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(&so)
        .output()
        .expect("nm (binutils) must be installed");
    assert!(out.status.success());
    let mut names: Vec<String> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2).map(|s| s.split('@').next().unwrap().to_string()))
        .collect();
    names.sort();
    let mut want: Vec<&str> = vec![
        "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate", "fmi2FreeInstance",
        "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset",
        "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger",
        "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
        "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative",
        "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus",
        "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus",
    ];
    want.sort();
    assert_eq!(names, want, "dynamic symbols of Spudcan.so (nothing from fmi-sys's logger, e.g. callback_log)");
}

#[test]
fn version_and_platform() {
    let lib = library();
    // SAFETY: the functions return static NUL-terminated strings.
    unsafe {
        assert_eq!(CStr::from_ptr((lib.fmi2GetVersion)()).to_str().unwrap(), "2.0");
        assert_eq!(CStr::from_ptr((lib.fmi2GetTypesPlatform)()).to_str().unwrap(), "default");
    }
}

#[test]
fn instantiate_refuses_wrong_guid_and_model_exchange() {
    let e = Slave::try_new("bad", sys::fmi2Type_fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}").err().expect("NULL");
    assert!(e.iter().any(|m| m.contains("does not match this binary's GUID")), "{e:#?}");
    let e = Slave::try_new("me", sys::fmi2Type_fmi2ModelExchange, &unpacked().guid).err().expect("NULL");
    assert!(e.iter().any(|m| m.contains("Co-Simulation only")), "{e:#?}");
}

#[test]
fn null_callbacks_and_null_logger_are_handled() {
    let lib = library();
    let n = CString::new("quiet").unwrap();
    let g = CString::new(unpacked().guid.clone()).unwrap();
    let r = resource_uri();
    // SAFETY: valid strings; NULL callbacks (no logger at all), then a struct with a NULL logger.
    unsafe {
        let c = (lib.fmi2Instantiate)(n.as_ptr(), sys::fmi2Type_fmi2CoSimulation, g.as_ptr(), r.as_ptr(), null(), 0, 1);
        assert!(!c.is_null());
        // an error with nobody to tell: still just a status
        assert_eq!((lib.fmi2DoStep)(c, 0.0, 0.1, 0), ERROR);
        (lib.fmi2FreeInstance)(c);
        let cb = sys::fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: null_mut(),
        };
        let c = (lib.fmi2Instantiate)(n.as_ptr(), sys::fmi2Type_fmi2CoSimulation, g.as_ptr(), r.as_ptr(), &cb, 0, 1);
        assert!(!c.is_null());
        assert_eq!((lib.fmi2EnterInitializationMode)(c), OK);
        (lib.fmi2FreeInstance)(c);
        // NULL instance pointers
        assert_eq!((lib.fmi2DoStep)(null_mut(), 0.0, 0.1, 0), ERROR);
        (lib.fmi2FreeInstance)(null_mut());
    }
}

#[test]
fn bad_arguments_are_errors_not_crashes() {
    let mut s = Slave::new("args");
    // SAFETY: deliberately NULL arrays with nvr > 0, and NULL state pointers.
    unsafe {
        let vr = [by_name("spacing").unwrap().vr];
        assert_eq!((s.lib.fmi2SetReal)(s.c, vr.as_ptr(), 1, null()), ERROR);
        assert!(s.logged("argument value[] must not be NULL"), "{:#?}", s.messages());
        assert_eq!((s.lib.fmi2Reset)(s.c), OK);
        assert_eq!((s.lib.fmi2GetReal)(s.c, null(), 3, [0.0; 3].as_mut_ptr()), ERROR); // also: wrong state
        assert_eq!((s.lib.fmi2Reset)(s.c), OK);
        let mut st: sys::fmi2FMUstate = null_mut();
        assert_eq!((s.lib.fmi2FreeFMUstate)(s.c, &mut st), OK, "freeing a NULL state is a no-op");
        assert_eq!((s.lib.fmi2FreeFMUstate)(s.c, null_mut()), OK);
        assert_eq!((s.lib.fmi2SetFMUstate)(s.c, null_mut()), ERROR);
        assert_eq!((s.lib.fmi2Reset)(s.c), OK);
        let unknown = [9999u32];
        assert_eq!((s.lib.fmi2SetReal)(s.c, unknown.as_ptr(), 1, [1.0].as_ptr()), ERROR);
        assert!(s.logged("value reference 9999 is not a variable of this FMU"), "{:#?}", s.messages());
        assert_eq!((s.lib.fmi2Reset)(s.c), OK);
        assert_eq!(s.init(SPACING), OK);
        assert_eq!((s.lib.fmi2GetDirectionalDerivative)(s.c, null(), 0, null(), 0, null(), null_mut()), ERROR);
        assert!(s.logged("providesDirectionalDerivative = false"), "{:#?}", s.messages());
    }
}

#[test]
fn wrong_call_order_and_negative_spacing() {
    let mut s = Slave::new("order");
    assert_eq!(s.step(0.01), ERROR);
    assert!(s.logged("fmi2DoStep: illegal call sequence"), "{:#?}", s.messages());

    let mut s = Slave::new("spacing");
    assert_eq!(s.init(-0.4), ERROR);
    assert!(s.logged("spacing (scene key simulation.spacing_m) = -0.4: must be > 0"), "{:#?}", s.messages());
}

#[test]
fn get_string_and_boolean() {
    let mut s = Slave::new("strings");
    assert_eq!(s.init(SPACING), OK);
    let vr = [by_name("scene").unwrap().vr];
    let mut p: [*const c_char; 1] = [null()];
    let bvr = [by_name("load_control").unwrap().vr];
    let mut b = [7 as sys::fmi2Boolean];
    let ivr = [by_name("particle_count").unwrap().vr];
    let mut n = [0 as sys::fmi2Integer];
    // SAFETY: arrays of length one; the returned string is read before the next call.
    unsafe {
        assert_eq!((s.lib.fmi2GetString)(s.c, vr.as_ptr(), 1, p.as_mut_ptr()), OK);
        assert_eq!(CStr::from_ptr(p[0]).to_str().unwrap(), "sand");
        assert_eq!((s.lib.fmi2GetBoolean)(s.c, bvr.as_ptr(), 1, b.as_mut_ptr()), OK);
        assert_eq!((s.lib.fmi2GetInteger)(s.c, ivr.as_ptr(), 1, n.as_mut_ptr()), OK);
    }
    assert_eq!(b[0], 0);
    assert!(n[0] > 1000, "particle_count = {}", n[0]);
}

#[test]
fn two_instances_on_two_threads_are_independent() {
    // baseline, alone
    let mut a = Slave::new("alone");
    assert_eq!(a.set_real("velocity", 1.0), OK);
    assert_eq!(a.init(SPACING), OK);
    let alone = a.run(STEPS, H);
    drop(a);

    let same = std::thread::spawn(|| {
        let mut s = Slave::new("thread-a");
        assert_eq!(s.set_real("velocity", 1.0), OK);
        assert_eq!(s.init(SPACING), OK);
        s.run(STEPS, H)
    });
    let other = std::thread::spawn(|| {
        let mut s = Slave::new("thread-b");
        assert_eq!(s.set_real("velocity", 0.5), OK);
        assert_eq!(s.init(SPACING), OK);
        s.run(STEPS, H)
    });
    let same = same.join().expect("thread a");
    let other = other.join().expect("thread b");
    assert_eq!(bits(&same), bits(&alone), "an instance stepped next to another gives what it gives alone");
    let tip = 1; // tip_depth
    let v = 7; // spudcan_velocity
    let dt = H * STEPS as f64;
    assert!((alone[STEPS - 1][tip] - alone[0][tip] - 1.0 * (dt - H)).abs() < 1e-9, "{alone:?}");
    assert!((other[STEPS - 1][tip] - other[0][tip] - 0.5 * (dt - H)).abs() < 1e-9, "{other:?}");
    assert_eq!(other[STEPS - 1][v], 0.5);
}

#[test]
fn serialized_state_round_trips_through_bytes() {
    let mut s = Slave::new("serialize");
    assert_eq!(s.init(SPACING), OK);
    s.run(2, H);
    let st = s.get_state();
    let bytes = s.serialize(st);
    let t_saved = s.time;
    let first = s.run(3, H);
    s.free_state(st);

    // read the bytes back into the same instance
    let mut restored: sys::fmi2FMUstate = null_mut();
    // SAFETY: the bytes and their length; out-pointer to a NULL state.
    unsafe {
        assert_eq!((s.lib.fmi2DeSerializeFMUstate)(s.c, bytes.as_ptr() as *const sys::fmi2Byte, bytes.len(), &mut restored), OK);
        assert_eq!((s.lib.fmi2SetFMUstate)(s.c, restored), OK);
    }
    s.time = t_saved;
    let again = s.run(3, H);
    assert_eq!(bits(&again), bits(&first));
    // re-serializing the restored state gives the same bytes
    assert_eq!(s.serialize(restored), bytes);
    s.free_state(restored);

    // and into another instance, on another thread
    let handle = std::thread::spawn(move || {
        let mut t = Slave::new("serialize-2");
        assert_eq!(t.init(SPACING), OK);
        let mut st: sys::fmi2FMUstate = null_mut();
        // SAFETY: as above.
        unsafe {
            assert_eq!((t.lib.fmi2DeSerializeFMUstate)(t.c, bytes.as_ptr() as *const sys::fmi2Byte, bytes.len(), &mut st), OK);
            assert_eq!((t.lib.fmi2SetFMUstate)(t.c, st), OK);
        }
        t.time = t_saved;
        let rows = t.run(3, H);
        t.free_state(st);
        // a truncated buffer is refused with a message
        let mut bad: sys::fmi2FMUstate = null_mut();
        // SAFETY: a shorter length than the buffer holds.
        let r = unsafe { (t.lib.fmi2DeSerializeFMUstate)(t.c, bytes.as_ptr() as *const sys::fmi2Byte, bytes.len() / 2, &mut bad) };
        assert_eq!(r, ERROR);
        assert!(bad.is_null());
        assert!(t.logged("fmi2DeSerializeFMUstate"), "{:#?}", t.messages());
        rows
    });
    assert_eq!(bits(&handle.join().unwrap()), bits(&first));
}
