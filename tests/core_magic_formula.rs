//! The committed Magic Formula reference tables (tests/fixtures/tir/*_f0.csv, written by
//! `examples/tir_forces`) still match the Rust model, so the Python plant's cross-check
//! against them (tests/python/test_tir_cross_check.py) checks the current code; and the
//! shipped `.tir` keeps Table 2's cornering and slip stiffness at its nominal load.

use std::path::Path;

use RoadAdhesionEstimator::estimator::tire::magic_formula::MagicFormula;
use RoadAdhesionEstimator::estimator::Params;

fn model(path: &Path) -> MagicFormula {
    MagicFormula::from_tir_text(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Rows (fz, λ, α, F_x0, F_y0) of a reference table.
fn rows(path: &Path) -> Vec<[f64; 5]> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3], v[4]]
        })
        .collect()
}

#[test]
fn reference_tables_match_the_model() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (tir, table) in [
        (
            "resources/paper_car.tir",
            "tests/fixtures/tir/paper_car_f0.csv",
        ),
        (
            "tests/fixtures/tir/load_dependent.tir",
            "tests/fixtures/tir/load_dependent_f0.csv",
        ),
    ] {
        let mf = model(&root.join(tir));
        let rows = rows(&root.join(table));
        assert!(rows.len() >= 500, "{table}: {} rows", rows.len());
        for [fz, lambda, alpha, fx, fy] in rows {
            let f = mf.normalized(fz, lambda, alpha);
            // The table holds each f64 exactly ({:e} round-trips); another libm may move
            // the last bits of atan/sin, never 1e-9 of the load.
            let tol = 1e-9 * fz.max(1.0);
            assert!(
                (f.fx - fx).abs() <= tol && (f.fy - fy).abs() <= tol,
                "{table} at fz {fz}, lambda {lambda}, alpha {alpha}: {f:?} vs ({fx}, {fy})"
            );
        }
    }
}

#[test]
fn shipped_tir_has_table_2_stiffnesses_at_nominal_load() {
    let p = Params::default();
    let mf = model(&Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/paper_car.tir"));
    let fz0 = mf.nominal_load();
    // FNOMIN is m g / 4 to the newton.
    assert!(
        (fz0 - p.vehicle_mass * p.gravity / 4.0).abs() < 1.0,
        "{fz0}"
    );
    // Cornering stiffness at FNOMIN within 0.01 % of Table 2's (PKY1 is given to 6 digits).
    let k_y = mf.cornering_stiffness(fz0);
    assert!(
        (k_y / p.cornering_stiffness - 1.0).abs() < 1e-4,
        "{k_y} vs {}",
        p.cornering_stiffness
    );
    // Slip stiffness: the slope of F_x0 at λ = 0 equals Table 2's C_x to 0.01 %.
    let h = 1e-9;
    let k_x = (mf.normalized(fz0, h, 0.0).fx - mf.normalized(fz0, -h, 0.0).fx) / (2.0 * h);
    assert!(
        (k_x / p.longitudinal_stiffness - 1.0).abs() < 1e-4,
        "{k_x} vs {}",
        p.longitudinal_stiffness
    );
}
