//! Replays every reproducer checked in under `fuzz/regressions/<target>/` (crashes and
//! timeouts found by `make fuzz`) with the stable toolchain, through `harness::fuzzing`:
//! the same interpretation of the bytes and the same checks as the cargo-fuzz targets of
//! `fuzz/fuzz_targets/` (which are one call into it). Each file must:
//!
//! - not panic (the fuzz checks: no `fmi2Fatal`, i.e. no panic caught at the FFI boundary, no
//!   call the state table forbids accepted, no non-finite value read or accepted);
//! - get `fmi2OK`, `fmi2Warning`, `fmi2Discard` or `fmi2Error` from every call (never
//!   `fmi2Fatal` or `fmi2Pending`), and a logged message for every `fmi2Error` and
//!   `fmi2Warning`;
//! - finish within a wall-time bound (the timeout reproducers ran for ever before their fix).

use drillstring::fmi2::types as b;
use harness::fuzzing::{self, Call};
use std::ffi::{c_char, c_void, CStr};
use std::path::PathBuf;
use std::sync::{mpsc, Mutex};
use std::time::{Duration, Instant};

type Target = fn(&b::fmi2CallbackFunctions, bool, &[u8]) -> [Vec<Call>; 2];

/// Wall time one reproducer (both FMUs) may take. The slowest takes a few ms in release.
fn bound() -> Duration {
    if cfg!(debug_assertions) {
        Duration::from_secs(30)
    } else {
        Duration::from_secs(2)
    }
}

const BAD_FORMAT: &str = "log call with a format other than %s: ";

/// Messages the FMU logged: (status, message).
#[derive(Default)]
struct Log(Mutex<Vec<(b::fmi2Status, String)>>);

/// The FMU always logs with the format "%s" (README, STYLE), so the message is the sixth
/// argument; see `logger6` in tests/reliability.rs.
unsafe extern "C" fn logger6(
    env: *mut c_void,
    _name: *const c_char,
    status: b::fmi2Status,
    _category: *const c_char,
    fmt: *const c_char,
    msg: *const c_char,
) {
    let log = unsafe { &*(env as *const Log) };
    // no panic here (it would unwind into the FMU): a wrong format is recorded and fails the
    // test in `replay`
    let fmt = unsafe { CStr::from_ptr(fmt) }.to_string_lossy();
    let msg = if fmt == "%s" {
        unsafe { CStr::from_ptr(msg) }
            .to_string_lossy()
            .into_owned()
    } else {
        format!("{BAD_FORMAT}{fmt}")
    };
    log.0.lock().unwrap().push((status, msg));
}

fn callbacks(log: &Log) -> b::fmi2CallbackFunctions {
    type Six = unsafe extern "C" fn(
        *mut c_void,
        *const c_char,
        b::fmi2Status,
        *const c_char,
        *const c_char,
        *const c_char,
    );
    // SAFETY: ABI-compatible for the FMU's calls, which all pass the format "%s" and one
    // string (checked in logger6)
    let logger: b::fmi2CallbackLogger =
        unsafe { std::mem::transmute::<Option<Six>, b::fmi2CallbackLogger>(Some(logger6 as Six)) };
    b::fmi2CallbackFunctions {
        logger,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: log as *const Log as *mut c_void,
    }
}

fn reproducers(target: &str) -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/regressions")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .filter(|p| !p.file_name().unwrap().to_string_lossy().starts_with('.'))
        .collect();
    files.sort();
    files
}

/// Replays one reproducer in a thread (a hang fails the test instead of blocking it); returns
/// the calls made on each FMU.
fn replay(target: Target, path: &PathBuf) -> [Vec<Call>; 2] {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let data = std::fs::read(path).unwrap();
    let (tx, rx) = mpsc::channel();
    let worker = std::thread::spawn(move || {
        let log = Log::default();
        let cb = callbacks(&log);
        let start = Instant::now();
        let calls = target(&cb, true, &data);
        let took = start.elapsed();
        let msgs = std::mem::take(&mut *log.0.lock().unwrap());
        let _ = tx.send(took);
        (calls, msgs)
    });
    match rx.recv_timeout(bound()) {
        Ok(took) => println!("{name}: {took:?}"),
        Err(mpsc::RecvTimeoutError::Timeout) => {
            panic!("{name}: still running after {:?}", bound())
        }
        // the worker panicked: reported below with its message
        Err(mpsc::RecvTimeoutError::Disconnected) => {}
    }
    let (calls, msgs) = worker
        .join()
        .unwrap_or_else(|_| panic!("{name}: a fuzz check failed (panic above)"));
    for (fmu, calls) in ["plant", "controller"].iter().zip(&calls) {
        assert!(!calls.is_empty(), "{name} ({fmu}): no call made");
        for (f, s) in calls {
            assert!(
                [
                    b::fmi2Status_fmi2OK,
                    b::fmi2Status_fmi2Warning,
                    b::fmi2Status_fmi2Discard,
                    b::fmi2Status_fmi2Error
                ]
                .contains(s),
                "{name} ({fmu}): {f:?} returned status {s}"
            );
        }
    }
    assert!(
        !msgs.iter().any(|(_, m)| m.starts_with(BAD_FORMAT)),
        "{name}: {msgs:?}"
    );
    for status in [b::fmi2Status_fmi2Error, b::fmi2Status_fmi2Warning] {
        let returned = calls.iter().flatten().filter(|(_, s)| *s == status).count();
        let logged = msgs.iter().filter(|(s, _)| *s == status).count();
        assert!(
            logged >= returned,
            "{name}: a status {status} without its log line: {msgs:?}"
        );
    }
    for (_, m) in msgs.iter().filter(|(s, _)| *s == b::fmi2Status_fmi2Error) {
        println!("  refused: {m}");
    }
    calls
}

#[test]
fn deserialize_state_reproducers_are_refused_or_run_in_bounded_time() {
    fuzzing::seeds(); // outside the timed part
    let files = reproducers("deserialize_state");
    assert!(files.len() >= 4, "{files:?}");
    for f in &files {
        replay(fuzzing::deserialize_state_both, f);
    }
}

/// The corpus is `harness::fuzzing::api_cases()` as written by `make goldens`: every case
/// a file, byte for byte, and no other file.
#[test]
fn the_api_sequence_corpus_is_the_designed_cases() {
    let files = reproducers("api_sequence");
    let cases = fuzzing::api_cases();
    assert!(cases.len() >= 10, "{} cases", cases.len());
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    let mut expected: Vec<String> = cases.iter().map(|c| c.name.to_string()).collect();
    expected.sort();
    assert_eq!(
        names, expected,
        "fuzz/regressions/api_sequence: run `make goldens`"
    );
    for case in &cases {
        let f = files.iter().find(|f| f.ends_with(case.name)).unwrap();
        assert_eq!(
            std::fs::read(f).unwrap(),
            case.bytes(),
            "{}: not what api_cases() encodes (run `make goldens`)",
            case.name
        );
    }
}

/// Every file of the corpus replays under the fuzz checks (`replay`), and every call returns
/// the status its case expects of each FMU: the FMI 2.0 rules these sequences reach are
/// asserted by themselves, not only through the state table the fuzz check reads.
#[test]
fn api_sequence_reproducers_are_refused_or_run_in_bounded_time() {
    let files = reproducers("api_sequence");
    assert!(!files.is_empty(), "no api_sequence reproducers");
    let mut wrong = Vec::new();
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        let case = fuzzing::api_cases()
            .into_iter()
            .find(|c| c.name == name)
            .unwrap_or_else(|| panic!("{name}: not a case of api_cases()"));
        let calls = replay(fuzzing::api_sequence_both, f);
        for (k, (fmu, calls)) in ["plant", "controller"].iter().zip(&calls).enumerate() {
            let got: Vec<b::fmi2Status> = calls.iter().map(|(_, s)| *s).collect();
            let want: Vec<b::fmi2Status> = case.calls.iter().map(|(_, e)| e[k]).collect();
            if got != want {
                wrong.push(format!("{name} ({fmu}): {calls:?}, expected {want:?}"));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// The edit scripts of the reproducers edit the seed, a valid state after 20 steps: that
/// state itself (an empty script) is accepted and steps, so the refusals above come from the
/// edited fields, not from a seed that no longer deserializes.
#[test]
fn the_unedited_seed_deserializes_and_steps() {
    let log = Log::default();
    let cb = callbacks(&log);
    for (fmu, calls) in ["plant", "controller"]
        .iter()
        .zip(fuzzing::deserialize_state_both(&cb, true, &[1]))
    {
        let steps = calls
            .iter()
            .filter(|(f, s)| {
                *f == drillstring::fmi2::state_machine::Func::DoStep && *s == b::fmi2Status_fmi2OK
            })
            .count();
        assert_eq!(steps, 3, "{fmu}: {calls:?} {:?}", log.0.lock().unwrap());
    }
}

// ---------------------------------------------------------------------------------------------
// the fixes behind the reproducers, through the layer's instance (the same checks as the
// entry points, without the C ABI)

mod fixes {
    use drillstring::fmi2::instance::Instance;
    use drillstring::fmi2::logging::Logger;
    use drillstring::fmi2::model::Fmi2Model;
    use drillstring::fmi2::xml;
    use drillstring::fmus::{controller::ControllerFmu, plant::PlantFmu};
    use std::time::{Duration, Instant};

    fn instance<M: Fmi2Model>() -> Instance<M> {
        Instance::new(
            Logger::new(None, std::ptr::null_mut(), "t", false),
            xml::guid::<M>(),
        )
    }

    fn vr<M: Fmi2Model>(name: &str) -> u32 {
        M::variables().iter().position(|v| v.name == name).unwrap() as u32
    }

    /// plant-slow-step-timeout: an in-range shear modulus of 1e160 Pa needed internal steps of
    /// 1e-77 s; the same parameter set through fmi2SetReal is refused at initialization.
    #[test]
    fn plant_refuses_a_chain_whose_internal_step_would_never_end() {
        let mut i = instance::<PlantFmu>();
        i.setup_experiment(0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.set_real(&[vr::<PlantFmu>("G")], &[1e160]).unwrap();
        let e = i.exit_initialization_mode().unwrap_err().to_string();
        assert!(e.contains("internal step") && e.contains("G, rho"), "{e}");
    }

    fn stepped_controller() -> Instance<ControllerFmu> {
        let mut i = instance::<ControllerFmu>();
        i.setup_experiment(0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
        let mut t = 0.0;
        for _ in 0..20 {
            i.do_step(t, 0.01).unwrap();
            t += 0.01;
        }
        i
    }

    /// controller-huge-restored-time-timeout: a state whose time does not match the
    /// controller's next sample index is refused at deserialization (its next step would run
    /// the samples of the whole difference); a consistent one is accepted.
    #[test]
    fn controller_refuses_a_state_whose_time_does_not_match_its_sample_clock() {
        let i = stepped_controller();
        let good = i.snapshot();
        assert!(i.deserialize(&i.serialize(&good)).is_ok());
        for dt in [100.0, 1e6, -0.1] {
            let mut bad = good.clone();
            bad.time += dt;
            let e = i.deserialize(&i.serialize(&bad)).err().unwrap();
            assert!(e.contains("next sample"), "{dt}: {e}");
        }
        // within the tolerance of a communication point: accepted
        let mut near = good.clone();
        near.time += 1e-12;
        assert!(i.deserialize(&i.serialize(&near)).is_ok());
    }

    /// A start time beyond 2^53 samples made the sample loop endless (k T stops growing):
    /// the step is refused, promptly: by the layer when the time cannot carry the step at
    /// all (1e300, 1e20 with h = 1 s), by the controller's sample clock when it can (5e13 s
    /// with h = 100 s is 1e16 samples of 5 ms), before and after t = 0.
    #[test]
    fn controller_refuses_a_time_beyond_its_sample_clock() {
        for (start, h, why) in [
            (1e300, 1.0, "resolution of the time"),
            (1e20, 1.0, "resolution of the time"),
            (5e13, 100.0, "sample clock"),
            (-5e13, 100.0, "sample clock"),
        ] {
            let mut i = instance::<ControllerFmu>();
            i.setup_experiment(start, None).unwrap();
            i.enter_initialization_mode().unwrap();
            i.exit_initialization_mode().unwrap();
            let t0 = Instant::now();
            let e = i.do_step(start, h).unwrap_err().to_string();
            assert!(e.contains(why), "{start}: {e}");
            assert!(t0.elapsed() < Duration::from_secs(1));
        }
        // far but inside the clock: steps
        let mut i = instance::<ControllerFmu>();
        i.setup_experiment(1e9, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
        i.do_step(1e9, 0.01).unwrap();
    }
}
