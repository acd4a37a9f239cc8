//! The FMI 2.0 co-simulation state machine as ONE table: for every API function, the set of
//! states it may be called in (FMI 2.0.4, section 4.2.4, state chart of the slave).

/// Slave states. `StepInProgress` never occurs: `fmi2DoStep` always completes synchronously
/// (it never returns `fmi2Pending`). `StepFailed` is entered when the model discards a step
/// (`fmi2DoStep` returns `fmi2Discard`): the master may read values and the status, restore an
/// FMU state, reset or terminate.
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

/// Declares [`Func`] (one variant per exported function that takes an instance), its C name
/// (`fmi2` + the variant) and the list of all of them.
macro_rules! funcs {
    ($($(#[$doc:meta])* $f:ident,)*) => {
        /// Every exported function that takes an instance.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Func {
            $($(#[$doc])* $f,)*
        }

        impl Func {
            /// Every function, in declaration order.
            pub const ALL: &'static [Func] = &[$(Func::$f,)*];

            /// The C name of the function, as the log lines name it.
            pub const fn name(self) -> &'static str {
                match self {
                    $(Func::$f => concat!("fmi2", stringify!($f)),)*
                }
            }
        }
    };
}

funcs! {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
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
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    // the Model-Exchange functions: never allowed in a co-simulation slave
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
}

const INST: u32 = State::Instantiated as u32;
const INIT: u32 = State::InitializationMode as u32;
const DONE: u32 = State::StepComplete as u32;
const FAIL: u32 = State::StepFailed as u32;
const TERM: u32 = State::Terminated as u32;
const ERR: u32 = State::Error as u32;
const FATAL: u32 = State::Fatal as u32;
const ALIVE: u32 = INST | INIT | DONE | FAIL | TERM | ERR;

/// The table: states in which each function may be called. A function allowed in no state is
/// one the modelDescription declares unsupported.
pub const fn allowed_states(f: Func) -> u32 {
    use Func::*;
    match f {
        SetDebugLogging => ALIVE,
        FreeInstance => ALIVE | FATAL,
        SetupExperiment => INST,
        EnterInitializationMode => INST,
        ExitInitializationMode => INIT,
        Terminate => DONE | FAIL,
        Reset => ALIVE,
        GetReal | GetInteger | GetBoolean | GetString => INIT | DONE | FAIL | TERM | ERR,
        // which variables may be set in which state is checked per variable (set_allowed)
        SetReal | SetInteger | SetBoolean | SetString => INST | INIT | DONE,
        GetFMUstate => INIT | DONE | FAIL | TERM | ERR,
        SetFMUstate => INIT | DONE | FAIL | TERM | ERR,
        FreeFMUstate => ALIVE,
        SerializedFMUstateSize => ALIVE,
        SerializeFMUstate => ALIVE,
        DeSerializeFMUstate => ALIVE,
        // declared unsupported in the modelDescription: refused everywhere
        GetDirectionalDerivative | SetRealInputDerivatives | GetRealOutputDerivatives => 0,
        CancelStep => 0,
        DoStep => DONE,
        GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
            DONE | FAIL | TERM
        }
        EnterEventMode
        | NewDiscreteStates
        | EnterContinuousTimeMode
        | CompletedIntegratorStep
        | SetTime
        | SetContinuousStates
        | GetDerivatives
        | GetEventIndicators
        | GetContinuousStates
        | GetNominalsOfContinuousStates => 0,
    }
}

/// Declared unsupported: allowed in no state.
pub const fn is_supported(f: Func) -> bool {
    allowed_states(f) != 0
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
        assert!(!is_allowed(Func::GetReal, State::Instantiated));
        for s in [State::Instantiated, State::StepComplete, State::Error] {
            assert!(!is_allowed(Func::SetTime, s));
        }
    }

    #[test]
    fn names_are_the_c_symbols() {
        assert_eq!(Func::DoStep.name(), "fmi2DoStep");
        assert_eq!(Func::DeSerializeFMUstate.name(), "fmi2DeSerializeFMUstate");
        assert_eq!(Func::ALL.len(), 41);
        assert!(Func::ALL.iter().all(|f| f.name().starts_with("fmi2")));
    }

    #[test]
    fn state_codes_round_trip() {
        for s in [State::Instantiated, State::Terminated, State::Fatal] {
            assert_eq!(State::from_code(s.code()), Some(s));
        }
        assert_eq!(State::from_code(3), None);
    }
}
