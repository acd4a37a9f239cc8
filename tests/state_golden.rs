//! Golden model states: the bytes that the plant and controller models write into an FMU
//! state (`Fmi2Model::write_state`, the payload of fmi2SerializeFMUstate) after fixed closed
//! loops, checked in under `tests/golden/`. They guard the state layout:
//! - a checked-in state still loads, and writing the restored model gives the same bytes (the
//!   layout is unchanged and every field is read back into the field that wrote it);
//! - the same closed loop today writes the same bytes (the layout and the behaviour);
//! - a model restored from the golden bytes continues exactly as the loop that wrote them.
//!
//! The cases are `harness::golden::CASES`. After an intended change of behaviour or of the
//! layout (then with a new tag/version), rewrite the files with `make goldens`.

use drillstring::fmi2::Fmi2Model;
use drillstring::state_io::StateReader;
use harness::golden::{new_loop, run_to_save, state, state_path, Case, CASES};
use harness::ClosedLoop;
use std::path::PathBuf;

fn restore<M: Fmi2Model>(m: &mut M, bytes: &[u8]) {
    let mut r = StateReader::new(bytes);
    m.read_state(&mut r).expect("golden state loads");
    r.finish().expect("golden state read to its end");
}

fn golden(case: &str, model: &str) -> Vec<u8> {
    let p = state_path(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")),
        case,
        model,
    );
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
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
