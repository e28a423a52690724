//! The shipped force-plant table (resources/rack_table_force.json) inverted at forces the
//! plant really produces between its curves: extra calibration sweeps at intermediate μ
//! (`roadsim.calibrate.sweep(fmu, 13.888889, mu, "force", bootstrap)`, the shipped
//! procedure, exact sensors), read at grid angles at 50 km/h (the paper's speed).

use RoadAdhesionEstimator::estimator::rack_table::RackMu;
use RoadAdhesionEstimator::estimator::RackTable;

const SPEED: f64 = 13.888889;
const ANGLES_DEG: [f64; 9] = [3.20, 3.90, 5.00, 6.00, 8.00, 10.00, 11.10, 13.00, 15.00];
/// ESO rack force [N] of the extra sweeps at the angles above, per true μ.
const TRUTH: [(f64, [f64; 9]); 6] = [
    (0.3, [553.7, 528.3, 466.6, 430.0, 399.5, 400.8, 395.5, 383.9, 389.8]),
    (0.32, [595.8, 569.9, 503.3, 461.8, 426.6, 424.7, 417.0, 404.4, 408.6]),
    (0.5, [990.3, 976.8, 898.5, 808.0, 696.3, 657.2, 632.4, 601.1, 586.3]),
    (0.7, [1337.6, 1418.1, 1415.1, 1322.4, 1093.9, 972.3, 925.1, 854.6, 810.9]),
    (0.85, [1465.2, 1624.5, 1759.3, 1740.6, 1491.8, 1268.7, 1192.7, 1081.5, 1005.3]),
    (0.9, [1497.6, 1673.0, 1852.2, 1870.8, 1641.4, 1384.2, 1293.9, 1166.3, 1076.5]),
];

#[test]
fn plant_forces_between_the_curves_invert_to_their_mu() {
    // Measured: RMS error 0.0027, worst 0.0091 (μ 0.9 at 3.9°); the secant between the
    // bracketing curves gave RMS 0.0071, worst 0.0215 (μ 0.7 at 3.2°), and −0.0056 at μ 0.32,
    // 3.9° (S2). Bounds: RMS 0.004 and worst 0.012, about a third above the measured; the
    // secant fails both. Per point also within 1/2 of what the default 40 N resolution claims
    // (|dμ/dF|·40 N), so the resolution term in muStd covers this error.
    let json = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/resources/rack_table_force.json")).unwrap();
    let t = RackTable::from_json_str(&json).unwrap();
    let (mut sum_sq, mut worst, mut n) = (0.0_f64, 0.0_f64, 0);
    for (mu, forces) in TRUTH {
        for (deg, f) in ANGLES_DEG.iter().zip(forces) {
            let a = deg.to_radians();
            let RackMu::Identified { mu: m, dmu_dforce } = t.invert(f, a, SPEED, 40.0) else {
                panic!("μ {mu} at {deg}° not identifiable");
            };
            let e = m - mu;
            println!("μ {mu} at {deg:5.2}°: {m:.4} ({e:+.4}), resolution in μ {:.4}", dmu_dforce * 40.0);
            assert!(e.abs() < 0.5 * dmu_dforce * 40.0, "μ {mu} at {deg}°: error {e} vs claimed {}", dmu_dforce * 40.0);
            sum_sq += e * e;
            worst = worst.max(e.abs());
            n += 1;
        }
    }
    let rms = (sum_sq / n as f64).sqrt();
    println!("RMS {rms:.4}, worst {worst:.4} over {n} points");
    assert!(rms < 0.004 && worst < 0.012, "RMS {rms}, worst {worst}");
}
