//! Long run: a simulated drive of mixed manoeuvres, 1 ms communication steps
//! through the C API, with sensor noise at the ESO's design levels.
//!
//! Checked: every output finite and μ within its clamp at every step; RSS flat (start,
//! after a warm-up minute, vs end); the μ filter's trace(P) inside its bounds all along
//! (sampled every simulated second from the serialized state); the ESO's rack-force error
//! at the end of each known-force cornering phase no larger at the end of the drive than
//! at its start (no drift).
//!
//! Size: 3 600 000 ticks (one hour at 1 kHz) by default, 36 000 000 (10 hours) with `RAE_LONG=1`.
//! The only test in this binary, so the RSS is this run's.

mod fmi_support;
mod hardening_support;

use std::time::Instant;

use fmi_support::*;
use hardening_support::{core_of, p_trace, rack_cornering, report, rss_kib, size};
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use test_kit::rack::CurveFamily;

const TS: f64 = 0.001;
/// One cycle of the drive: six 10 s manoeuvres.
const CYCLE_TICKS: usize = 60_000;
const PHASE_TICKS: usize = 10_000;

/// Inputs at tick `k` of the cycle, and the true rack force where the phase is a
/// known-force cornering.
fn drive(k: usize) -> (Vec<f64>, Option<f64>) {
    let c = k % CYCLE_TICKS;
    let t = (c % PHASE_TICKS) as f64 * TS;
    match c / PHASE_TICKS {
        // Straight at 20 m/s: AUKF segment, the gate holds μ.
        0 => (cornering(20.0, 0.0), None),
        // Weaving at 0.5 Hz through the AUKF and blend segments.
        1 => (
            cornering(20.0, 0.05 * (std::f64::consts::TAU * 0.5 * t).sin()),
            None,
        ),
        // Rack cornering, μ 0.6, 15 m/s, δ 0.1 rad: known force.
        2 => (
            rack_cornering(15.0, 0.1, 0.6),
            Some(CurveFamily::FIXTURE.force(0.6, 15.0, 0.1)),
        ),
        // Braking from 25 to 5 m/s at 2 m/s², slight steer.
        3 => {
            let v = (25.0 - 2.0 * t).max(5.0);
            let mut u = cornering(v, 0.01);
            u[2] = if v > 5.0 { -2.0 } else { 0.0 };
            (u, None)
        }
        // Rack cornering to the right, μ 0.4, 12 m/s, δ −0.12 rad: known force.
        4 => (
            rack_cornering(12.0, -0.12, 0.4),
            Some(-CurveFamily::FIXTURE.force(0.4, 12.0, 0.12)),
        ),
        // Parking speed (below minSpeed), full lock inside the table.
        _ => (cornering(2.0, 0.19), None),
    }
}

#[test]
fn an_hour_of_mixed_driving_stays_finite_flat_and_bounded() {
    let total = size(3_600_000, 36_000_000);
    let start = Instant::now();
    let f = Fmu::initialized();
    let mut rng = StdRng::seed_from_u64(11);
    // Design noise levels of the ESO (esoMotorAngleNoise, esoRackPositionNoise,
    // esoMotorTorqueNoise) on its three signals; small noise on the vehicle signals.
    let noise_std = [
        1e-4, 0.02, 0.05, 0.05, 0.002, 1e-4, 0.05, 0.05, 0.05, 0.05, 2e-4, 2e-6, 0.02,
    ];
    let normal = Normal::new(0.0, 1.0).unwrap();
    let (mut p_min, mut p_max) = (f64::INFINITY, 0.0_f64);
    let mut eso_errors: Vec<f64> = Vec::new();
    let mut rss_start = 0;
    let mut valid_ticks = 0usize;
    for k in 0..total {
        let (mut u, force) = drive(k);
        for (x, s) in u.iter_mut().zip(noise_std) {
            *x += s * normal.sample(&mut rng);
        }
        assert_eq!(f.set_reals(&input_names(), &u), fmi2OK);
        assert_eq!(
            f.do_step(k as f64 * TS, TS),
            fmi2OK,
            "tick {k}: {}",
            f.last_message()
        );
        let out = f.outputs();
        assert!(out.iter().all(|x| x.is_finite()), "tick {k}: {out:?}");
        assert!((0.05..=1.2).contains(&out[0]), "tick {k}: mu {}", out[0]);
        valid_ticks += (out[valid_index()] == 1.0) as usize;
        if k % 1000 == 999 {
            let tr = p_trace(&f);
            p_min = p_min.min(tr);
            p_max = p_max.max(tr);
        }
        // The ESO error at the end of each known-force phase (10 s of constant cornering).
        if let (Some(truth), true) = (force, k % PHASE_TICKS == PHASE_TICKS - 1) {
            eso_errors.push((out[8] - truth).abs());
        }
        if k == 60_000 {
            rss_start = rss_kib(); // after one full cycle: every code path has run once
        }
    }
    let rss_end = rss_kib();
    // trace(P) of 4 wheels: each variance stays positive and is capped at
    // max(muInitialVariance, 1) = 1 by the filter's bound, so trace ∈ (0, 4].
    assert!(
        p_min > 0.0 && p_max <= 4.0 + 1e-9,
        "trace(P) in [{p_min}, {p_max}]"
    );
    // RSS flat: the core allocates nothing per step and the FMI layer only on errors;
    // 2 MiB covers allocator and page-cache noise, far below any per-step leak
    // (8 bytes per tick would be 4.6 MiB in CI size, 27 MiB in the full hour).
    let grown = rss_end as i64 - rss_start as i64;
    assert!(grown < 2048, "RSS grew from {rss_start} to {rss_end} KiB");
    // No ESO drift: the mean error over the last tenth of the checkpoints is within one
    // 1-σ of F̂_e (the ESO design's own, from the sensor noise) of the first tenth's; and
    // no checkpoint is off by more than 5 σ (seeded noise: deterministic, not a tail bet).
    let sigma = core_of(&f.serialize()).observer().force_std();
    let n = eso_errors.len();
    let tenth = (n / 10).max(1);
    let mean = |e: &[f64]| e.iter().sum::<f64>() / e.len() as f64;
    let (first, last) = (mean(&eso_errors[..tenth]), mean(&eso_errors[n - tenth..]));
    let worst = eso_errors.iter().cloned().fold(0.0, f64::max);
    assert!(
        last <= first + sigma,
        "ESO error grew from {first:.1} N to {last:.1} N (sigma {sigma:.1} N)"
    );
    assert!(
        worst <= 5.0 * sigma,
        "ESO error {worst:.1} N beyond 5 sigma ({sigma:.1} N)"
    );
    report(
        start,
        &format!(
            "{total} ticks ({:.0} s simulated): RSS {rss_start} -> {rss_end} KiB, trace(P) in [{p_min:.4}, {p_max:.4}], \
             ESO |error| at {n} known-force checkpoints: mean first tenth {first:.1} N, last tenth {last:.1} N, worst {worst:.1} N (1-sigma {sigma:.1} N); valid {:.1} % of ticks",
            total as f64 * TS,
            100.0 * valid_ticks as f64 / total as f64
        ),
    );
}
