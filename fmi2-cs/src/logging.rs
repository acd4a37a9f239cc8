//! The host's logger callback, called only as `logger(env, name, status, category, "%s", msg)`
//! so that a `%` in a message can never be read as a format directive.
//!
//! What reaches the logger (FMI 2.0.4 section 2.1.3, and Reference-FMUs): a call answered
//! `fmi2Warning`, `fmi2Error` or `fmi2Fatal` is always logged with its reason, whatever
//! `loggingOn` and `fmi2SetDebugLogging` say, since the standard expects the logger to have
//! shown that message to the user; `loggingOn` and the categories switch the debug logging:
//! `logEvents`, `logCalls` and `logStatusDiscard` (a discard is shown in debug mode only).

use crate::fmi3::types::fmi3LogMessageCallback;
use crate::types::{
    fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status, fmi2Status_fmi2Error,
    fmi2Status_fmi2Fatal, fmi2Status_fmi2Warning,
};
use std::ffi::CString;

/// A log category, switchable with `fmi2SetDebugLogging`. A model declares the ones it uses
/// in the modelDescription (`LogCategories`) with
/// [`Fmi2Model::LOG_CATEGORIES`](crate::Fmi2Model::LOG_CATEGORIES).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogCategory {
    Events,
    StatusWarning,
    StatusDiscard,
    StatusError,
    StatusFatal,
    Calls,
}

impl LogCategory {
    /// The categories of every model, in modelDescription order: the layer itself discards
    /// calls (a step longer than the model takes, the derivative calls, a foreign FMU-state
    /// handle), so `logStatusDiscard` is among them whether or not the model discards steps.
    pub const DEFAULT: &'static [LogCategory] = &[
        LogCategory::Events,
        LogCategory::StatusWarning,
        LogCategory::StatusDiscard,
        LogCategory::StatusError,
        LogCategory::StatusFatal,
        LogCategory::Calls,
    ];
    /// Every category.
    pub const ALL: &'static [LogCategory] = &[
        LogCategory::Events,
        LogCategory::StatusWarning,
        LogCategory::StatusDiscard,
        LogCategory::StatusError,
        LogCategory::StatusFatal,
        LogCategory::Calls,
    ];

    /// The name in the modelDescription and in `fmi2SetDebugLogging`.
    pub const fn name(self) -> &'static str {
        match self {
            LogCategory::Events => "logEvents",
            LogCategory::StatusWarning => "logStatusWarning",
            LogCategory::StatusDiscard => "logStatusDiscard",
            LogCategory::StatusError => "logStatusError",
            LogCategory::StatusFatal => "logStatusFatal",
            LogCategory::Calls => "logCalls",
        }
    }

    pub const fn description(self) -> &'static str {
        match self {
            LogCategory::Events => {
                "Life-cycle events: instantiation, initialization, reset, state handling"
            }
            LogCategory::StatusWarning => "Calls that return fmi2Warning",
            LogCategory::StatusDiscard => "Calls that return fmi2Discard (steps not taken)",
            LogCategory::StatusError => "Calls that return fmi2Error (refused calls, bad values)",
            LogCategory::StatusFatal => "Calls that return fmi2Fatal (internal faults)",
            LogCategory::Calls => "Every API call (verbose)",
        }
    }

    const fn bit(self) -> u32 {
        1 << self as u32
    }

    fn mask(cats: &[LogCategory]) -> u32 {
        cats.iter().fold(0, |m, c| m | c.bit())
    }
}

/// The host's callback: FMI 2.0's variadic logger (given the instance name and a format) or
/// FMI 3.0's `fmi3LogMessageCallback` (the message as it is).
#[derive(Clone, Copy)]
enum Callback {
    Fmi2(fmi2CallbackLogger),
    Fmi3(fmi3LogMessageCallback),
}

/// The logger of one instance.
pub struct Logger {
    callback: Callback,
    env: fmi2ComponentEnvironment,
    instance_name: CString,
    /// the categories the model declares (bits of [`LogCategory`])
    declared: u32,
    /// the categories switched on (of the declared ones)
    enabled: u32,
}

// The environment pointer is the host's; FMI lets the host call an instance from any thread
// as long as calls to one instance are serialized, which the host guarantees.
unsafe impl Send for Logger {}

impl Logger {
    /// A logger of the [`LogCategory::DEFAULT`] categories, all on or all off.
    pub fn new(
        callback: fmi2CallbackLogger,
        env: fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Self::with(Callback::Fmi2(callback), env, instance_name, logging_on)
    }

    /// The same for an FMI 3.0 host's callback (NULL: nothing is logged).
    pub fn new_fmi3(
        callback: fmi3LogMessageCallback,
        env: fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        Self::with(Callback::Fmi3(callback), env, instance_name, logging_on)
    }

    fn with(
        callback: Callback,
        env: fmi2ComponentEnvironment,
        instance_name: &str,
        logging_on: bool,
    ) -> Self {
        let declared = LogCategory::mask(LogCategory::DEFAULT);
        Logger {
            callback,
            env,
            instance_name: to_cstring(instance_name),
            declared,
            // loggingOn = false: no debug logging (warnings and errors are still logged)
            enabled: if logging_on { declared } else { 0 },
        }
    }

    /// The same logger for a model that declares `categories` (those on that were on).
    pub fn declaring(mut self, categories: &[LogCategory]) -> Self {
        let on = self.enabled != 0;
        self.declared = LogCategory::mask(categories);
        self.enabled = if on { self.declared } else { 0 };
        self
    }

    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("?")
    }

    pub fn set_all(&mut self, on: bool) {
        self.enabled = if on { self.declared } else { 0 };
    }

    /// Switch one category by name; false if the model does not declare it.
    pub fn set_category(&mut self, name: &str, on: bool) -> bool {
        let found = LogCategory::ALL
            .iter()
            .find(|c| c.name() == name && self.declared & c.bit() != 0);
        match found {
            Some(c) if on => self.enabled |= c.bit(),
            Some(c) => self.enabled &= !c.bit(),
            None => return false,
        }
        true
    }

    pub fn is_enabled(&self, category: LogCategory) -> bool {
        self.enabled & category.bit() != 0
    }

    /// Would a message of `status` in `category` reach the host? (Check before formatting.)
    pub fn wants(&self, status: fmi2Status, category: LogCategory) -> bool {
        always_logged(status) || self.is_enabled(category)
    }

    /// Passes `msg` to the host's logger if [`wants`](Self::wants) says so.
    pub fn log(&self, status: fmi2Status, category: LogCategory, msg: &str) {
        if !self.wants(status, category) {
            return;
        }
        let cat = to_cstring(category.name());
        let msg = to_cstring(msg);
        // SAFETY: the callback was supplied by the host at instantiation; all string
        // arguments are valid NUL-terminated strings that outlive the call (FMI 2.0's is
        // variadic: the message is passed as the argument of "%s", never as the format).
        match self.callback {
            Callback::Fmi2(Some(cb)) => unsafe {
                cb(
                    self.env,
                    self.instance_name.as_ptr(),
                    status,
                    cat.as_ptr(),
                    c"%s".as_ptr(),
                    msg.as_ptr(),
                )
            },
            Callback::Fmi3(Some(cb)) => unsafe { cb(self.env, status, cat.as_ptr(), msg.as_ptr()) },
            Callback::Fmi2(None) | Callback::Fmi3(None) => {}
        }
    }
}

/// Warnings, errors and fatal errors: logged whether or not debug logging is on.
pub const fn always_logged(status: fmi2Status) -> bool {
    status == fmi2Status_fmi2Warning
        || status == fmi2Status_fmi2Error
        || status == fmi2Status_fmi2Fatal
}

/// A C string from any Rust string (interior NULs replaced).
pub fn to_cstring(s: &str) -> CString {
    CString::new(s.replace('\0', "\u{FFFD}")).expect("NULs removed")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn categories_switch_by_name_among_the_declared_ones() {
        let mut l = Logger::new(None, std::ptr::null_mut(), "t", true)
            .declaring(&[LogCategory::Events, LogCategory::Calls]);
        assert!(l.is_enabled(LogCategory::Calls));
        assert!(!l.is_enabled(LogCategory::StatusDiscard));
        assert!(!l.set_category("logStatusDiscard", true));
        assert!(l.set_category("logCalls", false));
        assert!(!l.is_enabled(LogCategory::Calls));
        let mut l = l.declaring(LogCategory::ALL);
        assert!(l.is_enabled(LogCategory::StatusDiscard));
        l.set_all(false);
        assert!(!l.is_enabled(LogCategory::Events));
        assert!(l.set_category("logStatusDiscard", true));
        assert!(l.is_enabled(LogCategory::StatusDiscard));
    }

    #[test]
    fn warnings_and_errors_are_wanted_with_debug_logging_off() {
        use crate::types::{fmi2Status_fmi2Discard, fmi2Status_fmi2OK};
        let l = Logger::new(None, std::ptr::null_mut(), "t", false).declaring(LogCategory::ALL);
        for s in [
            fmi2Status_fmi2Warning,
            fmi2Status_fmi2Error,
            fmi2Status_fmi2Fatal,
        ] {
            assert!(l.wants(s, LogCategory::StatusError));
        }
        assert!(!l.wants(fmi2Status_fmi2Discard, LogCategory::StatusDiscard));
        assert!(!l.wants(fmi2Status_fmi2OK, LogCategory::Events));
    }
}
