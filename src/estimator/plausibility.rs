//! Vehicle plausibility: is the car in the quasi-steady motion the estimator's models
//! describe? (docs/method.md#plausibility-gate)
//!
//! Both paths assume it: the AUKF's 3-DOF model with small-angle slips and quasi-static
//! loads, and the rack tables, calibrated in steady cornering. In a spin or a drift neither
//! holds, so neither path may learn or be valid there.
//!
//! The gate needs no μ and no tire model (it cannot lock on the estimate). From the
//! measured β and δ, and two per-sample violations low-passed, it checks:
//! - |β| ≤ [`SIDESLIP_MAX`]: beyond it the slip kinematics leave the small-angle range;
//! - the sideslip rate β̇ = a_y/v_x − r: |β̇| ≤ [`SIDESLIP_RATE_MAX`] (a_y ≈ v_x·r in
//!   quasi-steady motion; a car that slides sideways breaks it). The rate is formed per
//!   sample and then low-passed: a ratio of separately low-passed a_y and v_x would lag a
//!   change of speed and read a rate the car never had;
//! - no yaw beyond the bicycle model: r lies between 0 and [`YAW_EXCESS`] × the
//!   neutral-steer yaw rate v_x δ / L, of the current steering or lagged by [`YAW_LAG`];
//!   how far r lies outside that band, low-passed, stays below [`YAW_MARGIN`].
//!   Understeer (the front saturating) is where μ shows and is
//!   never rejected; a yaw rate beyond the steering (oversteer) or against it (a
//!   countersteered slide) is.
//!
//! After a violation the car must be plausible for `recoveryTime` before either path may
//! learn or be valid again.

use super::params::Params;
use super::signals::Inputs;
use super::state_io::StateVisitor;
use super::validity::RecoveryTimer;

/// Largest |β| [rad] (11.5°): a production car's sideslip stays below about 6° up to the
/// limit; the low-speed kinematic sideslip b/L·δ reaches 8° at 15° of steering.
pub const SIDESLIP_MAX: f64 = 0.2;
/// Largest |a_y/v_x − r| [rad/s] (14°/s): a 0.5 Hz lane change at 4 m/s² needs under
/// 0.1 rad/s; a spin at 14 m/s with a_y 1.7 m/s² against v_x·r = 11 m/s² reads 0.66 rad/s.
pub const SIDESLIP_RATE_MAX: f64 = 0.25;
/// Yaw rate allowed beyond the neutral-steer yaw rate: a factor and an offset [rad/s]. An
/// understeering car stays below 1×; 1.5× and 0.15 rad/s leave room for the lag error of
/// a 0.5 Hz steering sine and the yaw overshoot of a steering step.
pub const YAW_EXCESS: f64 = 1.5;
pub const YAW_MARGIN: f64 = 0.15;
/// The yaw response's lag behind δ [s], a first-order stand-in for the bicycle model's
/// yaw dynamics (time constant about 0.1–0.2 s for a car at 30–110 km/h).
pub const YAW_LAG: f64 = 0.15;
/// Below this speed [m/s] β̇ and the yaw check are undefined; the excitation gate holds
/// the estimate there anyway.
const MIN_SPEED: f64 = 1.0;

/// Which check failed (for logging and tests).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Implausible {
    Sideslip,
    SideslipRate,
    /// The yaw rate is beyond the steering's, or against it.
    YawRate,
}

/// The gate's state: the low-passed sideslip rate and yaw excess, the lagged neutral-steer
/// yaw rate, and the time the motion has been plausible.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Plausibility {
    sideslip_rate: f64,
    yaw_excess: f64,
    yaw_reference: f64,
    primed: bool,
    plausible: RecoveryTimer,
}

impl Plausibility {
    /// One sample `dt` after the last; returns the failed check, if any.
    pub fn update(&mut self, p: &Params, u: &Inputs, dt: f64) -> Result<(), Implausible> {
        let tau = p.load_transfer_filter_time;
        let v = u.vehicle_speed;
        let neutral = v * u.front_wheel_angle / (p.cg_to_front_axle + p.cg_to_rear_axle);
        // Below MIN_SPEED (standstill, reversing) the rate and the yaw check are undefined:
        // the filters hold, and only |β| is checked.
        if v >= MIN_SPEED {
            if !self.primed {
                self.yaw_reference = neutral;
            }
            self.yaw_reference += dt / (YAW_LAG + dt) * (neutral - self.yaw_reference);
            let rate = u.lateral_acceleration / v - u.yaw_rate;
            let excess = yaw_excess(u.yaw_rate, neutral, self.yaw_reference);
            // A new start takes the sample as it is.
            let w = if self.primed { dt / (tau + dt) } else { 1.0 };
            self.sideslip_rate += w * (rate - self.sideslip_rate);
            self.yaw_excess += w * (excess - self.yaw_excess);
            self.primed = true;
        }
        let verdict = self.check(u.sideslip_angle, v);
        self.plausible.observe(verdict.is_ok(), dt);
        // The low-pass keeps a glitch from tripping the gate; once tripped, the filters
        // start again from the next sample, and `recoveryTime` is the only wait.
        self.primed &= verdict.is_ok();
        verdict
    }

    fn check(&self, sideslip: f64, speed: f64) -> Result<(), Implausible> {
        if sideslip.abs() > SIDESLIP_MAX {
            return Err(Implausible::Sideslip);
        }
        if speed < MIN_SPEED {
            return Ok(());
        }
        if self.sideslip_rate.abs() > SIDESLIP_RATE_MAX {
            return Err(Implausible::SideslipRate);
        }
        if self.yaw_excess > YAW_MARGIN {
            return Err(Implausible::YawRate);
        }
        Ok(())
    }

    /// The motion has been plausible for `recoveryTime`.
    pub fn settled(&self, p: &Params) -> bool {
        self.plausible.recovered(p)
    }

    /// Time the motion has been plausible.
    pub fn timer(&self) -> &RecoveryTimer {
        &self.plausible
    }

    /// Unusable input: the filters start again from the next sample.
    pub fn restart(&mut self) {
        self.primed = false;
        self.plausible.observe(false, 0.0);
    }

    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        let mut words = [self.sideslip_rate, self.yaw_excess, self.yaw_reference];
        v.f64s(&mut words)?;
        [self.sideslip_rate, self.yaw_excess, self.yaw_reference] = words;
        v.bool(&mut self.primed)?;
        v.f64(&mut self.plausible.sane_for)?;
        if V::LOADING && !(words.iter().all(|w| w.is_finite()) && self.plausible.sane_for >= 0.0) {
            return Err("estimator state: plausibility filters are not finite".into());
        }
        Ok(())
    }
}

/// How far the yaw rate `r` lies outside the band between 0 and [`YAW_EXCESS`] × the
/// neutral-steer yaw rate of the current (`neutral`) or the lagged (`lagged`) steering.
fn yaw_excess(r: f64, neutral: f64, lagged: f64) -> f64 {
    let (now, then) = (YAW_EXCESS * neutral, YAW_EXCESS * lagged);
    let low = now.min(then).min(0.0);
    let high = now.max(then).max(0.0);
    (low - r).max(r - high).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steady cornering of a bicycle model: r = v δ / (L (1 + K v²)), a_y = v r, small β.
    fn cornering(v: f64, delta: f64, understeer: f64) -> Inputs {
        let p = Params::default();
        let l = p.cg_to_front_axle + p.cg_to_rear_axle;
        let r = v * delta / (l * (1.0 + understeer * v * v));
        Inputs {
            front_wheel_angle: delta,
            vehicle_speed: v,
            lateral_acceleration: v * r,
            yaw_rate: r,
            sideslip_angle: 0.02,
            ..Inputs::default()
        }
    }

    fn run(
        u: impl Fn(f64) -> Inputs,
        seconds: f64,
    ) -> (Plausibility, Vec<Result<(), Implausible>>) {
        let p = Params::default();
        let mut g = Plausibility::default();
        let n = (seconds / 1e-3) as usize;
        let out = (0..n)
            .map(|k| g.update(&p, &u(k as f64 * 1e-3), 1e-3))
            .collect();
        (g, out)
    }

    #[test]
    fn steady_and_understeering_cornering_is_plausible() {
        let p = Params::default();
        for (v, delta, k) in [(8.3, 0.2, 0.0), (14.0, 0.05, 0.002), (30.0, 0.01, 0.005)] {
            let (g, out) = run(|_| cornering(v, delta, k), 1.0);
            assert!(out.iter().all(|o| o.is_ok()), "{v} m/s, δ {delta}");
            assert!(g.settled(&p));
        }
    }

    /// A 0.5 Hz, 4 m/s² steering sine at 30 km/h with the yaw rate lagging δ by 25°: the
    /// lag is within the yaw check's allowance.
    #[test]
    fn a_lagging_steering_sine_is_plausible() {
        let v = 8.33;
        let w = std::f64::consts::PI;
        let lag = 25.0_f64.to_radians();
        let (_, out) = run(
            |t| {
                let mut u = cornering(v, 0.0, 0.0);
                let l = 2.6;
                let delta = 4.0 * l / (v * v) * (w * t).sin();
                u.front_wheel_angle = delta;
                u.yaw_rate = 4.0 / v * (w * t - lag).sin();
                u.lateral_acceleration = v * u.yaw_rate;
                u
            },
            4.0,
        );
        // After the first second: the reference filter starts at rest, the lagged r does not.
        assert!(
            out[1000..].iter().all(|o| o.is_ok()),
            "{:?}",
            out.iter().find(|o| o.is_err())
        );
    }

    /// The spin of the independent plant: β 49°, a_y 1.7 m/s² against v_x·r = 11 m/s².
    #[test]
    fn a_spin_is_rejected_and_recovery_waits() {
        let p = Params::default();
        let mut spin = cornering(14.0, -0.05, 0.0);
        spin.yaw_rate = 11.0 / 14.0;
        spin.lateral_acceleration = 1.7;
        spin.sideslip_angle = 0.86;
        let (_, out) = run(|_| spin, 0.1);
        assert!(out.iter().all(|o| *o == Err(Implausible::Sideslip)));
        // Without the β input (a car that does not measure it, β = 0), the rate check fires.
        spin.sideslip_angle = 0.0;
        let (_, out) = run(|_| spin, 0.2);
        assert!(out[100..].iter().all(|o| o.is_err()), "{:?}", out[150]);
        // Back to plausible motion: settled only after recoveryTime.
        let mut g = Plausibility::default();
        for _ in 0..100 {
            let _ = g.update(&p, &spin, 1e-3);
        }
        let good = cornering(14.0, 0.02, 0.0);
        let mut settled_after = None;
        for k in 0..1000 {
            let _ = g.update(&p, &good, 1e-3);
            if g.settled(&p) {
                settled_after = Some((k + 1) as f64 * 1e-3);
                break;
            }
        }
        let t = settled_after.expect("recovers");
        assert!(t >= p.recovery_time - 1e-9, "settled after {t} s");
    }

    /// Oversteer: yaw rate twice the neutral-steer value with a_y consistent (a car turning
    /// in more than its steering asks, the rear letting go).
    #[test]
    fn oversteer_beyond_the_bicycle_model_is_rejected() {
        let mut u = cornering(20.0, 0.03, 0.0);
        u.yaw_rate *= 2.5;
        u.lateral_acceleration = u.vehicle_speed * u.yaw_rate;
        let (_, out) = run(|_| u, 1.0);
        assert_eq!(*out.last().unwrap(), Err(Implausible::YawRate));
    }

    /// A countersteered slide without a β input: the car yaws left at 0.5 rad/s with the
    /// wheels steered right, a_y = v_x·r (the rate check alone would pass it).
    #[test]
    fn yaw_against_the_steering_is_rejected() {
        let mut u = cornering(14.0, -0.05, 0.0);
        u.yaw_rate = 0.5;
        u.lateral_acceleration = u.vehicle_speed * u.yaw_rate;
        u.sideslip_angle = 0.0;
        let (_, out) = run(|_| u, 0.5);
        assert_eq!(*out.last().unwrap(), Err(Implausible::YawRate));
    }

    /// A steering step whose yaw rate follows at once (the test fixtures' idealized car):
    /// the current steering explains it, so the lagged reference raises no alarm.
    #[test]
    fn a_yaw_rate_that_follows_a_steering_step_at_once_is_plausible() {
        let (_, out) = run(
            |t| cornering(15.0, if t < 0.5 { -0.07 } else { 0.07 }, 0.0),
            1.0,
        );
        assert!(
            out.iter().all(|o| o.is_ok()),
            "{:?}",
            out.iter().position(|o| o.is_err())
        );
    }
}
