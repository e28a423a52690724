//! Logging through the host's `fmi2CallbackLogger`, by declared category.

use std::ffi::{CStr, CString};

use super::types::{
    fmi2CallbackFunctions, fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status,
};

/// `<LogCategories>`: (name, description). `logAll` is a shortcut for all the others.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logEvents", "Lifecycle: instantiation, initialization, parameter changes, FMU state save and restore, reset."),
    ("logStatusWarning", "Calls that succeed with fmi2Warning, e.g. communication-point jitter, and warnings about the estimate: the rack table does not fit the car (tableMismatch rose)."),
    ("logStatusError", "Calls rejected with fmi2Error, with the reason."),
    ("logStatusFatal", "Internal faults (fmi2Fatal); the instance can only be freed."),
    ("logAll", "All of the categories above."),
];

const LOG_ALL: &str = "logAll";

/// A message category; the index into [`LOG_CATEGORIES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    Events = 0,
    Warning = 1,
    Error = 2,
    Fatal = 3,
}

const N_FLAGS: usize = 4;

impl Category {
    fn status(self) -> fmi2Status {
        match self {
            Category::Events => fmi2Status::fmi2OK,
            Category::Warning => fmi2Status::fmi2Warning,
            Category::Error => fmi2Status::fmi2Error,
            Category::Fatal => fmi2Status::fmi2Fatal,
        }
    }
}

/// Hosts run printf on the message (FMI 2.0.x section 2.1.5): escape `%`, and drop NULs
/// that would truncate it.
pub fn printf_safe(msg: &str) -> CString {
    let escaped: String = msg
        .replace('%', "%%")
        .chars()
        .filter(|&c| c != '\0')
        .collect();
    CString::new(escaped).expect("NULs were removed")
}

/// The host's logger, environment and the instance name, copied at instantiate.
pub struct Logger {
    callback: Option<fmi2CallbackLogger>,
    env: fmi2ComponentEnvironment,
    instance_name: CString,
    enabled: [bool; N_FLAGS],
}

// The environment pointer is the host's opaque token; we only hand it back.
unsafe impl Send for Logger {}

impl Logger {
    /// `loggingOn=false` still reports errors and faults, so that a refused instantiate
    /// or call is never silent; `fmi2SetDebugLogging` can turn those off too.
    pub fn new(functions: &fmi2CallbackFunctions, instance_name: &CStr, logging_on: bool) -> Self {
        Logger {
            callback: functions.logger,
            env: functions.componentEnvironment,
            instance_name: instance_name.to_owned(),
            enabled: [logging_on, logging_on, true, true],
        }
    }

    pub fn instance_name(&self) -> &CStr {
        &self.instance_name
    }

    pub fn is_enabled(&self, category: Category) -> bool {
        self.enabled[category as usize]
    }

    pub fn log(&self, category: Category, msg: &str) {
        let Some(callback) = self.callback else {
            return;
        };
        if !self.is_enabled(category) {
            return;
        }
        let name = LOG_CATEGORIES[category as usize].0;
        let category_c = CString::new(name).expect("category names have no NUL");
        let message = printf_safe(msg);
        // SAFETY: the host promised a valid logger for the instance's lifetime; every
        // string passed is NUL-terminated and outlives the call.
        unsafe {
            callback(
                self.env,
                self.instance_name.as_ptr(),
                category.status(),
                category_c.as_ptr(),
                message.as_ptr(),
            );
        }
    }

    /// `fmi2SetDebugLogging`: no categories means all of them; an unknown name is an
    /// error and changes nothing.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), String> {
        let mut flags = self.enabled;
        if categories.is_empty() {
            flags = [on; N_FLAGS];
        }
        for &name in categories {
            if name == LOG_ALL {
                flags = [on; N_FLAGS];
            } else if let Some(i) = LOG_CATEGORIES[..N_FLAGS]
                .iter()
                .position(|(n, _)| *n == name)
            {
                flags[i] = on;
            } else {
                return Err(format!(
                    "unknown log category \"{name}\" (known: {})",
                    known_names()
                ));
            }
        }
        self.enabled = flags;
        Ok(())
    }
}

fn known_names() -> String {
    LOG_CATEGORIES
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}
