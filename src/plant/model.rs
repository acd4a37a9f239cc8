//! The plant: lumped chain + top drive + bit friction, integrated with fixed internal steps
//! (design §1.5).
//!
//! Integrator: Stormer-Verlet / leapfrog in drift-kick-drift form, one force evaluation per
//! step, with the structural damping (stiffness-proportional, design §1.2) trapezoidal:
//! `theta_h = theta + h/2 omega;
//!  (J + h/2 D) (omega' - omega) = h (-K theta_h - D omega + m_ext);
//!  theta' = theta_h + h/2 omega'`,
//! i.e. the damping torque at the mean `(omega + omega') / 2` of the old and new speeds.
//! Without damping (`zeta_s = 0`, `D = 0`) this is the explicit symplectic leapfrog
//! (energy error O((omega h)^2), no drift); with it, the scheme stays second order and its
//! stability limit is the undamped one, `omega_max h <= 2` for every `zeta_s`
//! ([`super::chain::stability_limit`]). An explicit damping term would need
//! `omega^2 h (h + 2 beta) <= 4`, which for fine chains (high modes, `zeta` of the highest
//! mode >> 1) shrinks the step like `1 / N^2`.
//!
//! `J + h/2 D` is tridiagonal and symmetric positive definite; it is factorized once per
//! internal step size (Thomas algorithm without pivoting, `Factor`), and each step costs
//! a forward pass over the nodes (first half drift, element torques, forward elimination)
//! and a backward pass (back substitution, second half drift): O(N), no allocation.
//! The friction of the bit (design §1.4) enters the last row, which the forward elimination
//! reaches last: the eliminated bit row is the scalar equation
//! `J_eff (omega_2' - omega_2) = h (m_net - m_f2)` of the bit coupled implicitly to the
//! damped chain above, so the Karnopp stick decision of [`super::friction::bit_step`] is
//! taken per step on it, exactly as for a single node. A stuck bit (`omega_2' = 0`, `m_f2`
//! the constraint torque) is the solve with the bit row replaced by `omega_2' = 0`.
//! The top-drive torque uses the old speed (braking limit, design §1.3) and the slip friction
//! the old bit speed, explicitly.
//! The internal step is the largest `<= h_max` with a 20 % margin on the stability limit
//! of the highest mode ([`super::chain::stable_step`]), set in [`Plant::new`]: for the
//! default rig `omega_max h = 0.17` at 48 elements and 0.68 at 4 x 48, limit 1.6.

use super::chain::{stable_step, Boundary, Chain};
use super::drive::{delivered_torque, lag_factor};
use super::friction::{bit_friction_now, bit_step, friction_levels};
use super::{NaturalFrequencies, PlantOutputs, PlantParams, MAX_WORK_PER_SECOND};
use crate::codec::{self, Field};
use crate::state_io::{StateReader, StateWriter};

/// Tag at the start of a serialized plant state ("PLANT", version 1).
const STATE_TAG: u64 = 0x504C_414E_5400_0001;

/// Factors of `A = J + dt/2 D` for the internal step `dt` (Thomas algorithm, module
/// comment), scaled for the step. With the pivots `p_i` of the forward elimination (top to
/// bit), `g_i = dt / p_i`, `a_i = dt/2 d_(i-1) / p_i`, `c_i = dt/2 d_i / p_i`, the solution
/// of `A dv = dt r` is: forward `y_i = g_i r_i + a_i y_(i-1)`, backward
/// `dv_i = y_i + c_i dv_(i+1)`. Without damping `g_i = dt / J_i` and `a_i = c_i = 0`: the
/// explicit leapfrog kick.
#[derive(Clone, Debug)]
struct Factor {
    /// the step the factors are for (NaN: none yet)
    dt: f64,
    g: Vec<f64>,
    a: Vec<f64>,
    c: Vec<f64>,
    /// `aa_i = a_i a_(i-1)`, `cc_i = c_i c_(i+1)`: the recurrences two nodes at a time
    aa: Vec<f64>,
    cc: Vec<f64>,
    /// last pivot: the effective bit inertia `J_eff` (bit node coupled to the damped chain)
    J_eff: f64,
}

impl Factor {
    fn new(n: usize) -> Factor {
        Factor {
            dt: f64::NAN,
            g: vec![0.0; n],
            a: vec![0.0; n],
            c: vec![0.0; n],
            aa: vec![0.0; n],
            cc: vec![0.0; n],
            J_eff: f64::NAN,
        }
    }

    /// Factorizes `J + dt/2 D` (node inertias `J`, element damping `d`) in place.
    fn factorize(&mut self, dt: f64, J: &[f64], d: &[f64]) {
        let hh = 0.5 * dt;
        let last = J.len() - 1;
        let mut c_above = 0.0; // c_(i-1)
        let mut piv = 0.0;
        for i in 0..=last {
            let d_up = if i > 0 { d[i - 1] } else { 0.0 };
            let d_dn = if i < last { d[i] } else { 0.0 };
            // p_i = A_ii - A_(i,i-1) A_(i-1,i) / p_(i-1); >= J_i > 0 (A is SPD, diagonally
            // dominant), so no pivoting is needed
            piv = J[i] + hh * (d_up + d_dn) - hh * d_up * c_above;
            let inv = 1.0 / piv;
            self.g[i] = dt * inv;
            self.a[i] = hh * d_up * inv;
            self.c[i] = hh * d_dn * inv;
            c_above = self.c[i];
        }
        for i in 0..=last {
            self.aa[i] = if i > 0 {
                self.a[i] * self.a[i - 1]
            } else {
                0.0
            };
            self.cc[i] = if i < last {
                self.c[i] * self.c[i + 1]
            } else {
                0.0
            };
        }
        self.J_eff = piv;
        self.dt = dt;
    }
}

/// The drill-string plant (design §1).
#[derive(Clone, Debug)]
pub struct Plant {
    p: PlantParams,
    /// node inertias, top drive (0) to bit (last)
    pub(super) J: Vec<f64>,
    /// element stiffnesses `k_e`
    pub(super) k: Vec<f64>,
    /// element damping coefficients `d_e = beta k_e`
    d: Vec<f64>,
    /// stiffness-proportional damping factor `beta = 2 zeta_s / Omega_02` (s)
    beta: f64,
    /// internal step bound from stability (<= h_max)
    h_int: f64,
    /// factors of `J + dt/2 D` for the last internal step used (derived, not state)
    fac: Factor,
    /// scratch of the forward elimination, one per node
    y: Vec<f64>,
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
        // design §1.2: C = beta K gives modal damping ratios zeta_i = beta omega_i / 2 for the
        // fixed-top modes, so beta = 2 zeta_s / Omega_02 makes the first one zeta_s.
        let beta = 2.0 * p.zeta_s / nf.Omega_02;
        let free = chain.eigenvalues(Boundary::FreeFree);
        let omega_max = free.last().copied().unwrap_or(0.0).max(0.0).sqrt();
        // design §1.5: stable for the highest mode of the free chain (any damping, module
        // comment), hence for every mode, also of the chain with the bit stuck (interlacing:
        // lower modes).
        if !omega_max.is_finite() {
            return Err(format!(
                "highest eigenfrequency of the chain not finite ({omega_max})"
            ));
        }
        let h_int = stable_step(omega_max, p.h_max);
        if h_int.is_nan() || h_int <= 0.0 {
            return Err("no stable internal step found".into());
        }
        let n = chain.n_nodes();
        // the work of a communication step is proportional to h / h_int: refuse a chain whose
        // stiffness-to-inertia ratio needs so small an internal step that the steps would not
        // end in reasonable time (an in-range but extreme G, rho, length or inertia)
        let work = n as f64 / h_int;
        if work > MAX_WORK_PER_SECOND {
            return Err(format!(
                "the chain needs an internal step of {h_int:e} s (highest eigenfrequency \
                 {omega_max:e} rad/s): {n} nodes need {work:e} node updates per simulated \
                 second, more than {MAX_WORK_PER_SECOND:e}; check G, rho, J_tool, J_1 and the \
                 element lengths (section length / element count)"
            ));
        }
        let d: Vec<f64> = chain.k.iter().map(|k| beta * k).collect();
        let mut fac = Factor::new(n);
        fac.factorize(h_int, &chain.J, &d);
        let mut plant = Plant {
            p: *p,
            J: chain.J,
            k: chain.k,
            d,
            beta,
            h_int,
            fac,
            y: vec![0.0; n],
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

    /// Sets the bit friction and stick flag that [`Plant::outputs`] reports to their values
    /// at the present state and inputs, as at an instant with no step taken
    /// ([`bit_friction_now`]): for a plant that has not advanced yet, whose outputs are
    /// otherwise those of the last internal step.
    pub fn settle_friction(&mut self) {
        let last = self.J.len() - 1;
        let m_net = self.element_torque(last - 1);
        let (m_f2, stuck) = bit_friction_now(
            self.omega[last],
            m_net,
            self.M_S,
            self.M_C,
            self.p.omega_str,
        );
        self.m_f2 = m_f2;
        self.bit_stuck = stuck;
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

    /// The continuous state `[theta (nodes), omega (nodes), m_1]`: node angles and speeds,
    /// top drive first, and the torque-loop output (design §1.3). For a linearization of the
    /// loop (the dev harness's `linearize`); the held inputs and the last friction step are
    /// not part of it.
    pub fn continuous_state(&self) -> Vec<f64> {
        let mut x = Vec::with_capacity(2 * self.J.len() + 1);
        x.extend_from_slice(&self.theta);
        x.extend_from_slice(&self.omega);
        x.push(self.m_1);
        x
    }

    /// Sets the state [`continuous_state`](Self::continuous_state) returns; refused, changing
    /// nothing, for a vector of another length or with a non-finite value.
    pub fn set_continuous_state(&mut self, x: &[f64]) -> Result<(), String> {
        let n = self.J.len();
        if x.len() != 2 * n + 1 || x.iter().any(|v| !v.is_finite()) {
            return Err(format!(
                "plant continuous state: {} finite values expected (got {})",
                2 * n + 1,
                x.len()
            ));
        }
        self.theta.copy_from_slice(&x[..n]);
        self.omega.copy_from_slice(&x[n..2 * n]);
        self.m_1 = x[2 * n];
        Ok(())
    }

    /// Integrates over `h` (s) in `n = ceil(h / h_int)` equal internal steps (design §1.5).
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
        // the factors depend on dt only: refactorize when the communication step changes it
        if self.fac.dt != dt {
            self.fac.factorize(dt, &self.J, &self.d);
        }
        for _ in 0..n as u64 {
            self.step(dt, m_1R, e_half, e_full);
        }
    }

    /// One internal step `dt` (drift-kick-drift with trapezoidal damping, module comment),
    /// with the factors of `J + dt/2 D` for this `dt` in `self.fac`.
    #[inline]
    fn step(&mut self, dt: f64, m_1R: f64, e_half: f64, e_full: f64) {
        // design §1.3: exact lag; the kick uses the mid-step torque
        let m_mid = m_1R + (self.m_1 - m_1R) * e_half;
        self.m_1 = m_1R + (self.m_1 - m_1R) * e_full;
        let last = self.J.len() - 1;
        let theta = &mut self.theta[..=last];
        let omega = &mut self.omega[..=last];
        let y = &mut self.y[..=last];
        let (g, a, c) = (
            &self.fac.g[..=last],
            &self.fac.a[..=last],
            &self.fac.c[..=last],
        );
        let k = &self.k[..last];
        let d = &self.d[..last];
        let hh = 0.5 * dt;
        // design §1.3: delivered torque at the old speed
        let mut ext = self.p.k_T
            * delivered_torque(
                m_mid,
                omega[0],
                self.p.M_max_drive,
                self.p.P_brake / self.p.k_T,
            );
        // forward pass: first half drift, element torques r_i, forward elimination
        // y_i = g_i r_i + a_i y_(i-1). The recurrence is latency-bound, so it is taken two
        // nodes per link of its dependency chain:
        // y_(i+1) = g_(i+1) r_(i+1) + a_(i+1) g_i r_i + aa_(i+1) y_(i-1)
        let (aa, cc) = (&self.fac.aa[..=last], &self.fac.cc[..=last]);
        let mut tau_above = 0.0;
        let mut y_above = 0.0;
        theta[0] += hh * omega[0];
        let mut i = 0;
        while i + 1 < last {
            theta[i + 1] += hh * omega[i + 1];
            theta[i + 2] += hh * omega[i + 2];
            // element torque: elastic at mid-step angles, damping at old speeds (design §1.2);
            // the implicit half of the damping is in the factors
            let tau0 = k[i] * (theta[i] - theta[i + 1]) + d[i] * (omega[i] - omega[i + 1]);
            let tau1 =
                k[i + 1] * (theta[i + 1] - theta[i + 2]) + d[i + 1] * (omega[i + 1] - omega[i + 2]);
            let t0 = g[i] * (tau_above - tau0 + ext);
            let t1 = g[i + 1] * (tau0 - tau1);
            y[i] = t0 + a[i] * y_above;
            y_above = (t1 + a[i + 1] * t0) + aa[i + 1] * y_above;
            y[i + 1] = y_above;
            tau_above = tau1;
            ext = 0.0;
            i += 2;
        }
        if i < last {
            theta[i + 1] += hh * omega[i + 1];
            let tau = k[i] * (theta[i] - theta[i + 1]) + d[i] * (omega[i] - omega[i + 1]);
            y_above = g[i] * (tau_above - tau + ext) + a[i] * y_above;
            y[i] = y_above;
            tau_above = tau;
        }
        // bit node, design §1.4: the eliminated bit row is
        // J_eff (omega_2' - omega_2) = dt (tau_above + d/2 y_above - m_f2)
        let m_net = tau_above + 0.5 * d[last - 1] * y_above;
        let b = bit_step(
            omega[last],
            m_net,
            self.fac.J_eff,
            dt,
            self.M_S,
            self.M_C,
            self.p.omega_str,
        );
        // backward pass: back substitution dv_i = y_i + c_i dv_(i+1), two nodes per link
        // (dv_(i-1) = y_(i-1) + c_(i-1) y_i + cc_(i-1) dv_(i+1)), second half drift
        let mut dv = b.omega_2 - omega[last];
        omega[last] = b.omega_2;
        theta[last] += hh * omega[last];
        let mut i = last;
        while i >= 2 {
            let (y0, y1) = (y[i - 1], y[i - 2]);
            let dv0 = y0 + c[i - 1] * dv;
            dv = (y1 + c[i - 2] * y0) + cc[i - 2] * dv;
            omega[i - 1] += dv0;
            theta[i - 1] += hh * omega[i - 1];
            omega[i - 2] += dv;
            theta[i - 2] += hh * omega[i - 2];
            i -= 2;
        }
        if i == 1 {
            dv = y[0] + c[0] * dv;
            omega[0] += dv;
            theta[0] += hh * omega[0];
        }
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
        let (k_T, P_brake) = (self.p.k_T, self.p.P_brake);
        // the torque the drive reports, in the units of its command
        let m_1 = delivered_torque(self.m_1, omega_1, self.p.M_max_drive, P_brake / k_T);
        PlantOutputs {
            omega_1,
            omega_2: self.omega[last],
            m: self.element_torque(0),
            m_1,
            m_f2: self.m_f2,
            delta_alpha: self.theta[0] - self.theta[last],
            theta_1: self.theta[0],
            theta_2: self.theta[last],
            P_1: k_T * m_1 * omega_1,
            bit_stuck: self.bit_stuck,
        }
    }

    /// Lumped-chain eigenfrequencies (design §1.6), computed once in [`Plant::new`].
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
        self.put(w);
    }

    /// Restores a state written by [`Plant::write_state`] of a plant with the same element
    /// counts. On error the plant is left unchanged.
    pub fn read_state(&mut self, r: &mut StateReader) -> Result<(), String> {
        codec::restore(self, r)
    }

    /// The plausibility of a state just read, and the friction levels of its inputs.
    fn check_state(&mut self) -> Result<(), String> {
        // finite is not enough: a state of this plant never holds magnitudes like these, and
        // a forged (checksum-valid) one with an angle of 1e300 rad overflows the element
        // torques to inf (or, huge but equal angles, leaves the twists without resolution)
        const PLAUSIBLE: f64 = 1e12; // rad, rad/s, N.m, t
        let n = self.J.len();
        let element_torques = (0..n - 1).map(|e| self.element_torque(e));
        if self
            .theta
            .iter()
            .chain(&self.omega)
            .chain(&[self.m_1, self.m_1R, self.WoB, self.m_f2])
            .copied()
            .chain(element_torques)
            .any(|v| v.is_nan() || v.abs() > PLAUSIBLE)
        {
            return Err("plant state: implausible magnitude".into());
        }
        if self.WoB < 0.0 {
            return Err(format!("plant state: negative weight on bit {}", self.WoB));
        }
        self.set_inputs(self.m_1R, self.WoB);
        Ok(())
    }
}

crate::state_codec! {
    Plant, tag STATE_TAG, "plant state", check Plant::check_state;
    theta, omega, m_1, m_1R, WoB, m_f2, bit_stuck
}
