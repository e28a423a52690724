//! The shipped force-plant table (resources/rack_table_force.json) inverted at forces the
//! plant really produces between its curves: extra calibration sweeps at intermediate μ
//! (`roadsim.calibration.calibrate_curve` on `roadsim.plants.default:make(mode="force")`, the shipped
//! procedure with the held-state fixes, exact sensors), read at grid angles at 50 km/h (the
//! paper's speed).

use RoadAdhesionEstimator::estimator::rack::inversion::TableInversion;
use RoadAdhesionEstimator::estimator::rack::table::MAX_CURVES;
use RoadAdhesionEstimator::estimator::RackTable;

const SPEED: f64 = 13.888889;
const ANGLES_DEG: [f64; 9] = [3.20, 3.90, 5.00, 6.00, 8.00, 10.00, 11.10, 13.00, 15.00];
/// ESO rack force [N] of the extra sweeps at the angles above, per true μ.
const TRUTH: [(f64, [f64; 9]); 6] = [
    (
        0.3,
        [
            536.1, 487.2, 450.2, 443.5, 414.5, 399.8, 396.0, 391.9, 391.3,
        ],
    ),
    (
        0.32,
        [
            582.0, 530.3, 484.3, 472.9, 439.9, 424.0, 418.7, 412.0, 410.4,
        ],
    ),
    (
        0.5,
        [
            1017.3, 981.3, 865.2, 791.7, 711.0, 657.8, 635.4, 608.7, 591.2,
        ],
    ),
    (
        0.7,
        [
            1309.9, 1415.6, 1420.0, 1301.7, 1095.7, 976.3, 927.8, 863.0, 819.4,
        ],
    ),
    (
        0.85,
        [
            1435.8, 1609.6, 1760.0, 1743.9, 1473.8, 1274.8, 1195.6, 1090.0, 1009.8,
        ],
    ),
    (
        0.9,
        [
            1467.2, 1659.5, 1847.6, 1876.9, 1621.0, 1388.9, 1296.9, 1174.2, 1080.8,
        ],
    ),
];

#[test]
fn plant_forces_between_the_curves_invert_to_their_mu() {
    // Measured on curves 0.1 apart: RMS error 0.0007, worst 0.0023 (μ 0.85 at 3.2°); with
    // curves 0.2 apart RMS 0.0029, worst 0.0088, and the secant between the bracketing curves
    // gave RMS 0.0071, worst 0.0215. Bounds: RMS 0.001 and worst 0.003, about a third above
    // the measured. Per point also within 2σ of the table term in muStd
    // (2·|dμ/dF|·rackTableForceError, 15 N).
    let json = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/resources/rack_table_force.json"
    ))
    .unwrap();
    let t = RackTable::from_json_str(&json).unwrap();
    let table_error = RoadAdhesionEstimator::estimator::Params::default().rack_table_force_error;
    let (mut sum_sq, mut worst, mut n) = (0.0_f64, 0.0_f64, 0);
    // μ 0.3, 0.5, 0.7 and 0.9 are curves of the table (0.1 apart); what lies between is 0.32
    // and 0.85.
    let between = TRUTH
        .iter()
        .filter(|(mu, _)| t.mu_values().iter().all(|m| (m - mu).abs() > 1e-9));
    for &(mu, forces) in between {
        // The two curves around μ; where either has no data at this angle (its calibration
        // sweep stopped below it, or the angle is past the last grid point with data) the
        // inversion must decline rather than bridge the gap.
        let j = t.mu_values().partition_point(|&m| m <= mu);
        for (deg, f) in ANGLES_DEG.iter().zip(forces) {
            let a = deg.to_radians();
            let mut curves = [0.0; MAX_CURVES];
            t.curves_at(a, SPEED, &mut curves).unwrap();
            let covered = curves[j - 1].is_finite() && curves[j].is_finite();
            let inverted = t.invert(f, a, SPEED, 40.0);
            if !covered {
                assert_eq!(
                    inverted,
                    TableInversion::NotIdentifiable,
                    "μ {mu} at {deg}°"
                );
                println!(
                    "μ {mu} at {deg:5.2}°: no calibrated curve below or above, not identifiable"
                );
                continue;
            }
            let TableInversion::Identified { mu: m, dmu_dforce } = inverted else {
                panic!("μ {mu} at {deg}° not identifiable");
            };
            let e = m - mu;
            println!(
                "μ {mu} at {deg:5.2}°: {m:.4} ({e:+.4}), resolution in μ {:.4}",
                dmu_dforce * 40.0
            );
            assert!(
                e.abs() < 2.0 * dmu_dforce * table_error,
                "μ {mu} at {deg}°: error {e} vs 2σ {}",
                2.0 * dmu_dforce * table_error
            );
            sum_sq += e * e;
            worst = worst.max(e.abs());
            n += 1;
        }
    }
    let rms = (sum_sq / n as f64).sqrt();
    println!("RMS {rms:.4}, worst {worst:.4} over {n} points");
    assert!(n >= 14, "only {n} of 18 points covered by the table");
    assert!(rms < 0.001 && worst < 0.003, "RMS {rms}, worst {worst}");
}
