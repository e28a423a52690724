//! Rack-path validity: the ESO's force counts as the tables' quasi-static force only while
//! the rack is slow, the innovations small, and the observer has settled after the last
//! transient (docs/method.md#rack-quasi-static). Plant: the exact ZOH actuator of
//! tests/core_rack_observer.rs, with a position-dependent (tire-like) rack force.

use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use test_kit::actuator::{Actuator, SUB_STEP};
use RoadAdhesionEstimator::estimator::rack::observer::RackForceObserver;
use RoadAdhesionEstimator::estimator::Params;

const DT: f64 = 1.0e-3;
/// Quasi-static rack force per metre of rack: S1's 1.27 kN at 24 mm.
const RACK_STIFFNESS: f64 = 5.3e4;

struct Sample {
    t: f64,
    true_force: f64,
    force: f64,
    quasi_static: bool,
}

/// Rack reference `x_ref(t)` tracked by a motor-angle position loop; realistic sensor noise
/// (the ESO's design noise).
fn simulate(p: &Params, x_ref: impl Fn(f64) -> f64, duration: f64) -> Vec<Sample> {
    let mut plant = Actuator::new(p);
    let mut eso = RackForceObserver::new(p, DT);
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let n01 = Normal::new(0.0, 1.0).unwrap();
    let mut out = Vec::new();
    for k in 0..(duration / DT).round() as usize {
        let t = k as f64 * DT;
        let (theta_m, x_r) =
            plant.sense(p.eso_motor_angle_noise, p.eso_rack_position_noise, &mut rng);
        let true_force = RACK_STIFFNESS * plant.x[2];
        // Feed-forward of the measured-position force, as a steering controller would.
        let t_cmd = plant.command(x_ref(t), theta_m) + RACK_STIFFNESS * x_r / plant.ratio;
        let force = eso.step(theta_m, x_r, t_cmd, DT);
        out.push(Sample {
            t,
            true_force,
            force,
            quasi_static: eso.quasi_static(),
        });
        let t_applied = t_cmd + p.eso_motor_torque_noise * n01.sample(&mut rng);
        let subs = (DT / SUB_STEP).round() as usize;
        plant.advance(t_applied, subs, |_, x| RACK_STIFFNESS * x[2]);
    }
    out
}

#[test]
fn fast_steering_step_is_not_quasi_static_and_supported_forces_are_accurate() {
    // S1's step: 2.22° → 11.11° of wheel angle, i.e. 4.8 → 24.2 mm of rack at 8 rad/m, in
    // 0.25 s (about 80 mm/s, 20x the calibration sweep rate), from 1 s; held to 2 s.
    let p = Params::default();
    let x_ref = |t: f64| 0.0048 + 0.0194 * ((t - 1.0) / 0.25).clamp(0.0, 1.0);
    let run = simulate(&p, x_ref, 2.0);
    let during = run.iter().filter(|s| s.t >= 1.02 && s.t < 1.25);
    // Once the rack moves, nothing during the ramp may count as quasi-static.
    assert!(
        during.clone().all(|s| !s.quasi_static),
        "a sample during the ramp was quasi-static"
    );
    // Wherever the force counts, its error must be noise only: within 5 of the ESO's design
    // 1-σ (a 5-σ excursion in 1500 samples has probability below 1e-3). This plant is the
    // ESO's own model, so the transient error is small here; the lag that motivated the gate
    // comes from the Python plant (docs/method.md#rack-quasi-static) and is checked through the FMU.
    let worst = run
        .iter()
        .filter(|s| s.t >= 0.5 && s.quasi_static)
        .map(|s| (s.force - s.true_force).abs())
        .fold(0.0, f64::max);
    let worst_any = run
        .iter()
        .filter(|s| s.t >= 0.5)
        .map(|s| (s.force - s.true_force).abs())
        .fold(0.0, f64::max);
    let back = run
        .iter()
        .filter(|s| s.t >= 1.25 && s.quasi_static)
        .map(|s| s.t)
        .next()
        .unwrap_or(f64::NAN);
    println!("worst supported force error {worst:.1} N (unsupported {worst_any:.0} N); quasi-static again at {back:.3} s");
    let sigma = RackForceObserver::new(&p, DT).force_std();
    assert!(
        worst < 5.0 * sigma,
        "supported force error {worst} N, 1-σ {sigma} N"
    );
    // The gate must not be a permanent hold: quasi-static again within 0.3 s of the stop
    // (the observer's own settling is five 9 ms time constants; the rest is the position
    // loop's overshoot).
    assert!(back < 1.55, "quasi-static again only at {back}");
}

#[test]
fn calibration_rate_sweep_stays_quasi_static() {
    // The tables were calibrated by sweeps of at most 15° · 1.05 in 8 s (1.97°/s, 4.3 mm/s of
    // rack). A sweep at 1.8°/s must count as quasi-static on at least 99 % of its samples
    // after the observer settles (the rack speed noise is 2.5e-4 rad/s of wheel angle, 140x
    // below the 0.035 rad/s limit, so only the start of motion may drop out).
    let p = Params::default();
    let rate = 1.8_f64.to_radians() / p.rack_to_wheel_ratio;
    let run = simulate(&p, |t: f64| rate * (t - 0.5).max(0.0), 4.0);
    let window: Vec<_> = run.iter().filter(|s| s.t >= 0.5).collect();
    let share = window.iter().filter(|s| s.quasi_static).count() as f64 / window.len() as f64;
    println!("quasi-static share during a 1.8°/s sweep: {share:.4}");
    assert!(share >= 0.99, "share {share}");
}
