//! Runs `Estimator::step` a given number of times on the bench drive, for instruction
//! counting under callgrind (`tools/profile/callgrind.sh`): the difference between two runs
//! with different step counts is the cost of the steps alone, set-up and warm-up cancel.
//!
//! `cargo run --release --example step_profile -- STEPS [DELTA_RAD] [FILTER_TYPE] [NOISE] [TIRE_MODEL]`
//! (defaults 10000, 0.04 rad, 1 = AUKF, 0.1 = the `sim` sensor preset, 0 = Dugoff; 1 is the
//! Magic Formula of resources/paper_car.tir with the AUKF; see `test_kit::bench`).

use test_kit::bench;

use std::hint::black_box;

fn main() {
    let mut args = std::env::args().skip(1);
    let steps: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let delta: f64 = args
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or(bench::DELTA_AUKF);
    let filter_type: i32 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    let noise: f64 = args
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or(bench::SIM_NOISE);
    let tire_model: i32 = args.next().and_then(|s| s.parse().ok()).unwrap_or(0);
    let mut est = if tire_model == 1 {
        bench::magic_formula_estimator()
    } else {
        bench::estimator(filter_type)
    };
    bench::warm_up(&mut est, &bench::drive(delta, noise, 1000, 1));
    let inputs = bench::drive(delta, noise, 1000, 2);
    let updates_before = est.filter().k;
    let mut mu = 0.0;
    let mut valid = 0;
    for k in 0..steps {
        let o = black_box(est.step(black_box(&inputs[k % inputs.len()]), bench::DT));
        mu += o.mu;
        valid += o.valid as usize;
    }
    // What ran matters as much as what it cost: a closed excitation gate skips the filter.
    println!(
        "steps {steps} delta {delta} filterType {filter_type} noise {noise}: filter updates {}, valid {valid}, mean mu {:.6}, last {:?}",
        est.filter().k - updates_before,
        mu / steps.max(1) as f64,
        est.outputs()
    );
}
