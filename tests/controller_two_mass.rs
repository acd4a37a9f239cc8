//! The composite controller in closed loop with the two-mass model of its own design
//! (`harness::two_mass`): first-mode damping per mode, other sample times and the measured
//! torque, the estimator's tracking, a bumpless retune, a state round trip.
#![allow(non_snake_case)]

use drillstring::control::controller::{ControlMode, Controller, ControllerParams};
use drillstring::control::design::TwoMass;
use drillstring::state_io::{StateReader, StateWriter};
use harness::two_mass::TwoMassSim;

struct Run {
    m: Vec<f64>,
    m_hat: Vec<f64>,
    m_1R: Vec<f64>,
}

/// Off-bottom speed step 5 -> 6 rad/s at t = 1 s (design §9 S1) on the linear sim.
fn speed_step(p: &ControllerParams, t_end: f64) -> Run {
    let mut ctrl = Controller::new(p).unwrap();
    let mut sim = TwoMassSim::new(*ctrl.design(), p.T_sigma, 5.0);
    let n = (t_end / p.T) as usize;
    let mut run = Run {
        m: Vec::with_capacity(n),
        m_hat: Vec::with_capacity(n),
        m_1R: Vec::with_capacity(n),
    };
    for k in 0..n {
        let t = k as f64 * p.T;
        let m = sim.string_torque();
        let o = sim.couple(&mut ctrl, if t >= 1.0 { 6.0 } else { 5.0 });
        run.m.push(m);
        run.m_hat.push(o.m_hat);
        run.m_1R.push(o.m_1R);
    }
    run
}

/// Damping ratio from the log decrement of a signal's oscillation about zero:
/// extrema after `start`; half-period decrement between the two largest successive
/// opposite-sign extrema averaged over up to `n_max` half periods. 1.0 when there is no
/// second extremum above 0.1 % of the first (no oscillation to speak of).
fn log_decrement_zeta(y: &[f64], start: usize) -> f64 {
    let y = &y[start..];
    let peak = y.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let mut ext = Vec::new();
    for i in 1..y.len() - 1 {
        let is_ext = (y[i] - y[i - 1]) * (y[i + 1] - y[i]) <= 0.0 && y[i] != y[i - 1];
        if is_ext && y[i].abs() > 1e-3 * peak {
            ext.push(y[i]);
        }
    }
    let first = ext
        .iter()
        .position(|v| v.abs() == peak)
        .expect("peak is an extremum");
    let ext = &ext[first..];
    if ext.len() < 2 || ext[0] * ext[1] > 0.0 {
        return 1.0;
    }
    let n = (ext.len() - 1).min(6);
    let delta_half = (ext[0].abs() / ext[n].abs()).ln() / n as f64;
    delta_half / (std::f64::consts::PI.powi(2) + delta_half * delta_half).sqrt()
}

#[test]
fn first_mode_damping_per_mode_on_two_mass_sim() {
    let mut zetas = Vec::new();
    for mode in [
        ControlMode::StiffPi,
        ControlMode::PiTorqueFeedback,
        ControlMode::SoftSpeed,
    ] {
        let p = ControllerParams {
            mode,
            ..Default::default()
        };
        let run = speed_step(&p, 40.0);
        let start = (1.0 / p.T) as usize;
        let zeta = log_decrement_zeta(&run.m, start);
        let zeta_hat = log_decrement_zeta(&run.m_hat, start);
        let peak = run.m[start..].iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        eprintln!(
            "mode {}: log-decrement damping of m {zeta:.3}, of m_hat {zeta_hat:.3}, \
             peak string torque {peak:.0} N.m",
            mode as i32
        );
        zetas.push(zeta);
    }
    assert!(
        zetas[0] < 0.1,
        "stiff PI should leave the string mode undamped: {zetas:?}"
    );
    assert!(zetas[1] >= 0.5, "PI_m first-mode damping {zetas:?}");
    assert!(zetas[1] > zetas[2] && zetas[2] > zetas[0], "{zetas:?}");
}

#[test]
fn torque_feedback_damps_for_other_sample_times_and_measured_torque() {
    for (T, measured) in [(0.001, false), (0.02, false), (0.005, true), (0.02, true)] {
        let p = ControllerParams {
            T,
            use_measured_torque: measured,
            ..Default::default()
        };
        let run = speed_step(&p, 30.0);
        let zeta = log_decrement_zeta(&run.m, (1.0 / T) as usize);
        eprintln!("T = {T}, measured torque {measured}: damping {zeta:.3}");
        assert!(zeta >= 0.5, "T = {T}, measured {measured}: {zeta}");
    }
}

#[test]
fn estimator_tracks_string_torque_in_closed_loop() {
    let p = ControllerParams::default();
    let run = speed_step(&p, 20.0);
    let peak = run.m.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let err = run
        .m
        .iter()
        .zip(&run.m_hat)
        .fold(0.0_f64, |a, (m, h)| a.max((m - h).abs()));
    eprintln!("max |m - m_hat| = {err:.1} N.m of peak {peak:.0} N.m");
    assert!(err < 0.1 * peak, "estimator error {err} vs peak {peak}");
}

#[test]
fn retune_is_bumpless_and_reports_new_design() {
    let p = ControllerParams::default();
    let mut c = Controller::new(&p).unwrap();
    let mut sim = TwoMassSim::new(*c.design(), p.T_sigma, 5.0);
    let mut prev = 0.0;
    let mut max_step: f64 = 0.0;
    let mut jump = 0.0;
    for k in 0..2000 {
        if k == 1000 {
            let m = *c.design();
            c.retune(TwoMass {
                J_2: 1.3 * m.J_2,
                c: 0.8 * m.c,
                ..m
            })
            .unwrap();
            assert!((c.outputs().J_2_hat - 1.3 * m.J_2).abs() < 1e-9);
            assert!((c.outputs().K_R - c.gains().K_R).abs() == 0.0);
        }
        let o = sim.couple(&mut c, if k >= 200 { 6.0 } else { 5.0 });
        if k > 201 {
            let d = (o.m_1R - prev).abs();
            if k == 1000 {
                jump = d;
            } else if k < 1000 {
                max_step = max_step.max(d);
            }
        }
        prev = o.m_1R;
    }
    eprintln!(
        "m_1R change across retune {jump:.2} N.m, max per-sample change before {max_step:.2}"
    );
    assert!(jump <= max_step, "retune bumped m_1R by {jump}");
    // an impossible model is refused and changes nothing
    let before = *c.gains();
    assert!(c
        .retune(TwoMass {
            c: -1.0,
            ..*c.design()
        })
        .is_err());
    assert_eq!(*c.gains(), before);
}

#[test]
fn state_round_trip_continues_bit_identically() {
    let p = ControllerParams::default();
    let mut c = Controller::new(&p).unwrap();
    let mut sim = TwoMassSim::new(*c.design(), p.T_sigma, 5.0);
    let step = |c: &mut Controller, sim: &mut TwoMassSim, k: usize| {
        sim.couple(c, if k >= 100 { 6.0 } else { 5.0 })
    };
    for k in 0..700 {
        step(&mut c, &mut sim, k);
    }
    // a retuned design must travel with the state
    c.retune(TwoMass {
        J_2: 400.0,
        ..*c.design()
    })
    .unwrap();
    let mut w = StateWriter::default();
    c.write_state(&mut w);
    let mut c2 = Controller::new(&p).unwrap();
    let mut r = StateReader::new(&w.bytes);
    c2.read_state(&mut r).unwrap();
    r.finish().unwrap();
    assert_eq!(c2.outputs(), c.outputs());
    let mut sim2 = sim.clone();
    for k in 700..1500 {
        let a = step(&mut c, &mut sim, k);
        let b = step(&mut c2, &mut sim2, k);
        assert_eq!(a.m_1R.to_bits(), b.m_1R.to_bits(), "sample {k}");
        assert_eq!(a, b);
    }
    // truncated or foreign bytes are refused and leave the controller as it was
    let before = *c2.outputs();
    assert!(c2
        .read_state(&mut StateReader::new(&w.bytes[..w.bytes.len() - 3]))
        .is_err());
    assert!(c2.read_state(&mut StateReader::new(&[0u8; 16])).is_err());
    assert_eq!(*c2.outputs(), before);
}
