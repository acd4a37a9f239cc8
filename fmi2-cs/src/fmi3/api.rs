//! The FMI 3.0 C API as generic functions over the same model trait ([`Fmi2Model`]) and the
//! same [`Instance`] as FMI 2.0. Every function that takes an instance enters through the one
//! guard of the layer ([`api::guard`]) with its FMI 3.0 call ([`Func3`]), so the rules of
//! `api.rs` hold unchanged: NULL or foreign instance → `fmi3Error`; the FMI 3.0 table's
//! answer; every refusal logged with the name of the call; a panic caught as `fmi3Fatal`.
//! [`export_fmi3!`](crate::export_fmi3) instantiates them as `#[no_mangle]` symbols.

use super::state_machine::Func3;
use super::types::*;
use crate::api::{self, c_str, guard, slice, slice_mut, NOT_SUPPORTED, OK};
use crate::instance::Instance;
use crate::logging::{LogCategory, Logger};
use crate::model::Fmi2Model;
use crate::state_machine::State;
use crate::status::{Fmi2Error, Fmi2Result};
use crate::xml;
use std::ffi::c_char;
use std::panic::catch_unwind;

pub fn version() -> *const c_char {
    c"3.0".as_ptr()
}

/// The key of the FMU states this version's instances serialize: the instantiation token
/// marked as FMI 3.0, so that a state serialized by the FMI 2.0 binary of the same model (and
/// the reverse) is refused as another FMU's.
pub fn state_key(token: &str) -> String {
    format!("fmi3:{token}")
}

/// fmi3InstantiateCoSimulation: NULL (with a logged reason where a logger exists) for a wrong
/// instantiation token, an empty name, or a request this FMU declares it cannot serve
/// (`eventModeUsed`, required intermediate variables). `earlyReturnAllowed` is accepted: this
/// FMU never returns early.
///
/// # Safety
/// Pointers as in the FMI 3.0 standard (NULL is checked).
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Fmi2Model>(
    instance_name: fmi3String,
    token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required: *const fmi3ValueReference,
    n_required: usize,
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    let r = catch_unwind(|| {
        let name = unsafe { c_str(instance_name) }.unwrap_or("");
        let logger = Logger::new_fmi3(log_message, env, name, logging_on);
        let fail = |msg: String| {
            let msg = format!("fmi3InstantiateCoSimulation: {msg}");
            logger.log(api::ERROR, LogCategory::StatusError, &msg);
            std::ptr::null_mut()
        };
        if instance_name.is_null() || name.is_empty() {
            return fail("instanceName must be a non-empty string".into());
        }
        if event_mode_used {
            return fail(
                "eventModeUsed = true: this FMU has no event mode (hasEventMode = false)".into(),
            );
        }
        if n_required > 0 {
            return fail(format!(
                "{n_required} required intermediate variables: this FMU provides no \
                 intermediate update (providesIntermediateUpdate = false)"
            ));
        }
        if let Err(why) = xml::check::<M>() {
            return fail(why);
        }
        let expected = xml::guid::<M>();
        match unsafe { c_str(token) } {
            Some(t) if t == expected => {}
            t => {
                return fail(format!(
                    "wrong instantiationToken {:?}, this FMU has {expected}",
                    t.unwrap_or("")
                ))
            }
        }
        let inst = Box::new(Instance::<M>::new(logger, state_key(&expected)));
        inst.log_event(&format!("instantiated {} (FMI 3.0)", M::MODEL_IDENTIFIER));
        let c = Box::into_raw(inst) as fmi3Instance;
        api::register::<M>(c);
        c
    });
    r.unwrap_or(std::ptr::null_mut())
}

/// fmi3InstantiateModelExchange and fmi3InstantiateScheduledExecution (`func`): NULL, with
/// the reason logged to the host's callback.
///
/// # Safety
/// `log_message` as supplied by the host (NULL allowed).
pub unsafe fn instantiate_refused<M: Fmi2Model>(
    func: &str,
    instance_name: fmi3String,
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let _ = catch_unwind(|| {
        let name = unsafe { c_str(instance_name) }.unwrap_or("");
        let logger = Logger::new_fmi3(log_message, env, name, false);
        let msg = format!(
            "{func}: {} supports Co-Simulation only (see its modelDescription)",
            M::MODEL_IDENTIFIER
        );
        logger.log(api::ERROR, LogCategory::StatusError, &msg);
    });
    std::ptr::null_mut()
}

/// fmi3EnterInitializationMode: the experiment (what FMI 2.0 sets with fmi2SetupExperiment)
/// and the change of state.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn enter_initialization_mode<M: Fmi2Model>(
    c: fmi3Instance,
    start: fmi3Float64,
    stop_defined: fmi3Boolean,
    stop: fmi3Float64,
) -> fmi3Status {
    unsafe {
        guard::<M>(c, Func3::EnterInitializationMode, |i| {
            i.setup_experiment(start, stop_defined.then_some(stop))?;
            i.enter_initialization_mode()?;
            Ok(OK)
        })
    }
}

/// FMI 3.0 passes the number of values beside the number of value references; for scalar
/// variables they are equal.
fn check_n_values(nvr: usize, n_values: usize) -> Fmi2Result {
    if nvr != n_values {
        return Err(format!(
            "nValues = {n_values} but nValueReferences = {nvr} (scalar variables only)"
        )
        .into());
    }
    Ok(())
}

/// # Safety
/// `vr` and `values` must point to `nvr` elements (checked for NULL).
pub unsafe fn get_float64<M: Fmi2Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        guard::<M>(c, Func3::GetFloat64, |i| {
            check_n_values(nvr, n_values)?;
            let vrs = slice(vr, nvr, "valueReferences")?;
            let out = slice_mut(values, nvr, "values")?;
            let time = xml::time_value_reference::<M>();
            if !vrs.contains(&time) {
                i.get_real(vrs, out)?;
                return Ok(OK);
            }
            // the independent variable among them: one by one
            for (&r, o) in vrs.iter().zip(out.iter_mut()) {
                if r == time {
                    *o = i.time;
                } else {
                    i.get_real(&[r], std::slice::from_mut(o))?;
                }
            }
            Ok(OK)
        })
    }
}

/// # Safety
/// As for [`get_float64`].
pub unsafe fn set_float64<M: Fmi2Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        guard::<M>(c, Func3::SetFloat64, |i| {
            check_n_values(nvr, n_values)?;
            i.set_real(
                slice(vr, nvr, "valueReferences")?,
                slice(values, nvr, "values")?,
            )?;
            Ok(OK)
        })
    }
}

/// # Safety
/// As for [`get_float64`].
pub unsafe fn get_int32<M: Fmi2Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        guard::<M>(c, Func3::GetInt32, |i| {
            check_n_values(nvr, n_values)?;
            i.get_integer(
                slice(vr, nvr, "valueReferences")?,
                slice_mut(values, nvr, "values")?,
            )?;
            Ok(OK)
        })
    }
}

/// # Safety
/// As for [`get_float64`].
pub unsafe fn set_int32<M: Fmi2Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        guard::<M>(c, Func3::SetInt32, |i| {
            check_n_values(nvr, n_values)?;
            i.set_integer(
                slice(vr, nvr, "valueReferences")?,
                slice(values, nvr, "values")?,
            )?;
            Ok(OK)
        })
    }
}

/// # Safety
/// As for [`get_float64`].
pub unsafe fn get_boolean<M: Fmi2Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        guard::<M>(c, Func3::GetBoolean, |i| {
            check_n_values(nvr, n_values)?;
            i.get_bool(
                slice(vr, nvr, "valueReferences")?,
                slice_mut(values, nvr, "values")?,
            )?;
            Ok(OK)
        })
    }
}

/// # Safety
/// As for [`get_float64`].
pub unsafe fn set_boolean<M: Fmi2Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        guard::<M>(c, Func3::SetBoolean, |i| {
            check_n_values(nvr, n_values)?;
            i.set_bool(
                slice(vr, nvr, "valueReferences")?,
                slice(values, nvr, "values")?,
            )?;
            Ok(OK)
        })
    }
}

/// A getter or setter of a type the model has no variables of (`func`, e.g. fmi3GetFloat32,
/// fmi3SetString): no value references is a call that does nothing, any value reference is
/// unknown (`fmi3Error`, logged with the call's name).
///
/// # Safety
/// `vr` must point to `nvr` value references (checked for NULL).
pub unsafe fn no_variables_of_type<M: Fmi2Model>(
    c: fmi3Instance,
    func: Func3,
    type_name: &'static str,
    vr: *const fmi3ValueReference,
    nvr: usize,
) -> fmi3Status {
    unsafe {
        guard::<M>(c, func, |_| {
            match slice(vr, nvr, "valueReferences")?.first() {
                None => Ok(OK),
                Some(v) => {
                    Err(format!("unknown value reference {v} (no {type_name} variables)").into())
                }
            }
        })
    }
}

/// fmi3DoStep: the step of the FMI 2.0 layer (the same strict contract); this FMU never asks
/// for event handling, never terminates the simulation by itself, never returns early, and
/// reports the time it reached as `lastSuccessfulTime`. A discarded step leaves the instance
/// in Step Mode at its last communication point (FMI 3.0 has no `stepFailed` state).
///
/// # Safety
/// The four output pointers must be writable (checked for NULL).
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Fmi2Model>(
    c: fmi3Instance,
    t: fmi3Float64,
    h: fmi3Float64,
    _no_set_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    unsafe {
        guard::<M>(c, Func3::DoStep, |i| {
            let (Some(ev), Some(term), Some(early), Some(last)) = (
                event_handling_needed.as_mut(),
                terminate_simulation.as_mut(),
                early_return.as_mut(),
                last_successful_time.as_mut(),
            ) else {
                return Err(
                    "an output argument (eventHandlingNeeded, terminateSimulation, \
                            earlyReturn or lastSuccessfulTime) is NULL"
                        .into(),
                );
            };
            let r = i.do_step(t, h);
            if let Err(Fmi2Error::Discard(_)) = r {
                i.state = State::StepComplete;
            }
            (*ev, *term, *early, *last) = (false, false, false, i.time);
            r.map(|()| OK)
        })
    }
}

/// A function the FMI 3.0 table allows in no state this FMU reaches: the guard refuses it
/// (`fmi3Error`, "not supported" or "illegal call sequence", logged with its name).
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn refused<M: Fmi2Model>(c: fmi3Instance, func: Func3) -> fmi3Status {
    unsafe { guard::<M>(c, func, |_| Err(Fmi2Error::Error(NOT_SUPPORTED.into()))) }
}
