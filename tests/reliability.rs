//! Reliability battery: the packaged FMUs' shared libraries, loaded like an importer
//! loads them (extracted from target/fmu/<id>.fmu, symbols through `fmi-sys`'s dlopen
//! binding), called the ways a careless or hostile importer calls them:
//!
//! - every exported function with a NULL or foreign instance, NULL arrays, zero and huge `nvr`,
//!   unknown or mistyped value references;
//! - NaN / inf / out-of-range inputs, and the extremes of the declared ranges;
//! - zero, negative, non-finite and mistimed steps, steps after an error, recovery by reset;
//! - random call sequences checked call by call against the state table of
//!   `fmi2-cs/src/state_machine.rs` (the table is the oracle);
//! - corrupted serialized states;
//! - 100 instances stepped in parallel threads equal sequential runs bit for bit;
//! - the libraries link only libc/libm/libgcc_s/ld-linux; the GLIBC versions they need.
//!
//! Every message goes through the host's logger with the format "%s" (STYLE), which the
//! logger here checks.
#![allow(non_snake_case)]

mod common;
mod ffi;

use drillstring::fmi2::model::Causality;
use drillstring::fmi2::serialization::fnv1a;
use fmi_sys::fmi2 as b;
use std::ffi::{c_char, CStr};
use std::process::Command;
use std::ptr::{null, null_mut};
use std::sync::{Arc, Barrier};

use ffi::*;

#[test]
fn null_and_foreign_instances_are_refused_by_every_function() {
    for lib in both() {
        // a zeroed, aligned block is not one of our instances (magic check), nor is NULL
        let mut foreign = vec![0u64; 512];
        for c in [null_mut(), foreign.as_mut_ptr() as b::fmi2Component] {
            let r = call_all(&lib, c);
            assert_eq!(r.len(), 40); // + the 4 without an instance = 44
            for (f, s) in r {
                assert_eq!(s, ERROR, "{}: {f} with a bad instance gave {s}", lib.id);
            }
            unsafe { lib.api.fmi2FreeInstance(c) }; // must not crash
        }
        assert!(
            foreign.iter().all(|&x| x == 0),
            "foreign memory was written"
        );
        let v = unsafe { CStr::from_ptr(lib.api.fmi2GetVersion()) };
        let p = unsafe { CStr::from_ptr(lib.api.fmi2GetTypesPlatform()) };
        assert_eq!(
            (v.to_str().unwrap(), p.to_str().unwrap()),
            ("2.0", "default")
        );
    }
}

/// A plant instance handed to the controller's functions (and the reverse), and a byte copy of
/// a live instance: refused by every function, neither instance touched. The libraries find
/// an instance in their own set of live addresses, so the check reads no field of what they
/// are given: the copy has every byte of a real instance and is still refused.
#[test]
fn an_instance_of_the_other_fmu_or_a_copy_of_one_is_refused_by_every_function() {
    let [plant, ctrl] = both();
    for (mine, other) in [(&plant, &ctrl), (&ctrl, &plant)] {
        let i = Inst::stepping(mine);
        let out = mine.outputs(Ty::Real)[0].vr;
        let before = i.get_real(out);
        for (f, s) in call_all(other, i.c) {
            assert_eq!(s, ERROR, "{}'s {f} took a {} instance", other.id, mine.id);
        }
        unsafe { other.api.fmi2FreeInstance(i.c) }; // not freed: not the other's
                                                    // the first 64 bytes of the live instance (its heap block is larger), at another
                                                    // address: whatever a layout-based check would read there, it is not an instance
        let mut copy = vec![0u64; 8192];
        unsafe {
            std::ptr::copy_nonoverlapping(i.c as *const u8, copy.as_mut_ptr() as *mut u8, 64)
        };
        for (f, s) in call_all(mine, copy.as_mut_ptr() as b::fmi2Component) {
            assert_eq!(s, ERROR, "{}: {f} took a copy of an instance", mine.id);
        }
        // the instance is as it was, and steps on
        assert_eq!(i.get_real(out), before);
        assert_eq!(i.step(0.0, 0.005), OK, "{}", i.log.text());
    }
}

#[test]
fn instantiate_refuses_bad_arguments_with_a_reason() {
    for lib in both() {
        let log = Box::<Log>::default();
        let cb = callbacks(&log);
        let api = &lib.api;
        let inst = |name: *const c_char,
                    ty: b::fmi2Type,
                    guid: *const c_char,
                    f: *const b::fmi2CallbackFunctions| unsafe {
            api.fmi2Instantiate(name, ty, guid, null(), f, 0, 1)
        };
        let cs = b::fmi2Type_fmi2CoSimulation;
        let g = lib.guid.as_ptr();
        assert!(
            inst(c"a".as_ptr(), cs, g, null()).is_null(),
            "NULL callbacks"
        );
        let no_logger = b::fmi2CallbackFunctions {
            logger: None,
            ..*cb
        };
        assert!(
            inst(c"a".as_ptr(), cs, g, &no_logger).is_null(),
            "no logger"
        );
        for (name, ty, guid, why) in [
            (c"a".as_ptr(), cs, c"{not-the-guid}".as_ptr(), "wrong GUID"),
            (c"a".as_ptr(), cs, null(), "GUID"),
            (
                c"a".as_ptr(),
                b::fmi2Type_fmi2ModelExchange,
                g,
                "Co-Simulation only",
            ),
            (c"".as_ptr(), cs, g, "instanceName"),
            (null(), cs, g, "instanceName"),
        ] {
            assert!(inst(name, ty, guid, &*cb).is_null(), "{why}");
            assert!(log.text().contains(why), "{why}: {}", log.text());
        }
        // valid arguments after all the refusals still work
        let c = inst(c"ok".as_ptr(), cs, g, &*cb);
        assert!(!c.is_null());
        unsafe { api.fmi2FreeInstance(c) };
        assert!(log.bad_format.lock().unwrap().is_empty());
    }
}

#[test]
fn null_arrays_zero_and_huge_nvr() {
    for lib in both() {
        let a = &lib.api;
        let out = lib.outputs(Ty::Real)[0].vr;
        let mut v = [0.0f64; 1];
        let mut iv = [0i32; 1];
        let (vp, ivp) = (v.as_mut_ptr(), iv.as_mut_ptr());
        // nvr = 0: NULL arrays are fine, nothing happens
        let i = Inst::stepping(&lib);
        unsafe {
            assert_eq!(a.fmi2GetReal(i.c, null(), 0, null_mut()), OK);
            assert_eq!(a.fmi2SetReal(i.c, null(), 0, null()), OK);
            assert_eq!(a.fmi2GetInteger(i.c, null(), 0, null_mut()), OK);
            assert_eq!(a.fmi2SetBoolean(i.c, null(), 0, null()), OK);
            assert_eq!(a.fmi2GetString(i.c, null(), 0, null_mut()), OK);
            assert_eq!(a.fmi2SetDebugLogging(i.c, 1, 0, null()), OK);
        }
        drop(i);
        type Call<'x> = Box<dyn Fn(b::fmi2Component) -> b::fmi2Status + 'x>;
        let cases: Vec<(&str, Call)> = unsafe {
            vec![
                ("vr NULL", Box::new(|c| a.fmi2GetReal(c, null(), 1, vp))),
                (
                    "value NULL",
                    Box::new(|c| a.fmi2GetReal(c, &out, 1, null_mut())),
                ),
                (
                    "set value NULL",
                    Box::new(|c| a.fmi2SetReal(c, &out, 1, null())),
                ),
                (
                    "int vr NULL",
                    Box::new(|c| a.fmi2GetInteger(c, null(), 1, ivp)),
                ),
                (
                    "bool value NULL",
                    Box::new(|c| a.fmi2SetBoolean(c, &out, 1, null())),
                ),
                (
                    "huge nvr",
                    Box::new(|c| a.fmi2GetReal(c, &out, usize::MAX, vp)),
                ),
                (
                    "huge nvr set",
                    Box::new(|c| a.fmi2SetReal(c, &out, 1 << 62, vp)),
                ),
                (
                    "huge nvr int",
                    Box::new(|c| a.fmi2GetInteger(c, &out, usize::MAX / 2, ivp)),
                ),
                (
                    "categories NULL",
                    Box::new(|c| a.fmi2SetDebugLogging(c, 1, 3, null())),
                ),
                (
                    "FMUstate NULL",
                    Box::new(|c| a.fmi2GetFMUstate(c, null_mut())),
                ),
                (
                    "size NULL",
                    Box::new(|c| {
                        let mut s: b::fmi2FMUstate = null_mut();
                        assert_eq!(a.fmi2GetFMUstate(c, &mut s), OK);
                        let r = a.fmi2SerializedFMUstateSize(c, s, null_mut());
                        a.fmi2FreeFMUstate(c, &mut s);
                        r
                    }),
                ),
                (
                    "serialize into NULL",
                    Box::new(|c| {
                        let mut s: b::fmi2FMUstate = null_mut();
                        assert_eq!(a.fmi2GetFMUstate(c, &mut s), OK);
                        let r = a.fmi2SerializeFMUstate(c, s, null_mut(), 1 << 20);
                        a.fmi2FreeFMUstate(c, &mut s);
                        r
                    }),
                ),
                (
                    "deserialize NULL",
                    Box::new(|c| {
                        let mut s: b::fmi2FMUstate = null_mut();
                        a.fmi2DeSerializeFMUstate(c, null(), 64, &mut s)
                    }),
                ),
                (
                    "deserialize empty",
                    Box::new(|c| {
                        let mut s: b::fmi2FMUstate = null_mut();
                        let x = [0i8; 1];
                        a.fmi2DeSerializeFMUstate(c, x.as_ptr(), 0, &mut s)
                    }),
                ),
                (
                    "status NULL",
                    Box::new(|c| {
                        a.fmi2GetStatus(c, b::fmi2StatusKind_fmi2DoStepStatus, null_mut())
                    }),
                ),
                (
                    "real status NULL",
                    Box::new(|c| {
                        a.fmi2GetRealStatus(c, b::fmi2StatusKind_fmi2LastSuccessfulTime, null_mut())
                    }),
                ),
            ]
        };
        for (what, call) in cases {
            let i = Inst::stepping(&lib);
            assert_eq!(call(i.c), ERROR, "{}: {what}", lib.id);
            assert!(
                !i.last_error().is_empty(),
                "{}: {what} was not logged",
                lib.id
            );
            // the error state refuses a step, reset recovers
            assert_eq!(i.step(0.0, 0.01), ERROR);
            assert_eq!(i.reset(), OK);
            assert_eq!(i.setup(None), OK);
            assert_eq!(i.enter(), OK);
            assert_eq!(i.exit(), OK);
            assert_eq!(i.step(0.0, 0.01), OK, "{}: after {what}", lib.id);
        }
    }
}

/// A buffer too small for the serialized state, and FMU-state handles the instance does not
/// hold: `fmi2Discard`, logged (logging on), nothing written or restored, the instance steps
/// on. The derivative calls a master may make are ignored the same way.
#[test]
fn fmu_state_refusals_and_derivative_calls_are_discarded_and_the_instance_goes_on() {
    const DISCARD: b::fmi2Status = b::fmi2Status_fmi2Discard;
    for lib in both() {
        let a = &lib.api;
        let i = Inst::stepping(&lib);
        assert_eq!(i.step(0.0, 0.005), OK);
        let out = lib.outputs(Ty::Real)[0].vr;
        let before = i.get_real(out);
        let mut s: b::fmi2FMUstate = null_mut();
        let mut buf = [0i8; 8];
        let forged = [0u64; 64];
        let (vr, o, mut x) = (lib.inputs(Ty::Real)[0].vr, 1i32, 0.0f64);
        unsafe {
            assert_eq!(a.fmi2GetFMUstate(i.c, &mut s), OK);
            assert_eq!(
                a.fmi2SerializeFMUstate(i.c, s, buf.as_mut_ptr(), 8),
                DISCARD
            );
            assert_eq!(buf, [0; 8]);
            assert_eq!(a.fmi2SetFMUstate(i.c, null_mut()), DISCARD);
            assert_eq!(
                a.fmi2SetFMUstate(i.c, forged.as_ptr() as b::fmi2FMUstate),
                DISCARD
            );
            assert_eq!(
                a.fmi2SetRealInputDerivatives(i.c, &vr, 1, &o, &1.0),
                DISCARD
            );
            assert_eq!(
                a.fmi2GetRealOutputDerivatives(i.c, &out, 1, &o, &mut x),
                DISCARD
            );
            assert_eq!(a.fmi2FreeFMUstate(i.c, &mut s), OK);
        }
        let text = i.log.text();
        for why in [
            "buffer of 8 bytes",
            "not a state of this instance",
            "ignoring function call",
        ] {
            assert!(text.contains(why), "{}: {why}: {text}", lib.id);
        }
        assert_eq!(i.get_real(out), before);
        assert_eq!(i.step(0.005, 0.005), OK, "{}: {}", lib.id, i.log.text());
    }
}

/// An FMU state right after fmi2Instantiate: taken, serialized, restored, and the instance is
/// set up and initialized after it (FMI 2.0.4 section 4.2.4).
#[test]
fn fmu_states_right_after_instantiation() {
    for lib in both() {
        let a = &lib.api;
        let i = Inst::new(&lib, "fresh");
        let mut s: b::fmi2FMUstate = null_mut();
        let mut size = 0;
        unsafe {
            assert_eq!(a.fmi2GetFMUstate(i.c, &mut s), OK, "{}", i.log.text());
            assert_eq!(a.fmi2SerializedFMUstateSize(i.c, s, &mut size), OK);
            let mut buf = vec![0i8; size];
            assert_eq!(a.fmi2SerializeFMUstate(i.c, s, buf.as_mut_ptr(), size), OK);
            assert_eq!(
                a.fmi2DeSerializeFMUstate(i.c, buf.as_ptr(), size, &mut s),
                OK
            );
            assert_eq!(a.fmi2SetFMUstate(i.c, s), OK);
        }
        assert_eq!(i.setup(None), OK, "{}", i.log.text());
        assert_eq!(i.enter(), OK);
        assert_eq!(i.exit(), OK);
        assert_eq!(i.step(0.0, 0.005), OK);
        // and back to instantiated from there
        assert_eq!(unsafe { a.fmi2SetFMUstate(i.c, s) }, OK);
        assert_eq!(i.setup(None), OK);
        unsafe { a.fmi2FreeFMUstate(i.c, &mut s) };
    }
}

/// With loggingOn = false the errors are still logged with their reason (debug logging,
/// logCalls and logEvents, stays off).
#[test]
fn errors_are_logged_with_their_reason_when_logging_is_off() {
    for lib in both() {
        let log = Box::<Log>::default();
        let cb = callbacks(&log);
        let c = unsafe {
            lib.api.fmi2Instantiate(
                c"quiet".as_ptr(),
                b::fmi2Type_fmi2CoSimulation,
                lib.guid.as_ptr(),
                null(),
                &*cb,
                0,
                0,
            )
        };
        assert!(!c.is_null());
        assert_eq!(unsafe { lib.api.fmi2DoStep(c, 0.0, 0.005, 1) }, ERROR);
        unsafe { lib.api.fmi2FreeInstance(c) };
        let m = log.msgs.lock().unwrap().clone();
        assert_eq!(
            m,
            [(
                ERROR,
                "logStatusError".to_string(),
                "fmi2DoStep: illegal call sequence in state instantiated".to_string()
            )],
            "{}",
            lib.id
        );
        let bad = unsafe {
            lib.api.fmi2Instantiate(
                c"quiet".as_ptr(),
                b::fmi2Type_fmi2CoSimulation,
                c"{0}".as_ptr(),
                null(),
                &*cb,
                0,
                0,
            )
        };
        assert!(bad.is_null());
        assert!(log.text().contains("wrong GUID"), "{}", log.text());
    }
}

/// The shared libraries export the FMI functions and nothing else (no importer's
/// `callback_log`, no Rust internals).
#[test]
fn shared_libraries_export_only_fmi2_functions() {
    for lib in both() {
        let nm = Command::new("nm")
            .args(["-D", "--defined-only"])
            .arg(&lib.so)
            .output()
            .expect("nm");
        assert!(nm.status.success(), "nm -D {}", lib.so.display());
        let text = String::from_utf8_lossy(&nm.stdout);
        let names: Vec<&str> = text
            .lines()
            .filter_map(|l| l.split_whitespace().nth(2))
            .collect();
        assert_eq!(names.len(), 44, "{}: {names:?}", lib.id);
        let other: Vec<_> = names.iter().filter(|n| !n.starts_with("fmi2")).collect();
        assert!(other.is_empty(), "{} exports {other:?}", lib.id);
    }
}

#[test]
fn unknown_and_mistyped_value_references_change_nothing() {
    for lib in both() {
        let n = lib.vars.len() as u32;
        let input = lib.inputs(Ty::Real)[0].clone();
        let int_var = lib.vars.iter().find(|v| v.ty == Ty::Integer).unwrap().vr;
        let real_out = lib.outputs(Ty::Real)[0].vr;
        for bad in [n, n + 1, 1 << 20, u32::MAX, int_var] {
            let i = Inst::stepping(&lib);
            let before = i.real(input.name);
            let target = input.min.unwrap_or(-1.0).max(before - 1.0);
            // the valid first entry must not be applied when a later one is refused
            let vrs = [input.vr, bad];
            let vals = [target, 1.0];
            let s = unsafe { lib.api.fmi2SetReal(i.c, vrs.as_ptr(), 2, vals.as_ptr()) };
            assert_eq!(s, ERROR, "{}: set vr {bad}", lib.id);
            assert!(
                i.last_error().contains(&bad.to_string()),
                "{}",
                i.last_error()
            );
            assert_eq!(i.real(input.name), before, "a refused set changed a value");
            let mut out = [0.0; 2];
            let vrs = [real_out, bad];
            let s = unsafe { lib.api.fmi2GetReal(i.c, vrs.as_ptr(), 2, out.as_mut_ptr()) };
            assert_eq!(s, ERROR);
            let mut iv = [0i32; 1];
            for s in unsafe {
                [
                    lib.api.fmi2GetBoolean(i.c, &real_out, 1, iv.as_mut_ptr()),
                    lib.api.fmi2GetInteger(i.c, &real_out, 1, iv.as_mut_ptr()),
                    lib.api.fmi2GetString(i.c, &0, 1, [null()].as_mut_ptr()),
                ]
            } {
                assert_eq!(s, ERROR);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// inputs and steps

/// A NaN, infinite or out-of-range input value is a fault of the signal: not taken (the input
/// keeps its value), `fmi2Warning` with a line naming the input, and the slave steps on, its
/// outputs finite. A parameter's bad value is still refused with `fmi2Error`.
#[test]
fn non_finite_and_out_of_range_inputs_are_survived_and_reported() {
    const WARNING: b::fmi2Status = b::fmi2Status_fmi2Warning;
    for lib in both() {
        for v in lib.inputs(Ty::Real) {
            let i = Inst::stepping(&lib);
            let before = i.real(v.name);
            let mut bad = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
            bad.extend(v.max.map(|m| m.abs().max(1.0) * 10.0));
            bad.extend(v.min.map(|m| -m.abs().max(1.0) * 10.0));
            bad.push(f64::MAX);
            let mut t = 0.0;
            for x in bad.into_iter().filter(|x| {
                !x.is_finite() || v.min.is_some_and(|m| *x < m) || v.max.is_some_and(|m| *x > m)
            }) {
                let n = i.log.msgs.lock().unwrap().len();
                assert_eq!(i.set_real(v.vr, x), WARNING, "{}.{} = {x}", lib.id, v.name);
                let m = i.log.msgs.lock().unwrap()[n..].to_vec();
                assert!(
                    m.iter().any(|(s, c, t)| *s == WARNING
                        && c == "logStatusWarning"
                        && t.contains(&format!("'{}'", v.name))
                        && t.contains("input not taken")),
                    "{}.{} = {x}: {m:?}",
                    lib.id,
                    v.name
                );
                assert_eq!(
                    i.real(v.name),
                    before,
                    "{}.{} = {x} was taken",
                    lib.id,
                    v.name
                );
                assert_eq!(i.step(t, 0.005), OK, "{}: {}", lib.id, i.log.text());
                t += 0.005;
                if lib.id == "DrillStringController" {
                    // the controller was told (Fmi2Model::input_rejected) and says so after
                    // the step (logEvents)
                    let m = i.log.msgs.lock().unwrap()[n..].to_vec();
                    let told = format!(
                        "1 input sample(s) rejected before this step, the last {}",
                        v.name
                    );
                    assert!(
                        m.iter()
                            .any(|(_, c, t)| c == "logEvents" && t.starts_with(&told)),
                        "{m:?}"
                    );
                }
                for o in lib.outputs(Ty::Real) {
                    assert!(i.real(o.name).is_finite(), "{}.{}", lib.id, o.name);
                }
            }
        }
        // a parameter: refused, the instance in the error state
        let p = lib
            .vars
            .iter()
            .find(|v| v.causality == Causality::Parameter && v.ty == Ty::Real)
            .unwrap();
        let i = Inst::new(&lib, "param");
        assert_eq!(i.set_real(p.vr, f64::NAN), ERROR);
        assert!(i
            .last_error()
            .contains(&format!("'{}' is not finite", p.name)));
    }
}

#[test]
fn extreme_inputs_within_the_declared_ranges_keep_every_output_finite() {
    for lib in both() {
        for pick in [0usize, 1] {
            let i = Inst::stepping(&lib);
            for v in lib.inputs(Ty::Real) {
                let x = [v.min, v.max][pick].unwrap_or([-1e6, 1e6][pick]);
                assert_eq!(i.set_real(v.vr, x), OK, "{}.{} = {x}", lib.id, v.name);
            }
            let mut t = 0.0;
            for k in 0..200 {
                let h = if k % 2 == 0 { 0.005 } else { 0.0137 };
                assert_eq!(i.step(t, h), OK, "{}: {}", lib.id, i.log.text());
                t += h;
            }
            for v in lib.outputs(Ty::Real) {
                let x = i.real(v.name);
                assert!(
                    x.is_finite(),
                    "{}.{} = {x} after extreme inputs",
                    lib.id,
                    v.name
                );
            }
        }
    }
}

#[test]
fn bad_steps_are_refused_and_the_instance_recovers_by_reset() {
    for lib in both() {
        for (t, h) in [
            (0.0, 0.0),
            (0.0, -0.005),
            (0.0, -0.0),
            (0.0, f64::NAN),
            (0.0, f64::INFINITY),
            (0.0, f64::NEG_INFINITY),
            (0.0, f64::MIN_POSITIVE / 2.0), // subnormal h > 0 is a legal (tiny) step
            (0.1, 0.005),
            (-0.005, 0.005),
            (f64::NAN, 0.005),
            (f64::INFINITY, 0.005),
        ] {
            let i = Inst::stepping(&lib);
            let s = i.step(t, h);
            if t == 0.0 && h > 0.0 && h.is_finite() {
                assert_eq!(s, OK, "{}: doStep({t}, {h})", lib.id);
                continue;
            }
            assert_eq!(s, ERROR, "{}: doStep({t}, {h})", lib.id);
            assert!(i.last_error().contains("fmi2DoStep"), "{}", i.last_error());
            // steps after an error: refused, every one of them, whatever the arguments
            for _ in 0..3 {
                assert_eq!(i.step(0.0, 0.005), ERROR);
            }
            assert!(i.last_error().contains("illegal call sequence"));
            // outputs stay readable in the error state
            assert!(i.real(lib.outputs(Ty::Real)[0].name).is_finite());
            assert_eq!(i.reset(), OK);
            i.real_after_init(lib.outputs(Ty::Real)[0].name);
            assert_eq!(i.step(0.0, 0.005), OK);
        }
        // a step past the stop time, and a huge one, are refused before any work is done
        let i = Inst::new(&lib, "stop");
        assert_eq!(i.setup(Some(1.0)), OK);
        assert_eq!(i.enter(), OK);
        assert_eq!(i.exit(), OK);
        assert_eq!(i.step(0.0, 1e300), ERROR);
        assert!(i.last_error().contains("stop time"));
        // far from t = 0 a step below the spacing of doubles is refused (the time would not
        // move, or not by h), one the time can carry is taken
        for (start, ok) in [(1e17, false), (1e14, false), (1.7e9, true)] {
            let i = Inst::new(&lib, "far");
            assert_eq!(i.setup_at(start, None), OK);
            assert_eq!(i.enter(), OK);
            assert_eq!(i.exit(), OK, "{}", i.log.text());
            let s = i.step(start, 0.005);
            if ok {
                assert_eq!(s, OK, "{}: start {start}: {}", lib.id, i.log.text());
            } else {
                // a step the FMU cannot take: discarded, a longer one would do
                assert_eq!(s, b::fmi2Status_fmi2Discard, "{}: start {start}", lib.id);
                assert!(
                    i.log.text().contains("resolution of the time"),
                    "{}",
                    i.log.text()
                );
            }
        }
        // a step above the FMU's maximum: discarded before any work; the master restores the
        // state it took and steps shorter
        let i = Inst::stepping(&lib);
        let mut s: b::fmi2FMUstate = null_mut();
        assert_eq!(unsafe { lib.api.fmi2GetFMUstate(i.c, &mut s) }, OK);
        assert_eq!(i.step(0.0, 1e300), b::fmi2Status_fmi2Discard);
        assert!(i.log.text().contains("exceeds this FMU's maximum"));
        let mut last = f64::NAN;
        let k = b::fmi2StatusKind_fmi2LastSuccessfulTime;
        assert_eq!(unsafe { lib.api.fmi2GetRealStatus(i.c, k, &mut last) }, OK);
        assert_eq!(last, 0.0);
        assert_eq!(unsafe { lib.api.fmi2SetFMUstate(i.c, s) }, OK);
        assert_eq!(i.step(0.0, 0.005), OK);
        unsafe { lib.api.fmi2FreeFMUstate(i.c, &mut s) };
    }
}

/// A negative start time: the controller samples at `k T` for negative `k` too, so the run
/// from -0.05 s to 0 equals the run from 0 to 0.05 s sample for sample (time-invariant law,
/// same inputs); before, the sample clock started at 0 and the outputs stayed at rest.
#[test]
fn controller_samples_before_t_zero() {
    let lib = load("DrillStringController");
    let run = |start: f64| {
        let i = Inst::new(&lib, "neg");
        assert_eq!(i.setup_at(start, None), OK);
        assert_eq!(i.enter(), OK);
        i.set("omega_R_op", 2.0);
        assert_eq!(i.exit(), OK, "{}", i.log.text());
        let mut out = vec![];
        for k in 0..10 {
            assert_eq!(
                i.step(start + k as f64 * 0.005, 0.005),
                OK,
                "{}",
                i.log.text()
            );
            out.push(i.real("m_1R"));
        }
        out
    };
    let (neg, pos) = (run(-0.05), run(0.0));
    assert!(pos.iter().all(|m| m.abs() > 1.0), "{pos:?}");
    assert_eq!(neg, pos);
}

#[test]
fn random_call_sequences_follow_the_state_table() {
    for lib in both() {
        let mut seen = [[0u32; 2]; OPS.len()];
        for seed in 0..300 {
            run_sequence(&lib, seed, 100, &mut seen);
        }
        // the sequences reach every state: each life-cycle call was made both where the table
        // allows it and where it does not (the unsupported ones are never allowed)
        for (op, [refused, allowed]) in OPS.iter().zip(seen) {
            let always = matches!(
                op,
                Op::SetDebugLogging
                    | Op::Reset
                    | Op::GetFMUstate
                    | Op::SetFMUstate
                    | Op::FreeFMUstate
                    | Op::SerializeRoundTrip
            );
            let never = matches!(op, Op::Unsupported | Op::ModelExchange);
            assert!(
                never || allowed > 20,
                "{}: {op:?} allowed only {allowed} times",
                lib.id
            );
            assert!(
                always || refused > 20,
                "{}: {op:?} refused only {refused} times",
                lib.id
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// serialized states

#[test]
fn corrupted_serialized_states_are_refused() {
    for lib in both() {
        let i = Inst::stepping(&lib);
        let a = &lib.api;
        let mut t = 0.0;
        for _ in 0..50 {
            assert_eq!(i.step(t, 0.01), OK);
            t += 0.01;
        }
        let mut st: b::fmi2FMUstate = null_mut();
        let mut size = 0;
        let good = unsafe {
            assert_eq!(a.fmi2GetFMUstate(i.c, &mut st), OK);
            assert_eq!(a.fmi2SerializedFMUstateSize(i.c, st, &mut size), OK);
            let mut buf = vec![0i8; size];
            assert_eq!(a.fmi2SerializeFMUstate(i.c, st, buf.as_mut_ptr(), size), OK);
            a.fmi2FreeFMUstate(i.c, &mut st);
            buf
        };
        let deser = |bytes: &[i8]| {
            let j = Inst::stepping(&lib);
            let mut s: b::fmi2FMUstate = null_mut();
            let r = unsafe { a.fmi2DeSerializeFMUstate(j.c, bytes.as_ptr(), bytes.len(), &mut s) };
            if r == OK {
                unsafe { a.fmi2FreeFMUstate(j.c, &mut s) };
            } else {
                assert!(s.is_null());
            }
            r
        };
        assert_eq!(deser(&good), OK);
        let mut rng = Rng(7);
        for n in (0..good.len()).step_by(7).chain([good.len() - 1]) {
            assert_eq!(deser(&good[..n]), ERROR, "{}: truncated to {n}", lib.id);
        }
        for _ in 0..300 {
            let mut bad = good.clone();
            let k = rng.below(bad.len());
            bad[k] ^= 1 << rng.below(8);
            assert_eq!(deser(&bad), ERROR, "{}: bit flip at {k}", lib.id);
        }
        // the other FMU's state is refused
        let other = if lib.id == "DrillStringPlant" {
            load("DrillStringController")
        } else {
            load("DrillStringPlant")
        };
        let j = Inst::stepping(&other);
        let mut s: b::fmi2FMUstate = null_mut();
        let r = unsafe {
            other
                .api
                .fmi2DeSerializeFMUstate(j.c, good.as_ptr(), good.len(), &mut s)
        };
        assert_eq!(r, ERROR);
    }
}

/// Regression (found by `cargo fuzz run deserialize_state`, a 10 s timeout): a serialized
/// state with a valid checksum but a parameter outside its declared range (e.g. the
/// controller's sample time T or the plant's h_max near zero) was accepted, and the next step
/// then ran for ever. Deserialization now checks the declared ranges as fmi2SetReal does.
#[test]
fn serialized_parameters_outside_their_range_are_refused() {
    for lib in both() {
        let i = Inst::stepping(&lib);
        let a = &lib.api;
        let mut st: b::fmi2FMUstate = null_mut();
        let mut size = 0;
        let mut buf = unsafe {
            assert_eq!(a.fmi2GetFMUstate(i.c, &mut st), OK);
            assert_eq!(a.fmi2SerializedFMUstateSize(i.c, st, &mut size), OK);
            let mut buf = vec![0i8; size];
            assert_eq!(a.fmi2SerializeFMUstate(i.c, st, buf.as_mut_ptr(), size), OK);
            a.fmi2FreeFMUstate(i.c, &mut st);
            buf.into_iter().map(|x| x as u8).collect::<Vec<u8>>()
        };
        // layout of fmi2-cs/src/serialization.rs: header, then the settable variables in order
        let guid_len = lib.guid.as_bytes().len();
        let mut off = 8 + 8 + 8 + 8 + guid_len + 8 + 8 + 8 + 1 + 8 + 1 + 8;
        let mut tested = 0;
        for v in lib.vars.iter().filter(|v| v.settable) {
            let width = if v.ty == Ty::Boolean { 1 } else { 8 };
            if v.ty == Ty::Real && v.min.is_some_and(|m| m > 0.0) {
                let mut bad = buf.clone();
                let x = v.min.unwrap() * 1e-200;
                bad[off..off + 8].copy_from_slice(&x.to_le_bytes());
                let body = bad.len() - 8;
                let sum = fnv1a(&bad[..body]);
                bad[body..].copy_from_slice(&sum.to_le_bytes());
                let mut s: b::fmi2FMUstate = null_mut();
                let r = unsafe {
                    a.fmi2DeSerializeFMUstate(i.c, bad.as_ptr() as *const i8, bad.len(), &mut s)
                };
                assert_eq!(r, ERROR, "{}: {} = {x} accepted", lib.id, v.name);
                assert!(i.last_error().contains(v.name), "{}", i.last_error());
                assert_eq!(i.reset(), OK);
                i.real_after_init(lib.outputs(Ty::Real)[0].name);
                tested += 1;
            }
            off += width;
        }
        assert!(tested >= 3, "{}: only {tested} ranged parameters", lib.id);
        // the untouched bytes still deserialize (the offsets above are right)
        let mut s: b::fmi2FMUstate = null_mut();
        let r =
            unsafe { a.fmi2DeSerializeFMUstate(i.c, buf.as_ptr() as *const i8, buf.len(), &mut s) };
        assert_eq!(r, OK, "{}", i.last_error());
        unsafe { a.fmi2FreeFMUstate(i.c, &mut s) };
        buf.clear();
    }
}

// ---------------------------------------------------------------------------------------------
// many instances in parallel

#[test]
fn hundred_instances_in_parallel_threads_equal_sequential_runs() {
    let plant = Arc::new(load("DrillStringPlant"));
    let ctrl = Arc::new(load("DrillStringController"));
    const LOOPS: usize = 50; // 50 plants + 50 controllers
    const N: usize = 300;
    let sequential: Vec<Vec<u64>> = (0..LOOPS)
        .map(|k| closed_loop(&plant, &ctrl, k, N, None))
        .collect();
    let barrier = Arc::new(Barrier::new(LOOPS));
    let handles: Vec<_> = (0..LOOPS)
        .map(|k| {
            let (p, c, bar) = (plant.clone(), ctrl.clone(), barrier.clone());
            std::thread::spawn(move || closed_loop(&p, &c, k, N, Some(&bar)))
        })
        .collect();
    let parallel: Vec<Vec<u64>> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    for k in 0..LOOPS {
        assert_eq!(parallel[k], sequential[k], "loop {k} differs in parallel");
    }
    // the loops are different operating points: no instance saw another's data
    assert_ne!(sequential[0], sequential[1]);
}

// SAFETY: the binding is a table of function pointers into a loaded library
unsafe impl Sync for Lib {}
unsafe impl Send for Lib {}

// ---------------------------------------------------------------------------------------------
// what the binaries need from the system

/// Libraries any Linux with glibc has; the FMUs may need nothing else.
const SYSTEM: [&str; 5] = [
    "linux-vdso.so.1",
    "libc.so.6",
    "libm.so.6",
    "libgcc_s.so.1",
    "ld-linux-x86-64.so.2",
];

#[test]
fn shared_libraries_need_only_libc_libm_libgcc_and_report_their_glibc() {
    for lib in both() {
        let ldd = Command::new("ldd").arg(&lib.so).output().expect("ldd");
        assert!(ldd.status.success(), "ldd {}", lib.so.display());
        let text = String::from_utf8_lossy(&ldd.stdout);
        let mut deps = Vec::new();
        for line in text.lines() {
            let name = line.split_whitespace().next().unwrap_or("");
            let base = name.rsplit('/').next().unwrap_or(name);
            if !base.is_empty() {
                deps.push(base.to_string());
            }
        }
        for d in &deps {
            assert!(
                SYSTEM.contains(&d.as_str()),
                "{}: links {d}\n{text}",
                lib.id
            );
        }
        assert!(deps.iter().any(|d| d == "libc.so.6"));
        let od = Command::new("objdump")
            .arg("-T")
            .arg(&lib.so)
            .output()
            .expect("objdump");
        let syms = String::from_utf8_lossy(&od.stdout);
        let mut versions: Vec<(u32, u32)> = syms
            .split(|c: char| c.is_whitespace() || c == '(' || c == ')')
            .filter_map(|w| w.strip_prefix("GLIBC_"))
            .filter_map(|v| {
                let mut it = v.split('.').map(|x| x.parse::<u32>().ok());
                Some((it.next()??, it.next().flatten().unwrap_or(0)))
            })
            .collect();
        versions.sort();
        versions.dedup();
        let max = *versions.last().expect("some GLIBC symbol versions");
        println!(
            "{}: links {:?}; highest GLIBC symbol version GLIBC_{}.{}",
            lib.id, deps, max.0, max.1
        );
        // built on this machine (Debian 12, glibc 2.36); anything up to the build host works
        assert!(
            max <= (2, 36),
            "{}: needs GLIBC_{}.{}",
            lib.id,
            max.0,
            max.1
        );
        let exports = syms.lines().filter(|l| l.contains(" fmi2")).count();
        assert!(exports >= 44, "{}: {exports} fmi2 exports", lib.id);
    }
}

#[test]
fn messages_with_percent_signs_reach_the_logger_intact() {
    for lib in both() {
        let i = Inst::new(&lib, "x%s%n%d%%");
        assert_eq!(i.step(0.0, 0.01), ERROR); // illegal in state instantiated
        let text = i.log.text();
        assert!(text.contains("illegal call sequence"), "{text}");
        assert!(i.log.bad_format.lock().unwrap().is_empty());
    }
}

#[test]
fn every_output_at_rest_holds_after_initialization_what_the_first_step_gives() {
    // at rest (no speed, no torque, no reference) every output and calculated parameter
    // must read after initialization what it reads after the first step; the controller's
    // command and estimate excepted, which are the start torque 0 until the first sample
    // has run (that sample may start the J_1 identification's ramp)
    for lib in both() {
        let i = Inst::stepping(&lib);
        let initial = i.results();
        assert_eq!(i.step(0.0, 0.005), OK);
        let stepped = i.results();
        assert!(initial.len() >= 10, "{}: {} outputs", lib.id, initial.len());
        for ((name, a), (_, b)) in initial.iter().zip(&stepped) {
            if lib.id == "DrillStringController" && ["m_1R", "m_hat"].contains(name) {
                assert_eq!(*a, 0.0, "{name} after initialization");
                continue;
            }
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "{}: {name} = {a} after initialization, {b} after the first step",
                lib.id
            );
        }
    }
}

#[test]
fn controller_outputs_after_initialization_are_its_start_values() {
    let [_, lib] = both();
    // drilling reference and limits set in initialization mode (after a first read)
    // (identification off: the reference is the operator's, not the identification's)
    let i = Inst::initialized_with(
        &lib,
        &[
            ("omega_R_op", 6.0),
            ("M_max_op", 30e3),
            ("identify_J_1", 0.0),
        ],
    );
    let initial = i.results();
    // the limit in use keeps the reserve M_res = 5 kN.m (the default), the reference is the
    // operator's, the command and the estimate are the start torque 0
    assert_eq!(named(&initial, "M_max"), 25e3);
    assert_eq!(named(&initial, "omega_R"), 6.0);
    assert_eq!(named(&initial, "m_1R"), 0.0);
    assert_eq!(named(&initial, "m_hat"), 0.0);
    for n in [
        "J_2",
        "c",
        "J_2_hat",
        "c_hat",
        "K_R",
        "T_I",
        "Omega_01_hat",
        "K_1e",
    ] {
        assert!(named(&initial, n) > 0.0, "{n} = {}", named(&initial, n));
    }
    assert_eq!(named(&initial, "J_2"), named(&initial, "J_2_hat"));
    // the same reference, limit, tuning and states after the first sample; only the command
    // and the estimate move (the speed error drives them)
    assert_eq!(i.step(0.0, 0.005), OK);
    let stepped = i.results();
    for ((name, a), (_, b)) in initial.iter().zip(&stepped) {
        if !["m_1R", "m_hat"].contains(name) {
            assert_eq!(
                a, b,
                "{name}: {a} after initialization, {b} after the first step"
            );
        }
    }
    assert!(named(&stepped, "m_1R") > 0.0);

    // without back-spin prevention the limit is the operator's
    let i = Inst::initialized_with(&lib, &[("backspin_prevention", 0.0), ("M_max_op", 30e3)]);
    assert_eq!(named(&i.results(), "M_max"), 30e3);
    // with the measured torque in use, the start torque is the measured one
    let i = Inst::initialized_with(
        &lib,
        &[
            ("use_measured_torque", 1.0),
            ("m_1", 1234.5),
            ("identify_J_1", 0.0),
        ],
    );
    let r = i.results();
    assert_eq!((named(&r, "m_1R"), named(&r, "m_hat")), (1234.5, 1234.5));
    // (bumpless: at zero speed error the first sample commands the same torque)
    i.set("m_1", 1234.5);
    assert_eq!(i.step(0.0, 0.005), OK);
    let m_1R = named(&i.results(), "m_1R");
    assert!((m_1R - 1234.5).abs() < 1e-9, "{m_1R}");
}

#[test]
fn plant_outputs_after_initialization_are_those_of_its_initial_state() {
    use drillstring::plant::friction::{friction_levels, slip_magnitude};
    let [lib, _] = both();
    let d = drillstring::plant::PlantParams::default();
    // at rest with weight on bit (set after a first read in initialization mode): the bit
    // is held by static friction, as after the first step
    let i = Inst::initialized_with(&lib, &[("WoB", 15.0)]);
    let initial = i.results();
    assert_eq!(named(&initial, "bit_stuck"), 1.0);
    assert_eq!(named(&initial, "m_f2"), 0.0);
    assert_eq!(i.step(0.0, 0.005), OK);
    assert_eq!(named(&i.results(), "bit_stuck"), 1.0);
    // turning at omega_init: slipping, with the slip friction of that speed
    let i = Inst::initialized_with(&lib, &[("omega_init", 2.0), ("WoB", 10.0)]);
    let r = i.results();
    let (M_S, M_C) = friction_levels(10.0, d.mu_s, d.mu_c, d.r_bit);
    assert_eq!(named(&r, "omega_1"), 2.0);
    assert_eq!(named(&r, "omega_2"), 2.0);
    assert_eq!(named(&r, "bit_stuck"), 0.0);
    assert_eq!(
        named(&r, "m_f2"),
        slip_magnitude(2.0, M_S, M_C, d.omega_str)
    );
    for n in ["m", "m_1", "P_1", "delta_alpha", "theta_1", "theta_2"] {
        assert_eq!(named(&r, n), 0.0, "{n}");
    }
    // the natural frequencies are those of the chain
    let nf = drillstring::plant::Plant::new(&d)
        .unwrap()
        .natural_frequencies();
    let i = Inst::stepping(&lib);
    let r = i.results();
    assert_eq!(named(&r, "Omega_01"), nf.Omega_01);
    assert_eq!(named(&r, "Omega_02"), nf.Omega_02);
    assert_eq!(named(&r, "Omega_0"), nf.Omega_0);
}

#[test]
fn step_status_is_right_after_restoring_a_state_taken_before_a_failed_step() {
    let [_, lib] = both();
    let a = &lib.api;
    let status = |i: &Inst| unsafe {
        let (mut st, mut t) = (u32::MAX, f64::NAN);
        let s = a.fmi2GetStatus(i.c, b::fmi2StatusKind_fmi2DoStepStatus, &mut st);
        let r = a.fmi2GetRealStatus(i.c, b::fmi2StatusKind_fmi2LastSuccessfulTime, &mut t);
        (s, st, r, t)
    };
    // a sample time of 0.1 ms at t = 1e12 s is beyond the controller's sample clock: the
    // model refuses the step (the layer accepts it)
    let t0 = 1e12;
    let i = Inst::new(&lib, "fail");
    assert_eq!(i.setup_at(t0, None), OK);
    i.set("T", 1e-4);
    assert_eq!(i.enter(), OK);
    assert_eq!(i.exit(), OK);
    let mut snap: b::fmi2FMUstate = null_mut();
    assert_eq!(unsafe { a.fmi2GetFMUstate(i.c, &mut snap) }, OK);
    let mut size = 0usize;
    assert_eq!(
        unsafe { a.fmi2SerializedFMUstateSize(i.c, snap, &mut size) },
        OK
    );
    let mut bytes = vec![0i8; size];
    assert_eq!(
        unsafe { a.fmi2SerializeFMUstate(i.c, snap, bytes.as_mut_ptr(), size) },
        OK
    );
    assert_eq!(status(&i), (OK, OK, OK, t0));
    for restore in ["fmi2SetFMUstate", "fmi2DeSerializeFMUstate"] {
        assert_eq!(i.step(t0, 1.0), ERROR, "{restore}");
        assert!(
            i.last_error().contains("sample clock"),
            "{}",
            i.last_error()
        );
        assert_eq!(status(&i).0, ERROR); // refused in the error state
        let s = unsafe {
            if restore == "fmi2SetFMUstate" {
                a.fmi2SetFMUstate(i.c, snap)
            } else {
                let mut fresh: b::fmi2FMUstate = null_mut();
                assert_eq!(
                    a.fmi2DeSerializeFMUstate(i.c, bytes.as_ptr(), size, &mut fresh),
                    OK
                );
                let s = a.fmi2SetFMUstate(i.c, fresh);
                assert_eq!(a.fmi2FreeFMUstate(i.c, &mut fresh), OK);
                s
            }
        };
        assert_eq!(s, OK, "{restore}: {}", i.log.text());
        // the restored state is that of a successful initialization: stepComplete at t0
        assert_eq!(status(&i), (OK, OK, OK, t0), "after {restore}");
    }
    assert_eq!(unsafe { a.fmi2FreeFMUstate(i.c, &mut snap) }, OK);
}

/// FMU states left to fmi2FreeInstance are freed by it: `tests/c/state_leak.c` takes three
/// states of an instance, frees one, forgets the other two and frees the instance, under
/// valgrind, which must find no block "definitely lost" (a state the instance did not free
/// would be one: nothing points to it any more).
#[test]
fn fmu_states_are_freed_with_their_instance_under_valgrind() {
    let dir = tempfile::tempdir().unwrap();
    let exe = dir.path().join("state_leak");
    let src = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/c/state_leak.c");
    let cc = Command::new("cc")
        .args(["-std=c99", "-O1", "-g", "-Wall", "-Werror", "-o"])
        .arg(&exe)
        .arg(src)
        .arg("-ldl")
        .output()
        .expect("cc");
    assert!(
        cc.status.success(),
        "{}",
        String::from_utf8_lossy(&cc.stderr)
    );
    for lib in both() {
        let out = Command::new("valgrind")
            .args([
                "--leak-check=full",
                "--errors-for-leak-kinds=definite",
                "--error-exitcode=99",
                "-q",
            ])
            .arg(&exe)
            .arg(&lib.so)
            .arg(lib.guid.to_str().unwrap())
            .output()
            .expect("valgrind (make deps installs it)");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{}: {err}", lib.id);
        assert!(!err.contains("definitely lost"), "{}: {err}", lib.id);
    }
}
