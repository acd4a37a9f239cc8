//! Large-signal drilling (design §11): the S2 stick-slip-free envelope with the 20 s WoB ramp
//! (health criterion: SSS < 0.1, mean bit speed within 5 %, command peak-to-peak < 20 kN.m),
//! PI + torque feedback against the stiff PI, on the default rig and on rigs of other string
//! lengths and top drives.
#![allow(non_snake_case)]

use drillstring::control::controller::{ControlMode, ControllerParams};
use drillstring::control::stuck_bit::HOLD_ACCEL_FRACTION;
use drillstring::plant::PlantParams;
use harness::{bit_torque_per_tonne, known_rig, s2_drilling, s2_envelope, Operator, Rig, Scheme};

const RPM: [f64; 3] = [40.0, 60.0, 80.0];

fn rpm(v: f64) -> f64 {
    v * std::f64::consts::PI / 30.0
}

/// Envelope (t) at 40, 60, 80 rpm, bisection on [0, 40] t to 0.5 t.
fn envelopes(pp: &PlantParams, cp: &ControllerParams) -> Vec<f64> {
    RPM.iter()
        .map(|&r| s2_envelope(pp, cp, rpm(r), 40.0, 0.5).unwrap())
        .collect()
}

/// Mode 1 carries at least 1.5 times the weight of the stiff PI at 40, 60 and 80 rpm on four
/// rigs; on the default rig at least 25 t at 60 rpm. The same holds with the bit torque per
/// weight known from the start (`k_WoB`: the weight-on-bit feedforward and the breakaway
/// schedule act from the first stand, design §11.6-11.7).
#[test]
fn envelope_is_at_least_one_and_a_half_times_the_stiff_pi() {
    for (length, J_1) in [
        (3000.0, 3000.0),
        (1500.0, 2000.0),
        (2000.0, 5000.0),
        (5000.0, 3000.0),
    ] {
        let (pp, stiff) = known_rig(length, J_1, ControlMode::StiffPi);
        let (_, pim) = known_rig(length, J_1, ControlMode::PiTorqueFeedback);
        let known = ControllerParams {
            k_WoB: bit_torque_per_tonne(&pp, rpm(60.0)),
            ..pim.clone()
        };
        let e0 = envelopes(&pp, &stiff);
        let e1 = envelopes(&pp, &pim);
        let e2 = envelopes(&pp, &known);
        eprintln!(
            "{length} m, J_1 {J_1}: stiff PI {e0:?} t, PI_m {e1:?} t, with k_WoB known {e2:?} t \
             at {RPM:?} rpm"
        );
        for e in [&e1, &e2] {
            for i in 0..RPM.len() {
                assert!(
                    e[i] >= 1.5 * e0[i],
                    "{length} m, J_1 {J_1}, {} rpm: {} t against the stiff PI's {} t",
                    RPM[i],
                    e[i],
                    e0[i]
                );
            }
            if (length, J_1) == (3000.0, 3000.0) {
                assert!(e[1] >= 25.0, "default rig at 60 rpm: {} t", e[1]);
            }
        }
    }
}

/// The stuck-bit hold is what carries the weight: without it, the bit that sticks during the
/// ramp (PI_m's speed sag) is wound by PI_m's stall at a third of the reference and the loop
/// ends in stick-slip at 25 t on the default rig; with it, the same run is healthy.
#[test]
fn the_stuck_bit_hold_frees_the_bit_that_pi_m_stalls() {
    let (pp, cp) = known_rig(3000.0, 3000.0, ControlMode::PiTorqueFeedback);
    let off = ControllerParams {
        stuck_bit_hold: false,
        ..cp.clone()
    };
    let (h_on, _) = s2_drilling(&pp, &cp, rpm(60.0), 25.0).unwrap();
    let (h_off, _) = s2_drilling(&pp, &off, rpm(60.0), 25.0).unwrap();
    eprintln!("25 t at 60 rpm: with the hold {h_on:?}, without {h_off:?}");
    assert!(h_on.stick_slip_free(), "{h_on:?}");
    assert!(!h_off.stick_slip_free(), "{h_off:?}");
}

/// A start from rest with the bit on bottom at 15 t (the bit stuck) ends in steady drilling
/// on the default rig, on heavy top drives and on short and long strings: the bit within 5 %
/// of the reference over 70-100 s, and the loop-health watchdog never leaves the full design.
/// The stuck-bit hold engages in the first sample and takes the motor up its ramp: the
/// command stays within -0.02 to 0.25 of the torque limit over the first second (PI_m alone
/// answered the step with the full torque, and the hold, engaging a few samples later,
/// braked that back to -0.5 of the limit). A torque kick at the start sends
/// the torque estimator through a transient whose `mdot_hat` reads, for tens of ms, as a bit
/// far faster than the reference; had that released the hold, it could not engage again for
/// a tool-side period, and on the heavy drives of short strings PI_m winding the stuck string
/// chattered: the watchdog fell back to the soft-speed PI and the loop stick-slipped.
#[test]
fn a_start_up_on_bottom_settles_on_every_rig() {
    let w = rpm(60.0);
    for (length, J_1) in [
        (3000.0, 3000.0),
        (2000.0, 4000.0),
        (2000.0, 5000.0),
        (1000.0, 3000.0),
        (1500.0, 2000.0),
        (4000.0, 2400.0),
        (5000.0, 6000.0),
    ] {
        let (pp, cp) = known_rig(length, J_1, ControlMode::PiTorqueFeedback);
        let mut rig = Rig::new(&pp, &cp, Scheme::Jacobi).unwrap();
        let op = Operator::drilling(w, 15.0, 50e3);
        let (mut lo, mut hi, mut wd) = (f64::INFINITY, 0.0f64, 0);
        // the command over the first second, as a share of the torque limit in use
        let (mut m_lo, mut m_hi) = (0.0f64, 0.0f64);
        for k in 0..(100.0 / rig.h) as usize {
            let t = k as f64 * rig.h;
            let (y, o) = rig.step(&op);
            wd = wd.max(o.watchdog_state);
            if t < 1.0 {
                m_lo = m_lo.min(o.m_1R / o.M_max);
                m_hi = m_hi.max(o.m_1R / o.M_max);
            }
            if t >= 70.0 {
                lo = lo.min(y.omega_2 / w);
                hi = hi.max(y.omega_2 / w);
            }
        }
        eprintln!(
            "{length} m, J_1 {J_1}: bit {lo:.3}-{hi:.3} of the reference, watchdog <= {wd}, \
             command in the first second {m_lo:.3}-{m_hi:.3} of the limit"
        );
        assert_eq!(wd, 0, "{length} m, J_1 {J_1}");
        // the hold takes the motor up its ramp (HOLD_ACCEL_FRACTION of the drive's
        // acceleration) from the first sample: no full-torque kick, no torque reversal
        assert!(
            m_hi < 2.5 * HOLD_ACCEL_FRACTION && m_lo > -0.02,
            "{length} m, J_1 {J_1}: {m_lo}-{m_hi}"
        );
        assert!(lo > 0.95 && hi < 1.05, "{length} m, J_1 {J_1}: {lo}-{hi}");
    }
}
