//! `mudline run` as a user calls it (the built binary): command-line
//! overrides that are out of range name the option and its range, the thread
//! count's precedence (--threads > RAYON_NUM_THREADS > simulation.threads),
//! the build report and warnings in the log, and series.csv's end line.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes").join(name)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mudline-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A copy of a shipped scene with `from` replaced by `to` (which must occur).
fn edited(dir: &Path, name: &str, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(scene(name)).unwrap();
    assert!(text.contains(from), "{name} lacks `{from}`");
    let p = dir.join(name);
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    p
}

/// `mudline run SCENE ARGS…` with RAYON_NUM_THREADS as given (unset if None).
fn run(scene: &Path, args: &[&str], rayon: Option<&str>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_mudline"));
    c.arg("run").arg(scene).args(args);
    match rayon {
        Some(v) => c.env("RAYON_NUM_THREADS", v),
        None => c.env_remove("RAYON_NUM_THREADS"),
    };
    c.output().expect("mudline runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A dam break of a few steps (200 particles).
fn short_run(out: &Path) -> Vec<&str> {
    vec!["--spacing", "0.1", "--end-time", "0.005", "--no-snapshots", "--out", out.to_str().unwrap()]
}

#[test]
fn an_out_of_range_spacing_names_the_option_and_its_range() {
    let out = tmp("spacing");
    for arg in ["--spacing=-0.5", "--spacing=5", "--spacing=nan"] {
        let o = run(&scene("spudcan_sand.toml"), &[arg, "--out", out.to_str().unwrap()], None);
        let e = stderr(&o);
        assert!(!o.status.success(), "{arg} accepted");
        // it was "spudcan_sand.toml: simulation.spacing_m: = -0.5: must be > 0", an error of the file
        let value = arg.trim_start_matches("--spacing=");
        assert!(e.starts_with(&format!("error: --spacing {}: must be in [8.485e-4, 2.5] m", value.replace("nan", "NaN"))), "{e}");
        assert!(e.contains("the scene file") && e.contains("has simulation.spacing_m = 0.25"), "{e}");
    }
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn an_out_of_range_end_time_or_drainage_names_the_option() {
    let out = tmp("end");
    let o = run(&scene("spudcan_sand.toml"), &["--end-time=-1", "--out", out.to_str().unwrap()], None);
    assert!(!o.status.success());
    assert!(stderr(&o).starts_with("error: --end-time -1: must be a finite time > 0 s (the scene file"), "{}", stderr(&o));
    assert!(stderr(&o).contains("has simulation.end_time_s = 23)"), "{}", stderr(&o));
    let o = run(&scene("dam_break.toml"), &["--drainage", "drained", "--out", out.to_str().unwrap()], None);
    assert!(!o.status.success());
    assert!(stderr(&o).starts_with("error: --drainage drained: soil.drainage: the scene has no [soil]"), "{}", stderr(&o));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn threads_come_from_the_option_then_rayon_num_threads_then_the_scene() {
    let out = tmp("threads");
    let dam = scene("dam_break.toml");
    let threads3 = edited(&out, "dam_break.toml", "[simulation]\n", "[simulation]\nthreads = 3\n");
    let cases: [(&Path, &[&str], Option<&str>, &str); 5] = [
        (&dam, &["--threads", "2"], Some("1"), "2 threads (--threads)"),
        (&dam, &[], Some("1"), "1 thread (RAYON_NUM_THREADS)"),
        (&threads3, &[], Some("2"), "2 threads (RAYON_NUM_THREADS)"),
        (&threads3, &[], None, "3 threads (simulation.threads)"),
        (&threads3, &["--threads", "1"], None, "1 thread (--threads)"),
    ];
    for (file, extra, rayon, expected) in cases {
        let mut args = short_run(&out);
        args.extend_from_slice(extra);
        let o = run(file, &args, rayon);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stderr(&o).contains(&format!("200 particles, {expected}, writing to")), "{extra:?} RAYON_NUM_THREADS={rayon:?}: {}", stderr(&o));
    }
    let o = run(&dam, &short_run(&out), Some("many"));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("RAYON_NUM_THREADS = `many`: must be a whole number of threads from 0 (all cores) to 1024"), "{}", stderr(&o));
    let mut args = short_run(&out);
    args.extend_from_slice(&["--threads", "0"]);
    let o = run(&dam, &args, None);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("'--threads <N>'") && stderr(&o).contains("1..=1024"), "{}", stderr(&o));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn the_log_says_what_was_built_and_the_series_how_the_run_ended() {
    let out = tmp("report");
    let o = run(&scene("spudcan_sand.toml"), &["--spacing", "1.0", "--end-time", "0.01", "--no-snapshots", "--out", out.to_str().unwrap()], None);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("soil.regions[0]: 84 particles, top 7.000000 m (the scene: 7 m), spacing x 1.000000 m, z 1.000000 m"), "{e}");
    assert!(e.contains("mudline (top of the soil as built): 7.000000 m"), "{e}");
    assert!(e.contains("warning: body `spudcan`: underside cone height (underside_height_m) 0.54 m is under one particle spacing Δd = 1 m"), "{e}");
    assert!(e.contains("warning: body `spudcan`: rim"), "{e}");
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    assert_eq!(series.lines().last(), Some("# end: finished at t = 1.000000000e-2 s"));

    // stopped by the step guard: the series says where and why
    let capped = edited(&out, "dam_break.toml", "[simulation]\n", "[simulation]\nmax_steps = 2\n");
    let o = run(&capped, &short_run(&out), None);
    assert!(!o.status.success(), "{}", stderr(&o));
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let last = series.lines().last().unwrap();
    assert!(last.starts_with("# end: stopped at t = ") && last.contains("(step 2): step limit simulation.max_steps = 2 reached"), "{last}");

    // a spudcan 1 m into the sand is refused
    let sunk = edited(&out, "spudcan_sand.toml", "tip_z_m = 7.0 ", "tip_z_m = 6.0 ");
    let o = run(&sunk, &["--spacing", "0.5", "--out", out.to_str().unwrap()], None);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("bodies[0]: `spudcan` covers"), "{}", stderr(&o));
    std::fs::remove_dir_all(&out).ok();
}
