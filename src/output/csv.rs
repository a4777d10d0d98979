//! Time series writer and reader for `series.csv`.
//!
//! The first column is `time [s]`, then one column per probe with the header
//! `name [unit]` from [`crate::probes::headers`]. Every row is flushed as it is
//! written, so a run that stops with an error keeps every row up to the stop.
//! Missing values (a probe reading a phase that is absent) are written `NaN`.
//!
//! A run that ends writes one last line, a comment, saying how
//! ([`SeriesEnd`]):
//!
//! ```text
//! # end: finished at t = 8.000000000e-1 s
//! # end: stopped at t = 1.234000000e0 s (step 4567): <the solver's error>
//! ```
//!
//! A series without it is of a run that did not end (killed, crashed, or
//! still running). Readers skip lines that start with `#` (numpy's
//! `loadtxt` does by default, pandas with `comment="#"`).

use super::OutputError;
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes rows of (time, probe values) to a CSV file.
pub struct SeriesWriter {
    path: PathBuf,
    out: BufWriter<File>,
    columns: usize,
}

impl SeriesWriter {
    /// Creates (truncates) `path` and writes the header line.
    pub fn create(path: &Path, probe_headers: &[String]) -> Result<Self, OutputError> {
        let file = File::create(path).map_err(|e| OutputError::io(path, e))?;
        let mut w = Self { path: path.to_path_buf(), out: BufWriter::new(file), columns: probe_headers.len() };
        let mut line = String::from("time [s]");
        for h in probe_headers {
            if h.contains(',') || h.contains('"') {
                return Err(OutputError::Format(format!("{}: probe header `{h}` contains a comma or quote", path.display())));
            }
            line.push(',');
            line.push_str(h);
        }
        writeln!(w.out, "{line}").map_err(|e| OutputError::io(&w.path, e))?;
        w.out.flush().map_err(|e| OutputError::io(&w.path, e))?;
        Ok(w)
    }

    /// Appends one row and flushes it to the file.
    pub fn write_row(&mut self, time_s: f64, values: &[f64]) -> Result<(), OutputError> {
        if values.len() != self.columns {
            return Err(OutputError::Format(format!(
                "{}: row has {} values, header has {} probe columns",
                self.path.display(),
                values.len(),
                self.columns
            )));
        }
        let mut line = format!("{time_s:.9e}");
        for v in values {
            line.push(',');
            line.push_str(&format!("{v:.9e}"));
        }
        writeln!(self.out, "{line}").map_err(|e| OutputError::io(&self.path, e))?;
        self.out.flush().map_err(|e| OutputError::io(&self.path, e))
    }

    /// Writes the end line (the last line of the file) and flushes it.
    pub fn finish(&mut self, end: &SeriesEnd) -> Result<(), OutputError> {
        writeln!(self.out, "{end}").map_err(|e| OutputError::io(&self.path, e))?;
        self.out.flush().map_err(|e| OutputError::io(&self.path, e))
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// How a run ended, as the last line of `series.csv` says.
#[derive(Clone, Debug, PartialEq)]
pub enum SeriesEnd {
    /// It reached its end time.
    Finished { time_s: f64 },
    /// The solver stopped it early with an error.
    Stopped { time_s: f64, step: u64, message: String },
}

const END_MARK: &str = "# end: ";

impl std::fmt::Display for SeriesEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SeriesEnd::Finished { time_s } => write!(f, "{END_MARK}finished at t = {time_s:.9e} s"),
            // one line, whatever the message holds
            SeriesEnd::Stopped { time_s, step, message } => {
                write!(f, "{END_MARK}stopped at t = {time_s:.9e} s (step {step}): {}", message.replace(['\n', '\r'], " "))
            }
        }
    }
}

impl SeriesEnd {
    /// Parses an end line as [`SeriesEnd`]'s `Display` writes it.
    pub fn parse(line: &str) -> Option<SeriesEnd> {
        let rest = line.trim_end().strip_prefix(END_MARK)?;
        if let Some(t) = rest.strip_prefix("finished at t = ") {
            return Some(SeriesEnd::Finished { time_s: t.strip_suffix(" s")?.parse().ok()? });
        }
        let rest = rest.strip_prefix("stopped at t = ")?;
        let (t, rest) = rest.split_once(" s (step ")?;
        let (step, message) = rest.split_once("): ")?;
        Some(SeriesEnd::Stopped { time_s: t.parse().ok()?, step: step.parse().ok()?, message: message.to_string() })
    }

    pub fn time_s(&self) -> f64 {
        match self {
            SeriesEnd::Finished { time_s } | SeriesEnd::Stopped { time_s, .. } => *time_s,
        }
    }
}

/// A series held in memory: times and one column per probe.
#[derive(Clone, Debug, Default)]
pub struct Series {
    /// Probe headers as written, `name [unit]` (without the time column).
    pub headers: Vec<String>,
    pub time_s: Vec<f64>,
    /// columns[k][row]
    pub columns: Vec<Vec<f64>>,
    /// How the run ended (None: the file has no end line, the run did not end).
    pub end: Option<SeriesEnd>,
}

impl Series {
    pub fn new(headers: Vec<String>) -> Self {
        let n = headers.len();
        Self { headers, time_s: Vec::new(), columns: vec![Vec::new(); n], end: None }
    }

    pub fn push(&mut self, time_s: f64, values: &[f64]) {
        self.time_s.push(time_s);
        for (c, v) in self.columns.iter_mut().zip(values) {
            c.push(*v);
        }
    }

    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// The column whose probe name (the header without ` [unit]`) is `name`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.headers
            .iter()
            .position(|h| h.split(" [").next() == Some(name))
            .map(|k| self.columns[k].as_slice())
    }

    /// Probe names (headers without units), for error messages.
    pub fn names(&self) -> Vec<&str> {
        self.headers.iter().map(|h| h.split(" [").next().unwrap_or(h)).collect()
    }

    /// Linear interpolation of column `name` at time `t` (None outside the
    /// recorded times or where a bracketing value is not finite).
    pub fn interpolate(&self, name: &str, t: f64) -> Option<f64> {
        let col = self.column(name)?;
        interpolate(&self.time_s, col, t)
    }

    /// Reads a `series.csv` written by [`SeriesWriter`].
    pub fn read_csv(path: &Path) -> Result<Series, OutputError> {
        let f = File::open(path).map_err(|e| OutputError::io(path, e))?;
        let mut lines = BufReader::new(f).lines();
        let header = match lines.next() {
            Some(l) => l.map_err(|e| OutputError::io(path, e))?,
            None => return Err(OutputError::Format(format!("{}: empty file", path.display()))),
        };
        let mut cols = header.split(',');
        if cols.next().map(str::trim) != Some("time [s]") {
            return Err(OutputError::Format(format!("{}: first column must be `time [s]`", path.display())));
        }
        let mut s = Series::new(cols.map(|c| c.trim().to_string()).collect());
        for (i, line) in lines.enumerate() {
            let line = line.map_err(|e| OutputError::io(path, e))?;
            if line.trim().is_empty() {
                continue;
            }
            if line.starts_with('#') {
                if let Some(end) = SeriesEnd::parse(&line) {
                    s.end = Some(end);
                }
                continue;
            }
            let vals: Result<Vec<f64>, _> = line.split(',').map(|v| v.trim().parse::<f64>()).collect();
            let vals = vals.map_err(|e| OutputError::Format(format!("{}: line {}: {e}", path.display(), i + 2)))?;
            if vals.len() != s.headers.len() + 1 {
                return Err(OutputError::Format(format!(
                    "{}: line {} has {} fields, header has {}",
                    path.display(),
                    i + 2,
                    vals.len(),
                    s.headers.len() + 1
                )));
            }
            s.push(vals[0], &vals[1..]);
        }
        Ok(s)
    }
}

/// Linear interpolation of y(x) at `x`, x sorted ascending; None outside
/// [x0, xn] or where a bracketing value is not finite.
pub fn interpolate(x: &[f64], y: &[f64], at: f64) -> Option<f64> {
    if x.is_empty() || at < x[0] || at > x[x.len() - 1] {
        return None;
    }
    let k = x.partition_point(|&v| v < at);
    if k < x.len() && x[k] == at {
        return y[k].is_finite().then_some(y[k]);
    }
    let (x0, x1, y0, y1) = (x[k - 1], x[k], y[k - 1], y[k]);
    if !(y0.is_finite() && y1.is_finite()) {
        return None;
    }
    Some(y0 + (y1 - y0) * (at - x0) / (x1 - x0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_then_read_round_trip() {
        let dir = std::env::temp_dir().join(format!("mudline-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("series.csv");
        let mut w = SeriesWriter::create(&p, &["front [m]".into(), "p [Pa]".into()]).unwrap();
        w.write_row(0.0, &[1.0, f64::NAN]).unwrap();
        w.write_row(0.5, &[2.0, 3.0]).unwrap();
        // read while the writer is still open: rows are already flushed
        let s = Series::read_csv(&p).unwrap();
        assert_eq!(s.headers, vec!["front [m]", "p [Pa]"]);
        assert_eq!(s.len(), 2);
        assert!(s.column("p").unwrap()[0].is_nan());
        assert_eq!(s.interpolate("front", 0.25), Some(1.5));
        assert_eq!(s.interpolate("front", 0.6), None);
        assert_eq!(s.interpolate("p", 0.25), None);
        drop(w);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn end_lines_round_trip_and_readers_skip_them() {
        for end in [
            SeriesEnd::Finished { time_s: 0.8 },
            SeriesEnd::Stopped { time_s: 1.25, step: 4567, message: "soil particle 13 at (1.64, 0.018) m: porosity 0.0092".into() },
        ] {
            assert_eq!(SeriesEnd::parse(&end.to_string()), Some(end.clone()), "{end}");
        }
        let multi = SeriesEnd::Stopped { time_s: 2.0, step: 1, message: "a\nb".into() };
        assert_eq!(multi.to_string().lines().count(), 1);
        let dir = std::env::temp_dir().join(format!("mudline-csv3-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("series.csv");
        let mut w = SeriesWriter::create(&p, &["a [m]".into()]).unwrap();
        w.write_row(0.0, &[1.0]).unwrap();
        assert_eq!(Series::read_csv(&p).unwrap().end, None, "no end line yet");
        w.finish(&SeriesEnd::Finished { time_s: 0.0 }).unwrap();
        let s = Series::read_csv(&p).unwrap();
        assert_eq!((s.len(), s.end), (1, Some(SeriesEnd::Finished { time_s: 0.0 })));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn row_length_is_checked() {
        let dir = std::env::temp_dir().join(format!("mudline-csv2-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut w = SeriesWriter::create(&dir.join("s.csv"), &["a [m]".into()]).unwrap();
        assert!(w.write_row(0.0, &[1.0, 2.0]).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}
