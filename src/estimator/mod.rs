//! The segmented road-adhesion estimator: plain Rust, no FFI, no I/O and no heap
//! allocation in [`Estimator::step`].
//!
//! CONTRACT (used by `fmi2`, do not change signatures without updating it):
//! - `Inputs`, `Outputs`, `Segment` as below;
//! - `Estimator::new(Params, RackTable) -> Result<Estimator, String>`;
//! - `Estimator::step(&mut self, &Inputs, dt) -> Outputs` (any dt in [1e-4, 1e-2] s);
//! - `Estimator::outputs(&self) -> Outputs` (last published outputs);
//! - `Estimator::params(&self) -> &Params`, `set_params(&mut self, Params) -> Result<(), String>`
//!   (for tunable changes mid-run; re-derives what depends on them);
//! - `Estimator::save_state(&self, &mut Vec<u8>)` and `load_state(&mut self, &[u8]) -> Result<(), String>`:
//!   the dynamic state only (parameters travel separately), little-endian, self-delimiting.
//! - `rack_table::RackTable::from_json_str(&str) -> Result<RackTable, String>`.

pub mod params;
pub mod rack_table;

pub use params::{ParamKind, ParamSpec, Params, PARAMS};
pub use rack_table::RackTable;

/// Sensor and actuator signals for one sample (SI units).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inputs {
    /// Front wheel angle δ [rad], positive to the left.
    pub front_wheel_angle: f64,
    /// Longitudinal speed v_x [m/s].
    pub vehicle_speed: f64,
    pub longitudinal_acceleration: f64,
    pub lateral_acceleration: f64,
    pub yaw_rate: f64,
    pub sideslip_angle: f64,
    /// Wheel spin speeds FL, FR, RL, RR [rad/s].
    pub wheel_speed: [f64; 4],
    pub motor_angle: f64,
    pub rack_position: f64,
    pub motor_torque: f64,
}

/// Which method produced `mu`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(i32)]
pub enum Segment {
    #[default]
    Aukf = 0,
    Blend = 1,
    Rack = 2,
}

/// Estimator outputs for one sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outputs {
    /// Fused μ.
    pub mu: f64,
    /// Mean of the four AUKF wheel μ's.
    pub mu_aukf: f64,
    /// AUKF μ per wheel FL, FR, RL, RR.
    pub mu_wheel: [f64; 4],
    /// μ from the rack-force tables.
    pub mu_rack: f64,
    /// 1-σ confidence of the fused μ.
    pub mu_std: f64,
    /// ESO rack force F_e [N].
    pub rack_force: f64,
    pub segment: Segment,
    /// The excitation supports the current estimate.
    pub valid: bool,
}
