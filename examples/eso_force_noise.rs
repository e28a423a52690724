//! Prints, as JSON, the long-run (white-equivalent) variance of the ESO's force error that
//! the observer design states for the rack μ's mean (`ObserverDesign::force_long_run_variance`,
//! docs/method.md#rack-sigma), per host step, torque input and held-torque variance: the R of
//! the rack force in the information reference (`roadsim.information`,
//! docs/method.md#information-reference).
//!
//! At a held host step the design depends on the held torque's error variance D, which the
//! estimator learns at run time and hands to the design on a grid of powers of two times
//! σ_Tm² (`rack/held_torque.rs`); so each held step lists the variance at every grid level, and the
//! caller picks the level its run's torque samples give.
//!
//! ```text
//! cargo run --release --example eso_force_noise -- [--steps 0.001,0.005,...] [name=value ...]
//! ```

use std::error::Error;

use test_kit::cli::set_param;
use RoadAdhesionEstimator::estimator::rack::design::{
    ActuatorModel, NoiseModel, ObserverDesign, TorqueSample,
};
use RoadAdhesionEstimator::estimator::rack::held_torque::grid_levels;
use RoadAdhesionEstimator::estimator::rack::observer::held_time;
use RoadAdhesionEstimator::estimator::Params;

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut params = Params::default();
    let mut steps = vec![1e-3, 2e-3, 5e-3, 10e-3, 20e-3];
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "--steps" {
            let list = it
                .next()
                .ok_or("--steps needs a comma-separated list [s]")?;
            steps = list.split(',').map(str::parse).collect::<Result<_, _>>()?;
            continue;
        }
        set_param(&mut params, a)?;
    }
    let model = ActuatorModel::new(&params);
    let noise = NoiseModel::from_params(&params);
    let tick = params.internal_step_size;
    let unit = noise.sigma_torque.powi(2);
    let levels: Vec<f64> = grid_levels(unit).collect();
    let mut designs = Vec::new();
    for &h in &steps {
        let held = held_time(h, tick);
        for (name, sample) in [
            ("sample", TorqueSample::Instant),
            ("mean", TorqueSample::IntervalMean),
        ] {
            let grid: &[f64] = if held > 0.0 { &levels } else { &levels[..1] };
            let variances: Vec<f64> = grid
                .iter()
                .map(|&d| {
                    ObserverDesign::for_interval(&model, &noise, h, held, d, sample)
                        .force_long_run_variance
                })
                .collect();
            designs.push(serde_json::json!({
                "host_step": h, "torque": name, "held_var": grid,
                "long_run_variance": variances,
            }));
        }
    }
    let out = serde_json::json!({
        "tick": tick, "sigma_torque": noise.sigma_torque, "designs": designs,
    });
    println!("{out}");
    Ok(())
}
