//! Wendland C2 kernel in two dimensions (method.md §2, Eq. 22).
//!
//! W(q, h) = αd (1 − q/2)⁴ (2q + 1) for 0 ≤ q ≤ 2, αd = 7 / (4π h²), q = r / h.
//! The support radius is 2h. The same 2-D kernel serves plane strain and the
//! planar (r–z) form of the axisymmetric equations.

use std::f64::consts::PI;

/// Precomputed constants of the Wendland C2 kernel for one smoothing length.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Wendland2D {
    /// Smoothing length h [m].
    pub h: f64,
    /// 1 / h [1/m].
    inv_h: f64,
    /// Normalisation αd = 7 / (4π h²) [1/m²].
    alpha: f64,
    /// Support radius squared (2h)² [m²].
    pub support_sq: f64,
    /// −5 αd / h² [1/m⁴]: the constant of `grad_factor`, evaluated once in the
    /// same operation order (bitwise the same product, three multiplications
    /// fewer per pair).
    grad_c: f64,
}

impl Wendland2D {
    pub fn new(h: f64) -> Self {
        assert!(h > 0.0 && h.is_finite(), "smoothing length must be positive");
        let (inv_h, alpha) = (1.0 / h, 7.0 / (4.0 * PI * h * h));
        Self { h, inv_h, alpha, support_sq: 4.0 * h * h, grad_c: -5.0 * alpha * inv_h * inv_h }
    }

    /// Support radius 2h [m].
    #[inline]
    pub fn support(&self) -> f64 {
        2.0 * self.h
    }

    /// Kernel value W(r) [1/m²].
    #[inline(always)]
    pub fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        let t2 = t * t;
        self.alpha * t2 * t2 * (2.0 * q + 1.0)
    }

    /// (1/r) dW/dr [1/m⁴], so that ∇_i W_ij = x_ij · grad_factor(r_ij).
    /// Finite at r = 0 (the Wendland C2 derivative vanishes linearly).
    #[inline(always)]
    pub fn grad_factor(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        // dW/dr = αd/h · (−5q)(1 − q/2)³, and q/r = 1/h.
        self.grad_c * t * t * t
    }

    /// Both W(r) and (1/r) dW/dr in one evaluation.
    #[inline(always)]
    pub fn w_and_grad(&self, r: f64) -> (f64, f64) {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return (0.0, 0.0);
        }
        let t = 1.0 - 0.5 * q;
        let t2 = t * t;
        // same operation order as `w` and `grad_factor`, so the values agree bitwise
        (self.alpha * t2 * t2 * (2.0 * q + 1.0), self.grad_c * t * t * t)
    }

    /// Σ Δd² W over the square lattice of spacing `dd` around a site (itself
    /// included): the Shepard coverage C0 of a full support (1.018 at h = 1.2 Δd).
    pub fn lattice_coverage(&self, dd: f64) -> f64 {
        self.lattice_sum(dd, |r| dd * dd * self.w(r))
    }

    /// m0 = −½ Σ Δd² r² (1/r) dW/dr over the square lattice: the plain kernel
    /// divergence Σ A_b (v_a − v_b)·∇W of a linear velocity field is −m0 ∇·v
    /// there (0.964 at h = 1.2 Δd; → 1 as h/Δd grows).
    pub fn lattice_divergence(&self, dd: f64) -> f64 {
        self.lattice_sum(dd, |r| -0.5 * dd * dd * self.grad_factor(r) * r * r)
    }

    pub fn lattice_sum(&self, dd: f64, f: impl Fn(f64) -> f64) -> f64 {
        let n = (self.support() / dd).ceil() as i32;
        let mut s = 0.0;
        for i in -n..=n {
            for j in -n..=n {
                s += f(dd * ((i * i + j * j) as f64).sqrt());
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ W dA = 1, by a fine polar quadrature (exact to quadrature error).
    #[test]
    fn kernel_integrates_to_one() {
        for &h in &[0.012, 0.5, 3.0] {
            let k = Wendland2D::new(h);
            let n = 20_000;
            let dr = 2.0 * h / n as f64;
            let integral: f64 = (0..n)
                .map(|i| {
                    let r = (i as f64 + 0.5) * dr;
                    2.0 * PI * r * k.w(r) * dr
                })
                .sum();
            assert!((integral - 1.0).abs() < 1e-8, "h = {h}: ∫W = {integral}");
        }
    }

    /// On a lattice of spacing Δd with h = 1.2Δd the discrete sum Σ Δd² W is
    /// 1.018 (the Wendland kernel's known lattice overshoot at this h/Δd) and the
    /// discrete gradient sum vanishes by symmetry.
    #[test]
    fn lattice_sums() {
        let dd = 0.1;
        let k = Wendland2D::new(1.2 * dd);
        let (mut s, mut gx, mut gz) = (0.0, 0.0, 0.0);
        for i in -5..=5 {
            for j in -5..=5 {
                let (x, z) = (i as f64 * dd, j as f64 * dd);
                let r = (x * x + z * z).sqrt();
                s += dd * dd * k.w(r);
                // gradient at the origin from a neighbour at (x, z): x_0j = −(x, z)
                gx += dd * dd * (-x) * k.grad_factor(r);
                gz += dd * dd * (-z) * k.grad_factor(r);
            }
        }
        assert!((s - 1.018).abs() < 0.001, "lattice Shepard sum {s}");
        assert!((k.lattice_coverage(dd) - s).abs() < 1e-12);
        assert!(gx.abs() < 1e-12 && gz.abs() < 1e-12);
    }

    /// The lattice divergence moment m0 = −½ Σ Δd² r² (1/r) dW/dr is the
    /// plain-gradient divergence of v = (x, z) (∇·v = 2) divided by −2, checked
    /// against that sum; 0.9638 at h = 1.2 Δd, within 0.5 % of 1 from h = 1.5 Δd.
    #[test]
    fn lattice_divergence_moment() {
        let dd = 0.1;
        for (ratio, m0) in [(1.2, 0.96385), (1.5, 0.99740), (1.8, 0.99535)] {
            let k = Wendland2D::new(ratio * dd);
            let mut div = 0.0;
            for i in -6i32..=6 {
                for j in -6i32..=6 {
                    let (x, z) = (i as f64 * dd, j as f64 * dd);
                    let r = (x * x + z * z).sqrt();
                    // v_a − v_b = −(x, z) for the site at the origin, ∇_a W = −(x, z) f
                    div += dd * dd * ((-x) * (-x) + (-z) * (-z)) * k.grad_factor(r);
                }
            }
            let m = k.lattice_divergence(dd);
            assert!((m - (-0.5 * div)).abs() < 1e-12, "h/Δd = {ratio}: {m} against {}", -0.5 * div);
            assert!((m - m0).abs() < 1e-5, "h/Δd = {ratio}: m0 = {m}");
        }
    }

    /// ∇_i W_ij = −∇_j W_ji exactly (bitwise), and W and its derivative vanish at the support edge.
    #[test]
    fn gradient_antisymmetry_and_compact_support() {
        let k = Wendland2D::new(0.06);
        let pts: [(f64, f64); 4] = [(0.013, -0.041), (0.0, 0.07), (-0.09, 0.03), (0.1, 0.019)];
        for &(x, z) in &pts {
            let r = (x * x + z * z).sqrt();
            let g = k.grad_factor(r);
            let (gi, gj) = ((x * g, z * g), ((-x) * g, (-z) * g));
            assert_eq!(gi.0, -gj.0);
            assert_eq!(gi.1, -gj.1);
        }
        assert_eq!(k.w(0.12), 0.0);
        assert_eq!(k.grad_factor(0.12), 0.0);
        assert!(k.w(0.12 - 1e-9) < 1e-20);
        // derivative check by central differences
        for &r in &[0.01, 0.05, 0.1] {
            let e = 1e-7;
            let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
            assert!((fd - r * k.grad_factor(r)).abs() < 1e-6 * fd.abs().max(1.0));
            let (w, g) = k.w_and_grad(r);
            assert_eq!(w, k.w(r));
            assert_eq!(g, k.grad_factor(r));
        }
    }

    /// ϑ = W(0)/W(Δd) ≈ 3.24 for h = 1.2Δd (method.md §2, Eq. 49).
    #[test]
    fn artificial_pressure_exponent() {
        let dd = 1.0;
        let k = Wendland2D::new(1.2 * dd);
        let theta = k.w(0.0) / k.w(dd);
        assert!((theta - 3.24).abs() < 0.01, "{theta}");
    }
}
