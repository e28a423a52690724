//! The ESO's sensor noise learned online from its innovations (docs/method.md#eso-noise-learning).
//!
//! The `eso*Noise` parameters are only the initial guess. While the rack is slow, the
//! innovation covariance is tracked relative to what the current design predicts, and
//! [`fit`] finds the noise (σ_θm², σ_Xr², σ_Tm²) that explains it: with the gain fixed, the
//! innovation covariance of the observer is linear in the noise variances (covariance
//! matching). The observer then re-derives its design from the fitted noise.
//!
//! A real force change (a μ step, a steering manoeuvre) must not read as noise:
//! - nothing is learned while the ESO is unsettled, the rack moves faster than the
//!   quasi-static limit, or a sample is a jump;
//! - the variances are learned as means of ln ν², not of ν²: a burst of innovations 100×
//!   the noise for 50 ms of 1 ms samples moves a 1 s mean of ln ν² by 26 % of the variance,
//!   where a mean of ν² would read 6× the noise;
//! - one sample moves the log mean by at most [`MAX_LOG_STEP`] (a tenfold innovation).

use nalgebra::{Matrix2, Matrix3x2, Vector2, Vector3};

use super::design::{NoiseModel, ObserverDesign};
use super::windows;
use crate::estimator::state_io::StateVisitor;

/// E[ln z²] for z ~ N(0, 1): ψ(1/2) + ln 2 (a mean of ln ν² reads ln σ² less this).
const LOG_CHI2_1_MEAN: f64 = -1.270_362_845_461_478;

/// Largest excess of one sample's ln ν² over the learned log variance: 10σ (ln 100), more
/// than Gaussian noise ever gives, so bursts enter the mean only bounded.
const MAX_LOG_STEP: f64 = 4.605_170_185_988_091;

/// How far the learned noise may leave the initial guess, as a factor on each σ: from 1 %
/// to 100× (a 20 ms host's held torque reads tens of times the current-sense noise;
/// `examples/eso_host_steps.rs` prints what is learned per host step).
pub const NOISE_RANGE: f64 = 100.0;

/// The innovation statistics are fitted every this long [s]: many samples per fit, ten
/// fits per learning time.
pub const REFIT_INTERVAL: f64 = 0.1;

/// A fitted σ this far (relative) from the design's re-derives the design: smaller changes
/// move the gain and σ by less than the learned statistics' own scatter.
const REDESIGN_CHANGE: f64 = 0.05;

/// The innovation covariance learned relative to the design's, S = D R D with
/// D = diag(√(S_design,ii · e^{ratio_i})) and R the learned correlation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseLearner {
    /// Learned ln(ν_i² / S_design,ii) per channel (0: the design is right).
    log_ratio: [f64; 2],
    /// Learned ln var(u ± v), u and v the innovations over their learned std: var(u ± v)
    /// is 2 ± 2ρ, the pair gives ρ without a scale.
    log_sum: f64,
    log_diff: f64,
    /// Time learned so far [s] (a plain mean until it reaches the learning time).
    learned_for: f64,
    /// Time since the last fit [s].
    since_fit: f64,
}

impl NoiseLearner {
    /// Starts at the design's own innovation covariance `s`.
    pub fn new(s: &Matrix2<f64>) -> Self {
        let mut l = Self {
            log_ratio: [0.0; 2],
            log_sum: 0.0,
            log_diff: 0.0,
            learned_for: 0.0,
            since_fit: 0.0,
        };
        l.restart_at(s);
        l
    }

    /// The design changed: the learned covariance is now the new design's `s`, and learning
    /// goes on from there (the time learned is kept).
    pub fn restart_at(&mut self, s: &Matrix2<f64>) {
        let rho = (s[(0, 1)] / (s[(0, 0)] * s[(1, 1)]).sqrt()).clamp(-0.999, 0.999);
        self.log_ratio = [0.0; 2];
        self.log_sum = (2.0 + 2.0 * rho).ln();
        self.log_diff = (2.0 - 2.0 * rho).ln();
        self.since_fit = 0.0;
    }

    /// One innovation `nu` of a design with innovation covariance `s`, `dt` after the last
    /// sample, learning over `learning_time` [s]. Returns whether a fit is due.
    pub fn observe(
        &mut self,
        nu: &Vector2<f64>,
        s: &Matrix2<f64>,
        dt: f64,
        learning_time: f64,
    ) -> bool {
        let w = dt / (self.learned_for + dt).min(learning_time);
        let log_mean = |mean: &mut f64, x2: f64| {
            let sample =
                (x2.max(f64::MIN_POSITIVE).ln() - LOG_CHI2_1_MEAN).min(*mean + MAX_LOG_STEP);
            *mean += w * (sample - *mean);
        };
        let mut z = [0.0; 2];
        for (i, zi) in z.iter_mut().enumerate() {
            let var = s[(i, i)];
            log_mean(&mut self.log_ratio[i], nu[i] * nu[i] / var);
            *zi = nu[i] / (var * self.log_ratio[i].exp()).sqrt();
        }
        log_mean(&mut self.log_sum, (z[0] + z[1]).powi(2));
        log_mean(&mut self.log_diff, (z[0] - z[1]).powi(2));
        self.learned_for += dt;
        self.since_fit += dt;
        self.since_fit >= REFIT_INTERVAL
    }

    /// The learned innovation covariance, for a design whose own is `s`.
    pub fn covariance(&self, s: &Matrix2<f64>) -> Matrix2<f64> {
        let (p, m) = (self.log_sum.exp(), self.log_diff.exp());
        let rho = (p - m) / (p + m);
        let d0 = (s[(0, 0)] * self.log_ratio[0].exp()).sqrt();
        let d1 = (s[(1, 1)] * self.log_ratio[1].exp()).sqrt();
        Matrix2::new(d0 * d0, rho * d0 * d1, rho * d0 * d1, d1 * d1)
    }

    /// The noise that explains the learned covariance under `design` (see [`fit`]), or `None`
    /// while it stays within [`REDESIGN_CHANGE`] of `current`, or while `current` is
    /// `initial` and the innovations fit it within `allowance`: the mean normalized
    /// innovation squared per channel the learned covariance gives, tr(S⁻¹ Ŝ)/2, is at most
    /// the quasi-static test's limit, so the parameters pass that test and are kept. Clears
    /// the fit timer.
    pub fn refit(
        &mut self,
        design: &ObserverDesign,
        current: &NoiseModel,
        initial: &NoiseModel,
        allowance: f64,
    ) -> Option<NoiseModel> {
        self.since_fit = 0.0;
        let s = design.innovation_covariance();
        let learned = self.covariance(&s);
        if current == initial {
            let expected = s
                .try_inverse()
                .map_or(f64::INFINITY, |inv| (inv * learned).trace() / 2.0);
            if expected <= allowance {
                return None;
            }
        }
        let fitted = fit(design, current, initial, &learned);
        let moved = |a: f64, b: f64| (a / b - 1.0).abs() > REDESIGN_CHANGE;
        (moved(fitted.sigma_theta, current.sigma_theta)
            || moved(fitted.sigma_xr, current.sigma_xr)
            || moved(fitted.sigma_torque, current.sigma_torque))
        .then_some(fitted)
    }

    /// The dynamic state, in its serialized order; a loaded state must be finite.
    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        v.f64s(&mut self.log_ratio)?;
        v.f64(&mut self.log_sum)?;
        v.f64(&mut self.log_diff)?;
        v.f64(&mut self.learned_for)?;
        v.f64(&mut self.since_fit)?;
        let words = [
            self.log_ratio[0],
            self.log_ratio[1],
            self.log_sum,
            self.log_diff,
        ];
        if V::LOADING
            && !(words.iter().all(|x| x.is_finite())
                && self.learned_for >= 0.0
                && self.learned_for.is_finite()
                && (0.0..=10.0 * REFIT_INTERVAL).contains(&self.since_fit))
        {
            return Err("estimator state: ESO noise learner is unreachable".into());
        }
        Ok(())
    }
}

/// The sensor noise whose innovation covariance under `design`'s gain comes closest to
/// `learned`: the position sensors' σ_θm and σ_Xr as one factor λ on `initial`'s (they are
/// identifiable only together with T_m's noise: the three trade against each other along
/// S's diagonal), and σ_Tm, which the cross term S_θX separates. λ and σ_Tm/σ_Tm,initial lie
/// in [1, [`NOISE_RANGE`]]: the parameters are a floor. The force-rate drift stays
/// `current`'s (it is the force's model, not a sensor's). Least squares on the three
/// distinct entries of S, each relative to its learned size, over each choice of free and
/// bound-held variables: the best one inside the bounds.
pub fn fit(
    design: &ObserverDesign,
    current: &NoiseModel,
    initial: &NoiseModel,
    learned: &Matrix2<f64>,
) -> NoiseModel {
    let parts = design.innovation_parts(current);
    let position = parts[0] * initial.sigma_theta.powi(2) + parts[1] * initial.sigma_xr.powi(2);
    let torque = parts[2] * initial.sigma_torque.powi(2);
    let entries = [(0, 0), (1, 1), (0, 1)];
    let scale = [
        learned[(0, 0)],
        learned[(1, 1)],
        (learned[(0, 0)] * learned[(1, 1)]).sqrt(),
    ];
    let mut a = Matrix3x2::zeros();
    let mut b = Vector3::zeros();
    for (row, &(i, j)) in entries.iter().enumerate() {
        a[(row, 0)] = position[(i, j)] / scale[row];
        a[(row, 1)] = torque[(i, j)] / scale[row];
        b[row] = (learned[(i, j)] - parts[3][(i, j)]) / scale[row];
    }
    // Squared factors on the initial σ's.
    let (lo, hi) = (1.0, NOISE_RANGE * NOISE_RANGE);
    let mut best = (f64::INFINITY, Vector2::new(lo, lo));
    // Each factor is free, or held at its lower or upper bound.
    for code in 0..9_usize {
        let state = [code % 3, code / 3];
        let mut x = Vector2::from_fn(|k, _| match state[k] {
            1 => lo,
            2 => hi,
            _ => 0.0,
        });
        let free = Vector2::from_fn(|k, _| (state[k] == 0) as u8 as f64);
        // Normal equations of the free factors; a held one is an identity row.
        let af = a * Matrix2::from_diagonal(&free);
        let mut n = af.transpose() * af;
        let mut r = af.transpose() * (b - a * x);
        for k in 0..2 {
            if free[k] == 0.0 {
                n[(k, k)] = 1.0;
                r[k] = 0.0;
            }
        }
        let Some(inv) = n.try_inverse() else {
            continue;
        };
        x += inv * r;
        if !x
            .iter()
            .all(|&v| v >= lo * (1.0 - 1e-12) && v <= hi * (1.0 + 1e-12))
        {
            continue;
        }
        let residual = (a * x - b).norm_squared();
        if residual < best.0 {
            best = (residual, x.map(|v| v.clamp(lo, hi)));
        }
    }
    let (lambda, torque) = (best.1[0].sqrt(), best.1[1].sqrt());
    NoiseModel {
        sigma_theta: initial.sigma_theta * lambda,
        sigma_xr: initial.sigma_xr * lambda,
        sigma_torque: initial.sigma_torque * torque,
        force_rate: current.force_rate,
    }
}

/// Largest learned scatter ratio (a loaded state beyond it is refused).
const MAX_SCATTER_RATIO: f64 = 1.0e4;

/// The observed scatter of a force mean like the rack μ's (0.1 s, 20 samples beyond a 5 ms
/// host) against what the design predicts for it (docs/method.md#eso-noise-learning). The
/// design's long-run variance assumes white noise of the fitted size; a torque the host holds
/// over 2–20 ms errs in a random walk, not white, and the mean scatters more. In each
/// stretch that counts (the rack quasi-static, the car cornering steadily) F̂ is averaged
/// over consecutive blocks of one averaging time, and the second difference of three block
/// means, m₂ − 2m₁ + m₀, has for white error the variance 6 L / n (n samples per block); the
/// ratio of its square to that is learned as an envelope.
/// A force that drifts steadily through the stretch (the yaw settling after a steering step)
/// cancels in the second difference; an excursion within one block does not.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceScatter {
    /// Sum of F̂ over the current block, its samples and time [s].
    sum: f64,
    count: f64,
    span: f64,
    /// The last two block means of the stretch (newest first) and how many it has had (≤ 2).
    means: [f64; 2],
    blocks: f64,
    /// Learned observed / predicted variance of the mean (1: the design is right).
    pub ratio: f64,
}

impl Default for ForceScatter {
    fn default() -> Self {
        Self {
            sum: 0.0,
            count: 0.0,
            span: 0.0,
            means: [0.0; 2],
            blocks: 0.0,
            ratio: 1.0,
        }
    }
}

impl ForceScatter {
    /// One sample of F̂ `force`, `dt` after the last; `long_run` is the design's long-run
    /// variance per sample [N²], `counts` whether the force counts (a stretch ends where it
    /// does not).
    pub fn observe(
        &mut self,
        force: f64,
        dt: f64,
        long_run: f64,
        counts: bool,
        learning_time: f64,
    ) {
        if !counts {
            *self = Self {
                ratio: self.ratio,
                ..Self::default()
            };
            return;
        }
        let block = windows::averaging_time(dt);
        self.sum += force;
        self.count += 1.0;
        self.span += dt;
        if self.span < block * (1.0 - 1e-9) {
            return;
        }
        let mean = self.sum / self.count;
        let predicted = 6.0 * long_run / self.count;
        (self.sum, self.count, self.span) = (0.0, 0.0, 0.0);
        if self.blocks >= 2.0 && learning_time > 0.0 {
            let second = mean - 2.0 * self.means[0] + self.means[1];
            let observed = second * second / predicted;
            // An envelope: it rises within a block or two and decays over the learning time,
            // so the rare long excursions of a random-walk error are not averaged away.
            let t = if observed > self.ratio {
                block
            } else {
                learning_time
            };
            let w = block / (t + block);
            self.ratio = (self.ratio + w * (observed - self.ratio)).clamp(1.0, MAX_SCATTER_RATIO);
        }
        self.means = [mean, self.means[0]];
        self.blocks = (self.blocks + 1.0).min(2.0);
    }

    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        v.f64(&mut self.sum)?;
        v.f64(&mut self.count)?;
        v.f64(&mut self.span)?;
        v.f64(&mut self.means[0])?;
        v.f64(&mut self.means[1])?;
        v.f64(&mut self.blocks)?;
        v.f64(&mut self.ratio)?;
        if V::LOADING
            && !(self.sum.is_finite()
                && self.means.iter().all(|m| m.is_finite())
                && (0.0..=f64::MAX).contains(&self.count)
                && (0.0..=f64::MAX).contains(&self.span)
                && [0.0, 1.0, 2.0].contains(&self.blocks)
                && (1.0..=MAX_SCATTER_RATIO).contains(&self.ratio))
        {
            return Err("estimator state: ESO force scatter is unreachable".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{rngs::StdRng, SeedableRng};
    use rand_distr::{Distribution, Normal};

    /// A 2 ms host and the brush plant's design there: 42 N of long-run error per sample.
    const DT: f64 = 2.0e-3;
    const LONG_RUN: f64 = 1800.0;

    /// The largest ratio over 3 s of quasi-static F̂ = 1 kN + `drift`·t + white error of the
    /// design's size (seed `seed`) + `bump` (N, over t in [from, to)).
    fn peak_ratio(seed: u64, drift: f64, bump: (f64, f64, f64)) -> f64 {
        let mut s = ForceScatter::default();
        let mut rng = StdRng::seed_from_u64(seed);
        let noise = Normal::new(0.0, LONG_RUN.sqrt()).unwrap();
        let mut peak: f64 = 1.0;
        for k in 0..1500 {
            let t = k as f64 * DT;
            let b = if (bump.0..bump.1).contains(&t) {
                bump.2
            } else {
                0.0
            };
            let f = 1000.0 + drift * t + noise.sample(&mut rng) + b;
            s.observe(f, DT, LONG_RUN, true, 1.0);
            peak = peak.max(s.ratio);
        }
        peak
    }

    #[test]
    fn a_steady_drift_through_the_stretch_reads_as_the_white_error_alone() {
        // A force drifting at 100 N/s through the stretch (the yaw settling after a steering
        // step; 59 N over a 1 s mean read a ratio of 190 with a fast-minus-slow difference)
        // cancels in the second difference. White error of the design's size alone peaks at
        // 3.3 (median) and 6.2 (largest) over these 40 seeds: the envelope of a χ²₁; bound 8.
        for seed in 0..40 {
            let white = peak_ratio(seed, 0.0, (0.0, 0.0, 0.0));
            let drift = peak_ratio(seed, 100.0, (0.0, 0.0, 0.0));
            assert!(
                (drift - white).abs() <= 1e-6 * white,
                "seed {seed}: {drift} vs {white}"
            );
            assert!(white <= 8.0, "seed {seed}: {white}");
        }
    }

    #[test]
    fn an_excursion_within_one_block_raises_the_ratio() {
        // A held torque's error makes F̂ excursions of 200–300 N for 30–50 ms
        // (docs/method.md#eso-noise-learning): 250 N for 40 ms must read far above white
        // error's 8 (smallest peak over these seeds: 73).
        for seed in 0..40 {
            let peak = peak_ratio(seed, 0.0, (1.5, 1.54, 250.0));
            assert!(peak >= 20.0, "seed {seed}: {peak}");
        }
    }
}
