//! Rack-force tables F_μ(δ; v) and their inversion to μ (paper Section 3.3.2). JSON format
//! and validation rules: `resources/README.md`.
//!
//! Deviations from the paper, both improvements it leaves open:
//! - speed: linear interpolation between the two bracketing speeds, not the nearest speed's
//!   table (docs/method.md#table-speed-interpolation);
//! - μ: continuous, not the bracket's discrete value (docs/method.md#table-continuous-mu).
//!   F(μ) at the query (δ, v) is the monotone piecewise cubic (PCHIP, Fritsch–Carlson)
//!   through the curves, inverted exactly; dμ/dF is its local slope. Beyond the outermost
//!   curves μ is extrapolated along the outermost bracket's secant; the caller clamps it to
//!   [muMin, muMax].
//!
//! Where the bracketing curves are closer than the force resolution (below ~2.2° they
//! coincide), or outside the table's angle or speed range, μ is reported not identifiable.
//!
//! Format version 2: each curve holds data up to its `maxAngle` (the last angle of a sweep
//! that passed the calibration's self-checks) and null beyond. A curve without data at the
//! query drops out of the inversion; μ is identified only inside a run of neighbouring
//! curves that have data, or beyond the table's outermost curve, never across a gap.
//! Version 3 adds the optional `vehicle` record: the estimator parameters the table was
//! calibrated with (docs/method.md#table-vehicle-record); version 2 files stay readable.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::inversion::{invert_run, TableInversion};
use crate::estimator::params::{Params, PARAMS};

/// Widest μ step between neighbouring curves the calibration's interpolation is measured
/// for: at 0.2, F(μ) between the curves erred by up to 138 N where the trail recovers, and
/// the rack μ there was confidently wrong (docs/method.md#table-curves).
pub const MAX_MU_STEP: f64 = 0.1 + 1e-9;

/// Most μ curves a table may hold (fixed so that inversion needs no heap).
pub const MAX_CURVES: usize = 16;
const MAX_SPEEDS: usize = 64;
const MAX_ANGLES: usize = 4096;
const FORMAT: &str = "road-adhesion-rack-table";
/// The version written (the first with the `vehicle` record); every version from
/// [`OLDEST_VERSION`] to it is read.
const VERSION: u32 = 3;
const OLDEST_VERSION: u32 = 2;
/// Relative difference at which a recorded parameter is another vehicle's
/// (docs/method.md#table-vehicle-record): the record is the parameters themselves, written in
/// shortest round-trip form, so only the JSON reader's last-bit rounding separates equal values.
pub const RECORD_TOLERANCE: f64 = 1.0e-9;
/// Slack on `maxAngle` against the grid angles [rad]: the writer rounds grid angles to 1e-8
/// but stores `maxAngle` exact, so a grid angle within this of `maxAngle` may hold a value or
/// null.
const ANGLE_SLACK: f64 = 1.0e-8;

/// The two fields read before the rest, so an old file gets its own reason.
#[derive(Deserialize)]
struct Header {
    format: Option<String>,
    version: Option<u32>,
}

/// The file as written on disk.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TableFile {
    format: String,
    version: u32,
    #[serde(default)]
    description: String,
    /// The calibrated vehicle.
    #[serde(default)]
    plant: String,
    /// FMI parameter name → the value the table was calibrated with (version 3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    vehicle: Option<BTreeMap<String, f64>>,
    mu: Vec<f64>,
    speeds: Vec<f64>,
    angles: Vec<f64>,
    /// max_angle[speed][mu]: the curve holds data for |δ| ≤ this; None: no data at all.
    #[serde(rename = "maxAngle")]
    max_angle: Vec<Vec<Option<f64>>>,
    /// force[speed][mu][angle], None exactly beyond the curve's max angle.
    force: Vec<Vec<Vec<Option<f64>>>>,
}

/// Calibrated, validated rack-force curves.
#[derive(Clone, Debug, PartialEq)]
pub struct RackTable {
    file: TableFile,
    /// last[speed · n_mu + mu]: one past the last angle index with data (0: none).
    last: Vec<usize>,
    /// The file's forces in one array, force[(speed · n_mu + mu) · n_angles + angle], NaN
    /// where the file has none: `curves_at` reads every curve twice a sample, and the nested
    /// vectors of optional values cost it as much again.
    force: Vec<f64>,
    /// The vehicle record as (index into [`PARAMS`], value); empty without a record.
    vehicle: Vec<(usize, f64)>,
}

/// A parameter (FMI name) whose value the estimator is set to (`instance`) differs from the
/// one in the table's record (`table`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleDifference {
    pub name: &'static str,
    pub table: f64,
    pub instance: f64,
}

fn strictly_increasing(name: &str, v: &[f64]) -> Result<(), String> {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(format!("rack table: {name}[{i}] = {x} is not finite"));
        }
        if i > 0 && *x <= v[i - 1] {
            return Err(format!(
                "rack table: {name} must be strictly increasing, but {name}[{i}] = {x} <= {name}[{}] = {}",
                i - 1,
                v[i - 1]
            ));
        }
    }
    Ok(())
}

fn count_in(name: &str, n: usize, lo: usize, hi: usize) -> Result<(), String> {
    if n < lo || n > hi {
        return Err(format!(
            "rack table: {name} has {n} values, expected {lo}..={hi}"
        ));
    }
    Ok(())
}

/// Index i and weight t with x between v[i] and v[i+1] (x = v[i] + t (v[i+1] − v[i])),
/// or None outside [v[0], v[last]].
fn bracket(v: &[f64], x: f64) -> Option<(usize, f64)> {
    let last = *v.last()?;
    if !(x >= v[0] && x <= last) {
        return None;
    }
    if v.len() == 1 {
        return Some((0, 0.0));
    }
    let i = v.partition_point(|&a| a <= x).clamp(1, v.len() - 1) - 1;
    Some((i, (x - v[i]) / (v[i + 1] - v[i])))
}

impl RackTable {
    /// Parses and validates a table; the error names the field and index at fault.
    pub fn from_json_str(s: &str) -> Result<RackTable, String> {
        let invalid = |e: serde_json::Error| format!("rack table: invalid JSON: {e}");
        let header: Header = serde_json::from_str(s).map_err(invalid)?;
        if header.format.as_deref() == Some(FORMAT) && header.version == Some(1) {
            return Err(
                "rack table: version 1 is not supported (expected 2 or 3): it has no \
                        per-curve maxAngle and holds values flat past the calibration sweep; \
                        re-calibrate with `python -m roadsim.calibrate --plant ... --out ...` \
                        (docs/calibration.md)"
                    .into(),
            );
        }
        // A newer version is refused by its number, before its new fields could read as
        // unknown ones.
        if let Some(v) = header.version.filter(|v| *v > VERSION) {
            return Err(format!(
                "rack table: version {v} is not supported (this FMU reads versions \
                 {OLDEST_VERSION} to {VERSION}): the table was written by a newer calibration"
            ));
        }
        let file: TableFile = serde_json::from_str(s).map_err(invalid)?;
        Self::validate(&file)?;
        let vehicle = Self::vehicle_indices(&file)?;
        let curves = file.force.iter().flatten();
        let last = curves
            .clone()
            .map(|c| c.iter().take_while(|v| v.is_some()).count())
            .collect();
        let force = curves.flatten().map(|v| v.unwrap_or(f64::NAN)).collect();
        Ok(RackTable {
            file,
            last,
            force,
            vehicle,
        })
    }

    /// The record's parameters by index into [`PARAMS`]; a name that is no parameter of this
    /// FMU, or a record in a version-2 file, is refused.
    fn vehicle_indices(f: &TableFile) -> Result<Vec<(usize, f64)>, String> {
        let Some(record) = &f.vehicle else {
            return Ok(Vec::new());
        };
        if f.version < 3 {
            return Err(format!(
                "rack table: a vehicle record needs version 3, not {}",
                f.version
            ));
        }
        if record.is_empty() {
            return Err(
                "rack table: vehicle names no parameter (omit it for an unchecked table)".into(),
            );
        }
        record
            .iter()
            .map(|(name, &value)| {
                let i = PARAMS.iter().position(|p| p.name == name).ok_or_else(|| {
                    format!("rack table: vehicle.{name} is not a parameter of this FMU (the record holds FMI parameter names, resources/README.md)")
                })?;
                Ok((i, value))
            })
            .collect()
    }

    /// Writes the table back in the documented format.
    pub fn to_json_string(&self) -> String {
        serde_json::to_string(&self.file).expect("a validated table serializes")
    }

    fn validate(f: &TableFile) -> Result<(), String> {
        if f.format != FORMAT {
            return Err(format!(
                "rack table: format is {:?}, expected {FORMAT:?}",
                f.format
            ));
        }
        if !(OLDEST_VERSION..=VERSION).contains(&f.version) {
            return Err(format!(
                "rack table: version {} is not supported (expected {OLDEST_VERSION} to {VERSION})",
                f.version
            ));
        }
        count_in("mu", f.mu.len(), 2, MAX_CURVES)?;
        count_in("speeds", f.speeds.len(), 1, MAX_SPEEDS)?;
        count_in("angles", f.angles.len(), 2, MAX_ANGLES)?;
        strictly_increasing("mu", &f.mu)?;
        strictly_increasing("speeds", &f.speeds)?;
        strictly_increasing("angles", &f.angles)?;
        if let Some((i, m)) =
            f.mu.iter()
                .enumerate()
                .find(|(_, m)| !(**m > 0.0 && **m <= 2.0))
        {
            return Err(format!("rack table: mu[{i}] = {m} outside (0, 2]"));
        }
        if f.speeds[0] < 0.0 {
            return Err(format!(
                "rack table: speeds[0] = {} is negative",
                f.speeds[0]
            ));
        }
        if f.angles[0] < 0.0 {
            return Err(format!(
                "rack table: angles[0] = {} is negative (angles are |delta|)",
                f.angles[0]
            ));
        }
        if f.force.len() != f.speeds.len() {
            return Err(format!(
                "rack table: force has {} speed blocks, expected {} (one per speed)",
                f.force.len(),
                f.speeds.len()
            ));
        }
        if f.max_angle.len() != f.speeds.len() {
            return Err(format!(
                "rack table: maxAngle has {} speed rows, expected {} (one per speed)",
                f.max_angle.len(),
                f.speeds.len()
            ));
        }
        for (s, block) in f.force.iter().enumerate() {
            if block.len() != f.mu.len() {
                return Err(format!(
                    "rack table: force[{s}] has {} curves, expected {} (one per mu)",
                    block.len(),
                    f.mu.len()
                ));
            }
            if f.max_angle[s].len() != f.mu.len() {
                return Err(format!(
                    "rack table: maxAngle[{s}] has {} values, expected {} (one per mu)",
                    f.max_angle[s].len(),
                    f.mu.len()
                ));
            }
            for (m, curve) in block.iter().enumerate() {
                if curve.len() != f.angles.len() {
                    return Err(format!(
                        "rack table: force[{s}][{m}] has {} values, expected {} (one per angle)",
                        curve.len(),
                        f.angles.len()
                    ));
                }
                let top = f.max_angle[s][m];
                if let Some(t) = top {
                    if !(t.is_finite() && t >= 0.0) {
                        return Err(format!(
                            "rack table: maxAngle[{s}][{m}] = {t} is not a finite angle >= 0"
                        ));
                    }
                }
                for (a, (v, angle)) in curve.iter().zip(&f.angles).enumerate() {
                    let inside = top.is_some_and(|t| *angle <= t + ANGLE_SLACK);
                    let boundary = top.is_some_and(|t| (*angle - t).abs() <= ANGLE_SLACK);
                    match (v, inside) {
                        (Some(x), true) if !x.is_finite() => {
                            return Err(format!(
                                "rack table: force[{s}][{m}][{a}] = {x} is not finite"
                            ))
                        }
                        (None, true) if !boundary => {
                            return Err(format!(
                                "rack table: force[{s}][{m}][{a}] is null inside maxAngle {top:?}"
                            ))
                        }
                        (Some(x), false) => {
                            return Err(format!(
                            "rack table: force[{s}][{m}][{a}] = {x} lies beyond maxAngle {top:?} \
                                 (no value may be stored past a curve's valid angle)"
                        ))
                        }
                        _ => {}
                    }
                }
            }
        }
        Ok(())
    }

    /// The calibrated vehicle, as the table names it.
    pub fn plant(&self) -> &str {
        &self.file.plant
    }

    /// The table holds a vehicle record (else it is unchecked).
    pub fn has_vehicle_record(&self) -> bool {
        !self.vehicle.is_empty()
    }

    /// Every recorded parameter whose value in `p` differs from the record by more than
    /// [`RECORD_TOLERANCE`] relative: the table is another vehicle's
    /// (docs/method.md#table-vehicle-record). None without a record.
    pub fn vehicle_differences<'a>(
        &'a self,
        p: &'a Params,
    ) -> impl Iterator<Item = VehicleDifference> + 'a {
        self.vehicle.iter().filter_map(move |&(i, table)| {
            let spec = &PARAMS[i];
            let instance = (spec.get)(p);
            ((instance - table).abs() > RECORD_TOLERANCE * instance.abs().max(table.abs()))
                .then_some(VehicleDifference {
                    name: spec.name,
                    table,
                    instance,
                })
        })
    }

    /// The angle up to which curve `mu_index` at speed `speed_index` holds data.
    pub fn max_angle(&self, speed_index: usize, mu_index: usize) -> Option<f64> {
        self.file.max_angle[speed_index][mu_index]
    }

    pub fn mu_values(&self) -> &[f64] {
        &self.file.mu
    }

    /// The widest step between neighbouring μ curves.
    pub fn widest_mu_step(&self) -> f64 {
        self.file
            .mu
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(0.0, f64::max)
    }

    pub fn speeds(&self) -> &[f64] {
        &self.file.speeds
    }

    pub fn angles(&self) -> &[f64] {
        &self.file.angles
    }

    /// Every curve evaluated at (|δ|, v), interpolated linearly in angle and speed; None
    /// outside the table's range. Writes the first `mu_values().len()` entries of `out`; an
    /// entry is NaN where its curve has no data at a bracketing angle, or at the nearer
    /// bracketing speed (with data at the nearer speed only, that speed's value is used).
    pub fn curves_at(&self, angle: f64, speed: f64, out: &mut [f64; MAX_CURVES]) -> Option<()> {
        let (ia, ta) = bracket(&self.file.angles, angle)?;
        let (is, ts) = bracket(&self.file.speeds, speed)?;
        let needed = if ta == 0.0 { ia + 1 } else { ia + 2 };
        let (n_mu, n_angles) = (self.file.mu.len(), self.file.angles.len());
        let at = |s: usize, m: usize| {
            let curve = s * n_mu + m;
            if self.last[curve] < needed {
                return f64::NAN;
            }
            let i = curve * n_angles + ia;
            let lo = self.force[i];
            if ta == 0.0 {
                lo
            } else {
                lo + ta * (self.force[i + 1] - lo)
            }
        };
        for (m, o) in out.iter_mut().enumerate().take(self.file.mu.len()) {
            let lo = at(is, m);
            *o = if ts == 0.0 {
                lo
            } else {
                let hi = at(is + 1, m);
                match (lo.is_nan(), hi.is_nan()) {
                    (false, false) => lo + ts * (hi - lo),
                    // One speed has no data here: the nearest speed's curve if that is the one
                    // with data (the paper's own choice of table), else none.
                    (false, true) if ts <= 0.5 => lo,
                    (true, false) if ts >= 0.5 => hi,
                    _ => f64::NAN,
                }
            };
        }
        Some(())
    }

    /// Continuous μ for the observed rack force `force` [N] (sign already folded to the
    /// table's +|δ| convention) at |δ| = `angle`, speed `speed`. Not identifiable when the
    /// bracketing curves are closer than `resolution` [N] or out of order, or outside the
    /// table's angle/speed range.
    pub fn invert(&self, force: f64, angle: f64, speed: f64, resolution: f64) -> TableInversion {
        let mut f = [0.0; MAX_CURVES];
        if !force.is_finite() || self.curves_at(angle, speed, &mut f).is_none() {
            return TableInversion::NotIdentifiable;
        }
        let n = self.file.mu.len();
        // Runs of neighbouring curves with data; the force must fall inside one, or beyond a
        // run that ends at the table's own outermost curve.
        let mut m = 0;
        while m < n {
            if f[m].is_nan() {
                m += 1;
                continue;
            }
            let lo = m;
            while m + 1 < n && !f[m + 1].is_nan() {
                m += 1;
            }
            let hi = m;
            m += 1;
            let (below, above) = (force < f[lo], force > f[hi]);
            if hi > lo && ((!below && !above) || (below && lo == 0) || (above && hi == n - 1)) {
                return invert_run(&self.file.mu[lo..=hi], &f[lo..=hi], force, resolution);
            }
        }
        TableInversion::NotIdentifiable
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bracket_finds_interval_and_weight() {
        let v = [0.0, 1.0, 3.0];
        assert_eq!(bracket(&v, 0.0), Some((0, 0.0)));
        assert_eq!(bracket(&v, 2.0), Some((1, 0.5)));
        assert_eq!(bracket(&v, 3.0), Some((1, 1.0)));
        assert_eq!(bracket(&v, 3.5), None);
        assert_eq!(bracket(&v, f64::NAN), None);
    }

    /// Three curves F = 1000 μ δ/0.1 on angles 0..0.1 (11 points) at one speed, the μ 0.6
    /// curve cut at `cut` (None: no data), μ 0.2 and 1.0 complete.
    fn cut_table(cut: Option<f64>) -> RackTable {
        let angles: Vec<f64> = (0..=10).map(|i| i as f64 * 0.01).collect();
        let mu = [0.2, 0.6, 1.0];
        let top = |m: f64| if m == 0.6 { cut } else { Some(0.1) };
        let force: Vec<Vec<Option<f64>>> = mu
            .iter()
            .map(|&m| {
                angles
                    .iter()
                    .map(|&a| top(m).filter(|t| a <= t + 1e-12).map(|_| 1.0e4 * m * a))
                    .collect()
            })
            .collect();
        let json = serde_json::json!({
            "format": FORMAT, "version": 2, "mu": mu, "speeds": [10.0], "angles": angles,
            "maxAngle": [mu.iter().map(|&m| top(m)).collect::<Vec<_>>()], "force": [force],
        });
        RackTable::from_json_str(&json.to_string()).unwrap()
    }

    #[test]
    fn a_curve_past_its_max_angle_drops_out_and_no_gap_is_bridged() {
        let t = cut_table(Some(0.05));
        // Inside the cut every curve takes part: F of μ 0.6 at 0.04 rad inverts to 0.6.
        match t.invert(240.0, 0.04, 10.0, 1.0) {
            TableInversion::Identified { mu, .. } => assert!((mu - 0.6).abs() < 1e-9, "{mu}"),
            TableInversion::NotIdentifiable => panic!("inside maxAngle"),
        }
        // Past it μ 0.6 has no data: a force between μ 0.2 and 1.0 would be bracketed across
        // the missing curve, so it is not identifiable (never interpolated over the gap).
        assert_eq!(
            t.invert(480.0, 0.08, 10.0, 1.0),
            TableInversion::NotIdentifiable
        );
        // Between the last grid angle with data and the next one: not identifiable either.
        assert_eq!(
            t.invert(330.0, 0.055, 10.0, 1.0),
            TableInversion::NotIdentifiable
        );
        let mut f = [0.0; MAX_CURVES];
        t.curves_at(0.08, 10.0, &mut f).unwrap();
        assert!(f[1].is_nan() && (f[0] - 160.0).abs() < 1e-9 && (f[2] - 800.0).abs() < 1e-9);
    }

    #[test]
    fn without_the_lowest_curve_a_force_below_the_rest_is_not_identifiable() {
        // μ 0.2 missing: a force below the μ 0.6 curve could be any μ under 0.6.
        let angles: Vec<f64> = (0..=10).map(|i| i as f64 * 0.01).collect();
        let full: Vec<Option<f64>> = angles.iter().map(|&a| Some(1.0e4 * a)).collect();
        let json = serde_json::json!({
            "format": FORMAT, "version": 2, "mu": [0.2, 0.6, 1.0], "speeds": [10.0],
            "angles": angles, "maxAngle": [[null, 0.1, 0.1]],
            "force": [[vec![None::<f64>; 11], full.iter().map(|v| v.map(|x| 0.6 * x)).collect::<Vec<_>>(), full]],
        });
        let t = RackTable::from_json_str(&json.to_string()).unwrap();
        assert_eq!(
            t.invert(100.0, 0.05, 10.0, 1.0),
            TableInversion::NotIdentifiable
        );
        assert!(matches!(
            t.invert(400.0, 0.05, 10.0, 1.0),
            TableInversion::Identified { .. }
        ));
        // Above the top curve (the table's own outermost): extrapolated as before.
        assert!(matches!(
            t.invert(600.0, 0.05, 10.0, 1.0),
            TableInversion::Identified { .. }
        ));
    }

    #[test]
    fn a_curve_missing_at_one_speed_falls_back_to_the_nearer_speed_only() {
        // Two speeds; μ 0.6 has data at 10 m/s only. Nearer 10 m/s its value is used, nearer
        // 20 m/s (which has none) the curve has no data.
        let angles: Vec<f64> = (0..=10).map(|i| i as f64 * 0.01).collect();
        let curve =
            |m: f64| -> Vec<Option<f64>> { angles.iter().map(|&a| Some(1.0e4 * m * a)).collect() };
        let json = serde_json::json!({
            "format": FORMAT, "version": 2, "mu": [0.2, 0.6, 1.0], "speeds": [10.0, 20.0],
            "angles": angles, "maxAngle": [[0.1, 0.1, 0.1], [0.1, null, 0.1]],
            "force": [[curve(0.2), curve(0.6), curve(1.0)], [curve(0.2), vec![None::<f64>; 11], curve(1.0)]],
        });
        let t = RackTable::from_json_str(&json.to_string()).unwrap();
        let mut f = [0.0; MAX_CURVES];
        t.curves_at(0.05, 12.0, &mut f).unwrap();
        assert!((f[1] - 300.0).abs() < 1e-9, "{}", f[1]);
        t.curves_at(0.05, 18.0, &mut f).unwrap();
        assert!(f[1].is_nan());
        assert_eq!(
            t.invert(300.0, 0.05, 18.0, 1.0),
            TableInversion::NotIdentifiable
        );
    }

    #[test]
    fn a_grid_angle_rounded_just_past_max_angle_may_be_null() {
        // The writer rounds grid angles to 1e-8 and stores maxAngle exact: 13.5° is
        // 0.2356194490 rad, its grid angle 0.23561945, past it by 1e-9, and may be null.
        let angles = [0.0, 0.1, 0.2, 0.23561945, 0.25];
        let top = 13.5_f64.to_radians();
        let curve = |m: f64, last: usize| -> Vec<Option<f64>> {
            (0..angles.len())
                .map(|i| (i < last).then_some(1.0e3 * m * angles[i]))
                .collect()
        };
        for last in [3, 4] {
            let json = serde_json::json!({
                "format": FORMAT, "version": 2, "mu": [0.2, 1.0], "speeds": [10.0],
                "angles": angles, "maxAngle": [[top, top]],
                "force": [[curve(0.2, last), curve(1.0, last)]],
            });
            RackTable::from_json_str(&json.to_string())
                .unwrap_or_else(|e| panic!("{last} values: {e}"));
        }
        // A null a whole grid step inside maxAngle is still refused.
        let json = serde_json::json!({
            "format": FORMAT, "version": 2, "mu": [0.2, 1.0], "speeds": [10.0],
            "angles": angles, "maxAngle": [[top, top]],
            "force": [[curve(0.2, 2), curve(1.0, 4)]],
        });
        let e = RackTable::from_json_str(&json.to_string()).unwrap_err();
        assert!(e.contains("force[0][0][2] is null inside maxAngle"), "{e}");
    }
}
