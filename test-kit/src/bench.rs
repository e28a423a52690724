//! The bench drive: a steady turn at 50 km/h on μ = 0.5 with sensor noise, and a ready
//! estimator on the bench table. Used by the criterion benches and the profiling examples.
//!
//! Why synthetic: the benches must not depend on the Python plant or on a calibrated
//! table. What matters for cost is that every branch of `Estimator::step` runs the way it
//! does on a real drive: the excitation gate open (the AUKF updates every sample), the
//! observer settled and the table inverting a force, with noisy inputs so that the
//! data-dependent parts (eigen-decompositions, divergence test) see realistic data.

use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use RoadAdhesionEstimator::estimator::tire::magic_formula::MagicFormula;
use RoadAdhesionEstimator::estimator::{Estimator, Inputs, Params};

use crate::rack::{bench_table, CurveFamily};
use crate::scenario::Scenario;

/// Sample time of one estimator step [s] (the FMU's default internalStepSize).
pub const DT: f64 = 1.0e-3;
/// 50 km/h, the paper's test speed.
pub const SPEED: f64 = 50.0 / 3.6;
/// True road friction of the bench drive: low enough that the steady turn at
/// [`DELTA_AUKF`] uses more than `minTireUtilisation` of it, so the AUKF gate is open.
pub const MU: f64 = 0.5;
/// |δ| [rad] of the AUKF segment's bench turn (below angleLow = 2.78°).
pub const DELTA_AUKF: f64 = 0.04;
/// |δ| [rad] of the rack segment's bench turn (above angleHigh = 3.2°).
pub const DELTA_RACK: f64 = 0.1;
/// Sensor noise of the roadsim `sim` preset (the paper's CarSim co-simulation), relative to
/// the `hil` preset's σ's written in [`drive`].
pub const SIM_NOISE: f64 = 0.1;

/// Estimator with default parameters (AUKF, filterType 1) or the plain UKF (filter_type 0)
/// on the bench table.
pub fn estimator(filter_type: i32) -> Estimator {
    let params = Params {
        filter_type,
        ..Params::default()
    };
    Estimator::new(params, bench_table()).expect("default parameters are valid")
}

/// The Magic Formula of the shipped `resources/paper_car.tir`.
pub fn paper_car_tire() -> MagicFormula {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../resources/paper_car.tir");
    let text = std::fs::read_to_string(path).expect("resources/paper_car.tir");
    MagicFormula::from_tir_text(&text).expect("the shipped .tir is valid")
}

/// Default parameters with the Magic Formula of `resources/paper_car.tir` (tireModel 1).
pub fn magic_formula_estimator() -> Estimator {
    let params = Params {
        tire_model: 1,
        ..Params::default()
    };
    Estimator::with_tire(params, bench_table(), Some(paper_car_tire()))
        .expect("default parameters are valid")
}

/// The bench turn at front wheel angle `delta` [rad]: body sideslip −0.02 rad (the rear
/// tires well into their nonlinear range, where μ is observable), a light drive slip, the
/// actuator holding the bench table's rack force.
pub fn turn(delta: f64) -> Scenario {
    Scenario {
        mu: MU,
        speed: SPEED,
        delta,
        sideslip: -0.02,
        yaw_rate: 0.0,
        slip: 2.0e-5,
        rack: CurveFamily::FIXTURE,
    }
    .steady(&Params::default())
}

/// `n` samples of [`turn`], consistent with the estimator's model, with Gaussian sensor
/// noise of `noise` times the roadsim `hil` preset's σ's (0: exact signals).
pub fn drive(delta: f64, noise: f64, n: usize, seed: u64) -> Vec<Inputs> {
    let u = turn(delta).inputs(&Params::default(), 0.0);
    let mut rng = StdRng::seed_from_u64(seed);
    let scale = noise;
    let mut noise =
        |sigma: f64| Normal::new(0.0, scale * sigma).map_or(0.0, |d| d.sample(&mut rng));
    (0..n)
        .map(|_| Inputs {
            front_wheel_angle: u.front_wheel_angle + noise(3e-4),
            vehicle_speed: u.vehicle_speed + noise(0.03),
            longitudinal_acceleration: u.longitudinal_acceleration + noise(0.05),
            lateral_acceleration: u.lateral_acceleration + noise(0.05),
            yaw_rate: u.yaw_rate + noise(0.003),
            sideslip_angle: u.sideslip_angle + noise(1e-3),
            wheel_speed: u.wheel_speed.map(|w| w + noise(0.05)),
            motor_angle: u.motor_angle + noise(2e-4),
            rack_position: u.rack_position + noise(2e-6),
            motor_torque: u.motor_torque + noise(0.02),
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

/// CPU time of the calling thread [s]: unlike wall time, it does not grow when other jobs
/// take the core away.
pub fn thread_cpu_seconds() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid clock id and a pointer to a live timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}
