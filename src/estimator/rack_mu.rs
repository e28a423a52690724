//! The rack path's μ: table inversions averaged over the current quasi-static stretch, and
//! the 1-σ of that average (method notes §6; docs/method.md, rack tables).
//!
//! Deviation (the paper publishes each sample's inversion): the ESO force error is 27 N
//! (1-σ, hil sensor noise) but correlated over only ~3 ms, and the force a table stores is
//! quasi-static, so a mean over `AVERAGING_TIME` keeps ≈ 3 N of it. Measured through the FMU
//! (force plant, S1 hil, μ 0.32, 11.11°): rack μ mean |error| 6.0 % → 0.8 % (it was noise,
//! the bias was −0.001), valid samples > 10 % off 1150 → 0.

use super::state_io::{StateReader, StateWriter};

/// Averaging time [s]: 0.1 s cuts the ESO noise ≈ 9× in σ (its long-run variance is ≈ 2.2
/// × P⁺, and an exponential mean over 100 samples keeps 1/199 of that); short against a
/// change of road, and the ESO itself needs 46 ms to count as settled after a transient.
pub const AVERAGING_TIME: f64 = 0.1;

/// Running mean of the inverted μ since the rack force last became usable: a plain mean
/// while that is shorter than [`AVERAGING_TIME`] (so the first sample after a gap is not
/// mixed with a stale μ), exponential after.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RackMuAverage {
    pub mu: f64,
    /// 1-σ of `mu`.
    pub std: f64,
    /// Σ of the squared sample weights in `mu` (1/n for a plain mean of n): the share of one
    /// sample's noise variance the mean keeps, had the samples been independent.
    weight_sq: f64,
    /// How long the rack force has been usable without a break [s].
    since: f64,
}

impl RackMuAverage {
    pub fn new(mu: f64, std: f64) -> Self {
        Self {
            mu,
            std,
            weight_sq: 1.0,
            since: 0.0,
        }
    }

    /// The evidence paused (transient, not identifiable): `mu` and `std` are held, the next
    /// usable sample starts a new mean.
    pub fn interrupt(&mut self) {
        self.since = 0.0;
    }

    /// Adds one inversion `mu` with sensitivity `dmu_dforce` [1/N]. `force_var` is the ESO's
    /// one-sample error variance P⁺ [N²], `force_long_run_var` its long-run variance (Σ of
    /// the error's autocovariance, [N²]), `table_error` the table's own 1-σ force error [N].
    pub fn update(
        &mut self,
        mu: f64,
        dmu_dforce: f64,
        force_var: f64,
        force_long_run_var: f64,
        table_error: f64,
        dt: f64,
    ) {
        let w = dt / (self.since + dt).min(AVERAGING_TIME);
        self.mu += w * (mu - self.mu);
        self.weight_sq = (1.0 - w).powi(2) * self.weight_sq + w * w;
        self.since += dt;
        // Correlated noise: a mean keeps long-run variance × Σw², but never more than one
        // sample's own variance. The table's own error does not average away.
        let noise_var = force_var.min(force_long_run_var * self.weight_sq);
        self.std = dmu_dforce.abs() * (noise_var + table_error * table_error).sqrt();
    }

    pub fn save(&self, w: &mut StateWriter) {
        w.f64s(&[self.mu, self.std, self.weight_sq, self.since]);
    }

    /// Refuses a state the average cannot reach: μ outside the clamp [`mu_min`, `mu_max`]
    /// every inversion passes through, a negative or non-finite σ, Σw² outside (0, 1] or a
    /// negative time. (Found by tests/hardening_state.rs: a crafted μ of 1e300 survived the
    /// mean and made muStd NaN.)
    pub fn load(&mut self, r: &mut StateReader, mu_min: f64, mu_max: f64) -> Result<(), String> {
        let mut v = [0.0; 4];
        r.f64s(&mut v)?;
        let [mu, std, weight_sq, since] = v;
        if !(mu >= mu_min && mu <= mu_max) {
            return Err(format!(
                "estimator state: rack mu {mu} outside [{mu_min}, {mu_max}]"
            ));
        }
        if !(std >= 0.0
            && std.is_finite()
            && weight_sq > 0.0
            && weight_sq <= 1.0
            && since >= 0.0
            && since.is_finite())
        {
            return Err(format!("estimator state: rack mean (sigma {std}, weights {weight_sq}, age {since}) is unreachable"));
        }
        *self = Self {
            mu,
            std,
            weight_sq,
            since,
        };
        Ok(())
    }
}
