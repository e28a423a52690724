//! Shared harness for the FMI tests: a capturing logger, instantiate helpers and typed
//! wrappers over the exported C functions (called directly through the rlib).
#![allow(dead_code)]

use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_void};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use RoadAdhesionEstimator::fmi2::api::*;
use RoadAdhesionEstimator::fmi2::model_description::guid;
use RoadAdhesionEstimator::fmi2::types::*;
use RoadAdhesionEstimator::fmi2::variables::by_name;

pub use fmi2Status::*;

#[derive(Clone, Debug)]
pub struct LogLine {
    pub instance: String,
    pub status: fmi2Status,
    pub category: String,
    pub message: String,
}

pub type Log = Mutex<Vec<LogLine>>;

/// Records every call; `env` is the `Log` of the instance under test.
unsafe extern "C" fn capture(
    env: *mut c_void,
    name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
) {
    let text = |p: fmi2String| {
        if p.is_null() {
            "<NULL>".to_string()
        } else {
            CStr::from_ptr(p).to_string_lossy().into_owned()
        }
    };
    let log = &*(env as *const Log);
    log.lock().unwrap().push(LogLine {
        instance: text(name),
        status,
        category: text(category),
        message: text(message),
    });
}

pub fn test_logger() -> fmi2CallbackLogger {
    test_kit::fmi::logger(capture)
}

pub fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/fmi")
}

pub fn file_uri(dir: &Path) -> String {
    format!("file://{}", dir.display())
}

/// A fresh empty directory under the target dir, unique per test.
pub fn scratch_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target/fmi-test-scratch")
        .join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn vr(name: &str) -> u32 {
    by_name(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
}

/// An instance with its log. Freed on drop.
pub struct Fmu {
    pub c: fmi2Component,
    pub log: Box<Log>,
    _functions: Box<fmi2CallbackFunctions>,
}

unsafe impl Send for Fmu {}

pub struct Options<'a> {
    pub name: &'a str,
    pub guid: Option<&'a str>,
    pub resources: Option<&'a str>,
    pub fmu_type: fmi2Type,
    pub logging_on: bool,
}

impl Default for Options<'_> {
    fn default() -> Self {
        Options {
            name: "estimator",
            guid: Some(guid()),
            resources: None,
            fmu_type: fmi2CoSimulation,
            logging_on: true,
        }
    }
}

/// Instantiates; on failure returns the log so tests can check the reason.
pub fn instantiate(opts: Options) -> Result<Fmu, Vec<LogLine>> {
    let log: Box<Log> = Box::new(Mutex::new(Vec::new()));
    let functions = Box::new(fmi2CallbackFunctions {
        logger: Some(test_logger()),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: &*log as *const Log as *mut c_void,
    });
    let default_uri = file_uri(&fixtures());
    let name = CString::new(opts.name).unwrap();
    let guid = opts.guid.map(|g| CString::new(g).unwrap());
    let res = CString::new(opts.resources.unwrap_or(&default_uri)).unwrap();
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            opts.fmu_type,
            guid.as_ref().map_or(std::ptr::null(), |g| g.as_ptr()),
            res.as_ptr(),
            &*functions,
            fmi2False,
            if opts.logging_on { fmi2True } else { fmi2False },
        )
    };
    if c.is_null() {
        Err(log.lock().unwrap().clone())
    } else {
        Ok(Fmu {
            c,
            log,
            _functions: functions,
        })
    }
}

pub fn new_fmu() -> Fmu {
    instantiate(Options::default()).unwrap_or_else(|log| panic!("instantiate failed: {log:?}"))
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) }
    }
}

impl Fmu {
    pub fn initialized() -> Fmu {
        let f = new_fmu();
        assert_eq!(f.init(), fmi2OK);
        f
    }

    pub fn init(&self) -> fmi2Status {
        unsafe {
            let s = fmi2SetupExperiment(self.c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
            if s != fmi2OK {
                return s;
            }
            let s = fmi2EnterInitializationMode(self.c);
            if s != fmi2OK {
                return s;
            }
            fmi2ExitInitializationMode(self.c)
        }
    }

    pub fn messages(&self) -> Vec<LogLine> {
        self.log.lock().unwrap().clone()
    }

    pub fn clear_log(&self) {
        self.log.lock().unwrap().clear();
    }

    /// The last logged message, for checking why a call failed.
    pub fn last_message(&self) -> String {
        self.log
            .lock()
            .unwrap()
            .last()
            .map(|l| l.message.clone())
            .unwrap_or_default()
    }

    pub fn set_real(&self, name: &str, v: f64) -> fmi2Status {
        unsafe { fmi2SetReal(self.c, &vr(name), 1, &v) }
    }

    pub fn set_reals(&self, names: &[&str], values: &[f64]) -> fmi2Status {
        let vrs: Vec<u32> = names.iter().map(|n| vr(n)).collect();
        unsafe { fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn set_integer(&self, name: &str, v: i32) -> fmi2Status {
        unsafe { fmi2SetInteger(self.c, &vr(name), 1, &v) }
    }

    pub fn set_boolean(&self, name: &str, v: bool) -> fmi2Status {
        let b = if v { fmi2True } else { fmi2False };
        unsafe { fmi2SetBoolean(self.c, &vr(name), 1, &b) }
    }

    pub fn set_string(&self, name: &str, v: &str) -> fmi2Status {
        let s = CString::new(v).unwrap();
        let p: *const c_char = s.as_ptr();
        unsafe { fmi2SetString(self.c, &vr(name), 1, &p) }
    }

    pub fn real(&self, name: &str) -> f64 {
        let mut v = f64::NAN;
        assert_eq!(
            unsafe { fmi2GetReal(self.c, &vr(name), 1, &mut v) },
            fmi2OK,
            "get {name}: {}",
            self.last_message()
        );
        v
    }

    pub fn integer(&self, name: &str) -> i32 {
        let mut v = -1;
        assert_eq!(
            unsafe { fmi2GetInteger(self.c, &vr(name), 1, &mut v) },
            fmi2OK,
            "get {name}"
        );
        v
    }

    pub fn boolean(&self, name: &str) -> bool {
        let mut v = -1;
        assert_eq!(
            unsafe { fmi2GetBoolean(self.c, &vr(name), 1, &mut v) },
            fmi2OK,
            "get {name}"
        );
        v != fmi2False
    }

    pub fn string(&self, name: &str) -> String {
        let mut p: fmi2String = std::ptr::null();
        assert_eq!(
            unsafe { fmi2GetString(self.c, &vr(name), 1, &mut p) },
            fmi2OK,
            "get {name}"
        );
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }

    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { fmi2DoStep(self.c, t, h, fmi2True) }
    }

    /// Every Real/Integer/Boolean output, Integer and Boolean as f64 (`valid` at
    /// [`valid_index`]).
    pub fn outputs(&self) -> Vec<f64> {
        let mut out: Vec<f64> = real_outputs().iter().map(|n| self.real(n)).collect();
        out.push(self.integer("segment") as f64);
        out.push(if self.boolean("valid") { 1.0 } else { 0.0 });
        out.push(if self.boolean("tableMismatch") {
            1.0
        } else {
            0.0
        });
        out
    }

    pub fn serialize(&self) -> Vec<u8> {
        unsafe {
            let mut state: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(
                fmi2GetFMUstate(self.c, &mut state),
                fmi2OK,
                "{}",
                self.last_message()
            );
            let mut size = 0usize;
            assert_eq!(fmi2SerializedFMUstateSize(self.c, state, &mut size), fmi2OK);
            let mut bytes = vec![0u8; size];
            assert_eq!(
                fmi2SerializeFMUstate(self.c, state, bytes.as_mut_ptr() as *mut fmi2Byte, size),
                fmi2OK
            );
            assert_eq!(fmi2FreeFMUstate(self.c, &mut state), fmi2OK);
            assert!(state.is_null(), "fmi2FreeFMUstate must clear the pointer");
            bytes
        }
    }

    /// Deserializes and applies; returns the first failing status.
    pub fn restore(&self, bytes: &[u8]) -> fmi2Status {
        unsafe {
            let mut state: fmi2FMUstate = std::ptr::null_mut();
            let s = fmi2DeSerializeFMUstate(
                self.c,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut state,
            );
            if s != fmi2OK {
                return s;
            }
            let s = fmi2SetFMUstate(self.c, state);
            fmi2FreeFMUstate(self.c, &mut state);
            s
        }
    }
}

pub use test_kit::fmi::{input_names, real_outputs};

/// Kinematically consistent steady cornering at `speed` [m/s] and front wheel angle
/// `delta` [rad], in [`input_names`] order, for the default vehicle (wheelbase 2.6 m,
/// r = 0.354 m, rack ratio 8 rad/m, pinion 7.8 mm, gearbox 16.5) and a rack force of
/// 60 kN/rad * delta.
pub fn cornering(speed: f64, delta: f64) -> Vec<f64> {
    let wheelbase = 2.6;
    let yaw_rate = speed * delta / wheelbase;
    let a_y = speed * yaw_rate;
    let omega = speed / 0.354;
    let rack = delta / 8.0;
    let motor_angle = rack / 0.0078 * 16.5;
    let motor_torque = 60_000.0 * delta * 0.0078 / 16.5;
    vec![
        delta,
        speed,
        0.0,
        a_y,
        yaw_rate,
        0.0,
        omega,
        omega,
        omega,
        omega,
        motor_angle,
        rack,
        motor_torque,
    ]
}

/// The test manoeuvre: piecewise-constant inputs that change every 50 ms, sweeping the
/// steering through all three segments (0.02, 0.05, 0.09 rad) at 20 m/s.
pub fn manoeuvre(t: f64) -> Vec<f64> {
    let k = (t / 0.05 + 1e-9).floor() as i64;
    let delta = [0.02, 0.05, 0.09, 0.05][(k / 5).rem_euclid(4) as usize];
    cornering(20.0, delta)
}

/// Runs `steps` of the manoeuvre with communication steps `h(i)`, setting the inputs
/// at the start of each step; returns the outputs after each step and the end time.
pub fn run(f: &Fmu, t0: f64, steps: usize, h: impl Fn(usize) -> f64) -> (Vec<Vec<f64>>, f64) {
    run_sampled(f, t0, steps, h, false)
}

/// As [`run`], but the host sets the inputs only when the manoeuvre's 50 ms sample changed
/// and holds them in between (`held`), or at every step.
pub fn run_sampled(
    f: &Fmu,
    t0: f64,
    steps: usize,
    h: impl Fn(usize) -> f64,
    held: bool,
) -> (Vec<Vec<f64>>, f64) {
    let mut t = t0;
    let mut trace = Vec::with_capacity(steps);
    let mut last: Option<Vec<f64>> = None;
    for i in 0..steps {
        let sample = manoeuvre(t);
        if !held || last.as_ref() != Some(&sample) {
            assert_eq!(f.set_reals(&input_names(), &sample), fmi2OK);
            last = Some(sample);
        }
        let hi = h(i);
        assert_eq!(
            f.do_step(t, hi),
            fmi2OK,
            "step at {t}: {}",
            f.last_message()
        );
        t += hi;
        trace.push(f.outputs());
    }
    (trace, t)
}

/// Where `valid` stands in [`Fmu::outputs`]: after the Real outputs and `segment`.
pub fn valid_index() -> usize {
    real_outputs().len() + 1
}
