//! Memory held per particle, for the FMU's memory refusal and the benchmark.

use super::Simulation;
use crate::particles::{Soil, Water};
use crate::physics::points::{SoilPoint, WaterPoint};
use std::mem::size_of;

impl Simulation {
    /// Bytes held per particle: state, derived and packed arrays, ghosts,
    /// scratch and the neighbour lists.
    pub fn bytes_per_particle(&self) -> f64 {
        let n = self.particle_count().max(1) as f64;
        let w = self.water_count() as f64;
        let s = self.soil_count() as f64;
        let packed = w * size_of::<WaterPoint>() as f64 + s * size_of::<SoilPoint>() as f64;
        let ghosts = self.water.as_ref().map(|w| w.ghost.pts.capacity() * size_of::<WaterPoint>()).unwrap_or(0)
            + self.soil.as_ref().map(|s| s.ghost.pts.capacity() * size_of::<SoilPoint>()).unwrap_or(0);
        let wk = &self.work;
        // sort keys and permutation (8 B), scratch of the largest record for sorting
        let scratch = (wk.f64s.capacity() + wk.f64s2.capacity() + wk.ghost_hydro.capacity()) * 8
            + wk.u32s.capacity() * 4
            + wk.wscratch.capacity() * size_of::<WaterPoint>()
            + wk.sscratch.capacity() * size_of::<SoilPoint>()
            + wk.dv.iter().map(|v| v.capacity() * 8).sum::<usize>()
            + (wk.rho_grad.capacity() + wk.soil_motion.0.capacity() + wk.soil_motion.1.capacity() + wk.water_motion.capacity()) * 16
            + wk.rho_rate.capacity() * 16
            + wk.corr.capacity() * 24
            + wk.pair_cache.slots.capacity() * 8
            + wk.soil_pairs.capacity() * 8
            + wk.strain_sums.capacity() * size_of::<crate::physics::soil_rates::StrainSums>()
            + wk.pe_diffusion.bytes();
        let nb = &self.nbr;
        let lists = nb.ww.bytes() + nb.ss.bytes() + nb.ws.bytes() + nb.sw.bytes();
        let state = self.water.as_ref().map_or(0, |w| Water::bytes(&w.state)) + self.soil.as_ref().map_or(0, |s| Soil::bytes(&s.state));
        (state as f64 + packed + 8.0 * n + ghosts as f64 + lists as f64 + scratch as f64) / n
    }
}
