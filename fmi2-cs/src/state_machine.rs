//! The FMI 2.0 co-simulation state machine as ONE table: for every API function, the set of
//! states it may be called in (FMI 2.0.4, section 4.2.4, state chart of the slave).

/// Slave states. `StepInProgress` never occurs: `fmi2DoStep` always completes synchronously.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum State {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    StepFailed = 1 << 3,
    Terminated = 1 << 4,
    Error = 1 << 5,
    Fatal = 1 << 6,
}

impl State {
    pub fn name(self) -> &'static str {
        match self {
            State::Instantiated => "instantiated",
            State::InitializationMode => "initializationMode",
            State::StepComplete => "stepComplete",
            State::StepFailed => "stepFailed",
            State::Terminated => "terminated",
            State::Error => "error",
            State::Fatal => "fatal",
        }
    }
    pub fn code(self) -> u32 {
        self as u32
    }
    pub fn from_code(c: u32) -> Option<State> {
        [
            State::Instantiated,
            State::InitializationMode,
            State::StepComplete,
            State::StepFailed,
            State::Terminated,
            State::Error,
            State::Fatal,
        ]
        .into_iter()
        .find(|s| s.code() == c)
    }
}

/// Every exported function that takes an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetValues,
    SetValues,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    /// Model-Exchange functions: never allowed in a co-simulation slave.
    ModelExchange,
}

const INST: u32 = State::Instantiated as u32;
const INIT: u32 = State::InitializationMode as u32;
const DONE: u32 = State::StepComplete as u32;
const FAIL: u32 = State::StepFailed as u32;
const TERM: u32 = State::Terminated as u32;
const ERR: u32 = State::Error as u32;
const FATAL: u32 = State::Fatal as u32;
const ALIVE: u32 = INST | INIT | DONE | FAIL | TERM | ERR;

/// The table: states in which each function may be called.
pub const fn allowed_states(f: Func) -> u32 {
    match f {
        Func::SetDebugLogging => ALIVE,
        Func::FreeInstance => ALIVE | FATAL,
        Func::SetupExperiment => INST,
        Func::EnterInitializationMode => INST,
        Func::ExitInitializationMode => INIT,
        Func::Terminate => DONE | FAIL,
        Func::Reset => ALIVE,
        Func::GetValues => INIT | DONE | FAIL | TERM | ERR,
        // which variables may be set in which state is checked per variable (set_allowed)
        Func::SetValues => INST | INIT | DONE,
        Func::GetFMUstate => INIT | DONE | FAIL | TERM | ERR,
        Func::SetFMUstate => INIT | DONE | FAIL | TERM | ERR,
        Func::FreeFMUstate => ALIVE,
        Func::SerializedFMUstateSize => ALIVE,
        Func::SerializeFMUstate => ALIVE,
        Func::DeSerializeFMUstate => ALIVE,
        // declared unsupported in the modelDescription: refused everywhere
        Func::GetDirectionalDerivative => 0,
        Func::SetRealInputDerivatives => 0,
        Func::GetRealOutputDerivatives => 0,
        Func::CancelStep => 0,
        Func::DoStep => DONE,
        Func::GetStatus => DONE | FAIL | TERM,
        Func::ModelExchange => 0,
    }
}

pub fn is_allowed(f: Func, s: State) -> bool {
    allowed_states(f) & s.code() != 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_matches_the_standard_for_key_transitions() {
        assert!(is_allowed(Func::SetupExperiment, State::Instantiated));
        assert!(!is_allowed(Func::SetupExperiment, State::StepComplete));
        assert!(!is_allowed(Func::DoStep, State::Instantiated));
        assert!(!is_allowed(Func::DoStep, State::InitializationMode));
        assert!(is_allowed(Func::DoStep, State::StepComplete));
        assert!(!is_allowed(Func::DoStep, State::Error));
        assert!(is_allowed(Func::Reset, State::Error));
        assert!(!is_allowed(Func::Reset, State::Fatal));
        assert!(is_allowed(Func::FreeInstance, State::Fatal));
        assert!(!is_allowed(Func::GetValues, State::Instantiated));
        for s in [State::Instantiated, State::StepComplete, State::Error] {
            assert!(!is_allowed(Func::ModelExchange, s));
        }
    }

    #[test]
    fn state_codes_round_trip() {
        for s in [State::Instantiated, State::Terminated, State::Fatal] {
            assert_eq!(State::from_code(s.code()), Some(s));
        }
        assert_eq!(State::from_code(3), None);
    }
}
