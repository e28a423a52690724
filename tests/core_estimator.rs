//! The whole estimator: convergence in each segment, the excitation gate, robustness to
//! hostile input with a stated recovery time, and a bit-exact save/load round trip.

use test_kit::rack::core_table;
use test_kit::scenario::Scenario;
use RoadAdhesionEstimator::estimator::{Estimator, Inputs, Outputs, Params, Segment};

const DT: f64 = 1.0e-3;

fn estimator(p: Params) -> Estimator {
    Estimator::new(p, core_table()).expect("valid parameters and table")
}

fn run(e: &mut Estimator, s: &Scenario, from: f64, seconds: f64) -> Vec<(f64, Outputs)> {
    let p = *e.params();
    let n = (seconds / DT).round() as usize;
    (0..n)
        .map(|k| {
            let t = from + k as f64 * DT;
            (t, e.step(&s.inputs(&p, t), DT))
        })
        .collect()
}

fn all_finite(o: &Outputs) -> bool {
    [o.mu, o.mu_aukf, o.mu_rack, o.mu_std, o.rack_force]
        .iter()
        .chain(o.mu_wheel.iter())
        .all(|v| v.is_finite())
}

/// Sensor noise (1-σ) added to model-consistent inputs, from a fixed seed.
#[derive(Clone, Copy)]
struct SensorNoise {
    accel: f64,
    yaw_rate: f64,
    speed: f64,
    wheel_speed: f64,
    /// Replace the model's a_x by 0 (constant speed: drive force only balances drag).
    zero_ax: bool,
}

/// A mid-grade MEMS IMU at 1 kHz, exact speeds.
const IMU: SensorNoise = SensorNoise {
    accel: 0.1,
    yaw_rate: 0.002,
    speed: 0.0,
    wheel_speed: 0.0,
    zero_ax: false,
};
/// The plant team's `sim` preset: IMU plus 0.003 m/s on v_x and 0.005 rad/s per wheel.
const IMU_AND_SPEEDS: SensorNoise = SensorNoise {
    accel: 0.05,
    yaw_rate: 0.003,
    speed: 0.003,
    wheel_speed: 0.005,
    zero_ax: false,
};

fn noisy_run(
    e: &mut Estimator,
    s: &Scenario,
    seconds: f64,
    seed: u64,
    noise: SensorNoise,
) -> Vec<(f64, Outputs)> {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let n = Normal::new(0.0, 1.0).unwrap();
    let p = *e.params();
    (0..(seconds / DT).round() as usize)
        .map(|k| {
            let t = k as f64 * DT;
            let mut u = s.inputs(&p, t);
            if noise.zero_ax {
                u.longitudinal_acceleration = 0.0;
            }
            u.longitudinal_acceleration += noise.accel * n.sample(&mut rng);
            u.lateral_acceleration += noise.accel * n.sample(&mut rng);
            u.yaw_rate += noise.yaw_rate * n.sample(&mut rng);
            u.vehicle_speed += noise.speed * n.sample(&mut rng);
            for w in u.wheel_speed.iter_mut() {
                *w += noise.wheel_speed * n.sample(&mut rng);
            }
            (t, e.step(&u, DT))
        })
        .collect()
}

#[test]
fn aukf_converges_within_one_second_in_a_well_excited_turn() {
    // Model-consistent data (tires scaled by μ, the paper's CarSim-like case) at 2.3° with
    // IMU noise: from μ0 = 0.5, both an icy and a dry road are reached to within 0.05 within
    // 1 s and stay there, flagged valid, with a 1-σ that covers the final error. Both
    // filter types.
    for filter_type in [1, 0] {
        for mu in [0.3, 0.85] {
            // The data are the estimator's own Dugoff model: no tire-model error to bound
            // (its bound, 12 % of μ at full utilisation, alone fails maxValidRelStd).
            let mut e = estimator(Params {
                filter_type,
                tire_model_error: 0.0,
                ..Params::default()
            });
            let trace = noisy_run(&mut e, &Scenario::cornering(mu), 3.0, 17, IMU);
            let settled = trace
                .iter()
                .rev()
                .take_while(|(_, o)| (o.mu - mu).abs() < 0.05 && o.valid)
                .last()
                .map(|(t, _)| *t)
                .unwrap_or(f64::INFINITY);
            let last = trace.last().unwrap().1;
            println!("filter {filter_type}, μ {mu}: within 0.05 and valid from {settled:.3} s; final μ {:.4} ± {:.4}", last.mu, last.mu_std);
            assert!(
                settled < 1.0,
                "filter {filter_type}, μ {mu}: settled at {settled}"
            );
            assert_eq!(last.segment, Segment::Aukf);
            assert!((last.mu - mu).abs() < 3.0 * last.mu_std + 0.01);
        }
    }
}

#[test]
fn rack_segment_reads_mu_from_the_table_at_large_angles() {
    // 5° at 10 m/s: the rack segment, μ from the settled ESO and the table within 0.03 (the
    // table's between-curve interpolation error bound) within 0.5 s.
    for mu in [0.35, 0.75] {
        let s = Scenario::rack_turn(mu);
        let mut e = estimator(Params::default());
        let trace = run(&mut e, &s, 0.0, 1.0);
        let (_, o) = trace[499];
        println!(
            "rack: μ {mu} → {:.4} ± {:.4}, F {:.1} N, valid {}",
            o.mu, o.mu_std, o.rack_force, o.valid
        );
        assert_eq!(o.segment, Segment::Rack);
        assert!(o.valid);
        assert!((o.mu - mu).abs() < 0.03, "{}", o.mu);
        assert!((trace.last().unwrap().1.mu_rack - mu).abs() < 0.03);
    }
}

#[test]
fn right_turns_read_like_left_turns() {
    // The rack force is odd in δ; folding its sign must give the same μ for a right turn.
    let left = Scenario::rack_turn(0.6);
    let s = Scenario {
        delta: -left.delta,
        ..left
    }
    .steady(&Params::default());
    let mut e = estimator(Params::default());
    let o = run(&mut e, &s, 0.0, 0.5).last().unwrap().1;
    assert!(
        o.rack_force < 0.0 && (o.mu_rack - 0.6).abs() < 0.03,
        "{o:?}"
    );
}

#[test]
fn linear_range_is_held_not_guessed() {
    // A gentle turn (≈ 0.03 g): a physical tire is in its linear range, where μ is not
    // observable. The gate must hold μ at its prior and report invalid — not converge.
    let s = Scenario {
        delta: 0.004,
        yaw_rate: 0.03,
        sideslip: -0.002,
        ..Scenario::cornering(0.3)
    }
    .steady(&Params::default());
    let mut e = estimator(Params::default());
    let trace = run(&mut e, &s, 0.0, 2.0);
    let o = trace.last().unwrap().1;
    assert_eq!(o.mu_aukf, Params::default().mu_initial, "held at the prior");
    assert!(trace.iter().all(|(_, o)| !o.valid));
    // A μ-scaled ("force" mode) plant opts out of the utilisation gate and converges.
    let mut e = estimator(Params {
        min_tire_utilisation: 0.0,
        min_sensitivity: 0.0,
        ..Params::default()
    });
    let o = run(&mut e, &s, 0.0, 2.0).last().unwrap().1;
    println!(
        "gentle turn, utilisation gate off: μ {:.3} ± {:.3}",
        o.mu, o.mu_std
    );
    assert!((o.mu_aukf - 0.3).abs() < 0.1);
}

#[test]
fn speed_sensor_noise_does_not_throw_the_wheels_between_the_clamps() {
    // With C_x = 10.8 MN per unit slip, 0.005 rad/s of wheel-speed noise is ≈ 1 kN of
    // normalized longitudinal force. The filtered operating point and the slip term in R
    // must keep every wheel μ off the clamps (within 0.25 of the truth) and the mean within
    // 0.05 from 0.5 s on (the plant team measured 0.05 ↔ 1.2 jumps before the fix).
    let s = Scenario {
        speed: 13.9,
        ..Scenario::cornering(0.85)
    }
    .steady(&Params::default());
    let mut e = estimator(Params {
        min_tire_utilisation: 0.0,
        ..Params::default()
    });
    let trace = noisy_run(&mut e, &s, 3.0, 23, IMU_AND_SPEEDS);
    let (mut worst_wheel, mut worst_mean): (f64, f64) = (0.0, 0.0);
    for (_, o) in trace.iter().filter(|(t, _)| *t >= 0.5) {
        worst_mean = worst_mean.max((o.mu - 0.85).abs());
        for w in o.mu_wheel {
            worst_wheel = worst_wheel.max((w - 0.85).abs());
        }
    }
    println!("speed noise: worst wheel error {worst_wheel:.3}, worst mean error {worst_mean:.3}");
    assert!(
        worst_wheel < 0.25 && worst_mean < 0.05,
        "{worst_wheel} {worst_mean}"
    );
}

#[test]
fn straight_driving_holds_mu_even_without_the_utilisation_gate() {
    // Constant speed: the drive slip only balances drag, so the IMU reads a_x ≈ 0 while the
    // model's F_x0 is not zero. Nothing here carries μ: with minTireUtilisation = 0 the
    // sensitivity gate must still hold μ at its prior (±0.02) and report invalid.
    let s = Scenario {
        delta: 0.0,
        sideslip: 0.0,
        yaw_rate: 0.0,
        speed: 13.9,
        ..Scenario::cornering(0.85)
    };
    let mut e = estimator(Params {
        min_tire_utilisation: 0.0,
        ..Params::default()
    });
    let trace = noisy_run(
        &mut e,
        &s,
        3.0,
        29,
        SensorNoise {
            zero_ax: true,
            ..IMU_AND_SPEEDS
        },
    );
    let valid = trace.iter().filter(|(_, o)| o.valid).count();
    let drift = trace
        .iter()
        .map(|(_, o)| (o.mu_aukf - 0.5).abs())
        .fold(0.0, f64::max);
    println!(
        "straight: valid {valid} of {} samples, max drift {drift:.4}",
        trace.len()
    );
    assert!(drift < 0.02 && valid == 0, "drift {drift}, valid {valid}");
}

/// Every way an input can be hostile.
fn corrupt(u: &Inputs, field: usize, value: f64) -> Inputs {
    let mut u = *u;
    match field {
        0 => u.front_wheel_angle = value,
        1 => u.vehicle_speed = value,
        2 => u.longitudinal_acceleration = value,
        3 => u.lateral_acceleration = value,
        4 => u.yaw_rate = value,
        5 => u.sideslip_angle = value,
        6..=9 => u.wheel_speed[field - 6] = value,
        10 => u.motor_angle = value,
        11 => u.rack_position = value,
        _ => u.motor_torque = value,
    }
    u
}

#[test]
fn hostile_input_never_reaches_an_output_and_recovery_is_timely() {
    // Converge, then feed NaN, ±Inf or 1e30 on each of the 13 inputs in turn for 10⁴ steps,
    // then sane input again. Outputs stay finite and hold the last good μ exactly, valid is
    // false throughout, and valid returns within 5·yawAccFilterTime + recoveryTime + 50 ms:
    // the AUKF waits for the yaw derivative to settle (5 τ = 0.1 s) and then needs
    // recoveryTime of continuous updates before it counts as supported; the ESO re-settles
    // in 5 time constants ≈ 47 ms, inside that; the 50 ms is margin. μ is still within 0.05.
    // Model-consistent data: no tire-model error to bound (see the convergence test).
    let p = Params {
        tire_model_error: 0.0,
        ..Params::default()
    };
    let s = Scenario::cornering(0.6);
    let mut base = estimator(p);
    let mut t = 0.0;
    for (tt, _) in run(&mut base, &s, 0.0, 1.5) {
        t = tt;
    }
    let good = base.outputs();
    assert!(good.valid);
    let mut worst_recovery: f64 = 0.0;
    for field in 0..13 {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e30] {
            let mut e = base.clone();
            for k in 0..10_000 {
                let u = corrupt(&s.inputs(&p, t + k as f64 * DT), field, bad);
                let o = e.step(&u, DT);
                assert!(all_finite(&o) && !o.valid, "field {field}, {bad}: {o:?}");
                assert_eq!(o.mu, good.mu, "field {field}, {bad}: μ not held");
            }
            let back = t + 10.0;
            let trace = run(&mut e, &s, back, 1.0);
            let first_valid = trace
                .iter()
                .find(|(_, o)| o.valid)
                .map(|(tt, _)| tt - back)
                .unwrap_or(f64::INFINITY);
            worst_recovery = worst_recovery.max(first_valid);
            assert!(
                first_valid <= 5.0 * p.yaw_acc_filter_time + p.recovery_time + 0.05,
                "field {field}, {bad}: recovery {first_valid}"
            );
            assert!((trace.last().unwrap().1.mu - 0.6).abs() < 0.05);
        }
    }
    println!("worst recovery time after hostile input: {worst_recovery:.3} s");
}

#[test]
fn standstill_and_reversing_hold_the_estimate() {
    // Zero and negative speed for 10⁴ steps: μ is held, outputs finite, valid false.
    let p = Params::default();
    let s = Scenario::cornering(0.6);
    let mut e = estimator(p);
    run(&mut e, &s, 0.0, 1.5);
    let good = e.outputs();
    for speed in [0.0, -5.0, 1.0] {
        let mut e = e.clone();
        let still = Scenario { speed, ..s };
        for (_, o) in run(&mut e, &still, 1.5, 10.0) {
            assert!(all_finite(&o) && !o.valid, "speed {speed}: {o:?}");
            assert_eq!(o.mu_aukf, good.mu_aukf);
        }
    }
    // Bad step sizes are hostile input too.
    let mut e2 = e.clone();
    for dt in [f64::NAN, -1e-3, 0.0, f64::INFINITY] {
        let o = e2.step(&s.inputs(&p, 2.0), dt);
        assert!(all_finite(&o) && !o.valid && o.mu == good.mu);
    }
}

#[test]
fn save_and_load_round_trip_bit_exactly() {
    // Save mid-run, load into a fresh estimator, and step both on: every output of every
    // later step must be bit-identical.
    let p = Params::default();
    let s = Scenario::cornering(0.45);
    let mut a = estimator(p);
    run(&mut a, &s, 0.0, 0.7);
    let mut blob = Vec::new();
    a.save_state(&mut blob);
    let mut b = estimator(p);
    b.load_state(&blob).expect("own state loads");
    assert_eq!(a.outputs(), b.outputs());
    let ta = run(&mut a, &s, 0.7, 0.5);
    let tb = run(&mut b, &s, 0.7, 0.5);
    for ((_, x), (_, y)) in ta.iter().zip(&tb) {
        assert_eq!(x, y);
    }
    assert_eq!(a.steps(), b.steps());
    // Saving again gives the same bytes.
    let (mut sa, mut sb) = (Vec::new(), Vec::new());
    a.save_state(&mut sa);
    b.save_state(&mut sb);
    assert_eq!(sa, sb);
}

#[test]
fn load_rejects_a_wrong_length_or_marker_and_keeps_the_state() {
    let mut e = estimator(Params::default());
    let mut blob = Vec::new();
    e.save_state(&mut blob);
    let before = e.outputs();
    let err = e.load_state(&blob[..blob.len() - 8]).unwrap_err();
    assert!(
        err.contains(&format!(
            "has {} bytes, expected {}",
            blob.len() - 8,
            blob.len()
        )),
        "{err}"
    );
    let mut bad = blob.clone();
    bad[0] ^= 0xff;
    assert!(e.load_state(&bad).unwrap_err().contains("RAESTAT1"));
    let mut bad_flag = blob.clone();
    let n = bad_flag.len();
    bad_flag[n - 24] = 7; // `valid`, before the outputs' `tableMismatch` and its statistic
    assert!(e
        .load_state(&bad_flag)
        .unwrap_err()
        .contains("is not 0 or 1"));
    assert_eq!(e.outputs(), before);
}

#[test]
fn tunable_parameters_change_mid_run() {
    // Switching to the smooth blend and moving the thresholds between steps takes effect at
    // once; invalid values are refused with the parameter's name.
    let mut e = estimator(Params::default());
    let s = Scenario {
        delta: 3.0_f64.to_radians(),
        ..Scenario::cornering(0.6)
    }
    .steady(&Params::default());
    run(&mut e, &s, 0.0, 0.3);
    assert_eq!(e.outputs().segment, Segment::Blend);
    let p = Params {
        angle_low: 0.06,
        angle_high: 0.08,
        ..*e.params()
    };
    e.set_params(p).unwrap();
    run(&mut e, &s, 0.3, 0.01);
    assert_eq!(e.outputs().segment, Segment::Aukf);
    let err = e
        .set_params(Params {
            angle_low: 0.09,
            ..p
        })
        .unwrap_err();
    assert!(err.contains("angleLow"), "{err}");
    assert_eq!(*e.params(), p);
}

#[test]
fn validity_needs_sigma_inside_a_share_of_mu() {
    // maxValidRelStd: the paper's ±10 % needs 2σ inside it, so σ ≤ 5 % of μ̂, on top of the
    // absolute maxValidStd (0.1 is 31 % of a 0.32 road). Converged on model-consistent data
    // at μ = 0.3 (σ far below 0.1 absolute): valid with the tire-model bound off; invalid once
    // the bound (12 % of μ at full utilisation, above 5 %) is in σ, and valid again when the
    // relative limit is lifted. Each flag read over the last 0.5 s of a 2 s turn.
    let s = Scenario::cornering(0.3);
    let flags = |p: Params| {
        let mut e = estimator(p);
        let trace = noisy_run(&mut e, &s, 2.0, 17, IMU);
        let tail = &trace[trace.len() - 500..];
        let sd = tail
            .iter()
            .map(|(_, o)| o.mu_std / o.mu)
            .fold(0.0_f64, f64::max);
        (
            tail.iter().filter(|(_, o)| o.valid).count(),
            sd,
            tail.iter().map(|(_, o)| o.mu_std).fold(0.0_f64, f64::max),
        )
    };
    let base = Params::default();
    let (clean, _, _) = flags(Params {
        tire_model_error: 0.0,
        ..base
    });
    let (bounded, rel, abs) = flags(base);
    let (lifted, _, _) = flags(Params {
        max_valid_rel_std: 10.0,
        ..base
    });
    println!("valid of 500: clean {clean}, with tire bound {bounded} (σ/μ ≤ {rel:.3}, σ ≤ {abs:.3}), relative limit lifted {lifted}");
    assert_eq!(clean, 500);
    assert!(
        abs < base.max_valid_std && rel > base.max_valid_rel_std,
        "σ {abs}, σ/μ {rel}"
    );
    assert_eq!(bounded, 0);
    assert_eq!(lifted, 500);
}

#[test]
fn held_ticks_make_one_sample_over_their_interval() {
    // A host holding each sample over 10 ticks of 1 ms (step + 9 holds) must give what the
    // core gives for one sample every 10 ms: the observers run once per sample, over its
    // interval. 1e-9 relative: the two intervals differ only by float summation, once the
    // first sample (one tick against 10 ms) has left the rack mean (0.2 s at 10 ms; 2 s run).
    let s = Scenario::rack_turn(0.6);
    let p = Params::default();
    let (mut held, mut direct) = (estimator(p), estimator(p));
    let (mut a, mut b) = (Outputs::default(), Outputs::default());
    for k in 0..200 {
        let u = s.inputs(&p, k as f64 * 0.01);
        a = held.step(&u, DT);
        for _ in 0..9 {
            assert_eq!(held.hold(DT), a, "a held tick changes no output");
        }
        b = direct.step(&u, 0.01);
    }
    for (x, y) in [
        (a.mu, b.mu),
        (a.rack_force, b.rack_force),
        (a.mu_std, b.mu_std),
    ] {
        assert!((x - y).abs() <= 1e-9 * y.abs().max(1.0), "{a:?} vs {b:?}");
    }
    assert_eq!(a.valid, b.valid);
}
