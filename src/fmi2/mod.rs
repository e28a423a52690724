//! FMI 2.0 Co-Simulation boundary around [`crate::estimator`].
//!
//! One `fmi2DoStep` goes: [`api::fmi2DoStep`] (C arguments, panic guard) →
//! [`instance::Instance::do_step`] (state machine, sub-stepping at `internalStepSize`) →
//! [`crate::estimator::Estimator::step`] (the method).
//!
//! - [`api`]: the exported `fmi2*` functions, nothing else;
//! - [`instance`]: one instance: values by reference, sub-stepping, FMU state;
//! - [`model_state`]: the state machine's states and each call's allowed states;
//! - [`variables`]: the variable table (from the I/O lists and the core's `PARAMS`);
//! - [`model_description`]: `modelDescription.xml` and the GUID, from that table;
//! - [`fmu_state`]: the serialized-state byte format;
//! - [`resources`]: locating `resources/` and loading rack tables;
//! - [`logger`]: the host logger and log categories;
//! - [`interface_doc`]: the interface table for `docs/fmi.md`;
//! - [`types`]: the FMI 2.0 C types.

pub mod api;
pub mod fmu_state;
pub mod instance;
pub mod interface_doc;
pub mod logger;
pub mod model_description;
pub mod model_state;
pub mod resources;
pub mod types;
pub mod variables;
