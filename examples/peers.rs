#![allow(non_snake_case)]
//! Mode 1 beside the published peers (design §4.7): the S2 envelopes (20 s WoB ramp, health
//! criterion; bisection on [0, 40] t to 0.5 t) of the stiff PI (mode 0), SoftTorque (2),
//! ZTorque (3) and PI_m (1) on named rigs at 40/60/80 rpm, with the controller's speed and
//! drive-torque inputs wired only (or every input with `wiring=every`), as a Markdown table
//! with the ratio of mode 1 to the best peer:
//! `cargo run --release --example peers -- rigs=default,l1500_J2000,l2000_J5000,well_a`
mod common;

use drillstring::control::controller::ControlMode;
use harness::{named_rig, s2_envelope_wired, Wiring};

fn main() {
    let args = common::Args::parse();
    let rigs = args
        .0
        .get("rigs")
        .map(String::as_str)
        .unwrap_or("default,l1500_J2000,l2000_J5000,well_a")
        .to_string();
    let wiring = match args.0.get("wiring").map(String::as_str) {
        Some("every") => Wiring::ALL,
        _ => Wiring::SPEED_TORQUE,
    };
    let modes = [
        ControlMode::StiffPublished,
        ControlMode::SoftTorque,
        ControlMode::ZTorque,
        ControlMode::PiTorqueFeedback,
    ];
    println!(
        "wiring: {}",
        if wiring == Wiring::ALL {
            "every input"
        } else {
            "speed and torque"
        }
    );
    println!(
        "| rig, speed | stiff (0) | SoftTorque (2) | ZTorque (3) | PI_m (1) | 1 / best peer |"
    );
    println!("|---|---|---|---|---|---|");
    for rig in rigs.split(',') {
        for &rpm in &args.list("rpm", "40,60,80") {
            let w = rpm * std::f64::consts::PI / 30.0;
            let e: Vec<f64> = modes
                .iter()
                .map(|&mode| {
                    let (pp, mut cp) = named_rig(rig, mode).expect("rig name");
                    cp.identify.enabled = false;
                    s2_envelope_wired(&pp, &cp, w, 40.0, 0.5, wiring).unwrap()
                })
                .collect();
            let best = e[..3].iter().cloned().fold(0.0, f64::max);
            let ratio = if best > 0.0 {
                format!("{:.2}", e[3] / best)
            } else {
                "-".into()
            };
            println!(
                "| {rig}, {rpm} rpm | {:.1} | {:.1} | {:.1} | {:.1} | {ratio} |",
                e[0], e[1], e[2], e[3]
            );
        }
    }
}
