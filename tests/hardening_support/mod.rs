//! Shared helpers for the hardening tests: test sizes, RSS, the filter's covariance read
//! back from a serialized FMU state, and rack-segment inputs whose rack force lies on a
//! known curve of the test table. Builds on `fmi_support`.
#![allow(dead_code)]

use std::time::Instant;

use RoadAdhesionEstimator::estimator::PARAMS;
use RoadAdhesionEstimator::estimator::{Estimator, Params, RackTable};
use RoadAdhesionEstimator::fmi2::fmu_state;
use RoadAdhesionEstimator::fmi2::model_description::guid;
use RoadAdhesionEstimator::fmi2::variables::INPUTS;

use test_kit::rack::CurveFamily;

use crate::fmi_support::{cornering, fixtures, Fmu};

/// The default is the size CI runs, which takes under a minute
/// per binary in the dev profile (opt-level 1); `RAE_LONG=1` selects 10x or more, by hand.
pub fn size(ci: usize, full: usize) -> usize {
    if std::env::var("RAE_LONG").is_ok_and(|v| v == "1") {
        full
    } else {
        ci
    }
}

/// Resident set size of this process [KiB], from /proc/self/status.
pub fn rss_kib() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmRSS line")
}

/// Prints `what` with the wall time since `start`, for the reliability table.
pub fn report(start: Instant, what: &str) {
    eprintln!(
        "[hardening] {what} ({:.1} s wall)",
        start.elapsed().as_secs_f64()
    );
}

/// Steady cornering at `speed`, `delta` with the actuator in static equilibrium against
/// the fixture table's rack force for road `mu` ([`CurveFamily::FIXTURE`]):
/// T_m = F r_p / G (pinion 7.8 mm, gearbox 16.5).
/// Sign: the rack force resists the steering, so it has the sign of δ.
pub fn rack_cornering(speed: f64, delta: f64, mu: f64) -> Vec<f64> {
    let mut u = cornering(speed, delta);
    u[12] = delta.signum() * CurveFamily::FIXTURE.force(mu, speed, delta) * 0.0078 / 16.5;
    u
}

/// The dynamic core state inside a serialized FMU state, loaded into an estimator so
/// that its filter (x, P) and observer can be inspected through the public core API.
pub fn core_of(bytes: &[u8]) -> Estimator {
    let snap =
        fmu_state::decode(guid(), bytes, PARAMS.len(), INPUTS.len()).expect("own state decodes");
    let mut params = Params::default();
    for (spec, &v) in PARAMS.iter().zip(&snap.params) {
        (spec.set)(&mut params, v);
    }
    let table = RackTable::from_json_str(
        &std::fs::read_to_string(fixtures().join("rack_table.json")).unwrap(),
    )
    .unwrap();
    let mut core = Estimator::new(params, table).expect("saved parameters are valid");
    core.load_state(&snap.core).expect("own core state loads");
    core
}

/// trace(P) of the instance's μ filter, read from its serialized state.
pub fn p_trace(f: &Fmu) -> f64 {
    core_of(&f.serialize()).filter().p.trace()
}
