//! RoadAdhesionEstimator: a segmented tire–road friction (μ) estimator for steer-by-wire
//! cars (Jiang et al., Sensors 2025, 25(7), 2234), shipped as an FMI 2.0 Co-Simulation FMU.
//!
//! - [`estimator`]: the method, plain Rust, no FFI and no I/O in the step.
//! - [`fmi2`]: the FMI 2.0 CS boundary that wraps it.

// FMI requires the library file to carry the modelIdentifier, so the crate's lib name is CamelCase.
#![allow(non_snake_case)]

pub mod estimator;
pub mod fmi2;
