//! Hostile signals: one instance, stepped tick by tick (1 ms) through the C
//! API, alternating sane rack-segment driving with garbage episodes — NaN bursts, ±Inf,
//! sensor dropouts holding a constant, 1e6 spikes, speed sign flips, δ beyond ±45°.
//!
//! Checked at every tick: every output finite, μ in [muMin, muMax]; `valid` false on every
//! garbage tick the estimator can recognise (non-finite, absurd, reversing, beyond the
//! table). Checked per sane phase: `valid` true again, with μ and the rack force back on
//! the true values, within the stated recovery time. At the end the instance matches a
//! fresh one on the same sane input: the ESO and the filter recover without
//! re-instantiation.
//!
//! Size: 1 000 000 ticks by default, 10 000 000 with `RAE_LONG=1`; seed `RAE_SIGNAL_SEED` (7).

mod fmi_support;
mod hardening_support;

use std::time::Instant;

use fmi_support::*;
use hardening_support::{core_of, rack_cornering, report, size};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use test_kit::rack::CurveFamily;
use RoadAdhesionEstimator::estimator::rack::mu_change::REARM_TIME;
use RoadAdhesionEstimator::estimator::rack::windows::averaging_time;

const TS: f64 = 0.001;
const MU_MIN: f64 = 0.05;
const MU_MAX: f64 = 1.2;
/// Input indices in `input_names()` order.
const DELTA: usize = 0;
const SPEED: usize = 1;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Garbage {
    NanBurst,
    Infinite,
    /// Every sensor frozen at one constant (0 or its last value).
    Dropout,
    Spike,
    SpeedFlip,
    OverSteer,
}

const KINDS: [Garbage; 6] = [
    Garbage::NanBurst,
    Garbage::Infinite,
    Garbage::Dropout,
    Garbage::Spike,
    Garbage::SpeedFlip,
    Garbage::OverSteer,
];

/// A sane rack-segment operating point: road μ on a table curve, |δ| above angleHigh
/// (3.2°) and inside the table (≤ 0.2 rad), speed inside the table (≤ 40 m/s).
#[derive(Clone, Copy, Debug)]
struct Sane {
    mu: f64,
    speed: f64,
    delta: f64,
}

impl Sane {
    fn random(rng: &mut StdRng) -> Sane {
        let mu = [0.3, 0.5, 0.7, 0.9][rng.gen_range(0..4)];
        let sign = if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
        // Lateral acceleration v² δ / L at most 9 m/s² (L = 2.6 m), or the input would be
        // absurd (> 50 m/s² is refused as garbage): 8..17 m/s with |δ| in 0.07..0.15.
        let speed: f64 = rng.gen_range(8.0..17.0);
        let max_delta = (9.0 * 2.6 / (speed * speed)).min(0.15);
        Sane {
            mu,
            speed,
            delta: sign * rng.gen_range(0.07..max_delta),
        }
    }
    fn inputs(&self) -> Vec<f64> {
        rack_cornering(self.speed, self.delta, self.mu)
    }
    fn force(&self) -> f64 {
        self.delta.signum() * CurveFamily::FIXTURE.force(self.mu, self.speed, self.delta)
    }
}

/// The garbage input of one tick; `true` if the estimator can tell it is garbage.
fn garbage(kind: Garbage, k: usize, last: &[f64], rng: &mut StdRng) -> (Vec<f64>, bool) {
    let mut u = last.to_vec();
    let channel = rng.gen_range(0..u.len());
    match kind {
        Garbage::NanBurst => {
            u[channel] = f64::NAN;
            (u, true)
        }
        Garbage::Infinite => {
            u[channel] = if rng.gen_bool(0.5) {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            };
            (u, true)
        }
        Garbage::Dropout => {
            // Frozen sensors are indistinguishable from steady driving: no claim on `valid`.
            if k.is_multiple_of(2) {
                u.iter_mut().for_each(|x| *x = 0.0);
            }
            (u, false)
        }
        Garbage::Spike => {
            u[channel] = if rng.gen_bool(0.5) { 1e6 } else { -1e6 };
            (u, true)
        }
        Garbage::SpeedFlip => {
            // Every other tick reversing; the forward ticks look sane on their own.
            let reversing = k.is_multiple_of(2);
            u[SPEED] = if reversing {
                -last[SPEED].abs()
            } else {
                last[SPEED].abs()
            };
            (u, reversing)
        }
        Garbage::OverSteer => {
            // 45°..90°: beyond any table (0.2 rad here) or absurd (> 1 rad).
            u[DELTA] = rng.gen_range(0.785..1.571) * if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
            (u, true)
        }
    }
}

struct Stepper {
    f: Fmu,
    k: usize,
}

impl Stepper {
    /// One 1 ms tick with inputs `u`; returns the outputs after it.
    fn tick(&mut self, u: &[f64]) -> Vec<f64> {
        assert_eq!(self.f.set_reals(&input_names(), u), fmi2OK);
        assert_eq!(
            self.f.do_step(self.k as f64 * TS, TS),
            fmi2OK,
            "tick {}: {}",
            self.k,
            self.f.last_message()
        );
        self.k += 1;
        let out = self.f.outputs();
        assert!(
            out.iter().all(|x| x.is_finite()),
            "tick {}: non-finite output {out:?} for inputs {u:?}",
            self.k
        );
        assert!(
            (MU_MIN..=MU_MAX).contains(&out[0]),
            "tick {}: mu {} outside its clamp",
            self.k,
            out[0]
        );
        out
    }
}

const MU: usize = 0;
const MU_RACK: usize = 6;
const RACK_FORCE: usize = 8;

#[test]
fn hostile_signals_never_reach_an_output_and_the_estimate_recovers() {
    let total = size(1_000_000, 10_000_000);
    let seed: u64 = std::env::var("RAE_SIGNAL_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(7);
    let mut rng = StdRng::seed_from_u64(seed);
    let start = Instant::now();
    let mut s = Stepper {
        f: Fmu::initialized(),
        k: 0,
    };

    // The stated recovery time: recoveryTime (0.2 s) of sane input for validity, and the
    // ESO's settling (5 error time constants) before the rack force is trusted, whichever
    // is longer, plus one tick for the zero-order hold of the outputs. On the rack path the
    // μ-change tests may add a re-arm and the restarted mean's minimum span after that
    // (docs/method.md#mu-change): a settling force that moves the inversion past the jump
    // test's floor is treated as a change.
    let eso_settle = 5.0
        * core_of(&s.f.serialize())
            .observer()
            .design()
            .time_constant();
    let recovery = s.f.real("recoveryTime").max(eso_settle) + REARM_TIME + averaging_time(TS) + TS;
    let recovery_ticks = (recovery / TS).ceil() as usize;

    let mut garbage_ticks = 0;
    let mut recognised = 0;
    let mut phases = 0;
    let mut worst_recovery = 0;
    let mut episodes = [0usize; 6];
    let mut sane = Sane::random(&mut rng);
    let mut prev_kind = None;
    while s.k < total {
        // A sane phase of 0.5..2 s: valid and on the true values within `recovery`.
        sane = if rng.gen_bool(0.3) {
            Sane::random(&mut rng)
        } else {
            sane
        };
        let len = rng.gen_range(500..2000);
        let u = sane.inputs();
        let mut first_good = None;
        for i in 0..len {
            let out = s.tick(&u);
            // μ within 0.02: the ESO's static error on consistent input is far below it
            // (1e-7 relative); this checks recovery, not accuracy.
            let good = out[valid_index()] == 1.0
                && (out[MU] - sane.mu).abs() < 0.02
                && (out[MU_RACK] - sane.mu).abs() < 0.02;
            if good && first_good.is_none() {
                first_good = Some(i + 1);
            }
            // Once recovered it stays recovered: a constant sane input never loses it, and
            // in particular μ is never flagged valid while off by more than 0.02.
            if let Some(g) = first_good {
                assert!(good, "tick {}: lost the estimate {i} ticks into a sane phase {sane:?} after {prev_kind:?}, outputs {out:?}, first good at {g}", s.k);
            }
            assert!(
                !(out[valid_index()] == 1.0 && (out[MU] - sane.mu).abs() > 0.02),
                "tick {}: mu {} flagged valid, true {} ({sane:?} after {prev_kind:?})",
                s.k,
                out[MU],
                sane.mu
            );
        }
        let got = first_good.unwrap_or_else(|| panic!("tick {}: no recovery in a {len}-tick sane phase {sane:?} after {prev_kind:?}: {:?}", s.k, s.f.outputs()));
        assert!(
            got <= recovery_ticks,
            "tick {}: recovery took {got} ticks, stated {recovery_ticks} ({sane:?})",
            s.k
        );
        // The ESO is back on the true rack force by the phase's end (≥ 0.5 s, many of its
        // time constants): 1 % is far above its static error on consistent input.
        let force = s.f.real("rackForce");
        assert!(
            (force - sane.force()).abs() < 0.01 * sane.force().abs(),
            "tick {}: F_e {force} N, true {} N",
            s.k,
            sane.force()
        );
        worst_recovery = worst_recovery.max(got);
        phases += 1;

        // A garbage episode of 1 ms .. 0.5 s.
        let kind = KINDS[rng.gen_range(0..KINDS.len())];
        episodes[kind as usize] += 1;
        prev_kind = Some(kind);
        let len = if rng.gen_bool(0.3) {
            1
        } else {
            rng.gen_range(2..500)
        };
        for i in 0..len {
            let (g, detectable) = garbage(kind, i, &u, &mut rng);
            let out = s.tick(&g);
            garbage_ticks += 1;
            if detectable {
                recognised += 1;
                assert_eq!(
                    out[valid_index()],
                    0.0,
                    "tick {}: {kind:?} input {g:?} flagged valid",
                    s.k
                );
            }
        }
    }

    // The P of the μ filter stays bounded: each of the 4 variances is capped at
    // max(muInitialVariance, 1) = 1 by the filter's own bound.
    let core = core_of(&s.f.serialize());
    let p = &core.filter().p;
    assert!(
        p.iter().all(|x| x.is_finite()) && p.trace() <= 4.0 + 1e-9,
        "P = {p}"
    );
    assert!(core
        .filter()
        .x
        .iter()
        .all(|x| (MU_MIN..=MU_MAX).contains(x)));

    // Without re-instantiation, the instance converges to what a fresh one computes on the
    // same sane input: 2 s is many ESO time constants; 1e-6 relative is round-off of the
    // contracting error dynamics, far below any physical effect.
    let mut fresh = Stepper {
        f: Fmu::initialized(),
        k: 0,
    };
    let check = Sane {
        mu: 0.6,
        speed: 20.0,
        delta: 0.1,
    };
    let (mut a, mut b) = (vec![], vec![]);
    for _ in 0..2000 {
        a = s.tick(&check.inputs());
        b = fresh.tick(&check.inputs());
    }
    for i in [MU, MU_RACK, RACK_FORCE, valid_index()] {
        assert!(
            (a[i] - b[i]).abs() <= 1e-6 * b[i].abs().max(1.0),
            "output {i}: hostile-run {} vs fresh {}",
            a[i],
            b[i]
        );
    }
    report(
        start,
        &format!(
            "{} ticks (seed {seed}), {garbage_ticks} garbage ticks ({recognised} recognisable, all flagged invalid), \
             episodes NaN/Inf/dropout/spike/flip/oversteer = {episodes:?}, {phases} sane phases, \
             worst recovery {worst_recovery} ticks (stated {recovery_ticks}: {recovery:.3} s), final P trace {:.3}",
            s.k,
            p.trace()
        ),
    );
}
