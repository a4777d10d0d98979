//! The contact stage's inputs: each phase's particles as the contact law
//! sees them (the law and the body sums are in `structures::body_contact`).

use super::Simulation;
use crate::scene::hydrostatic_pressure;
use crate::structures::body_contact::{self, Particles, Reach};
use crate::structures::contact::ContactStep;
use std::time::Instant;

impl Simulation {
    /// Contact forces on particles and bodies; `ax`, `az` hold every other
    /// force's acceleration here.
    pub(super) fn contact(&mut self, step: ContactStep) {
        let t0 = Instant::now();
        // drained and undrained soil particles move with their pore water: the
        // contact stops that mass
        let inertia = &mut self.work.f64s2;
        inertia.clear();
        if let Some(s) = self.soil.as_ref().filter(|s| s.params.drainage.single_phase()) {
            let (st, sp) = (&s.state, &s.params);
            inertia.extend((0..st.len()).map(|i| st.mass[i] * sp.mixture(st.porosity[i], st.z[i]).0));
        }
        let mut soil = self.soil.as_mut().map(|s| Particles {
            idx: &s.pts.idx,
            x: &s.state.x,
            z: &s.state.z,
            vx: &s.state.vx,
            vz: &s.state.vz,
            mass: if inertia.is_empty() { &s.state.mass } else { &inertia[..] },
            ax: &mut s.state.ax,
            az: &mut s.state.az,
        });
        let mut water = self.water.as_mut().map(|w| Particles {
            idx: &w.pts.idx,
            x: &w.state.x,
            z: &w.state.z,
            vx: &w.state.vx,
            vz: &w.state.vz,
            mass: &w.state.mass,
            ax: &mut w.state.ax,
            az: &mut w.state.az,
        });
        let reach = Reach { grid: &self.cfg.grid, default_distance_m: 0.5 * self.cfg.spacing_m, skin_m: self.cfg.skin_m };
        body_contact::bodies_touch(&mut self.bodies, soil.as_mut(), water.as_mut(), &reach, step);
        if let Some(s) = &mut soil {
            body_contact::soil_backstop(&self.cfg.walls, s, 0.25 * self.cfg.spacing_m, step);
        }
        let ctx = self.cfg.ctx();
        if let Some(w) = &self.water {
            body_contact::mirrored_water_reaction(&mut self.bodies, &w.state);
            if self.soil.is_some() {
                let (t, g) = (w.params.tait, self.cfg.gravity);
                let level = w.params.background_level;
                let p_hyd = move |z: f64| hydrostatic_pressure(t.rho0, t.c0, g, (level - z).max(0.0));
                body_contact::buried_face_forces(&ctx, &mut self.bodies, &w.pts, &w.state.mixture, p_hyd);
            }
        }
        if let Some(still) = self.soil.as_ref().and_then(|s| s.params.still_water) {
            body_contact::still_water_forces(&ctx, &mut self.bodies, &still);
        }
        self.timers.contact_s += t0.elapsed().as_secs_f64();
    }
}
