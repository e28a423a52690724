//! Steady manoeuvres whose signals follow the estimator's own vehicle model with a true μ.

use RoadAdhesionEstimator::estimator::aukf::vehicle;
use RoadAdhesionEstimator::estimator::tire::{dugoff, force::TireForce};
use RoadAdhesionEstimator::estimator::{Inputs, Params};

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
    /// well into their nonlinear range; sideslip and yaw rate balance the model's lateral
    /// force and yaw moment ([`Scenario::steady`]).
    pub fn cornering(mu: f64) -> Self {
        Scenario {
            mu,
            speed: 20.0,
            delta: 0.04,
            sideslip: 0.0,
            yaw_rate: 0.0,
            slip: 2.0e-5,
            rack: CurveFamily::CORE,
        }
        .steady(&Params::default())
    }

    /// A steady left turn at 5° and 10 m/s (rack segment, a_y 2.9–3.3 m/s² on μ 0.35–1).
    /// At 20 m/s this angle takes the model car to its limit, where it is neutral (no load
    /// sensitivity in the tire model) and holds the turn only drifting, at |β| > 0.2 rad on
    /// μ below 0.6.
    pub fn rack_turn(mu: f64) -> Self {
        Scenario {
            delta: 5.0_f64.to_radians(),
            speed: 10.0,
            ..Scenario::cornering(mu)
        }
        .steady(&Params::default())
    }

    /// The same scenario in steady cornering: the sideslip and the yaw rate at which the
    /// model's yaw acceleration vanishes and its lateral acceleration is v_x·r (β̇ = 0), so
    /// that the inputs are those of a real car holding the turn for any duration. Nested
    /// bisections: for each β, r balances the yaw moment (it falls monotonically with r as
    /// the rear slip angles grow); a_y − v_x·r then falls monotonically with β (every slip
    /// angle shrinks, and for an understeering car r grows with β). The `sideslip` and
    /// `yaw_rate` given are overwritten.
    pub fn steady(self, p: &Params) -> Self {
        let balanced = |beta: f64| {
            let at = |r: f64| Scenario {
                sideslip: beta,
                yaw_rate: r,
                ..self
            };
            let r = bisect(-2.0, 2.0, |r| at(r).accelerations(p)[2]);
            at(r)
        };
        let beta = bisect(-0.5, 0.5, |beta| {
            let s = balanced(beta);
            s.accelerations(p)[1] - s.speed * s.yaw_rate
        });
        balanced(beta)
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
            let f0: [TireForce; 4] = std::array::from_fn(|i| {
                dugoff::normalized(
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

/// The root of `f`, falling on [`lo`, `hi`] (80 halvings: below 1e-23 of the bracket).
fn bisect(mut lo: f64, mut hi: f64, f: impl Fn(f64) -> f64) -> f64 {
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use RoadAdhesionEstimator::estimator::plausibility::SIDESLIP_MAX;

    /// Every steady scenario the tests use (AUKF, blend and rack segments, both turn
    /// directions, μ 0.3–1) is a steady state: ṙ and β̇ = a_y/v_x − r vanish to 1e-9 (the
    /// bisections resolve far finer; 1e-9 leaves room for the load fixed point), and the
    /// sideslip is one the vehicle-plausibility gate accepts.
    #[test]
    fn steady_cornering_balances_the_yaw_moment_and_the_lateral_force() {
        let p = Params::default();
        for mu in [0.3, 0.35, 0.45, 0.6, 0.75, 0.85, 1.0] {
            let turns = [0.004, 0.04, 0.0524].map(|delta| {
                Scenario {
                    delta,
                    ..Scenario::cornering(mu)
                }
                .steady(&p)
            });
            let rack = Scenario::rack_turn(mu);
            let right = Scenario {
                delta: -rack.delta,
                ..rack
            }
            .steady(&p);
            for s in turns.into_iter().chain([rack, right]) {
                let delta = s.delta;
                let [_, a_y, yaw_acc] = s.accelerations(&p);
                let beta_rate = a_y / s.speed - s.yaw_rate;
                assert!(
                    yaw_acc.abs() < 1e-9
                        && beta_rate.abs() < 1e-9
                        && s.sideslip.abs() <= SIDESLIP_MAX,
                    "μ {mu}, δ {delta}: ṙ {yaw_acc}, β̇ {beta_rate}, β {}",
                    s.sideslip
                );
            }
        }
    }
}
