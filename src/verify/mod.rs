//! Verification runner: every registered [`Case`] is run at several
//! resolutions, its error measure computed against its reference, and the
//! results written to `DIR/verify.md`, `DIR/verify.csv` and one PNG per case
//! (SPH curves against the reference; drawn with the `cli` feature, which
//! brings plotters, else listed as not written), plus each run's `series.csv`
//! under `DIR/<case>/dd_<Δd>/`.
//!
//! A case is a scene file, a list of spacings (coarsest first), an optional
//! end time, one or more error measures with their tolerances, and an
//! `evaluate` function that turns the run's series into the error values and
//! the curves to plot. Adding a case means writing one `evaluate` function and
//! one entry in [`cases::registry`]; a case whose scene file is missing is
//! listed under "Not run" instead of failing the report.
//!
//! The report also gives the observed order of the error between successive
//! resolutions, p = ln(e_i / e_{i+1}) / ln(Δd_i / Δd_{i+1}), and, with three or
//! more resolutions, the order of self-convergence from the differences of the
//! SPH values at the reference points (independent of the reference's own
//! error, e.g. the scatter of an experiment).
//!
//! `verify.md` is stamped with the commit it was run from ([`source_commit`]:
//! `MUDLINE_COMMIT` if set, else `git rev-parse --short HEAD` in the source
//! tree, marked when the tree has uncommitted changes). Resolutions can be
//! dropped per case with `MUDLINE_VERIFY_MIN_SPACING=CASE=Δd[,CASE=Δd…]`
//! (beside `--min-spacing`, which applies to every case); the report's mode
//! line names every dropped resolution.

pub mod cases;
#[cfg(feature = "cli")]
pub mod plot;

use crate::output::{self, RunOptions, Series};
use crate::scene::Scene;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A curve to plot: label and (x, y) points.
#[derive(Clone, Debug, Default)]
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// An error measure of a case and its tolerance (pass when value ≤ tolerance).
#[derive(Clone, Copy, Debug)]
pub struct Measure {
    pub name: &'static str,
    pub tolerance: f64,
}

/// What a case's `evaluate` returns for one run.
#[derive(Clone, Debug, Default)]
pub struct Evaluation {
    /// The error values, one per measure of the case, in its order.
    pub errors: Vec<f64>,
    /// The run's curves (the runner adds Δd to their labels).
    pub sph: Vec<Curve>,
    /// The reference curves, drawn as markers.
    pub reference: Vec<Curve>,
    /// SPH values at the points where the first error is measured, in a fixed
    /// order (for the self-convergence order; may be empty).
    pub samples: Vec<f64>,
    pub x_label: String,
    pub y_label: String,
    /// Anything the reader should know about this run (e.g. worst point).
    pub note: String,
}

/// A verification case.
pub struct Case {
    pub name: &'static str,
    pub description: &'static str,
    /// Scene file name inside the scene directory.
    pub scene_file: &'static str,
    /// Spacings Δd [m], coarsest first; `--quick` runs the first only.
    pub spacings_m: &'static [f64],
    /// End time override [s] (None: the scene's).
    pub end_time_s: Option<f64>,
    /// A change to the scene before it runs (a variant of a scene file), stated in `description`.
    pub modify: Option<fn(&mut Scene)>,
    /// Fewest steps a run must take for its measures to mean what they say
    /// (a run that ends earlier fails, naming the count).
    pub min_steps: Option<u64>,
    /// The error measures (verify.csv has one row per run and measure).
    pub measures: &'static [Measure],
    /// Where the reference comes from (for the report).
    pub reference_source: &'static str,
    pub evaluate: fn(&Scene, &Series) -> Result<Evaluation, String>,
}

/// One run of one case.
#[derive(Clone, Debug)]
pub struct RunResult {
    pub case: String,
    pub spacing_m: f64,
    pub particles: usize,
    pub steps: u64,
    pub wall_s: f64,
    pub particle_steps_per_s: f64,
    /// One value per measure of the case (NaN where not computed).
    pub errors: Vec<f64>,
    pub measures: Vec<Measure>,
    /// Every measure within its tolerance and the run complete.
    pub passed: bool,
    /// Why the run or its evaluation failed, if it did.
    pub failure: Option<String>,
    pub evaluation: Option<Evaluation>,
}

/// Everything `mudline verify` produced.
#[derive(Debug, Default)]
pub struct Report {
    pub results: Vec<RunResult>,
    /// Cases not run, with the reason.
    pub skipped: Vec<(String, String)>,
}

impl Report {
    pub fn all_passed(&self) -> bool {
        !self.results.is_empty() && self.results.iter().all(|r| r.passed)
    }
}

#[derive(Clone, Debug)]
pub struct VerifyOptions {
    pub quick: bool,
    pub out_dir: PathBuf,
    pub scene_dir: PathBuf,
    /// Only cases whose name contains this.
    pub filter: Option<String>,
    /// Skip resolutions finer than this Δd [m] (None: every one).
    pub min_spacing_m: Option<f64>,
}

/// `examples/scenes` below the working directory, else in the source tree.
pub fn default_scene_dir() -> Result<PathBuf, String> {
    let here = PathBuf::from("examples/scenes");
    if here.is_dir() {
        return Ok(here);
    }
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes");
    if src.is_dir() {
        return Ok(src);
    }
    Err(format!("no scene directory: neither {} nor {} exists (pass --scenes DIR)", here.display(), src.display()))
}

/// The commit the report is run from: `MUDLINE_COMMIT` if set, else the short
/// hash of `HEAD` in the source tree (with "+ uncommitted changes" when the
/// tree differs from it), else "unknown".
pub fn source_commit() -> String {
    if let Ok(c) = std::env::var("MUDLINE_COMMIT") {
        if !c.trim().is_empty() {
            return c.trim().to_string();
        }
    }
    let dir = env!("CARGO_MANIFEST_DIR");
    let git = |args: &[&str]| std::process::Command::new("git").arg("-C").arg(dir).args(args).output().ok();
    match git(&["rev-parse", "--short", "HEAD"]) {
        Some(o) if o.status.success() => {
            let hash = String::from_utf8_lossy(&o.stdout).trim().to_string();
            let clean = git(&["diff", "--quiet", "HEAD", "--", "src", "Cargo.toml", "Cargo.lock", "examples/scenes"])
                .is_some_and(|o| o.status.success());
            if clean {
                hash
            } else {
                format!("{hash} + uncommitted changes")
            }
        }
        _ => "unknown".into(),
    }
}

/// The minimum spacing `MUDLINE_VERIFY_MIN_SPACING` (`CASE=Δd`, comma-separated) sets for a case.
fn per_case_min_spacing(case: &str) -> Result<Option<f64>, String> {
    let Ok(v) = std::env::var("MUDLINE_VERIFY_MIN_SPACING") else { return Ok(None) };
    parse_min_spacings(&v).map(|list| list.into_iter().find(|(c, _)| c == case).map(|(_, m)| m))
}

fn parse_min_spacings(v: &str) -> Result<Vec<(String, f64)>, String> {
    v.split(',')
        .filter(|p| !p.trim().is_empty())
        .map(|p| {
            let (c, m) = p.split_once('=').ok_or_else(|| format!("MUDLINE_VERIFY_MIN_SPACING: `{p}` is not CASE=Δd"))?;
            let m: f64 = m.trim().parse().map_err(|_| format!("MUDLINE_VERIFY_MIN_SPACING: `{m}` is not a spacing in m"))?;
            Ok((c.trim().to_string(), m))
        })
        .collect()
}

/// Observed order between two resolutions.
pub fn observed_order(e_coarse: f64, e_fine: f64, dd_coarse: f64, dd_fine: f64) -> f64 {
    (e_coarse / e_fine).ln() / (dd_coarse / dd_fine).ln()
}

impl RunResult {
    /// Whether measure k is within its tolerance (false if not computed).
    pub fn measure_passed(&self, k: usize) -> bool {
        self.failure.is_none() && self.errors.get(k).is_some_and(|e| e.is_finite() && *e <= self.measures[k].tolerance)
    }
}

/// Runs every registered case (filtered) and writes the report.
pub fn run_all(opts: &VerifyOptions, mut log: impl FnMut(&str)) -> Result<Report, String> {
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| format!("{}: {e}", opts.out_dir.display()))?;
    let mut report = Report::default();
    for case in cases::registry() {
        if let Some(f) = &opts.filter {
            if !case.name.contains(f.as_str()) {
                continue;
            }
        }
        let scene_path = opts.scene_dir.join(case.scene_file);
        if !scene_path.is_file() {
            report.skipped.push((case.name.into(), format!("scene file {} not found", scene_path.display())));
            continue;
        }
        let spacings: &[f64] = if opts.quick { &case.spacings_m[..1] } else { case.spacings_m };
        let case_min = per_case_min_spacing(case.name)?;
        for &dd in spacings.iter().filter(|&&dd| opts.min_spacing_m.is_none_or(|m| dd >= m) && case_min.is_none_or(|m| dd >= m)) {
            log(&format!("{}: Δd = {dd} m ...", case.name));
            let r = run_case(&case, &scene_path, dd, &opts.out_dir);
            let vals: Vec<String> = r
                .measures
                .iter()
                .zip(&r.errors)
                .map(|(m, e)| format!("{} = {e:.4} (tolerance {})", m.name, m.tolerance))
                .collect();
            log(&format!(
                "{}: Δd = {dd} m: {} {}; {} particles, {} steps, {:.1} s{}",
                case.name,
                vals.join(", "),
                if r.passed { "PASS" } else { "FAIL" },
                r.particles,
                r.steps,
                r.wall_s,
                r.failure.as_ref().map(|f| format!("; {f}")).unwrap_or_default()
            ));
            report.results.push(r);
        }
        let runs: Vec<&RunResult> = report.results.iter().filter(|r| r.case == case.name).collect();
        let png = opts.out_dir.join(format!("{}.png", case.name));
        if let Err(e) = plot_case(&case, &runs, &png) {
            log(&format!("{}: plot not written: {e}", case.name));
            report.skipped.push((format!("{} (plot)", case.name), e));
        }
        let png = opts.out_dir.join(format!("{}_cost.png", case.name));
        if let Err(e) = plot_cost(&case, &runs, &png) {
            log(&format!("{}: error-against-wall-time plot not written: {e}", case.name));
            report.skipped.push((format!("{} (cost plot)", case.name), e));
        }
    }
    write_csv(&report, &opts.out_dir.join("verify.csv"))?;
    write_markdown(&report, opts, &opts.out_dir.join("verify.md"))?;
    Ok(report)
}

/// The case's PNG ([`plot::plot_case`]).
#[cfg(feature = "cli")]
fn plot_case(case: &Case, runs: &[&RunResult], png: &Path) -> Result<(), String> {
    plot::plot_case(case, runs, png)
}

/// The case's error against wall time ([`plot::plot_cost`]).
#[cfg(feature = "cli")]
fn plot_cost(case: &Case, runs: &[&RunResult], png: &Path) -> Result<(), String> {
    plot::plot_cost(case, runs, png)
}

#[cfg(not(feature = "cli"))]
fn plot_cost(_case: &Case, _runs: &[&RunResult], _png: &Path) -> Result<(), String> {
    Err(PLOT_NEEDS_CLI.into())
}

/// Without the `cli` feature there is no plotting crate: the plot is reported
/// as not written, the rest of the report is the same.
#[cfg(not(feature = "cli"))]
fn plot_case(_case: &Case, _runs: &[&RunResult], _png: &Path) -> Result<(), String> {
    Err(PLOT_NEEDS_CLI.into())
}

/// Why a build without the `cli` feature writes no PNG.
pub const PLOT_NEEDS_CLI: &str = "built without the cli feature (plotters), which draws the plots";

fn run_case(case: &Case, scene_path: &Path, dd: f64, out_dir: &Path) -> RunResult {
    let mut r = RunResult {
        case: case.name.into(),
        spacing_m: dd,
        particles: 0,
        steps: 0,
        wall_s: 0.0,
        particle_steps_per_s: f64::NAN,
        errors: vec![f64::NAN; case.measures.len()],
        measures: case.measures.to_vec(),
        passed: false,
        failure: None,
        evaluation: None,
    };
    let mut scene = match Scene::from_file(scene_path) {
        Ok(s) => s,
        Err(e) => {
            r.failure = Some(e.to_string());
            return r;
        }
    };
    scene.simulation.spacing_m = dd;
    if let Some(t) = case.end_time_s {
        scene.simulation.end_time_s = t;
    }
    if let Some(f) = case.modify {
        f(&mut scene);
    }
    let mut sim = match crate::Simulation::new(scene.clone()) {
        Ok(s) => s,
        Err(e) => {
            r.failure = Some(e.in_file(scene_path).to_string());
            return r;
        }
    };
    let dir = out_dir.join(case.name).join(format!("dd_{dd}"));
    let summary = match output::run(&mut sim, &RunOptions { out_dir: dir, snapshots: false }, |_| {}) {
        Ok(s) => s,
        Err(e) => {
            r.failure = Some(e.to_string());
            return r;
        }
    };
    r.particles = summary.particles;
    r.steps = summary.steps;
    r.wall_s = summary.wall_s;
    r.particle_steps_per_s = summary.particle_steps_per_s();
    if let Some(e) = &summary.error {
        r.failure = Some(format!("solver stopped at t = {:.6} s: {e}", summary.time_s));
    } else if let Some(n) = case.min_steps.filter(|&n| summary.steps < n) {
        r.failure = Some(format!("the run took {} steps; its measures need at least {n}", summary.steps));
    }
    match (case.evaluate)(&scene, &summary.series) {
        Ok(ev) if ev.errors.len() != case.measures.len() => {
            r.failure = Some(format!("evaluation returned {} values for {} measures", ev.errors.len(), case.measures.len()));
        }
        Ok(ev) => {
            r.errors = ev.errors.clone();
            r.evaluation = Some(ev);
            r.passed = (0..case.measures.len()).all(|k| r.measure_passed(k));
        }
        Err(e) => {
            let prev = r.failure.take().map(|f| format!("{f}; ")).unwrap_or_default();
            r.failure = Some(format!("{prev}evaluation: {e}"));
        }
    }
    r
}

fn write_csv(report: &Report, path: &Path) -> Result<(), String> {
    let mut s = String::from(
        "case,Δd [m],particles,steps,wall [s],particle-steps/s,error measure,error value,tolerance,pass\n",
    );
    for r in &report.results {
        for (k, m) in r.measures.iter().enumerate() {
            let _ = writeln!(
                s,
                "{},{},{},{},{:.3},{:.4e},\"{}\",{:.6e},{},{}",
                r.case,
                r.spacing_m,
                r.particles,
                r.steps,
                r.wall_s,
                r.particle_steps_per_s,
                m.name,
                r.errors[k],
                m.tolerance,
                r.measure_passed(k)
            );
        }
    }
    std::fs::write(path, s).map_err(|e| format!("{}: {e}", path.display()))
}

fn fmt_order(p: f64) -> String {
    if p.is_finite() {
        format!("{p:.2}")
    } else {
        "n/a".into()
    }
}

fn write_markdown(report: &Report, opts: &VerifyOptions, path: &Path) -> Result<(), String> {
    let mut s = String::from("# mudline verification\n\n");
    let mut dropped = String::new();
    if let Some(m) = opts.min_spacing_m {
        let _ = write!(dropped, ", resolutions finer than Δd = {m} m skipped");
    }
    if let Ok(v) = std::env::var("MUDLINE_VERIFY_MIN_SPACING") {
        for (c, m) in parse_min_spacings(&v)? {
            let _ = write!(dropped, ", {c}: resolutions finer than Δd = {m} m skipped");
        }
    }
    let _ = writeln!(
        s,
        "Commit {}. Mode: {}{dropped}. Scenes from `{}`. Every run's series is in `<case>/dd_<Δd>/series.csv`.\n",
        source_commit(),
        if opts.quick { "quick (coarsest resolution only)" } else { "full" },
        opts.scene_dir.display()
    );
    let total: f64 = report.results.iter().map(|r| r.wall_s).sum();
    let _ = writeln!(s, "Wall time of all runs: {total:.0} s.\n");
    s.push_str("| case | Δd [m] | particles | steps | wall [s] | particle-steps/s | error measure | error | tolerance | result |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
    for r in &report.results {
        for (k, m) in r.measures.iter().enumerate() {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {:.1} | {:.3e} | {} | {:.4} | {} | {} |",
                r.case,
                r.spacing_m,
                r.particles,
                r.steps,
                r.wall_s,
                r.particle_steps_per_s,
                m.name.replace('|', "\\|"),
                r.errors[k],
                m.tolerance,
                if r.measure_passed(k) { "pass" } else { "**FAIL**" }
            );
        }
    }
    s.push('\n');
    for case in cases::registry() {
        let runs: Vec<&RunResult> = report.results.iter().filter(|r| r.case == case.name).collect();
        if runs.is_empty() {
            continue;
        }
        let _ = writeln!(s, "## {}\n\n{}\n", case.name, case.description);
        let _ = writeln!(s, "Reference: {}\n", case.reference_source);
        for r in &runs {
            let _ = write!(s, "- Δd = {} m:", r.spacing_m);
            for (k, m) in r.measures.iter().enumerate() {
                let e = r.errors[k];
                let verdict = if r.measure_passed(k) {
                    "passes".to_string()
                } else if e.is_finite() {
                    format!("**fails**, {:.1} times the tolerance", e / m.tolerance)
                } else {
                    "**fails** (not computed)".to_string()
                };
                let _ = write!(s, " {} = {e:.4} (tolerance {}) {verdict};", m.name, m.tolerance);
            }
            if let Some(ev) = &r.evaluation {
                if !ev.note.is_empty() {
                    let _ = write!(s, " {}", ev.note);
                }
            }
            if let Some(f) = &r.failure {
                let _ = write!(s, " {f}");
            }
            s.push('\n');
        }
        // convergence, per measure
        let mut ok: Vec<&&RunResult> = runs.iter().filter(|r| r.evaluation.is_some()).collect();
        ok.sort_by(|a, b| b.spacing_m.partial_cmp(&a.spacing_m).unwrap());
        if ok.len() >= 2 {
            for (k, m) in case.measures.iter().enumerate() {
                let orders: Vec<String> = ok
                    .windows(2)
                    .map(|w| {
                        let p = observed_order(w[0].errors[k], w[1].errors[k], w[0].spacing_m, w[1].spacing_m);
                        format!("{} → {} m: {}", w[0].spacing_m, w[1].spacing_m, fmt_order(p))
                    })
                    .collect();
                let _ = writeln!(s, "\nObserved order of `{}` between successive resolutions: {}.", m.name, orders.join("; "));
            }
            let samp: Vec<&Vec<f64>> = ok.iter().filter_map(|r| r.evaluation.as_ref().map(|e| &e.samples)).collect();
            if samp.len() >= 3 && samp.iter().all(|v| v.len() == samp[0].len() && !v.is_empty()) {
                let diff = |a: &Vec<f64>, b: &Vec<f64>| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
                let mut parts = Vec::new();
                for k in 0..samp.len() - 2 {
                    let (d1, d2) = (diff(samp[k], samp[k + 1]), diff(samp[k + 1], samp[k + 2]));
                    let ratio = ok[k].spacing_m / ok[k + 1].spacing_m;
                    parts.push(format!(
                        "{} / {} / {} m: max differences {:.4}, {:.4}, order {}",
                        ok[k].spacing_m,
                        ok[k + 1].spacing_m,
                        ok[k + 2].spacing_m,
                        d1,
                        d2,
                        fmt_order((d1 / d2).ln() / ratio.ln())
                    ));
                }
                let _ = writeln!(
                    s,
                    "\nSelf-convergence of the SPH values at the reference points (successive resolutions, \
                     independent of the reference): {}.",
                    parts.join("; ")
                );
            }
        } else {
            s.push_str("\nObserved order: needs two or more evaluated resolutions.\n");
        }
        let _ = writeln!(s, "\n![{}]({}.png)\n", case.name, case.name);
        let _ = writeln!(s, "![{} error against wall time]({}_cost.png)\n", case.name, case.name);
    }
    if !report.skipped.is_empty() {
        s.push_str("## Not run\n\n");
        for (c, why) in &report.skipped {
            let _ = writeln!(s, "- {c}: {why}");
        }
    }
    std::fs::write(path, s).map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn observed_order_of_a_known_power_law() {
        // e = C Δd²: halving Δd quarters the error
        assert!((observed_order(0.04, 0.01, 0.2, 0.1) - 2.0).abs() < 1e-12);
        assert!((observed_order(0.3, 0.3, 0.2, 0.1)).abs() < 1e-12);
    }

    #[test]
    fn per_case_minimum_spacings_parse() {
        assert_eq!(parse_min_spacings("utube=0.1, dam_break = 0.02").unwrap(), vec![("utube".into(), 0.1), ("dam_break".into(), 0.02)]);
        assert!(parse_min_spacings("utube").is_err());
        assert!(parse_min_spacings("utube=x").is_err());
        assert!(parse_min_spacings("").unwrap().is_empty());
    }

    #[test]
    fn registry_is_well_formed() {
        let cases = cases::registry();
        assert!(!cases.is_empty());
        for c in &cases {
            assert!(!c.measures.is_empty(), "{}", c.name);
            assert!(c.spacings_m.len() >= 3, "{}: three or more resolutions", c.name);
            assert!(c.spacings_m.windows(2).all(|w| w[1] < w[0]), "{}: coarsest first", c.name);
            assert!(c.measures.iter().all(|m| m.tolerance > 0.0));
        }
        let mut names: Vec<_> = cases.iter().map(|c| c.name).collect();
        names.dedup();
        assert_eq!(names.len(), cases.len());
    }
}
