//! The example model through the layer's C API functions (the code `export_fmi2!` wraps),
//! in-process: the guard's refusals, the step that is discarded and `stepFailed`, and the
//! status after a state restore.

use fmi2_cs::api::{self as a, DISCARD, ERROR, OK};
use fmi2_cs::state_machine::{Func, State};
use fmi2_cs::types as b;
use fmi2_cs::{xml, Fmi2Model};
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Mutex;
use FirstOrderLag::{Lag, DEFAULT};

/// The log of one instance: (status, category, message).
#[derive(Default)]
struct Log(Mutex<Vec<(b::fmi2Status, String, String)>>);

impl Log {
    fn has(&self, category: &str, text: &str) -> bool {
        let m = self.0.lock().unwrap();
        m.iter().any(|(_, c, s)| c == category && s.contains(text))
    }
}

/// The layer calls `logger(env, name, status, category, "%s", message)`. Stable Rust cannot
/// define a variadic function; on x86-64 System V (and AArch64) a variadic call with these
/// pointer/integer arguments passes them exactly as a call of this six-argument function.
unsafe extern "C" fn logger6(
    env: *mut c_void,
    _name: *const c_char,
    status: b::fmi2Status,
    category: *const c_char,
    fmt: *const c_char,
    msg: *const c_char,
) {
    let log = unsafe { &*(env as *const Log) };
    let s = |p: *const c_char| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    assert_eq!(s(fmt), "%s");
    log.0.lock().unwrap().push((status, s(category), s(msg)));
}

/// One instance of the lag with logging on.
struct Inst {
    c: b::fmi2Component,
    log: Box<Log>,
    _cb: Box<b::fmi2CallbackFunctions>,
}

type Six = unsafe extern "C" fn(
    *mut c_void,
    *const c_char,
    b::fmi2Status,
    *const c_char,
    *const c_char,
    *const c_char,
);

impl Inst {
    fn new() -> Self {
        Self::logging(true)
    }

    /// One instance, `loggingOn` as given.
    fn logging(on: bool) -> Self {
        let log = Box::<Log>::default();
        // SAFETY: see logger6 (ABI-compatible for the layer's calls with format "%s")
        let logger = unsafe {
            std::mem::transmute::<Option<Six>, b::fmi2CallbackLogger>(Some(logger6 as Six))
        };
        let cb = Box::new(b::fmi2CallbackFunctions {
            logger,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: &*log as *const Log as *mut c_void,
        });
        let guid = CString::new(xml::guid::<Lag>()).unwrap();
        // SAFETY: valid C strings; the callbacks outlive the instance (freed in drop)
        let c = unsafe {
            let cs = b::fmi2Type_fmi2CoSimulation;
            let on = on as i32;
            a::instantiate::<Lag>(
                c"lag".as_ptr(),
                cs,
                guid.as_ptr(),
                c"".as_ptr(),
                &*cb,
                0,
                on,
            )
        };
        assert!(!c.is_null());
        Inst { c, log, _cb: cb }
    }

    /// Instantiated, `u = 1`, initialized: in stepComplete at t = 0.
    fn stepping() -> Self {
        let i = Self::new();
        unsafe {
            assert_eq!(a::setup_experiment::<Lag>(i.c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(
                a::simple::<Lag>(i.c, Func::EnterInitializationMode, |i| i
                    .enter_initialization_mode()),
                OK
            );
            assert_eq!(
                a::simple::<Lag>(i.c, Func::ExitInitializationMode, |i| i
                    .exit_initialization_mode()),
                OK
            );
        }
        i.set("u", 1.0);
        i
    }

    fn vr(name: &str) -> u32 {
        Lag::variables()
            .iter()
            .position(|v| v.name == name)
            .unwrap() as u32
    }

    fn set(&self, name: &str, v: f64) -> b::fmi2Status {
        unsafe { a::set_real::<Lag>(self.c, &Self::vr(name), 1, &v) }
    }

    fn get(&self, name: &str) -> f64 {
        let mut v = f64::NAN;
        assert_eq!(
            unsafe { a::get_real::<Lag>(self.c, &Self::vr(name), 1, &mut v) },
            OK
        );
        v
    }

    fn step(&self, t: f64, h: f64) -> b::fmi2Status {
        unsafe { a::do_step::<Lag>(self.c, t, h, 1) }
    }

    /// fmi2GetStatus(fmi2DoStepStatus): (call status, value).
    fn step_status(&self) -> (b::fmi2Status, b::fmi2Status) {
        let mut v = ERROR;
        let s = unsafe { a::get_status::<Lag>(self.c, b::fmi2StatusKind_fmi2DoStepStatus, &mut v) };
        (s, v)
    }

    fn last_successful_time(&self) -> f64 {
        let mut t = f64::NAN;
        let k = b::fmi2StatusKind_fmi2LastSuccessfulTime;
        assert_eq!(unsafe { a::get_real_status::<Lag>(self.c, k, &mut t) }, OK);
        t
    }

    fn state(&self) -> State {
        // SAFETY: a live instance of Lag (the guard's own check would refuse anything else)
        unsafe { (*(self.c as *const fmi2_cs::instance::Instance<Lag>)).state }
    }

    fn get_fmu_state(&self) -> b::fmi2FMUstate {
        let mut s: b::fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(unsafe { a::get_fmu_state::<Lag>(self.c, &mut s) }, OK);
        s
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        unsafe { a::free_instance::<Lag>(self.c) }
    }
}

#[test]
fn the_step_is_the_exact_solution_of_the_lag() {
    let i = Inst::stepping();
    let h = 0.1;
    for k in 0..50 {
        assert_eq!(i.step(k as f64 * h, h), OK);
        let t = (k + 1) as f64 * h;
        let exact = DEFAULT.K * (1.0 - (-t / DEFAULT.T).exp());
        assert!((i.get("y") - exact).abs() < 1e-12, "y({t})");
    }
}

#[test]
fn calls_in_a_wrong_state_are_refused_naming_the_call_and_the_state() {
    let i = Inst::new();
    assert_eq!(i.step(0.0, 0.1), ERROR);
    assert!(i.log.has(
        "logStatusError",
        "fmi2DoStep: illegal call sequence in state instantiated"
    ));
    assert_eq!(i.state(), State::Error);
    // only what the table allows in the error state remains
    let mut v = 0.0;
    assert_eq!(
        unsafe { a::get_real::<Lag>(i.c, &Inst::vr("y"), 1, &mut v) },
        OK
    );
    assert_eq!(
        unsafe { a::unsupported::<Lag>(i.c, Func::CancelStep) },
        ERROR
    );
    assert!(i.log.has("logStatusError", "fmi2CancelStep: not supported"));
    assert_eq!(
        unsafe { a::simple::<Lag>(i.c, Func::Reset, |i| i.reset()) },
        OK
    );
    assert_eq!(i.state(), State::Instantiated);
    // every call is named from its Func in the logCalls line
    assert!(i.log.has("logCalls", "fmi2Reset"));
}

#[test]
fn a_discarded_step_leaves_the_instance_in_step_failed_at_the_last_good_time() {
    let i = Inst::stepping();
    assert_eq!(i.step(0.0, 0.5), OK);
    let before = i.get_fmu_state();
    // a tunable limit below where the next step goes: the model discards it
    assert_eq!(i.set("y_max", 0.5), OK);
    assert_eq!(i.step(0.5, 0.5), DISCARD);
    assert!(i.log.has("logStatusDiscard", "fmi2DoStep: y would reach"));
    assert_eq!(i.state(), State::StepFailed);
    assert_eq!(i.step_status(), (OK, DISCARD));
    assert_eq!(i.last_successful_time(), 0.5);
    // no further step in stepFailed
    assert_eq!(i.step(0.5, 0.5), ERROR);
    assert!(i.log.has(
        "logStatusError",
        "illegal call sequence in state stepFailed"
    ));
    // ... but a restore and a retry: the state before the discard, stepping again
    assert_eq!(unsafe { a::set_fmu_state::<Lag>(i.c, before) }, OK);
    assert_eq!(i.state(), State::StepComplete);
    assert_eq!(i.step(0.5, 0.5), OK);
    let mut s = before;
    assert_eq!(unsafe { a::free_fmu_state::<Lag>(i.c, &mut s) }, OK);
}

#[test]
fn terminate_is_allowed_after_a_discarded_step() {
    let i = Inst::stepping();
    assert_eq!(i.set("y_max", 0.1), OK);
    assert_eq!(i.step(0.0, 1.0), DISCARD);
    assert_eq!(
        unsafe { a::simple::<Lag>(i.c, Func::Terminate, |i| i.terminate()) },
        OK
    );
    assert_eq!(i.state(), State::Terminated);
    assert_eq!(
        i.step_status(),
        (OK, DISCARD),
        "terminated after the discard: the last step was discarded"
    );
}

#[test]
fn the_step_status_is_ok_after_a_healthy_state_is_restored() {
    let i = Inst::stepping();
    assert_eq!(i.step(0.0, 0.1), OK);
    let healthy = i.get_fmu_state();
    // from the error state
    assert_eq!(i.step(7.0, 0.1), ERROR);
    assert_eq!(i.state(), State::Error);
    assert_eq!(unsafe { a::set_fmu_state::<Lag>(i.c, healthy) }, OK);
    assert_eq!(i.step_status(), (OK, OK));
    assert_eq!(i.last_successful_time(), 0.1);
    assert_eq!(i.step(0.1, 0.1), OK);
    // from stepFailed, through a serialized copy
    let mut size = 0;
    assert_eq!(
        unsafe { a::serialized_size::<Lag>(i.c, healthy, &mut size) },
        OK
    );
    let mut bytes = vec![0 as b::fmi2Byte; size];
    assert_eq!(
        unsafe { a::serialize_state::<Lag>(i.c, healthy, bytes.as_mut_ptr(), size) },
        OK
    );
    assert_eq!(i.set("y_max", 0.0), OK);
    assert_eq!(i.step(0.2, 0.1), DISCARD);
    let mut copy: b::fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(
        unsafe { a::deserialize_state::<Lag>(i.c, bytes.as_ptr(), size, &mut copy) },
        OK
    );
    assert_eq!(unsafe { a::set_fmu_state::<Lag>(i.c, copy) }, OK);
    assert_eq!(i.step_status(), (OK, OK));
    assert_eq!(i.state(), State::StepComplete);
    for mut s in [healthy, copy] {
        assert_eq!(unsafe { a::free_fmu_state::<Lag>(i.c, &mut s) }, OK);
    }
}

#[test]
fn calls_without_an_instance_are_refused() {
    let null = std::ptr::null_mut();
    unsafe {
        a::free_instance::<Lag>(null);
        assert_eq!(a::do_step::<Lag>(null, 0.0, 0.1, 1), ERROR);
        assert_eq!(a::simple::<Lag>(null, Func::Reset, |i| i.reset()), ERROR);
    }
}

// ---------------------------------------------------------------------------------------------
// the strict reading of the standard: the call table, logging with logging off, inputs that do
// not end the slave, ignored calls, discarded steps, FMU states owned by their instance

const WARNING: b::fmi2Status = b::fmi2Status_fmi2Warning;
const FATAL: b::fmi2Status = b::fmi2Status_fmi2Fatal;

impl Inst {
    fn enter(&self) -> b::fmi2Status {
        unsafe {
            a::simple::<Lag>(self.c, Func::EnterInitializationMode, |i| {
                i.enter_initialization_mode()
            })
        }
    }
    fn exit(&self) -> b::fmi2Status {
        unsafe {
            a::simple::<Lag>(self.c, Func::ExitInitializationMode, |i| {
                i.exit_initialization_mode()
            })
        }
    }
    fn setup(&self, start: f64) -> b::fmi2Status {
        unsafe { a::setup_experiment::<Lag>(self.c, 0, 0.0, start, 0, 0.0) }
    }
    fn set_state(&self, s: b::fmi2FMUstate) -> b::fmi2Status {
        unsafe { a::set_fmu_state::<Lag>(self.c, s) }
    }
    fn lines(&self, category: &str) -> Vec<String> {
        let m = self.log.0.lock().unwrap();
        m.iter()
            .filter(|(_, c, _)| c == category)
            .map(|(_, _, s)| s.clone())
            .collect()
    }
}

/// Serialized bytes of `s`.
fn serialized(i: &Inst, s: b::fmi2FMUstate) -> Vec<b::fmi2Byte> {
    let mut size = 0;
    assert_eq!(unsafe { a::serialized_size::<Lag>(i.c, s, &mut size) }, OK);
    let mut bytes = vec![0 as b::fmi2Byte; size];
    assert_eq!(
        unsafe { a::serialize_state::<Lag>(i.c, s, bytes.as_mut_ptr(), size) },
        OK
    );
    bytes
}

#[test]
fn fmu_states_are_taken_and_restored_right_after_instantiation() {
    let i = Inst::new();
    let fresh = i.get_fmu_state();
    assert_eq!(i.state(), State::Instantiated);
    let bytes = serialized(&i, fresh);
    // a parameter set before initialization, then the fresh state restored: the start value
    assert_eq!(i.set("K", 3.0), OK);
    assert_eq!(i.set_state(fresh), OK);
    assert_eq!(i.state(), State::Instantiated);
    // ... and the instance goes on: set-up and initialization are accepted
    assert_eq!(i.setup(0.0), OK);
    assert_eq!(i.enter(), OK);
    assert_eq!(i.get("K"), DEFAULT.K);
    assert_eq!(i.exit(), OK);
    assert_eq!(i.set("u", 1.0), OK);
    assert_eq!(i.step(0.0, 0.5), OK);
    // a state stepped later restored to the instantiated one from its serialized bytes
    let mut copy: b::fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(
        unsafe { a::deserialize_state::<Lag>(i.c, bytes.as_ptr(), bytes.len(), &mut copy) },
        OK
    );
    assert_eq!(i.set_state(copy), OK);
    assert_eq!(i.state(), State::Instantiated);
    assert_eq!(i.setup(0.0), OK);
}

#[test]
fn errors_are_logged_with_their_reason_when_logging_is_off() {
    let i = Inst::logging(false);
    assert_eq!(i.step(0.0, 0.1), ERROR);
    assert_eq!(
        i.lines("logStatusError"),
        ["fmi2DoStep: illegal call sequence in state instantiated"]
    );
    // debug logging stays off: no calls, no events
    assert!(i.lines("logCalls").is_empty() && i.lines("logEvents").is_empty());
    // a refused instantiation says why too
    let log = Box::<Log>::default();
    let cb = b::fmi2CallbackFunctions {
        componentEnvironment: &*log as *const Log as *mut c_void,
        ..*i._cb
    };
    let cs = b::fmi2Type_fmi2CoSimulation;
    let c = unsafe {
        a::instantiate::<Lag>(
            c"x".as_ptr(),
            cs,
            c"{nope}".as_ptr(),
            c"".as_ptr(),
            &cb,
            0,
            0,
        )
    };
    assert!(c.is_null());
    assert!(log.has("logStatusError", "fmi2Instantiate: wrong GUID \"{nope}\""));
}

#[test]
fn a_bad_input_is_not_taken_and_reported_while_a_bad_parameter_is_refused() {
    for bad in [f64::NAN, f64::INFINITY] {
        let i = Inst::logging(false);
        // a parameter: refused, nothing taken, the instance in the error state
        let (vr_u, vr_k) = (Inst::vr("u"), Inst::vr("K"));
        let s = unsafe { a::set_real::<Lag>(i.c, [vr_k, vr_u].as_ptr(), 2, [bad, 2.0].as_ptr()) };
        assert_eq!(s, ERROR);
        assert!(i.log.has("logStatusError", "for 'K' is not finite"));
        assert_eq!(i.state(), State::Error);
        assert_eq!(
            unsafe { a::simple::<Lag>(i.c, Func::Reset, |i| i.reset()) },
            OK
        );
        assert_eq!((i.setup(0.0), i.enter(), i.exit()), (OK, OK, OK));
        assert_eq!((i.get("K"), i.get("u")), (DEFAULT.K, DEFAULT.u));
        // an input: not taken, the other values of the call are, a warning says which
        assert_eq!(i.set("u", 1.0), OK);
        let s = unsafe {
            let vals = [bad, 0.5];
            a::set_real::<Lag>(i.c, [vr_u, Inst::vr("y_max")].as_ptr(), 2, vals.as_ptr())
        };
        assert_eq!(s, WARNING);
        assert_eq!((i.get("u"), i.get("y_max")), (1.0, 0.5));
        assert_eq!(i.state(), State::StepComplete);
        let w = i.lines("logStatusWarning");
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].starts_with(&format!("fmi2SetReal: value {bad} for 'u' is not finite"))
                && w[0].ends_with("input not taken, it keeps 1"),
            "{}",
            w[0]
        );
        // the slave rides through on the last good value
        assert_eq!(i.step(0.0, 0.1), OK);
        assert!((i.get("y") - (1.0 - (-0.1f64).exp())).abs() < 1e-12);
    }
}

#[test]
fn derivative_calls_are_ignored_with_a_discard_and_the_instance_goes_on() {
    let i = Inst::stepping();
    for f in [
        Func::SetRealInputDerivatives,
        Func::GetRealOutputDerivatives,
    ] {
        assert_eq!(unsafe { a::ignored::<Lag>(i.c, f) }, DISCARD);
        assert!(i.log.has(
            "logStatusDiscard",
            &format!("{}: ignoring function call", f.name())
        ));
        assert_eq!(i.state(), State::StepComplete);
    }
    assert_eq!(i.step(0.0, 0.1), OK);
    // where the standard does not allow them: an illegal call sequence
    let j = Inst::new();
    assert_eq!(
        unsafe { a::ignored::<Lag>(j.c, Func::GetRealOutputDerivatives) },
        ERROR
    );
    assert_eq!(j.state(), State::Error);
}

#[test]
fn a_step_below_the_resolution_of_the_time_is_discarded_and_retried_longer() {
    let i = Inst::new();
    let t0 = 1e17; // doubles are 16 s apart there
    assert_eq!((i.setup(t0), i.enter(), i.exit()), (OK, OK, OK));
    let before = i.get_fmu_state();
    assert_eq!(i.step(t0, 0.005), DISCARD);
    assert!(i
        .log
        .has("logStatusDiscard", "below the resolution of the time"));
    assert_eq!(i.state(), State::StepFailed);
    assert_eq!(i.step_status(), (OK, DISCARD));
    assert_eq!(i.last_successful_time(), t0);
    assert_eq!(i.set_state(before), OK);
    assert_eq!(i.step(t0, 1024.0), OK);
    assert_eq!(i.last_successful_time(), t0 + 1024.0);
}

#[test]
fn fmu_state_handles_the_instance_does_not_hold_and_small_buffers_are_discarded() {
    let i = Inst::stepping();
    assert_eq!(i.step(0.0, 0.1), OK);
    let s = i.get_fmu_state();
    let y = i.get("y");
    let mut small = [0 as b::fmi2Byte; 8];
    let foreign = [0u64; 64];
    let forged = foreign.as_ptr() as b::fmi2FMUstate;
    unsafe {
        assert_eq!(a::set_fmu_state::<Lag>(i.c, std::ptr::null_mut()), DISCARD);
        assert_eq!(a::set_fmu_state::<Lag>(i.c, forged), DISCARD);
        assert_eq!(
            a::serialize_state::<Lag>(i.c, s, small.as_mut_ptr(), 8),
            DISCARD
        );
        assert_eq!(small, [0; 8], "nothing written");
        let mut size = 0;
        assert_eq!(a::serialized_size::<Lag>(i.c, forged, &mut size), DISCARD);
        let mut f = forged;
        assert_eq!(a::free_fmu_state::<Lag>(i.c, &mut f), DISCARD);
    }
    assert!(i.log.has("logStatusDiscard", "buffer of 8 bytes"));
    assert!(i
        .log
        .has("logStatusDiscard", "is not a state of this instance"));
    // nothing changed: the instance steps on from where it was
    assert_eq!(i.state(), State::StepComplete);
    assert_eq!(i.get("y"), y);
    assert_eq!(i.step(0.1, 0.1), OK);
    // a state of another instance is not this one's
    let j = Inst::stepping();
    assert_eq!(j.set_state(s), DISCARD);
    let mut s = s;
    assert_eq!(unsafe { a::free_fmu_state::<Lag>(i.c, &mut s) }, OK);
    assert!(s.is_null());
}

#[test]
fn fmu_states_are_freed_with_their_instance() {
    let live = fmi2_cs::snapshot::live_fmu_states;
    let before = live();
    {
        let i = Inst::stepping();
        let s = i.get_fmu_state();
        let mut t: b::fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(unsafe { a::get_fmu_state::<Lag>(i.c, &mut t) }, OK);
        // a slot that holds a state is overwritten in place
        let mut same = t;
        assert_eq!(unsafe { a::get_fmu_state::<Lag>(i.c, &mut same) }, OK);
        assert_eq!(same, t);
        let bytes = serialized(&i, s);
        let mut u: b::fmi2FMUstate = std::ptr::null_mut();
        let n = bytes.len();
        assert_eq!(
            unsafe { a::deserialize_state::<Lag>(i.c, bytes.as_ptr(), n, &mut u) },
            OK
        );
        assert_eq!(live(), before + 3);
        assert_eq!(unsafe { a::free_fmu_state::<Lag>(i.c, &mut t) }, OK);
        assert_eq!(live(), before + 2);
        // s and u are left to fmi2FreeInstance (Inst's drop)
    }
    assert_eq!(live(), before, "fmi2FreeInstance left FMU states behind");
}

#[test]
fn a_copy_of_an_instance_is_not_an_instance() {
    // the bytes of a live instance at another address: the check does not read them
    let i = Inst::stepping();
    let size = std::mem::size_of::<fmi2_cs::instance::Instance<Lag>>();
    let mut copy = vec![0u64; size / 8 + 1];
    unsafe { std::ptr::copy_nonoverlapping(i.c as *const u8, copy.as_mut_ptr() as *mut u8, size) };
    let c = copy.as_mut_ptr() as b::fmi2Component;
    assert_eq!(unsafe { a::do_step::<Lag>(c, 0.0, 0.1, 1) }, ERROR);
    let mut v = 0.0;
    assert_eq!(unsafe { a::get_real::<Lag>(c, &0, 1, &mut v) }, ERROR);
    unsafe { a::free_instance::<Lag>(c) }; // not ours: nothing happens
    assert_eq!(i.step(0.0, 0.1), OK);
}

/// Calls `f` on `i` with well-formed arguments (a state the instance holds, a large enough
/// buffer, the FMU's own time) and returns its status; `FreeInstance` (no status) is skipped.
fn call(i: &Inst, f: Func, held: b::fmi2FMUstate, bytes: &[b::fmi2Byte]) -> Option<b::fmi2Status> {
    use Func::*;
    let c = i.c;
    let (vr, mut r, mut n, mut st) = (Inst::vr("u"), 0.0, 0i32, OK);
    let t = unsafe { (*(c as *const fmi2_cs::instance::Instance<Lag>)).time };
    Some(unsafe {
        match f {
            FreeInstance => return None,
            SetDebugLogging => a::set_debug_logging::<Lag>(c, 1, 0, std::ptr::null()),
            SetupExperiment => a::setup_experiment::<Lag>(c, 0, 0.0, 0.0, 0, 0.0),
            EnterInitializationMode => i.enter(),
            ExitInitializationMode => i.exit(),
            Terminate => a::simple::<Lag>(c, f, |i| i.terminate()),
            Reset => a::simple::<Lag>(c, f, |i| i.reset()),
            GetReal => a::get_real::<Lag>(c, &vr, 1, &mut r),
            GetInteger => a::get_integer::<Lag>(c, &vr, 0, &mut n),
            GetBoolean => a::get_boolean::<Lag>(c, &vr, 0, &mut n),
            GetString | SetString => a::get_set_string::<Lag>(c, f, &vr, 0),
            SetReal => a::set_real::<Lag>(c, &vr, 1, &0.5),
            SetInteger => a::set_integer::<Lag>(c, &vr, 0, &0),
            SetBoolean => a::set_boolean::<Lag>(c, &vr, 0, &0),
            GetFMUstate => {
                let mut s = held;
                a::get_fmu_state::<Lag>(c, &mut s)
            }
            SetFMUstate => a::set_fmu_state::<Lag>(c, held),
            FreeFMUstate => {
                let mut s = held;
                a::free_fmu_state::<Lag>(c, &mut s)
            }
            SerializedFMUstateSize => {
                let mut size = 0;
                a::serialized_size::<Lag>(c, held, &mut size)
            }
            SerializeFMUstate => {
                let mut buf = vec![0 as b::fmi2Byte; bytes.len()];
                a::serialize_state::<Lag>(c, held, buf.as_mut_ptr(), buf.len())
            }
            DeSerializeFMUstate => {
                let mut s = held;
                a::deserialize_state::<Lag>(c, bytes.as_ptr(), bytes.len(), &mut s)
            }
            SetRealInputDerivatives
            | GetRealOutputDerivatives
            | GetIntegerStatus
            | GetStringStatus => a::ignored::<Lag>(c, f),
            DoStep => a::do_step::<Lag>(c, t, 0.1, 1),
            GetStatus => a::get_status::<Lag>(c, b::fmi2StatusKind_fmi2DoStepStatus, &mut st),
            GetRealStatus => {
                a::get_real_status::<Lag>(c, b::fmi2StatusKind_fmi2LastSuccessfulTime, &mut r)
            }
            GetBooleanStatus => {
                a::get_boolean_status::<Lag>(c, b::fmi2StatusKind_fmi2Terminated, &mut n)
            }
            _ => a::unsupported::<Lag>(c, f),
        }
    })
}

/// A fresh instance brought to `s`, holding one FMU state taken there (none in fatal) and its
/// serialized bytes.
fn in_state(s: State) -> (Inst, b::fmi2FMUstate, Vec<b::fmi2Byte>) {
    let i = Inst::new();
    let to_done = |i: &Inst| {
        assert_eq!((i.setup(0.0), i.enter(), i.exit()), (OK, OK, OK));
        assert_eq!(i.set("u", 1.0), OK);
    };
    match s {
        State::Instantiated => {}
        State::InitializationMode => assert_eq!((i.setup(0.0), i.enter()), (OK, OK)),
        State::StepComplete => to_done(&i),
        State::StepFailed => {
            to_done(&i);
            assert_eq!(i.set("y_max", 0.0), OK);
            assert_eq!(i.step(0.0, 0.1), DISCARD);
        }
        State::Terminated => {
            to_done(&i);
            assert_eq!(
                unsafe { a::simple::<Lag>(i.c, Func::Terminate, |i| i.terminate()) },
                OK
            );
        }
        State::Error => {
            to_done(&i);
            assert_eq!(i.step(7.0, 0.1), ERROR);
        }
        State::Fatal => {
            // unreachable through the API without a panic: put there directly
            unsafe { (*(i.c as *mut fmi2_cs::instance::Instance<Lag>)).state = State::Fatal };
            return (i, std::ptr::null_mut(), vec![0; 4096]);
        }
    }
    assert_eq!(i.state(), s);
    let held = i.get_fmu_state();
    let bytes = serialized(&i, held);
    (i, held, bytes)
}

/// The call table of the README, rendered from `state_machine`, is what the functions do.
#[test]
fn every_function_in_every_state_returns_what_the_call_table_says() {
    use fmi2_cs::state_machine::{answer, Answer, STATES};
    let mut checked = 0;
    for s in STATES {
        for &f in Func::ALL {
            let (i, held, bytes) = in_state(s);
            let Some(got) = call(&i, f, held, &bytes) else {
                continue;
            };
            let a = answer(f, s);
            assert_eq!(
                got,
                a.status(),
                "{} in {}: {}",
                f.name(),
                s.name(),
                i.log.text()
            );
            let after = i.state();
            match a {
                Answer::Illegal | Answer::NotSupported => assert_eq!(after, State::Error),
                Answer::Ignored | Answer::Fatal => assert_eq!(after, s),
                Answer::Runs => {}
            }
            if a == Answer::Fatal {
                assert_eq!(got, FATAL);
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 7 * (Func::ALL.len() - 1));
}

impl Log {
    fn text(&self) -> String {
        let m = self.0.lock().unwrap();
        m.iter()
            .map(|(_, _, s)| s.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    }
}

// ---------------------------------------------------------------------------------------------
// a second model: hooks that count rejected inputs and answer a discard where the standard has
// none, an Integer input with a range, a maximum step

use fmi2_cs::{
    Causality::*, DefaultExperiment, Fmi2Error, Fmi2Result, InputFault, RejectedInput, UnitDef,
    Variability::*, Variable as V,
};

#[derive(Clone, Default)]
struct Probe {
    x: f64,
    n: i32,
    discard_init: bool,
    discard_tunable: bool,
    rejected: Vec<RejectedInput>,
}

static PROBE_VARIABLES: &[V<Probe>] = &[
    V::real("x", "Input in [-1, 1]", Input, Continuous, |m: &Probe| m.x)
        .start_real(0.0, |m: &mut Probe, v| m.x = v)
        .range(-1.0, 1.0),
    V::integer("n", "Input in [0, 5]", Input, Discrete, |m: &Probe| m.n).start_integer(
        0,
        0,
        5,
        |m: &mut Probe, v| m.n = v,
    ),
    V::boolean(
        "discard_init",
        "initialize answers a discard",
        Parameter,
        Fixed,
        |m: &Probe| m.discard_init,
    )
    .start_boolean(false, |m: &mut Probe, v| m.discard_init = v),
    V::boolean(
        "discard_tunable",
        "tunable_changed answers a discard",
        Parameter,
        Tunable,
        |m: &Probe| m.discard_tunable,
    )
    .start_boolean(false, |m: &mut Probe, v| m.discard_tunable = v),
    V::real("y", "Output: x", Output, Discrete, |m: &Probe| m.x),
];

impl Fmi2Model for Probe {
    const MODEL_IDENTIFIER: &'static str = "Probe";
    const MODEL_NAME: &'static str = "Probe";
    const DESCRIPTION: &'static str = "test model";
    const VERSION: &'static str = "1";
    const STATE_VERSION: u32 = 1;
    const MAX_STEP_SIZE: f64 = 1.0;
    fn variables() -> &'static [V<Self>] {
        PROBE_VARIABLES
    }
    fn units() -> &'static [UnitDef] {
        &[]
    }
    fn default_experiment() -> DefaultExperiment {
        DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            step_size: 0.1,
        }
    }
    fn documentation() -> &'static str {
        ""
    }
    fn blank() -> Self {
        Probe::default()
    }
    fn initialize(&mut self) -> Fmi2Result {
        if self.discard_init {
            return Err(Fmi2Error::Discard("initialization discarded".into()));
        }
        Ok(())
    }
    fn do_step(&mut self, _t: f64, _h: f64) -> Fmi2Result {
        Ok(())
    }
    fn tunable_changed(&mut self) -> Fmi2Result {
        if self.discard_tunable {
            return Err(Fmi2Error::Discard("change discarded".into()));
        }
        Ok(())
    }
    fn input_rejected(&mut self, input: &RejectedInput) {
        self.rejected.push(*input);
    }
    fn write_state(&self, _w: &mut fmi2_cs::state_io::StateWriter) {}
    fn read_state(&mut self, _r: &mut fmi2_cs::state_io::StateReader) -> Result<(), String> {
        Ok(())
    }
}

/// A Probe instance with logging off, in stepComplete unless `discard_init`.
struct P {
    c: b::fmi2Component,
    log: Box<Log>,
    _cb: Box<b::fmi2CallbackFunctions>,
}

impl P {
    fn new() -> Self {
        let lag = Inst::logging(false);
        let log = Box::<Log>::default();
        let cb = Box::new(b::fmi2CallbackFunctions {
            componentEnvironment: &*log as *const Log as *mut c_void,
            ..*lag._cb
        });
        let guid = CString::new(xml::guid::<Probe>()).unwrap();
        let cs = b::fmi2Type_fmi2CoSimulation;
        let c = unsafe {
            a::instantiate::<Probe>(c"p".as_ptr(), cs, guid.as_ptr(), c"".as_ptr(), &*cb, 0, 0)
        };
        assert!(!c.is_null(), "{}", log.text());
        P { c, log, _cb: cb }
    }
    fn init(&self) -> b::fmi2Status {
        unsafe {
            assert_eq!(
                a::setup_experiment::<Probe>(self.c, 0, 0.0, 0.0, 0, 0.0),
                OK
            );
            assert_eq!(
                a::simple::<Probe>(self.c, Func::EnterInitializationMode, |i| {
                    i.enter_initialization_mode()
                }),
                OK
            );
            a::simple::<Probe>(self.c, Func::ExitInitializationMode, |i| {
                i.exit_initialization_mode()
            })
        }
    }
    fn inst(&self) -> &fmi2_cs::instance::Instance<Probe> {
        // SAFETY: a live Probe instance
        unsafe { &*(self.c as *const fmi2_cs::instance::Instance<Probe>) }
    }
    fn set_bool(&self, vr: u32, v: bool) -> b::fmi2Status {
        unsafe { a::set_boolean::<Probe>(self.c, &vr, 1, &(v as i32)) }
    }
}

impl Drop for P {
    fn drop(&mut self) {
        unsafe { a::free_instance::<Probe>(self.c) }
    }
}

#[test]
fn the_model_is_told_of_every_input_value_not_taken() {
    let p = P::new();
    assert_eq!(p.init(), OK);
    unsafe {
        assert_eq!(a::set_real::<Probe>(p.c, &0, 1, &0.5), OK);
        assert_eq!(a::set_real::<Probe>(p.c, &0, 1, &1.5), WARNING);
        assert_eq!(a::set_real::<Probe>(p.c, &0, 1, &f64::NAN), WARNING);
        assert_eq!(a::set_integer::<Probe>(p.c, &1, 1, &3), OK);
        assert_eq!(a::set_integer::<Probe>(p.c, &1, 1, &-2), WARNING);
    }
    let m = &p.inst().model;
    assert_eq!((m.x, m.n), (0.5, 3), "the last good values stay");
    let faults: Vec<_> = m.rejected.iter().map(|r| (r.vr, r.name, r.fault)).collect();
    assert_eq!(
        faults,
        [
            (0, "x", InputFault::AboveMax(1.0)),
            (0, "x", InputFault::NotFinite),
            (1, "n", InputFault::BelowMin(0.0)),
        ]
    );
    assert_eq!(m.rejected[2].value, -2.0);
    assert!(p.log.has(
        "logStatusWarning",
        "fmi2SetInteger: value -2 for 'n' is below its min 0"
    ));
    assert!(p.log.has(
        "logStatusWarning",
        "fmi2SetReal: value 1.5 for 'x' is above its max 1"
    ));
    assert_eq!(unsafe { a::do_step::<Probe>(p.c, 0.0, 0.5, 1) }, OK);
}

#[test]
fn a_discard_where_the_standard_has_none_is_answered_as_an_error() {
    // from initialize, in fmi2ExitInitializationMode
    let p = P::new();
    assert_eq!(p.set_bool(2, true), OK);
    assert_eq!(p.init(), ERROR);
    assert!(p.log.has(
        "logStatusError",
        "fmi2ExitInitializationMode: initialization discarded (a discard, which \
         fmi2ExitInitializationMode may not return)"
    ));
    assert_eq!(p.inst().state, State::Error);
    // from tunable_changed, in fmi2SetBoolean
    let p = P::new();
    assert_eq!(p.init(), OK);
    assert_eq!(p.set_bool(3, true), ERROR);
    assert!(p.log.has(
        "logStatusError",
        "fmi2SetBoolean: change discarded (a discard"
    ));
    assert!(
        !p.inst().model.discard_tunable,
        "a refused call changes no value"
    );
}

#[test]
fn a_step_above_the_maximum_is_discarded_and_retried_shorter() {
    let p = P::new();
    assert_eq!(p.init(), OK);
    let mut s: b::fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(unsafe { a::get_fmu_state::<Probe>(p.c, &mut s) }, OK);
    assert_eq!(unsafe { a::do_step::<Probe>(p.c, 0.0, 2.0, 1) }, DISCARD);
    assert_eq!(p.inst().state, State::StepFailed);
    assert_eq!(p.inst().time, 0.0);
    assert_eq!(unsafe { a::set_fmu_state::<Probe>(p.c, s) }, OK);
    assert_eq!(unsafe { a::do_step::<Probe>(p.c, 0.0, 1.0, 1) }, OK);
    assert_eq!(p.inst().time, 1.0);
}

#[test]
fn an_instance_of_another_model_is_refused_by_every_function() {
    let lag = Inst::stepping();
    let probe = P::new();
    assert_eq!(probe.init(), OK);
    unsafe {
        assert_eq!(a::do_step::<Probe>(lag.c, 0.0, 0.1, 1), ERROR);
        assert_eq!(a::do_step::<Lag>(probe.c, 0.0, 0.1, 1), ERROR);
        assert_eq!(a::set_real::<Probe>(lag.c, &0, 1, &0.5), ERROR);
        assert_eq!(a::simple::<Probe>(lag.c, Func::Reset, |i| i.reset()), ERROR);
        a::free_instance::<Probe>(lag.c); // not a Probe: not freed
    }
    // both go on as they were
    assert_eq!(lag.state(), State::StepComplete);
    assert_eq!(lag.step(0.0, 0.1), OK);
    assert_eq!(unsafe { a::do_step::<Probe>(probe.c, 0.0, 0.1, 1) }, OK);
}

#[test]
fn declarations_the_standard_forbids_are_rejected_before_any_xml() {
    // the models of the crate pass, a constant with its value too
    assert!(xml::check::<Lag>().is_ok() && xml::check::<Probe>().is_ok());
    let get = |_: &Probe| 0.0;
    assert!(V::real("z", "", Output, Constant, get)
        .constant_real(0.0)
        .check()
        .is_ok());
    let set = |_: &mut Probe, _: f64| {};
    let cases: [(V<Probe>, &str); 6] = [
        (
            V::real("a", "", Parameter, Fixed, get),
            "needs a start value",
        ),
        (
            V::real("b", "", Input, Continuous, get),
            "needs a start value",
        ),
        (
            V::real("c", "", Output, Constant, get),
            "needs a start value",
        ),
        (
            V::real("d", "", Parameter, Continuous, get).start_real(1.0, set),
            "not allowed",
        ),
        (
            V::real("e", "", Input, Fixed, get).start_real(1.0, set),
            "not allowed",
        ),
        (
            V::real("f", "", Local, Constant, get).start_real(1.0, set),
            "constant cannot have a setter",
        ),
    ];
    for (v, why) in cases {
        let e = v.check().unwrap_err();
        assert!(
            e.contains(why) && e.contains(&format!("'{}'", v.name)),
            "{e}"
        );
    }
    // initial per the standard's table (FMI 2.0.4 section 2.2.7)
    use fmi2_cs::Initial::*;
    for (v, initial) in [
        (V::real("g", "", Local, Continuous, get), Some(Calculated)),
        (
            V::real("h", "", Local, Continuous, get).start_real(1.0, set),
            Some(Exact),
        ),
        (
            V::real("i", "", Local, Fixed, get).start_real(1.0, set),
            Some(Approx),
        ),
        (
            V::real("j", "", CalculatedParameter, Tunable, get),
            Some(Calculated),
        ),
        (
            V::real("k", "", Output, Constant, get).constant_real(0.0),
            Some(Exact),
        ),
        (
            V::real("l", "", Input, Discrete, get).start_real(1.0, set),
            None,
        ),
    ] {
        assert_eq!(v.initial(), initial, "{}", v.name);
    }
}
