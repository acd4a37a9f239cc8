#![allow(non_snake_case)]
//! Experiment runner: S2-like drilling runs over a grid, printing health metrics.
//! `cargo run --release --example robust -- key=value ...`
use drillstring::control::controller::{ControlMode, ControllerParams};
use drillstring::geometry::Geometry;
use drillstring::plant::PlantParams;
use harness::{ClosedLoop, Health, Operator, Scheme};

fn main() {
    let mut kv = std::collections::HashMap::new();
    for a in std::env::args().skip(1) {
        let (k, v) = a.split_once('=').expect("key=value");
        kv.insert(k.to_string(), v.to_string());
    }
    let g = |k: &str, d: &str| -> Vec<f64> {
        kv.get(k)
            .map(|s| s.as_str())
            .unwrap_or(d)
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect()
    };
    let startup = kv.contains_key("startup") || kv.contains_key("onbottom");
    let onbottom = kv.contains_key("onbottom");
    let ident = kv.get("ident").map(|s| s != "0").unwrap_or(true);
    let wdog = kv.get("wd").map(|s| s != "0").unwrap_or(true);
    let scheme = if kv.get("scheme").map(|s| s.as_str()) == Some("j") {
        Scheme::Jacobi
    } else {
        Scheme::GaussSeidel
    };
    for &l in &g("l", "3000") {
        for &J1 in &g("J1", "3000") {
            for &err in &g("err", "0") {
                for &kT in &g("kT", "1") {
                    for &rpm in &g("rpm", "60") {
                        for &wob in &g("wob", "15") {
                            for &h in &g("h", "0.005") {
                                for &mode in &g("mode", "1") {
                                    let geometry = Geometry::with_drill_pipe_length(l);
                                    let w = rpm * std::f64::consts::PI / 30.0;
                                    let pp = PlantParams {
                                        geometry,
                                        J_1: J1,
                                        k_T: kT,
                                        T_sigma: g("Ts", "0.01")[0],
                                        mu_c: 0.8 * g("fr", "0.625")[0],
                                        omega_init: if startup { 0.0 } else { w },
                                        ..PlantParams::default()
                                    };
                                    let cp = ControllerParams {
                                        geometry,
                                        J_1: J1 * (1.0 + err),
                                        mode: match mode as i32 {
                                            0 => ControlMode::StiffPi,
                                            2 => ControlMode::SoftSpeed,
                                            _ => ControlMode::PiTorqueFeedback,
                                        },
                                        watchdog: wdog,
                                        ..ControllerParams::default()
                                    };
                                    let mut cp = cp;
                                    cp.identify.enabled = ident;
                                    cp.stuck_bit_hold =
                                        kv.get("hold").map(|s| s != "0").unwrap_or(true);
                                    cp.backspin_prevention =
                                        kv.get("bs").map(|s| s != "0").unwrap_or(true);
                                    cp.identify.accel_fraction = g("af", "0.4")[0];
                                    cp.T = g("T", "0.005")[0];
                                    cp.use_measured_torque = kv.contains_key("meas");
                                    let t_end = g("t", "70")[0];
                                    let mut cl = ClosedLoop::new(&pp, &cp, h, scheme).unwrap();
                                    cl.omega_noise = g("noise", "0")[0];
                                    let rec = cl
                                        .run(t_end, 1, |t, _| {
                                            let t0 = if startup { 12.0 } else { 5.0 };
                                            Operator {
                                                omega_R_op: if startup && t < 1.0 {
                                                    0.0
                                                } else {
                                                    w
                                                },
                                                WoB: if onbottom {
                                                    wob
                                                } else {
                                                    wob * ((t - t0) / 20.0).clamp(0.0, 1.0)
                                                },
                                                bit_on_bottom: onbottom || !startup || t >= 10.0,
                                                ..Operator::default()
                                            }
                                        })
                                        .unwrap();
                                    if let Some(path) = kv.get("csv") {
                                        let mut out = String::from(
                                            "t,omega_1,omega_2,m,m_1,m_1R,m_hat,omega_R\n",
                                        );
                                        for p in &rec {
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
                                    let hl = Health::of(&rec, t_end - 20.0, t_end, w);
                                    let iae: f64 =
                                        rec.iter().map(|p| (p.plant.omega_1 - w).abs() * h).sum();
                                    println!(
                                        "l={l} J1={J1} err={err:+.2} kT={kT} rpm={rpm} wob={wob} h={h} mode={mode}: SSS={:.3} dw={:+.3} p2p={:.0} iae={iae:.1} ok={} | J_id={:.1} ({:+.2}%) res={} J_hat={:.0} wd={} Ts_hat={:.4}",
                                        hl.SSS, hl.speed_error, hl.m_1R_p2p, hl.stick_slip_free(),
                                        cl.ctrl_outputs().J_1_id, (cl.ctrl_outputs().J_1_id / (J1 / kT) - 1.0) * 100.0,
                                        cl.ctrl_outputs().J_1_ident, cl.ctrl_outputs().J_1_hat, cl.ctrl_outputs().watchdog_state, cl.ctrl_outputs().T_sigma_hat
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}
