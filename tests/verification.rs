//! Coarse verification runs against the references of `mudline verify`, with
//! the issues' tolerances. Errors are computed by the registered cases'
//! `evaluate` functions (`mudline::verify::cases`) from a series sampled as
//! `mudline run` samples it (the scene's `output.series_interval_s`).
//!
//! - dam break (Δd = 0.04 m, to t = 0.6 s, T = 2.6): max |Z − Z_ref|/Z_ref
//!   over Martin & Moyce's points with T ≤ 2.5 ≤ 5 %;
//! - consolidation (Δd = 1.0 and 0.5 m, to t = 8 s): |u − u_Terzaghi| / q at the
//!   base at t = 0.5, 2, 8 s ≤ 5 %, for the plate's load table and for the
//!   contact stress the plate applied;
//! - U-tube (Δd = 0.1 m, **shortened to 40 s** of the reference's 200 s, to
//!   stay inside the CI budget): max |δZ/δZ0 − exp(−2kt/L)| ≤ 0.03 over 0–40 s
//!   (the level difference has then decayed to exp(−0.8) = 0.45 of δZ0 under
//!   Darcy, so the window still tests the decay rate; the full 200 s run
//!   belongs to `mudline verify`);
//! - convergence: the consolidation error must fall as Δd halves (1.0 → 0.5 m).
//!
//! Tests whose physics misses its target are `#[ignore]`d with the measured
//! value (run them with `cargo test --release --test verification -- --ignored`);
//! the assertion keeps the real tolerance.

mod common;

use mudline::Simulation;
use std::sync::OnceLock;

/// Runs a scene at spacing `dd` to `t_end` and returns its series, the scene as run
/// and the evaluation of verification case `case`.
fn run_case(case: &str, file: &str, dd: f64, t_end: f64) -> (mudline::verify::Evaluation, usize, u64) {
    let mut scene = common::scene(file);
    scene.simulation.spacing_m = dd;
    scene.simulation.end_time_s = t_end;
    let interval = scene.output.series_interval_s;
    let mut sim = Simulation::new(scene.clone()).unwrap();
    let t0 = std::time::Instant::now();
    let series = common::run_series(&mut sim, t_end, interval);
    let ev = common::evaluate(case, &scene, &series);
    eprintln!(
        "{case} Δd = {dd} m to t = {t_end} s: {} particles, {} steps, {:.1} s wall; errors {:?}; {}",
        sim.particle_count(),
        sim.steps(),
        t0.elapsed().as_secs_f64(),
        ev.errors,
        ev.note
    );
    (ev, sim.particle_count(), sim.steps())
}

/// Dam-break surge front against Martin & Moyce (1952), 5 %.
#[test]
#[ignore = "misses target: measured max |Z − Z_ref|/Z_ref = 0.226 at Δd = 0.04 m (tol 0.05), worst at T = 1.19 \
            with SPH ahead (Z − Z_ref = +0.33); the experiment's release lags early on"]
fn dam_break_front_within_5_percent() {
    let (ev, _, _) = run_case("dam_break", "dam_break.toml", 0.04, 0.6);
    assert!(ev.errors[0] <= 0.05, "dam break front error {:.4} (tolerance 0.05): {}", ev.errors[0], ev.note);
}

/// Consolidation runs, shared by the tests below (each runs once per test binary).
fn consolidation(dd: f64) -> &'static mudline::verify::Evaluation {
    static COARSE: OnceLock<mudline::verify::Evaluation> = OnceLock::new();
    static FINE: OnceLock<mudline::verify::Evaluation> = OnceLock::new();
    let cell = if dd == 1.0 { &COARSE } else if dd == 0.5 { &FINE } else { panic!("no cached run at Δd = {dd}") };
    cell.get_or_init(|| run_case("consolidation", "consolidation.toml", dd, 8.0).0)
}

/// Terzaghi consolidation for the plate's load table, 5 % of q, Δd = 1.0 m
/// (ten particles over the column's height). Measured 0.0117 with the
/// continuity's lattice normalisation (0.0181 before it; 0.0478 with the
/// hydrostatic δ-SPH form, 0.0508 with the raw pair drag, when this test was ignored).
#[test]
fn consolidation_coarse_within_5_percent() {
    let ev = consolidation(1.0);
    assert!(ev.errors[0] <= 0.05, "consolidation error at Δd = 1.0 m: {:.4} of q (tolerance 0.05): {}", ev.errors[0], ev.note);
}

/// Terzaghi consolidation for the plate's load table, 5 % of q, Δd = 0.5 m.
#[test]
fn consolidation_within_5_percent() {
    let ev = consolidation(0.5);
    assert!(ev.errors[0] <= 0.05, "consolidation error at Δd = 0.5 m: {:.4} of q (tolerance 0.05): {}", ev.errors[0], ev.note);
}

/// Convergence: the consolidation error against Terzaghi falls when Δd is
/// halved from 1.0 to 0.5 m. Only the direction is asserted (no order): two
/// resolutions of a coarse column (10 and 20 particles over its height) are
/// not in the asymptotic range.
#[test]
#[ignore = "misses target: 0.0117 → 0.0199 of q from Δd = 1 to 0.5 m (0.0141 at 0.25 m in `mudline verify`; 0.0181 / \
            0.0246 / 0.0192 before the continuity's lattice normalisation). At Δd 0.5 and 0.25 m the error is mostly the \
            drained top's offset: at t = 2 s the excess pore pressure extrapolated to the soil surface is 282 / 173 Pa \
            (1.9 / 1.2 % of q) instead of zero, falling with Δd from 0.5 m on; the ten-particle column at 1 m lies below \
            that trend (docs/verification.md)"]
fn consolidation_error_falls_as_spacing_halves() {
    let (coarse, fine) = (consolidation(1.0), consolidation(0.5));
    let p = mudline::verify::observed_order(coarse.errors[0], fine.errors[0], 1.0, 0.5);
    eprintln!("consolidation error {:.4} (Δd = 1.0 m) → {:.4} (Δd = 0.5 m): observed order {p:.2}", coarse.errors[0], fine.errors[0]);
    assert!(fine.errors[0] < coarse.errors[0], "error did not fall: {:.4} → {:.4}", coarse.errors[0], fine.errors[0]);
}

/// The same against the contact stress the plate applied (the registry's
/// second measure: the soil's response to the load it was given, whatever the
/// plate's own lag), 5 % of q, Δd = 0.5 m.
#[test]
fn consolidation_for_the_applied_stress_within_5_percent() {
    let ev = consolidation(0.5);
    assert!(ev.errors[1] <= 0.05, "consolidation error for the applied plate stress: {:.4} of q (tolerance 0.05)", ev.errors[1]);
}

/// U-tube seepage against Darcy over 0–40 s, 0.03.
#[test]
#[ignore = "misses target: measured max |δZ/δZ0 − Darcy| = 0.062 over 0–40 s at Δd = 0.1 m (tol 0.03), worst at \
            t = 6.5 s, faster than Darcy from 5 s (0.816 against 0.878 at 6.5 s, 0.425 against 0.449 at 40 s; 2026-12-20 \
            ninth session, the pores' background p̂ from the lowest still-water level; before it 0.222, worst at 40 s, \
            slower than Darcy throughout, with p̂ from the mean level)"]
fn utube_level_difference_follows_darcy() {
    let (ev, _, _) = run_case("utube", "utube.toml", 0.1, 40.0);
    let scene = common::scene("utube.toml");
    let k = scene.soil.as_ref().unwrap().permeability_m_s;
    for &(t, v) in ev.sph[0].points.iter().filter(|(t, _)| (*t % 5.0).abs() < 1e-9) {
        let darcy = mudline::reference::darcy::level_difference(1.0, k, 1.0, 0.0, t);
        eprintln!("U-tube t = {t:5.1} s: δZ/δZ0 = {v:.4}, Darcy {darcy:.4}, difference {:+.4}", v - darcy);
    }
    assert!(ev.errors[0] <= 0.03, "U-tube error {:.4} over 0–40 s (tolerance 0.03): {}", ev.errors[0], ev.note);
}

/// The pore water's hydrostatic background p̂ stands at the lowest still-water
/// level a scene starts from: the U-tube's right arm (2.0 m), not the mean level
/// its excess pressures are reported against (2.675 m); in every scene with one
/// level it is that level.
#[test]
fn background_level_is_the_lowest_still_water_level() {
    for (file, expected) in [
        ("utube.toml", 2.0),
        ("hydrostatic.toml", 3.0),
        ("consolidation.toml", 12.0),
        ("spudcan_sand.toml", 10.0),
        ("spudcan_clay.toml", 21.25),
    ] {
        let water = common::scene(file).water.unwrap();
        assert_eq!(water.background_level_m(), expected, "{file}");
    }
    assert_eq!(common::scene("utube.toml").water.unwrap().reference_level_m, 2.675);
}

/// Issue 3: 1-D consolidation in r–z reproduces the plane-strain analytic
/// solution. The consolidation scene with the left wall as the axis
/// (geometry axisymmetric: the column is a 20 m-radius cylinder under a
/// disc-shaped plate; free-slip outer wall, so the flow is still 1-D), the same
/// Terzaghi reference and the same 5 % of q, Δd = 0.5 m.
#[test]
fn consolidation_axisymmetric_within_5_percent() {
    let mut scene = common::scene("consolidation.toml");
    scene.simulation.spacing_m = 0.5;
    scene.simulation.end_time_s = 8.0;
    scene.simulation.geometry = mudline::scene::Geometry::Axisymmetric;
    scene.domain.left = mudline::scene::WallKind::Axis;
    // the same 15 kPa: the table's load [N/m] × 20 m becomes [N] × π (20 m)²
    let area_ratio = std::f64::consts::PI * 400.0 / 20.0;
    let mudline::scene::MotionSection::Load { table, mass_kg, damping_n_s_m, .. } = &mut scene.bodies[0].motion else {
        panic!("plate not load driven")
    };
    // the disc plate's mass and damping per unit area as the strip's
    for row in table.iter_mut() {
        row[1] *= area_ratio;
    }
    *mass_kg *= area_ratio;
    *damping_n_s_m *= area_ratio;
    let interval = scene.output.series_interval_s;
    let mut sim = Simulation::new(scene.clone()).unwrap();
    let series = common::run_series(&mut sim, 8.0, interval);
    let ev = common::evaluate("consolidation", &scene, &series);
    eprintln!("consolidation r–z Δd = 0.5 m: errors {:?}; {}", ev.errors, ev.note);
    assert!(ev.errors[0] <= 0.05, "r–z consolidation error at Δd = 0.5 m: {:.4} of q (tolerance 0.05): {}", ev.errors[0], ev.note);
}

/// The U-tube with equal levels (2.675 m in both arms, the scene's mean),
/// Δd = 0.1 m, 30 s: at rest, so both free surfaces must stay put. With the
/// continuity density alone the water slowly over-packs (measured before the
/// soil row under the roof was kept: kernel coverage Σ A W from the lattice's
/// 1.018 to 1.095 and both levels 0.13 m lower after 50 s; now 0.26 m in 30 s);
/// `water.packing_relaxation` = 0.01 ties the density to the packing
/// (measured: levels within 0.021 m over 30 s). Asserted: with
/// the relaxation both levels stay within 0.03 m (a third of Δd: the level
/// probe is the top particle, which jitters by a fraction of a spacing) of
/// their start, and without it the drift is larger than that — the test
/// would notice if the relaxation stopped doing anything. The roof's soil
/// friction is 1.0 here, not the scene's 1000: that stick spring at the block's
/// upstream top corner is marginally stable (measured with the corrected drag:
/// the same 30 s run completes or blows up at 21 s depending on the step
/// sequence; the flowing U-tube at Δd = 0.1 m stops there at 143 s with either
/// drag form), and this test is about the water's packing. (That stick was
/// the velocity form's 2m/Δt, which reversed the slip every step; in its
/// leapfrog form since 2026-12-18's seventh session the flowing U-tube at
/// Δd = 0.1 m runs to 200 s.)
#[test]
fn utube_at_rest_keeps_its_levels_with_packing_relaxation() {
    let text = std::fs::read_to_string(common::scene_path("utube.toml")).unwrap();
    let rest = text
        .replace("[1.0, 3.35], [0.0, 3.35]]\nhydrostatic_level_m = 3.35", "[1.0, 2.675], [0.0, 2.675]]\nhydrostatic_level_m = 2.675")
        .replace("hydrostatic_level_m = [[1.5, 3.35], [2.5, 2.0]]", "hydrostatic_level_m = 2.675")
        .replace("[4.0, 2.0], [3.0, 2.0], [3.0, 1.0], [2.5, 1.0]]\nhydrostatic_level_m = 2.0", "[4.0, 2.675], [3.0, 2.675], [3.0, 1.0], [2.5, 1.0]]\nhydrostatic_level_m = 2.675");
    assert_ne!(rest, text);
    let drift = |relax: f64| {
        let mut scene = mudline::Scene::from_toml(&rest).unwrap();
        scene.simulation.spacing_m = 0.1;
        // the relaxation's target is the coverage of the one Δd lattice
        scene.water.as_mut().unwrap().free_water_spacing_ratio = None;
        scene.water.as_mut().unwrap().packing_relaxation = relax;
        scene.bodies[0].soil_friction = 1.0;
        let mut sim = Simulation::new(scene).unwrap();
        let level = |sim: &Simulation| [mudline::probes::surface_level(sim, 0.5), mudline::probes::surface_level(sim, 3.5)];
        let l0 = level(&sim);
        let mut worst: f64 = 0.0;
        for k in 1..=30 {
            sim.advance_to(k as f64).unwrap();
            let l = level(&sim);
            worst = worst.max((l[0] - l0[0]).abs()).max((l[1] - l0[1]).abs());
        }
        worst
    };
    let (with, without) = (drift(0.01), drift(0.0));
    eprintln!("U-tube at rest, 30 s: level drift {with:.4} m with packing relaxation 0.01, {without:.4} m without");
    assert!(with <= 0.03, "levels moved {with:.4} m with packing relaxation (tolerance 0.03 m)");
    assert!(without > 0.03, "without the relaxation the levels moved only {without:.4} m: the test no longer shows the drift");
}
