#![allow(non_snake_case)]
//! Where S2's motor-speed IAE comes from (design §11.4): the IAE while the bit slides during
//! the ramp (to its first stick), while it is stuck (to its last breakaway) and from the last
//! breakaway on, for mode 1 on a rig:
//! `cargo run --release --example s2_iae -- l=3000 J1=3000 rpm=60 wob=15`.
mod common;

use drillstring::control::controller::ControlMode;
use harness::{known_rig, s2_record};

fn main() {
    let args = common::Args::parse();
    let g = |k: &str, d: &str| args.list(k, d)[0];
    let (l, J_1, rpm, wob) = (
        g("l", "3000"),
        g("J1", "3000"),
        g("rpm", "60"),
        g("wob", "15"),
    );
    let w = rpm * std::f64::consts::PI / 30.0;
    let (pp, cp) = known_rig(l, J_1, ControlMode::PiTorqueFeedback);
    let rec = s2_record(&pp, &cp, w, wob).unwrap();
    let iae: Vec<f64> = rec
        .iter()
        .scan(0.0, |a, p| {
            *a += (p.plant.omega_1 - w).abs() * cp.T;
            Some(*a)
        })
        .collect();
    let first_stick = rec.iter().position(|p| p.plant.bit_stuck);
    let last_free = rec
        .windows(2)
        .rposition(|p| p[0].plant.bit_stuck && !p[1].plant.bit_stuck)
        .map(|i| i + 1);
    let total = *iae.last().unwrap();
    match (first_stick, last_free) {
        (Some(s), Some(f)) => println!(
            "l={l} J1={J_1} {rpm} rpm {wob} t: IAE {total:.1} rad = {:.1} sliding (to {:.1} s) + \
             {:.1} stuck + {:.1} from the last breakaway ({:.1} s)",
            iae[s],
            rec[s].t,
            iae[f] - iae[s],
            total - iae[f],
            rec[f].t
        ),
        _ => println!("l={l} J1={J_1} {rpm} rpm {wob} t: IAE {total:.1} rad, the bit never sticks"),
    }
}
