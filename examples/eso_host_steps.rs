//! Replays a recorded run at host steps of 1, 2, 5, 10 and 20 samples (the host holds each
//! sample) and prints, per host step, what the ESO's noise learning works from
//! (docs/method.md#eso-noise-learning): the innovation variance of the parameters' design
//! over its prediction per channel, the true T_m's RMS change within the interval, and what
//! the estimator learns and publishes.
//!
//! ```text
//! # record (1 ms, in.* = what the FMU saw, truth.*):
//! python -c "from roadsim import robustness as rb; from roadsim.driver import run_scenario as r; \
//!   c = rb.Case('ours', 30, '0.85', 'steps', 'hil'); p = rb.make_plant('ours'); \
//!   r('dist/RoadAdhesionEstimator.fmu', p, rb.scenario(c, p), 1e-3, csv_path='run.csv')"
//! cargo run --release --example eso_host_steps -- run.csv [name=value ...]
//! ```

use std::error::Error;

use test_kit::cli::set_param;
use test_kit::input_csv;
use RoadAdhesionEstimator::estimator::rack::design::{
    ActuatorModel, NoiseModel, ObserverDesign, StateVector,
};
use RoadAdhesionEstimator::estimator::{Estimator, Params, RackTable};

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .ok_or("usage: eso_host_steps RUN.csv [name=value ...]")?;
    let mut params = Params::default();
    for a in &args[1..] {
        set_param(&mut params, a)?;
    }
    let rows = input_csv::read(path, "in.", &["truth.time", "truth.motorTorque"])?;
    let table_path = concat!(env!("CARGO_MANIFEST_DIR"), "/resources/rack_table.json");
    let table = RackTable::from_json_str(&std::fs::read_to_string(table_path)?)?;
    let model = ActuatorModel::new(&params);
    let noise = NoiseModel::from_params(&params);
    println!("host step | innovation var / design (θ_m, X_r) | T_m change in interval RMS [N·m] | learned σ_θm, σ_Xr, σ_Tm | held σ_T [N·m] | valid %");
    for n in [1usize, 2, 5, 10, 20] {
        let d = ObserverDesign::new(&model, &noise, n as f64 * 1e-3);
        let s = d.innovation_covariance();
        let (mut x_post, mut torque, mut synced) = (StateVector::zeros(), 0.0, false);
        let (mut v0, mut v1, mut count) = (0.0, 0.0, 0.0);
        let (mut dt_sq, mut dt_n) = (0.0, 0.0);
        let mut est = Estimator::new(params, table.clone())?;
        let mut valid = 0usize;
        for (k, r) in rows.iter().enumerate() {
            let out = if k % n == 0 {
                est.step(&r.inputs, 1e-3)
            } else {
                est.hold(1e-3)
            };
            valid += out.valid as usize;
            if k % n != 0 {
                continue;
            }
            let u = &r.inputs;
            let prior = if synced {
                d.phi * x_post + d.gamma * torque
            } else {
                synced = true;
                StateVector::from([u.motor_angle, 0.0, u.rack_position, 0.0, 0.0, 0.0])
            };
            let nu = nalgebra::Vector2::new(u.motor_angle - prior[0], u.rack_position - prior[2]);
            x_post = prior + d.gain * nu;
            torque = u.motor_torque;
            for j in 1..n.min(rows.len() - k) {
                dt_sq += (rows[k + j].extra[1] - r.extra[1]).powi(2);
                dt_n += 1.0;
            }
            if r.extra[0] > 1.0 {
                (v0, v1, count) = (v0 + nu[0] * nu[0], v1 + nu[1] * nu[1], count + 1.0);
            }
        }
        let learned = est.observer().noise();
        println!(
            "{n:2} ms | {:.1}, {:.1} | {:.3} | {:.2e}, {:.2e}, {:.3} | {:.3} | {:.1}",
            v0 / count / s[(0, 0)],
            v1 / count / s[(1, 1)],
            (dt_sq / f64::max(dt_n, 1.0)).sqrt(),
            learned.sigma_theta,
            learned.sigma_xr,
            learned.sigma_torque,
            est.observer().held_torque_var().sqrt(),
            100.0 * valid as f64 / rows.len() as f64
        );
    }
    Ok(())
}
