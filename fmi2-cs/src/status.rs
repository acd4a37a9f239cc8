//! The typed failure of an operation: the FMI status it is reported with and its message. A
//! model returns it from its hooks, the instance from its operations; the guard of the API
//! logs the message (prefixed with the name of the call), returns the status and moves the
//! instance as FMI 2.0 prescribes.

use crate::types::{
    fmi2Status, fmi2Status_fmi2Discard, fmi2Status_fmi2Error, fmi2Status_fmi2Fatal,
};
use std::fmt;

/// Why an operation did not complete.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Fmi2Error {
    /// The call could not be completed but the instance is intact (`fmi2Discard`). From
    /// `fmi2DoStep`: the step was not taken, the instance is in the state `stepFailed`.
    Discard(String),
    /// The call was refused or failed (`fmi2Error`); the instance moves to the error state.
    Error(String),
    /// The instance can no longer be trusted (`fmi2Fatal`); only `fmi2FreeInstance` remains.
    Fatal(String),
}

/// The result of an operation of the layer or a hook of a model.
pub type Fmi2Result<T = ()> = Result<T, Fmi2Error>;

impl Fmi2Error {
    /// The FMI status this failure is reported with.
    pub fn status(&self) -> fmi2Status {
        match self {
            Fmi2Error::Discard(_) => fmi2Status_fmi2Discard,
            Fmi2Error::Error(_) => fmi2Status_fmi2Error,
            Fmi2Error::Fatal(_) => fmi2Status_fmi2Fatal,
        }
    }

    pub fn message(&self) -> &str {
        match self {
            Fmi2Error::Discard(m) | Fmi2Error::Error(m) | Fmi2Error::Fatal(m) => m,
        }
    }
}

impl fmt::Display for Fmi2Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.message())
    }
}

impl std::error::Error for Fmi2Error {}

/// A plain message is an error: a model's validation and the state reader say why they refuse.
impl From<String> for Fmi2Error {
    fn from(m: String) -> Self {
        Fmi2Error::Error(m)
    }
}

impl From<&str> for Fmi2Error {
    fn from(m: &str) -> Self {
        Fmi2Error::Error(m.to_string())
    }
}

/// The message alone, for callers outside the FMI API that report errors as text.
impl From<Fmi2Error> for String {
    fn from(e: Fmi2Error) -> Self {
        match e {
            Fmi2Error::Discard(m) | Fmi2Error::Error(m) | Fmi2Error::Fatal(m) => m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_and_message() {
        let e: Fmi2Error = "bad value".into();
        assert_eq!(e.status(), fmi2Status_fmi2Error);
        assert_eq!(e.to_string(), "bad value");
        assert_eq!(
            Fmi2Error::Discard("x".into()).status(),
            fmi2Status_fmi2Discard
        );
        assert_eq!(Fmi2Error::Fatal("x".into()).status(), fmi2Status_fmi2Fatal);
        assert_eq!(String::from(Fmi2Error::Fatal("y".into())), "y");
    }
}
