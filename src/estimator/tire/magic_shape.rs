//! The Magic Formula's normalized shape g(u) = sin(C atan(u − E(u − atan u))) at fixed C and
//! E, as a cubic Hermite table over s = |u|/(1 + |u|) ∈ [0, 1] (g is odd in u): one division
//! and a cubic per evaluation instead of two atan and a sin, which keeps the AUKF's 16 shape
//! evaluations per sample within the Dugoff step's budget (docs/method.md#magic-formula-speed).
//! Knot values and slopes are exact; the interpolation error is below 5·10⁻¹¹ of the peak
//! (tested against the formula).

use std::f64::consts::FRAC_PI_2;
use std::sync::Arc;

/// Intervals on s ∈ [0, 1]: 1024 keep the cubic's error (h⁴/384·|g⁗|) below 5·10⁻¹¹.
const INTERVALS: usize = 1024;
/// Largest curvature E tabulated (passenger-car files lie in about [−2, 0.5]).
const MAX_CURVATURE: f64 = 0.5;

#[derive(Clone, Debug, PartialEq)]
pub struct ShapeTable {
    /// (g, h·dg/ds) at s = i·h, i = 0..=INTERVALS; shared between clones.
    knots: Arc<[[f64; 2]]>,
}

impl ShapeTable {
    /// The table of shape factor `c` and curvature `e`; `None` for e > 0.5, where the curve
    /// sharpens towards its E = 1 plateau and 1024 knots no longer hold 5·10⁻¹¹ (1.4·10⁻⁹ at
    /// E = 0.9): the caller evaluates the formula there.
    pub fn new(c: f64, e: f64) -> Option<ShapeTable> {
        if !(e <= MAX_CURVATURE && c.is_finite() && e.is_finite()) {
            return None;
        }
        let h = 1.0 / INTERVALS as f64;
        let knots = (0..=INTERVALS)
            .map(|i| {
                let (g, slope) = exact(c, e, i as f64 * h);
                [g, slope * h]
            })
            .collect();
        Some(ShapeTable { knots })
    }

    /// g(u).
    #[inline]
    pub fn eval(&self, u: f64) -> f64 {
        let a = u.abs();
        let s = if a >= 1.0e300 { 1.0 } else { a / (1.0 + a) };
        let x = s * INTERVALS as f64;
        // A NaN u casts to 0 and yields NaN; every index stays inside the table.
        let i = (x as usize).min(INTERVALS - 1);
        let t = x - i as f64;
        let ([p0, m0], [p1, m1]) = (self.knots[i], self.knots[i + 1]);
        let (t2, t3) = (t * t, t * t * t);
        let v = (2.0 * t3 - 3.0 * t2 + 1.0) * p0
            + (t3 - 2.0 * t2 + t) * m0
            + (3.0 * t2 - 2.0 * t3) * p1
            + (t3 - t2) * m1;
        v.copysign(u)
    }
}

/// g and dg/ds at s ∈ [0, 1], with u = s/(1 − s): dg/ds = C cos(Cθ) y'/(1 + y²) (1 + u)²,
/// y = u − E(u − atan u), θ = atan y; at s = 1 the limits sin(Cπ/2), C cos(Cπ/2)/(1 − E).
fn exact(c: f64, e: f64, s: f64) -> (f64, f64) {
    if s >= 1.0 {
        return ((c * FRAC_PI_2).sin(), c * (c * FRAC_PI_2).cos() / (1.0 - e));
    }
    let u = s / (1.0 - s);
    let y = u - e * (u - u.atan());
    let theta = y.atan();
    let dy = 1.0 - e + e / (1.0 + u * u);
    let dg_du = c * (c * theta).cos() * dy / (1.0 + y * y);
    ((c * theta).sin(), dg_du * (1.0 + u) * (1.0 + u))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn formula(c: f64, e: f64, u: f64) -> f64 {
        (c * (u - e * (u - u.atan())).atan()).sin()
    }

    #[test]
    fn table_matches_the_formula_everywhere() {
        // Shapes of passenger-car files and the extremes the reader accepts (C in [0.1, 2],
        // E up to just below 1, strongly negative E).
        for (c, e) in [
            (1.4, -0.3),
            (1.3, -0.8),
            (1.6, 0.2),
            (1.05, 0.5),
            (2.0, -5.0),
            (0.1, 0.0),
        ] {
            let t = ShapeTable::new(c, e).unwrap();
            let mut worst = 0.0_f64;
            for i in 0..200_000 {
                let u = 10f64.powf(-8.0 + i as f64 * 6e-5); // 1e-8 .. 1e4
                for u in [u, -u] {
                    worst = worst.max((t.eval(u) - formula(c, e, u)).abs());
                }
            }
            // Measured: 2.3e-11 at C 2, E −5; about 1e-12 for passenger-car shapes.
            assert!(worst < 5e-11, "C {c}, E {e}: {worst}");
            assert_eq!(t.eval(0.0), 0.0);
            assert!((t.eval(f64::INFINITY) - (c * FRAC_PI_2).sin()).abs() < 1e-15);
            assert!(t.eval(f64::NAN).is_nan());
        }
        assert!(ShapeTable::new(1.3, 0.6).is_none());
    }
}
