//! The `mudline` command line: `run` a scene, `verify` against references.

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use mudline::{Scene, SceneError};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "mudline", version, about = "Two-phase SPH for saturated soil, water and rigid structures")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene: writes DIR/series.csv (its last line says whether the run
    /// finished or where and why it stopped) and VTK snapshots (DIR/*.vtu, DIR/*.pvd).
    Run {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Override the scene's particle spacing Δd [m] (the allowed range depends on the domain: at least 4h across, at most 2e8 lattice sites).
        #[arg(long, value_name = "M", allow_negative_numbers = true)]
        spacing: Option<f64>,
        /// Override the scene's end time [s] (> 0).
        #[arg(long, value_name = "S", allow_negative_numbers = true)]
        end_time: Option<f64>,
        /// Worker threads, 1 to 1024. Precedence: --threads, then the
        /// RAYON_NUM_THREADS environment variable (0: all cores), then the
        /// scene's simulation.threads, then all cores.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=MAX_THREADS))]
        threads: Option<u64>,
        /// Write no snapshots, whatever the scene says.
        #[arg(long)]
        no_snapshots: bool,
        /// Override the soil's drainage model: coupled (water particles in the
        /// pores, filled to water.reference_level_m if the scene has no water
        /// regions), drained or undrained (still pore water, no water particles).
        #[arg(long, value_enum)]
        drainage: Option<DrainageArg>,
    },
    /// Run the verification cases at several resolutions: DIR/verify.md, verify.csv, one PNG per case.
    Verify {
        /// Only the coarsest resolution of each case.
        #[arg(long)]
        quick: bool,
        /// Output directory.
        #[arg(long, default_value = "verify-out")]
        out: PathBuf,
        /// Directory holding the scene files (default: examples/scenes, from here or the source tree).
        #[arg(long, value_name = "DIR")]
        scenes: Option<PathBuf>,
        /// Run only the cases whose name contains this text.
        #[arg(long, value_name = "TEXT")]
        case: Option<String>,
        /// Skip resolutions finer than this spacing Δd [m].
        #[arg(long, value_name = "M")]
        min_spacing: Option<f64>,
    },
    /// ISO 19905-1 bearing-capacity curve of a spudcan scene as CSV on stdout (d/D from 0 to --to).
    Iso {
        /// Scene file (TOML) with a spudcan body.
        scene: PathBuf,
        /// Largest d/D.
        #[arg(long, default_value_t = 1.0)]
        to: f64,
    },
    /// Time the step loop: particle-steps/s, bytes per particle, wall time, per thread count.
    Bench {
        /// Scene file (default: examples/scenes/dam_break.toml at Δd = 0.0125 m, 12,800 particles).
        scene: Option<PathBuf>,
        /// Override the particle spacing Δd [m].
        #[arg(long, value_name = "M")]
        spacing: Option<f64>,
        /// Timed steps per variant.
        #[arg(long, default_value_t = 1000)]
        steps: u64,
        /// Untimed steps first (the flow gets going, lists reach their size).
        #[arg(long, default_value_t = 100)]
        warmup: u64,
        /// Thread counts to compare, comma separated (default: 1 and all cores).
        #[arg(long, value_delimiter = ',')]
        threads: Vec<usize>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run { scene, out, spacing, end_time, threads, no_snapshots, drainage } => {
            let overrides = Overrides { spacing_m: spacing, end_time_s: end_time, threads: threads.map(|t| t as usize), drainage };
            run(&scene, &out, &overrides, !no_snapshots)
        }
        Command::Verify { quick, out, scenes, case, min_spacing } => verify(quick, &out, scenes, case, min_spacing),
        Command::Iso { scene, to } => iso(&scene, to),
        Command::Bench { scene, spacing, steps, warmup, threads } => bench(scene, spacing, steps, warmup, threads),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn progress_bar(total: u64, template: &str) -> ProgressBar {
    let bar = ProgressBar::new(total);
    if !std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(ProgressStyle::with_template(template).expect("valid template").progress_chars("=> "));
    bar
}

/// `--drainage` values.
#[derive(Clone, Copy, clap::ValueEnum, Debug)]
enum DrainageArg {
    Coupled,
    Drained,
    Undrained,
}

impl From<DrainageArg> for mudline::scene::Drainage {
    fn from(d: DrainageArg) -> Self {
        match d {
            DrainageArg::Coupled => Self::Coupled,
            DrainageArg::Drained => Self::Drained,
            DrainageArg::Undrained => Self::Undrained,
        }
    }
}

/// The most worker threads a run takes (as `simulation.threads`).
use mudline::scene::MAX_THREADS;

/// What the command line sets over the scene file.
struct Overrides {
    spacing_m: Option<f64>,
    end_time_s: Option<f64>,
    threads: Option<usize>,
    drainage: Option<DrainageArg>,
}

/// A command-line value the scene then refuses: the error names the option,
/// what is wrong and what the scene file had, not the file alone.
fn override_error(option: &str, value: impl std::fmt::Display, e: SceneError, file: &Path, had: &str) -> String {
    format!("{option} {value}: {}: {} (the scene file {} has {had})", e.key, e.message, file.display())
}

/// The thread count and where it came from: --threads, RAYON_NUM_THREADS
/// (0: all cores, as rayon reads it), the scene's simulation.threads, or all cores.
fn thread_count(option: Option<usize>, scene: &Scene) -> Result<(usize, &'static str), String> {
    match option {
        Some(n) => Ok((n, "--threads")),
        None => scene.solver_threads(),
    }
}

fn run(scene: &Path, out: &Path, o: &Overrides, snapshots: bool) -> Result<ExitCode, Box<dyn std::error::Error>> {
    let mut sc = Scene::from_file(scene)?;
    if let Some(d) = o.drainage {
        let had = match &sc.soil {
            Some(so) => format!("soil.drainage = {:?}", so.drainage).to_lowercase(),
            None => "no [soil]".into(),
        };
        let name = format!("{d:?}").to_lowercase();
        sc.set_drainage(d.into()).map_err(|e| override_error("--drainage", name, e, scene, &had))?;
    }
    if let Some(dd) = o.spacing_m {
        let (lo, hi) = sc.spacing_limits_m();
        let had = format!("simulation.spacing_m = {}", sc.simulation.spacing_m);
        if !(dd >= lo && dd <= hi) {
            return Err(format!(
                "--spacing {dd}: must be in [{lo:.3e}, {hi}] m for this scene's domain (at least 4h = 4 × {} Δd across, \
                 at most 2e8 lattice sites; the scene file {} has {had})",
                sc.simulation.smoothing_ratio,
                scene.display()
            )
            .into());
        }
        sc.simulation.spacing_m = dd;
        // what else depends on Δd (contact distances at most 2 Δd)
        sc.validate().map_err(|e| override_error("--spacing", dd, e, scene, &had))?;
    }
    if let Some(t) = o.end_time_s {
        if !(t.is_finite() && t > 0.0) {
            let had = format!("simulation.end_time_s = {}", sc.simulation.end_time_s);
            return Err(format!("--end-time {t}: must be a finite time > 0 s (the scene file {} has {had})", scene.display()).into());
        }
        sc.simulation.end_time_s = t;
    }
    let (threads, threads_from) = thread_count(o.threads, &sc)?;
    sc.simulation.threads = Some(threads);
    let report = mudline::scene::build_report(&sc).map_err(|e| e.in_file(scene))?;
    let mut sim = mudline::Simulation::new(sc).map_err(|e| e.in_file(scene))?;
    let t_end = sim.end_time_s();
    // Progress in milliseconds of simulated time; steps/s from the step counter.
    let bar = progress_bar(
        (t_end * 1e3).round().max(1.0) as u64,
        "{spinner} [{elapsed_precise}] [{bar:30}] t = {msg} (ETA {eta})",
    );
    let start = std::time::Instant::now();
    let opts = mudline::output::RunOptions { out_dir: out.to_path_buf(), snapshots };
    let plural = if sim.threads() == 1 { "" } else { "s" };
    eprintln!(
        "{}: {} particles, {} thread{plural} ({threads_from}), writing to {}",
        scene.display(),
        sim.particle_count(),
        sim.threads(),
        out.display()
    );
    eprintln!("{report}");
    for w in report.warnings() {
        eprintln!("warning: {w}");
    }
    let summary = mudline::output::run(&mut sim, &opts, |s| {
        let wall = start.elapsed().as_secs_f64().max(1e-9);
        bar.set_position((s.time_s() * 1e3).round() as u64);
        bar.set_message(format!("{:.4} / {:.4} s, {:.0} steps/s", s.time_s(), t_end, s.steps() as f64 / wall));
    })?;
    bar.finish_and_clear();
    eprintln!(
        "{} particles, {} steps, {:.2} s wall, {:.3e} particle-steps/s; t = {:.6} s; {} series rows, {} snapshots",
        summary.particles,
        summary.steps,
        summary.wall_s,
        summary.particle_steps_per_s(),
        summary.time_s,
        summary.series.len(),
        summary.snapshots
    );
    match summary.error {
        None => Ok(ExitCode::SUCCESS),
        Some(e) => {
            eprintln!("error: the solver stopped at t = {:.6} s (step {}): {e}", sim.time_s(), sim.steps());
            eprintln!("the output up to that time is in {}", out.display());
            Ok(ExitCode::FAILURE)
        }
    }
}

fn verify(quick: bool, out: &Path, scenes: Option<PathBuf>, case: Option<String>, min_spacing: Option<f64>) -> Result<ExitCode, Box<dyn std::error::Error>> {
    let scenes = match scenes {
        Some(d) => d,
        None => mudline::verify::default_scene_dir()?,
    };
    let opts = mudline::verify::VerifyOptions { quick, out_dir: out.to_path_buf(), scene_dir: scenes, filter: case, min_spacing_m: min_spacing };
    let report = mudline::verify::run_all(&opts, |msg| eprintln!("{msg}"))?;
    eprintln!("wrote {}", out.join("verify.md").display());
    Ok(if report.all_passed() { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

fn bench(scene: Option<PathBuf>, spacing: Option<f64>, steps: u64, warmup: u64, threads: Vec<usize>) -> Result<ExitCode, Box<dyn std::error::Error>> {
    let (scene, spacing) = match scene {
        Some(s) => (s, spacing),
        None => (mudline::verify::default_scene_dir()?.join("dam_break.toml"), spacing.or(Some(0.0125))),
    };
    let threads = if threads.is_empty() {
        let all = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
        if all > 1 { vec![1, all] } else { vec![1] }
    } else {
        threads
    };
    if let Some(&t) = threads.iter().find(|&&t| t == 0) {
        return Err(format!("--threads: {t} is not allowed (1 or more)").into());
    }
    let opts = mudline::bench::BenchOptions { scene: &scene, spacing_m: spacing, warmup, steps, threads: &threads };
    eprintln!("bench: {}{}", scene.display(), spacing.map(|d| format!(" at Δd = {d} m")).unwrap_or_default());
    let rows = mudline::bench::run(&opts, |m| eprintln!("{m}"))?;
    print!("{}", mudline::bench::table(&rows));
    Ok(ExitCode::SUCCESS)
}

fn iso(scene: &Path, to: f64) -> Result<ExitCode, Box<dyn std::error::Error>> {
    let sc = Scene::from_file(scene)?;
    if !(to > 0.0 && to <= 5.0) {
        return Err(format!("--to: {to} is outside the allowed range (0, 5]").into());
    }
    let dds: Vec<f64> = (0..=200).map(|k| -0.2 + (to + 0.2) * k as f64 / 200.0).collect();
    let (names, cols, how) = mudline::reference::bearing_capacity::scene_curves(&sc, &dds)?;
    println!("# ISO 19905-1 for {}: {how}", scene.display());
    println!("penetration_over_diameter [-],{}", names.join(","));
    for (k, r) in dds.iter().enumerate() {
        let vals: Vec<String> = cols.iter().map(|c| format!("{:.6e}", c[k])).collect();
        println!("{r:.5},{}", vals.join(","));
    }
    Ok(ExitCode::SUCCESS)
}
