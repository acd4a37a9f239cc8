//! The checked-in test data that is written, not hand-made: the golden model states of
//! `tests/state_golden.rs` (`tests/golden/<case>_<model>.state`, the bytes the models write
//! into an FMU state after fixed closed loops) and the `api_sequence` regression corpus of
//! `tests/fuzz_regressions.rs` (`fuzz/regressions/api_sequence/`, [`crate::fuzzing::api_cases`]).
//! `make goldens` rewrites both (the `goldens` binary); the tests check that what is checked
//! in is what this module writes.

use crate::{startup_operator, ClosedLoop, Operator, Scheme};
use drillstring::control::controller::{ControlMode, ControllerOutputs, ControllerParams};
use drillstring::fmi2::Fmi2Model;
use drillstring::plant::PlantParams;
use drillstring::state_io::StateWriter;
use std::path::{Path, PathBuf};

/// Communication step of the golden closed loops.
pub const H: f64 = 0.005;
const RPM: f64 = std::f64::consts::PI / 30.0;

/// A closed loop after a fixed run, and its operator for the continuation.
pub struct Case {
    pub name: &'static str,
    pub t_save: f64,
    pub ctrl: fn() -> ControllerParams,
    pub plant: fn() -> PlantParams,
    pub op: fn(f64, &ControllerOutputs) -> Operator,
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
        mode: ControlMode::PiTorqueFeedback,
        ..ControllerParams::default()
    }
}

/// The golden state cases: drilling after a start-up on bottom, and the auto-tuner running.
pub const CASES: [Case; 2] = [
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

/// The case's closed loop at t = 0.
pub fn new_loop(c: &Case) -> ClosedLoop {
    ClosedLoop::new(&(c.plant)(), &(c.ctrl)(), H, Scheme::Jacobi).expect("closed loop")
}

/// The closed loop run to the save point.
pub fn run_to_save(c: &Case) -> ClosedLoop {
    let mut cl = new_loop(c);
    cl.run(c.t_save, 1, c.op).expect("run");
    cl
}

/// The bytes a model writes into an FMU state (`Fmi2Model::write_state`).
pub fn state<M: Fmi2Model>(m: &M) -> Vec<u8> {
    let mut w = StateWriter::default();
    m.write_state(&mut w);
    w.bytes
}

/// `tests/golden/<case>_<model>.state` under the workspace root `root`.
pub fn state_path(root: &Path, case: &str, model: &str) -> PathBuf {
    root.join("tests/golden")
        .join(format!("{case}_{model}.state"))
}

/// `fuzz/regressions/api_sequence/` under the workspace root `root`.
pub fn api_corpus_dir(root: &Path) -> PathBuf {
    root.join("fuzz/regressions/api_sequence")
}

/// Writes the golden states and the api_sequence corpus under the workspace root `root`
/// (corpus files that are no longer a case are removed; `.keep` stays); returns the paths
/// written.
pub fn write_all(root: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for c in &CASES {
        let cl = run_to_save(c);
        for (model, bytes) in [("plant", state(&cl.plant)), ("controller", state(&cl.ctrl))] {
            let p = state_path(root, c.name, model);
            std::fs::write(&p, bytes)?;
            out.push(p);
        }
    }
    let dir = api_corpus_dir(root);
    std::fs::create_dir_all(&dir)?;
    let cases = crate::fuzzing::api_cases();
    for e in std::fs::read_dir(&dir)? {
        let p = e?.path();
        let name = p
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        if p.is_file() && !name.starts_with('.') && !cases.iter().any(|c| c.name == name) {
            std::fs::remove_file(&p)?;
        }
    }
    for c in &cases {
        let p = dir.join(c.name);
        std::fs::write(&p, c.bytes())?;
        out.push(p);
    }
    Ok(out)
}
