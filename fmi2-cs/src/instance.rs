//! One FMU instance: life-cycle state, time, logger and the model. All operations are safe
//! Rust; `api.rs` converts the C arguments. The operations assume the state check of the
//! API's guard (the call table of `state_machine.rs`); each refusal is an [`Fmi2Error`] whose
//! message names the variable or value, which the guard logs after the name of the call.

use crate::logging::{LogCategory, Logger};
use crate::model::{
    Causality, Fmi2Model, Initial, InputFault, Kind, RejectedInput, ValueType, Variability,
    Variable,
};
use crate::serialization;
use crate::snapshot::Held;
pub use crate::snapshot::Snapshot;
use crate::state_machine::State;
use crate::status::{Fmi2Error, Fmi2Result};
use crate::types::{fmi2FMUstate, fmi2Status_fmi2OK};

/// An instance: what the master's `fmi2Component` points to. The API never reads a component
/// it did not make: it looks the address up among the live instances of the model type first
/// (`api::instance`), so the layout of this struct plays no part in that check.
pub struct Instance<M: Fmi2Model> {
    pub model: M,
    pub state: State,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub logger: Logger,
    pub guid: String,
    /// the model's initialize() has run since the last change of a parameter (or, in
    /// initialization mode, of an input)
    pub initialized: bool,
    /// the last fmi2DoStep completed (or there was none): what fmi2GetStatus reports
    pub last_step_ok: bool,
    /// the FMU states handed to the master and not freed yet; dropped with the instance
    states: Vec<Held<M>>,
    /// warnings of the current call (an input value not taken), logged by the guard after the
    /// call's name; the call then returns fmi2Warning
    warnings: Vec<String>,
}

/// Relative tolerance used to compare communication points with the FMU's own time.
fn time_tolerance(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

pub type OpResult = Fmi2Result<()>;

impl<M: Fmi2Model> Instance<M> {
    pub fn new(logger: Logger, guid: String) -> Self {
        let mut inst = Instance {
            model: M::blank(),
            state: State::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            logger: logger.declaring(M::LOG_CATEGORIES),
            guid,
            initialized: false,
            last_step_ok: true,
            states: Vec::new(),
            warnings: Vec::new(),
        };
        inst.apply_start_values();
        inst
    }

    /// Every declared start value, through the declared setter: the declaration is the only
    /// place a start value is written down.
    fn apply_start_values(&mut self) {
        for v in M::variables() {
            match v.kind {
                Kind::Real {
                    start: Some(s),
                    set: Some(f),
                    ..
                } => f(&mut self.model, s),
                Kind::Integer {
                    start: Some(s),
                    set: Some(f),
                    ..
                } => f(&mut self.model, s),
                Kind::Boolean {
                    start: Some(s),
                    set: Some(f),
                    ..
                } => f(&mut self.model, s),
                _ => {}
            }
        }
    }

    pub fn log_event(&self, msg: &str) {
        self.logger.log(fmi2Status_fmi2OK, LogCategory::Events, msg);
    }

    /// A warning of the current call: logged by the guard, and the call returns fmi2Warning.
    pub fn warn(&mut self, msg: String) {
        self.warnings.push(msg);
    }

    /// The warnings of the call that just ran (taken).
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    pub fn log_call(&self, msg: &str) {
        if self.logger.is_enabled(LogCategory::Calls) {
            self.logger.log(fmi2Status_fmi2OK, LogCategory::Calls, msg);
        }
    }

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> OpResult {
        if !start.is_finite() {
            return Err(format!("startTime {start} is not finite").into());
        }
        if let Some(s) = stop {
            if s.is_nan() || s < start {
                return Err(format!("stopTime {s} is before startTime {start}").into());
            }
        }
        self.start_time = start;
        self.time = start;
        self.stop_time = stop;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> OpResult {
        self.state = State::InitializationMode;
        self.initialized = false;
        Ok(())
    }

    fn ensure_initialized(&mut self) -> OpResult {
        if !self.initialized {
            self.model.initialize()?;
            self.initialized = true;
        }
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> OpResult {
        self.ensure_initialized()?;
        self.time = self.start_time;
        self.state = State::StepComplete;
        self.log_event("initialization complete");
        Ok(())
    }

    pub fn terminate(&mut self) -> OpResult {
        self.state = State::Terminated;
        Ok(())
    }

    pub fn reset(&mut self) -> OpResult {
        self.model = M::blank();
        self.apply_start_values();
        self.state = State::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.initialized = false;
        self.last_step_ok = true;
        self.log_event("reset to start values");
        Ok(())
    }

    fn variable(vr: u32, ty: ValueType) -> Fmi2Result<&'static Variable<M>> {
        let v = M::variables()
            .get(vr as usize)
            .ok_or_else(|| format!("unknown value reference {vr}"))?;
        if v.value_type() != ty {
            return Err(format!(
                "value reference {vr} ('{}') is not of type {:?}",
                v.name, ty
            )
            .into());
        }
        Ok(v)
    }

    /// May `v` be set in the current state? (FMI 2.0, section 2.2.7 / 4.2.4)
    fn check_settable(&self, v: &Variable<M>) -> OpResult {
        let has_setter = v.has_setter();
        let initial = v.initial();
        let exact_or_approx = matches!(initial, Some(Initial::Exact) | Some(Initial::Approx));
        let input = v.causality == Causality::Input;
        let ok = has_setter
            && v.variability != Variability::Constant
            && match self.state {
                State::Instantiated => exact_or_approx || input,
                State::InitializationMode => initial == Some(Initial::Exact) || input,
                State::StepComplete => {
                    input
                        || (v.causality == Causality::Parameter
                            && v.variability == Variability::Tunable)
                }
                _ => false,
            };
        if ok {
            Ok(())
        } else {
            Err(format!(
                "variable '{}' ({:?}, {:?}) may not be set in state {}",
                v.name,
                v.causality,
                v.variability,
                self.state.name()
            )
            .into())
        }
    }

    /// After any successful set: a parameter change invalidates the initialization, and so
    /// does an input change in initialization mode (the initial values of the outputs and
    /// calculated parameters depend on the inputs too: they are recomputed on the next get
    /// or on leaving initialization mode); a tunable parameter changed while stepping is
    /// passed on to the model.
    fn after_set(&mut self, vrs: &[u32]) -> OpResult {
        let vars = M::variables();
        let any = |c: Causality| vrs.iter().any(|&vr| vars[vr as usize].causality == c);
        if self.state == State::InitializationMode && any(Causality::Input) {
            self.initialized = false;
        }
        if any(Causality::Parameter) {
            match self.state {
                State::InitializationMode | State::Instantiated => self.initialized = false,
                State::StepComplete => self.model.tunable_changed()?,
                _ => {}
            }
        }
        Ok(())
    }

    /// The common part of the three getters: lazy initialization in initialization mode, each
    /// value reference looked up with its type, `read` applied.
    fn get_values<T>(
        &mut self,
        ty: ValueType,
        vrs: &[u32],
        out: &mut [T],
        read: impl Fn(&Kind<M>, &M) -> Option<T>,
    ) -> OpResult {
        if self.state == State::InitializationMode {
            self.ensure_initialized()?;
        }
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            let v = Self::variable(*vr, ty)?;
            *o = read(&v.kind, &self.model).expect("type checked by Self::variable");
        }
        Ok(())
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> OpResult {
        self.get_values(ValueType::Real, vrs, out, |k, m| match k {
            Kind::Real { get, .. } => Some(get(m)),
            _ => None,
        })
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> OpResult {
        self.get_values(ValueType::Integer, vrs, out, |k, m| match k {
            Kind::Integer { get, .. } => Some(get(m)),
            _ => None,
        })
    }

    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32]) -> OpResult {
        self.get_values(ValueType::Boolean, vrs, out, |k, m| match k {
            Kind::Boolean { get, .. } => Some(get(m) as i32),
            _ => None,
        })
    }

    /// The common part of the three setters. Every value is checked before any is applied
    /// (type, settable in this state, `check` on the value). A parameter's bad value refuses
    /// the call (`Error`): a refused call changes no value (nor does one whose tunable change
    /// the model refuses, see `after_set`). An input's bad value (a sensor
    /// fault to the model) is not taken: the input keeps its value, the model is told
    /// ([`Fmi2Model::input_rejected`]), the call takes the other values and returns
    /// `fmi2Warning` with a line naming the input. [`after_set`](Self::after_set) follows.
    fn set_values<T: Copy + std::fmt::Display>(
        &mut self,
        ty: ValueType,
        vrs: &[u32],
        vals: &[T],
        check: impl Fn(&Kind<M>, T) -> Result<(), InputFault>,
        as_f64: impl Fn(T) -> f64,
        apply: impl Fn(&Kind<M>, &mut M, T),
    ) -> OpResult {
        for (vr, &x) in vrs.iter().zip(vals) {
            let v = Self::variable(*vr, ty)?;
            self.check_settable(v)?;
            if let Err(fault) = check(&v.kind, x) {
                if v.causality != Causality::Input {
                    return Err(fault_message(v.name, x, fault).into());
                }
            }
        }
        // a tunable change the model refuses is set back: a refused call changes no value
        let tunable = self.state == State::StepComplete
            && vrs
                .iter()
                .any(|&vr| M::variables()[vr as usize].causality == Causality::Parameter);
        let before = tunable.then(|| self.model.clone());
        for (&vr, &x) in vrs.iter().zip(vals) {
            let v = &M::variables()[vr as usize];
            match check(&v.kind, x) {
                Ok(()) => apply(&v.kind, &mut self.model, x),
                Err(fault) => {
                    let keeps = match v.kind {
                        Kind::Real { get, .. } => get(&self.model).to_string(),
                        Kind::Integer { get, .. } => get(&self.model).to_string(),
                        Kind::Boolean { get, .. } => get(&self.model).to_string(),
                    };
                    self.warn(format!(
                        "{}: input not taken, it keeps {keeps}",
                        fault_message(v.name, x, fault)
                    ));
                    self.model.input_rejected(&RejectedInput {
                        vr,
                        name: v.name,
                        value: as_f64(x),
                        fault,
                    });
                }
            }
        }
        let r = self.after_set(vrs);
        if let (Err(_), Some(m)) = (&r, before) {
            self.model = m;
        }
        r
    }

    pub fn set_real(&mut self, vrs: &[u32], vals: &[f64]) -> OpResult {
        let check = |k: &Kind<M>, x: f64| match *k {
            Kind::Real { .. } if !x.is_finite() => Err(InputFault::NotFinite),
            Kind::Real { min: Some(m), .. } if x < m => Err(InputFault::BelowMin(m)),
            Kind::Real { max: Some(m), .. } if x > m => Err(InputFault::AboveMax(m)),
            _ => Ok(()),
        };
        self.set_values(
            ValueType::Real,
            vrs,
            vals,
            check,
            |x| x,
            |k, m, x| {
                if let Kind::Real { set: Some(f), .. } = k {
                    f(m, x);
                }
            },
        )
    }

    pub fn set_integer(&mut self, vrs: &[u32], vals: &[i32]) -> OpResult {
        let check = |k: &Kind<M>, x: i32| match *k {
            Kind::Integer { min: Some(m), .. } if x < m => Err(InputFault::BelowMin(m.into())),
            Kind::Integer { max: Some(m), .. } if x > m => Err(InputFault::AboveMax(m.into())),
            _ => Ok(()),
        };
        self.set_values(
            ValueType::Integer,
            vrs,
            vals,
            check,
            f64::from,
            |k, m, x| {
                if let Kind::Integer { set: Some(f), .. } = k {
                    f(m, x);
                }
            },
        )
    }

    pub fn set_boolean(&mut self, vrs: &[u32], vals: &[i32]) -> OpResult {
        let no_check = |_: &Kind<M>, _: i32| Ok(());
        self.set_values(
            ValueType::Boolean,
            vrs,
            vals,
            no_check,
            f64::from,
            |k, m, x| {
                if let Kind::Boolean { set: Some(f), .. } = k {
                    f(m, x != 0);
                }
            },
        )
    }

    /// Booleans as C `bool` (FMI 3.0's `fmi3Boolean`).
    pub fn get_bool(&mut self, vrs: &[u32], out: &mut [bool]) -> OpResult {
        self.get_values(ValueType::Boolean, vrs, out, |k, m| match k {
            Kind::Boolean { get, .. } => Some(get(m)),
            _ => None,
        })
    }

    /// Booleans as C `bool` (FMI 3.0's `fmi3Boolean`), with the rules of the other setters.
    pub fn set_bool(&mut self, vrs: &[u32], vals: &[bool]) -> OpResult {
        let no_check = |_: &Kind<M>, _: bool| Ok(());
        self.set_values(
            ValueType::Boolean,
            vrs,
            vals,
            no_check,
            |x| f64::from(u8::from(x)),
            |k, m, x| {
                if let Kind::Boolean { set: Some(f), .. } = k {
                    f(m, x);
                }
            },
        )
    }

    /// One communication step. Arguments that break the doStep contract are refused
    /// (`Error`); a step longer than the FMU takes is discarded before any work (`Discard`),
    /// and so is a step the model discards: the time stays at the last successful
    /// communication point, the instance is in `stepFailed` (FMI 2.0.4 section 4.2.2: the
    /// master may restore an FMU state and retry with a shorter step).
    pub fn do_step(&mut self, t: f64, h: f64) -> OpResult {
        let outcome = match self.check_step(t, h) {
            Ok(()) => self.model.do_step(self.time, h),
            Err(e @ Fmi2Error::Discard(_)) => Err(e),
            Err(e) => return Err(e),
        };
        match outcome {
            Ok(()) => {
                // adopt the master's time so that rounding never accumulates
                self.time = t + h;
                self.last_step_ok = true;
                if self.logger.is_enabled(LogCategory::Events) {
                    while let Some(msg) = self.model.take_log() {
                        self.log_event(&msg);
                    }
                } else {
                    self.model.clear_log();
                }
                Ok(())
            }
            Err(e @ Fmi2Error::Discard(_)) => {
                self.state = State::StepFailed;
                self.last_step_ok = false;
                Err(e)
            }
            Err(e) => Err(e),
        }
    }

    /// The strict doStep contract: a positive finite step from the FMU's own time, not past
    /// the stop time (`Error`); and a step the FMU can take: not above the model's maximum,
    /// and one the time can carry (`Discard`: a shorter step would do).
    fn check_step(&self, t: f64, h: f64) -> OpResult {
        if !(h.is_finite() && h > 0.0) {
            return Err(format!("communicationStepSize {h} must be finite and > 0").into());
        }
        if !t.is_finite() || (t - self.time).abs() > time_tolerance(self.time) {
            return Err(format!(
                "currentCommunicationPoint {t} does not match the FMU's time {}",
                self.time
            )
            .into());
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + time_tolerance(stop) {
                return Err(format!("step to {} would pass the stop time {stop}", t + h).into());
            }
        }
        if h > M::MAX_STEP_SIZE {
            return Err(Fmi2Error::Discard(format!(
                "communicationStepSize {h} exceeds this FMU's maximum of {} s",
                M::MAX_STEP_SIZE
            )));
        }
        // far from t = 0 the spacing of doubles can swallow the step: the model would
        // integrate h while the time moves by a different amount (or not at all); steps the
        // time carries within 0.1 % are taken (a Unix-epoch start time, 1.7e9 s, with 5 ms
        // steps: 5e-5)
        if ((t + h) - t - h).abs() > 1e-3 * h {
            return Err(Fmi2Error::Discard(format!(
                "communicationStepSize {h} is below the resolution of the time {t} \
                 (t + h - t = {})",
                (t + h) - t
            )));
        }
        Ok(())
    }

    pub fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            model: self.model.clone(),
            state: self.state,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            initialized: self.initialized,
            last_step_ok: self.last_step_ok,
        }
    }

    pub fn restore(&mut self, s: &Snapshot<M>) {
        self.model = s.model.clone();
        self.state = s.state;
        self.time = s.time;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.initialized = s.initialized;
        self.last_step_ok = s.last_step_ok;
    }

    /// The FMU state behind a master's handle, if this instance handed it out and it is not
    /// freed (the handle is compared, never dereferenced).
    pub fn held(&self, h: fmi2FMUstate) -> Option<&Snapshot<M>> {
        self.states.iter().find(|s| s.handle() == h).map(Held::get)
    }

    /// Stores `s` in the master's slot: over the state there if this instance holds it (FMI
    /// 2.0: a state obtained before is overwritten), else as a new one.
    pub fn hold(&mut self, slot: &mut fmi2FMUstate, s: Snapshot<M>) {
        match self.states.iter_mut().find(|h| h.handle() == *slot) {
            Some(h) => h.set(s),
            None => {
                let h = Held::new(s);
                *slot = h.handle();
                self.states.push(h);
            }
        }
    }

    /// Frees the state behind `h`; false if this instance does not hold it.
    pub fn release(&mut self, h: fmi2FMUstate) -> bool {
        match self.states.iter().position(|s| s.handle() == h) {
            Some(i) => {
                self.states.swap_remove(i);
                true
            }
            None => false,
        }
    }

    pub fn serialize(&self, s: &Snapshot<M>) -> Vec<u8> {
        serialization::serialize(&self.guid, s)
    }

    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot<M>, String> {
        serialization::deserialize(&self.guid, &self.model, bytes)
    }
}

/// The log text of a value not taken: the variable, the value, the reason.
fn fault_message<T: std::fmt::Display>(name: &str, x: T, fault: InputFault) -> String {
    match fault {
        InputFault::NotFinite => format!("value {x} for '{name}' is not finite"),
        InputFault::BelowMin(m) => format!("value {x} for '{name}' is below its min {m}"),
        InputFault::AboveMax(m) => format!("value {x} for '{name}' is above its max {m}"),
    }
}
