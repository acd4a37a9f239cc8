//! The interpretation of the fuzz inputs of the cargo-fuzz targets in `fuzz/` (`make fuzz`),
//! in the dev-only harness (never in a shipped FMU) so that `tests/fuzz_regressions.rs`
//! replays the checked-in reproducers of `fuzz/regressions/<target>/` through exactly the
//! same code with the stable toolchain (`make test`). Used by nothing else.
//!
//! Both targets call the generic entry points that the exported `fmi2*` symbols call
//! ([`drillstring::fmi2::api`], each behind the guard that turns a panic into `fmi2Fatal`) and
//! panic, which is the fuzzer's crash, when an invariant fails: a panic caught by the guard, a
//! call the state table forbids not refused, a non-finite output, an out-of-range value
//! accepted. A hang is the fuzzer's timeout (`make fuzz`) or the replay test's wall-time bound.

use drillstring::fmi2::api as a;
use drillstring::fmi2::instance::Instance;
use drillstring::fmi2::logging::Logger;
use drillstring::fmi2::model::{Causality, Fmi2Model, Kind};
use drillstring::fmi2::serialization::fnv1a;
use drillstring::fmi2::state_machine::{is_allowed, Func, State};
use drillstring::fmi2::types as b;
use drillstring::fmi2::xml;
use drillstring::fmus::{controller::ControllerFmu, plant::PlantFmu};
use std::ptr::{null, null_mut};
use std::sync::OnceLock;

/// One FMI call made while interpreting an input: the function and its status.
pub type Call = (Func, b::fmi2Status);

/// The host callbacks of the fuzz targets: fmi-sys's printing logger (only called when an
/// input turns logging on), the FMU's own allocation.
pub fn quiet_callbacks() -> b::fmi2CallbackFunctions {
    b::fmi2CallbackFunctions {
        logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    }
}

/// A co-simulation instance of `M` named "fuzz" (the harness's [`instantiate`]).
///
/// # Safety
/// `cb` must stay valid (with its `componentEnvironment`) until the instance is freed.
unsafe fn instantiate<M: Fmi2Model>(
    cb: &b::fmi2CallbackFunctions,
    logging: bool,
) -> b::fmi2Component {
    unsafe { crate::c_api::instantiate::<M>(c"fuzz", cb, logging) }
}

/// # Safety
/// `c` must be a live instance of `M` from [`instantiate`].
unsafe fn inst<'a, M: Fmi2Model>(c: b::fmi2Component) -> &'a Instance<M> {
    unsafe { &*(c as *const Instance<M>) }
}

fn real_vrs<M: Fmi2Model>() -> Vec<u32> {
    (0..M::variables().len() as u32)
        .filter(|&k| matches!(M::variables()[k as usize].kind, Kind::Real { .. }))
        .collect()
}

// ---------------------------------------------------------------------------------------------
// deserialize_state

/// A valid serialized state: 20 steps of 10 ms with every Real input at 1.
pub fn seed_state<M: Fmi2Model>() -> Vec<u8> {
    let mut i = Instance::<M>::new(
        Logger::new(None, null_mut(), "fuzz", false),
        xml::guid::<M>(),
    );
    i.setup_experiment(0.0, None).expect("setup");
    i.enter_initialization_mode().expect("enter");
    i.exit_initialization_mode().expect("exit");
    let inputs: Vec<u32> = M::variables()
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Input && matches!(v.kind, Kind::Real { .. }))
        .map(|(k, _)| k as u32)
        .collect();
    i.set_real(&inputs, &vec![1.0; inputs.len()])
        .expect("inputs");
    let mut t = 0.0;
    for _ in 0..20 {
        i.do_step(t, 0.01).expect("step");
        t += 0.01;
    }
    i.serialize(&i.snapshot())
}

/// The serialized bytes a fuzz input stands for. First byte odd: an edit script applied to
/// `seed` — `(position u16 LE, xor byte)` triples, position modulo the length before the
/// checksum — and the checksum then made valid, so that the input reaches the field and
/// model-payload parsers. Otherwise (also empty): the raw bytes.
///
/// An edit script means something only with the seed of the same serialization layout: a
/// change of a model's variables or payload moves what a checked-in reproducer edits.
pub fn state_bytes(seed: &[u8], data: &[u8]) -> Vec<u8> {
    if data.first().is_none_or(|x| x % 2 == 0) || seed.len() < 8 {
        return data.to_vec();
    }
    let mut s = seed.to_vec();
    let body = s.len() - 8;
    for e in data[1..].chunks_exact(3) {
        let pos = u16::from_le_bytes([e[0], e[1]]) as usize % body;
        s[pos] ^= e[2];
    }
    s.truncate(body);
    let sum = fnv1a(&s);
    s.extend_from_slice(&sum.to_le_bytes());
    s
}

/// `fmi2DeSerializeFMUstate` of [`state_bytes`] into an instance in initialization mode; if
/// accepted, `fmi2SetFMUstate`, every Real read, then up to three `fmi2DoStep` of 10 ms from
/// the restored time, every Real read after each. Whatever is accepted must restore and step
/// without a panic and give finite values. Returns the calls made.
pub fn deserialize_state<M: Fmi2Model>(
    cb: &b::fmi2CallbackFunctions,
    logging: bool,
    seed: &[u8],
    data: &[u8],
) -> Vec<Call> {
    let bytes = state_bytes(seed, data);
    let mut calls = Vec::new();
    let mut call = |f: Func, s: b::fmi2Status| {
        assert_ne!(s, a::FATAL, "{f:?}: a panic inside the FMU");
        calls.push((f, s));
        s
    };
    let reals = real_vrs::<M>();
    let mut out = vec![0.0; reals.len()];
    let check = |out: &[f64], when: &str| {
        for (k, x) in reals.iter().zip(out) {
            let name = M::variables()[*k as usize].name;
            assert!(x.is_finite(), "{name} = {x} {when}");
        }
    };
    unsafe {
        let c = instantiate::<M>(cb, logging);
        call(
            Func::SetupExperiment,
            a::setup_experiment::<M>(c, 0, 0.0, 0.0, 0, 0.0),
        );
        call(
            Func::EnterInitializationMode,
            a::simple::<M>(c, Func::EnterInitializationMode, |i| {
                i.enter_initialization_mode()
            }),
        );
        let mut snap: b::fmi2FMUstate = null_mut();
        let s = a::deserialize_state::<M>(c, bytes.as_ptr() as *const i8, bytes.len(), &mut snap);
        if call(Func::DeSerializeFMUstate, s) == a::OK
            && call(Func::SetFMUstate, a::set_fmu_state::<M>(c, snap)) == a::OK
        {
            let s = a::get_real::<M>(c, reals.as_ptr(), reals.len(), out.as_mut_ptr());
            if call(Func::GetReal, s) == a::OK {
                check(&out, "after deserialization");
            }
            let mut t = inst::<M>(c).time;
            for _ in 0..3 {
                if call(Func::DoStep, a::do_step::<M>(c, t, 0.01, 1)) != a::OK {
                    break;
                }
                t += 0.01;
                let s = a::get_real::<M>(c, reals.as_ptr(), reals.len(), out.as_mut_ptr());
                if call(Func::GetReal, s) == a::OK {
                    check(&out, "after a step from a deserialized state");
                }
            }
        }
        a::free_fmu_state::<M>(c, &mut snap);
        a::free_instance::<M>(c);
    }
    calls
}

static SEEDS: OnceLock<(Vec<u8>, Vec<u8>)> = OnceLock::new();

/// The seeds of both FMUs (plant, controller), computed once.
pub fn seeds() -> &'static (Vec<u8>, Vec<u8>) {
    SEEDS.get_or_init(|| (seed_state::<PlantFmu>(), seed_state::<ControllerFmu>()))
}

/// The `deserialize_state` target: one input, both FMUs (plant, then controller).
pub fn deserialize_state_both(
    cb: &b::fmi2CallbackFunctions,
    logging: bool,
    data: &[u8],
) -> [Vec<Call>; 2] {
    let (plant, ctrl) = seeds();
    [
        deserialize_state::<PlantFmu>(cb, logging, plant, data),
        deserialize_state::<ControllerFmu>(cb, logging, ctrl, data),
    ]
}

// ---------------------------------------------------------------------------------------------
// api_sequence

struct Input<'a>(&'a [u8]);

impl Input<'_> {
    fn u8(&mut self) -> Option<u8> {
        let (&x, rest) = self.0.split_first()?;
        self.0 = rest;
        Some(x)
    }
    fn f64(&mut self) -> Option<f64> {
        let (x, rest) = self.0.split_first_chunk::<8>()?;
        self.0 = rest;
        Some(f64::from_le_bytes(*x))
    }
}

/// Up to 64 FMI calls decoded from `data` on one instance of `M`. Byte 0 bit 0: loggingOn.
/// Then per call: an op byte (bits 0-4 the function, bit 5 and 6 variants, bit 7 NULL
/// arrays), an f64 argument (any bit pattern: values, times, step sizes), a value-reference
/// byte (mostly known references, sometimes just past the table or huge; bits 3-4 nvr 0..3).
/// Step sizes are capped at 10 s: the work of a step is proportional to its size (a step of
/// 1e300 s without a stop time is a request the FMU would honour for ever).
///
/// Checked: no panic escapes (`fmi2Fatal` never happens), every call the state table forbids
/// returns `fmi2Error` and moves the instance to the error state, no Real read is ever
/// non-finite, an accepted Real is finite and within its declared range. The `logging` flag
/// of the caller is ANDed with byte 0 (the fuzz targets pass `true`).
pub fn api_sequence<M: Fmi2Model>(
    cb: &b::fmi2CallbackFunctions,
    logging: bool,
    data: &[u8],
) -> Vec<Call> {
    let mut inp = Input(data);
    let logging_on = inp.u8().unwrap_or(0) & 1 == 1 && logging;
    let mut calls = Vec::new();
    let c = unsafe { instantiate::<M>(cb, logging_on) };
    let state = |c: b::fmi2Component| unsafe { inst::<M>(c).state };
    let nvars = M::variables().len() as u32;
    let mut snap: b::fmi2FMUstate = null_mut();
    let mut t = 0.0;
    for _ in 0..64 {
        let Some(op) = inp.u8() else { break };
        let before = state(c);
        let x = inp.f64().unwrap_or(0.0);
        let vr_byte = inp.u8().unwrap_or(0);
        let vr = value_reference(vr_byte, nvars);
        let n = (vr_byte as usize >> 3) & 3; // nvr 0..3
        let vrs = [vr, (vr + 1) % nvars, (vr + 2) % nvars];
        let mut reals = [x; 3];
        let mut ints = [x as i32; 3];
        let null_arrays = op & 0x80 != 0;
        let (pv, pr, pi) = if null_arrays {
            (null(), null_mut(), null_mut())
        } else {
            (vrs.as_ptr(), reals.as_mut_ptr(), ints.as_mut_ptr())
        };
        let (func, status) = unsafe {
            match op & 0x1f {
                0 => (
                    Func::SetupExperiment,
                    // start time 0 (signed zero from x); the stop time fuzzed
                    a::setup_experiment::<M>(
                        c,
                        0,
                        0.0,
                        if x < 0.0 { -0.0 } else { 0.0 },
                        (op & 0x20 != 0) as i32,
                        x.abs(),
                    ),
                ),
                1 => (
                    Func::EnterInitializationMode,
                    a::simple::<M>(c, Func::EnterInitializationMode, |i| {
                        i.enter_initialization_mode()
                    }),
                ),
                2 => (
                    Func::ExitInitializationMode,
                    a::simple::<M>(c, Func::ExitInitializationMode, |i| {
                        i.exit_initialization_mode()
                    }),
                ),
                3 => (
                    Func::Terminate,
                    a::simple::<M>(c, Func::Terminate, |i| i.terminate()),
                ),
                4 => (Func::Reset, a::simple::<M>(c, Func::Reset, |i| i.reset())),
                5 => (Func::GetReal, a::get_real::<M>(c, pv, n, pr)),
                6 => (Func::GetInteger, a::get_integer::<M>(c, pv, n, pi)),
                7 => (Func::GetBoolean, a::get_boolean::<M>(c, pv, n, pi)),
                8 => (Func::SetReal, a::set_real::<M>(c, pv, n, pr)),
                9 => (Func::SetInteger, a::set_integer::<M>(c, pv, n, pi)),
                10 => (Func::SetBoolean, a::set_boolean::<M>(c, pv, n, pi)),
                11 => (Func::DoStep, do_step::<M>(c, op, x, &mut t)),
                12..=15 => match state_call::<M>(c, op, &mut snap, &mut t) {
                    Some(call) => call,
                    None => continue,
                },
                16 => {
                    let mut v = a::OK;
                    let kind = b::fmi2StatusKind_fmi2DoStepStatus;
                    (Func::GetStatus, a::get_status::<M>(c, kind, &mut v))
                }
                17 => (
                    Func::SetDebugLogging,
                    a::set_debug_logging::<M>(c, (op & 0x20 != 0) as i32, 0, null()),
                ),
                18 => (Func::CancelStep, a::unsupported::<M>(c, Func::CancelStep)),
                _ => (Func::SetTime, a::unsupported::<M>(c, Func::SetTime)),
            }
        };
        calls.push((func, status));
        check_call::<M>(op, (func, status), before, state(c), &vrs[..n], &reals[..n]);
    }
    unsafe {
        a::free_fmu_state::<M>(c, &mut snap);
        a::free_instance::<M>(c);
    }
    calls
}

/// The value reference of a call of [`api_sequence`] from its byte: mostly a known one,
/// sometimes just past the table, sometimes huge.
fn value_reference(vr_byte: u8, nvars: u32) -> u32 {
    match vr_byte >> 6 {
        0 | 1 => (vr_byte as u32) % nvars,
        2 => nvars + (vr_byte as u32 & 7),
        _ => u32::MAX - (vr_byte as u32 & 7),
    }
}

/// `fmi2DoStep` of [`api_sequence`] at the communication point: mostly the FMU's own time
/// `t` (advanced on success), else `x`; the step 5 ms, else `x` capped at 10 s.
unsafe fn do_step<M: Fmi2Model>(c: b::fmi2Component, op: u8, x: f64, t: &mut f64) -> b::fmi2Status {
    let tc = if op & 0x20 == 0 { *t } else { x };
    let h = if op & 0x40 == 0 { 0.005 } else { x.min(10.0) };
    let s = a::do_step::<M>(c, tc, h, 1);
    if s == a::OK {
        *t = tc + h;
    }
    s
}

/// The state-snapshot calls of [`api_sequence`] (ops 12-15: get, set, free, serialize and
/// deserialize); `None` when the op needs a snapshot and there is none.
unsafe fn state_call<M: Fmi2Model>(
    c: b::fmi2Component,
    op: u8,
    snap: &mut b::fmi2FMUstate,
    t: &mut f64,
) -> Option<Call> {
    Some(match op & 0x1f {
        12 => (Func::GetFMUstate, a::get_fmu_state::<M>(c, snap)),
        13 => {
            if snap.is_null() {
                return None;
            }
            let s = a::set_fmu_state::<M>(c, *snap);
            if s == a::OK {
                *t = inst::<M>(c).time;
            }
            (Func::SetFMUstate, s)
        }
        14 => (Func::FreeFMUstate, a::free_fmu_state::<M>(c, snap)),
        _ => {
            if snap.is_null() {
                return None;
            }
            let mut size = 0usize;
            let s = a::serialized_size::<M>(c, *snap, &mut size);
            if s != a::OK {
                (Func::SerializedFMUstateSize, s)
            } else {
                let mut buf = vec![0i8; size];
                let s = a::serialize_state::<M>(c, *snap, buf.as_mut_ptr(), size);
                assert_eq!(s, a::OK, "fmi2SerializeFMUstate after its size");
                let s = a::deserialize_state::<M>(c, buf.as_ptr(), size, snap);
                (Func::DeSerializeFMUstate, s)
            }
        }
    })
}

/// The checks after one call `op` of [`api_sequence`] made in state `before` (the instance
/// now in `after`), with the value references and Real values it passed.
fn check_call<M: Fmi2Model>(
    op: u8,
    (func, status): Call,
    before: State,
    after: State,
    vrs: &[u32],
    reals: &[f64],
) {
    assert_ne!(status, a::FATAL, "a panic inside the FMU (op {op})");
    if !is_allowed(func, before) {
        assert_eq!(
            status,
            a::ERROR,
            "{func:?} in state {before:?} was not refused"
        );
        assert_eq!(after, State::Error);
    }
    if status == a::OK && op & 0x1f == 5 {
        for r in reals {
            assert!(r.is_finite(), "non-finite output {r}");
        }
    }
    if status == a::OK && op & 0x1f == 8 {
        // an accepted Real value is within its declared range and finite
        for (&vr, &r) in vrs.iter().zip(reals) {
            if let Kind::Real { min, max, .. } = M::variables()[vr as usize].kind {
                assert!(
                    r.is_finite() && min.is_none_or(|m| r >= m) && max.is_none_or(|m| r <= m),
                    "{} = {r} accepted",
                    M::variables()[vr as usize].name
                );
            }
        }
    }
}

/// The `api_sequence` target: one input, both FMUs (plant, then controller).
pub fn api_sequence_both(
    cb: &b::fmi2CallbackFunctions,
    logging: bool,
    data: &[u8],
) -> [Vec<Call>; 2] {
    [
        api_sequence::<PlantFmu>(cb, logging, data),
        api_sequence::<ControllerFmu>(cb, logging, data),
    ]
}

// ---------------------------------------------------------------------------------------------
// the api_sequence regression corpus: designed call sequences with their expected statuses

/// One call of an [`ApiCase`], encoded as [`api_sequence`] decodes it: the op byte, the f64
/// argument and the value-reference byte.
#[derive(Clone, Copy, Debug)]
pub struct ApiCall {
    op: u8,
    x: f64,
    vr: u8,
}

/// The statuses a case expects, one per FMU (plant, controller).
pub type Expect = [b::fmi2Status; 2];
/// `fmi2OK` from both FMUs.
pub const OK: Expect = [a::OK, a::OK];
/// `fmi2Error` from both FMUs.
pub const ERR: Expect = [a::ERROR, a::ERROR];

impl ApiCall {
    const fn new(op: u8, x: f64, vr: u8) -> Self {
        Self { op, x, vr }
    }
    /// `fmi2SetupExperiment` from t = 0, with the stop time if given.
    pub const fn setup(stop: Option<f64>) -> Self {
        match stop {
            Some(t) => Self::new(0x20, t, 0),
            None => Self::new(0, 0.0, 0),
        }
    }
    pub const fn enter_init() -> Self {
        Self::new(1, 0.0, 0)
    }
    pub const fn exit_init() -> Self {
        Self::new(2, 0.0, 0)
    }
    pub const fn terminate() -> Self {
        Self::new(3, 0.0, 0)
    }
    pub const fn reset() -> Self {
        Self::new(4, 0.0, 0)
    }
    /// `fmi2DoStep` of 5 ms from the FMU's own time.
    pub const fn step() -> Self {
        Self::new(11, 0.0, 0)
    }
    /// `fmi2DoStep` of 5 ms from the communication point `t`.
    pub const fn step_at(t: f64) -> Self {
        Self::new(11 | 0x20, t, 0)
    }
    /// `fmi2DoStep` of `h` (capped at 10 s) from the FMU's own time.
    pub const fn step_of(h: f64) -> Self {
        Self::new(11 | 0x40, h, 0)
    }
    /// `fmi2GetReal` with the value-reference byte `vr` (see [`value_reference`]).
    pub const fn get_real(vr: u8) -> Self {
        Self::new(5, 0.0, vr)
    }
    /// `fmi2GetReal` with NULL arrays and the value-reference byte `vr`.
    pub const fn get_real_null(vr: u8) -> Self {
        Self::new(5 | 0x80, 0.0, vr)
    }
    /// `fmi2SetReal` of `x` with the value-reference byte `vr`.
    pub const fn set_real(vr: u8, x: f64) -> Self {
        Self::new(8, x, vr)
    }
    pub const fn get_state() -> Self {
        Self::new(12, 0.0, 0)
    }
    pub const fn set_state() -> Self {
        Self::new(13, 0.0, 0)
    }
    pub const fn free_state() -> Self {
        Self::new(14, 0.0, 0)
    }
    /// Serialize the snapshot and deserialize it into the snapshot.
    pub const fn serialize_round_trip() -> Self {
        Self::new(15, 0.0, 0)
    }
    pub const fn get_status() -> Self {
        Self::new(16, 0.0, 0)
    }
    pub const fn debug_logging(on: bool) -> Self {
        Self::new(17 | if on { 0x20 } else { 0 }, 0.0, 0)
    }
    pub const fn cancel_step() -> Self {
        Self::new(18, 0.0, 0)
    }
    /// `fmi2SetTime` (Model Exchange only).
    pub const fn set_time() -> Self {
        Self::new(19, 0.0, 0)
    }
}

/// Value-reference bytes of [`value_reference`] for the cases, each with nvr 1 (bits 3-4):
/// index 8, the plant's `theta_1` and the controller's `omega_R` (Real outputs); just past
/// the table; huge. The byte that reaches a Real input depends on the lengths of the tables:
/// [`vr_plant_input`].
pub const VR_OUTPUT: u8 = 8;
pub const VR_PAST_TABLE: u8 = 0x80 | 0x08;
pub const VR_HUGE: u8 = 0xc0 | 0x08;

/// Whether every variable of `M` that a value-reference byte decodes to (nvr of them, from
/// bits 3-4; at least one) is a Real input.
fn real_inputs<M: Fmi2Model>(byte: u8) -> bool {
    let vars = M::variables();
    let nvars = vars.len() as u32;
    let vr = value_reference(byte, nvars);
    let n = (byte as u32 >> 3) & 3;
    n > 0
        && (0..n).all(|k| {
            let v = &vars[((vr + k) % nvars) as usize];
            v.causality == Causality::Input && matches!(v.kind, Kind::Real { .. })
        })
}

/// The first value-reference byte that [`value_reference`] decodes to Real inputs of the
/// plant only, and the status design §8 gives NaN or out-of-range Reals set there after
/// initialization in each FMU: inputs' values are not taken (`fmi2Warning`), any other
/// variable's is refused (`fmi2Error`).
pub fn vr_plant_input() -> (u8, Expect) {
    let status = |inputs: bool| if inputs { a::WARNING } else { a::ERROR };
    let byte = (0..128u8)
        .find(|&b| real_inputs::<PlantFmu>(b))
        .expect("a byte that reaches Real inputs of the plant");
    (
        byte,
        [status(true), status(real_inputs::<ControllerFmu>(byte))],
    )
}

/// A designed input of the `api_sequence` target and the status it expects of each call.
pub struct ApiCase {
    /// the file name under `fuzz/regressions/api_sequence/`
    pub name: &'static str,
    /// logging on (byte 0 of the input): on in every case, so that the replay's check that
    /// each fmi2Error comes with its log line applies
    pub logging: bool,
    pub calls: Vec<(ApiCall, Expect)>,
}

impl ApiCase {
    /// The fuzz input: byte 0 the logging flag, then 10 bytes per call.
    pub fn bytes(&self) -> Vec<u8> {
        let mut out = vec![self.logging as u8];
        for (c, _) in &self.calls {
            out.push(c.op);
            out.extend_from_slice(&c.x.to_le_bytes());
            out.push(c.vr);
        }
        out
    }
}

/// The checked-in corpus of the `api_sequence` target (`fuzz/regressions/api_sequence/`,
/// written by `make goldens`): minimal sequences that each reach one rule of the FMI 2.0
/// co-simulation contract (the state table of `fmi2-cs/src/state_machine.rs`, the doStep
/// contract, value-reference and value checks, the FMU state functions), with the status the
/// standard requires of every call. `make fuzz` starts from them as well.
pub fn api_cases() -> Vec<ApiCase> {
    use ApiCall as C;
    let init = || {
        vec![
            (C::setup(None), OK),
            (C::enter_init(), OK),
            (C::exit_init(), OK),
        ]
    };
    let case = |name, logging, calls: Vec<(ApiCall, Expect)>| ApiCase {
        name,
        logging,
        calls,
    };
    let then = |mut a: Vec<(ApiCall, Expect)>, b: Vec<(ApiCall, Expect)>| {
        a.extend(b);
        a
    };
    vec![
        case(
            "lifecycle-terminate-reset-again",
            true,
            then(
                init(),
                vec![
                    (C::step(), OK),
                    (C::step(), OK),
                    (C::get_real(VR_OUTPUT), OK),
                    (C::terminate(), OK),
                    (C::reset(), OK),
                    (C::setup(Some(1.0)), OK),
                    (C::enter_init(), OK),
                    (C::exit_init(), OK),
                    // from t = 0 again (the decoder's own time stays at the last step's end)
                    (C::step(), ERR),
                    (C::reset(), OK),
                    (C::setup(None), OK),
                    (C::enter_init(), OK),
                    (C::exit_init(), OK),
                    (C::step_at(0.0), OK),
                ],
            ),
        ),
        case(
            "step-before-initialization-then-reset",
            true,
            vec![
                (C::step(), ERR),
                // the error state takes nothing but reset (and free)
                (C::setup(None), ERR),
                (C::reset(), OK),
                (C::setup(None), OK),
                (C::enter_init(), OK),
                (C::exit_init(), OK),
                (C::step(), OK),
            ],
        ),
        case(
            "step-in-initialization-mode",
            true,
            vec![
                (C::setup(None), OK),
                (C::enter_init(), OK),
                (C::step(), ERR),
            ],
        ),
        case(
            "step-from-a-wrong-communication-point",
            true,
            then(
                init(),
                vec![(C::step(), OK), (C::step_at(0.0), ERR), (C::step(), ERR)],
            ),
        ),
        case(
            "step-of-zero-negative-from-nan",
            true,
            then(
                init(),
                vec![
                    (C::step_of(0.0), ERR),
                    (C::reset(), OK),
                    (C::setup(None), OK),
                    (C::enter_init(), OK),
                    (C::exit_init(), OK),
                    (C::step_of(-0.005), ERR),
                    (C::reset(), OK),
                    (C::setup(None), OK),
                    (C::enter_init(), OK),
                    (C::exit_init(), OK),
                    // (a NaN step size decodes as 10 s: f64::min): a NaN point
                    (C::step_at(f64::NAN), ERR),
                ],
            ),
        ),
        case(
            "step-past-the-stop-time",
            true,
            vec![
                (C::setup(Some(0.01)), OK),
                (C::enter_init(), OK),
                (C::exit_init(), OK),
                (C::step(), OK),
                (C::step(), OK),
                (C::step(), ERR),
            ],
        ),
        case(
            "longest-step-in-bounded-time",
            true,
            then(init(), vec![(C::step_of(10.0), OK), (C::step_of(10.0), OK)]),
        ),
        case(
            "unknown-and-huge-value-references",
            true,
            then(
                init(),
                vec![
                    (C::get_real(VR_PAST_TABLE), ERR),
                    (C::reset(), OK),
                    (C::setup(None), OK),
                    (C::enter_init(), OK),
                    (C::exit_init(), OK),
                    (C::get_real(VR_HUGE), ERR),
                ],
            ),
        ),
        case(
            "null-arrays",
            true,
            then(init(), vec![(C::get_real_null(VR_OUTPUT), ERR)]),
        ),
        case(
            "set-nan-and-out-of-range",
            true,
            then(
                init(),
                vec![
                    // a Real input of the plant: NaN and 1e300 not taken, fmi2Warning (a
                    // sensor fault, design §8; the controller as its variable there says);
                    // a Real output: fmi2Error
                    (
                        C::set_real(vr_plant_input().0, f64::NAN),
                        vr_plant_input().1,
                    ),
                    (C::set_real(vr_plant_input().0, 1e300), vr_plant_input().1),
                    (C::set_real(VR_OUTPUT, f64::NAN), ERR),
                ],
            ),
        ),
        case(
            "set-an-output",
            true,
            then(init(), vec![(C::set_real(VR_OUTPUT, 1.0), ERR)]),
        ),
        case(
            "state-get-step-set-round-trip-free",
            true,
            then(
                init(),
                vec![
                    (C::step(), OK),
                    (C::get_state(), OK),
                    (C::step(), OK),
                    (C::step(), OK),
                    (C::set_state(), OK),
                    (C::step(), OK),
                    (C::serialize_round_trip(), OK),
                    (C::set_state(), OK),
                    (C::step(), OK),
                    (C::free_state(), OK),
                    (C::step(), OK),
                ],
            ),
        ),
        case(
            "model-exchange-and-async-calls-refused",
            true,
            then(
                init(),
                vec![
                    (C::debug_logging(true), OK),
                    (C::cancel_step(), ERR),
                    (C::reset(), OK),
                    (C::set_time(), ERR),
                    (C::reset(), OK),
                    (C::get_status(), ERR),
                ],
            ),
        ),
    ]
}
