//! Packed per-particle records read by the neighbour loops, and the context
//! (kernel, grid, geometry) the loops share.
//!
//! State lives in struct-of-arrays ([`crate::particles`]); each step the values a
//! neighbour contributes are packed once into one cache line and a half per
//! particle, in cell order, for real particles and for ghosts alike, so the same
//! loop serves both.

use crate::grid::{CellGrid, CellIndex};
use serde::{Deserialize, Serialize};
use crate::kernel::Wendland2D;
use std::f64::consts::PI;

/// What the loops need to know about the discretisation.
#[derive(Clone, Copy, Debug)]
pub struct Ctx<'a> {
    pub kernel: Wendland2D,
    pub grid: &'a CellGrid,
    pub axisymmetric: bool,
    /// |g| [m/s²], acting in −z.
    pub gravity: f64,
    /// Δd [m].
    pub spacing: f64,
}

impl Ctx<'_> {
    /// Ring weight w = 2π|r| (axisymmetric) or 1 (plane strain): mass = w ρ A.
    #[inline(always)]
    pub fn ring(&self, x: f64) -> f64 {
        if self.axisymmetric {
            2.0 * PI * x.abs()
        } else {
            1.0
        }
    }

    /// Pair weight w̄ = ring weight of the pair's mean radius.
    #[inline(always)]
    pub fn pair_ring(&self, wa: f64, wb: f64) -> f64 {
        if self.axisymmetric {
            0.5 * (wa + wb)
        } else {
            1.0
        }
    }

    /// Calls `f(j, point, dx, dz, r²)` for every point j of `set` within the
    /// support of (x, z); dx = x − x_j.
    #[inline(always)]
    pub fn for_neighbours<P: HasPos>(&self, set: &PointSet<P>, x: f64, z: f64, mut f: impl FnMut(usize, &P, f64, f64, f64)) {
        if set.pts.is_empty() {
            return;
        }
        let (cx, cz) = self.grid.coords_clamped(x, z);
        let r2max = self.kernel.support_sq;
        for range in set.idx.ranges(self.grid, cx, cz) {
            let start = range.start;
            for (k, p) in set.pts[range].iter().enumerate() {
                let dx = x - p.x();
                let dz = z - p.z();
                let r2 = dx * dx + dz * dz;
                if r2 < r2max {
                    f(start + k, p, dx, dz, r2);
                }
            }
        }
    }
}

pub trait HasPos {
    fn x(&self) -> f64;
    fn z(&self) -> f64;
}

/// A water particle as its neighbours see it. Field order is the pair
/// loops': what the force pass reads of a neighbour fills the first two cache
/// lines (the record is 64-byte aligned), the continuity pass's extras the third.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub struct WaterPoint {
    pub x: f64,
    pub z: f64,
    pub vx: f64,
    pub vz: f64,
    pub m: f64,
    /// Area A = m / (w ρ) [m²].
    pub area: f64,
    /// 1 / ρ (apparent) [m³/kg].
    pub inv_rho: f64,
    /// Local sound speed [m/s].
    pub c: f64,
    /// w p̃: the pressure term of the momentum sum [Pa] (ring weight times pressure).
    pub pw: f64,
    /// w p̂: the hydrostatic background pressure (from the scene's lowest still-water level;
    /// odd across the axis, like `pw`); 0 in scenes without soil and, in plane strain, where
    /// χ = 0. Inside the soil the pressure term's symmetric form takes w p̃ − χ w p̂; the
    /// background goes in pair difference form (plane strain) or as its exact gradient (r–z) [Pa].
    pub wph: f64,
    /// Porosity n.
    pub n: f64,
    /// Kernel gradient correction M = L⁻¹ (symmetric: m11, m12, m22).
    pub m11: f64,
    pub m12: f64,
    pub m22: f64,
    /// w ε |p̃| when p̃ < 0, else 0 (artificial pressure R, Eq. 48) [Pa].
    pub ap: f64,
    /// Ring weight w.
    pub w: f64,
    /// Apparent density n ρ̃ [kg/m³].
    pub rho: f64,
    /// Intrinsic density ρ̃ [kg/m³].
    pub rho_i: f64,
    /// ρ̃ g / c(ρ̃)²: the hydrostatic density gradient for δ-SPH [kg/m⁴].
    pub hyd: f64,
    /// Renormalised gradient of ρ̃ less its hydrostatic part (linear δ-SPH) [kg/m⁴].
    pub gx: f64,
    pub gz: f64,
    /// Pressure p̃ [Pa].
    pub p: f64,
    /// Shepard mean of p̃ over the water around the particle [Pa]: the water
    /// side of the pore-pressure coupling (`water_rates::coupling`).
    pub p_shepard: f64,
    /// Drag coefficient per volume K = n² ρ̃f g / k (0 outside soil) [kg/(m³ s)].
    pub k_drag: f64,
    /// Σ over real soil of A W (drag normalisation).
    pub s_real: f64,
    /// χ of `Water::mixture`.
    pub chi: f64,
    /// Inverse soil moment matrix around the particle (see `Water::coupling_g`).
    pub g11: f64,
    pub g12: f64,
    pub g22: f64,
    /// Ghosts: index of the real particle mirrored and of the mirror
    /// transform (`Walls::mirrors`); real points: own index and u32::MAX.
    pub src: u32,
    pub mirror: u32,
}

/// A soil particle as its neighbours see it.
#[derive(Clone, Copy, Debug, Default)]
pub struct SoilPoint {
    pub x: f64,
    pub z: f64,
    pub vx: f64,
    pub vz: f64,
    pub m: f64,
    /// Apparent density (1 − n) ρ̃s [kg/m³].
    pub rho: f64,
    pub n: f64,
    pub w: f64,
    /// T = w σ' components xx, zz, xz [Pa] (odd across the symmetry axis).
    pub txx: f64,
    pub tzz: f64,
    pub txz: f64,
    /// Area A = m / (w ρ) [m²].
    pub area: f64,
    /// P-wave speed [m/s].
    pub c: f64,
    /// Σ over real water of A W (drag normalisation).
    pub s_real: f64,
    /// Water pressure interpolated at the particle (Shepard) [Pa].
    pub p_bar: f64,
    /// Drained and undrained soil: [`SoilParams::mixture`] at the particle,
    /// (saturated density over the grains' apparent density, buoyancy per
    /// unit grain mass); (1, 0) otherwise. Packed once per step: the still
    /// water's density takes a `powf`, and the forces, contact and CFL
    /// step each need it.
    pub sat: f64,
    pub buoy: f64,
    /// Kernel gradient correction M = L⁻¹ (symmetric: m11, m12, m22).
    pub m11: f64,
    pub m12: f64,
    pub m22: f64,
    /// Ghosts: source index and mirror transform, as for [`WaterPoint`].
    pub src: u32,
    pub mirror: u32,
}

/// Points whose velocity can be refreshed from the state arrays.
pub trait HasVel {
    fn set_vel(&mut self, vx: f64, vz: f64);
    fn src(&self) -> usize;
    fn mirror(&self) -> usize;
}

macro_rules! has_vel {
    ($t:ty) => {
        impl HasVel for $t {
            #[inline(always)]
            fn set_vel(&mut self, vx: f64, vz: f64) {
                self.vx = vx;
                self.vz = vz;
            }
            #[inline(always)]
            fn src(&self) -> usize {
                self.src as usize
            }
            #[inline(always)]
            fn mirror(&self) -> usize {
                self.mirror as usize
            }
        }
    };
}
has_vel!(WaterPoint);
has_vel!(SoilPoint);

/// Points that carry a kernel gradient correction.
pub trait HasCorrection: HasPos {
    fn area(&self) -> f64;
    fn m(&self) -> [f64; 3];
    fn set_m(&mut self, m: [f64; 3]);
}

macro_rules! has_corr {
    ($t:ty) => {
        impl HasCorrection for $t {
            #[inline(always)]
            fn area(&self) -> f64 {
                self.area
            }
            #[inline(always)]
            fn m(&self) -> [f64; 3] {
                [self.m11, self.m12, self.m22]
            }
            #[inline(always)]
            fn set_m(&mut self, m: [f64; 3]) {
                self.m11 = m[0];
                self.m12 = m[1];
                self.m22 = m[2];
            }
        }
    };
}
has_corr!(WaterPoint);
has_corr!(SoilPoint);

/// Applies the pair correction ½(M_a + M_b) to a kernel gradient (gx, gz).
#[inline(always)]
pub fn corrected_pair(ma: [f64; 3], mb: [f64; 3], gx: f64, gz: f64) -> (f64, f64) {
    let (m11, m12, m22) = (0.5 * (ma[0] + mb[0]), 0.5 * (ma[1] + mb[1]), 0.5 * (ma[2] + mb[2]));
    (m11 * gx + m12 * gz, m12 * gx + m22 * gz)
}

/// Applies one particle's own correction M_a to a kernel gradient.
#[inline(always)]
pub fn corrected_own(m: [f64; 3], gx: f64, gz: f64) -> (f64, f64) {
    (m[0] * gx + m[1] * gz, m[1] * gx + m[2] * gz)
}

/// Copies the current velocities into real points (same order as the state
/// arrays) and into ghosts (through their source and mirror transform).
pub fn refresh_velocities<P: HasVel + Send + Sync>(
    real: &mut [P],
    ghosts: &mut [P],
    vx: &[f64],
    vz: &[f64],
    mirrors: &[super::walls::Mirror],
) {
    use rayon::prelude::*;
    real.par_iter_mut().enumerate().with_min_len(2048).for_each(|(i, p)| p.set_vel(vx[i], vz[i]));
    ghosts.par_iter_mut().with_min_len(2048).for_each(|g| {
        let s = g.src();
        // (a wall particle's src is its own index: its mirror ignores the source)
        let (ux, uz) = mirrors[g.mirror()].velocity(vx.get(s).copied().unwrap_or(0.0), vz.get(s).copied().unwrap_or(0.0));
        g.set_vel(ux, uz);
    });
}

impl HasPos for WaterPoint {
    #[inline(always)]
    fn x(&self) -> f64 {
        self.x
    }
    #[inline(always)]
    fn z(&self) -> f64 {
        self.z
    }
}

impl HasPos for SoilPoint {
    #[inline(always)]
    fn x(&self) -> f64 {
        self.x
    }
    #[inline(always)]
    fn z(&self) -> f64 {
        self.z
    }
}

/// Packed records plus their cell index.
#[derive(Clone, Debug)]
pub struct PointSet<P> {
    pub pts: Vec<P>,
    pub idx: CellIndex,
}

impl<P> PointSet<P> {
    pub fn empty(grid: &CellGrid) -> Self {
        Self { pts: Vec::new(), idx: CellIndex::empty(grid) }
    }
}

/// One phase's real points and their ghosts (mirror images across the
/// walls), which a neighbour pass reads together.
#[derive(Clone, Copy, Debug)]
pub struct PhasePoints<'a, P> {
    pub real: &'a PointSet<P>,
    pub ghost: &'a PointSet<P>,
}

impl<P: Copy + Send + Sync + HasPos> PointSet<P> {
    /// Sorts the records into cell order (records that are not already sorted,
    /// i.e. ghosts); `xs`, `zs` are scratch.
    pub fn sort(&mut self, grid: &CellGrid, xs: &mut Vec<f64>, zs: &mut Vec<f64>, scratch: &mut Vec<P>) -> Result<(), crate::grid::OutsideGrid> {
        xs.clear();
        zs.clear();
        xs.extend(self.pts.iter().map(|p| p.x()));
        zs.extend(self.pts.iter().map(|p| p.z()));
        self.idx.sort(grid, xs, zs)?;
        self.idx.permute(&mut self.pts, scratch);
        Ok(())
    }
}

/// Parameters of the water phase.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct WaterParams {
    pub tait: super::eos::Tait,
    /// μ [Pa·s].
    pub viscosity: f64,
    /// δ of δ-SPH.
    pub delta: f64,
    /// δ-SPH of the linear form (renormalised density gradients subtracted).
    pub delta_linear: bool,
    pub av_alpha: f64,
    pub av_beta: f64,
    /// ε of the artificial pressure.
    pub ap_eps: f64,
    /// ϑ = W(0)/W(Δd).
    pub ap_exponent: f64,
    /// 1 / W(Δd).
    pub inv_w_dd: f64,
    /// Still-water level for excess pore pressure [m].
    pub reference_level: f64,
    /// Level of the hydrostatic background p̂ ([`crate::scene::WaterSection::background_level_m`]) [m].
    pub background_level: f64,
    /// Packing relaxation per step (0 = off) and the square-lattice coverage C0 = Σ Δd² W.
    pub packing_relax: f64,
    pub lattice_coverage: f64,
    /// 1 / m0 ([`Wendland2D::lattice_divergence`](crate::kernel::Wendland2D::lattice_divergence),
    /// 0.964 at h = 1.2 Δd): the continuity rate's plain-gradient divergence
    /// is divided by it, so a uniform compression changes ρ as it changes the
    /// soil's porosity (whose corrected divergence is exact).
    pub inv_lattice_divergence: f64,
    /// Continuity of the mixture's volume flux (`water.continuity = "mixture"`):
    /// the rate's velocity is v_mix = n_a v_a + (1 − n_a) ŝ(x_a) and its
    /// density ρ̃, and the n_a update keeps ρ̃ (method.md §2.6).
    #[serde(default)]
    pub mixture_continuity: bool,
}

impl WaterParams {
    /// The pores' hydrostatic background p̂: still water at `background_level`.
    pub fn background(&self, gravity: f64) -> super::eos::StillWater {
        super::eos::StillWater { tait: self.tait, gravity, level_m: self.background_level }
    }
}

/// Parameters of the soil phase.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct SoilParams {
    pub grain_density: f64,
    pub dp: super::drucker_prager::DruckerPrager,
    /// Hydraulic conductivity k [m/s].
    pub permeability: f64,
    pub av_alpha: f64,
    pub av_beta: f64,
    /// The pore water's model.
    pub drainage: crate::scene::Drainage,
    /// Drained and undrained soil under still water: its pore water (None:
    /// dry soil, or the coupled model, whose pore water is particles).
    pub still_water: Option<super::eos::StillWater>,
    /// Undrained: the pore fluid's bulk modulus Kf [Pa] (0 otherwise).
    pub pore_bulk_modulus: f64,
    /// Local (Cundall) damping α of the kick [-] (0: off).
    #[serde(default)]
    pub local_damping: f64,
    /// Undrained: δ of the excess pore pressure's diffusion [-] (0: off).
    #[serde(default)]
    pub undrained_diffusion: f64,
    /// Undrained: the diffusion runs every this many steps, over the time
    /// since it last ran (≥ 1; see `pore_pressure_diffusion::steps_between`).
    #[serde(default)]
    pub undrained_diffusion_every: u64,
}

impl SoilParams {
    /// Drained and undrained soil, whose particles carry the whole mixture:
    /// (saturated density over the grains' apparent density, buoyancy per
    /// unit grain mass ρ̃f/ρ̃s) at porosity n and elevation z; (1, 0) for dry
    /// soil and in the coupled model.
    #[inline(always)]
    pub fn mixture(&self, n: f64, z: f64) -> (f64, f64) {
        match (self.drainage.single_phase(), &self.still_water) {
            (true, Some(w)) => {
                let rho_w = w.density(z);
                (1.0 + n * rho_w / ((1.0 - n) * self.grain_density), rho_w / self.grain_density)
            }
            _ => (1.0, 0.0),
        }
    }
}
