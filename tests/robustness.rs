//! Robustness to drive-parameter errors (design §10): in-place `J_1` identification,
//! its refusals, the watchdog's fallback, communication steps longer than `T`. Closed loops of
//! the two FMU models in-process (the harness crate `harness/`), Gauss-Seidel master as the scenarios.
#![allow(non_snake_case)]

use drillstring::control::controller::{ControlMode, ControllerParams};
use drillstring::control::identify::IdentResult;
use drillstring::geometry::Geometry;
use drillstring::plant::PlantParams;
use harness::linearize::{design_pairs, torsional_modes, Linearization, Mode};
use harness::{largest_passing, startup_operator, ClosedLoop, Health, Operator, Rig, Scheme};
use std::f64::consts::PI;

const OMEGA: f64 = 2.0 * PI;

#[derive(Clone, Copy)]
struct Case {
    l: f64,
    J_1: f64,
    /// controller's J_1 over the plant's, minus 1
    err: f64,
    k_T: f64,
    /// plant's T_sigma (the controller assumes 10 ms)
    T_sigma: f64,
    noise: f64,
    ident: bool,
    watchdog: bool,
    /// the identified inertia put in use without the 3 % bias
    unbiased: bool,
}

impl Default for Case {
    fn default() -> Self {
        Case {
            l: 3000.0,
            J_1: 3000.0,
            err: 0.0,
            k_T: 1.0,
            T_sigma: 0.01,
            noise: 0.0,
            ident: true,
            watchdog: true,
            unbiased: false,
        }
    }
}

fn rig(c: &Case) -> (PlantParams, ControllerParams) {
    let geometry = Geometry::with_drill_pipe_length(c.l);
    let pp = PlantParams {
        geometry,
        J_1: c.J_1,
        k_T: c.k_T,
        T_sigma: c.T_sigma,
        ..PlantParams::default()
    };
    let mut cp = ControllerParams {
        geometry,
        J_1: c.J_1 * (1.0 + c.err),
        mode: ControlMode::PiTorqueFeedback,
        watchdog: c.watchdog,
        ..ControllerParams::default()
    };
    cp.identify.enabled = c.ident;
    if c.unbiased {
        cp.identify.bias = 0.0;
    }
    (pp, cp)
}

fn closed_loop(c: &Case) -> ClosedLoop {
    let (pp, cp) = rig(c);
    let mut cl = ClosedLoop::new(&pp, &cp, cp.T, Scheme::GaussSeidel).unwrap();
    cl.omega_noise = c.noise;
    cl
}

/// Start-up off bottom to 60 rpm; returns the loop after `t_end` and the identification.
fn start(c: &Case, t_end: f64) -> ClosedLoop {
    let mut cl = closed_loop(c);
    cl.run(t_end, 100, startup_operator(OMEGA, 0.0)).unwrap();
    cl
}

/// Drilling after a start-up: health over the last 20 s of 80 s.
fn drill(c: &Case, WoB: f64) -> Health {
    let mut cl = closed_loop(c);
    let rec = cl.run(80.0, 1, startup_operator(OMEGA, WoB)).unwrap();
    Health::of(&rec, 60.0, 80.0, OMEGA)
}

/// Largest WoB (t) with a healthy settled window after a start-up, by bisection to 0.25 t.
fn envelope(c: &Case) -> f64 {
    largest_passing(0.0, 40.0, 0.25, |m| {
        Ok::<_, std::convert::Infallible>(drill(c, m).stick_slip_free())
    })
    .unwrap()
}

#[test]
fn identifies_J_1_over_k_T_within_one_percent() {
    let mut cases = Vec::new();
    for l in [1000.0, 2500.0, 4000.0, 6000.0] {
        for err in [-0.3, 0.3] {
            cases.push(Case {
                l,
                err,
                ..Case::default()
            });
        }
    }
    for (k_T, T_sigma, noise, J_1) in [
        (0.9, 0.01, 0.005, 3000.0),
        (1.1, 0.01, 0.005, 3000.0),
        (1.0, 0.0133, 0.005, 3000.0),
        (1.0, 0.0067, 0.005, 3000.0),
        (1.1, 0.0133, 0.005, 1500.0),
        (0.9, 0.0067, 0.005, 6000.0),
    ] {
        // with 5 mrad/s RMS of speed noise
        for l in [1000.0, 6000.0] {
            cases.push(Case {
                l,
                k_T,
                T_sigma,
                noise,
                J_1,
                err: 0.2,
                watchdog: false,
                ..Case::default()
            });
        }
    }
    for c in &cases {
        let cl = start(c, 6.0);
        let o = cl.ctrl_outputs();
        let truth = c.J_1 / c.k_T;
        let e = o.J_1_id / truth - 1.0;
        println!(
            "l = {} m, J_1 {} (controller {:+.0} %), k_T {}, T_sigma {} s, noise {} rad/s: \
             J_1_id = {:.1} kg.m2 ({:+.3} %), in use {:.1}",
            c.l,
            c.J_1,
            100.0 * c.err,
            c.k_T,
            c.T_sigma,
            c.noise,
            o.J_1_id,
            100.0 * e,
            o.J_1_hat
        );
        assert_eq!(
            o.J_1_ident,
            IdentResult::Accepted as i32,
            "result {}",
            o.J_1_ident
        );
        assert!(e.abs() < 0.01, "identification error {:.3} %", 100.0 * e);
        // the inertia in use is the identified one less the bias (`identify_bias`)
        let bias = ControllerParams::default().identify.bias;
        assert!((o.J_1_hat / o.J_1_id - (1.0 - bias)).abs() < 1e-12);
    }
}

#[test]
fn refuses_an_implausible_identification_and_changes_nothing() {
    let run = |c: &Case, op: &mut dyn FnMut(f64) -> (f64, bool), t_end: f64| {
        let mut cl = closed_loop(c);
        cl.run(t_end, 100, |t, _| {
            let (w, on) = op(t);
            harness::Operator {
                omega_R_op: w,
                bit_on_bottom: on,
                WoB: if on { 5.0 } else { 0.0 },
                ..Default::default()
            }
        })
        .unwrap();
        cl.ctrl_outputs()
    };
    let c = Case {
        err: 0.2,
        watchdog: false,
        ..Case::default()
    };
    // bit on bottom
    let o = run(&c, &mut |t| (if t < 1.0 { 0.0 } else { OMEGA }, true), 4.0);
    assert_eq!(o.J_1_ident, IdentResult::BitOnBottom as i32);
    assert_eq!(o.J_1_hat, 3600.0);
    // the string still rings: the stiff PI (mode 4) stops from 60 rpm within 0.5 s, the
    // string swings on against the held top, the driller restarts 1.7 s after the stop
    let (pp, mut cp) = rig(&Case { err: 0.0, ..c });
    cp.mode = ControlMode::StiffPi;
    let mut cl = ClosedLoop::new(&pp, &cp, cp.T, Scheme::GaussSeidel).unwrap();
    let mut op = |t: f64, _: &_| harness::Operator {
        omega_R_op: if !(8.0..10.2).contains(&t) {
            OMEGA
        } else {
            0.0
        },
        ..Default::default()
    };
    cl.run(12.0, 100, &mut op).unwrap();
    assert_eq!(cl.ctrl_outputs().J_1_ident, IdentResult::Ringing as i32);
    // window too short: a 150 m top section is left after 2 reflections within 0.1 s
    let short = Case { l: 150.0, ..c };
    let o = run(
        &short,
        &mut |t| (if t < 1.0 { 0.0 } else { OMEGA }, false),
        4.0,
    );
    assert_eq!(o.J_1_ident, IdentResult::WindowTooShort as i32);
    assert_eq!(o.J_1_hat, 3600.0);
    // the geometry is wrong: the controller believes in a 6 5/8" pipe (Z 2.3x the 5" one)
    let (pp, mut cp) = rig(&c);
    cp.geometry.drill_pipe.d_o = 0.1683;
    cp.geometry.drill_pipe.d_i = 0.1513;
    let mut cl = ClosedLoop::new(&pp, &cp, cp.T, Scheme::GaussSeidel).unwrap();
    cl.run(4.0, 100, startup_operator(OMEGA, 0.0)).unwrap();
    assert_eq!(
        cl.ctrl_outputs().J_1_ident,
        IdentResult::ImpedanceOff as i32
    );
    assert_eq!(cl.ctrl_outputs().J_1_hat, 3600.0);
    // a fit that does not explain the torque: the string is 1000 m but the controller expects
    // 3000 m, so its window takes in two reflections
    let (pp, _) = rig(&Case { l: 1000.0, ..c });
    let (_, cp) = rig(&c);
    let mut cl = ClosedLoop::new(&pp, &cp, cp.T, Scheme::GaussSeidel).unwrap();
    cl.run(4.0, 100, startup_operator(OMEGA, 0.0)).unwrap();
    let r = cl.ctrl_outputs().J_1_ident;
    assert!(
        r == IdentResult::Residual as i32 || r == IdentResult::ImpedanceOff as i32,
        "result {r}"
    );
    assert_eq!(cl.ctrl_outputs().J_1_hat, 3600.0);
}

/// The first and second modes of the sampled loop (eigenvalues, `harness::linearize`) after
/// a start from rest off bottom to 60 rpm and 30 s of turning (the identification done, the
/// discrete logic settled), the loop coupled directly (`Rig`, Gauss-Seidel); the `J_1` the
/// identification left in use.
fn modes_after_start(c: &Case) -> ([Mode; 2], f64) {
    let (pp, cp) = rig(c);
    let mut r = Rig::new(&pp, &cp, Scheme::GaussSeidel).unwrap();
    let op = |t: f64| Operator {
        omega_R_op: if t < 1.0 { 0.0 } else { OMEGA },
        ..Operator::default()
    };
    let n = (30.0 / r.h).round() as usize;
    for k in 0..n {
        r.step(&op(k as f64 * r.h));
    }
    let o = *r.ctrl.outputs();
    if c.ident {
        assert_eq!(o.J_1_ident, IdentResult::Accepted as i32);
        // the same identification as the FMU models' loop of the other tests
        let cl = start(c, 6.0);
        assert_eq!(cl.ctrl_outputs().J_1_hat, o.J_1_hat);
    }
    assert_eq!((o.watchdog_state, o.backspin_state), (0, 0));
    let lin = Linearization::of_rig(&r, &op(30.0), 1e-3).unwrap();
    assert!(lin.spectral_radius() < 1.0);
    let d = design_pairs(&r.ctrl);
    let [m1, m2] = torsional_modes(&lin).unwrap();
    println!(
        "    design pairs (two-mass, ideal estimate) {:.3} rad/s zeta {:.3}, {:.3} rad/s zeta \
         {:.3}; spectral radius {:.6}",
        d[0].norm(),
        -d[0].re / d[0].norm(),
        d[1].norm(),
        -d[1].re / d[1].norm(),
        lin.spectral_radius()
    );
    ([m1, m2], o.J_1_hat)
}

#[test]
fn identification_restores_the_eigenvalue_damping_from_a_30_percent_error() {
    // (drill-pipe length m, J_1 kg.m2, floor of the second mode's zeta): with the 1.5 % bias
    // of the inertia in use (design §10.3) every rig keeps 0.3 (measured 0.307-0.41); a 3 %
    // bias took long strings and heavy drives to 0.24-0.29 (design §10.6)
    let line = |what: &str, [m1, m2]: [Mode; 2]| {
        println!(
            "  {what}: first mode {:.3} rad/s zeta {:.3}, second {:.3} rad/s zeta {:.3}",
            m1.omega_n(),
            m1.zeta(),
            m2.omega_n(),
            m2.zeta()
        )
    };
    for (l, J_1, zeta_2_min) in [
        (3000.0, 3000.0, 0.3),
        (1000.0, 3000.0, 0.3),
        (5000.0, 4500.0, 0.3),
        (6000.0, 3000.0, 0.3),
        (3000.0, 6000.0, 0.3),
    ] {
        println!("{l} m, J_1 {J_1}:");
        let base = Case {
            l,
            J_1,
            ..Case::default()
        };
        let (exact, _) = modes_after_start(&Case {
            ident: false,
            ..base
        });
        line("exact J_1, no identification", exact);
        let mut after = Vec::new();
        for err in [-0.3, 0.0, 0.3] {
            let (m, J_1_hat) = modes_after_start(&Case { err, ..base });
            line(
                &format!("J_1 error {err:+}, identified, J_1 in use {J_1_hat:.0}"),
                m,
            );
            assert!(m[0].zeta() >= 0.5, "first-mode zeta {}", m[0].zeta());
            assert!(
                m[1].zeta() >= zeta_2_min,
                "second-mode zeta {}",
                m[1].zeta()
            );
            after.push(m);
        }
        // the identification leaves the same loop whatever the starting error
        for m in &after {
            for i in 0..2 {
                assert!((m[i].zeta() - after[1][i].zeta()).abs() < 0.005);
            }
        }
        // without the bias the identified loop is the exact-J_1 one
        for err in [-0.3, 0.3] {
            let mut c = Case { err, ..base };
            c.unbiased = true;
            let (m, _) = modes_after_start(&c);
            line(&format!("J_1 error {err:+}, identified, no bias"), m);
            for i in 0..2 {
                assert!((m[i].zeta() - exact[i].zeta()).abs() < 0.02);
            }
            assert!(m[1].zeta() >= 0.35);
        }
        // a torque constant off the nameplate: the identification puts the model in the
        // command's units (design §10.3), and the damping is that of k_T = 1. Where the
        // string's share of the start's impulse is too small to fit Z (1000 m; the 6000
        // kg.m2 drive) the string stays in the geometry's units: measured 0.294 for the
        // second mode of the heavy drive at k_T 1.1
        let zeta_2_min = if J_1 > 5000.0 { 0.29 } else { zeta_2_min };
        for k_T in [0.9, 1.1] {
            let (m, _) = modes_after_start(&Case {
                err: 0.3,
                k_T,
                ..base
            });
            line(&format!("J_1 error +0.3, k_T {k_T}, identified"), m);
            assert!(m[0].zeta() >= 0.5, "first-mode zeta {}", m[0].zeta());
            assert!(
                m[1].zeta() >= zeta_2_min,
                "second-mode zeta {}",
                m[1].zeta()
            );
        }
    }
}

#[test]
fn identification_restores_damping_and_envelope_from_a_30_percent_error() {
    let exact = envelope(&Case {
        ident: false,
        ..Case::default()
    });
    println!("envelope with the exact J_1, no identification: {exact} t");
    for err in [-0.3, 0.3] {
        let c = Case {
            err,
            ..Case::default()
        };
        let env = envelope(&c);
        println!("J_1 error {err:+}: envelope {env} t");
        assert!(env >= 0.95 * exact, "envelope {env} t against {exact} t");
    }
}

#[test]
fn watchdog_falls_back_within_two_seconds_without_identification() {
    for (err, k_T) in [(0.05, 1.0), (0.1, 1.0), (0.3, 1.0), (0.0, 1.05), (0.0, 1.3)] {
        let c = Case {
            err,
            k_T,
            ident: false,
            ..Case::default()
        };
        // the unstable loop chatters from its first command: the start of rotation at
        // t = 1 s (startup_operator), the command then oscillating with a growing amplitude
        // (from 1.2-1.3 s on) long before the weight comes on at 12 s. The first chatter is
        // not before the start, so a fallback within 2 s of the start is within 2 s of it.
        let start = 1.0;
        let mut cl = closed_loop(&c);
        let rec = cl.run(80.0, 1, startup_operator(OMEGA, 12.0)).unwrap();
        let engaged = rec
            .iter()
            .find(|p| p.ctrl.watchdog_state > 0)
            .map(|p| p.t)
            .expect("fallback engaged");
        let h = Health::of(&rec, 60.0, 80.0, OMEGA);
        println!(
            "J_1 error {err:+}, k_T {k_T}: rotation from {start} s, fallback at {engaged} s, \
             settled {h:?}"
        );
        assert!(
            engaged > start && engaged - start <= 2.0,
            "fallback at {engaged} s, rotation from {start} s"
        );
        assert_eq!(cl.ctrl_outputs().watchdog_state, 1);
        assert!(
            h.stick_slip_free(),
            "12 t not healthy after the fallback: {h:?}"
        );
    }
}

#[test]
fn watchdog_stays_quiet_on_healthy_and_stick_slipping_loops() {
    // exact J_1: drilling within the envelope, and mode 1 beyond it (stick-slip, no chatter)
    for WoB in [10.0, 15.0, 30.0] {
        let mut cl = closed_loop(&Case::default());
        cl.run(80.0, 100, startup_operator(OMEGA, WoB)).unwrap();
        assert_eq!(cl.ctrl_outputs().watchdog_state, 0, "WoB {WoB} t");
    }
}

/// A drive whose inertia is below the model's falls back (watchdog), then the bit sticks
/// beyond the drive's limit (70 t, the back-spin supervisor holds the string, design §6)
/// and frees when the weight comes off: the supervisor hands the string back to the tuning
/// the watchdog chose, not to the full design that chattered (design §10.4).
#[test]
fn the_watchdog_level_survives_the_back_spin_supervisor() {
    for (l, J_1, err) in [
        (3000.0, 3000.0, 0.1),
        (1500.0, 2000.0, 0.1),
        (2000.0, 4000.0, 0.1),
        (5000.0, 3000.0, 0.2),
    ] {
        let c = Case {
            l,
            J_1,
            err,
            ident: false,
            ..Case::default()
        };
        let mut cl = closed_loop(&c);
        let rec = cl
            .run(200.0, 1, |t, _| {
                let WoB = if t < 60.0 {
                    12.0 * ((t - 12.0) / 20.0).clamp(0.0, 1.0)
                } else if t < 120.0 {
                    12.0 + 58.0 * ((t - 60.0) / 10.0).min(1.0)
                } else {
                    70.0 - 58.0 * ((t - 120.0) / 5.0).min(1.0)
                };
                harness::Operator {
                    WoB,
                    ..startup_operator(OMEGA, 0.0)(t, &Default::default())
                }
            })
            .unwrap();
        let engaged = rec
            .iter()
            .position(|p| p.ctrl.backspin_state != 0)
            .expect("the supervisor takes the stuck string");
        let level = rec[engaged - 1].ctrl.watchdog_state;
        let back = engaged
            + rec[engaged..]
                .iter()
                .position(|p| p.ctrl.backspin_state == 0)
                .expect("the supervisor hands the string back");
        let after = &rec[back..];
        let jump = after
            .windows(2)
            .map(|w| (w[1].ctrl.m_1R - w[0].ctrl.m_1R).abs())
            .fold(0.0, f64::max);
        let h = Health::of(&rec, 180.0, 200.0, OMEGA);
        println!(
            "{l} m, J_1 {J_1}, error {err:+}: level {level} before the supervisor (t {:.1} s), \
             back at t {:.1} s; levels after {:?}; largest command step after {:.0} N.m; {h:?}",
            rec[engaged].t,
            rec[back].t,
            (
                after.iter().map(|p| p.ctrl.watchdog_state).min(),
                after.iter().map(|p| p.ctrl.watchdog_state).max()
            ),
            jump
        );
        assert!(
            level >= 1,
            "{l} m: the watchdog fell back before the stuck bit"
        );
        assert!(
            after.iter().all(|p| p.ctrl.watchdog_state == level),
            "{l} m: the watchdog's level {level} is lost after the supervisor"
        );
        // the full design's chatter steps the command by 10-30 kN.m from sample to sample
        assert!(
            jump < 5e3,
            "{l} m: command step {jump} N.m after the return"
        );
        if level == 1 {
            // (the soft-speed PI of level 2 stick-slips at 12 t on 2000 m / J_1 4000, before
            // the supervisor as after it)
            assert!(h.stick_slip_free(), "{l} m: {h:?}");
        }
    }
}

#[test]
fn communication_steps_up_to_4T_keep_the_damping() {
    let (pp, cp) = rig(&Case {
        ident: false,
        ..Case::default()
    });
    for h in [0.005, 0.01, 0.02] {
        let mut pp = pp;
        pp.omega_init = OMEGA;
        let mut cl = ClosedLoop::new(&pp, &cp, h, Scheme::GaussSeidel).unwrap();
        let rec = cl
            .run(70.0, 1, |t, _| harness::Operator {
                omega_R_op: OMEGA,
                WoB: 15.0 * ((t - 5.0) / 20.0).clamp(0.0, 1.0),
                bit_on_bottom: true,
                ..Default::default()
            })
            .unwrap();
        let hl = Health::of(&rec, 50.0, 70.0, OMEGA);
        println!("h = {h} s: S2 {hl:?}");
        assert!(hl.SSS < 0.1 && hl.stick_slip_free(), "h = {h}: {hl:?}");
    }
}

#[test]
fn identifies_the_torque_lag_and_keeps_the_loop_healthy() {
    // the controller assumes T_sigma = 10 ms; drives of 5 and 40 ms chatter without this
    for (T_sigma, l) in [
        (0.005, 1000.0),
        (0.005, 3000.0),
        (0.04, 3000.0),
        (0.04, 5000.0),
    ] {
        let c = Case {
            T_sigma,
            l,
            err: 0.2,
            ..Case::default()
        };
        let mut cl = closed_loop(&c);
        let rec = cl.run(80.0, 1, startup_operator(OMEGA, 10.0)).unwrap();
        let o = cl.ctrl_outputs();
        let h = Health::of(&rec, 60.0, 80.0, OMEGA);
        println!(
            "drive lag {T_sigma} s, {l} m: T_sigma_hat {:.5} s, J_1_id {:.1}, settled {h:?}",
            o.T_sigma_hat, o.J_1_id
        );
        assert!((o.T_sigma_hat / T_sigma - 1.0).abs() < 0.02);
        assert_eq!(o.watchdog_state, 0);
        assert!(h.stick_slip_free(), "{h:?}");
    }
    // a reported torque that is not connected (held at 0) leaves the parameter in use
    let (pp, cp) = rig(&Case::default());
    let mut cl = ClosedLoop::new(&pp, &cp, cp.T, Scheme::GaussSeidel).unwrap();
    cl.disconnect_m_1 = true;
    cl.run(6.0, 100, startup_operator(OMEGA, 0.0)).unwrap();
    assert_eq!(cl.ctrl_outputs().J_1_ident, IdentResult::Accepted as i32);
    assert_eq!(cl.ctrl_outputs().T_sigma_hat, 0.01);
}

#[test]
fn identification_and_watchdog_leave_the_nominal_loop_untouched() {
    // S2 from speed (no start from rest, no chatter): the loop with identification and
    // watchdog on runs bit-identical to the loop without them
    let run = |ident: bool, watchdog: bool| {
        let (mut pp, cp) = rig(&Case {
            ident,
            watchdog,
            ..Case::default()
        });
        pp.omega_init = OMEGA;
        let mut cl = ClosedLoop::new(&pp, &cp, cp.T, Scheme::GaussSeidel).unwrap();
        cl.run(70.0, 1, |t, _| harness::Operator {
            omega_R_op: OMEGA,
            WoB: 15.0 * ((t - 5.0) / 20.0).clamp(0.0, 1.0),
            bit_on_bottom: true,
            ..Default::default()
        })
        .unwrap()
    };
    let (on, off) = (run(true, true), run(false, false));
    assert!(on
        .iter()
        .zip(&off)
        .all(|(a, b)| a.ctrl.m_1R.to_bits() == b.ctrl.m_1R.to_bits()
            && a.plant.omega_2.to_bits() == b.plant.omega_2.to_bits()));
    assert!(Health::of(&on, 50.0, 70.0, OMEGA).SSS < 0.05);
}
