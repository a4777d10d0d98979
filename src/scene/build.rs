//! Fills a scene's regions with particles on one lattice and sets the initial
//! state of method.md §5: hydrostatic water, geostatic soil (K0 = 1 − sin φ).
//!
//! Soil and pore-water sites coincide (the phases are superimposed in the
//! mixture); free water may have a lattice of its own
//! (`water.free_water_spacing_ratio`).
//! Water masses and apparent densities are finished by the simulation once it
//! knows the porosity each water particle sees (so that n_a ρ̃ is consistent).

use super::*;
use crate::particles::{Soil, Water};
use crate::structures::Polygon;
use std::collections::HashMap;
use std::f64::consts::PI;

/// Particles as filled, before the solver's first evaluation.
pub struct InitialParticles {
    pub water: Option<Water>,
    pub soil: Option<Soil>,
    /// Initial hydrostatic pressure of each water particle [Pa].
    pub water_pressure: Vec<f64>,
}

impl Region {
    fn contains(&self, x: f64, z: f64) -> bool {
        if let (Some(xr), Some(zr)) = (&self.x_m, &self.z_m) {
            return x >= xr[0] && x < xr[1] && z >= zr[0] && z < zr[1];
        }
        if let Some(p) = &self.polygon_m {
            let n = p.len();
            let mut inside = false;
            let mut j = n - 1;
            for i in 0..n {
                let (a, b) = (p[i], p[j]);
                if (a[1] > z) != (b[1] > z) && x < (b[0] - a[0]) * (z - a[1]) / (b[1] - a[1]) + a[0] {
                    inside = !inside;
                }
                j = i;
            }
            return inside;
        }
        false
    }

    /// The region's outline (a rectangle as its four corners).
    fn outline(&self) -> Polygon {
        match (&self.x_m, &self.z_m, &self.polygon_m) {
            (Some(x), Some(z), _) => Polygon::new(&[[x[0], z[0]], [x[1], z[0]], [x[1], z[1]], [x[0], z[1]]], false),
            (_, _, Some(p)) => Polygon::new(p, false),
            _ => Polygon::new(&[], false),
        }
    }

    /// Still-water level of the region's initial pressure at x (default: its top).
    fn level_at(&self, x: f64) -> f64 {
        self.hydrostatic_level_m.as_ref().map(|l| l.at(x)).unwrap_or_else(|| self.top())
    }

    /// The lowest still-water level the region starts from.
    pub(crate) fn lowest_level_m(&self) -> f64 {
        self.hydrostatic_level_m.as_ref().map(LevelSpec::lowest).unwrap_or_else(|| self.top())
    }

    pub(crate) fn top(&self) -> f64 {
        if let Some(z) = &self.z_m {
            return z[1];
        }
        self.polygon_m.as_ref().map(|p| p.iter().map(|v| v[1]).fold(f64::NEG_INFINITY, f64::max)).unwrap_or(0.0)
    }
}

/// Pressure at depth d of water at rest with the Tait equation of state:
/// dp/dd = ρ̃(p) g gives p = B [(1 + 6 ρ0 g d / (7B))^{7/6} − 1], B = ρ0 c²/7
/// (the incompressible ρ0 g d is not an equilibrium of the compressible model).
pub fn hydrostatic_pressure(rho0: f64, c: f64, g: f64, depth: f64) -> f64 {
    let b = rho0 * c * c / 7.0;
    b * ((1.0 + 6.0 * rho0 * g * depth / (7.0 * b)).powf(7.0 / 6.0) - 1.0)
}

pub fn build_particles(scene: &Scene) -> Result<InitialParticles, SceneError> {
    let s = &scene.simulation;
    let d = &scene.domain;
    let dd = s.spacing_m;
    let g = s.gravity_m_s2;
    let axi = s.geometry == Geometry::Axisymmetric;
    let ring = |x: f64| if axi { 2.0 * PI * x } else { 1.0 };
    let nx = ((d.x_max_m - d.x_min_m) / dd + 1e-9).floor() as i64;
    let nz = ((d.z_max_m - d.z_min_m) / dd + 1e-9).floor() as i64;
    let site = |i: i64, j: i64| (d.x_min_m + (i as f64 + 0.5) * dd, d.z_min_m + (j as f64 + 0.5) * dd);
    // No particle starts inside a body it touches or within its contact distance
    // d0 (a particle found inside d0 gets the full penalty kick at once); a
    // drained plate that lets water through does not exclude water.
    let shapes: Vec<_> = scene
        .bodies
        .iter()
        .map(|b| {
            let d0 = b.contact_distance_m.unwrap_or(0.5 * dd);
            let d0_water = if b.ghost_walls { 0.5 * d0 } else { d0 };
            (crate::sim::body_polygon(&b.shape, axi), b.contacts_soil, b.contacts_water, d0, d0_water)
        })
        .collect();
    // A site exactly d0 from a face (a face on the lattice's half-spacing, the
    // common case) is kept whatever the rounding: dropping it dropped the soil
    // row under the U-tube's roof while its pore water stayed, a free-water
    // bypass over the block.
    let tol = 1e-9 * dd;
    let clear = |x: f64, z: f64, water: bool| {
        shapes.iter().filter(|(_, s, w, _, _)| if water { *w } else { *s }).all(|(p, _, _, d0, d0w)| match p.signed_distance(x, z) {
            Some((sd, _)) => sd >= if water { *d0w } else { *d0 } - tol,
            None => !p.contains(x, z),
        })
    };

    let mut water_sites: HashMap<(i64, i64), f64> = HashMap::new();
    let mut water = None;
    let mut water_pressure = Vec::new();
    if let Some(ws) = &scene.water {
        let mut w = Water::default();
        let b = ws.density_kg_m3 * ws.sound_speed_m_s * ws.sound_speed_m_s / 7.0;
        let soil_regions: &[Region] = scene.soil.as_ref().map(|s| s.regions.as_slice()).unwrap_or(&[]);
        let soil_outlines: Vec<Polygon> = soil_regions.iter().map(Region::outline).collect();
        // pore water on the soil's lattice; free water on its own lattice when
        // the scene gives one (sites at least half its spacing from the soil)
        let free_dw = ws.free_water_spacing_ratio.map(|r| r * dd);
        let mut area = Vec::new();
        let mut add = |w: &mut Water, x: f64, z: f64, a: f64| -> Option<f64> {
            let r = ws.regions.iter().find(|r| r.contains(x, z))?;
            let level = r.level_at(x);
            let p = hydrostatic_pressure(ws.density_kg_m3, ws.sound_speed_m_s, g, (level - z).max(0.0));
            w.id.push(w.x.len() as u32);
            w.x.push(x);
            w.z.push(z);
            water_pressure.push(p);
            area.push(a);
            // intrinsic hydrostatic density for now; the simulation turns it into
            // the apparent density n ρ̃ once it knows each particle's porosity
            let rho = ws.density_kg_m3 * (1.0 + p / b).powf(1.0 / 7.0);
            w.rho.push(rho);
            Some(rho)
        };
        // drained and undrained soil hold no water particles: water only outside it
        let single = scene.soil.as_ref().is_some_and(|so| so.drainage.single_phase());
        for j in 0..nz {
            for i in 0..nx {
                let (x, z) = site(i, j);
                let in_soil = soil_regions.iter().any(|r| r.contains(x, z));
                if !clear(x, z, true) || (free_dw.is_some() && !in_soil) || (single && in_soil) {
                    continue;
                }
                if let Some(rho) = add(&mut w, x, z, dd * dd) {
                    water_sites.insert((i, j), rho);
                }
            }
        }
        if let Some(dw) = free_dw {
            let nxw = ((d.x_max_m - d.x_min_m) / dw + 1e-9).floor() as i64;
            let nzw = ((d.z_max_m - d.z_min_m) / dw + 1e-9).floor() as i64;
            for j in 0..nzw {
                for i in 0..nxw {
                    let (x, z) = (d.x_min_m + (i as f64 + 0.5) * dw, d.z_min_m + (j as f64 + 0.5) * dw);
                    // at least half a free spacing outside every soil region
                    let outside = |p: &Polygon| p.signed_distance(x, z).is_none_or(|(sd, _)| sd >= 0.5 * dw - tol);
                    if clear(x, z, true) && soil_outlines.iter().all(outside) {
                        add(&mut w, x, z, dw * dw);
                    }
                }
            }
        }
        if w.x.is_empty() && !single {
            return Err(SceneError::new("water.regions", format!("contain no lattice site at spacing_m = {dd}")));
        }
        let n = w.x.len();
        w.vx = vec![0.0; n];
        w.vz = vec![0.0; n];
        // the simulation turns the mass (ρ0 × site area × ring here) into
        // n ρ̃ × site area × ring once it knows each particle's porosity
        w.mass = (0..n).map(|k| ws.density_kg_m3 * area[k] * ring(w.x[k])).collect();
        w.resize_derived();
        // (drained or undrained soil under still water alone: no water particles)
        water = (n > 0).then_some(w);
    }

    let mut soil = None;
    if let Some(ss) = &scene.soil {
        let k0 = ss.k0.unwrap_or(1.0 - ss.friction_angle_deg.to_radians().sin());
        let n0 = ss.porosity;
        let mut so = Soil::default();
        for i in 0..nx {
            // walk each column from the top so the overburden accumulates
            let mut sites: Vec<i64> = (0..nz).filter(|&j| {
                let (x, z) = site(i, j);
                ss.regions.iter().any(|r| r.contains(x, z)) && clear(x, z, false)
            }).collect();
            if sites.is_empty() {
                continue;
            }
            sites.reverse();
            let surface = site(i, sites[0]).1 + 0.5 * dd;
            let mut overburden = 0.0;
            for &j in &sites {
                let (x, z) = site(i, j);
                // the pore water's intrinsic density: of the water particle at the
                // site (coupled), or of still water at this depth (drained, undrained)
                let rho_f = match (ss.drainage.single_phase(), &scene.water) {
                    (true, Some(ws)) => ws.still_water(g).density(z),
                    (true, None) => 0.0,
                    (false, _) => water_sites.get(&(i, j)).copied().unwrap_or(0.0),
                };
                let gamma = g * (1.0 - n0) * (ss.grain_density_kg_m3 - rho_f);
                let szz = -(overburden + 0.5 * gamma * dd);
                overburden += gamma * dd;
                let depth = surface - z;
                so.id.push(so.x.len() as u32);
                so.x.push(x);
                so.z.push(z);
                so.mass.push((1.0 - n0) * ss.grain_density_kg_m3 * dd * dd * ring(x));
                so.porosity.push(n0);
                so.szz.push(szz);
                so.sxx.push(k0 * szz);
                so.shh.push(k0 * szz);
                so.sxz.push(0.0);
                so.youngs.push(ss.youngs_modulus_pa + ss.youngs_modulus_gradient_pa_m * depth);
                so.cohesion.push(ss.cohesion_pa + ss.cohesion_gradient_pa_m * depth);
            }
        }
        if so.x.is_empty() {
            return Err(SceneError::new("soil.regions", format!("contain no lattice site at spacing_m = {dd}")));
        }
        let n = so.x.len();
        for v in [&mut so.vx, &mut so.vz, &mut so.plastic_strain] {
            *v = vec![0.0; n];
        }
        if ss.drainage == Drainage::Undrained {
            so.excess_pore_pressure = vec![0.0; n];
        }
        so.resize_derived();
        soil = Some(so);
    }
    Ok(InitialParticles { water, soil, water_pressure })
}
