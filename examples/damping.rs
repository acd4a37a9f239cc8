//! Mode 1 on every damping model of the plant (design §1.2): the S2 health at 15 t (stick-slip
//! severity, command peak-to-peak) at 40, 60 and 80 rpm on four rigs, every input wired,
//! first stand; the baseline of the controller's robustness to the string's damping.
//!
//! `cargo run --release --example damping`
#![allow(non_snake_case)]

use drillstring::control::controller::ControlMode;
use harness::{damping_variants, known_rig, s2_drilling};

fn main() {
    println!("| rig | damping | 40 rpm SSS, p2p (kN.m) | 60 rpm | 80 rpm |");
    println!("|---|---|---|---|---|");
    for (length, J_1) in harness::FOUR_RIGS {
        let (pp, cp) = known_rig(length, J_1, ControlMode::PiTorqueFeedback);
        for (name, d) in damping_variants() {
            let p = pp.with_damping(d);
            let cells: Vec<String> = [40.0, 60.0, 80.0]
                .iter()
                .map(|rpm| {
                    let omega = rpm * std::f64::consts::PI / 30.0;
                    let (h, _) = s2_drilling(&p, &cp, omega, 15.0).unwrap();
                    format!(
                        "{:.3}, {:.1}{}",
                        h.SSS,
                        h.m_1R_p2p / 1e3,
                        if h.stick_slip_free() {
                            ""
                        } else {
                            " (unhealthy)"
                        }
                    )
                })
                .collect();
            println!("| {length} m, J_1 {J_1} | {name} | {} |", cells.join(" | "));
        }
    }
}
