//! The linearization tool of the harness (`harness::linearize`, design §10.6): eigenvalues of
//! the sampled closed loop, checked against the plant's natural frequencies (the open plant
//! and the stiff PI leave them in place) and against a small-perturbation simulation.
#![allow(non_snake_case)]

use drillstring::control::controller::{ControlMode, ControllerParams};
use drillstring::plant::chain::Boundary;
use drillstring::plant::PlantParams;
use harness::linearize::{
    chain_frequencies, design_pairs, perturbation_check, rig_state, torsional_modes, Linearization,
};
use harness::{known_rig, Operator, Rig, Scheme};
use std::f64::consts::PI;

const OMEGA: f64 = 2.0 * PI;

/// Rigs: (drill-pipe length m, J_1 kg.m2).
const RIGS: [(f64, f64); 2] = [(3000.0, 3000.0), (5000.0, 4500.0)];

fn params(l: f64, J_1: f64, mode: ControlMode) -> (PlantParams, ControllerParams) {
    let (mut pp, mut cp) = known_rig(l, J_1, mode);
    pp.omega_init = OMEGA;
    cp.identify.enabled = false;
    (pp, cp)
}

/// The loop turning off bottom at 60 rpm from the start, `secs` later.
fn at_speed(l: f64, J_1: f64, mode: ControlMode, scheme: Scheme, secs: f64) -> (Rig, Operator) {
    let (pp, cp) = params(l, J_1, mode);
    let mut rig = Rig::new(&pp, &cp, scheme).unwrap();
    let op = Operator {
        omega_R_op: OMEGA,
        ..Operator::default()
    };
    for _ in 0..(secs / rig.h).round() as usize {
        rig.step(&op);
    }
    (rig, op)
}

fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

#[test]
fn the_open_plant_has_its_free_free_natural_frequencies() {
    for (l, J_1) in RIGS {
        let (pp, _) = params(l, J_1, ControlMode::StiffPi);
        let plant = drillstring::plant::Plant::new(&pp).unwrap();
        let lin = Linearization::of_plant(&plant, 0.0, 0.0, 0.005).unwrap();
        let f = chain_frequencies(&plant, Boundary::FreeFree);
        assert!(rel(f[0], plant.natural_frequencies().Omega_0) < 1e-12);
        let osc = lin.oscillatory();
        for (i, w) in f.iter().take(5).enumerate() {
            let m = lin.nearest(*w).unwrap();
            println!(
                "{l} m, J_1 {J_1}: free-free mode {}: chain {w:.5} rad/s, sampled map {:.5} rad/s, \
                 zeta {:.4}",
                i + 1,
                m.omega_n(),
                m.zeta()
            );
            assert_eq!(m, osc[i]);
            assert!(rel(m.omega_n(), *w) < 0.01);
        }
    }
}

#[test]
fn the_stiff_pi_leaves_the_fixed_top_natural_frequencies() {
    for (l, J_1) in RIGS {
        for scheme in [Scheme::GaussSeidel, Scheme::Jacobi] {
            let (rig, op) = at_speed(l, J_1, ControlMode::StiffPi, scheme, 20.0);
            let lin = Linearization::of_rig(&rig, &op, 1e-3).unwrap();
            let f = chain_frequencies(&rig.plant, Boundary::FixedTop);
            assert!(rel(f[0], rig.plant.natural_frequencies().Omega_02) < 1e-12);
            let [m1, m2] = torsional_modes(&lin).unwrap();
            println!(
                "{l} m, J_1 {J_1}, {scheme:?}: stiff PI first mode {:.5} rad/s (Omega_02 {:.5}), \
                 zeta {:.4}; second {:.5} rad/s ({:.5}), zeta {:.4}; spectral radius {:.6}",
                m1.omega_n(),
                f[0],
                m1.zeta(),
                m2.omega_n(),
                f[1],
                m2.zeta(),
                lin.spectral_radius()
            );
            // the top is practically clamped (design §4.6)
            assert!(rel(m1.omega_n(), f[0]) < 0.01 && rel(m2.omega_n(), f[1]) < 0.01);
            assert_eq!(
                [m1, m2],
                [lin.nearest(f[0]).unwrap(), lin.nearest(f[1]).unwrap()]
            );
            assert!(m1.zeta() < 0.02, "Omega_02 practically undamped");
            assert!(lin.spectral_radius() < 1.0);
        }
    }
}

#[test]
fn the_linearization_reproduces_a_small_perturbation() {
    for (l, J_1) in RIGS {
        for (mode, scheme) in [
            (ControlMode::PiTorqueFeedback, Scheme::GaussSeidel),
            (ControlMode::PiTorqueFeedback, Scheme::Jacobi),
            (ControlMode::StiffPi, Scheme::GaussSeidel),
        ] {
            let (rig, op) = at_speed(l, J_1, mode, scheme, 20.0);
            let lin = Linearization::of_rig(&rig, &op, 1e-3).unwrap();
            // a 1e-6 perturbation of every state (in the scaled coordinates), signs varied
            let dx: Vec<f64> = lin
                .scale
                .iter()
                .enumerate()
                .map(|(i, s)| 1e-6 * s * ((i * 7919 % 13) as f64 - 6.0) / 6.0)
                .collect();
            for k in [1, 20, 200] {
                let (nl, li) = perturbation_check(&rig, &op, &lin, &dx, k).unwrap();
                // scaled coordinates, so that angles, speeds and torques count alike
                let norm = |v: &[f64]| {
                    v.iter()
                        .zip(&lin.scale)
                        .map(|(x, s)| (x / s) * (x / s))
                        .sum::<f64>()
                        .sqrt()
                };
                let d: Vec<f64> = nl.iter().zip(&li).map(|(a, b)| a - b).collect();
                let e = norm(&d) / norm(&li);
                println!("{l} m, {mode:?}, {scheme:?}: after {k} samples relative error {e:.2e}");
                assert!(e < 0.02, "relative error {e} after {k} samples");
            }
            // the map is affine off bottom: the Jacobian does not depend on the step
            let fine = Linearization::of_rig(&rig, &op, 1e-5).unwrap();
            let dA = (&fine.A - &lin.A).abs().max() / lin.A.abs().max();
            assert!(dA < 1e-5, "Jacobian changes by {dA:e} with the step");
            assert_eq!(rig_state(&rig).len(), lin.A.nrows());
        }
    }
}

#[test]
fn pi_m_splits_the_first_string_mode_into_the_design_pairs() {
    for (l, J_1) in RIGS {
        let (rig, op) = at_speed(
            l,
            J_1,
            ControlMode::PiTorqueFeedback,
            Scheme::GaussSeidel,
            20.0,
        );
        let lin = Linearization::of_rig(&rig, &op, 1e-3).unwrap();
        let d = design_pairs(&rig.ctrl);
        let [m1, m2] = torsional_modes(&lin).unwrap();
        let f = chain_frequencies(&rig.plant, Boundary::FixedTop);
        let z = |s: nalgebra::Complex<f64>| -s.re / s.norm();
        println!(
            "{l} m, J_1 {J_1}: PI_m design pairs {:.4} rad/s zeta {:.4}, {:.4} rad/s zeta {:.4}; \
             sampled loop on the chain {:.4} rad/s zeta {:.4}, {:.4} rad/s zeta {:.4}, next {:.4} \
             rad/s zeta {:.4} (fixed-top {:.4}, {:.4} rad/s); spectral radius {:.6}",
            d[0].norm(),
            z(d[0]),
            d[1].norm(),
            z(d[1]),
            m1.omega_n(),
            m1.zeta(),
            m2.omega_n(),
            m2.zeta(),
            lin.oscillatory()[2].omega_n(),
            lin.oscillatory()[2].zeta(),
            f[0],
            f[1],
            lin.spectral_radius()
        );
        assert_eq!(d.len(), 2);
        // both pairs of the string's first mode: on either side of Omega_02, below the
        // second natural frequency, around the design's pairs; the next pair is the string's
        // second mode
        assert!(m1.omega_n() < f[0] && f[0] < m2.omega_n() && m2.omega_n() < 0.5 * f[1]);
        assert!(m1.omega_n() < d[0].norm() && d[1].norm() < m2.omega_n());
        assert!(rel(lin.oscillatory()[2].omega_n(), f[1]) < 0.15);
        assert!(lin.spectral_radius() < 1.0);
    }
}
