//! Unit tests of the composite controller: design per mode, closed loop on a two-mass
//! simulation, bumpless start and retune, state round trip, parameter validation.

use super::*;

#[test]
fn a_sample_time_changed_only_by_rounding_keeps_the_design() {
    let mut c = Controller::new(&ControllerParams::default()).unwrap();
    c.set_sample_time(0.01).unwrap();
    let (g, e) = (*c.gains(), *c.estimator().gains());
    // t_(k+1) - t_k of a communication grid far from t = 0
    let h = (1000.0 + 0.01) - 1000.0;
    assert_ne!(h, 0.01);
    c.set_sample_time(h).unwrap();
    assert_eq!(c.sample_time(), 0.01);
    assert_eq!((*c.gains(), *c.estimator().gains()), (g, e));
    // a real change re-tunes
    c.set_sample_time(0.02).unwrap();
    assert_eq!(c.sample_time(), 0.02);
    assert_ne!(*c.gains(), g);
}

/// Linear two-mass plant with the T_sigma torque lag (test stand-in for src/plant):
/// states `[omega_1, omega_2, dalpha, m_1]`, RK4, off-bottom (`m_f2 = 0`).
#[derive(Clone)]
struct TwoMassSim {
    m: TwoMass,
    T_sigma: f64,
    x: [f64; 4],
}

impl TwoMassSim {
    fn new(m: TwoMass, T_sigma: f64, omega_0: f64) -> Self {
        TwoMassSim {
            m,
            T_sigma,
            x: [omega_0, omega_0, 0.0, 0.0],
        }
    }
    fn f(&self, x: &[f64; 4], m_1R: f64) -> [f64; 4] {
        let TwoMass { J_1, J_2, c, d } = self.m;
        let m = c * x[2] + d * (x[0] - x[1]);
        [
            (x[3] - m) / J_1,
            m / J_2,
            x[0] - x[1],
            (m_1R - x[3]) / self.T_sigma,
        ]
    }
    fn advance(&mut self, m_1R: f64, T: f64, n: usize) {
        let h = T / n as f64;
        let add = |a: &[f64; 4], k: &[f64; 4], s: f64| std::array::from_fn(|i| a[i] + s * k[i]);
        for _ in 0..n {
            let x = self.x;
            let k1 = self.f(&x, m_1R);
            let k2 = self.f(&add(&x, &k1, h / 2.0), m_1R);
            let k3 = self.f(&add(&x, &k2, h / 2.0), m_1R);
            let k4 = self.f(&add(&x, &k3, h), m_1R);
            self.x = std::array::from_fn(|i| {
                x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
    }
    fn string_torque(&self) -> f64 {
        self.m.c * self.x[2] + self.m.d * (self.x[0] - self.x[1])
    }
}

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
        let u = ControllerInputs {
            omega_R_op: if t >= 1.0 { 6.0 } else { 5.0 },
            omega_1: sim.x[0],
            m_1: sim.x[3],
            ..Default::default()
        };
        let o = *ctrl.sample(&u);
        run.m.push(sim.string_torque());
        run.m_hat.push(o.m_hat);
        run.m_1R.push(o.m_1R);
        sim.advance(o.m_1R, p.T, 4);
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
fn first_sample_is_bumpless_at_nonzero_speed() {
    for measured in [false, true] {
        let p = ControllerParams {
            use_measured_torque: measured,
            ..Default::default()
        };
        let mut c = Controller::new(&p).unwrap();
        let m_1 = if measured { 1.0e4 } else { 0.0 };
        let u = ControllerInputs {
            omega_R_op: 7.0,
            omega_1: 7.0,
            m_1,
            ..Default::default()
        };
        let o = *c.sample(&u);
        assert!((o.m_1R - m_1).abs() < 1e-9, "first m_1R = {}", o.m_1R);
        assert_eq!(o.m_hat, m_1);
        // steady input: the output stays put
        let o2 = *c.sample(&u);
        assert!((o2.m_1R - m_1).abs() < 1e-6 * (1.0 + m_1), "{}", o2.m_1R);
    }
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
        let u = ControllerInputs {
            omega_R_op: if k >= 200 { 6.0 } else { 5.0 },
            omega_1: sim.x[0],
            ..Default::default()
        };
        let o = *c.sample(&u);
        if k > 201 {
            let d = (o.m_1R - prev).abs();
            if k == 1000 {
                jump = d;
            } else if k < 1000 {
                max_step = max_step.max(d);
            }
        }
        prev = o.m_1R;
        sim.advance(o.m_1R, p.T, 4);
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
        let u = ControllerInputs {
            omega_R_op: if k >= 100 { 6.0 } else { 5.0 },
            omega_1: sim.x[0],
            ..Default::default()
        };
        let o = *c.sample(&u);
        sim.advance(o.m_1R, p.T, 4);
        o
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

#[test]
fn validate_names_the_offending_parameter() {
    let d = ControllerParams::default();
    d.validate().unwrap();
    let cases: Vec<(ControllerParams, &str)> = vec![
        (
            ControllerParams {
                T: 0.0,
                ..d.clone()
            },
            "T ",
        ),
        (
            ControllerParams {
                T: 0.5,
                ..d.clone()
            },
            "T ",
        ),
        (
            ControllerParams {
                J_1: -3.0,
                ..d.clone()
            },
            "J_1",
        ),
        (
            ControllerParams {
                T_sigma: f64::NAN,
                ..d.clone()
            },
            "T_sigma",
        ),
        (
            ControllerParams {
                J_2: Some(0.0),
                ..d.clone()
            },
            "J_2",
        ),
        (
            ControllerParams {
                c: Some(-1.0),
                ..d.clone()
            },
            "c ",
        ),
        (
            ControllerParams {
                D_2: 0.0,
                ..d.clone()
            },
            "D_2",
        ),
        (
            ControllerParams {
                D_3: 1.2,
                ..d.clone()
            },
            "D_3",
        ),
        (
            ControllerParams {
                D_4: -0.5,
                ..d.clone()
            },
            "D_4",
        ),
        (
            ControllerParams {
                D_2o: 1.0,
                ..d.clone()
            },
            "D_2o",
        ),
        (
            ControllerParams {
                D_3o: f64::INFINITY,
                ..d.clone()
            },
            "D_3o",
        ),
        (
            ControllerParams {
                r_EM: 0.5,
                ..d.clone()
            },
            "r_EM",
        ),
        (
            ControllerParams {
                M_res: -1.0,
                ..d.clone()
            },
            "M_res",
        ),
        (
            ControllerParams {
                P_brake_ctrl: 0.0,
                ..d.clone()
            },
            "P_brake_ctrl",
        ),
    ];
    for (p, name) in cases {
        let e = p.validate().unwrap_err();
        assert!(e.contains(name), "expected {name:?} in {e:?}");
        assert!(Controller::new(&p).is_err());
    }
    let mut g = d.clone();
    g.geometry.hwdp.d_i = 1.0;
    assert!(g.validate().unwrap_err().contains("HWDP"));
    // valid parameters whose tuning is infeasible are refused by new() with the reason
    let slow = ControllerParams {
        T_sigma: 1.0,
        geometry: Geometry::with_drill_pipe_length(500.0),
        ..d.clone()
    };
    let e = Controller::new(&slow).unwrap_err();
    assert!(e.contains("T_sigma"), "{e}");
    assert_eq!(ControlMode::from_i32(2).unwrap(), ControlMode::SoftSpeed);
    assert!(ControlMode::from_i32(3).unwrap_err().contains("mode"));
}

#[test]
fn non_finite_inputs_hold_the_outputs() {
    let mut c = Controller::new(&ControllerParams::default()).unwrap();
    let u = ControllerInputs {
        omega_R_op: 5.0,
        omega_1: 4.0,
        ..Default::default()
    };
    let a = *c.sample(&u);
    let b = *c.sample(&ControllerInputs {
        omega_1: f64::NAN,
        ..u
    });
    assert_eq!(a, b);
    assert!(c.sample(&u).m_1R.is_finite());
}
