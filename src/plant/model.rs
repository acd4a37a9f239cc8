//! The plant: lumped chain + top drive + bit friction, integrated with fixed internal steps
//! (SPEC 1.5).
//!
//! Integrator: Stormer-Verlet / leapfrog in drift-kick-drift form, one force evaluation per
//! step: `theta += h/2 omega; omega += h M^-1 (torques(theta, omega_old)); theta += h/2
//! omega`. It is symplectic and second order (energy error O((omega h)^2), no drift) for
//! the elastic chain; the structural damping (stiffness-proportional, SPEC 1.2) and the
//! friction use the old speed, explicitly. Both half drifts are fused into the single pass
//! over the tridiagonal chain, so a step costs one loop over the nodes and no matrices.
//! The internal step is the largest `<= h_max` for which every mode of the chain, with its
//! damping, is stable with a 20 % margin ([`super::chain::stable_step`]), set in
//! [`Plant::new`]: for the default rig `omega_max h = 0.17`, limit 0.49.

use super::chain::{stable_step, Boundary, Chain};
use super::drive::{delivered_torque, lag_factor};
use super::friction::{bit_step, friction_levels};
use super::{NaturalFrequencies, PlantOutputs, PlantParams};
use crate::state_io::{StateReader, StateWriter};

/// Tag at the start of a serialized plant state ("PLANT", version 1).
const STATE_TAG: u64 = 0x504C_414E_5400_0001;

/// The drill-string plant (SPEC 1).
#[derive(Clone, Debug)]
pub struct Plant {
    p: PlantParams,
    /// node inertias, top drive (0) to bit (last)
    pub(super) J: Vec<f64>,
    inv_J: Vec<f64>,
    /// element stiffnesses `k_e`
    pub(super) k: Vec<f64>,
    /// element damping coefficients `d_e = beta k_e`
    d: Vec<f64>,
    /// stiffness-proportional damping factor `beta = 2 zeta_s / Omega_02` (s)
    beta: f64,
    /// internal step bound from stability (<= h_max)
    h_int: f64,
    nf: NaturalFrequencies,
    /// highest free-free eigenfrequency of the chain (rad/s)
    omega_max: f64,
    // --- state ---
    /// node angles (rad)
    pub(super) theta: Vec<f64>,
    /// node speeds (rad/s)
    pub(super) omega: Vec<f64>,
    /// torque-loop output (before the braking limit), N.m
    pub(super) m_1: f64,
    /// inputs
    m_1R: f64,
    WoB: f64,
    /// last friction torque and stick flag
    m_f2: f64,
    bit_stuck: bool,
    // --- derived from the inputs ---
    M_S: f64,
    M_C: f64,
}

impl Plant {
    /// Builds the chain, computes its eigenfrequencies and the stable internal step, and
    /// sets the whole string at rest relative to itself, turning at `omega_init`.
    pub fn new(p: &PlantParams) -> Result<Plant, String> {
        p.validate()?;
        let chain = Chain::from_params(p);
        let nf = chain.natural_frequencies();
        if !(nf.Omega_01 > 0.0 && nf.Omega_02 > 0.0 && nf.Omega_0 > 0.0) {
            return Err(format!("chain eigenfrequencies not positive: {nf:?}"));
        }
        // SPEC 1.2: C = beta K gives modal damping ratios zeta_i = beta omega_i / 2 for the
        // fixed-top modes, so beta = 2 zeta_s / Omega_02 makes the first one zeta_s.
        let beta = 2.0 * p.zeta_s / nf.Omega_02;
        let free = chain.eigenvalues(Boundary::FreeFree);
        let omega_max = free.last().copied().unwrap_or(0.0).max(0.0).sqrt();
        // SPEC 1.5: stable for the highest mode of the free chain (with its damping), hence
        // for every mode, also of the chain with the bit stuck (interlacing: lower modes).
        let h_int = stable_step(omega_max, beta, p.h_max);
        if h_int.is_nan() || h_int <= 0.0 {
            return Err("no stable internal step found".into());
        }
        let n = chain.n_nodes();
        let d = chain.k.iter().map(|k| beta * k).collect();
        let inv_J = chain.J.iter().map(|j| 1.0 / j).collect();
        let mut plant = Plant {
            p: *p,
            J: chain.J,
            inv_J,
            k: chain.k,
            d,
            beta,
            h_int,
            nf,
            omega_max,
            theta: vec![0.0; n],
            omega: vec![p.omega_init; n],
            m_1: 0.0,
            m_1R: 0.0,
            WoB: 0.0,
            m_f2: 0.0,
            bit_stuck: false,
            M_S: 0.0,
            M_C: 0.0,
        };
        plant.set_inputs(0.0, 0.0);
        Ok(plant)
    }

    pub fn params(&self) -> &PlantParams {
        &self.p
    }

    /// Motor torque reference `m_1R` (N.m) and weight on bit `WoB` (t), held until changed.
    pub fn set_inputs(&mut self, m_1R: f64, WoB: f64) {
        self.m_1R = m_1R;
        self.WoB = WoB;
        let (M_S, M_C) = friction_levels(WoB, self.p.mu_s, self.p.mu_c, self.p.r_bit);
        self.M_S = M_S;
        self.M_C = M_C;
    }

    /// Internal step bound actually used (s): `h_max` or smaller if stability needs it.
    pub fn internal_step(&self) -> f64 {
        self.h_int
    }

    /// Highest eigenfrequency of the free chain (rad/s).
    pub fn omega_max(&self) -> f64 {
        self.omega_max
    }

    /// Stiffness-proportional damping factor `beta` (s): `d_e = beta k_e`.
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// Number of nodes of the chain (elements + 1).
    pub fn n_nodes(&self) -> usize {
        self.J.len()
    }

    /// Node speeds, top drive first (rad/s).
    pub fn node_speeds(&self) -> &[f64] {
        &self.omega
    }

    /// Node angles, top drive first (rad).
    pub fn node_angles(&self) -> &[f64] {
        &self.theta
    }

    /// Integrates over `h` (s) in `n = ceil(h / h_int)` equal internal steps (SPEC 1.5).
    /// A non-positive or non-finite `h` does nothing. Does not allocate.
    pub fn advance(&mut self, h: f64) {
        if !(h > 0.0 && h.is_finite()) {
            return;
        }
        // a communication step that exceeds a multiple of h_int only by rounding (an importer
        // computing h = t_(k+1) - t_k, e.g. libcosim's integer-ns clock) must not get one more
        // sub-step: the result would jump by ~1e-4 for a change of h by one ulp
        let n = (h / self.h_int * (1.0 - 1e-12)).ceil().max(1.0);
        let dt = h / n;
        let e_half = lag_factor(0.5 * dt, self.p.T_sigma);
        let e_full = lag_factor(dt, self.p.T_sigma);
        let m_1R = self.m_1R.clamp(-self.p.M_max_drive, self.p.M_max_drive);
        for _ in 0..n as u64 {
            self.step(dt, m_1R, e_half, e_full);
        }
    }

    /// One internal step `dt` (drift-kick-drift, module comment).
    #[inline]
    fn step(&mut self, dt: f64, m_1R: f64, e_half: f64, e_full: f64) {
        // SPEC 1.3: exact lag; the kick uses the mid-step torque
        let m_mid = m_1R + (self.m_1 - m_1R) * e_half;
        self.m_1 = m_1R + (self.m_1 - m_1R) * e_full;
        let last = self.J.len() - 1;
        let theta = &mut self.theta[..=last];
        let omega = &mut self.omega[..=last];
        let inv_J = &self.inv_J[..=last];
        let k = &self.k[..last];
        let d = &self.d[..last];
        let hh = 0.5 * dt;
        // SPEC 1.3: delivered torque at the old speed
        let mut ext = delivered_torque(m_mid, omega[0], self.p.M_max_drive, self.p.P_brake);
        let mut tau_above = 0.0;
        theta[0] += hh * omega[0];
        for i in 0..last {
            theta[i + 1] += hh * omega[i + 1];
            // element torque: elastic at mid-step angles, damping at old speeds (SPEC 1.2)
            let tau = k[i] * (theta[i] - theta[i + 1]) + d[i] * (omega[i] - omega[i + 1]);
            omega[i] += dt * inv_J[i] * (tau_above - tau + ext);
            theta[i] += hh * omega[i];
            tau_above = tau;
            ext = 0.0;
        }
        // bit node, SPEC 1.4
        let b = bit_step(
            omega[last],
            tau_above,
            self.J[last],
            dt,
            self.M_S,
            self.M_C,
            self.p.omega_str,
        );
        omega[last] = b.omega_2;
        theta[last] += hh * omega[last];
        self.m_f2 = b.m_f2;
        self.bit_stuck = b.stuck;
    }

    /// Torque in element `e` (elastic + damping) at the current state (N.m).
    pub fn element_torque(&self, e: usize) -> f64 {
        self.k[e] * (self.theta[e] - self.theta[e + 1])
            + self.d[e] * (self.omega[e] - self.omega[e + 1])
    }

    pub fn outputs(&self) -> PlantOutputs {
        let last = self.J.len() - 1;
        let omega_1 = self.omega[0];
        let m_1 = delivered_torque(self.m_1, omega_1, self.p.M_max_drive, self.p.P_brake);
        PlantOutputs {
            omega_1,
            omega_2: self.omega[last],
            m: self.element_torque(0),
            m_1,
            m_f2: self.m_f2,
            delta_alpha: self.theta[0] - self.theta[last],
            theta_1: self.theta[0],
            theta_2: self.theta[last],
            P_1: m_1 * omega_1,
            bit_stuck: self.bit_stuck,
        }
    }

    /// Lumped-chain eigenfrequencies (SPEC 1.6), computed once in [`Plant::new`].
    pub fn natural_frequencies(&self) -> NaturalFrequencies {
        self.nf
    }

    /// Kinetic plus elastic energy of the chain (J).
    pub fn energy(&self) -> f64 {
        let kin: f64 = self.J.iter().zip(&self.omega).map(|(j, w)| j * w * w).sum();
        let pot: f64 = self
            .k
            .iter()
            .zip(self.theta.windows(2))
            .map(|(k, t)| k * (t[0] - t[1]) * (t[0] - t[1]))
            .sum();
        0.5 * (kin + pot)
    }

    /// Appends the complete dynamic state (angles, speeds, torque-loop state, inputs, last
    /// friction torque and stick flag); reading it back continues bit-identically.
    pub fn write_state(&self, w: &mut StateWriter) {
        w.u64(STATE_TAG);
        w.f64s(&self.theta);
        w.f64s(&self.omega);
        w.f64(self.m_1);
        w.f64(self.m_1R);
        w.f64(self.WoB);
        w.f64(self.m_f2);
        w.bool(self.bit_stuck);
    }

    /// Restores a state written by [`Plant::write_state`] of a plant with the same element
    /// counts. On error the plant is left unchanged.
    pub fn read_state(&mut self, r: &mut StateReader) -> Result<(), String> {
        if r.u64()? != STATE_TAG {
            return Err("plant state: wrong tag or version".into());
        }
        let n = self.J.len();
        let mut theta = vec![0.0; n];
        let mut omega = vec![0.0; n];
        r.f64s_into(&mut theta)
            .map_err(|e| format!("plant state (theta): {e}"))?;
        r.f64s_into(&mut omega)
            .map_err(|e| format!("plant state (omega): {e}"))?;
        let m_1 = r.finite()?;
        let m_1R = r.finite()?;
        let WoB = r.finite()?;
        let m_f2 = r.finite()?;
        let bit_stuck = r.bool()?;
        self.theta.copy_from_slice(&theta);
        self.omega.copy_from_slice(&omega);
        self.m_1 = m_1;
        self.m_f2 = m_f2;
        self.bit_stuck = bit_stuck;
        self.set_inputs(m_1R, WoB);
        Ok(())
    }
}
