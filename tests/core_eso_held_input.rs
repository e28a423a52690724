//! The ESO on samples a host holds over several ticks (docs/method.md#held-input), against
//! the synthetic actuator of `test_kit::actuator`: the actuator's controller runs at the 1 ms
//! tick and its torque carries a fast, white dither (the SbW loop's response to its sensor
//! noise: 0.095 and 0.17 N·m RMS per tick on the two roadsim plants); the host hands the ESO
//! every n-th tick's sample and holds it in between, or (`motorTorqueIntervalMean`) the mean
//! torque of the n ticks the sample ends.

use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use test_kit::actuator::{Actuator, SUB_STEP};
use RoadAdhesionEstimator::estimator::rack::design::{ActuatorModel, NoiseModel, ObserverDesign};
use RoadAdhesionEstimator::estimator::rack::observer::RackForceObserver;
use RoadAdhesionEstimator::estimator::rack::windows::{self, mean_difference_variance};
use RoadAdhesionEstimator::estimator::Params;

const TICK: f64 = 1.0e-3;
/// The torque dither per tick [N·m], between the two plants' measured 0.095 and 0.17.
const DITHER: f64 = 0.15;
const FORCE: f64 = 1000.0;

struct Outcome {
    /// Share of the samples in the last second the ESO counted as quasi-static.
    quasi_static_share: f64,
    /// Mean |F̂ − F| over the last second [N].
    force_error: f64,
    held_var: f64,
    design: ObserverDesign,
    /// The force error's long-run variance from 2 s on, from its means over the rack μ's
    /// averaging time [N²]: what the rack σ's mean keeps
    /// ([`ObserverDesign::force_long_run_variance`]).
    long_run_variance: f64,
    /// The same from the μ-change test's short mean of the error, an exponential mean of
    /// weight α: its variance × (2 − α) / α ([`ObserverDesign::force_short_run_variance`]).
    short_run_variance: f64,
    /// The table monitor's rate tests on the error from 2 s on: the variance of the
    /// difference of its two means, and of the least-squares slope over its window (per
    /// sample, as [`ObserverDesign::force_window_variance`] over Σ x²) [N²].
    pair_variance: f64,
    window_variance: f64,
}

/// The parameters of a host that hands the interval-mean torque, the held input on.
fn interval_mean() -> Params {
    Params {
        eso_held_input: true,
        motor_torque_interval_mean: true,
        ..Params::default()
    }
}

/// 4 s with the rack held, samples every `n` ticks; the torque sampled, or its interval mean
/// with `p.motor_torque_interval_mean`.
fn run(p: &Params, n: usize) -> Outcome {
    run_for(p, n, 4.0)
}

/// [`run`] over `seconds`.
fn run_for(p: &Params, n: usize, seconds: f64) -> Outcome {
    let mut plant = Actuator::new(p);
    let mut eso = RackForceObserver::new(p, TICK);
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let n01 = Normal::new(0.0, 1.0).unwrap();
    let subs = (TICK / SUB_STEP).round() as usize;
    let ticks = (seconds / TICK).round() as usize;
    let (mut still, mut last, mut err) = (0usize, 0usize, 0.0);
    let mut torque_sum = 0.0;
    let (mut block, mut block_n, mut blocks) = (0.0, 0usize, Vec::new());
    // Blocks of the rack μ's averaging time, the mean the design's long-run variance is for.
    let interval = n as f64 * TICK;
    let block_samples = (windows::averaging_time(interval) / interval).round() as usize;
    let alpha = windows::short_mean_weight(interval);
    let (mut short, mut shorts) = (0.0, Vec::new());
    let pair_weight = |tau: f64| (interval / tau).min(1.0);
    let (fast_mean, slow_mean) = windows::pair_means(interval);
    let (a_fast, a_slow) = (pair_weight(fast_mean), pair_weight(slow_mean));
    let (mut fast, mut slow, mut pairs) = (0.0, 0.0, Vec::new());
    let window = windows::window_samples(interval);
    let centred = |i: usize| i as f64 - 0.5 * (window - 1) as f64;
    let x_sq: f64 = (0..window).map(|i| centred(i).powi(2)).sum();
    let (mut recent, mut slopes) = (std::collections::VecDeque::new(), Vec::new());
    for k in 0..ticks {
        let t = k as f64 * TICK;
        let (theta_m, x_r) =
            plant.sense(p.eso_motor_angle_noise, p.eso_rack_position_noise, &mut rng);
        let t_m =
            plant.command(0.01, theta_m) + FORCE / plant.ratio + DITHER * n01.sample(&mut rng);
        // The current sensor reads every tick; an interval mean averages its readings.
        let sensed = t_m + p.eso_motor_torque_noise * n01.sample(&mut rng);
        if k % n == 0 {
            // The interval this sample ends ran the torques of ticks k − n … k − 1.
            let handed = if p.motor_torque_interval_mean && k > 0 {
                torque_sum / n as f64
            } else {
                sensed
            };
            torque_sum = 0.0;
            let interval = if k == 0 { TICK } else { n as f64 * TICK };
            let f = eso.step(theta_m, x_r, handed, interval);
            short += alpha * (f - FORCE - short);
            fast += a_fast * (f - FORCE - fast);
            slow += a_slow * (f - FORCE - slow);
            recent.push_back(f - FORCE);
            if recent.len() > window {
                recent.pop_front();
            }
            if t >= 2.0 {
                shorts.push(short);
                pairs.push(fast - slow);
                if recent.len() == window {
                    let s: f64 = recent.iter().enumerate().map(|(i, e)| centred(i) * e).sum();
                    slopes.push(s / x_sq);
                }
                block += f - FORCE;
                block_n += 1;
                if block_n == block_samples {
                    blocks.push((block / block_n as f64, block_n));
                    (block, block_n) = (0.0, 0);
                }
            }
            if t >= seconds - 1.0 {
                last += 1;
                still += eso.quasi_static() as usize;
                err += (f - FORCE).abs();
            }
        }
        torque_sum += sensed;
        plant.advance(t_m, subs, |_, _| FORCE);
    }
    let mean = blocks.iter().map(|b| b.0).sum::<f64>() / blocks.len() as f64;
    let long_run_variance = blocks
        .iter()
        .map(|&(m, count)| (m - mean).powi(2) * count as f64)
        .sum::<f64>()
        / (blocks.len() - 1) as f64;
    let short_mean = shorts.iter().sum::<f64>() / shorts.len() as f64;
    let short_run_variance = shorts.iter().map(|x| (x - short_mean).powi(2)).sum::<f64>()
        / (shorts.len() - 1) as f64
        * (2.0 - alpha)
        / alpha;
    let variance = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64
    };
    Outcome {
        long_run_variance,
        short_run_variance,
        pair_variance: variance(&pairs),
        window_variance: variance(&slopes) * x_sq,
        quasi_static_share: still as f64 / last as f64,
        force_error: err / last as f64,
        held_var: eso.held_torque_var(),
        design: *eso.design(),
    }
}

#[test]
fn held_samples_count_as_quasi_static_at_every_host_step() {
    let p = Params {
        eso_held_input: true,
        ..Params::default()
    };
    // Mean |F error| of the sensor-noise design alone on this run (`esoHeldInput` off),
    // at 2, 5, 10 and 20 ticks: 84, 168, 231, 305 N; its quasi-static share
    // 0.10, 0, 0, 0. With the held term: 57, 88, 92, 192 N and 1.0 everywhere.
    let sensor_noise_design_error = [84.0, 168.0, 231.0, 305.0];
    for (n, before) in [2, 5, 10, 20].into_iter().zip(sensor_noise_design_error) {
        let out = run(&p, n);
        println!(
            "{n} ticks: quasi-static {:.3}, held var {:.4}, mean |F error| {:.1} N",
            out.quasi_static_share, out.held_var, out.force_error
        );
        // The design allows for the held torque: the innovation test passes on a held rack
        // most of the time (on consistent data its noise allowance lets ≥ 90 % through).
        assert!(
            out.quasi_static_share > 0.9,
            "{n} ticks: quasi-static {}",
            out.quasi_static_share
        );
        // The design's variance bounds the dither's change between samples, 2·DITHER² (the
        // position loop adds a little), from above: rounded up to a power of two and kept
        // down to 1.5 octaves below (≤ 2.8×), the learned value a 1 s log mean of 50
        // samples at 20 ticks (±0.3 in ln): within [0.5, 4] × the truth.
        let d = 2.0 * DITHER * DITHER;
        assert!(
            (0.5 * d..=4.0 * d).contains(&out.held_var),
            "{n} ticks: held variance {} vs {d}",
            out.held_var
        );
        // A design closer to the truth is no worse than the one it replaces: the force error
        // stays below the sensor-noise design's.
        assert!(
            out.force_error < before,
            "{n} ticks: mean |F error| {} N, sensor-noise design {before} N",
            out.force_error
        );
    }
}

#[test]
fn one_tick_per_sample_keeps_the_parameters_design_bit_for_bit() {
    let p = Params {
        eso_held_input: true,
        ..Params::default()
    };
    let out = run(&p, 1);
    assert_eq!(out.held_var, 0.0);
    let own = ObserverDesign::new(&ActuatorModel::new(&p), &NoiseModel::from_params(&p), TICK);
    assert_eq!(out.design, own);
}

#[test]
fn the_interval_mean_torque_keeps_the_force_close_to_the_one_tick_result() {
    // The interval's mean torque is the input the zero-order hold needs: what the held sample
    // misses of the dither averages out, so the force error stays near the one-tick error
    // however long the host step. Measured mean |F error|: 19 N at one tick; sampled / mean
    // 88 / 32, 92 / 39, 192 / 45 N at 5, 10, 20 ticks. Bound: the mean at most 0.6× the
    // sample's at every host step (0.23–0.42 measured). Handed the mean but predicting with
    // the previous sample's torque, as for a sampled torque, fails it.
    let sampled = Params {
        eso_held_input: true,
        ..Params::default()
    };
    let mean = Params {
        motor_torque_interval_mean: true,
        ..sampled
    };
    println!(
        "1 tick: mean |F error| {:.1} N",
        run(&sampled, 1).force_error
    );
    for n in [5, 10, 20] {
        let (s, m) = (run(&sampled, n), run(&mean, n));
        println!(
            "{n} ticks: mean |F error| sampled {:.1} N, interval mean {:.1} N (quasi-static {:.3})",
            s.force_error, m.force_error, m.quasi_static_share
        );
        assert!(
            m.force_error < 0.6 * s.force_error,
            "{n} ticks: {} N with the interval mean, {} N sampled",
            m.force_error,
            s.force_error
        );
        assert!(
            m.quasi_static_share > 0.9,
            "{n} ticks: {}",
            m.quasi_static_share
        );
    }
}

#[test]
fn the_interval_mean_design_states_the_force_scatter_it_leaves() {
    // The rack σ trusts the design's long-run force variance, the μ-change test its
    // short-run one (docs/method.md#held-input, *Interval-mean torque*). For an interval-mean
    // torque the design must state the scatter each mean leaves, not bound it from far above
    // as the sampled torque's bound does (which kept the brush plant's rack μ invalid at
    // 5–20 ms). Over 18 s (45–180 block means of the rack μ's averaging time, ±10 % in σ),
    // design / observed σ at 2, 5, 10, 20 ticks: 0.93, 1.03, 1.16, 1.08 for the rack mean
    // (0.92 at one tick), 1.03, 1.19, 1.08, 1.14 for the short mean. Bound [0.8, 1.3]: that
    // scatter about 1. A mean of n readings taken to carry one reading's current-sense noise
    // read 1.75 at 5 ticks. The undiscounted long-run variance for both (the means' windows
    // are not long against the error's swing-back) read 0.84 and 0.77 at 2 ticks, and 0.77
    // for the rack mean at 5.
    let one = run_for(&Params::default(), 1, 20.0);
    let one_ratio = (one.design.force_long_run_variance / one.long_run_variance).sqrt();
    println!("1 tick: design / observed {one_ratio:.2}");
    let mean = interval_mean();
    for n in [2, 5, 10, 20] {
        let out = run_for(&mean, n, 20.0);
        let ratio = (out.design.force_long_run_variance / out.long_run_variance).sqrt();
        let short = (out.design.force_short_run_variance / out.short_run_variance).sqrt();
        println!(
            "{n} ticks: long-run σ design {:.1} N, observed {:.1} N: {ratio:.2}; short mean's {:.1} N, {:.1} N: {short:.2}",
            out.design.force_long_run_variance.sqrt(),
            out.long_run_variance.sqrt(),
            out.design.force_short_run_variance.sqrt(),
            out.short_run_variance.sqrt()
        );
        assert!(out.held_var > 0.0, "{n} ticks: no held design");
        assert!(
            (0.8..=1.3).contains(&ratio) && (0.8..=1.3).contains(&short),
            "{n} ticks: design / observed {ratio} (rack mean), {short} (short mean)"
        );
    }
}

#[test]
fn a_20_ms_interval_mean_learns_the_held_error_its_sensor_noise_does_not_hide() {
    // The host averages the 1 kHz current sensor's readings, so a mean of 20 carries σ_Tm²/20
    // of its noise. Ticks white with σ 0.1 N·m (the plants' loop: 0.095–0.17) make the means
    // change by D = 2v/20 = 1e-3 N²·m² between samples, against the full current-sense
    // noise 2σ_Tm² = 8e-4 at the default σ_Tm 0.02: read against that, D is under one
    // grid step of σ_Tm² and the design learns no held error (docs/method.md#held-input).
    // The design's variance is D rounded up to σ_Tm²/20 · 2^k: [D, 4D] allows the 1 s log
    // mean's scatter and the rounding.
    let p = interval_mean();
    let (n, tick_sigma) = (20, 0.1);
    let mut eso = RackForceObserver::new(&p, TICK);
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let n01 = Normal::new(0.0, 1.0).unwrap();
    let reading = |rng: &mut rand::rngs::StdRng| {
        1.0 + tick_sigma * n01.sample(rng) + p.eso_motor_torque_noise * n01.sample(rng)
    };
    eso.step(0.0, 0.0, reading(&mut rng), TICK);
    for _ in 0..150 {
        let mean = (0..n).map(|_| reading(&mut rng)).sum::<f64>() / n as f64;
        eso.step(0.0, 0.0, mean, n as f64 * TICK);
    }
    let d = 2.0 * tick_sigma * tick_sigma / n as f64;
    let learned = eso.held_torque_var();
    assert!(
        (d..=4.0 * d).contains(&learned),
        "learned {learned:e} against D {d:e}"
    );
}

#[test]
fn the_interval_mean_design_states_the_noise_of_the_table_monitors_rate_tests() {
    // At a held host step the table monitor's rate tests widen by two σ of their own noise
    // (docs/method.md#held-input), from the design's variances for the difference of its two
    // means and for its window's slope. Measured on the synthetic actuator over 18 s, design
    // / observed σ, pair and window: 1.02 / 1.03, 1.15 / 1.09, 1.06 / 1.03, 1.13 / 1.16 at 2,
    // 5, 10, 20 ticks. Bound [0.8, 1.3], the scatter of those estimates about 1. The rack
    // mean's long-run variance in their place, read as white, gives a third of the pair's σ
    // at 20 ms with 50 / 150 ms means (71 against 217 N/s of 2σ for our plant's learned held
    // error).
    let mean = interval_mean();
    for n in [2, 5, 10, 20] {
        let out = run_for(&mean, n, 20.0);
        let dt = n as f64 * TICK;
        let (fast, slow) = windows::pair_means(dt);
        let pair = mean_difference_variance(out.design.force_pair_variance, dt, fast, slow);
        let pair_ratio = (pair / out.pair_variance).sqrt();
        let window_ratio = (out.design.force_window_variance / out.window_variance).sqrt();
        println!("{n} ticks: design / observed σ, pair {pair_ratio:.2}, window {window_ratio:.2}");
        assert!(
            (0.8..=1.3).contains(&pair_ratio) && (0.8..=1.3).contains(&window_ratio),
            "{n} ticks: pair {pair_ratio}, window {window_ratio}"
        );
    }
}
