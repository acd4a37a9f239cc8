//! What a model provides to the generic FMI 2.0 layer: one declaration of its variables and a
//! small set of life-cycle hooks. Nothing here knows what the model simulates.

use crate::logging::LogCategory;
use crate::status::Fmi2Result;
use state_io::{StateReader, StateWriter};

/// FMI 2.0 causality (subset used by co-simulation slaves).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
}

/// FMI 2.0 variability.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// FMI 2.0 `initial` attribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// Type-specific part of a variable declaration: start value, range, unit and the accessors
/// into the model (the accessors are how the single declaration reaches the model's fields).
pub enum Kind<M> {
    Real {
        start: Option<f64>,
        min: Option<f64>,
        max: Option<f64>,
        unit: Option<&'static str>,
        display_unit: Option<&'static str>,
        get: fn(&M) -> f64,
        set: Option<fn(&mut M, f64)>,
    },
    Integer {
        start: Option<i32>,
        min: Option<i32>,
        max: Option<i32>,
        get: fn(&M) -> i32,
        set: Option<fn(&mut M, i32)>,
    },
    Boolean {
        start: Option<bool>,
        get: fn(&M) -> bool,
        set: Option<fn(&mut M, bool)>,
    },
}

/// One variable, declared once. Its value reference is its position in the model's table.
pub struct Variable<M> {
    pub name: &'static str,
    pub description: &'static str,
    pub causality: Causality,
    pub variability: Variability,
    pub kind: Kind<M>,
}

/// The value type of a variable, for the API's type checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueType {
    Real,
    Integer,
    Boolean,
}

impl<M> Variable<M> {
    /// A Real variable; refine with the builder methods below.
    pub const fn real(
        name: &'static str,
        description: &'static str,
        causality: Causality,
        variability: Variability,
        get: fn(&M) -> f64,
    ) -> Self {
        Variable {
            name,
            description,
            causality,
            variability,
            kind: Kind::Real {
                start: None,
                min: None,
                max: None,
                unit: None,
                display_unit: None,
                get,
                set: None,
            },
        }
    }

    pub const fn integer(
        name: &'static str,
        description: &'static str,
        causality: Causality,
        variability: Variability,
        get: fn(&M) -> i32,
    ) -> Self {
        Variable {
            name,
            description,
            causality,
            variability,
            kind: Kind::Integer {
                start: None,
                min: None,
                max: None,
                get,
                set: None,
            },
        }
    }

    pub const fn boolean(
        name: &'static str,
        description: &'static str,
        causality: Causality,
        variability: Variability,
        get: fn(&M) -> bool,
    ) -> Self {
        Variable {
            name,
            description,
            causality,
            variability,
            kind: Kind::Boolean {
                start: None,
                get,
                set: None,
            },
        }
    }

    /// Real: start value and setter.
    pub const fn start_real(mut self, v: f64, setter: fn(&mut M, f64)) -> Self {
        if let Kind::Real {
            ref mut start,
            ref mut set,
            ..
        } = self.kind
        {
            *start = Some(v);
            *set = Some(setter);
        }
        self
    }

    /// Real: a start value without a setter (the value of a constant).
    pub const fn constant_real(mut self, v: f64) -> Self {
        if let Kind::Real { ref mut start, .. } = self.kind {
            *start = Some(v);
        }
        self
    }

    /// Real: range `[lo, hi]` (use `f64::INFINITY` etc. for an open side).
    pub const fn range(mut self, lo: f64, hi: f64) -> Self {
        if let Kind::Real {
            ref mut min,
            ref mut max,
            ..
        } = self.kind
        {
            if lo.is_finite() {
                *min = Some(lo);
            }
            if hi.is_finite() {
                *max = Some(hi);
            }
        }
        self
    }

    /// Real: unit and (optional) display unit.
    pub const fn unit(mut self, u: &'static str, display: Option<&'static str>) -> Self {
        if let Kind::Real {
            ref mut unit,
            ref mut display_unit,
            ..
        } = self.kind
        {
            *unit = Some(u);
            *display_unit = display;
        }
        self
    }

    /// Integer: start value, range and setter.
    pub const fn start_integer(
        mut self,
        v: i32,
        lo: i32,
        hi: i32,
        setter: fn(&mut M, i32),
    ) -> Self {
        if let Kind::Integer {
            ref mut start,
            ref mut min,
            ref mut max,
            ref mut set,
            ..
        } = self.kind
        {
            *start = Some(v);
            *min = Some(lo);
            *max = Some(hi);
            *set = Some(setter);
        }
        self
    }

    /// Integer output range (no start: calculated).
    pub const fn integer_range(mut self, lo: i32, hi: i32) -> Self {
        if let Kind::Integer {
            ref mut min,
            ref mut max,
            ..
        } = self.kind
        {
            *min = Some(lo);
            *max = Some(hi);
        }
        self
    }

    /// Boolean: start value and setter.
    pub const fn start_boolean(mut self, v: bool, setter: fn(&mut M, bool)) -> Self {
        if let Kind::Boolean {
            ref mut start,
            ref mut set,
            ..
        } = self.kind
        {
            *start = Some(v);
            *set = Some(setter);
        }
        self
    }

    pub fn value_type(&self) -> ValueType {
        match self.kind {
            Kind::Real { .. } => ValueType::Real,
            Kind::Integer { .. } => ValueType::Integer,
            Kind::Boolean { .. } => ValueType::Boolean,
        }
    }

    /// Declared with a setter (parameters and inputs).
    pub fn has_setter(&self) -> bool {
        match self.kind {
            Kind::Real { set, .. } => set.is_some(),
            Kind::Integer { set, .. } => set.is_some(),
            Kind::Boolean { set, .. } => set.is_some(),
        }
    }

    pub fn has_start(&self) -> bool {
        match self.kind {
            Kind::Real { start, .. } => start.is_some(),
            Kind::Integer { start, .. } => start.is_some(),
            Kind::Boolean { start, .. } => start.is_some(),
        }
    }

    /// The FMI `initial` attribute implied by causality, variability and the presence of a
    /// start value (FMI 2.0.4 section 2.2.7, the table of `initial`): cases A (constants) and
    /// B (parameters) are exact; C (calculated parameters, fixed and tunable locals) approx
    /// with a start and calculated without; D (inputs) has no `initial`; E (discrete and
    /// continuous outputs and locals) exact with a start and calculated without.
    pub fn initial(&self) -> Option<Initial> {
        use Causality::*;
        use Variability::*;
        let start = self.has_start();
        match (self.causality, self.variability) {
            (Input, _) => None,
            (_, Constant) | (Parameter, _) => Some(Initial::Exact),
            (CalculatedParameter, _) | (Local, Fixed | Tunable) if start => Some(Initial::Approx),
            (CalculatedParameter, _) | (Local, Fixed | Tunable) => Some(Initial::Calculated),
            (Output | Local, _) if start => Some(Initial::Exact),
            (Output | Local, _) => Some(Initial::Calculated),
        }
    }

    /// Whether the declaration is one FMI 2.0 allows (section 2.2.7): the causality and
    /// variability combination of the standard's table, `continuous` for Reals only, a start
    /// value for parameters, inputs and constants, a setter only with a start value and never
    /// on a constant. The modelDescription is written only from declarations that pass.
    pub fn check(&self) -> Result<(), String> {
        use Causality::*;
        use Variability::*;
        let legal = match self.causality {
            Parameter | CalculatedParameter => matches!(self.variability, Fixed | Tunable),
            Input => matches!(self.variability, Discrete | Continuous),
            Output => matches!(self.variability, Constant | Discrete | Continuous),
            Local => true,
        };
        let why = if !legal {
            format!(
                "causality {:?} with variability {:?} is not allowed",
                self.causality, self.variability
            )
        } else if self.variability == Continuous && self.value_type() != ValueType::Real {
            format!("a {:?} variable cannot be continuous", self.value_type())
        } else if !self.has_start()
            && (matches!(self.causality, Parameter | Input) || self.variability == Constant)
        {
            format!(
                "a {:?} {:?} variable needs a start value",
                self.variability, self.causality
            )
        } else if self.has_setter() && self.variability == Constant {
            "a constant cannot have a setter".to_string()
        } else if self.has_setter() && !self.has_start() {
            "a setter without a start value".to_string()
        } else {
            return Ok(());
        };
        Err(format!("variable '{}': {why}", self.name))
    }
}

/// Why an input value was not taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InputFault {
    /// NaN or infinite
    NotFinite,
    /// below the declared `min`
    BelowMin(f64),
    /// above the declared `max`
    AboveMax(f64),
}

/// An input value the layer did not take: the input keeps its previous value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RejectedInput {
    pub vr: u32,
    pub name: &'static str,
    /// the value offered (an Integer converted)
    pub value: f64,
    pub fault: InputFault,
}

/// Default experiment of the modelDescription.
#[derive(Clone, Copy, Debug)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

/// A unit definition: SI base-unit exponents and display units (name, factor, offset).
pub struct UnitDef {
    pub name: &'static str,
    /// exponents (kg, m, s, rad) of the SI base units
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub rad: i32,
    /// `value_in_SI = factor * value` (1 for coherent SI units)
    pub factor: f64,
    /// display units: (name, factor) with `display = factor * value`
    pub display: &'static [(&'static str, f64)],
}

/// A co-simulation model as the generic layer sees it.
///
/// The layer owns the life cycle: it applies every declared start value through the setters
/// on instantiation and reset, calls [`Fmi2Model::initialize`] on leaving initialization mode
/// (and lazily before reading values in initialization mode), and [`Fmi2Model::do_step`] for
/// each communication step.
pub trait Fmi2Model: Clone + Send + 'static {
    const MODEL_IDENTIFIER: &'static str;
    const MODEL_NAME: &'static str;
    const DESCRIPTION: &'static str;
    /// The model's version (`version` of the modelDescription); part of the GUID.
    const VERSION: &'static str;
    /// `generationTool` of the modelDescription; part of the GUID.
    const GENERATION_TOOL: &'static str = concat!("fmi2-cs ", env!("CARGO_PKG_VERSION"));
    /// Format version of the model's serialized state (bump on any layout change).
    const STATE_VERSION: u32;
    /// Largest communication step accepted (s): the work of a step grows with its size, so an
    /// absurd step (1e300 s) is refused instead of running for ever.
    const MAX_STEP_SIZE: f64 = f64::INFINITY;
    /// The log categories of the modelDescription (the layer's, [`LogCategory::DEFAULT`],
    /// unless a model has reasons to declare others).
    const LOG_CATEGORIES: &'static [LogCategory] = LogCategory::DEFAULT;

    /// The one declaration of the model's variables; value reference = index.
    fn variables() -> &'static [Variable<Self>];
    fn units() -> &'static [UnitDef];
    fn default_experiment() -> DefaultExperiment;
    /// HTML fragment documenting equations and defaults (for `documentation/index.html`).
    fn documentation() -> &'static str;

    /// A model with all fields at neutral values; the layer then applies the start values.
    fn blank() -> Self;
    /// Build the internal model from the parameters (validating them) and compute the
    /// calculated parameters and initial outputs. Called once per initialization; must be
    /// idempotent until the first step. A refusal is an `Error` (a plain message converts; a
    /// `Discard` is answered as an error, which the functions that initialize may not
    /// discard).
    fn initialize(&mut self) -> Fmi2Result;
    /// Advance from `t` by `h > 0` (the layer has checked the communication point). A step the
    /// model cannot complete but that leaves the instance usable is a
    /// [`Fmi2Error::Discard`](crate::Fmi2Error::Discard): the layer keeps the time at `t` and
    /// moves to `stepFailed`, where the master may restore an FMU state; the model's values
    /// need not be those of `t` then. Any other error moves the instance to the error state.
    fn do_step(&mut self, t: f64, h: f64) -> Fmi2Result;
    /// A tunable parameter was changed after initialization. A refusal is an `Error` (a
    /// `Discard` is answered as an error: `fmi2SetReal` may not discard).
    fn tunable_changed(&mut self) -> Fmi2Result {
        Ok(())
    }
    /// An input value was not taken (not finite, or outside the declared range): the input
    /// keeps its previous value and the call returns `fmi2Warning` with a log line naming the
    /// input, the value and the reason. A model that reads its inputs as measurements can
    /// count or report the fault here; the default ignores it.
    fn input_rejected(&mut self, _input: &RejectedInput) {}
    /// A message the model wants logged (category `logEvents`, status OK). The layer drains
    /// it after every successful `do_step`; models without messages keep the default.
    fn take_log(&mut self) -> Option<String> {
        None
    }
    /// Drop pending messages unformatted (the layer calls this instead of `take_log` when
    /// logEvents is off, so that no text is built).
    fn clear_log(&mut self) {
        while self.take_log().is_some() {}
    }
    /// Checks internal states just restored by [`Fmi2Model::read_state`] from serialized
    /// bytes against the time restored from the same bytes: a model whose states count time
    /// (a sample index) refuses a state that does not match it, instead of catching up on
    /// (or waiting for) the difference in its next step. Models without such states keep the
    /// default.
    fn check_restored_time(&self, _time: f64) -> Result<(), String> {
        Ok(())
    }
    /// Serialize the internal states (the layer has already written every settable variable).
    fn write_state(&self, w: &mut StateWriter);
    /// Restore the internal states written by [`Fmi2Model::write_state`]. The settable
    /// variables are already restored (the model rebuilds from them as needed). Either fully
    /// succeeds or returns an error (the layer then keeps the previous state).
    fn read_state(&mut self, r: &mut StateReader) -> Result<(), String>;
}
