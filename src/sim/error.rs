//! Why a run stopped: typed, with what went wrong, where and when.

use std::fmt;

/// A particle phase, as errors name it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Water,
    Soil,
}

impl fmt::Display for Phase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Phase::Water => "water",
            Phase::Soil => "soil",
        })
    }
}

/// Why a step (or a restore) failed. The message (`Display`) says what to do;
/// the FMU maps every variant to a status by one policy
/// (`fmi::instance::step_error_status`).
#[derive(Clone, Debug, PartialEq)]
pub enum StepError {
    /// A particle's values left their physical range (non-finite, runaway
    /// speed, density or porosity out of bounds) after step `step`; `advice`
    /// says what to change.
    Unstable { phase: Phase, particle: u32, position_m: [f64; 2], time_s: f64, step: u64, dt_s: f64, detail: String, advice: String },
    /// No positive, finite stable time step exists (a non-finite speed or
    /// acceleration somewhere).
    NoStableStep { time_s: f64, step: u64 },
    /// A particle left the cell grid (non-finite or runaway position).
    LeftGrid { phase: Phase, particle: u32, position_m: [f64; 2], time_s: f64 },
    /// A mirrored ghost fell outside the cell grid.
    GhostOutsideGrid { phase: Phase, position_m: [f64; 2] },
    /// A particle crossed an open edge farther than the kernel's reach in one step.
    LeftDomain { phase: Phase, particle: u32, position_m: [f64; 2], time_s: f64, step: u64 },
    /// A moving body is wholly outside the domain; `side` says where it went.
    BodyLeftDomain { body: String, side: String, time_s: f64 },
    /// `simulation.max_steps` steps are done.
    StepLimit { max_steps: u64, time_s: f64 },
    /// The time step asked for is not positive and finite.
    BadTimeStep { dt_s: f64, time_s: f64 },
    /// A restored state belongs to another scene.
    DifferentScene,
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepError::Unstable { phase, particle, position_m: [x, z], time_s, step, dt_s, detail, advice } => write!(
                f,
                "unstable at t = {time_s:.6} s (step {step}, Δt = {dt_s:.3e} s): {phase} particle {particle} at ({x:.4}, {z:.4}) m: \
                 {detail}. {advice}"
            ),
            StepError::NoStableStep { time_s, step } => {
                write!(f, "unstable at t = {time_s:.6} s (step {step}): the stable time step is not positive and finite")
            }
            StepError::LeftGrid { phase, particle, position_m: [x, z], time_s } => write!(
                f,
                "{phase} particle {particle} left the grid at ({x:.4}, {z:.4}) m, t = {time_s:.6} s: the run is unstable \
                 (non-finite or runaway position)"
            ),
            StepError::GhostOutsideGrid { phase, position_m: [x, z] } => {
                write!(f, "{phase} ghost outside the grid at ({x:.4}, {z:.4}) m")
            }
            StepError::LeftDomain { phase, particle, position_m: [x, z], time_s, step } => write!(
                f,
                "{phase} particle {particle} left the domain at ({x:.4}, {z:.4}) m at t = {time_s:.6} s (step {step}): \
                 enlarge the domain past open edges, or the run is unstable (reduce simulation.cfl)"
            ),
            StepError::BodyLeftDomain { body, side, time_s } => write!(
                f,
                "body `{body}` left the domain {side} at t = {time_s:.6} s: it meets no soil or water any more; end the run \
                 earlier, stop the body's motion, or enlarge the domain"
            ),
            StepError::StepLimit { max_steps, time_s } => {
                write!(f, "step limit simulation.max_steps = {max_steps} reached at t = {time_s:.6} s")
            }
            StepError::BadTimeStep { dt_s, time_s } => write!(f, "invalid time step {dt_s} s at t = {time_s:.6} s"),
            StepError::DifferentScene => f.write_str("state belongs to a different scene (particle or body counts differ)"),
        }
    }
}

impl std::error::Error for StepError {}
