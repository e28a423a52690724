//! The measurement matrix H against an independent force-and-moment sum.

use nalgebra::{Rotation2, Vector2, Vector3};
use rand::{Rng, SeedableRng};
use RoadAdhesionEstimator::estimator::aukf::vehicle;
use RoadAdhesionEstimator::estimator::tire::dugoff;
use RoadAdhesionEstimator::estimator::tire::TireModel;
use RoadAdhesionEstimator::estimator::Params;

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

        let positions = [
            (p.cg_to_front_axle, p.track_width / 2.0),
            (p.cg_to_front_axle, -p.track_width / 2.0),
            (-p.cg_to_rear_axle, p.track_width / 2.0),
            (-p.cg_to_rear_axle, -p.track_width / 2.0),
        ];
        let mut force = Vector2::zeros();
        let mut moment = 0.0;
        for i in 0..4 {
            let wheel = dugoff::dugoff(
                1.0,
                loads[i],
                p.longitudinal_stiffness,
                p.cornering_stiffness,
                lambda[i],
                alpha[i],
            );
            let steer = if i < 2 { delta } else { 0.0 };
            let body = Rotation2::new(steer) * Vector2::new(wheel.fx, wheel.fy) * mu[i];
            force += body;
            let arm = Vector3::new(positions[i].0, positions[i].1, 0.0);
            moment += arm.cross(&Vector3::new(body.x, body.y, 0.0)).z;
        }
        let direct = Vector3::new(
            force.x / p.vehicle_mass,
            force.y / p.vehicle_mass,
            moment / p.yaw_inertia,
        );
        let scale = direct.norm().max(1e-6);
        assert!(
            (predicted - direct).norm() < 1e-9 * scale,
            "H μ = {predicted}, direct = {direct}"
        );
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

#[test]
fn slip_noise_estimate_recovers_the_low_passed_slip_variance() {
    // White raw slip noise of 2e-3 (the hil preset's speeds at 14 m/s) through the 50 ms
    // operating-point low-pass: the online estimate from the raw-minus-low-passed residual
    // must match the low-passed signal's measured variance within 15 % (the 1 s window
    // averages ~1000 samples of a correlated residual: ±10 % 2-σ scatter, plus the
    // empirical variance's own ±5 %), for the diagonal and the common-mode covariance.
    use rand_distr::{Distribution, Normal};
    let (dt, tau, sigma) = (1e-3, 0.05, 2e-3);
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let n = Normal::new(0.0, 1.0).unwrap();
    let mut lp = vehicle::LowPass::<4>::default();
    let mut est = vehicle::SlipNoiseEstimator::default();
    let (mut sum2, mut cross, mut count) = (0.0, 0.0, 0.0);
    let mut cov = nalgebra::Matrix4::zeros();
    for k in 0..20_000 {
        let common = 0.7_f64.sqrt() * n.sample(&mut rng);
        let raw: [f64; 4] =
            std::array::from_fn(|_| sigma * (common + 0.3_f64.sqrt() * n.sample(&mut rng)));
        let y = lp.update(raw, dt, tau);
        let residual: [f64; 4] = std::array::from_fn(|i| raw[i] - y[i]);
        cov = est.update(&residual, dt, 1.0, tau);
        if k > 1000 {
            sum2 += y[0] * y[0];
            cross += y[0] * y[1];
            count += 1.0;
        }
    }
    let (var, covar) = (sum2 / count, cross / count);
    println!(
        "low-passed var {var:.3e} vs estimate {:.3e}; cross {covar:.3e} vs {:.3e}",
        cov[(0, 0)],
        cov[(0, 1)]
    );
    assert!((cov[(0, 0)] / var - 1.0).abs() < 0.15);
    assert!((cov[(0, 1)] / covar - 1.0).abs() < 0.15);
}

#[test]
fn uncertain_forces_are_the_expectation_over_the_slip_error() {
    // At a saturating longitudinal slip (3e-4 with C_x = 10.8 MN) and slip noise 2e-4 the
    // 3-point mean must match a 200 000-sample Monte Carlo mean of Dugoff within 3 % of the
    // load (the unscented rule is exact to 3rd order; Dugoff's kink costs the rest), be
    // smaller than the point value (Jensen: the curve is concave there), and its variance
    // (slope σ)² + curvature² must match the Monte Carlo variance within 20 %. With σ = 0 it
    // is the point value exactly.
    use rand_distr::{Distribution, Normal};
    let p = Params::default();
    let (fz, lambda, alpha, sigma) = (4000.0, 3e-4, 0.02, 2e-4);
    let point = dugoff::normalized(
        fz,
        p.longitudinal_stiffness,
        p.cornering_stiffness,
        lambda,
        alpha,
    );
    let exact = vehicle::uncertain_forces(
        &TireModel::dugoff(&p),
        &[fz; 4],
        &[lambda; 4],
        &[alpha; 4],
        &[0.0; 4],
    )[0];
    assert_eq!(exact.mean, point);
    let u = vehicle::uncertain_forces(
        &TireModel::dugoff(&p),
        &[fz; 4],
        &[lambda; 4],
        &[alpha; 4],
        &[sigma; 4],
    )[0];
    let mut rng = rand::rngs::StdRng::seed_from_u64(9);
    let n = Normal::new(lambda, sigma).unwrap();
    let samples: Vec<f64> = (0..200_000)
        .map(|_| {
            dugoff::normalized(
                fz,
                p.longitudinal_stiffness,
                p.cornering_stiffness,
                n.sample(&mut rng),
                alpha,
            )
            .fx
        })
        .collect();
    let mean = samples.iter().sum::<f64>() / samples.len() as f64;
    let var = samples.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / samples.len() as f64;
    let gh_var = (u.slope.fx * sigma).powi(2) + u.curvature.fx.powi(2);
    println!("fx: point {:.0} N, 3-point mean {:.0} N, Monte Carlo {mean:.0} N; var {gh_var:.3e} vs {var:.3e}", point.fx, u.mean.fx);
    assert!((u.mean.fx - mean).abs() < 0.03 * fz);
    assert!(u.mean.fx < point.fx);
    assert!((gh_var / var - 1.0).abs() < 0.2);
}

#[test]
fn unresolved_slips_shrink_to_free_rolling_and_resolved_ones_pass() {
    // σ = 2e-4 (hil speeds after the low-pass). A slip inside 3σ is noise: posterior mean 0
    // and no spread, so neither F0_x nor Dugoff's combined-slip cut of F0_y comes from it.
    // A slip of 30σ (a braking wheel) must pass within 1 % of itself and keep ≥ 99 % of
    // its σ (the shrinkage factor is 1 − 9σ²/λ² ≈ 0.99 there).
    let sigma = 2e-4;
    let cov = nalgebra::Matrix4::from_diagonal_element(sigma * sigma);
    let (l, c) = vehicle::shrink_slip_ratios(&[5e-4, -2e-4, 6e-3, 0.0], &cov);
    assert_eq!((l[0], l[1], l[3]), (0.0, 0.0, 0.0));
    assert_eq!((c[(0, 0)], c[(1, 1)]), (0.0, 0.0));
    assert!((l[2] / 6e-3 - 1.0).abs() < 0.01, "{}", l[2]);
    assert!(c[(2, 2)].sqrt() >= 0.99 * sigma * 0.99);
}

fn steady_inputs(v: f64, p: &Params, spin: f64) -> RoadAdhesionEstimator::estimator::Inputs {
    RoadAdhesionEstimator::estimator::Inputs {
        front_wheel_angle: 0.03,
        vehicle_speed: v,
        longitudinal_acceleration: 1.0,
        lateral_acceleration: 2.0,
        yaw_rate: 0.1,
        sideslip_angle: 0.002,
        wheel_speed: [spin * v / p.wheel_radius; 4],
        ..Default::default()
    }
}

#[test]
fn below_min_speed_the_measurement_is_empty_and_the_slip_noise_estimate_waits() {
    // Contract of `SlipNoiseEstimator::update_and_measure` below minSpeed: H = 0, R exactly the nominal R, and
    // the slip-noise estimate not advanced (a stop must not feed it zero residuals).
    let p = Params::default();
    let u = steady_inputs(0.5 * p.min_speed, &p, 1.01);
    let mut noise = vehicle::SlipNoiseEstimator::default();
    let m = noise.update_and_measure(
        &p,
        &TireModel::dugoff(&p),
        &u,
        &vehicle::operating_point_signals(&u),
        1e-3,
    );
    let nominal = nalgebra::Matrix3::from_diagonal(&Vector3::new(
        p.meas_noise_ax,
        p.meas_noise_ay,
        p.meas_noise_yaw_acc,
    ));
    assert_eq!(m.h, vehicle::MeasurementMatrix::zeros());
    assert_eq!(m.noise(&nominal, &nalgebra::Vector4::repeat(0.8)), nominal);
    assert_eq!(noise, vehicle::SlipNoiseEstimator::default());
}

#[test]
fn measurement_mean_and_r_are_the_moments_of_h_mu_over_the_slip_error() {
    // Noise-free steady signals, so the slip error is the common slipRatioNoise alone (set
    // to 3e-4 to matter). In the left turn the left wheels drive at λ ≈ 8e-3 (27σ, kept)
    // and the right ones at < 3σ (shrunk to free rolling), so both branches take part.
    // H μ and R − R_nominal must match the Monte Carlo mean and covariance of
    // H(λ_s + e_i) μ, e ~ N(0, σ_s,i σ_s,j) (fully correlated: the error is common; λ_s, σ_s
    // the shrunk slips and 1-σ's from the documented James–Stein formulas) over 200 000
    // draws: the mean within 0.1 % of |y|, the a_x and a_y variances within 2 % (Monte
    // Carlo's own 1-σ on a variance is √(2/N) = 0.3 %; the 3-point rule is exact to 3rd
    // order on the smooth part of the curve; measured 0.2 %). Treating the common error as
    // independent per wheel halves the a_x variance and R at μ = 1 inflates it 40 %, both
    // caught; the curvature part is too small here and is checked per wheel above.
    use rand_distr::{Distribution, Normal};
    let p = Params {
        slip_ratio_noise: 3e-4,
        ..Params::default()
    };
    let u = steady_inputs(20.0, &p, 1.004);
    let op = vehicle::operating_point_signals(&u);
    let mut noise = vehicle::SlipNoiseEstimator::default();
    let m = noise.update_and_measure(&p, &TireModel::dugoff(&p), &u, &op, 1e-3);
    let mu = nalgebra::Vector4::new(0.8, 0.7, 0.9, 0.85);
    let r_slip = m.noise(&nalgebra::Matrix3::zeros(), &mu);

    let (d, beta) = (u.front_wheel_angle, u.sideslip_angle);
    let loads = vehicle::wheel_loads(&p, op[0], op[1]);
    let alpha = vehicle::slip_angles(&p, d, op[3], beta, op[2]);
    let lambda = vehicle::slip_ratios(&p, d, op[3], beta, op[2], &[op[4], op[5], op[6], op[7]]);
    let var = p.slip_ratio_noise * p.slip_ratio_noise;
    let k2 = vehicle::SLIP_RESOLVED_SIGMAS.powi(2);
    let shrunk: [(f64, f64); 4] = std::array::from_fn(|i| {
        let prior = (lambda[i] * lambda[i] - k2 * var).max(0.0);
        (
            lambda[i] * prior / (prior + var),
            (var * prior / (prior + var)).sqrt(),
        )
    });
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let n = Normal::new(0.0, 1.0).unwrap();
    let draws: Vec<Vector3<f64>> = (0..200_000)
        .map(|_| {
            let e = n.sample(&mut rng);
            let l: [f64; 4] = std::array::from_fn(|i| shrunk[i].0 + shrunk[i].1 * e);
            vehicle::measurement_matrix(&p, d, &vehicle::normalized_forces(&p, &loads, &l, &alpha))
                * mu
        })
        .collect();
    let mean = draws.iter().sum::<Vector3<f64>>() / draws.len() as f64;
    let cov = draws
        .iter()
        .map(|y| (y - mean) * (y - mean).transpose())
        .sum::<nalgebra::Matrix3<f64>>()
        / draws.len() as f64;
    let y = m.h * mu;
    println!(
        "H mu {y:?} vs MC {mean:?}; R_slip diag {:?} vs MC {:?}",
        r_slip.diagonal(),
        cov.diagonal()
    );
    assert!(
        lambda[0] > 10.0 * p.slip_ratio_noise && lambda[2] > 10.0 * p.slip_ratio_noise,
        "{lambda:?}"
    );
    assert!(
        lambda[1].abs() < 3.0 * p.slip_ratio_noise && lambda[3].abs() < 3.0 * p.slip_ratio_noise,
        "{lambda:?}"
    );
    assert!((y - mean).norm() < 1e-3 * mean.norm());
    for i in 0..2 {
        assert!(
            (r_slip[(i, i)] / cov[(i, i)] - 1.0).abs() < 0.02,
            "row {i}: {} vs {}",
            r_slip[(i, i)],
            cov[(i, i)]
        );
    }
}
