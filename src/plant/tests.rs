//! Physical tests of the plant (design §1, 9). Each asserts a physical fact.

use super::chain::{Boundary, Chain};
use super::*;
use crate::state_io::{StateReader, StateWriter};
use std::f64::consts::PI;

fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

fn max_rel_err(a: &NaturalFrequencies, b: &NaturalFrequencies) -> [f64; 3] {
    [
        rel(a.Omega_01, b.Omega_01),
        rel(a.Omega_02, b.Omega_02),
        rel(a.Omega_0, b.Omega_0),
    ]
}

/// Sets a static twist carrying torque `m0` in every element, bit angle 0, all at rest.
fn wind_up(plant: &mut Plant, m0: f64) {
    let n = plant.n_nodes();
    plant.theta[n - 1] = 0.0;
    for e in (0..n - 1).rev() {
        plant.theta[e] = plant.theta[e + 1] + m0 / plant.k[e];
    }
    plant.omega.iter_mut().for_each(|w| *w = 0.0);
}

// ---- 1. lumped vs. distributed frequencies -------------------------------------------

#[test]
fn lumped_frequencies_match_analytic_within_1_percent() {
    for l in [1000.0, 3000.0, 5000.0] {
        let p = PlantParams {
            geometry: crate::geometry::Geometry::with_drill_pipe_length(l),
            ..Default::default()
        };
        let lumped = Plant::new(&p).unwrap().natural_frequencies();
        let exact = analytic_frequencies(&p.geometry, p.J_1);
        let err = max_rel_err(&lumped, &exact);
        println!("l_dp = {l} m: lumped {lumped:?}, analytic {exact:?}, rel. errors {err:?}");
        assert!(err.iter().all(|e| *e < 0.01), "l = {l}: {err:?}");
    }
}

#[test]
fn lumped_frequencies_converge_with_element_count() {
    let p = PlantParams::default();
    let exact = analytic_frequencies(&p.geometry, p.J_1);
    let errs: Vec<[f64; 3]> = [(10, 1), (40, 4), (160, 16)]
        .iter()
        .map(|&(n_dp, n)| {
            let nf = Chain::new(&p.geometry, p.J_1, [n_dp, n, n]).natural_frequencies();
            max_rel_err(&nf, &exact)
        })
        .collect();
    println!("rel. errors for 10/40/160 drill-pipe elements: {errs:?}");
    for i in 0..3 {
        // second-order convergence: 4x more elements, ~16x smaller error (assert > 4x)
        assert!(errs[1][i] * 4.0 < errs[0][i], "{errs:?}");
        assert!(errs[2][i] * 4.0 < errs[1][i], "{errs:?}");
    }
}

// ---- 3. energy conservation ---------------------------------------------------------

#[test]
fn undamped_free_oscillation_conserves_energy() {
    let p = PlantParams {
        zeta_s: 0.0,
        ..Default::default()
    };
    let mut plant = Plant::new(&p).unwrap();
    wind_up(&mut plant, 10e3);
    plant.set_inputs(0.0, 0.0);
    let E0 = plant.energy();
    let period = 2.0 * PI / plant.natural_frequencies().Omega_0;
    let h = 1e-3;
    let steps = (10.0 * period / h) as usize;
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        plant.advance(h);
        worst = worst.max(rel(plant.energy(), E0));
    }
    println!("energy drift over 10 periods ({steps} steps): {worst:e}");
    assert!(worst < 1e-3, "energy error {worst}");
    // and the twist really oscillated (not a trivial rest state)
    assert!(E0 > 0.0);
}

// ---- 4. structural damping ----------------------------------------------------------

/// Damping ratio of the free ring-down of the first fixed-top mode (logarithmic decrement
/// of the bit angle over ~8 periods), with the top practically fixed (`J_1 = 1e9`).
fn fixed_top_zeta(p: &PlantParams) -> f64 {
    let p = PlantParams { J_1: 1e9, ..*p };
    let mut plant = Plant::new(&p).unwrap();
    // start in the first fixed-top mode shape
    let chain = Chain::from_params(&p);
    let (A, keep) = chain.normalized_stiffness(Boundary::FixedTop);
    let eig = A.symmetric_eigen();
    let i0 = (0..eig.eigenvalues.len())
        .min_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]))
        .unwrap();
    let u = eig.eigenvectors.column(i0);
    let scale = 1.0 / (u[keep.len() - 1] / chain.J[*keep.last().unwrap()].sqrt());
    for (j, &node) in keep.iter().enumerate() {
        plant.theta[node] = scale * u[j] / chain.J[node].sqrt();
    }
    let h = 1e-3;
    let (mut prev2, mut prev1) = (f64::NAN, plant.outputs().theta_2);
    let mut peaks = Vec::new();
    let T = 2.0 * PI / plant.natural_frequencies().Omega_02;
    for _ in 0..(8.5 * T / h) as usize {
        plant.advance(h);
        let x = plant.outputs().theta_2;
        if prev1 > prev2 && prev1 >= x {
            peaks.push(prev1);
        }
        prev2 = prev1;
        prev1 = x;
    }
    assert!(peaks.len() >= 7, "peaks {peaks:?}");
    let n = (peaks.len() - 1) as f64;
    let delta = (peaks[0] / peaks[peaks.len() - 1]).ln() / n;
    delta / (4.0 * PI * PI + delta * delta).sqrt()
}

#[test]
fn fixed_top_ring_down_has_damping_ratio_zeta_s() {
    for p in [
        PlantParams::default(),
        refined(1000.0, 1),
        refined(5000.0, 1),
        PlantParams {
            zeta_s: 0.05,
            ..Default::default()
        },
    ] {
        let zeta = fixed_top_zeta(&p);
        println!(
            "l_dp = {} m: measured zeta = {zeta} (zeta_s = {})",
            p.geometry.drill_pipe.length, p.zeta_s
        );
        assert!(rel(zeta, p.zeta_s) < 0.1, "zeta = {zeta}");
    }
}

// ---- 5. stick and breakaway ---------------------------------------------------------

#[test]
fn stuck_bit_holds_until_string_torque_exceeds_static_friction() {
    // under every damping model (design (1.14a): the modal decay leaves a stuck bit at rest)
    for d in [
        Damping::StiffnessProportional(0.01),
        Damping::Modal(0.01),
        Damping::MassProportional(0.01),
        Damping::Rayleigh {
            zeta_s: 0.005,
            zeta_mass: 0.005,
        },
    ] {
        stuck_bit_holds(&PlantParams::default().with_damping(d));
    }
}

fn stuck_bit_holds(p: &PlantParams) {
    let p = *p;
    let mut plant = Plant::new(&p).unwrap();
    let WoB = 10.0;
    let (M_S, _) = friction::friction_levels(WoB, p.mu_s, p.mu_c, p.r_bit);
    let h = 1e-3;
    let last = plant.n_nodes() - 2;
    let mut breakaway = None;
    let mut max_held = 0.0f64;
    let mut t = 0.0;
    while t < 90.0 {
        // slow torque ramp, 200 N.m/s
        plant.set_inputs(200.0 * t, WoB);
        plant.advance(h);
        t += h;
        let y = plant.outputs();
        let tau_bit = plant.element_torque(last);
        if breakaway.is_none() {
            if y.bit_stuck {
                assert_eq!(y.omega_2, 0.0, "stuck bit must not move (t = {t})");
                assert!(y.m_f2.abs() <= M_S);
                max_held = max_held.max(tau_bit);
            } else {
                assert!(
                    tau_bit > 0.99 * M_S,
                    "{:?}: broke away at {tau_bit} N.m < M_S = {M_S} (t = {t})",
                    p.damping()
                );
                breakaway = Some(t);
            }
        }
    }
    let t_b = breakaway.expect("bit never broke away");
    println!(
        "{:?}: held up to {max_held} N.m (M_S = {M_S}), breakaway at t = {t_b} s",
        p.damping()
    );
    assert!(max_held > 0.99 * M_S);
    // after breakaway the bit really turns
    assert!(plant.outputs().omega_2 > 0.5, "{:?}", plant.outputs());
}

// ---- 6. limited braking power -------------------------------------------------------

/// Stuck bit, string wound to 30 kN.m, drive releases (m_1R = 0) for 2 s, then a stiff
/// speed loop tries to stop the motor. Returns (min omega_1, min P_1, omega_1 at brake-on).
fn release_wound_string(P_brake: f64) -> (f64, f64, f64) {
    let p = PlantParams {
        P_brake,
        ..Default::default()
    };
    let mut plant = Plant::new(&p).unwrap();
    let m0 = 30e3;
    wind_up(&mut plant, m0);
    plant.m_1 = m0;
    let WoB = 40.0; // M_S = 33.9 kN.m > m0: bit stays stuck
    let h = 1e-3;
    let (mut min_w, mut min_P, mut w_on) = (0.0f64, 0.0f64, 0.0);
    for i in 0..25_000 {
        let t = i as f64 * h;
        let y = plant.outputs();
        let m_1R = if t < 1.0 {
            m0 // holding
        } else if t < 3.0 {
            0.0 // released
        } else {
            if w_on == 0.0 {
                w_on = y.omega_1;
            }
            (-1e5 * y.omega_1).clamp(-p.M_max_drive, p.M_max_drive) // stop it
        };
        plant.set_inputs(m_1R, WoB);
        plant.advance(h);
        let y = plant.outputs();
        min_w = min_w.min(y.omega_1);
        min_P = min_P.min(y.P_1);
        assert!(y.bit_stuck, "bit must stay stuck (t = {t})");
    }
    (min_w, min_P, w_on)
}

#[test]
fn limited_braking_power_lets_the_motor_run_away() {
    let P_brake = 150e3;
    let (w_lim, P_lim, w_on) = release_wound_string(P_brake);
    let (w_free, _, _) = release_wound_string(1e12);
    println!(
        "peak reverse speed: {w_lim} rad/s with P_brake = 150 kW, {w_free} rad/s with \
         unlimited braking; speed at brake-on {w_on}; min P_1 = {P_lim} W"
    );
    // the string unwinds backwards once released
    assert!(w_on < -3.0, "{w_on}");
    // the converter never absorbs more than P_brake
    assert!(P_lim >= -P_brake * (1.0 + 1e-12), "P_1 = {P_lim}");
    assert!(
        P_lim < -0.9 * P_brake,
        "braking power was not used: {P_lim}"
    );
    // with unlimited power the 50 kN.m drive stops the motor soon after brake-on ...
    // ... with 150 kW it cannot hold the string torque and runs away
    assert!(w_free > 1.01 * w_on, "{w_free} vs {w_on}");
    assert!(w_lim < 1.3 * w_free, "{w_lim} vs {w_free}");
}

// ---- 7. stick-slip under a stiff speed loop -----------------------------------------

/// 90 s at 60 rpm under a stiff PI speed loop, WoB ramped to 15 t over 20 s; returns SSS
/// and the mean bit speed over the last 30 s.
fn stick_slip_under_stiff_pi(p: &PlantParams) -> (f64, f64) {
    let omega_R = 2.0 * PI;
    let p = PlantParams {
        omega_init: omega_R,
        ..*p
    };
    let mut plant = Plant::new(&p).unwrap();
    // stiff PI speed loop (rigid top): K_R = 2 J_1 / 0.05 s, T_I = 0.5 s
    let (K_R, T_I) = (2.0 * p.J_1 / 0.05, 0.5);
    let h = 1e-3;
    let (t_end, t_win) = (90.0, 30.0);
    let mut x_I = 0.0; // integral part (N.m)
    let (mut w_max, mut w_min, mut w_sum, mut n) = (f64::MIN, f64::MAX, 0.0, 0usize);
    for i in 0..(t_end / h) as usize {
        let t = i as f64 * h;
        let y = plant.outputs();
        let e = omega_R - y.omega_1;
        let m_1R = K_R * e + x_I;
        if m_1R.abs() < p.M_max_drive {
            x_I += K_R * h / T_I * e; // anti-windup: integrate only unsaturated
        }
        let WoB = 15.0 * (t / 20.0).min(1.0);
        plant.set_inputs(m_1R, WoB);
        plant.advance(h);
        if t >= t_end - t_win {
            let w = plant.outputs().omega_2;
            w_max = w_max.max(w);
            w_min = w_min.min(w);
            w_sum += w;
            n += 1;
        }
    }
    let mean = w_sum / n as f64;
    let SSS = (w_max - w_min) / (2.0 * mean);
    println!("SSS = {SSS} (omega_2 in [{w_min}, {w_max}], mean {mean})");
    (SSS, mean)
}

#[test]
fn stiff_speed_loop_gives_stick_slip_at_60_rpm() {
    let (SSS, mean) = stick_slip_under_stiff_pi(&PlantParams::default());
    let omega_R = 2.0 * PI;
    assert!(SSS > 0.8, "SSS = {SSS}");
    assert!(mean > 0.5 * omega_R, "mean bit speed {mean}");
}

// ---- 8. state round trip ------------------------------------------------------------

#[test]
fn state_round_trip_continues_bit_identically() {
    let p = PlantParams {
        omega_init: 2.0 * PI,
        ..Default::default()
    };
    let mut a = Plant::new(&p).unwrap();
    let inputs = |t: f64| (9e3 + 1e3 * (t * 3.0).sin(), 15.0);
    let h = 5e-3;
    let mut t = 0.0;
    while t < 10.0 {
        let (m, w) = inputs(t);
        a.set_inputs(m, w);
        a.advance(h);
        t += h;
    }
    let mut wr = StateWriter::default();
    a.write_state(&mut wr);
    let mut b = Plant::new(&p).unwrap();
    let mut rd = StateReader::new(&wr.bytes);
    b.read_state(&mut rd).unwrap();
    rd.finish().unwrap();
    assert_eq!(a.outputs(), b.outputs());
    let mut saw_stick = false;
    for _ in 0..2000 {
        let (m, w) = inputs(t);
        a.set_inputs(m, w);
        b.set_inputs(m, w);
        a.advance(h);
        b.advance(h);
        t += h;
        let (ya, yb) = (a.outputs(), b.outputs());
        saw_stick |= ya.bit_stuck;
        for (x, y) in [
            (ya.omega_1, yb.omega_1),
            (ya.omega_2, yb.omega_2),
            (ya.m, yb.m),
            (ya.m_1, yb.m_1),
            (ya.m_f2, yb.m_f2),
            (ya.theta_2, yb.theta_2),
        ] {
            assert_eq!(x.to_bits(), y.to_bits());
        }
        assert_eq!(ya.bit_stuck, yb.bit_stuck);
    }
    assert!(
        saw_stick,
        "the round trip should cover the stuck phase of stick-slip"
    );
    // truncated bytes and foreign element counts are refused, leaving the plant unchanged
    let before = b.outputs();
    assert!(b
        .read_state(&mut StateReader::new(&wr.bytes[..wr.bytes.len() - 3]))
        .is_err());
    assert_eq!(b.outputs(), before);
    let mut other = Plant::new(&PlantParams { n_dp: 20, ..p }).unwrap();
    assert!(other.read_state(&mut StateReader::new(&wr.bytes)).is_err());
}

/// Regression (cargo fuzz deserialize_state, `fuzz/regressions/deserialize_state/
/// plant-huge-restored-angle-crash`): a restored motor angle of ~1e300 rad is finite but made
/// the top element's torque `m` infinite. Implausible magnitudes are refused, the plant left
/// unchanged; a state wound up to a large but physical torque is still restored.
#[test]
fn restored_states_with_implausible_magnitudes_are_refused() {
    let p = PlantParams::default();
    let mut a = Plant::new(&p).unwrap();
    wind_up(&mut a, 4e4);
    a.theta.iter_mut().for_each(|x| *x += 1e6); // a long run
    let state = |pl: &Plant| {
        let mut w = StateWriter::default();
        pl.write_state(&mut w);
        w.bytes
    };
    let mut b = Plant::new(&p).unwrap();
    b.read_state(&mut StateReader::new(&state(&a))).unwrap();
    assert_eq!(a.outputs(), b.outputs());
    let before = b.outputs();
    for forge in [
        |pl: &mut Plant| pl.theta[0] = 1e300,
        |pl: &mut Plant| pl.omega[3] = -1e15,
        |pl: &mut Plant| pl.m_1 = 1e13,
        |pl: &mut Plant| pl.theta.iter_mut().for_each(|x| *x = 1e200),
    ] {
        let mut bad = a.clone();
        forge(&mut bad);
        let e = b
            .read_state(&mut StateReader::new(&state(&bad)))
            .unwrap_err();
        assert!(e.contains("implausible"), "{e}");
        assert_eq!(b.outputs(), before);
    }
}

// ---- 9. parameter validation --------------------------------------------------------

#[test]
fn bad_parameters_are_refused_by_name() {
    let d = PlantParams::default();
    assert!(d.validate().is_ok());
    let cases: Vec<(PlantParams, &str)> = vec![
        (PlantParams { J_1: -1.0, ..d }, "J_1"),
        (PlantParams { J_1: f64::NAN, ..d }, "J_1"),
        (PlantParams { T_sigma: -0.1, ..d }, "T_sigma"),
        (
            PlantParams {
                M_max_drive: 0.0,
                ..d
            },
            "M_max_drive",
        ),
        (
            PlantParams {
                P_brake: f64::NAN,
                ..d
            },
            "P_brake",
        ),
        (PlantParams { n_dp: 0, ..d }, "n_dp"),
        (PlantParams { n_hw: 0, ..d }, "n_hw"),
        (PlantParams { n_c: 0, ..d }, "n_c"),
        (PlantParams { zeta_s: -0.01, ..d }, "zeta_s"),
        (
            PlantParams {
                mu_s: f64::INFINITY,
                ..d
            },
            "mu_s",
        ),
        (PlantParams { mu_c: 0.9, ..d }, "mu_c"),
        (PlantParams { r_bit: 0.0, ..d }, "r_bit"),
        (
            PlantParams {
                omega_str: -1.0,
                ..d
            },
            "omega_str",
        ),
        (
            PlantParams {
                omega_init: f64::NAN,
                ..d
            },
            "omega_init",
        ),
        (PlantParams { h_max: 0.0, ..d }, "h_max"),
    ];
    for (p, name) in cases {
        let e = p.validate().unwrap_err();
        assert!(e.contains(name), "{name}: {e}");
        assert!(Plant::new(&p).is_err());
    }
    let mut g = d.geometry;
    g.collars.d_o = -1.0;
    let e = PlantParams { geometry: g, ..d }.validate().unwrap_err();
    assert!(e.contains("collars"), "{e}");
}

// ---- integrator details -------------------------------------------------------------

/// The default rig (or another drill-pipe length) with `m` times the default element
/// counts in every section.
fn refined(l_dp: f64, m: usize) -> PlantParams {
    let d = PlantParams::default();
    PlantParams {
        geometry: crate::geometry::Geometry::with_drill_pipe_length(l_dp),
        n_dp: d.n_dp * m,
        n_hw: d.n_hw * m,
        n_c: d.n_c * m,
        ..d
    }
}

#[test]
fn internal_step_is_stable_for_the_highest_mode() {
    let plant = Plant::new(&PlantParams::default()).unwrap();
    assert_eq!(plant.internal_step(), 1e-3);
    // leapfrog limit omega h < 2; default rig is far inside it
    assert!(plant.omega_max() * plant.internal_step() < 0.5);
    // heavy structural damping (zeta ~ 20 at the highest mode) does not shrink the step:
    // the damping is trapezoidal (an explicit damping term would need h < 0.12 ms here)
    let p = PlantParams {
        zeta_s: 0.2,
        ..Default::default()
    };
    let heavy = Plant::new(&p).unwrap();
    assert_eq!(heavy.internal_step(), 1e-3);
    let w = heavy.omega_max();
    let zeta_max = 0.5 * heavy.beta() * w;
    assert!(zeta_max > 10.0, "{zeta_max}");
    let r = chain::step_spectral_radius(w, zeta_max, heavy.internal_step());
    assert!(r < 1.0, "{r}");
    // a chain fine enough for its highest mode to pass the margin gets a smaller step, at
    // 80 % of the limit omega h = 2
    let fine = Plant::new(&refined(1000.0, 12)).unwrap();
    let h = fine.internal_step();
    println!(
        "12x elements at l_dp = 1000 m: omega_max = {}, h_int = {h}",
        fine.omega_max()
    );
    assert!(h < 1e-3);
    assert!((fine.omega_max() * h - 1.6).abs() < 1e-9);
    let zeta_top = 0.5 * fine.beta() * fine.omega_max();
    assert!(chain::step_spectral_radius(fine.omega_max(), zeta_top, h) < 1.0);
    assert!(chain::step_spectral_radius(fine.omega_max(), zeta_top, 1.3 * h) > 1.0);
}

#[test]
fn internal_step_stays_h_max_at_2x_and_4x_elements() {
    // the element count must not shrink the step of the default rig (nor of a
    // shorter or a longer string) as long as its highest mode is inside the leapfrog limit
    for l_dp in [1000.0, 3000.0, 5000.0] {
        for m in [1, 2, 4] {
            let p = refined(l_dp, m);
            let plant = Plant::new(&p).unwrap();
            println!(
                "l_dp = {l_dp} m, {m}x ({} nodes): omega_max h_max = {:.3}, h_int = {}",
                plant.n_nodes(),
                plant.omega_max() * p.h_max,
                plant.internal_step()
            );
            assert_eq!(plant.internal_step(), p.h_max, "l_dp = {l_dp}, {m}x");
            // the damped highest mode is stable at that step
            let w = plant.omega_max();
            let r = chain::step_spectral_radius(w, 0.5 * plant.beta() * w, p.h_max);
            assert!(r < 1.0, "l_dp = {l_dp}, {m}x: radius {r}");
        }
    }
}

/// Work of one simulated second: internal steps times nodes (each step is two passes over
/// the nodes and nothing else).
fn work_per_simulated_second(p: &PlantParams) -> f64 {
    let plant = Plant::new(p).unwrap();
    let steps = (1.0 / plant.internal_step() * (1.0 - 1e-12)).ceil();
    steps * plant.n_nodes() as f64
}

#[test]
fn cost_per_simulated_second_grows_linearly_with_elements() {
    for l_dp in [1000.0, 3000.0, 5000.0] {
        let w1 = work_per_simulated_second(&refined(l_dp, 1));
        for m in [2, 4] {
            let w = work_per_simulated_second(&refined(l_dp, m));
            let growth = w / w1;
            println!("l_dp = {l_dp} m: work {m}x / 1x = {growth:.3}");
            // linear: m times the elements, m times the work (nodes = elements + 1);
            // an explicit damping term gave 4x -> ~88x for the default rig
            assert!(
                growth <= m as f64 && growth > 0.97 * m as f64,
                "l_dp = {l_dp}, {m}x: {growth}"
            );
        }
    }
}

/// Regression (cargo fuzz deserialize_state, `fuzz/regressions/deserialize_state/
/// plant-slow-step-timeout`): a shear modulus in its declared range `[1e6, inf)` but of
/// ~1e160 Pa needed internal steps of ~1e-77 s, so one 10 ms step never ended. The work of a
/// simulated second is bounded; what exceeds it is refused by name, never integrated.
#[test]
fn chains_needing_endless_sub_steps_are_refused() {
    let d = PlantParams::default();
    for (what, p) in [
        ("G", {
            let mut p = d;
            p.geometry.G = 1e160;
            p
        }),
        ("rho", {
            let mut p = d;
            p.geometry.rho = 1e-150;
            p
        }),
        ("element lengths", {
            let mut p = d;
            p.geometry.drill_pipe.length = 1e-9;
            p
        }),
    ] {
        let e = Plant::new(&p).unwrap_err();
        assert!(
            e.contains("internal step") && e.contains("G, rho"),
            "{what}: {e}"
        );
    }
    // a stiff but plausible string (G x 1e6: h_int ~ 7.5 us) is still integrated
    let mut p = d;
    p.geometry.G *= 1e6;
    let plant = Plant::new(&p).unwrap();
    assert!(plant.internal_step() < 1e-5);
    let work = work_per_simulated_second(&p);
    assert!(work > 1e6 && work <= MAX_WORK_PER_SECOND, "{work}");
    // the dense modal decay (design (1.14a)) counts: the largest chain at a fine step is
    // integrated with the banded models, refused with constant modal damping
    let fine = PlantParams {
        n_dp: 320,
        n_hw: 40,
        n_c: 40,
        h_max: 2e-6,
        ..d
    };
    assert!(Plant::new(&fine).is_ok());
    let e = Plant::new(&fine.with_damping(Damping::Modal(0.01))).unwrap_err();
    assert!(e.contains("constant modal damping"), "{e}");
    assert!(Plant::new(
        &PlantParams {
            h_max: 1e-3,
            ..fine
        }
        .with_damping(Damping::Modal(0.01))
    )
    .is_ok());
}

#[test]
fn refined_chains_keep_the_damping_and_the_stick_slip() {
    // the 4x chain at h = 1 ms: the same physics as the default chain (energy-consistent
    // damping of the first fixed-top mode, stick-slip under a stiff PI)
    let p = refined(3000.0, 4);
    let zeta = fixed_top_zeta(&p);
    println!(
        "4x elements: measured zeta = {zeta} (zeta_s = {})",
        p.zeta_s
    );
    assert!(rel(zeta, p.zeta_s) < 0.1, "zeta = {zeta}");
    let (SSS, mean) = stick_slip_under_stiff_pi(&p);
    println!("4x elements: SSS = {SSS}, mean bit speed {mean}");
    assert!(SSS > 0.8, "SSS = {SSS}");
    assert!(mean > 0.5 * 2.0 * PI, "mean bit speed {mean}");
}

/// One internal step `h` of the scheme written densely (LU of `J + h/2 D`, `D = beta K`):
/// drift h/2, trapezoidal-damping kick with the torque `m_top` on the top node, drift h/2.
/// With `hold_bit` the bit row is replaced by `omega_2' = 0`. Returns the speed changes.
fn dense_reference_step(
    chain: &Chain,
    beta: f64,
    h: f64,
    m_top: f64,
    hold_bit: bool,
    theta: &mut nalgebra::DVector<f64>,
    omega: &mut nalgebra::DVector<f64>,
) -> nalgebra::DVector<f64> {
    let n = chain.n_nodes();
    let K = chain.stiffness_matrix();
    let M = nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&chain.J));
    *theta += &*omega * (0.5 * h);
    let mut r = -(&K * &*theta) - &K * &*omega * beta;
    r[0] += m_top;
    let mut A = &M + &K * (0.5 * h * beta);
    let mut rhs = r * h;
    if hold_bit {
        A.row_mut(n - 1).fill(0.0);
        A[(n - 1, n - 1)] = 1.0;
        rhs[n - 1] = -omega[n - 1];
    }
    let dv = A.lu().solve(&rhs).expect("J + h/2 D is regular");
    *omega += &dv;
    *theta += &*omega * (0.5 * h);
    dv
}

#[test]
fn tridiagonal_kick_equals_the_dense_trapezoidal_solve() {
    // the O(N) sweep (and the bit row eliminated last) against a dense solve, with heavy
    // damping so that the implicit coupling matters, free bit and held bit
    for (m, hold) in [(1, false), (4, false), (4, true)] {
        let p = PlantParams {
            T_sigma: 0.0, // ideal torque loop: m_1 = m_1R exactly
            zeta_s: 0.1,
            ..refined(3000.0, m)
        };
        let mut plant = Plant::new(&p).unwrap();
        let chain = Chain::from_params(&p);
        let n = plant.n_nodes();
        wind_up(&mut plant, 5e3);
        // a rough speed profile (excites the high, heavily damped modes), bit at rest when
        // held
        for (i, w) in plant.omega.iter_mut().enumerate() {
            *w = 2.0 + (0.7 * i as f64).sin();
        }
        if hold {
            plant.omega[n - 1] = 0.0;
        }
        let m_top = 8e3;
        // no friction, or static friction far above any torque here (M_S = 8.5 MN.m; the
        // damping torques of the rough profile reach ~0.5 MN.m at 4x)
        plant.set_inputs(m_top, if hold { 1e4 } else { 0.0 });
        let mut theta = nalgebra::DVector::from_column_slice(&plant.theta);
        let mut omega = nalgebra::DVector::from_column_slice(&plant.omega);
        let h = plant.internal_step();
        let mut worst = 0.0f64;
        for _ in 0..200 {
            let tau_bit = plant.element_torque(n - 2);
            let w_old = omega.clone();
            let dv =
                dense_reference_step(&chain, plant.beta(), h, m_top, hold, &mut theta, &mut omega);
            plant.advance(h);
            let y = plant.outputs();
            for i in 0..n {
                worst = worst.max((plant.omega[i] - omega[i]).abs() / 3.0);
                worst = worst.max((plant.theta[i] - theta[i]).abs() / theta.amax());
            }
            assert_eq!(y.bit_stuck, hold);
            if hold {
                assert_eq!(y.omega_2, 0.0);
                // m_f2 is the constraint torque of the bit row: the torque that the trapezoidal
                // element torque (elastic at mid-step angles, damping at the mean speed) leaves
                // on the bit, which does not move
                let d_b = plant.beta() * plant.k[n - 2];
                let m_tr = tau_bit
                    + plant.k[n - 2] * 0.5 * h * (w_old[n - 2] - w_old[n - 1])
                    + 0.5 * d_b * (dv[n - 2] - dv[n - 1]);
                assert!(
                    (y.m_f2 - m_tr).abs() < 1e-9 * m_tr.abs(),
                    "m_f2 = {} vs {m_tr}",
                    y.m_f2
                );
            } else {
                assert_eq!(y.m_f2, 0.0);
            }
        }
        println!("{m}x, bit held {hold}: worst relative deviation from the dense solve {worst:e}");
        assert!(worst < 1e-10, "{worst}");
    }
}

#[test]
fn undamped_scheme_is_the_explicit_leapfrog() {
    // zeta_s = 0: no implicit part left, the step is the explicit Stormer-Verlet step of the
    // chain (written here node by node), to round-off
    let p = PlantParams {
        zeta_s: 0.0,
        T_sigma: 0.0,
        ..Default::default()
    };
    let mut plant = Plant::new(&p).unwrap();
    let n = plant.n_nodes();
    wind_up(&mut plant, 5e3);
    for (i, w) in plant.omega.iter_mut().enumerate() {
        *w = 2.0 + (0.7 * i as f64).sin();
    }
    let m_top = 8e3;
    plant.set_inputs(m_top, 0.0);
    let (J, k) = (plant.J.clone(), plant.k.clone());
    let (mut theta, mut omega) = (plant.theta.clone(), plant.omega.clone());
    let h = plant.internal_step();
    for _ in 0..1000 {
        theta
            .iter_mut()
            .zip(&omega)
            .for_each(|(x, w)| *x += 0.5 * h * w);
        let tau: Vec<f64> = (0..n - 1)
            .map(|e| k[e] * (theta[e] - theta[e + 1]))
            .collect();
        for i in 0..n {
            let above = if i > 0 { tau[i - 1] } else { m_top };
            let below = if i < n - 1 { tau[i] } else { 0.0 };
            omega[i] += h * (above - below) / J[i];
        }
        theta
            .iter_mut()
            .zip(&omega)
            .for_each(|(x, w)| *x += 0.5 * h * w);
        plant.advance(h);
    }
    let dw = (0..n)
        .map(|i| (plant.omega[i] - omega[i]).abs())
        .fold(0.0, f64::max);
    let dx = (0..n)
        .map(|i| (plant.theta[i] - theta[i]).abs())
        .fold(0.0, f64::max);
    println!("undamped: max |d omega| = {dw:e} rad/s, max |d theta| = {dx:e} rad");
    assert!(dw < 1e-10 && dx < 1e-10, "{dw} {dx}");
}

#[test]
fn steady_rotation_without_load_stays_steady() {
    // no twist, no torque, no friction: rigid rotation at omega_init, exactly
    let p = PlantParams {
        omega_init: 3.0,
        ..Default::default()
    };
    let mut plant = Plant::new(&p).unwrap();
    plant.advance(1.0);
    let y = plant.outputs();
    assert_eq!(y.omega_1, 3.0);
    assert_eq!(y.omega_2, 3.0);
    assert!((y.theta_2 - 3.0).abs() < 1e-9);
}

#[test]
fn partial_communication_steps_are_integrated_exactly() {
    // one advance of 2.5 ms equals the time of three internal steps of 0.8333 ms
    let p = PlantParams {
        omega_init: 1.0,
        ..Default::default()
    };
    let mut plant = Plant::new(&p).unwrap();
    plant.advance(2.5e-3);
    assert!((plant.outputs().theta_1 - 2.5e-3).abs() < 1e-15);
}

/// Throughput of the default rig under each damping model and with wall contact (run with
/// `--release --ignored --nocapture`).
#[test]
#[ignore]
fn throughput_of_default_rig() {
    let base = PlantParams {
        omega_init: 2.0 * PI,
        ..Default::default()
    };
    let mut cases: Vec<(String, PlantParams)> = damping_cases()
        .into_iter()
        .map(|d| (format!("{d:?}"), base.with_damping(d)))
        .collect();
    cases.push((
        "wall contact and c_off".into(),
        PlantParams {
            w_side: 200.0,
            c_off: 500.0,
            ..base
        },
    ));
    for (name, p) in cases {
        let mut plant = Plant::new(&p).unwrap();
        plant.set_inputs(9e3, 15.0);
        let t0 = std::time::Instant::now();
        let sim = 200.0;
        for _ in 0..(sim / 5e-3) as usize {
            plant.advance(5e-3);
        }
        let real = t0.elapsed().as_secs_f64();
        println!(
            "{name}: {sim} s simulated in {real} s: {}x real time",
            sim / real
        );
    }
}

#[test]
fn communication_step_size_does_not_change_the_trajectory() {
    // design §1.5: variable communication steps; 1 ms and 5 ms steps give the same internal
    // 1 ms grid, so the trajectories agree to round-off
    let p = PlantParams {
        omega_init: 2.0 * PI,
        ..Default::default()
    };
    let (mut a, mut b) = (Plant::new(&p).unwrap(), Plant::new(&p).unwrap());
    a.set_inputs(9e3, 15.0);
    b.set_inputs(9e3, 15.0);
    for _ in 0..400 {
        for _ in 0..5 {
            a.advance(1e-3);
        }
        b.advance(5e-3);
    }
    let (ya, yb) = (a.outputs(), b.outputs());
    assert!((ya.theta_2 - yb.theta_2).abs() < 1e-9, "{ya:?} {yb:?}");
    assert!((ya.omega_2 - yb.omega_2).abs() < 1e-9, "{ya:?} {yb:?}");
    assert!((ya.m - yb.m).abs() < 1e-6, "{ya:?} {yb:?}");
}

#[test]
fn modal_two_mass_equivalent_is_close_to_the_geometric_design_values() {
    // design §7.2 / design §2: the modal c and J_2 of the lumped chain against the geometry-based
    // c = (sum l/(G I_p))^-1 and J_2 = J_tool + J_c + J_hw + J_dp/3
    let p = PlantParams::default();
    let nf = Plant::new(&p).unwrap().natural_frequencies();
    let (c, J_2) = modal_two_mass(&nf, p.J_1);
    let (c_g, J_2g) = (p.geometry.stiffness_c(), p.geometry.J_2_design());
    println!("modal c = {c}, J_2 = {J_2}; geometric c = {c_g}, J_2 = {J_2g}");
    assert!(rel(c, c_g) < 0.1, "{c} vs {c_g}");
    assert!(rel(J_2, J_2g) < 0.1, "{J_2} vs {J_2g}");
    // and the two-mass relation Omega_0^2 = Omega_01^2 + Omega_02^2 holds approximately
    let O0 = (nf.Omega_01.powi(2) + nf.Omega_02.powi(2)).sqrt();
    assert!(rel(O0, nf.Omega_0) < 0.02, "{O0} vs {}", nf.Omega_0);
}

// ---- torque-constant ratio ----------------------------------------------------------------

/// A drive whose torque constant is `k_T` times the nameplate's, commanded with `u`, moves the
/// string exactly as an exact drive commanded with `k_T u`; it reports `m_1` in the units of
/// its command (`1/k_T` of the shaft torque) and the shaft power; its limits act on the
/// reported torque (`M_max_drive`) and on the shaft power (`P_brake`).
#[test]
fn torque_constant_scales_the_shaft_torque_only() {
    let k_T = 1.25;
    let base = PlantParams {
        omega_init: 3.0,
        P_brake: 40e3,
        ..PlantParams::default()
    };
    let mut a = Plant::new(&PlantParams { k_T, ..base }).unwrap();
    let mut b = Plant::new(&PlantParams {
        M_max_drive: base.M_max_drive * k_T,
        ..base
    })
    .unwrap();
    // motoring, then braking hard enough that the braking-power limit acts, with WoB on
    let mut P_min = 0.0f64;
    for k in 0..4000 {
        let u = if k < 2000 { 20e3 } else { -45e3 };
        a.set_inputs(u, 10.0);
        b.set_inputs(k_T * u, 10.0);
        a.advance(0.005);
        b.advance(0.005);
        let (ya, yb) = (a.outputs(), b.outputs());
        assert!((ya.omega_1 - yb.omega_1).abs() <= 1e-9 * (1.0 + yb.omega_1.abs()));
        assert!((ya.omega_2 - yb.omega_2).abs() <= 1e-9 * (1.0 + yb.omega_2.abs()));
        assert!((k_T * ya.m_1 - yb.m_1).abs() <= 1e-6 * (1.0 + yb.m_1.abs()));
        assert!((ya.P_1 - yb.P_1).abs() <= 1e-6 * (1.0 + yb.P_1.abs()));
        assert!(ya.P_1 >= -40e3 * (1.0 + 1e-9), "braking power {} W", ya.P_1);
        P_min = P_min.min(ya.P_1);
    }
    // the braking-power limit was reached, so the comparison covered it
    assert!(
        P_min < -39.9e3,
        "braking power never reached its limit: {P_min} W"
    );
}

// ---- damping models (design §1.2) and wall contact (design §1.7) --------------------------

use nalgebra::{Complex, DMatrix};

/// `(omega_n, zeta)` of the oscillatory modes of the linear chain
/// `J theta'' + C theta' + K theta = 0` on the nodes `keep` (the others held fixed), from the
/// eigenvalues `s` of its first-order form: `omega_n = |s|`, `zeta = -Re s / |s|`, ascending.
fn chain_modes(J: &[f64], K: &DMatrix<f64>, C: &DMatrix<f64>, keep: &[usize]) -> Vec<(f64, f64)> {
    let m = keep.len();
    let mut A = DMatrix::zeros(2 * m, 2 * m);
    for (i, &a) in keep.iter().enumerate() {
        A[(i, m + i)] = 1.0;
        for (j, &c) in keep.iter().enumerate() {
            A[(m + i, j)] = -K[(a, c)] / J[a];
            A[(m + i, m + j)] = -C[(a, c)] / J[a];
        }
    }
    oscillatory(A.complex_eigenvalues().iter().copied(), |s| s)
}

/// `(omega_n, zeta)` of the eigenvalues with a positive imaginary part, mapped by `to_s`,
/// without the rigid-body pair (`|s| < 1e-3 rad/s`, split by the eigen-solve of its Jordan
/// block).
fn oscillatory(
    ev: impl Iterator<Item = Complex<f64>>,
    to_s: impl Fn(Complex<f64>) -> Complex<f64>,
) -> Vec<(f64, f64)> {
    let mut modes: Vec<(f64, f64)> = ev
        .map(to_s)
        .filter(|s| s.im > 1e-9 * s.norm() && s.norm() > 1e-3)
        .map(|s| (s.norm(), -s.re / s.norm()))
        .collect();
    modes.sort_by(|a, b| a.0.total_cmp(&b.0));
    modes
}

/// The damping models of the "done when" and stiffer variants.
fn damping_cases() -> Vec<Damping> {
    vec![
        Damping::StiffnessProportional(0.01),
        Damping::StiffnessProportional(0.03),
        Damping::Modal(0.005),
        Damping::Modal(0.01),
        Damping::Modal(0.03),
        Damping::MassProportional(0.01),
        Damping::MassProportional(0.1),
        Damping::Rayleigh {
            zeta_s: 0.005,
            zeta_mass: 0.01,
        },
    ]
}

#[test]
fn damping_models_give_the_requested_modal_damping_ratios() {
    // design (1.5)-(1.5c): the ratios of the chain's modes, from the eigenvalues of the damped
    // chain, against the requested ones: models 0, 2, 3 on the fixed-top modes (their
    // definition), model 1 on every flexible free-free mode
    for base in [PlantParams::default(), refined(1000.0, 2)] {
        let chain = Chain::from_params(&base);
        let K = chain.stiffness_matrix();
        let n = chain.n_nodes();
        let sqrt = |ev: Vec<f64>| ev.iter().map(|l| l.max(0.0).sqrt()).collect::<Vec<_>>();
        let fixed_top = sqrt(chain.eigenvalues(Boundary::FixedTop));
        let free = sqrt(chain.eigenvalues(Boundary::FreeFree))[1..].to_vec();
        let O2 = fixed_top[0];
        for d in damping_cases() {
            let plant = Plant::new(&base.with_damping(d)).unwrap();
            let C = plant.damping_matrix();
            let (keep, omegas): (Vec<usize>, &[f64]) = match d {
                Damping::Modal(_) => ((0..n).collect(), free.as_slice()),
                _ => ((1..n).collect(), fixed_top.as_slice()),
            };
            let requested = |w: f64| match d {
                Damping::StiffnessProportional(z) => z * w / O2,
                Damping::Modal(z) => z,
                Damping::MassProportional(z) => z * O2 / w,
                Damping::Rayleigh { zeta_s, zeta_mass } => zeta_s * w / O2 + zeta_mass * O2 / w,
            };
            let modes = chain_modes(&chain.J, &K, &C, &keep);
            let mut checked = 0;
            for &w in omegas {
                let z = requested(w);
                if z >= 0.9 {
                    continue; // overdamped or nearly: no clean pair to compare
                }
                let &(wn, zeta) = modes
                    .iter()
                    .min_by(|a, b| (a.0 - w).abs().total_cmp(&(b.0 - w).abs()))
                    .unwrap();
                assert!(rel(wn, w) < 1e-6, "{d:?}: |s| = {wn} vs omega = {w}");
                assert!(rel(zeta, z) < 0.01, "{d:?}, omega {w}: zeta {zeta} vs {z}");
                checked += 1;
            }
            assert!(checked >= 5, "{d:?}: {checked} modes checked");
            if let Damping::Modal(z) = d {
                // the same damping matrix seen with the top held: what the fixed-top modes get
                let ft = chain_modes(&chain.J, &K, &C, &(1..n).collect::<Vec<_>>());
                let worst = ft.iter().map(|m| rel(m.1, z)).fold(0.0, f64::max);
                println!(
                    "modal {z}: fixed-top modes within {:.1} % of zeta_modal",
                    100.0 * worst
                );
            }
        }
    }
}

/// The spectral radius of a step map of the chain without its rigid-body pair: the
/// eigenvalues within 1e-6 of 1 (the undamped rigid rotation is a Jordan block at 1, which a
/// numerical eigen-solve splits by ~sqrt(eps)); at most two of them.
fn radius_without_rigid_pair(A: &DMatrix<f64>) -> f64 {
    let ev = A.complex_eigenvalues();
    let rigid = ev.iter().filter(|l| (*l - 1.0).norm() < 1e-6).count();
    assert!(rigid <= 2, "{rigid} eigenvalues at 1");
    ev.iter()
        .filter(|l| (*l - 1.0).norm() >= 1e-6)
        .map(|l| l.norm())
        .fold(0.0, f64::max)
}

/// The one-step map of the plant's integrator at its internal step on `continuous_state`
/// (no friction, ideal torque loop, no command): a linear map, built column by column.
fn step_matrix(p: &PlantParams) -> (DMatrix<f64>, f64) {
    let p = PlantParams { T_sigma: 0.0, ..*p };
    let plant = Plant::new(&p).unwrap();
    let h = plant.internal_step();
    let m = plant.continuous_state().len();
    let mut A = DMatrix::zeros(m, m);
    for j in 0..m {
        let mut q = plant.clone();
        let mut x = vec![0.0; m];
        x[j] = 1.0;
        q.set_continuous_state(&x).unwrap();
        q.advance(h);
        for (i, v) in q.continuous_state().iter().enumerate() {
            A[(i, j)] = *v;
        }
    }
    (A, h)
}

#[test]
fn integrator_implements_each_damping_model_and_stays_stable() {
    // design (1.14), (1.14a): the scheme's own modes (eigenvalues of its one-step map,
    // s = ln(lambda) / h) against the continuous chain's, for the low modes; spectral radius
    // <= 1 for every model, also at 4x elements with heavy damping
    let mut cases: Vec<PlantParams> = damping_cases()
        .into_iter()
        .map(|d| PlantParams::default().with_damping(d))
        .collect();
    cases.push(PlantParams {
        c_off: 2e3,
        ..PlantParams::default()
    });
    for p in &cases {
        let (A, h) = step_matrix(p);
        let ev = A.complex_eigenvalues();
        let rho = radius_without_rigid_pair(&A);
        assert!(
            rho <= 1.0 + 1e-12,
            "{:?}: spectral radius {rho}",
            p.damping()
        );
        let discrete = oscillatory(ev.iter().copied(), |l| l.ln() / h);
        let plant = Plant::new(p).unwrap();
        let chain = Chain::from_params(p);
        let n = chain.n_nodes();
        let continuous = chain_modes(
            &chain.J,
            &chain.stiffness_matrix(),
            &plant.damping_matrix(),
            &(0..n).collect::<Vec<_>>(),
        );
        for (c, d) in continuous.iter().zip(&discrete).take(6) {
            assert!(
                rel(d.0, c.0) < 1e-3,
                "{:?}: omega {} vs {}",
                p.damping(),
                d.0,
                c.0
            );
            assert!(
                rel(d.1, c.1) < 0.01,
                "{:?}: zeta {} vs {}",
                p.damping(),
                d.1,
                c.1
            );
        }
    }
    for d in [
        Damping::Modal(0.9),
        Damping::MassProportional(0.9),
        Damping::Rayleigh {
            zeta_s: 0.3,
            zeta_mass: 0.5,
        },
    ] {
        let p = refined(3000.0, 4).with_damping(d);
        let (A, _) = step_matrix(&p);
        let rho = radius_without_rigid_pair(&A);
        assert!(rho <= 1.0 + 1e-12, "4x, {d:?}: spectral radius {rho}");
    }
}

#[test]
fn every_damping_model_dissipates() {
    // design §1.2: C symmetric positive semi-definite (the damping power -omega^T C omega is
    // never positive); a rigid rotation is damped by the drag only; a released wound string
    // loses energy under every model and under wall friction
    let mut cases: Vec<PlantParams> = damping_cases()
        .into_iter()
        .map(|d| PlantParams::default().with_damping(d))
        .collect();
    cases.push(PlantParams {
        w_side: 200.0,
        zeta_s: 0.0,
        ..PlantParams::default()
    });
    for p in &cases {
        let p = PlantParams { T_sigma: 0.0, ..*p };
        let mut plant = Plant::new(&p).unwrap();
        let C = plant.damping_matrix();
        let n = plant.n_nodes();
        assert!((&C - C.transpose()).amax() <= 1e-12 * C.amax().max(1e-300));
        let lmin = C.clone().symmetric_eigenvalues().min();
        assert!(
            lmin >= -1e-9 * C.amax(),
            "{:?}: eigenvalue {lmin}",
            p.damping()
        );
        let ones = nalgebra::DVector::from_element(n, 1.0);
        let rigid = (ones.transpose() * &C * &ones)[0];
        let J_string: f64 = plant.J.iter().sum::<f64>() - p.J_1;
        let expected = plant.alpha() * J_string;
        assert!(
            (rigid - expected).abs() <= 1e-9 * C.amax() * n as f64,
            "{:?}: rigid-body damping {rigid} vs {expected}",
            p.damping()
        );
        wind_up(&mut plant, 8e3);
        let E0 = plant.energy();
        let mut prev = E0;
        for _ in 0..4000 {
            plant.advance(5e-3);
            let E = plant.energy();
            assert!(
                E <= prev + 1e-5 * E0,
                "{:?}: energy rose {prev} -> {E}",
                p.damping()
            );
            prev = E;
        }
        assert!(prev < 0.9 * E0, "{:?}: {prev} of {E0} left", p.damping());
    }
}

#[test]
fn wall_contact_holds_below_its_static_limit_and_breaks_loose_above() {
    // design (1.17), (1.19): the string twisted so that every interior node carries a torque
    // imbalance `ratio` times its static wall limit, top held (J_1 = 1e9), no damping (the
    // kick is then exactly J^-1 r): below the limit every node stays exactly at rest (held by
    // static friction, although the imbalance exceeds the sliding limit), above it they move
    let base = PlantParams {
        J_1: 1e9,
        zeta_s: 0.0,
        w_side: 300.0,
        mu_wall: 0.25,
        mu_wall_s: 0.35,
        ..PlantParams::default()
    };
    for (ratio, holds) in [(0.97, true), (1.03, false)] {
        let mut plant = Plant::new(&base).unwrap();
        let (F_c, F_s) = plant.wall_limits();
        let n = plant.n_nodes();
        // element torques tau_e = ratio * sum of the static limits below element e
        let mut tau = vec![0.0; n - 1];
        let mut below = 0.0;
        for e in (0..n - 1).rev() {
            below += F_s[e + 1];
            tau[e] = ratio * below;
        }
        assert!(ratio * F_s[1] > F_c[1]);
        plant.theta[n - 1] = 0.0;
        for e in (0..n - 1).rev() {
            plant.theta[e] = plant.theta[e + 1] + tau[e] / plant.k[e];
        }
        plant.omega.iter_mut().for_each(|w| *w = 0.0);
        plant.advance(0.2);
        let moving = plant.omega[1..n - 1].iter().filter(|w| **w != 0.0).count();
        if holds {
            assert_eq!(moving, 0, "ratio {ratio}: {moving} nodes moved");
        } else {
            assert!(moving > n / 2, "ratio {ratio}: only {moving} nodes moved");
        }
    }
}

#[test]
fn off_bottom_torque_is_the_wall_and_viscous_torque_of_the_string() {
    // design (1.17), (1.18): off bottom at a steady 60 rpm the top drive carries the sliding
    // wall torque of the whole string plus c_off Omega
    let omega_R = 2.0 * PI;
    let p = PlantParams {
        w_side: 200.0,
        mu_wall: 0.25,
        mu_wall_s: 0.35,
        c_off: 500.0,
        ..PlantParams::default()
    };
    let mut plant = Plant::new(&p).unwrap();
    let (F_c, _) = plant.wall_limits();
    let g = p.geometry;
    let contact: f64 = g.sections().iter().map(|s| s.length * 0.5 * s.d_o).sum();
    let wall: f64 = F_c.iter().sum();
    assert!(rel(wall, p.mu_wall * p.w_side * contact) < 1e-12);
    let (K_R, T_I) = (2.0 * p.J_1 / 0.05, 0.5);
    let h = 1e-3;
    let mut x_I = 0.0;
    let (mut m_sum, mut w_sum, mut k) = (0.0, 0.0, 0usize);
    for i in 0..(40.0 / h) as usize {
        let t = i as f64 * h;
        let y = plant.outputs();
        let w_R = omega_R * (t / 2.0).min(1.0);
        let e = w_R - y.omega_1;
        let m_1R = K_R * e + x_I;
        x_I += K_R * h / T_I * e;
        plant.set_inputs(m_1R, 0.0);
        plant.advance(h);
        if t >= 30.0 {
            let y = plant.outputs();
            m_sum += y.m;
            w_sum += y.omega_2;
            k += 1;
        }
    }
    let (m_mean, w_mean) = (m_sum / k as f64, w_sum / k as f64);
    let expected = wall + p.c_off * w_mean;
    println!("off-bottom torque {m_mean} N.m at {w_mean} rad/s, expected {expected}");
    assert!(rel(w_mean, omega_R) < 0.01, "{w_mean}");
    assert!(rel(m_mean, expected) < 0.01, "{m_mean} vs {expected}");
}
