//! # mudline
//!
//! Two-phase mixture SPH for saturated soil, water and rigid structures, after
//! Wu, Wang, Wang & Wang (2018, IJCM 15(7) 1850135); see
//! `docs/method.md` for the equations and where we depart from
//! the paper. Drucker–Prager soil particles and weakly compressible water
//! particles are superimposed, coupled by pore pressure and semi-implicit Darcy
//! drag; rigid polygons touch both phases through frictional sliding contact.
//! Plane strain and axisymmetric (r–z) forms.
//!
//! ## One step ([`sim::Simulation::step`])
//! ```text
//! sort into cells → predict fields → pack points + mirror ghosts
//!   → porosity at water → pressure → rates → CFL → contact → body control
//!   → kick + semi-implicit drag → stress return → drift → checks
//! ```
//!
//! ## Units
//! SI throughout; names carry the unit where it is not obvious (`spacing_m`,
//! `load_n`). Stress is tension positive. In plane strain, masses and forces
//! are per metre of thickness; in axisymmetric scenes they are whole rings.
//!
//! ## Layout
//! `kernel` (Wendland C2), `grid` (cell lists), `particles` (struct-of-arrays),
//! `physics` (one stage per file), `structures` (rigid bodies and contact),
//! `scene` (TOML scenes), `sim` (the step loop), `probes` (series outputs),
//! `fmi` (the only module with `extern "C"` and `unsafe`).

#![deny(unsafe_code)]

pub mod bench;
pub mod fmi;
pub mod grid;
pub mod half_pairs;
pub mod kernel;
pub mod neighbours;
pub mod output;
pub mod particles;
pub mod physics;
pub mod probes;
pub mod reference;
pub mod scene;
pub mod sim;
pub mod structures;
pub mod tensor;
pub mod verify;

pub use scene::{Scene, SceneError};
pub use sim::{SimState, Simulation, StepError};
