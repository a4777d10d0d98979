//! The contact stage of a step: frictional contact of soil and water
//! particles with every body, the soil's backstop at the domain's solid edges,
//! and the water forces on bodies that no particle pair carries (the reaction
//! of mirrored water, hydrostatic pressure on buried and still-water faces).
//! Sequential: few particles touch, and the sums stay in a fixed order.

use super::buried_faces::{hydrostatic_face_force, mixture_share};
use super::contact::{contact_force, ContactLaw, ContactParticle, ContactStep, Normal, Stick};
use super::{Body, Polygon};
use crate::grid::{CellGrid, CellIndex};
use crate::particles::Water;
use crate::physics::eos::StillWater;
use crate::physics::points::{Ctx, PointSet, WaterPoint};
use crate::physics::walls::{Walls, NONE};
use rayon::prelude::*;

/// One phase's particles as the contact sees them. `ax`, `az` hold every
/// other force's acceleration: the stick force cancels its tangential part
/// over the kick (relative to the body's current velocity; a body's own
/// change of speed over the step is left out).
pub struct Particles<'a> {
    /// Cells of the last rebuild.
    pub idx: &'a CellIndex,
    pub x: &'a [f64],
    pub z: &'a [f64],
    pub vx: &'a [f64],
    pub vz: &'a [f64],
    /// The mass the contact stops [kg] (drained and undrained soil moves with its pore water).
    pub mass: &'a [f64],
    pub ax: &'a mut [f64],
    pub az: &'a mut [f64],
}

/// Where particles are searched and how far contact reaches.
#[derive(Clone, Copy)]
pub struct Reach<'a> {
    pub grid: &'a CellGrid,
    /// Contact distance of bodies that set none (Δd/2) [m].
    pub default_distance_m: f64,
    /// Verlet skin: how far particles may have moved from their cells [m].
    pub skin_m: f64,
}

/// What one body's contact with one phase gave.
#[derive(Clone, Copy, Default)]
struct Touch {
    /// Force on the body [N].
    force_n: [f64; 2],
    /// Mass of the particles in contact [kg].
    contact_mass_kg: f64,
    /// Mass within 2 d0 of the surface [kg].
    near_mass_kg: f64,
    count: usize,
}

/// A body's surface over one step: its shape, velocity and contact law, and
/// the cell block its contact can reach.
struct Surface<'a> {
    body: &'a Body,
    shape: Polygon,
    /// 2 d0 of the body [m].
    reach_m: f64,
    cells: [usize; 4],
}

impl<'a> Surface<'a> {
    fn new(body: &'a Body, reach: &Reach<'_>) -> (Surface<'a>, f64) {
        let shape = body.current_shape();
        let d0 = if body.contact_distance_m > 0.0 { body.contact_distance_m } else { reach.default_distance_m };
        let reach_m = 2.0 * d0;
        // cells were assigned at the last rebuild: widen the search by the skin
        let search = reach_m + reach.skin_m;
        let (c0x, c0z) = reach.grid.coords_clamped(shape.bbox[0] - search, shape.bbox[1] - search);
        let (c1x, c1z) = reach.grid.coords_clamped(shape.bbox[2] + search, shape.bbox[3] + search);
        (Surface { body, shape, reach_m, cells: [c0x, c0z, c1x, c1z] }, d0)
    }

    /// Contact forces of this surface on `p` at distance `d0` with Coulomb
    /// `friction`, added to the particles' accelerations.
    fn touch(&self, p: &mut Particles<'_>, grid: &CellGrid, d0: f64, friction: f64, step: ContactStep) -> Touch {
        let (b, bbox, reach) = (self.body, self.shape.bbox, self.reach_m);
        let [c0x, c0z, c1x, c1z] = self.cells;
        let vb = b.velocity_m_s;
        let law = ContactLaw { d0, damping: b.contact_damping, friction, normal_form: b.normal, stick: b.stick };
        let mut acc = Touch::default();
        for cz in c0z..=c1z {
            let lo = p.idx.start[cz * grid.nx + c0x] as usize;
            let hi = p.idx.start[cz * grid.nx + c1x + 1] as usize;
            for i in lo..hi {
                let (x, z) = (p.x[i], p.z[i]);
                if x < bbox[0] - reach || x > bbox[2] + reach || z < bbox[1] - reach || z > bbox[3] + reach {
                    continue;
                }
                let Some((sd, n)) = self.shape.signed_distance(x, z) else { continue };
                let m = p.mass[i];
                if sd < 2.0 * d0 {
                    acc.near_mass_kg += m;
                }
                // the predictor normal also catches a particle about to cross d0
                if sd < d0 || (b.normal == Normal::Predictor && sd < 2.0 * d0) {
                    let v_rel = [p.vx[i] - vb[0], p.vz[i] - vb[1]];
                    let f = contact_force(&law, &ContactParticle { mass: m, signed_distance: sd, normal: n, v_rel, a_rel: [p.ax[i], p.az[i]] }, step);
                    if f != [0.0, 0.0] {
                        p.ax[i] += f[0] / m;
                        p.az[i] += f[1] / m;
                        acc.force_n[0] -= f[0];
                        acc.force_n[1] -= f[1];
                        acc.contact_mass_kg += m;
                        acc.count += 1;
                    }
                }
            }
        }
        acc
    }
}

/// Frictional contact of every body with the soil and the water particles;
/// sets each body's contact forces, masses and count.
pub fn bodies_touch(bodies: &mut [Body], mut soil: Option<&mut Particles<'_>>, mut water: Option<&mut Particles<'_>>, reach: &Reach<'_>, step: ContactStep) {
    for b in bodies.iter_mut() {
        let (soil_t, water_t) = {
            let (surface, d0) = Surface::new(b, reach);
            let soil_t = soil.as_deref_mut().filter(|_| b.contacts_soil).map(|p| surface.touch(p, reach.grid, d0, b.soil_friction, step));
            // with mirrored ghosts the water's contact is only a backstop at d0/2
            let d0w = if b.ghost_walls { 0.5 * d0 } else { d0 };
            let water_t = water.as_deref_mut().filter(|_| b.contacts_water).map(|p| surface.touch(p, reach.grid, d0w, b.water_friction, step));
            (soil_t, water_t)
        };
        b.force_soil_n = soil_t.map_or([0.0, 0.0], |t| t.force_n);
        b.force_water_n = water_t.map_or([0.0, 0.0], |t| t.force_n);
        b.contact_mass_kg = 0.0;
        b.near_mass_kg = 0.0;
        b.contact_count = 0;
        for t in [soil_t, water_t].into_iter().flatten() {
            b.contact_mass_kg += t.contact_mass_kg;
            b.near_mass_kg += t.near_mass_kg;
            b.contact_count += t.count;
        }
    }
}

/// Soil against the domain's solid edges: the mirrored ghosts carry it, but
/// their push ∝ ∇W(2d) fades as a particle squeezed towards the wall closes
/// on its own image (d → 0), so a backstop lands it at `d0` = Δd/4 (outside
/// the Δd/2 it starts at, where the ghosts hold it unaided). Measured without
/// it: the sand spudcan at d/D 0.67 (Δd 0.25 m) pressed a bottom particle
/// from z = 0.125 to 0.004 m, at porosity 0.12 and σ'zz = −17.7 MPa.
pub fn soil_backstop(walls: &Walls, s: &mut Particles<'_>, d0: f64, step: ContactStep) {
    let law = ContactLaw { d0, damping: 0.0, friction: 0.0, normal_form: Normal::Predictor, stick: Stick::Velocity };
    let (x, z, vx, vz, mass) = (s.x, s.z, s.vx, s.vz, s.mass);
    (&mut *s.ax, &mut *s.az).into_par_iter().enumerate().with_min_len(256).for_each(|(i, (ax, az))| {
        let m = mass[i];
        walls.solid_edges_within(x[i], z[i], 2.0 * d0, |sd, n| {
            let f = contact_force(&law, &ContactParticle { mass: m, signed_distance: sd, normal: n, v_rel: [vx[i], vz[i]], a_rel: [*ax, *az] }, step);
            if f != [0.0, 0.0] {
                *ax += f[0] / m;
                *az += f[1] / m;
            }
        });
    });
}

/// The reaction of ghost-walled bodies' mirrored water (the water pass kept
/// each particle's force from its body's ghosts).
pub fn mirrored_water_reaction(bodies: &mut [Body], w: &Water) {
    for a in 0..w.len() {
        let k = w.ghost_body[a];
        if k != NONE {
            let b = &mut bodies[k as usize];
            b.force_water_n[0] -= w.ghost_force[a][0];
            b.force_water_n[1] -= w.ghost_force[a][1];
        }
    }
}

/// The hydrostatic pore pressure the mirrored pairs of ghost-walled bodies
/// leave out, on the faces buried in the mixture.
pub fn buried_face_forces(ctx: &Ctx<'_>, bodies: &mut [Body], pts: &PointSet<WaterPoint>, mixture: &[f64], p_hyd: impl Fn(f64) -> f64 + Copy) {
    for b in bodies.iter_mut().filter(|b| b.ghost_walls && b.contacts_water) {
        let share = mixture_share(ctx, pts, mixture);
        let f = hydrostatic_face_force(ctx, &b.current_shape(), p_hyd, share);
        b.force_water_n[0] += f[0];
        b.force_water_n[1] += f[1];
    }
}

/// Drained and undrained soil: the still water stands around the body, in the
/// soil's pores and above it, to its level.
pub fn still_water_forces(ctx: &Ctx<'_>, bodies: &mut [Body], still: &StillWater) {
    for b in bodies.iter_mut().filter(|b| b.contacts_water) {
        let f = hydrostatic_face_force(ctx, &b.current_shape(), |z| still.pressure(z), |_, _| Some(1.0));
        b.force_water_n[0] += f[0];
        b.force_water_n[1] += f[1];
    }
}
