//! Every averaging span on the rack path at sample interval `dt`, in one place: the ESO's
//! design derives the long-run variance each mean of F̂_e sees from these spans, and the means
//! themselves (the rack μ's average, the μ-change test's short mean, the table monitor's
//! pre-means and rate window) run over the same ones. Beyond a 10 ms host (5 ms for the rack μ)
//! each span grows to hold a fewest number of samples ([`sample_hold::span`]).

use crate::estimator::sample_hold;

/// Averaging time [s]: 0.1 s cuts the ESO noise ≈ 9× in σ (its long-run variance is ≈ 2.5
/// × P⁺, and an exponential mean over 100 samples keeps 1/199 of that); short against a
/// change of road, and the ESO itself needs 46 ms to count as settled after a transient.
pub const AVERAGING_TIME: f64 = 0.1;

/// Fewest samples the averaging time spans: at a 20 ms host 0.1 s is 5 samples, too few for
/// the design's variances to describe the mean's error, and its σ under-reads it
/// (docs/method.md#rack-averaging; the 20 ms cases of the robustness campaign,
/// results/robustness.md).
pub const MIN_SAMPLES: f64 = 20.0;

/// The averaging time [s] at sample interval `dt`: [`AVERAGING_TIME`], or [`MIN_SAMPLES`]
/// intervals at a host step beyond 5 ms. A restarted mean counts only once it spans the
/// whole of it: before, a few correlated ESO samples are most of it, and its σ rests on the
/// ESO design's one-sample noise alone (docs/method.md#mu-change).
pub fn averaging_time(dt: f64) -> f64 {
    sample_hold::span(AVERAGING_TIME, MIN_SAMPLES, dt)
}

/// Time constant [s] of the short mean: several correlation times of the ESO error (≈ 3 ms)
/// keep its noise near the long-run variance, it passes 0.20 of a 40 Hz force swing (0.37
/// at 10 ms), so a plant whose steering adds 30–50 Hz force content does not restart the
/// rack mean (docs/method.md#mu-change), and a step of μ still shows in it within ≈ 10 ms.
pub const SHORT_MEAN: f64 = 0.02;

/// Fewest samples the short mean spans. Beyond a 10 ms host [`SHORT_MEAN`] holds fewer than
/// two samples (one at 20 ms), and its noise is the ESO's one-sample error. That error
/// alternates from sample to sample at long intervals (lag-1 correlation −0.6 to −0.8 at
/// 20 ms), so a one-sample mean takes a single ±2σ force sample for a change
/// (docs/method.md#mu-change). Two samples cancel most of the alternation.
pub const MIN_SHORT_SAMPLES: f64 = 2.0;

/// The short mean's weight at sample interval `dt`: dt over its span, [`SHORT_MEAN`] or
/// [`MIN_SHORT_SAMPLES`] intervals beyond a 10 ms host ([`sample_hold::span`]), at most 1.
pub fn short_mean_weight(dt: f64) -> f64 {
    (dt / sample_hold::span(SHORT_MEAN, MIN_SHORT_SAMPLES, dt)).min(1.0)
}

/// Time constant [s] of the matched pre-mean of δ and F̂_e. δ's own noise (0.017° at the
/// hil preset) is as large as the whole coincident region at 110 km/h; read raw, it flips
/// the fold sign near δ = 0 and biases the region's samples toward small |δ|. The mean cuts
/// it ≈ 7× at 1 ms; both signals pass the same filter, so a slow steer does not open a lag
/// between them (the curves are near linear in δ there).
pub const PRE_MEAN: f64 = 0.05;

/// Time constant [s] of the slower mean of F̂_e that, against the pre-mean, measures the
/// force's rate: (F̄_fast − F̄_slow) / (SLOW_MEAN − PRE_MEAN) for a ramp, at any sample
/// interval (an exponential mean lags a ramp by its time constant less one interval).
pub const SLOW_MEAN: f64 = 0.15;

/// Length [s] of the window of the second rate test, a least-squares slope
/// ([`RateWindow`](super::steady::RateWindow)). The exponential pair never forgets: after a
/// slow settling its tail holds the settling's own rise (the slow mean's time constant is the
/// yaw's), so it reads a rate several times the true one well after the yaw has settled and
/// delays the evidence; the window forgets all before it (the settling turn-in test of
/// `super::steady`). The slope's noise falls as the length^1.5; 0.3 s is about the shortest
/// window whose noise at the hil preset and 1 ms stays below the pair's.
pub const RATE_WINDOW: f64 = 0.3;

/// Blocks the rate window is kept in: the window is this many whole blocks and the one
/// being filled (0.30–0.35 s at 1 ms), a few sums each, so the state has a fixed size
/// whatever the host step.
pub const RATE_BLOCKS: usize = 6;

/// Fewest samples the pre-mean spans. Beyond a 10 ms host [`PRE_MEAN`] holds fewer than five
/// (2.5 at 20 ms), and the pair's rate carries about twice
/// [`RATE_LIMIT`](super::steady::RATE_LIMIT) of its own noise (2σ): the rate test, widened by
/// it, then passes a turn-in for steady, whose residuals dilute z
/// (docs/method.md#held-input). Five samples bring the noise to half the limit.
pub const MIN_PRE_MEAN_SAMPLES: f64 = 5.0;

/// The pre-mean's and the slow mean's time constants at sample interval `dt` [s]:
/// [`PRE_MEAN`], or [`MIN_PRE_MEAN_SAMPLES`] intervals beyond a 10 ms host, and three times
/// that ([`SLOW_MEAN`]). The slow mean's is also the time the pair's rate test must hold
/// before a sample is evidence, so both means, and the rate between them, describe a stretch
/// that was steady throughout. The rate test alone passes at every turning point of an
/// oscillating force (a double lane change, where the force leads δ) and, by chance, on
/// single samples of a steering step's ringing ESO force; either can push z past the
/// monitor's flag on a table that fits (the steps and double-lane-change cases of the
/// robustness campaign, results/robustness.md).
pub fn pair_means(dt: f64) -> (f64, f64) {
    let fast = sample_hold::span(PRE_MEAN, MIN_PRE_MEAN_SAMPLES, dt);
    if fast == PRE_MEAN {
        (PRE_MEAN, SLOW_MEAN)
    } else {
        (fast, fast * (SLOW_MEAN / PRE_MEAN))
    }
}

/// Samples at interval `dt` in the rate window's [`RATE_BLOCKS`] whole blocks: a block closes
/// once it spans [`RATE_WINDOW`] / [`RATE_BLOCKS`]
/// ([`RateWindow::add`](super::steady::RateWindow::add)).
pub fn window_samples(dt: f64) -> usize {
    let block = RATE_WINDOW / RATE_BLOCKS as f64;
    RATE_BLOCKS * ((block / dt) * (1.0 - 1e-9)).ceil() as usize
}

/// Variance of the difference of two exponential means, with time constants `fast` and `slow`
/// [s], of white error with long-run variance `long_run` per sample `dt` apart (density
/// `long_run`·dt): L·dt·(1/(2T_f) + 1/(2T_s) − 2/(T_f + T_s)).
pub fn mean_difference_variance(long_run: f64, dt: f64, fast: f64, slow: f64) -> f64 {
    let shape = 0.5 / fast + 0.5 / slow - 2.0 / (fast + slow);
    long_run * dt * shape
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_averaging_time_spans_twenty_samples_beyond_a_5_ms_host() {
        // Up to 5 ms (tick sums a few ulps over the step included) the 0.1 s mean; beyond,
        // MIN_SAMPLES intervals.
        for dt in [
            1e-3,
            2e-3,
            0.005,
            5.0 * 1e-3 + 1e-18,
            0.001 + 0.001 + 0.001 + 0.001 + 0.001,
        ] {
            assert_eq!(averaging_time(dt), AVERAGING_TIME, "{dt}");
        }
        assert!((averaging_time(0.01) - 0.2).abs() < 1e-15);
        assert!((averaging_time(0.02) - 0.4).abs() < 1e-15);
    }

    #[test]
    fn the_short_mean_spans_two_samples_beyond_a_10_ms_host() {
        // Up to 10 ms (tick sums a few ulps over it included) dt / SHORT_MEAN; at 20 ms two
        // samples.
        let ten = (0..10).fold(0.0, |sum, _| sum + 0.001);
        for dt in [1e-3, 2e-3, 0.005, 0.01, ten] {
            assert_eq!(short_mean_weight(dt), (dt / SHORT_MEAN).min(1.0), "{dt}");
        }
        assert_eq!(short_mean_weight(0.02), 0.5);
    }
}
