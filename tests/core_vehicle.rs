//! The measurement matrix H against an independent force-and-moment sum.

use nalgebra::{Rotation2, Vector2, Vector3};
use rand::{Rng, SeedableRng};
use RoadAdhesionEstimator::estimator::{tire, vehicle, Params};

#[test]
fn h_times_mu_equals_the_direct_force_and_moment_sum() {
    // Random states and μ's. The reference rotates each wheel force with a rotation
    // matrix, sums forces, and takes moments with a 3-D cross product r × F, so it shares
    // no algebra with H. Agreement to 1e-9 relative (rounding of a few products).
    let p = Params::default();
    let mut rng = rand::rngs::StdRng::seed_from_u64(42);
    for _ in 0..1000 {
        let delta = rng.gen_range(-0.5..0.5);
        let v = rng.gen_range(3.0..40.0);
        let beta = rng.gen_range(-0.1..0.1);
        let r = rng.gen_range(-1.0..1.0);
        let (ax, ay) = (rng.gen_range(-8.0..8.0), rng.gen_range(-8.0..8.0));
        let omega: [f64; 4] = std::array::from_fn(|_| v / p.wheel_radius * rng.gen_range(0.9..1.1));
        let mu = nalgebra::Vector4::from_fn(|_, _| rng.gen_range(0.1..1.2));

        let loads = vehicle::wheel_loads(&p, ax, ay);
        let alpha = vehicle::slip_angles(&p, delta, v, beta, r);
        let lambda = vehicle::slip_ratios(&p, delta, v, beta, r, &omega);
        let f0 = vehicle::normalized_forces(&p, &loads, &lambda, &alpha);
        let h = vehicle::measurement_matrix(&p, delta, &f0);
        let predicted = h * mu;

        let positions = [(p.a, p.track / 2.0), (p.a, -p.track / 2.0), (-p.b, p.track / 2.0), (-p.b, -p.track / 2.0)];
        let mut force = Vector2::zeros();
        let mut moment = 0.0;
        for i in 0..4 {
            let wheel = tire::dugoff(1.0, loads[i], p.c_x, p.c_y, lambda[i], alpha[i]);
            let steer = if i < 2 { delta } else { 0.0 };
            let body = Rotation2::new(steer) * Vector2::new(wheel.fx, wheel.fy) * mu[i];
            force += body;
            let arm = Vector3::new(positions[i].0, positions[i].1, 0.0);
            moment += arm.cross(&Vector3::new(body.x, body.y, 0.0)).z;
        }
        let direct = Vector3::new(force.x / p.mass, force.y / p.mass, moment / p.i_z);
        let scale = direct.norm().max(1e-6);
        assert!((predicted - direct).norm() < 1e-9 * scale, "H μ = {predicted}, direct = {direct}");
    }
}

#[test]
fn left_turn_slip_angles_are_positive_and_loads_shift_right() {
    // A left turn (δ > 0, r > 0) must give positive slip angles on all wheels and move load
    // to the right side: the sign conventions the rack-force fold relies on.
    let p = Params::default();
    let alpha = vehicle::slip_angles(&p, 0.04, 20.0, -0.02, 0.3);
    assert!(alpha.iter().all(|&a| a > 0.0), "{alpha:?}");
    let loads = vehicle::wheel_loads(&p, 0.0, 4.0);
    assert!(loads[1] > loads[0] && loads[3] > loads[2]);
}
