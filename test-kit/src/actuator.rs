//! The steer-by-wire actuator as a plant for the rack-force observer tests: the ESO's own
//! model integrated exactly (its ZOH matrix exponential at 10 µs sub-steps, the rack force
//! held per sub-step) under a motor-angle position loop. No explicit integrator touches the
//! stiff shaft mode (~2·10⁵ rad/s).

use nalgebra::SVector;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use RoadAdhesionEstimator::estimator::rack::design::{ActuatorModel, StateMatrix, StateVector};
use RoadAdhesionEstimator::estimator::Params;

/// Integration sub-step of the plant [s].
pub const SUB_STEP: f64 = 1.0e-5;

/// The actuator state [θ_m, θ̇_m, X_r, Ẋ_r, F_e, Ḟ_e] and its exact sub-step dynamics.
pub struct Actuator {
    pub x: SVector<f64, 6>,
    phi: StateMatrix,
    gamma: StateVector,
    /// Gear ratio G_m / r_p: motor radians per metre of rack.
    pub ratio: f64,
    kp: f64,
    kd: f64,
}

impl Actuator {
    /// At rest at the centre, with a position loop of about 30 rad/s (stable at every
    /// sample time the tests use).
    pub fn new(p: &Params) -> Self {
        let (phi, gamma) = ActuatorModel::new(p).discretize(SUB_STEP);
        Self {
            x: SVector::zeros(),
            phi,
            gamma,
            ratio: p.gearbox_ratio / p.pinion_radius,
            kp: p.motor_inertia * 30.0_f64.powi(2),
            kd: 2.0 * 0.7 * 30.0 * p.motor_inertia,
        }
    }

    /// Motor angle and rack position as sensors with these 1-σ's read them.
    pub fn sense(&self, sigma_theta: f64, sigma_xr: f64, rng: &mut StdRng) -> (f64, f64) {
        let n01 = Normal::new(0.0, 1.0).unwrap();
        let theta_m = self.x[0] + sigma_theta * n01.sample(rng);
        let x_r = self.x[2] + sigma_xr * n01.sample(rng);
        (theta_m, x_r)
    }

    /// The position loop's torque toward rack position `x_ref` from the measured motor
    /// angle (the caller adds any feed-forward).
    pub fn command(&self, x_ref: f64, theta_m: f64) -> f64 {
        self.kp * (self.ratio * x_ref - theta_m) - self.kd * self.x[1]
    }

    /// Advances `subs` sub-steps with the motor torque `t_m` held; before each, the rack
    /// force is set to `force(j, x)` (sub-step j, the state).
    pub fn advance(
        &mut self,
        t_m: f64,
        subs: usize,
        force: impl Fn(usize, &SVector<f64, 6>) -> f64,
    ) {
        for j in 0..subs {
            self.x[4] = force(j, &self.x);
            self.x = self.phi * self.x + self.gamma * t_m;
        }
    }
}
