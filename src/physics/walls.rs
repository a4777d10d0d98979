//! Ghost-particle walls (method.md §3, last item; §6 axis): the domain edges
//! and, where a scene asks for it, the surface of fixed rigid polygons.
//!
//! Every real particle within one support radius of a wall is mirrored across
//! it; near a domain corner the double mirror is added. A polygon edge keeps an
//! image only where that edge is the image's nearest surface, so the square
//! behind a convex corner is filled once (concave polygon corners get no extra
//! double mirror: keep ghost-walled bodies convex). A mirror maps position by
//! x' = Q x + o (Q a reflection or a product of reflections), velocity by a
//! linear map V (no slip: −I, free slip: Q), and tensors by T' = P T Pᵀ (free
//! slip: P = Q, so shear changes sign and the wall takes no shear traction; no
//! slip: P = I, so the wall carries the soil's shear). Water pressure gets the
//! hydrostatic and soil σ'zz the geostatic increment across the wall, so a
//! fluid or soil at rest stays at rest next to it.
//!
//! Why polygons get ghosts too: against a bare contact wall the water's kernel
//! is cut, and in flow past a corner particles slowly pile up against the wall
//! without their density rising (about 8 % extra packing after 40 s of U-tube
//! flow); mirrored ghosts close the kernel.
//!
//! A fixed polygon may give water wall particles instead (`add_wall_particles`,
//! scene key `water_wall_particles`): a lattice inside the body whose pressure
//! is interpolated from the water around each and extrapolated
//! hydrostatically (Adami et al. 2012). Mirror images cannot fill the wedge
//! behind a convex corner: split by the nearest face, images pop in and out at
//! the bisector as the water moves and a particle at the vertex has no image
//! of its own, so the corners pump energy into the water.

use super::eos::{StillWater, Tait};
use super::points::{Ctx, SoilPoint, WaterPoint};
use crate::scene::WallKind;
use crate::structures::Polygon;
use crate::tensor::{Mat2, Sym2};
use rayon::prelude::*;

/// One mirror transform.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mirror {
    /// Linear part of the position map.
    pub q: Mat2,
    /// Offset of the position map.
    pub o: [f64; 2],
    /// Velocity map.
    pub v: Mat2,
    /// Tensor map (T' = P T Pᵀ).
    pub p: Mat2,
    /// Sign of the ring weight w = 2π r across the mirror (−1 across the
    /// symmetry axis, so T = w σ and w p̃ are odd there and smooth through it).
    pub w_sign: f64,
    /// Velocity offset: v' = V v + u (a moving wall reflects the relative velocity).
    pub u: [f64; 2],
    /// Body whose surface this is (u32::MAX for domain walls).
    pub body: u32,
}

/// No body / no mirror.
pub const NONE: u32 = u32::MAX;

impl Mirror {
    /// Reflection across the line through `p0` with unit normal `n`.
    pub fn reflection(p0: [f64; 2], n: [f64; 2], no_slip: bool) -> Self {
        let q = Mat2([1.0 - 2.0 * n[0] * n[0], -2.0 * n[0] * n[1], -2.0 * n[0] * n[1], 1.0 - 2.0 * n[1] * n[1]]);
        let d = 2.0 * (p0[0] * n[0] + p0[1] * n[1]);
        let o = [d * n[0], d * n[1]];
        Self {
            q,
            o,
            v: if no_slip { Mat2::MINUS_IDENTITY } else { q },
            p: if no_slip { Mat2::IDENTITY } else { q },
            w_sign: 1.0,
            u: [0.0, 0.0],
            body: NONE,
        }
    }

    /// Reflection across the symmetry axis x = 0 (free slip, odd ring weight).
    pub fn axis() -> Self {
        Self { w_sign: -1.0, ..Self::reflection([0.0, 0.0], [1.0, 0.0], false) }
    }

    /// Point reflection through `c` (a convex corner).
    pub fn point(c: [f64; 2], no_slip: bool) -> Self {
        let q = Mat2::MINUS_IDENTITY;
        Self { q, o: [2.0 * c[0], 2.0 * c[1]], v: Mat2::MINUS_IDENTITY, p: if no_slip { Mat2::IDENTITY } else { q }, w_sign: 1.0, u: [0.0, 0.0], body: NONE }
    }

    /// This mirror applied after `first`.
    pub fn after(&self, first: &Mirror) -> Self {
        let (ox, oz) = self.q.apply(first.o[0], first.o[1]);
        Self {
            q: self.q.mul(&first.q),
            o: [ox + self.o[0], oz + self.o[1]],
            v: self.v.mul(&first.v),
            p: self.p.mul(&first.p),
            w_sign: self.w_sign * first.w_sign,
            u: {
                let (a, b) = self.v.apply(first.u[0], first.u[1]);
                [a + self.u[0], b + self.u[1]]
            },
            body: if self.body != NONE { self.body } else { first.body },
        }
    }

    #[inline(always)]
    pub fn position(&self, x: f64, z: f64) -> (f64, f64) {
        let (a, b) = self.q.apply(x, z);
        (a + self.o[0], b + self.o[1])
    }

    #[inline(always)]
    pub fn velocity(&self, vx: f64, vz: f64) -> (f64, f64) {
        let (a, b) = self.v.apply(vx, vz);
        (a + self.u[0], b + self.u[1])
    }

    /// The same wall moving at velocity `vb`: the relative velocity is reflected,
    /// v' − vb = V (v − vb).
    pub fn moving(mut self, vb: [f64; 2]) -> Self {
        let (a, b) = self.v.apply(vb[0], vb[1]);
        self.u = [vb[0] - a, vb[1] - b];
        self
    }
}

/// A fixed wall particle of a body's water boundary (Adami et al. 2012): it
/// stands still on a lattice inside the body and takes the pressure of the
/// water around it, extrapolated hydrostatically to where it stands.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct WallParticle {
    pub x: f64,
    pub z: f64,
    pub area: f64,
    pub mirror: u32,
}

/// A fixed polygon whose surface mirrors particles of some phases.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct GhostPolygon {
    pub shape: Polygon,
    pub water: bool,
    pub soil: bool,
    pub water_no_slip: bool,
    pub soil_no_slip: bool,
    /// Water meets fixed wall particles here instead of mirror images.
    #[serde(default)]
    pub wall_particles: bool,
    /// Mirror indices of each edge, per phase (water, soil).
    edge_mirror: Vec<[u32; 2]>,
    /// The body this polygon is (its ghosts' reaction is that body's force).
    pub body: u32,
}

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Walls {
    pub x_min: f64,
    pub x_max: f64,
    pub z_min: f64,
    pub z_max: f64,
    pub left: WallKind,
    pub right: WallKind,
    pub bottom: WallKind,
    pub top: WallKind,
    /// Distance within which particles are mirrored (the support radius) [m].
    pub reach: f64,
    /// All mirror transforms; ghosts refer to them by index.
    pub mirrors: Vec<Mirror>,
    /// Domain sides (left, right, bottom, top) and corners (left/right × bottom/top).
    side: [u32; 4],
    corner: [[u32; 2]; 2],
    pub polygons: Vec<GhostPolygon>,
    /// Fixed wall particles of the water boundary of the polygons that have them.
    #[serde(default)]
    pub wall_particles: Vec<WallParticle>,
    /// Whether each mirror is the wall particles' (no source: their fields
    /// are interpolated from the water around them).
    #[serde(default)]
    pub wall_mirror: Vec<bool>,
}

/// What is needed to mirror water pressure and soil stress.
#[derive(Clone, Copy, Debug)]
pub struct MirrorParams {
    pub tait: Option<Tait>,
    pub artificial_pressure: f64,
    /// ρ̃f used in the soil's buoyant weight (0 if the scene has no water).
    pub water_density: f64,
    pub gravity: f64,
    /// r–z: a ghost carries the ring weight of its own radius.
    pub axisymmetric: bool,
    /// The pores' hydrostatic background p̂ (r–z scenes with soil and
    /// water): a water ghost carries w p̂ of its own place.
    pub background: Option<StillWater>,
}

/// Ring weight of a ghost at x_g over its source's at x (r–z): across an outer
/// wall the planar fields w p̃ and w σ' must continue linearly in r, or the
/// hoop term p̃/r next to the wall is left unbalanced (measured: pore pressure
/// +4 % in a saturated column at rest, growing towards the outer wall). 1
/// across the axis (|x_g| = |x|; the parity there is `Mirror::w_sign`).
#[inline(always)]
fn ring_scale(mp: &MirrorParams, x: f64, x_g: f64) -> f64 {
    if mp.axisymmetric && x != 0.0 {
        (x_g / x).abs()
    } else {
        1.0
    }
}

/// Index of the closed edge nearest to (x, z).
fn nearest_edge(s: &Polygon, x: f64, z: f64) -> Option<usize> {
    let mut best = (f64::INFINITY, None);
    for (i, a, b) in s.closed_edges() {
        let (ex, ez) = (b[0] - a[0], b[1] - a[1]);
        let t = (((x - a[0]) * ex + (z - a[1]) * ez) / (ex * ex + ez * ez)).clamp(0.0, 1.0);
        let (fx, fz) = (a[0] + t * ex - x, a[1] + t * ez - z);
        let d2 = fx * fx + fz * fz;
        if d2 < best.0 {
            best = (d2, Some(i));
        }
    }
    best.1
}

impl Walls {
    pub fn new(x_min: f64, x_max: f64, z_min: f64, z_max: f64, kinds: [WallKind; 4], reach: f64) -> Self {
        let [left, right, bottom, top] = kinds;
        let mut mirrors = Vec::new();
        let mut push = |m: Mirror| {
            mirrors.push(m);
            (mirrors.len() - 1) as u32
        };
        let ns = |k: WallKind| k == WallKind::NoSlip;
        let l = if left == WallKind::Axis { Mirror::axis() } else { Mirror::reflection([x_min, 0.0], [1.0, 0.0], ns(left)) };
        let r = Mirror::reflection([x_max, 0.0], [1.0, 0.0], ns(right));
        let b = Mirror::reflection([0.0, z_min], [0.0, 1.0], ns(bottom));
        let t = Mirror::reflection([0.0, z_max], [0.0, 1.0], ns(top));
        let side = [push(l), push(r), push(b), push(t)];
        let corner = [[push(b.after(&l)), push(t.after(&l))], [push(b.after(&r)), push(t.after(&r))]];
        let wall_mirror = vec![false; mirrors.len()];
        Self { x_min, x_max, z_min, z_max, left, right, bottom, top, reach, mirrors, side, corner, polygons: Vec::new(), wall_particles: Vec::new(), wall_mirror }
    }

    /// Adds the polygon of body `body` whose edges mirror the given phases.
    pub fn add_polygon(&mut self, shape: Polygon, water: bool, soil: bool, water_no_slip: bool, soil_no_slip: bool, body: u32) {
        let n = shape.vertices.len();
        let mut edge_mirror = Vec::with_capacity(n);
        for _ in 0..n {
            self.mirrors.push(Mirror::reflection([0.0, 0.0], [1.0, 0.0], false));
            self.mirrors.push(Mirror::reflection([0.0, 0.0], [1.0, 0.0], false));
            self.wall_mirror.extend([false, false]);
            let k = self.mirrors.len() as u32;
            edge_mirror.push([k - 2, k - 1]);
        }
        self.polygons.push(GhostPolygon { shape: shape.clone(), water, soil, water_no_slip, soil_no_slip, wall_particles: false, edge_mirror, body });
        let k = self.polygons.len() - 1;
        self.move_polygon(k, shape, [0.0, 0.0]);
    }

    /// Gives fixed polygon `k` wall particles for water, on the lattice
    /// (x_min + (i + ½) s, z_min + (j + ½) s) inside it down to `depth` below
    /// its surface; its faces then mirror soil only. Mirror images cannot
    /// fill the body behind a convex corner: split by the nearest face, the
    /// images of the water on either side pop in and out at the bisector as
    /// the water moves, and a particle next to the vertex has no image of its
    /// own to keep it off the wall (measured in the U-tube at rest, Δd 0.1 m,
    /// no soil: 0.2–0.4 m/s rms in the water after 10–20 s, 1 m/s at the
    /// corners; with wall particles 4–8 mm/s in the channel).
    pub fn add_wall_particles(&mut self, k: usize, spacing: f64, depth: f64) {
        let body = self.polygons[k].body;
        // a mirror of nothing: velocity, gradient and correction of a wall
        // particle are set where its fields are interpolated
        self.mirrors.push(Mirror { q: Mat2([0.0; 4]), o: [0.0; 2], v: Mat2([0.0; 4]), p: Mat2([0.0; 4]), w_sign: 1.0, u: [0.0, 0.0], body });
        self.wall_mirror.push(true);
        let m = (self.mirrors.len() - 1) as u32;
        let poly = &mut self.polygons[k];
        poly.wall_particles = true;
        let s = &poly.shape;
        let (i0, i1) = (((s.bbox[0] - self.x_min) / spacing).floor() as i64, ((s.bbox[2] - self.x_min) / spacing).ceil() as i64);
        let (j0, j1) = (((s.bbox[1] - self.z_min) / spacing).floor() as i64, ((s.bbox[3] - self.z_min) / spacing).ceil() as i64);
        for j in j0..=j1 {
            for i in i0..=i1 {
                let (x, z) = (self.x_min + (i as f64 + 0.5) * spacing, self.z_min + (j as f64 + 0.5) * spacing);
                if s.contains(x, z) && s.signed_distance(x, z).is_some_and(|(d, _)| -d < depth) {
                    self.wall_particles.push(WallParticle { x, z, area: spacing * spacing, mirror: m });
                }
            }
        }
    }

    /// Whether mirror `m` is the wall particles'.
    #[inline(always)]
    pub fn is_wall_particle(&self, m: u32) -> bool {
        self.wall_mirror.get(m as usize).copied().unwrap_or(false)
    }

    /// Places polygon `k` at its current shape, moving at `velocity`.
    pub fn move_polygon(&mut self, k: usize, shape: Polygon, velocity: [f64; 2]) {
        let poly = &mut self.polygons[k];
        let v = &shape.vertices;
        let n = v.len();
        for i in 0..n {
            let (a, b) = (v[i], v[(i + 1) % n]);
            let (ex, ez) = (b[0] - a[0], b[1] - a[1]);
            let len = (ex * ex + ez * ez).sqrt();
            let normal = [ez / len, -ex / len];
            let [mw, ms] = poly.edge_mirror[i];
            self.mirrors[mw as usize] =
                Mirror { body: poly.body, ..Mirror::reflection(a, normal, poly.water_no_slip).moving(velocity) };
            self.mirrors[ms as usize] =
                Mirror { body: poly.body, ..Mirror::reflection(a, normal, poly.soil_no_slip).moving(velocity) };
        }
        poly.shape = shape;
    }

    /// Calls `f(mirror index)` for every mirror that makes a ghost of a particle
    /// of the given phase (0 water, 1 soil) at (x, z).
    #[inline]
    fn mirrors_of(&self, x: f64, z: f64, phase: usize, mut f: impl FnMut(u32)) {
        let sx = if self.left != WallKind::Open && x - self.x_min < self.reach {
            Some(0)
        } else if self.right != WallKind::Open && self.x_max - x < self.reach {
            Some(1)
        } else {
            None
        };
        let sz = if self.bottom != WallKind::Open && z - self.z_min < self.reach {
            Some(0)
        } else if self.top != WallKind::Open && self.z_max - z < self.reach {
            Some(1)
        } else {
            None
        };
        if let Some(a) = sx {
            f(self.side[a]);
        }
        if let Some(b) = sz {
            f(self.side[2 + b]);
            if let Some(a) = sx {
                f(self.corner[a][b]);
            }
        }
        for poly in &self.polygons {
            if !(if phase == 0 { poly.water && !poly.wall_particles } else { poly.soil }) {
                continue;
            }
            let s = &poly.shape;
            let r = self.reach;
            if x < s.bbox[0] - r || x > s.bbox[2] + r || z < s.bbox[1] - r || z > s.bbox[3] + r || s.contains(x, z) {
                continue;
            }
            for (i, a, b) in s.closed_edges() {
                let (ex, ez) = (b[0] - a[0], b[1] - a[1]);
                let len2 = ex * ex + ez * ez;
                let t = ((x - a[0]) * ex + (z - a[1]) * ez) / len2;
                if !(0.0..=1.0).contains(&t) {
                    continue; // beyond the segment: a vertex mirror covers it
                }
                let (fx, fz) = (a[0] + t * ex - x, a[1] + t * ez - z);
                if fx * fx + fz * fz >= r * r {
                    continue;
                }
                let m = poly.edge_mirror[i][phase];
                let (gx, gz) = self.mirrors[m as usize].position(x, z);
                // Keep the image only where this edge is the nearest surface: near a
                // convex corner the images of both faces would otherwise overlap in
                // the corner square (double ghost density there pumps a jet along the
                // wall); split by the nearest face, the square is covered once.
                if s.contains(gx, gz) && nearest_edge(s, gx, gz) == Some(i) {
                    f(m);
                }
            }
        }
    }

    fn mirror_water(&self, m: u32, p: &WaterPoint, src: u32, mp: &MirrorParams) -> WaterPoint {
        let mi = &self.mirrors[m as usize];
        let mut g = *p;
        (g.x, g.z) = mi.position(p.x, p.z);
        (g.vx, g.vz) = mi.velocity(p.vx, p.vz);
        g.src = src;
        g.mirror = m;
        [g.m11, g.m12, g.m22] = mi.q.congruence(Sym2 { xx: p.m11, xz: p.m12, zz: p.m22 }).array();
        [g.g11, g.g12, g.g22] = mi.q.congruence(Sym2 { xx: p.g11, xz: p.g12, zz: p.g22 }).array();
        let ring = ring_scale(mp, p.x, g.x);
        g.w *= ring;
        g.m *= ring;
        g.pw *= ring;
        g.ap *= ring;
        self.water_scalars(&mut g, p, mp);
        g.pw *= mi.w_sign;
        g.ap *= mi.w_sign;
        if let Some(bg) = mp.background {
            g.wph = mi.w_sign * g.w * bg.pressure(g.z);
        }
        g
    }

    /// Hydrostatic increment of the mirrored pressure (ghost `g` of `p`).
    #[inline]
    fn water_scalars(&self, g: &mut WaterPoint, p: &WaterPoint, mp: &MirrorParams) {
        if g.z != p.z {
            if let Some(t) = mp.tait {
                let pg = p.p + p.rho_i * mp.gravity * (p.z - g.z);
                let rho_i = t.density(pg);
                g.p = pg;
                g.rho_i = rho_i;
                g.rho = p.n * rho_i;
                g.c = t.sound_speed(rho_i);
                // the ghost stands for the mirrored area: keep the area, adjust the mass
                g.m = g.area * g.w * g.rho;
                g.inv_rho = 1.0 / g.rho;
                g.hyd = rho_i * mp.gravity / (g.c * g.c);
                g.pw = g.w * pg;
                g.ap = if pg < 0.0 { mp.artificial_pressure * g.w * pg.abs() } else { 0.0 };
            }
        }
    }

    fn mirror_soil(&self, m: u32, p: &SoilPoint, src: u32, mp: &MirrorParams) -> SoilPoint {
        let mi = &self.mirrors[m as usize];
        let mut g = *p;
        (g.x, g.z) = mi.position(p.x, p.z);
        (g.vx, g.vz) = mi.velocity(p.vx, p.vz);
        g.src = src;
        g.mirror = m;
        [g.m11, g.m12, g.m22] = mi.q.congruence(Sym2 { xx: p.m11, xz: p.m12, zz: p.m22 }).array();
        [g.txx, g.txz, g.tzz] = mi.p.congruence(Sym2 { xx: p.txx, xz: p.txz, zz: p.tzz }).array();
        let ring = ring_scale(mp, p.x, g.x);
        g.w *= ring;
        g.m *= ring;
        g.txx *= ring;
        g.txz *= ring;
        g.tzz *= ring;
        if g.z != p.z {
            // geostatic increment of σ'zz across the wall (buoyant weight if saturated)
            let rho_w = mp.tait.map(|t| t.density(p.p_bar)).unwrap_or(mp.water_density);
            let gamma = mp.gravity * (p.rho - (1.0 - p.n) * rho_w);
            g.tzz -= gamma * (p.z - g.z) * g.w;
            g.p_bar = p.p_bar + rho_w * mp.gravity * (p.z - g.z);
        }
        g.txx *= mi.w_sign;
        g.tzz *= mi.w_sign;
        g.txz *= mi.w_sign;
        g
    }

    /// The ghosts of the real water points, into `out` (cleared first).
    pub fn water_ghosts(&self, real: &[WaterPoint], out: &mut Vec<WaterPoint>, _ctx: &Ctx, mp: &MirrorParams) {
        out.clear();
        for (i, p) in real.iter().enumerate() {
            self.mirrors_of(p.x, p.z, 0, |m| out.push(self.mirror_water(m, p, i as u32, mp)));
        }
        // after the images; src is the wall particle's own index
        for (k, d) in self.wall_particles.iter().enumerate() {
            out.push(WaterPoint { x: d.x, z: d.z, area: d.area, w: 1.0, n: 1.0, m11: 1.0, m22: 1.0, src: k as u32, mirror: d.mirror, ..Default::default() });
        }
    }

    /// The ghosts of the real soil points, into `out` (cleared first).
    pub fn soil_ghosts(&self, real: &[SoilPoint], out: &mut Vec<SoilPoint>, mp: &MirrorParams) {
        out.clear();
        for (i, p) in real.iter().enumerate() {
            self.mirrors_of(p.x, p.z, 1, |m| out.push(self.mirror_soil(m, p, i as u32, mp)));
        }
    }

    /// Fields of the wall particles among `ghost` from the real water around
    /// them (Adami et al. 2012): p_w = Σ_f (p_f + ρ̃_f g (z_f − z_w)) W / Σ_f W,
    /// the porosity likewise, the density from the Tait equation; at rest with
    /// the (fixed) body. `sums` is scratch.
    pub fn wall_particle_fields(&self, real: &[WaterPoint], ghost: &mut [WaterPoint], ww: &crate::neighbours::Neighbours, kernel: &crate::kernel::Wendland2D, mp: &MirrorParams, sums: &mut Vec<[f64; 3]>) {
        let Some(tait) = mp.tait else { return };
        if self.wall_particles.is_empty() {
            return;
        }
        sums.clear();
        sums.resize(ghost.len(), [0.0; 3]);
        let r2max = kernel.support_sq;
        for (a, pa) in real.iter().enumerate() {
            ww.each(a, real, ghost, [pa.x, pa.z], r2max, |j, is_ghost, pb, _, dz, r2| {
                if is_ghost && self.is_wall_particle(pb.mirror) {
                    let w = kernel.w(r2.sqrt());
                    let s = &mut sums[j];
                    s[0] += w;
                    // dz = z_f − z_w
                    s[1] += w * (pa.p + pa.rho_i * mp.gravity * dz);
                    s[2] += w * pa.n;
                }
            });
        }
        for (g, s) in ghost.iter_mut().zip(sums.iter()) {
            if !self.is_wall_particle(g.mirror) {
                continue;
            }
            // no water within reach: not in any support either
            let (p, n) = if s[0] > 0.0 { (s[1] / s[0], s[2] / s[0]) } else { (0.0, 1.0) };
            let rho_i = tait.density(p);
            let c = tait.sound_speed(rho_i);
            let u = self.mirrors[g.mirror as usize].u;
            (g.vx, g.vz) = (u[0], u[1]);
            (g.p, g.n, g.rho_i, g.rho, g.c, g.w) = (p, n, rho_i, n * rho_i, c, 1.0);
            g.m = g.area * g.rho;
            g.inv_rho = 1.0 / g.rho;
            g.hyd = rho_i * mp.gravity / (c * c);
            g.pw = p;
            g.ap = if p < 0.0 { mp.artificial_pressure * p.abs() } else { 0.0 };
            (g.m11, g.m12, g.m22) = (1.0, 0.0, 1.0);
            (g.gx, g.gz) = (0.0, 0.0);
            (g.g11, g.g12, g.g22) = (0.0, 0.0, 0.0);
            (g.chi, g.wph, g.k_drag, g.s_real) = (0.0, 0.0, 0.0, 0.0);
        }
    }

    /// Restores the positions and areas of the wall particles among `ghost`
    /// (a state restore rebuilds the ghosts from their records).
    pub fn place_wall_particles(&self, ghost: &mut [WaterPoint]) {
        for g in ghost.iter_mut().filter(|g| self.is_wall_particle(g.mirror)) {
            let d = &self.wall_particles[g.src as usize];
            (g.x, g.z, g.area) = (d.x, d.z, d.area);
        }
    }

    /// A water ghost recomputed from its source with its mirror.
    #[inline]
    pub fn refresh_water(&self, g: &WaterPoint, src: &WaterPoint, mp: &MirrorParams) -> WaterPoint {
        self.mirror_water(g.mirror, src, g.src, mp)
    }

    /// A soil ghost recomputed from its source with its mirror.
    #[inline]
    pub fn refresh_soil(&self, g: &SoilPoint, src: &SoilPoint, mp: &MirrorParams) -> SoilPoint {
        self.mirror_soil(g.mirror, src, g.src, mp)
    }

    /// Recomputes a soil ghost's mirrored fields from its source (after the
    /// source's interpolated pore pressure is known).
    pub fn refresh_soil_ghost(&self, g: &mut SoilPoint, src: &SoilPoint, mp: &MirrorParams) {
        let m = g.mirror;
        *g = self.mirror_soil(m, src, g.src, mp);
    }

    /// The domain walls a particle at (x, z) is within `d0` of, as (signed
    /// distance, inward normal): the solid edges (no-slip and free-slip), not
    /// the axis or open edges.
    pub fn solid_edges_within(&self, x: f64, z: f64, d0: f64, mut f: impl FnMut(f64, [f64; 2])) {
        let solid = |k: WallKind| matches!(k, WallKind::NoSlip | WallKind::FreeSlip);
        if solid(self.left) && x - self.x_min < d0 {
            f(x - self.x_min, [1.0, 0.0]);
        }
        if solid(self.right) && self.x_max - x < d0 {
            f(self.x_max - x, [-1.0, 0.0]);
        }
        if solid(self.bottom) && z - self.z_min < d0 {
            f(z - self.z_min, [0.0, 1.0]);
        }
        if solid(self.top) && self.z_max - z < d0 {
            f(self.z_max - z, [0.0, -1.0]);
        }
    }

    /// Reflects particles that crossed a domain wall back into the domain
    /// (position mirrored, normal velocity reversed) and returns how many did.
    /// Particles that passed an open edge by less than `margin_m` are listed in
    /// `leaving`; one farther beyond, or not finite, is returned as Err(index).
    pub fn reflect_crossings(&self, x: &mut [f64], z: &mut [f64], vx: &mut [f64], vz: &mut [f64], margin_m: f64, leaving: &mut Vec<usize>) -> Result<u64, usize> {
        let mut count = 0;
        leaving.clear();
        // in most steps no particle is outside: a parallel test first, the
        // ordered pass only when one is
        let inside = |x: f64, z: f64| x >= self.x_min && x <= self.x_max && z >= self.z_min && z <= self.z_max;
        if (&*x, &*z).into_par_iter().with_min_len(512).all(|(&x, &z)| inside(x, z)) {
            return Ok(0);
        }
        for i in 0..x.len() {
            // through an open edge, by less than `margin_m`: the particle leaves
            // the domain (farther, or not finite: the run is unstable)
            let (xi, zi) = (x[i], z[i]);
            let open_out = (xi < self.x_min && self.left == WallKind::Open && xi > self.x_min - margin_m)
                || (xi > self.x_max && self.right == WallKind::Open && xi < self.x_max + margin_m)
                || (zi < self.z_min && self.bottom == WallKind::Open && zi > self.z_min - margin_m)
                || (zi > self.z_max && self.top == WallKind::Open && zi < self.z_max + margin_m);
            if open_out {
                leaving.push(i);
                continue;
            }
            if x[i] < self.x_min {
                if self.left == WallKind::Open {
                    return Err(i);
                }
                x[i] = 2.0 * self.x_min - x[i];
                vx[i] = -vx[i];
                count += 1;
            } else if x[i] > self.x_max {
                if self.right == WallKind::Open {
                    return Err(i);
                }
                x[i] = 2.0 * self.x_max - x[i];
                vx[i] = -vx[i];
                count += 1;
            }
            if z[i] < self.z_min {
                if self.bottom == WallKind::Open {
                    return Err(i);
                }
                z[i] = 2.0 * self.z_min - z[i];
                vz[i] = -vz[i];
                count += 1;
            } else if z[i] > self.z_max {
                if self.top == WallKind::Open {
                    return Err(i);
                }
                z[i] = 2.0 * self.z_max - z[i];
                vz[i] = -vz[i];
                count += 1;
            }
            // A reflected particle still outside (moved more than the domain) is garbage.
            if !inside(x[i], z[i]) {
                return Err(i);
            }
        }
        Ok(count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflections_and_compositions() {
        let m = Mirror::reflection([1.0, 0.0], [1.0, 0.0], false);
        assert_eq!(m.position(0.8, 0.3), (1.2, 0.3));
        assert_eq!(m.velocity(2.0, 3.0), (-2.0, 3.0));
        let b = Mirror::reflection([0.0, 0.0], [0.0, 1.0], true);
        assert_eq!(b.velocity(2.0, 3.0), (-2.0, -3.0));
        let c = b.after(&m);
        let (x, z) = c.position(0.8, 0.3);
        assert!((x - 1.2).abs() < 1e-15 && (z + 0.3).abs() < 1e-15);
        // a sloped edge: reflect across z = x (normal (1, −1)/√2) swaps coordinates
        let s = 0.5f64.sqrt();
        let d = Mirror::reflection([0.0, 0.0], [s, -s], false);
        let (x, z) = d.position(0.2, 0.7);
        assert!((x - 0.7).abs() < 1e-12 && (z - 0.2).abs() < 1e-12);
        // shear changes sign under an axis reflection, tensors keep their trace
        let t = m.q.congruence(Sym2 { xx: 1.0, xz: 0.5, zz: -2.0 });
        assert_eq!(t, Sym2 { xx: 1.0, xz: -0.5, zz: -2.0 });
    }

    #[test]
    fn polygon_corner_zones() {
        let mut w = Walls::new(-10.0, 10.0, -10.0, 10.0, [WallKind::Open; 4], 0.25);
        w.add_polygon(Polygon::new(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], false), true, false, false, false, 0);
        let count = |x: f64, z: f64| {
            let mut n = 0;
            w.mirrors_of(x, z, 0, |_| n += 1);
            n
        };
        assert_eq!(count(0.5, -0.1), 1); // facing the bottom edge
        assert_eq!(count(-0.1, -0.1), 0); // corner zone: the faces' images cover the corner
        assert_eq!(count(0.5, -0.3), 0); // out of reach
        assert_eq!(count(0.5, 0.5), 0); // inside
        // near the corner facing the bottom edge: image (0.05, 0.1) is nearer the left face
        assert_eq!(count(0.05, -0.1), 0);
        assert_eq!(count(0.15, -0.1), 1);
    }
}
