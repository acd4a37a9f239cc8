//! The FMI 2.0 C API as generic functions over a model. [`export_fmi2!`](crate::export_fmi2)
//! instantiates them as `#[no_mangle] extern "C"` symbols in a model's cdylib.
//!
//! Every entry point goes through [`guard`]: NULL or foreign instance → `fmi2Error`; the call
//! table of `state_machine.rs` → "illegal call sequence" (logged, `fmi2Error`); a panic is
//! caught and becomes `fmi2Fatal` with a logged message. An error moves the instance to the
//! error state, as FMI 2.0 prescribes.

use crate::instance::{Instance, Snapshot, FREED_MAGIC, INSTANCE_MAGIC, SNAPSHOT_MAGIC};
use crate::logging::{Logger, LOG_ERROR, LOG_FATAL};
use crate::model::Fmi2Model;
use crate::state_machine::{Func, State};
use crate::xml;
use fmi_sys::fmi2::*;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

pub const OK: fmi2Status = fmi2Status_fmi2OK;
pub const WARNING: fmi2Status = fmi2Status_fmi2Warning;
pub const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
pub const ERROR: fmi2Status = fmi2Status_fmi2Error;
pub const FATAL: fmi2Status = fmi2Status_fmi2Fatal;

/// The instance behind a component pointer, if it is one of ours and alive.
///
/// # Safety
/// `c` must be NULL or a pointer returned by `instantiate::<M>` (possibly freed: the magic is
/// overwritten on free so that a double free is detected while the allocator keeps the page).
unsafe fn instance<'a, M: Fmi2Model>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
    if c.is_null() || !(c as usize).is_multiple_of(std::mem::align_of::<Instance<M>>()) {
        return None;
    }
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    (inst.magic == INSTANCE_MAGIC).then_some(inst)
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

/// The one guard of every instance function: checks the instance, runs `body`, logs and
/// records errors, turns a panic into `fmi2Fatal`.
///
/// # Safety
/// `c` as for `instance`.
pub unsafe fn guard<M: Fmi2Model>(
    c: fmi2Component,
    name: &str,
    body: impl FnOnce(&mut Instance<M>) -> Result<fmi2Status, String>,
) -> fmi2Status {
    let Some(inst) = (unsafe { instance::<M>(c) }) else {
        return ERROR;
    };
    if inst.state == State::Fatal && name != "fmi2FreeInstance" {
        // nothing is trusted after a fatal error
        inst.logger.log(
            FATAL,
            LOG_FATAL,
            &format!("{name}: instance is in state fatal"),
        );
        return FATAL;
    }
    inst.log_call(name);
    match catch_unwind(AssertUnwindSafe(|| body(inst))) {
        Ok(Ok(status)) => status,
        Ok(Err(msg)) => {
            inst.logger.log(ERROR, LOG_ERROR, &msg);
            inst.state = State::Error;
            ERROR
        }
        Err(p) => {
            // the instance itself is intact memory: record the fault and refuse further use
            let msg = format!("{name}: internal error (panic): {}", panic_message(&*p));
            inst.logger.log(FATAL, LOG_FATAL, &msg);
            inst.state = State::Fatal;
            FATAL
        }
    }
}

/// A checked view of a C array: NULL is allowed only for `n == 0`.
///
/// # Safety
/// When non-NULL, `p` must point to `n` readable elements (the caller's contract in FMI).
pub unsafe fn slice<'a, T>(
    p: *const T,
    n: usize,
    what: &str,
    call: &str,
) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("{call}: {what} is NULL with nvr = {n}"));
    }
    if n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return Err(format!("{call}: nvr = {n} is too large"));
    }
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// # Safety
/// As for [`slice()`], for writable elements.
pub unsafe fn slice_mut<'a, T>(
    p: *mut T,
    n: usize,
    what: &str,
    call: &str,
) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(format!("{call}: {what} is NULL with nvr = {n}"));
    }
    if n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return Err(format!("{call}: nvr = {n} is too large"));
    }
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// # Safety
/// `s` must be NULL or a NUL-terminated string.
unsafe fn c_str<'a>(s: *const c_char) -> Option<&'a str> {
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
            logger.log(ERROR, LOG_ERROR, &format!("fmi2Instantiate: {msg}"));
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
        Box::into_raw(inst) as fmi2Component
    });
    r.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` as for [`guard`].
pub unsafe fn free_instance<M: Fmi2Model>(c: fmi2Component) {
    let Some(inst) = (unsafe { instance::<M>(c) }) else {
        return;
    };
    inst.log_call("fmi2FreeInstance");
    inst.magic = FREED_MAGIC;
    // SAFETY: created by Box::into_raw in instantiate; the magic proved it is still live
    let _ = catch_unwind(AssertUnwindSafe(|| {
        drop(unsafe { Box::from_raw(c as *mut Instance<M>) })
    }));
}

/// # Safety
/// `categories` must point to `n` C strings when `n > 0`.
pub unsafe fn set_debug_logging<M: Fmi2Model>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    const CALL: &str = "fmi2SetDebugLogging";
    unsafe {
        guard::<M>(c, CALL, |i| {
            i.check_state(Func::SetDebugLogging, CALL)?;
            let cats = slice(categories, n, "categories", CALL)?;
            if cats.is_empty() {
                i.logger.set_all(on != 0);
                return Ok(OK);
            }
            let mut status = OK;
            for &cat in cats {
                let name = c_str(cat).ok_or_else(|| format!("{CALL}: NULL category"))?;
                if !i.logger.set_category(name, on != 0) {
                    i.logger.log(
                        WARNING,
                        crate::logging::LOG_WARNING,
                        &format!("{CALL}: unknown log category '{name}' ignored"),
                    );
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
        guard::<M>(c, "fmi2SetupExperiment", |i| {
            i.setup_experiment(start, (stop_defined != 0).then_some(stop))?;
            Ok(OK)
        })
    }
}

/// # Safety
/// `c` as for [`guard`].
pub unsafe fn simple<M: Fmi2Model>(
    c: fmi2Component,
    name: &str,
    op: fn(&mut Instance<M>) -> Result<(), String>,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, name, |i| {
            op(i)?;
            Ok(OK)
        })
    }
}

macro_rules! get_set {
    ($get:ident, $set:ident, $ty:ty, $gname:literal, $sname:literal) => {
        /// # Safety
        /// `vr` and `value` must point to `nvr` elements (checked for NULL).
        pub unsafe fn $get<M: Fmi2Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $ty,
        ) -> fmi2Status {
            unsafe {
                guard::<M>(c, $gname, |i| {
                    let vrs = slice(vr, nvr, "vr", $gname)?;
                    let out = slice_mut(value, nvr, "value", $gname)?;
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
                guard::<M>(c, $sname, |i| {
                    let vrs = slice(vr, nvr, "vr", $sname)?;
                    let vals = slice(value, nvr, "value", $sname)?;
                    i.$set(vrs, vals)?;
                    Ok(OK)
                })
            }
        }
    };
}

get_set!(get_real, set_real, fmi2Real, "fmi2GetReal", "fmi2SetReal");
get_set!(
    get_integer,
    set_integer,
    fmi2Integer,
    "fmi2GetInteger",
    "fmi2SetInteger"
);
get_set!(
    get_boolean,
    set_boolean,
    fmi2Boolean,
    "fmi2GetBoolean",
    "fmi2SetBoolean"
);

/// The model has no String variables: any value reference is unknown.
///
/// # Safety
/// As for the other getters.
pub unsafe fn get_set_string<M: Fmi2Model>(
    c: fmi2Component,
    name: &'static str,
    vr: *const fmi2ValueReference,
    nvr: usize,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, name, |i| {
            let f = if name == "fmi2GetString" {
                Func::GetValues
            } else {
                Func::SetValues
            };
            i.check_state(f, name)?;
            let vrs = slice(vr, nvr, "vr", name)?;
            match vrs.first() {
                None => Ok(OK),
                Some(v) => Err(format!(
                    "{name}: unknown value reference {v} (no String variables)"
                )),
            }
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
        guard::<M>(c, "fmi2DoStep", |i| {
            i.do_step(t, h)?;
            Ok(OK)
        })
    }
}

/// A functionality declared unsupported in the modelDescription.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn unsupported<M: Fmi2Model>(c: fmi2Component, name: &'static str) -> fmi2Status {
    unsafe {
        guard::<M>(c, name, |_| {
            Err(format!(
                "{name}: not supported by this FMU (see its modelDescription)"
            ))
        })
    }
}

/// The common part of the status getters: state check, `value` checked for NULL, and the one
/// status kind `kind` this getter answers (`read` gives its value); any other kind is
/// `fmi2Discard` (FMI 2.0 CS 4.2.3).
///
/// # Safety
/// `value` must be NULL or writable.
unsafe fn status_getter<M: Fmi2Model, T>(
    c: fmi2Component,
    call: &'static str,
    s: fmi2StatusKind,
    kind: fmi2StatusKind,
    value: *mut T,
    read: impl FnOnce(&Instance<M>) -> T,
) -> fmi2Status {
    unsafe {
        guard::<M>(c, call, |i| {
            i.check_state(Func::GetStatus, call)?;
            let v = value
                .as_mut()
                .ok_or_else(|| format!("{call}: value is NULL"))?;
            if s == kind {
                *v = read(i);
                Ok(OK)
            } else {
                Ok(DISCARD)
            }
        })
    }
}

/// The status of the last `fmi2DoStep`, from the life-cycle state alone (so that it is
/// right after `fmi2SetFMUstate` and `fmi2DeSerializeFMUstate` too): a step that fails moves
/// the instance to the error state, where the status getters are refused, so in
/// stepComplete and terminated the last step, if any, returned `fmi2OK`; stepFailed is the
/// state of a discarded step.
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
        status_getter::<M, _>(c, "fmi2GetStatus", s, kind, value, |i| {
            if i.state == State::StepFailed {
                DISCARD
            } else {
                OK
            }
        })
    }
}

/// # Safety
/// `value` must be NULL or writable.
pub unsafe fn get_real_status<M: Fmi2Model>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    let kind = fmi2StatusKind_fmi2LastSuccessfulTime;
    unsafe { status_getter::<M, _>(c, "fmi2GetRealStatus", s, kind, value, |i| i.time) }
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
        status_getter::<M, _>(c, "fmi2GetBooleanStatus", s, kind, value, |_| {
            fmi2False as fmi2Boolean
        })
    }
}

/// Integer and String status kinds: nothing to report.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn get_other_status<M: Fmi2Model>(c: fmi2Component, name: &'static str) -> fmi2Status {
    unsafe {
        guard::<M>(c, name, |i| {
            i.check_state(Func::GetStatus, name)?;
            Ok(DISCARD)
        })
    }
}

/// # Safety
/// A snapshot pointer must be NULL or one made by this FMU (checked by magic).
unsafe fn snapshot<'a, M: Fmi2Model>(p: fmi2FMUstate) -> Option<&'a mut Snapshot<M>> {
    if p.is_null() || !(p as usize).is_multiple_of(std::mem::align_of::<Snapshot<M>>()) {
        return None;
    }
    let s = unsafe { &mut *(p as *mut Snapshot<M>) };
    (s.magic == SNAPSHOT_MAGIC).then_some(s)
}

/// # Safety
/// `state` must be NULL or point to an `fmi2FMUstate`.
pub unsafe fn get_fmu_state<M: Fmi2Model>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    const CALL: &str = "fmi2GetFMUstate";
    unsafe {
        guard::<M>(c, CALL, |i| {
            i.check_state(Func::GetFMUstate, CALL)?;
            let slot = state
                .as_mut()
                .ok_or_else(|| format!("{CALL}: FMUstate is NULL"))?;
            match snapshot::<M>(*slot) {
                // reuse the caller's snapshot (FMI: overwrite a previously obtained state)
                Some(s) => *s = i.snapshot(),
                None => *slot = Box::into_raw(Box::new(i.snapshot())) as fmi2FMUstate,
            }
            Ok(OK)
        })
    }
}

/// # Safety
/// `state` as made by this FMU.
pub unsafe fn set_fmu_state<M: Fmi2Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    const CALL: &str = "fmi2SetFMUstate";
    unsafe {
        guard::<M>(c, CALL, |i| {
            i.check_state(Func::SetFMUstate, CALL)?;
            let s = snapshot::<M>(state)
                .ok_or_else(|| format!("{CALL}: not an FMU state of this FMU"))?;
            i.restore(s);
            Ok(OK)
        })
    }
}

/// # Safety
/// `state` must be NULL or point to an `fmi2FMUstate`.
pub unsafe fn free_fmu_state<M: Fmi2Model>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    const CALL: &str = "fmi2FreeFMUstate";
    unsafe {
        guard::<M>(c, CALL, |i| {
            i.check_state(Func::FreeFMUstate, CALL)?;
            let Some(slot) = state.as_mut() else {
                return Ok(OK);
            };
            if slot.is_null() {
                return Ok(OK);
            }
            let s = snapshot::<M>(*slot)
                .ok_or_else(|| format!("{CALL}: not an FMU state of this FMU"))?;
            s.magic = 0;
            drop(Box::from_raw(*slot as *mut Snapshot<M>));
            *slot = std::ptr::null_mut();
            Ok(OK)
        })
    }
}

/// # Safety
/// `size` must be NULL or writable.
pub unsafe fn serialized_size<M: Fmi2Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    const CALL: &str = "fmi2SerializedFMUstateSize";
    unsafe {
        guard::<M>(c, CALL, |i| {
            i.check_state(Func::SerializedFMUstateSize, CALL)?;
            let s = snapshot::<M>(state)
                .ok_or_else(|| format!("{CALL}: not an FMU state of this FMU"))?;
            let out = size
                .as_mut()
                .ok_or_else(|| format!("{CALL}: size is NULL"))?;
            *out = i.serialize(s).len();
            Ok(OK)
        })
    }
}

/// # Safety
/// `bytes` must point to `size` writable bytes.
pub unsafe fn serialize_state<M: Fmi2Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    const CALL: &str = "fmi2SerializeFMUstate";
    unsafe {
        guard::<M>(c, CALL, |i| {
            i.check_state(Func::SerializeFMUstate, CALL)?;
            let s = snapshot::<M>(state)
                .ok_or_else(|| format!("{CALL}: not an FMU state of this FMU"))?;
            let data = i.serialize(s);
            if size < data.len() {
                return Err(format!(
                    "{CALL}: buffer of {size} bytes, {} needed",
                    data.len()
                ));
            }
            let out = slice_mut(bytes as *mut u8, data.len(), "serializedState", CALL)?;
            out.copy_from_slice(&data);
            Ok(OK)
        })
    }
}

/// # Safety
/// `bytes` must point to `size` readable bytes; `state` NULL or writable.
pub unsafe fn deserialize_state<M: Fmi2Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    const CALL: &str = "fmi2DeSerializeFMUstate";
    unsafe {
        guard::<M>(c, CALL, |i| {
            i.check_state(Func::DeSerializeFMUstate, CALL)?;
            let slot = state
                .as_mut()
                .ok_or_else(|| format!("{CALL}: FMUstate is NULL"))?;
            let data = slice(bytes as *const u8, size, "serializedState", CALL)?;
            let snap = i.deserialize(data).map_err(|e| format!("{CALL}: {e}"))?;
            match snapshot::<M>(*slot) {
                Some(s) => *s = snap,
                None => *slot = Box::into_raw(Box::new(snap)) as fmi2FMUstate,
            }
            Ok(OK)
        })
    }
}
