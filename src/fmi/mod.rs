//! The FMI 2.0 Co-Simulation FMU `Spudcan` (`Spudcan.fmu`, built by
//! `cargo run --release -p fmu-build`).
//!
//! A co-simulation master feeds the spudcan's velocity (or load) and reads
//! back penetration, resistance and pore pressures. Layout:
//!
//! - [`variables`]: the one variable table (value references, names, units,
//!   causality, start values);
//! - [`model_description`]: `modelDescription.xml`, the GUID and the HTML
//!   documentation, rendered from the table;
//! - [`setup`]: the FMU's scene (named by `resources/fmu.toml`), parameter overrides, the spudcan's motion law;
//! - [`machine`]: the standard's state machine and status escalation;
//! - [`memory`]: whether a scene's simulation fits in memory, decided before it is built;
//! - [`instance`]: one instance in safe Rust;
//! - [`snapshot`]: the FMU state's byte form and the checks a state passes before it is taken;
//! - `ffi`: the exported C functions, the only code with `extern "C"` and `unsafe`.
//!
//! Each instance owns its [`crate::Simulation`] and that simulation's rayon
//! pool; nothing is shared between instances, and nothing here has global
//! mutable state.

pub mod instance;
pub mod machine;
pub mod memory;
pub mod model_description;
pub mod setup;
pub mod snapshot;
pub mod uri;
pub mod variables;

mod ffi;
pub mod fmi2;

/// `modelIdentifier`: the binary is `binaries/<platform>/Spudcan.so`.
pub const MODEL_IDENTIFIER: &str = "Spudcan";

/// The scene an FMU runs when `resources/fmu.toml` does not name one.
pub const DEFAULT_SCENE: &str = "sand";
pub const DEFAULT_SCENE_FILE: &str = "sand.toml";

/// File in the FMU's resources naming its scene (written by fmu-build).
pub const FMU_CONFIG_FILE: &str = "fmu.toml";

/// Contents of `resources/fmu.toml`.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FmuConfig {
    /// The scene the FMU runs: a file in its resources (`sand.toml`), or a built-in name (`sand`).
    pub scene: String,
}

impl FmuConfig {
    pub fn from_toml(text: &str) -> Result<Self, String> {
        toml::from_str(text).map_err(|e| e.message().to_string())
    }

    pub fn to_toml(&self) -> String {
        format!(
            "# Written by fmu-build: the scene this FMU runs (its parameters' start values are this scene's).\n\
             scene = {}\n",
            toml::Value::String(self.scene.clone())
        )
    }
}
