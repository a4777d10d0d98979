//! One PNG per verification case: the SPH curve of every resolution (lines)
//! against the reference (markers), drawn with plotters' bitmap backend.
//!
//! Text needs a font: DejaVu Sans is loaded at run time from
//! `/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf` (Debian package
//! `fonts-dejavu-core`), or from the file named by `MUDLINE_FONT` (the
//! scripts set it to matplotlib's copy when the system has none), and
//! registered with plotters' `ab_glyph` renderer.

use super::{Case, RunResult};
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::OnceLock;

pub const DEFAULT_FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// Registers the font once per process; the error names the file.
pub fn ensure_font() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        let path = std::env::var("MUDLINE_FONT").unwrap_or_else(|_| DEFAULT_FONT.to_string());
        let bytes = std::fs::read(&path)
            .map_err(|e| format!("font {path}: {e} (install fonts-dejavu-core, or set MUDLINE_FONT to a .ttf file)"))?;
        // plotters keeps a 'static reference; the font lives for the process.
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| format!("font {path}: not a usable TrueType/OpenType font"))
    })
    .clone()
}

const COLOURS: [RGBColor; 9] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
];

/// Draws the case's runs and reference into `path`.
pub fn plot_case(case: &Case, runs: &[&RunResult], path: &Path) -> Result<(), String> {
    ensure_font()?;
    let evals: Vec<(&RunResult, &super::Evaluation)> = runs.iter().filter_map(|r| r.evaluation.as_ref().map(|e| (*r, e))).collect();
    let Some((_, first)) = evals.first() else {
        return Err("no run produced curves to plot".into());
    };
    let mut pts: Vec<(f64, f64)> = first.reference.iter().flat_map(|c| c.points.iter().copied()).collect();
    for (_, e) in &evals {
        pts.extend(e.sph.iter().flat_map(|c| c.points.iter().copied()));
    }
    pts.retain(|(x, y)| x.is_finite() && y.is_finite());
    if pts.is_empty() {
        return Err("no finite points to plot".into());
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in &pts {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    let pad = |a: f64, b: f64| if b > a { 0.05 * (b - a) } else { 0.5 * a.abs().max(1.0) };
    let (px, py) = (pad(x0, x1), pad(y0, y1));
    let err = |e: &dyn std::fmt::Debug| format!("{}: {e:?}", path.display());

    let root = BitMapBackend::new(path, (1000, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            match case.measures {
                [m] => format!("{}: {}", case.name, m.name),
                _ => format!("{}: SPH against the reference", case.name),
            },
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d((x0 - px)..(x1 + px), (y0 - py)..(y1 + py))
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc(first.x_label.as_str())
        .y_desc(first.y_label.as_str())
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(|e| err(&e))?;
    for (k, (r, e)) in evals.iter().enumerate() {
        for (j, c) in e.sph.iter().enumerate() {
            // one colour per (resolution, curve); finer resolutions drawn thicker
            let colour = COLOURS[(k * e.sph.len() + j) % COLOURS.len()];
            let style = ShapeStyle { color: colour.to_rgba(), filled: false, stroke_width: 1 + k as u32 };
            let label = format!("{} (Δd = {} m{})", c.label, r.spacing_m, if r.passed { "" } else { ", fails" });
            chart
                .draw_series(LineSeries::new(c.points.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite()), style))
                .map_err(|e| err(&e))?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        }
    }
    for (j, c) in first.reference.iter().enumerate() {
        let style: ShapeStyle = if j == 0 { BLACK.filled() } else { RGBColor(120, 120, 120).stroke_width(1) };
        chart
            .draw_series(c.points.iter().map(move |&(x, y)| Circle::new((x, y), 4, style)))
            .map_err(|e| err(&e))?
            .label(c.label.as_str())
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, style));
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// A log axis label at 1, 2 and 5 times a power of ten (the others stay
/// blank, so the labels do not run into each other).
fn one_two_five(v: &f64) -> String {
    let mantissa = v / 10f64.powf(v.log10().floor());
    if [1.0, 2.0, 5.0, 10.0].iter().any(|m| (mantissa - m).abs() < 1e-6 * m) {
        format!("{v}")
    } else {
        String::new()
    }
}

/// Error against wall time of every run of a case (one line per measure,
/// a point per spacing, log–log), with each measure's tolerance dashed in its
/// colour: the cheapest spacing for a given error is read off it.
pub fn plot_cost(case: &Case, runs: &[&RunResult], path: &Path) -> Result<(), String> {
    ensure_font()?;
    let ok = |(t, e): &(f64, f64)| t.is_finite() && e.is_finite() && *t > 0.0 && *e > 0.0;
    let lines: Vec<Vec<(f64, f64)>> = (0..case.measures.len())
        .map(|m| runs.iter().map(|r| (r.wall_s, r.errors.get(m).copied().unwrap_or(f64::NAN))).filter(ok).collect())
        .collect();
    let pts: Vec<(f64, f64)> = lines.iter().flatten().copied().chain(case.measures.iter().map(|m| (f64::NAN, m.tolerance))).collect();
    let (t0, t1) = pts.iter().filter(|p| p.0.is_finite()).fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (e0, e1) = pts.iter().filter(|p| p.1 > 0.0).fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    if !(t0 <= t1 && e0 <= e1) {
        return Err("no run with a positive error and wall time".into());
    }
    let err = |e: &dyn std::fmt::Debug| format!("{}: {e:?}", path.display());
    let root = BitMapBackend::new(path, (800, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{}: error against wall time", case.name), ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        // at least a decade on each axis, so the log axes carry labels
        .build_cartesian_2d((t0.min(t1 / 10.0) / 1.5..t1 * 1.5).log_scale(), (e0.min(e1 / 10.0) / 1.5..e1 * 1.5).log_scale())
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("wall time of the run [s]")
        .y_desc("error (the case's measure)")
        .x_label_formatter(&one_two_five)
        .y_label_formatter(&one_two_five)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(|e| err(&e))?;
    for (m, (measure, line)) in case.measures.iter().zip(&lines).enumerate() {
        let colour = COLOURS[m % COLOURS.len()];
        let short: String = measure.name.chars().take(48).collect();
        chart
            .draw_series(LineSeries::new(line.iter().copied(), colour.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(format!("measure {}: {short}…", m + 1))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
        chart.draw_series(line.iter().map(|&p| Circle::new(p, 5, colour.filled()))).map_err(|e| err(&e))?;
        let tol = measure.tolerance;
        chart
            .draw_series(DashedLineSeries::new([(t0.min(t1 / 10.0) / 1.5, tol), (t1 * 1.5, tol)], 8, 6, colour.stroke_width(1)))
            .map_err(|e| err(&e))?;
    }
    // the spacing of each point, once (the first measure's points)
    for r in runs.iter().filter(|r| r.errors.first().is_some_and(|e| e.is_finite() && *e > 0.0) && r.wall_s > 0.0) {
        let label = format!("Δd {} m", r.spacing_m);
        chart
            .draw_series(std::iter::once(Text::new(label, (r.wall_s * 1.08, r.errors[0]), ("sans-serif", 14))))
            .map_err(|e| err(&e))?;
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
