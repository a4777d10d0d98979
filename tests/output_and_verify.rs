//! End-to-end checks of the output and verification plumbing on small runs
//! (they check files and structure, not accuracy: `mudline verify` reports that).

use mudline::output::SeriesEnd;
use std::path::{Path, PathBuf};

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mudline-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn run_writes_series_and_snapshots() {
    let mut scene = mudline::Scene::from_file(&scenes().join("dam_break.toml")).unwrap();
    scene.simulation.spacing_m = 0.1;
    scene.simulation.end_time_s = 0.05;
    scene.output.series_interval_s = 0.01;
    scene.output.snapshot_interval_s = 0.02;
    let mut sim = mudline::Simulation::new(scene).unwrap();
    let out = tmp("run");
    let opts = mudline::output::RunOptions { out_dir: out.clone(), snapshots: true };
    let s = mudline::output::run(&mut sim, &opts, |_| {}).unwrap();
    assert!(s.error.is_none());
    assert_eq!(s.series.len(), 6, "rows at t = 0, 0.01, ..., 0.05");
    assert_eq!(s.snapshots, 4, "snapshots at t = 0, 0.02, 0.04 and the end");
    let csv = mudline::output::Series::read_csv(&out.join("series.csv")).unwrap();
    assert_eq!(csv.headers, vec!["front_position [m]"]);
    assert!((csv.time_s[5] - 0.05).abs() < 1e-12);
    // the last line says the run finished, and when (written to 10 digits, as the rows)
    match (&csv.end, &s.series.end) {
        (Some(SeriesEnd::Finished { time_s }), Some(SeriesEnd::Finished { time_s: t })) => {
            assert!((time_s - 0.05).abs() < 1e-12 && *t == s.time_s, "{time_s} s, {t} s");
        }
        other => panic!("series end {other:?}"),
    }
    let text = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let last = text.lines().last().unwrap();
    assert!(last.starts_with("# end: finished at t = 5.0"), "{last}");
    let pvd = std::fs::read_to_string(out.join("water.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 4);
    let vtu = std::fs::read_to_string(out.join("water_00001.vtu")).unwrap();
    for field in ["velocity_m_s", "pressure_Pa", "excess_pore_pressure_Pa", "porosity", "apparent_density_kg_m3", "\"id\""] {
        assert!(vtu.contains(field), "water snapshot lacks {field}");
    }
    assert!(!out.join("soil.pvd").exists(), "no soil in the dam break");
    std::fs::remove_dir_all(&out).ok();
}

/// A run the solver stops early ends its series with where and why.
#[test]
fn a_stopped_run_says_so_at_the_end_of_its_series() {
    let mut scene = mudline::Scene::from_file(&scenes().join("dam_break.toml")).unwrap();
    scene.simulation.spacing_m = 0.1;
    scene.simulation.end_time_s = 0.05;
    scene.simulation.max_steps = Some(3);
    let mut sim = mudline::Simulation::new(scene).unwrap();
    let out = tmp("stopped");
    let s = mudline::output::run(&mut sim, &mudline::output::RunOptions { out_dir: out.clone(), snapshots: false }, |_| {}).unwrap();
    let e = s.error.expect("the step limit stops the run");
    let csv = mudline::output::Series::read_csv(&out.join("series.csv")).unwrap();
    match &csv.end {
        Some(SeriesEnd::Stopped { time_s, step, message }) => {
            assert!((time_s / s.time_s - 1.0).abs() < 1e-9, "{time_s} s, the run stopped at {} s", s.time_s);
            assert!(*time_s < 0.05, "stopped at {time_s} s, before the end time");
            assert_eq!(*time_s, *csv.time_s.last().unwrap(), "the last row is the state at the stop");
            assert_eq!(*step, sim.steps());
            assert_eq!(*message, e.to_string());
            assert!(message.contains("simulation.max_steps = 3"), "{message}");
        }
        other => panic!("series end {other:?}"),
    }
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn verify_quick_dam_break_writes_the_report() {
    let out = tmp("verify");
    let opts = mudline::verify::VerifyOptions { quick: true, out_dir: out.clone(), scene_dir: scenes(), filter: Some("dam_break".into()), min_spacing_m: None };
    let report = mudline::verify::run_all(&opts, |_| {}).unwrap();
    assert_eq!(report.results.len(), 1);
    let r = &report.results[0];
    assert_eq!(r.spacing_m, 0.04);
    assert!(r.failure.is_none(), "{:?}", r.failure);
    assert!(r.errors[0].is_finite() && r.errors[0] >= 0.0);
    assert_eq!(r.passed, r.errors[0] <= 0.05);
    let csv = std::fs::read_to_string(out.join("verify.csv")).unwrap();
    assert!(csv.starts_with("case,Δd [m],particles,steps,wall [s],particle-steps/s,error measure,error value,tolerance,pass"));
    assert_eq!(csv.lines().count(), 2);
    assert!(std::fs::read_to_string(out.join("verify.md")).unwrap().contains("## dam_break"));
    #[cfg(feature = "cli")]
    {
        for name in ["dam_break.png", "dam_break_cost.png"] {
            let png = std::fs::read(out.join(name)).expect("plot written (needs DejaVu Sans: the system's, or MUDLINE_FONT)");
            assert_eq!(&png[1..4], b"PNG", "{name}");
        }
    }
    // without the plotting crate the report says the plot was not written
    #[cfg(not(feature = "cli"))]
    {
        assert!(!out.join("dam_break.png").exists() && !out.join("dam_break_cost.png").exists());
        let why = mudline::verify::PLOT_NEEDS_CLI.to_string();
        assert_eq!(report.skipped, [("dam_break (plot)".to_string(), why.clone()), ("dam_break (cost plot)".to_string(), why)]);
    }
    assert!(out.join("dam_break/dd_0.04/series.csv").is_file());
    std::fs::remove_dir_all(&out).ok();
}
