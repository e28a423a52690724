//! Rack-force ESO against a synthetic steer-by-wire actuator with a known rack force.
//!
//! The plant is `test_kit::actuator`: simulated exactly (the ZOH matrix exponential of the
//! plant itself at 10 µs sub-steps) with the known rack force held per sub-step and a
//! position controller producing T_m at the estimator's sample rate.

use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use test_kit::actuator::{Actuator, SUB_STEP};
use RoadAdhesionEstimator::estimator::rack::design::{ActuatorModel, NoiseModel, ObserverDesign};
use RoadAdhesionEstimator::estimator::rack::observer::RackForceObserver;
use RoadAdhesionEstimator::estimator::Params;

#[derive(Clone, Copy)]
enum Force {
    Step,
    Ramp,
    Sine,
}

impl Force {
    /// Known rack force [N]: a 1 kN step at 0.5 s; a 0 → 1 kN ramp over 0.5–1.0 s; a 1 kN,
    /// 2 Hz sine from 0.5 s.
    fn at(self, t: f64) -> f64 {
        let s = (t - 0.5).max(0.0);
        match self {
            Force::Step => {
                if t >= 0.5 {
                    1000.0
                } else {
                    0.0
                }
            }
            Force::Ramp => 1000.0 * (s / 0.5).min(1.0),
            Force::Sine => 1000.0 * (2.0 * std::f64::consts::PI * 2.0 * s).sin(),
        }
    }
}

struct Noise {
    theta: f64,
    xr: f64,
    torque: f64,
}

struct Run {
    /// (time, true F, estimated F) per sample.
    trace: Vec<(f64, f64, f64)>,
}

impl Run {
    fn rms_error(&self, from: f64) -> f64 {
        let e: Vec<f64> = self
            .trace
            .iter()
            .filter(|s| s.0 >= from)
            .map(|s| s.2 - s.1)
            .collect();
        (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
    }
    fn max_error(&self, from: f64) -> f64 {
        self.trace
            .iter()
            .filter(|s| s.0 >= from)
            .map(|s| (s.2 - s.1).abs())
            .fold(0.0, f64::max)
    }
    /// First time after which |error| stays below `tol`.
    fn settling_time(&self, tol: f64) -> f64 {
        let mut t_set = 0.0;
        for s in &self.trace {
            if (s.2 - s.1).abs() > tol {
                t_set = s.0;
            }
        }
        t_set
    }
}

fn simulate(p: &Params, dt: f64, force: Force, noise: &Noise, duration: f64, seed: u64) -> Run {
    let mut plant = Actuator::new(p);
    let mut eso = RackForceObserver::new(p, dt);
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let n01 = Normal::new(0.0, 1.0).unwrap();
    let subs = (dt / SUB_STEP).round() as usize;
    let samples = (duration / dt).round() as usize;
    let mut trace = Vec::with_capacity(samples);
    for k in 0..samples {
        let t = k as f64 * dt;
        let (theta_m, x_r) = plant.sense(noise.theta, noise.xr, &mut rng);
        // Steering reference: a slow 0.5 Hz, 20 mm rack sine; feed-forward of the force.
        let x_ref = 0.02 * (2.0 * std::f64::consts::PI * 0.5 * t).sin();
        let t_cmd = plant.command(x_ref, theta_m) + force.at(t) / plant.ratio;
        let f_hat = eso.step(theta_m, x_r, t_cmd, dt);
        trace.push((t, force.at(t), f_hat));
        // The motor delivers the command plus torque noise, held over the sample.
        let t_applied = t_cmd + noise.torque * n01.sample(&mut rng);
        plant.advance(t_applied, subs, |j, _| force.at(t + j as f64 * SUB_STEP));
    }
    Run { trace }
}

const CLEAN: Noise = Noise {
    theta: 0.0,
    xr: 0.0,
    torque: 0.0,
};
const REALISTIC: Noise = Noise {
    theta: 2.0e-4,
    xr: 2.0e-6,
    torque: 0.02,
};

const STEPS: [f64; 3] = [1.0e-4, 1.0e-3, 1.0e-2];

#[test]
fn zoh_is_exact_at_every_step_size() {
    // Φ(10 ms) must equal Φ(0.1 ms)^100 (semigroup property of the exact ZOH). 1e-8 relative
    // leaves room for 100 rounded products of a matrix with entries over 14 decades.
    let m = ActuatorModel::new(&Params::default());
    let (big, gbig) = m.discretize(1.0e-2);
    let (small, gsmall) = m.discretize(1.0e-4);
    let mut phi = nalgebra::SMatrix::<f64, 6, 6>::identity();
    let mut gamma = nalgebra::SVector::<f64, 6>::zeros();
    for _ in 0..100 {
        gamma = small * gamma + gsmall;
        phi = small * phi;
    }
    for c in 0..6 {
        let scale = big.column(c).norm().max(1e-300);
        assert!(
            (big.column(c) - phi.column(c)).norm() < 1e-8 * scale,
            "column {c}"
        );
    }
    assert!((gbig - gamma).norm() < 1e-8 * gbig.norm());
}

#[test]
fn error_dynamics_eigenvalues_lie_in_the_open_left_half_plane() {
    // Discrete poles z of Φ(I − KC) map to s = ln(z)/dt. Re(s) < −50 rad/s (a 20 ms time
    // constant) keeps the observer's five-time-constant settling inside 0.1 s.
    let p = Params::default();
    for dt in STEPS {
        let d = ObserverDesign::new(&ActuatorModel::new(&p), &NoiseModel::from_params(&p), dt);
        for z in d.error_dynamics().complex_eigenvalues().iter() {
            let re_s = z.norm().ln() / dt;
            assert!(re_s < -50.0, "dt {dt}: pole z = {z}, Re(s) = {re_s}");
        }
        println!(
            "dt {dt}: slowest error time constant {:.2} ms",
            1e3 * d.time_constant()
        );
    }
    // Eq. 41's gains (Z_1…Z_6) of the documented design at 1 ms, for the record.
    let eso = RackForceObserver::new(&p, 1.0e-3);
    let l = eso.injection_gains();
    println!(
        "Z1..Z6 = {:.3e} {:.3e} {:.3e} {:.3e} {:.3e} {:.3e}",
        l[(0, 0)],
        l[(1, 0)],
        l[(2, 1)],
        l[(3, 1)],
        l[(4, 0)],
        l[(4, 1)]
    );
    for v in l.iter() {
        assert!(v.is_finite());
    }
}

#[test]
fn kalman_gain_solves_the_riccati_equation() {
    // The design must be the steady state of the Kalman recursion: with K = P⁻Cᵀ(CP⁻Cᵀ+R)⁻¹,
    // P⁺ = (I−KC)P⁻(I−KC)ᵀ + KRKᵀ and P⁻ = ΦP⁺Φᵀ + Q. Checked entrywise relative to the
    // diagonal scale of each entry (states span 14 decades); 1e-9 is far above the 1e-13
    // stopping rule's residual, far below anything that would change a gain.
    let p = Params::default();
    let c = {
        let mut c = nalgebra::SMatrix::<f64, 2, 6>::zeros();
        c[(0, 0)] = 1.0;
        c[(1, 2)] = 1.0;
        c
    };
    for dt in STEPS {
        let d = ObserverDesign::new(&ActuatorModel::new(&p), &NoiseModel::from_params(&p), dt);
        let s = c * d.p_prior * c.transpose() + d.r;
        let k = d.p_prior * c.transpose() * s.try_inverse().unwrap();
        let ikc = nalgebra::SMatrix::<f64, 6, 6>::identity() - k * c;
        let post = ikc * d.p_prior * ikc.transpose() + k * d.r * k.transpose();
        let prior = d.phi * post * d.phi.transpose() + d.q;
        for i in 0..6 {
            for j in 0..6 {
                let scale = (d.p_prior[(i, i)] * d.p_prior[(j, j)]).sqrt();
                assert!(
                    (prior[(i, j)] - d.p_prior[(i, j)]).abs() < 1e-9 * scale,
                    "dt {dt} P⁻[{i},{j}]"
                );
                assert!(
                    (k[(i, j % 2)] - d.gain[(i, j % 2)]).abs()
                        <= 1e-9 * d.gain.column(j % 2).abs().max()
                );
            }
        }
    }
}

#[test]
fn bandwidth_only_gains_amplify_position_noise_into_kilonewtons() {
    // The trap of method notes §5, shown rather than asserted in prose: a design that
    // pretends F_e may change arbitrarily fast (force-rate drift 10⁹ N/s) leans on the
    // noisy positions; its error on the same noisy run exceeds 300 N (30 %), over ten times
    // the documented design's.
    let p = Params {
        eso_force_rate_noise: 1.0e9,
        ..Params::default()
    };
    let run = simulate(&p, 1.0e-3, Force::Sine, &REALISTIC, 2.0, 1);
    println!("bandwidth-only rms error {:.0} N", run.rms_error(0.6));
    assert!(run.rms_error(0.6) > 300.0);
}

#[test]
fn settles_on_steps_ramps_and_sine_at_every_step_size() {
    let p = Params::default();
    for dt in STEPS {
        // 1 kN step at 0.5 s: within 20 N (2 %) after at most 0.1 s (measured 32–60 ms).
        let step = simulate(&p, dt, Force::Step, &CLEAN, 1.5, 1);
        let settle = step.settling_time(20.0) - 0.5;
        assert!(settle < 0.1, "dt {dt}: step settles in {settle} s");
        // 2 kN/s ramp: the Ḟ state tracks it without lag; within 20 N from 0.1 s after its
        // start and after its end.
        let ramp = simulate(&p, dt, Force::Ramp, &CLEAN, 1.5, 1);
        assert!(
            ramp.max_error(0.6) < 20.0,
            "dt {dt}: ramp error {}",
            ramp.max_error(0.6)
        );
        // 1 kN, 2 Hz sine: RMS error under 3 % of the amplitude once settled (from 0.6 s).
        let sine = simulate(&p, dt, Force::Sine, &CLEAN, 2.0, 1);
        assert!(
            sine.rms_error(0.6) < 30.0,
            "dt {dt}: sine rms error {}",
            sine.rms_error(0.6)
        );
        println!(
            "dt {dt}: step settle {:.1} ms, ramp max err {:.2} N, sine rms err {:.2} N",
            1e3 * settle,
            ramp.max_error(0.6),
            sine.rms_error(0.6)
        );
    }
}

#[test]
fn realistic_sensor_noise_keeps_the_force_error_within_a_few_percent() {
    // σ_θm = 2e-4 rad, σ_Xr = 2 µm, σ_Tm = 0.02 N·m (≈ 42 N at the rack per sample). Gains
    // placed for bandwidth alone turn this into kN errors (method notes §5). Bound: RMS
    // error ≤ 3 % of the 1 kN sine at 0.1 and 1 ms, 6 % at 10 ms, where there are 10× fewer
    // samples per second to average (measured ≈ 1.3 %, 2.5 %, 4.8 %). Worst of three seeds.
    let p = Params::default();
    for (dt, bound) in [(1.0e-4, 30.0), (1.0e-3, 30.0), (1.0e-2, 60.0)] {
        let worst = (1..=3)
            .map(|seed| simulate(&p, dt, Force::Sine, &REALISTIC, 2.0, seed).rms_error(0.6))
            .fold(0.0, f64::max);
        println!("dt {dt}: noisy sine rms error {worst:.2} N");
        assert!(worst < bound, "dt {dt}: rms error {worst} N");
    }
}

#[test]
fn design_sigma_matches_the_measured_noise() {
    // The design's 1-σ of F_e (reported through muStd) must be honest: the measured RMS error
    // on a constant force under realistic noise lies within a factor 2 of it.
    let p = Params::default();
    let dt = 1.0e-3;
    let run = simulate(&p, dt, Force::Step, &REALISTIC, 2.0, 7);
    let eso = RackForceObserver::new(&p, dt);
    let ratio = run.rms_error(0.7) / eso.force_std();
    println!(
        "measured/design sigma {ratio:.2} (design {:.1} N)",
        eso.force_std()
    );
    assert!(ratio > 0.5 && ratio < 2.0, "{ratio}");
}

#[test]
fn long_run_variance_predicts_the_spread_of_averaged_forces() {
    // The rack μ averages the ESO force error over ~0.1 s; its 1-σ then rests on the design's
    // long-run variance (Σ of the error's autocovariance). Measured: the variance of 50 ms
    // block means of the error on a constant force under realistic noise, times the block
    // length, must match it within a factor 2 (50 blocks per seed and 8 seeds, so the
    // estimate's own spread is about ±10 %; P⁺ alone, the white-noise assumption, would
    // under-read it by the error's correlation time in samples, > 2).
    let p = Params::default();
    let dt = 1.0e-3;
    let block = 50;
    let mut sum_sq = 0.0;
    let mut count = 0;
    for seed in 0..8 {
        let run = simulate(&p, dt, Force::Step, &REALISTIC, 3.2, 100 + seed);
        let err: Vec<f64> = run
            .trace
            .iter()
            .filter(|s| s.0 >= 0.7)
            .map(|s| s.2 - s.1)
            .collect();
        for chunk in err.chunks_exact(block) {
            let mean = chunk.iter().sum::<f64>() / block as f64;
            sum_sq += mean * mean;
            count += 1;
        }
    }
    let measured = sum_sq / count as f64 * block as f64;
    let eso = RackForceObserver::new(&p, dt);
    let design = eso.force_long_run_variance();
    let white = eso.force_std().powi(2);
    println!("long-run variance: measured {measured:.0} N², design {design:.0} N², P⁺ {white:.0} N² ({count} blocks)");
    let ratio = measured / design;
    assert!(
        ratio > 0.5 && ratio < 2.0,
        "measured/design long-run variance {ratio}"
    );
    assert!(
        measured > 2.0 * white,
        "the error is not correlated enough to need the long-run variance"
    );
}
