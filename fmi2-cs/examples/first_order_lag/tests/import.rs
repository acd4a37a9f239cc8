//! The packaged example FMU (target/fmu/FirstOrderLag.fmu, written by `make fmus`) loaded and
//! stepped by an importer we did not write: the `fmi` crate.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::Fmi2Error;
use fmi::traits::{FmiImport, FmiStatus};
use std::path::PathBuf;

/// `$CARGO_TARGET_DIR/fmu/FirstOrderLag.fmu`, else `target/fmu` of the workspace.
fn fmu_path() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../target"));
    let p = target.join("fmu/FirstOrderLag.fmu");
    assert!(p.exists(), "{} missing: run `make fmus` first", p.display());
    p
}

fn vr(imp: &Fmi2Import, name: &str) -> u32 {
    let vars = &imp.model_description().model_variables.variables;
    vars.iter()
        .find(|v| v.name == name)
        .unwrap()
        .value_reference
}

/// Instantiated with `params`, initialized, `u = 1`.
fn started(imp: &Fmi2Import, params: &[(&str, f64)]) -> InstanceCS {
    let mut inst = imp.instantiate_cs("lag", false, true).expect("instantiate");
    inst.setup_experiment(None, 0.0, None).expect("setup");
    for (n, v) in params {
        inst.set_real(&[vr(imp, n)], &[*v]).expect(n);
    }
    Common::enter_initialization_mode(&mut inst).expect("enter init");
    Common::exit_initialization_mode(&mut inst).expect("exit init");
    inst.set_real(&[vr(imp, "u")], &[1.0]).expect("u");
    inst
}

fn get(inst: &mut InstanceCS, vr: u32) -> f64 {
    let mut v = [f64::NAN];
    inst.get_real(&[vr], &mut v).expect("get");
    v[0]
}

#[test]
fn the_fmu_steps_the_exact_step_response() {
    let imp = fmi::import::from_path::<Fmi2Import>(fmu_path()).expect("import");
    let mut inst = started(&imp, &[("K", 2.0), ("T", 0.5)]);
    let y = vr(&imp, "y");
    let h = 0.1;
    for k in 0..50 {
        inst.do_step(k as f64 * h, h, true).expect("doStep");
        let t = (k + 1) as f64 * h;
        let exact = 2.0 * (1.0 - (-t / 0.5f64).exp());
        assert!((get(&mut inst, y) - exact).abs() < 1e-12, "y({t})");
    }
}

#[test]
fn a_discarded_step_is_reported_and_undone_by_a_state_restore() {
    let imp = fmi::import::from_path::<Fmi2Import>(fmu_path()).expect("import");
    let mut inst = started(&imp, &[("y_max", 0.5)]);
    let y = vr(&imp, "y");
    inst.do_step(0.0, 0.5, true).expect("a step below y_max");
    let y_half = get(&mut inst, y);
    let saved = inst.get_fmu_state().expect("get state");
    assert!(matches!(
        inst.do_step(0.5, 0.5, true),
        Err(Fmi2Error::Discard)
    ));
    assert_eq!(inst.last_successful_time().expect("status"), 0.5);
    let last_step = inst.do_step_status().expect("status");
    assert!(matches!(last_step.ok(), Err(Fmi2Error::Discard)));
    assert!(inst.set_fmu_state(&saved).ok().is_ok());
    assert_eq!(get(&mut inst, y), y_half);
    // raise the tunable limit and take the step again
    inst.set_real(&[vr(&imp, "y_max")], &[10.0]).expect("y_max");
    inst.do_step(0.5, 0.5, true)
        .expect("the same step, now allowed");
    assert!(get(&mut inst, y) > y_half);
}
