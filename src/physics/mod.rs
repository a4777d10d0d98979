//! Physics, one stage per file.

pub mod artificial_viscosity;
pub mod darcy_drag;
pub mod drucker_prager;
pub mod eos;
pub mod gradient_correction;
pub mod points;
pub mod pore_pressure_diffusion;
pub mod porosity;
pub mod soil_rates;
pub mod walls;
pub mod water_rates;
