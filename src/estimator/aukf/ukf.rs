//! Unscented Kalman filter with the paper's adaptive features (Section 3.1), written in
//! filterpy's shape: [`Ukf::predict`] then [`Ukf::update`], each step a named method in the
//! textbook's symbols. With `Adaptive::enabled = false` it is the plain UKF the paper
//! compares against; with it on it is the AUKF:
//!
//! - [`Ukf::detect_divergence`]: covariance matching, `ỹᵀỹ > ζ·tr(P_yy)`;
//! - [`Ukf::adaptive_weight`]: `ρ_k = max(1, ρ_0)`, `ρ_0 = tr(N_k − R)/tr(P_yy − R)`, with
//!   the running innovation covariance `N_k = (b N_{k−1} + ỹỹᵀ)/(1 + b)`;
//!   when divergence is detected `P_{k|k−1} = ρ_k Σ W^(c)(χ − x̂)(χ − x̂)ᵀ + Q̂`;
//! - [`Ukf::sage_husa`]: `d_k = (1 − c)/(1 − c^k)`,
//!   `q̂_k = (1 − d_k) q̂_{k−1} + d_k (x̂_{k|k} − Σ W^(m) χ_{k|k−1})`,
//!   `Q̂_k = (1 − d_k) Q̂_{k−1} + d_k (K ỹỹᵀ Kᵀ + P_{k|k} − (P_{k|k−1} − Q̂_{k−1}))`.
//!
//! Deviations from the paper, each explained at its anchor in docs/method.md:
//! - the divergence test uses P_yy, averaged over `detect_window` samples (#divergence-test);
//! - ρ is capped; the update redraws its sigma points from P_{k|k−1} (#adaptive-weight);
//! - Q̂ omits Q̂ from the predicted covariance and keeps Q's shape; q̂ is not fed back
//!   (#sage-husa).
//!
//! Everything is fixed-size (`S = 2N + 1` sigma points, checked at compile time), so the
//! filter never allocates.

use nalgebra::{SMatrix, SVector};

use crate::estimator::linalg::project_spd;
use crate::estimator::state_io::StateVisitor;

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
    /// x̂_{k|k−1} = Σ W^(m) f(χ), P_{k|k−1} = Σ W^(c)(χ − x̂)(χ − x̂)ᵀ + Q (Q̂ for the AUKF).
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

    /// The dynamic state, in its serialized order (x, P, q̂, Q̂, N_k, k, ρ, diverged, ỹ, NIS,
    /// divergence statistic). A loaded state is checked for reachability.
    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        v.f64s(self.x.as_mut_slice())?;
        v.f64s(self.p.as_mut_slice())?;
        v.f64s(self.q_mean.as_mut_slice())?;
        v.f64s(self.q_hat.as_mut_slice())?;
        v.f64s(self.innovation_cov.as_mut_slice())?;
        v.u64(&mut self.k)?;
        v.f64(&mut self.rho)?;
        v.bool(&mut self.diverged)?;
        v.f64s(self.innovation.as_mut_slice())?;
        v.f64(&mut self.nis)?;
        v.f64(&mut self.divergence_stat)?;
        if V::LOADING {
            self.check_reachable()?;
        }
        Ok(())
    }

    /// Finite words are not enough: a state the filter itself can never reach (μ outside
    /// its clamp, a covariance that is not SPD or above its cap) is refused, not run.
    fn check_reachable(&self) -> Result<(), String> {
        if !(self.divergence_stat.is_finite() && self.divergence_stat >= 0.0) {
            return Err(format!(
                "divergence statistic {} is not a finite mean of squares",
                self.divergence_stat
            ));
        }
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
