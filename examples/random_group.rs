//! The sweep's `random` group in-process: `cargo run --release --example random_group -- N seed startup(0/1) ident(0/1)`
#![allow(non_snake_case)]
use drillstring::control::controller::{ControlMode, ControllerParams};
use drillstring::geometry::Geometry;
use drillstring::plant::PlantParams;
use drillstring::sim::{ClosedLoop, Health, Operator, Scheme};

struct Lcg(u64);
impl Lcg {
    fn u(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uni(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.u()
    }
}

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = a.first().map_or(100, |s| s.parse().unwrap());
    let seed: u64 = a.get(1).map_or(1, |s| s.parse().unwrap());
    let startup = a.get(2).is_none_or(|s| s == "1");
    let ident = a.get(3).is_none_or(|s| s == "1");
    let kT_group = a.get(4).is_some_and(|s| s == "1");
    let mut rng = Lcg(seed);
    let mut ok = [0usize; 3];
    for i in 0..n {
        let l = rng.uni(500.0, 6000.0);
        let wob = rng.uni(2.0, 30.0);
        let rpm = rng.uni(40.0, 120.0);
        let fr = rng.uni(0.4, 0.9);
        let err = rng.uni(-0.3, 0.3);
        let T_sigma = (rng.uni(0.005f64.ln(), 0.04f64.ln())).exp();
        let T = if rng.u() < 0.5 { 0.005 } else { 0.01 };
        let kT = if kT_group { rng.uni(0.9, 1.3) } else { 1.0 };
        let geometry = Geometry::with_drill_pipe_length(l);
        let w = rpm * std::f64::consts::PI / 30.0;
        let mut line = format!("{i:4} l={l:5.0} wob={wob:4.1} rpm={rpm:5.1} fr={fr:.2} err={err:+.2} Ts={T_sigma:.3} T={T} kT={kT:.2}:");
        for (mi, mode) in [
            ControlMode::StiffPi,
            ControlMode::PiTorqueFeedback,
            ControlMode::SoftSpeed,
        ]
        .into_iter()
        .enumerate()
        {
            let pp = PlantParams {
                geometry,
                J_1: 3000.0,
                k_T: kT,
                T_sigma,
                mu_s: 0.8,
                mu_c: 0.8 * fr,
                omega_init: if startup { 0.0 } else { w },
                ..PlantParams::default()
            };
            let mut cp = ControllerParams {
                geometry,
                J_1: 3000.0 * (1.0 + err),
                T,
                mode,
                ..ControllerParams::default()
            };
            cp.identify.enabled = ident;
            let t_end = if startup { 80.0 } else { 70.0 };
            let mut cl = ClosedLoop::new(&pp, &cp, T, Scheme::GaussSeidel).unwrap();
            let rec = cl
                .run(t_end, 2, |t, _| {
                    let t0 = if startup { 12.0 } else { 5.0 };
                    Operator {
                        omega_R_op: if startup && t < 1.0 { 0.0 } else { w },
                        WoB: wob * ((t - t0) / 20.0).clamp(0.0, 1.0),
                        bit_on_bottom: !startup || t >= 10.0,
                        ..Operator::default()
                    }
                })
                .unwrap();
            let h = Health::of(&rec, t_end - 20.0, t_end, w);
            if h.stick_slip_free() {
                ok[mi] += 1;
            }
            let o = cl.ctrl_outputs();
            line += &format!(
                " m{mi}[{:.2} {:+.2} {:.0}{} id{} wd{}]",
                h.SSS,
                h.speed_error,
                h.m_1R_p2p / 1e3,
                if h.stick_slip_free() { "+" } else { "-" },
                o.J_1_ident,
                o.watchdog_state
            );
        }
        println!("{line}");
    }
    println!(
        "healthy: mode0 {:.0}% mode1 {:.0}% mode2 {:.0}%",
        100.0 * ok[0] as f64 / n as f64,
        100.0 * ok[1] as f64 / n as f64,
        100.0 * ok[2] as f64 / n as f64
    );
}
