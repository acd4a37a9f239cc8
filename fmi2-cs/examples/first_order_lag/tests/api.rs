//! The example model through the layer's C API functions (the code `export_fmi2!` wraps),
//! in-process: the guard's refusals, the step that is discarded and `stepFailed`, and the
//! status after a state restore.

use fmi2_cs::api::{self as a, DISCARD, ERROR, OK};
use fmi2_cs::fmi_sys::fmi2 as b;
use fmi2_cs::state_machine::{Func, State};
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
            a::instantiate::<Lag>(c"lag".as_ptr(), cs, guid.as_ptr(), c"".as_ptr(), &*cb, 0, 1)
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
