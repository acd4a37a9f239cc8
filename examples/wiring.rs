//! What each of the driller's signals buys (design §11.8): the S2 envelope (t) at 40, 60 and
//! 80 rpm and the S2 IAE at 15 t and 60 rpm of mode 1 on four rigs, first stand (the bit torque
//! per weight unknown), for each wiring: speed only (`m_1` not connected), speed and torque,
//! then `bit_on_bottom` and `WoB` added. Stiffness-proportional string damping (the plant's
//! default), the string turning at the reference from the start (the S2 protocol).
//!
//! `cargo run --release --example wiring`
#![allow(non_snake_case)]

use drillstring::control::controller::{ControlMode, ControllerParams};
use drillstring::plant::PlantParams;
use harness::{known_rig, Health, Scheme, Wiring};

const RIGS: [(f64, f64); 4] = harness::FOUR_RIGS;

fn rpm(v: f64) -> f64 {
    v * std::f64::consts::PI / 30.0
}

/// The S2 run of one wiring (`m_1` connected or not): its health over `50..70 s` and IAE.
fn s2(
    pp: &PlantParams,
    cp: &ControllerParams,
    omega: f64,
    WoB: f64,
    w: Wiring,
    m_1: bool,
) -> (bool, f64) {
    let p = PlantParams {
        omega_init: omega,
        ..*pp
    };
    let mut cl = harness::ClosedLoop::new(&p, cp, cp.T, Scheme::GaussSeidel).unwrap();
    cl.wiring = w;
    cl.disconnect_m_1 = !m_1;
    let rec = cl
        .run(70.0, 1, |t, _| harness::Operator {
            omega_R_op: omega,
            WoB: WoB * ((t - 5.0) / 20.0).clamp(0.0, 1.0),
            bit_on_bottom: true,
            ..harness::Operator::default()
        })
        .unwrap();
    let iae = rec
        .iter()
        .map(|p| (p.plant.omega_1 - omega).abs() * cp.T)
        .sum();
    (Health::of(&rec, 50.0, 70.0, omega).stick_slip_free(), iae)
}

fn main() {
    let wirings = [
        ("speed only", Wiring::SPEED_TORQUE, false),
        ("speed + torque", Wiring::SPEED_TORQUE, true),
        (
            "+ bit_on_bottom",
            Wiring {
                bit_on_bottom: true,
                WoB: false,
            },
            true,
        ),
        ("+ WoB", Wiring::ALL, true),
    ];
    println!("| rig | wiring | envelope 40 / 60 / 80 rpm (t) | S2 IAE 15 t, 60 rpm (rad) |");
    println!("|---|---|---|---|");
    for (length, J_1) in RIGS {
        let (pp, cp) = known_rig(length, J_1, ControlMode::PiTorqueFeedback);
        for (name, w, m_1) in wirings {
            let env: Vec<f64> = [40.0, 60.0, 80.0]
                .iter()
                .map(|&r| {
                    let omega = rpm(r);
                    if s2(&pp, &cp, omega, 40.0, w, m_1).0 {
                        return 40.0;
                    }
                    harness::largest_passing(0.0, 40.0, 0.5, |m| {
                        Ok::<_, ()>(s2(&pp, &cp, omega, m, w, m_1).0)
                    })
                    .unwrap()
                })
                .collect();
            let (_, iae) = s2(&pp, &cp, rpm(60.0), 15.0, w, m_1);
            println!(
                "| {length} m, J_1 {J_1} | {name} | {:.1} / {:.1} / {:.1} | {iae:.1} |",
                env[0], env[1], env[2]
            );
        }
    }
}
