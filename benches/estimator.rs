//! Criterion benches of one 1 ms estimator sample and of its parts.
//!
//! `cargo bench --bench estimator` (or `make bench`). Each bench runs on the synthetic
//! cornering drive of `test_kit::bench` (μ = 0.8, 50 km/h, `sim` sensor noise) after a 1 s
//! warm-up, cycling through 1000 noisy samples so that the data-dependent code sees varying
//! data:
//! - `aukf_step` / `ukf_step`: predict + update of the 4-wheel μ filter (filterType 1 / 0),
//!   measurement matrix precomputed;
//! - `measurement_model`: the estimator's measurement model (operating point, loads, slips,
//!   slip-noise estimate, shrinkage, 3-point F0, H and R) for one sample;
//! - `eso_step`: the rack-force observer's corrector + predictor;
//! - `table_inversion`: rack force → μ through the 25-speed table;
//! - `estimator_step/aukf_magic_formula`: the AUKF segment with tireModel 1 and
//!   resources/paper_car.tir;
//! - `estimator_step/{aukf,rack}`: the full `Estimator::step` at 2.3° (AUKF segment) and
//!   5.7° (rack segment);
//! - `fmi2_do_step`: setReal of all 13 inputs + fmi2DoStep(1 ms) + getReal of all 9 Real
//!   outputs, through the exported C functions.

use test_kit::bench::{self, DELTA_AUKF, DELTA_RACK};
use test_kit::host;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use RoadAdhesionEstimator::estimator::aukf::vehicle;
use RoadAdhesionEstimator::estimator::tire::TireModel;
use RoadAdhesionEstimator::estimator::{Estimator, Inputs, MuFilter};

/// Samples cycled by every bench (1 s of driving).
const CYCLE: usize = 1000;

/// A warmed-up estimator and the samples to cycle through.
fn setup(filter_type: i32, delta: f64) -> (Estimator, Vec<Inputs>) {
    setup_with(bench::estimator(filter_type), delta)
}

fn setup_with(mut est: Estimator, delta: f64) -> (Estimator, Vec<Inputs>) {
    bench::warm_up(&mut est, &bench::drive(delta, bench::SIM_NOISE, CYCLE, 1));
    (est, bench::drive(delta, bench::SIM_NOISE, CYCLE, 2))
}

/// The estimator's measurement model with the state it carries between samples.
#[derive(Default)]
struct Model {
    operating_point: vehicle::LowPass<8>,
    slip_noise: vehicle::SlipNoiseEstimator,
}

impl Model {
    fn build(&mut self, est: &Estimator, u: &Inputs) -> vehicle::Measurement {
        let p = est.params();
        let point = self.operating_point.update(
            vehicle::operating_point_signals(u),
            bench::DT,
            p.load_transfer_filter_time,
        );
        self.slip_noise
            .update_and_measure(p, &TireModel::dugoff(p), u, &point, bench::DT)
    }
}

/// The measurement matrix and measurement [a_x, a_y, ṙ] the estimator builds per sample.
fn measurements(
    est: &Estimator,
    inputs: &[Inputs],
) -> Vec<(vehicle::MeasurementMatrix, Vector3<f64>)> {
    let p = est.params();
    let mut yaw = vehicle::YawAccelerationFilter::default();
    let mut model = Model::default();
    inputs
        .iter()
        .map(|u| {
            (
                model.build(est, u).h,
                Vector3::new(
                    u.longitudinal_acceleration,
                    u.lateral_acceleration,
                    yaw.update(u.yaw_rate, bench::DT, p.yaw_acc_filter_time),
                ),
            )
        })
        .collect()
}

fn filter_step(c: &mut Criterion, name: &str, filter_type: i32) {
    let (est, inputs) = setup(filter_type, DELTA_AUKF);
    let samples = measurements(&est, &inputs);
    let mut filter: MuFilter = est.filter().clone();
    let mut i = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (h, y) = &samples[i % CYCLE];
            i += 1;
            filter.predict(|x| *x);
            filter.update(black_box(y), |x| h * x)
        })
    });
}

fn bench_aukf(c: &mut Criterion) {
    filter_step(c, "aukf_step", 1);
}

fn bench_ukf(c: &mut Criterion) {
    filter_step(c, "ukf_step", 0);
}

fn bench_measurement_model(c: &mut Criterion) {
    let (est, inputs) = setup(1, DELTA_AUKF);
    let p = est.params();
    let nominal = nalgebra::Matrix3::from_diagonal(&Vector3::new(
        p.meas_noise_ax,
        p.meas_noise_ay,
        p.meas_noise_yaw_acc,
    ));
    let mut model = Model::default();
    let mut i = 0;
    c.bench_function("measurement_model", |b| {
        b.iter(|| {
            i += 1;
            let m = model.build(&est, black_box(&inputs[i % CYCLE]));
            (m.h, m.noise(&nominal, &est.filter().x))
        })
    });
}

fn bench_eso(c: &mut Criterion) {
    let (est, inputs) = setup(1, DELTA_RACK);
    let mut eso = est.observer().clone();
    let mut i = 0;
    c.bench_function("eso_step", |b| {
        b.iter(|| {
            let u = black_box(&inputs[i % CYCLE]);
            i += 1;
            eso.step(u.motor_angle, u.rack_position, u.motor_torque, bench::DT)
        })
    });
}

fn bench_table(c: &mut Criterion) {
    let (est, inputs) = setup(1, DELTA_RACK);
    let table = est.rack_table().clone();
    let resolution = est.params().rack_force_resolution;
    // Forces around the μ = 0.8 curve, as the observer reports them.
    let force = est.observer().rack_force();
    let mut i = 0;
    c.bench_function("table_inversion", |b| {
        b.iter(|| {
            let u = black_box(&inputs[i % CYCLE]);
            i += 1;
            table.invert(
                force + 50.0 * (i % 7) as f64,
                u.front_wheel_angle.abs(),
                u.vehicle_speed,
                resolution,
            )
        })
    });
}

fn bench_full_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("estimator_step");
    for (name, est, delta) in [
        ("aukf", bench::estimator(1), DELTA_AUKF),
        (
            "aukf_magic_formula",
            bench::magic_formula_estimator(),
            DELTA_AUKF,
        ),
        ("rack", bench::estimator(1), DELTA_RACK),
    ] {
        let (mut est, inputs) = setup_with(est, delta);
        let mut i = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                let u = black_box(&inputs[i % CYCLE]);
                i += 1;
                est.step(u, bench::DT)
            })
        });
    }
    group.finish();
}

fn bench_fmi(c: &mut Criterion) {
    let inputs: Vec<[f64; 13]> = bench::drive(DELTA_AUKF, bench::SIM_NOISE, CYCLE, 2)
        .iter()
        .map(host::input_values)
        .collect();
    let mut fmu = host::Fmu::new(&[]);
    let mut out = vec![0.0; fmu.real_outputs()];
    for u in bench::drive(DELTA_AUKF, bench::SIM_NOISE, CYCLE, 1)
        .iter()
        .map(host::input_values)
    {
        fmu.step(&u, bench::DT, &mut out);
    }
    let mut i = 0;
    c.bench_function("fmi2_do_step", |b| {
        b.iter(|| {
            let u = black_box(&inputs[i % CYCLE]);
            i += 1;
            fmu.step(u, bench::DT, &mut out)
        })
    });
}

criterion_group!(
    benches,
    bench_aukf,
    bench_ukf,
    bench_measurement_model,
    bench_eso,
    bench_table,
    bench_full_step,
    bench_fmi
);
criterion_main!(benches);
