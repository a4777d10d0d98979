//! The hydrostatic pore pressure on a body's buried faces.
//!
//! Drained and undrained soil hold no water particles: the still water's
//! pressure then acts on every face below its level, in the soil or not.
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

/// Force of the still water's pressure on the body's faces [N] (N/m in plane
/// strain): `p_hyd(z)` the hydrostatic pressure at height z, `buried(x, z)`
/// the share of it a face point takes (None: none; in [0, 1]).
pub fn hydrostatic_face_force(
    ctx: &Ctx,
    shape: &Polygon,
    p_hyd: impl Fn(f64) -> f64,
    buried: impl Fn(f64, f64) -> Option<f64>,
) -> [f64; 2] {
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
            let Some(share) = buried(x, z) else { continue };
            let p = share * p_hyd(z) * ctx.ring(x) * ds;
            f[0] -= p * nx;
            f[1] -= p * nz;
        }
    }
    f
}

/// The coupled model's share at a face point: the Shepard mean of the water's
/// mixture fraction χ (None where no water is within reach).
pub fn mixture_share<'a>(ctx: &'a Ctx, water: &'a PointSet<WaterPoint>, mixture: &'a [f64]) -> impl Fn(f64, f64) -> Option<f64> + 'a {
    move |x, z| {
        let k = ctx.kernel;
        let (mut num, mut den) = (0.0, 0.0);
        ctx.for_neighbours(water, x, z, |a, p, _, _, r2| {
            let w = p.area * k.w(r2.sqrt());
            num += w * mixture[a];
            den += w;
        });
        (den > 0.0).then(|| num / den)
    }
}
