//! Replays a recorded 1 ms run at host steps of 1, 2, 5, 10 and 20 samples under several
//! hypotheses for the torque over the held interval (docs/method.md#held-input), with the
//! sensor-noise design for each σ_Tm given (the parameters' 0.02 N·m, or larger):
//! `zoh_k` the sample's own T_m held (what the ESO does), `zoh_mid` the mean of it and the
//! next sample's, `foh` the line between them, `zoh_next` the next sample's T_m (at 1 ms the
//! torque the plant applied over the interval: roadsim reports T_m after the step), and from
//! the 1 ms record `oracle_stair` the true per-tick torques, `oracle_mean` their mean held.
//! Prints per host step, σ_Tm and hypothesis the
//! innovation variance over the design's (θ_m, X_r), their lag-1 correlation and the RMS
//! force error against `truth.rackForce`, over the quasi-static stretches of the steps
//! manoeuvre (2.5–4.4 s, 6–8 s).
//!
//! ```text
//! # record as in examples/eso_host_steps.rs (the brush plant: roadsim.robustness.fmu_parameters)
//! cargo run --release --example eso_hold_inputs -- run.csv 0.02 0.1 0.17
//! ```
use std::error::Error;

use test_kit::input_csv;
use RoadAdhesionEstimator::estimator::rack::design::{
    ActuatorModel, NoiseModel, ObserverDesign, StateVector,
};
use RoadAdhesionEstimator::estimator::Params;

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let rows = input_csv::read(
        &args[0],
        "in.",
        &["truth.time", "truth.motorTorque", "truth.rackForce"],
    )?;
    let params = Params::default();
    let model = ActuatorModel::new(&params);
    let noise = NoiseModel::from_params(&params);
    let d1 = ObserverDesign::new(&model, &noise, 1e-3);
    let tq: Vec<f64> = rows.iter().map(|r| r.inputs.motor_torque).collect();
    println!("n | hyp | var ratio θ, X | lag-1 corr θ, X | F err RMS [N] (t>1.2)");
    let sigmas: Vec<f64> = args[1..].iter().map(|a| a.parse().unwrap()).collect();
    for n in [1usize, 2, 5, 10, 20] {
        for &sig in &sigmas {
            let mut nz = noise;
            nz.sigma_torque = sig;
            let d = ObserverDesign::new(&model, &nz, n as f64 * 1e-3);
            let s = d.innovation_covariance();
            for hyp in [
                "zoh_k",
                "zoh_next",
                "zoh_mid",
                "foh",
                "oracle_stair",
                "oracle_mean",
            ] {
                let mut x_post = StateVector::zeros();
                let mut synced = false;
                let (mut v0, mut v1, mut c01, mut c11, mut cnt) = (0.0, 0.0, 0.0, 0.0, 0.0);
                let mut prev = [0.0f64; 2];
                let (mut fe, mut fn_) = (0.0, 0.0);
                let mut k = 0;
                while k < rows.len() {
                    let u = &rows[k].inputs;
                    let prior = if synced {
                        let k0 = k - n;
                        match hyp {
                            "zoh_k" => d.phi * x_post + d.gamma * tq[k0],
                            "zoh_next" => d.phi * x_post + d.gamma * tq[k],
                            "zoh_mid" => d.phi * x_post + d.gamma * (0.5 * (tq[k] + tq[k0])),
                            "foh" => {
                                // staircase of the linear interpolation at the 1 ms sub-steps
                                let mut x = x_post;
                                for j in 1..=n {
                                    let a = j as f64 / n as f64;
                                    x = d1.phi * x + d1.gamma * (tq[k0] + a * (tq[k] - tq[k0]));
                                }
                                x
                            }
                            "oracle_stair" => {
                                let mut x = x_post;
                                for j in 1..=n {
                                    x = d1.phi * x + d1.gamma * tq[k0 + j];
                                }
                                x
                            }
                            _ => {
                                let m = (1..=n).map(|j| tq[k0 + j]).sum::<f64>() / n as f64;
                                d.phi * x_post + d.gamma * m
                            }
                        }
                    } else {
                        synced = true;
                        StateVector::from([u.motor_angle, 0.0, u.rack_position, 0.0, 0.0, 0.0])
                    };
                    let nu = nalgebra::Vector2::new(
                        u.motor_angle - prior[0],
                        u.rack_position - prior[2],
                    );
                    x_post = prior + d.gain * nu;
                    let t = rows[k].extra[0];
                    if (t > 2.5 && t < 4.4) || t > 6.0 {
                        let z = [nu[0] / s[(0, 0)].sqrt(), nu[1] / s[(1, 1)].sqrt()];
                        v0 += z[0] * z[0];
                        v1 += z[1] * z[1];
                        c01 += z[0] * prev[0];
                        c11 += z[1] * prev[1];
                        cnt += 1.0;
                        prev = z;
                        // truth.rackForce is undelayed; the inputs are 2 ms late in hil.
                        let kk = k.saturating_sub(2);
                        fe += (x_post[4] - rows[kk].extra[2]).powi(2);
                        fn_ += 1.0;
                    }
                    k += n;
                    if k >= rows.len() {
                        break;
                    }
                }
                println!(
                    "{n:2} | {sig:.3} | {hyp:12} | {:8.1} {:8.1} | {:+.2} {:+.2} | {:.0}",
                    v0 / cnt,
                    v1 / cnt,
                    c01 / v0,
                    c11 / v1,
                    (fe / fn_).sqrt()
                );
            }
        }
    }
    Ok(())
}
