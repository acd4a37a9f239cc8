//! The FMI 3.0 co-simulation state machine as ONE table, in the style of FMI 2.0's
//! (`crate::state_machine`): for every FMI 3.0 function that takes an instance, the set of
//! states it may be called in (FMI 3.0.1 section 4.2.1, the state machine of Co-Simulation;
//! the masks of Reference-FMUs' `fmi3Functions.c`), and the guard's one decision from it.
//!
//! The instance keeps one life-cycle state for both versions ([`State`]); FMI 3.0 names it
//! ([`State3::of`]): `stepComplete` is Step Mode. A discarded `fmi3DoStep` leaves the instance
//! in Step Mode (FMI 3.0 has no `stepFailed`). The states of what this FMU does not support
//! (Event Mode, Configuration and Reconfiguration Mode, Intermediate Update Mode) are columns
//! of the table that no instance ever enters: `hasEventMode = false`, no structural
//! parameters, `providesIntermediateUpdate = false`.

use crate::state_machine::{Answer, Call, State};

/// The FMI 3.0 Co-Simulation states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum State3 {
    Instantiated = 1 << 0,
    ConfigurationMode = 1 << 1,
    InitializationMode = 1 << 2,
    EventMode = 1 << 3,
    StepMode = 1 << 4,
    IntermediateUpdateMode = 1 << 5,
    ReconfigurationMode = 1 << 6,
    Terminated = 1 << 7,
    Error = 1 << 8,
    Fatal = 1 << 9,
}

/// Every state, in the order of the life cycle.
pub const STATES: [State3; 10] = [
    State3::Instantiated,
    State3::ConfigurationMode,
    State3::InitializationMode,
    State3::EventMode,
    State3::StepMode,
    State3::IntermediateUpdateMode,
    State3::ReconfigurationMode,
    State3::Terminated,
    State3::Error,
    State3::Fatal,
];

impl State3 {
    /// The FMI 3.0 name of the instance's life-cycle state.
    pub fn of(s: State) -> State3 {
        match s {
            State::Instantiated => State3::Instantiated,
            State::InitializationMode => State3::InitializationMode,
            State::StepComplete | State::StepFailed => State3::StepMode,
            State::Terminated => State3::Terminated,
            State::Error => State3::Error,
            State::Fatal => State3::Fatal,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            State3::Instantiated => "Instantiated",
            State3::ConfigurationMode => "Configuration Mode",
            State3::InitializationMode => "Initialization Mode",
            State3::EventMode => "Event Mode",
            State3::StepMode => "Step Mode",
            State3::IntermediateUpdateMode => "Intermediate Update Mode",
            State3::ReconfigurationMode => "Reconfiguration Mode",
            State3::Terminated => "Terminated",
            State3::Error => "error",
            State3::Fatal => "fatal",
        }
    }
    pub fn code(self) -> u32 {
        self as u32
    }
}

/// Declares [`Func3`] (one variant per FMI 3.0 function that takes an instance), its C name
/// (`fmi3` + the variant) and the list of all of them.
macro_rules! funcs {
    ($($f:ident,)*) => {
        /// Every FMI 3.0 function that takes an instance.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Func3 {
            $($f,)*
        }

        impl Func3 {
            /// Every function, in the order of `fmi3Functions.h`.
            pub const ALL: &'static [Func3] = &[$(Func3::$f,)*];

            /// The C name of the function, as the log lines name it.
            pub const fn name(self) -> &'static str {
                match self {
                    $(Func3::$f => concat!("fmi3", stringify!($f)),)*
                }
            }
        }
    };
}

funcs! {
    SetDebugLogging,
    FreeInstance,
    EnterInitializationMode,
    ExitInitializationMode,
    EnterEventMode,
    Terminate,
    Reset,
    GetFloat32,
    GetFloat64,
    GetInt8,
    GetUInt8,
    GetInt16,
    GetUInt16,
    GetInt32,
    GetUInt32,
    GetInt64,
    GetUInt64,
    GetBoolean,
    GetString,
    GetBinary,
    GetClock,
    SetFloat32,
    SetFloat64,
    SetInt8,
    SetUInt8,
    SetInt16,
    SetUInt16,
    SetInt32,
    SetUInt32,
    SetInt64,
    SetUInt64,
    SetBoolean,
    SetString,
    SetBinary,
    SetClock,
    GetNumberOfVariableDependencies,
    GetVariableDependencies,
    GetFMUState,
    SetFMUState,
    FreeFMUState,
    SerializedFMUStateSize,
    SerializeFMUState,
    DeserializeFMUState,
    GetDirectionalDerivative,
    GetAdjointDerivative,
    EnterConfigurationMode,
    ExitConfigurationMode,
    GetIntervalDecimal,
    GetIntervalFraction,
    GetShiftDecimal,
    GetShiftFraction,
    SetIntervalDecimal,
    SetIntervalFraction,
    SetShiftDecimal,
    SetShiftFraction,
    EvaluateDiscreteStates,
    UpdateDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetContinuousStateDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    GetNumberOfEventIndicators,
    GetNumberOfContinuousStates,
    EnterStepMode,
    GetOutputDerivatives,
    DoStep,
    ActivateModelPartition,
}

const INST: u32 = State3::Instantiated as u32;
const CONF: u32 = State3::ConfigurationMode as u32;
const INIT: u32 = State3::InitializationMode as u32;
const EVENT: u32 = State3::EventMode as u32;
const STEP: u32 = State3::StepMode as u32;
const IU: u32 = State3::IntermediateUpdateMode as u32;
const RECONF: u32 = State3::ReconfigurationMode as u32;
const TERM: u32 = State3::Terminated as u32;
const ERR: u32 = State3::Error as u32;
const FATAL: u32 = State3::Fatal as u32;
const ALIVE: u32 = INST | CONF | INIT | EVENT | STEP | IU | RECONF | TERM | ERR;

/// The table: states in which each function may be called. A function allowed in no state is
/// one the modelDescription declares unsupported (or, for the types without variables, one
/// that has nothing to get or set: those run and refuse any value reference).
pub const fn allowed_states(f: Func3) -> u32 {
    use Func3::*;
    match f {
        SetDebugLogging | Reset => ALIVE,
        FreeInstance => ALIVE | FATAL,
        EnterInitializationMode => INST,
        ExitInitializationMode => INIT,
        Terminate => EVENT | STEP | IU,
        GetFloat32 | GetFloat64 | GetInt8 | GetUInt8 | GetInt16 | GetUInt16 | GetInt32
        | GetUInt32 | GetInt64 | GetUInt64 | GetBoolean | GetString | GetBinary => {
            CONF | INIT | EVENT | STEP | IU | RECONF | TERM | ERR
        }
        // which variables may be set in which state is checked per variable
        SetFloat32 | SetFloat64 | SetInt8 | SetUInt8 | SetInt16 | SetUInt16 | SetInt32
        | SetUInt32 | SetInt64 | SetUInt64 | SetBoolean | SetString | SetBinary => {
            INST | CONF | INIT | EVENT | STEP | IU | RECONF
        }
        GetFMUState
        | SetFMUState
        | FreeFMUState
        | SerializedFMUStateSize
        | SerializeFMUState
        | DeserializeFMUState => ALIVE,
        // only from Event Mode, which this FMU never enters (hasEventMode = false)
        EnterStepMode => EVENT,
        DoStep => STEP,
        // no clocks, no event mode, no structural parameters, no derivatives, no
        // per-element dependencies, no Model Exchange, no Scheduled Execution
        GetClock
        | SetClock
        | GetNumberOfVariableDependencies
        | GetVariableDependencies
        | GetDirectionalDerivative
        | GetAdjointDerivative
        | EnterEventMode
        | EnterConfigurationMode
        | ExitConfigurationMode
        | GetIntervalDecimal
        | GetIntervalFraction
        | GetShiftDecimal
        | GetShiftFraction
        | SetIntervalDecimal
        | SetIntervalFraction
        | SetShiftDecimal
        | SetShiftFraction
        | EvaluateDiscreteStates
        | UpdateDiscreteStates
        | EnterContinuousTimeMode
        | CompletedIntegratorStep
        | SetTime
        | SetContinuousStates
        | GetContinuousStateDerivatives
        | GetEventIndicators
        | GetContinuousStates
        | GetNominalsOfContinuousStates
        | GetNumberOfEventIndicators
        | GetNumberOfContinuousStates
        | GetOutputDerivatives
        | ActivateModelPartition => 0,
    }
}

/// Functions that may answer `fmi3Discard`: `fmi3DoStep` and the FMU-state functions given a
/// state they do not hold or a buffer too small (as for FMI 2.0). No call is ignored.
pub const fn may_discard(f: Func3) -> bool {
    use Func3::*;
    matches!(
        f,
        DoStep | SetFMUState | FreeFMUState | SerializedFMUStateSize | SerializeFMUState
    )
}

pub const fn is_supported(f: Func3) -> bool {
    allowed_states(f) != 0
}

pub fn is_allowed(f: Func3, s: State3) -> bool {
    allowed_states(f) & s.code() != 0
}

/// The answer to `f` in state `s`: the one decision of the guard (the rule of FMI 2.0's
/// `state_machine::answer`).
pub fn answer(f: Func3, s: State3) -> Answer {
    if s == State3::Fatal && !is_allowed(f, s) {
        Answer::Fatal
    } else if !is_supported(f) {
        Answer::NotSupported
    } else if !is_allowed(f, s) {
        Answer::Illegal
    } else {
        Answer::Runs
    }
}

impl Call for Func3 {
    fn name(self) -> &'static str {
        Func3::name(self)
    }
    fn answer(self, s: State) -> Answer {
        answer(self, State3::of(s))
    }
    fn ignored_because(self) -> Option<&'static str> {
        None
    }
    fn may_discard(self) -> bool {
        may_discard(self)
    }
    fn state_name(self, s: State) -> &'static str {
        State3::of(s).name()
    }
}

/// The FMI 3.0 call table as Markdown, one row per function and one column per state (the
/// fmi2-cs README shows it beside FMI 2.0's; `fmu_build --readme` writes it).
pub fn call_table_markdown() -> String {
    let mut s = String::from("| function |");
    for st in STATES {
        s.push_str(&format!(" {} |", st.name()));
    }
    s.push_str("\n|---|");
    s.push_str(&"---|".repeat(STATES.len()));
    s.push('\n');
    let cell = |a: Answer| match a {
        Answer::Runs => "OK",
        Answer::Ignored => "Discard (ignored)",
        Answer::Illegal => "Error (illegal)",
        Answer::NotSupported => "Error (unsupported)",
        Answer::Fatal => "Fatal",
    };
    for &f in Func3::ALL {
        s.push_str(&format!("| `{}` |", f.name()));
        for st in STATES {
            s.push_str(&format!(" {} |", cell(answer(f, st))));
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_matches_the_standard_for_key_transitions() {
        use Func3::*;
        assert_eq!(
            answer(EnterInitializationMode, State3::Instantiated),
            Answer::Runs
        );
        assert_eq!(answer(DoStep, State3::InitializationMode), Answer::Illegal);
        assert_eq!(answer(DoStep, State3::StepMode), Answer::Runs);
        assert_eq!(answer(DoStep, State3::Fatal), Answer::Fatal);
        assert_eq!(answer(FreeInstance, State3::Fatal), Answer::Runs);
        assert_eq!(answer(Reset, State3::Error), Answer::Runs);
        assert_eq!(answer(GetFloat64, State3::Instantiated), Answer::Illegal);
        // every FMU-state function wherever fmi3Reset may be called
        for f in [
            GetFMUState,
            SetFMUState,
            FreeFMUState,
            SerializedFMUStateSize,
            SerializeFMUState,
            DeserializeFMUState,
        ] {
            assert_eq!(allowed_states(f), allowed_states(Reset), "{}", f.name());
        }
        // Event Mode is never entered: fmi3EnterStepMode is legal nowhere an instance goes
        for s in [
            State::Instantiated,
            State::InitializationMode,
            State::StepComplete,
            State::Terminated,
            State::Error,
        ] {
            assert_eq!(Call::answer(EnterStepMode, s), Answer::Illegal);
        }
        for f in [
            EnterEventMode,
            GetClock,
            SetClock,
            EnterConfigurationMode,
            UpdateDiscreteStates,
            ActivateModelPartition,
            SetTime,
        ] {
            assert_eq!(
                answer(f, State3::StepMode),
                Answer::NotSupported,
                "{}",
                f.name()
            );
        }
    }

    #[test]
    fn names_are_the_c_symbols_of_the_71_instance_functions() {
        // fmi3Functions.h declares 75 functions: these 71, fmi3GetVersion and the three
        // fmi3Instantiate* (which take no instance)
        assert_eq!(Func3::DoStep.name(), "fmi3DoStep");
        assert_eq!(Func3::GetFMUState.name(), "fmi3GetFMUState");
        assert_eq!(Func3::ALL.len(), 71);
        let names: std::collections::BTreeSet<_> = Func3::ALL.iter().map(|f| f.name()).collect();
        assert_eq!(names.len(), 71);
    }

    #[test]
    fn the_instance_state_is_named_as_fmi3_names_it() {
        assert_eq!(State3::of(State::StepComplete), State3::StepMode);
        assert_eq!(State3::of(State::StepFailed), State3::StepMode);
        assert_eq!(
            Func3::DoStep.state_name(State::Instantiated),
            "Instantiated"
        );
    }

    #[test]
    fn the_readme_shows_the_fmi3_call_table_rendered_from_this_table() {
        let readme = include_str!("../../README.md");
        assert!(
            readme.contains(&call_table_markdown()),
            "fmi2-cs/README.md: the FMI 3.0 call table is stale, run `make readme`"
        );
    }
}
