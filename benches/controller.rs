//! Controller cost: ns per controller sample in-process and ns per
//! `fmi2DoStep` of one sample through the C API of the packaged `.so` (dlopen'ed by the `fmi`
//! crate, which calls the symbol through a function pointer and converts the status).
//!
//! - `controller/sample_s2`: mode 1 `Controller::sample` (estimator, PI_m, supervisor /
//!   back-spin logic and whatever else `sample` runs), replaying the 12 000 inputs the
//!   controller saw in the S2 closed loop into a fresh controller: the exact closed-loop
//!   trajectory (stick-slip transient, ramp, steady drilling). Per sample = median / 12 000.
//! - `controller/sample_steady`: one sample at a steady drilling point, repeated.
//! - `controller_fmu/fmi2DoStep`: one `fmi2DoStep(t, T)` of the real `.so` (one sample).
//! - `controller_fmu/exchange`: what a master does per sample: `fmi2SetReal` of `omega_1`,
//!   `m_1`, `fmi2DoStep`, `fmi2GetReal` of `m_1R` (inputs from the S2 trace).
//! - `controller_api/fmi2DoStep`: the same generic entry point called in-process
//!   (`drillstring::fmi2::api::do_step`), without the dlopen indirection.
#![allow(non_snake_case)]

mod common;

use common::*;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use drillstring::control::controller::{Controller, ControllerInputs, ControllerParams};
use drillstring::fmi2::api;
use drillstring::fmi2::instance::Instance;
use drillstring::fmi2::state_machine::Func;
use drillstring::fmi2::types as sys;
use drillstring::fmi2::Fmi2Model;
use drillstring::fmus::controller::ControllerFmu;
use fmi::fmi2::instance::{CoSimulation, Common};
use std::hint::black_box;

fn params() -> ControllerParams {
    ControllerParams {
        T: H,
        ..ControllerParams::default()
    }
}

fn bench_sample(c: &mut Criterion) {
    let tr = s2_trace();
    let n = tr.ctrl.len();
    let fresh = Controller::new(&params()).expect("controller");
    let mut g = c.benchmark_group("controller");
    g.throughput(Throughput::Elements(n as u64));
    g.sample_size(20);
    g.bench_function("sample_s2", |b| {
        b.iter_batched_ref(
            || fresh.clone(),
            |ctrl| {
                let mut acc = 0.0;
                for u in &tr.ctrl {
                    acc += ctrl.sample(black_box(u)).m_1R;
                }
                black_box(acc)
            },
            BatchSize::LargeInput,
        )
    });
    g.throughput(Throughput::Elements(1));
    g.sample_size(100);
    // steady drilling: the state the S2 run ends in
    let mut ctrl = fresh.clone();
    for u in &tr.ctrl {
        ctrl.sample(u);
    }
    let u = *tr.ctrl.last().expect("trace");
    g.bench_function("sample_steady", |b| {
        b.iter(|| black_box(ctrl.sample(black_box(&u)).m_1R))
    });
    g.finish();
    write_meta("controller", &[("samples_per_s2_run", n as f64), ("T", H)]);
}

fn bench_fmu(c: &mut Criterion) {
    let tr = s2_trace();
    let imp = import("DrillStringController");
    let (vr_w1, vr_m1, vr_m1R, vr_op) = (
        vr(&imp, "omega_1"),
        vr(&imp, "m_1"),
        vr(&imp, "m_1R"),
        vr(&imp, "omega_R_op"),
    );
    let mut g = c.benchmark_group("controller_fmu");
    g.throughput(Throughput::Elements(1));
    {
        // no stop time: criterion decides how many steps are taken
        let mut inst = start(&imp, "bench", None, &[("T", H)], &[("mode", 1)]);
        let u = tr.ctrl.last().expect("trace");
        inst.set_real(&[vr_op, vr_w1, vr_m1], &[u.omega_R_op, u.omega_1, u.m_1])
            .expect("set");
        let mut k: u64 = 0;
        g.bench_function("fmi2DoStep", |b| {
            b.iter(|| {
                let t = k as f64 * H;
                k += 1;
                black_box(inst.do_step(black_box(t), H, true)).expect("doStep");
            })
        });
    }
    {
        let mut inst = start(&imp, "bench", None, &[("T", H)], &[("mode", 1)]);
        inst.set_real(&[vr_op], &[OMEGA_OP]).expect("set");
        let mut k: u64 = 0;
        let n = tr.ctrl.len();
        g.bench_function("exchange", |b| {
            b.iter(|| {
                let u = &tr.ctrl[(k as usize) % n];
                let t = k as f64 * H;
                k += 1;
                inst.set_real(&[vr_w1, vr_m1], &[u.omega_1, u.m_1])
                    .expect("set");
                inst.do_step(t, H, true).expect("doStep");
                let mut y = [0.0];
                inst.get_real(&[vr_m1R], &mut y).expect("get");
                black_box(y[0])
            })
        });
    }
    g.finish();
}

/// A logger for in-process instances (logging is off, so it is never called).
fn callbacks() -> sys::fmi2CallbackFunctions {
    sys::fmi2CallbackFunctions {
        logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

/// Value reference of `name` in the controller's variable table (position = reference).
fn api_vr(name: &str) -> u32 {
    ControllerFmu::variables()
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}")) as u32
}

fn bench_api(c: &mut Criterion) {
    let cb = callbacks();
    let guid =
        std::ffi::CString::new(drillstring::fmi2::xml::guid::<ControllerFmu>()).expect("guid");
    let mut g = c.benchmark_group("controller_api");
    g.throughput(Throughput::Elements(1));
    // SAFETY: valid strings and callbacks that outlive the instance, freed at the end.
    unsafe {
        let comp = api::instantiate::<ControllerFmu>(
            c"bench".as_ptr(),
            sys::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            c"".as_ptr(),
            &cb,
            0,
            0,
        );
        assert!(!comp.is_null(), "instantiate");
        assert_eq!(
            api::setup_experiment::<ControllerFmu>(comp, 0, 0.0, 0.0, 0, 0.0),
            api::OK
        );
        type I = Instance<ControllerFmu>;
        let init = api::simple::<ControllerFmu>(
            comp,
            Func::EnterInitializationMode,
            I::enter_initialization_mode,
        );
        assert_eq!(init, api::OK);
        let exit = api::simple::<ControllerFmu>(
            comp,
            Func::ExitInitializationMode,
            I::exit_initialization_mode,
        );
        assert_eq!(exit, api::OK);
        let u = ControllerInputs {
            omega_R_op: OMEGA_OP,
            omega_1: OMEGA_OP,
            ..Default::default()
        };
        let vrs = [api_vr("omega_R_op"), api_vr("omega_1")];
        let vals = [u.omega_R_op, u.omega_1];
        assert_eq!(
            api::set_real::<ControllerFmu>(comp, vrs.as_ptr(), 2, vals.as_ptr()),
            api::OK
        );
        let mut k: u64 = 0;
        g.bench_function("fmi2DoStep", |b| {
            b.iter(|| {
                let t = k as f64 * H;
                k += 1;
                assert_eq!(
                    api::do_step::<ControllerFmu>(comp, black_box(t), H, 1),
                    api::OK
                );
            })
        });
        api::free_instance::<ControllerFmu>(comp);
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = criterion();
    targets = bench_sample, bench_fmu, bench_api
}
criterion_main!(benches);
