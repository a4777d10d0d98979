//! Fills a scene's regions with particles on one lattice and sets the initial
//! state of method.md §5: hydrostatic water, geostatic soil (K0 = 1 − sin φ).
//!
//! The lattice is fitted to the regions ([`lattice_axes`]): each axis is cut at
//! the domain's edges and at every region edge along it, and each piece holds
//! a whole number of rows, so every region's particles meet its edges and the
//! walls at half their spacing. Where a region does not divide evenly by Δd
//! its rows are a little closer or wider apart than Δd (and weigh
//! accordingly); where it does, the sites are the plain lattice
//! x_min + (i + ½)Δd. What was built is in the [`BuildReport`].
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
    /// What was filled where.
    pub report: BuildReport,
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

/// One piece of a lattice axis, between two consecutive cuts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisPiece {
    pub from_m: f64,
    pub to_m: f64,
    /// Rows (columns) of sites in the piece.
    pub count: usize,
    /// Their spacing [m]: Δd when both ends lie on the scene's lattice
    /// x_min + kΔd, else (to − from)/count with count = round((to − from)/Δd) ≥ 1.
    pub spacing_m: f64,
    /// Index k of the first site on the scene's lattice, when the piece keeps it.
    pub lattice_index: Option<i64>,
}

impl AxisPiece {
    /// Whether the piece holds the plain lattice (its ends divide evenly by Δd).
    pub fn on_lattice(&self) -> bool {
        self.lattice_index.is_some()
    }
}

/// Where the lattice is cut along x (`axis` 0) or z (1): the domain's edges,
/// the sides of rectangular regions and the axis-parallel edges of polygon
/// regions (the edges a row of sites can meet at half its spacing).
fn cuts(scene: &Scene, axis: usize) -> Vec<f64> {
    let d = &scene.domain;
    let mut c = if axis == 0 { vec![d.x_min_m, d.x_max_m] } else { vec![d.z_min_m, d.z_max_m] };
    let water = scene.water.iter().flat_map(|w| w.regions.iter());
    let soil = scene.soil.iter().flat_map(|s| s.regions.iter());
    for r in water.chain(soil) {
        if let Some(span) = if axis == 0 { r.x_m } else { r.z_m } {
            c.extend(span);
        }
        if let Some(p) = &r.polygon_m {
            // an edge along the other axis lies at one coordinate of this one
            let along = 1 - axis;
            for (k, a) in p.iter().enumerate() {
                let b = p[(k + 1) % p.len()];
                if a[axis] == b[axis] && a[along] != b[along] {
                    c.push(a[axis]);
                }
            }
        }
    }
    c
}

/// Pieces of one axis from `lo` to `hi` at spacing `dd`, cut at `cuts`.
fn axis_pieces(lo: f64, hi: f64, mut cuts: Vec<f64>, dd: f64) -> Vec<AxisPiece> {
    let tol = 1e-9 * dd;
    cuts.retain(|&c| c > lo + tol && c < hi - tol);
    cuts.sort_by(f64::total_cmp);
    cuts.dedup_by(|b, a| *b - *a <= tol);
    // the tolerance of the plain lattice's count, floor(width/Δd + 1e-9)
    let lattice = |v: f64| {
        let k = (v - lo) / dd;
        ((k - k.round()).abs() <= 1e-9).then(|| k.round() as i64)
    };
    let ends: Vec<f64> = std::iter::once(lo).chain(cuts).chain(std::iter::once(hi)).collect();
    ends.windows(2)
        .map(|e| {
            let (a, b) = (e[0], e[1]);
            match (lattice(a), lattice(b)) {
                (Some(ka), Some(kb)) if kb > ka => {
                    AxisPiece { from_m: a, to_m: b, count: (kb - ka) as usize, spacing_m: dd, lattice_index: Some(ka) }
                }
                _ => {
                    let count = ((b - a) / dd).round().max(1.0) as usize;
                    AxisPiece { from_m: a, to_m: b, count, spacing_m: (b - a) / count as f64, lattice_index: None }
                }
            }
        })
        .collect()
}

/// The fitted lattice of the scene at spacing `spacing_m` (the scene's Δd, or
/// the free water's Δd_w), along x and z.
pub fn lattice_axes(scene: &Scene, spacing_m: f64) -> [Vec<AxisPiece>; 2] {
    let d = &scene.domain;
    [
        axis_pieces(d.x_min_m, d.x_max_m, cuts(scene, 0), spacing_m),
        axis_pieces(d.z_min_m, d.z_max_m, cuts(scene, 1), spacing_m),
    ]
}

/// The sites of one axis: centres and the width of each one's cell [m].
struct Sites {
    at: Vec<f64>,
    width: Vec<f64>,
}

impl Sites {
    fn new(lo: f64, dd: f64, pieces: &[AxisPiece]) -> Self {
        let n: usize = pieces.iter().map(|p| p.count).sum();
        let (mut at, mut width) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for p in pieces {
            for k in 0..p.count {
                at.push(match p.lattice_index {
                    // the plain lattice's sites, bit for bit
                    Some(k0) => lo + ((k0 + k as i64) as f64 + 0.5) * dd,
                    None => p.from_m + (k as f64 + 0.5) * p.spacing_m,
                });
                width.push(p.spacing_m);
            }
        }
        Self { at, width }
    }
}

/// What the builder filled into one region.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionFill {
    /// The region's key, e.g. `soil.regions[0]`.
    pub key: String,
    /// Particles that lie in it (a site in two regions counts for the first).
    pub particles: usize,
    /// Its top as the scene gives it [m].
    pub declared_top_m: f64,
    /// The top of its highest row, the row's centre plus half its spacing
    /// (NaN when it holds no particle) [m].
    pub built_top_m: f64,
    /// Smallest and largest spacing of its particles along x and z [m].
    pub spacing_x_m: [f64; 2],
    pub spacing_z_m: [f64; 2],
}

impl RegionFill {
    fn new(key: String, declared_top_m: f64) -> Self {
        let empty = [f64::INFINITY, f64::NEG_INFINITY];
        Self { key, particles: 0, declared_top_m, built_top_m: f64::NAN, spacing_x_m: empty, spacing_z_m: empty }
    }

    fn add(&mut self, z: f64, cell: (f64, f64)) {
        self.particles += 1;
        self.built_top_m = self.built_top_m.max(z + 0.5 * cell.1);
        self.spacing_x_m = [self.spacing_x_m[0].min(cell.0), self.spacing_x_m[1].max(cell.0)];
        self.spacing_z_m = [self.spacing_z_m[0].min(cell.1), self.spacing_z_m[1].max(cell.1)];
    }
}

/// The lattice sites a body took from the soil and the water at t = 0.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyFill {
    pub name: String,
    /// `bodies[].embedded`: the body starts inside the soil.
    pub embedded: bool,
    /// Soil sites inside it or closer than its contact distance: removed
    /// (an embedded body) or refused (any other).
    pub soil_removed: usize,
    /// Water sites it displaced (free water it stands in, pore water of the
    /// soil it covers).
    pub water_removed: usize,
    /// Least signed distance of a removed soil site from its surface
    /// (negative: inside it) [m].
    pub deepest_soil_m: f64,
}

/// A part of a body smaller than the particle spacing: the particles cannot
/// resolve its shape.
#[derive(Clone, Debug, PartialEq)]
pub struct ThinFeature {
    pub body: String,
    /// What it is, e.g. `underside cone height (underside_height_m)`.
    pub feature: String,
    pub size_m: f64,
    pub spacing_m: f64,
}

impl std::fmt::Display for ThinFeature {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "body `{}`: {} {} m is under one particle spacing Δd = {} m ({:.2} Δd): the particles do not resolve it",
            self.body,
            self.feature,
            self.size_m,
            self.spacing_m,
            self.size_m / self.spacing_m
        )
    }
}

/// What [`build_particles`] built: the lattice, the particles of each region,
/// the surfaces as built, what each body took, and warnings.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct BuildReport {
    /// The scene's spacing Δd [m].
    pub spacing_m: f64,
    /// The lattice of the soil and the pore water (and of free water without
    /// a spacing of its own), along x and z.
    pub lattice: [Vec<AxisPiece>; 2],
    /// Free water's own lattice (`water.free_water_spacing_ratio`).
    pub free_water_lattice: Option<[Vec<AxisPiece>; 2]>,
    pub water_regions: Vec<RegionFill>,
    pub soil_regions: Vec<RegionFill>,
    /// Top of the soil as built: its highest row plus half that row's spacing [m].
    pub mudline_m: Option<f64>,
    pub bodies: Vec<BodyFill>,
    /// Body features thinner than Δd.
    pub thin_features: Vec<ThinFeature>,
    /// Regions whose spacing departs from Δd by more than a quarter (a layer
    /// thinner than 1.5 Δd holds one row).
    pub uneven_regions: Vec<String>,
}

impl BuildReport {
    pub fn water_particles(&self) -> usize {
        self.water_regions.iter().map(|r| r.particles).sum()
    }

    pub fn soil_particles(&self) -> usize {
        self.soil_regions.iter().map(|r| r.particles).sum()
    }

    /// The report's warnings, one line each.
    pub fn warnings(&self) -> Vec<String> {
        let mut w: Vec<String> = self.thin_features.iter().map(|t| t.to_string()).collect();
        w.extend(self.uneven_regions.iter().cloned());
        w
    }
}

impl std::fmt::Display for BuildReport {
    /// Lines for a run's log: each region's particles, top and spacing, the
    /// mudline, what the bodies took.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let span = |s: [f64; 2]| if s[0] == s[1] { format!("{:.6} m", s[0]) } else { format!("{:.6}–{:.6} m", s[0], s[1]) };
        write!(f, "built at Δd = {} m:", self.spacing_m)?;
        for r in self.water_regions.iter().chain(&self.soil_regions) {
            if r.particles == 0 {
                write!(f, "\n  {}: no particles", r.key)?;
                continue;
            }
            write!(
                f,
                "\n  {}: {} particles, top {:.6} m (the scene: {} m), spacing x {}, z {}",
                r.key,
                r.particles,
                r.built_top_m,
                r.declared_top_m,
                span(r.spacing_x_m),
                span(r.spacing_z_m)
            )?;
        }
        if let Some(m) = self.mudline_m {
            write!(f, "\n  mudline (top of the soil as built): {m:.6} m")?;
        }
        for b in &self.bodies {
            write!(f, "\n  body `{}`: displaces {} water sites", b.name, b.water_removed)?;
            if b.soil_removed > 0 {
                write!(f, "; embedded: {} soil particles removed (down to {:.3} m inside it)", b.soil_removed, -b.deepest_soil_m)?;
            }
        }
        Ok(())
    }
}

/// The features of each body thinner than Δd: a spudcan's named heights and
/// leg radius; a polygon's narrowest width (over its edges' directions) and
/// its shortest edge.
pub fn thin_features(scene: &Scene) -> Vec<ThinFeature> {
    let dd = scene.simulation.spacing_m;
    let mut out = Vec::new();
    for b in &scene.bodies {
        let mut feature = |what: String, size: f64| {
            // a zero size is a part the body does not have
            if size > 0.0 && size < dd {
                out.push(ThinFeature { body: b.name.clone(), feature: what, size_m: size, spacing_m: dd });
            }
        };
        match &b.shape {
            ShapeSection::Spudcan { underside_height_m, widest_height_m, upper_height_m, leg_radius_m, .. } => {
                feature("underside cone height (underside_height_m)".into(), *underside_height_m);
                feature("rim, the widest section's height (widest_height_m)".into(), *widest_height_m);
                feature("upper cone height (upper_height_m)".into(), *upper_height_m);
                feature("leg radius (leg_radius_m)".into(), *leg_radius_m);
            }
            ShapeSection::Polygon { points_m } => {
                let n = points_m.len();
                let edge = |k: usize| (points_m[k], points_m[(k + 1) % n]);
                let len = |k: usize| {
                    let (a, c) = edge(k);
                    (c[0] - a[0]).hypot(c[1] - a[1])
                };
                // the polygon's extent across each edge: its width for a convex polygon
                let width = (0..n)
                    .filter(|&k| len(k) > 0.0)
                    .map(|k| {
                        let (a, c) = edge(k);
                        let l = len(k);
                        let across = |p: &[f64; 2]| ((c[0] - a[0]) * (p[1] - a[1]) - (c[1] - a[1]) * (p[0] - a[0])) / l;
                        points_m.iter().map(|p| across(p).abs()).fold(0.0, f64::max)
                    })
                    .fold(f64::INFINITY, f64::min);
                feature("thickness (narrowest width)".into(), width);
                if let Some(k) = (0..n).min_by(|&i, &j| len(i).total_cmp(&len(j))) {
                    let short = (0..n).filter(|&i| len(i) > 0.0 && len(i) < dd).count();
                    feature(format!("shortest edge (points_m[{k}] to points_m[{}]; {short} of {n} edges are under Δd)", (k + 1) % n), len(k));
                }
            }
        }
    }
    out
}

/// Builds the particles of `scene` and returns only what was built.
pub fn build_report(scene: &Scene) -> Result<BuildReport, SceneError> {
    build_particles(scene).map(|p| p.report)
}

pub fn build_particles(scene: &Scene) -> Result<InitialParticles, SceneError> {
    let s = &scene.simulation;
    let d = &scene.domain;
    let dd = s.spacing_m;
    let g = s.gravity_m_s2;
    let axi = s.geometry == Geometry::Axisymmetric;
    let ring = |x: f64| if axi { 2.0 * PI * x } else { 1.0 };
    let free_dw = scene.water.as_ref().and_then(|w| w.free_water_spacing_ratio).map(|r| r * dd);
    let lattice = lattice_axes(scene, dd);
    let (xs, zs) = (Sites::new(d.x_min_m, dd, &lattice[0]), Sites::new(d.z_min_m, dd, &lattice[1]));
    let (nx, nz) = (xs.at.len(), zs.at.len());
    let site = |i: usize, j: usize| (xs.at[i], zs.at[j]);
    let cell = |i: usize, j: usize| (xs.width[i], zs.width[j]);
    let mut bodies: Vec<BodyFill> = scene
        .bodies
        .iter()
        .map(|b| BodyFill { name: b.name.clone(), embedded: b.embedded, soil_removed: 0, water_removed: 0, deepest_soil_m: f64::INFINITY })
        .collect();
    // No particle starts inside a body it touches or within its contact distance
    // d0 (a particle found inside d0 gets the full penalty kick at once); a
    // drained plate that lets water through does not exclude water. The
    // default d0 = Δd/2 is held to half the site's own spacing, so a body on a
    // fitted region's edge keeps the row under it.
    let shapes: Vec<_> = scene
        .bodies
        .iter()
        .map(|b| (crate::structures::body_polygon(&b.shape, axi), b.contacts_soil, b.contacts_water, b.contact_distance_m, b.ghost_walls))
        .collect();
    // A site exactly d0 from a face (a face on the lattice's half-spacing, the
    // common case) is kept whatever the rounding: dropping it dropped the soil
    // row under the U-tube's roof while its pore water stayed, a free-water
    // bypass over the block.
    let tol = 1e-9 * dd;
    // the first body that excludes the site, and the site's signed distance from it
    let blocker = |x: f64, z: f64, cell: (f64, f64), water: bool| -> Option<(usize, f64)> {
        shapes.iter().enumerate().filter(|(_, (_, s, w, _, _))| if water { *w } else { *s }).find_map(|(k, (p, _, _, d0, ghost))| {
            let d0 = d0.unwrap_or(0.5 * dd.min(cell.0).min(cell.1));
            let need = if water && *ghost { 0.5 * d0 } else { d0 };
            match p.signed_distance(x, z) {
                Some((sd, _)) => (sd < need - tol).then_some((k, sd)),
                None => p.contains(x, z).then_some((k, 0.0)),
            }
        })
    };

    let region_fills = |phase: &str, regions: &[Region]| -> Vec<RegionFill> {
        regions.iter().enumerate().map(|(k, r)| RegionFill::new(format!("{phase}.regions[{k}]"), r.top())).collect()
    };
    let mut water_fills = scene.water.as_ref().map(|w| region_fills("water", &w.regions)).unwrap_or_default();
    let mut soil_fills = scene.soil.as_ref().map(|s| region_fills("soil", &s.regions)).unwrap_or_default();
    let mut free_water_lattice = None;

    let mut water_sites: HashMap<(usize, usize), f64> = HashMap::new();
    let mut water = None;
    let mut water_pressure = Vec::new();
    if let Some(ws) = &scene.water {
        let mut w = Water::default();
        let b = ws.density_kg_m3 * ws.sound_speed_m_s * ws.sound_speed_m_s / 7.0;
        let soil_regions: &[Region] = scene.soil.as_ref().map(|s| s.regions.as_slice()).unwrap_or(&[]);
        let soil_outlines: Vec<Polygon> = soil_regions.iter().map(Region::outline).collect();
        // pore water on the soil's lattice; free water on its own lattice when
        // the scene gives one (sites at least half their spacing from the soil)
        let mut area = Vec::new();
        let region_of = |x: f64, z: f64| ws.regions.iter().position(|r| r.contains(x, z));
        let mut add = |w: &mut Water, k: usize, x: f64, z: f64, cell: (f64, f64)| -> f64 {
            let r = &ws.regions[k];
            water_fills[k].add(z, cell);
            let level = r.level_at(x);
            let p = hydrostatic_pressure(ws.density_kg_m3, ws.sound_speed_m_s, g, (level - z).max(0.0));
            w.id.push(w.x.len() as u32);
            w.x.push(x);
            w.z.push(z);
            water_pressure.push(p);
            area.push(cell.0 * cell.1);
            // intrinsic hydrostatic density for now; the simulation turns it into
            // the apparent density n ρ̃ once it knows each particle's porosity
            let rho = ws.density_kg_m3 * (1.0 + p / b).powf(1.0 / 7.0);
            w.rho.push(rho);
            rho
        };
        // drained and undrained soil hold no water particles: water only outside it
        let single = scene.soil.as_ref().is_some_and(|so| so.drainage.single_phase());
        for j in 0..nz {
            for i in 0..nx {
                let (x, z) = site(i, j);
                let in_soil = soil_regions.iter().any(|r| r.contains(x, z));
                if (free_dw.is_some() && !in_soil) || (single && in_soil) {
                    continue;
                }
                let Some(k) = region_of(x, z) else { continue };
                if let Some((b, _)) = blocker(x, z, cell(i, j), true) {
                    bodies[b].water_removed += 1;
                    continue;
                }
                water_sites.insert((i, j), add(&mut w, k, x, z, cell(i, j)));
            }
        }
        if let Some(dw) = free_dw {
            let free = lattice_axes(scene, dw);
            let (fx, fz) = (Sites::new(d.x_min_m, dw, &free[0]), Sites::new(d.z_min_m, dw, &free[1]));
            for j in 0..fz.at.len() {
                for i in 0..fx.at.len() {
                    let (x, z, c) = (fx.at[i], fz.at[j], (fx.width[i], fz.width[j]));
                    let Some(k) = region_of(x, z) else { continue };
                    // at least half the site's spacing outside every soil region
                    let half = 0.5 * c.0.min(c.1);
                    let outside = |p: &Polygon| p.signed_distance(x, z).is_none_or(|(sd, _)| sd >= half - tol);
                    if !soil_outlines.iter().all(outside) {
                        continue;
                    }
                    if let Some((b, _)) = blocker(x, z, c, true) {
                        bodies[b].water_removed += 1;
                        continue;
                    }
                    add(&mut w, k, x, z, c);
                }
            }
            free_water_lattice = Some(free);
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
            let mut sites: Vec<(usize, usize)> = Vec::new();
            for j in 0..nz {
                let (x, z) = site(i, j);
                let Some(k) = ss.regions.iter().position(|r| r.contains(x, z)) else { continue };
                match blocker(x, z, cell(i, j), false) {
                    Some((b, sd)) => {
                        bodies[b].soil_removed += 1;
                        bodies[b].deepest_soil_m = bodies[b].deepest_soil_m.min(sd);
                    }
                    None => sites.push((j, k)),
                }
            }
            let Some(&(top, _)) = sites.last() else { continue };
            sites.reverse();
            let surface = site(i, top).1 + 0.5 * cell(i, top).1;
            let mut overburden = 0.0;
            for &(j, region) in &sites {
                let (x, z) = site(i, j);
                let (cx, cz) = cell(i, j);
                soil_fills[region].add(z, (cx, cz));
                // the pore water's intrinsic density: of the water particle at the
                // site (coupled), or of still water at this depth (drained, undrained)
                let rho_f = match (ss.drainage.single_phase(), &scene.water) {
                    (true, Some(ws)) => ws.still_water(g).density(z),
                    (true, None) => 0.0,
                    (false, _) => water_sites.get(&(i, j)).copied().unwrap_or(0.0),
                };
                let gamma = g * (1.0 - n0) * (ss.grain_density_kg_m3 - rho_f);
                let szz = -(overburden + 0.5 * gamma * cz);
                overburden += gamma * cz;
                let depth = surface - z;
                so.id.push(so.x.len() as u32);
                so.x.push(x);
                so.z.push(z);
                so.mass.push((1.0 - n0) * ss.grain_density_kg_m3 * cx * cz * ring(x));
                so.porosity.push(n0);
                so.szz.push(szz);
                so.sxx.push(k0 * szz);
                so.shh.push(k0 * szz);
                so.sxz.push(0.0);
                so.youngs.push(ss.youngs_modulus_pa + ss.youngs_modulus_gradient_pa_m * depth);
                so.cohesion.push(ss.cohesion_pa + ss.cohesion_gradient_pa_m * depth);
            }
        }
        // a body placed in the soil would silently take the soil it covers
        if let Some((k, b)) = bodies.iter().enumerate().find(|(_, b)| b.soil_removed > 0 && !b.embedded) {
            let d0 = scene.bodies[k].contact_distance_m.map(|d0| format!("{d0} m")).unwrap_or_else(|| format!("Δd/2 = {} m", 0.5 * dd));
            let depth = if b.deepest_soil_m < 0.0 {
                format!("the deepest {:.3} m inside it", -b.deepest_soil_m)
            } else {
                format!("all outside it but closer than its contact distance {d0}")
            };
            return Err(SceneError::new(
                format!("bodies[{k}]"),
                format!(
                    "`{}` covers {} soil particle sites at t = 0 ({depth}): place it on or above the soil \
                     (its contact distance {d0} from the nearest soil row), or set bodies[{k}].embedded = true \
                     to start it embedded with those particles removed",
                    b.name, b.soil_removed
                ),
            ));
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
    let mudline_m = soil_fills.iter().map(|r| r.built_top_m).filter(|t| t.is_finite()).reduce(f64::max);
    let uneven_regions = water_fills
        .iter()
        .chain(&soil_fills)
        .filter(|r| r.particles > 0)
        .flat_map(|r| {
            [("x", r.spacing_x_m), ("z", r.spacing_z_m)].into_iter().filter_map(move |(axis, s)| {
                // (water may stand on either lattice)
                let off = |v: f64| [Some(dd), free_dw].into_iter().flatten().all(|b| (v / b - 1.0).abs() > 0.25);
                (off(s[0]) || off(s[1])).then(|| {
                    format!(
                        "{}: spacing along {axis} {:.6}–{:.6} m departs from Δd = {dd} m by more than 25 % (a layer under 1.5 Δd thick holds one row)",
                        r.key, s[0], s[1]
                    )
                })
            })
        })
        .collect();
    let report = BuildReport {
        spacing_m: dd,
        lattice,
        free_water_lattice,
        water_regions: water_fills,
        soil_regions: soil_fills,
        mudline_m,
        bodies,
        thin_features: thin_features(scene),
        uneven_regions,
    };
    Ok(InitialParticles { water, soil, water_pressure, report })
}
