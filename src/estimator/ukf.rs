//! Unscented Kalman filter with the paper's adaptive features (Section 3.1, method notes
//! §4), written in filterpy's shape: [`Ukf::predict`] then [`Ukf::update`], each step a
//! named method in the textbook's symbols. With `Adaptive::enabled = false` it is the plain
//! UKF the paper compares against; with it on it is the AUKF:
//!
//! - [`Ukf::detect_divergence`]: covariance matching, `ỹᵀỹ > ζ·tr(P_yy)`;
//! - [`Ukf::adaptive_weight`]: `ρ_k = max(1, ρ_0)`, `ρ_0 = tr(N_k − R)/tr(P_yy − R)`, with
//!   the running innovation covariance `N_k = (b N_{k−1} + ỹỹᵀ)/(1 + b)`;
//!   when divergence is detected `P_{k|k−1} = ρ_k Σ W^(c)(χ − x̂)(χ − x̂)ᵀ + Q̂`;
//! - [`Ukf::sage_husa`]: `d_k = (1 − c)/(1 − c^k)`,
//!   `q̂_k = (1 − d_k) q̂_{k−1} + d_k (x̂_{k|k} − Σ W^(m) χ_{k|k−1})`,
//!   `Q̂_k = (1 − d_k) Q̂_{k−1} + d_k (K ỹỹᵀ Kᵀ + P_{k|k} − (P_{k|k−1} − Q̂_{k−1}))`.
//!
//! Deviations (read as), each because the literal reading fails:
//! - the divergence test compares with the predicted innovation covariance P_yy (the
//!   paper's E[ỹỹᵀ]), and tests ỹᵀỹ / tr(P_yy) averaged over `Adaptive::detect_window`
//!   samples, not one sample: the estimator's innovations are coloured (derivative-filtered
//!   yaw rate, H at a low-passed operating point), and their 10–40 ms bursts of model error
//!   fired the single-sample test, whose ρ = 100 then pulled μ̂ into the burst (S2 HIL,
//!   μ 0.85, large angle: muAukf 4.0 % off against the plain UKF's 1.8 %);
//! - ρ is capped at `rho_max`, and the update redraws the sigma points from P_{k|k−1} so
//!   that Q and ρ reach P_yy (filterpy reuses the propagated points, which drops Q from P_yy);
//! - in Q̂ the predicted covariance enters without Q̂ (Sage & Husa's original Φ P Φᵀ); with
//!   Q̂ inside, E[Q̂] decays to zero on consistent data;
//! - Q̂ keeps the nominal Q's shape, Q̂ = s·Q, and the recursion above runs on the scale s
//!   (the least-squares fit of the bracket to Q). The full matrix is not identifiable from
//!   3 measurements: in the wheel-split directions, which the measurements barely see, the
//!   bracket is dominated by coloured model error, and on the HIL preset it drove those
//!   eigenvalues of Q̂ from 0.01·q_μ to the 100·q_μ cap, the wheel μ's to their clamps and
//!   muAukf 10.3 % off against the plain UKF's 5.2 % (S2, μ 0.85, small angle). The scaled
//!   form is SPD by construction (the full one needed eigenvalue clipping);
//! - q̂ is estimated but not added to the prediction: μ is a zero-mean random walk, and fed
//!   back q̂ integrates K ỹ into a drift that 3 measurements cannot correct in the direction
//!   of H's null space (4 wheel μ's).
//!
//! Everything is fixed-size (`S = 2N + 1` sigma points, checked at compile time), so the
//! filter never allocates.

use nalgebra::{SMatrix, SVector};

use super::state_io::{StateReader, StateWriter};

/// Unscented-transform spread parameters (Julier/Wan–van der Merwe).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SigmaSpread {
    pub alpha: f64,
    pub beta: f64,
    pub kappa: f64,
}

/// The AUKF's adaptive features; all three are on or off together.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adaptive {
    pub enabled: bool,
    /// Divergence threshold ζ > 1 on the averaged statistic (see `detect_window`).
    pub zeta: f64,
    /// Decay coefficient b of N_k.
    pub decay_b: f64,
    /// Sage–Husa forgetting factor c.
    pub forget_c: f64,
    /// Cap on the adaptive weighting ρ_k (one step inflates P by at most this factor).
    pub rho_max: f64,
    /// Bounds of the scale s of Q̂ = s·Q (Q the nominal process noise).
    pub q_min: f64,
    pub q_max: f64,
    /// Samples over which the divergence statistic ỹᵀỹ / tr(P_yy) is averaged before it is
    /// compared with ζ (1: the paper's single-sample test).
    pub detect_window: f64,
}

/// Physical range of each state and the largest variance P may hold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub x_min: f64,
    pub x_max: f64,
    pub p_max: f64,
}

/// Eigen-decomposition of a symmetric matrix by cyclic Jacobi rotations: returns (V, λ)
/// with A = V diag(λ) Vᵀ. Written here because nalgebra's `symmetric_eigen` needs
/// type-level dimension bounds that const-generic code cannot state; for the 4×4 and 5×5
/// matrices of this crate a few sweeps reach machine precision.
pub fn symmetric_eigen<const N: usize>(
    a: &SMatrix<f64, N, N>,
) -> (SMatrix<f64, N, N>, SVector<f64, N>) {
    let mut a = (a + a.transpose()) * 0.5;
    let mut v = SMatrix::<f64, N, N>::identity();
    for _sweep in 0..50 {
        let off: f64 = (0..N)
            .flat_map(|i| (0..N).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[(i, j)].powi(2))
            .sum();
        let scale: f64 = a.diagonal().map(|d| d * d).sum();
        if off <= 1e-30 * scale || off == 0.0 {
            break;
        }
        for p in 0..N {
            for q in p + 1..N {
                let apq = a[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                // Rotation angle that zeroes a[p,q] (Golub & Van Loan, Alg. 8.4.1).
                let tau = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
                let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
                let t = if tau == 0.0 { 1.0 } else { t };
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = t * c;
                for k in 0..N {
                    let (akp, akq) = (a[(k, p)], a[(k, q)]);
                    a[(k, p)] = c * akp - s * akq;
                    a[(k, q)] = s * akp + c * akq;
                }
                for k in 0..N {
                    let (apk, aqk) = (a[(p, k)], a[(q, k)]);
                    a[(p, k)] = c * apk - s * aqk;
                    a[(q, k)] = s * apk + c * aqk;
                }
                for k in 0..N {
                    let (vkp, vkq) = (v[(k, p)], v[(k, q)]);
                    v[(k, p)] = c * vkp - s * vkq;
                    v[(k, q)] = s * vkp + c * vkq;
                }
            }
        }
    }
    (v, a.diagonal())
}

/// √(a² + b²) without overflow (Numerical Recipes' `pythag`; libm's hypot costs more).
fn pythag(a: f64, b: f64) -> f64 {
    let (a, b) = (a.abs(), b.abs());
    if a > b {
        a * (1.0 + (b / a) * (b / a)).sqrt()
    } else if b == 0.0 {
        0.0
    } else {
        b * (1.0 + (a / b) * (a / b)).sqrt()
    }
}

/// Eigen-decomposition of a symmetric matrix by Householder tridiagonalization and the
/// implicit QL algorithm (Numerical Recipes' tred2 + tqli, 0-based), (V, λ) with
/// A = V diag(λ) Vᵀ in no particular order. About 40 % fewer instructions than
/// [`symmetric_eigen`]'s Jacobi sweeps for the 4×4 covariances projected at every step
/// (profiled, issue 6); None if QL has not converged in 30 iterations per eigenvalue, where
/// the caller falls back to Jacobi.
fn symmetric_eigen_ql<const N: usize>(
    m: &SMatrix<f64, N, N>,
) -> Option<(SMatrix<f64, N, N>, SVector<f64, N>)> {
    let mut z = [[0.0_f64; N]; N];
    for (i, row) in z.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = 0.5 * (m[(i, j)] + m[(j, i)]);
        }
    }
    let (mut d, mut e) = ([0.0_f64; N], [0.0_f64; N]);
    // tred2: z becomes the orthogonal transformation, d and e the tridiagonal matrix.
    for i in (1..N).rev() {
        let l = i - 1;
        let mut h = 0.0;
        let scale: f64 = if l > 0 {
            z[i][..i].iter().map(|v| v.abs()).sum()
        } else {
            0.0
        };
        if l == 0 || scale == 0.0 {
            e[i] = z[i][l];
        } else {
            for v in z[i][..i].iter_mut() {
                *v /= scale;
                h += *v * *v;
            }
            let f = z[i][l];
            let g = if f >= 0.0 { -h.sqrt() } else { h.sqrt() };
            e[i] = scale * g;
            h -= f * g;
            z[i][l] = f - g;
            let mut f = 0.0;
            for j in 0..i {
                z[j][i] = z[i][j] / h;
                let mut g = 0.0;
                for (zjk, zik) in z[j][..=j].iter().zip(&z[i][..=j]) {
                    g += zjk * zik;
                }
                for (row, zik) in z[j + 1..i].iter().zip(&z[i][j + 1..i]) {
                    g += row[j] * zik;
                }
                e[j] = g / h;
                f += e[j] * z[i][j];
            }
            let hh = f / (h + h);
            for j in 0..i {
                let f = z[i][j];
                let g = e[j] - hh * f;
                e[j] = g;
                for k in 0..=j {
                    z[j][k] -= f * e[k] + g * z[i][k];
                }
            }
        }
        d[i] = h;
    }
    d[0] = 0.0;
    e[0] = 0.0;
    for i in 0..N {
        if d[i] != 0.0 {
            for j in 0..i {
                let g: f64 = (0..i).map(|k| z[i][k] * z[k][j]).sum();
                for row in z[..i].iter_mut() {
                    row[j] -= g * row[i];
                }
            }
        }
        d[i] = z[i][i];
        z[i][i] = 1.0;
        for row in z[..i].iter_mut() {
            row[i] = 0.0;
        }
        z[i][..i].fill(0.0);
    }
    // tqli: implicit QL with Wilkinson-type shifts, rotations accumulated into z.
    for i in 1..N {
        e[i - 1] = e[i];
    }
    e[N - 1] = 0.0;
    for l in 0..N {
        let mut iterations = 0;
        loop {
            let mut m = l;
            while m < N - 1 && e[m].abs() > f64::EPSILON * (d[m].abs() + d[m + 1].abs()) {
                m += 1;
            }
            if m == l {
                break;
            }
            iterations += 1;
            if iterations > 30 {
                return None;
            }
            let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
            let mut r = pythag(g, 1.0);
            g = d[m] - d[l] + e[l] / (g + r.copysign(g));
            let (mut s, mut c, mut p) = (1.0, 1.0, 0.0);
            let mut underflow = false;
            for i in (l..m).rev() {
                let f = s * e[i];
                let b = c * e[i];
                r = pythag(f, g);
                e[i + 1] = r;
                if r == 0.0 {
                    d[i + 1] -= p;
                    e[m] = 0.0;
                    underflow = true;
                    break;
                }
                s = f / r;
                c = g / r;
                g = d[i + 1] - p;
                r = (d[i] - g) * s + 2.0 * c * b;
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - b;
                for row in z.iter_mut() {
                    let f = row[i + 1];
                    row[i + 1] = s * row[i] + c * f;
                    row[i] = c * row[i] - s * f;
                }
            }
            if underflow {
                continue;
            }
            d[l] -= p;
            e[l] = g;
            e[m] = 0.0;
        }
    }
    Some((
        SMatrix::<f64, N, N>::from_fn(|i, j| z[i][j]),
        SVector::<f64, N>::from_fn(|i, _| d[i]),
    ))
}

/// Symmetric eigenvalue clipping: the nearest (Frobenius) symmetric matrix with
/// eigenvalues in `[lo, hi]`. Non-finite input falls back to `lo·I`.
pub fn project_spd<const N: usize>(m: &SMatrix<f64, N, N>, lo: f64, hi: f64) -> SMatrix<f64, N, N> {
    if !m.iter().all(|v| v.is_finite()) {
        return SMatrix::<f64, N, N>::identity() * lo;
    }
    // Fast path, the common case at every step: when sym − lo·I and hi·I − sym are both
    // positive definite, every eigenvalue already lies in (lo, hi) and the projection is the
    // symmetrized matrix itself. Two Cholesky factorizations certify that for a fraction of
    // the Jacobi sweeps (profiled: they were over half of an estimator step's instructions).
    let sym = (m + m.transpose()) * 0.5;
    let eye = SMatrix::<f64, N, N>::identity();
    if (sym - eye * lo).cholesky().is_some() && (eye * hi - sym).cholesky().is_some() {
        return sym;
    }
    let (v, lambda) = symmetric_eigen_ql(m).unwrap_or_else(|| symmetric_eigen(m));
    let clipped = SMatrix::<f64, N, N>::from_diagonal(&lambda.map(|l| l.clamp(lo, hi)));
    let r = v * clipped * v.transpose();
    (r + r.transpose()) * 0.5
}

/// A UKF over N states and M measurements with S = 2N + 1 sigma points.
#[derive(Clone, Debug, PartialEq)]
pub struct Ukf<const N: usize, const M: usize, const S: usize> {
    /// State estimate x̂.
    pub x: SVector<f64, N>,
    /// Its covariance P.
    pub p: SMatrix<f64, N, N>,
    /// Nominal process-noise covariance Q (used by the plain UKF, and as Q̂_0).
    pub q: SMatrix<f64, N, N>,
    /// Measurement-noise covariance R.
    pub r: SMatrix<f64, M, M>,
    /// Sage–Husa process-noise mean q̂ and covariance Q̂.
    pub q_mean: SVector<f64, N>,
    pub q_hat: SMatrix<f64, N, N>,
    /// Running innovation covariance N_k.
    pub innovation_cov: SMatrix<f64, M, M>,
    /// Number of updates so far (k of Sage–Husa's d_k).
    pub k: u64,
    /// ρ_k of the last update (1 when no divergence was detected).
    pub rho: f64,
    /// The last update's divergence test fired.
    pub diverged: bool,
    /// Running mean of ỹᵀỹ / tr(P_yy) over `detect_window` samples (1 on consistent data).
    pub divergence_stat: f64,
    /// The last innovation ỹ.
    pub innovation: SVector<f64, M>,
    /// The last update's normalized innovation squared ỹᵀ P_yy⁻¹ ỹ / M (1 on average when
    /// P_yy is consistent with the data).
    pub nis: f64,
    // Results of `predict`, consumed by `update`.
    x_prior: SVector<f64, N>,
    x_propagated: SVector<f64, N>,
    spread_prior: SMatrix<f64, N, N>,
    p_prior: SMatrix<f64, N, N>,
    wm: [f64; S],
    wc: [f64; S],
    gamma: f64,
    pub spread: SigmaSpread,
    pub adaptive: Adaptive,
    pub bounds: Bounds,
}

/// Innovation statistics of one measurement step.
struct Innovation<const N: usize, const M: usize> {
    y_hat: SVector<f64, M>,
    p_yy: SMatrix<f64, M, M>,
    p_xy: SMatrix<f64, N, M>,
}

impl<const N: usize, const M: usize, const S: usize> Ukf<N, M, S> {
    const SIGMA_COUNT_IS_2N_PLUS_1: () = assert!(S == 2 * N + 1, "S must be 2N + 1");

    #[allow(clippy::too_many_arguments)]
    pub fn new(
        x0: SVector<f64, N>,
        p0: SMatrix<f64, N, N>,
        q: SMatrix<f64, N, N>,
        r: SMatrix<f64, M, M>,
        spread: SigmaSpread,
        adaptive: Adaptive,
        bounds: Bounds,
    ) -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::SIGMA_COUNT_IS_2N_PLUS_1;
        let mut f = Self {
            x: x0,
            p: p0,
            q,
            r,
            q_mean: SVector::zeros(),
            q_hat: q,
            innovation_cov: r,
            k: 0,
            rho: 1.0,
            diverged: false,
            divergence_stat: 1.0,
            innovation: SVector::zeros(),
            nis: 1.0,
            x_prior: x0,
            x_propagated: x0,
            spread_prior: p0,
            p_prior: p0,
            wm: [0.0; S],
            wc: [0.0; S],
            gamma: 0.0,
            spread,
            adaptive,
            bounds,
        };
        f.set_spread(spread);
        f
    }

    /// Sets α, β, κ and recomputes the weights W^(m), W^(c).
    pub fn set_spread(&mut self, s: SigmaSpread) {
        let n = N as f64;
        let lambda = s.alpha * s.alpha * (n + s.kappa) - n;
        self.gamma = (n + lambda).sqrt();
        let wi = 0.5 / (n + lambda);
        self.wm = [wi; S];
        self.wc = [wi; S];
        self.wm[0] = lambda / (n + lambda);
        self.wc[0] = self.wm[0] + 1.0 - s.alpha * s.alpha + s.beta;
        self.spread = s;
    }

    /// χ_0 = x, χ_i = x ± γ·(columns of chol(P)). A P that lost definiteness to rounding
    /// is projected back first.
    fn sigma_points(&self, x: &SVector<f64, N>, p: &SMatrix<f64, N, N>) -> [SVector<f64, N>; S] {
        let l = match p.cholesky() {
            Some(c) => c.l(),
            None => project_spd(p, 1e-15, self.bounds.p_max)
                .cholesky()
                .map(|c| c.l())
                .unwrap_or_else(|| SMatrix::identity() * 1e-7),
        };
        std::array::from_fn(|i| {
            if i == 0 {
                *x
            } else if i <= N {
                x + l.column(i - 1) * self.gamma
            } else {
                x - l.column(i - 1 - N) * self.gamma
            }
        })
    }

    fn process_noise(&self) -> &SMatrix<f64, N, N> {
        if self.adaptive.enabled {
            &self.q_hat
        } else {
            &self.q
        }
    }

    /// Time update through the process model `fx`:
    /// x̂_{k|k−1} = Σ W^(m) f(χ) (+ q̂ for the AUKF), P_{k|k−1} = Σ W^(c)(χ − x̂)(χ − x̂)ᵀ + Q.
    pub fn predict(&mut self, fx: impl Fn(&SVector<f64, N>) -> SVector<f64, N>) {
        let chi = self.sigma_points(&self.x, &self.p).map(|c| fx(&c));
        let mut mean = SVector::<f64, N>::zeros();
        for (c, w) in chi.iter().zip(self.wm) {
            mean += c * w;
        }
        let mut spread = SMatrix::<f64, N, N>::zeros();
        for (c, w) in chi.iter().zip(self.wc) {
            let d = c - mean;
            spread += d * d.transpose() * w;
        }
        self.x_propagated = mean;
        self.x_prior = mean;
        self.spread_prior = spread;
        self.p_prior = spread + self.process_noise();
    }

    /// Predicted measurement, P_yy and P_xy from sigma points redrawn at the prior.
    fn innovation_statistics(
        &self,
        hx: &impl Fn(&SVector<f64, N>) -> SVector<f64, M>,
    ) -> Innovation<N, M> {
        let chi = self.sigma_points(&self.x_prior, &self.p_prior);
        let ys = chi.map(|c| hx(&c));
        let mut y_hat = SVector::<f64, M>::zeros();
        for (y, w) in ys.iter().zip(self.wm) {
            y_hat += y * w;
        }
        let mut p_yy = self.r;
        let mut p_xy = SMatrix::<f64, N, M>::zeros();
        for i in 0..S {
            let dy = ys[i] - y_hat;
            p_yy += dy * dy.transpose() * self.wc[i];
            p_xy += (chi[i] - self.x_prior) * dy.transpose() * self.wc[i];
        }
        Innovation { y_hat, p_yy, p_xy }
    }

    /// Covariance matching: the innovation is larger than ζ times its predicted spread,
    /// ỹᵀỹ / tr(P_yy) averaged over `detect_window` samples. Averaged because the innovation
    /// is coloured: a burst of measurement-model error a few tens of samples long (a slip-
    /// noise excursion) passes the single-sample test as often as a real μ change does,
    /// whereas a real μ change keeps the ratio up and crosses ζ within a few samples.
    pub fn detect_divergence(
        &mut self,
        innovation: &SVector<f64, M>,
        p_yy: &SMatrix<f64, M, M>,
    ) -> bool {
        let ratio = innovation.norm_squared() / p_yy.trace();
        if ratio.is_finite() {
            let w = 1.0 / self.adaptive.detect_window.max(1.0);
            self.divergence_stat += w * (ratio - self.divergence_stat);
        }
        self.divergence_stat > self.adaptive.zeta
    }

    /// N_k = (b N_{k−1} + ỹỹᵀ)/(1 + b).
    fn update_innovation_covariance(&mut self, innovation: &SVector<f64, M>) {
        let b = self.adaptive.decay_b;
        self.innovation_cov =
            (self.innovation_cov * b + innovation * innovation.transpose()) / (1.0 + b);
    }

    /// ρ_k = max(1, ρ_0), ρ_0 = tr(N_k − R)/tr(P_yy − R), capped at `rho_max`. A vanishing
    /// denominator (no sensitivity) gives ρ = 1: inflating P cannot help there.
    pub fn adaptive_weight(&self, p_yy: &SMatrix<f64, M, M>) -> f64 {
        let den = (p_yy - self.r).trace();
        let num = (self.innovation_cov - self.r).trace();
        if den.is_nan() || den <= 1e-300 || !num.is_finite() {
            return 1.0;
        }
        (num / den).clamp(1.0, self.adaptive.rho_max)
    }

    /// Sage–Husa estimate of the process-noise mean and covariance with forgetting. Q̂ keeps
    /// the nominal Q's shape, Q̂ = s·Q: the recursion runs on the scale s, fed with the
    /// Frobenius least-squares scale of the Sage–Husa term T, ⟨T, Q⟩/⟨Q, Q⟩, and s stays in
    /// [q_min, q_max]; Q̂ is then SPD by construction.
    fn sage_husa(&mut self, gain: &SMatrix<f64, N, M>) {
        let c = self.adaptive.forget_c;
        let d = (1.0 - c) / (1.0 - c.powf(self.k as f64));
        let step = self.x - self.x_propagated;
        let q_lim = (self.adaptive.q_max * self.q.abs().max()).sqrt(); // 1 σ of the largest Q̂
        self.q_mean = (self.q_mean * (1.0 - d) + step * d).map(|v| v.clamp(-q_lim, q_lim));
        let ky = gain * self.innovation;
        let spread = self.p_prior - self.q_hat; // ρ Σ W^(c)(χ − x̂)(χ − x̂)ᵀ
        let term = ky * ky.transpose() + self.p - spread;
        let qq = self.q.norm_squared();
        let scale = self.q_hat.dot(&self.q) / qq;
        let raw = scale * (1.0 - d) + term.dot(&self.q) / qq * d;
        // A non-finite scale (Q = 0, overflow) restarts from the nominal Q.
        let scale = if raw.is_finite() {
            raw.clamp(self.adaptive.q_min, self.adaptive.q_max)
        } else {
            1.0
        };
        self.q_hat = self.q * scale;
    }

    /// Measurement update with measurement `y` and model `hx`; returns false (and leaves the
    /// state at the prior) when P_yy is not invertible.
    pub fn update(
        &mut self,
        y: &SVector<f64, M>,
        hx: impl Fn(&SVector<f64, N>) -> SVector<f64, M>,
    ) -> bool {
        let mut inn = self.innovation_statistics(&hx);
        self.innovation = y - inn.y_hat;
        self.k += 1;
        self.rho = 1.0;
        self.diverged = false;
        if self.adaptive.enabled {
            let innovation = self.innovation;
            self.update_innovation_covariance(&innovation);
            self.diverged = self.detect_divergence(&innovation, &inn.p_yy);
            if self.diverged {
                self.rho = self.adaptive_weight(&inn.p_yy);
            }
            if self.rho > 1.0 {
                self.p_prior = self.spread_prior * self.rho + self.process_noise();
                inn = self.innovation_statistics(&hx);
                self.innovation = y - inn.y_hat;
            }
        }
        let Some(chol) = inn.p_yy.cholesky() else {
            self.x = self.x_prior;
            self.p = self.p_prior;
            return false;
        };
        // K = P_xy P_yy⁻¹, via the Cholesky factor (P_yy symmetric): Kᵀ = P_yy⁻¹ P_xyᵀ.
        let gain = chol.solve(&inn.p_xy.transpose()).transpose();
        self.nis = self.innovation.dot(&chol.solve(&self.innovation)) / M as f64;
        self.x = self.x_prior + gain * self.innovation;
        let p = self.p_prior - gain * inn.p_yy * gain.transpose();
        self.p = project_spd(&p, 0.0, self.bounds.p_max);
        if self.adaptive.enabled {
            self.sage_husa(&gain);
        }
        self.clamp_state();
        true
    }

    /// Lets the covariance age while no update is possible (the estimate is held):
    /// P += Q, with its variances never above `p_max`.
    pub fn age(&mut self) {
        let p = self.p + self.q;
        if p.diagonal().max() <= self.bounds.p_max {
            self.p = p;
        }
    }

    fn clamp_state(&mut self) {
        let (lo, hi) = (self.bounds.x_min, self.bounds.x_max);
        self.x = self.x.map(|v| {
            if v.is_finite() {
                v.clamp(lo, hi)
            } else {
                0.5 * (lo + hi)
            }
        });
    }

    /// Dynamic state in a fixed order (x, P, q̂, Q̂, N_k, k, ρ, diverged, ỹ, NIS, divergence statistic).
    pub fn save(&self, w: &mut StateWriter) {
        w.f64s(self.x.as_slice());
        w.f64s(self.p.as_slice());
        w.f64s(self.q_mean.as_slice());
        w.f64s(self.q_hat.as_slice());
        w.f64s(self.innovation_cov.as_slice());
        w.u64(self.k);
        w.f64(self.rho);
        w.bool(self.diverged);
        w.f64s(self.innovation.as_slice());
        w.f64(self.nis);
        w.f64(self.divergence_stat);
    }

    pub fn load(&mut self, r: &mut StateReader) -> Result<(), String> {
        r.f64s(self.x.as_mut_slice())?;
        r.f64s(self.p.as_mut_slice())?;
        r.f64s(self.q_mean.as_mut_slice())?;
        r.f64s(self.q_hat.as_mut_slice())?;
        r.f64s(self.innovation_cov.as_mut_slice())?;
        self.k = r.u64()?;
        self.rho = r.f64()?;
        self.diverged = r.bool()?;
        r.f64s(self.innovation.as_mut_slice())?;
        self.nis = r.f64()?;
        self.divergence_stat = r.f64()?;
        if !(self.divergence_stat.is_finite() && self.divergence_stat >= 0.0) {
            return Err(format!(
                "divergence statistic {} is not a finite mean of squares",
                self.divergence_stat
            ));
        }
        // Finite words are not enough: a state the filter itself can never reach (μ outside
        // its clamp, a covariance that is not SPD or above its cap) is refused, not run.
        let (lo, hi) = (self.bounds.x_min, self.bounds.x_max);
        if self.x.iter().any(|&v| !(lo..=hi).contains(&v)) {
            return Err(format!(
                "filter state {:?} lies outside the clamp [{lo}, {hi}]",
                self.x.as_slice()
            ));
        }
        let symmetric =
            (self.p - self.p.transpose()).abs().max() <= 1e-9 * self.p.abs().max().max(1.0);
        if !symmetric || self.p.diagonal().max() > self.bounds.p_max || self.p.cholesky().is_none()
        {
            return Err(
                "filter covariance is not symmetric positive-definite within its cap".into(),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix4;

    /// Deterministic uniform numbers in [−0.5, 0.5) (an LCG: no test dependency on a seeded RNG).
    fn uniform_from(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    /// The eigen-decomposition path of `project_spd`, without the Cholesky fast path.
    fn project_by_eigen(m: &Matrix4<f64>, lo: f64, hi: f64) -> Matrix4<f64> {
        let (v, lambda) = symmetric_eigen(m);
        let r = v * Matrix4::from_diagonal(&lambda.map(|l| l.clamp(lo, hi))) * v.transpose();
        (r + r.transpose()) * 0.5
    }

    #[test]
    fn ql_and_jacobi_agree_on_eigenpairs() {
        // Spectra spanning 9 decades (as P and Q̂ do), a diagonal, a repeated eigenvalue
        // and the zero matrix. Both decompositions must reconstruct A and be orthogonal to
        // 1e-13 (a few hundred ε: the Householder/QL and Jacobi error bounds), and give the
        // same sorted eigenvalues to 1e-13·‖A‖.
        let mut uniform = uniform_from(3);
        let mut cases: Vec<Matrix4<f64>> = (0..200)
            .map(|i| {
                let a = Matrix4::from_fn(|_, _| uniform());
                let d = Matrix4::from_diagonal(&nalgebra::Vector4::new(
                    1.0,
                    1e-3,
                    -1e-5,
                    1e-9 * i as f64,
                ));
                a * d * a.transpose()
            })
            .collect();
        cases.push(Matrix4::from_diagonal(&nalgebra::Vector4::new(
            3.0, -1.0, 2.0, 0.5,
        )));
        cases.push(Matrix4::repeat(0.99) + Matrix4::identity() * 0.01);
        cases.push(Matrix4::zeros());
        for m in &cases {
            let norm = m.abs().max().max(1e-300);
            let (vq, lq) = symmetric_eigen_ql(m).expect("QL converges");
            let (vj, lj) = symmetric_eigen(m);
            for (v, l) in [(vq, lq), (vj, lj)] {
                assert!(
                    (v * Matrix4::from_diagonal(&l) * v.transpose() - m)
                        .abs()
                        .max()
                        <= 1e-13 * norm
                );
                assert!((v.transpose() * v - Matrix4::identity()).abs().max() <= 1e-13);
            }
            let (mut a, mut b) = (lq.as_slice().to_vec(), lj.as_slice().to_vec());
            a.sort_by(f64::total_cmp);
            b.sort_by(f64::total_cmp);
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() <= 1e-13 * norm, "{a:?} vs {b:?}");
            }
        }
    }

    #[test]
    fn cholesky_fast_path_agrees_with_eigenvalue_clipping() {
        // Covariances inside the bounds (fast path), straddling them and outside (eigen
        // path): the two must agree to rounding, 1e-13 relative to the bound (the Jacobi
        // reconstruction V Λ Vᵀ itself carries errors of a few ε·‖m‖).
        let mut uniform = uniform_from(1);
        for scale in [1e-6, 1e-3, 0.1, 0.5, 2.0] {
            for _ in 0..50 {
                let a = Matrix4::from_fn(|_, _| uniform());
                let m = a * a.transpose() * scale + Matrix4::identity() * 1e-9;
                for (lo, hi) in [(0.0, 1.0), (1e-8, 1e-2), (1e-4, 1e4)] {
                    let fast = project_spd(&m, lo, hi);
                    let slow = project_by_eigen(&m, lo, hi);
                    let err = (fast - slow).abs().max();
                    assert!(
                        err <= 1e-13 * hi.max(m.abs().max()),
                        "scale {scale} [{lo}, {hi}]: {err:e}"
                    );
                }
            }
        }
    }
}
