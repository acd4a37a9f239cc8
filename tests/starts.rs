//! Identification on every start an operator commands (design §10.3): steps, ramps of 0.5 to
//! 30 s, HMI staircases, an S-curve, a paused ramp, and a restart after a stop; on five
//! strings of 1000 to 6000 m with the nameplate inertia 30 % off either way, 5 mrad/s of
//! speed noise, under both masters. The in-process FMU models (`harness::ClosedLoop`).
#![allow(non_snake_case)]

use drillstring::control::controller::{ControlMode, ControllerParams};
use drillstring::control::identify::IdentResult;
use drillstring::geometry::Geometry;
use drillstring::plant::PlantParams;
use harness::starts::{Start, RPM};
use harness::{ClosedLoop, Operator, Scheme};

const T_START: f64 = 1.0;

struct Case {
    l: f64,
    err: f64,
    scheme: Scheme,
    start: Start,
}

fn closed_loop(c: &Case) -> ClosedLoop {
    let geometry = Geometry::with_drill_pipe_length(c.l);
    let pp = PlantParams {
        geometry,
        ..PlantParams::default()
    };
    let cp = ControllerParams {
        geometry,
        J_1: pp.J_1 * (1.0 + c.err),
        mode: ControlMode::PiTorqueFeedback,
        ..ControllerParams::default()
    };
    let mut cl = ClosedLoop::new(&pp, &cp, cp.T, c.scheme).unwrap();
    cl.omega_noise = 0.005;
    cl
}

/// The operator's reference: the start at `T_START`; with `restart`, 15 s later a stop (a 2 s
/// ramp down), `rest` s at rest and the start again.
fn reference(start: Start, omega: f64, restart: Option<f64>, t: f64) -> f64 {
    let first = start.reference(omega, t - T_START);
    let Some(rest) = restart else {
        return first;
    };
    let t_stop = T_START + start.duration(omega) + 15.0;
    if t < t_stop {
        first
    } else if t < t_stop + 2.0 {
        omega * (1.0 - (t - t_stop) / 2.0)
    } else {
        start.reference(omega, t - t_stop - 2.0 - rest)
    }
}

/// Runs the start (and the restart) to 60 rpm and 8 s beyond; returns the identification's
/// outcome after each start's window, the error of the last against the plant's `J_1 / k_T`,
/// and the largest step of the speed reference in use between samples.
fn run(c: &Case, restart: Option<f64>) -> (Vec<i32>, f64, f64) {
    let omega = 60.0 * RPM;
    let mut cl = closed_loop(c);
    let truth = cl.plant.p.J_1 / cl.plant.p.k_T;
    let start = c.start;
    let first_end = T_START + start.duration(omega) + 8.0;
    let t_end = match restart {
        Some(rest) => first_end + 7.0 + 2.0 + rest + start.duration(omega) + 8.0,
        None => first_end,
    };
    let mut results = Vec::new();
    let mut last = 0.0;
    let mut bump: f64 = 0.0;
    let mut omega_R_last = 0.0;
    while cl.t < t_end {
        let t = cl.t;
        cl.step(&Operator {
            omega_R_op: reference(start, omega, restart, t),
            ..Operator::default()
        })
        .unwrap();
        let o = cl.ctrl_outputs();
        bump = bump.max((o.omega_R - omega_R_last).abs());
        omega_R_last = o.omega_R;
        if restart.is_some() && last < first_end && t >= first_end {
            results.push(o.J_1_ident);
        }
        last = t;
    }
    let o = cl.ctrl_outputs();
    results.push(o.J_1_ident);
    (results, o.J_1_id / truth - 1.0, bump)
}

/// Every start profile (a step, ramps of 0.5-30 s, staircases of 1-10 rpm per click every
/// 0.2-2 s, an S-curve, a paused ramp) identifies `J_1 / k_T` within 2 % on five strings of
/// 1000-6000 m, the nameplate 30 % off either way, 5 mrad/s of speed noise, under both
/// masters; the reference in use never steps by more than the operator's own largest step
/// (a click) plus what the identification's ramp moves in a sample.
#[test]
fn identifies_J_1_within_two_per_cent_on_every_start_profile() {
    let mut worst: f64 = 0.0;
    let mut failures = Vec::new();
    for l in [1000.0, 2000.0, 3000.0, 4500.0, 6000.0] {
        for err in [-0.3, 0.3] {
            for start in Start::every() {
                for scheme in [Scheme::GaussSeidel, Scheme::Jacobi] {
                    let c = Case {
                        l,
                        err,
                        scheme,
                        start,
                    };
                    let (result, e, bump) = run(&c, None);
                    println!(
                        "{l} m, J_1 {:+.0} %, {scheme:?}, {start:?}: J_1_ident {result:?}, \
                         error {:+.3} %, largest reference step {bump:.3} rad/s",
                        100.0 * err,
                        100.0 * e
                    );
                    let click = match start {
                        Start::Step => 60.0 * RPM,
                        Start::Staircase { click, .. } => click,
                        _ => 0.0,
                    };
                    if result != [IdentResult::Accepted as i32] || e.abs() > 0.02 {
                        failures.push(format!(
                            "{l} m {err:+} {scheme:?} {start:?}: {result:?} {e:+.4}"
                        ));
                    } else if bump > click + 0.05 {
                        failures.push(format!("{l} m {err:+} {scheme:?} {start:?}: step {bump}"));
                    } else {
                        worst = worst.max(e.abs());
                    }
                }
            }
        }
    }
    println!("worst error {:.3} %", 100.0 * worst);
    assert!(failures.is_empty(), "{failures:#?}");
}

/// A restart 1 or 5 s after a stop (a 2 s ramp down; the string's slow swing has not died
/// out) by a 5 s ramp or a staircase: the second start identifies again, or refuses with the
/// reason the string's swing gives it (`Ringing` at rest, or in the fit the impedance or the
/// residual) and keeps the first identification; either way the identified inertia is within
/// 2 %. (Measured: accepted after 1 s on 1000-6000 m and after 5 s on 6000 m; after 5 s the
/// 1000 and 3000 m strings are at the extreme of their swing, which the rest statistics do
/// not see, and the fit refuses.)
#[test]
fn a_restart_after_a_stop_identifies_again_or_says_why() {
    let mut failures = Vec::new();
    for l in [1000.0, 3000.0, 6000.0] {
        for rest in [1.0, 5.0] {
            for start in [
                Start::Ramp { T_ramp: 5.0 },
                Start::Staircase {
                    click: 5.0 * RPM,
                    dt: 1.0,
                },
            ] {
                let c = Case {
                    l,
                    err: 0.3,
                    scheme: Scheme::GaussSeidel,
                    start,
                };
                let (results, e, _) = run(&c, Some(rest));
                println!(
                    "{l} m, rest {rest} s, {start:?}: J_1_ident {results:?}, error {:+.3} %",
                    100.0 * e
                );
                let second_ok = [
                    IdentResult::Accepted,
                    IdentResult::Ringing,
                    IdentResult::ImpedanceOff,
                    IdentResult::Residual,
                ]
                .iter()
                .any(|r| *r as i32 == results[1]);
                if results[0] != IdentResult::Accepted as i32 || !second_ok || e.abs() > 0.02 {
                    failures.push(format!("{l} m rest {rest} {start:?}: {results:?} {e:+.4}"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
