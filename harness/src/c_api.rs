//! The closed loop over the FMI 2.0 C functions, as an importer calls them: each FMU is a
//! [`Slave`] (an instance behind `fmi2SetReal`, `fmi2GetReal`, `fmi2SetBoolean`,
//! `fmi2DoStep`), and [`CApiLoop`] exchanges and steps the two with the one exchange of
//! [`ClosedLoop`](crate::ClosedLoop) (`coupling::exchange`). Two kinds of slave: [`InProcess`],
//! the generic entry points that `export_fmi2!` wraps (`drillstring::fmi2::api`) over an FMU
//! model type of this process (what a counting allocator of the test binary can see), and any
//! other binding a test implements [`Slave`] for (the dlopen'ed libraries of
//! `tests/reliability.rs`). The stepping allocates nothing unless a call fails.

use crate::coupling::{self, Operator, Pair, Scheme};
use drillstring::control::controller::ControllerInputs;
use drillstring::fmi2::api;
use drillstring::fmi2::instance::Instance;
use drillstring::fmi2::state_machine::Func;
use drillstring::fmi2::types as b;
use drillstring::fmi2::{xml, Fmi2Model};
use std::ffi::{CStr, CString};
use std::marker::PhantomData;

/// One co-simulation instance as a master sees it: the exported functions it calls every
/// communication step, each returning the FMI status.
pub trait Slave {
    /// The value reference of a variable, by name (panics if there is none).
    fn vr(&self, name: &str) -> u32;
    fn set_real(&self, vrs: &[u32], values: &[f64]) -> b::fmi2Status;
    fn get_real(&self, vrs: &[u32], values: &mut [f64]) -> b::fmi2Status;
    fn set_boolean(&self, vrs: &[u32], values: &[i32]) -> b::fmi2Status;
    fn do_step(&self, t: f64, h: f64) -> b::fmi2Status;
}

/// The value reference of `name` in the variable table of `M`.
pub fn vr<M: Fmi2Model>(name: &str) -> u32 {
    M::variables()
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("{}: no variable {name}", M::MODEL_IDENTIFIER)) as u32
}

/// A co-simulation instance of `M` through `fmi2Instantiate`'s generic entry point (GUID of
/// `M`, no resource location); panics if it is refused.
///
/// # Safety
/// `cb` must stay valid (with its `componentEnvironment`) until the instance is freed.
pub unsafe fn instantiate<M: Fmi2Model>(
    name: &CStr,
    cb: &b::fmi2CallbackFunctions,
    logging: bool,
) -> b::fmi2Component {
    let guid = CString::new(xml::guid::<M>()).expect("GUID without NUL");
    let c = unsafe {
        api::instantiate::<M>(
            name.as_ptr(),
            b::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            cb,
            0,
            logging as i32,
        )
    };
    assert!(
        !c.is_null(),
        "fmi2Instantiate of {} refused",
        M::MODEL_IDENTIFIER
    );
    c
}

/// An instance of the FMU model `M` of this process, created, driven and freed through the
/// generic C-API functions (`drillstring::fmi2::api`), with fmi-sys's printing logger and
/// logging off, as in production runs.
pub struct InProcess<M: Fmi2Model> {
    pub comp: b::fmi2Component,
    _cb: Box<b::fmi2CallbackFunctions>,
    _m: PhantomData<M>,
}

impl<M: Fmi2Model> InProcess<M> {
    /// Instantiated, `reals` and `ints` set before initialization, initialized, in
    /// stepComplete at `t = 0` (stop time `stop`); panics on any refusal.
    pub fn initialized(reals: &[(&str, f64)], ints: &[(&str, i32)], stop: Option<f64>) -> Self {
        let cb = Box::new(b::fmi2CallbackFunctions {
            logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        });
        // SAFETY: the callbacks outlive the instance (freed in drop)
        let comp = unsafe { instantiate::<M>(c"harness", &cb, false) };
        let f = InProcess {
            comp,
            _cb: cb,
            _m: PhantomData,
        };
        let (defined, t_stop) = (stop.is_some() as i32, stop.unwrap_or(0.0));
        // SAFETY: `comp` is a live instance of M
        unsafe {
            let s = api::setup_experiment::<M>(comp, 0, 0.0, 0.0, defined, t_stop);
            assert_eq!(s, api::OK);
            for (n, v) in reals {
                assert_eq!(f.set_real(&[vr::<M>(n)], &[*v]), api::OK, "set {n}");
            }
            for (n, v) in ints {
                let r = vr::<M>(n);
                assert_eq!(api::set_integer::<M>(comp, &r, 1, v), api::OK, "set {n}");
            }
            let enter = Instance::<M>::enter_initialization_mode;
            let s = api::simple::<M>(comp, Func::EnterInitializationMode, enter);
            assert_eq!(s, api::OK);
            let exit = Instance::<M>::exit_initialization_mode;
            let s = api::simple::<M>(comp, Func::ExitInitializationMode, exit);
            assert_eq!(s, api::OK, "exit initialization of {}", M::MODEL_IDENTIFIER);
        }
        f
    }

    pub fn get_integer(&self, vrs: &[u32], out: &mut [i32]) -> b::fmi2Status {
        // SAFETY: live instance, arrays of equal length
        unsafe { api::get_integer::<M>(self.comp, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }

    pub fn get_boolean(&self, vrs: &[u32], out: &mut [i32]) -> b::fmi2Status {
        // SAFETY: live instance, arrays of equal length
        unsafe { api::get_boolean::<M>(self.comp, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
    }
}

impl<M: Fmi2Model> Slave for InProcess<M> {
    fn vr(&self, name: &str) -> u32 {
        vr::<M>(name)
    }
    fn set_real(&self, vrs: &[u32], values: &[f64]) -> b::fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: live instance, arrays of equal length
        unsafe { api::set_real::<M>(self.comp, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    fn get_real(&self, vrs: &[u32], values: &mut [f64]) -> b::fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: live instance, arrays of equal length
        unsafe { api::get_real::<M>(self.comp, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) }
    }
    fn set_boolean(&self, vrs: &[u32], values: &[i32]) -> b::fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: live instance, arrays of equal length
        unsafe { api::set_boolean::<M>(self.comp, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    fn do_step(&self, t: f64, h: f64) -> b::fmi2Status {
        // SAFETY: live instance
        unsafe { api::do_step::<M>(self.comp, t, h, 1) }
    }
}

impl<M: Fmi2Model> Drop for InProcess<M> {
    fn drop(&mut self) {
        // SAFETY: created by api::instantiate, freed once
        unsafe { api::free_instance::<M>(self.comp) }
    }
}

/// The value references of the exchange, resolved once.
struct Vrs {
    /// plant `m_1R`, `WoB`
    plant_in: [u32; 2],
    /// plant `omega_1`, `m_1`
    plant_out: [u32; 2],
    /// controller `omega_R_op`, `omega_1`, `m_1`, `M_max_op`
    ctrl_real: [u32; 4],
    /// controller `autotune`, `bit_on_bottom`
    ctrl_bool: [u32; 2],
    /// controller `m_1R`
    ctrl_out: [u32; 1],
}

/// The closed loop of two initialized slaves (plant, controller) through their C functions.
pub struct CApiLoop<P: Slave, C: Slave> {
    pub plant: P,
    pub ctrl: C,
    pub t: f64,
    pub h: f64,
    pub scheme: Scheme,
    vrs: Vrs,
}

fn check(s: b::fmi2Status, what: &str, t: f64) -> Result<(), String> {
    if s == api::OK {
        Ok(())
    } else {
        Err(format!("{what} at t = {t}: status {s}"))
    }
}

impl<P: Slave, C: Slave> CApiLoop<P, C> {
    /// The loop from `t = 0` with communication step `h`.
    pub fn new(plant: P, ctrl: C, h: f64, scheme: Scheme) -> Self {
        let vrs = Vrs {
            plant_in: [plant.vr("m_1R"), plant.vr("WoB")],
            plant_out: [plant.vr("omega_1"), plant.vr("m_1")],
            ctrl_real: [
                ctrl.vr("omega_R_op"),
                ctrl.vr("omega_1"),
                ctrl.vr("m_1"),
                ctrl.vr("M_max_op"),
            ],
            ctrl_bool: [ctrl.vr("autotune"), ctrl.vr("bit_on_bottom")],
            ctrl_out: [ctrl.vr("m_1R")],
        };
        CApiLoop {
            plant,
            ctrl,
            t: 0.0,
            h,
            scheme,
            vrs,
        }
    }

    /// One communication step with the operator's inputs at `t`.
    pub fn step(&mut self, op: &Operator) -> Result<(), String> {
        let (scheme, t, h) = (self.scheme, self.t, self.h);
        coupling::exchange(self, scheme, t, h, op, |omega_1, m_1, WoB| {
            (omega_1, m_1, WoB)
        })?;
        self.t += h;
        Ok(())
    }
}

impl<P: Slave, C: Slave> Pair for CApiLoop<P, C> {
    fn feedback(&mut self) -> Result<(f64, f64), String> {
        let mut y = [0.0; 2];
        let s = self.plant.get_real(&self.vrs.plant_out, &mut y);
        check(s, "plant fmi2GetReal", self.t)?;
        Ok((y[0], y[1]))
    }
    fn set_controller_inputs(&mut self, u: &ControllerInputs) -> Result<(), String> {
        let reals = [u.omega_R_op, u.omega_1, u.m_1, u.M_max_op];
        let s = self.ctrl.set_real(&self.vrs.ctrl_real, &reals);
        check(s, "controller fmi2SetReal", self.t)?;
        let bools = [u.autotune as i32, u.bit_on_bottom as i32];
        let s = self.ctrl.set_boolean(&self.vrs.ctrl_bool, &bools);
        check(s, "controller fmi2SetBoolean", self.t)
    }
    fn command(&mut self) -> Result<f64, String> {
        let mut m = [0.0];
        let s = self.ctrl.get_real(&self.vrs.ctrl_out, &mut m);
        check(s, "controller fmi2GetReal", self.t)?;
        Ok(m[0])
    }
    fn set_plant_inputs(&mut self, m_1R: f64, WoB: f64) -> Result<(), String> {
        let s = self.plant.set_real(&self.vrs.plant_in, &[m_1R, WoB]);
        check(s, "plant fmi2SetReal", self.t)
    }
    fn step_controller(&mut self, t: f64, h: f64) -> Result<(), String> {
        check(self.ctrl.do_step(t, h), "controller fmi2DoStep", t)
    }
    fn step_plant(&mut self, t: f64, h: f64) -> Result<(), String> {
        check(self.plant.do_step(t, h), "plant fmi2DoStep", t)
    }
}
