//! Scaling of the FMU's cost per simulated second, through the exported C API
//! (setReal of all inputs + fmi2DoStep + getReal of all Real outputs per communication step):
//!
//! 1. against the communication step h = 0.1 … 50 ms, with the default internalStepSize
//!    (1 ms: the estimator always runs 1000 ticks per simulated second, the call overhead
//!    scales with 1/h) and with internalStepSize = h where the FMU allows it (0.1–10 ms: the
//!    estimator runs at the host's rate, all cost scales with 1/h);
//! 2. against the number of instances run in parallel threads (1, 2), each on its own
//!    simulated drive: wall time per simulated second per instance.
//!
//! `cargo run --release --example scaling -- [SIM_SECONDS] [REPEATS]` (defaults 5 s, 5).
//! Prints medians over the repeats; wall-clock, so quote it with the machine load.
//!
//! `scaling one H INTERNAL SIM_SECONDS` runs a single configuration (INTERNAL 0 = default)
//! once, for `tools/profile/scaling_instructions.sh`, which counts its instructions under
//! callgrind: a load-independent view of the same sweep.

use test_kit::bench;

use std::time::Instant;

use test_kit::host::{input_values, Fmu};

/// Communication steps [s] of the sweep.
const STEPS: [f64; 9] = [1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2];
/// internalStepSize range the FMU accepts [s].
const INTERNAL_MIN: f64 = 1e-4;
const INTERNAL_MAX: f64 = 1e-2;

/// An initialised instance (set-up excluded from every timing).
fn instance(internal: Option<f64>) -> Fmu {
    let params: Vec<(&str, f64)> = internal
        .map(|v| vec![("internalStepSize", v)])
        .unwrap_or_default();
    Fmu::new(&params)
}

/// Wall seconds for `fmu` to co-simulate `sim_seconds` with communication step `h`.
fn drive(fmu: &mut Fmu, h: f64, sim_seconds: f64, inputs: &[[f64; 13]]) -> f64 {
    drive_timed(fmu, h, sim_seconds, inputs).0
}

/// (wall, thread CPU) seconds of [`drive`].
fn drive_timed(fmu: &mut Fmu, h: f64, sim_seconds: f64, inputs: &[[f64; 13]]) -> (f64, f64) {
    let mut out = vec![0.0; fmu.real_outputs()];
    let calls = (sim_seconds / h).round() as usize;
    let c0 = bench::thread_cpu_seconds();
    let t0 = Instant::now();
    for k in 0..calls {
        // The input sample of the current millisecond (inputs are 1 ms samples).
        let sample = ((k as f64 * h) / bench::DT) as usize % inputs.len();
        fmu.step(std::hint::black_box(&inputs[sample]), h, &mut out);
    }
    std::hint::black_box(&out);
    (t0.elapsed().as_secs_f64(), bench::thread_cpu_seconds() - c0)
}

fn run(h: f64, internal: Option<f64>, sim_seconds: f64, inputs: &[[f64; 13]]) -> f64 {
    drive(&mut instance(internal), h, sim_seconds, inputs)
}

/// `n` instances in `n` threads, released together once all are set up: (the wall time until
/// the last one has co-simulated `sim_seconds` at 1 ms, the mean thread CPU time).
fn parallel(n: usize, sim_seconds: f64, inputs: &[[f64; 13]]) -> (f64, f64) {
    let start = std::sync::Barrier::new(n);
    std::thread::scope(|s| {
        let threads: Vec<_> = (0..n)
            .map(|_| {
                s.spawn(|| {
                    let mut fmu = instance(None);
                    start.wait();
                    drive_timed(&mut fmu, bench::DT, sim_seconds, inputs)
                })
            })
            .collect();
        let times: Vec<(f64, f64)> = threads
            .into_iter()
            .map(|t| t.join().expect("bench thread"))
            .collect();
        (
            times.iter().map(|t| t.0).fold(0.0, f64::max),
            times.iter().map(|t| t.1).sum::<f64>() / n as f64,
        )
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let argv: Vec<String> = std::env::args().collect();
    let inputs: Vec<[f64; 13]> = bench::drive(bench::DELTA_AUKF, bench::SIM_NOISE, 1000, 2)
        .iter()
        .map(input_values)
        .collect();
    if argv.get(1).map(String::as_str) == Some("one") {
        let num = |i: usize| {
            argv.get(i)
                .and_then(|s| s.parse::<f64>().ok())
                .expect("scaling one H INTERNAL SIM_SECONDS")
        };
        let internal = num(3);
        run(
            num(2),
            (internal > 0.0).then_some(internal),
            num(4),
            &inputs,
        );
        return;
    }
    let mut args = argv.into_iter().skip(1);
    let sim_seconds: f64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(5.0);
    let repeats: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(5).max(1);

    println!("cost per simulated second vs communication step ({sim_seconds} s simulated, median of {repeats})");
    println!(
        "{:>8} {:>10} {:>22} {:>26}",
        "h [ms]", "calls/s", "internal 1 ms [ms/s]", "internal = h [ms/s]"
    );
    for &h in &STEPS {
        let fixed = median(
            (0..repeats)
                .map(|_| run(h, None, sim_seconds, &inputs))
                .collect(),
        ) / sim_seconds;
        let follow = (INTERNAL_MIN..=INTERNAL_MAX).contains(&h).then(|| {
            median(
                (0..repeats)
                    .map(|_| run(h, Some(h), sim_seconds, &inputs))
                    .collect(),
            ) / sim_seconds
        });
        let follow = follow.map_or("n/a (above 10 ms)".to_string(), |f| {
            format!("{:.3}", f * 1e3)
        });
        println!(
            "{:>8.1} {:>10.0} {:>22.3} {:>26}",
            h * 1e3,
            1.0 / h,
            fixed * 1e3,
            follow
        );
    }

    println!(
        "\nparallel instances (h = 1 ms, {sim_seconds} s simulated each, median of {repeats})"
    );
    println!(
        "{:>10} {:>30} {:>30} {:>22}",
        "instances",
        "wall per sim s per inst [ms]",
        "CPU per sim s per inst [ms]",
        "throughput [sim s/s]"
    );
    for n in [1usize, 2] {
        let runs: Vec<(f64, f64)> = (0..repeats)
            .map(|_| parallel(n, sim_seconds, &inputs))
            .collect();
        let wall = median(runs.iter().map(|r| r.0).collect());
        let cpu = median(runs.iter().map(|r| r.1).collect());
        println!(
            "{:>10} {:>30.3} {:>30.3} {:>22.0}",
            n,
            wall / sim_seconds * 1e3,
            cpu / sim_seconds * 1e3,
            n as f64 * sim_seconds / wall
        );
    }
}
