//! Rack-force tables F_μ(δ; v) and their inversion to μ (paper Section 3.3.2, method
//! notes §6). JSON format and validation rules: `resources/README.md`.
//!
//! Deviations from the paper, both improvements it leaves open:
//! - speed: linear interpolation between the two bracketing speeds (the paper takes the
//!   nearest speed's table);
//! - μ: continuous, by linear interpolation of the observed force between the bracketing
//!   curves (the paper maps a bracket to a discrete value, e.g. between F_0.4 and F_0.6 → 0.5).
//!   Beyond the outermost curves μ is extrapolated from the outermost bracket; the caller
//!   clamps it to [muMin, muMax].
//!
//! Where the bracketing curves are closer than the force resolution (below ~2.2° they
//! coincide), or outside the table's angle or speed range, μ is reported not identifiable.

use serde::{Deserialize, Serialize};

/// Most μ curves a table may hold (fixed so that inversion needs no heap).
pub const MAX_CURVES: usize = 16;
const MAX_SPEEDS: usize = 64;
const MAX_ANGLES: usize = 4096;
const FORMAT: &str = "road-adhesion-rack-table";

/// The file as written on disk.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TableFile {
    format: String,
    version: u32,
    #[serde(default)]
    description: String,
    mu: Vec<f64>,
    speeds: Vec<f64>,
    angles: Vec<f64>,
    /// force[speed][mu][angle].
    force: Vec<Vec<Vec<f64>>>,
}

/// Calibrated, validated rack-force curves.
#[derive(Clone, Debug, PartialEq)]
pub struct RackTable {
    file: TableFile,
}

/// Result of inverting an observed rack force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RackMu {
    /// Continuous μ and its sensitivity dμ/dF [1/N] (the local curve spacing).
    Identified { mu: f64, dmu_dforce: f64 },
    NotIdentifiable,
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
        return Err(format!("rack table: {name} has {n} values, expected {lo}..={hi}"));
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
        let file: TableFile = serde_json::from_str(s).map_err(|e| format!("rack table: invalid JSON: {e}"))?;
        Self::validate(&file)?;
        Ok(RackTable { file })
    }

    /// Writes the table back in the documented format.
    pub fn to_json_string(&self) -> String {
        serde_json::to_string(&self.file).expect("a validated table serializes")
    }

    fn validate(f: &TableFile) -> Result<(), String> {
        if f.format != FORMAT {
            return Err(format!("rack table: format is {:?}, expected {FORMAT:?}", f.format));
        }
        if f.version != 1 {
            return Err(format!("rack table: version {} is not supported (expected 1)", f.version));
        }
        count_in("mu", f.mu.len(), 2, MAX_CURVES)?;
        count_in("speeds", f.speeds.len(), 1, MAX_SPEEDS)?;
        count_in("angles", f.angles.len(), 2, MAX_ANGLES)?;
        strictly_increasing("mu", &f.mu)?;
        strictly_increasing("speeds", &f.speeds)?;
        strictly_increasing("angles", &f.angles)?;
        if let Some((i, m)) = f.mu.iter().enumerate().find(|(_, m)| !(**m > 0.0 && **m <= 2.0)) {
            return Err(format!("rack table: mu[{i}] = {m} outside (0, 2]"));
        }
        if f.speeds[0] < 0.0 {
            return Err(format!("rack table: speeds[0] = {} is negative", f.speeds[0]));
        }
        if f.angles[0] < 0.0 {
            return Err(format!("rack table: angles[0] = {} is negative (angles are |delta|)", f.angles[0]));
        }
        if f.force.len() != f.speeds.len() {
            return Err(format!(
                "rack table: force has {} speed blocks, expected {} (one per speed)",
                f.force.len(),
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
            for (m, curve) in block.iter().enumerate() {
                if curve.len() != f.angles.len() {
                    return Err(format!(
                        "rack table: force[{s}][{m}] has {} values, expected {} (one per angle)",
                        curve.len(),
                        f.angles.len()
                    ));
                }
                if let Some((a, v)) = curve.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                    return Err(format!("rack table: force[{s}][{m}][{a}] = {v} is not finite"));
                }
            }
        }
        Ok(())
    }

    pub fn mu_values(&self) -> &[f64] {
        &self.file.mu
    }

    pub fn speeds(&self) -> &[f64] {
        &self.file.speeds
    }

    pub fn angles(&self) -> &[f64] {
        &self.file.angles
    }

    /// Every curve evaluated at (|δ|, v), interpolated linearly in angle and speed; None
    /// outside the table's range. Writes the first `mu_values().len()` entries of `out`.
    pub fn curves_at(&self, angle: f64, speed: f64, out: &mut [f64; MAX_CURVES]) -> Option<()> {
        let (ia, ta) = bracket(&self.file.angles, angle)?;
        let (is, ts) = bracket(&self.file.speeds, speed)?;
        let at = |s: usize, m: usize| {
            let c = &self.file.force[s][m];
            if ta == 0.0 {
                c[ia]
            } else {
                c[ia] + ta * (c[ia + 1] - c[ia])
            }
        };
        for (m, o) in out.iter_mut().enumerate().take(self.file.mu.len()) {
            let lo = at(is, m);
            *o = if ts == 0.0 { lo } else { lo + ts * (at(is + 1, m) - lo) };
        }
        Some(())
    }

    /// Continuous μ for the observed rack force `force` [N] (sign already folded to the
    /// table's +|δ| convention) at |δ| = `angle`, speed `speed`. Not identifiable when the
    /// bracketing curves are closer than `resolution` [N] or out of order, or outside the
    /// table's angle/speed range.
    pub fn invert(&self, force: f64, angle: f64, speed: f64, resolution: f64) -> RackMu {
        let mut f = [0.0; MAX_CURVES];
        if !force.is_finite() || self.curves_at(angle, speed, &mut f).is_none() {
            return RackMu::NotIdentifiable;
        }
        let mu = &self.file.mu;
        let n = mu.len();
        // Bracket j with f[j] <= force <= f[j+1]; the outermost brackets extrapolate.
        let j = f[..n].partition_point(|&v| v <= force).clamp(1, n - 1) - 1;
        let gap = f[j + 1] - f[j];
        if gap.is_nan() || gap < resolution || gap <= 0.0 {
            return RackMu::NotIdentifiable;
        }
        let dmu_dforce = (mu[j + 1] - mu[j]) / gap;
        RackMu::Identified { mu: mu[j] + (force - f[j]) * dmu_dforce, dmu_dforce }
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
}
