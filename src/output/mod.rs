//! Run output: the probe series (`series.csv`, [`csv`]) and particle
//! snapshots (`.vtu` + `.pvd`, [`vtk`]), and [`run`], the loop that advances a
//! simulation and writes both at the scene's intervals. A solver error stops
//! the loop but not the output: everything up to the error is on disk, the
//! series ends with a line saying where and why it stopped ([`SeriesEnd`]),
//! and the error is returned in the [`RunSummary`].

pub mod csv;
pub mod vtk;

use crate::sim::{Simulation, StepError};
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use csv::{Series, SeriesEnd, SeriesWriter};
pub use vtk::SnapshotWriter;

/// An output file could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{0}")]
    Format(String),
}

impl OutputError {
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io { path: path.to_path_buf(), source }
    }
}

/// What to write during [`run`].
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Directory for `series.csv` and the snapshots (created if missing).
    pub out_dir: PathBuf,
    /// Write snapshots at `scene.output.snapshot_interval_s` (0 = none).
    pub snapshots: bool,
}

/// How a run went.
#[derive(Debug)]
pub struct RunSummary {
    pub particles: usize,
    pub steps: u64,
    pub wall_s: f64,
    /// Simulated time reached [s].
    pub time_s: f64,
    pub snapshots: usize,
    /// The series as written to `series.csv`.
    pub series: Series,
    /// The solver error that stopped the run early, if any.
    pub error: Option<StepError>,
}

impl RunSummary {
    pub fn particle_steps_per_s(&self) -> f64 {
        if self.wall_s > 0.0 {
            self.particles as f64 * self.steps as f64 / self.wall_s
        } else {
            f64::NAN
        }
    }
}

/// Advances `sim` to its end time, writing a series row every
/// `series_interval_s` and a snapshot every `snapshot_interval_s`; `progress`
/// is called after every output interval. Output times are integer multiples
/// of the intervals, so they do not drift; the end time always gets a row and
/// (with snapshots on) a snapshot.
pub fn run(sim: &mut Simulation, opts: &RunOptions, mut progress: impl FnMut(&Simulation)) -> Result<RunSummary, OutputError> {
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| OutputError::io(&opts.out_dir, e))?;
    let headers = crate::probes::headers(sim);
    let mut writer = SeriesWriter::create(&opts.out_dir.join("series.csv"), &headers)?;
    let mut series = Series::new(headers);
    let t_end = sim.end_time_s();
    let dt_series = sim.scene().output.series_interval_s;
    let dt_snap = if opts.snapshots { sim.scene().output.snapshot_interval_s } else { 0.0 };
    let mut snaps = if dt_snap > 0.0 { Some(SnapshotWriter::new(&opts.out_dir)?) } else { None };
    let eps = 1e-9 * t_end.abs().max(1.0);
    let (mut k_series, mut k_snap) = (0u64, 0u64);
    let mut last_snap_t = f64::NEG_INFINITY;
    let t0 = Instant::now();
    let steps0 = sim.steps();
    let mut error = None;
    loop {
        let t = sim.time_s();
        let series_due = dt_series <= 0.0 || t + eps >= k_series as f64 * dt_series || t + eps >= t_end;
        if series_due {
            let v = crate::probes::values(sim);
            writer.write_row(t, &v)?;
            series.push(t, &v);
            k_series = if dt_series > 0.0 { (t / dt_series + 1e-6).floor() as u64 + 1 } else { k_series + 1 };
        }
        if let Some(s) = snaps.as_mut() {
            // on the interval, and once more at the end time (the final state)
            if t + eps >= k_snap as f64 * dt_snap || (t + eps >= t_end && last_snap_t < t - eps) {
                s.write(sim)?;
                last_snap_t = t;
                k_snap = (t / dt_snap + 1e-6).floor() as u64 + 1;
            }
        }
        progress(sim);
        if t + eps >= t_end {
            break;
        }
        let mut next = t_end;
        if dt_series > 0.0 {
            next = next.min(k_series as f64 * dt_series);
        }
        if dt_snap > 0.0 {
            next = next.min(k_snap as f64 * dt_snap);
        }
        if let Err(e) = sim.advance_to(next) {
            // keep the state at the error in the series and snapshots
            let v = crate::probes::values(sim);
            writer.write_row(sim.time_s(), &v)?;
            series.push(sim.time_s(), &v);
            if let Some(s) = snaps.as_mut() {
                s.write(sim)?;
            }
            error = Some(e);
            break;
        }
    }
    let end = match &error {
        None => SeriesEnd::Finished { time_s: sim.time_s() },
        Some(e) => SeriesEnd::Stopped { time_s: sim.time_s(), step: sim.steps(), message: e.to_string() },
    };
    writer.finish(&end)?;
    series.end = Some(end);
    Ok(RunSummary {
        particles: sim.particle_count(),
        steps: sim.steps() - steps0,
        wall_s: t0.elapsed().as_secs_f64(),
        time_s: sim.time_s(),
        snapshots: snaps.map(|s| s.count()).unwrap_or(0),
        series,
        error,
    })
}
