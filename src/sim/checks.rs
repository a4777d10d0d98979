//! Checks after each step: finite values in their physical range, bodies
//! inside the domain, the step limit.

use super::{Phase, Simulation, StepError};
use crate::structures::Motion;
use rayon::prelude::*;

/// What helps an unstable run in general.
const GENERIC: &str = "a smaller simulation.cfl, a finer spacing, or a slower structure";

impl Simulation {
    /// The scene's `simulation.max_steps`, if reached.
    pub(super) fn check_step_limit(&self) -> Result<(), StepError> {
        match self.cfg.max_steps {
            Some(max_steps) if self.clock.step >= max_steps => Err(StepError::StepLimit { max_steps, time_s: self.clock.time_s }),
            _ => Ok(()),
        }
    }

    /// A moving body wholly outside the domain meets no soil or water again:
    /// the run stops and says where the body went.
    pub(super) fn check_bodies_in_domain(&self, time_s: f64) -> Result<(), StepError> {
        let d = &self.scene.domain;
        for b in self.bodies.iter().filter(|b| !matches!(b.motion, Motion::Fixed)) {
            // (the shape's box moved with the body: no polygon copy per step)
            let ([x0, z0, x1, z1], [dx, dz]) = (b.shape.bbox, b.offset_m);
            let (x0, z0, x1, z1) = (x0 + dx, z0 + dz, x1 + dx, z1 + dz);
            let side = if z0 > d.z_max_m {
                format!("through the top: its lowest point is at z = {z0:.3} m, above z_max = {} m", d.z_max_m)
            } else if z1 < d.z_min_m {
                format!("through the bottom: its highest point is at z = {z1:.3} m, below z_min = {} m", d.z_min_m)
            } else if x0 > d.x_max_m || x1 < d.x_min_m {
                format!("sideways: it spans x = {x0:.3} to {x1:.3} m, outside {} to {} m", d.x_min_m, d.x_max_m)
            } else {
                continue;
            };
            return Err(StepError::BodyLeftDomain { body: b.name.clone(), side, time_s });
        }
        Ok(())
    }

    /// Finite and physical-range checks after a step; the first offending
    /// particle is named.
    pub(super) fn check(&self) -> Result<(), StepError> {
        if let Some(wp) = &self.water {
            let (w, rho0) = (&wp.state, wp.params.tait.rho0);
            let vmax = 10.0 * wp.params.tait.c0;
            let bad = first_where(w.len(), |a| {
                let ratio = w.rho[a] / (w.porosity[a] * rho0);
                !(w.x[a].is_finite() && w.z[a].is_finite() && w.vx[a].abs() < vmax && w.vz[a].abs() < vmax && ratio > 0.5 && ratio < 1.5)
            });
            if let Some(a) = bad {
                let ratio = w.rho[a] / (w.porosity[a] * rho0);
                let detail = format!(
                    "velocity ({:.3e}, {:.3e}) m/s, intrinsic density ρ̃/ρ̃0 = {ratio:.4} (allowed 0.5–1.5, |v| < 10 cf)",
                    w.vx[a], w.vz[a]
                );
                // pore water, or free water within a support above the mudline
                let reach = self.cfg.kernel.support();
                let at_soil = w.porosity[a] < 1.0 || self.mudline_m.is_some_and(|m| w.z[a] < m + reach);
                let height = w.z[a] - self.mudline_m.unwrap_or(f64::NAN);
                let side = if height >= 0.0 { "above" } else { "below" };
                let advice = match &self.soil {
                    Some(s) if !s.params.drainage.single_phase() && at_soil => format!(
                        "This is water at coupled soil with k = {:.3e} m/s (porosity {:.3} there, {:.3} m {side} the mudline). \
                         Freely draining soil under free water can leave rest at the mudline, which a smaller simulation.cfl \
                         does not stop (docs/method.md §2.12): where the soil drains faster than the load changes \
                         (V = v D / c_v ≪ 1, e.g. sand), model it as drained (soil.drainage = \"drained\"). Otherwise try {GENERIC}",
                        s.params.permeability,
                        w.porosity[a],
                        height.abs()
                    ),
                    _ => format!("Try {GENERIC}"),
                };
                return Err(self.unstable(Phase::Water, w.id[a], [w.x[a], w.z[a]], detail, advice));
            }
        }
        if let Some(sp) = &self.soil {
            let s = &sp.state;
            let bad = first_where(s.len(), |i| {
                !(s.x[i].is_finite()
                    && s.z[i].is_finite()
                    && s.vx[i].is_finite()
                    && s.vz[i].is_finite()
                    && s.sxx[i].is_finite()
                    && s.szz[i].is_finite()
                    && s.sxz[i].is_finite()
                    && s.shh[i].is_finite()
                    && s.excess_pore_pressure.get(i).is_none_or(|p| p.is_finite())
                    && s.porosity[i] > 0.01
                    && s.porosity[i] < 0.99)
            });
            if let Some(i) = bad {
                let detail = format!(
                    "velocity ({:.3e}, {:.3e}) m/s, porosity {:.4} (allowed 0.01–0.99), σ'zz = {:.3e} Pa",
                    s.vx[i], s.vz[i], s.porosity[i], s.szz[i]
                );
                return Err(self.unstable(Phase::Soil, s.id[i], [s.x[i], s.z[i]], detail, format!("Try {GENERIC}")));
            }
        }
        Ok(())
    }

    fn unstable(&self, phase: Phase, particle: u32, position_m: [f64; 2], detail: String, advice: String) -> StepError {
        let c = &self.clock;
        StepError::Unstable { phase, particle, position_m, time_s: c.time_s, step: c.step, dt_s: c.dt_prev_s, detail, advice }
    }
}

/// The first index i < n with `bad(i)`, scanned in parallel blocks with a
/// plain loop inside each (rayon's per-item `find_first` costs more than the
/// checks themselves: 3 % of a dam-break step). Blocks of 512 split the
/// soil scenes' 1,300–3,500 particles over the threads.
fn first_where(n: usize, bad: impl Fn(usize) -> bool + Sync) -> Option<usize> {
    const BLOCK: usize = 512;
    (0..n.div_ceil(BLOCK)).into_par_iter().find_map_first(|b| (b * BLOCK..((b + 1) * BLOCK).min(n)).find(|&i| bad(i)))
}
