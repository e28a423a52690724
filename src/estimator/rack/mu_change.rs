//! μ-change detection on the rack path: when the road's μ changes, or the car leaves the
//! steady cornering the tables hold, the rack average must restart, not lag its way over
//! (docs/method.md#mu-change).
//!
//! No estimator knows of a μ step before its signals show it; these tests bound how long a
//! stale rack μ can stay valid after one (the detection window, docs/method.md#mu-change).
//! - [`JumpTest`]: a short mean of the table inversions against the rack average. A
//!   departure beyond [`JUMP_SIGMAS`] of its noise (the larger of the ESO design's and the
//!   departure's own recent spread) and beyond `maxValidRelStd`·μ̄ restarts the average,
//!   which stays invalid for [`REARM_TIME`] while the ESO force settles.
//! - [`SteadyCornering`]: the tables store the steady cornering force, so an inversion counts
//!   only while a_y ≈ v_x·r (v_x·β̇ = a_y − v_x·r). After a μ drop the car slides, after a
//!   steering step it is still turning in: either way the rack force is not the table's.

use super::windows::short_mean_weight;
use crate::estimator::params::Params;
use crate::estimator::signals::Inputs;
use crate::estimator::state_io::StateVisitor;
use crate::estimator::validity::RecoveryTimer;

/// A departure counts as a change beyond this many σ of the short mean's noise: Gaussian
/// noise exceeds 4 σ with probability 6e-5, about once per 30 s of samples correlated
/// over [`SHORT_MEAN`](super::windows::SHORT_MEAN), and each false alarm costs only [`REARM_TIME`] of validity.
pub const JUMP_SIGMAS: f64 = 4.0;

/// Time constant [s] of the departure's own mean square: long against a change (one change
/// adds at most its square × dt/SPREAD_TIME), long enough to learn force noise the ESO
/// design does not know of (a plant whose steering adds 30–50 Hz force content).
pub const SPREAD_TIME: f64 = 1.0;

/// Validity held off after a detected change [s]: the ESO's settling allowance (five error
/// time constants, 46 ms at the default design), so the restarted average holds no sample
/// of the force's transition.
pub const REARM_TIME: f64 = 0.05;

/// Largest |a_y − v_x r| [m/s²] (low-passed over [`SIDESLIP_FILTER_TIME`]) at which the car
/// corners steadily enough for the tables: the larger of [`STEADY_CORNERING_FLOOR`] and the
/// share of |a_y| that [`steady_cornering_limit`] allows. The floor: a steady turn reads only
/// the hil IMU and gyro biases (0.02 + 0.001·v_x, ≤ 0.05 at 110 km/h) and the filtered noise
/// (≈ 0.01); a 1 m/s² per s ramp ≈ 0.03 at 50 km/h.
pub const STEADY_CORNERING_FLOOR: f64 = 0.07;

/// The share of a lateral mismatch (a_y − v_x r)/a_y by which the rack force is not yet its
/// steady value: about 0.3 in a turn-in at the segment threshold (2.78°), about 0.7 in a car
/// sliding after a μ drop; the limit takes the middle (docs/method.md#mu-change).
pub const TRANSIENT_FORCE_SHARE: f64 = 0.5;

/// The share of |a_y| allowed while the rack μ's relative sensitivity |dμ/dF|·|F|/μ is not
/// yet known (3 %: the turn-in at 2.78°, where the curves lie closest).
pub const STEADY_CORNERING_SHARE: f64 = 0.03;

/// The steady-cornering limit [m/s²] at lateral acceleration `a_y` for a rack μ whose
/// relative sensitivity to the force is `sensitivity` (0: unknown): the mismatch at which the
/// force's transient error, [`TRANSIENT_FORCE_SHARE`] of it, moves μ by `maxValidRelStd`.
/// Where the curves lie close (a small angle) μ is several times as sensitive as the force
/// and the limit tight; on a saturated road far apart, and the limit loose.
pub fn steady_cornering_limit(p: &Params, a_y: f64, sensitivity: f64) -> f64 {
    let share = if sensitivity > 0.0 {
        p.max_valid_rel_std / (TRANSIENT_FORCE_SHARE * sensitivity)
    } else {
        STEADY_CORNERING_SHARE
    };
    STEADY_CORNERING_FLOOR.max(share * a_y.abs())
}

/// Low-pass time constant [s] of a_y − v_x r: cuts the hil IMU and gyro noise (0.065 m/s² per
/// sample at 50 km/h) ≈ 6× at 1 ms and lags a turn-in by less than its own decay.
pub const SIDESLIP_FILTER_TIME: f64 = 0.02;

/// An estimate `mu` has left its recent mean `mean` by more than `maxValidRelStd` of it: a
/// move that large takes a valid μ most of the way out of ±10 %, so whatever caused it (a
/// change of road, a model-error burst) must settle before the estimate is valid again.
pub fn departed(p: &Params, mu: f64, mean: f64) -> bool {
    (mu - mean).abs() > p.max_valid_rel_std * mean
}

/// An exponential mean's update with weight `w`: the new mean and Σ of the squared sample
/// weights (the share of one sample's noise variance the mean keeps for independent samples).
pub fn mean_update(mean: f64, weight_sq: f64, x: f64, w: f64) -> (f64, f64) {
    (mean + w * (x - mean), (1.0 - w).powi(2) * weight_sq + w * w)
}

/// Noise variance [N²] of a mean with Σw² `weight_sq` of correlated ESO force errors: the
/// long-run variance × Σw², never more than one sample's own variance `force_var`.
pub fn mean_noise_variance(force_var: f64, force_long_run_var: f64, weight_sq: f64) -> f64 {
    force_var.min(force_long_run_var * weight_sq)
}

/// The short mean of the inversions and the re-arm timer.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JumpTest {
    /// Short mean of the inverted μ and its Σw².
    short: f64,
    short_weight_sq: f64,
    primed: bool,
    /// Mean square of the departure while no change was detected [1].
    spread: f64,
    /// Time left before the restarted average may be valid [s].
    rearm: f64,
}

impl JumpTest {
    /// Adds an inversion `mu` (sensitivity `dmu_dforce` [1/N], the ESO's one-sample variance
    /// and its long-run variance as the short mean sees it,
    /// `ObserverDesign::force_short_run_variance` [N²]) and tests it against the rack average
    /// `average` (before this sample).
    /// Returns true when a change is detected: the caller restarts the average.
    #[allow(clippy::too_many_arguments)]
    pub fn observe(
        &mut self,
        p: &Params,
        mu: f64,
        average: f64,
        dmu_dforce: f64,
        force_var: f64,
        force_short_run_var: f64,
        dt: f64,
    ) -> bool {
        if self.rearm > 0.0 {
            self.rearm = (self.rearm - dt).max(0.0);
            self.primed = false;
            return false;
        }
        if !self.primed {
            (self.short, self.short_weight_sq, self.primed) = (mu, 1.0, true);
            return false;
        }
        let w = short_mean_weight(dt);
        (self.short, self.short_weight_sq) = mean_update(self.short, self.short_weight_sq, mu, w);
        let noise = mean_noise_variance(force_var, force_short_run_var, self.short_weight_sq);
        let design = dmu_dforce * dmu_dforce * noise;
        let departure = self.short - average;
        let changed = departure.abs() > JUMP_SIGMAS * design.max(self.spread).sqrt()
            && departed(p, self.short, average);
        if changed {
            self.rearm = REARM_TIME;
            self.primed = false;
        } else {
            self.spread += dt / (SPREAD_TIME + dt) * (departure * departure - self.spread);
        }
        changed
    }

    /// The rack μ evidence paused: the short mean starts again with the next inversion.
    pub fn interrupt(&mut self) {
        self.primed = false;
    }

    /// A detected change is still settling: the rack μ may not be valid.
    pub fn rearming(&self) -> bool {
        self.rearm > 0.0
    }

    /// The dynamic state, in its serialized order; a loaded state must be reachable.
    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        v.f64(&mut self.short)?;
        v.f64(&mut self.short_weight_sq)?;
        v.bool(&mut self.primed)?;
        v.f64(&mut self.spread)?;
        v.f64(&mut self.rearm)?;
        // The short mean is one of clamped inversions, inside [0, 2] (the muMin/muMax ranges),
        // and so the departure's square is at most 4.
        if V::LOADING
            && !((0.0..=2.0).contains(&self.short)
                && (0.0..=4.0).contains(&self.spread)
                && (0.0..=1.0).contains(&self.short_weight_sq)
                && (0.0..=REARM_TIME).contains(&self.rearm))
        {
            return Err(format!(
                "estimator state: rack jump test (mean {}, weights {}, spread {}, re-arm {}) is unreachable",
                self.short, self.short_weight_sq, self.spread, self.rearm
            ));
        }
        Ok(())
    }
}

/// Low-passed a_y − v_x r, the test of steady cornering, and how long it has held.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SteadyCornering {
    sideslip_acceleration: f64,
    primed: bool,
    steady: RecoveryTimer,
}

impl SteadyCornering {
    /// One sample `dt` after the last; returns whether |a_y − v_x r| has been within `limit`
    /// ([`steady_cornering_limit`]) for [`REARM_TIME`] (the turn-in's last, small force
    /// error decays meanwhile).
    pub fn update(&mut self, u: &Inputs, dt: f64, limit: f64) -> bool {
        let a = u.sideslip_acceleration();
        self.sideslip_acceleration = if self.primed {
            let w = dt / (SIDESLIP_FILTER_TIME + dt);
            self.sideslip_acceleration + w * (a - self.sideslip_acceleration)
        } else {
            a
        };
        self.primed = true;
        self.steady
            .observe(self.sideslip_acceleration.abs() <= limit, dt);
        self.holds()
    }

    /// Whether the last [`SteadyCornering::update`] found the car cornering steadily.
    pub fn holds(&self) -> bool {
        self.steady.sane_for >= REARM_TIME
    }

    /// Unusable input: the filter starts again from the next sample.
    pub fn restart(&mut self) {
        self.primed = false;
    }

    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        v.f64(&mut self.sideslip_acceleration)?;
        v.bool(&mut self.primed)?;
        v.f64(&mut self.steady.sane_for)?;
        if V::LOADING
            && !(self.sideslip_acceleration.is_finite()
                && self.steady.sane_for >= 0.0
                && self.steady.sane_for.is_finite())
        {
            return Err("estimator state: steady-cornering filter is unreachable".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1.0e-3;

    /// Feeds `n` samples of `mu` against a fixed average with one-sample ESO noise of
    /// 27 N (hil) at |dμ/dF| = 5e-4, the long-run variance 2.2× that (the short mean's own
    /// reads 3.0× at hil); returns the sample index of the first alarm.
    fn first_alarm(t: &mut JumpTest, mu: f64, average: f64, n: usize) -> Option<usize> {
        first_alarm_at(t, mu, average, n, DT)
    }

    /// [`first_alarm`] at sample interval `dt`.
    fn first_alarm_at(t: &mut JumpTest, mu: f64, average: f64, n: usize, dt: f64) -> Option<usize> {
        let p = Params::default();
        let var = 27.0_f64.powi(2);
        (0..n).find(|_| t.observe(&p, mu, average, 5.0e-4, var, 2.2 * var, dt))
    }

    #[test]
    fn a_step_of_mu_is_detected_within_a_few_samples_and_rearms() {
        // 0.85 → 0.2 against the old average: 4 σ of the short mean's noise is ≈ 0.013 and
        // the floor 0.05·0.85 = 0.04, so the first departure past the floor alarms; it must
        // within 10 samples (10 ms) of the step.
        let mut t = JumpTest::default();
        assert_eq!(first_alarm(&mut t, 0.85, 0.85, 100), None);
        let at = first_alarm(&mut t, 0.2, 0.85, 100).expect("no alarm");
        assert!(at < 10, "alarm after {at} samples");
        assert!(t.rearming());
        // Re-armed after REARM_TIME: no alarm while rearming, then quiet on the new road.
        assert_eq!(first_alarm(&mut t, 0.2, 0.2, 200), None);
        assert!(!t.rearming());
    }

    #[test]
    fn an_alternating_burst_at_20_ms_does_not_alarm_a_step_does() {
        // A 20 ms interval-mean ESO as on the test plant at 30 km/h, μ 0.85: P⁺ 89 N, a
        // long-run σ of 42 N for the short mean, its error alternating in sign from sample to
        // sample; a burst of ±190 N (2.1 σ of P⁺) at |dμ/dF| 9.4e-4 is ±0.18 in μ, which a
        // one-sample short mean tested against 4 × 9.4e-4 × 42 N = 0.16 takes for a change.
        let p = Params::default();
        let (var, long_run, dmu) = (89.0_f64.powi(2), 42.3_f64.powi(2), 9.4e-4);
        let dt = 0.02;
        let mut t = JumpTest::default();
        let alternating = |k: usize, a: f64| 0.85 + if k.is_multiple_of(2) { a } else { -a };
        let quiet = (0..100)
            .position(|k| t.observe(&p, alternating(k, 0.025), 0.85, dmu, var, long_run, dt));
        let burst =
            (0..3).position(|k| t.observe(&p, alternating(k, 0.18), 0.85, dmu, var, long_run, dt));
        assert_eq!((quiet, burst), (None, None));
        // A step 0.85 → 0.7 (−18 %, ≈ 160 N) alarms within two samples.
        let mut t = JumpTest::default();
        assert_eq!(first_alarm_at(&mut t, 0.85, 0.85, 50, dt), None);
        let at = first_alarm_at(&mut t, 0.7, 0.85, 10, dt).expect("no alarm");
        assert!(at < 2, "alarm after {at} samples");
    }

    #[test]
    fn a_40_hz_force_burst_does_not_restart_the_mean_a_step_does() {
        // The second plant's ESO force carries 30–50 Hz bursts (hil, docs/method.md#mu-change):
        // 180 N at 40 Hz for 0.1 s, at μ 0.85 and |dμ/dF| = 0.85 / 1300 N, is ±0.118 in μ. The
        // 20 ms short mean departs by at most 0.036 (the burst's first lobe), under the 5 %
        // floor (0.0425); a 10 ms one by 0.059, and alarmed 7 ms into the burst. A step to 0.7
        // still alarms within 10 samples.
        let p = Params::default();
        let (var, dmu) = (27.0_f64.powi(2), 0.85 / 1300.0);
        let mut t = JumpTest::default();
        let burst = (0..1100).position(|k| {
            let time = k as f64 * DT;
            let swing = if time >= 1.0 {
                180.0 * dmu * (2.0 * std::f64::consts::PI * 40.0 * time).sin()
            } else {
                0.0
            };
            t.observe(&p, 0.85 + swing, 0.85, dmu, var, 2.2 * var, DT)
        });
        assert_eq!(burst, None);
        let step = (0..50).position(|_| t.observe(&p, 0.7, 0.85, dmu, var, 2.2 * var, DT));
        assert!(
            step.is_some_and(|k| k < 10),
            "step alarm after {step:?} samples"
        );
    }

    #[test]
    fn a_change_below_the_validity_floor_never_alarms() {
        // 4 % of μ: below maxValidRelStd (5 %), it cannot take a valid μ out of ±10 %.
        let mut t = JumpTest::default();
        first_alarm(&mut t, 0.5, 0.5, 10);
        assert_eq!(first_alarm(&mut t, 0.52, 0.5, 1000), None);
    }

    #[test]
    fn the_steady_cornering_limit_follows_the_sensitivity() {
        let p = Params::default();
        // Unknown sensitivity: 3 % of a_y; μ 3.75× as sensitive as the force (2.78°): 2.7 %;
        // 1× (a saturated 0.32 road): 10 %; never below the floor.
        assert!((steady_cornering_limit(&p, 3.0, 0.0) - 0.09).abs() < 1e-12);
        assert!((steady_cornering_limit(&p, 3.0, 3.75) - 3.0 * 0.05 / 1.875).abs() < 1e-12);
        assert!((steady_cornering_limit(&p, 3.0, 1.0) - 0.3).abs() < 1e-12);
        assert_eq!(
            steady_cornering_limit(&p, 0.5, 3.75),
            STEADY_CORNERING_FLOOR
        );
    }

    #[test]
    fn steady_cornering_reads_the_sideslip_rate() {
        let mut s = SteadyCornering::default();
        let mut u = Inputs {
            vehicle_speed: 13.9,
            yaw_rate: 0.25,
            lateral_acceleration: 13.9 * 0.25,
            ..Inputs::default()
        };
        // Steady only after REARM_TIME of it.
        assert!(!s.update(&u, DT, 0.1));
        assert!((0..60).any(|_| s.update(&u, DT, 0.1)));
        // Sliding: a_y 0.4 m/s² below v_x r (a car after a μ drop), past a 0.1 m/s² limit
        // within 30 ms.
        u.lateral_acceleration -= 0.4;
        let n = (0..100)
            .position(|_| !s.update(&u, DT, 0.1))
            .expect("never flagged");
        assert!(n < 30, "flagged after {n} samples");
    }
}
