//! The examples' command-line parameter overrides: `name=value` with an FMI parameter name.

use RoadAdhesionEstimator::estimator::{Params, PARAMS};

/// Sets the parameter `arg` names (`name=value`; a Boolean as `true`/`false` or a number).
pub fn set_param(params: &mut Params, arg: &str) -> Result<(), String> {
    let (name, value) = arg
        .split_once('=')
        .ok_or(format!("expected name=value, got {arg}"))?;
    let spec = PARAMS
        .iter()
        .find(|s| s.name == name)
        .ok_or(format!("no parameter {name}"))?;
    let value = match value {
        "true" => 1.0,
        "false" => 0.0,
        v => v.parse().map_err(|e| format!("{name}={v}: {e}"))?,
    };
    (spec.set)(params, value);
    Ok(())
}
