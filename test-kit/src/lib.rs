//! Dev-only fixtures shared by the tests, benches and examples (a dev-dependency of the
//! main crate, never shipped):
//!
//! - [`actuator`]: the steer-by-wire actuator as an exact plant for the ESO tests;
//! - [`rack`]: the synthetic rack-force curve families and tables built from them;
//! - [`scenario`]: steady manoeuvres whose signals follow the estimator's own model;
//! - [`bench`]: the bench drive (a noisy steady turn) and a ready estimator;
//! - [`cli`]: the examples' `name=value` parameter overrides;
//! - [`fmi`]: the variadic-logger shim and the FMU's input and output names;
//! - [`host`]: a minimal FMI host over the exported C functions;
//! - [`input_csv`]: estimator inputs read from a recorded run's CSV.

pub mod actuator;
pub mod bench;
pub mod cli;
pub mod fmi;
pub mod host;
pub mod input_csv;
pub mod rack;
pub mod scenario;
