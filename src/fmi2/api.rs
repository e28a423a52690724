//! The exported FMI 2.0 Co-Simulation functions: check the C arguments, catch panics,
//! and dispatch to [`Instance`]. Every body reads BEGIN (null/state check) → CALL →
//! END (status, log, panic → fmi2Fatal), via [`dispatch`].
//!
//! Model Exchange functions are exported too and refuse with a log line, since some
//! importers resolve every FMI 2.0 symbol whatever the FMU declares.
#![allow(non_snake_case, non_upper_case_globals, clippy::missing_safety_doc)]

use std::ffi::CStr;
use std::os::raw::{c_char, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};

use super::instance::{CallResult, Instance};
use super::logger::{Category, Logger};
use super::model_state::{self as inst, Mask};
use super::types::*;
use super::variables::VarType;

/// BEGIN → CALL → END for every function that takes an instance.
fn dispatch(
    c: fmi2Component,
    function: &str,
    mask: Mask,
    call: impl FnOnce(&mut Instance) -> CallResult,
) -> fmi2Status {
    if c.is_null() {
        return fmi2Status::fmi2Error; // no instance, so no logger to say why
    }
    // SAFETY: a non-null component is one fmi2Instantiate returned and the host has
    // not freed; FMI forbids concurrent calls on one instance.
    let instance = unsafe { &mut *(c as *mut Instance) };
    let result = catch_unwind(AssertUnwindSafe(|| {
        instance.check_state(function, mask)?;
        call(instance)
    }));
    match result {
        Ok(Ok(status)) => status,
        Ok(Err(msg)) => {
            instance
                .logger
                .log(Category::Error, &format!("{function}: {msg}"));
            fmi2Status::fmi2Error
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("unknown panic");
            instance.set_fatal();
            instance.logger.log(
                Category::Fatal,
                &format!("{function}: internal error: {what}"),
            );
            fmi2Status::fmi2Fatal
        }
    }
}

/// A C array of `n` elements; NULL is fine only when `n == 0` (hosts pass NULL for empty arrays).
unsafe fn array<'a, T>(ptr: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        Ok(&[])
    } else if ptr.is_null() {
        Err(format!("{what} is NULL with nvr = {n}"))
    } else {
        Ok(std::slice::from_raw_parts(ptr, n))
    }
}

unsafe fn array_mut<'a, T>(ptr: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        Ok(&mut [])
    } else if ptr.is_null() {
        Err(format!("{what} is NULL with nvr = {n}"))
    } else {
        Ok(std::slice::from_raw_parts_mut(ptr, n))
    }
}

unsafe fn c_str<'a>(ptr: fmi2String, what: &str) -> Result<&'a str, String> {
    if ptr.is_null() {
        return Err(format!("{what} is NULL"));
    }
    CStr::from_ptr(ptr)
        .to_str()
        .map_err(|_| format!("{what} is not UTF-8"))
}

fn unsupported(why: &'static str) -> impl FnOnce(&mut Instance) -> CallResult {
    move |_| Err(why.to_string())
}

const NOT_ME: &str = "not supported: this FMU implements Co-Simulation only";

// ---- inquiry, logging, creation ---------------------------------------------------

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    dispatch(c, "fmi2SetDebugLogging", inst::ANY, |i| {
        let names = array(categories, nCategories, "categories")?
            .iter()
            .map(|&p| c_str(p, "category"))
            .collect::<Result<Vec<_>, _>>()?;
        i.logger.set_debug_logging(loggingOn != fmi2False, &names)?;
        Ok(fmi2Status::fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let created = catch_unwind(|| {
        // FMI requires the callbacks; without them there is not even a logger to say why.
        let functions = functions.as_ref()?;
        let name = if instanceName.is_null() {
            c""
        } else {
            CStr::from_ptr(instanceName)
        };
        let logger = Logger::new(functions, name, loggingOn != fmi2False);
        let text = |p: fmi2String| {
            (!p.is_null()).then(|| CStr::from_ptr(p).to_string_lossy().into_owned())
        };
        let guid = text(fmuGUID);
        let location = text(fmuResourceLocation);
        Instance::new(logger, fmuType, guid.as_deref(), location.as_deref())
    });
    match created {
        Ok(Some(instance)) => Box::into_raw(Box::new(instance)) as fmi2Component,
        _ => std::ptr::null_mut(),
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if !c.is_null() {
        // SAFETY: the pointer came from fmi2Instantiate's Box::into_raw.
        let _ = catch_unwind(|| drop(Box::from_raw(c as *mut Instance)));
    }
}

// ---- lifecycle ----------------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _toleranceDefined: fmi2Boolean,
    _tolerance: fmi2Real,
    startTime: fmi2Real,
    _stopTimeDefined: fmi2Boolean,
    _stopTime: fmi2Real,
) -> fmi2Status {
    dispatch(c, "fmi2SetupExperiment", inst::M_SETUP_EXPERIMENT, |i| {
        i.setup_experiment(startTime)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    dispatch(c, "fmi2EnterInitializationMode", inst::M_ENTER_INIT, |i| {
        i.enter_initialization_mode()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    dispatch(c, "fmi2ExitInitializationMode", inst::M_EXIT_INIT, |i| {
        i.exit_initialization_mode()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    dispatch(c, "fmi2Terminate", inst::M_TERMINATE, |i| i.terminate())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    dispatch(c, "fmi2Reset", inst::NOT_FATAL, |i| i.reset())
}

// ---- getters and setters ------------------------------------------------------------

unsafe fn get_numbers<T>(
    c: fmi2Component,
    function: &str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    ty: VarType,
    convert: fn(f64) -> T,
) -> fmi2Status {
    dispatch(c, function, inst::M_GET, |i| {
        let vrs = array(vr, nvr, "vr")?;
        let out = array_mut(value, nvr, "value")?;
        for (slot, &r) in out.iter_mut().zip(vrs) {
            *slot = convert(i.get_number(r, ty)?);
        }
        Ok(fmi2Status::fmi2OK)
    })
}

unsafe fn set_numbers<T: Copy>(
    c: fmi2Component,
    function: &str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
    ty: VarType,
    convert: fn(T) -> f64,
) -> fmi2Status {
    dispatch(c, function, inst::M_SET, |i| {
        let vrs = array(vr, nvr, "vr")?;
        let values: Vec<f64> = array(value, nvr, "value")?
            .iter()
            .map(|&v| convert(v))
            .collect();
        i.set_numbers(vrs, &values, ty)
    })
}

/// fmi2Get<T> and fmi2Set<T> for a numeric type: C value <-> the instance's f64.
macro_rules! numeric_access {
    ($get:ident, $set:ident, $c:ty, $ty:ident, to_c: $to_c:expr, from_c: $from_c:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $c,
        ) -> fmi2Status {
            get_numbers(c, stringify!($get), vr, nvr, value, VarType::$ty, $to_c)
        }

        #[no_mangle]
        pub unsafe extern "C" fn $set(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $c,
        ) -> fmi2Status {
            set_numbers(c, stringify!($set), vr, nvr, value, VarType::$ty, $from_c)
        }
    };
}

numeric_access!(fmi2GetReal, fmi2SetReal, fmi2Real, Real, to_c: |x| x, from_c: |x| x);
numeric_access!(fmi2GetInteger, fmi2SetInteger, fmi2Integer, Integer, to_c: |x| x as fmi2Integer, from_c: |x| x as f64);
// Any non-zero fmi2Boolean is true.
numeric_access!(fmi2GetBoolean, fmi2SetBoolean, fmi2Boolean, Boolean,
    to_c: |x| if x != 0.0 { fmi2True } else { fmi2False }, from_c: |x| if x != fmi2False { 1.0 } else { 0.0 });

/// The returned pointers stay valid until the next call on this instance.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    dispatch(c, "fmi2GetString", inst::M_GET, |i| {
        let vrs = array(vr, nvr, "vr")?;
        let out = array_mut(value, nvr, "value")?;
        for (slot, &r) in out.iter_mut().zip(vrs) {
            *slot = i.get_string(r)?.as_ptr();
        }
        Ok(fmi2Status::fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    dispatch(c, "fmi2SetString", inst::M_SET, |i| {
        let vrs = array(vr, nvr, "vr")?;
        let strings = array(value, nvr, "value")?
            .iter()
            .map(|&p| c_str(p, "string value"))
            .collect::<Result<Vec<_>, _>>()?;
        i.set_strings(vrs, &strings)
    })
}

// ---- FMU state: an fmi2FMUstate is a Box<Vec<u8>> holding the serialized form -------

unsafe fn state_bytes<'a>(state: fmi2FMUstate) -> Result<&'a Vec<u8>, String> {
    (state as *const Vec<u8>)
        .as_ref()
        .ok_or_else(|| "FMUstate is NULL".to_string())
}

/// Stores `bytes` in `*state`, reusing the host's existing state object if given.
unsafe fn store_state(state: *mut fmi2FMUstate, bytes: Vec<u8>) {
    match (*state as *mut Vec<u8>).as_mut() {
        Some(existing) => *existing = bytes,
        None => *state = Box::into_raw(Box::new(bytes)) as fmi2FMUstate,
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    dispatch(c, "fmi2GetFMUstate", inst::NOT_FATAL, |i| {
        if state.is_null() {
            return Err("FMUstate pointer is NULL".into());
        }
        store_state(state, i.serialize_state()?);
        Ok(fmi2Status::fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    dispatch(c, "fmi2SetFMUstate", inst::NOT_FATAL, |i| {
        i.restore_state(state_bytes(state)?)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    dispatch(c, "fmi2FreeFMUstate", inst::ANY, |_| {
        if !state.is_null() && !(*state).is_null() {
            drop(Box::from_raw(*state as *mut Vec<u8>));
            *state = std::ptr::null_mut();
        }
        Ok(fmi2Status::fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    dispatch(c, "fmi2SerializedFMUstateSize", inst::NOT_FATAL, |_| {
        let bytes = state_bytes(state)?;
        *size.as_mut().ok_or("size is NULL")? = bytes.len();
        Ok(fmi2Status::fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    state: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    dispatch(c, "fmi2SerializeFMUstate", inst::NOT_FATAL, |_| {
        let bytes = state_bytes(state)?;
        if size < bytes.len() {
            return Err(format!(
                "buffer of {size} bytes is smaller than the state ({} bytes)",
                bytes.len()
            ));
        }
        let out = array_mut(serializedState as *mut u8, bytes.len(), "serializedState")?;
        out.copy_from_slice(bytes);
        Ok(fmi2Status::fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    dispatch(c, "fmi2DeSerializeFMUstate", inst::NOT_FATAL, |_| {
        if state.is_null() {
            return Err("FMUstate pointer is NULL".into());
        }
        let bytes = array(serializedState as *const u8, size, "serializedState")?;
        Instance::check_state_bytes(bytes)?;
        store_state(state, bytes.to_vec());
        Ok(fmi2Status::fmi2OK)
    })
}

// ---- Co-Simulation ------------------------------------------------------------------

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    dispatch(c, "fmi2DoStep", inst::M_DO_STEP, |i| {
        i.do_step(currentCommunicationPoint, communicationStepSize)
    })
}

/// A status query: `answer` gives the value for the kinds it knows, `None` otherwise.
unsafe fn status_query<T>(
    c: fmi2Component,
    function: &str,
    kind: fmi2StatusKind,
    value: *mut T,
    type_name: &str,
    answer: impl FnOnce(&Instance, fmi2StatusKind) -> Option<T>,
) -> fmi2Status {
    dispatch(c, function, inst::M_STATUS, |i| {
        let out = value.as_mut().ok_or("value is NULL")?;
        *out = answer(i, kind)
            .ok_or_else(|| format!("status kind {kind} has no {type_name} value"))?;
        Ok(fmi2Status::fmi2OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    status_query(c, "fmi2GetStatus", s, value, "fmi2Status", |i, k| {
        (k == fmi2DoStepStatus).then(|| i.do_step_status())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    status_query(c, "fmi2GetRealStatus", s, value, "Real", |i, k| {
        (k == fmi2LastSuccessfulTime).then(|| i.last_successful_time())
    })
}

/// FMI 2.0 defines no Integer status.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    status_query(c, "fmi2GetIntegerStatus", s, value, "Integer", |_, _| None)
}

/// `fmi2Terminated` is always false: the estimator never asks to end the simulation.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    status_query(c, "fmi2GetBooleanStatus", s, value, "Boolean", |_, k| {
        (k == fmi2Terminated).then_some(fmi2False)
    })
}

/// `fmi2PendingStatus` exists only for asynchronous steps, which this FMU never runs.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    status_query(c, "fmi2GetStringStatus", s, value, "String", |_, _| None)
}

// ---- Refusals: unsupported CS extras and Model Exchange ------------------------------

/// Exports that only log why they are unsupported and return fmi2Error.
macro_rules! refuse {
    ($($name:ident($($arg:ident: $ty:ty),*) => $why:expr;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: fmi2Component, $($arg: $ty),*) -> fmi2Status {
            dispatch(c, stringify!($name), inst::ANY, unsupported($why))
        }
    )*};
}

refuse! {
    fmi2GetDirectionalDerivative(_v_unknown: *const fmi2ValueReference, _n_unknown: usize, _v_known: *const fmi2ValueReference,
        _n_known: usize, _dv_known: *const fmi2Real, _dv_unknown: *mut fmi2Real) => "not supported (providesDirectionalDerivative=false)";
    fmi2SetRealInputDerivatives(_vr: *const fmi2ValueReference, _nvr: usize, _order: *const fmi2Integer, _value: *const fmi2Real)
        => "not supported (canInterpolateInputs=false)";
    fmi2GetRealOutputDerivatives(_vr: *const fmi2ValueReference, _nvr: usize, _order: *const fmi2Integer, _value: *mut fmi2Real)
        => "not supported (maxOutputDerivativeOrder=0)";
    fmi2CancelStep() => "no asynchronous step to cancel (canRunAsynchronuously=false)";
    fmi2EnterEventMode() => NOT_ME;
    fmi2NewDiscreteStates(_event_info: *mut c_void) => NOT_ME;
    fmi2EnterContinuousTimeMode() => NOT_ME;
    fmi2CompletedIntegratorStep(_no_set_prior: fmi2Boolean, _enter_event_mode: *mut fmi2Boolean, _terminate: *mut fmi2Boolean) => NOT_ME;
    fmi2SetTime(_time: fmi2Real) => NOT_ME;
    fmi2SetContinuousStates(_x: *const fmi2Real, _nx: usize) => NOT_ME;
    fmi2GetDerivatives(_derivatives: *mut fmi2Real, _nx: usize) => NOT_ME;
    fmi2GetEventIndicators(_indicators: *mut fmi2Real, _ni: usize) => NOT_ME;
    fmi2GetContinuousStates(_x: *mut fmi2Real, _nx: usize) => NOT_ME;
    fmi2GetNominalsOfContinuousStates(_x_nominal: *mut fmi2Real, _nx: usize) => NOT_ME;
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    static FATAL_LINES: Mutex<Vec<String>> = Mutex::new(Vec::new());

    unsafe extern "C" fn record(
        _: fmi2ComponentEnvironment,
        _: fmi2String,
        status: fmi2Status,
        _: fmi2String,
        msg: fmi2String,
    ) {
        if status == fmi2Status::fmi2Fatal {
            FATAL_LINES
                .lock()
                .unwrap()
                .push(CStr::from_ptr(msg).to_string_lossy().into_owned());
        }
    }

    /// A panic inside a call becomes fmi2Fatal with a log line, and the instance then
    /// refuses everything but fmi2FreeInstance.
    #[test]
    fn a_panic_is_caught_and_becomes_fatal() {
        let functions = fmi2CallbackFunctions {
            // SAFETY: x86-64 SysV passes fixed arguments of a variadic call like a plain call.
            logger: Some(unsafe {
                std::mem::transmute::<unsafe extern "C" fn(_, _, _, _, _), fmi2CallbackLogger>(
                    record,
                )
            }),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let uri = format!("file://{}/tests/fixtures/fmi", env!("CARGO_MANIFEST_DIR"));
        let uri = std::ffi::CString::new(uri).unwrap();
        let guid = std::ffi::CString::new(super::super::model_description::guid()).unwrap();
        unsafe {
            let c = fmi2Instantiate(
                c"p".as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                uri.as_ptr(),
                &functions,
                0,
                0,
            );
            assert!(!c.is_null());
            let status = dispatch(c, "fmi2Test", inst::ANY, |_| panic!("deliberate"));
            assert_eq!(status, fmi2Status::fmi2Fatal);
            assert!(FATAL_LINES
                .lock()
                .unwrap()
                .iter()
                .any(|m| m.contains("fmi2Test: internal error: deliberate")));
            assert_eq!(fmi2EnterInitializationMode(c), fmi2Status::fmi2Error);
            let mut state: fmi2FMUstate = std::ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut state), fmi2Status::fmi2Error);
            assert_eq!(fmi2Reset(c), fmi2Status::fmi2Error);
            fmi2FreeInstance(c);
        }
    }
}
