//! Shared pieces of the benches: the S2 scenario, its closed loop on the harness's [`Rig`]
//! recording the controller's and the plant's input traces, FMU loading through the `fmi`
//! crate (dlopen of the packaged binaries) and a small JSON side-file writer for the
//! figures criterion does not know about (element counts, internal steps, SSS).
#![allow(dead_code, non_snake_case)]

use criterion::Criterion;
use drillstring::control::controller::{ControllerInputs, ControllerParams};
use drillstring::plant::PlantParams;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{Common, InstanceCS};
use fmi::traits::FmiImport;
use harness::{Operator, Rig, Scheme};
use std::f64::consts::PI;
use std::path::PathBuf;
use std::time::Duration;

/// S2 (design §9): 60 rpm, WoB ramped from 0 to 15 t over 20 s, mode 1, h = 5 ms, 60 s; the
/// string starts turning at 60 rpm (plant `omega_init`).
pub const OMEGA_OP: f64 = 2.0 * PI;
pub const H: f64 = 0.005;
pub const T_END: f64 = 60.0;
pub const M_MAX_OP: f64 = 50e3;

pub fn wob(t: f64) -> f64 {
    (15.0 * t / 20.0).min(15.0)
}

pub fn n_steps() -> usize {
    (T_END / H).round() as usize
}

/// Criterion kept short (`make bench` must stay modest): 1 s warm-up, 3 s measurement.
pub fn criterion() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .configure_from_args()
}

pub fn s2_plant_params() -> PlantParams {
    PlantParams {
        omega_init: OMEGA_OP,
        ..PlantParams::default()
    }
}

/// The inputs each block saw in the closed loop of S2, in order.
pub struct Trace {
    /// controller inputs at every sample (T = h)
    pub ctrl: Vec<ControllerInputs>,
    /// plant inputs `(m_1R, WoB)` held over every communication step
    pub plant: Vec<(f64, f64)>,
    /// bit speed after every step
    pub omega_2: Vec<f64>,
}

/// The closed loop of S2 in-process, with the exchange order of the Jacobi masters (fmpy
/// `simulate`, the native master of `closed_loop.rs`): at `t_k` the plant gets the `m_1R`
/// the controller output after its previous step, the controller gets the plant's outputs
/// at `t_k`, then both advance by `h`. Replaying `ctrl` into a fresh controller (or `plant`
/// into a fresh plant) reproduces the run exactly: both blocks are deterministic.
pub fn s2_trace() -> Trace {
    let cp = ControllerParams {
        T: H,
        ..ControllerParams::default()
    };
    let mut rig = Rig::new(&s2_plant_params(), &cp, Scheme::Jacobi).expect("default rig");
    let n = n_steps();
    let mut tr = Trace {
        ctrl: Vec::with_capacity(n),
        plant: Vec::with_capacity(n),
        omega_2: Vec::with_capacity(n),
    };
    for k in 0..n {
        let op = Operator {
            omega_R_op: OMEGA_OP,
            WoB: wob(k as f64 * H),
            M_max_op: M_MAX_OP,
            bit_on_bottom: true,
            autotune: false,
        };
        tr.plant.push((rig.m_1R, op.WoB));
        tr.ctrl
            .push(Rig::controller_inputs(&rig.plant.outputs(), &op));
        rig.step(&op);
        tr.omega_2.push(rig.plant.outputs().omega_2);
    }
    tr
}

/// SSS = (max omega_2 - min omega_2) / (2 mean omega_2) over `w` (design §9).
pub fn sss(w: &[f64]) -> f64 {
    let max = w.iter().cloned().fold(f64::MIN, f64::max);
    let min = w.iter().cloned().fold(f64::MAX, f64::min);
    let mean = w.iter().sum::<f64>() / w.len() as f64;
    (max - min) / (2.0 * mean)
}

/// Target directory (criterion writes `<target>/criterion`).
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target"))
}

/// `<target>/fmu/<id>.fmu`, where `fmu_build` (make fmus) writes it.
pub fn fmu_path(id: &str) -> PathBuf {
    let p = target_dir().join("fmu").join(format!("{id}.fmu"));
    assert!(p.exists(), "{} missing: run `make fmus` first", p.display());
    p
}

/// Unzips the FMU; instances dlopen its `binaries/linux64/<id>.so`.
pub fn import(id: &str) -> Fmi2Import {
    fmi::import::from_path::<Fmi2Import>(fmu_path(id)).expect("the fmi crate imports the FMU")
}

/// Value reference of `name` in the FMU's modelDescription.
pub fn vr(imp: &Fmi2Import, name: &str) -> u32 {
    imp.model_description()
        .model_variables
        .variables
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

/// Instantiate (logging off, as in production), set parameters, initialize.
pub fn start(
    imp: &Fmi2Import,
    name: &str,
    stop: Option<f64>,
    reals: &[(&str, f64)],
    ints: &[(&str, i32)],
) -> InstanceCS {
    let mut inst = imp.instantiate_cs(name, false, false).expect("instantiate");
    inst.setup_experiment(None, 0.0, stop).expect("setup");
    for (n, v) in reals {
        inst.set_real(&[vr(imp, n)], &[*v]).expect("set real");
    }
    for (n, v) in ints {
        inst.set_integer(&[vr(imp, n)], &[*v]).expect("set integer");
    }
    inst.enter_initialization_mode().expect("enter init");
    inst.exit_initialization_mode().expect("exit init");
    inst
}

/// Writes `<target>/criterion/drillstring-meta/<name>.json` (flat object of numbers),
/// read by `python/drillsim/bench.py` beside criterion's own estimates.
pub fn write_meta(name: &str, fields: &[(&str, f64)]) {
    let dir = target_dir().join("criterion").join("drillstring-meta");
    std::fs::create_dir_all(&dir).expect("meta dir");
    let body: Vec<String> = fields
        .iter()
        .map(|(k, v)| {
            let v = if v.is_finite() {
                format!("{v:e}")
            } else {
                "null".into()
            };
            format!("  \"{k}\": {v}")
        })
        .collect();
    std::fs::write(
        dir.join(format!("{name}.json")),
        format!("{{\n{}\n}}\n", body.join(",\n")),
    )
    .expect("write meta");
}
