//! The FMU's variable table: every `<ScalarVariable>` with its value reference, type,
//! causality, variability, unit and start value.
//!
//! Built from three lists: [`INPUTS`] and [`OUTPUTS`] here, and the core's parameter
//! table [`PARAMS`] (plus the files `rackTableFile` and `tireFile`, which belong to the FMI
//! layer). The model
//! description, the interface documentation and the value-reference dispatch in
//! `instance.rs` all read this one table.

use std::sync::OnceLock;

use crate::estimator::{Inputs, Outputs, ParamKind, PARAMS};

/// Value references are grouped in blocks so that adding a parameter never renumbers an
/// input or output (hosts and saved Simulink models keep them).
pub const VR_INPUT_BASE: u32 = 0;
pub const VR_OUTPUT_BASE: u32 = 100;
pub const VR_PARAM_BASE: u32 = 1000;
pub const VR_RACK_TABLE_FILE: u32 = 2000;
pub const VR_TIRE_FILE: u32 = 2001;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

impl VarType {
    pub fn xml_name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Calculated,
}

/// Where a variable's value lives inside an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Binding {
    /// Index into [`INPUTS`].
    Input(usize),
    /// Index into [`OUTPUTS`].
    Output(usize),
    /// Index into the core's [`PARAMS`].
    Param(usize),
    RackTableFile,
    TireFile,
}

/// The start value as written to the model description.
#[derive(Clone, Debug, PartialEq)]
pub enum Start {
    Number(f64),
    Text(&'static str),
}

#[derive(Clone, Debug)]
pub struct Variable {
    pub name: &'static str,
    pub vr: u32,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    /// `None`: no `initial` attribute (FMI 2.0 forbids one on inputs).
    pub initial: Option<Initial>,
    pub unit: &'static str,
    pub display_unit: &'static str,
    pub start: Option<Start>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub description: &'static str,
    pub binding: Binding,
}

impl Variable {
    /// Hosts may set it after initialization (FMI 2.0: only inputs and tunables).
    pub fn settable_while_stepping(&self) -> bool {
        self.causality == Causality::Input || self.variability == Variability::Tunable
    }
}

/// One input signal of the estimator.
pub struct InputSpec {
    pub name: &'static str,
    pub unit: &'static str,
    pub display_unit: &'static str,
    pub start: f64,
    pub description: &'static str,
    pub get: fn(&Inputs) -> f64,
    pub set: fn(&mut Inputs, f64),
}

macro_rules! input {
    ($name:literal, $unit:literal, $disp:literal, $start:expr, $desc:literal, $($field:tt)+) => {
        InputSpec {
            name: $name,
            unit: $unit,
            display_unit: $disp,
            start: $start,
            description: $desc,
            get: |i| i.$($field)+,
            set: |i, v| i.$($field)+ = v,
        }
    };
}

/// The inputs, in value-reference order. Names are a public contract.
pub const INPUTS: &[InputSpec] = &[
    input!(
        "frontWheelAngle",
        "rad",
        "deg",
        0.0,
        "Front wheel steering angle delta, positive to the left.",
        front_wheel_angle
    ),
    input!(
        "vehicleSpeed",
        "m/s",
        "km/h",
        0.0,
        "Longitudinal vehicle speed v_x.",
        vehicle_speed
    ),
    input!(
        "longitudinalAcceleration",
        "m/s2",
        "",
        0.0,
        "Longitudinal acceleration a_x at the CG.",
        longitudinal_acceleration
    ),
    input!(
        "lateralAcceleration",
        "m/s2",
        "",
        0.0,
        "Lateral acceleration a_y at the CG.",
        lateral_acceleration
    ),
    input!("yawRate", "rad/s", "deg/s", 0.0, "Yaw rate r.", yaw_rate),
    input!(
        "sideslipAngle",
        "rad",
        "deg",
        0.0,
        "Vehicle sideslip angle beta at the CG.",
        sideslip_angle
    ),
    input!(
        "wheelSpeedFL",
        "rad/s",
        "",
        0.0,
        "Spin speed of the front-left wheel.",
        wheel_speed[0]
    ),
    input!(
        "wheelSpeedFR",
        "rad/s",
        "",
        0.0,
        "Spin speed of the front-right wheel.",
        wheel_speed[1]
    ),
    input!(
        "wheelSpeedRL",
        "rad/s",
        "",
        0.0,
        "Spin speed of the rear-left wheel.",
        wheel_speed[2]
    ),
    input!(
        "wheelSpeedRR",
        "rad/s",
        "",
        0.0,
        "Spin speed of the rear-right wheel.",
        wheel_speed[3]
    ),
    input!(
        "motorAngle",
        "rad",
        "deg",
        0.0,
        "Steer-by-wire motor angle theta_m.",
        motor_angle
    ),
    input!(
        "rackPosition",
        "m",
        "",
        0.0,
        "Rack position X_r.",
        rack_position
    ),
    input!(
        "motorTorque",
        "N.m",
        "",
        0.0,
        "Steer-by-wire motor torque T_m.",
        motor_torque
    ),
];

/// One output of the estimator; Integer and Boolean values travel as `f64`.
pub struct OutputSpec {
    pub name: &'static str,
    pub ty: VarType,
    pub unit: &'static str,
    pub description: &'static str,
    pub get: fn(&Outputs) -> f64,
}

macro_rules! output {
    ($name:literal, $ty:ident, $unit:literal, $desc:literal, |$o:ident| $get:expr) => {
        OutputSpec {
            name: $name,
            ty: VarType::$ty,
            unit: $unit,
            description: $desc,
            get: |$o| $get,
        }
    };
}

/// The outputs, in value-reference order. Names are a public contract.
pub const OUTPUTS: &[OutputSpec] = &[
    output!(
        "mu",
        Real,
        "1",
        "Fused tire-road friction coefficient (the estimate to use).",
        |o| o.mu
    ),
    output!(
        "muAukf",
        Real,
        "1",
        "Mean of the four AUKF wheel estimates.",
        |o| o.mu_aukf
    ),
    output!(
        "muFL",
        Real,
        "1",
        "AUKF estimate of the front-left wheel.",
        |o| o.mu_wheel[0]
    ),
    output!(
        "muFR",
        Real,
        "1",
        "AUKF estimate of the front-right wheel.",
        |o| o.mu_wheel[1]
    ),
    output!(
        "muRL",
        Real,
        "1",
        "AUKF estimate of the rear-left wheel.",
        |o| o.mu_wheel[2]
    ),
    output!(
        "muRR",
        Real,
        "1",
        "AUKF estimate of the rear-right wheel.",
        |o| o.mu_wheel[3]
    ),
    output!(
        "muRack",
        Real,
        "1",
        "Estimate from the rack-force tables.",
        |o| o.mu_rack
    ),
    output!("muStd", Real, "1", "1-sigma confidence of mu.", |o| o
        .mu_std),
    output!(
        "rackForce",
        Real,
        "N",
        "Rack force F_e from the extended state observer.",
        |o| o.rack_force
    ),
    output!(
        "segment",
        Integer,
        "",
        "Which method produced mu: 0 AUKF, 1 blend, 2 rack force.",
        |o| o.segment as i32 as f64
    ),
    output!(
        "valid",
        Boolean,
        "",
        "The current excitation supports the estimate; false while it is held.",
        |o| if o.valid { 1.0 } else { 0.0 }
    ),
    output!(
        "tableMismatch",
        Boolean,
        "",
        "The rack-force table does not fit the car: where its mu curves coincide, the observed rack force has stayed beyond the table's error (tableMismatchStat); the rack mu is not valid while it is raised. Clears after the force fits again. Also true for the whole run when the table's vehicle record differs from the parameters (logged at initialization).",
        |o| if o.table_mismatch { 1.0 } else { 0.0 }
    ),
    output!(
        "tableMismatchStat",
        Real,
        "1",
        "Observed minus table rack force where the table's mu curves coincide, weighted mean over the last 0.5 s of such driving, in 1-sigma of a consistent table (rackTableForceError and the ESO noise). tableMismatch rises at |value| >= 2 and clears at <= 1, each held 0.2 s; held where there is no such driving.",
        |o| o.table_mismatch_stat
    ),
    output!(
        "muLowerBound",
        Real,
        "1",
        "The grip the car is using now, a lower bound of mu that needs no excitation, table or tire model: the resultant of the tire forces over m*g, from the mean longitudinal and lateral acceleration of the last 50 ms less their noise (accelerationNoise), bias (accelerationBiasLimit) and, while braking, drag and rolling resistance (dragArea). On a level road the road grips at least this much whenever valid is false too; 0 after unusable input.",
        |o| o.mu_lower_bound
    ),
];

/// Display unit for a parameter; the core's table carries SI units only.
fn param_display_unit(unit: &str) -> &'static str {
    match unit {
        "rad" => "deg",
        "m/s" => "km/h",
        _ => "",
    }
}

fn build() -> Vec<Variable> {
    let mut vars = Vec::with_capacity(INPUTS.len() + OUTPUTS.len() + PARAMS.len() + 1);
    for (i, s) in INPUTS.iter().enumerate() {
        vars.push(Variable {
            name: s.name,
            vr: VR_INPUT_BASE + i as u32,
            ty: VarType::Real,
            causality: Causality::Input,
            variability: Variability::Continuous,
            initial: None,
            unit: s.unit,
            display_unit: s.display_unit,
            start: Some(Start::Number(s.start)),
            min: None,
            max: None,
            description: s.description,
            binding: Binding::Input(i),
        });
    }
    for (i, s) in OUTPUTS.iter().enumerate() {
        vars.push(Variable {
            name: s.name,
            vr: VR_OUTPUT_BASE + i as u32,
            ty: s.ty,
            causality: Causality::Output,
            variability: if s.ty == VarType::Real {
                Variability::Continuous
            } else {
                Variability::Discrete
            },
            initial: Some(Initial::Calculated),
            unit: s.unit,
            display_unit: "",
            start: None,
            min: None,
            max: None,
            description: s.description,
            binding: Binding::Output(i),
        });
    }
    let defaults = crate::estimator::Params::default();
    for (i, p) in PARAMS.iter().enumerate() {
        let ty = match p.kind {
            ParamKind::Real => VarType::Real,
            ParamKind::Integer => VarType::Integer,
            ParamKind::Boolean => VarType::Boolean,
        };
        let has_range = ty != VarType::Boolean;
        vars.push(Variable {
            name: p.name,
            vr: VR_PARAM_BASE + i as u32,
            ty,
            causality: Causality::Parameter,
            variability: if p.tunable {
                Variability::Tunable
            } else {
                Variability::Fixed
            },
            initial: Some(Initial::Exact),
            unit: if ty == VarType::Real { p.unit } else { "" },
            display_unit: param_display_unit(p.unit),
            start: Some(Start::Number((p.get)(&defaults))),
            min: has_range.then_some(p.min),
            max: has_range.then_some(p.max),
            description: p.description,
            binding: Binding::Param(i),
        });
    }
    vars.push(file_parameter(
        "rackTableFile",
        VR_RACK_TABLE_FILE,
        "Rack-force table: empty for resources/rack_table.json, else a path (relative to the FMU's resources folder) or file: URI.",
        Binding::RackTableFile,
    ));
    vars.push(file_parameter(
        "tireFile",
        VR_TIRE_FILE,
        "Magic Formula .tir file read when tireModel = 1: empty for resources/paper_car.tir (the paper's car), else a path (relative to the FMU's resources folder) or file: URI.",
        Binding::TireFile,
    ));
    vars
}

/// A fixed String parameter naming a file, empty by default (the shipped one).
fn file_parameter(
    name: &'static str,
    vr: u32,
    description: &'static str,
    binding: Binding,
) -> Variable {
    Variable {
        name,
        vr,
        ty: VarType::String,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        initial: Some(Initial::Exact),
        unit: "",
        display_unit: "",
        start: Some(Start::Text("")),
        min: None,
        max: None,
        description,
        binding,
    }
}

/// The full table, in model-description order (inputs, outputs, parameters).
pub fn variables() -> &'static [Variable] {
    static TABLE: OnceLock<Vec<Variable>> = OnceLock::new();
    TABLE.get_or_init(build)
}

/// The variable with value reference `vr`, if any.
pub fn by_vr(vr: u32) -> Option<&'static Variable> {
    let vars = variables();
    // The blocks are contiguous, so the position is computed, not searched.
    let idx = if vr >= VR_RACK_TABLE_FILE {
        let i = (vr - VR_RACK_TABLE_FILE) as usize;
        (i < 2).then(|| vars.len() - 2 + i)
    } else if vr >= VR_PARAM_BASE {
        let i = (vr - VR_PARAM_BASE) as usize;
        (i < PARAMS.len()).then(|| INPUTS.len() + OUTPUTS.len() + i)
    } else if vr >= VR_OUTPUT_BASE {
        let i = (vr - VR_OUTPUT_BASE) as usize;
        (i < OUTPUTS.len()).then(|| INPUTS.len() + i)
    } else {
        let i = (vr - VR_INPUT_BASE) as usize;
        (i < INPUTS.len()).then_some(i)
    }?;
    Some(&vars[idx])
}

/// The variable named `name`, if any.
pub fn by_name(name: &str) -> Option<&'static Variable> {
    variables().iter().find(|v| v.name == name)
}

/// A unit's SI base-unit exponents, in the `<BaseUnit>` attribute order.
pub struct BaseUnits {
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub rad: i32,
}

/// SI decomposition of every unit the table uses; `None` means an unknown unit, which
/// the model-description test reports (every unit a variable uses must be declared).
pub fn base_units(unit: &str) -> Option<BaseUnits> {
    let (kg, m, s, rad) = match unit {
        "1" => (0, 0, 0, 0),
        "s" => (0, 0, 1, 0),
        "m" => (0, 1, 0, 0),
        "kg" => (1, 0, 0, 0),
        "rad" => (0, 0, 0, 1),
        "m/s" => (0, 1, -1, 0),
        "m/s2" => (0, 1, -2, 0),
        "m2" => (0, 2, 0, 0),
        "m2/s4" => (0, 2, -4, 0),
        "rad/s" => (0, 0, -1, 1),
        "rad/m" => (0, -1, 0, 1),
        "rad2/s4" => (0, 0, -4, 2),
        "kg.m2" => (1, 2, 0, 0),
        "N" => (1, 1, -2, 0),
        "N/s" => (1, 1, -3, 0),
        "N/rad" => (1, 1, -2, -1),
        "N.s/m" => (1, 0, -1, 0),
        "N.m" => (1, 2, -2, 0),
        "N.m/rad" => (1, 2, -2, -1),
        "N.m.s/rad" => (1, 2, -1, -1),
        _ => return None,
    };
    Some(BaseUnits { kg, m, s, rad })
}

/// Display units: (name, SI unit it displays, factor) with display = factor * value.
pub const DISPLAY_UNITS: &[(&str, &str, f64)] = &[
    ("deg", "rad", 180.0 / std::f64::consts::PI),
    ("km/h", "m/s", 3.6),
    ("deg/s", "rad/s", 180.0 / std::f64::consts::PI),
];
