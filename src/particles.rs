//! Struct-of-arrays storage of the two particle phases.
//!
//! Only the phases a scene declares exist (`Option<Water>`, `Option<Soil>` in the
//! simulation). Arrays hold the leapfrog state: positions and field variables
//! (density, stress, porosity) at full steps t_n, velocities at half steps
//! t_{n−½}. Rates and everything listed under "derived" are recomputed every
//! step before use.
//!
//! Masses are per unit thickness (plane strain) or ring masses (axisymmetric).

use serde::{Deserialize, Serialize};

/// Water particles: apparent density ρ = n ρ̃ evolves by continuity; the
/// intrinsic density ρ̃ = ρ / n gives the pressure (method.md §2).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Water {
    pub id: Vec<u32>,
    pub x: Vec<f64>,
    pub z: Vec<f64>,
    pub vx: Vec<f64>,
    pub vz: Vec<f64>,
    /// Apparent density n ρ̃ [kg/m³].
    pub rho: Vec<f64>,
    pub mass: Vec<f64>,
    /// Kernel gradient correction M = L⁻¹ (m11, m12, m22), from the positions of
    /// the previous field-rate pass (one step behind; `gradient_correction`).
    pub kgc: Vec<[f64; 3]>,
    // rates of the current step
    pub ax: Vec<f64>,
    pub az: Vec<f64>,
    // derived at each step
    /// Porosity n_a interpolated from the soil (1 in free water).
    pub porosity: Vec<f64>,
    /// Pressure p̃ [Pa] (gauge).
    pub pressure: Vec<f64>,
    /// Σ over real soil of A_i W_ai (drag normalisation).
    pub soil_sum: Vec<f64>,
    /// Inverse soil moment matrix G = (Σ_i A_i (x_i − x_a) ⊗ ∇W)⁻¹ around the
    /// particle (m11, m12, m22): makes the pore-pressure coupling exact for water.
    pub coupling_g: Vec<[f64; 3]>,
    /// How far inside the soil the particle is, χ ∈ [0, 1] (1: fully in the
    /// mixture; n = 1 − χ (1 − n_soil)).
    pub mixture: Vec<f64>,
    /// Force on the particle from a moving body's mirrored ghosts [N], and the body.
    pub ghost_force: Vec<[f64; 2]>,
    pub ghost_body: Vec<u32>,
    /// Σ over soil of the pair drag coefficients C_ia [kg/s].
    pub drag_total: Vec<f64>,
}

/// Soil particles: effective stress (tension positive), porosity; apparent
/// density ρ = (1 − n) ρ̃s.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Soil {
    pub id: Vec<u32>,
    pub x: Vec<f64>,
    pub z: Vec<f64>,
    pub vx: Vec<f64>,
    pub vz: Vec<f64>,
    pub mass: Vec<f64>,
    /// Kernel gradient correction, as for [`Water::kgc`].
    pub kgc: Vec<[f64; 3]>,
    /// Porosity n.
    pub porosity: Vec<f64>,
    /// Effective stress σ'xx, σ'zz, σ'xz and the out-of-plane / hoop σ'hh [Pa].
    pub sxx: Vec<f64>,
    pub szz: Vec<f64>,
    pub sxz: Vec<f64>,
    pub shh: Vec<f64>,
    /// Young's modulus [Pa] and cohesion [Pa] of each particle (depth gradients).
    pub youngs: Vec<f64>,
    pub cohesion: Vec<f64>,
    /// Accumulated equivalent plastic strain [-].
    pub plastic_strain: Vec<f64>,
    /// Undrained soil: excess pore pressure over still water [Pa] (empty in
    /// the other drainage models).
    #[serde(default)]
    pub excess_pore_pressure: Vec<f64>,
    // rates of the current step
    pub ax: Vec<f64>,
    pub az: Vec<f64>,
    pub dn: Vec<f64>,
    pub dsxx: Vec<f64>,
    pub dszz: Vec<f64>,
    pub dsxz: Vec<f64>,
    pub dshh: Vec<f64>,
    /// Plastic multiplier rate λ̇ of the current step [1/s].
    pub lambda_dot: Vec<f64>,
    // derived at each step
    /// Σ over real water of A_a W_ia (drag normalisation).
    pub water_sum: Vec<f64>,
    /// Σ over water of the pair drag coefficients C_ia [kg/s].
    pub drag_total: Vec<f64>,
}

/// The index keeping every particle of `n` except `leaving` (ascending).
fn keep_all_but(n: usize, leaving: &[usize]) -> crate::grid::CellIndex {
    let mut out = leaving.iter().peekable();
    let keep = (0..n)
        .filter(|i| {
            if out.peek() == Some(&i) {
                out.next();
                false
            } else {
                true
            }
        })
        .map(|i| i as u32)
        .collect();
    crate::grid::CellIndex::selection(keep)
}

macro_rules! permute_fields {
    ($set:expr, $idx:expr, $scratch:expr, $uscratch:expr; $($f:ident),*) => {{
        $idx.permute(&mut $set.id, $uscratch);
        $( $idx.permute(&mut $set.$f, $scratch); )*
    }};
}

impl Water {
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Drops the particles `leaving` (ascending indices); returns their mass [kg].
    pub fn remove(&mut self, leaving: &[usize]) -> f64 {
        let mass = leaving.iter().map(|&i| self.mass[i]).sum();
        self.reorder(&keep_all_but(self.len(), leaving), &mut Vec::new(), &mut Vec::new());
        mass
    }
    /// Reorders the state arrays into cell order (derived arrays are resized
    /// only, except the porosity: the mixture continuity rescales ρ by the
    /// change of each particle's n_a, so its previous value must stay its own).
    pub fn reorder(&mut self, idx: &crate::grid::CellIndex, s: &mut Vec<f64>, u: &mut Vec<u32>) {
        permute_fields!(self, idx, s, u; x, z, vx, vz, rho, mass, porosity);
        idx.permute(&mut self.kgc, &mut Vec::new());
        self.resize_derived();
    }
    pub fn resize_derived(&mut self) {
        let n = self.len();
        for v in [&mut self.ax, &mut self.az, &mut self.porosity, &mut self.pressure, &mut self.soil_sum, &mut self.drag_total] {
            v.resize(n, 0.0);
        }
        self.coupling_g.resize(n, [1.0, 0.0, 1.0]);
        self.kgc.resize(n, [1.0, 0.0, 1.0]);
        self.mixture.resize(n, 0.0);
        self.ghost_force.resize(n, [0.0, 0.0]);
        self.ghost_body.resize(n, u32::MAX);
    }
    /// Bytes held by the state and derived arrays. The exhaustive pattern
    /// makes a new field a compile error here until it is counted.
    pub fn bytes(&self) -> usize {
        let Water {
            id,
            x,
            z,
            vx,
            vz,
            rho,
            mass,
            kgc,
            ax,
            az,
            porosity,
            pressure,
            soil_sum,
            coupling_g,
            mixture,
            ghost_force,
            ghost_body,
            drag_total,
        } = self;
        let f64s = [x, z, vx, vz, rho, mass, ax, az, porosity, pressure, soil_sum, mixture, drag_total];
        f64s.iter().map(|v| v.capacity() * 8).sum::<usize>()
            + (kgc.capacity() + coupling_g.capacity()) * 24
            + ghost_force.capacity() * 16
            + (id.capacity() + ghost_body.capacity()) * 4
    }
}

impl Soil {
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Drops the particles `leaving` (ascending indices); returns their mass [kg].
    pub fn remove(&mut self, leaving: &[usize]) -> f64 {
        let mass = leaving.iter().map(|&i| self.mass[i]).sum();
        self.reorder(&keep_all_but(self.len(), leaving), &mut Vec::new(), &mut Vec::new());
        mass
    }
    pub fn reorder(&mut self, idx: &crate::grid::CellIndex, s: &mut Vec<f64>, u: &mut Vec<u32>) {
        permute_fields!(self, idx, s, u; x, z, vx, vz, mass, porosity, sxx, szz, sxz, shh, youngs, cohesion,
            plastic_strain);
        if !self.excess_pore_pressure.is_empty() {
            idx.permute(&mut self.excess_pore_pressure, s);
        }
        idx.permute(&mut self.kgc, &mut Vec::new());
        self.resize_derived();
    }
    pub fn resize_derived(&mut self) {
        let n = self.len();
        for v in [
            &mut self.ax,
            &mut self.az,
            &mut self.dn,
            &mut self.dsxx,
            &mut self.dszz,
            &mut self.dsxz,
            &mut self.dshh,
            &mut self.lambda_dot,
            &mut self.water_sum,
            &mut self.drag_total,
        ] {
            v.resize(n, 0.0);
        }
        self.kgc.resize(n, [1.0, 0.0, 1.0]);
    }
    /// Bytes held by the state and derived arrays (exhaustive, as for water).
    pub fn bytes(&self) -> usize {
        let Soil {
            id,
            x,
            z,
            vx,
            vz,
            mass,
            kgc,
            porosity,
            sxx,
            szz,
            sxz,
            shh,
            youngs,
            cohesion,
            plastic_strain,
            excess_pore_pressure,
            ax,
            az,
            dn,
            dsxx,
            dszz,
            dsxz,
            dshh,
            lambda_dot,
            water_sum,
            drag_total,
        } = self;
        let f64s = [
            x, z, vx, vz, mass, porosity, sxx, szz, sxz, shh, youngs, cohesion, plastic_strain, excess_pore_pressure, ax, az, dn,
            dsxx, dszz, dsxz, dshh, lambda_dot, water_sum, drag_total,
        ];
        f64s.iter().map(|v| v.capacity() * 8).sum::<usize>() + kgc.capacity() * 24 + id.capacity() * 4
    }
}
