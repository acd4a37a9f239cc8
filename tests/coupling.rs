//! A master that passes the command one communication step late (Jacobi) and the parameter
//! `command_delayed` that models it (design §10.5): the S2 drilling protocol stays healthy at
//! communication steps of one, two and four samples on five rigs, the torque estimate follows
//! the string torque after a command step, the controller FMU applies the delay model on
//! exactly the steps that hold one sample, steps of 30-40 ms (one sample designed for the
//! step) keep S2 healthy and let a stuck bit free, and a start from rest with the drive's
//! torque connected finds out whether the master delays the command.
#![allow(non_snake_case)]

use drillstring::control::controller::{ControlMode, ControllerParams};
use drillstring::fmi2::model::Fmi2Model;
use drillstring::fmus::controller::ControllerFmu;
use drillstring::plant::PlantParams;
use harness::{known_rig, s2_record_coupled, startup_operator, ClosedLoop, Health, Rig, Scheme};
use std::f64::consts::PI;

const OMEGA_R: f64 = 2.0 * PI;

/// Pipe length (m) and top-drive inertia (kg.m^2) of the rigs.
const RIGS: [(f64, f64); 5] = [
    (3000.0, 3000.0),
    (1500.0, 2000.0),
    (2000.0, 4000.0),
    (1000.0, 3000.0),
    (4000.0, 2400.0),
];

/// [`known_rig`] with the parameter `command_delayed` set to `delayed`.
fn delayed_rig(
    length: f64,
    J_1: f64,
    mode: ControlMode,
    delayed: bool,
) -> (PlantParams, ControllerParams) {
    let (pp, cp) = known_rig(length, J_1, mode);
    let cp = ControllerParams {
        command_delayed: delayed,
        ..cp
    };
    (pp, cp)
}

/// S2 at 60 rpm and 15 t under a master of step `h` and exchange `scheme`: the health of the
/// settled window and the motor-speed IAE (rad).
fn s2_coupled(length: f64, J_1: f64, h: f64, scheme: Scheme, delayed: bool) -> (Health, f64) {
    let (pp, cp) = delayed_rig(length, J_1, ControlMode::PiTorqueFeedback, delayed);
    let rec = s2_record_coupled(&pp, &cp, OMEGA_R, 15.0, h, scheme).unwrap();
    let iae = rec
        .iter()
        .map(|p| (p.plant.omega_1 - OMEGA_R).abs() * h)
        .sum();
    (Health::of(&rec, 50.0, 70.0, OMEGA_R), iae)
}

/// [`s2_coupled`] under a Jacobi master.
fn s2_jacobi(length: f64, J_1: f64, h: f64, delayed: bool) -> (Health, f64) {
    s2_coupled(length, J_1, h, Scheme::Jacobi, delayed)
}

/// Prints `case`'s S2 figures and asserts healthy drilling with the IAE within 3 % of
/// `iae_T` (the same master at `h` = T).
fn assert_healthy_as_at_T(case: &str, health: &Health, iae: f64, iae_T: f64) {
    eprintln!(
        "{case}: SSS {:.3}, bit speed {:+.3}, command p2p {:.1} kN.m, IAE {iae:.1} rad \
         ({iae_T:.1} at T)",
        health.SSS,
        health.speed_error,
        health.m_1R_p2p / 1e3
    );
    assert!(health.stick_slip_free(), "{case}: {health:?}");
    assert!(
        (iae - iae_T).abs() < 0.03 * iae_T,
        "{case}: IAE {iae} against {iae_T}"
    );
}

/// With the delay modelled, S2 is healthy at `h` = T, 2T and 4T on every rig, with the IAE
/// of the Jacobi step of one sample within 3 %. Without it, the default rig at 4T and the
/// 2000 m / 4000 kg.m^2 rig at 2T chatter.
#[test]
fn s2_stays_healthy_under_a_jacobi_master_with_the_delay_modelled() {
    let T = ControllerParams::DEFAULT.T;
    for (length, J_1) in RIGS {
        let (_, iae_T) = s2_jacobi(length, J_1, T, true);
        for n in [1.0, 2.0, 4.0] {
            let (health, iae) = s2_jacobi(length, J_1, n * T, true);
            assert_healthy_as_at_T(
                &format!("{length} m, J_1 {J_1}, h = {n} T"),
                &health,
                iae,
                iae_T,
            );
        }
    }
    for (length, J_1, n) in [(3000.0, 3000.0, 4.0), (2000.0, 4000.0, 2.0)] {
        let (health, _) = s2_jacobi(length, J_1, n * T, false);
        eprintln!("without the delay model, {length} m, J_1 {J_1}, h = {n} T: {health:?}");
        assert!(
            !health.stick_slip_free(),
            "{length} m, h = {n} T: {health:?}"
        );
    }
}

/// Off bottom, a speed step of 10 %: the largest error of `m_hat` against the plant's string
/// torque over the next second, with the command reaching the drive a step late.
fn estimate_error(length: f64, J_1: f64, mode: ControlMode, delayed: bool) -> f64 {
    let (pp, cp) = delayed_rig(length, J_1, mode, delayed);
    Rig::new(&pp, &cp, Scheme::Jacobi)
        .unwrap()
        .speed_step_estimate(OMEGA_R, 30.0)
        .m_hat_error
}

/// A fast command step reads as string torque when the estimator is fed a command the drive
/// gets a sample later: with the stiff PI's step 2-4 kN.m of error without the delay model,
/// within 0.2 kN.m with it (the Gauss-Seidel figure, design §10.6); with PI_m's within
/// 0.05 kN.m.
#[test]
fn the_torque_estimate_follows_a_command_step_with_the_delay_modelled() {
    for (length, J_1) in [(3000.0, 3000.0), (1500.0, 2000.0)] {
        let stiff = estimate_error(length, J_1, ControlMode::StiffPi, true);
        let stiff_plain = estimate_error(length, J_1, ControlMode::StiffPi, false);
        let pim = estimate_error(length, J_1, ControlMode::PiTorqueFeedback, true);
        eprintln!(
            "{length} m, J_1 {J_1}: |m_hat - m| stiff PI {:.2} kN.m ({:.2} without the delay \
             model), PI_m {:.3} kN.m",
            stiff / 1e3,
            stiff_plain / 1e3,
            pim / 1e3
        );
        assert!(
            stiff < 200.0 && stiff_plain > 1.5e3,
            "{length} m: {stiff}, {stiff_plain}"
        );
        assert!(pim < 50.0, "{length} m: {pim}");
    }
}

/// The FMU models the delay on every step of one sample or longer that gets a sample
/// designed for it (up to the controller's longest sample time, 0.1 s), and not on shorter
/// steps (the delay is then a fraction of a sample) or on steps no design takes (samples on
/// held inputs); with the parameter off, never. A step beyond the validated 30 ms is logged
/// once, saying which of the two it got.
#[test]
fn the_fmu_models_the_delay_on_every_step_of_one_sample_or_longer() {
    let T = ControllerParams::DEFAULT.T;
    for (param, n, expected) in [
        (true, 0.5, false),
        (true, 1.0, true),
        (true, 3.0, true),
        (true, 4.0, true),
        (true, 8.0, true),
        (true, 24.0, false),
        (false, 2.0, false),
    ] {
        let mut fmu = ControllerFmu::blank();
        fmu.p.command_delayed = param;
        fmu.initialize().unwrap();
        let mut t = 0.0;
        for _ in 0..3 {
            fmu.do_step(t, n * T).unwrap();
            t += n * T;
        }
        assert_eq!(
            fmu.controller().unwrap().command_delayed(),
            expected,
            "parameter {param}, h = {n} T"
        );
        let told = fmu.take_log();
        assert_eq!(told.is_some(), n * T > 0.03, "h = {n} T: {told:?}");
        if let Some(line) = told {
            assert!(line.contains("longer than 0.03 s"), "{line}");
            let designed = n * T <= 0.1;
            assert_eq!(line.contains("one sample designed"), designed, "{line}");
            assert_eq!(line.contains("held over it"), !designed, "{line}");
            fmu.do_step(t, n * T).unwrap();
            assert_eq!(fmu.take_log(), None);
        }
    }
}

/// Steps of 30 ms (6 T): one sample designed for the step, S2 at 60 rpm and 15 t healthy on
/// six rigs under either master (with the delay modelled under Jacobi), the IAE within 3 % of
/// the same master at `h` = T. Running the samples at T on the inputs held over such a step
/// chattered or stalled on 7 of these 12 loops.
#[test]
fn s2_stays_healthy_on_steps_of_30_ms_under_either_master() {
    let T = ControllerParams::DEFAULT.T;
    for (length, J_1) in RIGS.into_iter().chain([(5000.0, 3000.0)]) {
        for (scheme, delayed) in [(Scheme::GaussSeidel, false), (Scheme::Jacobi, true)] {
            let (_, iae_T) = s2_coupled(length, J_1, T, scheme, delayed);
            let (health, iae) = s2_coupled(length, J_1, 6.0 * T, scheme, delayed);
            let case = format!("{length} m, J_1 {J_1}, {scheme:?}, h = 30 ms");
            assert_healthy_as_at_T(&case, &health, iae, iae_T);
        }
    }
}

/// The stuck bit of S4 (70 t, beyond the drive's limit, the operator asking for 60 rpm) with
/// steps of 40 ms (8 T): the back-spin supervisor holds it and hands it back, and when the
/// driller lowers WoB to 15 t the bit frees and drilling resumes, in every mode on four rigs
/// under either master, with the motor never turning backwards by more than 0.1 rad/s. With
/// the samples run at T on held inputs, under Jacobi none of the 12 loops freed the bit: the
/// supervisor cycled between its hold and its return, with the motor near rest.
#[test]
fn a_stuck_bit_frees_on_steps_of_40_ms_in_every_mode() {
    let T = ControllerParams::DEFAULT.T;
    for (length, J_1) in [
        (3000.0, 3000.0),
        (1500.0, 2000.0),
        (2000.0, 4000.0),
        (4000.0, 2400.0),
    ] {
        for mode in [
            ControlMode::StiffPi,
            ControlMode::PiTorqueFeedback,
            ControlMode::SoftSpeed,
        ] {
            for (scheme, delayed) in [(Scheme::GaussSeidel, false), (Scheme::Jacobi, true)] {
                let (mut pp, cp) = delayed_rig(length, J_1, mode, delayed);
                pp.omega_init = OMEGA_R;
                let mut cl = ClosedLoop::new(&pp, &cp, 8.0 * T, scheme).unwrap();
                let rec = cl
                    .run(200.0, 1, |t, _| harness::Operator {
                        omega_R_op: OMEGA_R,
                        WoB: harness::freeing_weight(t, 15.0, 5.0),
                        bit_on_bottom: true,
                        ..Default::default()
                    })
                    .unwrap();
                let mut seq = vec![0];
                for p in &rec {
                    if *seq.last().unwrap() != p.ctrl.backspin_state {
                        seq.push(p.ctrl.backspin_state);
                    }
                }
                let slowest = rec.iter().map(|p| p.plant.omega_1).fold(f64::MAX, f64::min);
                let end: Vec<f64> = rec
                    .iter()
                    .filter(|p| p.t > 185.0)
                    .map(|p| p.plant.omega_1)
                    .collect();
                let fin = end.iter().sum::<f64>() / end.len() as f64 / OMEGA_R;
                eprintln!(
                    "{length} m, {mode:?}, {scheme:?}: states {seq:?}, slowest motor {slowest:.3} \
                     rad/s, final {:.1} %",
                    100.0 * fin
                );
                let case = format!("{length} m, {mode:?}, {scheme:?}");
                assert_eq!(seq, vec![0, 1, 3, 0], "{case}");
                assert!(slowest > -0.1, "{case}: motor at {slowest} rad/s");
                assert!((fin - 1.0).abs() < 0.05, "{case}: final speed {fin}");
            }
        }
    }
}

/// A start from rest off bottom with the drive's reported torque connected (the
/// identification of design §10.3), then the bit on bottom and 15 t over 20 s: whatever the
/// parameter said, the controller ends with the delay model the master needs (on under
/// Jacobi at `h` = T, 2T and 4T, off under Gauss-Seidel), the drive's inertia identified
/// within 1 % and its torque lag within 2 %, and healthy drilling.
#[test]
fn a_start_from_rest_identifies_the_masters_delay() {
    let T = ControllerParams::DEFAULT.T;
    for (length, J_1) in [(3000.0, 3000.0), (1500.0, 2000.0), (2000.0, 4000.0)] {
        for (scheme, n, param) in [
            (Scheme::Jacobi, 1.0, false),
            (Scheme::Jacobi, 2.0, false),
            (Scheme::Jacobi, 4.0, false),
            (Scheme::Jacobi, 4.0, true),
            (Scheme::Jacobi, 2.0, true),
            (Scheme::GaussSeidel, 1.0, true),
            (Scheme::GaussSeidel, 4.0, true),
        ] {
            let (pp, cp) = delayed_rig(length, J_1, ControlMode::PiTorqueFeedback, param);
            let mut cl = ClosedLoop::new(&pp, &cp, n * T, scheme).unwrap();
            let rec = cl.run(70.0, 1, startup_operator(OMEGA_R, 15.0)).unwrap();
            let last = rec.last().unwrap().ctrl;
            let health = Health::of(&rec, 50.0, 70.0, OMEGA_R);
            let what = format!("{length} m, J_1 {J_1}, {scheme:?}, h = {n} T, parameter {param}");
            eprintln!(
                "{what}: delay model {}, J_1_ident {}, T_sigma_hat {:.4} s, {health:?}",
                last.command_delayed, last.J_1_ident, last.T_sigma_hat
            );
            assert_eq!(last.J_1_ident, 1, "{what}");
            assert!(
                (last.J_1_id / J_1 - 1.0).abs() < 0.01,
                "{what}: J_1_id {}",
                last.J_1_id
            );
            assert_eq!(last.command_delayed, scheme == Scheme::Jacobi, "{what}");
            assert!(
                (last.T_sigma_hat / pp.T_sigma - 1.0).abs() < 0.02,
                "{what}: {}",
                last.T_sigma_hat
            );
            assert!(health.stick_slip_free(), "{what}: {health:?}");
        }
    }
}

/// Without the drive's reported torque nothing tells the two masters apart: the
/// identification is accepted and the parameter stays in use (with the torque lag).
#[test]
fn without_the_reported_torque_the_parameter_stays() {
    let T = ControllerParams::DEFAULT.T;
    for param in [false, true] {
        let (pp, cp) = delayed_rig(3000.0, 3000.0, ControlMode::PiTorqueFeedback, param);
        let mut cl = ClosedLoop::new(&pp, &cp, 2.0 * T, Scheme::Jacobi).unwrap();
        cl.disconnect_m_1 = true;
        let rec = cl.run(30.0, 1, startup_operator(OMEGA_R, 0.0)).unwrap();
        let last = rec.last().unwrap().ctrl;
        assert_eq!(last.J_1_ident, 1, "parameter {param}");
        assert_eq!(last.command_delayed, param);
        assert_eq!(last.T_sigma_hat, cp.T_sigma);
    }
}
