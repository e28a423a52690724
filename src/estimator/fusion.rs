//! Segmented fusion of the AUKF and rack-force estimates (paper Section 4.1.2) and the
//! validity gate (method notes §7).
//!
//! Segments on |δ|: below θ_low the AUKF, above θ_high the rack force, in between the
//! average (the paper's hard switch, the default), weighted by the sources' inverse
//! variances unless `varianceWeightedBlend` is off (deviation, see [`variance_weighted`]).
//! The optional smooth blend ramps the rack weight linearly from 0 at θ_low to 1 at
//! θ_high. Both are driven through a play
//! (backlash) operator of width `angleHysteresis`: the smooth weight is continuous in |δ|
//! (no jump at any boundary), and neither chatters while |δ| dithers by less than the
//! hysteresis.
//!
//! Deviation: the paper's hard switch reads the raw |δ|. S2's first level (2.78°) sits
//! exactly on θ_low, so δ noise switched segments many times a second (docs/experiments.md
//! finding 6). Through the play operator each threshold becomes a Schmitt trigger: rising
//! it switches at θ exactly, as printed ("less than 2.78°" is the AUKF, "between 2.78° and
//! 3.2°" the average), falling at θ − h. A level held at exactly θ_low is therefore the
//! band, whatever the δ noise or the actuator's overshoot; with the trigger centred on θ
//! (θ ± h/2) S2's level was the band only because the step overshoot crossed θ_low + h/2.
//! `angleHysteresis` = 0 gives the printed switch exactly.
//!
//! Validity: a source counts only where it has weight; every source with non-zero weight
//! must be valid for the fused μ to be valid. The fused 1-σ combines the sources'
//! 1-σ as independent errors plus their disagreement (see [`fuse`]).

use super::params::Params;
use super::{Inputs, Segment};

/// Limits beyond which an input is treated as garbage, not as a driving state: |δ| > 1 rad,
/// |v| > 100 m/s, |a| > 50 m/s², |r| > 10 rad/s, |β| > 1 rad, |ω| > 1000 rad/s,
/// |θ_m| > 10⁴ rad, |X_r| > 1 m, |T_m| > 10³ N·m. Each is several times the physical range.
const ANGLE_LIMIT: f64 = 1.0;
const SPEED_LIMIT: f64 = 100.0;
const ACCEL_LIMIT: f64 = 50.0;
const YAW_RATE_LIMIT: f64 = 10.0;
const WHEEL_SPEED_LIMIT: f64 = 1000.0;
const MOTOR_ANGLE_LIMIT: f64 = 1.0e4;
const RACK_POSITION_LIMIT: f64 = 1.0;
const MOTOR_TORQUE_LIMIT: f64 = 1.0e3;

fn within(x: f64, limit: f64) -> bool {
    x.abs() <= limit // false for NaN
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
        && within(u.motor_torque, MOTOR_TORQUE_LIMIT)
}

/// Why the AUKF may not move μ this sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hold {
    /// v_x below `minSpeed`, standstill or reversing: slip quantities are undefined.
    Speed,
    /// max column norm of H below `minSensitivity`: the measurement barely depends on μ.
    Sensitivity,
    /// Friction utilisation below `minTireUtilisation`: a physical tire is in its linear
    /// range, where the force does not depend on μ at all.
    Utilisation,
}

/// The AUKF's excitation gate. Friction utilisation is measured at the vehicle level,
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
    if v_x.is_nan() || v_x < p.v_min || v_x <= 0.0 {
        return Err(Hold::Speed);
    }
    if sensitivity.is_nan() || sensitivity < p.min_sensitivity {
        return Err(Hold::Sensitivity);
    }
    let utilisation = a_x.hypot(a_y) / (mu_hat.max(p.mu_min) * p.gravity);
    if utilisation.is_nan() || utilisation < p.min_saturation {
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
        self.sane_for >= p.hold_timeout
    }
}

/// Rack weight w ∈ [0, 1] and the segment it reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weighting {
    pub w_rack: f64,
    pub segment: Segment,
}

/// Segment selection, with the play operator's state for the smooth blend.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SegmentSelector {
    /// Play-operator output: follows |δ| with a backlash of ±hysteresis/2.
    pub play: f64,
    pub primed: bool,
}

impl SegmentSelector {
    pub fn weigh(&mut self, abs_delta: f64, p: &Params) -> Weighting {
        let half = 0.5 * p.hysteresis;
        self.play = if self.primed {
            self.play.clamp(abs_delta - half, abs_delta + half)
        } else {
            abs_delta
        };
        self.primed = true;
        // The play's upper edge: equals |δ| while rising, so a threshold is crossed upwards
        // at exactly θ (the paper's inequalities) and downwards at θ − h.
        let angle = self.play + half;
        if !p.smooth_blend {
            return hard_switch(angle, p);
        }
        let span = p.theta_high - p.theta_low;
        let w = if span > 0.0 {
            ((angle - p.theta_low) / span).clamp(0.0, 1.0)
        } else if angle >= p.theta_high {
            1.0
        } else {
            0.0
        };
        let segment = if w <= 0.0 {
            Segment::Aukf
        } else if w >= 1.0 {
            Segment::Rack
        } else {
            Segment::Blend
        };
        Weighting { w_rack: w, segment }
    }
}

/// The paper's hard switch on the play operator's |δ|: AUKF below θ_low, rack above
/// θ_high, the average between.
fn hard_switch(abs_delta: f64, p: &Params) -> Weighting {
    if abs_delta < p.theta_low {
        Weighting {
            w_rack: 0.0,
            segment: Segment::Aukf,
        }
    } else if abs_delta > p.theta_high {
        Weighting {
            w_rack: 1.0,
            segment: Segment::Rack,
        }
    } else {
        Weighting {
            w_rack: 0.5,
            segment: Segment::Blend,
        }
    }
}

/// One source's estimate for fusion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Source {
    pub mu: f64,
    pub std: f64,
    pub valid: bool,
}

/// The hard switch's band weight from the sources' σ: w_rack = σ_a²/(σ_a² + σ_r²), the
/// minimum-variance combination of two independent estimates.
///
/// Deviation (`varianceWeightedBlend`, default on): the paper averages because "it may be
/// difficult to distinguish between their respective accuracies"; each source here carries
/// its own 1-σ, so the better one gets the larger weight. S2's 2.78° level sits in the band
/// (docs/method.md): on μ = 0.32 the AUKF read +10.4 % (σ 11 %) and the rack +0.5 % (σ 7 %),
/// and the plain average published the AUKF's bias at half strength. Only the hard switch's
/// average is replaced; the AUKF and rack segments and the smooth ramp are unchanged.
pub fn variance_weighted(w: Weighting, aukf: &Source, rack: &Source, p: &Params) -> Weighting {
    if p.smooth_blend || !p.variance_weighted_blend || w.segment != Segment::Blend {
        return w;
    }
    let (va, vr) = (aukf.std * aukf.std, rack.std * rack.std);
    // Both σ zero or not finite: nothing to weigh them by; the paper's average.
    let w_rack = if (va + vr).is_finite() && va + vr > 0.0 {
        va / (va + vr)
    } else {
        0.5
    };
    Weighting {
        w_rack,
        segment: Segment::Blend,
    }
}

/// Fused μ, its 1-σ and validity.
///
/// The σ of the weighted mean adds the sources' disagreement, w_a w_r (μ_a − μ_r)² (the
/// spread term of a two-component mixture): two methods that disagree by more than their
/// own σ's say one of them is biased, so the blend must not read as confident. On a
/// peak-scaled (physical) tire near saturation the AUKF read 0.52 on a 0.32 road with σ 0.03
/// while the rack read 0.31; without this term the blend was published as valid, 30 % off.
pub fn fuse(aukf: Source, rack: Source, w: &Weighting) -> Source {
    let wr = w.w_rack;
    let wa = 1.0 - wr;
    let disagreement = wa * wr * (aukf.mu - rack.mu).powi(2);
    Source {
        mu: wa * aukf.mu + wr * rack.mu,
        std: ((wa * aukf.std).powi(2) + (wr * rack.std).powi(2) + disagreement).sqrt(),
        valid: (wa == 0.0 || aukf.valid) && (wr == 0.0 || rack.valid),
    }
}
