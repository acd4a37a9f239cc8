#![allow(non_snake_case)]
//! Experiment runner: S2-like drilling runs over a grid, printing health metrics.
//! `cargo run --release --example robust -- key=value ...`
mod common;

use common::Args;
use drillstring::control::controller::{ControlMode, ControllerParams};
use drillstring::geometry::Geometry;
use drillstring::plant::PlantParams;
use harness::{ClosedLoop, Health, Operator, Point, Scheme};

/// The first number of `k`, else `d`.
fn one(a: &Args, k: &str, d: &str) -> f64 {
    a.list(k, d)[0]
}

/// A switch that is on unless given as 0.
fn on(a: &Args, k: &str) -> bool {
    a.0.get(k).map(|s| s != "0").unwrap_or(true)
}

/// One point of the grid.
struct Case {
    l: f64,
    J1: f64,
    err: f64,
    kT: f64,
    rpm: f64,
    wob: f64,
    h: f64,
    mode: f64,
}

fn main() {
    let a = Args::parse();
    for &l in &a.list("l", "3000") {
        for &J1 in &a.list("J1", "3000") {
            for &err in &a.list("err", "0") {
                for &kT in &a.list("kT", "1") {
                    for &rpm in &a.list("rpm", "60") {
                        for &wob in &a.list("wob", "15") {
                            for &h in &a.list("h", "0.005") {
                                for &mode in &a.list("mode", "1") {
                                    let c = Case {
                                        l,
                                        J1,
                                        err,
                                        kT,
                                        rpm,
                                        wob,
                                        h,
                                        mode,
                                    };
                                    run_case(&a, &c);
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Runs one case and prints its health line (and writes its CSV with `csv=PATH`).
fn run_case(a: &Args, c: &Case) {
    let startup = a.0.contains_key("startup") || a.0.contains_key("onbottom");
    let onbottom = a.0.contains_key("onbottom");
    let scheme = if a.0.get("scheme").map(|s| s.as_str()) == Some("j") {
        Scheme::Jacobi
    } else {
        Scheme::GaussSeidel
    };
    let geometry = Geometry::with_drill_pipe_length(c.l);
    let w = c.rpm * std::f64::consts::PI / 30.0;
    let pp = PlantParams {
        geometry,
        J_1: c.J1,
        k_T: c.kT,
        T_sigma: one(a, "Ts", "0.01"),
        mu_c: 0.8 * one(a, "fr", "0.625"),
        omega_init: if startup { 0.0 } else { w },
        ..PlantParams::default()
    };
    let mut cp = ControllerParams {
        geometry,
        J_1: c.J1 * (1.0 + c.err),
        mode: ControlMode::from_i32(c.mode as i32).unwrap(),
        watchdog: on(a, "wd"),
        ..ControllerParams::default()
    };
    cp.identify.enabled = on(a, "ident");
    cp.stuck_bit_hold = on(a, "hold");
    cp.backspin_prevention = on(a, "bs");
    cp.identify.accel_fraction = one(a, "af", "0.4");
    cp.T = one(a, "T", "0.005");
    cp.use_measured_torque = a.0.contains_key("meas");
    let t_end = one(a, "t", "70");
    let mut cl = ClosedLoop::new(&pp, &cp, c.h, scheme).unwrap();
    cl.omega_noise = one(a, "noise", "0");
    let rec = cl
        .run(t_end, 1, |t, _| {
            let t0 = if startup { 12.0 } else { 5.0 };
            Operator {
                omega_R_op: if startup && t < 1.0 { 0.0 } else { w },
                WoB: if onbottom {
                    c.wob
                } else {
                    c.wob * ((t - t0) / 20.0).clamp(0.0, 1.0)
                },
                bit_on_bottom: onbottom || !startup || t >= 10.0,
                ..Operator::default()
            }
        })
        .unwrap();
    if let Some(path) = a.0.get("csv") {
        write_csv(path, &rec);
    }
    let hl = Health::of(&rec, t_end - 20.0, t_end, w);
    let iae: f64 = rec.iter().map(|p| (p.plant.omega_1 - w).abs() * c.h).sum();
    let o = cl.ctrl_outputs();
    println!(
        "l={} J1={} err={:+.2} kT={} rpm={} wob={} h={} mode={}: SSS={:.3} dw={:+.3} p2p={:.0} iae={iae:.1} ok={} | J_id={:.1} ({:+.2}%) res={} J_hat={:.0} wd={} Ts_hat={:.4}",
        c.l, c.J1, c.err, c.kT, c.rpm, c.wob, c.h, c.mode,
        hl.SSS, hl.speed_error, hl.m_1R_p2p, hl.stick_slip_free(),
        o.J_1_id, (o.J_1_id / (c.J1 / c.kT) - 1.0) * 100.0,
        o.J_1_ident, o.J_1_hat, o.watchdog_state, o.T_sigma_hat
    );
}

/// The recorded points as CSV.
fn write_csv(path: &str, rec: &[Point]) {
    let mut out = String::from("t,omega_1,omega_2,m,m_1,m_1R,m_hat,omega_R\n");
    for p in rec {
        out += &format!(
            "{},{},{},{},{},{},{},{}\n",
            p.t,
            p.plant.omega_1,
            p.plant.omega_2,
            p.plant.m,
            p.plant.m_1,
            p.ctrl.m_1R,
            p.ctrl.m_hat,
            p.ctrl.omega_R
        );
    }
    std::fs::write(path, out).unwrap();
}
