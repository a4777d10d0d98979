//! The registered verification cases. Each `evaluate` reads only the run's
//! series and its scene (no fitted constants) and says in `note` where the
//! run is worst.
//!
//! To add a case:
//! write `fn my_case(scene: &Scene, series: &Series) -> Result<Evaluation, String>`
//! that takes the reference's parameters from the scene (soil, water, regions,
//! probe positions) and compares the probe columns by name
//! ([`Series::column`], [`Series::interpolate`]) with a function of
//! [`crate::reference`] (`darcy::level_difference`, `terzaghi::Column::history`
//! with `LoadHistory::from_table` of the plate's load table); then add a
//! [`Case`] entry to [`registry`] with the scene file, three or more spacings
//! (coarsest first) and the measures with their tolerances.

use super::{Case, Curve, Evaluation, Measure};
use crate::output::Series;
use crate::reference::{darcy, martin_moyce};
use crate::reference::terzaghi::{Column, LoadHistory};
use crate::scene::{MotionSection, ProbeKind, Scene, ShapeSection};

const CONSOLIDATION_MEASURES: &[Measure] = &[
    Measure {
        name: "max over t = 0.5, 2, 8 s of |u_sph − u_Terzaghi| / q at excess_pore_pressure_base, \
               for the plate's load table",
        tolerance: 0.05,
    },
    Measure {
        name: "the same for the contact stress the plate applied (probe plate_stress: its lag behind the load \
               does not count)",
        tolerance: 0.05,
    },
];

const CONSOLIDATION_SOURCE: &str = "Terzaghi (1943) series with the Biot storage of compressible water, \
     cv = k / (γw (1/M + n/Kf)), p0 = q / (1 + n M / Kf), Duhamel superposition \
     (src/reference/terzaghi.rs) of the plate's load table and, second measure, of the \
     contact stress the run recorded (probe plate_stress, piecewise linear between rows); \
     M, n, k, Kf = ρ0 cf² and H from the scene.";

/// Every case `mudline verify` knows, in report order.
pub fn registry() -> Vec<Case> {
    vec![
        Case {
            name: "dam_break",
            description: "Water column (width a, height 2a) released in a tank; surge-front position \
                          Z = x/a against T = t·√(2g/a) for T ≤ 2.5.",
            scene_file: "dam_break.toml",
            spacings_m: &[0.04, 0.02, 0.01],
            // T = 2.5 is t = 0.564 s for a = 1 m; a little margin for interpolation.
            end_time_s: Some(0.6),
            modify: None,
            min_steps: None,
            measures: &[Measure { name: "max |Z_sph − Z_ref| / Z_ref over reference points with T ≤ 2.5", tolerance: 0.05 }],
            reference_source: "Martin & Moyce (1952), Phil. Trans. R. Soc. A 244, 312–324, Tables 2 and 6 \
                               (n² = 2, a = 2.25 in), transcribed in TormodLandet/Ocellaris \
                               scripts/plot_dam_break.py; their Fig. 3 as digitised in pypr/pysph \
                               pysph/examples/db_exp_data.py is drawn for comparison \
                               (docs/reference/martin_moyce_1952*.csv).",
            evaluate: dam_break,
        },
        Case {
            name: "hydrostatic",
            description: "Water over saturated soil at rest: pore pressure stays hydrostatic and \
                          effective stress geostatic, over the whole run (start-up included) and at \
                          its end, after at least 20,000 steps (the issue's reading).",
            scene_file: "hydrostatic.toml",
            spacings_m: &[0.2, 0.1, 0.05],
            end_time_s: None,
            // The scene's CFL step is Δd / (181 m/s) (9,100 / 18,100 / 36,200
            // steps in 10 s at Δd 0.2 / 0.1 / 0.05 m): 120 s/m · Δd is about
            // 21,700 steps at every spacing; `min_steps` fails a run that
            // takes fewer.
            modify: Some(|s: &mut Scene| s.simulation.end_time_s = 120.0 * s.simulation.spacing_m),
            min_steps: Some(20_000),
            measures: &[
                Measure { name: "max over t of |p − ρ g (L − z)| / (ρ g (L − z)) at pore_pressure_base", tolerance: 0.01 },
                Measure {
                    name: "max over t of |σ'zz − σ'zz,geo| / |σ'zz,geo| at effective_stress_zz_base, _mid",
                    tolerance: 0.02,
                },
                Measure { name: "the same for p at the end of the run (≥ 20,000 steps)", tolerance: 0.01 },
                Measure { name: "the same for σ'zz at the end of the run (≥ 20,000 steps)", tolerance: 0.02 },
            ],
            reference_source: "hydrostatic p = ρ0 g (L − z) with L = water.reference_level_m; geostatic \
                               σ'zz = −γ' (z_s − z), γ' = (1 − n)(ρ̃s − ρ̃f) g, z_s the top of the soil region \
                               (method.md §5).",
            evaluate: hydrostatic,
        },
        Case {
            name: "consolidation",
            description: "1-D consolidation under a load plate, drained at the top and undrained at the base \
                          (Wu et al. 2018, Section 6.2): excess pore pressure at the base against Terzaghi \
                          with Biot storage for the plate's load history.",
            scene_file: "consolidation.toml",
            spacings_m: &[1.0, 0.5, 0.25],
            end_time_s: None,
            modify: None,
            min_steps: None,
            measures: CONSOLIDATION_MEASURES,
            reference_source: CONSOLIDATION_SOURCE,
            evaluate: consolidation,
        },
        Case {
            name: "consolidation_stiff_water",
            description: "The consolidation column with stiffer pore water, cf = 300 m/s (Kf = 90 MPa instead of \
                          9.5 MPa): nearly incompressible water, the paper's reading (undrained start p0 ≈ q), \
                          against the same Terzaghi solution for this Kf.",
            scene_file: "consolidation.toml",
            spacings_m: &[1.0, 0.5, 0.25],
            end_time_s: None,
            modify: Some(|s: &mut Scene| {
                if let Some(w) = s.water.as_mut() {
                    w.sound_speed_m_s = 300.0;
                }
                // the stiffer column needs its own damping (the scene's rule, for this Kf)
                if let Ok(c) = plate_damping_rule(s) {
                    for b in &mut s.bodies {
                        if let MotionSection::Load { damping_n_s_m, .. } = &mut b.motion {
                            *damping_n_s_m = c;
                        }
                    }
                }
            }),
            min_steps: None,
            measures: CONSOLIDATION_MEASURES,
            reference_source: CONSOLIDATION_SOURCE,
            evaluate: consolidation,
        },
        Case {
            name: "oedometer",
            description: "Oedometer after Anura3D's 1-D consolidation benchmark (H = 1 m, q = 10 kPa, E = 1 MPa, \
                          ν = 0.3, n = 0.4, k = 0.01 m/s, Kw = 21.5 MPa) under a load plate, drained at the top \
                          through 0.2 m of free water, undrained at the base: the excess pore pressure along the \
                          column against Terzaghi with Biot storage at the benchmark's times Tv = 0.126, 0.403, \
                          0.848, 2.0.",
            scene_file: "oedometer.toml",
            spacings_m: &[0.1, 0.05, 0.025],
            end_time_s: None,
            modify: None,
            min_steps: None,
            measures: &[
                Measure {
                    name: "max over Tv = 0.126, 0.403, 0.848, 2.0 of the RMS over the column's probes of \
                           (u_sph − u_Terzaghi) / q, for the plate's load table",
                    tolerance: 0.03,
                },
                Measure {
                    name: "the same for the contact stress the plate applied (probe plate_stress: its lag behind \
                           the load does not count)",
                    tolerance: 0.03,
                },
            ],
            reference_source: CONSOLIDATION_SOURCE,
            evaluate: oedometer,
        },
        Case {
            name: "utube",
            description: "U-tube seepage (Wu et al. 2018, Section 6.1): the level difference between the \
                          two water columns decays through the soil plug as Darcy's law says. L is read \
                          as the x-extent of the (single, rectangular) soil region, the flow being \
                          horizontal through the bottom of the U.",
            scene_file: "utube.toml",
            spacings_m: &[0.2, 0.1, 0.05],
            end_time_s: None,
            modify: None,
            min_steps: None,
            measures: &[Measure { name: "max over 0–200 s of |δZ/δZ0 − exp(−2kt/L)| at level_difference", tolerance: 0.03 }],
            reference_source: "Darcy's law, δZ = δZ0 exp(−2k(t − t0)/L) (Wu et al. 2018, Eq. 51; \
                               src/reference/darcy.rs); δZ0 = the run's level difference at t = 0.",
            evaluate: utube,
        },
    ]
}

/// Column name of the front probe in `dam_break.toml`.
const FRONT: &str = "front_position";
/// Largest T compared.
const T_MAX: f64 = 2.5;

fn dam_break(scene: &Scene, series: &Series) -> Result<Evaluation, String> {
    let water = scene.water.as_ref().ok_or("scene has no [water]")?;
    let region = water.regions.first().ok_or("water has no regions")?;
    let (xr, zr) = match (region.x_m, region.z_m) {
        (Some(x), Some(z)) => (x, z),
        _ => return Err("water.regions[0] must be a rectangle (x_m, z_m)".into()),
    };
    let a = xr[1] - xr[0];
    let wall = scene.domain.x_min_m;
    let n2 = (zr[1] - zr[0]) / a;
    let g = scene.simulation.gravity_m_s2;
    let front = series
        .column(FRONT)
        .ok_or_else(|| format!("series has no `{FRONT}` column (has: {})", series.names().join(", ")))?;
    let table = martin_moyce::table();
    let mut worst = (0.0, 0.0);
    let mut samples = Vec::new();
    let mut error: f64 = 0.0;
    for p in table.iter().filter(|p| p.t <= T_MAX) {
        let t = martin_moyce::time_s(p.t, a, g);
        let x = series.interpolate(FRONT, t).ok_or_else(|| {
            format!(
                "no front value at t = {t:.4} s (T = {}); the series ends at t = {:.4} s",
                p.t,
                series.time_s.last().copied().unwrap_or(0.0)
            )
        })?;
        let z = (x - wall) / a;
        let rel = (z - p.z).abs() / p.z;
        if rel > error {
            error = rel;
            worst = (p.t, z - p.z);
        }
        samples.push(z);
    }
    let sph: Vec<(f64, f64)> = series
        .time_s
        .iter()
        .zip(front)
        .map(|(&t, &x)| (martin_moyce::dimensionless_time(t, a, g), (x - wall) / a))
        .filter(|(t, _)| *t <= 3.0)
        .collect();
    let mut note = format!(
        "worst at T = {:.2} (Z_sph − Z_ref = {:+.3}, SPH {}).",
        worst.0,
        worst.1,
        if worst.1 > 0.0 { "ahead" } else { "behind" }
    );
    if (n2 - 2.0).abs() > 1e-9 {
        note.push_str(&format!(" Warning: column height/width = {n2}, the reference is for n² = 2."));
    }
    Ok(Evaluation {
        errors: vec![error],
        sph: vec![Curve { label: "SPH".into(), points: sph }],
        reference: vec![
            Curve { label: "Martin & Moyce (1952), Tables 2, 6".into(), points: table.iter().map(|p| (p.t, p.z)).collect() },
            Curve {
                label: "Martin & Moyce (1952), Fig. 3, a = 2.25 in".into(),
                points: martin_moyce::fig3(2.25).iter().filter(|p| p.t <= 3.5).map(|p| (p.t, p.z)).collect(),
            },
        ],
        samples,
        x_label: "T = t·√(2g/a) [-]".into(),
        y_label: "Z = x/a [-]".into(),
        note,
    })
}

/// (x, z) of a point probe by name.
fn probe_point(scene: &Scene, name: &str) -> Result<(f64, f64), String> {
    let p = scene.probes.iter().find(|p| p.name == name).ok_or_else(|| format!("scene has no probe `{name}`"))?;
    match p.kind {
        ProbeKind::PorePressure { x_m, z_m }
        | ProbeKind::ExcessPorePressure { x_m, z_m }
        | ProbeKind::EffectiveStress { x_m, z_m, .. }
        | ProbeKind::Velocity { x_m, z_m, .. } => Ok((x_m, z_m)),
        _ => Err(format!("probe `{name}` is not a point probe")),
    }
}

fn column<'a>(series: &'a Series, name: &str) -> Result<&'a [f64], String> {
    series.column(name).ok_or_else(|| format!("series has no `{name}` column (has: {})", series.names().join(", ")))
}

/// Largest |v/ref − 1| over a column (NaN values count as failures: infinite).
fn max_rel(col: &[f64], reference: f64) -> f64 {
    col.iter().map(|v| if v.is_finite() { (v / reference - 1.0).abs() } else { f64::INFINITY }).fold(0.0, f64::max)
}

fn hydrostatic(scene: &Scene, series: &Series) -> Result<Evaluation, String> {
    let water = scene.water.as_ref().ok_or("scene has no [water]")?;
    let soil = scene.soil.as_ref().ok_or("scene has no [soil]")?;
    let g = scene.simulation.gravity_m_s2;
    let rho_f = water.density_kg_m3;
    let level = water.reference_level_m;
    let surface = soil
        .regions
        .iter()
        .filter_map(|r| r.z_m.map(|z| z[1]).or_else(|| r.polygon_m.as_ref().map(|p| p.iter().map(|v| v[1]).fold(f64::MIN, f64::max))))
        .fold(f64::MIN, f64::max);
    let gamma_eff = (1.0 - soil.porosity) * (soil.grain_density_kg_m3 - rho_f) * g;

    let (_, zp) = probe_point(scene, "pore_pressure_base")?;
    let p_ref = rho_f * g * (level - zp);
    let p = column(series, "pore_pressure_base")?;
    let e_p = max_rel(p, p_ref);
    // (an empty series has no end state: infinite)
    let end_rel = |col: &[f64], reference: f64| col.last().map_or(f64::INFINITY, |&v| max_rel(&[v], reference));
    let e_p_end = end_rel(p, p_ref);
    let mut e_s_end: f64 = 0.0;

    let mut e_s: f64 = 0.0;
    let mut sph = vec![Curve {
        label: "p / p_hydro (base)".into(),
        points: series.time_s.iter().zip(p).map(|(&t, &v)| (t, v / p_ref)).collect(),
    }];
    let mut worst = String::new();
    for name in ["effective_stress_zz_base", "effective_stress_zz_mid"] {
        let (_, z) = probe_point(scene, name)?;
        let s_ref = -gamma_eff * (surface - z);
        let col = column(series, name)?;
        let e = max_rel(col, s_ref);
        e_s_end = e_s_end.max(end_rel(col, s_ref));
        if e >= e_s {
            e_s = e;
            worst = name.into();
        }
        sph.push(Curve {
            label: format!("σ'zz / σ'geo ({})", name.trim_start_matches("effective_stress_zz_")),
            points: series.time_s.iter().zip(col).map(|(&t, &v)| (t, v / s_ref)).collect(),
        });
    }
    let t_end = series.time_s.last().copied().unwrap_or(0.0);
    let reference = vec![Curve { label: "hydrostatic / geostatic (= 1)".into(), points: (0..=10).map(|k| (t_end * k as f64 / 10.0, 1.0)).collect() }];
    Ok(Evaluation {
        errors: vec![e_p, e_s, e_p_end, e_s_end],
        sph,
        reference,
        samples: Vec::new(),
        x_label: "t [s]".into(),
        y_label: "SPH / reference [-]".into(),
        note: format!("p_hydro = {p_ref:.1} Pa at z = {zp} m; stress worst at {worst}."),
    })
}

/// The soil column of a consolidation scene as a Terzaghi [`Column`]: one
/// rectangular soil region of uniform E; the base is the region's bottom.
/// Returns the column and the elevation of its base [m].
pub fn terzaghi_column(scene: &Scene) -> Result<(Column, f64), String> {
    let soil = scene.soil.as_ref().ok_or("scene has no [soil]")?;
    let water = scene.water.as_ref().ok_or("scene has no [water]")?;
    let [region] = soil.regions.as_slice() else {
        return Err(format!("soil.regions: the Terzaghi reference needs one region (found {})", soil.regions.len()));
    };
    let z = region.z_m.ok_or("soil.regions[0] must be a rectangle (z_m)")?;
    if soil.youngs_modulus_gradient_pa_m != 0.0 {
        return Err("soil.youngs_modulus_gradient_pa_m must be 0 for the Terzaghi reference".into());
    }
    let col = Column::from_youngs(
        z[1] - z[0],
        soil.permeability_m_s,
        soil.youngs_modulus_pa,
        soil.poisson_ratio,
        soil.porosity,
        water.density_kg_m3,
        water.sound_speed_m_s,
        scene.simulation.gravity_m_s2,
    );
    Ok((col, z[0]))
}

/// The first load-controlled body of a scene, its load table, and the area it
/// loads: the width where the plate overlaps the soil (per metre in plane
/// strain) or that annulus (r–z) [m²].
fn load_plate(scene: &Scene) -> Result<(&crate::scene::BodySection, &[[f64; 2]], f64), String> {
    let (body, table) = scene
        .bodies
        .iter()
        .find_map(|b| match &b.motion {
            MotionSection::Load { table, .. } => Some((b, table)),
            _ => None,
        })
        .ok_or("scene has no body with motion.kind = \"load\"")?;
    let ShapeSection::Polygon { points_m } = &body.shape else {
        return Err(format!("body `{}`: the load plate must be a polygon", body.name));
    };
    let (px0, px1) = points_m.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p[0]), b.max(p[0])));
    let soil = scene.soil.as_ref().ok_or("scene has no [soil]")?;
    let sx = soil.regions.first().and_then(|r| r.x_m).ok_or("soil.regions[0] must be a rectangle (x_m)")?;
    let (x0, x1) = (px0.max(sx[0]), px1.min(sx[1]));
    if x1 <= x0 {
        return Err(format!("body `{}` does not overlap the soil in x", body.name));
    }
    let area = match scene.simulation.geometry {
        crate::scene::Geometry::PlaneStrain => x1 - x0,
        crate::scene::Geometry::Axisymmetric => std::f64::consts::PI * (x1 * x1 - x0 * x0),
    };
    Ok((body, table, area))
}

/// The surface load q(t) [Pa] of the first load-controlled body: its load
/// table over the area it loads. Returns the history and the name of the body.
pub fn plate_load_history(scene: &Scene) -> Result<(LoadHistory, String), String> {
    let (body, table, area) = load_plate(scene)?;
    let rows: Vec<[f64; 2]> = table.iter().map(|r| [r[0], r[1] / area]).collect();
    Ok((LoadHistory::from_table(&rows), body.name.clone()))
}

/// Fraction of critical damping for a Newton load plate on the consolidation
/// column: enough to stop the plate ringing on the undrained column, little
/// enough that the damper's share of the load (c × settlement speed) stays
/// below 1 % once the ramp is over.
pub const PLATE_DAMPING_RATIO: f64 = 0.4;

/// Damping [N·s/m, per m in plane strain] of the load plate of a consolidation
/// scene, which must follow Newton's law: PLATE_DAMPING_RATIO × 2√(k m), with
/// k = A (M + Kf/n) / H the undrained column's stiffness under the loaded area A
/// and m the plate's mass.
pub fn plate_damping_rule(scene: &Scene) -> Result<f64, String> {
    let (col, _) = terzaghi_column(scene)?;
    let (body, _, area) = load_plate(scene)?;
    let MotionSection::Load { method: crate::scene::LoadMethod::Newton, mass_kg, .. } = body.motion else {
        return Err(format!("body `{}`: the damping rule needs motion.method = \"newton\"", body.name));
    };
    let undrained = col.constrained_modulus_pa() + col.water_bulk_modulus_pa() / col.porosity;
    let stiffness = area * undrained / col.height_m;
    Ok(PLATE_DAMPING_RATIO * 2.0 * (stiffness * mass_kg).sqrt())
}

/// Times at which the consolidation case compares [s].
const CONSOLIDATION_TIMES: [f64; 3] = [0.5, 2.0, 8.0];

fn consolidation(scene: &Scene, series: &Series) -> Result<Evaluation, String> {
    let (col, base) = terzaghi_column(scene)?;
    let (target, body) = plate_load_history(scene)?;
    let t_end = series.time_s.last().copied().unwrap_or(0.0);
    let q = target.at(t_end.max(CONSOLIDATION_TIMES[2]));
    if q == 0.0 {
        return Err(format!("body `{body}`: the load is zero"));
    }
    // the stress the plate actually applied (a plate's inertia and damping, or a
    // servo's gain, make it lag the load table)
    let stress = column(series, "plate_stress")?;
    let rows: Vec<[f64; 2]> = series.time_s.iter().zip(stress).map(|(&t, &s)| [t, s]).collect();
    let load = LoadHistory::from_table(&rows);
    let (_, zb) = probe_point(scene, "excess_pore_pressure_base")?;
    column(series, "excess_pore_pressure_base")?;
    let mut error: f64 = 0.0;
    let mut error_applied: f64 = 0.0;
    let mut samples = Vec::new();
    let mut worst = (0.0, 0.0);
    for &t in &CONSOLIDATION_TIMES {
        let u = series
            .interpolate("excess_pore_pressure_base", t)
            .ok_or_else(|| format!("no excess_pore_pressure_base value at t = {t} s (series ends at {t_end} s)"))?;
        let u_ref = col.history(&target, zb - base, t);
        let e = (u - u_ref).abs() / q;
        if e >= error {
            error = e;
            worst = (t, (u - u_ref) / q);
        }
        error_applied = error_applied.max((u - col.history(&load, zb - base, t)).abs() / q);
        samples.push(u / q);
    }
    let mut sph = Vec::new();
    let mut reference = Vec::new();
    for name in ["excess_pore_pressure_base", "excess_pore_pressure_mid"] {
        let (Some(c), Ok((_, z))) = (series.column(name), probe_point(scene, name)) else { continue };
        let label = name.trim_start_matches("excess_pore_pressure_");
        sph.push(Curve { label: format!("u/q {label}"), points: series.time_s.iter().zip(c).map(|(&t, &u)| (t, u / q)).collect() });
        let n = 60;
        reference.push(Curve {
            label: format!("Terzaghi u/q {label} (z = {z} m)"),
            points: (1..=n).map(|k| t_end * k as f64 / n as f64).map(|t| (t, col.history(&target, z - base, t) / q)).collect(),
        });
    }
    reference.push(Curve {
        label: "Terzaghi u/q base, for the applied plate stress".into(),
        points: (1..=60).map(|k| t_end * k as f64 / 60.0).map(|t| (t, col.history(&load, zb - base, t) / q)).collect(),
    });
    Ok(Evaluation {
        errors: vec![error, error_applied],
        sph,
        reference,
        samples,
        x_label: "t [s]".into(),
        y_label: "u / q [-]".into(),
        note: format!(
            "q = {q:.0} Pa, cv = {:.4} m²/s, p0/q = {:.3}; worst at t = {} s ((u_sph − u_ref)/q = {:+.3}).",
            col.cv_m2_s(),
            col.undrained_ratio(),
            worst.0,
            worst.1
        ),
    })
}

/// Time factors Tv = cv t / H² at which the oedometer case compares (the
/// output times of Anura3D's 1-D consolidation benchmark).
pub const OEDOMETER_TIME_FACTORS: [f64; 4] = [0.126, 0.403, 0.848, 2.0];

/// The oedometer: at each Tv, the RMS over every `excess_pore_pressure` probe
/// inside the soil column of (u_sph − u_ref)/q; the measure is the largest of
/// these RMS values, for the load table (first) and for the applied plate
/// stress (second).
fn oedometer(scene: &Scene, series: &Series) -> Result<Evaluation, String> {
    let (col, base) = terzaghi_column(scene)?;
    let (target, body) = plate_load_history(scene)?;
    let t_end = series.time_s.last().copied().unwrap_or(0.0);
    let times: Vec<f64> = OEDOMETER_TIME_FACTORS.iter().map(|tv| tv * col.height_m * col.height_m / col.cv_m2_s()).collect();
    let q = target.at(t_end.max(times[times.len() - 1]));
    if q == 0.0 {
        return Err(format!("body `{body}`: the load is zero"));
    }
    let stress = column(series, "plate_stress")?;
    let rows: Vec<[f64; 2]> = series.time_s.iter().zip(stress).map(|(&t, &s)| [t, s]).collect();
    let applied = LoadHistory::from_table(&rows);
    // the pore-pressure probes inside the column, by elevation
    let mut probes: Vec<(String, f64)> = scene
        .probes
        .iter()
        .filter_map(|p| match p.kind {
            ProbeKind::ExcessPorePressure { z_m, .. } if z_m > base && z_m < base + col.height_m => Some((p.name.clone(), z_m)),
            _ => None,
        })
        .collect();
    if probes.is_empty() {
        return Err("scene has no excess_pore_pressure probe inside the soil column".into());
    }
    probes.sort_by(|a, b| a.1.partial_cmp(&b.1).unwrap());
    for (name, _) in &probes {
        column(series, name)?;
    }
    let (mut error, mut error_applied) = (0.0_f64, 0.0_f64);
    let mut worst = (0.0, 0.0, 0.0);
    let mut samples = Vec::new();
    let mut sph = Vec::new();
    let mut reference = Vec::new();
    for (&tv, &t) in OEDOMETER_TIME_FACTORS.iter().zip(&times) {
        let (mut s2, mut s2_applied, mut worst_here) = (0.0, 0.0, (0.0_f64, 0.0_f64));
        let mut profile = Vec::new();
        for (name, z) in &probes {
            let u = series
                .interpolate(name, t)
                .ok_or_else(|| format!("no {name} value at t = {t:.4} s (Tv = {tv}; series ends at {t_end} s)"))?;
            let d = (u - col.history(&target, z - base, t)) / q;
            let da = (u - col.history(&applied, z - base, t)) / q;
            s2 += d * d;
            s2_applied += da * da;
            if d.abs() >= worst_here.1.abs() {
                worst_here = (*z, d);
            }
            samples.push(u / q);
            profile.push((u / q, (z - base) / col.height_m));
        }
        let rms = (s2 / probes.len() as f64).sqrt();
        if rms >= error {
            error = rms;
            worst = (tv, worst_here.0, worst_here.1);
        }
        error_applied = error_applied.max((s2_applied / probes.len() as f64).sqrt());
        sph.push(Curve { label: format!("Tv = {tv}"), points: profile });
        reference.push(Curve {
            label: format!("Terzaghi Tv = {tv}"),
            points: (0..=40).map(|k| k as f64 / 40.0).map(|x| (col.history(&target, x * col.height_m, t) / q, x)).collect(),
        });
    }
    Ok(Evaluation {
        errors: vec![error, error_applied],
        sph,
        reference,
        samples,
        x_label: "u / q [-]".into(),
        y_label: "z / H [-]".into(),
        note: format!(
            "q = {q:.0} Pa, cv = {:.4} m²/s, p0/q = {:.3}, {} probes; worst at Tv = {} (largest point error \
             (u_sph − u_ref)/q = {:+.3} at z = {} m).",
            col.cv_m2_s(),
            col.undrained_ratio(),
            probes.len(),
            worst.0,
            worst.2,
            worst.1
        ),
    })
}

/// Time window of the U-tube comparison [s].
const UTUBE_T_MAX: f64 = 200.0;

fn utube(scene: &Scene, series: &Series) -> Result<Evaluation, String> {
    let soil = scene.soil.as_ref().ok_or("scene has no [soil]")?;
    let [region] = soil.regions.as_slice() else {
        return Err(format!("soil.regions: the U-tube reference needs one region (found {})", soil.regions.len()));
    };
    let x = region.x_m.ok_or("soil.regions[0] must be a rectangle (x_m)")?;
    let l = x[1] - x[0];
    let k = soil.permeability_m_s;
    let dz = column(series, "level_difference")?;
    let dz0 = *dz.first().ok_or("empty series")?;
    if !(dz0.is_finite() && dz0 != 0.0) {
        return Err(format!("initial level difference is {dz0} m; the case needs a non-zero start"));
    }
    let mut error: f64 = 0.0;
    let mut worst = 0.0;
    let mut samples = Vec::new();
    for (&t, &v) in series.time_s.iter().zip(dz).filter(|(t, _)| **t <= UTUBE_T_MAX) {
        let e = if v.is_finite() { (v / dz0 - darcy::level_difference(1.0, k, l, 0.0, t)).abs() } else { f64::INFINITY };
        if e > error {
            error = e;
            worst = t;
        }
    }
    // fixed sample times for self-convergence (every 20 s)
    for j in 0..=10 {
        if let Some(v) = series.interpolate("level_difference", 20.0 * j as f64) {
            samples.push(v / dz0);
        }
    }
    let t_end = series.time_s.last().copied().unwrap_or(0.0).min(UTUBE_T_MAX);
    Ok(Evaluation {
        errors: vec![error],
        sph: vec![Curve {
            label: "δZ/δZ0".into(),
            points: series.time_s.iter().zip(dz).filter(|(t, _)| **t <= UTUBE_T_MAX).map(|(&t, &v)| (t, v / dz0)).collect(),
        }],
        reference: vec![Curve {
            label: format!("Darcy, k = {k} m/s, L = {l} m"),
            points: (0..=40).map(|j| t_end * j as f64 / 40.0).map(|t| (t, darcy::level_difference(1.0, k, l, 0.0, t))).collect(),
        }],
        samples,
        x_label: "t [s]".into(),
        y_label: "δZ / δZ0 [-]".into(),
        note: format!("δZ0 = {dz0:.4} m, L = {l} m; worst at t = {worst:.1} s."),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const PLATE_SCENE: &str = r#"
[simulation]
description = "plumbing test of the consolidation case"
geometry = "plane_strain"
spacing_m = 0.5
end_time_s = 10.0
[domain]
x_min_m = 0.0
x_max_m = 20.0
z_min_m = 0.0
z_max_m = 12.0
left = "no_slip"
right = "no_slip"
bottom = "no_slip"
top = "open"
[water]
sound_speed_m_s = 97.5
reference_level_m = 10.0
[[water.regions]]
x_m = [0.0, 20.0]
z_m = [0.0, 10.0]
[soil]
grain_density_kg_m3 = 2000.0
porosity = 0.33
youngs_modulus_pa = 20.1e6
poisson_ratio = 0.2
friction_angle_deg = 30.0
dilatancy_angle_deg = 0.0
cohesion_pa = 1.0e5
permeability_m_s = 0.01
[[soil.regions]]
x_m = [0.0, 20.0]
z_m = [0.0, 10.0]
[[bodies]]
name = "plate"
contacts_water = false
[bodies.shape]
kind = "polygon"
points_m = [[-1.0, 10.0], [21.0, 10.0], [21.0, 11.0], [-1.0, 11.0]]
[bodies.motion]
kind = "load"
table = [[0.0, 0.0], [0.1, 300000.0]]
[[probes]]
name = "excess_pore_pressure_base"
kind = "excess_pore_pressure"
x_m = 10.0
z_m = 0.25
[[probes]]
name = "excess_pore_pressure_mid"
kind = "excess_pore_pressure"
x_m = 10.0
z_m = 5.0
[output]
series_interval_s = 0.05
"#;

    #[test]
    fn consolidation_parameters_come_from_the_scene() {
        let scene = Scene::from_toml(PLATE_SCENE).unwrap();
        let (col, base) = terzaghi_column(&scene).unwrap();
        assert_eq!(base, 0.0);
        assert_eq!(col.height_m, 10.0);
        // E = 20.1 MPa, ν = 0.2: λ = Eν/((1+ν)(1−2ν)) = 5.583 MPa, μ = E/2.4 = 8.375 MPa (the paper's)
        assert!((col.lambda_pa - 5.583e6).abs() < 1e3);
        assert!((col.mu_pa - 8.375e6).abs() < 1e3);
        let (load, body) = plate_load_history(&scene).unwrap();
        assert_eq!(body, "plate");
        // 300 kN/m over the 20 m of soil the plate covers (the plate is 22 m wide)
        assert!((load.at(5.0) - 15e3).abs() < 1e-9);
        assert!((load.at(0.05) - 7.5e3).abs() < 1e-9);
    }

    /// The consolidation scene's plate damping is the rule's value, not a tuned number.
    #[test]
    fn consolidation_scene_damping_follows_the_rule() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes/consolidation.toml");
        let scene = Scene::from_file(&path).unwrap();
        let rule = plate_damping_rule(&scene).unwrap();
        let MotionSection::Load { damping_n_s_m, .. } = scene.bodies[0].motion else { panic!("plate not load driven") };
        // 0.4 × 2√(20 m × 51.1 MPa / 10 m × 78.5 t) = 2.27e6 N·s/m; the scene rounds it to 2.3e6
        assert!((damping_n_s_m / rule - 1.0).abs() < 0.02, "scene {damping_n_s_m:.4e}, rule {rule:.4e}");
    }

    /// A series that is the Terzaghi solution for the oedometer's load table
    /// has zero error for both measures; an offset of 0.02 q at every probe is
    /// an RMS of 0.02.
    #[test]
    fn oedometer_evaluation_of_a_made_up_series() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes/oedometer.toml");
        let scene = Scene::from_file(&path).unwrap();
        let (col, base) = terzaghi_column(&scene).unwrap();
        let (load, _) = plate_load_history(&scene).unwrap();
        let probes: Vec<(String, f64)> = scene
            .probes
            .iter()
            .filter_map(|p| match p.kind {
                ProbeKind::ExcessPorePressure { z_m, .. } => Some((p.name.clone(), z_m)),
                _ => None,
            })
            .collect();
        assert_eq!(probes.len(), 10);
        let series = |offset: f64| {
            let mut names: Vec<String> = probes.iter().map(|(n, _)| format!("{n} [Pa]")).collect();
            names.push("plate_stress [Pa]".into());
            let mut s = Series::new(names);
            for j in 0..=400 {
                let t = 1.6 * j as f64 / 400.0;
                let mut row: Vec<f64> = probes.iter().map(|(_, z)| if t > 0.0 { col.history(&load, z - base, t) + offset } else { 0.0 }).collect();
                row.push(load.at(t));
                s.push(t, &row);
            }
            s
        };
        let ev = oedometer(&scene, &series(0.0)).unwrap();
        // (linear interpolation between rows 4 ms apart)
        assert!(ev.errors[0] < 2e-3 && ev.errors[1] < 2e-3, "{:?}", ev.errors);
        let ev = oedometer(&scene, &series(200.0)).unwrap();
        assert!((ev.errors[0] - 0.02).abs() < 2e-3, "{:?}", ev.errors);
    }

    #[test]
    fn dam_break_evaluation_of_a_made_up_series() {
        // a front that follows the reference exactly has zero error
        let scene = Scene::from_file(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes/dam_break.toml")).unwrap();
        let g = scene.simulation.gravity_m_s2;
        let mut s = Series::new(vec!["front_position [m]".into()]);
        s.push(0.0, &[1.0]);
        for p in martin_moyce::table() {
            s.push(martin_moyce::time_s(p.t, 1.0, g), &[p.z]);
        }
        let ev = dam_break(&scene, &s).unwrap();
        assert!(ev.errors[0] < 1e-12, "{}", ev.errors[0]);
        // 10 % ahead everywhere is an error of 0.1
        let mut ahead = Series::new(vec!["front_position [m]".into()]);
        for (t, x) in s.time_s.iter().zip(&s.columns[0]) {
            ahead.push(*t, &[1.1 * x]);
        }
        assert!((dam_break(&scene, &ahead).unwrap().errors[0] - 0.1).abs() < 1e-12);
        // a series that stops early is an error, not a pass
        let mut short = Series::new(vec!["front_position [m]".into()]);
        short.push(0.0, &[1.0]);
        short.push(0.1, &[1.1]);
        assert!(dam_break(&scene, &short).is_err());
    }

    #[test]
    fn utube_evaluation_of_a_made_up_series() {
        let text = PLATE_SCENE.replace(
            "name = \"excess_pore_pressure_base\"\nkind = \"excess_pore_pressure\"\nx_m = 10.0\nz_m = 0.25",
            "name = \"level_difference\"\nkind = \"level_difference\"\nx_left_m = 1.0\nx_right_m = 19.0",
        );
        assert!(text.contains("x_left_m"));
        let scene = Scene::from_toml(&text).unwrap();
        let mut s = Series::new(vec!["level_difference [m]".into()]);
        for j in 0..=100 {
            let t = 2.0 * j as f64;
            s.push(t, &[darcy::level_difference(0.5, 0.01, 20.0, 0.0, t)]);
        }
        let ev = utube(&scene, &s).unwrap();
        assert!(ev.errors[0] < 1e-12, "{}", ev.errors[0]);
        assert_eq!(ev.samples.len(), 11);
    }
}
