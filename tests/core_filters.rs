//! UKF and AUKF: exactness on a linear-Gaussian problem, the adaptive weighting ρ_k, and
//! the Sage–Husa Q̂ staying symmetric positive-definite.

use nalgebra::{SMatrix, SVector};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use RoadAdhesionEstimator::estimator::aukf::ukf::{Adaptive, Bounds, SigmaSpread, Ukf};

type M4 = SMatrix<f64, 4, 4>;
type M3 = SMatrix<f64, 3, 3>;
type H = SMatrix<f64, 3, 4>;
type Filter = Ukf<4, 3, 9>;

const SPREAD: SigmaSpread = SigmaSpread {
    alpha: 1.0,
    beta: 2.0,
    kappa: 0.0,
};
/// The estimator's adaptive settings (its divergence window is 100 samples at 1 kHz).
const OFF: Adaptive = Adaptive {
    enabled: false,
    zeta: 2.0,
    decay_b: 0.95,
    forget_c: 0.98,
    rho_max: 100.0,
    q_min: 1.0,
    q_max: 1e2,
    detect_window: 100.0,
};
const ON: Adaptive = Adaptive {
    enabled: true,
    ..OFF
};
/// Bounds wide enough never to bind in the linear toy (clamping would break exactness).
const WIDE: Bounds = Bounds {
    x_min: -1e9,
    x_max: 1e9,
    p_max: 1e9,
};

fn random_h(rng: &mut impl Rng) -> H {
    H::from_fn(|_, _| rng.gen_range(-2.0..2.0))
}

#[test]
fn plain_ukf_equals_the_exact_kalman_filter_on_a_linear_gaussian_problem() {
    // For linear f and h the unscented transform is exact, so the UKF must reproduce the
    // Kalman filter. 1e-9 (absolute, on states and covariances of order 1) leaves ~10⁶ ulp
    // for the Cholesky factors and eigenvalue clipping over 500 steps.
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let n = Normal::new(0.0, 1.0).unwrap();
    let f = M4::from_fn(|i, j| {
        if i == j {
            0.95
        } else {
            0.02 * (i as f64 - j as f64)
        }
    });
    let q = M4::from_diagonal_element(1e-3) + M4::from_element(2e-4);
    let r = M3::from_diagonal(&nalgebra::Vector3::new(0.05, 0.02, 0.1));
    let x0 = SVector::<f64, 4>::new(0.3, -0.2, 0.5, 0.1);
    let p0 = M4::identity() * 0.5;
    let mut ukf: Filter = Ukf::new(x0, p0, q, r, SPREAD, OFF, WIDE);
    let (mut x, mut p) = (x0, p0);
    let mut truth = SVector::<f64, 4>::new(1.0, 0.0, -1.0, 0.5);
    let mut worst: f64 = 0.0;
    for _ in 0..500 {
        let h = random_h(&mut rng);
        truth = f * truth + SVector::<f64, 4>::from_fn(|_, _| 0.03 * n.sample(&mut rng));
        let y =
            h * truth + SVector::<f64, 3>::from_fn(|i, _| r[(i, i)].sqrt() * n.sample(&mut rng));
        // Exact KF.
        x = f * x;
        p = f * p * f.transpose() + q;
        let s = h * p * h.transpose() + r;
        let k = p * h.transpose() * s.try_inverse().unwrap();
        x += k * (y - h * x);
        p = (M4::identity() - k * h) * p;
        p = (p + p.transpose()) * 0.5;
        // UKF.
        ukf.predict(|s| f * s);
        assert!(ukf.update(&y, |s| h * s));
        worst = worst
            .max((ukf.x - x).abs().max())
            .max((ukf.p - p).abs().max());
    }
    println!("max |UKF − KF| = {worst:e}");
    assert!(worst < 1e-9, "{worst}");
}

/// A 4-wheel μ problem with a fixed, well-excited H (units as in the estimator).
fn mu_problem() -> (H, M3) {
    let h = H::from_row_slice(&[
        1.2, 1.1, 0.9, 0.8, //
        3.0, 2.8, 2.5, 2.4, //
        2.0, 1.5, -1.8, -2.2,
    ]);
    (h, M3::from_diagonal_element(0.05))
}

fn mu_filter(adaptive: Adaptive) -> Filter {
    let (_, r) = mu_problem();
    let x0 = SVector::<f64, 4>::repeat(0.8);
    let b = Bounds {
        x_min: 0.05,
        x_max: 1.2,
        p_max: 1.0,
    };
    Ukf::new(
        x0,
        M4::identity() * 1e-4,
        M4::identity() * 1e-6,
        r,
        SPREAD,
        adaptive,
        b,
    )
}

#[test]
fn rho_stays_one_on_consistent_noise_free_data() {
    // Model and data agree exactly (true μ = the estimate): innovations are zero, so the
    // divergence test never fires and ρ_k = 1 on every step, exactly.
    let (h, _) = mu_problem();
    let mut f = mu_filter(ON);
    let y = h * SVector::<f64, 4>::repeat(0.8);
    for _ in 0..2000 {
        f.predict(|x| *x);
        f.update(&y, |x| h * x);
        assert_eq!(f.rho, 1.0);
        assert!(!f.diverged);
    }
}

/// Fraction of 20 000 steps on which ρ > 1 when the noise is drawn from R exactly.
fn false_alarm_rate(adaptive: Adaptive) -> f64 {
    let (h, r) = mu_problem();
    let mut f = mu_filter(adaptive);
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let n = Normal::new(0.0, 1.0).unwrap();
    let truth = SVector::<f64, 4>::repeat(0.8);
    let steps = 20_000;
    let mut above = 0;
    for _ in 0..steps {
        let y =
            h * truth + SVector::<f64, 3>::from_fn(|i, _| r[(i, i)].sqrt() * n.sample(&mut rng));
        f.predict(|x| *x);
        f.update(&y, |x| h * x);
        if f.rho > 1.0 {
            assert!(f.diverged);
            above += 1;
        }
    }
    above as f64 / steps as f64
}

#[test]
fn rho_is_rarely_above_one_on_consistent_noisy_data() {
    // Noise drawn from R exactly: ỹᵀỹ/tr P_yy has mean 1 and, averaged over the 100-sample
    // window, σ ≈ 0.06–0.1 (between 3 and 1 effective dof), so crossing ζ = 3 is a
    // 20σ event: bound 0.1 % of steps (and ρ > 1 never without the test firing). The
    // paper's single-sample test (window 1) fires on 11 % of these steps (measured; more
    // than χ²₃'s 2.9 % because each ρ > 1 inflates Q̂ through the Sage–Husa bracket, which
    // makes P_yy anisotropic).
    let single = false_alarm_rate(Adaptive {
        zeta: 3.0,
        detect_window: 1.0,
        ..ON
    });
    let averaged = false_alarm_rate(Adaptive { zeta: 3.0, ..ON });
    println!("fraction of steps with rho > 1 on consistent data: single-sample {single:.4}, averaged {averaged:.4}");
    assert!(averaged < 0.001, "{averaged}");
}

#[test]
fn rho_rises_above_one_when_mu_steps_and_the_aukf_recovers_faster() {
    // True μ steps 0.8 → 0.3 (ice patch), which the random-walk model with q = 1e-6 does
    // not expect. ρ must exceed 1 right after the step (well above: ≥ 5), and the AUKF
    // must reach |μ̂ − 0.3| < 0.05 in fewer steps than the plain UKF.
    let (h, r) = mu_problem();
    let mut rng = rand::rngs::StdRng::seed_from_u64(9);
    let n = Normal::new(0.0, 1.0).unwrap();
    let noise: Vec<SVector<f64, 3>> = (0..3000)
        .map(|_| SVector::<f64, 3>::from_fn(|i, _| r[(i, i)].sqrt() * n.sample(&mut rng)))
        .collect();
    let run = |adaptive: Adaptive| {
        let mut f = mu_filter(adaptive);
        let mut max_rho: f64 = 1.0;
        let mut reached = None;
        for (k, v) in noise.iter().enumerate() {
            let mu = if k < 1000 { 0.8 } else { 0.3 };
            let y = h * SVector::<f64, 4>::repeat(mu) + v;
            f.predict(|x| *x);
            f.update(&y, |x| h * x);
            if (1000..1010).contains(&k) {
                max_rho = max_rho.max(f.rho);
            }
            if k >= 1000 && reached.is_none() && (f.x.mean() - 0.3).abs() < 0.05 {
                reached = Some(k - 1000);
            }
        }
        (max_rho, reached.unwrap_or(usize::MAX))
    };
    let (rho, aukf_steps) = run(ON);
    let (_, ukf_steps) = run(OFF);
    println!("max rho after the step {rho:.1}; steps to 0.05: AUKF {aukf_steps}, UKF {ukf_steps}");
    assert!(rho >= 5.0, "{rho}");
    assert!(
        aukf_steps < ukf_steps,
        "AUKF {aukf_steps} vs UKF {ukf_steps}"
    );
}

#[test]
fn sage_husa_q_hat_stays_positive_definite_under_adversarial_data() {
    // 10⁵ steps of hostile measurements: huge outliers, sign flips, near-singular and
    // random H, μ far outside its clamp. Q̂ = s·Q must stay symmetric with every eigenvalue
    // in [q_min·λ_min(Q), q_max·λ_max(Q)] (up to 1e-9 relative rounding) and P finite and PSD.
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let mut f = mu_filter(ON);
    let q_eig = f.q.symmetric_eigen().eigenvalues;
    let (lo, hi) = (ON.q_min * q_eig.min(), ON.q_max * q_eig.max());
    let mut min_eig = f64::INFINITY;
    for k in 0..100_000u32 {
        let h = match k % 4 {
            0 => random_h(&mut rng),
            1 => random_h(&mut rng) * 1e-6,
            2 => H::from_fn(|_, j| {
                if j == 0 {
                    rng.gen_range(-5.0..5.0)
                } else {
                    0.0
                }
            }),
            _ => mu_problem().0,
        };
        let scale = [1.0, 1e3, 1e6][(k % 3) as usize];
        let y = SVector::<f64, 3>::from_fn(|_, _| scale * rng.gen_range(-1.0..1.0));
        f.predict(|x| *x);
        f.update(&y, |x| h * x);
        let q = f.q_hat;
        assert!(
            (q - q.transpose()).abs().max() <= 1e-12 * q.abs().max(),
            "step {k}: Q̂ not symmetric"
        );
        let eig = q.symmetric_eigen().eigenvalues;
        min_eig = min_eig.min(eig.min());
        assert!(
            eig.min() >= lo * (1.0 - 1e-9),
            "step {k}: λ_min(Q̂) = {}",
            eig.min()
        );
        assert!(
            eig.max() <= hi * (1.0 + 1e-9),
            "step {k}: λ_max(Q̂) = {}",
            eig.max()
        );
        assert!(
            f.p.iter().all(|v| v.is_finite()) && f.p.symmetric_eigen().eigenvalues.min() >= -1e-12
        );
        assert!(f.x.iter().all(|&v| (0.05..=1.2).contains(&v)));
    }
    println!("smallest eigenvalue of Q̂ seen: {min_eig:e}");
}

/// σ²·(c·11ᵀ + (1 − c)·I), the estimator's wheel covariance (one road under four wheels).
fn wheel_cov(variance: f64, corr: f64) -> M4 {
    (M4::from_element(corr) + M4::identity() * (1.0 - corr)) * variance
}

/// Mean |μ̂ − μ| of the wheel mean over the last 80 % of a run at constant μ = 0.8 with
/// coloured, biased measurement error and short model-error bursts, the estimator's process
/// (common random walk, split reverting with 500 steps) and its R and Q shapes.
fn coloured_run(adaptive: Adaptive, seed: u64) -> f64 {
    let (h, _) = mu_problem();
    let r = M3::from_diagonal(&nalgebra::Vector3::new(0.05, 0.05, 1.0));
    let q = wheel_cov(1e-6, 0.99);
    let x0 = SVector::<f64, 4>::repeat(0.5);
    let b = Bounds {
        x_min: 0.05,
        x_max: 1.2,
        p_max: 1.0,
    };
    let mut f: Filter = Ukf::new(x0, wheel_cov(1.0, 0.99), q, r, SPREAD, adaptive, b);
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let n = Normal::new(0.0, 1.0).unwrap();
    let truth = SVector::<f64, 4>::repeat(0.8);
    // AR(1) noise with a 40-sample correlation time and half of R's variance, a constant
    // bias, and every 1000 samples a 30-sample burst of +2 m/s² on a_x: the HIL preset's
    // derivative-filtered yaw rate, IMU bias and slip-noise excursions.
    let a = (-1.0_f64 / 40.0).exp();
    let sd = r.diagonal().map(|v| (0.5 * v * (1.0 - a * a)).sqrt());
    let bias = SVector::<f64, 3>::new(0.05, 0.03, 0.1);
    let mut colour = SVector::<f64, 3>::zeros();
    let decay = (-1.0_f64 / 500.0).exp();
    let steps = 20_000;
    let mut err = 0.0;
    for k in 0..steps {
        colour = colour * a + SVector::<f64, 3>::from_fn(|i, _| sd[i] * n.sample(&mut rng));
        let burst = if k % 1000 < 30 { 2.0 } else { 0.0 };
        let y = h * truth + colour + bias + SVector::<f64, 3>::new(burst, 0.0, 0.0);
        f.predict(|x| {
            let m = x.mean();
            x.map(|v| m + (v - m) * decay)
        });
        f.update(&y, |x| h * x);
        if k >= steps / 5 {
            err += (f.x.mean() - 0.8).abs();
        }
    }
    err / (steps - steps / 5) as f64
}

#[test]
fn aukf_is_no_worse_than_the_ukf_on_coloured_biased_noise() {
    // Constant μ: the plain UKF's Q is right and Q̂ may not go below it, so the best the
    // AUKF can do is match the UKF. Coloured error must not make it inflate Q̂ or ρ and so
    // turn colour into μ noise: over 5 seeds its mean error may exceed the UKF's by at most
    // 10 % (measured: 1.03×). With the paper's single-sample divergence test it is 3.1×,
    // with a 50-sample window 1.4× (the 30-sample bursts then still fire it).
    let (mut aukf, mut ukf) = (0.0, 0.0);
    for seed in 0..5 {
        aukf += coloured_run(ON, seed);
        ukf += coloured_run(OFF, seed);
    }
    println!("mean |μ̂ − μ|: AUKF {:.4}, UKF {:.4}", aukf / 5.0, ukf / 5.0);
    assert!(aukf <= 1.10 * ukf, "AUKF {aukf} vs UKF {ukf}");
}
