//! Rack-force table: JSON round trip, rejection of malformed tables with the specific
//! reason, speed interpolation and continuous μ inversion.

use test_kit::rack::{core_table, core_table_json, with_vehicle_record, CurveFamily};
use RoadAdhesionEstimator::estimator::rack::inversion::TableInversion;
use RoadAdhesionEstimator::estimator::rack::table::{
    VehicleDifference, MAX_CURVES, RECORD_TOLERANCE,
};
use RoadAdhesionEstimator::estimator::{Params, RackTable};

/// Resolution used by the inversion tests: the default `rackForceResolution`.
const RES: f64 = 40.0;

#[test]
fn json_round_trip_is_lossless() {
    let t = core_table();
    let again = RackTable::from_json_str(&t.to_json_string()).unwrap();
    assert_eq!(t, again);
}

#[test]
fn inversion_returns_the_grid_mu_on_a_grid_curve() {
    // On a grid speed and angle, a force read off curve μ_j inverts to μ_j to rounding.
    let t = core_table();
    let (v, a) = (t.speeds()[10], t.angles()[60]);
    for &mu in t.mu_values() {
        match t.invert(CurveFamily::CORE.force(mu, v, a), a, v, RES) {
            TableInversion::Identified { mu: m, .. } => {
                assert!((m - mu).abs() < 1e-12, "{mu} → {m}")
            }
            TableInversion::NotIdentifiable => panic!("μ {mu} not identifiable at {a} rad"),
        }
    }
}

/// μ by the secant between the two bracketing curves (the inversion before PCHIP), for
/// comparison.
fn secant_inversion(t: &RackTable, force: f64, angle: f64, speed: f64) -> f64 {
    let mut f = [0.0; MAX_CURVES];
    t.curves_at(angle, speed, &mut f).unwrap();
    let mu = t.mu_values();
    let n = mu.len();
    let j = f[..n].partition_point(|&v| v <= force).clamp(1, n - 1) - 1;
    mu[j] + (force - f[j]) * (mu[j + 1] - mu[j]) / (f[j + 1] - f[j])
}

#[test]
fn inversion_between_curves_beats_the_secant_on_a_nonlinear_table() {
    // True μ between the grid curves, at speeds between grid speeds and angles between grid
    // angles, on the synthetic table whose F(μ) = 10⁴μ·tanh(Kδ/10⁴μ) is concave in μ (it
    // saturates). Measured: the monotone cubic (PCHIP) errs by at most 0.0065 in μ over
    // 5.7°–17°, the secant by 0.021 (the paper's discrete bins by up to 0.1). Bound 0.01:
    // the cubic's error is O(h³ F‴/F′) per bracket, and 0.01 is under half the secant's
    // error, which a return to linear inversion fails. Near the identifiability edge the
    // high-μ curves are closer than the resolution and inversion rightly declines.
    let t = core_table();
    let (mut worst, mut worst_secant): (f64, f64) = (0.0, 0.0);
    for &mu in &[0.25, 0.3, 0.32, 0.5, 0.7, 0.9, 0.95] {
        for &v in &[3.0, 13.9, 22.5, 31.0] {
            for &a in &[0.1, 0.1503, 0.2, 0.297] {
                let f = CurveFamily::CORE.force(mu, v, a);
                match t.invert(f, a, v, RES) {
                    TableInversion::Identified { mu: m, dmu_dforce } => {
                        assert!(dmu_dforce > 0.0);
                        worst = worst.max((m - mu).abs());
                        worst_secant = worst_secant.max((secant_inversion(&t, f, a, v) - mu).abs());
                    }
                    TableInversion::NotIdentifiable => {
                        panic!("μ {mu}, v {v}, δ {a} not identifiable")
                    }
                }
            }
        }
    }
    println!("worst inversion error between grid curves: {worst:.4} (secant {worst_secant:.4})");
    assert!(worst < 0.01, "{worst}");
    assert!(
        worst < 0.5 * worst_secant,
        "cubic {worst} vs secant {worst_secant}"
    );
}

#[test]
fn sensitivity_is_the_local_derivative_and_mu_is_continuous() {
    // dμ/dF must be the slope of the inversion itself (it scales muStd): a central
    // difference over ±0.01 N agrees to 1e-5 relative (the cubic's curvature over 0.02 N
    // changes the slope by far less). Across a grid curve μ moves continuously: ±1 mN of
    // force moves μ by at most 1e-5 (dμ/dF < 1e-3 /N here).
    let t = core_table();
    let (v, a) = (13.9, 0.1503);
    let inv = |f: f64| match t.invert(f, a, v, RES) {
        TableInversion::Identified { mu, dmu_dforce } => (mu, dmu_dforce),
        TableInversion::NotIdentifiable => panic!("F {f} not identifiable"),
    };
    for &mu in &[0.21, 0.3, 0.45, 0.6, 0.77, 0.99] {
        let f = CurveFamily::CORE.force(mu, v, a);
        let (_, d) = inv(f);
        let numeric = (inv(f + 0.01).0 - inv(f - 0.01).0) / 0.02;
        assert!(
            (numeric - d).abs() < 1e-5 * d,
            "μ {mu}: dμ/dF {d} vs numeric {numeric}"
        );
    }
    let mut f = [0.0; MAX_CURVES];
    t.curves_at(a, v, &mut f).unwrap();
    for &node in &f[1..t.mu_values().len() - 1] {
        let (below, above) = (inv(node - 1e-3).0, inv(node + 1e-3).0);
        assert!(
            (above - below).abs() < 1e-5 && above > below,
            "jump at node {node}: {below} → {above}"
        );
    }
}

#[test]
fn small_angles_and_out_of_range_are_not_identifiable() {
    // At 1° the synthetic curves differ by less than 40 N (they coincide as tanh is linear);
    // beyond the table's angle (0.3 rad) or speed (120 km/h) range nothing is claimed.
    let t = core_table();
    let a = 1.0_f64.to_radians();
    assert_eq!(
        t.invert(CurveFamily::CORE.force(0.5, 20.0, a), a, 20.0, RES),
        TableInversion::NotIdentifiable
    );
    assert_eq!(
        t.invert(1000.0, 0.35, 20.0, RES),
        TableInversion::NotIdentifiable
    );
    assert_eq!(
        t.invert(1000.0, 0.1, 40.0, RES),
        TableInversion::NotIdentifiable
    );
    assert_eq!(
        t.invert(f64::NAN, 0.1, 20.0, RES),
        TableInversion::NotIdentifiable
    );
    // A coarser resolution widens the unidentifiable band.
    let a = 0.05;
    let f = CurveFamily::CORE.force(0.5, 20.0, a);
    assert!(matches!(
        t.invert(f, a, 20.0, RES),
        TableInversion::Identified { .. }
    ));
    assert_eq!(t.invert(f, a, 20.0, 1.0e4), TableInversion::NotIdentifiable);
}

#[test]
fn splitting_a_bracket_in_two_keeps_its_mu_identifiable() {
    // The same synthetic curves on μ 0.2, 0.4, …, 1.0 and on 0.2, 0.3, …, 1.0. Where the 0.8
    // and 1.0 curves lie 40–80 N apart, 0.8 to 0.9 and 0.9 to 1.0 lie 20–40 N apart: the
    // resolution is a force per 0.2 of μ, so μ 0.85 stays identifiable on the finer grid.
    // Compared as a raw gap, the finer bracket was refused.
    let angles: Vec<f64> = (0..=150).map(|i| i as f64 * 0.002).collect();
    let speeds = test_kit::rack::table_speeds();
    let fine_mu: Vec<f64> = (2..=10).map(|i| i as f64 / 10.0).collect();
    let fine =
        RackTable::from_json_str(&CurveFamily::CORE.table_json(&fine_mu, &speeds, &angles, "fine"))
            .unwrap();
    let coarse = core_table();
    let v = speeds[10];
    let gap = |t: &RackTable, lo: usize, a: f64| {
        let mut f = [0.0; MAX_CURVES];
        t.curves_at(a, v, &mut f).unwrap();
        f[lo + 1] - f[lo]
    };
    let a = angles
        .iter()
        .copied()
        .find(|&a| (RES..2.0 * RES).contains(&gap(&coarse, 3, a)))
        .expect("an angle where the 0.8 and 1.0 curves are 40-80 N apart");
    assert!(
        gap(&fine, 6, a) < RES,
        "the finer bracket is closer than the resolution"
    );
    let force = CurveFamily::CORE.force(0.85, v, a);
    for t in [&coarse, &fine] {
        match t.invert(force, a, v, RES) {
            TableInversion::Identified { mu, .. } => assert!((mu - 0.85).abs() < 0.01, "{mu}"),
            TableInversion::NotIdentifiable => panic!("μ 0.85 not identifiable at {a} rad"),
        }
    }
}

/// Applies `edit` to the valid synthetic table's JSON and expects rejection naming `reason`.
fn rejects(edit: impl Fn(&mut serde_json::Value), reason: &str) {
    let mut v: serde_json::Value = serde_json::from_str(&core_table_json()).unwrap();
    edit(&mut v);
    let err = RackTable::from_json_str(&v.to_string()).expect_err(reason);
    assert!(err.contains(reason), "expected {reason:?} in {err:?}");
}

#[test]
fn malformed_tables_are_rejected_with_the_specific_reason() {
    use serde_json::json;
    rejects(
        |v| v["format"] = json!("something-else"),
        "format is \"something-else\"",
    );
    rejects(|v| v["version"] = json!(4), "version 4 is not supported");
    rejects(
        |v| v["version"] = json!(1),
        "version 1 is not supported (expected 2 or 3)",
    );
    rejects(
        |v| v["mu"] = json!([0.5]),
        "mu has 1 values, expected 2..=16",
    );
    rejects(
        |v| v["mu"] = json!([0.2, 0.6, 0.4, 0.8, 1.0]),
        "mu must be strictly increasing, but mu[2] = 0.4",
    );
    rejects(
        |v| v["mu"] = json!([-0.2, 0.4, 0.6, 0.8, 1.0]),
        "mu[0] = -0.2 outside (0, 2]",
    );
    rejects(
        |v| v["speeds"][3] = v["speeds"][2].clone(),
        "speeds must be strictly increasing, but speeds[3]",
    );
    rejects(
        |v| v["speeds"][0] = json!(-1.0),
        "speeds[0] = -1 is negative",
    );
    rejects(
        |v| v["angles"][7] = json!(0.0),
        "angles must be strictly increasing, but angles[7] = 0",
    );
    rejects(
        |v| v["angles"] = json!([0.0]),
        "angles has 1 values, expected 2..=4096",
    );
    rejects(
        |v| {
            v["force"]
                .as_array_mut()
                .unwrap()
                .pop()
                .map(|_| ())
                .unwrap()
        },
        "force has 24 speed blocks, expected 25",
    );
    rejects(
        |v| v["force"][4].as_array_mut().unwrap().truncate(3),
        "force[4] has 3 curves, expected 5",
    );
    rejects(
        |v| v["force"][2][1].as_array_mut().unwrap().truncate(9),
        "force[2][1] has 9 values, expected 151",
    );
    // JSON cannot spell NaN or Infinity: null means "no data", refused inside maxAngle, and an
    // overflowing 1e400 is refused by the parser ("number out of range") before it could
    // become +∞.
    rejects(
        |v| v["force"][3][2][5] = json!(null),
        "force[3][2][5] is null inside maxAngle",
    );
    rejects(|v| v["extra"] = json!(1), "unknown field `extra`");
    rejects(
        |v| {
            v.as_object_mut()
                .unwrap()
                .remove("angles")
                .map(|_| ())
                .unwrap()
        },
        "missing field `angles`",
    );
    let inf = core_table_json().replacen("\"force\":[[[0.0", "\"force\":[[[1e400", 1);
    let err = RackTable::from_json_str(&inf).unwrap_err();
    assert!(err.contains("number out of range"), "{err}");
}

#[test]
fn every_shipped_table_loads() {
    // A shipped table the loader refuses fails the FMU's initialization on that car.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with("rack_table") && name.ends_with(".json") {
            let json = std::fs::read_to_string(&path).unwrap();
            let t = RackTable::from_json_str(&json).unwrap_or_else(|e| panic!("{name}: {e}"));
            // Each carries its vehicle: the default vehicle's parameters fit every table of
            // the default plant and differ from the brush plants' (mass, geometry, ratio).
            assert!(t.has_vehicle_record(), "{name} has no vehicle record");
            let differs: Vec<_> = t
                .vehicle_differences(&Params::default())
                .map(|d| d.name)
                .collect();
            let default_plant = matches!(
                name.as_str(),
                "rack_table.json" | "rack_table_force.json" | "rack_table_force_tir.json"
            );
            if !default_plant {
                assert!(differs.contains(&"vehicleMass") && differs.contains(&"rackToWheelRatio"));
            } else {
                assert!(differs.is_empty(), "{name}: {differs:?}");
            }
            n += 1;
        }
    }
    // The default plant's three, the brush plant's (plant2) and the brush SUV's.
    assert!(n >= 5, "found {n} shipped tables");
}

/// The default vehicle's record, as the calibration writes it for the default plant.
const DEFAULT_RECORD: [(&str, f64); 3] = [
    ("vehicleMass", 1765.0),
    ("rackToWheelRatio", 8.0),
    ("motorDamping", 0.00022),
];

#[test]
fn a_vehicle_record_is_read_and_compared_with_the_parameters() {
    let json = with_vehicle_record(&core_table_json(), &DEFAULT_RECORD);
    let t = RackTable::from_json_str(&json).unwrap();
    assert!(t.has_vehicle_record());
    let p = Params::default();
    assert_eq!(t.vehicle_differences(&p).count(), 0);
    // Within the tolerance (the JSON reader's last bit and more) the record holds.
    let close = Params {
        vehicle_mass: 1765.0 * (1.0 + 0.5 * RECORD_TOLERANCE),
        ..p
    };
    assert_eq!(t.vehicle_differences(&close).count(), 0);
    // Another vehicle: each differing parameter with both values.
    let other = Params {
        vehicle_mass: 1500.0,
        motor_damping: 0.0,
        ..p
    };
    let d: Vec<_> = t.vehicle_differences(&other).collect();
    assert_eq!(
        d,
        vec![
            VehicleDifference {
                name: "motorDamping",
                table: 0.00022,
                instance: 0.0
            },
            VehicleDifference {
                name: "vehicleMass",
                table: 1765.0,
                instance: 1500.0
            },
        ]
    );
    // The record survives the round trip; a table without one compares nothing.
    let back = RackTable::from_json_str(&t.to_json_string()).unwrap();
    assert_eq!(back.vehicle_differences(&other).count(), 2);
    assert!(!core_table().has_vehicle_record());
    assert_eq!(core_table().vehicle_differences(&other).count(), 0);
}

#[test]
fn a_malformed_vehicle_record_is_refused() {
    use serde_json::json;
    let recorded = |edit: &dyn Fn(&mut serde_json::Value)| {
        let mut v: serde_json::Value =
            serde_json::from_str(&with_vehicle_record(&core_table_json(), &DEFAULT_RECORD))
                .unwrap();
        edit(&mut v);
        RackTable::from_json_str(&v.to_string()).unwrap_err()
    };
    let e = recorded(&|v| v["vehicle"]["wheelbase"] = json!(2.6));
    assert!(
        e.contains("vehicle.wheelbase is not a parameter of this FMU"),
        "{e}"
    );
    let e = recorded(&|v| v["version"] = json!(2));
    assert!(e.contains("a vehicle record needs version 3"), "{e}");
    let e = recorded(&|v| v["vehicle"] = json!({}));
    assert!(e.contains("vehicle names no parameter"), "{e}");
    let e = recorded(&|v| v["vehicle"]["vehicleMass"] = json!("1765"));
    assert!(e.contains("invalid JSON"), "{e}");
}
