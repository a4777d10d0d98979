//! Issue 22, item 10: `resistance_force` is the mean over the communication
//! step (impulse / step length), `resistance_force_now` the force at the
//! communication point (of the last solver step).
//!
//! One communication step of H from a state S takes several solver steps.
//! The same interval is then replayed from S in communication steps that are
//! exactly those solver steps (each step size computed as fmi2DoStep's loop
//! computes it, from the stable step the FMU reports), so that each replayed
//! step is one solver step whose mean force is that step's force: their sum
//! F_k Δt_k is the impulse over H.

mod fmu_support;

use fmu_support::Fmu;
use mudline::fmi::machine::{Call, Status};
use mudline::fmi::variables::LogCategory;

const SPACING: f64 = 0.5;

/// Solver steps the last fmi2DoStep took (from its logEvents line).
fn solver_steps(f: &Fmu) -> usize {
    let line = f.log.iter().rev().find(|l| l.contains("solver steps in")).expect("a step summary");
    line.split(": ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap()
}

/// dt rounded down to a multiple of 2^-30 s: sums of such steps from a
/// time on that grid are exact, so the replay's times are the step's own.
fn on_grid(dt: f64) -> f64 {
    let g = (-30f64).exp2();
    (dt / g).floor() * g
}

#[test]
fn the_average_is_the_impulse_over_the_step_and_now_is_the_last_force() {
    let mut f = Fmu::new("outputs");
    assert_eq!(f.set_real("velocity", 1.0), Status::Ok);
    assert_eq!(f.init(SPACING), Status::Ok, "{:#?}", f.log);
    assert_eq!(f.call(Call::SetDebugLogging, |i| i.set_debug_logging(true, &[Some(LogCategory::Events.name())])), Status::Ok);
    // 0.5 m into the soil, where the force changes from one solver step to the next
    let mut t = 0.0;
    for _ in 0..8 {
        assert_eq!(f.step(t, 0.0625), Status::Ok, "{:#?}", f.log);
        t += 0.0625;
    }
    let s = f.inst.get_fmu_state();
    // H = 12 dt1 with dt1 a little below the stable step: fmi2DoStep's loop
    // (n = ceil(remaining / stable step), Δt = remaining / n) then takes 12
    // steps of exactly dt1
    const N: usize = 12;
    let dt1 = on_grid(0.95 * f.real("stable_time_step"));
    let h = N as f64 * dt1;
    assert_eq!(f.step(t, h), Status::Ok, "{:#?}", f.log);
    assert_eq!(solver_steps(&f), N, "a step of {h} s");
    let (mean, now) = (f.real("resistance_force"), f.real("resistance_force_now"));
    let d = 6.0; // the sand scene's diameter
    let area = std::f64::consts::PI * d * d / 4.0;
    assert_eq!(f.real("resistance"), mean / area);
    assert_eq!(f.real("resistance_now"), now / area);
    let end = f.outputs();

    // the replay: communication steps of dt1, each one solver step
    assert_eq!(f.call(Call::SetFmuState, |i| i.set_fmu_state(&s)), Status::Ok, "{:#?}", f.log);
    let (mut tb, mut impulse) = (t, 0.0);
    let mut forces = Vec::new();
    for _ in 0..N {
        assert_eq!(f.step(tb, dt1), Status::Ok, "{:#?}", f.log);
        assert_eq!(solver_steps(&f), 1, "the replayed step from {tb} s by {dt1} s is one solver step");
        tb += dt1;
        let (m, k) = (f.real("resistance_force"), f.real("resistance_force_now"));
        // a mean over one solver step is that step's force (up to rounding F dt / dt)
        assert!((m - k).abs() <= 1e-15 * k.abs(), "{m} vs {k}");
        impulse += k * dt1;
        forces.push(k);
    }
    assert_eq!(tb, t + h);
    // the same trajectory: every output as after the one long step, bit for bit
    let replayed = f.outputs();
    let names: Vec<&str> = mudline::fmi::variables::outputs().filter(|v| v.ty == mudline::fmi::variables::Type::Real).map(|v| v.name).collect();
    for ((n, a), b) in names.iter().zip(&end).zip(&replayed) {
        if !n.starts_with("resistance") {
            assert_eq!(a.to_bits(), b.to_bits(), "{n}: {a} after the long step, {b} after the replay");
        }
    }
    eprintln!("{N} solver steps of {dt1} s; forces {forces:?} N; mean {mean} N, impulse / H {} N, now {now} N", impulse / h);
    assert_eq!(mean, impulse / h, "the mean over the step is its impulse over its length");
    assert_eq!(now, *forces.last().unwrap(), "now is the last solver step's force");
    // the force changed within the step, so the two outputs differ
    let (lo, hi) = forces.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), f| (lo.min(*f), hi.max(*f)));
    assert!(hi - lo > 1e-3 * mean.abs(), "the force changes within the step: {forces:?}");
    assert!((now - mean).abs() > 1e-4 * mean.abs(), "now {now} N against the mean {mean} N");
}
