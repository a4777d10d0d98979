//! One FMU instance driven through the safe layer (`Instance`), for the FMU
//! tests that need more than fmu_instance.rs's calls (`mod fmu_support;`).
#![allow(dead_code)]

use mudline::fmi::instance::{Instance, InstantiateArgs};
use mudline::fmi::machine::{Call, Status};
use mudline::fmi::model_description::guid;
use mudline::fmi::variables::{by_name, outputs};
use std::path::{Path, PathBuf};

pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A resources folder holding `scene` (a file of examples/scenes) as `<name>.toml`
/// and an fmu.toml naming it, as fmu-build packs it.
pub fn resources(tag: &str, name: &str, scene: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fmu_support_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(root().join("examples/scenes").join(scene), dir.join(format!("{name}.toml"))).unwrap();
    let cfg = mudline::fmi::FmuConfig { scene: format!("{name}.toml") }.to_toml();
    std::fs::write(dir.join(mudline::fmi::FMU_CONFIG_FILE), cfg).unwrap();
    dir
}

pub fn vr(name: &str) -> u32 {
    by_name(name).unwrap_or_else(|| panic!("no variable {name}")).vr
}

pub struct Fmu {
    pub inst: Instance,
    pub log: Vec<String>,
}

impl Fmu {
    /// An instance of the sand scene.
    pub fn new(tag: &str) -> Fmu {
        Self::of_scene(tag, "sand", "spudcan_sand.toml")
    }

    pub fn of_scene(tag: &str, name: &str, scene: &str) -> Fmu {
        let res = format!("file://{}", resources(tag, name, scene).display());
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

    pub fn drain(&mut self) {
        for m in self.inst.take_messages() {
            self.log.push(format!("[{}] {}", m.status.name(), m.text));
        }
    }

    pub fn call(&mut self, c: Call, f: impl FnOnce(&mut Instance) -> Status) -> Status {
        let s = self.inst.call(c, String::new, f);
        self.drain();
        s
    }

    pub fn set_real(&mut self, name: &str, x: f64) -> Status {
        let v = vr(name);
        self.call(Call::SetReal, |i| i.set_real(&[v], &[x]))
    }

    pub fn real(&mut self, name: &str) -> f64 {
        let v = vr(name);
        let mut out = [f64::NAN];
        assert_eq!(self.call(Call::GetReal, |i| i.get_real(&[v], &mut out)), Status::Ok, "{:#?}", self.log);
        out[0]
    }

    /// Every Real output, in table order.
    pub fn outputs(&mut self) -> Vec<f64> {
        let vrs: Vec<u32> = outputs().filter(|v| v.ty == mudline::fmi::variables::Type::Real).map(|v| v.vr).collect();
        let mut out = vec![f64::NAN; vrs.len()];
        assert_eq!(self.call(Call::GetReal, |i| i.get_real(&vrs, &mut out)), Status::Ok, "{:#?}", self.log);
        out
    }

    /// Setup, spacing, initialisation.
    pub fn init(&mut self, spacing: f64) -> Status {
        assert_eq!(self.call(Call::SetupExperiment, |i| i.setup_experiment(None, 0.0, None)), Status::Ok);
        assert_eq!(self.set_real("spacing", spacing), Status::Ok);
        assert_eq!(self.call(Call::EnterInitializationMode, |i| i.enter_initialization_mode()), Status::Ok);
        self.call(Call::ExitInitializationMode, |i| i.exit_initialization_mode())
    }

    pub fn integer(&mut self, name: &str) -> i32 {
        let v = vr(name);
        let mut out = [0];
        assert_eq!(self.call(Call::GetInteger, |i| i.get_integer(&[v], &mut out)), Status::Ok, "{:#?}", self.log);
        out[0]
    }

    pub fn set_string(&mut self, name: &str, x: &str) -> Status {
        let v = vr(name);
        self.call(Call::SetString, |i| i.set_string(&[v], &[Some(x)]))
    }

    pub fn string(&mut self, name: &str) -> String {
        let v = vr(name);
        let mut out = [std::ptr::null()];
        assert_eq!(self.call(Call::GetString, |i| i.get_string(&[v], &mut out)), Status::Ok, "{:#?}", self.log);
        // SAFETY: a successful fmi2GetString hands out valid C strings until the next call.
        unsafe { std::ffi::CStr::from_ptr(out[0]) }.to_str().unwrap().to_string()
    }

    pub fn step(&mut self, t: f64, h: f64) -> Status {
        self.call(Call::DoStep, |i| i.do_step(t, h))
    }

    pub fn logged(&self, needle: &str) -> bool {
        self.log.iter().any(|l| l.contains(needle))
    }
}

/// Deterministic pseudo-random numbers (64-bit LCG).
pub struct Lcg(pub u64);

impl Lcg {
    pub fn u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        self.0 ^ (self.0 >> 29)
    }
    /// Uniform in [0, n).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.u64() >> 11) % n as u64) as usize
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The state's byte layout (src/fmi/snapshot.rs): header length and payload range.
pub fn payload_range(bytes: &[u8]) -> std::ops::Range<usize> {
    let glen = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let at = 16 + glen + 8;
    at..bytes.len() - 4
}

/// Recomputes the CRC-32 at the end of an edited state, as a master that
/// edits and re-seals states (or a state of another run) would hand it in.
pub fn reseal(bytes: &mut [u8]) {
    let n = bytes.len() - 4;
    let crc = crc32fast::hash(&bytes[..n]);
    bytes[n..].copy_from_slice(&crc.to_le_bytes());
}
