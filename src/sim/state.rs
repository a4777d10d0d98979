//! What evolves: the state the FMU saves and restores.

use crate::neighbours::Neighbours;
use crate::particles::{Soil, Water};
use crate::structures::Body;
use serde::{Deserialize, Serialize};

/// Everything that evolves: the state saved and restored by the FMU (its
/// field order is the FMU state's binary layout).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SimState {
    pub water: Option<Water>,
    pub soil: Option<Soil>,
    pub bodies: Vec<Body>,
    pub time_s: f64,
    pub step: u64,
    /// Previous step Δt_{n−1} [s] (0 before the first step).
    pub dt_prev_s: f64,
    /// CFL step of the last force evaluation [s].
    pub dt_cfl_s: f64,
    /// Undrained soil: the time since its excess pore pressure's diffusion
    /// last ran [s] (it runs every `SoilParams::undrained_diffusion_every` steps).
    pub pe_diffusion_pending_s: f64,
    /// Particles reflected back after crossing a wall.
    pub wall_crossings: u64,
    /// Particles that left through an open edge (removed): count and mass
    /// [kg] per phase (water, soil).
    pub left_domain: [(u64, f64); 2],
    /// Neighbour lists and ghost layout of the last rebuild (part of the state
    /// so a restored run sums in the same order and continues bit-identically).
    pub nbr: NeighbourState,
}

/// The clock of the leapfrog.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Clock {
    pub time_s: f64,
    pub step: u64,
    /// Previous step Δt_{n−1} [s] (0 before the first step).
    pub dt_prev_s: f64,
    /// CFL step of the last force evaluation [s].
    pub dt_cfl_s: f64,
    /// Time since the undrained p_e diffusion last ran [s].
    pub pe_diffusion_pending_s: f64,
}

/// Particles that left the run: reflected at walls, removed at open edges.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Losses {
    pub wall_crossings: u64,
    /// Count and mass [kg] per phase (water, soil).
    pub left_domain: [(u64, f64); 2],
}

/// What the last neighbour-list rebuild fixed until the next one.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct NeighbourState {
    /// Cell starts of the real particle arrays (sorted at the rebuild).
    pub water_cells: Vec<u32>,
    pub soil_cells: Vec<u32>,
    /// Ghosts as (source, mirror), in cell order, and their cell starts.
    pub water_ghosts: Vec<[u32; 2]>,
    pub soil_ghosts: Vec<[u32; 2]>,
    pub water_ghost_cells: Vec<u32>,
    pub soil_ghost_cells: Vec<u32>,
    pub ww: Neighbours,
    pub ss: Neighbours,
    pub ws: Neighbours,
    pub sw: Neighbours,
    /// Bound on how far particles (and ghost images) moved since the rebuild [m].
    pub drift_m: f64,
    /// Rebuilds so far.
    pub rebuilds: u64,
}
