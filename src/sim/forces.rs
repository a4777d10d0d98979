//! Forces at t_n and the stable time step they allow.

use super::phases::{SoilPhase, WaterPhase};
use super::{Simulation, StepError};
use crate::particles::{Soil, Water};
use crate::physics::soil_rates::{soil_forces, SoilForcesIn, SoilForcesOut};
use crate::physics::water_rates::{water_forces, WaterForcesIn, WaterForcesOut};
use rayon::prelude::*;
use std::time::Instant;

impl Simulation {
    /// Accelerations of every particle at t_n (pressure, stress, viscosity,
    /// gravity, pore-pressure coupling) and the drag coefficients.
    pub(super) fn forces(&mut self) {
        let t0 = Instant::now();
        let ctx = self.cfg.ctx();
        let nbr = &self.nbr;
        let mirrors = &self.cfg.walls.mirrors;
        let spts = self.soil.as_ref().map(|s| (&s.pts, &s.ghost));
        if let Some(WaterPhase { state, params, pts, ghost }) = &mut self.water {
            let Water { ax, az, drag_total, ghost_force, ghost_body, .. } = state;
            let cache = self.cfg.pair_cache.then_some(&mut self.work.pair_cache);
            let e = WaterForcesIn { ctx: &ctx, wp: params, water: pts, ghost, soil: spts.map(|s| (s, &nbr.ws)), mirrors, ww: &nbr.ww };
            water_forces(&e, WaterForcesOut { ax, az, drag_total, body_force: ghost_force, body_of: ghost_body }, cache);
        }
        let wpts = self.water.as_ref().map(|w| (&w.pts, &w.ghost));
        if let Some(SoilPhase { state, params, pts, ghost }) = &mut self.soil {
            let Soil { ax, az, drag_total, shh, excess_pore_pressure, .. } = state;
            let e = SoilForcesIn { ctx: &ctx, sp: params, soil: pts, ghost, shh, excess: excess_pore_pressure, ss: &nbr.ss, water: wpts.map(|w| (w, &nbr.sw)) };
            soil_forces(&e, SoilForcesOut { ax, az, drag_total, pairs: &mut self.work.soil_pairs });
        }
        self.timers.forces_s += t0.elapsed().as_secs_f64();
    }

    /// Δt = min(C h/(c + |v|), 0.25 √(h/|a|), 0.125 h² ρ/μ) over all particles.
    pub(super) fn cfl_step(&self) -> Result<f64, StepError> {
        let h = self.cfg.kernel.h;
        let c = self.cfg.cfl;
        let mut dt = f64::INFINITY;
        if let Some(w) = &self.water {
            let m = w
                .pts
                .pts
                .par_iter()
                .zip(w.state.ax.par_iter().zip(w.state.az.par_iter()))
                .with_min_len(1024)
                .map(|(p, (ax, az))| {
                    let v = (p.vx * p.vx + p.vz * p.vz).sqrt();
                    let a = (ax * ax + az * az).sqrt();
                    (c * h / (p.c + v)).min(0.25 * (h / a).sqrt())
                })
                .reduce(|| f64::INFINITY, f64::min);
            dt = dt.min(m);
            if w.params.viscosity > 0.0 {
                dt = dt.min(0.125 * h * h * w.params.tait.rho0 / w.params.viscosity);
            }
        }
        if let Some(s) = &self.soil {
            let sp = &s.params;
            // undrained soil: the pore fluid stiffens the P wave, c² + Kf/(n ρ_sat)
            let kf = sp.pore_bulk_modulus;
            let m = s
                .pts
                .pts
                .par_iter()
                .zip(s.state.ax.par_iter().zip(s.state.az.par_iter()))
                .with_min_len(256)
                .map(|(p, (ax, az))| {
                    let v = (p.vx * p.vx + p.vz * p.vz).sqrt();
                    let a = (ax * ax + az * az).sqrt();
                    let cp = if kf > 0.0 { (p.c * p.c + kf / (p.n * p.rho * p.sat)).sqrt() } else { p.c };
                    (c * h / (cp + v)).min(0.25 * (h / a).sqrt())
                })
                .reduce(|| f64::INFINITY, f64::min);
            dt = dt.min(m);
        }
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(StepError::NoStableStep { time_s: self.clock.time_s, step: self.clock.step });
        }
        Ok(dt)
    }
}
