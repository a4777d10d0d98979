//! The cell layout: sorting into cells, mirrored ghosts and neighbour lists,
//! rebuilt when particles have drifted half the Verlet skin.

use super::{Phase, Simulation, StepError};
use crate::physics::gradient_correction;
use crate::physics::points::{SoilPoint, WaterPoint};
use crate::structures::Motion;
use std::time::Instant;

impl Simulation {
    /// Re-sorts the particles into cells, lays out the ghosts (within the
    /// support plus the skin of a wall) and builds the neighbour lists.
    pub(super) fn rebuild(&mut self) -> Result<(), StepError> {
        let t0 = Instant::now();
        self.sort_into_cells()?;
        self.move_walls();
        let ctx = self.cfg.ctx();
        if let Some(s) = &mut self.soil {
            s.pack(&ctx);
        }
        let permeability = self.soil.as_ref().map(|s| s.params.permeability);
        if let Some(w) = &mut self.water {
            w.pack(&ctx, permeability);
        }
        let (grid, mirror, walls) = (&self.cfg.grid, self.cfg.mirror, &self.cfg.walls);
        let work = &mut self.work;
        let nbr = &mut self.nbr;
        let lr = self.cfg.kernel.support() + self.cfg.skin_m;
        if let Some(s) = &mut self.soil {
            walls.soil_ghosts(&s.pts.pts, &mut s.ghost.pts, &mirror);
            s.ghost
                .sort(grid, &mut work.f64s, &mut work.f64s2, &mut work.sscratch)
                .map_err(|e| StepError::GhostOutsideGrid { phase: Phase::Soil, position_m: [e.x, e.z] })?;
            nbr.soil_ghosts = s.ghost.pts.iter().map(|g| [g.src, g.mirror]).collect();
            nbr.soil_ghost_cells = s.ghost.idx.start.clone();
            nbr.soil_cells = s.pts.idx.start.clone();
            nbr.ss.build(grid, &s.state.x, &s.state.z, &s.pts, Some(&s.ghost), lr);
        }
        if let Some(w) = &mut self.water {
            walls.water_ghosts(&w.pts.pts, &mut w.ghost.pts, &ctx, &mirror);
            w.ghost
                .sort(grid, &mut work.f64s, &mut work.f64s2, &mut work.wscratch)
                .map_err(|e| StepError::GhostOutsideGrid { phase: Phase::Water, position_m: [e.x, e.z] })?;
            nbr.water_ghosts = w.ghost.pts.iter().map(|g| [g.src, g.mirror]).collect();
            nbr.water_ghost_cells = w.ghost.idx.start.clone();
            nbr.water_cells = w.pts.idx.start.clone();
            nbr.ww.build(grid, &w.state.x, &w.state.z, &w.pts, Some(&w.ghost), lr);
        }
        if let (Some(w), Some(s)) = (&self.water, &self.soil) {
            nbr.ws.build(grid, &w.state.x, &w.state.z, &s.pts, Some(&s.ghost), lr);
            nbr.sw.build(grid, &s.state.x, &s.state.z, &w.pts, Some(&w.ghost), lr);
        }
        nbr.drift_m = 0.0;
        nbr.rebuilds += 1;
        self.timers.sort_s += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Sorts each phase's arrays into cell order.
    fn sort_into_cells(&mut self) -> Result<(), StepError> {
        let (grid, time_s) = (&self.cfg.grid, self.clock.time_s);
        let work = &mut self.work;
        let outside = |phase, particle, x, z| StepError::LeftGrid { phase, particle, position_m: [x, z], time_s };
        if let Some(w) = &mut self.water {
            let st = &mut w.state;
            w.pts.idx.sort(grid, &st.x, &st.z).map_err(|e| outside(Phase::Water, st.id[e.index], e.x, e.z))?;
            st.reorder(&w.pts.idx, &mut work.f64s, &mut work.u32s);
        }
        if let Some(s) = &mut self.soil {
            let st = &mut s.state;
            s.pts.idx.sort(grid, &st.x, &st.z).map_err(|e| outside(Phase::Soil, st.id[e.index], e.x, e.z))?;
            st.reorder(&s.pts.idx, &mut work.f64s, &mut work.u32s);
        }
        Ok(())
    }

    /// Restores the cell layout of the last rebuild from the state (after
    /// `restore_state`), so the run continues with the same lists and ghosts.
    pub(super) fn load_layout(&mut self) {
        let nbr = &self.nbr;
        if let Some(w) = &mut self.water {
            w.pts.idx.start.clone_from(&nbr.water_cells);
            w.ghost.idx.start.clone_from(&nbr.water_ghost_cells);
            w.ghost.pts.clear();
            w.ghost.pts.extend(nbr.water_ghosts.iter().map(|d| WaterPoint { src: d[0], mirror: d[1], ..Default::default() }));
            self.cfg.walls.place_wall_particles(&mut w.ghost.pts);
        }
        if let Some(s) = &mut self.soil {
            s.pts.idx.start.clone_from(&nbr.soil_cells);
            s.ghost.idx.start.clone_from(&nbr.soil_ghost_cells);
            s.ghost.pts.clear();
            s.ghost.pts.extend(nbr.soil_ghosts.iter().map(|d| SoilPoint { src: d[0], mirror: d[1], ..Default::default() }));
        }
    }

    /// The gradient correction of the initial positions (later steps get it
    /// from the field-rate pass of the step before).
    pub(super) fn initial_correction(&mut self) {
        let ctx = self.cfg.ctx();
        let mirrors = &self.cfg.walls.mirrors;
        let corr = &mut self.work.corr;
        if let Some(s) = &mut self.soil {
            gradient_correction::update(&ctx, &mut s.pts, &mut s.ghost, corr, mirrors, &self.nbr.ss);
            for (k, p) in s.state.kgc.iter_mut().zip(&s.pts.pts) {
                *k = [p.m11, p.m12, p.m22];
            }
        }
        if let Some(w) = &mut self.water {
            gradient_correction::update(&ctx, &mut w.pts, &mut w.ghost, corr, mirrors, &self.nbr.ww);
            for (k, p) in w.state.kgc.iter_mut().zip(&w.pts.pts) {
                *k = [p.m11, p.m12, p.m22];
            }
        }
    }

    /// Moving ghost-walled bodies: mirrors at the current shape and velocity.
    pub(super) fn move_walls(&mut self) {
        for k in 0..self.cfg.walls.polygons.len() {
            let b = &self.bodies[self.cfg.walls.polygons[k].body as usize];
            if !matches!(b.motion, Motion::Fixed) {
                let (shape, v) = (b.current_shape(), b.velocity_m_s);
                self.cfg.walls.move_polygon(k, shape, v);
            }
        }
    }
}
