//! The normalized Dugoff tire model (paper Section 2.1).
//!
//! Standard Dugoff, per wheel:
//!
//! ```text
//! L    = μ F_z (1 − λ) / (2 sqrt(C_x² λ² + C_y² tan² α))
//! f(L) = L (2 − L)   if L < 1,   1 otherwise
//! F_x  = C_x λ/(1 − λ) f(L),   F_y = C_y tan α/(1 − λ) f(L)
//! ```
//!
//! Deviation (read as; docs/method.md#dugoff-formula): the paper prints
//! `F_x = μ F_z C_x λ/(1−λ) f(L)`, which is not a force; the standard Dugoff form above is
//! used. The "normalized" forces
//! are `F_x0 = F_x(μ = 1)` and `F_y0 = F_y(μ = 1)`, so the estimator's measurement model is
//! exactly linear in μ (`F = μ F0`), the paper's eq. 5–6 form (see [`normalized`]).

use super::force::{TireForce, MAX_SLIP_RATIO};

/// Dugoff saturation function f(L).
fn saturation(l: f64) -> f64 {
    if l < 1.0 {
        l * (2.0 - l)
    } else {
        1.0
    }
}

/// Dugoff tire force for friction `mu`, load `fz` [N], slip ratio `lambda`, slip angle
/// `alpha` [rad] and stiffnesses `c_x` [N per unit slip], `c_y` [N/rad].
pub fn dugoff(mu: f64, fz: f64, c_x: f64, c_y: f64, lambda: f64, alpha: f64) -> TireForce {
    let lambda = lambda.clamp(-MAX_SLIP_RATIO, MAX_SLIP_RATIO);
    let fz = fz.max(0.0);
    let tan_a = alpha.tan();
    let one_minus = 1.0 - lambda;
    let demand = (c_x * c_x * lambda * lambda + c_y * c_y * tan_a * tan_a).sqrt();
    // No slip: no force, whatever μ (the L → ∞ limit of the formulas).
    if demand <= f64::MIN_POSITIVE {
        return TireForce::default();
    }
    let l = mu * fz * one_minus / (2.0 * demand);
    let f = saturation(l);
    TireForce {
        fx: c_x * lambda / one_minus * f,
        fy: c_y * tan_a / one_minus * f,
    }
}

/// The normalized forces F_x0, F_y0 of the paper: Dugoff evaluated at μ = 1.
///
/// F0 is evaluated at μ = 1, not at μ̂ (docs/method.md#normalized-forces). With F0 at μ̂,
/// ∂F/∂μ is exactly zero in the linear range (L ≥ 1) and the filter learns nothing; with
/// F0 at μ = 1 the model is `F = μ F0`, whose stiffness scales with μ. A physical tire's
/// stiffness does not, so the excitation gate (`aukf::aukf_excitation`) refuses to move
/// μ while the tires are far from saturation.
pub fn normalized(fz: f64, c_x: f64, c_y: f64, lambda: f64, alpha: f64) -> TireForce {
    dugoff(1.0, fz, c_x, c_y, lambda, alpha)
}

#[cfg(test)]
mod tests {
    use super::*;

    const FZ: f64 = 4000.0;
    const CX: f64 = 10_803_737.0;
    const CY: f64 = 105_344.0;

    #[test]
    fn linear_region_is_the_cornering_stiffness() {
        // At 0.1° slip L ≫ 1, so f(L) = 1 and F_y = C_y tan α exactly (to rounding).
        let a = 0.1_f64.to_radians();
        let f = dugoff(0.8, FZ, CX, CY, 0.0, a);
        assert!((f.fy - CY * a.tan()).abs() < 1e-9 * f.fy.abs());
        assert_eq!(f.fx, 0.0);
        // Longitudinal linear region: F_x = C_x λ/(1−λ) at λ = 1e-5.
        let f = dugoff(0.8, FZ, CX, CY, 1e-5, 0.0);
        assert!((f.fx - CX * 1e-5 / (1.0 - 1e-5)).abs() < 1e-9 * f.fx.abs());
    }

    #[test]
    fn saturation_limit_is_mu_fz() {
        // At 80° slip L → 0 and |F| → μ F_z (1−λ)·... = μ F_z (pure slip, λ = 0):
        // F_y = C_y tan α · 2L(1 − L/2) → μ F_z (1 − L/2). Within 0.5 % at L ≈ 0.003.
        for &mu in &[0.2, 0.5, 1.0] {
            let f = dugoff(mu, FZ, CX, CY, 0.0, 80_f64.to_radians());
            assert!((f.fy - mu * FZ).abs() < 5e-3 * mu * FZ, "mu {mu}: {}", f.fy);
        }
    }

    #[test]
    fn mu_scaling_in_saturation_and_normalized_form() {
        // Deep in saturation F is proportional to μ (to O(L)); the normalized form is
        // exactly F(μ=1) by construction.
        let a = 30_f64.to_radians();
        let f1 = dugoff(1.0, FZ, CX, CY, 0.01, a);
        let f05 = dugoff(0.5, FZ, CX, CY, 0.01, a);
        assert!((f05.fy / f1.fy - 0.5).abs() < 0.02, "{}", f05.fy / f1.fy);
        assert_eq!(normalized(FZ, CX, CY, 0.01, a), f1);
    }

    #[test]
    fn odd_in_slip_angle_and_slip_ratio_sign() {
        for &a in &[0.001, 0.02, 0.1, 0.5] {
            let p = dugoff(0.7, FZ, CX, CY, 0.02, a);
            let n = dugoff(0.7, FZ, CX, CY, 0.02, -a);
            assert_eq!(p.fy, -n.fy);
            assert_eq!(p.fx, n.fx);
        }
        let drive = dugoff(0.7, FZ, CX, CY, 0.01, 0.0);
        let brake = dugoff(0.7, FZ, CX, CY, -0.01, 0.0);
        assert!(drive.fx > 0.0 && brake.fx < 0.0);
    }

    #[test]
    fn degenerate_inputs_give_finite_zero_force() {
        assert_eq!(dugoff(0.8, FZ, CX, CY, 0.0, 0.0), TireForce::default());
        let f = dugoff(0.8, -10.0, CX, CY, 1.0, 0.1);
        assert!(f.fx.is_finite() && f.fy.is_finite());
        assert_eq!(f.fy, 0.0, "no load, no force");
    }
}
