//! The weight-on-bit feedforward (design §11.6): the bit torque per weight identified while
//! drilling steadily, on bits of other friction and size; S2 on the next stand (the weight
//! ramped again with what the first stand taught) with a motor-speed IAE below 10 rad at
//! 60 rpm and healthy drilling on six rigs; the same from the first stand when the bit torque
//! per weight is given; a noisy weight reading; a lift, the next ramp and a stuck bit after
//! the identification.
#![allow(non_snake_case)]

use drillstring::control::controller::{ControlMode, ControllerParams};
use drillstring::plant::PlantParams;
use harness::{
    bit_torque_per_tonne, known_rig, s2_record, s2_record_next_stand, ClosedLoop, Health, Operator,
    Point, Scheme,
};
use std::f64::consts::PI;

const OMEGA: f64 = 2.0 * PI;
const WOB: f64 = 15.0;

/// Pipe length (m) and top-drive inertia (kg.m^2) of the rigs.
const RIGS: [(f64, f64); 6] = [
    (3000.0, 3000.0),
    (1500.0, 2000.0),
    (2000.0, 4000.0),
    (4000.0, 2400.0),
    (1000.0, 3000.0),
    (5000.0, 3000.0),
];

/// The motor-speed IAE (rad) of an S2 record and the health of its settled window.
fn iae_health(rec: &[Point], T: f64) -> (f64, Health) {
    let iae = rec
        .iter()
        .map(|p| (p.plant.omega_1 - OMEGA).abs() * T)
        .sum();
    (iae, Health::of(rec, 50.0, 70.0, OMEGA))
}

/// On the next stand the feedforward carries the weight's torque: S2's IAE at 60 rpm and
/// 15 t is at most 10 rad on five rigs (14 on the 5000 m string, where PI_m alone has 94) and
/// drilling is healthy; with the feedforward off, the same protocol has the IAE of PI_m
/// alone (19-94 rad).
#[test]
fn s2_on_the_next_stand_keeps_the_motor_speed() {
    for (length, J_1) in RIGS {
        let (pp, cp) = known_rig(length, J_1, ControlMode::PiTorqueFeedback);
        let rec = s2_record_next_stand(&pp, &cp, OMEGA, WOB, 0.0).unwrap();
        let (iae, health) = iae_health(&rec, cp.T);
        let off = ControllerParams {
            WoB_feedforward: false,
            ..cp.clone()
        };
        let (iae_off, _) = iae_health(
            &s2_record_next_stand(&pp, &off, OMEGA, WOB, 0.0).unwrap(),
            cp.T,
        );
        let k = rec[0].ctrl.k_WoB_hat;
        let k_plant = bit_torque_per_tonne(&pp, OMEGA);
        eprintln!(
            "{length} m, J_1 {J_1}: k_WoB_hat {k:.1} N.m/t (plant {k_plant:.1}), IAE {iae:.1} rad \
             ({iae_off:.1} without the feedforward), {health:?}"
        );
        assert!(
            (k / k_plant - 1.0).abs() < 0.01,
            "{length} m: k {k} against {k_plant}"
        );
        assert!(health.stick_slip_free(), "{length} m: {health:?}");
        let limit = if length >= 5000.0 { 15.0 } else { 10.0 };
        assert!(iae <= limit, "{length} m: IAE {iae} rad");
        assert!(iae_off > 1.5 * iae, "{length} m: {iae_off} against {iae}");
    }
}

/// Bits of other friction and radius: the identified bit torque per weight is within 1 % of
/// the plant's, and the next stand's S2 keeps its IAE below 10 rad on the default rig.
#[test]
fn identifies_the_bit_torque_of_other_bits() {
    for (mu_s, mu_c, r_bit) in [
        (0.6, 0.3, 0.108),
        (1.0, 0.7, 0.108),
        (0.8, 0.5, 0.075),
        (0.8, 0.5, 0.15),
    ] {
        let (pp, cp) = known_rig(3000.0, 3000.0, ControlMode::PiTorqueFeedback);
        let pp = PlantParams {
            mu_s,
            mu_c,
            r_bit,
            ..pp
        };
        // the same Coulomb torque at the bit whatever the bit: 15 t of the default bit
        let W = WOB * 0.5 * 0.108 / (mu_c * r_bit);
        let rec = s2_record_next_stand(&pp, &cp, OMEGA, W, 0.0).unwrap();
        let (iae, health) = iae_health(&rec, cp.T);
        let k = rec[0].ctrl.k_WoB_hat;
        let k_plant = bit_torque_per_tonne(&pp, OMEGA);
        eprintln!(
            "mu_s {mu_s}, mu_c {mu_c}, r_bit {r_bit} m, {W:.1} t: k_WoB_hat {k:.1} N.m/t \
             (plant {k_plant:.1}), IAE {iae:.1} rad, {health:?}"
        );
        assert!((k / k_plant - 1.0).abs() < 0.01, "k {k} against {k_plant}");
        assert!(health.stick_slip_free(), "{health:?}");
        assert!(iae <= 10.0, "IAE {iae} rad");
    }
}

/// A bit torque per weight given as the parameter feeds the first stand: S2's IAE at 60 rpm
/// is below 10 rad (43 rad without it). A value 20 % off is corrected by the identification
/// on that stand.
#[test]
fn a_given_bit_torque_per_weight_feeds_the_first_stand() {
    let (pp, cp) = known_rig(3000.0, 3000.0, ControlMode::PiTorqueFeedback);
    let k_plant = bit_torque_per_tonne(&pp, OMEGA);
    let plain = iae_health(&s2_record(&pp, &cp, OMEGA, WOB).unwrap(), cp.T);
    for f in [1.0, 0.8, 1.2] {
        let given = ControllerParams {
            k_WoB: f * k_plant,
            ..cp.clone()
        };
        let rec = s2_record(&pp, &given, OMEGA, WOB).unwrap();
        let (iae, health) = iae_health(&rec, cp.T);
        let k_end = rec.last().unwrap().ctrl.k_WoB_hat;
        eprintln!(
            "k_WoB {:.1}: IAE {iae:.1} rad ({:.1} with k_WoB 0), k_WoB_hat at 70 s {k_end:.1}, \
             {health:?}",
            f * k_plant,
            plain.0
        );
        assert!(health.stick_slip_free(), "{f}: {health:?}");
        assert!((k_end / k_plant - 1.0).abs() < 0.01, "{f}: {k_end}");
        if f == 1.0 {
            assert!(iae <= 10.0, "IAE {iae} rad");
        }
        assert!(iae < 0.7 * plain.0, "{f}: IAE {iae} against {}", plain.0);
    }
    assert!(plain.0 > 30.0, "{}", plain.0);
}

/// After a stand that identified the bit torque per weight: the bit lifted at once (15 t to
/// 0), back on bottom with S2's ramp, then the weight raised to 70 t within 10 s (beyond the
/// drive's limit: the bit sticks, S4) and lowered to 15 t within 5 s. On four rigs the lift
/// (not fed) does not reverse the motor, the second ramp keeps it within 0.8-1.2 of the
/// reference (PI_m alone: 0.29-2.6), the
/// supervisor holds the stuck string and hands it back (states 0-1-3-0), the motor never
/// turns backwards and drilling resumes at the reference.
#[test]
fn lift_ramp_and_a_stuck_bit_after_the_identification() {
    for (length, J_1) in [
        (3000.0, 3000.0),
        (1500.0, 2000.0),
        (2000.0, 4000.0),
        (4000.0, 2400.0),
    ] {
        let (mut pp, cp) = known_rig(length, J_1, ControlMode::PiTorqueFeedback);
        pp.omega_init = OMEGA;
        let mut cl = ClosedLoop::new(&pp, &cp, cp.T, Scheme::GaussSeidel).unwrap();
        let rec = cl
            .run(400.0, 1, |t, _| {
                let (WoB, bit_on_bottom) = if t < 150.0 {
                    (WOB * ((t - 5.0) / 20.0).clamp(0.0, 1.0), true)
                } else if t < 170.0 {
                    (0.0, false)
                } else if t < 250.0 {
                    (WOB * ((t - 175.0) / 20.0).clamp(0.0, 1.0), true)
                } else if t < 330.0 {
                    (WOB + 55.0 * ((t - 250.0) / 10.0).min(1.0), true)
                } else {
                    (70.0 - 55.0 * ((t - 330.0) / 5.0).min(1.0), true)
                };
                Operator {
                    omega_R_op: OMEGA,
                    WoB,
                    bit_on_bottom,
                    ..Default::default()
                }
            })
            .unwrap();
        let speeds = |a: f64, b: f64| {
            let v: Vec<f64> = rec
                .iter()
                .filter(|p| p.t >= a && p.t < b)
                .map(|p| p.plant.omega_1 / OMEGA)
                .collect();
            let lo = v.iter().copied().fold(f64::MAX, f64::min);
            let hi = v.iter().copied().fold(f64::MIN, f64::max);
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            (lo, hi, mean)
        };
        let mut seq = vec![0];
        for p in rec.iter().filter(|p| p.t >= 250.0) {
            if *seq.last().unwrap() != p.ctrl.backspin_state {
                seq.push(p.ctrl.backspin_state);
            }
        }
        let k = rec.iter().find(|p| p.t >= 150.0).unwrap().ctrl.k_WoB_hat;
        let (lift_lo, _, _) = speeds(150.0, 170.0);
        let (ramp_lo, ramp_hi, _) = speeds(170.0, 250.0);
        let (_, _, fin) = speeds(385.0, 400.0);
        let slowest = rec.iter().map(|p| p.plant.omega_1).fold(f64::MAX, f64::min);
        eprintln!(
            "{length} m, J_1 {J_1}: k_WoB_hat {k:.1}, slowest motor at the lift {lift_lo:.2}, \
             second ramp {ramp_lo:.2}-{ramp_hi:.2}, states {seq:?}, slowest {slowest:.3} rad/s, \
             final {fin:.3}"
        );
        let case = format!("{length} m");
        assert!(
            (k / bit_torque_per_tonne(&pp, OMEGA) - 1.0).abs() < 0.01,
            "{case}: k {k}"
        );
        assert!(lift_lo > 0.0, "{case}: the motor reverses at the lift");
        assert!(
            ramp_lo > 0.8 && ramp_hi < 1.2,
            "{case}: {ramp_lo}-{ramp_hi}"
        );
        assert_eq!(seq, vec![0, 1, 3, 0], "{case}");
        assert!(slowest > -0.1, "{case}: {slowest} rad/s");
        assert!((fin - 1.0).abs() < 0.05, "{case}: final {fin}");
    }
}

/// A noisy weight reading (0.3 t RMS of white noise at every 5 ms sample, the plant getting
/// the true weight): through the feed's lag (`WOB_LAG`) the next stand stays healthy on six
/// rigs, the command's peak-to-peak at most 6 kN.m, and the bit torque per weight is still
/// identified within 1 %. Fed as read, the 2000 m / `J_1` 4000 rig stick-slipped.
#[test]
fn a_noisy_weight_reading_keeps_the_next_stand_healthy() {
    for (length, J_1) in RIGS {
        let (pp, cp) = known_rig(length, J_1, ControlMode::PiTorqueFeedback);
        let rec = s2_record_next_stand(&pp, &cp, OMEGA, WOB, 0.3).unwrap();
        let (iae, health) = iae_health(&rec, cp.T);
        let k = rec[0].ctrl.k_WoB_hat;
        eprintln!(
            "{length} m, J_1 {J_1}, 0.3 t of reading noise: k_WoB_hat {k:.1}, IAE {iae:.1} rad, \
             {health:?}"
        );
        assert!(health.stick_slip_free(), "{length} m: {health:?}");
        assert!(health.m_1R_p2p < 6e3, "{length} m: {health:?}");
        assert!(
            (k / bit_torque_per_tonne(&pp, OMEGA) - 1.0).abs() < 0.01,
            "{length} m: {k}"
        );
    }
}
