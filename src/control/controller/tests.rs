//! Unit tests of the composite controller: sample-time changes, bumpless start, parameter
//! validation, non-finite inputs, a state with a negative stuck-bit hold time or an
//! inconsistent watchdog level, the delayed command of a Jacobi master. Its closed loop on
//! the two-mass model is in `tests/controller_two_mass.rs`.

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
    assert_eq!(ControlMode::from_i32(2).unwrap(), ControlMode::SoftTorque);
    assert_eq!(ControlMode::from_i32(5).unwrap(), ControlMode::SoftSpeed);
    assert!(ControlMode::from_i32(6).unwrap_err().contains("mode"));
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

#[test]
fn a_state_with_a_negative_stuck_bit_hold_time_is_refused() {
    let mut c = Controller::new(&ControllerParams::default()).unwrap();
    for (wait, held) in [(-1.0, 0.0), (0.0, -1.0)] {
        let mut forged = c.clone();
        forged.stuck.forge_times(wait, held);
        let mut w = StateWriter::default();
        forged.write_state(&mut w);
        let e = c.read_state(&mut StateReader::new(&w.bytes)).unwrap_err();
        assert!(e.contains("negative stuck-bit hold time"), "{e}");
    }
    // the same state with the times as they are reads back
    let mut w = StateWriter::default();
    c.write_state(&mut w);
    c.read_state(&mut StateReader::new(&w.bytes)).unwrap();
}

#[test]
fn a_state_with_the_watchdog_level_both_suspended_and_in_use_is_refused() {
    let c = Controller::new(&ControllerParams::default()).unwrap();
    for (fallback, suspended, ok) in [
        (Fallback::Reduced, Fallback::Reduced, false),
        (Fallback::SoftSpeed, Fallback::Reduced, false),
        (Fallback::Full, Fallback::SoftSpeed, true),
        (Fallback::Reduced, Fallback::Full, true),
    ] {
        let mut forged = c.clone();
        (forged.fallback, forged.suspended) = (fallback, suspended);
        let mut w = StateWriter::default();
        forged.write_state(&mut w);
        let read = c.clone().read_state(&mut StateReader::new(&w.bytes));
        match read {
            Err(e) => assert!(!ok && e.contains("both suspended and in use"), "{e}"),
            Ok(()) => assert!(ok, "{fallback:?} with {suspended:?} suspended read back"),
        }
    }
}

/// (10.8): with `command_delayed` the estimator's torque over a sample comes from the command
/// of the sample before (here with no torque lag, so it is that command itself) and the
/// tuning's `T_Sigma` holds one sample more; switching it is bumpless, and off it feeds the
/// present command.
#[test]
fn a_delayed_command_feeds_the_estimator_one_sample_late() {
    let p = ControllerParams {
        T_sigma: 0.0,
        mode: ControlMode::StiffPi,
        identify: IdentifyConfig {
            enabled: false,
            ..IdentifyConfig::DEFAULT
        },
        ..Default::default()
    };
    let delayed = ControllerParams {
        command_delayed: true,
        ..p.clone()
    };
    assert!((delayed.T_Sigma() - p.T_Sigma() - p.T).abs() < 1e-15);
    for (params, late) in [(&p, false), (&delayed, true)] {
        let mut c = Controller::new(params).unwrap();
        let mut last = 0.0;
        for k in 0..5 {
            let u = ControllerInputs {
                omega_R_op: 1.0,
                omega_1: 0.1 * k as f64,
                ..Default::default()
            };
            let m_1R = c.sample(&u).m_1R;
            let fed = if late { last } else { m_1R };
            assert_eq!(c.m_1_avg(), fed, "sample {k}, delayed {late}");
            last = m_1R;
        }
    }
    // switching the delay model re-tunes for the next sample without a bump
    let mut c = Controller::new(&p).unwrap();
    let u = ControllerInputs {
        omega_R_op: 1.0,
        omega_1: 0.99,
        ..Default::default()
    };
    c.sample(&u);
    let next = c.pi.output(c.last_e, c.last_m_hat);
    assert!(next.abs() < 0.5 * c.last_M_max, "{next}: within the limit");
    let g = *c.gains();
    c.set_master_delays(true, c.p.T_sigma).unwrap();
    assert!(c.command_delayed());
    assert_ne!(*c.gains(), g);
    let bumpless = c.pi.output(c.last_e, c.last_m_hat);
    assert!(
        (bumpless - next).abs() < 1e-9 * next.abs().max(1.0),
        "{bumpless} {next}"
    );
}
