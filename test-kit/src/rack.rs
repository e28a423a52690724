//! Synthetic rack-force curves and the tables built from them: no test, bench or example
//! depends on the Python plant or on a calibrated table.

use RoadAdhesionEstimator::estimator::RackTable;

/// A family of synthetic rack-force curves,
/// F(μ, v, δ) = A (1 + v/v_A) μ · tanh(K (1 + v/v_K) |δ| / μ) [N]: linear in |δ| and the
/// same for every μ at small angles, saturating at A (1 + v/v_A) μ, so the curves coincide
/// at small angles and separate as the tire saturates, like the paper's Fig. 4.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveFamily {
    /// A [N].
    pub amplitude: f64,
    /// v_A [m/s] (∞: no speed dependence).
    pub amplitude_speed: f64,
    /// K [1/rad].
    pub slope: f64,
    /// v_K [m/s] (∞: no speed dependence).
    pub slope_speed: f64,
}

impl CurveFamily {
    /// The core tests' family: 10⁴ μ tanh(4 (1 + v/40) |δ| / μ); separates from about 2°.
    pub const CORE: Self = Self {
        amplitude: 10_000.0,
        amplitude_speed: f64::INFINITY,
        slope: 4.0,
        slope_speed: 40.0,
    };

    /// The FMI fixture's family, (1 + v/30) · 3000 · μ · tanh(40 |δ| / μ): the curves of
    /// `tests/fixtures/fmi/rack_table.json` (its README gives the generator).
    pub const FIXTURE: Self = Self {
        amplitude: 3000.0,
        amplitude_speed: 30.0,
        slope: 40.0,
        slope_speed: f64::INFINITY,
    };

    /// Rack force [N] on curve `mu` at speed `v` [m/s] and wheel angle `delta` [rad] (its
    /// magnitude: the tables store F at +|δ|).
    pub fn force(&self, mu: f64, v: f64, delta: f64) -> f64 {
        let saturation = self.amplitude * (1.0 + v / self.amplitude_speed) * mu;
        let slope = self.slope * (1.0 + v / self.slope_speed);
        saturation * (slope * delta.abs() / mu).tanh()
    }

    /// A table of this family in the documented JSON format (`resources/README.md`).
    pub fn table_json(&self, mu: &[f64], speeds: &[f64], angles: &[f64], what: &str) -> String {
        let force: Vec<Vec<Vec<f64>>> = speeds
            .iter()
            .map(|&v| {
                mu.iter()
                    .map(|&m| angles.iter().map(|&a| self.force(m, v, a)).collect())
                    .collect()
            })
            .collect();
        // Format version 2: every curve holds data over the whole angle grid.
        let max_angle = vec![vec![angles.last().copied(); mu.len()]; speeds.len()];
        serde_json::json!({
            "format": "road-adhesion-rack-table",
            "version": 2,
            "description": what,
            "mu": mu,
            "speeds": speeds,
            "angles": angles,
            "maxAngle": max_angle,
            "force": force,
        })
        .to_string()
    }
}

/// The μ curves of every synthetic table.
pub const TABLE_MU: [f64; 5] = [0.2, 0.4, 0.6, 0.8, 1.0];

/// 0–120 km/h every 5 km/h [m/s], the shipped table's speeds.
pub fn table_speeds() -> Vec<f64> {
    (0..=24).map(|i| i as f64 * 5.0 / 3.6).collect()
}

/// JSON of the core tests' table: [`CurveFamily::CORE`] on μ 0.2…1.0, 0–120 km/h,
/// |δ| 0–0.3 rad every 2 mrad.
pub fn core_table_json() -> String {
    let angles: Vec<f64> = (0..=150).map(|i| i as f64 * 0.002).collect();
    CurveFamily::CORE.table_json(&TABLE_MU, &table_speeds(), &angles, "synthetic test table")
}

pub fn core_table() -> RackTable {
    RackTable::from_json_str(&core_table_json()).expect("synthetic table is valid")
}

/// The benches' table: [`CurveFamily::FIXTURE`] on 5 μ curves (the shipped tables have 9),
/// the shipped speeds (0–120 km/h every 5 km/h) and |δ| 0–0.2 rad every 1 mrad.
pub fn bench_table() -> RackTable {
    let angles: Vec<f64> = (0..=200).map(|i| i as f64 * 1.0e-3).collect();
    let json = CurveFamily::FIXTURE.table_json(
        &TABLE_MU,
        &table_speeds(),
        &angles,
        "SYNTHETIC bench table (test-kit), not a calibration",
    );
    RackTable::from_json_str(&json).expect("synthetic table is valid")
}

/// `json` (a version-2 table) as version 3 with the vehicle record `record` (FMI parameter
/// name, value): the format `python -m roadsim.calibrate` writes.
pub fn with_vehicle_record(json: &str, record: &[(&str, f64)]) -> String {
    let mut v: serde_json::Value = serde_json::from_str(json).expect("a table is JSON");
    v["version"] = serde_json::json!(3);
    v["vehicle"] = record
        .iter()
        .map(|(name, value)| (name.to_string(), serde_json::json!(value)))
        .collect::<serde_json::Map<_, _>>()
        .into();
    v.to_string()
}
