#![allow(non_snake_case)]
//! S2 (60 rpm, 15 t) at communication steps longer than `T` (design §10.5): on six rigs
//! under a Gauss-Seidel master and under a Jacobi master with `command_delayed`, the health
//! of the settled window and the motor-speed IAE, and per step how many of the 12 loops are
//! healthy: `cargo run --release --example long_steps -- h_ms=30,40,50,60,80,100`.
mod common;

use drillstring::control::controller::{ControlMode, ControllerParams};
use harness::{known_rig, s2_record_coupled, Health, Scheme};

fn main() {
    let args = common::Args::parse();
    let omega = 2.0 * std::f64::consts::PI;
    let rigs = [
        (3000.0, 3000.0),
        (1500.0, 2000.0),
        (2000.0, 4000.0),
        (1000.0, 3000.0),
        (4000.0, 2400.0),
        (5000.0, 3000.0),
    ];
    for h_ms in args.list("h_ms", "30,40,50") {
        let h = 1e-3 * h_ms;
        let mut healthy = 0;
        for (l, J_1) in rigs {
            for (scheme, delayed) in [(Scheme::GaussSeidel, false), (Scheme::Jacobi, true)] {
                let (pp, cp) = known_rig(l, J_1, ControlMode::PiTorqueFeedback);
                let cp = ControllerParams {
                    command_delayed: delayed,
                    ..cp
                };
                let rec = s2_record_coupled(&pp, &cp, omega, 15.0, h, scheme).unwrap();
                let iae: f64 = rec
                    .iter()
                    .map(|p| (p.plant.omega_1 - omega).abs() * h)
                    .sum();
                let hl = Health::of(&rec, 50.0, 70.0, omega);
                healthy += usize::from(hl.stick_slip_free());
                println!(
                    "h {h_ms} ms, {l} m, J_1 {J_1}, {scheme:?}: healthy {}, SSS {:.3}, bit speed \
                     {:+.3}, command p2p {:.1} kN.m, IAE {iae:.1} rad",
                    hl.stick_slip_free(),
                    hl.SSS,
                    hl.speed_error,
                    hl.m_1R_p2p / 1e3
                );
            }
        }
        println!("h {h_ms} ms: {healthy} of 12 healthy");
    }
}
