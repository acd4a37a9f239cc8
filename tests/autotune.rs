//! The auto-tuner (design §7.2) in closed loop with the distributed plant: the
//! identification for several lengths, S3, failures, cancel and timeout, state round trip.
//! The controller and the plant are coupled by the harness's [`Rig`](harness::Rig) as the
//! exact ZOH loop (Gauss-Seidel: the command of a sample held over it).
#![allow(non_snake_case)]

use drillstring::control::autotune::*;
use drillstring::control::controller::{Controller, ControllerInputs, ControllerParams};
use drillstring::control::design::TwoMass;
use drillstring::geometry::Geometry;
use drillstring::plant::{modal_two_mass, PlantParams};
use drillstring::state_io::{StateReader, StateWriter};
use harness::{Operator, Scheme};
use std::f64::consts::PI;

/// The harness's loop with the driller's inputs held between samples and the counts of
/// experiment (b).
struct Rig {
    cl: harness::Rig,
    /// the driller's inputs, held until changed
    u: Operator,
    /// what the controller sampled last
    last_u: ControllerInputs,
    t: f64,
    /// samples of experiment (b), and those with the plant's bit stuck
    samples_b: u64,
    stuck_b: u64,
    /// the auto-tuner's states in the order they were entered
    states: Vec<AutotuneState>,
}

impl Rig {
    fn new(l_plant: f64, l_ctrl: f64, omega_0: f64) -> Rig {
        let pp = PlantParams {
            geometry: Geometry::with_drill_pipe_length(l_plant),
            omega_init: omega_0,
            ..Default::default()
        };
        let cp = ControllerParams {
            geometry: Geometry::with_drill_pipe_length(l_ctrl),
            ..Default::default()
        };
        Rig::with(&pp, &cp)
    }

    /// The loop of these parameters, the driller asking for the plant's initial speed.
    fn with(pp: &PlantParams, cp: &ControllerParams) -> Rig {
        let u = Operator {
            omega_R_op: pp.omega_init,
            ..Default::default()
        };
        Rig {
            cl: harness::Rig::new(pp, cp, Scheme::GaussSeidel).unwrap(),
            last_u: ControllerInputs {
                omega_R_op: pp.omega_init,
                ..Default::default()
            },
            u,
            t: 0.0,
            samples_b: 0,
            stuck_b: 0,
            states: vec![AutotuneState::Idle],
        }
    }

    fn step(&mut self) {
        self.last_u = harness::Rig::controller_inputs(&self.cl.plant.outputs(), &self.u);
        // the controller's sample time, as it runs now
        self.cl.h = self.cl.ctrl.params().T;
        self.cl.step(&self.u);
        self.t += self.cl.h;
        if self.cl.ctrl.autotuner().state() == AutotuneState::IdentifyingOmega01 {
            self.samples_b += 1;
            self.stuck_b += u64::from(self.cl.plant.outputs().bit_stuck);
        }
        let s = self.cl.ctrl.autotuner().state();
        if self.states.last() != Some(&s) {
            self.states.push(s);
        }
    }
}

/// The driller of docs/autotune.md: off bottom at `omega_0`, presses `autotune`; on
/// state 2 stops rotation, waits until the string is at rest, puts the bit on bottom
/// with `WoB_b`. Returns the final state and the time.
fn drive_procedure(rig: &mut Rig, WoB_b: f64, t_max: f64) -> (AutotuneState, f64) {
    let t_press = rig.t + 1.0;
    let mut t_stop: Option<f64> = None;
    while rig.t < t_max {
        rig.u.autotune = rig.t >= t_press;
        let s = rig.cl.ctrl.autotuner().state();
        match s {
            AutotuneState::Done | AutotuneState::Failed if rig.t > t_press => return (s, rig.t),
            AutotuneState::WaitingBitOnBottom => {
                rig.u.omega_R_op = 0.0;
                let ts = *t_stop.get_or_insert(rig.t);
                let y = rig.cl.plant.outputs();
                if rig.t - ts > 5.0 && y.omega_2.abs() < 0.02 && y.omega_1.abs() < 0.01 {
                    rig.u.WoB = WoB_b;
                    rig.u.bit_on_bottom = true;
                }
            }
            AutotuneState::WaitingBitOffBottom => {
                rig.u.WoB = 0.0;
                rig.u.bit_on_bottom = false;
            }
            AutotuneState::IdentifyingJ1 if rig.t > t_press + 1.0 => {
                // the J_1 step: start rotation (the reference the experiments run at)
                rig.u.omega_R_op = 2.0 * PI;
            }
            _ => {}
        }
        rig.step();
    }
    (rig.cl.ctrl.autotuner().state(), rig.t)
}

/// design §9 S2/S3 drilling: off bottom at 60 rpm for 30 s, WoB ramped 0 -> 15 t over 20 s,
/// held 40 s; stick-slip severity `(max - min) / (2 mean)` of `omega_2` over the last 20 s.
fn drilling_sss_at(rig: &mut Rig, omega_R: f64, WoB_max: f64) -> f64 {
    rig.u.omega_R_op = omega_R;
    rig.u.bit_on_bottom = false;
    rig.u.WoB = 0.0;
    let t0 = rig.t;
    let (mut lo, mut hi, mut sum, mut n) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0u64);
    while rig.t < t0 + 90.0 {
        let tr = rig.t - t0;
        rig.u.WoB = WoB_max * ((tr - 30.0) / 20.0).clamp(0.0, 1.0);
        rig.u.bit_on_bottom = tr >= 30.0;
        rig.step();
        if rig.t - t0 >= 70.0 {
            let w = rig.cl.plant.outputs().omega_2;
            lo = lo.min(w);
            hi = hi.max(w);
            sum += w;
            n += 1;
        }
    }
    (hi - lo) / (2.0 * sum / n as f64)
}

/// Off-bottom speed step +1 rad/s from 60 rpm (design §9 S1): first-mode damping ratio from
/// the log decrement of the bit-speed error over up to 4 half periods after its largest
/// extremum; 1.0 when there is no second extremum to measure (no overshoot).
fn step_damping(rig: &mut Rig) -> f64 {
    rig.u.bit_on_bottom = false;
    rig.u.WoB = 0.0;
    rig.u.omega_R_op = 2.0 * PI;
    let t0 = rig.t;
    while rig.t < t0 + 20.0 {
        rig.step();
    }
    rig.u.omega_R_op = 2.0 * PI + 1.0;
    let mut y = Vec::new();
    while rig.t < t0 + 80.0 {
        rig.step();
        y.push(rig.cl.plant.outputs().omega_2 - rig.u.omega_R_op);
    }
    let mut ext = Vec::new();
    for i in 1..y.len() - 1 {
        if (y[i] - y[i - 1]) * (y[i + 1] - y[i]) < 0.0 {
            ext.push(y[i].abs());
        }
    }
    let peak = ext.iter().cloned().fold(0.0, f64::max);
    let i0 = ext.iter().position(|&v| v == peak).unwrap();
    let n = (ext.len() - i0 - 1).min(4);
    if n == 0 || ext[i0 + n] < 1e-4 * peak {
        return 1.0;
    }
    let d = (ext[i0] / ext[i0 + n]).ln() / n as f64;
    d / (PI * PI + d * d).sqrt()
}

/// design §7.3 on the distributed plant: strings of 1000, 3000 and 5000 m, controller
/// geometry right or wrong; identified frequencies within 1 % of the plant's lumped-chain
/// eigenfrequencies, `c_hat` within 5 % and `J_2_hat` within 10 % of the modal two-mass
/// equivalent; each experiment under 10 periods of the mode it identifies.
#[test]
fn identifies_the_plant_for_several_lengths() {
    for (l_plant, l_ctrl) in [
        (1000.0, 1000.0),
        (1000.0, 3000.0),
        (3000.0, 3000.0),
        (3000.0, 1000.0),
        (5000.0, 5000.0),
        (5000.0, 3000.0),
    ] {
        let mut rig = Rig::new(l_plant, l_ctrl, 2.0 * PI);
        let (s, t_end) = drive_procedure(&mut rig, 5.0, 900.0);
        let at = rig.cl.ctrl.autotuner();
        assert_eq!(
            s,
            AutotuneState::Done,
            "{l_plant}/{l_ctrl}: {:?}",
            at.failure()
        );
        let nf = rig.cl.plant.natural_frequencies();
        let (c, J_2) = modal_two_mass(&nf, rig.cl.plant.params().J_1);
        let (w01, w02) = at.identified();
        let (w01, w02) = (w01.unwrap(), w02.unwrap());
        let o = *rig.cl.ctrl.outputs();
        let [d_a, d_b] = at.durations();
        let (p_a, p_b) = (2.0 * PI / nf.Omega_02, 2.0 * PI / nf.Omega_01);
        eprintln!(
            "plant {l_plant} m, controller {l_ctrl} m: done at {t_end:.1} s; \
             Omega_01 {w01:.4} vs {:.4} ({:+.3} %), Omega_02 {w02:.4} vs {:.4} ({:+.3} %); \
             c_hat {:.1} vs {c:.1} ({:+.2} %), J_2_hat {:.1} vs {J_2:.1} ({:+.2} %); \
             (a) {d_a:.1} s = {:.1} periods, (b) {d_b:.1} s = {:.1} periods; \
             bit stuck in {}/{} samples of (b)",
            nf.Omega_01,
            100.0 * (w01 / nf.Omega_01 - 1.0),
            nf.Omega_02,
            100.0 * (w02 / nf.Omega_02 - 1.0),
            o.c_hat,
            100.0 * (o.c_hat / c - 1.0),
            o.J_2_hat,
            100.0 * (o.J_2_hat / J_2 - 1.0),
            d_a / p_a,
            d_b / p_b,
            rig.stuck_b,
            rig.samples_b,
        );
        assert!((w01 / nf.Omega_01 - 1.0).abs() < 0.01);
        assert!((w02 / nf.Omega_02 - 1.0).abs() < 0.01);
        assert!((o.c_hat / c - 1.0).abs() < 0.05);
        assert!((o.J_2_hat / J_2 - 1.0).abs() < 0.10);
        // the new tuning is in use
        assert_eq!(
            *rig.cl.ctrl.design(),
            TwoMass::from_frequencies(3000.0, w01, w02)
        );
        assert!(d_a < 10.0 * p_a && d_b < 10.0 * p_b, "{d_a} {d_b}");
        // the plant held the bit by static friction during all of (b)
        assert!(rig.samples_b > 0 && rig.stuck_b == rig.samples_b);
    }
}

/// design §7.2: started off bottom at rest, the procedure begins with the J_1
/// identification (state 6) at the driller's start of rotation, so the frequency
/// experiments and `c = J_1 Omega_01^2` use the drive's inertia. The controller's `J_1` is
/// 30 % low (a torque constant of 1.4 on the nameplate inertia has the same effect; 30 %
/// high, PI_m without the identification cannot hold the motor still for (b)); without the
/// step `c_hat` is 30 % low with it.
#[test]
fn the_procedure_begins_with_the_J_1_identification() {
    let run = |identify: bool| {
        let pp = PlantParams::default();
        let mut cp = ControllerParams {
            J_1: 0.7 * pp.J_1,
            ..Default::default()
        };
        cp.identify.enabled = identify;
        let mut rig = Rig::with(&pp, &cp);
        drive_procedure(&mut rig, 5.0, 900.0);
        let states = rig.states.clone();
        let nf = rig.cl.plant.natural_frequencies();
        let (c, _) = modal_two_mass(&nf, pp.J_1);
        let o = *rig.cl.ctrl.outputs();
        eprintln!(
            "identify_J_1 {identify}: states {states:?}, J_1 in use {:.0} (plant {}), \
             c_hat {:.1} vs modal {c:.1} ({:+.1} %), J_1_ident {}",
            o.J_1_hat,
            pp.J_1,
            o.c_hat,
            100.0 * (o.c_hat / c - 1.0),
            o.J_1_ident
        );
        (states, o, c)
    };
    let (states, o, c) = run(true);
    assert_eq!(
        &states[..3],
        &[
            AutotuneState::Idle,
            AutotuneState::IdentifyingJ1,
            AutotuneState::WaitingBitOffBottom
        ]
    );
    assert_eq!(*states.last().unwrap(), AutotuneState::Done);
    assert!(
        (o.J_1_hat / 3000.0 - 1.0).abs() < 0.02,
        "J_1 in use {}",
        o.J_1_hat
    );
    assert!(
        (o.c_hat / c - 1.0).abs() < 0.05,
        "c_hat {} against {c}",
        o.c_hat
    );
    // without the step the procedure runs as before and c carries the inertia's error
    let (states, o, c) = run(false);
    assert!(!states.contains(&AutotuneState::IdentifyingJ1));
    assert_eq!(*states.last().unwrap(), AutotuneState::Done);
    assert!(o.c_hat / c - 1.0 < -0.25, "c_hat {} against {c}", o.c_hat);
}

/// design §10.3 after §7.2: a procedure run while rotating (no J_1 step) with the
/// controller's `J_1` 30 % low leaves `c = J_1 Omega_01^2` 30 % low; the identification at
/// the driller's next start from rest then recomputes `c` and `J_2` from the identified
/// frequencies with the drive's inertia.
#[test]
fn a_later_identification_corrects_the_auto_tuned_stiffness() {
    let pp = PlantParams {
        omega_init: 2.0 * PI,
        ..Default::default()
    };
    let cp = ControllerParams {
        J_1: 0.7 * pp.J_1,
        ..Default::default()
    };
    let mut rig = Rig::with(&pp, &cp);
    let (s, _) = drive_procedure(&mut rig, 5.0, 900.0);
    assert_eq!(s, AutotuneState::Done);
    let nf = rig.cl.plant.natural_frequencies();
    let (c, _) = modal_two_mass(&nf, pp.J_1);
    let (w01, w02) = rig.cl.ctrl.autotuner().identified();
    let c_tuned = rig.cl.ctrl.outputs().c_hat;
    // lift off, release the autotune button, let the string come to rest, start again
    rig.u.autotune = false;
    rig.u.WoB = 0.0;
    rig.u.bit_on_bottom = false;
    rig.u.omega_R_op = 0.0;
    let t0 = rig.t;
    while rig.t < t0 + 40.0 {
        rig.step();
    }
    rig.u.omega_R_op = 2.0 * PI;
    while rig.t < t0 + 60.0 {
        rig.step();
    }
    let o = *rig.cl.ctrl.outputs();
    let d = *rig.cl.ctrl.design();
    eprintln!(
        "auto-tuned c_hat {c_tuned:.1} ({:+.1} %), after the identification (J_1_ident {}, \
         J_1 in use {:.0}): c {:.1} ({:+.1} %) vs modal {c:.1}",
        100.0 * (c_tuned / c - 1.0),
        o.J_1_ident,
        o.J_1_hat,
        d.c,
        100.0 * (d.c / c - 1.0)
    );
    assert!(c_tuned / c - 1.0 < -0.25);
    assert_eq!(o.J_1_ident, 1);
    assert!((d.c / c - 1.0).abs() < 0.05, "c {} against {c}", d.c);
    // the identified frequencies stay
    assert!((d.Omega_01() / w01.unwrap() - 1.0).abs() < 1e-9);
    assert!((d.Omega_02() / w02.unwrap() - 1.0).abs() < 1e-9);
}

/// design §9 S3: 1000 m assumed, 3000 m real. The geometry tuning damps the first mode
/// poorly and leaves stick-slip at 40 rpm / 10 t; after auto-tuning the drilling scenario
/// (60 rpm, WoB ramp to 15 t) has SSS < 0.05, the first mode is well damped and the
/// 40 rpm / 10 t stick-slip is gone.
#[test]
fn s3_autotuning_from_a_wrong_geometry() {
    let w60 = 2.0 * PI;
    let w40 = 40.0 * PI / 30.0;
    let tuned = |omega_0: f64| {
        let mut rig = Rig::new(3000.0, 1000.0, omega_0);
        let (s, _) = drive_procedure(&mut rig, 5.0, 900.0);
        assert_eq!(s, AutotuneState::Done);
        rig
    };
    let zeta_0 = step_damping(&mut Rig::new(3000.0, 1000.0, w60));
    let sss_0 = drilling_sss_at(&mut Rig::new(3000.0, 1000.0, w60), w60, 15.0);
    let sss40_0 = drilling_sss_at(&mut Rig::new(3000.0, 1000.0, w40), w40, 10.0);
    let zeta_1 = step_damping(&mut tuned(w60));
    let sss_1 = drilling_sss_at(&mut tuned(w60), w60, 15.0);
    let sss40_1 = drilling_sss_at(&mut tuned(w40), w40, 10.0);
    eprintln!(
        "S3 (1000 m assumed, 3000 m real): first-mode damping {zeta_0:.3} -> {zeta_1:.3} \
         (1.0 = no overshoot to measure); SSS 60 rpm/15 t {sss_0:.3} -> {sss_1:.3}; \
         SSS 40 rpm/10 t {sss40_0:.3} -> {sss40_1:.3}"
    );
    assert!(zeta_0 < 0.35, "initial tuning should damp poorly: {zeta_0}");
    assert!(zeta_1 > 0.6, "{zeta_1}");
    assert!(sss_1 < 0.05, "{sss_1}");
    assert!(
        sss40_0 > 0.5,
        "initial tuning should stick-slip at 40 rpm: {sss40_0}"
    );
    assert!(sss40_1 < 0.05, "{sss40_1}");
}

/// Failures keep the old tuning and say why: the driller claims "on bottom" without
/// weight (free bit). With very little weight (0.02 t: `M_S` 17 N.m against a ~100 N.m
/// swing) the bit slips until friction has taken the swing below `M_S`; then it is held
/// and the run may finish: either way no wrong model is accepted.
#[test]
fn bit_not_held_fails_and_keeps_the_old_tuning() {
    for WoB in [0.0, 0.02] {
        let mut rig = Rig::new(3000.0, 1000.0, 2.0 * PI);
        let (design, gains) = (*rig.cl.ctrl.design(), *rig.cl.ctrl.gains());
        let (s, _) = drive_procedure(&mut rig, WoB, 900.0);
        let f = rig.cl.ctrl.autotune_failure();
        eprintln!(
            "WoB {WoB} t: {s:?} {f:?} ({}), bit stuck {}/{} samples, Omega_01 {:?}",
            f.map_or("", |f| f.reason()),
            rig.stuck_b,
            rig.samples_b,
            rig.cl.ctrl.autotuner().identified().0
        );
        if WoB == 0.0 || s == AutotuneState::Failed {
            assert_eq!(s, AutotuneState::Failed);
            assert_eq!(f, Some(AutotuneFailure::BitNotHeld));
            assert_eq!(rig.cl.ctrl.outputs().autotune_state, -1);
            assert_eq!(*rig.cl.ctrl.design(), design);
            assert_eq!(*rig.cl.ctrl.gains(), gains);
            assert_eq!(rig.cl.ctrl.outputs().c_hat, design.c);
            // the speed loop is back: the string is stopped again
            for _ in 0..4000 {
                rig.step();
            }
            assert!(rig.cl.plant.outputs().omega_1.abs() < 0.05);
        } else {
            assert_eq!(s, AutotuneState::Done);
            let W01 = rig.cl.plant.natural_frequencies().Omega_01;
            let w01 = rig.cl.ctrl.autotuner().identified().0.unwrap();
            // the slipping start biases the estimate (+0.97 % measured): not the held-bit
            // accuracy of 1 % asserted above, but no gross error either
            assert!((w01 / W01 - 1.0).abs() < 0.02, "{w01} vs {W01}");
        }
    }
}

#[test]
fn second_press_cancels_and_no_oscillation_times_out() {
    let mut rig = Rig::new(3000.0, 3000.0, 2.0 * PI);
    let gains = *rig.cl.ctrl.gains();
    rig.u.autotune = true;
    for _ in 0..2000 {
        rig.step();
    }
    assert_eq!(rig.cl.ctrl.outputs().autotune_state, 1);
    assert_ne!(*rig.cl.ctrl.gains(), gains, "stiff PI during (a)");
    rig.u.autotune = false;
    rig.step();
    rig.u.autotune = true;
    rig.step();
    assert_eq!(rig.cl.ctrl.autotuner().state(), AutotuneState::Idle);
    assert_eq!(*rig.cl.ctrl.gains(), gains);
    // a signal without oscillation: (a) times out after timeout_periods
    let model = TwoMass::from_geometry(&Geometry::default(), 3000.0);
    let mut at = Autotuner::new(&AutotuneConfig::default(), 0.005).unwrap();
    let mut u = AutotuneInputs {
        autotune: true,
        bit_on_bottom: false,
        omega_R_op: 5.0,
        omega_1: 5.0,
        m_hat: 0.0,
        m_1R_last: 0.0,
        identify_J_1: false,
        J_1_running: false,
    };
    let mut n = 0u64;
    while at.state() != AutotuneState::Failed && n < 1_000_000 {
        u.m_hat = 1e-3 * ((n * 7919) % 13) as f64; // small aperiodic ripple
        at.step(&u, &model);
        n += 1;
    }
    let t = n as f64 * 0.005;
    eprintln!("no oscillation: {:?} after {t:.1} s", at.failure());
    assert_eq!(at.failure(), Some(AutotuneFailure::NoOscillationOmega02));
    let limit = 30.0 * 2.0 * PI / model.Omega_02();
    assert!(t > limit && t < limit + 5.0, "{t} vs {limit}");
}

/// State written during each experiment restores into a fresh controller and the run
/// continues bit-identically (design §8 state serialization).
#[test]
fn state_round_trip_during_the_experiments() {
    for at_state in [
        AutotuneState::IdentifyingOmega02,
        AutotuneState::IdentifyingOmega01,
    ] {
        let mut rig = Rig::new(3000.0, 1000.0, 2.0 * PI);
        rig.u.autotune = true;
        // reach the middle of the experiment
        let mut k = 0;
        loop {
            let s = rig.cl.ctrl.autotuner().state();
            if s == at_state {
                k += 1;
                if k == 3000 {
                    break;
                }
            }
            if s == AutotuneState::WaitingBitOnBottom {
                rig.u.omega_R_op = 0.0;
                if rig.cl.plant.outputs().omega_1.abs() < 0.01 {
                    rig.u.WoB = 5.0;
                    rig.u.bit_on_bottom = true;
                }
            }
            rig.step();
        }
        let mut w = StateWriter::default();
        rig.cl.ctrl.write_state(&mut w);
        let mut c2 = Controller::new(rig.cl.ctrl.params()).unwrap();
        let mut r = StateReader::new(&w.bytes);
        c2.read_state(&mut r).unwrap();
        r.finish().unwrap();
        assert_eq!(c2.gains(), rig.cl.ctrl.gains());
        let mut plant2 = rig.cl.plant.clone();
        let u = rig.last_u;
        for _ in 0..20_000 {
            let a = *rig.cl.ctrl.sample(&ControllerInputs {
                omega_1: rig.cl.plant.outputs().omega_1,
                ..u
            });
            let b = *c2.sample(&ControllerInputs {
                omega_1: plant2.outputs().omega_1,
                ..u
            });
            assert_eq!(a.m_1R.to_bits(), b.m_1R.to_bits());
            assert_eq!(a, b);
            rig.cl.plant.set_inputs(a.m_1R, rig.u.WoB);
            rig.cl.plant.advance(0.005);
            plant2.set_inputs(b.m_1R, rig.u.WoB);
            plant2.advance(0.005);
        }
        assert_eq!(rig.cl.ctrl.autotuner().state(), c2.autotuner().state());
    }
}
