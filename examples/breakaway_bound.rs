#![allow(non_snake_case)]
//! Mode 1's breakaway against the lowest peak of any top (design §11.5), with the histories:
//! `cargo run --release --example breakaway_bound -- l=3000 J1=3000 wob=15 [margin=0.5]
//! [floor=0.95] [csv=1]`. Start-up at 60 rpm with the bit on bottom; `csv=1` prints, from the
//! breakaway on, time, mode 1's top and bit speeds and the exact-braking, exact-friction
//! history's (over the reference).
mod common;

use drillstring::control::controller::ControlMode;
use harness::breakaway::{compare, CompareOptions};
use harness::{known_rig, Operator, Rig, Scheme};

fn main() {
    let args = common::Args::parse();
    let g = |k: &str, d: &str| args.list(k, d)[0];
    let (l, J_1, wob) = (g("l", "3000"), g("J1", "3000"), g("wob", "15"));
    let (pp, cp) = known_rig(l, J_1, ControlMode::PiTorqueFeedback);
    let w = 2.0 * std::f64::consts::PI;
    let o = CompareOptions {
        achievable: true,
        margin: args.0.get("margin").map(|m| m.parse().unwrap()),
        u_floor: g("floor", "0"),
        ..Default::default()
    };
    let rig = Rig::new(&pp, &cp, Scheme::Jacobi).unwrap();
    let c = compare(rig, |_| Operator::drilling(w, wob, 50e3), 0.0, &o).unwrap();
    eprintln!(
        "l={l} J1={J_1} wob={wob}: mode 1 peak {:.3}, bit margin {:.3}, settled {:.1} s; \
         bound {:.3}, exact braking and friction {:.3}; model error {:.3} rad/s",
        c.peak,
        c.margin,
        c.settle,
        c.bound,
        c.achievable.unwrap_or(f64::NAN),
        c.model_error
    );
    if args.0.contains_key("csv") {
        println!("t,mode1_top,mode1_bit,bound_top,bound_bit");
        let (u, b) = &c.loop_history;
        let (ub, bb) = c.achievable_history.as_ref().unwrap();
        for k in 0..u.len().min(ub.len()) {
            println!(
                "{:.2},{:.4},{:.4},{:.4},{:.4}",
                k as f64 * c.dt,
                u[k] / w,
                b[k] / w,
                ub[k] / w,
                bb[k] / w
            );
        }
    }
}
