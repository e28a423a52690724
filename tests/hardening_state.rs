//! Hostile serialized FMU states, through fmi2DeSerializeFMUstate +
//! fmi2SetFMUstate: every truncation, a bit flip in every byte, another GUID, older and
//! newer format versions, and crafted states whose checksum is valid but whose content is
//! not (NaN in the estimator state, an unknown machine state, bad parameters).
//!
//! Each must be refused with fmi2Error and a specific log line, and the instance must stay
//! usable: after all the refusals it continues bit-identically to a twin that never saw
//! them. A crafted state that is accepted must still never produce a non-finite output.

mod fmi_support;
mod hardening_support;

use std::time::Instant;

use fmi_support::*;
use hardening_support::report;
use RoadAdhesionEstimator::estimator::PARAMS;
use RoadAdhesionEstimator::fmi2::fmu_state::{self, Snapshot};
use RoadAdhesionEstimator::fmi2::model_description::guid;
use RoadAdhesionEstimator::fmi2::variables::INPUTS;

fn decode(bytes: &[u8]) -> Snapshot {
    fmu_state::decode(guid(), bytes, PARAMS.len(), INPUTS.len()).unwrap()
}

/// A state 0.3 s into the manoeuvre, and a twin instance at the same point.
fn saved() -> (Vec<u8>, Fmu, Fmu) {
    let a = Fmu::initialized();
    run(&a, 0.0, 30, |_| 0.01);
    let twin = Fmu::initialized();
    run(&twin, 0.0, 30, |_| 0.01);
    (a.serialize(), a, twin)
}

fn refused(f: &Fmu, bytes: &[u8], case: &str, reason: &str) {
    f.clear_log();
    assert_eq!(f.restore(bytes), fmi2Error, "{case}: accepted");
    let log = f.messages();
    assert!(
        log.iter()
            .any(|l| l.status == fmi2Error && l.message.contains(reason)),
        "{case}: expected a log line containing {reason:?}, got {log:?}"
    );
}

/// After the refusals, `f` continues exactly like `twin`.
fn still_usable(f: &Fmu, twin: &Fmu) {
    let (ours, _) = run(f, 0.3, 50, |_| 0.01);
    let (theirs, _) = run(twin, 0.3, 50, |_| 0.01);
    assert_eq!(ours, theirs, "a refused restore changed the instance");
}

#[test]
fn every_truncation_and_every_byte_flip_is_refused_and_changes_nothing() {
    let start = Instant::now();
    let (bytes, f, twin) = saved();
    for n in 0..bytes.len() {
        refused(&f, &bytes[..n], &format!("truncated to {n}"), "FMU state");
    }
    // One bit per byte, rotating through the 8 bit positions.
    for i in 0..bytes.len() {
        let mut b = bytes.clone();
        b[i] ^= 1 << (i % 8);
        refused(
            &f,
            &b,
            &format!("bit {} of byte {i} flipped", i % 8),
            "FMU state",
        );
    }
    let mut padded = bytes.clone();
    padded.push(0);
    refused(&f, &padded, "one byte appended", "truncated or padded");
    still_usable(&f, &twin);
    report(
        start,
        &format!(
            "{} truncations + {} bit flips + 1 padding of a {}-byte state refused",
            bytes.len(),
            bytes.len(),
            bytes.len()
        ),
    );
}

#[test]
fn other_guid_and_other_versions_are_refused_by_name() {
    let (bytes, f, twin) = saved();
    let snap = decode(&bytes);
    let other = fmu_state::encode("{00000000-1111-2222-3333-444444444444}", &snap);
    refused(&f, &other, "other GUID", "saved by a different FMU");
    for version in [0u32, 2, u32::MAX] {
        let mut b = bytes.clone();
        b[8..12].copy_from_slice(&version.to_le_bytes());
        refused(
            &f,
            &b,
            &format!("format version {version}"),
            &format!("format version {version}"),
        );
    }
    refused(&f, b"RAEFMUST", "magic only", "truncated");
    refused(&f, &[0u8; 4096], "zeros", "bad magic number");
    still_usable(&f, &twin);
}

/// Re-encodes `snap` with a valid checksum and our GUID: only the content is hostile.
fn crafted(snap: &Snapshot) -> Vec<u8> {
    fmu_state::encode(guid(), snap)
}

#[test]
fn crafted_states_with_a_valid_checksum_are_refused_or_harmless() {
    let start = Instant::now();
    let (bytes, f, twin) = saved();
    let snap = decode(&bytes);

    let mut s = snap.clone();
    s.model_state = 5; // Fatal is never saved
    refused(&f, &crafted(&s), "model state 5", "invalid model state 5");
    s.model_state = 200;
    refused(
        &f,
        &crafted(&s),
        "model state 200",
        "invalid model state 200",
    );

    let mut s = snap.clone();
    s.params.pop();
    refused(&f, &crafted(&s), "a parameter missing", "parameters");
    let mut s = snap.clone();
    s.inputs.push(0.0);
    refused(&f, &crafted(&s), "an extra input", "inputs");

    let mut s = snap.clone();
    s.table_digest[0] ^= 1;
    refused(
        &f,
        &crafted(&s),
        "other table digest",
        "differs from the one the state was saved with",
    );

    let mut s = snap.clone();
    s.core.truncate(s.core.len() - 8);
    refused(
        &f,
        &crafted(&s),
        "core state short by a word",
        "estimator state",
    );

    // Parameters outside their range or non-finite (internalStepSize = 0 would divide by
    // zero in the tick count).
    let step_index = PARAMS
        .iter()
        .position(|p| p.name == "internalStepSize")
        .unwrap();
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e9] {
        let mut s = snap.clone();
        s.params[step_index] = bad;
        refused(
            &f,
            &crafted(&s),
            &format!("internalStepSize = {bad}"),
            "internalStepSize",
        );
    }
    still_usable(&f, &twin);

    // Hostile clocks: non-finite or absurd times and tick counts. Refused, or accepted and
    // then every step is either answered with a logged error or keeps the outputs finite.
    for (what, edit) in [
        (
            "time NaN",
            (|s: &mut Snapshot| s.time = f64::NAN) as fn(&mut Snapshot),
        ),
        ("start time +Inf", |s| s.start_time = f64::INFINITY),
        ("start time -1e300", |s| s.start_time = -1e300),
        ("last successful time NaN", |s| {
            s.last_successful_time = f64::NAN
        }),
        ("ticks u64::MAX", |s| s.ticks = u64::MAX),
    ] {
        let mut s = snap.clone();
        edit(&mut s);
        let g = Fmu::initialized();
        if g.restore(&crafted(&s)) != fmi2OK {
            assert!(!g.last_message().is_empty(), "{what}: refused silently");
            continue;
        }
        for k in 0..20 {
            g.clear_log();
            let st = g.do_step(s.time + k as f64 * 0.001, 0.001);
            assert!(
                st == fmi2OK || (st == fmi2Error && !g.messages().is_empty()),
                "{what}: step {k} gave {st:?} silently"
            );
            let out = g.outputs();
            assert!(out.iter().all(|x| x.is_finite()), "{what}: outputs {out:?}");
        }
    }

    // Every 8-byte word of the core state set to NaN, ±Inf or 1e300 in turn: refused, or
    // accepted and then still finite at every output over 20 ticks.
    let words = snap.core.len() / 8;
    let mut accepted = 0;
    let mut refusals = 0;
    for w in 2..words {
        for bad in [f64::NAN, f64::INFINITY, -f64::INFINITY, 1e300] {
            let mut s = snap.clone();
            s.core[8 * w..8 * w + 8].copy_from_slice(&bad.to_le_bytes());
            let g = Fmu::initialized();
            if g.restore(&crafted(&s)) == fmi2OK {
                accepted += 1;
                let t = s.time;
                for k in 0..20 {
                    assert_eq!(g.set_reals(&input_names(), &manoeuvre(t)), fmi2OK);
                    assert_eq!(
                        g.do_step(t + k as f64 * 0.001, 0.001),
                        fmi2OK,
                        "word {w} = {bad}: {}",
                        g.last_message()
                    );
                    let out = g.outputs();
                    assert!(
                        out.iter().all(|x| x.is_finite()),
                        "core word {w} = {bad} accepted and gave outputs {out:?}"
                    );
                }
            } else {
                refusals += 1;
                assert!(!g.last_message().is_empty());
            }
        }
    }
    report(start, &format!("{} crafted core-state words: {refusals} refused, {accepted} accepted and stayed finite", 4 * (words - 2)));
}
