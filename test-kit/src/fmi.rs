//! Helpers for driving the FMU through its exported C functions: the logger shim and the
//! variable names, taken from the FMU's own variable table.

use std::os::raw::c_void;

use RoadAdhesionEstimator::fmi2::types::{fmi2CallbackLogger, fmi2Status, fmi2String};
use RoadAdhesionEstimator::fmi2::variables::{VarType, INPUTS, OUTPUTS};

/// A logger with the five fixed arguments of FMI's variadic `fmi2CallbackLogger`.
pub type FixedLogger =
    unsafe extern "C" fn(*mut c_void, fmi2String, fmi2Status, fmi2String, fmi2String);

/// `f` as the variadic logger type FMI declares. Defining a C-variadic function is not
/// stable Rust; on x86-64 System V and AArch64 a variadic call with no variadic arguments
/// passes the five fixed ones exactly like a non-variadic call.
pub fn logger(f: FixedLogger) -> fmi2CallbackLogger {
    // SAFETY: same calling convention for the fixed arguments (see above); the FMU never
    // passes variadic arguments.
    unsafe { std::mem::transmute::<FixedLogger, fmi2CallbackLogger>(f) }
}

/// The FMU's input names, in value-reference order (the order of `Inputs`' fields).
pub fn input_names() -> [&'static str; 13] {
    std::array::from_fn(|i| INPUTS[i].name)
}

/// The FMU's Real output names, in value-reference order.
pub fn real_outputs() -> Vec<&'static str> {
    OUTPUTS
        .iter()
        .filter(|o| o.ty == VarType::Real)
        .map(|o| o.name)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_cover_every_input_and_real_output() {
        // 13 inputs and 11 Real outputs (mu … rackForce, tableMismatchStat, muLowerBound).
        assert_eq!(INPUTS.len(), 13);
        assert_eq!(input_names()[0], "frontWheelAngle");
        assert_eq!(real_outputs().len(), 11);
    }
}
