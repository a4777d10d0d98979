//! Fields at t_n for the neighbour passes.

use super::{Simulation, StepError};
use crate::particles::Water;
use crate::physics::points::PhasePoints;
use crate::physics::porosity::{soil_water_cover, water_porosity, water_pressure_shepard, WaterPorosityOut};
use rayon::prelude::*;
use std::time::Instant;

impl Simulation {
    /// Fields at t_n for the passes: packed points, ghosts refreshed from their
    /// sources, porosity and pressure at water particles, gradient corrections,
    /// coverage sums and interpolated pore pressure.
    pub(super) fn prepare(&mut self) -> Result<(), StepError> {
        let t0 = Instant::now();
        self.move_walls();
        self.prepare_soil_points();
        self.pore_water_fields();
        let ctx = self.cfg.ctx();
        let permeability = self.soil.as_ref().map(|s| s.params.permeability);
        if let Some(w) = &mut self.water {
            w.pack(&ctx, permeability);
        }
        self.refresh_water_ghosts();
        self.water_pressure_shepard();
        self.soil_pore_pressure();
        self.timers.prepare_s += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Soil points packed, and their ghosts refreshed from their sources.
    fn prepare_soil_points(&mut self) {
        let ctx = self.cfg.ctx();
        let (walls, mirror) = (&self.cfg.walls, self.cfg.mirror);
        if let Some(s) = &mut self.soil {
            s.pack(&ctx);
            let real = &s.pts.pts;
            s.ghost.pts.par_iter_mut().with_min_len(1024).for_each(|g| *g = walls.refresh_soil(g, &real[g.src as usize], &mirror));
        }
    }

    /// Porosity each water particle sees (1 without soil), the soil sums and
    /// coupling matrices, and the pressure from the intrinsic density.
    fn pore_water_fields(&mut self) {
        let Some(w) = &mut self.water else { return };
        let ctx = self.cfg.ctx();
        // the mixture continuity rescales the apparent density with the new
        // porosity (not while the initial state is built, nor for a restored one)
        let rescale = w.params.mixture_continuity && self.clock.step > 0;
        let wa = &mut w.state;
        match &self.soil {
            Some(s) => water_porosity(
                &ctx,
                PhasePoints { real: &s.pts, ghost: &s.ghost },
                (&wa.x, &wa.z),
                WaterPorosityOut {
                    porosity: &mut wa.porosity,
                    s_real: &mut wa.soil_sum,
                    coupling_g: &mut wa.coupling_g,
                    mixture: &mut wa.mixture,
                    keep_intrinsic: rescale.then_some(&mut wa.rho[..]),
                },
                &self.nbr.ws,
            ),
            None => {
                wa.porosity.iter_mut().for_each(|n| *n = 1.0);
                wa.soil_sum.iter_mut().for_each(|s| *s = 0.0);
                wa.mixture.iter_mut().for_each(|c| *c = 0.0);
            }
        }
        let tait = w.params.tait;
        let Water { rho, porosity, pressure, .. } = wa;
        pressure.par_iter_mut().enumerate().with_min_len(1024).for_each(|(a, p)| {
            *p = tait.pressure(rho[a] / porosity[a]);
        });
    }

    /// Water ghosts refreshed from their sources; the wall particles'
    /// interpolated fields.
    fn refresh_water_ghosts(&mut self) {
        let Some(w) = &mut self.water else { return };
        let (walls, mirror) = (&self.cfg.walls, self.cfg.mirror);
        let real = &w.pts.pts;
        w.ghost.pts.par_iter_mut().with_min_len(1024).for_each(|g| {
            if !walls.is_wall_particle(g.mirror) {
                *g = walls.refresh_water(g, &real[g.src as usize], &mirror)
            }
        });
        walls.wall_particle_fields(real, &mut w.ghost.pts, &self.nbr.ww, &self.cfg.kernel, &mirror, &mut self.work.wall_sums);
    }

    /// Soil with water particles: the Shepard mean of the pore pressure at
    /// each water particle (the coupling's water side); at its mirror ghosts
    /// the source's plus the ghost's own offset in pressure (the walls'
    /// hydrostatic increment), at wall particles their interpolated pressure.
    fn water_pressure_shepard(&mut self) {
        let (Some(w), Some(_)) = (&mut self.water, &self.soil) else { return };
        let ctx = self.cfg.ctx();
        let still = w.params.background(self.cfg.gravity);
        let (smooth, hydro) = (&mut self.work.f64s2, (&mut self.work.f64s, &mut self.work.ghost_hydro));
        smooth.resize(w.pts.pts.len(), 0.0);
        water_pressure_shepard(&ctx, PhasePoints { real: &w.pts, ghost: &w.ghost }, &self.nbr.ww, &still, hydro, smooth);
        w.pts.pts.par_iter_mut().zip(smooth.par_iter()).with_min_len(1024).for_each(|(p, &s)| p.p_shepard = s);
        let (real, walls) = (&w.pts.pts, &self.cfg.walls);
        w.ghost.pts.par_iter_mut().with_min_len(1024).for_each(|g| {
            g.p_shepard = if walls.is_wall_particle(g.mirror) {
                g.p
            } else {
                let src = &real[g.src as usize];
                src.p_shepard + (g.p - src.p)
            };
        });
    }

    /// Soil with water particles: its coverage by real water (the drag's
    /// normalisation) and the interpolated pore pressure, on the soil points
    /// and their ghosts.
    fn soil_pore_pressure(&mut self) {
        let (Some(s), Some(w)) = (&mut self.soil, &self.water) else { return };
        let ctx = self.cfg.ctx();
        let (walls, mirror) = (&self.cfg.walls, self.cfg.mirror);
        let pbar = &mut self.work.f64s;
        pbar.resize(s.state.len(), 0.0);
        soil_water_cover(&ctx, PhasePoints { real: &w.pts, ghost: &w.ghost }, (&s.state.x, &s.state.z), &mut s.state.water_sum, pbar, &self.nbr.sw);
        s.pts.pts.par_iter_mut().zip((s.state.water_sum.par_iter(), pbar.par_iter())).with_min_len(1024).for_each(|(p, (&c, &pb))| {
            p.s_real = c;
            p.p_bar = pb;
        });
        let real = &s.pts.pts;
        s.ghost.pts.par_iter_mut().with_min_len(1024).for_each(|g| {
            let r = real[g.src as usize];
            walls.refresh_soil_ghost(g, &r, &mirror);
        });
    }
}
