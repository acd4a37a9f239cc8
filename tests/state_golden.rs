//! Golden model states: the bytes that the plant and controller models write into an FMU
//! state (`Fmi2Model::write_state`, the payload of fmi2SerializeFMUstate) after fixed closed
//! loops, checked in under `tests/golden/`. They guard the state layout:
//! - a checked-in state still loads, and writing the restored model gives the same bytes (the
//!   layout is unchanged and every field is read back into the field that wrote it);
//! - the same closed loop today writes the same bytes (the layout and the behaviour);
//! - a model restored from the golden bytes continues exactly as the loop that wrote them.
//!
//! After an intended change of behaviour or of the layout (then with a new tag/version),
//! rewrite the files with `DRILLSTRING_WRITE_GOLDEN=1 cargo test --release --test state_golden`.

use drillstring::control::controller::{ControllerOutputs, ControllerParams};
use drillstring::fmi2::Fmi2Model;
use drillstring::plant::PlantParams;
use drillstring::state_io::{StateReader, StateWriter};
use harness::{startup_operator, ClosedLoop, Operator, Scheme};
use std::path::PathBuf;

const H: f64 = 0.005;
const RPM: f64 = std::f64::consts::PI / 30.0;

/// A closed loop after a fixed run, and its operator for the continuation.
struct Case {
    name: &'static str,
    t_save: f64,
    ctrl: fn() -> ControllerParams,
    plant: fn() -> PlantParams,
    op: fn(f64, &ControllerOutputs) -> Operator,
}

fn drilling_op(t: f64, c: &ControllerOutputs) -> Operator {
    startup_operator(60.0 * RPM, 15.0)(t, c)
}

/// Off bottom at 60 rpm, autotune pressed at 2 s: at the save point the auto-tuner's
/// frequency estimator runs (experiment (a)).
fn autotune_op(t: f64, _: &ControllerOutputs) -> Operator {
    Operator {
        omega_R_op: 60.0 * RPM,
        autotune: t >= 2.0,
        ..Operator::default()
    }
}

fn spinning_plant() -> PlantParams {
    PlantParams {
        omega_init: 60.0 * RPM,
        ..PlantParams::default()
    }
}

fn mode_1() -> ControllerParams {
    ControllerParams {
        mode: drillstring::control::controller::ControlMode::PiTorqueFeedback,
        ..ControllerParams::default()
    }
}

const CASES: [Case; 2] = [
    Case {
        name: "drilling",
        t_save: 40.0,
        ctrl: ControllerParams::default,
        plant: PlantParams::default,
        op: drilling_op,
    },
    Case {
        name: "autotune",
        t_save: 6.0,
        ctrl: mode_1,
        plant: spinning_plant,
        op: autotune_op,
    },
];

fn new_loop(c: &Case) -> ClosedLoop {
    ClosedLoop::new(&(c.plant)(), &(c.ctrl)(), H, Scheme::Jacobi).expect("closed loop")
}

fn state<M: Fmi2Model>(m: &M) -> Vec<u8> {
    let mut w = StateWriter::default();
    m.write_state(&mut w);
    w.bytes
}

fn restore<M: Fmi2Model>(m: &mut M, bytes: &[u8]) {
    let mut r = StateReader::new(bytes);
    m.read_state(&mut r).expect("golden state loads");
    r.finish().expect("golden state read to its end");
}

fn path(case: &str, model: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{case}_{model}.state"))
}

fn golden(case: &str, model: &str) -> Vec<u8> {
    let p = path(case, model);
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The closed loop run to the save point.
fn run_to_save(c: &Case) -> ClosedLoop {
    let mut cl = new_loop(c);
    cl.run(c.t_save, 1, c.op).expect("run");
    cl
}

/// Every output of both models over `seconds` of continuation, as text (f64 `Debug` is the
/// shortest round-trip form, so equal text is equal values).
fn continuation(cl: &mut ClosedLoop, c: &Case, seconds: f64) -> Vec<String> {
    let rec = cl.run(cl.t + seconds, 1, c.op).expect("continuation");
    rec.iter()
        .map(|p| format!("{} {:?} {:?}", p.t, p.plant, p.ctrl))
        .collect()
}

#[test]
fn write_golden_states_when_asked() {
    if std::env::var_os("DRILLSTRING_WRITE_GOLDEN").is_none() {
        return;
    }
    for c in &CASES {
        let cl = run_to_save(c);
        std::fs::write(path(c.name, "plant"), state(&cl.plant)).unwrap();
        std::fs::write(path(c.name, "controller"), state(&cl.ctrl)).unwrap();
    }
}

#[test]
fn golden_states_load_and_write_back_byte_identically() {
    for c in &CASES {
        let mut cl = new_loop(c);
        let (p, k) = (golden(c.name, "plant"), golden(c.name, "controller"));
        restore(&mut cl.plant, &p);
        restore(&mut cl.ctrl, &k);
        assert!(
            state(&cl.plant) == p,
            "{}: plant state written back differs",
            c.name
        );
        assert!(
            state(&cl.ctrl) == k,
            "{}: controller state written back differs",
            c.name
        );
    }
}

#[test]
fn the_same_closed_loop_writes_the_golden_states() {
    for c in &CASES {
        let cl = run_to_save(c);
        assert!(
            state(&cl.plant) == golden(c.name, "plant"),
            "{}: plant",
            c.name
        );
        assert!(
            state(&cl.ctrl) == golden(c.name, "controller"),
            "{}: controller",
            c.name
        );
    }
}

#[test]
fn a_model_restored_from_golden_continues_as_the_loop_that_wrote_it() {
    for c in &CASES {
        let mut original = run_to_save(c);
        let mut restored = new_loop(c);
        restore(&mut restored.plant, &golden(c.name, "plant"));
        restore(&mut restored.ctrl, &golden(c.name, "controller"));
        restored.t = original.t;
        let a = continuation(&mut original, c, 4.0);
        let b = continuation(&mut restored, c, 4.0);
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x, y, "{}: restored loop departs", c.name);
        }
    }
}

#[test]
fn the_autotune_golden_holds_a_running_frequency_estimator() {
    // the case is there to cover the auto-tuner's and its estimator's state: it must not
    // drift into a state without them
    let cl = run_to_save(&CASES[1]);
    assert_eq!(
        cl.ctrl_outputs().autotune_state,
        1,
        "experiment (a) running"
    );
    assert!(golden("autotune", "controller").len() > golden("drilling", "controller").len() + 500);
}

/// Controller states of the previous layouts (v9, before the breakaway schedule; v10, before
/// the identification on any start; v11, before ZTorque's band-pass; kept under
/// `tests/golden/v9/`, `tests/golden/v10/` and `tests/golden/v11/`) are
/// refused with a message naming both versions (the instance-level all-or-nothing of a refused
/// state is `tests/reliability.rs`'s).
#[test]
fn controller_states_of_the_previous_layouts_are_refused_by_version() {
    for (dir, tag) in [
        ("v9", "0x44534354524c0009"),
        ("v10", "0x44534354524c000a"),
        ("v11", "0x44534354524c000b"),
    ] {
        let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join(format!("tests/golden/{dir}/drilling_controller.state"));
        let old = std::fs::read(&p).unwrap();
        let c = &CASES[0];
        let mut cl = run_to_save(c);
        let e = cl
            .ctrl
            .read_state(&mut StateReader::new(&old))
            .expect_err(dir);
        assert!(
            e.contains(&format!(
                "wrong tag/version {tag} (this build reads 0x44534354524c000c)"
            )),
            "{e}"
        );
    }
}
