//! Rack-force tables F_μ(δ; v) and their inversion to μ. (Owned by the core; placeholder.)

/// Calibrated rack-force curves. JSON format documented in `resources/README.md`.
#[derive(Clone, Debug, PartialEq)]
pub struct RackTable {}

impl RackTable {
    pub fn from_json_str(_s: &str) -> Result<RackTable, String> {
        Err("rack table loading not implemented yet".into())
    }
}
