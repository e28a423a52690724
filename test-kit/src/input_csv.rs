//! Estimator inputs read from a CSV by FMU input name (for the examples that replay
//! recorded runs). A column is `prefix + name`: `in.` for a `paper_scenarios.py` run, none
//! for the peer check's input file.

use std::error::Error;

use RoadAdhesionEstimator::estimator::Inputs;
use RoadAdhesionEstimator::fmi2::variables::INPUTS;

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
    let idx: Vec<usize> = INPUTS
        .iter()
        .map(|s| col(&format!("{prefix}{}", s.name)))
        .collect::<Result<_, _>>()?;
    let extra_idx: Vec<usize> = extra.iter().map(|n| col(n)).collect::<Result<_, _>>()?;
    lines
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(str::parse).collect::<Result<_, _>>()?;
            let mut inputs = Inputs::default();
            for (spec, &i) in INPUTS.iter().zip(&idx) {
                (spec.set)(&mut inputs, v[i]);
            }
            Ok(Row {
                inputs,
                extra: extra_idx.iter().map(|&i| v[i]).collect(),
            })
        })
        .collect()
}
