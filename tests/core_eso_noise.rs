//! The ESO's online noise learning (docs/method.md#eso-noise-learning) against the synthetic
//! actuator of `test_kit::actuator` (exact plant, known rack force, T_m from a position
//! controller at the sample rate), with the rack held at a constant position.

use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use test_kit::actuator::{Actuator, SUB_STEP};
use RoadAdhesionEstimator::estimator::rack::design::{ActuatorModel, NoiseModel, ObserverDesign};
use RoadAdhesionEstimator::estimator::rack::observer::RackForceObserver;
use RoadAdhesionEstimator::estimator::Params;

/// Samples of (θ_m, X_r, T_m) noise: `factor` × the parameters' σ's.
struct Outcome {
    /// Learned σ's over the parameters', sampled at `marks`.
    learned: Vec<NoiseModel>,
    /// Share of the samples in the last second that were quasi-static.
    quasi_static_share: f64,
}

/// Runs `duration` s at sample interval `dt` with sensor noise `factor` × the parameters'
/// and rack force `force(t)`; records the learned noise at each time in `marks`.
/// The default parameters with noise learning on (1 s).
fn learning() -> Params {
    Params {
        eso_noise_learning_time: 1.0,
        ..Params::default()
    }
}

fn run(
    p: &Params,
    dt: f64,
    factor: f64,
    force: impl Fn(f64) -> f64,
    duration: f64,
    marks: &[f64],
) -> Outcome {
    let mut plant = Actuator::new(p);
    let mut eso = RackForceObserver::new(p, dt);
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let n01 = Normal::new(0.0, 1.0).unwrap();
    let subs = (dt / SUB_STEP).round() as usize;
    let samples = (duration / dt).round() as usize;
    let (mut learned, mut still, mut last) = (Vec::new(), 0usize, 0usize);
    let mut next_mark = marks.iter().peekable();
    for k in 0..samples {
        let t = k as f64 * dt;
        let (theta_m, x_r) = plant.sense(
            factor * p.eso_motor_angle_noise,
            factor * p.eso_rack_position_noise,
            &mut rng,
        );
        let t_cmd = plant.command(0.01, theta_m) + force(t) / plant.ratio;
        eso.step(theta_m, x_r, t_cmd, dt);
        if t >= duration - 1.0 {
            last += 1;
            still += eso.quasi_static() as usize;
        }
        if next_mark.peek().is_some_and(|&&m| t >= m) {
            next_mark.next();
            learned.push(*eso.noise());
        }
        let t_applied = t_cmd + factor * p.eso_motor_torque_noise * n01.sample(&mut rng);
        plant.advance(t_applied, subs, |j, _| force(t + j as f64 * SUB_STEP));
    }
    Outcome {
        learned,
        quasi_static_share: still as f64 / last as f64,
    }
}

#[test]
fn the_innovation_parts_add_up_to_the_designs_covariance() {
    // Σ σ_i² S_i + S_F must be the design's own S = C P⁻ Cᵀ + R: both solve the same
    // Lyapunov equation for the optimal gain; 1e-6 relative allows for the Riccati
    // iteration's stopping tolerance.
    let p = Params::default();
    let noise = NoiseModel::from_params(&p);
    for dt in [1.0e-3, 5.0e-3, 2.0e-2] {
        let d = ObserverDesign::new(&ActuatorModel::new(&p), &noise, dt);
        let parts = d.innovation_parts(&noise);
        let sum = parts[0] * noise.sigma_theta.powi(2)
            + parts[1] * noise.sigma_xr.powi(2)
            + parts[2] * noise.sigma_torque.powi(2)
            + parts[3];
        let s = d.innovation_covariance();
        for (i, j) in [(0, 0), (1, 1), (0, 1)] {
            let scale = (s[(i, i)] * s[(j, j)]).sqrt();
            assert!(
                (sum[(i, j)] - s[(i, j)]).abs() < 1e-6 * scale,
                "dt {dt}: S[{i},{j}] {} vs parts {}",
                s[(i, j)],
                sum[(i, j)]
            );
        }
    }
}

#[test]
fn three_times_the_parameters_noise_is_learned_and_the_rack_turns_quasi_static() {
    let p = learning();
    let out = run(&p, 1e-3, 3.0, |_| 1000.0, 4.0, &[3.99]);
    let n = out.learned[0];
    // The position sensors' factor: 3 within ±20 % (a 1 s log mean of ~1000 samples scatters
    // a few %, the model's coupling of θ_m and T_m noise more).
    let lambda = n.sigma_theta / p.eso_motor_angle_noise;
    assert!((2.4..=3.6).contains(&lambda), "learned factor {lambda}");
    // T_m's noise is learned too, not left at the parameter (3 within a factor 2: it is
    // seen only through the motion it causes).
    let torque = n.sigma_torque / p.eso_motor_torque_noise;
    assert!(
        (1.5..=6.0).contains(&torque),
        "learned torque factor {torque}"
    );
    // With the learned noise the innovation test passes on a held rack most of the time
    // (the test's own noise allowance lets through ≥ 90 % on consistent data).
    assert!(
        out.quasi_static_share > 0.9,
        "quasi-static {}",
        out.quasi_static_share
    );
    let mut q = p;
    q.eso_noise_learning_time = 0.0;
    let fixed = run(&q, 1e-3, 3.0, |_| 1000.0, 4.0, &[]);
    assert!(
        fixed.quasi_static_share < 0.1,
        "without learning the test must fail at 3x noise: {}",
        fixed.quasi_static_share
    );
}

#[test]
fn noise_that_fits_the_parameters_keeps_them() {
    // The innovations pass the quasi-static test's allowance, so the design is the
    // parameters' one, bit for bit.
    let p = learning();
    let out = run(&p, 1e-3, 1.0, |_| 1000.0, 3.0, &[2.99]);
    assert_eq!(out.learned[0], NoiseModel::from_params(&p));
}

#[test]
fn a_force_step_is_not_learned_as_noise() {
    // A 3 kN step in the rack force (a μ step under a held wheel) at 3 s, with 3x noise:
    // the σ's learned by 4 s stay within 25 % above the true ones (3x the parameters). 25 %:
    // the learning's own scatter between 3 and 4 s without a step is about that; a mean of
    // ν² clipped at 5σ instead of the log mean learned σ_Tm 4.9x here.
    let p = learning();
    let step = |t: f64| if t < 3.0 { 1000.0 } else { 4000.0 };
    let n = run(&p, 1e-3, 3.0, step, 4.0, &[3.99]).learned[0];
    for (learned, parameter, name) in [
        (n.sigma_theta, p.eso_motor_angle_noise, "theta"),
        (n.sigma_xr, p.eso_rack_position_noise, "x_r"),
        (n.sigma_torque, p.eso_motor_torque_noise, "torque"),
    ] {
        let factor = learned / parameter;
        assert!(
            factor < 3.0 * 1.25,
            "{name}: learned {factor}x the parameter, true 3x"
        );
    }
}
