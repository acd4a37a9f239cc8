//! The host's logger callback, called only as `logger(env, name, status, category, "%s", msg)`
//! so that a `%` in a message can never be read as a format directive.

use fmi_sys::fmi2::{fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status};
use std::ffi::CString;

/// Log categories declared in the modelDescription (`LogCategories`), switchable with
/// `fmi2SetDebugLogging`.
pub const CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Life-cycle events: instantiation, initialization, reset, state handling",
    ),
    ("logStatusWarning", "Calls that return fmi2Warning"),
    (
        "logStatusError",
        "Calls that return fmi2Error (refused calls, bad values)",
    ),
    (
        "logStatusFatal",
        "Calls that return fmi2Fatal (internal faults)",
    ),
    ("logCalls", "Every API call (verbose)"),
];

pub const LOG_EVENTS: usize = 0;
pub const LOG_WARNING: usize = 1;
pub const LOG_ERROR: usize = 2;
pub const LOG_FATAL: usize = 3;
pub const LOG_CALLS: usize = 4;

/// The logger of one instance.
pub struct Logger {
    callback: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    instance_name: CString,
    /// per category: enabled?
    enabled: [bool; CATEGORIES.len()],
}

// The environment pointer is the host's; FMI lets the host call an instance from any thread
// as long as calls to one instance are serialized, which the host guarantees.
unsafe impl Send for Logger {}

impl Logger {
    pub fn new(
        callback: fmi2CallbackLogger,
        env: fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Logger {
            callback,
            env,
            instance_name: to_cstring(instance_name),
            // FMI 2.0: with loggingOn = false the logger is never called
            enabled: [logging_on; CATEGORIES.len()],
        }
    }

    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("?")
    }

    pub fn set_all(&mut self, on: bool) {
        self.enabled = [on; CATEGORIES.len()];
    }

    /// Switch one category by name; false if the name is not declared.
    pub fn set_category(&mut self, name: &str, on: bool) -> bool {
        match CATEGORIES.iter().position(|(n, _)| *n == name) {
            Some(i) => {
                self.enabled[i] = on;
                true
            }
            None => false,
        }
    }

    pub fn is_enabled(&self, category: usize) -> bool {
        self.enabled.get(category).copied().unwrap_or(false)
    }

    pub fn log(&self, status: fmi2Status, category: usize, msg: &str) {
        if !self.is_enabled(category) {
            return;
        }
        if let Some(cb) = self.callback {
            let cat = to_cstring(CATEGORIES[category].0);
            let msg = to_cstring(msg);
            // SAFETY: the callback was supplied by the host in fmi2Instantiate; all string
            // arguments are valid NUL-terminated strings that outlive the call.
            unsafe {
                cb(
                    self.env,
                    self.instance_name.as_ptr(),
                    status,
                    cat.as_ptr(),
                    c"%s".as_ptr(),
                    msg.as_ptr(),
                )
            };
        }
    }
}

/// A C string from any Rust string (interior NULs replaced).
pub fn to_cstring(s: &str) -> CString {
    CString::new(s.replace('\0', "\u{FFFD}")).expect("NULs removed")
}
