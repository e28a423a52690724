//! Steady manoeuvres whose signals follow the estimator's own vehicle model with a true μ.

use RoadAdhesionEstimator::estimator::{tire, vehicle, Inputs, Params};

use crate::rack::CurveFamily;

/// A steady manoeuvre whose accelerations follow the estimator's own model with a true μ
/// ("force" mode: the whole tire curve scales with μ), and whose actuator sits in static
/// equilibrium against a synthetic rack force.
#[derive(Clone, Copy, Debug)]
pub struct Scenario {
    pub mu: f64,
    pub speed: f64,
    pub delta: f64,
    pub sideslip: f64,
    /// Initial yaw rate [rad/s]; it then ramps with the model's yaw acceleration.
    pub yaw_rate: f64,
    /// Drive slip of every wheel.
    pub slip: f64,
    /// The rack-force curves the actuator holds.
    pub rack: CurveFamily,
}

impl Scenario {
    /// A steady left turn at 20 m/s with ≈ 2.3° of wheel angle (AUKF segment) and tires
    /// well into their nonlinear range; the yaw rate balances the yaw moment.
    pub fn cornering(mu: f64) -> Self {
        Scenario {
            mu,
            speed: 20.0,
            delta: 0.04,
            sideslip: -0.02,
            yaw_rate: 0.3,
            slip: 2.0e-5,
            rack: CurveFamily::CORE,
        }
        .steady(&Params::default())
    }

    /// The same scenario with the yaw rate at which the model's yaw acceleration vanishes
    /// (bisection; the moment falls monotonically with r as the rear slip angles grow), so
    /// that the inputs are consistent for any duration.
    pub fn steady(self, p: &Params) -> Self {
        let yaw_acc = |r: f64| {
            Scenario {
                yaw_rate: r,
                ..self
            }
            .accelerations(p)[2]
        };
        let (mut lo, mut hi) = (-2.0, 2.0);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if yaw_acc(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Scenario {
            yaw_rate: 0.5 * (lo + hi),
            ..self
        }
    }

    pub fn wheel_speeds(&self, p: &Params) -> [f64; 4] {
        let steer = vehicle::wheel_steer(self.delta);
        std::array::from_fn(|i| {
            let (x, y) = vehicle::wheel_positions(p)[i];
            let vx = self.speed - self.yaw_rate * y;
            let vy = self.speed * self.sideslip.tan() + self.yaw_rate * x;
            let v_w = vx * steer[i].cos() + vy * steer[i].sin();
            v_w * (1.0 + self.slip) / p.wheel_radius
        })
    }

    /// [a_x, a_y, ṙ] = H μ at this state, with the loads solved together with the
    /// accelerations that shift them (fixed-point, three passes).
    pub fn accelerations(&self, p: &Params) -> [f64; 3] {
        let alpha = vehicle::slip_angles(p, self.delta, self.speed, self.sideslip, self.yaw_rate);
        let omega = self.wheel_speeds(p);
        let lambda = vehicle::slip_ratios(
            p,
            self.delta,
            self.speed,
            self.sideslip,
            self.yaw_rate,
            &omega,
        );
        let mut acc = [0.0; 3];
        for _ in 0..3 {
            let loads = vehicle::wheel_loads(p, acc[0], acc[1]);
            let f0: [tire::TireForce; 4] = std::array::from_fn(|i| {
                tire::normalized(
                    loads[i],
                    p.longitudinal_stiffness,
                    p.cornering_stiffness,
                    lambda[i],
                    alpha[i],
                )
            });
            let y = vehicle::measurement_matrix(p, self.delta, &f0)
                * nalgebra::Vector4::repeat(self.mu);
            acc = [y[0], y[1], y[2]];
        }
        acc
    }

    pub fn inputs(&self, p: &Params, t: f64) -> Inputs {
        let acc = self.accelerations(p);
        let yaw_rate = self.yaw_rate;
        let omega = self.wheel_speeds(p);
        let rack = self.rack.force(self.mu, self.speed, self.delta) * self.delta.signum();
        let x_r = self.delta / p.rack_to_wheel_ratio;
        let torque = rack * p.pinion_radius / p.gearbox_ratio;
        Inputs {
            front_wheel_angle: self.delta,
            vehicle_speed: self.speed,
            longitudinal_acceleration: acc[0],
            lateral_acceleration: acc[1],
            yaw_rate: yaw_rate + acc[2] * t,
            sideslip_angle: self.sideslip,
            wheel_speed: omega,
            motor_angle: p.gearbox_ratio / p.pinion_radius * x_r + torque / p.shaft_stiffness,
            rack_position: x_r,
            motor_torque: torque,
        }
    }
}
