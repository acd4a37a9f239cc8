//! The pieces of the reliability battery (`tests/reliability.rs`): the packaged FMUs'
//! libraries loaded through `fmi-sys`'s dlopen binding, the host's logger, an instance
//! wrapper, every exported function called once, the random call sequences checked against
//! the state table, the values read after initialization.
#![allow(dead_code)]

use super::common;
use drillstring::fmi2::model::{Causality, Fmi2Model, Kind};
use drillstring::fmi2::state_machine::{is_allowed, Func, State};
use drillstring::fmus::{controller::ControllerFmu, plant::PlantFmu};
use fmi::fmi2::import::Fmi2Import;
use fmi::traits::FmiImport;
use fmi_sys::fmi2 as b;
use std::ffi::{c_char, c_void, CStr, CString};
use std::path::PathBuf;
use std::ptr::{null, null_mut};
use std::sync::{Barrier, Mutex};
pub const OK: b::fmi2Status = b::fmi2Status_fmi2OK;
pub const ERROR: b::fmi2Status = b::fmi2Status_fmi2Error;

// ---------------------------------------------------------------------------------------------
// loading

/// One FMU's library, its GUID (from its modelDescription) and its variable table.
pub struct Lib {
    pub _imp: Fmi2Import, // owns the extraction directory
    pub api: b::Fmi2Binding,
    pub guid: CString,
    pub id: &'static str,
    pub vars: Vec<Var>,
    pub so: PathBuf,
}

#[derive(Clone, Debug)]
pub struct Var {
    pub name: &'static str,
    pub vr: u32,
    pub causality: Causality,
    pub ty: Ty,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub settable: bool,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ty {
    Real,
    Integer,
    Boolean,
}

pub fn table<M: Fmi2Model>() -> Vec<Var> {
    M::variables()
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let (ty, min, max) = match v.kind {
                Kind::Real { min, max, .. } => (Ty::Real, min, max),
                Kind::Integer { min, max, .. } => {
                    (Ty::Integer, min.map(f64::from), max.map(f64::from))
                }
                Kind::Boolean { .. } => (Ty::Boolean, None, None),
            };
            Var {
                name: v.name,
                vr: i as u32,
                causality: v.causality,
                ty,
                min,
                max,
                settable: v.has_setter(),
            }
        })
        .collect()
}

pub fn load(id: &'static str) -> Lib {
    let path = common::fmu_path(id);
    let imp = fmi::import::from_path::<Fmi2Import>(&path).expect("extract the FMU");
    let api = imp.binding(id).expect("dlopen the FMU's library");
    let guid = CString::new(imp.model_description().guid.clone()).unwrap();
    let so = imp
        .archive_path()
        .join("binaries/linux64")
        .join(format!("{id}.so"));
    let vars = match id {
        "DrillStringPlant" => table::<PlantFmu>(),
        _ => table::<ControllerFmu>(),
    };
    // the table the test reads ranges from is the one the shipped XML was made from
    let md = imp.model_description();
    assert_eq!(
        md.model_variables.variables.len(),
        vars.len(),
        "{id}: stale FMU?"
    );
    for (x, v) in md.model_variables.variables.iter().zip(&vars) {
        assert_eq!((x.name.as_str(), x.value_reference), (v.name, v.vr));
    }
    Lib {
        _imp: imp,
        api,
        guid,
        id,
        vars,
        so,
    }
}

pub fn both() -> [Lib; 2] {
    [load("DrillStringPlant"), load("DrillStringController")]
}

impl Lib {
    pub fn var(&self, name: &str) -> &Var {
        self.vars
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{}: no {name}", self.id))
    }
    pub fn inputs(&self, ty: Ty) -> Vec<Var> {
        self.vars
            .iter()
            .filter(|v| v.causality == Causality::Input && v.ty == ty)
            .cloned()
            .collect()
    }
    pub fn outputs(&self, ty: Ty) -> Vec<Var> {
        self.vars
            .iter()
            .filter(|v| v.causality == Causality::Output && v.ty == ty)
            .cloned()
            .collect()
    }
}

// ---------------------------------------------------------------------------------------------
// the host's logger

#[derive(Default)]
pub struct Log {
    pub msgs: Mutex<Vec<(b::fmi2Status, String, String)>>,
    pub bad_format: Mutex<Vec<String>>,
}

impl Log {
    pub fn text(&self) -> String {
        let m = self.msgs.lock().unwrap();
        m.iter()
            .map(|(_, _, s)| s.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    }
}

/// The FMU calls `logger(env, name, status, category, "%s", message)`. Stable Rust cannot
/// define a variadic function; on x86-64 System V (and AArch64) a variadic call with these
/// pointer/integer arguments passes them exactly as a call of this six-argument function, so
/// this function is installed as the logger and checks that the format is "%s".
unsafe extern "C" fn logger6(
    env: *mut c_void,
    _name: *const c_char,
    status: b::fmi2Status,
    category: *const c_char,
    fmt: *const c_char,
    msg: *const c_char,
) {
    let log = unsafe { &*(env as *const Log) };
    let s = |p: *const c_char| {
        if p.is_null() {
            "<NULL>".to_string()
        } else {
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let f = s(fmt);
    if f != "%s" {
        log.bad_format.lock().unwrap().push(f.clone());
        log.msgs.lock().unwrap().push((status, s(category), f));
        return;
    }
    log.msgs.lock().unwrap().push((status, s(category), s(msg)));
}

extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}
unsafe extern "C" fn host_calloc(n: usize, size: usize) -> *mut c_void {
    unsafe { calloc(n, size) }
}
unsafe extern "C" fn host_free(p: *mut c_void) {
    unsafe { free(p) }
}

pub fn callbacks(log: &Log) -> Box<b::fmi2CallbackFunctions> {
    type Six = unsafe extern "C" fn(
        *mut c_void,
        *const c_char,
        b::fmi2Status,
        *const c_char,
        *const c_char,
        *const c_char,
    );
    // SAFETY: see logger6 (ABI-compatible for the FMU's calls with format "%s")
    let logger: b::fmi2CallbackLogger =
        unsafe { std::mem::transmute::<Option<Six>, b::fmi2CallbackLogger>(Some(logger6 as Six)) };
    Box::new(b::fmi2CallbackFunctions {
        logger,
        allocateMemory: Some(host_calloc),
        freeMemory: Some(host_free),
        stepFinished: None,
        componentEnvironment: log as *const Log as *mut c_void,
    })
}

// ---------------------------------------------------------------------------------------------
// an instance

pub struct Inst<'a> {
    pub lib: &'a Lib,
    pub c: b::fmi2Component,
    pub log: Box<Log>,
    pub _cb: Box<b::fmi2CallbackFunctions>,
}

impl<'a> Inst<'a> {
    pub fn new(lib: &'a Lib, name: &str) -> Self {
        let log = Box::<Log>::default();
        let cb = callbacks(&log);
        let n = CString::new(name).unwrap();
        let c = unsafe {
            lib.api.fmi2Instantiate(
                n.as_ptr(),
                b::fmi2Type_fmi2CoSimulation,
                lib.guid.as_ptr(),
                c"file:///nonexistent".as_ptr(),
                &*cb,
                0,
                1,
            )
        };
        assert!(!c.is_null(), "{}: fmi2Instantiate failed", lib.id);
        Inst {
            lib,
            c,
            log,
            _cb: cb,
        }
    }
    /// Instantiated, initialized, in stepComplete at t = 0 (no stop time).
    pub fn stepping(lib: &'a Lib) -> Self {
        let i = Inst::new(lib, "inst");
        assert_eq!(i.setup(None), OK);
        assert_eq!(i.enter(), OK);
        assert_eq!(i.exit(), OK, "{}", i.log.text());
        i
    }
    pub fn setup(&self, stop: Option<f64>) -> b::fmi2Status {
        self.setup_at(0.0, stop)
    }
    pub fn setup_at(&self, start: f64, stop: Option<f64>) -> b::fmi2Status {
        unsafe {
            self.lib.api.fmi2SetupExperiment(
                self.c,
                0,
                0.0,
                start,
                stop.is_some() as i32,
                stop.unwrap_or(0.0),
            )
        }
    }
    pub fn enter(&self) -> b::fmi2Status {
        unsafe { self.lib.api.fmi2EnterInitializationMode(self.c) }
    }
    pub fn exit(&self) -> b::fmi2Status {
        unsafe { self.lib.api.fmi2ExitInitializationMode(self.c) }
    }
    pub fn reset(&self) -> b::fmi2Status {
        unsafe { self.lib.api.fmi2Reset(self.c) }
    }
    pub fn step(&self, t: f64, h: f64) -> b::fmi2Status {
        unsafe { self.lib.api.fmi2DoStep(self.c, t, h, 1) }
    }
    pub fn set_real(&self, vr: u32, v: f64) -> b::fmi2Status {
        unsafe { self.lib.api.fmi2SetReal(self.c, &vr, 1, &v) }
    }
    pub fn get_real(&self, vr: u32) -> (b::fmi2Status, f64) {
        let mut v = f64::NAN;
        let s = unsafe { self.lib.api.fmi2GetReal(self.c, &vr, 1, &mut v) };
        (s, v)
    }
    pub fn real(&self, name: &str) -> f64 {
        let (s, v) = self.get_real(self.lib.var(name).vr);
        assert_eq!(s, OK, "get {name}: {}", self.log.text());
        v
    }
    pub fn set(&self, name: &str, v: f64) {
        let var = self.lib.var(name);
        let s = match var.ty {
            Ty::Real => self.set_real(var.vr, v),
            Ty::Integer => unsafe { self.lib.api.fmi2SetInteger(self.c, &var.vr, 1, &(v as i32)) },
            Ty::Boolean => unsafe {
                self.lib
                    .api
                    .fmi2SetBoolean(self.c, &var.vr, 1, &((v != 0.0) as i32))
            },
        };
        assert_eq!(s, OK, "set {name}: {}", self.log.text());
    }
    pub fn last_error(&self) -> String {
        let m = self.log.msgs.lock().unwrap();
        m.iter()
            .rev()
            .find(|(s, _, _)| *s >= ERROR)
            .map(|(_, _, t)| t.clone())
            .unwrap_or_default()
    }
}

impl Drop for Inst<'_> {
    fn drop(&mut self) {
        let bad = self.log.bad_format.lock().unwrap().clone();
        unsafe { self.lib.api.fmi2FreeInstance(self.c) };
        if !std::thread::panicking() {
            assert!(bad.is_empty(), "logger called with formats {bad:?}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// NULL and foreign instances, NULL arrays, nvr, value references

/// Every function that takes an instance, called with `c`; returns the statuses.
pub fn call_all(lib: &Lib, c: b::fmi2Component) -> Vec<(&'static str, b::fmi2Status)> {
    let a = &lib.api;
    let vr = [0u32];
    let mut r = [0.0f64];
    let mut i = [0i32];
    let mut s: [b::fmi2String; 1] = [null()];
    let mut st: b::fmi2FMUstate = null_mut();
    let mut size = 0usize;
    let mut buf = [0i8; 16];
    let mut status = OK;
    let mut ev = b::fmi2EventInfo::default();
    unsafe {
        vec![
            (
                "fmi2SetDebugLogging",
                a.fmi2SetDebugLogging(c, 1, 0, null()),
            ),
            (
                "fmi2SetupExperiment",
                a.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
            ),
            (
                "fmi2EnterInitializationMode",
                a.fmi2EnterInitializationMode(c),
            ),
            (
                "fmi2ExitInitializationMode",
                a.fmi2ExitInitializationMode(c),
            ),
            ("fmi2Terminate", a.fmi2Terminate(c)),
            ("fmi2Reset", a.fmi2Reset(c)),
            (
                "fmi2GetReal",
                a.fmi2GetReal(c, vr.as_ptr(), 1, r.as_mut_ptr()),
            ),
            (
                "fmi2GetInteger",
                a.fmi2GetInteger(c, vr.as_ptr(), 1, i.as_mut_ptr()),
            ),
            (
                "fmi2GetBoolean",
                a.fmi2GetBoolean(c, vr.as_ptr(), 1, i.as_mut_ptr()),
            ),
            (
                "fmi2GetString",
                a.fmi2GetString(c, vr.as_ptr(), 1, s.as_mut_ptr()),
            ),
            ("fmi2SetReal", a.fmi2SetReal(c, vr.as_ptr(), 1, r.as_ptr())),
            (
                "fmi2SetInteger",
                a.fmi2SetInteger(c, vr.as_ptr(), 1, i.as_ptr()),
            ),
            (
                "fmi2SetBoolean",
                a.fmi2SetBoolean(c, vr.as_ptr(), 1, i.as_ptr()),
            ),
            (
                "fmi2SetString",
                a.fmi2SetString(c, vr.as_ptr(), 1, s.as_ptr()),
            ),
            ("fmi2GetFMUstate", a.fmi2GetFMUstate(c, &mut st)),
            ("fmi2SetFMUstate", a.fmi2SetFMUstate(c, st)),
            ("fmi2FreeFMUstate", a.fmi2FreeFMUstate(c, &mut st)),
            (
                "fmi2SerializedFMUstateSize",
                a.fmi2SerializedFMUstateSize(c, st, &mut size),
            ),
            (
                "fmi2SerializeFMUstate",
                a.fmi2SerializeFMUstate(c, st, buf.as_mut_ptr(), 16),
            ),
            (
                "fmi2DeSerializeFMUstate",
                a.fmi2DeSerializeFMUstate(c, buf.as_ptr(), 16, &mut st),
            ),
            (
                "fmi2GetDirectionalDerivative",
                a.fmi2GetDirectionalDerivative(
                    c,
                    vr.as_ptr(),
                    1,
                    vr.as_ptr(),
                    1,
                    r.as_ptr(),
                    r.as_mut_ptr(),
                ),
            ),
            (
                "fmi2SetRealInputDerivatives",
                a.fmi2SetRealInputDerivatives(c, vr.as_ptr(), 1, i.as_ptr(), r.as_ptr()),
            ),
            (
                "fmi2GetRealOutputDerivatives",
                a.fmi2GetRealOutputDerivatives(c, vr.as_ptr(), 1, i.as_ptr(), r.as_mut_ptr()),
            ),
            ("fmi2DoStep", a.fmi2DoStep(c, 0.0, 0.01, 1)),
            ("fmi2CancelStep", a.fmi2CancelStep(c)),
            (
                "fmi2GetStatus",
                a.fmi2GetStatus(c, b::fmi2StatusKind_fmi2DoStepStatus, &mut status),
            ),
            (
                "fmi2GetRealStatus",
                a.fmi2GetRealStatus(c, b::fmi2StatusKind_fmi2LastSuccessfulTime, r.as_mut_ptr()),
            ),
            (
                "fmi2GetIntegerStatus",
                a.fmi2GetIntegerStatus(c, b::fmi2StatusKind_fmi2DoStepStatus, i.as_mut_ptr()),
            ),
            (
                "fmi2GetBooleanStatus",
                a.fmi2GetBooleanStatus(c, b::fmi2StatusKind_fmi2Terminated, i.as_mut_ptr()),
            ),
            (
                "fmi2GetStringStatus",
                a.fmi2GetStringStatus(c, b::fmi2StatusKind_fmi2PendingStatus, s.as_mut_ptr()),
            ),
            ("fmi2EnterEventMode", a.fmi2EnterEventMode(c)),
            ("fmi2NewDiscreteStates", a.fmi2NewDiscreteStates(c, &mut ev)),
            (
                "fmi2EnterContinuousTimeMode",
                a.fmi2EnterContinuousTimeMode(c),
            ),
            (
                "fmi2CompletedIntegratorStep",
                a.fmi2CompletedIntegratorStep(c, 1, i.as_mut_ptr(), i.as_mut_ptr()),
            ),
            ("fmi2SetTime", a.fmi2SetTime(c, 0.0)),
            (
                "fmi2SetContinuousStates",
                a.fmi2SetContinuousStates(c, r.as_ptr(), 1),
            ),
            (
                "fmi2GetDerivatives",
                a.fmi2GetDerivatives(c, r.as_mut_ptr(), 1),
            ),
            (
                "fmi2GetEventIndicators",
                a.fmi2GetEventIndicators(c, r.as_mut_ptr(), 1),
            ),
            (
                "fmi2GetContinuousStates",
                a.fmi2GetContinuousStates(c, r.as_mut_ptr(), 1),
            ),
            (
                "fmi2GetNominalsOfContinuousStates",
                a.fmi2GetNominalsOfContinuousStates(c, r.as_mut_ptr(), 1),
            ),
        ]
    }
}

// ---------------------------------------------------------------------------------------------
// random call sequences against the state table

/// xorshift64*: deterministic, no dependency.
pub struct Rng(pub u64);
impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

#[derive(Clone, Copy, Debug)]
pub enum Op {
    SetDebugLogging,
    SetupExperiment,
    EnterInit,
    ExitInit,
    Terminate,
    Reset,
    GetReal,
    SetInput,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializeRoundTrip,
    DoStep,
    GetStatus,
    GetRealStatus,
    Unsupported,
    ModelExchange,
}

pub const OPS: [Op; 17] = [
    Op::SetDebugLogging,
    Op::SetupExperiment,
    Op::EnterInit,
    Op::ExitInit,
    Op::Terminate,
    Op::Reset,
    Op::GetReal,
    Op::SetInput,
    Op::GetFMUstate,
    Op::SetFMUstate,
    Op::FreeFMUstate,
    Op::SerializeRoundTrip,
    Op::DoStep,
    Op::GetStatus,
    Op::GetRealStatus,
    Op::Unsupported,
    Op::ModelExchange,
];

impl Op {
    /// The function of the state table this call is.
    pub fn func(self) -> Func {
        match self {
            Op::SetDebugLogging => Func::SetDebugLogging,
            Op::SetupExperiment => Func::SetupExperiment,
            Op::EnterInit => Func::EnterInitializationMode,
            Op::ExitInit => Func::ExitInitializationMode,
            Op::Terminate => Func::Terminate,
            Op::Reset => Func::Reset,
            Op::GetReal => Func::GetReal,
            Op::SetInput => Func::SetReal,
            Op::GetFMUstate => Func::GetFMUstate,
            Op::SetFMUstate => Func::SetFMUstate,
            Op::FreeFMUstate => Func::FreeFMUstate,
            Op::SerializeRoundTrip => Func::SerializeFMUstate,
            Op::DoStep => Func::DoStep,
            Op::GetStatus => Func::GetStatus,
            Op::GetRealStatus => Func::GetRealStatus,
            Op::Unsupported => Func::CancelStep,
            Op::ModelExchange => Func::SetTime,
        }
    }
}

/// What the test expects of the instance: its life-cycle state and time, and the same of the
/// one snapshot it holds.
#[derive(Clone, Copy)]
pub struct Model {
    pub state: State,
    pub time: f64,
    pub snap: Option<(State, f64)>,
}

/// Runs one random sequence; counts into `seen[op][allowed]`.
pub fn run_sequence(lib: &Lib, seed: u64, len: usize, seen: &mut [[u32; 2]; OPS.len()]) {
    let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    let i = Inst::new(lib, "seq");
    let a = &lib.api;
    let input = lib.inputs(Ty::Real)[0].clone();
    let x_in = input
        .min
        .unwrap_or(0.0)
        .max(0.0)
        .min(input.max.unwrap_or(1.0));
    let out = lib.outputs(Ty::Real)[0].vr;
    let h = 0.005;
    let mut m = Model {
        state: State::Instantiated,
        time: 0.0,
        snap: None,
    };
    let mut fmu_state: b::fmi2FMUstate = null_mut();
    let mut trace = Vec::new();
    for _ in 0..len {
        // half the calls legal in the current state (so that every state is reached), half
        // uniform over all calls (mostly illegal ones)
        let legal: Vec<usize> = (0..OPS.len())
            .filter(|&k| is_allowed(OPS[k].func(), m.state))
            .collect();
        let n_op = if rng.below(2) == 0 {
            legal[rng.below(legal.len())]
        } else {
            rng.below(OPS.len())
        };
        let op = OPS[n_op];
        if matches!(op, Op::SetFMUstate | Op::SerializeRoundTrip) && m.snap.is_none() {
            continue; // needs a snapshot; the NULL case is tested elsewhere
        }
        trace.push(format!("{op:?}@{}", m.state.name()));
        let allowed = is_allowed(op.func(), m.state);
        seen[n_op][allowed as usize] += 1;
        let mut value = 0.0;
        let status = unsafe {
            match op {
                Op::SetDebugLogging => a.fmi2SetDebugLogging(i.c, 0, 0, null()),
                Op::SetupExperiment => a.fmi2SetupExperiment(i.c, 0, 0.0, 0.0, 0, 0.0),
                Op::EnterInit => a.fmi2EnterInitializationMode(i.c),
                Op::ExitInit => a.fmi2ExitInitializationMode(i.c),
                Op::Terminate => a.fmi2Terminate(i.c),
                Op::Reset => a.fmi2Reset(i.c),
                Op::GetReal => a.fmi2GetReal(i.c, &out, 1, &mut value),
                Op::SetInput => a.fmi2SetReal(i.c, &input.vr, 1, &x_in),
                Op::GetFMUstate => a.fmi2GetFMUstate(i.c, &mut fmu_state),
                Op::SetFMUstate => a.fmi2SetFMUstate(i.c, fmu_state),
                Op::FreeFMUstate => a.fmi2FreeFMUstate(i.c, &mut fmu_state),
                Op::SerializeRoundTrip => {
                    let mut size = 0usize;
                    let s = a.fmi2SerializedFMUstateSize(i.c, fmu_state, &mut size);
                    assert_eq!(s, if allowed { OK } else { ERROR });
                    if s != OK {
                        s
                    } else {
                        let mut buf = vec![0i8; size];
                        let s = a.fmi2SerializeFMUstate(i.c, fmu_state, buf.as_mut_ptr(), size);
                        assert_eq!(s, OK);
                        // deserialize into the same slot: the snapshot is overwritten in place
                        a.fmi2DeSerializeFMUstate(i.c, buf.as_ptr(), size, &mut fmu_state)
                    }
                }
                Op::DoStep => a.fmi2DoStep(i.c, m.time, h, 1),
                Op::GetStatus => {
                    let mut st = ERROR;
                    let s = a.fmi2GetStatus(i.c, b::fmi2StatusKind_fmi2DoStepStatus, &mut st);
                    if s == OK {
                        assert_eq!(st, OK, "doStep status");
                    }
                    s
                }
                Op::GetRealStatus => {
                    a.fmi2GetRealStatus(i.c, b::fmi2StatusKind_fmi2LastSuccessfulTime, &mut value)
                }
                Op::Unsupported => a.fmi2CancelStep(i.c),
                Op::ModelExchange => a.fmi2SetTime(i.c, 0.0),
            }
        };
        let expected = if allowed { OK } else { ERROR };
        assert_eq!(
            status,
            expected,
            "{} seed {seed}: {op:?} in state {}: got {status}\ntrace: {}\nlog: {}",
            lib.id,
            m.state.name(),
            trace.join(" "),
            i.last_error()
        );
        if !allowed {
            m.state = State::Error;
            continue;
        }
        match op {
            Op::EnterInit => m.state = State::InitializationMode,
            Op::ExitInit => {
                m.state = State::StepComplete;
                m.time = 0.0; // the start time
            }
            Op::Terminate => m.state = State::Terminated,
            Op::Reset => {
                m.state = State::Instantiated;
                m.time = 0.0;
            }
            Op::GetFMUstate => m.snap = Some((m.state, m.time)),
            Op::SetFMUstate => (m.state, m.time) = m.snap.unwrap(),
            Op::FreeFMUstate => {
                m.snap = None;
                assert!(fmu_state.is_null());
            }
            Op::DoStep => m.time += h,
            Op::GetRealStatus => assert_eq!(value, m.time, "lastSuccessfulTime"),
            Op::GetReal => assert!(value.is_finite()),
            _ => {}
        }
    }
    unsafe { a.fmi2FreeFMUstate(i.c, &mut fmu_state) };
}

// ---------------------------------------------------------------------------------------------
// values from the first call: outputs and calculated parameters after initialization

impl<'a> Inst<'a> {
    /// Any variable's value as f64 (Integers and Booleans converted).
    pub fn value(&self, v: &Var) -> f64 {
        let a = &self.lib.api;
        let (s, x) = unsafe {
            match v.ty {
                Ty::Real => self.get_real(v.vr),
                Ty::Integer => {
                    let mut i = -99;
                    (a.fmi2GetInteger(self.c, &v.vr, 1, &mut i), f64::from(i))
                }
                Ty::Boolean => {
                    let mut i = -99;
                    (a.fmi2GetBoolean(self.c, &v.vr, 1, &mut i), f64::from(i))
                }
            }
        };
        assert_eq!(
            s,
            OK,
            "{}: get {}: {}",
            self.lib.id,
            v.name,
            self.log.text()
        );
        x
    }
    /// Every output and calculated parameter, by name.
    pub fn results(&self) -> Vec<(&'static str, f64)> {
        self.lib
            .vars
            .iter()
            .filter(|v| {
                matches!(
                    v.causality,
                    Causality::Output | Causality::CalculatedParameter
                )
            })
            .map(|v| (v.name, self.value(v)))
            .collect()
    }
    /// Through initialization with `values` set in initialization mode, after a first read
    /// there (so that what is set after it must still count).
    pub fn initialized_with(lib: &'a Lib, values: &[(&str, f64)]) -> Self {
        let i = Inst::new(lib, "init");
        assert_eq!(i.setup(None), OK);
        assert_eq!(i.enter(), OK);
        i.results();
        for (n, v) in values {
            i.set(n, *v);
        }
        assert_eq!(i.exit(), OK, "{}", i.log.text());
        i
    }
}

pub fn named(results: &[(&'static str, f64)], name: &str) -> f64 {
    results
        .iter()
        .find(|(n, _)| *n == name)
        .unwrap_or_else(|| panic!("no output {name}"))
        .1
}

impl Inst<'_> {
    /// Re-initializes after a reset and reads `name`.
    pub fn real_after_init(&self, name: &str) -> f64 {
        assert_eq!(self.setup(None), OK);
        assert_eq!(self.enter(), OK);
        assert_eq!(self.exit(), OK);
        self.real(name)
    }
}

/// The instance as a slave of the harness's loop over the C functions.
impl harness::Slave for Inst<'_> {
    fn vr(&self, name: &str) -> u32 {
        self.lib.var(name).vr
    }
    fn set_real(&self, vrs: &[u32], values: &[f64]) -> b::fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { (self.lib.api).fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    fn get_real(&self, vrs: &[u32], values: &mut [f64]) -> b::fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { (self.lib.api).fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) }
    }
    fn set_boolean(&self, vrs: &[u32], values: &[i32]) -> b::fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { (self.lib.api).fmi2SetBoolean(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    fn do_step(&self, t: f64, h: f64) -> b::fmi2Status {
        self.step(t, h)
    }
}

/// One closed loop (plant + controller, the harness's [`harness::CApiLoop`], Jacobi) over `n`
/// steps, operating point from `k`; returns the bit patterns of the recorded outputs.
pub fn closed_loop(
    plant: &Lib,
    ctrl: &Lib,
    k: usize,
    n: usize,
    start: Option<&Barrier>,
) -> Vec<u64> {
    let p = Inst::stepping(plant);
    let c = Inst::new(ctrl, "c");
    assert_eq!(c.setup(None), OK);
    let omega_R_op = 2.0 + 0.05 * k as f64;
    c.set("omega_R_op", omega_R_op);
    c.set("bit_on_bottom", 1.0);
    assert_eq!(c.enter(), OK);
    assert_eq!(c.exit(), OK);
    if let Some(b) = start {
        b.wait();
    }
    let mut cl = harness::CApiLoop::new(p, c, 0.005, harness::Scheme::Jacobi);
    let mut rec = Vec::with_capacity(2 * n);
    for _ in 0..n {
        let op = harness::Operator {
            omega_R_op,
            WoB: (2.0 + 0.2 * k as f64) * cl.t.min(1.0),
            bit_on_bottom: true,
            ..harness::Operator::default()
        };
        cl.step(&op)
            .unwrap_or_else(|e| panic!("{e}: {}", cl.plant.log.text()));
        rec.push(cl.plant.real("omega_2").to_bits());
        rec.push(cl.ctrl.real("m_hat").to_bits());
    }
    rec
}
