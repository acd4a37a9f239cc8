//! The breakaway schedule (design §11.7) beyond the eight events of `tests/breakaway_bound.rs`:
//! start-ups with the bit on bottom on eight rigs at 5-20 t and 40/60/80 rpm, with the weight
//! read and its bit torque known; and a stop and restart on bottom after a stand whose
//! drilling taught the controller the bit torque, through the FMU wrappers under a Jacobi
//! master. The comparison is always the same controller with `breakaway_schedule` off.
#![allow(non_snake_case)]

use drillstring::control::controller::{ControlMode, ControllerOutputs, ControllerParams};
use drillstring::plant::PlantParams;
use harness::{
    bit_torque_per_tonne, known_rig, other_strings_and_bits, ClosedLoop, Operator, Rig, Scheme,
};
use std::f64::consts::PI;

/// Pipe length (m) and top-drive inertia (kg.m^2): the seven rigs of the start-up test of
/// `tests/large_signal.rs` and the long string of the envelope test.
const RIGS: [(f64, f64); 8] = [
    (3000.0, 3000.0),
    (2000.0, 4000.0),
    (2000.0, 5000.0),
    (1000.0, 3000.0),
    (1500.0, 2000.0),
    (4000.0, 2400.0),
    (5000.0, 6000.0),
    (5000.0, 3000.0),
];

fn rpm(v: f64) -> f64 {
    v * PI / 30.0
}

/// One start-up from rest with the bit on bottom at `WoB`, 100 s.
#[derive(Debug)]
struct StartUp {
    /// the bit within 5 % of the reference over 70-100 s, the watchdog at the full design
    settled: bool,
    /// motor peak and slowest motor speed over the reference
    peak: f64,
    slowest: f64,
    /// the schedule ran
    scheduled: bool,
}

fn start_up(pp: &PlantParams, cp: &ControllerParams, omega: f64, WoB: f64) -> StartUp {
    let mut rig = Rig::new(pp, cp, Scheme::Jacobi).unwrap();
    let op = Operator::drilling(omega, WoB, 50e3);
    let (mut lo, mut hi, mut wd) = (f64::INFINITY, 0.0f64, 0);
    let (mut peak, mut slowest, mut scheduled) = (0.0f64, f64::INFINITY, false);
    for k in 0..(100.0 / rig.h) as usize {
        let t = k as f64 * rig.h;
        let (y, o) = rig.step(&op);
        wd = wd.max(o.watchdog_state);
        peak = peak.max(y.omega_1 / omega);
        slowest = slowest.min(y.omega_1 / omega);
        scheduled |= o.breakaway;
        if t >= 70.0 {
            lo = lo.min(y.omega_2 / omega);
            hi = hi.max(y.omega_2 / omega);
        }
    }
    StartUp {
        settled: wd == 0 && lo > 0.95 && hi < 1.05,
        peak,
        slowest,
        scheduled,
    }
}

/// At 60 and 80 rpm all 64 start-ups settle with the schedule, as without it, and the motor
/// never turns backwards; where the schedule runs (at 60 rpm on 24 of the 32, at 80 rpm on 20),
/// the motor peak is 8-22 % lower. At 40 rpm, where the loop without the schedule ends in stick-slip on 13
/// of the 32, the schedule does not add failures.
#[test]
fn start_ups_on_bottom_settle_with_a_lower_peak() {
    for v in [60.0, 80.0, 40.0] {
        let omega = rpm(v);
        let (mut failed, mut failed_off, mut runs) = (0, 0, 0);
        let mut gains = vec![];
        for (length, J_1) in RIGS {
            let (pp, cp) = known_rig(length, J_1, ControlMode::PiTorqueFeedback);
            let cp = ControllerParams {
                k_WoB: bit_torque_per_tonne(&pp, omega),
                ..cp
            };
            let off = ControllerParams {
                breakaway_schedule: false,
                ..cp.clone()
            };
            for WoB in [5.0, 10.0, 15.0, 20.0] {
                let case = format!("{v} rpm, {length} m, J_1 {J_1}, {WoB} t");
                let s = start_up(&pp, &cp, omega, WoB);
                let o = start_up(&pp, &off, omega, WoB);
                eprintln!("{case}: {s:?}; without the schedule {o:?}");
                assert!(!o.scheduled, "{case}");
                failed += !s.settled as usize;
                failed_off += !o.settled as usize;
                assert!(s.slowest > -0.01, "{case}: the motor turns backwards");
                if v > 50.0 {
                    assert!(s.settled && o.settled, "{case}");
                }
                runs += s.scheduled as usize;
                if s.scheduled && v > 50.0 {
                    gains.push(s.peak / o.peak);
                    assert!(s.peak < 0.93 * o.peak, "{case}: {s:?} against {o:?}");
                } else if !s.scheduled {
                    // not armed or not started: the loop is the one without the schedule
                    // (the hold's minimum length aside), and so is its peak within 2 %
                    assert!((s.peak / o.peak - 1.0).abs() < 0.02, "{case}: {s:?}, {o:?}");
                }
            }
        }
        let lo = gains.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = gains.iter().copied().fold(0.0, f64::max);
        eprintln!(
            "{v} rpm: {runs} schedules, peak {lo:.2}-{hi:.2} of the loop's without (60, 80 rpm); \
             {failed} start-ups end in stick-slip ({failed_off} without the schedule)"
        );
        assert!(
            failed <= failed_off,
            "{v} rpm: {failed} against {failed_off}"
        );
        if v == 60.0 {
            assert!(runs >= 24, "{runs} schedules at 60 rpm");
        }
    }
}

/// The schedule arms from what the controller learned: six rigs drill a stand at 15 t (the
/// bit torque per weight identified, design §11.6), the driller stops the rotation with the
/// bit on bottom for 20 s and starts again at 60 rpm. The breakaway of the restart runs the
/// schedule, its motor peak is at least 15 % below the one without the schedule, and both
/// settle.
#[test]
fn a_restart_on_bottom_after_a_stand_runs_the_schedule() {
    let omega = rpm(60.0);
    for (length, J_1) in [
        (3000.0, 3000.0),
        (2000.0, 4000.0),
        (1500.0, 2000.0),
        (4000.0, 2400.0),
        (1000.0, 3000.0),
        (5000.0, 3000.0),
    ] {
        let run = |schedule: bool| {
            let (pp, cp) = known_rig(length, J_1, ControlMode::PiTorqueFeedback);
            let cp = ControllerParams {
                breakaway_schedule: schedule,
                ..cp
            };
            let pp = PlantParams {
                omega_init: omega,
                ..pp
            };
            let mut cl = ClosedLoop::new(&pp, &cp, cp.T, Scheme::Jacobi).unwrap();
            let rec = cl
                .run(260.0, 1, |t: f64, _: &ControllerOutputs| Operator {
                    omega_R_op: if (150.0..170.0).contains(&t) {
                        0.0
                    } else {
                        omega
                    },
                    WoB: 15.0 * ((t - 5.0) / 20.0).clamp(0.0, 1.0),
                    bit_on_bottom: true,
                    ..Operator::default()
                })
                .unwrap();
            let k = rec.iter().find(|p| p.t >= 150.0).unwrap().ctrl.k_WoB_hat;
            let restart = rec.iter().filter(|p| p.t >= 170.0);
            let peak = restart.clone().map(|p| p.plant.omega_1).fold(0.0, f64::max) / omega;
            let scheduled = restart.clone().any(|p| p.ctrl.breakaway);
            let settled = rec
                .iter()
                .filter(|p| p.t >= 230.0)
                .all(|p| (p.plant.omega_2 / omega - 1.0).abs() < 0.05);
            (k, peak, scheduled, settled)
        };
        let (k, peak, scheduled, settled) = run(true);
        let (_, peak_off, scheduled_off, settled_off) = run(false);
        let case = format!("{length} m, J_1 {J_1}");
        eprintln!(
            "{case}: k_WoB_hat {k:.1} N.m/t; restart peak {:.0} % ({:.0} % without the schedule)",
            100.0 * peak,
            100.0 * peak_off
        );
        assert!(k > 0.0, "{case}: k not identified");
        assert!(scheduled && !scheduled_off, "{case}");
        assert!(settled && settled_off, "{case}");
        assert!(peak < 0.85 * peak_off, "{case}: {peak} against {peak_off}");
    }
}

/// Strings and bits other than the default's (the rigs above differ in pipe length and drive
/// only): longer or stiffer collars, 5.5" pipe, a heavier tool, bits of other static and
/// sliding friction, 60 rpm and 15 t. The start-up on bottom runs the schedule, settles, and
/// its motor peak is at least 15 % below the loop's without the schedule. (Against the lowest
/// peak of any top these are 1.07-1.18 times the bound, not within 1.10 as on the default
/// string and bit: design §11.7.)
#[test]
fn other_strings_and_bits_start_up_with_a_lower_peak() {
    let omega = rpm(60.0);
    for (name, pp) in other_strings_and_bits() {
        let cp = ControllerParams {
            geometry: pp.geometry,
            mode: ControlMode::PiTorqueFeedback,
            k_WoB: bit_torque_per_tonne(&pp, omega),
            ..ControllerParams::default()
        };
        let off = ControllerParams {
            breakaway_schedule: false,
            ..cp.clone()
        };
        let s = start_up(&pp, &cp, omega, 15.0);
        let o = start_up(&pp, &off, omega, 15.0);
        eprintln!("{name}: {s:?}; without the schedule {o:?}");
        assert!(s.scheduled && s.settled && o.settled, "{name}");
        assert!(s.slowest > -0.01, "{name}: the motor turns backwards");
        assert!(s.peak < 0.85 * o.peak, "{name}: {s:?} against {o:?}");
    }
}
