//! A minimal FMI host for the benches and the scaling example: one Co-Simulation instance
//! driven through the exported `fmi2*` C functions of the rlib, exactly as an importer
//! calls them (setReal of all inputs, fmi2DoStep, getReal of all Real outputs), on the
//! bench table ([`crate::rack::bench_table`]).

use std::ffi::CString;
use std::os::raw::c_void;
use std::path::PathBuf;
use std::sync::OnceLock;

use RoadAdhesionEstimator::estimator::Inputs;
use RoadAdhesionEstimator::fmi2::api::*;
use RoadAdhesionEstimator::fmi2::model_description::guid;
use RoadAdhesionEstimator::fmi2::types::*;
use RoadAdhesionEstimator::fmi2::variables::{by_name, VarType, INPUTS, OUTPUTS};

/// Discards every message (the benches run with logging off; FMI requires a logger).
unsafe extern "C" fn quiet(
    _env: *mut c_void,
    _name: fmi2String,
    _status: fmi2Status,
    _category: fmi2String,
    _message: fmi2String,
) {
}

/// A resources folder holding the bench rack table, written once per process, atomically
/// (write + rename), so that concurrent instances and processes never read a partial file.
fn resources_uri() -> &'static str {
    static URI: OnceLock<String> = OnceLock::new();
    URI.get_or_init(|| {
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/bench-resources");
        std::fs::create_dir_all(&dir).expect("create target/bench-resources");
        let tmp = dir.join(format!("rack_table.json.{}", std::process::id()));
        std::fs::write(&tmp, crate::rack::bench_table().to_json_string())
            .expect("write bench table");
        std::fs::rename(&tmp, dir.join("rack_table.json")).expect("move bench table in place");
        format!("file://{}", dir.display())
    })
}

pub struct Fmu {
    c: fmi2Component,
    _functions: Box<fmi2CallbackFunctions>,
    input_vrs: Vec<u32>,
    output_vrs: Vec<u32>,
    pub time: f64,
}

// The instance is only ever used by one thread at a time (FMI's rule), moved, not shared.
unsafe impl Send for Fmu {}

/// Every Real input, in value-reference order, from an `Inputs`.
pub fn input_values(u: &Inputs) -> [f64; 13] {
    std::array::from_fn(|i| (INPUTS[i].get)(u))
}

impl Fmu {
    /// Instantiated and initialised, with `(name, value)` Real parameters set before
    /// initialisation (e.g. internalStepSize).
    pub fn new(params: &[(&str, f64)]) -> Fmu {
        let functions = Box::new(fmi2CallbackFunctions {
            logger: Some(crate::fmi::logger(quiet)),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        });
        let name = CString::new("bench").unwrap();
        let guid = CString::new(guid()).unwrap();
        let resources = CString::new(resources_uri()).unwrap();
        let vr = |n: &str| by_name(n).unwrap_or_else(|| panic!("no variable {n}")).vr;
        let input_vrs: Vec<u32> = INPUTS.iter().map(|s| vr(s.name)).collect();
        let output_vrs: Vec<u32> = OUTPUTS
            .iter()
            .filter(|o| o.ty == VarType::Real)
            .map(|o| vr(o.name))
            .collect();
        unsafe {
            let c = fmi2Instantiate(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                resources.as_ptr(),
                &*functions,
                fmi2False,
                fmi2False,
            );
            assert!(!c.is_null(), "fmi2Instantiate failed");
            assert_eq!(
                fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                fmi2Status::fmi2OK
            );
            for (n, v) in params {
                assert_eq!(fmi2SetReal(c, &vr(n), 1, v), fmi2Status::fmi2OK, "set {n}");
            }
            assert_eq!(fmi2EnterInitializationMode(c), fmi2Status::fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(c), fmi2Status::fmi2OK);
            Fmu {
                c,
                _functions: functions,
                input_vrs,
                output_vrs,
                time: 0.0,
            }
        }
    }

    /// setReal(all inputs) → fmi2DoStep(time, h) → getReal(all Real outputs).
    pub fn step(&mut self, inputs: &[f64; 13], h: f64, outputs: &mut [f64]) -> fmi2Status {
        unsafe {
            let s = fmi2SetReal(
                self.c,
                self.input_vrs.as_ptr(),
                self.input_vrs.len(),
                inputs.as_ptr(),
            );
            let s = s.max(fmi2DoStep(self.c, self.time, h, fmi2True));
            self.time += h;
            s.max(fmi2GetReal(
                self.c,
                self.output_vrs.as_ptr(),
                self.output_vrs.len(),
                outputs.as_mut_ptr(),
            ))
        }
    }

    pub fn real_outputs(&self) -> usize {
        self.output_vrs.len()
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe {
            fmi2Terminate(self.c);
            fmi2FreeInstance(self.c);
        }
    }
}
