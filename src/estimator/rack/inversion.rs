//! A rack-force table's inversion at one query: the monotone piecewise cubic (PCHIP,
//! Fritsch–Carlson) through the curves that have data, inverted exactly, and the outermost
//! bracket's secant beyond them (docs/method.md#table-continuous-mu).

/// The μ span over which the force must change by `rackForceResolution` for μ to be
/// identifiable: the curve spacing the limit was set for. A bracket's gap is scaled to it, so
/// a finer grid does not make the μ between its curves unidentifiable
/// (docs/method.md#table-identifiability).
const RESOLUTION_MU_SPAN: f64 = 0.2;

/// Result of inverting an observed rack force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TableInversion {
    /// Continuous μ and its sensitivity dμ/dF [1/N] (the local curve spacing).
    Identified {
        mu: f64,
        dmu_dforce: f64,
    },
    NotIdentifiable,
}

/// μ for `force` on the curves `f` (at μ values `mu`, every one with data, n ≥ 2): PCHIP
/// inside, the outermost bracket's secant beyond.
pub(super) fn invert_run(mu: &[f64], f: &[f64], force: f64, resolution: f64) -> TableInversion {
    let n = mu.len();
    // Bracket j with f[j] <= force <= f[j+1]; the outermost brackets extrapolate.
    let j = f[..n].partition_point(|&v| v <= force).clamp(1, n - 1) - 1;
    let gap = f[j + 1] - f[j];
    let h = mu[j + 1] - mu[j];
    if gap.is_nan() || gap * RESOLUTION_MU_SPAN / h < resolution || gap <= 0.0 {
        return TableInversion::NotIdentifiable;
    }
    if force < f[0] || force > f[n - 1] {
        // Beyond the calibrated μ range: the outermost bracket's secant (a cubic's end
        // slope can be zero and would throw μ to infinity).
        let dmu_dforce = h / gap;
        return TableInversion::Identified {
            mu: mu[j] + (force - f[j]) * dmu_dforce,
            dmu_dforce,
        };
    }
    let (d0, d1) = (pchip_slope(mu, &f[..n], j), pchip_slope(mu, &f[..n], j + 1));
    let cubic = Hermite {
        f0: f[j],
        f1: f[j + 1],
        m0: d0 * h,
        m1: d1 * h,
    };
    let t = cubic.solve(force);
    let slope = cubic.derivative(t) / h;
    if slope.is_nan() || slope <= 0.0 {
        // Only at a node where the curves stop increasing (the data's own extremum).
        return TableInversion::NotIdentifiable;
    }
    TableInversion::Identified {
        mu: mu[j] + t * h,
        dmu_dforce: 1.0 / slope,
    }
}

/// Fritsch–Carlson slope dF/dμ at node `k` of the monotone piecewise-cubic (PCHIP) through
/// (x, y), in the Fritsch–Butland form SciPy's `PchipInterpolator` uses: the weighted
/// harmonic mean of the adjacent secants where they agree in sign, zero where the data turn;
/// at an end the non-centred three-point formula, limited to keep the end cubic monotone.
/// Every slope lies in [0, 3·secant] of its brackets, which makes each cubic monotone.
///
/// Why not linear: F_μ(δ) at a fixed δ is far from linear in μ (convex below μ ≈ 0.6 at
/// large δ, where the trail recovers with μ, concave above), so the secant between two
/// curves biases μ (docs/method.md#table-continuous-mu).
fn pchip_slope(x: &[f64], y: &[f64], k: usize) -> f64 {
    let n = x.len();
    let secant = |i: usize| (y[i + 1] - y[i]) / (x[i + 1] - x[i]);
    if n == 2 {
        return secant(0);
    }
    let end = |i0: usize, i1: usize| {
        // One-sided three-point slope at an end, from secants s0 (adjacent) and s1.
        let (h0, h1) = ((x[i0 + 1] - x[i0]).abs(), (x[i1 + 1] - x[i1]).abs());
        let (s0, s1) = (secant(i0), secant(i1));
        let d = ((2.0 * h0 + h1) * s0 - h0 * s1) / (h0 + h1);
        if d.signum() != s0.signum() || s0 == 0.0 {
            0.0
        } else if s0.signum() != s1.signum() && d.abs() > 3.0 * s0.abs() {
            3.0 * s0
        } else {
            d
        }
    };
    if k == 0 {
        return end(0, 1);
    }
    if k == n - 1 {
        return end(n - 2, n - 3);
    }
    let (s0, s1) = (secant(k - 1), secant(k));
    if s0 * s1 <= 0.0 {
        return 0.0;
    }
    let (h0, h1) = (x[k] - x[k - 1], x[k + 1] - x[k]);
    let (w0, w1) = (2.0 * h1 + h0, h1 + 2.0 * h0);
    (w0 + w1) / (w0 / s0 + w1 / s1)
}

/// Cubic Hermite piece on t ∈ [0, 1]: values f0, f1 and end derivatives m0, m1 (per unit t).
struct Hermite {
    f0: f64,
    f1: f64,
    m0: f64,
    m1: f64,
}

impl Hermite {
    fn value(&self, t: f64) -> f64 {
        let (t2, t3) = (t * t, t * t * t);
        (2.0 * t3 - 3.0 * t2 + 1.0) * self.f0
            + (t3 - 2.0 * t2 + t) * self.m0
            + (-2.0 * t3 + 3.0 * t2) * self.f1
            + (t3 - t2) * self.m1
    }

    fn derivative(&self, t: f64) -> f64 {
        let t2 = t * t;
        (6.0 * t2 - 6.0 * t) * (self.f0 - self.f1)
            + (3.0 * t2 - 4.0 * t + 1.0) * self.m0
            + (3.0 * t2 - 2.0 * t) * self.m1
    }

    /// The t with value(t) = y for an increasing piece with f0 <= y <= f1: Newton steps kept
    /// inside a shrinking bisection bracket. Converges to rounding in a few steps; the cap
    /// bounds the work (60 halvings alone reach 1e-18).
    fn solve(&self, y: f64) -> f64 {
        let (mut lo, mut hi) = (0.0, 1.0);
        let mut t = (y - self.f0) / (self.f1 - self.f0);
        for _ in 0..60 {
            let r = self.value(t) - y;
            if r == 0.0 {
                break;
            }
            if r < 0.0 {
                lo = t;
            } else {
                hi = t;
            }
            let d = self.derivative(t);
            let newton = t - r / d;
            t = if d > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if hi - lo < 1e-15 || (r / d).abs() < 1e-15 {
                break;
            }
        }
        t.clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pchip_slopes_match_scipy() {
        // Reference: scipy.interpolate.PchipInterpolator(x, y).derivative()(x), SciPy 1.17
        // (the first set is the force table's curves at 3.89°, 50 km/h; the second turns).
        let cases: [(&[f64], &[f64], &[f64]); 2] = [
            (
                &[0.2, 0.4, 0.6, 0.8, 1.0],
                &[333.6, 744.2, 1209.0, 1569.3, 1759.9],
                &[1917.5, 2180.11057802, 2029.66234396, 1246.56344164, 528.75],
            ),
            (
                &[0.0, 1.0, 3.0, 4.0],
                &[0.0, 2.0, 2.5, 0.0],
                &[2.58333333, 0.48648649, 0.0, -3.41666667],
            ),
        ];
        for (x, y, want) in cases {
            for (k, w) in want.iter().enumerate() {
                let d = pchip_slope(x, y, k);
                assert!(
                    (d - w).abs() < 1e-7 * w.abs().max(1.0),
                    "node {k}: {d} vs {w}"
                );
            }
        }
    }

    #[test]
    fn hermite_solve_inverts_value() {
        let c = Hermite {
            f0: 100.0,
            f1: 400.0,
            m0: 900.0,
            m1: 0.0,
        };
        for i in 0..=100 {
            let t = i as f64 / 100.0;
            let y = c.value(t);
            assert!((c.solve(y) - t).abs() < 1e-9, "t {t}");
        }
    }
}
