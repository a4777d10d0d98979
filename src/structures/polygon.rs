//! Closed polygons: signed distance and outward normal for the contact search.

use serde::{Deserialize, Serialize};

/// Signed area (positive for counter-clockwise vertices) [m²].
pub fn polygon_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    let mut a = 0.0;
    for i in 0..n {
        let (q, r) = (p[i], p[(i + 1) % n]);
        a += q[0] * r[1] - r[0] * q[1];
    }
    0.5 * a
}

/// A closed polygon with counter-clockwise vertices. Edges flagged `open` (the
/// part of an axisymmetric profile lying on the axis) take part in the inside
/// test but never act as contact surfaces.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Polygon {
    pub vertices: Vec<[f64; 2]>,
    pub open_edge: Vec<bool>,
    /// [x_min, z_min, x_max, z_max] of the vertices [m].
    pub bbox: [f64; 4],
}

impl Polygon {
    /// Builds a polygon from vertices in either orientation; edges with both
    /// ends on x = 0 are open when `axis_edges_open`.
    pub fn new(points: &[[f64; 2]], axis_edges_open: bool) -> Self {
        let mut v = points.to_vec();
        if polygon_area(&v) < 0.0 {
            v.reverse();
        }
        let n = v.len();
        let open_edge = (0..n)
            .map(|i| axis_edges_open && v[i][0].abs() < 1e-12 && v[(i + 1) % n][0].abs() < 1e-12)
            .collect();
        let mut bbox = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
        for p in &v {
            bbox[0] = bbox[0].min(p[0]);
            bbox[1] = bbox[1].min(p[1]);
            bbox[2] = bbox[2].max(p[0]);
            bbox[3] = bbox[3].max(p[1]);
        }
        Self { vertices: v, open_edge, bbox }
    }

    /// Whether (x, z) lies inside (crossing-number test).
    pub fn contains(&self, x: f64, z: f64) -> bool {
        let v = &self.vertices;
        let n = v.len();
        let mut inside = false;
        let mut j = n - 1;
        for i in 0..n {
            let (a, b) = (v[i], v[j]);
            if (a[1] > z) != (b[1] > z) && x < (b[0] - a[0]) * (z - a[1]) / (b[1] - a[1]) + a[0] {
                inside = !inside;
            }
            j = i;
        }
        inside
    }

    /// The closed edges as (index, start, end), counter-clockwise; open (axis)
    /// edges left out.
    pub fn closed_edges(&self) -> impl Iterator<Item = (usize, [f64; 2], [f64; 2])> + '_ {
        let v = &self.vertices;
        let n = v.len();
        (0..n).filter(|&i| !self.open_edge[i]).map(move |i| (i, v[i], v[(i + 1) % n]))
    }

    /// Signed distance from (x, z) to the nearest closed edge (positive outside)
    /// and the outward unit normal there. None if every edge is open.
    pub fn signed_distance(&self, x: f64, z: f64) -> Option<(f64, [f64; 2])> {
        let mut best = f64::INFINITY;
        let mut best_normal = [0.0, 0.0];
        let mut best_foot = [0.0, 0.0];
        for (_, a, b) in self.closed_edges() {
            let (ex, ez) = (b[0] - a[0], b[1] - a[1]);
            let len2 = ex * ex + ez * ez;
            if len2 == 0.0 {
                continue;
            }
            let t = (((x - a[0]) * ex + (z - a[1]) * ez) / len2).clamp(0.0, 1.0);
            let (fx, fz) = (a[0] + t * ex, a[1] + t * ez);
            let d2 = (x - fx) * (x - fx) + (z - fz) * (z - fz);
            if d2 < best {
                best = d2;
                let len = len2.sqrt();
                // outward normal of a counter-clockwise edge
                best_normal = [ez / len, -ex / len];
                best_foot = [fx, fz];
            }
        }
        if !best.is_finite() {
            return None;
        }
        let d = best.sqrt();
        let inside = self.contains(x, z);
        // Near a vertex the direction to the foot is the better normal.
        let (dx, dz) = (x - best_foot[0], z - best_foot[1]);
        let normal = if d > 1e-9 * (1.0 + x.abs() + z.abs()) {
            let s = if inside { -1.0 } else { 1.0 };
            let nrm = [s * dx / d, s * dz / d];
            // keep the edge normal when the foot is interior to the edge (same direction anyway)
            if nrm[0] * best_normal[0] + nrm[1] * best_normal[1] > 0.0 { nrm } else { best_normal }
        } else {
            best_normal
        };
        Some((if inside { -d } else { d }, normal))
    }

    /// The polygon translated by (dx, dz).
    pub fn translated(&self, dx: f64, dz: f64) -> Polygon {
        let mut p = self.clone();
        for v in &mut p.vertices {
            v[0] += dx;
            v[1] += dz;
        }
        p.bbox = [p.bbox[0] + dx, p.bbox[1] + dz, p.bbox[2] + dx, p.bbox[3] + dz];
        p
    }
}

/// Half profile (r ≥ 0) of a spudcan (method.md §7): conical underside of
/// height Lb from the tip on the axis to the widest radius D/2, cylindrical
/// widest section of height Lm, upper cone of height Lt up to the leg, and a
/// length of leg. Vertices counter-clockwise, starting at the tip.
pub fn spudcan_profile(d: f64, lb: f64, lm: f64, lt: f64, leg_r: f64, leg_len: f64, tip_z: f64) -> Vec<[f64; 2]> {
    let r = 0.5 * d;
    let z1 = tip_z + lb;
    let z2 = z1 + lm;
    let z3 = z2 + lt;
    let z4 = z3 + leg_len;
    let mut v = vec![[0.0, tip_z], [r, z1]];
    if lm > 0.0 {
        v.push([r, z2]);
    }
    if leg_len > 0.0 {
        v.push([leg_r, z3]);
        v.push([leg_r, z4]);
        v.push([0.0, z4]);
    } else {
        v.push([leg_r, z3]);
        v.push([0.0, z3]);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_distance_and_normals() {
        let sq = Polygon::new(&[[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]], false); // clockwise input
        assert!(polygon_area(&sq.vertices) > 0.0);
        let (d, n) = sq.signed_distance(0.5, 1.2).unwrap();
        assert!((d - 0.2).abs() < 1e-12 && (n[1] - 1.0).abs() < 1e-12);
        let (d, n) = sq.signed_distance(0.9, 0.5).unwrap();
        assert!((d + 0.1).abs() < 1e-12 && (n[0] - 1.0).abs() < 1e-12);
        let (d, n) = sq.signed_distance(1.3, -0.4).unwrap();
        assert!((d - 0.5).abs() < 1e-12 && (n[0] - 0.6).abs() < 1e-12 && (n[1] + 0.8).abs() < 1e-12);
    }

    #[test]
    fn spudcan_axis_edge_is_open() {
        let v = spudcan_profile(6.0, 0.54, 0.15, 0.858, 0.5, 2.0, 1.0);
        let p = Polygon::new(&v, true);
        assert_eq!(p.open_edge.iter().filter(|&&o| o).count(), 1);
        // a point inside near the axis is pushed out through the underside, not the axis
        let (d, n) = p.signed_distance(0.05, 1.05).unwrap();
        assert!(d < 0.0 && n[1] < 0.0, "{d} {n:?}");
        assert!(p.contains(2.0, 1.6));
        assert!(!p.contains(2.9, 1.2));
    }
}
