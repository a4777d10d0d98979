//! The hydrostatic pore pressure on a body's buried faces.
//!
//! Inside the soil the water's pressure term takes the hydrostatic background
//! p̂ = χ p_hyd(z) in difference form (`physics::water_rates`): the water's own
//! p̂ gradient balances its weight and its pairs with a body's mirrored ghosts
//! carry only p − p̂. So the body would miss the pore pressure's hydrostatic
//! part on every face in the soil (a spudcan 3.8 m into the clay: 12.6 MN of
//! uplift) while free water (χ = 0) pushes it in full. This adds it back as the
//! surface integral −∮ χ p_hyd n w ds over the body's closed edges, χ the
//! Shepard mean of the water's mixture fraction at the face (ring weight
//! w = 2π r in r–z, so the force is the ring total).

use super::Polygon;
use crate::physics::points::{Ctx, PointSet, WaterPoint};

/// Quadrature points per particle spacing along each edge.
const POINTS_PER_SPACING: f64 = 4.0;

/// Force of p̂ on the body [N] (N/m in plane strain): `p_hyd(z)` the
/// hydrostatic pressure at height z, `mixture[a]` the χ of water particle a.
pub fn hydrostatic_face_force(
    ctx: &Ctx,
    shape: &Polygon,
    water: &PointSet<WaterPoint>,
    mixture: &[f64],
    p_hyd: impl Fn(f64) -> f64,
) -> [f64; 2] {
    let k = ctx.kernel;
    let mut f = [0.0, 0.0];
    for (_, a, b) in shape.closed_edges() {
        let (ex, ez) = (b[0] - a[0], b[1] - a[1]);
        let len = (ex * ex + ez * ez).sqrt();
        if len == 0.0 {
            continue;
        }
        // outward normal of a counter-clockwise polygon
        let (nx, nz) = (ez / len, -ex / len);
        let m = (len * POINTS_PER_SPACING / ctx.spacing).ceil().max(1.0) as usize;
        let ds = len / m as f64;
        for j in 0..m {
            let t = (j as f64 + 0.5) / m as f64;
            let (x, z) = (a[0] + t * ex, a[1] + t * ez);
            let (mut num, mut den) = (0.0, 0.0);
            ctx.for_neighbours(water, x, z, |a, p, _, _, r2| {
                let w = p.area * k.w(r2.sqrt());
                num += w * mixture[a];
                den += w;
            });
            if den <= 0.0 {
                continue;
            }
            let p = (num / den) * p_hyd(z) * ctx.ring(x) * ds;
            f[0] -= p * nx;
            f[1] -= p * nz;
        }
    }
    f
}
