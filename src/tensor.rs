//! Small tensors of the x–z (r–z) plane, used everywhere outside the packed
//! per-particle records (which keep plain fields for the neighbour loops):
//! [`Mat2`], a general 2×2 matrix (mirror maps), [`Sym2`], a symmetric one
//! (moment matrices, gradient corrections), and [`Sym3`], a symmetric tensor
//! of plane strain or axisymmetry: [`Sym2`]'s components plus the
//! out-of-plane (hoop) one (stress and strain rate of the soil).

use serde::{Deserialize, Serialize};

/// A 2×2 matrix, row major: [a11, a12, a21, a22].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mat2(pub [f64; 4]);

impl Mat2 {
    pub const IDENTITY: Mat2 = Mat2([1.0, 0.0, 0.0, 1.0]);
    /// −I: the point reflection (and the no-slip velocity map).
    pub const MINUS_IDENTITY: Mat2 = Mat2([-1.0, 0.0, 0.0, -1.0]);

    /// The product self · b.
    #[inline(always)]
    pub fn mul(&self, b: &Mat2) -> Mat2 {
        let (a, b) = (&self.0, &b.0);
        Mat2([a[0] * b[0] + a[1] * b[2], a[0] * b[1] + a[1] * b[3], a[2] * b[0] + a[3] * b[2], a[2] * b[1] + a[3] * b[3]])
    }

    /// The vector self · (x, z).
    #[inline(always)]
    pub fn apply(&self, x: f64, z: f64) -> (f64, f64) {
        let a = &self.0;
        (a[0] * x + a[1] * z, a[2] * x + a[3] * z)
    }

    /// P S Pᵀ of a symmetric S (P = self).
    #[inline(always)]
    pub fn congruence(&self, s: Sym2) -> Sym2 {
        let [a, b, c, d] = self.0;
        // P S = [[a s11 + b s12, a s12 + b s22], [c s11 + d s12, c s12 + d s22]]
        let (m11, m12, m21, m22) = (a * s.xx + b * s.xz, a * s.xz + b * s.zz, c * s.xx + d * s.xz, c * s.xz + d * s.zz);
        Sym2 { xx: m11 * a + m12 * b, xz: m11 * c + m12 * d, zz: m21 * c + m22 * d }
    }
}

/// A symmetric 2×2 tensor [[xx, xz], [xz, zz]]. The particle arrays store it
/// as `[f64; 3]` in the order [xx, xz, zz] ([`Sym2::from`], [`Sym2::array`]).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Sym2 {
    pub xx: f64,
    pub xz: f64,
    pub zz: f64,
}

impl Sym2 {
    pub const IDENTITY: Sym2 = Sym2 { xx: 1.0, xz: 0.0, zz: 1.0 };

    /// The eigenvalues as mean ± deviation: (½ tr, √(¼ (xx − zz)² + xz²)).
    #[inline(always)]
    pub fn mean_and_deviation(&self) -> (f64, f64) {
        let mean = 0.5 * (self.xx + self.zz);
        let dev = (0.25 * (self.xx - self.zz) * (self.xx - self.zz) + self.xz * self.xz).sqrt();
        (mean, dev)
    }

    pub fn det(&self) -> f64 {
        self.xx * self.zz - self.xz * self.xz
    }

    /// The inverse (the caller makes sure it exists).
    #[inline(always)]
    pub fn inverse(&self) -> Sym2 {
        let det = self.det();
        Sym2 { xx: self.zz / det, xz: -self.xz / det, zz: self.xx / det }
    }

    /// [xx, xz, zz], the particle arrays' layout.
    #[inline(always)]
    pub fn array(self) -> [f64; 3] {
        [self.xx, self.xz, self.zz]
    }
}

/// A symmetric 3×3 tensor with xy = yz = 0 (plane strain, axisymmetry): the
/// in-plane xx, zz, xz and the out-of-plane (hoop) hh. Stress is tension positive.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Sym3 {
    pub xx: f64,
    pub zz: f64,
    pub xz: f64,
    pub hh: f64,
}

impl Sym3 {
    /// The trace xx + zz + hh.
    #[inline(always)]
    pub fn trace(&self) -> f64 {
        self.xx + self.zz + self.hh
    }

    /// [xx, zz, xz, hh].
    #[inline(always)]
    pub fn array(self) -> [f64; 4] {
        [self.xx, self.zz, self.xz, self.hh]
    }
}

impl From<[f64; 4]> for Sym3 {
    /// From [xx, zz, xz, hh].
    #[inline(always)]
    fn from([xx, zz, xz, hh]: [f64; 4]) -> Sym3 {
        Sym3 { xx, zz, xz, hh }
    }
}

impl From<[f64; 3]> for Sym2 {
    /// From the particle arrays' layout [xx, xz, zz].
    #[inline(always)]
    fn from([xx, xz, zz]: [f64; 3]) -> Sym2 {
        Sym2 { xx, xz, zz }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_and_congruence() {
        let p = Mat2([0.0, 1.0, 1.0, 0.0]); // swaps x and z
        assert_eq!(p.mul(&p), Mat2::IDENTITY);
        assert_eq!(p.apply(2.0, 3.0), (3.0, 2.0));
        let s = Sym2 { xx: 1.0, xz: 0.5, zz: -2.0 };
        assert_eq!(p.congruence(s), Sym2 { xx: -2.0, xz: 0.5, zz: 1.0 });
        assert_eq!(Mat2::MINUS_IDENTITY.congruence(s), s);
    }

    #[test]
    fn eigenvalues_and_inverse() {
        // [[2, 1], [1, 2]]: eigenvalues 3 and 1
        let s = Sym2 { xx: 2.0, xz: 1.0, zz: 2.0 };
        assert_eq!(s.mean_and_deviation(), (2.0, 1.0));
        let i = s.inverse();
        let product = [i.xx * s.xx + i.xz * s.xz, i.xx * s.xz + i.xz * s.zz, i.xz * s.xz + i.zz * s.zz];
        for (got, want) in product.into_iter().zip([1.0, 0.0, 1.0]) {
            assert!((got - want).abs() < 1e-15, "{product:?}");
        }
        assert_eq!(Sym2::from(s.array()), s);
    }
}
