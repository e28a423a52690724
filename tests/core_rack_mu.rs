//! Rack μ under actuator sensor noise: the published μ averages the ESO's correlated noise
//! away, and its 1-σ covers what remains (hil preset noise: θ_m 2e-4 rad, X_r 2 µm,
//! T_m 0.02 N·m, the ESO's design noise).

use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use test_kit::rack::core_table;
use test_kit::scenario::Scenario;
use RoadAdhesionEstimator::estimator::rack::inversion::TableInversion;
use RoadAdhesionEstimator::estimator::{Estimator, Params, Segment};

const DT: f64 = 1.0e-3;

struct Stats {
    /// Spread (σ about the mean) of each sample's own inversion (what was published before
    /// averaging) and of the published rack μ.
    raw_sd: f64,
    sd: f64,
    /// RMS and mean error of the published rack μ.
    rms: f64,
    bias: f64,
    /// Median published muStd.
    std: f64,
    valid_share: f64,
}

fn noisy_rack_run(mu: f64, seed: u64) -> Stats {
    let p = Params::default();
    let s = Scenario::rack_turn(mu);
    let mut e = Estimator::new(p, core_table()).unwrap();
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let n = Normal::new(0.0, 1.0).unwrap();
    let (mut raw, mut publ, mut stds, mut valid) = (Vec::new(), Vec::new(), Vec::new(), 0usize);
    for k in 0..2000 {
        let t = k as f64 * DT;
        let mut u = s.inputs(&p, t);
        u.motor_angle += 2.0e-4 * n.sample(&mut rng);
        u.rack_position += 2.0e-6 * n.sample(&mut rng);
        u.motor_torque += 0.02 * n.sample(&mut rng);
        let o = e.step(&u, DT);
        if t < 1.0 {
            continue;
        }
        assert_eq!(o.segment, Segment::Rack);
        if let TableInversion::Identified { mu: m, .. } =
            e.rack_table()
                .invert(o.rack_force, s.delta, s.speed, p.rack_force_resolution)
        {
            raw.push(m - mu);
        }
        publ.push(o.mu_rack - mu);
        stds.push(o.mu_std);
        valid += o.valid as usize;
    }
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let sd = |v: &[f64]| (rms(v).powi(2) - mean(v).powi(2)).max(0.0).sqrt();
    stds.sort_by(f64::total_cmp);
    Stats {
        raw_sd: sd(&raw),
        sd: sd(&publ),
        rms: rms(&publ),
        bias: mean(&publ),
        std: stds[stds.len() / 2],
        valid_share: valid as f64 / publ.len() as f64,
    }
}

#[test]
fn averaging_removes_the_eso_noise_and_the_sigma_covers_the_rest() {
    // 5° at 10 m/s, μ 0.35 and 0.75, three seeds each, last second of two. The ESO force
    // error (≈ 28 N 1-σ) is correlated over ≈ 3 ms, so the 0.1 s mean keeps ≈ 1/9 of its σ
    // (the long-run variance test in core_rack_observer.rs); required: at most 1/3, which
    // per-sample publishing (ratio 1) fails. Honesty: the published muStd (the averaged
    // noise with the 40 N table resolution) must be at least the measured RMS error; and the
    // remaining bias is the table's interpolation error (≤ 0.0065 on this table).
    for mu in [0.35, 0.75] {
        for seed in 1..=3 {
            let st = noisy_rack_run(mu, seed);
            println!(
                "μ {mu} seed {seed}: spread raw {:.4} → published {:.4}; published rms {:.4} (bias {:+.4}), muStd {:.4}, valid {:.2}",
                st.raw_sd, st.sd, st.rms, st.bias, st.std, st.valid_share
            );
            assert!(st.valid_share > 0.99, "valid share {}", st.valid_share);
            assert!(
                st.sd < st.raw_sd / 3.0,
                "published spread {} vs raw {}",
                st.sd,
                st.raw_sd
            );
            assert!(st.rms <= st.std, "rms {} above muStd {}", st.rms, st.std);
            assert!(st.bias.abs() < 0.0065 + 3.0 * st.sd, "bias {}", st.bias);
        }
    }
}
