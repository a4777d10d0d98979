//! The leapfrog's updates: kick with the semi-implicit drag, field rates and
//! the stress return, drift with wall reflections and open edges.

use super::phases::{SoilPhase, WaterPhase};
use super::{Phase, Simulation, StepError};
use crate::particles::Soil;
use crate::physics::darcy_drag::{drag_kick, soil_motion_at_particles, water_motion_at_particles, DragChange, DragPairs, DragVelocities, Relative, SoilMotion};
use crate::physics::drucker_prager::{invariants, moduli};
use crate::physics::points::{refresh_velocities, PhasePoints};
use crate::physics::pore_pressure_diffusion::diffuse;
use crate::physics::soil_rates::{soil_strain_rates, SoilRatesOut, SoilStressIn};
use crate::physics::water_rates::{density_gradient, mixture_velocity, water_continuity, ContinuityIn};
use crate::scene::DragVelocity;
use crate::tensor::Sym3;
use rayon::prelude::*;
use std::time::Instant;

impl Simulation {
    /// v_{n+½} = v_{n−½} + τ a_n with the semi-implicit drag, in
    /// `drag_substeps` equal sub-intervals (kick, then drag, in each).
    pub(super) fn kick(&mut self, tau: f64) {
        let n = self.cfg.drag_substeps;
        for _ in 0..n {
            self.kick_interval(tau / n as f64);
        }
    }

    /// v += τ a, then the semi-implicit drag over τ.
    fn kick_interval(&mut self, tau: f64) {
        let t0 = Instant::now();
        // alpha: the soil's local damping (0 for water)
        let kick2 = |vx: &mut [f64], vz: &mut [f64], ax: &[f64], az: &[f64], alpha: f64| {
            (vx, vz).into_par_iter().zip((ax, az)).with_min_len(2048).for_each(|((vx, vz), (ax, az))| {
                *vx += tau * local_damping(*ax, *vx, alpha);
                *vz += tau * local_damping(*az, *vz, alpha);
            })
        };
        if let Some(w) = &mut self.water {
            let w = &mut w.state;
            kick2(&mut w.vx, &mut w.vz, &w.ax, &w.az, 0.0);
        }
        if let Some(s) = &mut self.soil {
            let alpha = s.params.local_damping;
            let s = &mut s.state;
            kick2(&mut s.vx, &mut s.vz, &s.ax, &s.az, alpha);
        }
        self.timers.integrate_s += t0.elapsed().as_secs_f64();
        if self.soil.is_some() && self.water.is_some() {
            let t1 = Instant::now();
            self.drag(tau);
            self.timers.drag_s += t1.elapsed().as_secs_f64();
        }
    }

    /// The semi-implicit Darcy drag between soil and water over τ: velocity
    /// changes from the pair formula (and the refinement, if the scene asks),
    /// then applied.
    fn drag(&mut self, tau: f64) {
        let (Some(s), Some(w)) = (&mut self.soil, &mut self.water) else { return };
        let ctx = self.cfg.ctx();
        let [d0, d1, d2, d3] = &mut self.work.dv;
        d0.resize(s.state.len(), 0.0);
        d1.resize(s.state.len(), 0.0);
        d2.resize(w.state.len(), 0.0);
        d3.resize(w.state.len(), 0.0);
        {
            let v = DragVelocities { soil_vx: &s.state.vx, soil_vz: &s.state.vz, water_vx: &w.state.vx, water_vz: &w.state.vz };
            let nb = &self.nbr;
            let (at_s, at_w) = &mut self.work.soil_motion;
            let relative = match self.cfg.drag_velocity {
                DragVelocity::Particle => Relative::Raw,
                DragVelocity::Corrected => {
                    at_s.resize(s.state.len(), [0.0; 2]);
                    at_w.resize(w.state.len(), [0.0; 2]);
                    soil_motion_at_particles(&s.pts, &w.pts, &v, &ctx.kernel, &nb.ss, &nb.ws, SoilMotion { at_soil: Some(&mut at_s[..]), at_water: at_w });
                    Relative::Corrected { at_soil: &at_s[..], at_water: &at_w[..] }
                }
                form @ (DragVelocity::WaterSlip | DragVelocity::Smoothed) => {
                    at_w.resize(w.state.len(), [0.0; 2]);
                    soil_motion_at_particles(&s.pts, &w.pts, &v, &ctx.kernel, &nb.ss, &nb.ws, SoilMotion { at_soil: None, at_water: at_w });
                    if form == DragVelocity::Smoothed {
                        let ww_at_w = &mut self.work.water_motion;
                        ww_at_w.resize(w.state.len(), [0.0; 2]);
                        water_motion_at_particles(&w.pts, &v, &ctx.kernel, &nb.ww, ww_at_w);
                        Relative::Smoothed { at_water: &at_w[..], water_at_water: &ww_at_w[..] }
                    } else {
                        Relative::WaterSlip { at_water: &at_w[..] }
                    }
                }
            };
            let pairs = DragPairs {
                ctx: &ctx,
                soil: &s.pts,
                water: &w.pts,
                soil_drag_total: &s.state.drag_total,
                water_drag_total: &w.state.drag_total,
                v: &v,
                sw: &nb.sw,
                ws: &nb.ws,
            };
            drag_kick(&pairs, tau, DragChange { soil: (d0, d1), water: (d2, d3) }, relative);
            if let Some((tol, iterations)) = self.cfg.drag_refine {
                self.work.drag.solve(&pairs, tau, DragChange { soil: (d0, d1), water: (d2, d3) }, tol, iterations);
            }
        }
        let add = |vx: &mut [f64], vz: &mut [f64], a: &[f64], b: &[f64]| {
            (vx, vz).into_par_iter().zip((a, b)).with_min_len(2048).for_each(|((vx, vz), (a, b))| {
                *vx += a;
                *vz += b;
            })
        };
        add(&mut s.state.vx, &mut s.state.vz, d0, d1);
        add(&mut w.state.vx, &mut w.state.vz, d2, d3);
    }

    /// Field rates from v_{n+½} at x_n, then density, porosity and stress to
    /// t_{n+1} with the Drucker–Prager return.
    pub(super) fn advance_fields(&mut self, dt: f64) {
        let t0 = Instant::now();
        self.advance_water_density(dt);
        let strain_before = self.timers.strain_s;
        self.advance_soil_fields(dt);
        // the strain rates count in their own stage
        self.timers.integrate_s += t0.elapsed().as_secs_f64() - (self.timers.strain_s - strain_before);
    }

    /// The water's continuity (with δ-SPH) to t_{n+1}.
    fn advance_water_density(&mut self, dt: f64) {
        let mixture = self.mixture_velocity();
        let Some(WaterPhase { state: w, params: wp, pts, ghost }) = &mut self.water else { return };
        let ctx = self.cfg.ctx();
        let mirrors = &self.cfg.walls.mirrors;
        let work = &mut self.work;
        let (vx, vz) = if mixture { (&work.dv[2][..], &work.dv[3][..]) } else { (&w.vx[..], &w.vz[..]) };
        refresh_velocities(&mut pts.pts, &mut ghost.pts, vx, vz, mirrors);
        if wp.delta_linear {
            density_gradient(&ctx, pts, ghost, &mut work.rho_grad, &mut work.corr, mirrors, &self.nbr.ww);
        }
        let e = ContinuityIn {
            ctx: &ctx,
            wp,
            water: pts,
            ghost,
            ww: &self.nbr.ww,
            relax_per_s: wp.packing_relax / dt,
            cache: self.cfg.pair_cache.then_some(&work.pair_cache.slots[..]),
            moments: wp.delta_linear.then_some(&work.corr[..]),
        };
        water_continuity(&e, &mut w.rho, dt, &mut w.kgc, &mut work.rho_rate);
    }

    /// The mixture continuity (`water.continuity = "mixture"`): the
    /// divergence is of v_mix = n v_f + (1 − n) ŝ, written to `work.dv[2..3]`
    /// (ŝ, the soil's motion at the water particles, to `work.soil_motion.1`).
    /// False when the scene does not ask for it.
    fn mixture_velocity(&mut self) -> bool {
        let (Some(s), Some(w)) = (&self.soil, &self.water) else { return false };
        if !w.params.mixture_continuity {
            return false;
        }
        let ctx = self.cfg.ctx();
        let v = DragVelocities { soil_vx: &s.state.vx, soil_vz: &s.state.vz, water_vx: &w.state.vx, water_vz: &w.state.vz };
        let at_w = &mut self.work.soil_motion.1;
        at_w.resize(w.state.len(), [0.0; 2]);
        soil_motion_at_particles(&s.pts, &w.pts, &v, &ctx.kernel, &self.nbr.ss, &self.nbr.ws, SoilMotion { at_soil: None, at_water: at_w });
        let [_, _, bx, bz] = &mut self.work.dv;
        bx.resize(w.state.len(), 0.0);
        bz.resize(w.state.len(), 0.0);
        mixture_velocity(&w.state.porosity, &w.state.vx, &w.state.vz, at_w, bx, bz);
        true
    }

    /// The soil's strain and stress rates, its undrained pore pressure, then
    /// porosity and stress to t_{n+1} with the return to the yield surface.
    fn advance_soil_fields(&mut self, dt: f64) {
        let Some(SoilPhase { state: s, params: sp, pts, ghost }) = &mut self.soil else { return };
        let ctx = self.cfg.ctx();
        refresh_velocities(&mut pts.pts, &mut ghost.pts, &s.vx, &s.vz, &self.cfg.walls.mirrors);
        let t0 = Instant::now();
        let Soil { z, porosity, sxx, szz, sxz, shh, plastic_strain, dn, dsxx, dszz, dsxz, dshh, lambda_dot, cohesion, youngs, kgc, excess_pore_pressure, .. } = s;
        soil_strain_rates(
            &ctx,
            sp,
            PhasePoints { real: pts, ghost },
            SoilStressIn { sxx, szz, sxz, shh, youngs, cohesion },
            SoilRatesOut { dn, dsxx, dszz, dsxz, dshh, lambda_dot, kgc, sums: &mut self.work.strain_sums },
            (&self.nbr.ss, &self.work.soil_pairs[..]),
            &self.cfg.walls.mirrors,
        );
        self.timers.strain_s += t0.elapsed().as_secs_f64();
        if !excess_pore_pressure.is_empty() {
            // undrained: dp_e/dt = −(Kf/n) ∇·v, with ∇·v = (dn/dt)/(1 − n), the
            // volumetric rate σ' sees too; the pore water cavitates rather than
            // fall below its vapour pressure (still water + p_e ≥ p_min)
            let kf = sp.pore_bulk_modulus;
            let still = sp.still_water;
            // The floor p_min − p̂(z) is at most p_min (p̂ ≥ 0), so p_e ≥ p_min
            // is above it: the floor (a powf) is evaluated only below p_min.
            let floored = |pe: f64, z: f64| match still {
                Some(w) if !(pe >= w.tait.p_min) => pe.max(w.tait.p_min - w.pressure(z)),
                Some(_) => pe,
                None => pe.max(f64::NEG_INFINITY),
            };
            (&mut *excess_pore_pressure, &*porosity, &*dn, &*z).into_par_iter().with_min_len(1024).for_each(|(pe, n, dn, z)| {
                *pe = floored(*pe - dt * kf * dn / (n * (1.0 - n)), *z);
            });
            // then its particle-scale noise evened out (method.md §8), under the same floor
            // it acts over seconds: every `undrained_diffusion_every` steps, over the time since it last ran
            let delta = sp.undrained_diffusion;
            if delta > 0.0 {
                self.clock.pe_diffusion_pending_s += dt;
                if (self.clock.step + 1) % sp.undrained_diffusion_every.max(1) == 0 {
                    let lists = (&self.nbr.ss, &self.work.soil_pairs[..]);
                    let interval = std::mem::take(&mut self.clock.pe_diffusion_pending_s);
                    diffuse(&ctx, pts, ghost, lists, &self.cfg.walls.mirrors, excess_pore_pressure, (kf, delta, interval), &mut self.work.pe_diffusion);
                    if still.is_some() {
                        (&mut *excess_pore_pressure, &*z).into_par_iter().with_min_len(1024).for_each(|(pe, z)| *pe = floored(*pe, *z));
                    }
                }
            }
        }
        let dp = sp.dp;
        (porosity, sxx, szz, sxz, shh, plastic_strain).into_par_iter().enumerate().with_min_len(256).for_each(|(i, (n, a, b, c, d, ep))| {
            *n += dt * dn[i];
            let mut sig = Sym3 { xx: *a + dt * dsxx[i], zz: *b + dt * dszz[i], xz: *c + dt * dsxz[i], hh: *d + dt * dshh[i] };
            let before = invariants(&sig).sqrt_j2;
            let drop = dp.return_map(&mut sig, cohesion[i]);
            // equivalent plastic strain: λ̇/√3 from the flow rule plus the scaled-back part
            let (g, _) = moduli(youngs[i], dp.poisson);
            *ep += dt * lambda_dot[i] / 3f64.sqrt() + drop * before / (3f64.sqrt() * g);
            (*a, *b, *c, *d) = (sig.xx, sig.zz, sig.xz, sig.hh);
        });
    }

    /// x_{n+1} = x_n + Δt v_{n+½}, with reflection of particles that crossed
    /// a wall and removal of those that passed an open edge.
    pub(super) fn drift(&mut self, dt: f64) -> Result<(), StepError> {
        let t0 = Instant::now();
        let (time_s, step) = (self.clock.time_s, self.clock.step);
        // a particle through an open edge, within the kernel's reach, leaves
        let margin = self.cfg.kernel.support();
        let walls = &self.cfg.walls;
        let leaving = &mut self.work.leaving;
        let losses = &mut self.losses;
        let mut vmax: f64 = 0.0;
        let mut removed = false;
        let left = |phase, particle, x, z| StepError::LeftDomain { phase, particle, position_m: [x, z], time_s, step };
        if let Some(w) = &mut self.water {
            let w = &mut w.state;
            vmax = vmax.max(move_particles(&mut w.x, &mut w.z, &w.vx, &w.vz, dt));
            match walls.reflect_crossings(&mut w.x, &mut w.z, &mut w.vx, &mut w.vz, margin, leaving) {
                Ok(n) => losses.wall_crossings += n,
                Err(i) => return Err(left(Phase::Water, w.id[i], w.x[i], w.z[i])),
            }
            if !leaving.is_empty() {
                let m = w.remove(leaving);
                let gone = &mut losses.left_domain[0];
                *gone = (gone.0 + leaving.len() as u64, gone.1 + m);
                removed = true;
            }
        }
        if let Some(s) = &mut self.soil {
            let s = &mut s.state;
            vmax = vmax.max(move_particles(&mut s.x, &mut s.z, &s.vx, &s.vz, dt));
            match walls.reflect_crossings(&mut s.x, &mut s.z, &mut s.vx, &mut s.vz, margin, leaving) {
                Ok(n) => losses.wall_crossings += n,
                Err(i) => return Err(left(Phase::Soil, s.id[i], s.x[i], s.z[i])),
            }
            if !leaving.is_empty() {
                let m = s.remove(leaving);
                let gone = &mut losses.left_domain[1];
                *gone = (gone.0 + leaving.len() as u64, gone.1 + m);
                removed = true;
            }
        }
        // Pairs approach at most 2 vmax dt; a moving wall's ghosts move twice
        // as fast as the wall relative to their sources.
        let vbody = self.bodies.iter().map(|b| b.velocity_m_s[0].hypot(b.velocity_m_s[1])).fold(0.0, f64::max);
        self.nbr.drift_m += dt * (vmax + if walls.polygons.is_empty() { 0.0 } else { 2.0 * vbody });
        if removed {
            // the lists index the removed particles: rebuild them
            self.nbr.drift_m = f64::INFINITY;
        }
        self.timers.integrate_s += t0.elapsed().as_secs_f64();
        Ok(())
    }
}

/// x += Δt v; returns the largest speed [m/s].
fn move_particles(x: &mut [f64], z: &mut [f64], vx: &[f64], vz: &[f64], dt: f64) -> f64 {
    let v = (x, z, vx, vz).into_par_iter().with_min_len(2048).map(|(x, z, vx, vz)| {
        *x += dt * vx;
        *z += dt * vz;
        vx * vx + vz * vz
    });
    v.reduce(|| 0.0, f64::max).sqrt()
}

/// The acceleration a with local (Cundall) damping: α |a| taken off against
/// the velocity v (none at rest), so the damping force vanishes with the
/// unbalanced force and does not grow with speed (method.md §4.1). α = 0
/// returns a itself.
#[inline(always)]
fn local_damping(a: f64, v: f64, alpha: f64) -> f64 {
    if alpha == 0.0 || v == 0.0 {
        a
    } else {
        a - alpha * a.abs() * v.signum()
    }
}

#[cfg(test)]
mod tests {
    use super::local_damping;

    #[test]
    fn local_damping_takes_alpha_of_the_acceleration_against_the_motion() {
        let alpha = 0.25;
        // driving the motion: (1 − α) a; braking it: (1 + α) a
        assert_eq!(local_damping(2.0, 0.5, alpha), 1.5);
        assert_eq!(local_damping(-2.0, -0.5, alpha), -1.5);
        assert_eq!(local_damping(-2.0, 0.5, alpha), -2.5);
        assert_eq!(local_damping(2.0, -0.5, alpha), 2.5);
        // at rest, or in equilibrium, nothing is damped, whatever the speed
        assert_eq!(local_damping(2.0, 0.0, alpha), 2.0);
        assert_eq!(local_damping(0.0, 7.0, alpha), 0.0);
        assert_eq!(local_damping(0.0, 700.0, alpha), 0.0);
        // off: a itself, bit for bit (−0.0 stays −0.0)
        assert_eq!(local_damping(-0.0, 1.0, 0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(local_damping(3.0, -1.0, 0.0), 3.0);
    }
}
