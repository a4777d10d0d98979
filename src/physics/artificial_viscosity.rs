//! Monaghan artificial viscosity (method.md §2, Eqs. 35–37):
//! Π_ij = (−αΠ c̄ Φ + βΠ Φ²) / ρ̄ when v_ij · x_ij < 0, else 0,
//! Φ = h v_ij · x_ij / (|x_ij|² + 0.01 h²).

/// Π_ij [m⁵/(kg s²)·…] in the units of p/ρ², so it adds to σ/ρ² terms.
/// Branch-free, as [`monaghan_inv`]: on recession Φ = 0 and Π = +0 exactly,
/// the value the early return gave.
#[inline(always)]
pub fn monaghan(alpha: f64, beta: f64, h: f64, c_mean: f64, rho_mean: f64, vdotx: f64, r2: f64) -> f64 {
    let approach = if vdotx >= 0.0 { 0.0 } else { vdotx };
    let phi = h * approach / (r2 + 0.01 * h * h);
    (-alpha * c_mean * phi + beta * phi * phi) / rho_mean
}

/// The same with 1/(|x_ij|² + 0.01 h²) given (shared with other pair terms)
/// and 1/ρ̄ taken as the mean of 1/ρ (symmetric, no division per pair).
/// Branch-free (Φ = 0 on recession gives Π = 0 exactly): the sign of v·x is
/// random from pair to pair, and a mispredicted branch in the pair loop costs
/// more than the few multiplications.
#[inline(always)]
pub fn monaghan_inv(alpha: f64, beta: f64, h: f64, c_mean: f64, inv_rho_mean: f64, vdotx: f64, inv_r2e: f64) -> f64 {
    let approach = if vdotx >= 0.0 { 0.0 } else { vdotx };
    let phi = h * approach * inv_r2e;
    (-alpha * c_mean * phi + beta * phi * phi) * inv_rho_mean
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn only_on_approach_and_symmetric() {
        assert_eq!(monaghan(0.1, 1.0, 0.1, 100.0, 1000.0, 0.5, 0.01), 0.0);
        let p = monaghan(0.1, 1.0, 0.1, 100.0, 1000.0, -0.5, 0.01);
        assert!(p > 0.0);
        // Π_ij = Π_ji: v_ji·x_ji = v_ij·x_ij.
        assert_eq!(p, monaghan(0.1, 1.0, 0.1, 100.0, 1000.0, (-1.0f64) * -0.5 * -1.0, 0.01));
    }
}
