//! Concurrency: 8 instances on 8 threads, each with its own inputs, parameters
//! and communication step, stepped N internal ticks each; every instance's full output
//! trace (a hash over the bits of every output after every step) and final outputs must
//! be bit-identical to the same instance run alone. Shared mutable state anywhere in the
//! library (a static, a cache, a non-reentrant libm call) would show as a difference.
//!
//! Size: 100 000 ticks per instance by default, 1 000 000 with `RAE_LONG=1`.

mod fmi_support;
mod hardening_support;

use std::time::Instant;

use fmi_support::*;
use hardening_support::{rack_cornering, report, size};
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

const THREADS: usize = 8;

/// Output trace of instance `i`: a running hash of every output's bits after every
/// communication step, and the final outputs.
fn scenario(i: usize, ticks: usize) -> (u64, Vec<f64>) {
    let f = new_fmu();
    // Different parameters per instance: filter type, and a tunable that moves the gate.
    assert_eq!(f.set_integer("filterType", (i % 2) as i32), fmi2OK);
    assert_eq!(f.set_real("minTireUtilisation", 0.05 * i as f64), fmi2OK);
    assert_eq!(f.init(), fmi2OK);
    // Communication steps of 1, 2 or 5 ms.
    let per_step = [1, 2, 5][i % 3];
    let h = per_step as f64 * 0.001;
    let mut rng = StdRng::seed_from_u64(1000 + i as u64);
    let noise = Normal::new(0.0, 1.0).unwrap();
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut t = 0.0;
    for k in 0..ticks / per_step {
        let phase = (k * per_step / 2000) % 3;
        let speed = 8.0 + i as f64;
        let mut u = match phase {
            0 => cornering(speed, 0.02 + 0.002 * i as f64),
            1 => rack_cornering(speed, 0.08 + 0.005 * i as f64, 0.3 + 0.08 * i as f64),
            _ => manoeuvre(t),
        };
        // Sensor noise, seeded per instance: the inputs differ at every sample.
        for x in u.iter_mut() {
            *x += 1e-4 * noise.sample(&mut rng);
        }
        assert_eq!(f.set_reals(&input_names(), &u), fmi2OK);
        assert_eq!(
            f.do_step(t, h),
            fmi2OK,
            "instance {i}: {}",
            f.last_message()
        );
        t += h;
        for x in f.outputs() {
            hash = (hash ^ x.to_bits()).wrapping_mul(0x100_0000_01b3);
        }
    }
    (hash, f.outputs())
}

#[test]
fn eight_instances_on_eight_threads_are_bit_identical_to_each_alone() {
    let ticks = size(100_000, 1_000_000);
    let start = Instant::now();
    let alone: Vec<_> = (0..THREADS).map(|i| scenario(i, ticks)).collect();
    let sequential = start.elapsed();
    let distinct: std::collections::HashSet<u64> = alone.iter().map(|(h, _)| *h).collect();
    assert_eq!(
        distinct.len(),
        THREADS,
        "the scenarios must differ for the comparison to mean anything"
    );
    let start_parallel = Instant::now();
    let handles: Vec<_> = (0..THREADS)
        .map(|i| std::thread::spawn(move || scenario(i, ticks)))
        .collect();
    let parallel: Vec<_> = handles
        .into_iter()
        .map(|h| h.join().expect("no thread panicked"))
        .collect();
    let parallel_time = start_parallel.elapsed();
    for (i, (a, p)) in alone.iter().zip(&parallel).enumerate() {
        // Tolerance 0: the same instructions on the same inputs give the same bits.
        assert_eq!(
            a.0, p.0,
            "instance {i}: output trace differs between alone and threaded"
        );
        assert_eq!(a.1, p.1, "instance {i}: final outputs differ");
    }
    report(
        start,
        &format!(
            "{THREADS} instances x {ticks} ticks: alone {:.1} s, 8 threads {:.1} s, all {THREADS} traces bit-identical",
            sequential.as_secs_f64(),
            parallel_time.as_secs_f64()
        ),
    );
}
