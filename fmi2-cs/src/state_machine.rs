//! The FMI 2.0 co-simulation state machine as ONE table: for every API function, the set of
//! states it may be called in (FMI 2.0.4, section 4.2.4, state chart of the slave), and the
//! guard's one decision from it ([`answer`]). The rest of the layer asks the table; nothing
//! else decides whether a call runs.

use crate::types::{
    fmi2Status, fmi2Status_fmi2Discard, fmi2Status_fmi2Error, fmi2Status_fmi2Fatal,
    fmi2Status_fmi2OK,
};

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

/// Every state, in the order of the life cycle.
pub const STATES: [State; 7] = [
    State::Instantiated,
    State::InitializationMode,
    State::StepComplete,
    State::StepFailed,
    State::Terminated,
    State::Error,
    State::Fatal,
];

/// The table: states in which each function may be called (FMI 2.0.4 section 4.2.4; the
/// masks of Reference-FMUs' `fmi2Functions.c`, where `fmi2FreeInstance`, `fmi2Reset` and
/// every FMU-state function share one mask). A function allowed in no state is one the
/// modelDescription declares unsupported.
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
        GetFMUstate | SetFMUstate | FreeFMUstate => ALIVE,
        SerializedFMUstateSize | SerializeFMUstate | DeSerializeFMUstate => ALIVE,
        // providesDirectionalDerivative = false: refused everywhere
        GetDirectionalDerivative => 0,
        // canInterpolateInputs = false, maxOutputDerivativeOrder = 0: a master may still make
        // these calls where the standard allows them; they are ignored (see `is_ignored`)
        SetRealInputDerivatives => INST | INIT | DONE,
        GetRealOutputDerivatives => DONE | FAIL | TERM | ERR,
        // only in stepInProgress, which never occurs (canRunAsynchronuously = false)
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

/// Functions answered `fmi2Discard` without effect where the table allows them: what the
/// master asks for does not exist in this slave, and the standard lets it ask. The reason is
/// logged (category `logStatusDiscard`).
pub const fn ignored_because(f: Func) -> Option<&'static str> {
    use Func::*;
    match f {
        SetRealInputDerivatives => {
            Some("ignoring function call: this FMU cannot interpolate inputs (canInterpolateInputs = false)")
        }
        GetRealOutputDerivatives => {
            Some("ignoring function call: this FMU provides no output derivatives (maxOutputDerivativeOrder = 0)")
        }
        GetIntegerStatus => Some("no Integer status to report (fmi2DoStep never returns fmi2Pending)"),
        GetStringStatus => Some("no String status to report (fmi2DoStep never returns fmi2Pending)"),
        _ => None,
    }
}

/// Functions that may answer `fmi2Discard` (the call did not do its work, the instance is
/// intact and in the state it was, a discarded step apart): `fmi2DoStep` (FMI 2.0 4.2.2), the
/// status getters for a status they do not report (4.2.3), the ignored calls, and the
/// FMU-state functions given a state they do not hold or a buffer too small. A hook of the
/// model that returns a discard from any other function is answered `fmi2Error`.
pub const fn may_discard(f: Func) -> bool {
    use Func::*;
    ignored_because(f).is_some()
        || matches!(
            f,
            DoStep
                | GetStatus
                | GetRealStatus
                | GetBooleanStatus
                | SetFMUstate
                | FreeFMUstate
                | SerializedFMUstateSize
                | SerializeFMUstate
        )
}

/// Declared unsupported: allowed in no state.
pub const fn is_supported(f: Func) -> bool {
    allowed_states(f) != 0
}

pub fn is_allowed(f: Func, s: State) -> bool {
    allowed_states(f) & s.code() != 0
}

/// How the guard answers a call before (or instead of) running it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Answer {
    /// the function runs: `fmi2OK` for well-formed arguments
    Runs,
    /// ignored: `fmi2Discard`, the reason logged, nothing changes ([`ignored_because`])
    Ignored,
    /// illegal call sequence: `fmi2Error`, logged, the instance moves to the error state
    Illegal,
    /// declared unsupported: `fmi2Error`, logged, the instance moves to the error state
    NotSupported,
    /// the instance is in the fatal state: `fmi2Fatal`, logged
    Fatal,
}

impl Answer {
    /// The status the call returns (for well-formed arguments when it runs).
    pub fn status(self) -> fmi2Status {
        match self {
            Answer::Runs => fmi2Status_fmi2OK,
            Answer::Ignored => fmi2Status_fmi2Discard,
            Answer::Illegal | Answer::NotSupported => fmi2Status_fmi2Error,
            Answer::Fatal => fmi2Status_fmi2Fatal,
        }
    }
}

/// What the one guard of the API (`api::guard`) asks of a call, whichever FMI version's table
/// it comes from: its C name, the table's answer in the instance's state, the reason it is
/// ignored, whether it may discard, and the name of the state as that version names it.
pub trait Call: Copy {
    fn name(self) -> &'static str;
    fn answer(self, s: State) -> Answer;
    fn ignored_because(self) -> Option<&'static str>;
    fn may_discard(self) -> bool;
    fn state_name(self, s: State) -> &'static str;
}

impl Call for Func {
    fn name(self) -> &'static str {
        Func::name(self)
    }
    fn answer(self, s: State) -> Answer {
        answer(self, s)
    }
    fn ignored_because(self) -> Option<&'static str> {
        ignored_because(self)
    }
    fn may_discard(self) -> bool {
        may_discard(self)
    }
    fn state_name(self, s: State) -> &'static str {
        s.name()
    }
}

/// The answer to `f` in state `s`: the one decision of the guard.
pub fn answer(f: Func, s: State) -> Answer {
    if s == State::Fatal && !is_allowed(f, s) {
        // nothing is trusted after a fatal error
        Answer::Fatal
    } else if !is_supported(f) {
        Answer::NotSupported
    } else if !is_allowed(f, s) {
        Answer::Illegal
    } else if ignored_because(f).is_some() {
        Answer::Ignored
    } else {
        Answer::Runs
    }
}

/// The call table as Markdown: one row per function, one column per state, each cell what the
/// call returns there for well-formed arguments (the fmi2-cs README shows it; `fmu_build
/// --readme` writes it there and `--check` compares).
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
    for &f in Func::ALL {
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
    fn fmu_state_functions_share_one_mask_with_reset_including_instantiated() {
        // FMI 2.0.4 section 4.2.4: every FMU-state function may be called wherever
        // fmi2Reset may, right after fmi2Instantiate included
        use Func::*;
        for f in [
            GetFMUstate,
            SetFMUstate,
            FreeFMUstate,
            SerializedFMUstateSize,
            SerializeFMUstate,
            DeSerializeFMUstate,
        ] {
            assert_eq!(allowed_states(f), allowed_states(Reset), "{}", f.name());
            assert_eq!(answer(f, State::Instantiated), Answer::Runs);
        }
    }

    #[test]
    fn derivative_calls_are_ignored_where_allowed_and_illegal_elsewhere() {
        use Func::*;
        assert_eq!(
            answer(SetRealInputDerivatives, State::StepComplete),
            Answer::Ignored
        );
        assert_eq!(
            answer(SetRealInputDerivatives, State::Terminated),
            Answer::Illegal
        );
        assert_eq!(
            answer(GetRealOutputDerivatives, State::Error),
            Answer::Ignored
        );
        assert_eq!(
            answer(GetRealOutputDerivatives, State::Instantiated),
            Answer::Illegal
        );
        assert_eq!(
            answer(GetDirectionalDerivative, State::StepComplete),
            Answer::NotSupported
        );
        assert_eq!(answer(DoStep, State::Fatal), Answer::Fatal);
        assert_eq!(answer(FreeInstance, State::Fatal), Answer::Runs);
        assert!(may_discard(DoStep) && may_discard(SetRealInputDerivatives));
        assert!(!may_discard(ExitInitializationMode) && !may_discard(SetReal));
    }

    #[test]
    fn the_readme_shows_the_call_table_rendered_from_this_table() {
        let readme = include_str!("../README.md");
        let table = call_table_markdown();
        assert_eq!(table.lines().count(), 2 + Func::ALL.len());
        assert!(
            readme.contains(&table),
            "fmi2-cs/README.md: the call table is stale, run `make readme`"
        );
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
