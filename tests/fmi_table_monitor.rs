//! The table monitor through the C API: a table 1.25× the car's force raises
//! `tableMismatch` with one logged warning per rising edge, and a fitting force clears it.

mod fmi_support;

use fmi_support::*;
use test_kit::rack::{table_speeds, CurveFamily, TABLE_MU};
use test_kit::scenario::Scenario;
use RoadAdhesionEstimator::estimator::{Inputs, Params};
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
