//! Segmented fusion of the AUKF and rack-force estimates (paper Section 4.1.2).
//!
//! Segments on |δ|: below θ_low the AUKF, above θ_high the rack force, in between the
//! average (the paper's hard switch, the default), weighted by the sources' inverse
//! variances unless `varianceWeightedBlend` is off (see [`variance_weighted`]). The optional
//! smooth blend ramps the rack weight linearly from 0 at θ_low to 1 at θ_high. Both read |δ|
//! through a play (backlash) operator of width `angleHysteresis`: the smooth weight is
//! continuous in |δ| (no jump at any boundary), and neither chatters while |δ| dithers by
//! less than the hysteresis.
//!
//! Deviation (docs/method.md#segment-hysteresis): the paper's switch reads the raw |δ|.
//! Through the play operator each threshold is a Schmitt trigger: rising it switches at θ
//! exactly, as printed ("less than 2.78°" is the AUKF, "between 2.78° and 3.2°" the
//! average), falling at θ − h. A level held at exactly θ_low is therefore the band, whatever
//! the δ noise or the actuator's overshoot. `angleHysteresis` = 0 gives the printed switch.
//!
//! The fused 1-σ combines the sources' 1-σ as independent errors plus their disagreement
//! (see [`fuse`]); its validity rule is [`fused`], and the published `valid` adds the σ
//! limits ([`published`]).

use super::params::Params;
use super::signals::{Segment, Source};
use super::state_io::StateVisitor;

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
    /// The play operator's state, in its serialized order.
    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), String> {
        v.f64(&mut self.play)?;
        v.bool(&mut self.primed)
    }

    pub fn weigh(&mut self, abs_delta: f64, p: &Params) -> Weighting {
        let half = 0.5 * p.angle_hysteresis;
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
        let span = p.angle_high - p.angle_low;
        let w = if span > 0.0 {
            ((angle - p.angle_low) / span).clamp(0.0, 1.0)
        } else if angle >= p.angle_high {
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
    if abs_delta < p.angle_low {
        Weighting {
            w_rack: 0.0,
            segment: Segment::Aukf,
        }
    } else if abs_delta > p.angle_high {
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

/// The hard switch's band weight from the sources' σ: w_rack = σ_a²/(σ_a² + σ_r²), the
/// minimum-variance combination of two independent estimates.
///
/// Deviation (`varianceWeightedBlend`, default on; docs/method.md#variance-weighted-blend):
/// the paper averages because "it may be difficult to distinguish between their respective
/// accuracies"; each source here carries its own 1-σ, so the better one gets the larger
/// weight. Only the hard switch's average is replaced; the AUKF and rack segments and the
/// smooth ramp are unchanged.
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
/// own σ's say one of them is biased, so the blend must not read as confident
/// (docs/method.md#variance-weighted-blend).
pub fn fuse(aukf: Source, rack: Source, w: &Weighting) -> Source {
    let wr = w.w_rack;
    let wa = 1.0 - wr;
    let disagreement = wa * wr * (aukf.mu - rack.mu).powi(2);
    Source {
        mu: wa * aukf.mu + wr * rack.mu,
        std: ((wa * aukf.std).powi(2) + (wr * rack.std).powi(2) + disagreement).sqrt(),
        valid: fused(wa, wr, &aukf, &rack),
    }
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
