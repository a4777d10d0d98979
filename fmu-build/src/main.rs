//! `cargo run --release -p fmu-build [-- --scene FILE --out FILE.fmu]`
//!
//! Builds the release cdylib of the mudline package and packs `Spudcan.fmu`:
//!
//! ```text
//! modelDescription.xml            rendered from src/fmi/variables.rs, start values from the selected scene
//! binaries/linux64/Spudcan.so     libmudline.so, renamed
//! resources/sand.toml, clay.toml  the built-in scenes (clay when examples/scenes/spudcan_clay.toml exists)
//! resources/<scene>.toml          the selected scene, when it is not a built-in one
//! resources/fmu.toml              names the default scene
//! documentation/index.html        variables, units, modes
//! ```

use clap::Parser;
use mudline::fmi::model_description::{documentation_html, render};
use mudline::fmi::setup::SpudcanScene;
use mudline::fmi::{FmuConfig, FMU_CONFIG_FILE, MODEL_IDENTIFIER};
use mudline::Scene;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

#[derive(Parser)]
#[command(name = "fmu-build", about = "Builds the Spudcan FMU (FMI 2.0 Co-Simulation)")]
struct Args {
    /// Scene the FMU runs by default and takes its start values from
    /// (default: the built-in sand scene, examples/scenes/spudcan_sand.toml).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Where to write the FMU (default: <target>/fmu/Spudcan.fmu).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Use the cdylib already in <target>/release instead of running cargo build.
    #[arg(long)]
    no_build: bool,
    /// Pack the binary with its debug information (by default it is stripped
    /// with `strip --strip-debug`, which keeps the symbol table).
    #[arg(long)]
    keep_debug: bool,
    /// Rewrite the committed modelDescription/modelDescription.xml (rendered with
    /// the built-in sand scene) and exit.
    #[arg(long)]
    update_model_description: bool,
}

/// Built-in scenes: name in the FMU, file in the repository.
const BUILTINS: &[(&str, &str)] = &[("sand", "examples/scenes/spudcan_sand.toml"), ("clay", "examples/scenes/spudcan_clay.toml")];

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

/// The committed model description: the table rendered with the built-in sand scene.
pub fn committed_model_description(root: &Path) -> Result<String, String> {
    let sand = read_scene(&root.join(BUILTINS[0].1))?;
    Ok(render(BUILTINS[0].0, &sand))
}

fn run(args: Args) -> Result<(), String> {
    let root = root();
    let md_path = root.join("modelDescription/modelDescription.xml");
    if args.update_model_description {
        let xml = committed_model_description(&root)?;
        std::fs::create_dir_all(md_path.parent().unwrap()).map_err(|e| e.to_string())?;
        std::fs::write(&md_path, xml).map_err(|e| format!("{}: {e}", md_path.display()))?;
        eprintln!("fmu-build: wrote {}", md_path.display());
        return Ok(());
    }

    let target = std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"));
    let target = if target.is_absolute() { target } else { root.join(target) };
    if !args.no_build {
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        // with fmu-build selected too, features unify as in `cargo run -p
        // fmu-build`, so the library built for it is reused, not rebuilt
        eprintln!("fmu-build: cargo build --release --lib -p mudline -p fmu-build");
        let status = Command::new(cargo)
            .args(["build", "--release", "--lib", "-p", "mudline", "-p", "fmu-build"])
            .current_dir(&root)
            .status()
            .map_err(|e| format!("cannot run cargo: {e}"))?;
        if !status.success() {
            return Err(format!("cargo build failed ({status})"));
        }
    }
    let (lib_name, platform, ext) = platform()?;
    let lib = target.join("release").join(lib_name);
    if !lib.is_file() {
        return Err(format!("{} does not exist (build it or drop --no-build)", lib.display()));
    }
    let binary = if args.keep_debug { read(&lib)? } else { strip_debug(&lib, &target)? };

    // Scenes: the built-ins that exist, plus the selected one.
    let mut resources: Vec<(String, Vec<u8>)> = Vec::new();
    let mut packaged = Vec::new();
    for (name, file) in BUILTINS {
        let path = root.join(file);
        if !path.is_file() {
            eprintln!("fmu-build: note: built-in scene `{name}` ({file}) does not exist; not packaged");
            continue;
        }
        read_scene(&path).map_err(|e| format!("built-in scene `{name}`: {e}"))?;
        resources.push((format!("{name}.toml"), read(&path)?));
        packaged.push(format!("{name}.toml"));
    }
    let (default_scene, selected) = match &args.scene {
        None => {
            let path = root.join(BUILTINS[0].1);
            (BUILTINS[0].0.to_string(), read_scene(&path)?)
        }
        Some(p) => {
            let sel = read_scene(p)?;
            let canon = std::fs::canonicalize(p).map_err(|e| format!("{}: {e}", p.display()))?;
            let builtin = BUILTINS
                .iter()
                .find(|(_, f)| std::fs::canonicalize(root.join(f)).map(|c| c == canon).unwrap_or(false));
            match builtin {
                Some((name, _)) => (name.to_string(), sel),
                None => {
                    let file_name = p
                        .file_name()
                        .and_then(|n| n.to_str())
                        .ok_or_else(|| format!("{}: needs a UTF-8 file name", p.display()))?
                        .to_string();
                    if !file_name.ends_with(".toml") {
                        return Err(format!("--scene {}: the file name must end in .toml", p.display()));
                    }
                    if packaged.contains(&file_name) || file_name == FMU_CONFIG_FILE || BUILTINS.iter().any(|(n, _)| format!("{n}.toml") == file_name) {
                        return Err(format!("--scene {}: the name {file_name} is reserved in the FMU's resources; rename the file", p.display()));
                    }
                    resources.push((file_name.clone(), read(p)?));
                    packaged.push(file_name.clone());
                    (file_name, sel)
                }
            }
        }
    };
    let xml = render(&default_scene, &selected);
    if args.scene.is_none() {
        let committed = std::fs::read_to_string(&md_path).unwrap_or_default();
        if committed != xml {
            eprintln!(
                "fmu-build: warning: {} differs from the variable table; run `cargo run -p fmu-build -- --update-model-description` and commit it",
                md_path.display()
            );
        }
    }
    let config = FmuConfig { default_scene: default_scene.clone() }.to_toml();
    let docs = documentation_html(&default_scene, &selected, &packaged);

    let out = args.out.clone().unwrap_or_else(|| target.join("fmu").join(format!("{MODEL_IDENTIFIER}.fmu")));
    if let Some(dir) = out.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
    }
    let file = std::fs::File::create(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    let mut add = |name: &str, data: &[u8], mode: u32| -> Result<(), String> {
        zip.start_file(name, opts.unix_permissions(mode)).map_err(|e| format!("{name}: {e}"))?;
        zip.write_all(data).map_err(|e| format!("{name}: {e}"))
    };
    add("modelDescription.xml", xml.as_bytes(), 0o644)?;
    add(&format!("binaries/{platform}/{MODEL_IDENTIFIER}.{ext}"), &binary, 0o755)?;
    for (name, data) in &resources {
        add(&format!("resources/{name}"), data, 0o644)?;
    }
    add(&format!("resources/{FMU_CONFIG_FILE}"), config.as_bytes(), 0o644)?;
    add("documentation/index.html", docs.as_bytes(), 0o644)?;
    zip.finish().map_err(|e| format!("{}: {e}", out.display()))?;
    let size = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
    eprintln!(
        "fmu-build: wrote {} ({:.1} MiB; default scene `{default_scene}`; resources: {})",
        out.display(),
        size as f64 / 1048576.0,
        packaged.join(", ")
    );
    Ok(())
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
