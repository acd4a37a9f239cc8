//! Sequences of FMI 2.0 C API calls, decoded from the fuzz input, on both FMUs through the
//! generic entry points that the exported `fmi2*` symbols call (`drillstring::fmi2::api`).
//!
//! Arguments are fuzzed too: value references (known, unknown, mistyped), nvr 0..3 with NULL
//! or real arrays, any f64 bit pattern (NaN, inf, huge) for values, times and step sizes.
//! Checked: no panic escapes (the guard would turn one into fmi2Fatal: asserted never to
//! happen), every call the state table forbids returns fmi2Error, and no output read is ever
//! non-finite. Step sizes are capped at 10 s: the work of a step is proportional to its size
//! (a step of 1e300 s without a stop time is a request the FMU would honour for ever).
#![no_main]

use drillstring::fmi2::api as a;
use drillstring::fmi2::fmi_sys::fmi2 as b;
use drillstring::fmi2::instance::Instance;
use drillstring::fmi2::model::{Fmi2Model, Kind};
use drillstring::fmi2::state_machine::{is_allowed, Func, State};
use drillstring::fmi2::xml;
use drillstring::fmus::{controller::ControllerFmu, plant::PlantFmu};
use libfuzzer_sys::fuzz_target;
use std::ffi::CString;
use std::ptr::{null, null_mut};

struct Input<'a>(&'a [u8]);
impl Input<'_> {
    fn u8(&mut self) -> Option<u8> {
        let (&x, rest) = self.0.split_first()?;
        self.0 = rest;
        Some(x)
    }
    fn f64(&mut self) -> Option<f64> {
        if self.0.len() < 8 {
            return None;
        }
        let (x, rest) = self.0.split_at(8);
        self.0 = rest;
        Some(f64::from_le_bytes(x.try_into().unwrap()))
    }
}

fn run<M: Fmi2Model>(data: &[u8]) {
    let mut inp = Input(data);
    let guid = CString::new(xml::guid::<M>()).unwrap();
    let cb = b::fmi2CallbackFunctions {
        logger: Some(b::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    let logging = inp.u8().unwrap_or(0) & 1;
    let c = unsafe {
        a::instantiate::<M>(c"fuzz".as_ptr(), b::fmi2Type_fmi2CoSimulation, guid.as_ptr(), null(), &cb, 0, logging as i32)
    };
    assert!(!c.is_null());
    let state = |c: b::fmi2Component| unsafe { (*(c as *const Instance<M>)).state };
    let nvars = M::variables().len() as u32;
    let mut snap: b::fmi2FMUstate = null_mut();
    let mut t = 0.0;
    for _ in 0..64 {
        let Some(op) = inp.u8() else { break };
        let before = state(c);
        let x = inp.f64().unwrap_or(0.0);
        let vr_byte = inp.u8().unwrap_or(0);
        // value references: mostly known, sometimes just past the table, sometimes huge
        let vr = match vr_byte >> 6 {
            0 | 1 => (vr_byte as u32) % nvars,
            2 => nvars + (vr_byte as u32 & 7),
            _ => u32::MAX - (vr_byte as u32 & 7),
        };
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
                0 => (Func::SetupExperiment, a::setup_experiment::<M>(c, 0, 0.0, x.min(0.0).max(-1.0) * 0.0, (op & 0x20 != 0) as i32, x.abs())),
                1 => (Func::EnterInitializationMode, a::simple::<M>(c, "fmi2EnterInitializationMode", |i| i.enter_initialization_mode())),
                2 => (Func::ExitInitializationMode, a::simple::<M>(c, "fmi2ExitInitializationMode", |i| i.exit_initialization_mode())),
                3 => (Func::Terminate, a::simple::<M>(c, "fmi2Terminate", |i| i.terminate())),
                4 => (Func::Reset, a::simple::<M>(c, "fmi2Reset", |i| i.reset())),
                5 => (Func::GetValues, a::get_real::<M>(c, pv, n, pr)),
                6 => (Func::GetValues, a::get_integer::<M>(c, pv, n, pi)),
                7 => (Func::GetValues, a::get_boolean::<M>(c, pv, n, pi)),
                8 => (Func::SetValues, a::set_real::<M>(c, pv, n, pr)),
                9 => (Func::SetValues, a::set_integer::<M>(c, pv, n, pi)),
                10 => (Func::SetValues, a::set_boolean::<M>(c, pv, n, pi)),
                11 => {
                    // the communication point: mostly the FMU's own time, else fuzzed
                    let tc = if op & 0x20 == 0 { t } else { x };
                    let h = if op & 0x40 == 0 { 0.005 } else { x.min(10.0) };
                    let s = a::do_step::<M>(c, tc, h, 1);
                    if s == a::OK {
                        t = tc + h;
                    }
                    (Func::DoStep, s)
                }
                12 => (Func::GetFMUstate, a::get_fmu_state::<M>(c, &mut snap)),
                13 => {
                    if snap.is_null() {
                        continue;
                    }
                    let s = a::set_fmu_state::<M>(c, snap);
                    if s == a::OK {
                        t = (*(c as *const Instance<M>)).time;
                    }
                    (Func::SetFMUstate, s)
                }
                14 => (Func::FreeFMUstate, a::free_fmu_state::<M>(c, &mut snap)),
                15 => {
                    if snap.is_null() {
                        continue;
                    }
                    let mut size = 0usize;
                    let s = a::serialized_size::<M>(c, snap, &mut size);
                    if s != a::OK {
                        (Func::SerializedFMUstateSize, s)
                    } else {
                        let mut buf = vec![0i8; size];
                        assert_eq!(a::serialize_state::<M>(c, snap, buf.as_mut_ptr(), size), a::OK);
                        (Func::DeSerializeFMUstate, a::deserialize_state::<M>(c, buf.as_ptr(), size, &mut snap))
                    }
                }
                16 => {
                    let mut v = a::OK;
                    (Func::GetStatus, a::get_status::<M>(c, b::fmi2StatusKind_fmi2DoStepStatus, &mut v))
                }
                17 => (Func::SetDebugLogging, a::set_debug_logging::<M>(c, (op & 0x20 != 0) as i32, 0, null())),
                18 => (Func::CancelStep, a::unsupported::<M>(c, "fmi2CancelStep")),
                _ => (Func::ModelExchange, a::unsupported::<M>(c, "fmi2SetTime")),
            }
        };
        assert_ne!(status, a::FATAL, "a panic inside the FMU (op {op})");
        if !is_allowed(func, before) {
            assert_eq!(status, a::ERROR, "{func:?} in state {before:?} was not refused");
            assert_eq!(state(c), State::Error);
        }
        if status == a::OK && op & 0x1f == 5 {
            for r in &reals[..n] {
                assert!(r.is_finite(), "non-finite output {r}");
            }
        }
        if status == a::OK && op & 0x1f == 8 {
            // an accepted Real value is within its declared range and finite
            for (&vr, &r) in vrs[..n].iter().zip(&reals) {
                if let Kind::Real { min, max, .. } = M::variables()[vr as usize].kind {
                    assert!(r.is_finite() && min.is_none_or(|m| r >= m) && max.is_none_or(|m| r <= m));
                }
            }
        }
        let _ = &mut ints;
        let _ = &mut reals;
    }
    unsafe {
        a::free_fmu_state::<M>(c, &mut snap);
        a::free_instance::<M>(c);
    }
}

fuzz_target!(|data: &[u8]| {
    run::<PlantFmu>(data);
    run::<ControllerFmu>(data);
});
