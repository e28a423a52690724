//! The rack path's μ: table inversions averaged over the current quasi-static stretch, and
//! the 1-σ of that average (paper Section 3.3.2).
//!
//! Deviation (the paper publishes each sample's inversion; docs/method.md#rack-averaging):
//! the ESO force error is 27 N (1-σ, hil sensor noise) but correlated over only ~3 ms, and
//! the force a table stores is quasi-static, so a mean over `AVERAGING_TIME` keeps ≈ 3 N of
//! it. Its 1-σ: docs/method.md#rack-sigma. A change of μ, or a car that leaves steady
//! cornering, restarts the mean ([`mu_change`], docs/method.md#mu-change).

use super::inversion::TableInversion;
use super::mu_change::{self, JumpTest, SteadyCornering};
use super::observer::{rack_usable, RackForceObserver};
use super::table::RackTable;
use super::windows::averaging_time;
use crate::estimator::params::Params;
use crate::estimator::signals::Inputs;
use crate::estimator::state_io::StateVisitor;

/// How far `mu` lies beyond the table's outermost curves `curves` (0 within them). There μ
/// is the outermost bracket's secant extrapolated, along a curve no calibration saw: the
/// whole distance counts as 1-σ, so a valid μ lies within 5 % of the calibrated range
/// (docs/method.md#table-extrapolation).
fn beyond_calibration(mu: f64, curves: &[f64]) -> f64 {
    match (curves.first(), curves.last()) {
        (Some(&lo), Some(&hi)) => (lo - mu).max(mu - hi).max(0.0),
        _ => 0.0,
    }
}

/// Largest σ a loaded state may carry (see `visit_state`).
const MAX_STD: f64 = 1.0e3;

/// Running mean of the inverted μ since the rack force last became usable: a plain mean
/// while that is shorter than [`AVERAGING_TIME`](super::windows::AVERAGING_TIME) (so the first sample after a gap is not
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
    /// Detects a change of the inverted μ against `mu`.
    jump: JumpTest,
    /// Whether the car corners as steadily as the tables' calibration did.
    steady: SteadyCornering,
    /// |dμ/dF|·|F|/μ of the last inversion (0 before the first): how much more sensitive μ
    /// is than the force, which sets the steady-cornering limit.
    sensitivity: f64,
}

impl RackMuAverage {
    pub fn new(mu: f64, std: f64) -> Self {
        Self {
            mu,
            std,
            weight_sq: 1.0,
            since: 0.0,
            jump: JumpTest::default(),
            steady: SteadyCornering::default(),
            sensitivity: 0.0,
        }
    }

    /// The evidence paused (transient, not identifiable): `mu` and `std` are held, the next
    /// usable sample starts a new mean.
    pub fn interrupt(&mut self) {
        self.since = 0.0;
        self.jump.interrupt();
    }

    /// Whether the car cornered as steadily as the tables' calibration at the last
    /// [`RackMuAverage::observe`].
    pub fn cornering_steadily(&self) -> bool {
        self.steady.holds()
    }

    /// Unusable input: the mean is interrupted and the steady-cornering filter restarts.
    pub fn hold(&mut self) {
        self.interrupt();
        self.steady.restart();
    }

    /// Adds one inversion `mu` with sensitivity `dmu_dforce` [1/N]. `force_var` is the ESO's
    /// one-sample error variance P⁺ [N²], `force_long_run_var` its long-run variance as this
    /// mean sees it (`ObserverDesign::force_long_run_variance`, [N²]), `table_error` the
    /// table's own 1-σ force error [N].
    pub fn update(
        &mut self,
        mu: f64,
        dmu_dforce: f64,
        force_var: f64,
        force_long_run_var: f64,
        table_error: f64,
        dt: f64,
    ) {
        let w = dt / (self.since + dt).min(averaging_time(dt));
        (self.mu, self.weight_sq) = mu_change::mean_update(self.mu, self.weight_sq, mu, w);
        self.since += dt;
        // Correlated noise: a mean keeps long-run variance × Σw², but never more than one
        // sample's own variance. The table's own error does not average away.
        let noise_var =
            mu_change::mean_noise_variance(force_var, force_long_run_var, self.weight_sq);
        self.std = dmu_dforce.abs() * (noise_var + table_error * table_error).sqrt();
    }

    /// Inverts the observed rack force `force` through the table and averages the result
    /// over the current quasi-static stretch; holds the last μ where it is not identifiable,
    /// the car reverses, or the ESO force is not the quasi-static force the tables store
    /// (steering transient, observer not settled, the car not cornering steadily). A detected
    /// change of μ restarts the mean, which is not supported while it re-arms. Returns
    /// whether the rack μ is supported this sample.
    pub fn observe(
        &mut self,
        p: &Params,
        table: &RackTable,
        observer: &RackForceObserver,
        u: &Inputs,
        force: f64,
        dt: f64,
    ) -> bool {
        let d = u.front_wheel_angle;
        // Tables hold F_e at +|δ|; fold the sign so a left and a right turn read alike.
        let folded = if d < 0.0 { -force } else { force };
        let limit = mu_change::steady_cornering_limit(p, u.lateral_acceleration, self.sensitivity);
        let steady = self.steady.update(u, dt, limit);
        let quasi_static = observer.quasi_static() && steady;
        let inverted = if rack_usable(u.vehicle_speed, quasi_static) {
            table.invert(folded, d.abs(), u.vehicle_speed, p.rack_force_resolution)
        } else {
            TableInversion::NotIdentifiable
        };
        match inverted {
            TableInversion::Identified { mu, dmu_dforce } => {
                // Force uncertainty: the ESO's noise as it survives the mean, plus the table's
                // own error (`rackTableForceError`: calibration sweep vs held state and
                // interpolation between the curves), which no averaging removes.
                let (var, long_run) = (
                    observer.force_std().powi(2),
                    observer.force_long_run_variance(),
                );
                let mu = mu.clamp(p.mu_min, p.mu_max);
                self.sensitivity = (dmu_dforce * folded / mu).abs();
                let short_run = observer.force_short_run_variance();
                let changed = self
                    .jump
                    .observe(p, mu, self.mu, dmu_dforce, var, short_run, dt);
                // While re-arming each sample starts the mean again: it publishes the newest
                // inversion, and the mean that counts holds no sample of the transition.
                if changed || self.jump.rearming() {
                    self.since = 0.0;
                }
                self.update(mu, dmu_dforce, var, long_run, p.rack_table_force_error, dt);
                self.std = self
                    .std
                    .hypot(beyond_calibration(self.mu, table.mu_values()));
                !self.jump.rearming() && self.since >= averaging_time(dt)
            }
            TableInversion::NotIdentifiable => {
                self.interrupt();
                false
            }
        }
    }

    /// The dynamic state, in its serialized order. A loaded state the average cannot reach
    /// is refused: μ outside the clamp [`mu_min`, `mu_max`] every inversion passes through, a
    /// negative σ, Σw² outside (0, 1] or a negative time.
    pub fn visit_state<V: StateVisitor>(
        &mut self,
        v: &mut V,
        mu_min: f64,
        mu_max: f64,
    ) -> Result<(), String> {
        v.f64(&mut self.mu)?;
        v.f64(&mut self.std)?;
        v.f64(&mut self.weight_sq)?;
        v.f64(&mut self.since)?;
        self.jump.visit_state(v)?;
        self.steady.visit_state(v)?;
        v.f64(&mut self.sensitivity)?;
        if !V::LOADING {
            return Ok(());
        }
        let (mu, std, weight_sq, since) = (self.mu, self.std, self.weight_sq, self.since);
        if !(mu >= mu_min && mu <= mu_max) {
            return Err(format!(
                "estimator state: rack mu {mu} outside [{mu_min}, {mu_max}]"
            ));
        }
        // σ is at most √muInitialVariance at the start and |dμ/dF| times a force error after;
        // one of 10³ for a μ inside [muMin, muMax] is unreachable, and its square overflows
        // the fused variance.
        if !((0.0..=MAX_STD).contains(&std)
            && self.sensitivity >= 0.0
            && self.sensitivity.is_finite()
            && weight_sq > 0.0
            && weight_sq <= 1.0
            && since >= 0.0
            && since.is_finite())
        {
            return Err(format!("estimator state: rack mean (sigma {std}, weights {weight_sq}, age {since}) is unreachable"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mu_beyond_the_outermost_curves_carries_its_distance_as_sigma() {
        let curves = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0];
        for mu in [0.1, 0.55, 1.0] {
            assert_eq!(beyond_calibration(mu, &curves), 0.0, "{mu}");
        }
        assert!((beyond_calibration(0.07, &curves) - 0.03).abs() < 1e-12);
        assert!((beyond_calibration(1.12, &curves) - 0.12).abs() < 1e-12);
    }
}
