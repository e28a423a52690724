//! Estimator inputs read from a CSV by FMU input name (shared by the examples that replay
//! recorded runs). A column is `prefix + name`: `in.` for a `paper_scenarios.py` run, none
//! for the peer check's input file.

// Each example that includes this module uses its own part of it.
#![allow(dead_code)]

use std::error::Error;

use RoadAdhesionEstimator::estimator::Inputs;

/// The FMU's input names in `Inputs` order.
pub const INPUT_NAMES: [&str; 13] = [
    "frontWheelAngle",
    "vehicleSpeed",
    "longitudinalAcceleration",
    "lateralAcceleration",
    "yawRate",
    "sideslipAngle",
    "wheelSpeedFL",
    "wheelSpeedFR",
    "wheelSpeedRL",
    "wheelSpeedRR",
    "motorAngle",
    "rackPosition",
    "motorTorque",
];

/// One CSV row: the estimator inputs and the `extra` columns asked for, in that order.
pub struct Row {
    pub inputs: Inputs,
    pub extra: Vec<f64>,
}

pub fn read(path: &str, prefix: &str, extra: &[&str]) -> Result<Vec<Row>, Box<dyn Error>> {
    let text = std::fs::read_to_string(path)?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or("empty CSV")?.split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or(format!("CSV has no column {name}"))
    };
    let idx: Vec<usize> = INPUT_NAMES
        .iter()
        .map(|n| col(&format!("{prefix}{n}")))
        .collect::<Result<_, _>>()?;
    let extra_idx: Vec<usize> = extra.iter().map(|n| col(n)).collect::<Result<_, _>>()?;
    lines
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(str::parse).collect::<Result<_, _>>()?;
            let g = |i: usize| v[idx[i]];
            Ok(Row {
                inputs: Inputs {
                    front_wheel_angle: g(0),
                    vehicle_speed: g(1),
                    longitudinal_acceleration: g(2),
                    lateral_acceleration: g(3),
                    yaw_rate: g(4),
                    sideslip_angle: g(5),
                    wheel_speed: [g(6), g(7), g(8), g(9)],
                    motor_angle: g(10),
                    rack_position: g(11),
                    motor_torque: g(12),
                },
                extra: extra_idx.iter().map(|&i| v[i]).collect(),
            })
        })
        .collect()
}
