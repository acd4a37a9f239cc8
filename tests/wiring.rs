//! What the driller's signals buy (design §11.8): with the motor speed and torque wired only,
//! the on-bottom state comes from the torque signature, and the S2 envelope at 40, 60 and
//! 80 rpm stays within 10 % of the envelope with every input wired, on four rigs, first stand
//! (the bit torque per weight unknown), stiffness-proportional string damping. The full table
//! (speed only, + torque, + `bit_on_bottom`, + `WoB`, and the S2 IAE) is
//! `examples/wiring.rs`'s.
#![allow(non_snake_case)]

use drillstring::control::controller::ControlMode;
use harness::{known_rig, s2_envelope_wired, Wiring};

#[test]
fn speed_and_torque_alone_keep_the_envelope_of_every_input() {
    let mut failures = Vec::new();
    for (length, J_1) in harness::FOUR_RIGS {
        let (pp, cp) = known_rig(length, J_1, ControlMode::PiTorqueFeedback);
        for rpm in [40.0, 60.0, 80.0] {
            let omega = rpm * std::f64::consts::PI / 30.0;
            let all = s2_envelope_wired(&pp, &cp, omega, 40.0, 0.5, Wiring::ALL).unwrap();
            let st = s2_envelope_wired(&pp, &cp, omega, 40.0, 0.5, Wiring::SPEED_TORQUE).unwrap();
            println!(
                "{length} m, J_1 {J_1}, {rpm} rpm: every input {all} t, speed + torque {st} t"
            );
            if st < 0.9 * all {
                failures.push(format!(
                    "{length} m, J_1 {J_1}, {rpm} rpm: {st} t of {all} t"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
