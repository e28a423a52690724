//! The input rules: the limits beyond which an input is garbage, the usable tick, the
//! recovery timer that holds validity off after unusable input, and the yaw-rate
//! derivative's settling on it. The rules of each path sit with the path: the AUKF's
//! excitation gate in [`super::aukf`], the rack's quasi-static test in
//! [`super::rack::observer`], the table monitor's veto in [`super::rack::monitor`], the
//! fused source's and the published validity in [`super::fusion`].

use super::params::Params;
use super::signals::Inputs;

/// Limits beyond which an input is treated as garbage, not as a driving state: |δ| > 1 rad,
/// |v| > 100 m/s, |a| > 50 m/s², |r| > 10 rad/s, |β| > 1 rad, |ω| > 1000 rad/s,
/// |θ_m| > 10⁴ rad, |X_r| > 1 m, |T_m| > 10³ N·m. Each is several times the physical range
/// (docs/method.md#hostile-input).
const ANGLE_LIMIT: f64 = 1.0;
const SPEED_LIMIT: f64 = 100.0;
const ACCEL_LIMIT: f64 = 50.0;
const YAW_RATE_LIMIT: f64 = 10.0;
const WHEEL_SPEED_LIMIT: f64 = 1000.0;
const MOTOR_ANGLE_LIMIT: f64 = 1.0e4;
const RACK_POSITION_LIMIT: f64 = 1.0;
pub const MOTOR_TORQUE_LIMIT: f64 = 1.0e3;

fn within(x: f64, limit: f64) -> bool {
    x.abs() <= limit // false for NaN
}

/// A motor torque sample passes the input check.
pub fn motor_torque_is_sane(t_m: f64) -> bool {
    within(t_m, MOTOR_TORQUE_LIMIT)
}

/// A tick length the observers accept: finite and positive, clamped to the
/// `internalStepSize` range [1e-4, 1e-2] s.
pub fn usable_tick(dt: f64) -> Option<f64> {
    (dt.is_finite() && dt > 0.0).then(|| dt.clamp(1.0e-4, 1.0e-2))
}

/// Every input is finite and physically plausible.
pub fn inputs_are_sane(u: &Inputs) -> bool {
    within(u.front_wheel_angle, ANGLE_LIMIT)
        && within(u.vehicle_speed, SPEED_LIMIT)
        && within(u.longitudinal_acceleration, ACCEL_LIMIT)
        && within(u.lateral_acceleration, ACCEL_LIMIT)
        && within(u.yaw_rate, YAW_RATE_LIMIT)
        && within(u.sideslip_angle, ANGLE_LIMIT)
        && u.wheel_speed.iter().all(|&w| within(w, WHEEL_SPEED_LIMIT))
        && within(u.motor_angle, MOTOR_ANGLE_LIMIT)
        && within(u.rack_position, RACK_POSITION_LIMIT)
        && motor_torque_is_sane(u.motor_torque)
}

/// Time since the inputs were last unusable; validity waits `recoveryTime` of sane input.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RecoveryTimer {
    pub sane_for: f64,
}

impl RecoveryTimer {
    pub fn observe(&mut self, sane: bool, dt: f64) {
        self.sane_for = if sane { self.sane_for + dt } else { 0.0 };
    }

    pub fn recovered(&self, p: &Params) -> bool {
        self.sane_for >= p.recovery_time
    }
}

/// The yaw-rate derivative is trusted after this many filter time constants of sane
/// input (e⁻⁵ of a start-up transient left).
const YAW_SETTLE_TIME_CONSTANTS: f64 = 5.0;

/// The filtered yaw acceleration has settled after sane input resumed.
pub fn yaw_settled(recovery: &RecoveryTimer, p: &Params) -> bool {
    recovery.sane_for >= YAW_SETTLE_TIME_CONSTANTS * p.yaw_acc_filter_time
}
