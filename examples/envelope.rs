#![allow(non_snake_case)]
//! S2 envelopes (20 s WoB ramp, health criterion) for modes and speeds on a rig:
//! `cargo run --release --example envelope -- mode=0,1 rpm=40,60,80 l=3000 J1=3000 ...`
mod common;

use drillstring::control::controller::ControlMode;
use harness::{known_rig, s2_drilling, s2_envelope};

fn main() {
    let args = common::Args::parse();
    let kv = &args.0;
    let g = |k: &str, d: &str| args.list(k, d);
    let l = g("l", "3000")[0];
    let J1 = g("J1", "3000")[0];
    for &mode in &g("mode", "0,1") {
        let (pp, mut cp) = known_rig(l, J1, ControlMode::from_i32(mode as i32).unwrap());
        cp.identify.enabled = false;
        let mut line = format!("l={l} J1={J1} mode={mode}:");
        for &rpm in &g("rpm", "40,60,80") {
            let w = rpm * std::f64::consts::PI / 30.0;
            if kv.contains_key("scan") {
                let mut m = String::new();
                for k in 1..=20 {
                    let wob = 2.0 * k as f64;
                    let (h, _) = s2_drilling(&pp, &cp, w, wob).unwrap();
                    m.push(if h.stick_slip_free() {
                        '+'
                    } else if h.SSS < 0.1 {
                        'c'
                    } else {
                        '.'
                    });
                }
                line += &format!(" {rpm}rpm [{m}]");
            } else if let Some(wob) = kv.get("wob") {
                let wob: f64 = wob.parse().unwrap();
                let (h, iae) = s2_drilling(&pp, &cp, w, wob).unwrap();
                line += &format!(
                    " {rpm}rpm@{wob}t SSS={:.3} dw={:+.3} p2p={:.0} iae={iae:.1} ok={}",
                    h.SSS,
                    h.speed_error,
                    h.m_1R_p2p,
                    h.stick_slip_free()
                );
            } else {
                let e = s2_envelope(&pp, &cp, w, 40.0, 0.5).unwrap();
                line += &format!(" {rpm}rpm {e:.2}t");
            }
        }
        println!("{line}");
    }
}
