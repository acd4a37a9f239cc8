//! The lowest motor peak any top could reach after a breakaway (design §11.5): a linear
//! programme over the top-drive speed history, with the string as the plant's own lumped
//! chain.
//!
//! From a state of the plant just after the bit has broken free, the top-drive speed `u(t)`
//! is the decision: piecewise linear (its acceleration `a` held over each step `dt`), within
//! the drive's torque limit through the top inertia (`|J_top a + tau_0| <= M_max`) and the
//! convex envelope of its braking power limit (`M u >= -P_brake`, which is not convex: the
//! chord from `(P_brake / M_max, -M_max)` to `(U_HI omega_R, -P_brake / (U_HI omega_R))`).
//! The string below the top is the plant's chain with the top node moving as prescribed: its
//! fixed-top modes up to a frequency (design §1.2), with the plant's modal damping
//! `zeta_i = beta omega_i / 2`, each discretized exactly for a held input. The bit carries
//! the friction torque `f`. While the top follows the given history (below), the bit does
//! too, and `f` is the friction that history met on the plant. After that `f` is a decision:
//! at a bit speed of at least `omega_min` the Stribeck curve of design §1.4 lies within
//! `[M_C, M_C + (M_S - M_C) exp(-omega_min / omega_str)]`, and that interval is what the
//! programme allows. It asks for the lowest `p` with `u <= p` throughout, under the
//! conditions:
//! - the bit turns at a floor `omega_min` or faster (it does not stick again), the floor
//!   given from a time on;
//! - the top follows a given history for the first steps (the time the breakaway's wave
//!   takes to reach the top: before it, no controller at the top can know of it);
//! - over the last `window` of the horizon the top is within `top_band` of the reference
//!   and the bit within `bit_band` of it (drilling has resumed and settled).
//!
//! The programme knows the whole future after the wave's arrival, and it may pick the
//! friction anywhere in the band. Any controller's motor history that meets the same
//! conditions is one of its candidates (up to the hold of `a` over `dt` and the modes left
//! out), so its peak is at least the programme's `p`: a lower bound. [`achievable_peak`]
//! solves the same programme with the exact braking limit and the exact Stribeck curve,
//! which gives a motor history that exists ([`replay`] plays it on the plant): the lowest
//! peak lies between the two.
//!
//! The band is the loose part: it admits more friction than the curve gives at the bit's
//! actual speed, and more friction slows the bit's overshoot, which is what lowers the peak.
//! That is why the floor applies from the earlier of the wave's arrival and the bit's first
//! maximum on, not from a fixed speed at the start, and why the friction before the arrival
//! is the history's own: with the band from the start and a floor at the breakaway's start
//! speed, the bound lay 10-14 % below the present one on the rigs of
//! `tests/breakaway_bound.rs`, and its history, played on the plant, let the bit stick again.

use crate::coupling::Operator;
use crate::rig::Rig;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
};
use drillstring::plant::chain::{Boundary, Chain};
use drillstring::plant::friction::{friction_levels, slip_magnitude};
use drillstring::plant::{Plant, PlantParams};
use nalgebra::{DMatrix, DVector, Matrix3};

/// The string below a top node whose motion is prescribed, in fixed-top modal coordinates.
#[derive(Clone, Debug)]
pub struct TopDriven {
    /// fixed-top eigenfrequencies (rad/s)
    pub omega: Vec<f64>,
    /// modal damping ratios
    pub zeta: Vec<f64>,
    /// mass-normalized mode shapes, rows node 1..=N, columns modes
    pub phi: DMatrix<f64>,
    /// modal participation of the top's acceleration: modal force per unit `a`
    pub g_a: Vec<f64>,
    /// modal participation of the bit friction torque: modal force per unit `f`
    pub g_f: Vec<f64>,
    /// inertia of the top node (the drive and half the first element), kg.m^2
    pub J_top: f64,
    /// stiffness and damping of the first element
    pub k_0: f64,
    pub d_0: f64,
    /// node inertias below the top, node 1..=N
    J: Vec<f64>,
}

impl TopDriven {
    /// The plant's chain with its top node prescribed, its modes up to `omega_max` (rad/s).
    pub fn new(pp: &PlantParams, omega_max: f64) -> Result<TopDriven, String> {
        let plant = Plant::new(pp)?;
        let chain = Chain::from_params(pp);
        let beta = plant.beta();
        let (A, keep) = chain.normalized_stiffness(Boundary::FixedTop);
        let eig = A.symmetric_eigen();
        let n = keep.len();
        let J: Vec<f64> = keep.iter().map(|&i| chain.J[i]).collect();
        let modes: Vec<usize> = (0..n)
            .filter(|&c| eig.eigenvalues[c].max(0.0).sqrt() <= omega_max)
            .collect();
        let phi = DMatrix::from_fn(n, modes.len(), |r, c| {
            eig.eigenvectors[(r, modes[c])] / J[r].sqrt()
        });
        let omega: Vec<f64> = modes
            .iter()
            .map(|&c| eig.eigenvalues[c].max(0.0).sqrt())
            .collect();
        let zeta = omega.iter().map(|w| 0.5 * beta * w).collect();
        // relative angles psi = theta - theta_0: M psi'' + C psi' + K psi = -M 1 a - e_N f
        let g_a = (0..modes.len())
            .map(|c| -(0..n).map(|r| phi[(r, c)] * J[r]).sum::<f64>())
            .collect();
        let g_f = (0..modes.len()).map(|c| -phi[(n - 1, c)]).collect();
        Ok(TopDriven {
            omega,
            zeta,
            phi,
            g_a,
            g_f,
            J_top: chain.J[0],
            k_0: chain.k[0],
            d_0: beta * chain.k[0],
            J,
        })
    }

    pub fn n_modes(&self) -> usize {
        self.omega.len()
    }

    fn n_nodes(&self) -> usize {
        self.J.len()
    }

    /// Modal state `[q_1, q_1', q_2, q_2', ...]` of the plant's present state.
    pub fn modal_state(&self, plant: &Plant) -> DVector<f64> {
        let (theta, w) = (plant.node_angles(), plant.node_speeds());
        let n = self.n_modes();
        let mut x = DVector::zeros(2 * n);
        for c in 0..n {
            for r in 0..self.n_nodes() {
                let m = self.phi[(r, c)] * self.J[r];
                x[2 * c] += m * (theta[r + 1] - theta[0]);
                x[2 * c + 1] += m * (w[r + 1] - w[0]);
            }
        }
        x
    }

    /// Exact discretization over `dt` of mode `i` with a held unit modal force: the 2x2
    /// transition and the response to the force.
    fn discrete_mode(&self, i: usize, dt: f64) -> ([[f64; 2]; 2], [f64; 2]) {
        let (w, z) = (self.omega[i], self.zeta[i]);
        let M = Matrix3::new(0.0, 1.0, 0.0, -w * w, -2.0 * z * w, 1.0, 0.0, 0.0, 0.0) * dt;
        let E = M.exp();
        (
            [[E[(0, 0)], E[(0, 1)]], [E[(1, 0)], E[(1, 1)]]],
            [E[(0, 2)], E[(1, 2)]],
        )
    }

    /// Bit speed relative to the top, `psi_N'`, as a row over the modal state.
    fn bit_row(&self) -> Vec<(usize, f64)> {
        let N = self.n_nodes();
        (0..self.n_modes())
            .map(|c| (2 * c + 1, self.phi[(N - 1, c)]))
            .collect()
    }

    /// First element's torque `tau_0 = -k_0 psi_1 - d_0 psi_1'` as a row over the modal state.
    fn top_torque_row(&self) -> Vec<(usize, f64)> {
        let n = self.n_modes();
        (0..n)
            .flat_map(|c| {
                let p = self.phi[(0, c)];
                [(2 * c, -self.k_0 * p), (2 * c + 1, -self.d_0 * p)]
            })
            .collect()
    }

    /// Bit speeds (relative to the top) at the steps of `dt` from modal state `x0` under the
    /// top accelerations `a` and bit friction torques `f` (one per step): the model the
    /// programme uses, to check it against the plant.
    pub fn relative_bit_speeds(
        &self,
        x0: &DVector<f64>,
        a: &[f64],
        f: &[f64],
        dt: f64,
    ) -> Vec<f64> {
        let n = self.n_modes();
        let modes: Vec<_> = (0..n).map(|i| self.discrete_mode(i, dt)).collect();
        let bit = self.bit_row();
        let mut x = x0.clone();
        let mut out = Vec::with_capacity(a.len() + 1);
        out.push(bit.iter().map(|&(j, v)| v * x[j]).sum());
        for (&ak, &fk) in a.iter().zip(f) {
            for (i, (Ad, bd)) in modes.iter().enumerate() {
                let F = self.g_a[i] * ak + self.g_f[i] * fk;
                let (q, qd) = (x[2 * i], x[2 * i + 1]);
                x[2 * i] = Ad[0][0] * q + Ad[0][1] * qd + bd[0] * F;
                x[2 * i + 1] = Ad[1][0] * q + Ad[1][1] * qd + bd[1] * F;
            }
            out.push(bit.iter().map(|&(j, v)| v * x[j]).sum());
        }
        out
    }
}

/// Top speeds above `U_HI omega_R` are outside the programme: a motor history with a peak
/// above that is above any bound the programme can return, and the bound on the braking
/// power is the tighter the lower this is.
const U_HI: f64 = 4.0;

/// The programme's conditions (module comment).
#[derive(Clone, Copy, Debug)]
pub struct BoundSpec {
    /// the driller's reference (rad/s)
    pub omega_R: f64,
    /// the slowest bit speed allowed from a time on: `(t, omega_min)` pairs (s, rad/s),
    /// ascending in `t`; before the first, none
    pub floors: [(f64, f64); 2],
    /// bit friction levels `M_S`, `M_C` (N.m) and the Stribeck speed (rad/s)
    pub M_S: f64,
    pub M_C: f64,
    pub omega_str: f64,
    /// shaft torque and braking power limits of the drive (N.m, W)
    pub M_max: f64,
    pub P_brake: f64,
    /// horizon and settled window at its end (s)
    pub horizon: f64,
    pub window: f64,
    /// relative bands of the top and of the bit around `omega_R` in the window
    pub top_band: f64,
    pub bit_band: f64,
    /// lowest top speed allowed (rad/s)
    pub u_floor: f64,
    /// step of the top's held acceleration (s)
    pub dt: f64,
}

impl BoundSpec {
    /// The bit speed floor at time `t` (0 before the first).
    pub fn floor(&self, t: f64) -> f64 {
        self.floors
            .iter()
            .rev()
            .find(|(from, _)| *from <= t)
            .map_or(0.0, |&(_, w)| w)
    }
}

/// The programme's answer: the lowest peak and the top and bit speeds that reach it.
#[derive(Clone, Debug)]
pub struct Bound {
    /// lowest peak of the top speed (rad/s)
    pub peak: f64,
    /// top speeds at the steps
    pub u: Vec<f64>,
    /// bit speeds at the steps
    pub omega_2: Vec<f64>,
    /// drive torques and bit friction torques over the steps
    pub M: Vec<f64>,
    pub f: Vec<f64>,
}

/// Variable layout of the programme: per step `k = 0..=K` the modal state and the top
/// speed, per step `k < K` the top acceleration and the bit friction torque, then `p`.
struct Layout {
    n2: usize,
    K: usize,
}

impl Layout {
    fn x(&self, k: usize, j: usize) -> usize {
        k * (self.n2 + 1) + j
    }
    fn u(&self, k: usize) -> usize {
        k * (self.n2 + 1) + self.n2
    }
    fn a(&self, k: usize) -> usize {
        (self.K + 1) * (self.n2 + 1) + 2 * k
    }
    fn f(&self, k: usize) -> usize {
        self.a(k) + 1
    }
    fn p(&self) -> usize {
        (self.K + 1) * (self.n2 + 1) + 2 * self.K
    }
    fn len(&self) -> usize {
        self.p() + 1
    }
}

/// Rows of `A z + s = b` with `s` in one cone, collected as triplets.
#[derive(Default)]
struct Rows {
    I: Vec<usize>,
    J: Vec<usize>,
    V: Vec<f64>,
    b: Vec<f64>,
}

impl Rows {
    fn push(&mut self, terms: &[(usize, f64)], b: f64) {
        let r = self.b.len();
        for &(j, v) in terms {
            self.I.push(r);
            self.J.push(j);
            self.V.push(v);
        }
        self.b.push(b);
    }
}

/// The history the top follows until the breakaway's wave reaches it: its speeds at the
/// first steps and the bit friction over each of those steps.
#[derive(Clone, Copy, Debug)]
pub struct Prefix<'a> {
    pub u: &'a [f64],
    pub f: &'a [f64],
}

/// Solves the programme from modal state `x0` with the top at speed `u0`, following
/// `prefix`; `braking` and `friction_at` are the linearization points of
/// [`achievable_peak`] (none: the convex relaxation, a lower bound).
pub fn lowest_peak(
    model: &TopDriven,
    x0: &DVector<f64>,
    u0: f64,
    prefix: &Prefix,
    s: &BoundSpec,
    braking: Option<&[(f64, f64)]>,
    friction_at: Option<&[f64]>,
) -> Result<Bound, String> {
    let n = model.n_modes();
    let K = (s.horizon / s.dt).round() as usize;
    let L = Layout { n2: 2 * n, K };
    let modes: Vec<_> = (0..n).map(|i| model.discrete_mode(i, s.dt)).collect();
    let (bit, tau) = (model.bit_row(), model.top_torque_row());
    let mut eq = Rows::default();
    let mut ineq = Rows::default();
    // Per unit: the friction variable in units of M_S, the drive-torque rows in units of
    // M_max, the modal state in units of the string turning at omega_R (velocities in
    // V = omega_R sqrt(sum J), displacements in V / omega_i; x = sx x'). With N.m and raw
    // modal coordinates the interior-point iteration stalled (NumericalError,
    // InsufficientProgress) on some rigs and not on others one rounding of omega_R apart.
    let (F, G) = (s.M_S.max(1.0), s.M_max.max(1.0));
    let V = s.omega_R.abs().max(1e-3) * model.J.iter().sum::<f64>().sqrt();
    let sx: Vec<f64> = (0..2 * n)
        .map(|j| {
            if j % 2 == 0 {
                V / model.omega[j / 2]
            } else {
                V
            }
        })
        .collect();
    let (bit, tau): (Vec<_>, Vec<_>) = (
        bit.iter().map(|&(j, v)| (j, v * sx[j])).collect(),
        tau.iter().map(|&(j, v)| (j, v * sx[j])).collect(),
    );
    for j in 0..2 * n {
        eq.push(&[(L.x(0, j), 1.0)], x0[j] / sx[j]);
    }
    eq.push(&[(L.u(0), 1.0)], u0);
    for (k, &uk) in prefix.u.iter().enumerate().skip(1).take(K) {
        eq.push(&[(L.u(k), 1.0)], uk);
    }
    for k in 0..K {
        for (i, (Ad, bd)) in modes.iter().enumerate() {
            for r in 0..2 {
                let (q, v, row) = (sx[2 * i], sx[2 * i + 1], sx[2 * i + r]);
                eq.push(
                    &[
                        (L.x(k + 1, 2 * i + r), 1.0),
                        (L.x(k, 2 * i), -Ad[r][0] * q / row),
                        (L.x(k, 2 * i + 1), -Ad[r][1] * v / row),
                        (L.a(k), -bd[r] * model.g_a[i] / row),
                        (L.f(k), -bd[r] * model.g_f[i] * F / row),
                    ],
                    0.0,
                );
            }
        }
        eq.push(&[(L.u(k + 1), 1.0), (L.u(k), -1.0), (L.a(k), -s.dt)], 0.0);
        // drive torque J_top a + tau_0 within the limit
        let mut drive: Vec<(usize, f64)> = tau.iter().map(|&(j, v)| (L.x(k, j), v / G)).collect();
        drive.push((L.a(k), model.J_top / G));
        ineq.push(&drive, s.M_max / G);
        let neg: Vec<_> = drive.iter().map(|&(j, v)| (j, -v)).collect();
        ineq.push(&neg, s.M_max / G);
        if let Some(&(u_j, M_j)) = braking.and_then(|b| b.get(k)) {
            // M u >= -P_brake linearized at (u_j, M_j): u_j M + M_j u >= M_j u_j - P_brake
            let mut lin: Vec<_> = drive.iter().map(|&(j, v)| (j, -u_j * v)).collect();
            lin.push((L.u(k), -M_j / G));
            ineq.push(&lin, (s.P_brake - M_j * u_j) / G);
        }
        // braking power: M >= -P_brake / u, outer-bounded by its convex envelope on
        // [0, u_hi], the chord from the knee (P_brake / M_max, -M_max) to u_hi
        let (u_knee, u_hi) = (s.P_brake / s.M_max, U_HI * s.omega_R);
        if u_hi > u_knee {
            let slope = (s.M_max - s.P_brake / u_hi) / (u_hi - u_knee);
            let mut chord = neg.clone();
            chord.push((L.u(k), slope / G));
            ineq.push(&chord, (s.M_max + slope * u_knee) / G);
        }
        if let Some(&f_k) = prefix.f.get(k) {
            // before the wave's arrival the top, and with it the bit, follow the given
            // history: the friction is the one that history met
            eq.push(&[(L.f(k), 1.0)], f_k / F);
            continue;
        }
        if let Some(&w_j) = friction_at.and_then(|w| w.get(k)) {
            // the Stribeck curve phi(w) = M_C + (M_S - M_C) exp(-w / omega_str) at the bit's
            // mean speed over the step, linearized at w_j:
            // f = phi(w_j) + phi'(w_j) ((w_k + w_(k+1)) / 2 - w_j)
            let w_j = w_j.max(0.0);
            let phi = slip_magnitude(w_j, s.M_S, s.M_C, s.omega_str);
            let slope = -(phi - s.M_C) / s.omega_str;
            let mut row: Vec<(usize, f64)> = vec![(L.f(k), 1.0)];
            for kk in [k, k + 1] {
                row.extend(bit.iter().map(|&(j, v)| (L.x(kk, j), -0.5 * slope * v / F)));
                row.push((L.u(kk), -0.5 * slope / F));
            }
            eq.push(&row, (phi - slope * w_j) / F);
        }
        let f_hi = slip_magnitude(s.floor(k as f64 * s.dt), s.M_S, s.M_C, s.omega_str);
        ineq.push(&[(L.f(k), 1.0)], f_hi / F);
        ineq.push(&[(L.f(k), -1.0)], -s.M_C / F);
    }
    let K_w = ((s.window / s.dt).round() as usize).min(K);
    for k in 0..=K {
        ineq.push(&[(L.u(k), 1.0), (L.p(), -1.0)], 0.0);
        ineq.push(&[(L.u(k), -1.0)], -s.u_floor);
        ineq.push(&[(L.u(k), 1.0)], U_HI * s.omega_R);
        // bit speed u + psi_N' at or above the floor
        let mut b: Vec<(usize, f64)> = bit.iter().map(|&(j, v)| (L.x(k, j), -v)).collect();
        b.push((L.u(k), -1.0));
        if k > 0 {
            ineq.push(&b, -s.floor(k as f64 * s.dt));
        }
        if k >= K - K_w {
            ineq.push(&[(L.u(k), 1.0)], (1.0 + s.top_band) * s.omega_R);
            ineq.push(&[(L.u(k), -1.0)], -(1.0 - s.top_band) * s.omega_R);
            ineq.push(&b, -(1.0 - s.bit_band) * s.omega_R);
            let pos: Vec<_> = b.iter().map(|&(j, v)| (j, -v)).collect();
            ineq.push(&pos, (1.0 + s.bit_band) * s.omega_R);
        }
    }
    let (m_eq, m_in) = (eq.b.len(), ineq.b.len());
    let mut I = eq.I;
    I.extend(ineq.I.iter().map(|r| r + m_eq));
    let mut J = eq.J;
    J.extend(ineq.J);
    let mut V = eq.V;
    V.extend(ineq.V);
    let mut b = eq.b;
    b.extend(ineq.b);
    let nv = L.len();
    let A = CscMatrix::new_from_triplets(m_eq + m_in, nv, I, J, V);
    let P = CscMatrix::zeros((nv, nv));
    let mut q = vec![0.0; nv];
    q[L.p()] = 1.0;
    let cones = [ZeroConeT(m_eq), NonnegativeConeT(m_in)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .tol_gap_abs(1e-6)
        .tol_gap_rel(1e-6)
        .tol_feas(1e-7)
        .build()
        .map_err(|e| format!("{e:?}"))?;
    let mut solver =
        DefaultSolver::new(&P, &q, &A, &b, &cones, settings).map_err(|e| format!("{e:?}"))?;
    solver.solve();
    let sol = &solver.solution;
    // an interior-point run that stalls at a small gap still has a dual-feasible point,
    // whose objective bounds the optimum from below (weak duality)
    let gap = (sol.obj_val - sol.obj_val_dual).abs() / sol.obj_val.abs().max(1.0);
    let stalled = sol.status == SolverStatus::NumericalError && gap < 1e-3 && sol.r_dual < 1e-6;
    if !(matches!(
        sol.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) || stalled)
    {
        return Err(format!("breakaway bound: solver status {:?}", sol.status));
    }
    let z = &solver.solution.x;
    let u: Vec<f64> = (0..=K).map(|k| z[L.u(k)]).collect();
    let omega_2 = (0..=K)
        .map(|k| u[k] + bit.iter().map(|&(j, v)| v * z[L.x(k, j)]).sum::<f64>())
        .collect();
    let M = (0..K)
        .map(|k| model.J_top * z[L.a(k)] + tau.iter().map(|&(j, v)| v * z[L.x(k, j)]).sum::<f64>())
        .collect();
    let f = (0..K).map(|k| z[L.f(k)] * F).collect();
    Ok(Bound {
        M,
        f,
        // weak duality: the dual objective is below the programme's optimum
        peak: solver.solution.obj_val.min(solver.solution.obj_val_dual),
        u,
        omega_2,
    })
}

/// The same programme with the braking power bounded exactly (`M u >= -P_brake` at every
/// step) instead of by its convex envelope, and the friction on the Stribeck curve at the
/// bit's mean speed over each step instead of in the band: both are linearized at the
/// previous solution (the friction's point moving half way to it each time), up to
/// `iterations` times, until no step brakes more than 1 % above the limit and the friction
/// is within 1 % of `M_S - M_C` of the curve. Not a bound: a top history that meets every
/// condition with the real braking limit and friction, so its peak is at or above the
/// lowest such peak.
pub fn achievable_peak(
    model: &TopDriven,
    x0: &DVector<f64>,
    u0: f64,
    prefix: &Prefix,
    s: &BoundSpec,
    iterations: usize,
) -> Result<Bound, String> {
    let mut b = lowest_peak(model, x0, u0, prefix, s, None, None)?;
    let mean = |w: &[f64]| -> Vec<f64> { w.windows(2).map(|p| 0.5 * (p[0] + p[1])).collect() };
    let mut w_lin = mean(&b.omega_2);
    for _ in 0..iterations {
        let worst =
            b.M.iter()
                .zip(&b.u)
                .map(|(M, u)| -M * u)
                .fold(f64::NEG_INFINITY, f64::max);
        let w_now = mean(&b.omega_2);
        let f_err =
            b.f.iter()
                .zip(&w_now)
                .map(|(&f, &w)| (f - slip_magnitude(w.max(0.0), s.M_S, s.M_C, s.omega_str)).abs())
                .fold(0.0, f64::max);
        if worst <= 1.01 * s.P_brake && f_err <= 0.01 * (s.M_S - s.M_C) {
            return Ok(b);
        }
        let lin: Vec<(f64, f64)> = b.u.iter().zip(&b.M).map(|(&u, &M)| (u, M)).collect();
        // the friction's linearization point moves half way to the last bit speeds
        for (l, w) in w_lin.iter_mut().zip(&w_now) {
            *l = 0.5 * (*l + w);
        }
        b = lowest_peak(model, x0, u0, prefix, s, Some(&lin), Some(&w_lin))?;
    }
    Err("achievable peak: braking power or friction not met after the iterations".into())
}

/// How [`compare`] runs.
#[derive(Clone, Copy, Debug)]
pub struct CompareOptions {
    /// the longest wait for the last breakaway and for the settling after it (s)
    pub max_settle: f64,
    /// the programme's step (s) and the highest mode it keeps (rad/s)
    pub dt: f64,
    pub omega_modes: f64,
    /// solve for the history with the exact braking limit and friction too
    /// ([`achievable_peak`]), and replay it on the plant ([`replay`])
    pub achievable: bool,
    /// the bit's margin the bound asks for (over the reference); the controller's own when
    /// `None`
    pub margin: Option<f64>,
    /// the slowest top speed the programme may use (over the reference): 0 lets it brake
    /// to rest
    pub u_floor: f64,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            max_settle: 60.0,
            dt: 0.05,
            omega_modes: 30.0,
            achievable: false,
            margin: None,
            u_floor: 0.0,
        }
    }
}

/// A controller's breakaway on a [`Rig`] against the programme's bound from the same state.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// the breakaway's start time: the bit at `START_SHARE` of the reference (s)
    pub t_1: f64,
    /// the controller's motor peak, the slowest bit speed from the earlier of the wave's
    /// arrival and the bit's first maximum on, and the time it needs to settle (over the
    /// reference; s)
    pub peak: f64,
    pub margin: f64,
    pub settle: f64,
    /// the programme's lower bound and, when asked for, the peak of the history with the exact
    /// braking limit and friction (over the reference)
    pub bound: f64,
    pub achievable: Option<f64>,
    /// largest difference between the plant's bit speed and the programme's model driven
    /// by the controller's own top speed and friction (rad/s)
    pub model_error: f64,
    /// the programme's step (s) and, at its steps from `t_1`, the controller's top and bit
    /// speeds and the exact history's (when asked for; rad/s)
    pub dt: f64,
    pub loop_history: (Vec<f64>, Vec<f64>),
    pub achievable_history: Option<(Vec<f64>, Vec<f64>)>,
    /// the exact history replayed on the plant itself ([`replay`])
    pub replayed: Option<Replay>,
}

/// A programme's top history replayed on the plant: the plant's motor made to follow it by
/// a computed-torque loop, with the plant's own friction, all its modes and its drive.
#[derive(Clone, Debug)]
pub struct Replay {
    /// the plant's motor peak, its bit's slowest speed from the instant the programme's
    /// floor applies on (`s.floors[1]`) and the largest bit speed deviation from the
    /// reference over the settled window (over the reference)
    pub peak: f64,
    pub margin: f64,
    pub window_bit: f64,
    /// the largest difference between the plant's motor speed and the history (rad/s)
    pub top_error: f64,
    /// the largest difference between the plant's bit speed and the programme's (rad/s)
    pub bit_error: f64,
}

/// Replays the top history `b` (the programme's steps of `s.dt`) on `plant` from its
/// present state under `WoB` (t), at the plant's step `h`: the command is the torque that
/// gives the history's acceleration against the string's torque at the top, plus a speed
/// feedback with a time constant of 4 `T_sigma` (at least two steps), over `k_T`.
pub fn replay(mut plant: Plant, WoB: f64, h: f64, b: &Bound, s: &BoundSpec) -> Replay {
    let p = *plant.params();
    let tau = (4.0 * p.T_sigma).max(2.0 * h);
    let K = b.u.len() - 1;
    let per = ((s.dt / h).round() as usize).max(1);
    let (mut top_error, mut w2) = (0.0f64, vec![plant.outputs().omega_2]);
    let mut peak = plant.outputs().omega_1;
    for k in 0..K {
        let a = (b.u[k + 1] - b.u[k]) / s.dt;
        for j in 0..per {
            let y = plant.outputs();
            let u_ref = b.u[k] + a * (j as f64 * h);
            top_error = top_error.max((y.omega_1 - u_ref).abs());
            let M = p.J_1 * (a + (u_ref - y.omega_1) / tau) + y.m;
            plant.set_inputs(M / p.k_T, WoB);
            plant.advance(h);
            peak = peak.max(plant.outputs().omega_1);
        }
        w2.push(plant.outputs().omega_2);
    }
    let k_from = ((s.floors[1].0 / s.dt).round() as usize).min(K);
    let margin = w2[k_from..].iter().copied().fold(f64::INFINITY, f64::min);
    let K_w = ((s.window / s.dt).round() as usize).min(K);
    let window_bit = w2[K - K_w..]
        .iter()
        .map(|w| (w / s.omega_R - 1.0).abs())
        .fold(0.0, f64::max);
    let bit_error = w2
        .iter()
        .zip(&b.omega_2)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    Replay {
        peak: peak / s.omega_R,
        margin: margin / s.omega_R,
        window_bit,
        top_error,
        bit_error,
    }
}

/// The breakaway starts, for the programme, when the bit turns at this share of the
/// reference: early enough that the wave has not reached the top, late enough that the
/// bit's speed is above the Stribeck region's steep part.
pub const START_SHARE: f64 = 0.3;

/// The last breakaway of `rig` under `op(t)` between `t_from` and `t_end` (s): its time and
/// the rig at the sample the bit first turned. A bit that sticks again after a breakaway
/// breaks away again later, and the last one is the one drilling resumes from.
pub fn last_breakaway(
    mut rig: Rig,
    op: impl Fn(f64) -> Operator,
    t_from: f64,
    t_end: f64,
) -> Option<(f64, Rig)> {
    let (mut t, mut was_stuck, mut last) = (0.0, false, None);
    while t < t_end {
        let (y, _) = rig.step(&op(t));
        t += rig.h;
        if t > t_from && was_stuck && !y.bit_stuck {
            last = Some((t, rig.clone()));
        }
        was_stuck = y.bit_stuck;
    }
    last
}

/// Runs `rig` under the driller `op(t)` (s) to its last breakaway between `t_from` and
/// `t_from + max_settle` ([`last_breakaway`]), then on until it settles (at most
/// `max_settle` s after it), and compares its motor peak with the
/// lowest peak of any top that keeps the bit at least as far from sticking (the same
/// margin), settles within the same time and acts only after the breakaway's wave reached
/// the top. `dt` is the programme's step, `omega_modes` the highest mode it keeps.
pub fn compare(
    rig: Rig,
    op: impl Fn(f64) -> Operator,
    t_from: f64,
    o: &CompareOptions,
) -> Result<Comparison, String> {
    let CompareOptions {
        max_settle,
        dt,
        omega_modes,
        achievable,
        margin: margin_asked,
        u_floor,
    } = *o;
    let pp = *rig.plant.params();
    let model = TopDriven::new(&pp, omega_modes)?;
    let Omega_02 = rig.plant.natural_frequencies().Omega_02;
    let period = 2.0 * std::f64::consts::PI / Omega_02;
    let (mut t, mut rig) =
        last_breakaway(rig, &op, t_from, t_from + max_settle).ok_or("no breakaway")?;
    // from the breakaway on to the bit at START_SHARE of the reference
    let omega_R = op(t).omega_R_op;
    while rig.plant.outputs().omega_2 < START_SHARE * omega_R {
        if t > t_from + 2.0 * max_settle {
            return Err("the bit does not speed up after the breakaway".into());
        }
        rig.step(&op(t));
        t += rig.h;
    }
    let t_1 = t;
    let plant_1 = rig.plant.clone();
    let x0 = model.modal_state(&rig.plant);
    let y0 = rig.plant.outputs();
    let every = ((dt / rig.h).round() as usize).max(1);
    let dt = every as f64 * rig.h;
    let n_w = (period / dt).round() as usize;
    let (mut u, mut w2, mut m, mut f) = (vec![y0.omega_1], vec![y0.omega_2], vec![y0.m], vec![]);
    let (mut f_sum, mut settled) = (0.0, None);
    let in_band = |v: &[f64], band: f64| v.iter().all(|x| (x / omega_R - 1.0).abs() <= band);
    for j in 1..=(max_settle / rig.h) as usize {
        rig.step(&op(t));
        t += rig.h;
        let y = rig.plant.outputs();
        f_sum += y.m_f2;
        if j % every == 0 {
            u.push(y.omega_1);
            w2.push(y.omega_2);
            m.push(y.m);
            f.push(f_sum / every as f64);
            f_sum = 0.0;
            let k = u.len() - 1;
            if k > n_w && in_band(&u[k - n_w..], TOP_BAND) && in_band(&w2[k - n_w..], BIT_BAND) {
                settled = Some(k);
                break;
            }
        }
    }
    let K = settled.ok_or("the controller does not settle after the breakaway")?;
    // the wave's arrival at the top, the bit's first maximum, and the margin from the
    // earlier of the two on
    let (M_S, M_C) = friction_levels(op(t_1).WoB, pp.mu_s, pp.mu_c, pp.r_bit);
    let k_arr = (0..=K)
        .find(|&k| m[k] < m[0] - ARRIVAL_SHARE * (M_S - M_C))
        .unwrap_or(0);
    let k_max = (1..=K).find(|&k| w2[k] < w2[k - 1]).unwrap_or(K);
    let k_from = k_arr.min(k_max);
    let margin = w2[k_from..=K].iter().copied().fold(f64::INFINITY, f64::min);
    let floor = margin_asked.map_or(margin, |m| m * omega_R);
    let rise = w2[..k_from.max(1)]
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let a: Vec<f64> = u.windows(2).map(|p| (p[1] - p[0]) / dt).collect();
    let rel = model.relative_bit_speeds(&x0, &a, &f, dt);
    let model_error = (0..=K)
        .map(|k| (u[k] + rel[k] - w2[k]).abs())
        .fold(0.0, f64::max);
    let spec = BoundSpec {
        omega_R,
        // a loop whose bit sticks again or reverses is no candidate: the bound is then for
        // a top that keeps the bit turning forward
        floors: [
            (0.0, rise.min(floor).max(0.0)),
            (k_from as f64 * dt, floor.max(0.0)),
        ],
        M_S,
        M_C,
        omega_str: pp.omega_str,
        M_max: pp.k_T * pp.M_max_drive,
        P_brake: pp.P_brake,
        horizon: K as f64 * dt,
        window: n_w as f64 * dt,
        top_band: TOP_BAND,
        bit_band: BIT_BAND,
        u_floor: u_floor * omega_R,
        dt,
    };
    let prefix = Prefix {
        u: &u[..=k_arr],
        f: &f[..k_arr],
    };
    let bound = lowest_peak(&model, &x0, y0.omega_1, &prefix, &spec, None, None)?.peak;
    let exact = if achievable {
        Some(achievable_peak(
            &model, &x0, y0.omega_1, &prefix, &spec, 40,
        )?)
    } else {
        None
    };
    let replayed = exact
        .as_ref()
        .map(|b| replay(plant_1, op(t_1).WoB, rig.h, b, &spec));
    Ok(Comparison {
        replayed,
        t_1,
        peak: u[..=K].iter().copied().fold(0.0, f64::max) / omega_R,
        margin: margin / omega_R,
        settle: K as f64 * dt,
        bound: bound / omega_R,
        achievable: exact.as_ref().map(|b| b.peak / omega_R),
        model_error,
        dt,
        loop_history: (u[..=K].to_vec(), w2[..=K].to_vec()),
        achievable_history: exact.map(|b| (b.u, b.omega_2)),
    })
}

/// The settled window's bands (relative to the reference): the top and the bit.
pub const TOP_BAND: f64 = 0.05;
pub const BIT_BAND: f64 = 0.1;

/// The breakaway's wave has reached the top when the string torque there has fallen by this
/// share of `M_S - M_C`.
const ARRIVAL_SHARE: f64 = 0.05;
