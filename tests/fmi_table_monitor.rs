//! The table monitor through the C API: a table 1.25× the car's force raises
//! `tableMismatch` with one logged warning per rising edge, and a fitting force clears it; a
//! table recorded for another vehicle raises it at initialization, with one warning naming
//! the parameters, for the whole run.

mod fmi_support;

use fmi_support::*;
use test_kit::rack::{table_speeds, with_vehicle_record, CurveFamily, TABLE_MU};
use test_kit::scenario::Scenario;
use RoadAdhesionEstimator::estimator::{Inputs, Params};
use RoadAdhesionEstimator::fmi2::api::{
    fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2SetupExperiment,
};
use RoadAdhesionEstimator::fmi2::types::fmi2False;
use RoadAdhesionEstimator::fmi2::variables::INPUTS;

/// A steady turn at 80 km/h, 0.18° (inside the coincident region), a_y = v_x r, whose
/// actuator holds `rack`'s force.
fn turn(rack: CurveFamily) -> Vec<f64> {
    let mut u: Inputs = Scenario {
        delta: 0.0032,
        speed: 80.0 / 3.6,
        rack,
        ..Scenario::cornering(0.85)
    }
    .steady(&Params::default())
    .inputs(&Params::default(), 0.0);
    u.lateral_acceleration = u.vehicle_speed * u.yaw_rate;
    INPUTS.iter().map(|s| (s.get)(&u)).collect()
}

fn scaled(scale: f64) -> CurveFamily {
    CurveFamily {
        amplitude: scale * CurveFamily::CORE.amplitude,
        ..CurveFamily::CORE
    }
}

fn warnings(f: &Fmu) -> usize {
    f.messages()
        .iter()
        .filter(|l| l.status == fmi2Warning && l.message.contains("does not fit the rack table"))
        .count()
}

#[test]
fn a_wrong_table_warns_once_per_rising_edge() {
    let dir = scratch_dir("table-monitor");
    let angles: Vec<f64> = (0..=150).map(|i| i as f64 * 0.002).collect();
    let json = scaled(1.25).table_json(&TABLE_MU, &table_speeds(), &angles, "1.25x test table");
    let path = dir.join("scaled.json");
    std::fs::write(&path, json).unwrap();
    let f = new_fmu();
    assert_eq!(f.set_string("rackTableFile", &file_uri(&path)), fmi2OK);
    assert_eq!(f.init(), fmi2OK);
    let names = test_kit::fmi::input_names();
    let mut t = 0.0;
    let mut drive = |inputs: &[f64], seconds: f64| {
        for _ in 0..(seconds / 1e-3).round() as usize {
            assert_eq!(f.set_reals(&names, inputs), fmi2OK);
            assert_eq!(f.do_step(t, 1e-3), fmi2OK);
            t += 1e-3;
        }
        (f.boolean("tableMismatch"), f.real("tableMismatchStat"))
    };
    let (wrong, fitting) = (turn(CurveFamily::CORE), turn(scaled(1.25)));
    // Raised within 1 s; the table is too strong, so the force reads below it (z < 0).
    let (raised, z) = drive(&wrong, 1.0);
    assert!(raised && z <= -2.0, "raised {raised}, z {z}");
    assert_eq!(warnings(&f), 1);
    // Held: no second warning while it stays raised.
    drive(&wrong, 1.0);
    assert_eq!(warnings(&f), 1);
    // The force fits the table: it clears (MEMORY, then PERSISTENCE), without a warning.
    let (raised, _) = drive(&fitting, 2.0);
    assert!(!raised);
    assert_eq!(warnings(&f), 1);
    // A second rising edge, a second warning. Later than the first: the mean must first
    // forget the fitting stretch (z from ≈ 0 past −2 takes ≈ MEMORY · ln(3.3 / 1.3) = 0.47 s
    // of evidence, then PERSISTENCE), after the steady tests hold again (0.15 s).
    let (raised, _) = drive(&wrong, 1.5);
    assert!(raised);
    assert_eq!(warnings(&f), 2);
}

/// The core family's table with the vehicle record `record`, as a `rackTableFile` URI.
fn recorded_table(name: &str, record: &[(&str, f64)]) -> String {
    let dir = scratch_dir(name);
    let angles: Vec<f64> = (0..=150).map(|i| i as f64 * 0.002).collect();
    let json = CurveFamily::CORE.table_json(&TABLE_MU, &table_speeds(), &angles, "recorded");
    let path = dir.join("recorded.json");
    std::fs::write(&path, with_vehicle_record(&json, record)).unwrap();
    file_uri(&path)
}

fn record_warnings(f: &Fmu) -> Vec<String> {
    f.messages()
        .into_iter()
        .filter(|l| l.status == fmi2Warning && l.message.contains("calibrated for another vehicle"))
        .map(|l| l.message)
        .collect()
}

/// Steps the fitting turn for `seconds` from `t`; whether tableMismatch stood at every step.
fn always_flagged(f: &Fmu, t: &mut f64, seconds: f64) -> (bool, bool) {
    let names = test_kit::fmi::input_names();
    let inputs = turn(CurveFamily::CORE);
    let (mut always, mut never) = (true, true);
    for _ in 0..(seconds / 1e-3).round() as usize {
        assert_eq!(f.set_reals(&names, &inputs), fmi2OK);
        assert_eq!(f.do_step(*t, 1e-3), fmi2OK);
        *t += 1e-3;
        let m = f.boolean("tableMismatch");
        always &= m;
        never &= !m;
    }
    (always, never)
}

#[test]
fn a_table_recorded_for_another_vehicle_is_flagged_from_initialization() {
    let uri = recorded_table(
        "record-other",
        &[("vehicleMass", 1500.0), ("gearboxRatio", 16.5)],
    );
    let f = new_fmu();
    assert_eq!(f.set_string("rackTableFile", &uri), fmi2OK);
    assert_eq!(f.init(), fmi2OK);
    let w = record_warnings(&f);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("vehicleMass 1500 in the table, 1765 here"),
        "{}",
        w[0]
    );
    assert!(!w[0].contains("gearboxRatio"), "{}", w[0]);
    assert!(f.boolean("tableMismatch"), "at t = 0");
    // The forces fit the car: the runtime monitor would find nothing, and clears nothing.
    let mut t = 0.0;
    assert_eq!(always_flagged(&f, &mut t, 1.0), (true, false));
    let state = f.serialize();
    always_flagged(&f, &mut t, 0.1);
    assert_eq!(f.restore(&state), fmi2OK);
    assert!(f.boolean("tableMismatch"), "after fmi2SetFMUstate");
    // No rising edge while stepping: the one warning stays the only one.
    assert_eq!(warnings(&f), 0);
    assert_eq!(record_warnings(&f).len(), 1);
}

#[test]
fn the_record_is_compared_with_the_parameters_at_initialization_end() {
    let uri = recorded_table("record-own", &[("vehicleMass", 1500.0)]);
    // This vehicle's record: never flagged, through a state round trip.
    let f = new_fmu();
    assert_eq!(f.set_string("rackTableFile", &uri), fmi2OK);
    assert_eq!(f.set_real("vehicleMass", 1500.0), fmi2OK);
    assert_eq!(f.init(), fmi2OK);
    assert!(record_warnings(&f).is_empty());
    assert!(!f.boolean("tableMismatch"), "at t = 0");
    let mut t = 0.0;
    let state = f.serialize();
    assert_eq!(always_flagged(&f, &mut t, 0.5), (false, true));
    assert_eq!(f.restore(&state), fmi2OK);
    assert!(!f.boolean("tableMismatch"), "after fmi2SetFMUstate");
    // A parameter changed in initialization mode is compared at its end.
    let g = new_fmu();
    assert_eq!(g.set_string("rackTableFile", &uri), fmi2OK);
    assert_eq!(g.set_real("vehicleMass", 1500.0), fmi2OK);
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(g.c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
            fmi2OK
        );
        assert_eq!(fmi2EnterInitializationMode(g.c), fmi2OK);
    }
    assert_eq!(g.set_real("vehicleMass", 1600.0), fmi2OK);
    assert_eq!(unsafe { fmi2ExitInitializationMode(g.c) }, fmi2OK);
    assert!(g.boolean("tableMismatch"));
    let w = record_warnings(&g);
    assert!(
        w.len() == 1 && w[0].contains("vehicleMass 1500 in the table, 1600 here"),
        "{w:?}"
    );
}

#[test]
fn an_unknown_name_in_the_record_fails_initialization() {
    let uri = recorded_table("record-unknown", &[("vehicleWeight", 1500.0)]);
    let f = new_fmu();
    assert_eq!(f.set_string("rackTableFile", &uri), fmi2OK);
    assert_eq!(f.init(), fmi2Error);
    assert!(
        f.last_message()
            .contains("vehicle.vehicleWeight is not a parameter of this FMU"),
        "{}",
        f.last_message()
    );
}
