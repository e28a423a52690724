//! Segment selection: the paper's hard switch, its average band, and the smooth blend with
//! hysteresis (continuous, chatter-free); validity and 1-σ combination.

use RoadAdhesionEstimator::estimator::fusion::{
    fuse, variance_weighted, SegmentSelector, Weighting,
};
use RoadAdhesionEstimator::estimator::signals::Source;
use RoadAdhesionEstimator::estimator::{Params, Segment};

fn deg(d: f64) -> f64 {
    d.to_radians()
}

#[test]
fn hard_switch_uses_the_paper_thresholds_and_averages_between() {
    // Without hysteresis the switch is the paper's exactly.
    let p = Params {
        angle_hysteresis: 0.0,
        ..Params::default()
    };
    let mut s = SegmentSelector::default();
    // Defaults are the paper's 2.78° and 3.2° (to the 1e-5 rad the table stores them).
    assert!((p.angle_low - deg(2.78)).abs() < 1e-5 && (p.angle_high - deg(3.2)).abs() < 1e-5);
    for (angle, w, seg) in [
        (deg(1.0), 0.0, Segment::Aukf),
        (deg(2.77), 0.0, Segment::Aukf),
        (deg(2.79), 0.5, Segment::Blend),
        (deg(3.0), 0.5, Segment::Blend),
        (deg(3.19), 0.5, Segment::Blend),
        (deg(3.21), 1.0, Segment::Rack),
        (deg(11.0), 1.0, Segment::Rack),
    ] {
        assert_eq!(
            s.weigh(angle, &p),
            Weighting {
                w_rack: w,
                segment: seg
            },
            "{angle}"
        );
    }
}

#[test]
fn average_band_gives_the_mean_of_the_two_methods() {
    let w = Weighting {
        w_rack: 0.5,
        segment: Segment::Blend,
    };
    let a = Source {
        mu: 0.8,
        std: 0.04,
        valid: true,
    };
    let r = Source {
        mu: 0.6,
        std: 0.03,
        valid: true,
    };
    let f = fuse(a, r, &w);
    assert!((f.mu - 0.7).abs() < 1e-15);
    // Independent errors plus the disagreement: σ = sqrt(0.25·0.04² + 0.25·0.03² + 0.25·0.2²)
    // = sqrt(0.010625) ≈ 0.1031, so two methods 0.2 apart cannot pass maxValidStd (0.1).
    assert!((f.std - 0.010625f64.sqrt()).abs() < 1e-15);
    assert!(f.std > Params::default().max_valid_std);
    // Agreeing sources keep the independent-error σ: sqrt(0.25·0.04² + 0.25·0.03²) = 0.025.
    let agree = fuse(Source { mu: 0.7, ..a }, Source { mu: 0.7, ..r }, &w);
    assert!((agree.std - 0.025).abs() < 1e-15);
    // 0.2 apart is 4 σ of their difference (√(0.04² + 0.03²) = 0.05): past the 2 σ
    // consistency limit, the blend is not valid; agreeing sources are.
    assert!(!f.valid);
    assert!(agree.valid);
    // At 2 σ (0.1 apart) they still count as consistent, just past it they do not.
    let at = |d: f64| fuse(Source { mu: 0.7 + d, ..a }, Source { mu: 0.7, ..r }, &w).valid;
    assert!(at(0.0999) && !at(0.1001));
}

#[test]
fn validity_requires_every_weighted_source() {
    let good = Source {
        mu: 0.5,
        std: 0.01,
        valid: true,
    };
    let bad = Source {
        valid: false,
        ..good
    };
    let aukf_only = Weighting {
        w_rack: 0.0,
        segment: Segment::Aukf,
    };
    let rack_only = Weighting {
        w_rack: 1.0,
        segment: Segment::Rack,
    };
    let blend = Weighting {
        w_rack: 0.5,
        segment: Segment::Blend,
    };
    assert!(
        fuse(good, bad, &aukf_only).valid,
        "an unweighted rack does not matter"
    );
    assert!(
        fuse(bad, good, &rack_only).valid,
        "an unweighted AUKF does not matter"
    );
    assert!(!fuse(good, bad, &blend).valid && !fuse(bad, good, &blend).valid);
    assert!(!fuse(bad, good, &aukf_only).valid && !fuse(good, bad, &rack_only).valid);
}

#[test]
fn smooth_blend_has_no_jump_anywhere() {
    // Sweep |δ| from 0 to 6° and back in 0.001° steps: the rack weight may change by at
    // most the ramp slope times the step (plus rounding), i.e. it is continuous, and it
    // spans the full 0 → 1 → 0.
    let p = Params {
        smooth_blend: true,
        ..Params::default()
    };
    let mut s = SegmentSelector::default();
    let step = deg(0.001);
    let slope = 1.0 / (p.angle_high - p.angle_low);
    let mut last = s.weigh(0.0, &p).w_rack;
    let (mut lo, mut hi) = (1.0_f64, 0.0_f64);
    let up = (0..=6000).map(|i| i as f64 * step);
    let down = (0..=6000).rev().map(|i| i as f64 * step);
    for a in up.chain(down) {
        let w = s.weigh(a, &p).w_rack;
        assert!(
            (w - last).abs() <= slope * step + 1e-12,
            "jump {last} → {w} at {a}"
        );
        last = w;
        lo = lo.min(w);
        hi = hi.max(w);
    }
    assert_eq!((lo, hi), (0.0, 1.0));
}

/// Sweeps |δ| with `step` from `from` towards `to`; returns the first angle at which the
/// segment becomes `target`.
fn switch_point(
    s: &mut SegmentSelector,
    p: &Params,
    from: f64,
    to: f64,
    step: f64,
    target: Segment,
) -> f64 {
    let n = ((to - from) / step).abs().ceil() as usize;
    let dir = (to - from).signum();
    (0..=n)
        .map(|i| from + dir * i as f64 * step)
        .find(|&a| s.weigh(a, p).segment == target)
        .expect("segment reached")
}

#[test]
fn hysteresis_stops_chatter_and_shifts_the_switching_points() {
    let p = Params {
        smooth_blend: true,
        ..Params::default()
    };
    let h = p.angle_hysteresis;
    let step = deg(0.0005);
    // Mid-band: once a ±h/4 dither (peak-to-peak h/2, inside the play) has pushed the play
    // operator to one edge, the blend weight stays bit-identical: no chatter.
    let mut s = SegmentSelector::default();
    let mid = 0.5 * (p.angle_low + p.angle_high);
    for i in 0..=((mid / step) as usize) {
        s.weigh(i as f64 * step, &p);
    }
    s.weigh(mid + 0.25 * h, &p);
    let w0 = s.weigh(mid - 0.25 * h, &p).w_rack;
    assert!(w0 > 0.0 && w0 < 1.0);
    for k in 0..1000 {
        let d = if k % 2 == 0 { 0.25 * h } else { -0.25 * h };
        assert_eq!(s.weigh(mid + d, &p).w_rack, w0, "chatter at dither {k}");
    }
    // Rising, the rack segment starts at θ_high exactly (the paper's threshold); falling, it
    // ends at θ_high − h: the two switching points differ by the hysteresis (to two steps).
    let mut s = SegmentSelector::default();
    let up = switch_point(&mut s, &p, 0.0, deg(6.0), step, Segment::Rack);
    let down = switch_point(&mut s, &p, deg(6.0), 0.0, step, Segment::Blend);
    assert!(
        (up - down - h).abs() <= 2.0 * step,
        "up {up}, down {down}, h {h}"
    );
    assert!((up - p.angle_high).abs() <= 2.0 * step);
}

#[test]
fn hard_switch_hysteresis_stops_chatter_on_a_threshold() {
    // S2's first level sits on θ_low (docs/method.md#segment-hysteresis). Approached from below and then dithered
    // by ±3·10⁻⁴ rad (the hil preset's 1-σ δ noise, as a worst-case square wave of 3 σ),
    // the hard switch must stay in one segment; with hysteresis 0 it alternates.
    let p = Params::default();
    let mut s = SegmentSelector::default();
    let step = deg(0.0005);
    for i in 0..=((p.angle_low / step) as usize) {
        s.weigh(i as f64 * step, &p);
    }
    let dither = |s: &mut SegmentSelector, p: &Params| {
        (0..1000)
            .map(|k| {
                s.weigh(p.angle_low + if k % 2 == 0 { 9e-4 } else { -9e-4 }, p)
                    .segment
            })
            .collect::<Vec<_>>()
    };
    // The paper's rule at |δ| = θ_low: not "less than 2.78°", so the average band. The first
    // dither above θ_low enters it and the rest (down to θ_low − 9e-4 > θ_low − h) keep it.
    let segs = dither(&mut s, &p);
    assert!(
        segs.iter().all(|&g| g == Segment::Blend),
        "chatter or not the band with hysteresis"
    );
    let paper = Params {
        angle_hysteresis: 0.0,
        ..Params::default()
    };
    let segs = dither(&mut SegmentSelector::default(), &paper);
    assert!(
        segs.contains(&Segment::Aukf) && segs.contains(&Segment::Blend),
        "the paper's switch should chatter"
    );
    // Rising, the blend starts at θ_low and the rack at θ_high, exactly; falling, the blend
    // ends at θ_low − h (to two sweep steps).
    let mut s = SegmentSelector::default();
    let up = switch_point(
        &mut s,
        &p,
        0.0,
        deg(2.0) + p.angle_low,
        step,
        Segment::Blend,
    );
    assert!((up - p.angle_low).abs() <= 2.0 * step, "up {up}");
    let up_rack = switch_point(&mut s, &p, up, deg(6.0), step, Segment::Rack);
    assert!(
        (up_rack - p.angle_high).abs() <= 2.0 * step,
        "rack from {up_rack}"
    );
    let down = switch_point(&mut s, &p, deg(6.0), 0.0, step, Segment::Aukf);
    assert!(
        (down - (p.angle_low - p.angle_hysteresis)).abs() <= 2.0 * step,
        "down {down}"
    );
}

#[test]
fn a_level_held_at_theta_low_is_the_band_despite_an_overshoot() {
    // S2's 2.78° step as the actuator delivers it: rise, ~6 % overshoot (2.95°), settle to
    // 2.78° with ±0.03° noise. The segment after the rise must be the band throughout, and
    // the same without the overshoot: the choice must not hinge on the actuator's transient.
    let p = Params::default();
    for overshoot in [0.06, 0.0] {
        let mut s = SegmentSelector::default();
        let mut segs = Vec::new();
        for k in 0..3000 {
            let t = k as f64 * 1e-3;
            let rise = (t / 0.1).min(1.0);
            let over = if t > 0.1 {
                overshoot * (-(t - 0.1) / 0.05).exp()
            } else {
                0.0
            };
            let noise = 0.03 * if k % 3 == 0 { 1.0 } else { -1.0 };
            let a = deg(2.78 * (rise + over) + if t > 0.1 { noise } else { 0.0 });
            segs.push(s.weigh(a, &p).segment);
        }
        assert!(
            segs[150..].iter().all(|&g| g == Segment::Blend),
            "overshoot {overshoot}"
        );
    }
}

#[test]
fn band_weights_by_inverse_variance() {
    // σ_a = 0.03, σ_r = 0.04: w_rack = 0.03²/(0.03² + 0.04²) = 0.36, and for agreeing sources
    // the fused σ is the minimum-variance σ_a σ_r/√(σ_a² + σ_r²) = 0.024, below either.
    let p = Params::default();
    let a = Source {
        mu: 0.8,
        std: 0.03,
        valid: true,
    };
    let r = Source {
        mu: 0.8,
        std: 0.04,
        valid: true,
    };
    let band = Weighting {
        w_rack: 0.5,
        segment: Segment::Blend,
    };
    let w = variance_weighted(band, &a, &r, &p);
    assert!(
        (w.w_rack - 0.36).abs() < 1e-12 && w.segment == Segment::Blend,
        "{w:?}"
    );
    let f = fuse(a, r, &w);
    assert!(
        (f.std - 0.024).abs() < 1e-12 && f.std < a.std.min(r.std),
        "{f:?}"
    );
    // The S2 μ = 0.32 case (2.78°, sim): AUKF +10.4 % with σ 11.2 %, rack +0.5 % with σ
    // 7.3 % (measured). The weighted mean must sit nearer the rack than the average does.
    let (a32, r32) = (
        Source {
            mu: 0.32 * 1.104,
            std: 0.32 * 0.112,
            valid: true,
        },
        Source {
            mu: 0.32 * 1.005,
            std: 0.32 * 0.073,
            valid: true,
        },
    );
    let f = fuse(a32, r32, &variance_weighted(band, &a32, &r32, &p));
    let avg = fuse(a32, r32, &band);
    assert!(
        (f.mu / 0.32 - 1.0).abs() < 0.04 && (avg.mu / 0.32 - 1.0).abs() > 0.05,
        "{f:?} {avg:?}"
    );
    // Outside the band, with the smooth ramp, or switched off: the weighting is unchanged.
    for (w, q) in [
        (
            Weighting {
                w_rack: 0.0,
                segment: Segment::Aukf,
            },
            p,
        ),
        (
            Weighting {
                w_rack: 1.0,
                segment: Segment::Rack,
            },
            p,
        ),
        (
            band,
            Params {
                smooth_blend: true,
                ..p
            },
        ),
        (
            band,
            Params {
                variance_weighted_blend: false,
                ..p
            },
        ),
    ] {
        assert_eq!(variance_weighted(w, &a, &r, &q), w);
    }
    // No σ to weigh by (both zero): the paper's average.
    let z = Source { std: 0.0, ..a };
    assert_eq!(
        variance_weighted(band, &z, &Source { std: 0.0, ..r }, &p).w_rack,
        0.5
    );
}
