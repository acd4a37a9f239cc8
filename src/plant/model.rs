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
//!
//! The other damping models and the wall contact (design §1.2, 1.7) are parts of the same
//! step, compiled in only where a plant needs them (`Plant::step`): the node damping of the
//! mass-proportional model and of the viscous off-bottom torque is diagonal and enters the
//! trapezoidal factors beside the element damping; the constant modal damping is dense and
//! is applied exactly, as the decay operator `E = exp(-J^-1 C dt)` of the damping alone,
//! between the first drift and the kick (design (1.14a)); the wall friction of each node is a
//! backward-Euler step after the kick ([`super::friction::wall_step`]). The default model
//! without wall contact takes the step above, unchanged.

use super::chain::{stable_step, Boundary, Chain, Modes};
use super::drive::{delivered_torque, lag_factor};
use super::friction::{bit_friction_now, bit_step, friction_levels, wall_step};
use super::{DampingModel, NaturalFrequencies, PlantOutputs, PlantParams, MAX_WORK_PER_SECOND};
use crate::codec::{self, Field};
use crate::state_io::{StateReader, StateWriter};
use nalgebra::DMatrix;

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

    /// Factorizes `J + dt/2 D` (node inertias `J`, element damping `d`, node damping `b`)
    /// in place.
    fn factorize(&mut self, dt: f64, J: &[f64], d: &[f64], b: &[f64]) {
        let hh = 0.5 * dt;
        let last = J.len() - 1;
        let mut c_above = 0.0; // c_(i-1)
        let mut piv = 0.0;
        for i in 0..=last {
            let d_up = if i > 0 { d[i - 1] } else { 0.0 };
            let d_dn = if i < last { d[i] } else { 0.0 };
            // p_i = A_ii - A_(i,i-1) A_(i-1,i) / p_(i-1); >= J_i > 0 (A is SPD, diagonally
            // dominant), so no pivoting is needed
            piv = J[i] + hh * (d_up + d_dn + b[i]) - hh * d_up * c_above;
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

/// Constant modal damping (design (1.5a)): the free-free modes, the decay operator of the
/// damping alone over the last internal step, and the rows of the damping matrix at the top
/// and the bit (their damping torques, for the outputs).
#[derive(Clone, Debug)]
struct ModalDamping {
    modes: Modes,
    /// `J Phi`, the mass-weighted mode shapes
    jp: DMatrix<f64>,
    zeta: f64,
    /// the step `E` is for (NaN: none yet)
    dt: f64,
    /// `E = exp(-J^-1 C dt)`, column-major, each column padded with zeros to `n_pad` rows
    E: Vec<f64>,
    /// the node count rounded up to a multiple of [`LANES`]
    n_pad: usize,
    /// scratch: `exp(-2 zeta omega_m dt) - 1` per mode
    f: Vec<f64>,
    /// rows 0 and N of `C`
    c_top: Vec<f64>,
    c_bit: Vec<f64>,
}

/// Rows of `E omega` computed together (independent accumulators: vectorizes).
const LANES: usize = 8;

impl ModalDamping {
    fn new(modes: Modes, J: &[f64], zeta: f64) -> ModalDamping {
        let C = modes.modal_damping(J, zeta);
        let n = J.len();
        let n_pad = n.div_ceil(LANES) * LANES;
        let mut jp = modes.phi.clone();
        for (i, &j) in J.iter().enumerate() {
            jp.row_mut(i).scale_mut(j);
        }
        ModalDamping {
            c_top: C.row(0).iter().copied().collect(),
            c_bit: C.row(n - 1).iter().copied().collect(),
            modes,
            jp,
            zeta,
            dt: f64::NAN,
            E: vec![0.0; n * n_pad],
            n_pad,
            f: vec![0.0; n],
        }
    }

    /// `E` for the step `dt` (design (1.14a)), in place:
    /// `E_ij = delta_ij + sum_m (J Phi)_im f_m (J Phi)_jm / J_i`, the rigid-body mode
    /// (`m = 0`) left out. The same operator as [`Modes::modal_decay`], without allocating.
    fn set_step(&mut self, dt: f64, J: &[f64]) {
        let n = J.len();
        let ModalDamping {
            modes,
            jp,
            zeta,
            E,
            n_pad,
            f,
            ..
        } = self;
        for (f, &w) in f.iter_mut().zip(&modes.omega).skip(1) {
            *f = (-2.0 * *zeta * w * dt).exp_m1();
        }
        f[0] = 0.0;
        for (j, col) in E.chunks_exact_mut(*n_pad).enumerate() {
            for i in 0..n {
                let mut s = 0.0;
                for m in 1..n {
                    s += jp[(i, m)] * f[m] * jp[(j, m)];
                }
                col[i] = s / J[i] + if i == j { 1.0 } else { 0.0 };
            }
        }
        self.dt = dt;
    }

    /// `omega <- E omega`, with `w` (`n_pad` long) as scratch.
    #[inline]
    fn apply(&self, omega: &mut [f64], w: &mut [f64]) {
        let n = omega.len();
        for r0 in (0..self.n_pad).step_by(LANES) {
            let mut acc = [0.0f64; LANES];
            for (col, &o) in self.E.chunks_exact(self.n_pad).zip(omega.iter()) {
                let e: &[f64; LANES] = col[r0..r0 + LANES].try_into().expect("LANES rows");
                for (a, &e) in acc.iter_mut().zip(e) {
                    *a += e * o;
                }
            }
            w[r0..r0 + LANES].copy_from_slice(&acc);
        }
        omega.copy_from_slice(&w[..n]);
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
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
    /// stiffness-proportional damping factor `beta = 2 zeta_s / Omega_02` (s); 0 for the
    /// models without a stiffness-proportional share
    beta: f64,
    /// node damping (N.m.s/rad): mass-proportional drag `alpha J_i` and viscous off-bottom
    /// torque (design (1.5b), (1.18))
    b: Vec<f64>,
    /// mass-proportional damping factor `alpha = 2 zeta_mass Omega_02` (1/s), or 0
    alpha: f64,
    /// constant modal damping (design (1.5a)), if that is the model
    modal: Option<ModalDamping>,
    /// wall friction limits of the nodes, sliding and static (N.m), design (1.17); empty
    /// without wall contact
    wall_c: Vec<f64>,
    wall_s: Vec<f64>,
    /// some node damping is not 0
    node_damped: bool,
    /// internal step bound from stability (<= h_max)
    h_int: f64,
    /// factors of `J + dt/2 D` for the last internal step used (derived, not state)
    fac: Factor,
    /// scratch of the forward elimination, one per node
    y: Vec<f64>,
    /// scratch of the modal decay, one per node
    w: Vec<f64>,
    /// scratch: the nodes at rest at the start of the step (wall friction)
    rest: Vec<bool>,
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
        // design (1.5): C = beta K gives modal damping ratios zeta_i = beta omega_i / 2 for
        // the fixed-top modes, so beta = 2 zeta_s / Omega_02 makes the first one zeta_s;
        // design (1.5b): C = alpha J gives zeta_i = alpha / (2 omega_i), alpha = 2 zeta_mass
        // Omega_02.
        let (stiffness, mass) = match p.damping_model {
            DampingModel::StiffnessProportional => (true, false),
            DampingModel::Modal => (false, false),
            DampingModel::MassProportional => (false, true),
            DampingModel::Rayleigh => (true, true),
        };
        let beta = if stiffness {
            2.0 * p.zeta_s / nf.Omega_02
        } else {
            0.0
        };
        let alpha = if mass {
            2.0 * p.zeta_mass * nf.Omega_02
        } else {
            0.0
        };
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
        // (1.14a): the modal decay is a dense product, n multiply-adds per node and step,
        // about n / 16 node updates (the default rig's modal step costs ~4 default steps)
        let per_node = if p.damping_model == DampingModel::Modal {
            1.0 + n as f64 / 16.0
        } else {
            1.0
        };
        let work = per_node * n as f64 / h_int;
        if work > MAX_WORK_PER_SECOND {
            if per_node > 1.0 {
                return Err(format!(
                    "constant modal damping (damping_model 1) on {n} nodes at an internal step                      of {h_int:e} s needs {work:e} node updates per simulated second, more than                      {MAX_WORK_PER_SECOND:e}; use fewer elements or a larger h_max"
                ));
            }
            return Err(format!(
                "the chain needs an internal step of {h_int:e} s (highest eigenfrequency \
                 {omega_max:e} rad/s): {n} nodes need {work:e} node updates per simulated \
                 second, more than {MAX_WORK_PER_SECOND:e}; check G, rho, J_tool, J_1 and the \
                 element lengths (section length / element count)"
            ));
        }
        let d: Vec<f64> = chain.k.iter().map(|k| beta * k).collect();
        // design (1.5b): the drag of the string's inertia, not of the top drive's J_1
        let mut b: Vec<f64> = chain.J.iter().map(|J| alpha * J).collect();
        b[0] = alpha * (chain.J[0] - p.J_1);
        // design (1.18): the viscous off-bottom torque along the string, shares l r_o^2
        if p.c_off > 0.0 {
            let w = chain.along_string(|l, r| l * r * r);
            let total: f64 = w.iter().sum();
            for (b_i, w_i) in b.iter_mut().zip(&w) {
                *b_i += p.c_off * w_i / total;
            }
        }
        // design (1.17): the wall contact, shares l r_o
        let (wall_c, wall_s) = if p.w_side > 0.0 && p.mu_wall_s > 0.0 {
            let w = chain.along_string(|l, r| p.w_side * l * r);
            (
                w.iter().map(|w| p.mu_wall * w).collect(),
                w.iter().map(|w| p.mu_wall_s * w).collect(),
            )
        } else {
            (Vec::new(), Vec::new())
        };
        let mut modal = (p.damping_model == DampingModel::Modal)
            .then(|| ModalDamping::new(chain.free_free_modes(), &chain.J, p.zeta_modal));
        if let Some(md) = modal.as_mut() {
            md.set_step(h_int, &chain.J);
        }
        let node_damped = b.iter().any(|&b| b != 0.0);
        let mut fac = Factor::new(n);
        fac.factorize(h_int, &chain.J, &d, &b);
        let mut plant = Plant {
            p: *p,
            J: chain.J,
            k: chain.k,
            d,
            beta,
            b,
            alpha,
            modal,
            wall_c,
            wall_s,
            node_damped,
            h_int,
            fac,
            y: vec![0.0; n],
            w: vec![0.0; n.div_ceil(LANES) * LANES],
            rest: vec![false; n],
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
        let mut m_net = self.element_torque(last - 1);
        if self.node_damped || self.modal.is_some() {
            m_net -= self.end_damping_torque(true);
        }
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

    /// Mass-proportional damping factor `alpha` (1/s): the drag `alpha J_i` of the string's
    /// nodes (design (1.5b)).
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// The damping matrix `C` of the chain's equations of motion (1.4), dense (N.m.s/rad):
    /// the element damping `beta K`, the node damping and the modal damping (design §1.2,
    /// 1.7). The wall friction is not in it.
    pub fn damping_matrix(&self) -> DMatrix<f64> {
        let n = self.J.len();
        let mut C = match &self.modal {
            Some(md) => md.modes.modal_damping(&self.J, md.zeta),
            None => DMatrix::zeros(n, n),
        };
        for (e, &d) in self.d.iter().enumerate() {
            C[(e, e)] += d;
            C[(e + 1, e + 1)] += d;
            C[(e, e + 1)] -= d;
            C[(e + 1, e)] -= d;
        }
        for (i, &b) in self.b.iter().enumerate() {
            C[(i, i)] += b;
        }
        C
    }

    /// The wall friction limits of the nodes, sliding and static (N.m), design (1.17); all 0
    /// without wall contact.
    pub fn wall_limits(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.J.len();
        if self.wall_c.is_empty() {
            (vec![0.0; n], vec![0.0; n])
        } else {
            (self.wall_c.clone(), self.wall_s.clone())
        }
    }

    /// The damping torque on the top (`bit = false`) or the bit node that is not in its
    /// element's torque: the node damping (drag and viscous off-bottom torque) and the modal
    /// damping, `(C omega)_i` (N.m); 0 for the default model.
    fn end_damping_torque(&self, bit: bool) -> f64 {
        let i = if bit { self.J.len() - 1 } else { 0 };
        let modal = match &self.modal {
            Some(md) => dot(if bit { &md.c_bit } else { &md.c_top }, &self.omega),
            None => 0.0,
        };
        self.b[i] * self.omega[i] + modal
    }

    /// The string torque on the top node, elastic and damping (N.m), design §8 output `m`.
    fn top_torque(&self) -> f64 {
        if self.node_damped || self.modal.is_some() {
            self.element_torque(0) + self.end_damping_torque(false)
        } else {
            self.element_torque(0)
        }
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
            self.fac.factorize(dt, &self.J, &self.d, &self.b);
        }
        if let Some(md) = self.modal.as_mut() {
            if md.dt != dt {
                md.set_step(dt, &self.J);
            }
        }
        macro_rules! run {
            ($N:literal, $W:literal, $M:literal) => {
                for _ in 0..n as u64 {
                    self.step::<$N, $W, $M>(dt, m_1R, e_half, e_full);
                }
            };
        }
        match (
            self.node_damped,
            !self.wall_c.is_empty(),
            self.modal.is_some(),
        ) {
            (false, false, false) => run!(false, false, false),
            (true, false, false) => run!(true, false, false),
            (false, true, false) => run!(false, true, false),
            (true, true, false) => run!(true, true, false),
            (false, false, true) => run!(false, false, true),
            (true, false, true) => run!(true, false, true),
            (false, true, true) => run!(false, true, true),
            (true, true, true) => run!(true, true, true),
        }
    }

    /// One internal step `dt` (drift-kick-drift with trapezoidal damping, module comment),
    /// with the factors of `J + dt/2 D` for this `dt` in `self.fac`. `NODE`: node damping
    /// (design (1.5b), (1.18)) in the kick; `WALL`: the wall friction (1.19) of each node
    /// after its kick; `MODAL`: the modal decay `E` (1.14a) between the first half drift and
    /// the kick. Without them this is the step of the default model.
    #[inline]
    fn step<const NODE: bool, const WALL: bool, const MODAL: bool>(
        &mut self,
        dt: f64,
        m_1R: f64,
        e_half: f64,
        e_full: f64,
    ) {
        // design §1.3: exact lag; the kick uses the mid-step torque
        let m_mid = m_1R + (self.m_1 - m_1R) * e_half;
        self.m_1 = m_1R + (self.m_1 - m_1R) * e_full;
        let last = self.J.len() - 1;
        let hh = 0.5 * dt;
        // design §1.3: delivered torque at the speed at the start of the step
        let mut ext = self.p.k_T
            * delivered_torque(
                m_mid,
                self.omega[0],
                self.p.M_max_drive,
                self.p.P_brake / self.p.k_T,
            );
        if MODAL {
            // first half drift, then the exact decay of the modal damping (design (1.14a));
            // design (1.19): the nodes at rest at the start of the step hold by static friction
            for ((t, w), r) in self.theta.iter_mut().zip(&self.omega).zip(&mut self.rest) {
                *t += hh * w;
                if WALL {
                    *r = *w == 0.0;
                }
            }
            if let Some(md) = &self.modal {
                md.apply(&mut self.omega, &mut self.w);
            }
        }
        let theta = &mut self.theta[..=last];
        let omega = &mut self.omega[..=last];
        let y = &mut self.y[..=last];
        let rest = &mut self.rest[..=last];
        let (g, a, c) = (
            &self.fac.g[..=last],
            &self.fac.a[..=last],
            &self.fac.c[..=last],
        );
        let k = &self.k[..last];
        let d = &self.d[..last];
        let b = &self.b[..=last];
        let (J, F_c, F_s) = (&self.J[..], &self.wall_c[..], &self.wall_s[..]);
        // design (1.19): backward-Euler wall friction of node j from its speed after the kick
        let wall = |j: usize, w: f64, rest: &[bool]| {
            let F = if rest[j] { F_s[j] } else { F_c[j] };
            wall_step(w, J[j], dt, F)
        };
        // forward pass: first half drift, element torques r_i, forward elimination
        // y_i = g_i r_i + a_i y_(i-1). The recurrence is latency-bound, so it is taken two
        // nodes per link of its dependency chain:
        // y_(i+1) = g_(i+1) r_(i+1) + a_(i+1) g_i r_i + aa_(i+1) y_(i-1)
        let (aa, cc) = (&self.fac.aa[..=last], &self.fac.cc[..=last]);
        let mut tau_above = 0.0;
        let mut y_above = 0.0;
        if !MODAL {
            if WALL {
                rest[0] = omega[0] == 0.0;
            }
            theta[0] += hh * omega[0];
        }
        let mut i = 0;
        while i + 1 < last {
            if !MODAL {
                if WALL {
                    rest[i + 1] = omega[i + 1] == 0.0;
                    rest[i + 2] = omega[i + 2] == 0.0;
                }
                theta[i + 1] += hh * omega[i + 1];
                theta[i + 2] += hh * omega[i + 2];
            }
            // element torque: elastic at mid-step angles, damping at old speeds (design §1.2);
            // the implicit half of the damping is in the factors
            let tau0 = k[i] * (theta[i] - theta[i + 1]) + d[i] * (omega[i] - omega[i + 1]);
            let tau1 =
                k[i + 1] * (theta[i + 1] - theta[i + 2]) + d[i + 1] * (omega[i + 1] - omega[i + 2]);
            let mut r0 = tau_above - tau0 + ext;
            let mut r1 = tau0 - tau1;
            if NODE {
                r0 -= b[i] * omega[i];
                r1 -= b[i + 1] * omega[i + 1];
            }
            let t0 = g[i] * r0;
            let t1 = g[i + 1] * r1;
            y[i] = t0 + a[i] * y_above;
            y_above = (t1 + a[i + 1] * t0) + aa[i + 1] * y_above;
            y[i + 1] = y_above;
            tau_above = tau1;
            ext = 0.0;
            i += 2;
        }
        if i < last {
            if !MODAL {
                if WALL {
                    rest[i + 1] = omega[i + 1] == 0.0;
                }
                theta[i + 1] += hh * omega[i + 1];
            }
            let tau = k[i] * (theta[i] - theta[i + 1]) + d[i] * (omega[i] - omega[i + 1]);
            let mut r = tau_above - tau + ext;
            if NODE {
                r -= b[i] * omega[i];
            }
            y_above = g[i] * r + a[i] * y_above;
            y[i] = y_above;
            tau_above = tau;
        }
        // bit node, design §1.4: the eliminated bit row is
        // J_eff (omega_2' - omega_2) = dt (tau_above + d/2 y_above - b_N omega_2 - m_f2)
        let mut m_net = tau_above + 0.5 * d[last - 1] * y_above;
        if NODE {
            m_net -= b[last] * omega[last];
        }
        let bs = bit_step(
            omega[last],
            m_net,
            self.fac.J_eff,
            dt,
            self.M_S,
            self.M_C,
            self.p.omega_str,
        );
        // backward pass: back substitution dv_i = y_i + c_i dv_(i+1), two nodes per link
        // (dv_(i-1) = y_(i-1) + c_(i-1) y_i + cc_(i-1) dv_(i+1)), wall friction, second half
        // drift
        let mut dv = bs.omega_2 - omega[last];
        omega[last] = bs.omega_2;
        theta[last] += hh * omega[last];
        let mut i = last;
        while i >= 2 {
            let (y0, y1) = (y[i - 1], y[i - 2]);
            let dv0 = y0 + c[i - 1] * dv;
            dv = (y1 + c[i - 2] * y0) + cc[i - 2] * dv;
            omega[i - 1] += dv0;
            if WALL {
                omega[i - 1] = wall(i - 1, omega[i - 1], rest);
            }
            theta[i - 1] += hh * omega[i - 1];
            omega[i - 2] += dv;
            if WALL {
                // no wall friction at the top node (F = 0 there): a no-op
                omega[i - 2] = wall(i - 2, omega[i - 2], rest);
            }
            theta[i - 2] += hh * omega[i - 2];
            i -= 2;
        }
        if i == 1 {
            dv = y[0] + c[0] * dv;
            omega[0] += dv;
            theta[0] += hh * omega[0];
        }
        self.m_f2 = bs.m_f2;
        self.bit_stuck = bs.stuck;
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
            m: self.top_torque(),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::Damping;

    #[test]
    fn in_place_decay_operator_is_the_modal_decay() {
        // ModalDamping::set_step (no allocation) against Modes::modal_decay (design (1.14a))
        let zeta = 0.02;
        let p = PlantParams::default().with_damping(Damping::Modal(zeta));
        let mut plant = Plant::new(&p).unwrap();
        let (J, md) = (&plant.J, plant.modal.as_mut().unwrap());
        let n = J.len();
        for dt in [1e-3, 2.5e-4] {
            md.set_step(dt, J);
            let E = md.modes.modal_decay(J, zeta, dt);
            for i in 0..n {
                for j in 0..n {
                    let e = md.E[j * md.n_pad + i];
                    assert!(
                        (e - E[(i, j)]).abs() < 1e-14,
                        "{i} {j}: {e} vs {}",
                        E[(i, j)]
                    );
                }
            }
        }
    }
}
