#![allow(non_snake_case)]
//! The torque estimate under the two coupling schemes (design §10.6): on a rig turning off
//! bottom, the operator steps the reference from 60 to 66 rpm, and the program prints the
//! largest command change per sample and the largest error of `m_hat` against the plant's
//! string torque in the second after the step, for the stiff PI and PI_m, with the command
//! reaching the plant in the same step (Gauss-Seidel) or one step later (Jacobi, without and
//! with the delay modelled by `command_delayed`):
//! `cargo run --release --example jacobi_estimate -- l=3000 J1=3000`.
mod common;

use drillstring::control::controller::{ControlMode, ControllerParams};
use harness::{known_rig, Rig, Scheme};
use std::f64::consts::PI;

fn main() {
    let args = common::Args::parse();
    let g = |k: &str, d: &str| args.list(k, d)[0];
    let (l, J_1) = (g("l", "3000"), g("J1", "3000"));
    let (t_step, w) = (30.0, 2.0 * PI);
    for mode in [ControlMode::StiffPi, ControlMode::PiTorqueFeedback] {
        for (scheme, delayed) in [
            (Scheme::GaussSeidel, false),
            (Scheme::Jacobi, false),
            (Scheme::Jacobi, true),
        ] {
            let (pp, cp) = known_rig(l, J_1, mode);
            let cp = ControllerParams {
                command_delayed: delayed,
                ..cp
            };
            let e = Rig::new(&pp, &cp, scheme)
                .unwrap()
                .speed_step_estimate(w, t_step);
            println!(
                "l={l} J1={J_1} {mode:?}, {scheme:?}, command_delayed {delayed}: command change per sample up to {:.1} kN.m, |m_hat - m| up to {:.2} kN.m",
                e.command_step / 1e3,
                e.m_hat_error / 1e3
            );
        }
    }
}
