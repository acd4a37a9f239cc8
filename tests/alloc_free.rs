//! The hot paths are allocation-free: no heap allocation inside `fmi2DoStep`, nor in
//! the `fmi2SetReal` / `fmi2GetReal` / `fmi2GetInteger` / `fmi2GetBoolean` calls a master makes
//! every step, for either FMU.
//!
//! A counting `#[global_allocator]` sees every allocation of this test binary. It cannot see
//! inside a dlopen'ed `.so` (that has its own allocator binding), so the FMUs are driven
//! in-process through the same generic entry points the `.so` exports
//! (`drillstring::fmi2::api::*` over the FMU model types, the harness's `InProcess`): the code
//! under test is the code `export_fmi2!` wraps. Counting is per thread (the test harness
//! runs tests in parallel).
#![allow(non_snake_case)]

use drillstring::fmi2::api;
use drillstring::fmus::controller::ControllerFmu;
use drillstring::fmus::plant::PlantFmu;
use harness::{vr, CApiLoop, InProcess, Operator, Scheme, Slave};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::PI;

struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

fn note() {
    // `try_with`: the thread-locals may already be gone while a thread shuts down
    let _ = ARMED.try_with(|a| {
        if a.get() {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        }
    });
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(p, l, n) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> u64 {
    COUNT.with(|c| c.set(0));
    ARMED.with(|a| a.set(true));
    f();
    ARMED.with(|a| a.set(false));
    COUNT.with(|c| c.get())
}

/// Closed loop of S2 (60 rpm, WoB ramped to 15 t over 20 s) and, from `t_stop`, an
/// operator stop (`omega_R_op = 0`: the back-spin path of design §6), on the harness's loop
/// over the api functions ([`CApiLoop`] of two [`InProcess`] instances, Jacobi); the master's
/// work between steps (the exchange and reading the recorded outputs of every type) is
/// included in the counted region. Returns the number of allocations during the `n` steps
/// (after a short warm-up outside the counted region) and the bit speed at the end.
fn closed_loop(
    mode: i32,
    plant_ints: &[(&str, i32)],
    plant_reals: &[(&str, f64)],
    ctrl_reals: &[(&str, f64)],
    h: f64,
    t_end: f64,
    t_stop: f64,
) -> (u64, f64) {
    let w = 2.0 * PI;
    let mut pr = vec![("omega_init", w)];
    pr.extend_from_slice(plant_reals);
    let plant = InProcess::<PlantFmu>::initialized(&pr, plant_ints, Some(120.0));
    let ctrl = InProcess::<ControllerFmu>::initialized(ctrl_reals, &[("mode", mode)], Some(120.0));
    let mut cl = CApiLoop::new(plant, ctrl, h, Scheme::Jacobi);
    let p_rec = [vr::<PlantFmu>("omega_2"), vr::<PlantFmu>("m")];
    let p_stuck = [vr::<PlantFmu>("bit_stuck")];
    let c_rec = [vr::<ControllerFmu>("m_hat")];
    let c_ints = [
        vr::<ControllerFmu>("backspin_state"),
        vr::<ControllerFmu>("autotune_state"),
    ];
    let n = (t_end / h).round() as usize;
    let mut y = [0.0; 2];
    let mut u = [0.0; 1];
    let mut ints = [0i32; 2];
    let mut stuck = [0i32];
    let mut step = |cl: &mut CApiLoop<InProcess<PlantFmu>, InProcess<ControllerFmu>>| {
        let t = cl.t;
        assert_eq!(cl.plant.get_real(&p_rec, &mut y), api::OK);
        assert_eq!(cl.plant.get_boolean(&p_stuck, &mut stuck), api::OK);
        assert_eq!(cl.ctrl.get_real(&c_rec, &mut u), api::OK);
        assert_eq!(cl.ctrl.get_integer(&c_ints, &mut ints), api::OK);
        let op = Operator {
            omega_R_op: if t >= t_stop { 0.0 } else { w },
            WoB: (15.0 * t / 20.0).min(15.0),
            ..Operator::default()
        };
        if let Err(e) = cl.step(&op) {
            panic!("{e}");
        }
    };
    let warm = 10;
    for _ in 0..warm {
        step(&mut cl);
    }
    let count = allocations(|| {
        for _ in warm..n {
            step(&mut cl);
        }
    });
    assert_eq!(cl.plant.get_real(&p_rec, &mut y), api::OK);
    (count, y[0])
}

#[test]
fn the_counter_sees_allocations() {
    // the proof below is only worth something if the counter can fail it
    let n = allocations(|| {
        let v: Vec<f64> = std::hint::black_box(vec![1.0; 16]);
        std::hint::black_box(&v);
    });
    assert!(n >= 1, "counter saw {n} allocations");
    // and a refused call (which formats and logs a message) is seen too
    let plant = InProcess::<PlantFmu>::initialized(&[], &[], Some(120.0));
    let n = allocations(|| {
        // SAFETY: live instance; a wrong communication point is refused with a message
        let s = unsafe { api::do_step::<PlantFmu>(plant.comp, 5.0, 0.005, 1) };
        assert_eq!(s, api::ERROR);
    });
    assert!(n >= 1, "an error message allocates: counter saw {n}");
}

#[test]
fn default_rig_closed_loop_does_not_allocate_in_any_mode() {
    for mode in 0..=5 {
        let (n, omega_2) = closed_loop(mode, &[], &[], &[], 0.005, 45.0, 35.0);
        assert!(omega_2.is_finite());
        assert_eq!(
            n, 0,
            "mode {mode}: {n} heap allocations in the stepping loop"
        );
    }
}

#[test]
fn other_rigs_and_steps_do_not_allocate() {
    // 1000 m and 5000 m strings, other J_1; controller sample time 2 ms inside
    // 5 ms steps and 10 ms samples over 1 ms steps (sub-sampling / holding paths)
    type Params<'a> = &'a [(&'a str, f64)];
    let cases: [(Params, Params, f64); 3] = [
        (
            &[("l_dp", 1000.0), ("J_1", 2400.0)],
            &[("l_dp", 1000.0), ("J_1", 2400.0), ("T", 0.002)],
            0.005,
        ),
        (&[("l_dp", 5000.0)], &[("l_dp", 5000.0), ("T", 0.01)], 0.001),
        (&[("J_1", 3600.0)], &[("J_1", 3600.0)], 0.02),
    ];
    for (pr, cr, h) in cases {
        let (n, omega_2) = closed_loop(1, &[], pr, cr, h, 30.0, 25.0);
        assert!(omega_2.is_finite());
        assert_eq!(
            n, 0,
            "{pr:?} h = {h}: {n} heap allocations in the stepping loop"
        );
    }
}

#[test]
fn damping_models_and_wall_contact_do_not_allocate() {
    // design §1.2, 1.7: each damping model, with wall contact and the viscous off-bottom
    // torque, at the default step and at 2.5 ms steps (internal step 0.83 ms)
    let wall: &[(&str, f64)] = &[("w_side", 150.0), ("c_off", 300.0)];
    for model in 0..4 {
        for h in [0.005, 0.0025] {
            let (n, omega_2) =
                closed_loop(1, &[("damping_model", model)], wall, &[], h, 30.0, 25.0);
            assert!(omega_2.is_finite());
            assert_eq!(
                n, 0,
                "damping_model {model}, h = {h}: {n} heap allocations in the stepping loop"
            );
        }
    }
}

#[test]
fn autotune_state_changes_do_not_allocate() {
    // the auto-tuner's state changes queue a log event; with logging off nothing is formatted
    let ctrl = InProcess::<ControllerFmu>::initialized(&[], &[("mode", 1)], Some(120.0));
    let c_in = [
        vr::<ControllerFmu>("omega_R_op"),
        vr::<ControllerFmu>("omega_1"),
    ];
    let at = [vr::<ControllerFmu>("autotune")];
    let state = [vr::<ControllerFmu>("autotune_state")];
    let mut s = [0i32];
    let h = 0.005;
    let mut seen = Vec::with_capacity(4000);
    let n = allocations(|| {
        for k in 0..4000 {
            let t = k as f64 * h;
            assert_eq!(ctrl.set_real(&c_in, &[2.0, 2.0]), api::OK);
            let on: i32 = (k >= 100) as i32;
            // SAFETY: live instance, one Boolean
            let st = unsafe { api::set_boolean::<ControllerFmu>(ctrl.comp, at.as_ptr(), 1, &on) };
            assert_eq!(st, api::OK);
            assert_eq!(ctrl.do_step(t, h), api::OK, "doStep at {t}");
            assert_eq!(ctrl.get_integer(&state, &mut s), api::OK);
            if seen.len() < seen.capacity() {
                seen.push(s[0]);
            }
        }
    });
    assert!(
        seen.iter().any(|&x| x != 0),
        "the auto-tuner never left idle"
    );
    assert_eq!(
        n, 0,
        "{n} heap allocations while the auto-tuner changed state"
    );
}
