//! A minimal FMI 2.0 co-simulation master in Rust: unpacks the built
//! `Spudcan.fmu`, loads `binaries/linux64/Spudcan.so` with libloading (each
//! function under the standard's function type, `mudline::fmi::fmi2`), and
//! drives it only through the exported C functions: two instances on two
//! threads, serialize/deserialize, bad calls.
//!
//! Needs the FMU: `cargo run --release -p fmu-build` (the README's test command
//! builds it first). A stale FMU (GUID differs from this build's table) fails.

#![allow(unsafe_code)]

mod fmu_abi;

use fmu_abi::*;
use mudline::fmi::fmi2 as sys;
use mudline::fmi::variables::by_name;
use std::ffi::{c_char, CStr, CString};
use std::ptr::{null, null_mut};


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
    // asking for a String by a Real's reference is an error
    let vr = [by_name("spacing").unwrap().vr];
    let mut p: [*const c_char; 1] = [null()];
    let bvr = [by_name("load_control").unwrap().vr];
    let mut b = [7 as sys::fmi2Boolean];
    let ivr = [by_name("particle_count").unwrap().vr];
    let mut n = [0 as sys::fmi2Integer];
    // SAFETY: arrays of length one.
    unsafe {
        assert_eq!((s.lib.fmi2GetString)(s.c, vr.as_ptr(), 1, p.as_mut_ptr()), ERROR);
        assert!(s.logged("value reference 2 is `spacing`, a Real variable, not String"), "{:#?}", s.messages());
        // (the error put the instance in the error state)
        assert_eq!((s.lib.fmi2Reset)(s.c), OK);
        assert_eq!(s.init(SPACING), OK);
        assert_eq!((s.lib.fmi2GetBoolean)(s.c, bvr.as_ptr(), 1, b.as_mut_ptr()), OK);
        assert_eq!((s.lib.fmi2GetInteger)(s.c, ivr.as_ptr(), 1, n.as_mut_ptr()), OK);
    }
    assert_eq!(b[0], 0);
    let mut scene = mudline::Scene::from_file(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes/spudcan_sand.toml")).unwrap();
    scene.simulation.spacing_m = SPACING;
    assert_eq!(n[0] as usize, mudline::Simulation::new(scene).unwrap().particle_count(), "particle_count");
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

/// Issue 22, item 11: the binary loads on glibc 2.28 and older. Every
/// versioned symbol it imports (objdump -T) is at most GLIBC_2.28 (fmu-build
/// links it with zig against glibc 2.17; the host's toolchain gave
/// hypot@GLIBC_2.35, exp/log/pow@GLIBC_2.29 and the pthread functions at 2.34).
#[test]
fn the_binary_needs_glibc_2_28_at_most() {
    let so = unpacked().dir.join("binaries/linux64/Spudcan.so");
    let out = std::process::Command::new("objdump").arg("-T").arg(&so).output().expect("objdump (binutils) must be installed");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let mut versions: Vec<((u32, u32), String)> = Vec::new();
    for line in text.lines() {
        let Some(at) = line.find("GLIBC_") else { continue };
        let v: String = line[at + 6..].chars().take_while(|c| c.is_ascii_digit() || *c == '.').collect();
        let mut p = v.split('.').map(|x| x.parse::<u32>().unwrap_or(0));
        let key = (p.next().unwrap_or(0), p.next().unwrap_or(0));
        let sym = line.split_whitespace().last().unwrap_or("?").to_string();
        versions.push((key, format!("{sym}@GLIBC_{v}")));
    }
    assert!(versions.len() > 10, "imports with glibc versions: {text}");
    let newer: Vec<&String> = versions.iter().filter(|(k, _)| *k > (2, 28)).map(|(_, s)| s).collect();
    assert!(newer.is_empty(), "symbols needing glibc newer than 2.28: {newer:?}");
    let max = versions.iter().map(|(k, _)| *k).max().unwrap();
    eprintln!("newest glibc symbol version needed: {}.{}", max.0, max.1);
}
