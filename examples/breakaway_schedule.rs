#![allow(non_snake_case)]
//! The breakaway schedule (design §11.7) against the lowest peak of any top (§11.5):
//! `cargo run --release --example breakaway_schedule -- [rpm=60] [wob=15] [set=rigs|strings]`.
//! `set=rigs` (default): the four rigs of the back-spin freeing test, start-up on bottom and
//! freeing after the hold, with the bit torque per weight known and without it (PI_m's).
//! `set=strings`: the default rig's length and drive with other collars, pipe, tool and bit
//! friction, the same two events. Each line: motor peak, bit margin and peak over the bound.
mod common;

use drillstring::control::controller::{ControlMode, ControllerParams};
use drillstring::plant::PlantParams;
use harness::breakaway::{compare, CompareOptions, Comparison};
use harness::{
    bit_torque_per_tonne, freeing_weight, known_rig, other_strings_and_bits, Operator, Rig, Scheme,
    FREEING_START,
};
use std::f64::consts::PI;

/// The back-spin freeing test's weight (as `tests/breakaway_bound.rs`), dropped to `wob`.
fn freeing(omega_R: f64, wob: f64, t: f64) -> Operator {
    Operator::drilling(omega_R, freeing_weight(t, wob, 5.0), 50e3)
}

fn line(c: &Result<Comparison, String>) -> String {
    match c {
        Ok(c) => format!(
            "{:>4.0} % (margin {:>3.0} %) {:.3}",
            100.0 * c.peak,
            100.0 * c.margin,
            c.peak / c.bound
        ),
        Err(e) => e.clone(),
    }
}

fn main() {
    let args = common::Args::parse();
    let omega_R = args.list("rpm", "60")[0] * PI / 30.0;
    let wob = args.list("wob", "15")[0];
    let set = args.0.get("set").map_or("rigs", |s| s.as_str());
    let mut cases: Vec<(String, PlantParams, ControllerParams)> = vec![];
    if set == "strings" {
        for (name, pp) in other_strings_and_bits() {
            let cp = ControllerParams {
                geometry: pp.geometry,
                mode: ControlMode::PiTorqueFeedback,
                ..ControllerParams::default()
            };
            cases.push((name.to_string(), pp, cp));
        }
    } else {
        for (J_1, length) in [
            (3000.0, 3000.0),
            (4000.0, 2000.0),
            (2000.0, 1500.0),
            (2400.0, 4000.0),
        ] {
            let (pp, cp) = known_rig(length, J_1, ControlMode::PiTorqueFeedback);
            cases.push((format!("{length} m, J_1 {J_1}"), pp, cp));
        }
    }
    println!(
        "{:.0} rpm, {wob} t: motor peak (bit margin) and peak over the lowest peak of any top",
        omega_R * 30.0 / PI
    );
    println!("case | event | with k known | PI_m (k unknown)");
    for (name, pp, cp) in &cases {
        for (event, free) in [
            ("start-up on bottom", false),
            ("freeing after the hold", true),
        ] {
            let run = |k_WoB: f64| {
                let cp = ControllerParams {
                    k_WoB,
                    ..cp.clone()
                };
                let r = Rig::new(pp, &cp, Scheme::Jacobi).unwrap();
                let o = CompareOptions::default();
                if free {
                    compare(r, |t| freeing(omega_R, wob, t), FREEING_START, &o)
                } else {
                    compare(r, |_| Operator::drilling(omega_R, wob, 50e3), 0.0, &o)
                }
            };
            let known = run(bit_torque_per_tonne(pp, omega_R));
            let unknown = run(0.0);
            println!("{name} | {event} | {} | {}", line(&known), line(&unknown));
        }
    }
}
