//! Every rule that decides whether an input, a source or the published μ counts as valid:
//! input sanity, the AUKF's excitation gate, the recovery timers, the rack path's
//! quasi-static test, the table monitor's veto on the rack μ, the fused source's validity
//! (with the two paths' consistency) and the σ limits of the published μ.

use super::fusion::Source;
use super::params::Params;
use super::signals::Inputs;
use super::table_monitor::TableMonitor;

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

/// Why the AUKF may not move μ this sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hold {
    /// v_x below `minSpeed`, standstill or reversing: slip quantities are undefined.
    Speed,
    /// ‖R^{-1/2} H 1‖ below `minSensitivity`: the measurement barely depends on μ.
    Sensitivity,
    /// Friction utilisation below `minTireUtilisation`: a physical tire is in its linear
    /// range, where the force does not depend on μ at all.
    Utilisation,
}

/// The AUKF's excitation gate (the paper has none: docs/method.md#excitation-gate).
/// Friction utilisation is measured at the vehicle level,
/// sqrt(a_x² + a_y²)/(μ̂ g) with μ̂ the current mean estimate: it needs no tire model, and
/// it is exactly what a μ-scaled plant ("force" mode, set minTireUtilisation = 0) does not
/// need. Using μ̂ means a μ over-estimate under-reads utilisation, so the gate errs on the
/// side of holding.
pub fn aukf_excitation(
    p: &Params,
    v_x: f64,
    sensitivity: f64,
    a_x: f64,
    a_y: f64,
    mu_hat: f64,
) -> Result<(), Hold> {
    if v_x.is_nan() || v_x < p.min_speed || v_x <= 0.0 {
        return Err(Hold::Speed);
    }
    if sensitivity.is_nan() || sensitivity < p.min_sensitivity {
        return Err(Hold::Sensitivity);
    }
    let utilisation = a_x.hypot(a_y) / (mu_hat.max(p.mu_min) * p.gravity);
    if utilisation.is_nan() || utilisation < p.min_tire_utilisation {
        return Err(Hold::Utilisation);
    }
    Ok(())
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

/// When the ESO force is the quasi-static force a rack table stores (the `rackQuasiStatic*`
/// parameters, already converted to rack units).
///
/// Deviation (the paper inverts the table whenever |δ| is large; docs/method.md#rack-quasi-static):
/// the tables are calibrated by slow δ sweeps, F_μ(δ; v) at Ẍ_r ≈ 0, and the ESO lags the
/// true force while the actuator accelerates or stops the rack. The force counts only while
/// |Ẋ_r| and the running ESO innovation are small, and only after that has held for the
/// observer's own settling allowance (the transient's force error must decay first).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuasiStaticLimits {
    /// Largest |Ẋ_r| [m/s].
    pub rack_speed: f64,
    /// Largest running mean of the normalized innovation squared per channel (1 on
    /// consistent data).
    pub innovation: f64,
}

impl QuasiStaticLimits {
    pub fn from_params(p: &Params) -> Self {
        Self {
            rack_speed: p.rack_quasi_static_rate / p.rack_to_wheel_ratio,
            innovation: p.rack_quasi_static_innovation,
        }
    }

    /// The rack is slow and the ESO's running innovation small this sample.
    pub fn admit(&self, rack_speed: f64, innovation_mean: f64) -> bool {
        rack_speed.abs() <= self.rack_speed && innovation_mean <= self.innovation
    }
}

/// The yaw-rate derivative is trusted after this many filter time constants of sane
/// input (e⁻⁵ of a start-up transient left).
const YAW_SETTLE_TIME_CONSTANTS: f64 = 5.0;

/// The filtered yaw acceleration has settled after sane input resumed.
pub fn yaw_settled(recovery: &RecoveryTimer, p: &Params) -> bool {
    recovery.sane_for >= YAW_SETTLE_TIME_CONSTANTS * p.yaw_acc_filter_time
}

/// The rack force may be inverted: the car does not reverse and the ESO force is the
/// quasi-static one the tables store.
pub fn rack_usable(vehicle_speed: f64, quasi_static: bool) -> bool {
    vehicle_speed >= 0.0 && quasi_static
}

/// The rack μ counts only while the table monitor does not suspect the table, and, with
/// `rackTableCheck` or under a held-input ESO design, only once the monitor has checked the
/// table against the car (docs/method.md#table-monitor): a held-input design's force noise
/// leaves the monitor too weak to find another car's table before the rack μ is used
/// (docs/method.md#held-input).
pub fn rack_trusted(
    supported: bool,
    monitor: &TableMonitor,
    held_design: bool,
    p: &Params,
) -> bool {
    let check_required = p.rack_table_check || held_design;
    supported && !monitor.suspect() && (monitor.checked || !check_required)
}

/// Two valid sources that differ by more than this many σ of their difference contradict
/// each other: two independent unbiased estimates do so with probability 4.6 %
/// (docs/method.md#cross-path-consistency).
pub const CONSISTENCY_SIGMAS: f64 = 2.0;

/// A fused μ is valid when every source with non-zero weight is, and, where both have
/// weight, they agree within [`CONSISTENCY_SIGMAS`] of their combined 1-σ: one of two
/// contradicting estimates is biased, and the weights cannot say which.
pub fn fused(w_aukf: f64, w_rack: f64, aukf: &Source, rack: &Source) -> bool {
    let consistent = w_aukf == 0.0
        || w_rack == 0.0
        || (aukf.mu - rack.mu).abs() <= CONSISTENCY_SIGMAS * aukf.std.hypot(rack.std);
    (w_aukf == 0.0 || aukf.valid) && (w_rack == 0.0 || rack.valid) && consistent
}

/// The published `valid`: the fused source is valid, the inputs have recovered, and its
/// 1-σ is inside both limits, absolute and relative to μ̂ (the paper's ±10 % claim needs
/// 2σ inside it; docs/method.md#validity-limits).
pub fn published(fused_valid: bool, recovered: bool, mu: f64, std: f64, p: &Params) -> bool {
    fused_valid && recovered && std <= p.max_valid_std && std <= p.max_valid_rel_std * mu
}
