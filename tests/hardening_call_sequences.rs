//! Hostile FMI call sequences: proptest drives random sequences of the exported
//! fmi2* functions — wrong order, repeats, after terminate, NULL pointers, random value
//! references and nvr, step sizes 0 / negative / NaN / huge, FMU states — against a
//! model of the FMI 2.0 CS state machine.
//!
//! Per call: never fmi2Fatal (that would be a caught panic) or fmi2Discard/Pending; a call
//! the state machine forbids is fmi2Error with "not allowed in state"; every fmi2Error
//! comes with an fmi2Error log line; readable outputs are finite and μ within
//! [muMin, muMax]. Per sequence: the instance still resets, initializes, steps and frees.
//!
//! Calling into a freed instance, or passing a dangling FMUstate, is undefined behaviour
//! on the host's side (FMI 2.0.x §2.1.6): a C API cannot detect it, so it is not generated.
//!
//! Size: `RAE_FUZZ_CASES` sequences (default 3000 in CI, 100000 with `RAE_LONG=1`) from seed
//! `RAE_FUZZ_SEED` (default 5), each of up to 60 calls.

mod fmi_support;
mod hardening_support;

use std::ffi::CString;
use std::os::raw::c_char;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::time::Instant;

use fmi_support::*;
use hardening_support::{report, size};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use RoadAdhesionEstimator::fmi2::api::*;
use RoadAdhesionEstimator::fmi2::types::*;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum St {
    Instantiated,
    Init,
    Step,
    Terminated,
}

/// How a value-reference array is passed.
#[derive(Clone, Debug)]
enum Arr {
    /// `vrs` as given, values array of the same length.
    Exact(Vec<u32>),
    /// NULL vr array with nvr > 0.
    NullVr(usize),
    /// NULL value array with nvr > 0.
    NullValue(Vec<u32>),
    /// nvr = 0 with both arrays NULL (legal).
    Empty,
}

#[derive(Clone, Debug)]
enum Op {
    Setup(f64),
    Enter,
    Exit,
    Terminate,
    Reset,
    /// Communication point: the FMU's own time plus `dt_offset`, step size `h`.
    DoStep {
        dt_offset: f64,
        h: f64,
    },
    SetReal(Arr, f64),
    SetInteger(Arr, i32),
    SetBoolean(Arr, i32),
    SetString(Arr, usize),
    GetReal(Arr),
    GetInteger(Arr),
    GetBoolean(Arr),
    GetString(Arr),
    GetState(usize),
    SetState(Option<usize>),
    FreeState(usize),
    /// Serialize state slot `from` and deserialize into slot `to`; `cut` bytes dropped.
    Roundtrip {
        from: usize,
        to: usize,
        cut: usize,
    },
    Status(i32),
    DebugLogging(usize),
    ModelExchange(usize),
    NullInstance(usize),
}

const SLOTS: usize = 3;
const STRINGS: &[&str] = &[
    "",
    "rack_table.json",
    "/nonexistent/t.json",
    "file://remote/x.json",
    "bad%zz.json",
    "\u{1F600}.json",
];
const CATEGORIES: &[&str] = &[
    "logEvents",
    "logStatusWarning",
    "logStatusError",
    "logStatusFatal",
    "logAll",
    "logBogus",
];

/// Reals a host might send: special values and the interesting ranges.
fn real() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -0.1..0.1f64,
        2 => -50.0..50.0f64,
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
        1 => Just(-1e300),
        1 => Just(f64::MIN_POSITIVE),
        1 => any::<f64>(),
    ]
}

/// Communication step sizes. Mid-size steps (1 s..1e5 s) are legal but only slow, so
/// they are left out to keep the run within its budget; ≥ 1e6 s must be refused.
fn step_size() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => 1e-4..0.05f64,
        1 => Just(0.0),
        1 => Just(-0.001),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-f64::INFINITY),
        1 => Just(1e300),
        1 => 1e6..1e12f64,
        1 => Just(f64::MIN_POSITIVE),
    ]
}

/// Value references: the real ones (0..13 inputs, 100..111 outputs, 1000..1050 params,
/// 2000 string) and unknown ones.
fn any_vr() -> impl Strategy<Value = u32> {
    prop_oneof![
        0u32..13,
        100u32..111,
        1000u32..1050,
        Just(2000u32),
        13u32..100,
        Just(u32::MAX),
        any::<u32>()
    ]
}

fn arr() -> impl Strategy<Value = Arr> {
    prop_oneof![
        6 => prop::collection::vec(any_vr(), 1..4).prop_map(Arr::Exact),
        1 => (1usize..4).prop_map(Arr::NullVr),
        1 => prop::collection::vec(any_vr(), 1..4).prop_map(Arr::NullValue),
        1 => Just(Arr::Empty),
    ]
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        2 => real().prop_map(Op::Setup),
        3 => Just(Op::Enter),
        3 => Just(Op::Exit),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
        8 => (prop_oneof![4 => Just(0.0), 1 => real()], step_size()).prop_map(|(dt_offset, h)| Op::DoStep { dt_offset, h }),
        5 => (arr(), real()).prop_map(|(a, v)| Op::SetReal(a, v)),
        1 => (arr(), any::<i32>()).prop_map(|(a, v)| Op::SetInteger(a, v)),
        1 => (arr(), prop_oneof![Just(0), Just(1), any::<i32>()]).prop_map(|(a, v)| Op::SetBoolean(a, v)),
        1 => (arr(), 0..STRINGS.len()).prop_map(|(a, v)| Op::SetString(a, v)),
        3 => arr().prop_map(Op::GetReal),
        1 => arr().prop_map(Op::GetInteger),
        1 => arr().prop_map(Op::GetBoolean),
        1 => arr().prop_map(Op::GetString),
        2 => (0..SLOTS).prop_map(Op::GetState),
        2 => prop::option::weighted(0.8, 0..SLOTS).prop_map(Op::SetState),
        1 => (0..SLOTS).prop_map(Op::FreeState),
        2 => (0..SLOTS, 0..SLOTS, prop_oneof![3 => Just(0usize), 1 => 1usize..400]).prop_map(|(from, to, cut)| Op::Roundtrip { from, to, cut }),
        1 => (-1i32..6).prop_map(Op::Status),
        1 => (0..CATEGORIES.len()).prop_map(Op::DebugLogging),
        1 => (0usize..6).prop_map(Op::ModelExchange),
        1 => (0usize..4).prop_map(Op::NullInstance),
    ]
}

/// What the model expects of a call: may it run in this state?
fn allowed(op: &Op, s: St) -> bool {
    use St::*;
    match op {
        Op::Setup(_) | Op::Enter => s == Instantiated,
        Op::Exit => s == Init,
        Op::DoStep { .. } | Op::Terminate => s == Step,
        Op::SetReal(..) | Op::SetInteger(..) | Op::SetBoolean(..) | Op::SetString(..) => {
            s != Terminated
        }
        Op::GetReal(_) | Op::GetInteger(_) | Op::GetBoolean(_) | Op::GetString(_) => {
            s != Instantiated
        }
        Op::Status(_) => matches!(s, Step | Terminated),
        // Reset, the FMU-state functions and logging are allowed in every (non-fatal) state.
        _ => true,
    }
}

/// The sequence's world: the instance, the model's state, and the FMU-state slots with
/// the machine state each one holds.
struct World {
    f: Fmu,
    state: St,
    slots: [(fmi2FMUstate, Option<St>); SLOTS],
    /// The FMU's communication time, read back after every call.
    time: f64,
}

struct Arrays {
    vrs: Vec<u32>,
    nvr: usize,
    vr_null: bool,
    value_null: bool,
}

fn arrays(a: &Arr) -> Arrays {
    match a {
        Arr::Exact(v) => Arrays {
            vrs: v.clone(),
            nvr: v.len(),
            vr_null: false,
            value_null: false,
        },
        Arr::NullVr(n) => Arrays {
            vrs: vec![0; *n],
            nvr: *n,
            vr_null: true,
            value_null: false,
        },
        Arr::NullValue(v) => Arrays {
            vrs: v.clone(),
            nvr: v.len(),
            vr_null: false,
            value_null: true,
        },
        Arr::Empty => Arrays {
            vrs: vec![],
            nvr: 0,
            vr_null: true,
            value_null: true,
        },
    }
}

fn ptr_or_null<T>(p: *const T, null: bool) -> *const T {
    if null {
        std::ptr::null()
    } else {
        p
    }
}

fn mut_or_null<T>(p: *mut T, null: bool) -> *mut T {
    if null {
        std::ptr::null_mut()
    } else {
        p
    }
}

impl World {
    fn new() -> World {
        World {
            f: new_fmu(),
            state: St::Instantiated,
            slots: [(std::ptr::null_mut(), None); SLOTS],
            time: 0.0,
        }
    }

    /// Issues one call and returns its status.
    unsafe fn call(&mut self, op: &Op) -> fmi2Status {
        let c = self.f.c;
        match op {
            Op::Setup(t) => fmi2SetupExperiment(c, fmi2False, 0.0, *t, fmi2False, 0.0),
            Op::Enter => fmi2EnterInitializationMode(c),
            Op::Exit => fmi2ExitInitializationMode(c),
            Op::Terminate => fmi2Terminate(c),
            Op::Reset => fmi2Reset(c),
            Op::DoStep { dt_offset, h } => fmi2DoStep(c, self.time + dt_offset, *h, fmi2True),
            Op::SetReal(a, v) => {
                let a = arrays(a);
                let values = vec![*v; a.nvr];
                fmi2SetReal(
                    c,
                    ptr_or_null(a.vrs.as_ptr(), a.vr_null),
                    a.nvr,
                    ptr_or_null(values.as_ptr(), a.value_null),
                )
            }
            Op::SetInteger(a, v) => {
                let a = arrays(a);
                let values = vec![*v; a.nvr];
                fmi2SetInteger(
                    c,
                    ptr_or_null(a.vrs.as_ptr(), a.vr_null),
                    a.nvr,
                    ptr_or_null(values.as_ptr(), a.value_null),
                )
            }
            Op::SetBoolean(a, v) => {
                let a = arrays(a);
                let values = vec![*v; a.nvr];
                fmi2SetBoolean(
                    c,
                    ptr_or_null(a.vrs.as_ptr(), a.vr_null),
                    a.nvr,
                    ptr_or_null(values.as_ptr(), a.value_null),
                )
            }
            Op::SetString(a, k) => {
                let a = arrays(a);
                let s = CString::new(STRINGS[*k]).unwrap();
                let values: Vec<*const c_char> = vec![s.as_ptr(); a.nvr];
                fmi2SetString(
                    c,
                    ptr_or_null(a.vrs.as_ptr(), a.vr_null),
                    a.nvr,
                    ptr_or_null(values.as_ptr(), a.value_null),
                )
            }
            Op::GetReal(a) => {
                let a = arrays(a);
                let mut values = vec![0.0; a.nvr];
                fmi2GetReal(
                    c,
                    ptr_or_null(a.vrs.as_ptr(), a.vr_null),
                    a.nvr,
                    mut_or_null(values.as_mut_ptr(), a.value_null),
                )
            }
            Op::GetInteger(a) => {
                let a = arrays(a);
                let mut values = vec![0; a.nvr];
                fmi2GetInteger(
                    c,
                    ptr_or_null(a.vrs.as_ptr(), a.vr_null),
                    a.nvr,
                    mut_or_null(values.as_mut_ptr(), a.value_null),
                )
            }
            Op::GetBoolean(a) => {
                let a = arrays(a);
                let mut values = vec![0; a.nvr];
                fmi2GetBoolean(
                    c,
                    ptr_or_null(a.vrs.as_ptr(), a.vr_null),
                    a.nvr,
                    mut_or_null(values.as_mut_ptr(), a.value_null),
                )
            }
            Op::GetString(a) => {
                let a = arrays(a);
                let mut values: Vec<fmi2String> = vec![std::ptr::null(); a.nvr];
                let s = fmi2GetString(
                    c,
                    ptr_or_null(a.vrs.as_ptr(), a.vr_null),
                    a.nvr,
                    mut_or_null(values.as_mut_ptr(), a.value_null),
                );
                if s == fmi2OK && !a.value_null {
                    // The returned strings must be readable C strings.
                    for p in values {
                        assert!(!p.is_null());
                        let _ = std::ffi::CStr::from_ptr(p).to_bytes().len();
                    }
                }
                s
            }
            Op::GetState(k) => fmi2GetFMUstate(c, &mut self.slots[*k].0),
            Op::SetState(k) => {
                fmi2SetFMUstate(c, k.map_or(std::ptr::null_mut(), |k| self.slots[k].0))
            }
            Op::FreeState(k) => fmi2FreeFMUstate(c, &mut self.slots[*k].0),
            Op::Roundtrip { from, to, cut } => {
                let mut size = 0usize;
                let s = fmi2SerializedFMUstateSize(c, self.slots[*from].0, &mut size);
                if s != fmi2OK {
                    return s;
                }
                let mut buf = vec![0 as fmi2Byte; size];
                let s = fmi2SerializeFMUstate(c, self.slots[*from].0, buf.as_mut_ptr(), size);
                assert_eq!(s, fmi2OK, "serializing a live state with its own size");
                buf.truncate(size.saturating_sub(*cut));
                fmi2DeSerializeFMUstate(c, buf.as_ptr(), buf.len(), &mut self.slots[*to].0)
            }
            Op::Status(kind) => {
                let (mut st, mut r, mut b, mut i) = (fmi2OK, 0.0, 0, 0);
                let mut sp: fmi2String = std::ptr::null();
                match kind.rem_euclid(5) {
                    0 => fmi2GetStatus(c, *kind, &mut st),
                    1 => fmi2GetRealStatus(c, *kind, &mut r),
                    2 => fmi2GetBooleanStatus(c, *kind, &mut b),
                    3 => fmi2GetIntegerStatus(c, *kind, &mut i),
                    _ => fmi2GetStringStatus(c, *kind, &mut sp),
                }
            }
            Op::DebugLogging(k) => {
                // Never switches errors off: every error must stay visible to the check.
                let name = CString::new(CATEGORIES[*k]).unwrap();
                let p = [name.as_ptr()];
                fmi2SetDebugLogging(c, fmi2True, 1, p.as_ptr())
            }
            Op::ModelExchange(k) => {
                let mut x = [0.0; 2];
                let mut b = 0;
                match k {
                    0 => fmi2EnterEventMode(c),
                    1 => fmi2SetTime(c, 1.0),
                    2 => fmi2GetDerivatives(c, x.as_mut_ptr(), 2),
                    3 => fmi2CompletedIntegratorStep(c, fmi2True, &mut b, &mut b),
                    4 => fmi2CancelStep(c),
                    _ => fmi2GetDirectionalDerivative(
                        c,
                        std::ptr::null(),
                        0,
                        std::ptr::null(),
                        0,
                        std::ptr::null(),
                        std::ptr::null_mut(),
                    ),
                }
            }
            Op::NullInstance(k) => {
                let null = std::ptr::null_mut();
                let mut v = 0.0;
                match k {
                    0 => fmi2DoStep(null, 0.0, 0.001, fmi2True),
                    1 => fmi2GetReal(null, &100, 1, &mut v),
                    2 => fmi2Terminate(null),
                    _ => {
                        fmi2FreeInstance(null);
                        fmi2Error
                    }
                }
            }
        }
    }

    /// The model's transition after a call with status `s`.
    fn advance(&mut self, op: &Op, s: fmi2Status) {
        let ok = matches!(s, fmi2OK | fmi2Warning);
        match op {
            Op::Enter if ok => self.state = St::Init,
            Op::Exit if ok => self.state = St::Step,
            Op::Terminate if ok => self.state = St::Terminated,
            Op::Reset if ok => self.state = St::Instantiated,
            Op::GetState(k) if ok => self.slots[*k].1 = Some(self.state),
            Op::SetState(Some(k)) if ok => {
                self.state = self.slots[*k].1.expect("a restored state was recorded")
            }
            Op::FreeState(k) if ok => self.slots[*k].1 = None,
            Op::Roundtrip { from, to, .. } if ok => self.slots[*to].1 = self.slots[*from].1,
            _ => {}
        }
        // Where the next step must start, so that most generated steps are in time.
        if matches!(self.state, St::Step | St::Terminated) {
            unsafe { fmi2GetRealStatus(self.f.c, fmi2LastSuccessfulTime, &mut self.time) };
        }
    }

    /// Outputs readable in this state are finite and μ is within its clamp.
    fn check_outputs(&self) -> Result<(), TestCaseError> {
        if self.state == St::Instantiated {
            return Ok(());
        }
        let names: Vec<u32> = real_outputs()
            .iter()
            .chain(["muMin", "muMax"].iter())
            .map(|n| vr(n))
            .collect();
        let mut v = vec![0.0; names.len()];
        let s = unsafe { fmi2GetReal(self.f.c, names.as_ptr(), names.len(), v.as_mut_ptr()) };
        if s != fmi2OK {
            // Legal only with a logged reason (e.g. a bad rackTableFile in init mode).
            prop_assert_eq!(s, fmi2Error);
            prop_assert!(self
                .f
                .messages()
                .last()
                .is_some_and(|l| l.status == fmi2Error));
            return Ok(());
        }
        prop_assert!(v.iter().all(|x| x.is_finite()), "non-finite output {:?}", v);
        let (mu, lo, hi) = (v[0], v[v.len() - 2], v[v.len() - 1]);
        prop_assert!(mu >= lo && mu <= hi, "mu {} outside [{}, {}]", mu, lo, hi);
        Ok(())
    }

    fn free_slots(&mut self) {
        for slot in &mut self.slots {
            unsafe { assert_eq!(fmi2FreeFMUstate(self.f.c, &mut slot.0), fmi2OK) };
        }
    }
}

/// Calls issued, calls answered OK/Warning, and successful steps, over all sequences.
static CALLS: AtomicUsize = AtomicUsize::new(0);
static ACCEPTED: AtomicUsize = AtomicUsize::new(0);
static STEPS_OK: AtomicUsize = AtomicUsize::new(0);

/// `initialized`: start from step-complete mode, so that most sequences exercise stepping.
fn run_sequence(initialized: bool, ops: &[Op]) -> Result<(), TestCaseError> {
    let mut w = World::new();
    if initialized {
        prop_assert_eq!(w.f.init(), fmi2OK);
        w.state = St::Step;
    }
    for (i, op) in ops.iter().enumerate() {
        let before = w.f.messages().len();
        let expect_allowed = allowed(op, w.state);
        let time_before = w.time;
        let s = unsafe { w.call(op) };
        let log = w.f.messages();
        let new_lines = &log[before.min(log.len())..];
        CALLS.fetch_add(1, Relaxed);
        if matches!(s, fmi2OK | fmi2Warning) {
            ACCEPTED.fetch_add(1, Relaxed);
            if let Op::DoStep { .. } = op {
                STEPS_OK.fetch_add(1, Relaxed);
            }
        }
        prop_assert!(
            matches!(s, fmi2OK | fmi2Warning | fmi2Error),
            "call {} {:?}: status {:?}, log {:?}",
            i,
            op,
            s,
            new_lines
        );
        if let Op::NullInstance(_) = op {
            prop_assert_eq!(s, fmi2Error);
            continue;
        }
        if !expect_allowed {
            prop_assert_eq!(
                s,
                fmi2Error,
                "call {} {:?} in {:?} must be refused",
                i,
                op,
                w.state
            );
            prop_assert!(
                new_lines
                    .iter()
                    .any(|l| l.message.contains("not allowed in state")),
                "call {} {:?}: {:?}",
                i,
                op,
                new_lines
            );
        }
        if s == fmi2Error {
            prop_assert!(
                new_lines.iter().any(|l| l.status == fmi2Error
                    && l.category == "logStatusError"
                    && !l.message.is_empty()),
                "call {} {:?} returned fmi2Error without an error log line: {:?}",
                i,
                op,
                new_lines
            );
        }
        if let Op::DoStep { dt_offset, h } = op {
            // A step of 1e6 s is 1e7..1e10 ticks (internalStepSize 0.1..10 ms^-1): refused.
            // Measured as the step's effective length at t: near t = 1e300 it is round-off.
            let t = time_before + dt_offset;
            if (t + h) - t >= 1e6 || !h.is_finite() || *h <= 0.0 {
                prop_assert_eq!(s, fmi2Error, "step of {} s at t = {} must be refused", h, t);
            }
        }
        w.advance(op, s);
        w.check_outputs()?;
        w.f.clear_log();
    }
    w.free_slots();
    // Still usable after anything: reset, initialize, step.
    unsafe {
        prop_assert_eq!(fmi2Reset(w.f.c), fmi2OK, "{}", w.f.last_message());
        prop_assert_eq!(w.f.init(), fmi2OK, "{}", w.f.last_message());
        prop_assert_eq!(w.f.do_step(0.0, 0.01), fmi2OK, "{}", w.f.last_message());
    }
    w.check_outputs()?;
    drop(w); // fmi2FreeInstance
    Ok(())
}

#[test]
fn random_call_sequences_never_crash_and_every_error_is_logged() {
    let cases = std::env::var("RAE_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| size(3000, 100_000) as u32);
    let seed: u64 = std::env::var("RAE_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(5);
    let mut seed_bytes = [0u8; 32];
    seed_bytes[..8].copy_from_slice(&seed.to_le_bytes());
    let config = Config {
        cases,
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..Config::default()
    };
    let mut runner = TestRunner::new_with_rng(
        config,
        TestRng::from_seed(RngAlgorithm::ChaCha, &seed_bytes),
    );
    let start = Instant::now();
    let result = runner.run(
        &(any::<bool>(), prop::collection::vec(op(), 1..60)),
        |(init, ops)| run_sequence(init, &ops),
    );
    report(
        start,
        &format!(
            "{cases} random call sequences (seed {seed}): {} calls, {} accepted, {} successful steps",
            CALLS.load(Relaxed),
            ACCEPTED.load(Relaxed),
            STEPS_OK.load(Relaxed)
        ),
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}

/// A step that would run more ticks than a host could wait for is refused up front, not
/// executed: 1e6 s at 1 ms would be 1e9 ticks (hours of CPU), 1e300 s never ends.
#[test]
fn a_huge_step_is_refused_instead_of_hanging() {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let f = Fmu::initialized();
        let statuses: Vec<fmi2Status> = [1e6, 1e300, f64::MAX]
            .iter()
            .map(|&h| f.do_step(0.0, h))
            .collect();
        let logged = f.last_message();
        let still_steps = f.do_step(0.0, 0.001);
        tx.send((statuses, logged, still_steps)).unwrap();
    });
    // 10 s: the refusal is immediate; the bug it guards against runs for hours.
    let (statuses, logged, still_steps) = rx
        .recv_timeout(std::time::Duration::from_secs(10))
        .expect("fmi2DoStep with a huge step size did not return within 10 s");
    assert_eq!(statuses, vec![fmi2Error; 3]);
    assert!(logged.contains("ticks"), "the refusal says why: {logged}");
    assert_eq!(still_steps, fmi2OK, "the refused step changed nothing");
}
