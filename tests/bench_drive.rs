//! The bench drive exercises what docs/benchmarks.md says it measures: in the AUKF turn the
//! excitation gate is open (the filter updates at every sample), in the rack turn the table
//! inverts a force and the rack μ is valid. A drive where the gate stays shut would time a
//! step that skips the filter update.

use test_kit::bench::{self, DELTA_AUKF, DELTA_RACK};
use RoadAdhesionEstimator::estimator::Segment;

const WARM: usize = 1000;
const MEASURED: usize = 1000;

/// (samples where the AUKF state moved, samples published valid, last segment).
fn run(delta: f64) -> (usize, usize, Segment) {
    let inputs = bench::drive(delta, bench::SIM_NOISE, WARM + MEASURED, 3);
    let mut est = bench::estimator(1);
    bench::warm_up(&mut est, &inputs[..WARM]);
    let (mut updated, mut valid) = (0, 0);
    let mut last = est.filter().x;
    for u in &inputs[WARM..] {
        valid += usize::from(est.step(u, bench::DT).valid);
        updated += usize::from(est.filter().x != last);
        last = est.filter().x;
    }
    (updated, valid, est.outputs().segment)
}

#[test]
fn aukf_turn_updates_the_filter_at_every_sample() {
    let (updated, _, segment) = run(DELTA_AUKF);
    assert_eq!(segment, Segment::Aukf);
    // Every sample, bar none: a closed gate or a held sample would leave x unchanged.
    assert_eq!(
        updated, MEASURED,
        "the AUKF updated at {updated} of {MEASURED} samples"
    );
}

#[test]
fn rack_turn_inverts_a_valid_force() {
    let (_, valid, segment) = run(DELTA_RACK);
    assert_eq!(segment, Segment::Rack);
    // A settled steady turn: the rack μ is valid throughout once warmed up.
    assert_eq!(valid, MEASURED, "valid at {valid} of {MEASURED} samples");
}
