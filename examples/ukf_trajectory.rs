//! The plain UKF's μ trajectory on recorded inputs, for the filterpy cross-check
//! (`examples/peer_ukf_filterpy.py`, `tests/python/test_peer_ukf.py`).
//!
//! ```text
//! cargo run --release --example ukf_trajectory -- INPUTS.csv OUT_PREFIX [REPEATS]
//! ```
//!
//! INPUTS.csv has one row per 1 ms sample and a header with the FMU input names (roadsim's
//! `SIGNALS`). Writes `OUT_PREFIX.json` (every setting the filter runs with: Q, R, P0, x0,
//! the sigma-point spread, the bounds, the process decay and the parameters of the
//! measurement model) and `OUT_PREFIX.csv` (per sample: H, y, the R the update used and the
//! four wheel μ's after the update). Prints the median over REPEATS runs of the R + predict +
//! update time per sample.
//!
//! The filter is the estimator's own `MuFilter`, taken from an `Estimator` built with
//! filterType 0, and the measurement model is the estimator's own `vehicle::Measurement`
//! (H and R as `Estimator::step_aukf` builds them), driven the way `step_aukf` drives them,
//! with one difference: no excitation gate. Every sample is a predict + update, since the
//! gate is the estimator's and not part of the UKF being compared.

use std::error::Error;

use std::time::Instant;
use test_kit::input_csv;

use nalgebra::{Matrix3, Vector3};
use RoadAdhesionEstimator::estimator::aukf::vehicle;
use RoadAdhesionEstimator::estimator::tire::TireModel;
use RoadAdhesionEstimator::estimator::{Estimator, Inputs, MuFilter, Params, RackTable};

const DT: f64 = 1.0e-3;

/// A one-speed, two-curve table: the plain UKF does not read it, `Estimator::new` needs one.
fn placeholder_table() -> RackTable {
    RackTable::from_json_str(
        r#"{"format": "road-adhesion-rack-table", "version": 2, "description": "unused by the UKF",
            "mu": [0.2, 1.0], "speeds": [0.0], "angles": [0.0, 0.1], "maxAngle": [[0.1, 0.1]],
            "force": [[[0.0, 100.0], [0.0, 500.0]]]}"#,
    )
    .expect("placeholder table is valid")
}

/// One sample's measurement model and y.
struct Sample {
    model: vehicle::Measurement,
    y: Vector3<f64>,
}

fn measurements(p: &Params, inputs: &[Inputs]) -> Vec<Sample> {
    let mut yaw = vehicle::YawAccelerationFilter::default();
    let mut op = vehicle::LowPass::<8>::default();
    let mut slip_noise = vehicle::SlipNoiseEstimator::default();
    inputs
        .iter()
        .map(|u| {
            let yaw_acc = yaw.update(u.yaw_rate, DT, p.yaw_acc_filter_time);
            let point = op.update(
                vehicle::operating_point_signals(u),
                DT,
                p.load_transfer_filter_time,
            );
            let model = slip_noise.update_and_measure(p, &TireModel::dugoff(p), u, &point, DT);
            Sample {
                model,
                y: Vector3::new(u.longitudinal_acceleration, u.lateral_acceleration, yaw_acc),
            }
        })
        .collect()
}

/// Runs the filter over every sample; returns the R each update used and the μ's after it.
fn run(
    filter: &mut MuFilter,
    samples: &[Sample],
    r_nominal: &Matrix3<f64>,
    decay: f64,
) -> Vec<(Matrix3<f64>, [f64; 4])> {
    samples
        .iter()
        .map(|s| {
            let r = s.model.noise(r_nominal, &filter.x);
            filter.r = r;
            filter.predict(|x| {
                let mean = x.mean();
                x.map(|v| mean + (v - mean) * decay)
            });
            let h = s.model.h;
            filter.update(&s.y, |x| h * x);
            (r, [filter.x[0], filter.x[1], filter.x[2], filter.x[3]])
        })
        .collect()
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        return Err("usage: ukf_trajectory INPUTS.csv OUT_PREFIX [REPEATS]".into());
    }
    let repeats: usize = args
        .get(3)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(5)
        .max(1);
    let inputs: Vec<Inputs> = input_csv::read(&args[1], "", &[])?
        .into_iter()
        .map(|r| r.inputs)
        .collect();
    let params = Params {
        filter_type: 0,
        ..Params::default()
    };
    let est = Estimator::new(params, placeholder_table())?;
    let p = est.params();
    let initial: MuFilter = est.filter().clone();
    let decay = (-DT / p.wheel_split_time).exp();
    let r_nominal = initial.r;
    let samples = measurements(p, &inputs);

    let mut times = Vec::with_capacity(repeats);
    let mut mu = Vec::new();
    for _ in 0..repeats {
        let mut filter = initial.clone();
        let t0 = Instant::now();
        mu = std::hint::black_box(run(&mut filter, &samples, &r_nominal, decay));
        times.push(t0.elapsed().as_secs_f64() / samples.len() as f64);
    }
    times.sort_by(f64::total_cmp);

    let f = &initial;
    let settings = serde_json::json!({
        "dt": DT,
        "x0": f.x.as_slice(), "P0": f.p.as_slice(), "Q": f.q.as_slice(), "R": f.r.as_slice(),
        "alpha": f.spread.alpha, "beta": f.spread.beta, "kappa": f.spread.kappa,
        "x_min": f.bounds.x_min, "x_max": f.bounds.x_max, "p_max": f.bounds.p_max,
        "decay": decay,
        "vehicle": {
            "mass": p.vehicle_mass, "a": p.cg_to_front_axle, "b": p.cg_to_rear_axle, "h_cg": p.cg_height, "track": p.track_width,
            "wheel_radius": p.wheel_radius, "c_x": p.longitudinal_stiffness, "c_y": p.cornering_stiffness, "i_z": p.yaw_inertia, "gravity": p.gravity,
            "yaw_acc_tau": p.yaw_acc_filter_time, "load_tau": p.load_transfer_filter_time, "v_min": p.min_speed, "slip_noise": p.slip_ratio_noise,
            "slip_noise_window": vehicle::SLIP_NOISE_WINDOW, "slip_resolved_sigmas": vehicle::SLIP_RESOLVED_SIGMAS,
        },
    });
    std::fs::write(
        format!("{}.json", args[2]),
        serde_json::to_string_pretty(&settings)?,
    )?;
    let mut csv = String::from("h00,h01,h02,h03,h10,h11,h12,h13,h20,h21,h22,h23,y0,y1,y2,");
    csv.push_str("r00,r01,r02,r10,r11,r12,r20,r21,r22,muFL,muFR,muRL,muRR\n");
    for (s, (r, m)) in samples.iter().zip(&mu) {
        let row: Vec<String> = (0..3)
            .flat_map(|i| (0..4).map(move |j| (i, j)))
            .map(|(i, j)| s.model.h[(i, j)])
            .chain(s.y.iter().copied())
            .chain((0..3).flat_map(|i| (0..3).map(move |j| r[(i, j)])))
            .chain(m.iter().copied())
            .map(|v| format!("{v:.17e}"))
            .collect();
        csv.push_str(&row.join(","));
        csv.push('\n');
    }
    std::fs::write(format!("{}.csv", args[2]), csv)?;
    println!(
        "rust_ukf_step_seconds_median {:.6e} samples {} repeats {}",
        times[times.len() / 2],
        samples.len(),
        repeats
    );
    Ok(())
}
