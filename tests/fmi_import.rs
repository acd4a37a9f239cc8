//! The packaged FMUs loaded and stepped by an importer we did not write: the `fmi` crate.
//!
//! - the plant FMU through the importer reproduces the in-process plant bit for bit;
//! - the calculated natural frequencies converge to the distributed-parameter values;
//! - the two FMUs in closed loop (default rig, 60 rpm, WoB ramped to 15 t): the stiff PI
//!   (mode 4) stick-slips, the paper's controller (mode 1) does not.

mod common;

use common::{import, stick_slip_severity, Slave};
use drillstring::geometry::Geometry;
use drillstring::plant::{analytic_frequencies, Plant, PlantParams};
use fmi::fmi2::instance::{CoSimulation, Common};
use std::f64::consts::PI;

#[test]
fn plant_through_the_importer_equals_the_library() {
    let imp = import("DrillStringPlant");
    let mut s = Slave::new(&imp, "plant");
    s.start(10.0, &[("omega_init", 3.0)], &[]);
    let p = PlantParams {
        omega_init: 3.0,
        ..PlantParams::default()
    };
    let mut lib = Plant::new(&p).unwrap();
    let h = 0.01;
    for k in 0..500 {
        let t = k as f64 * h;
        let m_1r = 20e3 * (1.3 * t).sin();
        s.set("m_1R", m_1r);
        s.set("WoB", 8.0);
        s.step(t, h);
        lib.set_inputs(m_1r, 8.0);
        lib.advance(h);
        let o = lib.outputs();
        assert_eq!(s.get("omega_1"), o.omega_1, "omega_1 at {t}");
        assert_eq!(s.get("omega_2"), o.omega_2, "omega_2 at {t}");
        assert_eq!(s.get("m"), o.m, "m at {t}");
    }
    assert_eq!(s.get("Omega_02"), lib.natural_frequencies().Omega_02);
}

#[test]
fn calculated_frequencies_match_the_distributed_string() {
    let imp = import("DrillStringPlant");
    for l_dp in [1000.0, 3000.0, 5000.0] {
        let mut s = Slave::new(&imp, "plant");
        s.start(1.0, &[("l_dp", l_dp)], &[]);
        let a = analytic_frequencies(&Geometry::with_drill_pipe_length(l_dp), 3000.0);
        for (name, exact) in [
            ("Omega_01", a.Omega_01),
            ("Omega_02", a.Omega_02),
            ("Omega_0", a.Omega_0),
        ] {
            let lumped = s.get(name);
            assert!(
                (lumped / exact - 1.0).abs() < 0.01,
                "{name} at {l_dp} m: {lumped} vs {exact}"
            );
        }
    }
}

#[test]
fn refusals_through_the_importer() {
    let imp = import("DrillStringController");
    let mut s = Slave::new(&imp, "ctrl");
    // doStep before initialization: illegal call sequence
    assert!(s.inst.do_step(0.0, 0.005, true).is_err());
    Common::reset(&mut s.inst).expect("reset leaves the error state");
    s.start(1.0, &[], &[]);
    // an output may never be set
    let vr = s.vr["m_1R"];
    assert!(s.inst.set_real(&[vr], &[1.0]).is_err());
}

/// Closed loop through the importer; returns omega_2 over the settled window [40 s, 60 s].
fn drilling(mode: i32) -> (Vec<f64>, f64) {
    let plant_imp = import("DrillStringPlant");
    let ctrl_imp = import("DrillStringController");
    let mut plant = Slave::new(&plant_imp, "plant");
    let mut ctrl = Slave::new(&ctrl_imp, "controller");
    let w = 2.0 * PI; // 60 rpm
    let (h, t_end) = (0.005, 60.0);
    plant.start(t_end, &[("omega_init", w)], &[]);
    ctrl.start(t_end, &[], &[("mode", mode)]);
    let mut omega_2 = Vec::new();
    let mut err2 = 0.0;
    let mut n = 0;
    let steps = (t_end / h).round() as usize;
    for k in 0..steps {
        let t = k as f64 * h;
        ctrl.set("omega_R_op", w);
        ctrl.set("omega_1", plant.get("omega_1"));
        ctrl.set("m_1", plant.get("m_1"));
        plant.set("WoB", (15.0 * t / 20.0).min(15.0));
        plant.set("m_1R", ctrl.get("m_1R"));
        if t >= 40.0 {
            omega_2.push(plant.get("omega_2"));
            let e = ctrl.get("m_hat") - plant.get("m");
            err2 += e * e;
            n += 1;
        }
        plant.step(t, h);
        ctrl.step(t, h);
    }
    (omega_2, (err2 / n as f64).sqrt())
}

#[test]
fn stiff_pi_stick_slips_and_the_torque_feedback_controller_does_not() {
    let (w0, _) = drilling(4);
    let (w1, rms1) = drilling(1);
    let sss0 = stick_slip_severity(&w0);
    let sss1 = stick_slip_severity(&w1);
    eprintln!("SSS mode 4 = {sss0:.3}, mode 1 = {sss1:.4}; m_hat RMS error {rms1:.1} N.m");
    assert!(sss0 > 0.8, "mode 4 must stick-slip: SSS {sss0}");
    assert!(sss1 < 0.05, "mode 1 must not: SSS {sss1}");
    // drilling torque at 15 t: M_C = 0.5 * 15e3 * 9.81 * 0.108 = 7946 N.m
    assert!(rms1 < 0.02 * 7946.0, "estimator RMS error {rms1}");
}

/// Modes of a free response by the matrix-pencil method: (frequency rad/s, damping ratio,
/// amplitude), strongest first. `y` sampled at `dt`, `order` = number of exponentials.
fn matrix_pencil(y: &[f64], dt: f64, order: usize) -> Vec<(f64, f64, f64)> {
    use nalgebra::{DMatrix, DVector};
    let n = y.len();
    let l = n / 2;
    let hankel = DMatrix::from_fn(n - l, l + 1, |i, j| y[i + j]);
    let svd = hankel.svd(false, true);
    let v_t = svd.v_t.expect("right singular vectors");
    let v = v_t.rows(0, order).transpose(); // (l+1) x order
    let v1 = v.rows(0, l).into_owned();
    let v2 = v.rows(1, l).into_owned();
    let a = v1.pseudo_inverse(1e-12).expect("pseudo-inverse") * v2;
    let z = a.complex_eigenvalues();
    // amplitudes by least squares on the Vandermonde system (real and imaginary parts)
    let mut out = Vec::new();
    for zi in z.iter() {
        let s = zi.ln() / dt;
        if s.im > 0.05 {
            // project y on the damped cosine/sine pair of this pole
            let basis = DMatrix::from_fn(n, 2, |k, c| {
                let e = (s.re * k as f64 * dt).exp();
                if c == 0 {
                    e * (s.im * k as f64 * dt).cos()
                } else {
                    e * (s.im * k as f64 * dt).sin()
                }
            });
            let coef = basis
                .clone()
                .svd(true, true)
                .solve(&DVector::from_column_slice(y), 1e-12);
            let amp = coef.map(|c| c.norm()).unwrap_or(0.0);
            out.push((s.norm(), -s.re / s.norm(), amp));
        }
    }
    out.sort_by(|a, b| b.2.partial_cmp(&a.2).unwrap());
    out
}

/// Off-bottom speed-reference step (design §9, S1) through the importer: the dominant
/// torsional mode of the closed loop, identified from the bit-speed ring-down.
fn off_bottom_step(mode: i32) -> Vec<(f64, f64, f64)> {
    let plant_imp = import("DrillStringPlant");
    let ctrl_imp = import("DrillStringController");
    let mut plant = Slave::new(&plant_imp, "plant");
    let mut ctrl = Slave::new(&ctrl_imp, "controller");
    let w = 2.0 * PI;
    let (h, t_end) = (0.005, 60.0);
    plant.start(t_end, &[("omega_init", 0.8 * w)], &[]);
    ctrl.start(t_end, &[], &[("mode", mode)]);
    let mut y = Vec::new();
    for k in 0..(t_end / h).round() as usize {
        let t = k as f64 * h;
        ctrl.set("omega_R_op", if t >= 1.0 { w } else { 0.8 * w });
        ctrl.set("omega_1", plant.get("omega_1"));
        ctrl.set("m_1", plant.get("m_1"));
        plant.set("WoB", 0.0);
        plant.set("m_1R", ctrl.get("m_1R"));
        if t >= 2.0 && k % 20 == 0 {
            y.push(plant.get("omega_2") - w);
        }
        plant.step(t, h);
        ctrl.step(t, h);
    }
    matrix_pencil(&y, 20.0 * h, 12)
}

#[test]
fn first_mode_damping_of_an_off_bottom_speed_step() {
    let m0 = off_bottom_step(4);
    let m1 = off_bottom_step(1);
    let m2 = off_bottom_step(5);
    eprintln!(
        "modes (rad/s, zeta, amplitude): mode 4 {:?}\nmode 1 {:?}\nmode 5 {:?}",
        &m0[..2],
        &m1[..2],
        &m2[..2]
    );
    // the dominant (largest-amplitude) torsional mode of each loop
    assert!(m1[0].1 >= 0.5, "mode 1 first-mode damping {:?}", m1[0]);
    assert!(
        m0[0].1 < 0.1,
        "mode 4 rings at the fixed-top mode: {:?}",
        m0[0]
    );
    // mode 4's ringing mode is the string's fixed-top mode (Omega_02 = 0.917 rad/s)
    assert!((m0[0].0 / 0.9169 - 1.0).abs() < 0.02, "{:?}", m0[0]);
}
