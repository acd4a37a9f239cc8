//! The published peers of PI_m (design §4.7): the top's impedance of the sampled laws against
//! the pipe's, and the benchmark's start-up on Well A.
#![allow(non_snake_case)]

use drillstring::control::controller::{
    ControlMode, Controller, ControllerInputs, ControllerParams,
};
use drillstring::control::peers::Z_TORQUE_T_HP;
use harness::{named_rig, well_a, Operator, Rig, Scheme};
use nalgebra::Complex;
use std::f64::consts::PI;

const RPM: f64 = PI / 30.0;

/// The top drive alone (inertia `J_1`, the drive's lag `T_sigma`, exact for a held command)
/// under the controller sampled at `T`, turning at 60 rpm against the pipe torque
/// `a sin(Omega t)`: the top's impedance `Z_top = -M / W` (4.21) at `Omega` from the Fourier
/// coefficients of the pipe torque `M` and the motor speed `W` over the whole periods from
/// 40 s on. With `measured`, the controller reads the pipe torque (a torque sub).
fn top_impedance(cp: &ControllerParams, Omega: f64, measured: bool) -> Complex<f64> {
    let (J_1, T_sigma, T) = (cp.J_1, cp.T_sigma, cp.T);
    let mut cp = cp.clone();
    cp.identify.enabled = false;
    let mut c = Controller::new(&cp).unwrap();
    let n_sub = 20;
    let h = T / n_sub as f64;
    let a_lag = (-h / T_sigma).exp();
    let (w_R, a) = (60.0 * RPM, 500.0);
    let (mut w, mut m_1) = (w_R, 0.0);
    let period = 2.0 * PI / Omega;
    let t_0 = 40.0;
    let t_end = t_0 + (40.0 / period).ceil().max(3.0) * period;
    let (mut M, mut W) = (Complex::new(0.0, 0.0), Complex::new(0.0, 0.0));
    let mut t = 0.0;
    while t < t_end {
        let m_pipe = a * (Omega * t).sin();
        let o = c.sample(&ControllerInputs {
            omega_R_op: w_R,
            omega_1: w,
            m_1,
            m_pipe: measured.then_some(m_pipe),
            ..ControllerInputs::DEFAULT
        });
        let m_1R = o.m_1R;
        if t >= t_0 && t + T <= t_end + 1e-9 {
            let e = Complex::from_polar(1.0, -Omega * t);
            M += e * m_pipe;
            W += e * (w - w_R);
        }
        for _ in 0..n_sub {
            let m = a * (Omega * t).sin();
            w += h * (m_1 - m) / J_1;
            m_1 = m_1R + (m_1 - m_1R) * a_lag;
            t += h;
        }
    }
    -M / W
}

/// The continuous-time top of a speed PI with the reference lowered by `H(s) m / Z`
/// (4.21): `Z_top = (J_1 s + C) / (1 + C H / Z)`, `C = K_R (1 + 1 / (T_I s))`.
fn top_law(cp: &ControllerParams, Omega: f64) -> Complex<f64> {
    let c = Controller::new(cp).unwrap();
    let g = c.gains();
    let s = Complex::new(0.0, Omega);
    let C = g.K_R * (1.0 + 1.0 / (g.T_I * s));
    let Z = cp.geometry.drill_pipe_impedance();
    let H = if cp.mode == ControlMode::ZTorque {
        // the band-pass's high-pass; its low-pass (10 ms) is a phase of 0.02 rad here
        Z_TORQUE_T_HP * s / (1.0 + Z_TORQUE_T_HP * s)
    } else {
        Complex::new(0.0, 0.0)
    };
    (cp.J_1 * s + C) / (1.0 + C * H / Z)
}

/// The reflection coefficient of a top of impedance `Z_top` for the pipe's `Z` (4.22).
fn reflection(Z_top: Complex<f64>, Z: f64) -> Complex<f64> {
    (Z - Z_top) / (Z + Z_top)
}

/// At the first mode, ZTorque's sampled top (mode 3, with the pipe torque of (4.18) from the
/// drive's torque and the speed, and with it measured) reflects less than a fifth of the
/// wave, the published stiff PI nearly all of it, SoftTorque about 0.6, on the default rig and
/// Well A; each sampled law agrees with its continuous-time form (4.21) within 0.05.
#[test]
fn z_torque_top_matches_the_pipe_impedance_at_the_first_mode() {
    for rig in ["default", "well_a"] {
        for (mode, lo, hi) in [
            (ControlMode::ZTorque, 0.0, 0.2),
            (ControlMode::StiffPublished, 0.85, 1.0),
            (ControlMode::SoftTorque, 0.5, 0.7),
        ] {
            let (_, cp) = named_rig(rig, mode).unwrap();
            let Z = cp.geometry.drill_pipe_impedance();
            let Omega = cp.design_model().Omega_02();
            let law = reflection(top_law(&cp, Omega), Z);
            let measured = [false, true];
            for m in measured
                .iter()
                .take(if mode == ControlMode::ZTorque { 2 } else { 1 })
            {
                let R = reflection(top_impedance(&cp, Omega, *m), Z);
                println!(
                    "{rig} {mode:?} measured={m} f_c={:.3} Hz: |R| = {:.3} (law {:.3})",
                    Omega / (2.0 * PI),
                    R.norm(),
                    law.norm()
                );
                assert!(
                    (lo..hi).contains(&R.norm()),
                    "{rig} {mode:?}: |R| = {}",
                    R.norm()
                );
                assert!((R - law).norm() < 0.05, "{rig} {mode:?}: {R} against {law}");
            }
        }
    }
}

/// Stick-slip of a start-up: the bit's speed range over twice its mean over `t_a..t_b` (9.1),
/// and the mean.
fn sss(rec: &[(f64, f64)], t_a: f64, t_b: f64) -> (f64, f64) {
    let w: Vec<f64> = rec
        .iter()
        .filter(|p| p.0 >= t_a && p.0 < t_b)
        .map(|p| p.1)
        .collect();
    let (lo, hi) = w
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
    let mean = w.iter().sum::<f64>() / w.len() as f64;
    ((hi - lo) / (2.0 * mean), mean)
}

/// The benchmark's start-up (Aarsnes and Shor 2018 §4.1, Fig. 5) on Well A at 60 rpm: the
/// string from rest against the wall friction of the well, here lumped at the bit (this
/// plant's friction, design §1.4): a break-off torque of 10 kN.m and a dynamic-to-static ratio
/// of 0.65 (their `f_rat`). The published stiff PI (mode 0) runs into the stick-slip limit
/// cycle; ZTorque (mode 3) starts the string without one. Bit speed from the plant.
#[test]
fn well_a_start_up_stiff_limit_cycle_z_torque_damped() {
    let mut pp = well_a();
    // friction_levels: M_S = mu_s W g r_bit with W in tonnes
    let (M_S, f_rat) = (10e3, 0.65);
    let W = M_S / (pp.mu_s * 1000.0 * 9.81 * pp.r_bit);
    pp.mu_c = f_rat * pp.mu_s;
    let run = |mode: ControlMode| {
        let (_, mut cp) = named_rig("well_a", mode).unwrap();
        cp.identify.enabled = false;
        let mut rig = Rig::new(&pp, &cp, Scheme::GaussSeidel).unwrap();
        let mut rec = Vec::new();
        let n = (300.0 / cp.T) as usize;
        for k in 0..n {
            let t = k as f64 * cp.T;
            let op = Operator {
                omega_R_op: 60.0 * RPM * (t / 5.0).min(1.0),
                WoB: W,
                bit_on_bottom: false,
                M_max_op: 50e3,
                autotune: false,
            };
            rig.step(&op);
            rec.push((t, rig.plant.outputs().omega_2));
        }
        rec
    };
    let (stiff, _) = sss(&run(ControlMode::StiffPublished), 200.0, 300.0);
    let (z, w_z) = sss(&run(ControlMode::ZTorque), 200.0, 300.0);
    // for the record (design §4.8): SoftTorque and PI_m in the same start-up
    let (soft, _) = sss(&run(ControlMode::SoftTorque), 200.0, 300.0);
    let (pim, _) = sss(&run(ControlMode::PiTorqueFeedback), 200.0, 300.0);
    println!(
        "Well A start-up at 60 rpm, SSS over 200..300 s: stiff {stiff:.3}, ZTorque {z:.4} \
         (mean bit speed {:.1} rpm), SoftTorque {soft:.3}, PI_m {pim:.3}",
        w_z / RPM
    );
    assert!(stiff > 0.5, "stiff PI: SSS {stiff}");
    // ZTorque turns the bit at the reference, without stick-slip
    assert!(
        z < 0.1 && (w_z / RPM - 60.0).abs() < 1.0,
        "ZTorque: SSS {z}, {w_z} rad/s"
    );
}

/// Through the controller (its `K_R`, `T_I`, `K_m` outputs) the modes' gains follow (4.16)
/// and (4.17) on Well A: mode 0 and mode 3 the stiff PI, mode 2 SoftTorque with the design
/// model's `Omega_02`; `Z = I_p sqrt(G rho)` of Well A's pipe, 498 N.m.s/rad.
#[test]
fn controller_gains_follow_the_published_formulas() {
    for mode in [
        ControlMode::StiffPublished,
        ControlMode::SoftTorque,
        ControlMode::ZTorque,
    ] {
        let (_, mut cp) = named_rig("well_a", mode).unwrap();
        // (a start from rest is otherwise held by the identification's stiff loop, mode 4)
        cp.identify.enabled = false;
        let Z = cp.geometry.drill_pipe_impedance();
        // pi/32 (0.146529^4 - 0.123024^4) m^4 sqrt(61e9 Pa 7850 kg/m3)
        assert!((Z - 498.2).abs() < 0.5, "{Z}");
        let o = *Controller::new(&cp)
            .unwrap()
            .sample(&ControllerInputs::DEFAULT);
        let (K_p, K_i) = match mode {
            ControlMode::SoftTorque => (4.0 * Z, cp.design_model().Omega_02().powi(2) * cp.J_1),
            _ => (100.0 * Z, 5.0 * cp.J_1),
        };
        assert!((o.K_R - K_p).abs() < 1e-9 * K_p, "{mode:?}: K_R {}", o.K_R);
        assert!(
            (o.K_R / o.T_I - K_i).abs() < 1e-9 * K_i,
            "{mode:?}: T_I {}",
            o.T_I
        );
        assert_eq!(o.K_m, 0.0);
    }
}
