//! The step cost of two FMU builds side by side, in one process: `tools/profile/step_cost_vs_baseline.sh`
//! (or `cargo bench --bench step_cost_vs_baseline` with `RAE_BENCH_BASELINE` and
//! `RAE_BENCH_CURRENT` set to unzipped FMUs).
//!
//! Both libraries are loaded with dlopen and driven through their exported C functions
//! exactly as an importer calls them: setReal of the 13 inputs (by name, from each FMU's own
//! modelDescription.xml), fmi2DoStep(1 ms), getReal of its Real outputs. Both get the same
//! inputs, those of the criterion benches (`test_kit::bench`: 50 km/h, μ 0.8, `sim` noise,
//! 1000 samples cycled after a 1000-sample warm-up), at 2.3° (AUKF segment) and 5.7° (rack
//! segment). Batches of 1000 steps alternate between the two libraries, the order swapped
//! every round, so that a change of machine load hits both alike; the result is the median
//! over the rounds of the per-round ratio current / baseline, of wall and of thread CPU time.
//!
//! `RAE_BENCH_COUNT=<label>:<aukf|rack>:<steps>` runs only that library and case for that many
//! steps after the warm-up (for callgrind: the difference of two counts is the per-step
//! instruction count, independent of the load).

use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int, c_void};
use std::time::Instant;

use test_kit::bench;
use test_kit::fmi::input_names;
use test_kit::host::input_values;
use RoadAdhesionEstimator::fmi2::types::*;

/// Steps per timed batch (one pass over the bench's sample cycle).
const BATCH: usize = 1000;
/// Rounds (one batch of each library per round) unless `RAE_BENCH_ROUNDS` says otherwise.
const ROUNDS: usize = 200;
/// |δ| of the AUKF and rack segments (as the criterion benches).
const CASES: [(&str, f64); 2] = [("aukf", bench::DELTA_AUKF), ("rack", bench::DELTA_RACK)];

type Instantiate = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
type SetupExperiment =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, f64, f64, fmi2Boolean, f64) -> fmi2Status;
type Component = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
type Free = unsafe extern "C" fn(fmi2Component);
type Reals = unsafe extern "C" fn(fmi2Component, *const u32, usize, *const f64) -> fmi2Status;
type RealsOut = unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut f64) -> fmi2Status;
type DoStep = unsafe extern "C" fn(fmi2Component, f64, f64, fmi2Boolean) -> fmi2Status;

const RTLD_NOW: c_int = 2;
extern "C" {
    fn dlopen(file: *const c_char, mode: c_int) -> *mut c_void;
    fn dlsym(handle: *mut c_void, name: *const c_char) -> *mut c_void;
    fn dlerror() -> *mut c_char;
}

unsafe extern "C" fn quiet(
    _env: *mut c_void,
    _name: fmi2String,
    _status: fmi2Status,
    _category: fmi2String,
    _message: fmi2String,
) {
}

/// The variables of a modelDescription.xml this bench needs: (name, value reference,
/// causality, type element) of every ScalarVariable, and the GUID.
fn model_description(xml: &str) -> (String, Vec<(String, u32, String, String)>) {
    let attr = |tag: &str, key: &str| -> Option<String> {
        let at = tag.find(&format!(" {key}=\""))? + key.len() + 3;
        Some(tag[at..at + tag[at..].find('"')?].to_string())
    };
    let root = xml
        .find("<fmiModelDescription")
        .expect("fmiModelDescription");
    let guid = attr(&xml[root..], "guid").expect("guid");
    let mut vars = Vec::new();
    for chunk in xml.split("<ScalarVariable").skip(1) {
        let head = &chunk[..chunk.find('>').expect("ScalarVariable tag")];
        let ty = chunk[head.len()..]
            .trim_start_matches(|c: char| c == '>' || c.is_whitespace())
            .trim_start_matches('<')
            .split(|c: char| !c.is_alphanumeric())
            .next()
            .unwrap_or_default()
            .to_string();
        vars.push((
            attr(head, "name").expect("name"),
            attr(head, "valueReference")
                .and_then(|v| v.parse().ok())
                .expect("valueReference"),
            attr(head, "causality").unwrap_or_else(|| "local".into()),
            ty,
        ));
    }
    (guid, vars)
}

/// The function `name` of a loaded library, as the function pointer type `F`.
///
/// # Safety
/// `F` must be the symbol's C signature.
unsafe fn symbol<F: Copy>(handle: *mut c_void, label: &str, name: &str) -> F {
    let n = CString::new(name).unwrap();
    let p = dlsym(handle, n.as_ptr());
    assert!(!p.is_null(), "{label}: no symbol {name}");
    std::mem::transmute_copy::<*mut c_void, F>(&p)
}

/// One unzipped FMU's library, loaded and instantiated.
struct Library {
    label: String,
    handle: *mut c_void,
    c: fmi2Component,
    set_real: Reals,
    get_real: RealsOut,
    do_step: DoStep,
    terminate: Component,
    free: Free,
    inputs: Vec<u32>,
    outputs: Vec<u32>,
    values: Vec<f64>,
    time: f64,
    _callbacks: Box<fmi2CallbackFunctions>,
}

impl Library {
    fn load(label: &str, dir: &str) -> Library {
        let xml = std::fs::read_to_string(format!("{dir}/modelDescription.xml"))
            .unwrap_or_else(|e| panic!("{dir}/modelDescription.xml: {e}"));
        let (guid, vars) = model_description(&xml);
        let so = CString::new(format!("{dir}/binaries/linux64/RoadAdhesionEstimator.so")).unwrap();
        unsafe {
            let handle = dlopen(so.as_ptr(), RTLD_NOW);
            assert!(
                !handle.is_null(),
                "dlopen {so:?}: {:?}",
                CStr::from_ptr(dlerror())
            );
            let instantiate: Instantiate = symbol(handle, label, "fmi2Instantiate");
            let setup: SetupExperiment = symbol(handle, label, "fmi2SetupExperiment");
            let enter: Component = symbol(handle, label, "fmi2EnterInitializationMode");
            let exit: Component = symbol(handle, label, "fmi2ExitInitializationMode");
            let callbacks = Box::new(fmi2CallbackFunctions {
                logger: Some(test_kit::fmi::logger(quiet)),
                allocateMemory: None,
                freeMemory: None,
                stepFinished: None,
                componentEnvironment: std::ptr::null_mut(),
            });
            let name = CString::new(label).unwrap();
            let guid = CString::new(guid).unwrap();
            let resources = CString::new(format!("file://{dir}/resources")).unwrap();
            let c = instantiate(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                fmi2False,
                fmi2False,
            );
            assert!(!c.is_null(), "{label}: fmi2Instantiate failed");
            assert_eq!(
                setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                fmi2Status::fmi2OK
            );
            assert_eq!(enter(c), fmi2Status::fmi2OK);
            assert_eq!(exit(c), fmi2Status::fmi2OK, "{label}: initialisation");
            let vr = |n: &str| {
                vars.iter()
                    .find(|v| v.0 == n && v.2 == "input")
                    .unwrap_or_else(|| panic!("{label}: no input {n}"))
                    .1
            };
            let inputs = input_names().iter().map(|n| vr(n)).collect();
            let outputs: Vec<u32> = vars
                .iter()
                .filter(|v| v.2 == "output" && v.3 == "Real")
                .map(|v| v.1)
                .collect();
            Library {
                label: label.to_string(),
                handle,
                c,
                set_real: symbol(handle, label, "fmi2SetReal"),
                get_real: symbol(handle, label, "fmi2GetReal"),
                do_step: symbol(handle, label, "fmi2DoStep"),
                terminate: symbol(handle, label, "fmi2Terminate"),
                free: symbol(handle, label, "fmi2FreeInstance"),
                values: vec![0.0; outputs.len()],
                inputs,
                outputs,
                time: 0.0,
                _callbacks: callbacks,
            }
        }
    }

    /// setReal(inputs) → fmi2DoStep(1 ms) → getReal(Real outputs).
    fn step(&mut self, u: &[f64; 13]) -> fmi2Status {
        unsafe {
            let s = (self.set_real)(self.c, self.inputs.as_ptr(), self.inputs.len(), u.as_ptr());
            let s = s.max((self.do_step)(self.c, self.time, bench::DT, fmi2True));
            self.time += bench::DT;
            s.max((self.get_real)(
                self.c,
                self.outputs.as_ptr(),
                self.outputs.len(),
                self.values.as_mut_ptr(),
            ))
        }
    }

    fn run(&mut self, samples: &[[f64; 13]], steps: usize) {
        for k in 0..steps {
            let s = self.step(std::hint::black_box(&samples[k % samples.len()]));
            assert_eq!(s, fmi2Status::fmi2OK, "{}: step", self.label);
        }
        std::hint::black_box(&self.values);
    }
}

impl Drop for Library {
    fn drop(&mut self) {
        unsafe {
            (self.terminate)(self.c);
            (self.free)(self.c);
        }
    }
}

/// Wall and thread-CPU time per step [s] of one batch.
fn batch(lib: &mut Library, samples: &[[f64; 13]]) -> (f64, f64) {
    let (t0, c0) = (Instant::now(), bench::thread_cpu_seconds());
    lib.run(samples, BATCH);
    let n = BATCH as f64;
    (
        t0.elapsed().as_secs_f64() / n,
        (bench::thread_cpu_seconds() - c0) / n,
    )
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    x[x.len() / 2]
}

fn quartiles(mut x: Vec<f64>) -> (f64, f64) {
    x.sort_by(f64::total_cmp);
    (x[x.len() / 4], x[3 * x.len() / 4])
}

fn samples(delta: f64, seed: u64) -> Vec<[f64; 13]> {
    bench::drive(delta, bench::SIM_NOISE, BATCH, seed)
        .iter()
        .map(input_values)
        .collect()
}

fn main() {
    let (Ok(base_dir), Ok(cur_dir)) = (
        std::env::var("RAE_BENCH_BASELINE"),
        std::env::var("RAE_BENCH_CURRENT"),
    ) else {
        println!(
            "step_cost_vs_baseline: set RAE_BENCH_BASELINE and RAE_BENCH_CURRENT to unzipped \
             FMUs (tools/profile/step_cost_vs_baseline.sh does); skipped"
        );
        return;
    };
    let dirs = [("baseline", base_dir), ("current", cur_dir)];
    if let Ok(spec) = std::env::var("RAE_BENCH_COUNT") {
        let parts: Vec<&str> = spec.split(':').collect();
        let (label, case, steps) = (parts[0], parts[1], parts[2].parse().expect("steps"));
        let dir = &dirs.iter().find(|d| d.0 == label).expect("label").1;
        let delta = CASES.iter().find(|c| c.0 == case).expect("case").1;
        let mut lib = Library::load(label, dir);
        lib.run(&samples(delta, 1), BATCH);
        lib.run(&samples(delta, 2), steps);
        return;
    }
    let rounds = std::env::var("RAE_BENCH_ROUNDS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(ROUNDS);
    println!("step_cost_vs_baseline: {rounds} rounds of {BATCH} steps per library and case");
    for (case, delta) in CASES {
        let mut libs: Vec<Library> = dirs.iter().map(|(l, d)| Library::load(l, d)).collect();
        // dlopen returns the loaded object again for the same file: two copies are two loads.
        assert!(
            libs[0].handle != libs[1].handle || dirs[0].1 == dirs[1].1,
            "both FMUs resolved to one loaded library"
        );
        for lib in &mut libs {
            lib.run(&samples(delta, 1), BATCH);
        }
        let inputs = samples(delta, 2);
        let mut times = [vec![], vec![]];
        for r in 0..rounds {
            for k in [r % 2, 1 - r % 2] {
                times[k].push(batch(&mut libs[k], &inputs));
            }
        }
        let per = |k: usize, f: fn(&(f64, f64)) -> f64| times[k].iter().map(f).collect::<Vec<_>>();
        for (what, f) in [
            ("wall", (|t: &(f64, f64)| t.0) as fn(&(f64, f64)) -> f64),
            ("thread CPU", |t| t.1),
        ] {
            let ratios: Vec<f64> = per(1, f)
                .iter()
                .zip(per(0, f))
                .map(|(c, b)| c / b)
                .collect();
            let (q1, q3) = quartiles(ratios.clone());
            println!(
                "{case:>4} {what:>10}: baseline {:.3} us, current {:.3} us per step (medians); \
                 current / baseline {:.3} (median of {rounds} paired rounds, quartiles {q1:.3}-{q3:.3})",
                median(per(0, f)) * 1e6,
                median(per(1, f)) * 1e6,
                median(ratios),
            );
        }
    }
}
