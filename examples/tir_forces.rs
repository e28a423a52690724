//! Writes the normalized Magic Formula forces F0 of a `.tir` file on a grid of loads, slip
//! ratios and slip angles as CSV: the reference table the Python plant's independent reader
//! is checked against (tests/python/test_tir_cross_check.py, tests/core_magic_formula.rs).
//!
//! `cargo run --example tir_forces -- resources/paper_car.tir > tests/fixtures/tir/paper_car_f0.csv`

use RoadAdhesionEstimator::estimator::tire::magic_formula::MagicFormula;

/// Loads [N]: empty, light, near both static axle loads, heavy, beyond twice nominal.
const LOADS: [f64; 7] = [0.0, 1000.0, 2500.0, 4000.0, 4662.0, 6500.0, 9000.0];
/// Estimator slip ratios λ: braking, free rolling, noise-sized, Table 2's linear range, driving.
const SLIP_RATIOS: [f64; 11] = [
    -0.3, -0.05, -1.0e-3, -1.0e-5, 0.0, 1.0e-5, 2.0e-4, 1.0e-3, 0.01, 0.05, 0.3,
];
/// Slip angles [deg]: both signs, the paper's small and large steering levels' range.
const SLIP_ANGLES_DEG: [f64; 9] = [-15.0, -3.0, -0.5, 0.0, 0.1, 1.0, 2.22, 5.0, 15.0];

fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "resources/paper_car.tir".into());
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mf = MagicFormula::from_tir_text(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    println!("fz,lambda,alpha,fx0,fy0");
    for fz in LOADS {
        for lambda in SLIP_RATIOS {
            for deg in SLIP_ANGLES_DEG {
                let alpha = deg.to_radians();
                let f = mf.normalized(fz, lambda, alpha);
                println!("{fz:e},{lambda:e},{alpha:e},{:e},{:e}", f.fx, f.fy);
            }
        }
    }
}
