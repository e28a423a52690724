//! The motor torque a host holds over several ticks is not the interval's input
//! (docs/method.md#held-input).
//!
//! The actuator's own controller changes T_m at every one of its ticks; a host that samples
//! at h = n ticks hands over the first tick's T_m and nothing about the n − 1 ticks it held.
//! The ESO's prediction over the interval then carries an input error the sensor-noise
//! design does not state. Its size is observable from the samples themselves: the torque's
//! change between consecutive samples, less the current-sense noise of the two samples,
//! D = E[(T_{k+1} − T_k)²] − 2σ_Tm², is the variance of the held ticks' deviation from the
//! sample. In the worst case that deviation is the same on every held tick (a step right
//! after the sample), and it enters the state as a torque held over the last h − tick of the
//! interval: process noise D · Γ(h − tick) Γ(h − tick)ᵀ ([`super::design`]). Over
//! independent held ticks it would be less; the bound errs on the side of a loose design.
//! A sample that is the interval's mean torque (`motorTorqueIntervalMean`) leaves only each
//! tick's deviation from the mean, for which the same D sets the variance
//! ([`super::design::TorqueSample`]).
//!
//! D is learned as a 1 s mean of ln (ΔT)² (a steering transient's torque ramp moves a log
//! mean little, as in [`super::noise`]) and handed to the design rounded up to a power
//! of two times σ_Tm², checked every [`CHECK_INTERVAL`], so a design is re-solved a few
//! times per run, not per sample. At one tick per sample nothing is held and nothing is
//! learned: a 1 ms host keeps the parameters' design bit for bit.

use super::noise::NOISE_RANGE;
use crate::estimator::state_io::StateVisitor;
use crate::estimator::validity::MOTOR_TORQUE_LIMIT;

/// E[ln z²] for z ~ N(0, 1): ψ(1/2) + ln 2 (a mean of ln ΔT² reads ln D less this).
const LOG_CHI2_1_MEAN: f64 = -1.270_362_845_461_478;

/// Largest excess of one sample's ln ΔT² over the learned mean: a tenfold change (ln 100),
/// so one glitch moves the mean boundedly.
const MAX_LOG_STEP: f64 = 4.605_170_185_988_091;

/// Time the torque change is learned over [s] (a plain mean until then).
pub const LEARNING_TIME: f64 = 1.0;

/// The learned variance is handed to the design at most this often [s].
pub const CHECK_INTERVAL: f64 = 0.1;

/// Largest variance handed to the design, over σ_Tm²: NOISE_RANGE² as for the learned
/// noise (σ 2 N·m at the default 0.02), beyond which the discrete Riccati iteration of a
/// 0.1 s interval no longer converges (a 100 N·m held error stalls it at 10⁶ iterations).
pub const MAX_RATIO: f64 = NOISE_RANGE * NOISE_RANGE;

/// The variance handed to the design is a power of two times σ_Tm², rounded up, so the
/// design's bound is never below the learned D: it moves up as soon as D exceeds it, and down
/// only once D is below it by more than this many octaves: a 1 s log mean of 50 samples at a
/// 20 ms host scatters ±0.3 in ln, 0.45 octaves, and a smaller margin would re-solve the
/// design between neighbouring grid points every few checks.
const DOWN_MARGIN: f64 = 1.5;

/// Learns the held torque's error variance D [N²·m²] from the torque samples of held
/// intervals.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HeldTorque {
    /// Learned mean of ln (ΔT)² between consecutive samples.
    log_mean: f64,
    learned_for: f64,
    since_check: f64,
    /// The variance the design uses (0: none, the parameters' design).
    pub design_var: f64,
}

impl HeldTorque {
    /// The torque changed by `change` over a held interval of `dt`. `noise_var` is the
    /// current-sense noise variance σ_Tm² (the design's own). Returns whether the variance
    /// handed to the design changed.
    pub fn observe(&mut self, change: f64, dt: f64, noise_var: f64) -> bool {
        let w = dt / (self.learned_for + dt).min(LEARNING_TIME);
        let mut sample = (change * change).max(f64::MIN_POSITIVE).ln() - LOG_CHI2_1_MEAN;
        if self.learned_for > 0.0 {
            sample = sample.min(self.log_mean + MAX_LOG_STEP);
        }
        self.log_mean += w * (sample - self.log_mean);
        self.learned_for += dt;
        self.since_check += dt;
        if self.since_check < CHECK_INTERVAL {
            return false;
        }
        self.since_check = 0.0;
        let next = grid(
            self.log_mean.exp() - 2.0 * noise_var,
            noise_var,
            self.design_var,
        );
        let changed = next != self.design_var;
        self.design_var = next;
        changed
    }

    /// The dynamic state. A loaded state the learning cannot reach is refused: the log mean
    /// outside the range of ln ΔT² for sane torques (|T_m| ≤ the input check's limit), a
    /// design variance negative or beyond [`MAX_RATIO`] × `unit` (σ_Tm²), negative or
    /// non-finite times.
    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V, unit: f64) -> Result<(), String> {
        v.f64(&mut self.log_mean)?;
        v.f64(&mut self.learned_for)?;
        v.f64(&mut self.since_check)?;
        v.f64(&mut self.design_var)?;
        let low = f64::MIN_POSITIVE.ln() - LOG_CHI2_1_MEAN;
        let high = (2.0 * MOTOR_TORQUE_LIMIT).powi(2).ln() - LOG_CHI2_1_MEAN;
        if V::LOADING
            && !((low..=high).contains(&self.log_mean)
                && (0.0..=f64::MAX).contains(&self.learned_for)
                && (0.0..=f64::MAX).contains(&self.since_check)
                && (0.0..=MAX_RATIO * unit).contains(&self.design_var))
        {
            return Err("estimator state: held-torque learning out of range".into());
        }
        Ok(())
    }
}

/// Every grid point [`grid`] can return for `unit` (σ_Tm²): 0, then unit·2^k from k = 1 up to
/// [`MAX_RATIO`]·unit, the designs a held host step can be given.
pub fn grid_levels(unit: f64) -> impl Iterator<Item = f64> {
    let octaves = (1..).map(|k| 2f64.powi(k)).take_while(|&r| r < MAX_RATIO);
    std::iter::once(0.0)
        .chain(octaves.map(move |r| unit * r))
        .chain(std::iter::once(unit * MAX_RATIO))
}

/// The grid point for the learned `var` relative to `unit` (σ_Tm²), given the design's
/// `current` one: 0 while the held error is under the current-sense noise the design already
/// has, else unit·2^⌈log₂(var/unit)⌉, kept at `current` while var is at most `current` and
/// not [`DOWN_MARGIN`] octaves below it.
fn grid(var: f64, unit: f64, current: f64) -> f64 {
    if unit.is_nan() || unit <= 0.0 {
        return 0.0;
    }
    let level = (var.max(0.0) / unit).log2();
    if current > 0.0 {
        let now = (current / unit).log2();
        if level <= now && level >= now - DOWN_MARGIN {
            return current;
        }
    }
    if level.is_nan() || level <= 0.0 {
        return 0.0;
    }
    unit * 2f64.powf(level.ceil()).min(MAX_RATIO)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_grid_point_is_a_listed_level() {
        let u = 4e-4;
        let levels: Vec<f64> = grid_levels(u).collect();
        assert_eq!(levels.first(), Some(&0.0));
        assert_eq!(levels.last(), Some(&(MAX_RATIO * u)));
        for k in 0..2000 {
            let var = u * 1.01f64.powi(k) * 1e-3;
            let g = grid(var, u, 0.0);
            assert!(
                levels.contains(&g),
                "grid({var}) = {g} is not a listed level"
            );
        }
    }

    #[test]
    fn grid_bounds_from_above_and_holds_within_the_margin() {
        let u = 4e-4;
        let g = grid(10.0 * u, u, 0.0);
        assert_eq!(g, 16.0 * u);
        assert_eq!(grid(11.0 * u, u, g), g);
        assert_eq!(grid(6.0 * u, u, g), g, "1.4 octaves below: kept");
        assert_eq!(grid(5.0 * u, u, g), 8.0 * u, "1.7 octaves below: down");
        assert_eq!(
            grid(17.0 * u, u, g),
            32.0 * u,
            "above the bound: up at once"
        );
        assert_eq!(grid(0.5 * u, u, 0.0), 0.0);
        assert_eq!(grid(0.3 * u, u, 2.0 * u), 0.0);
        assert_eq!(grid(1e9 * u, u, 0.0), MAX_RATIO * u, "capped");
    }

    #[test]
    fn learns_a_white_torque_change() {
        // ΔT ~ N(0, 0.2²) alternately ±0.2: ln mean of 0.04 → D read as 0.04·e^{1.27}; a
        // Gaussian change reads 0.04 (the χ² correction), checked in the integration test.
        let mut h = HeldTorque::default();
        for k in 0..200 {
            h.observe(if k % 2 == 0 { 0.2 } else { -0.2 }, 0.01, 4e-4);
        }
        assert!(h.design_var > 0.04, "{}", h.design_var);
    }
}
