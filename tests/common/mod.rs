//! Helpers for the integration tests that load the packaged FMUs with the `fmi` crate, an
//! importer we did not write.
#![allow(dead_code)]

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;
use std::collections::HashMap;
use std::path::PathBuf;

/// Where `fmu_build` wrote the FMU: `$CARGO_TARGET_DIR/fmu` (as fmu_build resolves it), else
/// `target/fmu` in the workspace.
pub fn fmu_path(id: &str) -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target"));
    let p = target.join(format!("fmu/{id}.fmu"));
    assert!(p.exists(), "{} missing: run `make fmus` first", p.display());
    p
}

pub fn import(id: &str) -> Fmi2Import {
    fmi::import::from_path::<Fmi2Import>(fmu_path(id)).expect("the fmi crate imports the FMU")
}

/// A co-simulation instance with name-based access (value references from the XML).
pub struct Slave {
    pub inst: InstanceCS,
    pub vr: HashMap<String, u32>,
}

impl Slave {
    pub fn new(imp: &Fmi2Import, name: &str) -> Self {
        let vr = imp
            .model_description()
            .model_variables
            .variables
            .iter()
            .map(|v| (v.name.clone(), v.value_reference))
            .collect();
        let inst = imp.instantiate_cs(name, false, true).expect("instantiate");
        Slave { inst, vr }
    }
    fn vr(&self, name: &str) -> u32 {
        *self
            .vr
            .get(name)
            .unwrap_or_else(|| panic!("no variable {name}"))
    }
    pub fn set(&mut self, name: &str, v: f64) {
        let vr = self.vr(name);
        self.inst
            .set_real(&[vr], &[v])
            .unwrap_or_else(|e| panic!("set {name}: {e:?}"));
    }
    pub fn set_int(&mut self, name: &str, v: i32) {
        let vr = self.vr(name);
        self.inst
            .set_integer(&[vr], &[v])
            .unwrap_or_else(|e| panic!("set {name}: {e:?}"));
    }
    pub fn get(&mut self, name: &str) -> f64 {
        let vr = self.vr(name);
        let mut v = [0.0];
        self.inst
            .get_real(&[vr], &mut v)
            .unwrap_or_else(|e| panic!("get {name}: {e:?}"));
        v[0]
    }
    pub fn start(&mut self, stop: f64, params: &[(&str, f64)], ints: &[(&str, i32)]) {
        self.inst
            .setup_experiment(None, 0.0, Some(stop))
            .expect("setup");
        for (n, v) in params {
            self.set(n, *v);
        }
        for (n, v) in ints {
            self.set_int(n, *v);
        }
        Common::enter_initialization_mode(&mut self.inst).expect("enter init");
        Common::exit_initialization_mode(&mut self.inst).expect("exit init");
    }
    pub fn step(&mut self, t: f64, h: f64) {
        self.inst
            .do_step(t, h, true)
            .unwrap_or_else(|e| panic!("doStep at {t}: {e:?}"));
    }
}

/// SSS = (max omega_2 - min omega_2) / (2 mean omega_2), design §9.
pub fn stick_slip_severity(omega_2: &[f64]) -> f64 {
    let max = omega_2.iter().cloned().fold(f64::MIN, f64::max);
    let min = omega_2.iter().cloned().fold(f64::MAX, f64::min);
    let mean = omega_2.iter().sum::<f64>() / omega_2.len() as f64;
    (max - min) / (2.0 * mean)
}
