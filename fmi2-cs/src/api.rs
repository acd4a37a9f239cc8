//! The FMI 2.0 C API as generic functions over a model. [`export_fmi2!`](crate::export_fmi2)
//! instantiates them as `#[no_mangle] extern "C"` symbols in a model's cdylib.
//!
//! Every function that takes an instance enters through [`guard`], the one door: NULL or
//! foreign instance → `fmi2Error`; otherwise the table of `state_machine.rs` answers
//! ([`answer`]): a call it does not allow in the instance's state → "<function>: illegal call
//! sequence in state <state>" (or "not supported" for a function allowed in no state), logged,
//! `fmi2Error`; an ignored call → `fmi2Discard` with its reason; else the body runs. The call
//! is named in every log line from its [`Func`]; the warnings of the body are logged and make
//! the status `fmi2Warning`; a failure of the body is logged and returned with its status
//! ([`Fmi2Error`]; a discard where the function may not discard becomes an error); a panic is
//! caught and becomes `fmi2Fatal` with a logged message. An error moves the instance to the
//! error state, a fatal error to the fatal state, as FMI 2.0 prescribes; a warning or a
//! discard changes no state (a discarded step apart, which is in `stepFailed`).

use crate::instance::Instance;
use crate::logging::{LogCategory, Logger};
use crate::model::Fmi2Model;
use crate::state_machine::{ignored_because, is_supported, Answer, Call, Func, State};
use crate::status::{Fmi2Error, Fmi2Result};
use crate::types::*;
use crate::xml;
use std::any::TypeId;
use std::collections::BTreeSet;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::RwLock;

pub const OK: fmi2Status = fmi2Status_fmi2OK;
pub const WARNING: fmi2Status = fmi2Status_fmi2Warning;
pub const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
pub const ERROR: fmi2Status = fmi2Status_fmi2Error;
pub const FATAL: fmi2Status = fmi2Status_fmi2Fatal;

/// The refusal of a function the modelDescription declares unsupported.
pub(crate) const NOT_SUPPORTED: &str = "not supported by this FMU (see its modelDescription)";

/// The live instances of this library: (address, model type). A component is used only if
/// its address is here with the model type of the function called, so a NULL, freed or
/// foreign pointer (an instance of another model, another FMU's, any memory) is refused
/// without being read: the check depends on no field layout. In an FMU binary there is one
/// model type; the type tells models apart in a process that links several (tests).
static LIVE: RwLock<BTreeSet<(usize, TypeId)>> = RwLock::new(BTreeSet::new());

fn key<M: Fmi2Model>(c: fmi2Component) -> (usize, TypeId) {
    (c as usize, TypeId::of::<M>())
}

pub(crate) fn register<M: Fmi2Model>(c: fmi2Component) {
    LIVE.write()
        .unwrap_or_else(|e| e.into_inner())
        .insert(key::<M>(c));
}

/// Removes `c` from the live instances; false if it was not one.
fn unregister<M: Fmi2Model>(c: fmi2Component) -> bool {
    LIVE.write()
        .unwrap_or_else(|e| e.into_inner())
        .remove(&key::<M>(c))
}

/// The instance behind a component pointer, if it is a live instance of `M`.
///
/// # Safety
/// The master calls one instance from one thread at a time (FMI 2.0), so no other call frees
/// it while the returned reference lives.
unsafe fn instance<'a, M: Fmi2Model>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
    let live = LIVE.read().unwrap_or_else(|e| e.into_inner());
    // SAFETY: registered by `instantiate` from Box::into_raw and not freed since
    live.contains(&key::<M>(c))
        .then(|| unsafe { &mut *(c as *mut Instance<M>) })
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

/// The one guard of every instance function: checks the instance and the call table, names
/// the call `func` in the log, runs `body`, logs and records failures, turns a panic into
/// `fmi2Fatal`.
///
/// # Safety
/// `c` as for `instance`.
pub unsafe fn guard<M: Fmi2Model>(
    c: fmi2Component,
    func: impl Call,
    body: impl FnOnce(&mut Instance<M>) -> Fmi2Result<fmi2Status>,
) -> fmi2Status {
    let Some(inst) = (unsafe { instance::<M>(c) }) else {
        return ERROR;
    };
    let name = func.name();
    match func.answer(inst.state) {
        Answer::Fatal => {
            let msg = format!("{name}: instance is in state fatal");
            inst.logger.log(FATAL, LogCategory::StatusFatal, &msg);
            return FATAL;
        }
        Answer::NotSupported => {
            inst.log_call(name);
            return fail(inst, func, Fmi2Error::Error(NOT_SUPPORTED.into()));
        }
        Answer::Illegal => {
            inst.log_call(name);
            let why = format!(
                "illegal call sequence in state {}",
                func.state_name(inst.state)
            );
            return fail(inst, func, Fmi2Error::Error(why));
        }
        Answer::Ignored => {
            inst.log_call(name);
            let why = func.ignored_because().unwrap_or("ignored");
            return fail(inst, func, Fmi2Error::Discard(why.into()));
        }
        Answer::Runs => inst.log_call(name),
    }
    let result = catch_unwind(AssertUnwindSafe(|| body(inst)));
    let mut status = OK;
    for w in inst.take_warnings() {
        inst.logger
            .log(WARNING, LogCategory::StatusWarning, &format!("{name}: {w}"));
        status = WARNING;
    }
    match result {
        Ok(Ok(s)) => s.max(status),
        Ok(Err(Fmi2Error::Discard(m))) if !func.may_discard() => {
            // a hook's discard where the standard has none: the call failed
            let msg = format!("{m} (a discard, which {name} may not return)");
            fail(inst, func, Fmi2Error::Error(msg))
        }
        Ok(Err(e)) => fail(inst, func, e),
        Err(p) => {
            // the instance itself is intact memory: record the fault and refuse further use
            let msg = format!("internal error (panic): {}", panic_message(&*p));
            fail(inst, func, Fmi2Error::Fatal(msg))
        }
    }
}

/// A failed call: logged in the category of its status with the call's name, the instance
/// moved to the error or fatal state (a discard leaves the state to the operation: a
/// discarded step is in `stepFailed`).
fn fail<M: Fmi2Model>(inst: &mut Instance<M>, func: impl Call, e: Fmi2Error) -> fmi2Status {
    let (category, next) = match e {
        Fmi2Error::Discard(_) => (LogCategory::StatusDiscard, None),
        Fmi2Error::Error(_) => (LogCategory::StatusError, Some(State::Error)),
        Fmi2Error::Fatal(_) => (LogCategory::StatusFatal, Some(State::Fatal)),
    };
    if inst.logger.wants(e.status(), category) {
        let msg = format!("{}: {}", func.name(), e.message());
        inst.logger.log(e.status(), category, &msg);
    }
    if let Some(s) = next {
        inst.state = s;
    }
    e.status()
}

/// A checked view of a C array: NULL is allowed only for `n == 0`.
///
/// # Safety
/// When non-NULL, `p` must point to `n` readable elements (the caller's contract in FMI).
pub unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Fmi2Result<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    check_array(p.is_null(), n, std::mem::size_of::<T>(), what)?;
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// # Safety
/// As for [`slice()`], for writable elements.
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Fmi2Result<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    check_array(p.is_null(), n, std::mem::size_of::<T>(), what)?;
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

fn check_array(null: bool, n: usize, size: usize, what: &str) -> Fmi2Result {
    if null {
        return Err(format!("{what} is NULL with nvr = {n}").into());
    }
    if n > isize::MAX as usize / size.max(1) {
        return Err(format!("nvr = {n} is too large").into());
    }
    Ok(())
}

/// # Safety
/// `s` must be NULL or a NUL-terminated string.
pub(crate) unsafe fn c_str<'a>(s: *const c_char) -> Option<&'a str> {
    if s.is_null() {
        None
    } else {
        unsafe { CStr::from_ptr(s) }.to_str().ok()
    }
}

pub fn types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn version() -> *const c_char {
    c"2.0".as_ptr()
}

/// fmi2Instantiate: NULL (with a logged reason where a logger exists) for a wrong GUID, a
/// Model-Exchange request, NULL callbacks.
///
/// # Safety
/// Pointers as in the FMI 2.0 standard (NULL is checked).
pub unsafe fn instantiate<M: Fmi2Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    _resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let r = catch_unwind(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        let f = unsafe { &*functions };
        if f.logger.is_none() {
            return std::ptr::null_mut();
        }
        let name = unsafe { c_str(instance_name) }.unwrap_or("");
        let logger = Logger::new(f.logger, f.componentEnvironment, name, logging_on != 0);
        let fail = |msg: String| {
            logger.log(
                ERROR,
                LogCategory::StatusError,
                &format!("fmi2Instantiate: {msg}"),
            );
            std::ptr::null_mut()
        };
        if instance_name.is_null() || name.is_empty() {
            return fail("instanceName must be a non-empty string".into());
        }
        if fmu_type != fmi2Type_fmi2CoSimulation {
            return fail(format!(
                "{} supports Co-Simulation only (fmuType = {fmu_type})",
                M::MODEL_IDENTIFIER
            ));
        }
        if let Err(why) = xml::check::<M>() {
            return fail(why);
        }
        let expected = xml::guid::<M>();
        match unsafe { c_str(guid) } {
            Some(g) if g == expected => {}
            g => {
                return fail(format!(
                    "wrong GUID {:?}, this FMU has {expected}",
                    g.unwrap_or("")
                ))
            }
        }
        let inst = Box::new(Instance::<M>::new(logger, expected));
        inst.log_event(&format!("instantiated {}", M::MODEL_IDENTIFIER));
        let c = Box::into_raw(inst) as fmi2Component;
        register::<M>(c);
        c
    });
    r.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` as for [`guard`].
pub unsafe fn free_instance<M: Fmi2Model>(c: fmi2Component) {
    unsafe { free_instance_as::<M>(c, Func::FreeInstance) }
}

/// fmi2FreeInstance and fmi3FreeInstance (`func`).
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn free_instance_as<M: Fmi2Model>(c: fmi2Component, func: impl Call) {
    let allowed = unsafe { guard::<M>(c, func, |_| Ok(OK)) };
    if allowed == OK && unregister::<M>(c) {
        // SAFETY: created by Box::into_raw in instantiate and live until just now; no
        // reference to it remains. Its FMU states go with it.
        let _ = catch_unwind(AssertUnwindSafe(|| {
            drop(unsafe { Box::from_raw(c as *mut Instance<M>) })
        }));
    }
}

/// # Safety
/// `categories` must point to `n` C strings when `n > 0`.
pub unsafe fn set_debug_logging<M: Fmi2Model>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe { set_debug_logging_as::<M>(c, Func::SetDebugLogging, on != 0, n, categories) }
}

/// fmi2SetDebugLogging and fmi3SetDebugLogging (`func`).
///
/// # Safety
/// `categories` must point to `n` C strings when `n > 0`.
pub unsafe fn set_debug_logging_as<M: Fmi2Model>(
    c: fmi2Component,
    func: impl Call,
    on: bool,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, func, |i| {
            let cats = slice(categories, n, "categories")?;
            if cats.is_empty() {
                i.logger.set_all(on);
                return Ok(OK);
            }
            let mut status = OK;
            for &cat in cats {
                let name = c_str(cat).ok_or("NULL category")?;
                if !i.logger.set_category(name, on) {
                    let msg = format!("{}: unknown log category '{name}' ignored", func.name());
                    i.logger.log(WARNING, LogCategory::StatusWarning, &msg);
                    status = WARNING;
                }
            }
            Ok(status)
        })
    }
}

/// # Safety
/// `c` as for [`guard`].
pub unsafe fn setup_experiment<M: Fmi2Model>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start: fmi2Real,
    stop_defined: fmi2Boolean,
    stop: fmi2Real,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, Func::SetupExperiment, |i| {
            i.setup_experiment(start, (stop_defined != 0).then_some(stop))?;
            Ok(OK)
        })
    }
}

/// A function without arguments besides the instance: `op` behind the guard of `func`.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn simple<M: Fmi2Model>(
    c: fmi2Component,
    func: impl Call,
    op: fn(&mut Instance<M>) -> Fmi2Result,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, func, |i| {
            op(i)?;
            Ok(OK)
        })
    }
}

macro_rules! get_set {
    ($get:ident, $set:ident, $ty:ty, $gfunc:ident, $sfunc:ident) => {
        /// # Safety
        /// `vr` and `value` must point to `nvr` elements (checked for NULL).
        pub unsafe fn $get<M: Fmi2Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $ty,
        ) -> fmi2Status {
            unsafe {
                guard::<M>(c, Func::$gfunc, |i| {
                    let vrs = slice(vr, nvr, "vr")?;
                    let out = slice_mut(value, nvr, "value")?;
                    i.$get(vrs, out)?;
                    Ok(OK)
                })
            }
        }

        /// # Safety
        /// `vr` and `value` must point to `nvr` elements (checked for NULL).
        pub unsafe fn $set<M: Fmi2Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $ty,
        ) -> fmi2Status {
            unsafe {
                guard::<M>(c, Func::$sfunc, |i| {
                    let vrs = slice(vr, nvr, "vr")?;
                    let vals = slice(value, nvr, "value")?;
                    i.$set(vrs, vals)?;
                    Ok(OK)
                })
            }
        }
    };
}

get_set!(get_real, set_real, fmi2Real, GetReal, SetReal);
get_set!(
    get_integer,
    set_integer,
    fmi2Integer,
    GetInteger,
    SetInteger
);
get_set!(
    get_boolean,
    set_boolean,
    fmi2Boolean,
    GetBoolean,
    SetBoolean
);

/// fmi2GetString and fmi2SetString (`func`): the model has no String variables, so any value
/// reference is unknown.
///
/// # Safety
/// As for the other getters.
pub unsafe fn get_set_string<M: Fmi2Model>(
    c: fmi2Component,
    func: Func,
    vr: *const fmi2ValueReference,
    nvr: usize,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, func, |_| match slice(vr, nvr, "vr")?.first() {
            None => Ok(OK),
            Some(v) => Err(format!("unknown value reference {v} (no String variables)").into()),
        })
    }
}

/// # Safety
/// `c` as for [`guard`].
pub unsafe fn do_step<M: Fmi2Model>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, Func::DoStep, |i| {
            i.do_step(t, h)?;
            Ok(OK)
        })
    }
}

/// A function declared unsupported in the modelDescription: the call table allows it in no
/// state, so the guard refuses it.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn unsupported<M: Fmi2Model>(c: fmi2Component, func: Func) -> fmi2Status {
    debug_assert!(!is_supported(func), "{} is supported", func.name());
    unsafe { guard::<M>(c, func, |_| Err(Fmi2Error::Error(NOT_SUPPORTED.into()))) }
}

/// A function the table ignores where it allows it (`fmi2Discard` with the reason, see
/// `state_machine::ignored_because`) and refuses elsewhere: the guard answers it, the body
/// never runs.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn ignored<M: Fmi2Model>(c: fmi2Component, func: Func) -> fmi2Status {
    debug_assert!(
        ignored_because(func).is_some(),
        "{} is not ignored",
        func.name()
    );
    unsafe { guard::<M>(c, func, |_| Ok(DISCARD)) }
}

/// The common part of the status getters: `value` checked for NULL, and the one status kind
/// `kind` this getter answers (`read` gives its value); any other kind is `fmi2Discard`
/// (FMI 2.0 CS 4.2.3), without a log line: the status is just not available.
///
/// # Safety
/// `value` must be NULL or writable.
unsafe fn status_getter<M: Fmi2Model, T>(
    c: fmi2Component,
    func: Func,
    s: fmi2StatusKind,
    kind: fmi2StatusKind,
    value: *mut T,
    read: impl FnOnce(&Instance<M>) -> T,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, func, |i| {
            let v = value.as_mut().ok_or("value is NULL")?;
            if s == kind {
                *v = read(i);
                Ok(OK)
            } else {
                Ok(DISCARD)
            }
        })
    }
}

/// The status of the last `fmi2DoStep`: `fmi2DoStep` never returns `fmi2Pending`, so this is
/// `fmi2Discard` after a discarded step (in stepFailed, or terminated from there) and `fmi2OK`
/// otherwise (a failed step leaves the instance in the error state, where the status getters
/// are refused). It is part of an FMU state, so it is right after `fmi2SetFMUstate` too.
///
/// # Safety
/// `value` must be NULL or writable.
pub unsafe fn get_status<M: Fmi2Model>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    let kind = fmi2StatusKind_fmi2DoStepStatus;
    unsafe {
        status_getter::<M, _>(c, Func::GetStatus, s, kind, value, |i| {
            if i.last_step_ok {
                OK
            } else {
                DISCARD
            }
        })
    }
}

/// The end of the last successful communication step (the time does not move on a discard).
///
/// # Safety
/// `value` must be NULL or writable.
pub unsafe fn get_real_status<M: Fmi2Model>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    let kind = fmi2StatusKind_fmi2LastSuccessfulTime;
    unsafe { status_getter::<M, _>(c, Func::GetRealStatus, s, kind, value, |i| i.time) }
}

/// # Safety
/// `value` must be NULL or writable.
pub unsafe fn get_boolean_status<M: Fmi2Model>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let kind = fmi2StatusKind_fmi2Terminated;
    unsafe {
        status_getter::<M, _>(c, Func::GetBooleanStatus, s, kind, value, |_| {
            fmi2False as fmi2Boolean
        })
    }
}

/// The refusal of an FMU-state handle the instance does not hold (NULL, freed, another
/// instance's, anything else): `fmi2Discard`, the instance goes on unchanged.
fn foreign_state(h: fmi2FMUstate) -> Fmi2Error {
    Fmi2Error::Discard(format!(
        "FMUstate {h:?} is not a state of this instance (NULL, freed or foreign): nothing done"
    ))
}

/// The FMU-state functions serve both versions: `func` is the call of the version's table
/// (FMI 2.0's `GetFMUstate`, FMI 3.0's `GetFMUState`, ...).
///
/// # Safety
/// `state` must be NULL or point to an `fmi2FMUstate`.
pub unsafe fn get_fmu_state_as<M: Fmi2Model>(
    c: fmi2Component,
    func: impl Call,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, func, |i| {
            let slot = state.as_mut().ok_or("FMUstate is NULL")?;
            let s = i.snapshot();
            i.hold(slot, s);
            Ok(OK)
        })
    }
}

/// # Safety
/// `state` as made by this FMU.
pub unsafe fn set_fmu_state_as<M: Fmi2Model>(
    c: fmi2Component,
    func: impl Call,
    state: fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, func, |i| {
            let s = i.held(state).ok_or_else(|| foreign_state(state))?.clone();
            i.restore(&s);
            Ok(OK)
        })
    }
}

/// # Safety
/// `state` must be NULL or point to an `fmi2FMUstate`.
pub unsafe fn free_fmu_state_as<M: Fmi2Model>(
    c: fmi2Component,
    func: impl Call,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, func, |i| {
            let Some(slot) = state.as_mut() else {
                return Ok(OK);
            };
            if slot.is_null() {
                return Ok(OK);
            }
            if !i.release(*slot) {
                return Err(foreign_state(*slot));
            }
            *slot = std::ptr::null_mut();
            Ok(OK)
        })
    }
}

/// # Safety
/// `size` must be NULL or writable.
pub unsafe fn serialized_size_as<M: Fmi2Model>(
    c: fmi2Component,
    func: impl Call,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, func, |i| {
            let out = size.as_mut().ok_or("size is NULL")?;
            let s = i.held(state).ok_or_else(|| foreign_state(state))?;
            *out = i.serialize(s).len();
            Ok(OK)
        })
    }
}

/// # Safety
/// `bytes` must point to `size` writable bytes.
pub unsafe fn serialize_state_as<M: Fmi2Model>(
    c: fmi2Component,
    func: impl Call,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, func, |i| {
            let s = i.held(state).ok_or_else(|| foreign_state(state))?;
            let data = i.serialize(s);
            let out = slice_mut(bytes as *mut u8, data.len(), "serializedState")?;
            if size < data.len() {
                // the master asks fmi2SerializedFMUstateSize and retries: nothing written
                return Err(Fmi2Error::Discard(format!(
                    "buffer of {size} bytes, {} needed: nothing written",
                    data.len()
                )));
            }
            out.copy_from_slice(&data);
            Ok(OK)
        })
    }
}

/// # Safety
/// `bytes` must point to `size` readable bytes; `state` NULL or writable.
pub unsafe fn deserialize_state_as<M: Fmi2Model>(
    c: fmi2Component,
    func: impl Call,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, func, |i| {
            let slot = state.as_mut().ok_or("FMUstate is NULL")?;
            let data = slice(bytes as *const u8, size, "serializedState")?;
            let snap = i.deserialize(data)?;
            i.hold(slot, snap);
            Ok(OK)
        })
    }
}

/// fmi2GetFMUstate (see [`get_fmu_state_as`]).
///
/// # Safety
/// As for [`get_fmu_state_as`].
pub unsafe fn get_fmu_state<M: Fmi2Model>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe { get_fmu_state_as::<M>(c, Func::GetFMUstate, state) }
}

/// fmi2SetFMUstate (see [`set_fmu_state_as`]).
///
/// # Safety
/// As for [`set_fmu_state_as`].
pub unsafe fn set_fmu_state<M: Fmi2Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    unsafe { set_fmu_state_as::<M>(c, Func::SetFMUstate, state) }
}

/// fmi2FreeFMUstate (see [`free_fmu_state_as`]).
///
/// # Safety
/// As for [`free_fmu_state_as`].
pub unsafe fn free_fmu_state<M: Fmi2Model>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe { free_fmu_state_as::<M>(c, Func::FreeFMUstate, state) }
}

/// fmi2SerializedFMUstateSize (see [`serialized_size_as`]).
///
/// # Safety
/// As for [`serialized_size_as`].
pub unsafe fn serialized_size<M: Fmi2Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe { serialized_size_as::<M>(c, Func::SerializedFMUstateSize, state, size) }
}

/// fmi2SerializeFMUstate (see [`serialize_state_as`]).
///
/// # Safety
/// As for [`serialize_state_as`].
pub unsafe fn serialize_state<M: Fmi2Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe { serialize_state_as::<M>(c, Func::SerializeFMUstate, state, bytes, size) }
}

/// fmi2DeSerializeFMUstate (see [`deserialize_state_as`]).
///
/// # Safety
/// As for [`deserialize_state_as`].
pub unsafe fn deserialize_state<M: Fmi2Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe { deserialize_state_as::<M>(c, Func::DeSerializeFMUstate, bytes, size, state) }
}
