//! `cargo run --release -p fmu-build [-- --scene FILE --out FILE.fmu]`
//!
//! Builds the release cdylib of the mudline package and packs one FMU per
//! scene: by default `Spudcan.fmu` (the sand scene) and `SpudcanClay.fmu`
//! (the clay scene, when examples/scenes/spudcan_clay.toml exists), or one
//! FMU for `--scene FILE`. Each holds
//!
//! ```text
//! modelDescription.xml            rendered from src/fmi/variables.rs, start values from its scene
//! binaries/linux64/Spudcan.so     libmudline.so, renamed
//! resources/<scene>.toml          its scene (sand.toml, clay.toml, or the --scene file)
//! resources/fmu.toml              names that scene
//! documentation/index.html        variables, units, modes, the measured cost table (docs/spudcan/cost.csv)
//! ```
//!
//! One FMU per scene because FMI 2.0 has no start value that depends on
//! another parameter: with a `scene` parameter, a master writing every start
//! value of the XML (which is legal) would run the chosen scene with another
//! scene's soil.

use clap::Parser;
use mudline::fmi::model_description::{cost_rows, documentation_html, render, CostRow};
use mudline::fmi::setup::SpudcanScene;
use mudline::fmi::{FmuConfig, FMU_CONFIG_FILE, MODEL_IDENTIFIER};
use mudline::Scene;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

#[derive(Parser)]
#[command(name = "fmu-build", about = "Builds the spudcan FMUs (FMI 2.0 Co-Simulation), one per scene")]
struct Args {
    /// Build one FMU for this scene file instead of the built-in ones (its
    /// parameters' start values are this scene's).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Where to write the FMU of --scene (default: <target>/fmu/<file stem>.fmu).
    #[arg(long, requires = "scene")]
    out: Option<PathBuf>,
    /// Use the cdylib already in <target>/release instead of running cargo build.
    #[arg(long)]
    no_build: bool,
    /// Pack the binary with its debug information (by default it is stripped
    /// with `strip --strip-debug`, which keeps the symbol table).
    #[arg(long)]
    keep_debug: bool,
    /// Rewrite the committed model descriptions (modelDescription/) and exit.
    #[arg(long)]
    update_model_description: bool,
    /// Link the binary with the host's toolchain (it then needs the host's
    /// glibc) instead of zig against glibc 2.17.
    #[arg(long)]
    native: bool,
}

/// Built-in scenes: FMU (model name and file stem), name in the FMU's resources, file in the repository.
const BUILTINS: &[(&str, &str, &str)] = &[
    ("Spudcan", "sand", "examples/scenes/spudcan_sand.toml"),
    ("SpudcanClay", "clay", "examples/scenes/spudcan_clay.toml"),
];

/// The committed model description of a built-in FMU.
fn committed_path(root: &Path, model: &str) -> PathBuf {
    if model == BUILTINS[0].0 {
        root.join("modelDescription/modelDescription.xml")
    } else {
        root.join(format!("modelDescription/{model}.xml"))
    }
}

/// One FMU to pack.
struct Fmu {
    model: String,
    /// The scene's name in resources (without .toml).
    name: String,
    scene: SpudcanScene,
    source: Vec<u8>,
    out: PathBuf,
    /// Measured spacing → wall time → error rows for its documentation (built-in scenes).
    cost: Vec<CostRow>,
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fmu-build: error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("fmu-build lives in the workspace").to_path_buf()
}

fn read_scene(path: &Path) -> Result<SpudcanScene, String> {
    let scene = Scene::from_file(path).map_err(|e| e.to_string())?;
    SpudcanScene::new(scene, path.to_path_buf())
}

/// The rows of `docs/spudcan/cost.csv` for built-in scene `name` (none if the file is absent).
fn builtin_cost(root: &Path, name: &str) -> Result<Vec<CostRow>, String> {
    let path = root.join("docs/spudcan/cost.csv");
    match std::fs::read_to_string(&path) {
        Ok(text) => cost_rows(&text, name).map_err(|e| format!("{}: {e}", path.display())),
        Err(_) => Ok(Vec::new()),
    }
}

fn run(args: Args) -> Result<(), String> {
    let root = root();
    if args.update_model_description {
        for (model, _, file) in BUILTINS {
            let path = root.join(file);
            if !path.is_file() {
                continue;
            }
            let xml = render(model, &read_scene(&path)?);
            let md = committed_path(&root, model);
            std::fs::create_dir_all(md.parent().unwrap()).map_err(|e| e.to_string())?;
            std::fs::write(&md, xml).map_err(|e| format!("{}: {e}", md.display()))?;
            eprintln!("fmu-build: wrote {}", md.display());
        }
        return Ok(());
    }

    let target = std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"));
    let target = if target.is_absolute() { target } else { root.join(target) };
    let mut fmus = Vec::new();
    match &args.scene {
        None => {
            for (model, name, file) in BUILTINS {
                let path = root.join(file);
                if !path.is_file() {
                    eprintln!("fmu-build: note: built-in scene `{name}` ({file}) does not exist; {model}.fmu not built");
                    continue;
                }
                let scene = read_scene(&path).map_err(|e| format!("built-in scene `{name}`: {e}"))?;
                let out = target.join("fmu").join(format!("{model}.fmu"));
                let cost = builtin_cost(&root, name)?;
                fmus.push(Fmu { model: model.to_string(), name: name.to_string(), scene, source: read(&path)?, out, cost });
            }
        }
        Some(p) => {
            let scene = read_scene(p)?;
            let stem = p
                .file_stem()
                .and_then(|n| n.to_str())
                .ok_or_else(|| format!("{}: needs a UTF-8 file name", p.display()))?
                .to_string();
            if p.extension().and_then(|e| e.to_str()) != Some("toml") {
                return Err(format!("--scene {}: the file name must end in .toml", p.display()));
            }
            if format!("{stem}.toml") == FMU_CONFIG_FILE {
                return Err(format!("--scene {}: the name {FMU_CONFIG_FILE} is reserved in the FMU's resources; rename the file", p.display()));
            }
            let out = args.out.clone().unwrap_or_else(|| target.join("fmu").join(format!("{stem}.fmu")));
            let model = out.file_stem().and_then(|n| n.to_str()).unwrap_or(MODEL_IDENTIFIER).to_string();
            fmus.push(Fmu { model, name: stem, scene, source: read(p)?, out, cost: Vec::new() });
        }
    }
    if fmus.is_empty() {
        return Err("no scene to build an FMU for".into());
    }

    let (lib_name, platform, ext) = platform()?;
    let portable = !args.native && platform == "linux64";
    let lib = if portable {
        target.join(ZIG_TRIPLE.split('.').next().unwrap()).join("release").join(lib_name)
    } else {
        target.join("release").join(lib_name)
    };
    if !args.no_build {
        if portable {
            build_portable(&root, &target)?;
        } else {
            let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
            eprintln!("fmu-build: cargo build {}", NATIVE_BUILD.join(" "));
            let status = Command::new(cargo)
                .arg("build")
                .args(NATIVE_BUILD)
                .current_dir(&root)
                .status()
                .map_err(|e| format!("cannot run cargo: {e}"))?;
            if !status.success() {
                return Err(format!("cargo build failed ({status})"));
            }
        }
    }
    if !lib.is_file() {
        return Err(format!("{} does not exist (build it or drop --no-build)", lib.display()));
    }
    let binary = if args.keep_debug { read(&lib)? } else { strip_debug(&lib, &target)? };

    for f in &fmus {
        let xml = render(&f.model, &f.scene);
        if args.scene.is_none() {
            let md = committed_path(&root, &f.model);
            if std::fs::read_to_string(&md).unwrap_or_default() != xml {
                eprintln!(
                    "fmu-build: warning: {} differs from the variable table; run `cargo run -p fmu-build -- --update-model-description` and commit it",
                    md.display()
                );
            }
        }
        let scene_file = format!("{}.toml", f.name);
        let config = FmuConfig { scene: scene_file.clone() }.to_toml();
        let docs = documentation_html(&f.model, &scene_file, &f.scene, &f.cost);
        pack(&f.out, &[
            ("modelDescription.xml".to_string(), xml.into_bytes(), 0o644),
            (format!("binaries/{platform}/{MODEL_IDENTIFIER}.{ext}"), binary.clone(), 0o755),
            (format!("resources/{scene_file}"), f.source.clone(), 0o644),
            (format!("resources/{FMU_CONFIG_FILE}"), config.into_bytes(), 0o644),
            ("documentation/index.html".to_string(), docs.into_bytes(), 0o644),
        ])?;
        let size = std::fs::metadata(&f.out).map(|m| m.len()).unwrap_or(0);
        eprintln!("fmu-build: wrote {} ({:.1} MiB; scene {scene_file})", f.out.display(), size as f64 / 1048576.0);
    }
    Ok(())
}

/// Writes a zip with fixed timestamps (the same inputs give the same bytes).
fn pack(out: &Path, files: &[(String, Vec<u8>, u32)]) -> Result<(), String> {
    if let Some(dir) = out.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
    }
    let file = std::fs::File::create(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default());
    for (name, data, mode) in files {
        zip.start_file(name.as_str(), opts.unix_permissions(*mode)).map_err(|e| format!("{name}: {e}"))?;
        zip.write_all(data).map_err(|e| format!("{name}: {e}"))?;
    }
    zip.finish().map_err(|e| format!("{}: {e}", out.display()))?;
    Ok(())
}

/// The arguments of `cargo zigbuild` that build the FMU's binary:
/// the library without mudline's default `cli` feature (the command line's
/// and the verification plots' crates), so it depends on the solver and the
/// FMI layer only.
const LIB_BUILD: &[&str] = &["--release", "--lib", "-p", "mudline", "--no-default-features"];
/// The native build selects fmu-build too: features then unify as in `cargo
/// run -p fmu-build` (whose dependency on mudline has no default features),
/// so the library built for it is reused, not rebuilt.
const NATIVE_BUILD: &[&str] = &["--release", "--lib", "-p", "mudline", "--no-default-features", "-p", "fmu-build"];

/// The binary's target: x86_64 Linux with glibc 2.17 (Rust's own minimum for
/// the target), so the FMU loads on distributions from 2014 on.
const ZIG_TRIPLE: &str = "x86_64-unknown-linux-gnu.2.17";
/// Registry versions of the linker: zig from PyPI's `ziglang` wheel, driven by
/// crates.io's `cargo-zigbuild`.
const ZIGLANG: &str = "0.14.1";
const CARGO_ZIGBUILD: &str = "0.25.0";

fn run_ok(cmd: &mut Command, what: &str) -> Result<(), String> {
    match cmd.status() {
        Ok(s) if s.success() => Ok(()),
        Ok(s) => Err(format!("{what} failed ({s})")),
        Err(e) => Err(format!("{what}: cannot run it: {e}")),
    }
}

/// Builds libmudline.so with zig as the linker against glibc 2.17's symbol
/// versions (the host's glibc would version `hypot`, `exp`, `log`, `pow` and the
/// pthread functions at 2.29–2.35). The tools go into `<target>/fmu-tools` the
/// first time: zig in a Python venv (`pip install ziglang`), `cargo install
/// cargo-zigbuild`, and a `zig` front that drops `-Wl,--exclude-libs,ALL`,
/// which rustc passes for a cdylib and zig's linker does not take (the
/// version script already exports only the fmi2 functions).
fn build_portable(root: &Path, target: &Path) -> Result<(), String> {
    let tools = target.join("fmu-tools");
    let venv = tools.join("zig-venv");
    let python = venv.join("bin/python");
    let has_zig = |p: &Path| {
        Command::new(p)
            .args(["-m", "ziglang", "version"])
            .output()
            .is_ok_and(|o| o.status.success() && String::from_utf8_lossy(&o.stdout).trim() == ZIGLANG)
    };
    if !has_zig(&python) {
        eprintln!("fmu-build: installing zig {ZIGLANG} (PyPI ziglang) into {}", venv.display());
        run_ok(Command::new("python3").args(["-m", "venv"]).arg(&venv), "python3 -m venv")
            .map_err(|e| format!("{e}: install Python's venv module (Debian: python3-venv), or build with --native"))?;
        run_ok(
            Command::new(&python)
                .args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check"])
                .arg(format!("ziglang=={ZIGLANG}")),
            "pip install ziglang",
        )?;
    }
    let zigbuild = tools.join("bin/cargo-zigbuild");
    let cargo = std::env::var_os("CARGO").map(PathBuf::from).unwrap_or_else(|| "cargo".into());
    let version_ok = Command::new(&zigbuild)
        .arg("--version")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).contains(CARGO_ZIGBUILD));
    if !version_ok {
        eprintln!("fmu-build: cargo install cargo-zigbuild {CARGO_ZIGBUILD} into {} (once, about 2 minutes)", tools.display());
        run_ok(
            Command::new(&cargo)
                .args(["install", "--locked", "--quiet", "cargo-zigbuild", "--version", CARGO_ZIGBUILD, "--root"])
                .arg(&tools)
                .arg("--target-dir")
                .arg(tools.join("build")),
            "cargo install cargo-zigbuild",
        )?;
    }
    let front = tools.join("zig");
    let script = format!(
        "#!/bin/sh\n# Written by fmu-build: zig without the linker flag it does not take (--exclude-libs, which rustc\n\
         # passes for a cdylib; the version script already limits the exports).\n\
         for a in \"$@\"; do\n  shift\n  case \"$a\" in\n    -Wl,--exclude-libs,*|-Wl,--exclude-libs=*) ;;\n    *) set -- \"$@\" \"$a\" ;;\n  esac\ndone\n\
         exec '{}' -m ziglang \"$@\"\n",
        python.display()
    );
    if std::fs::read_to_string(&front).ok().as_deref() != Some(script.as_str()) {
        std::fs::write(&front, &script).map_err(|e| format!("{}: {e}", front.display()))?;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&front, std::fs::Permissions::from_mode(0o755))
            .map_err(|e| format!("{}: {e}", front.display()))?;
    }
    eprintln!("fmu-build: cargo zigbuild {} --target {ZIG_TRIPLE}", LIB_BUILD.join(" "));
    let mut path = std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()).collect::<Vec<_>>();
    if let Some(dir) = cargo.parent().filter(|d| !d.as_os_str().is_empty()) {
        path.insert(0, dir.to_path_buf());
    }
    run_ok(
        Command::new(&zigbuild)
            .arg("zigbuild")
            .args(LIB_BUILD)
            .args(["--target", ZIG_TRIPLE])
            .current_dir(root)
            .env("CARGO_TARGET_DIR", target)
            .env("CARGO_ZIGBUILD_ZIG_COMMAND", &front)
            .env("CARGO_ZIGBUILD_CACHE_DIR", tools.join("cache"))
            .env("PATH", std::env::join_paths(path).map_err(|e| e.to_string())?),
        "cargo zigbuild",
    )
}

fn read(p: &Path) -> Result<Vec<u8>, String> {
    std::fs::read(p).map_err(|e| format!("{}: {e}", p.display()))
}

/// The cdylib without debug information; unchanged (with a note) when `strip`
/// is not available.
fn strip_debug(lib: &Path, target: &Path) -> Result<Vec<u8>, String> {
    let tmp = target.join("fmu").join("stripped.tmp");
    std::fs::create_dir_all(tmp.parent().unwrap()).map_err(|e| e.to_string())?;
    let status = Command::new("strip").arg("--strip-debug").arg("-o").arg(&tmp).arg(lib).status();
    match status {
        Ok(s) if s.success() => {
            let data = read(&tmp)?;
            let _ = std::fs::remove_file(&tmp);
            Ok(data)
        }
        _ => {
            eprintln!("fmu-build: note: `strip --strip-debug` failed or is missing; packing the binary with debug information");
            read(lib)
        }
    }
}

/// cdylib file name, FMI platform folder and binary extension of this host.
fn platform() -> Result<(&'static str, &'static str, &'static str), String> {
    let os = std::env::consts::OS;
    let arch = std::env::consts::ARCH;
    match (os, arch) {
        ("linux", "x86_64") => Ok(("libmudline.so", "linux64", "so")),
        ("linux", "x86") => Ok(("libmudline.so", "linux32", "so")),
        ("macos", "x86_64") | ("macos", "aarch64") => Ok(("libmudline.dylib", "darwin64", "dylib")),
        ("windows", "x86_64") => Ok(("mudline.dll", "win64", "dll")),
        _ => Err(format!("no FMI 2.0 platform folder for {os}/{arch}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Crates of the command line (clap, indicatif and theirs), of the
    /// verification plots (plotters and its image and font stack) and of VTK
    /// I/O, none of which the FMU's binary may depend on.
    const NOT_IN_FMU: &[&str] = &[
        "clap", "clap_builder", "clap_derive", "indicatif", "console", "plotters", "plotters-backend",
        "plotters-bitmap", "ab_glyph", "image", "png", "vtkio",
    ];
    /// The solver's and the FMI layer's own dependencies.
    const SOLVER_AND_FMI: &[&str] =
        &["rayon", "serde", "toml", "thiserror", "libm", "postcard", "crc32fast", "sha1_smol", "percent-encoding"];

    /// mudline's package in `cargo tree` with the package selection and
    /// feature flags of `build` (a cargo build's arguments): its features and
    /// the names of every crate its normal dependencies reach.
    fn mudline_tree(build: &[&str]) -> (Vec<String>, Vec<String>) {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| env!("CARGO").into());
        // cargo tree takes the selection and the features, not the profile or target kind
        let selection = build.iter().filter(|a| !matches!(**a, "--release" | "--lib"));
        let out = Command::new(cargo)
            .args(["tree", "--offline", "--no-dedupe", "-e", "normal", "--prefix", "none", "-f", "{p}|{f}"])
            .args(selection)
            .current_dir(root())
            .output()
            .expect("run cargo tree");
        assert!(out.status.success(), "cargo tree: {}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8(out.stdout).unwrap();
        // one block per selected package, separated by a blank line
        let block = text
            .split("\n\n")
            .find(|b| b.starts_with("mudline "))
            .unwrap_or_else(|| panic!("no mudline root in cargo tree's output:\n{text}"));
        let mut lines = block.lines().map(|l| l.split_once('|').unwrap_or((l, "")));
        let (_, features) = lines.next().unwrap();
        let features = features.split(',').filter(|f| !f.is_empty()).map(String::from).collect();
        let names = lines.map(|(p, _)| p.split_whitespace().next().unwrap().to_string()).collect();
        (features, names)
    }

    fn assert_fmu_dependencies(build: &[&str]) {
        let (features, names) = mudline_tree(build);
        assert!(!features.iter().any(|f| f == "cli"), "{build:?}: mudline's features {features:?}");
        for c in NOT_IN_FMU {
            assert!(!names.iter().any(|n| n == c), "{build:?}: the FMU's library depends on {c}");
        }
        for c in SOLVER_AND_FMI {
            assert!(names.iter().any(|n| n == c), "{build:?}: {c} missing from {names:?}");
        }
    }

    #[test]
    fn the_fmu_binary_depends_on_the_solver_and_the_fmi_layer_only() {
        // cargo tree takes the target without zig's glibc suffix
        let target = ZIG_TRIPLE.split('.').next().unwrap();
        assert_fmu_dependencies(&[LIB_BUILD, &["--target", target]].concat());
        assert_fmu_dependencies(NATIVE_BUILD);
    }

    #[test]
    fn the_default_features_bring_the_command_line_and_plots() {
        // the check above would see these crates: they are there with the cli feature
        let (features, names) = mudline_tree(&["-p", "mudline"]);
        assert!(features.iter().any(|f| f == "cli"), "{features:?}");
        for c in ["clap", "indicatif", "plotters"] {
            assert!(names.iter().any(|n| n == c), "{c} missing from {names:?}");
        }
    }
}
