//! Inputs shared by the criterion benches (`benches/estimator.rs`) and the profiling
//! example (`examples/step_profile.rs`, included with `#[path]`): a synthetic but
//! physically consistent cornering drive and a synthetic rack table on the shipped grid.
//!
//! Why synthetic: the benches must not depend on the Python plant or on a calibrated
//! table. What matters for cost is that every branch of `Estimator::step` runs the way it
//! does on a real drive: the excitation gate open (the AUKF updates every sample), the
//! observer settled and the table inverting a force, with noisy inputs so that the
//! data-dependent parts (Jacobi sweeps, divergence test) see realistic data.
#![allow(dead_code)] // each bench/example uses a different subset

pub mod fmu;

use nalgebra::Vector4;
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use RoadAdhesionEstimator::estimator::{vehicle, Estimator, Inputs, Params, RackTable};

/// Sample time of one estimator step [s] (the FMU's default internalStepSize).
pub const DT: f64 = 1.0e-3;
/// 50 km/h, the paper's test speed.
pub const SPEED: f64 = 50.0 / 3.6;
/// Synthetic rack force at saturation [N] (the FMI test fixture's curve family).
const RACK_FORCE_SCALE: f64 = 3000.0;

/// Rack-force table on the shipped grid (5 μ curves, 0–120 km/h every 5 km/h, |δ| 0–0.2 rad
/// every 1 mrad): F = (1 + v/30)·3000·μ·tanh(40|δ|/μ), the fixture's curve family
/// (`tests/fixtures/fmi/README.md`) on a grid of the real table's size.
pub fn rack_table() -> RackTable {
    let mu = [0.2, 0.4, 0.6, 0.8, 1.0];
    let speeds: Vec<f64> = (0..25).map(|i| i as f64 * 5.0 / 3.6).collect();
    let angles: Vec<f64> = (0..=200).map(|i| i as f64 * 1.0e-3).collect();
    let force: Vec<Vec<Vec<f64>>> = speeds
        .iter()
        .map(|v| {
            mu.iter()
                .map(|m| angles.iter().map(|a| table_force(*v, *m, *a)).collect())
                .collect()
        })
        .collect();
    let json = serde_json::json!({
        "format": "road-adhesion-rack-table",
        "version": 1,
        "description": "SYNTHETIC bench table (benches/support/mod.rs), not a calibration",
        "mu": mu, "speeds": speeds, "angles": angles, "force": force,
    });
    RackTable::from_json_str(&json.to_string()).expect("synthetic table is valid")
}

fn table_force(speed: f64, mu: f64, angle: f64) -> f64 {
    (1.0 + speed / 30.0) * RACK_FORCE_SCALE * mu * (40.0 * angle / mu).tanh()
}

/// Estimator with default parameters (AUKF, filterType 1) or the plain UKF (filter_type 0).
pub fn estimator(filter_type: i32) -> Estimator {
    let params = Params {
        filter_type,
        ..Params::default()
    };
    Estimator::new(params, rack_table()).expect("default parameters are valid")
}

/// True road friction of the bench drive.
pub const MU: f64 = 0.8;
/// Body sideslip of the bench drive [rad]: puts the rear tires well into their nonlinear
/// range, where μ is observable.
const SIDESLIP: f64 = -0.02;
/// Drive slip of every wheel (a light traction force).
const DRIVE_SLIP: f64 = 2.0e-5;

/// Wheel spin speeds [rad/s] that give every wheel the drive slip.
fn wheel_speeds(p: &Params, delta: f64, yaw_rate: f64) -> [f64; 4] {
    let steer = vehicle::wheel_steer(delta);
    let pos = vehicle::wheel_positions(p);
    std::array::from_fn(|i| {
        let (x, y) = pos[i];
        let vx = SPEED - yaw_rate * y;
        let vy = SPEED * SIDESLIP.tan() + yaw_rate * x;
        (vx * steer[i].cos() + vy * steer[i].sin()) * (1.0 + DRIVE_SLIP) / p.wheel_radius
    })
}

/// [a_x, a_y, ṙ] = H(μ)·μ, the estimator's own model with tires scaled by μ (the paper's
/// CarSim-like case), with the loads solved together with the accelerations that shift
/// them (fixed point, three passes).
fn accelerations(p: &Params, delta: f64, yaw_rate: f64) -> [f64; 3] {
    let alpha = vehicle::slip_angles(p, delta, SPEED, SIDESLIP, yaw_rate);
    let omega = wheel_speeds(p, delta, yaw_rate);
    let lambda = vehicle::slip_ratios(p, delta, SPEED, SIDESLIP, yaw_rate, &omega);
    let mut acc = [0.0; 3];
    for _ in 0..3 {
        let loads = vehicle::wheel_loads(p, acc[0], acc[1]);
        let f0 = vehicle::normalized_forces(p, &loads, &lambda, &alpha);
        let y = vehicle::measurement_matrix(p, delta, &f0) * Vector4::repeat(MU);
        acc = [y[0], y[1], y[2]];
    }
    acc
}

/// The yaw rate at which the model's yaw acceleration vanishes (bisection: the yaw moment
/// falls monotonically with r as the rear slip angles grow), so the turn is steady.
fn steady_yaw_rate(p: &Params, delta: f64) -> f64 {
    let (mut lo, mut hi) = (-2.0, 2.0);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if accelerations(p, delta, mid)[2] > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Sensor noise of the roadsim `sim` preset (the paper's CarSim co-simulation), relative to
/// the `hil` preset's σ's written in [`drive`].
pub const SIM_NOISE: f64 = 0.1;

/// `n` samples of a steady turn at front wheel angle `delta` [rad], 50 km/h and μ = 0.8,
/// consistent with the estimator's model, with a quasi-static actuator holding the
/// synthetic rack force, and Gaussian sensor noise of `noise` times the roadsim `hil`
/// preset's σ's (0: exact signals).
pub fn drive(delta: f64, noise: f64, n: usize, seed: u64) -> Vec<Inputs> {
    let p = Params::default();
    let yaw_rate = steady_yaw_rate(&p, delta);
    let acc = accelerations(&p, delta, yaw_rate);
    let omega = wheel_speeds(&p, delta, yaw_rate);
    let rack = delta / p.rack_to_wheel_ratio;
    let gear = p.gearbox_ratio / p.pinion_radius;
    // Motor torque balances the rack force through the gear; the shaft twists by T/K_m.
    let torque = table_force(SPEED, MU, delta.abs()) * delta.signum() / gear;
    let motor_angle = gear * rack + torque / p.shaft_stiffness;
    let mut rng = StdRng::seed_from_u64(seed);
    let scale = noise;
    let mut noise =
        |sigma: f64| Normal::new(0.0, scale * sigma).map_or(0.0, |d| d.sample(&mut rng));
    (0..n)
        .map(|_| Inputs {
            front_wheel_angle: delta + noise(3e-4),
            vehicle_speed: SPEED + noise(0.03),
            longitudinal_acceleration: acc[0] + noise(0.05),
            lateral_acceleration: acc[1] + noise(0.05),
            yaw_rate: yaw_rate + noise(0.003),
            sideslip_angle: SIDESLIP + noise(1e-3),
            wheel_speed: omega.map(|w| w + noise(0.05)),
            motor_angle: motor_angle + noise(2e-4),
            rack_position: rack + noise(2e-6),
            motor_torque: torque + noise(0.02),
        })
        .collect()
}

/// Runs `est` over `inputs` once, so that the yaw-rate derivative, the observer and the
/// AUKF are past their start-up transients before anything is measured.
pub fn warm_up(est: &mut Estimator, inputs: &[Inputs]) {
    for u in inputs {
        est.step(u, DT);
    }
}
