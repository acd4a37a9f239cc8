//! Drill-string torque estimator: 3rd-order Luenberger observer with a ramp disturbance
//! model (design §5), damping-optimum gains, exact zero-order-hold discretization.
//!
//! Continuous design (design §5), with `e = omega_1 - omega_1_hat`:
//! ```text
//! domega_1_hat/dt = (m_1 - m_hat)/J_1 + K_1e e
//! dm_hat/dt       = mdot_hat - K_2e e
//! dmdot_hat/dt    = -K_3e e
//! ```
//! Discrete execution: `x(k+1) = Phi x(k) + Gamma [m_1(k), omega_1(k)]`, `Phi`, `Gamma`
//! computed once at construction / retune from exact ZOH models (matrix exponential of the
//! augmented matrix `[[A, B], [0, 0]] T`), see [`Discretization`] for the two variants
//! (default: exact ZOH plant model with pole-mapped gains). `step` is allocation-free
//! (fixed-size nalgebra types).

use nalgebra::{Matrix3, Matrix3x2, SMatrix, Vector2, Vector3};

/// Observer gains (design §5) and the equivalent time constant they were designed for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorGains {
    /// speed gain (1/s)
    pub K_1e: f64,
    /// torque gain (N.m/rad)
    pub K_2e: f64,
    /// torque-derivative gain (N.m/(s.rad))
    pub K_3e: f64,
    /// estimator equivalent time constant `T_eo` (s)
    pub T_eo: f64,
}

/// Damping-optimum estimator gains (design §5): error polynomial
/// `s^3 + K_1e s^2 + (K_2e/J_1) s + K_3e/J_1` with `T_eo = 1/(r_EM Omega_0)`, never below
/// `4 T`, and `K_1e = 1/(D_3o D_2o T_eo)`, `K_2e = J_1/(D_3o D_2o^2 T_eo^2)`,
/// `K_3e = J_1/(D_3o D_2o^2 T_eo^3)`.
pub fn tune_estimator(
    J_1: f64,
    Omega_0: f64,
    r_EM: f64,
    D_2o: f64,
    D_3o: f64,
    T: f64,
) -> Result<EstimatorGains, String> {
    for (name, v) in [("J_1", J_1), ("Omega_0", Omega_0), ("r_EM", r_EM), ("T", T)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!(
                "estimator: {name} must be finite and > 0 (got {v})"
            ));
        }
    }
    for (name, v) in [("D_2o", D_2o), ("D_3o", D_3o)] {
        if !(v.is_finite() && v > 0.0 && v < 1.0) {
            return Err(format!("estimator: {name} must be in (0, 1) (got {v})"));
        }
    }
    // design §5: T_eo = 1/(r_EM Omega_0), never below 4 T
    let T_eo = (1.0 / (r_EM * Omega_0)).max(4.0 * T);
    Ok(EstimatorGains {
        K_1e: 1.0 / (D_3o * D_2o * T_eo),
        K_2e: J_1 / (D_3o * D_2o * D_2o * T_eo * T_eo),
        K_3e: J_1 / (D_3o * D_2o * D_2o * T_eo.powi(3)),
        T_eo,
    })
}

/// Continuous observer matrices: state `[omega_1_hat, m_hat, mdot_hat]`, input
/// `[m_1, omega_1]` (design §5).
pub fn continuous_matrices(J_1: f64, g: &EstimatorGains) -> (Matrix3<f64>, Matrix3x2<f64>) {
    #[rustfmt::skip]
    let A = Matrix3::new(
        -g.K_1e, -1.0 / J_1, 0.0,
         g.K_2e,  0.0,       1.0,
         g.K_3e,  0.0,       0.0,
    );
    #[rustfmt::skip]
    let B = Matrix3x2::new(
        1.0 / J_1,  g.K_1e,
        0.0,       -g.K_2e,
        0.0,       -g.K_3e,
    );
    (A, B)
}

/// Exact ZOH discretization `(Phi, Gamma)` of `dx/dt = A x + B u` at sample time `T`
/// (augmented-matrix exponential). The torque states are scaled by `1/J_1` before the
/// exponential (a similarity transform, exact in theory) so that the matrix entries are of
/// comparable size and the Pade approximation keeps full relative accuracy.
pub fn zoh(
    J_1: f64,
    A: &Matrix3<f64>,
    B: &Matrix3x2<f64>,
    T: f64,
) -> (Matrix3<f64>, Matrix3x2<f64>) {
    // scaling of [omega_1_hat, m_hat, mdot_hat, m_1, omega_1]
    let s = [1.0, 1.0 / J_1, 1.0 / J_1, 1.0 / J_1, 1.0];
    let mut M = SMatrix::<f64, 5, 5>::zeros();
    for i in 0..3 {
        for j in 0..3 {
            M[(i, j)] = s[i] * A[(i, j)] / s[j] * T;
        }
        for j in 0..2 {
            M[(i, 3 + j)] = s[i] * B[(i, j)] / s[3 + j] * T;
        }
    }
    let E = M.exp();
    let mut Phi = Matrix3::zeros();
    let mut Gamma = Matrix3x2::zeros();
    for i in 0..3 {
        for j in 0..3 {
            Phi[(i, j)] = E[(i, j)] / s[i] * s[j];
        }
        for j in 0..2 {
            Gamma[(i, j)] = E[(i, 3 + j)] / s[i] * s[3 + j];
        }
    }
    (Phi, Gamma)
}

/// How the continuous observer of design §5 is turned into a sampled one. Both use the exact
/// ZOH model (matrix exponential, augmented matrix for the input matrix).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Discretization {
    /// Default. Exact ZOH model of the estimator's plant (rigid `J_1`, ramp disturbance,
    /// input `m_1`) in prediction form `x(k+1) = Phi_p x(k) + Gamma_p m_1(k) +
    /// L (omega_1(k) - omega_1_hat(k))`, with `L` placed (Ackermann) so that the discrete
    /// error poles are `exp(lambda_i T)` of the continuous damping-optimum error polynomial.
    /// The error dynamics at the samples have exactly the design poles, and the drive
    /// torque (known to the model over the whole sample) never enters the error.
    PoleMapped,
    /// ZOH of the continuous observer (5.1)-(5.3) of design §5 with `omega_1` as a held input.
    /// Holding `omega_1` delays it by `T/2` against the model, so a fast change of the drive
    /// torque leaks into `m_hat` (~ `T/2 dm_1/dt`); kept for comparison in the tests.
    ZohObserver,
}

/// `(Phi, Gamma)` of [`Discretization::PoleMapped`].
pub fn pole_mapped(
    J_1: f64,
    g: &EstimatorGains,
    T: f64,
) -> Result<(Matrix3<f64>, Matrix3x2<f64>), String> {
    // estimator plant: domega_1/dt = (m_1 - m)/J_1, dm/dt = mdot, dmdot/dt = 0
    #[rustfmt::skip]
    let Ap = Matrix3::new(
        0.0, -1.0 / J_1, 0.0,
        0.0,  0.0,       1.0,
        0.0,  0.0,       0.0,
    );
    let mut Bp = Matrix3x2::zeros();
    Bp[(0, 0)] = 1.0 / J_1;
    let (Phi_p, Gamma_p) = zoh(J_1, &Ap, &Bp, T);
    // desired discrete error polynomial det(zI - exp(A_e T)) = z^3 + p2 z^2 + p1 z + p0
    let (A_e, _) = continuous_matrices(J_1, g);
    let (E, _) = zoh(J_1, &A_e, &Matrix3x2::zeros(), T);
    let tr = E.trace();
    let (p2, p1, p0) = (-tr, 0.5 * (tr * tr - (E * E).trace()), -E.determinant());
    // Ackermann in scaled coordinates z = S x, S = diag(1, T/J_1, T^2/J_1) (entries O(1))
    let S = Matrix3::from_diagonal(&Vector3::new(1.0, T / J_1, T * T / J_1));
    let S_inv = Matrix3::from_diagonal(&Vector3::new(1.0, J_1 / T, J_1 / (T * T)));
    let F = S * Phi_p * S_inv;
    let C = nalgebra::RowVector3::new(1.0, 0.0, 0.0);
    let O = Matrix3::from_rows(&[C, C * F, C * F * F]);
    let O_inv = O
        .try_inverse()
        .ok_or("estimator: observability matrix is singular")?;
    let pF = F * F * F + F * F * p2 + F * p1 + Matrix3::identity() * p0;
    let L = S_inv * (pF * O_inv * Vector3::new(0.0, 0.0, 1.0));
    let Phi = Phi_p - L * C;
    let mut Gamma = Matrix3x2::zeros();
    Gamma.set_column(0, &Gamma_p.column(0));
    Gamma.set_column(1, &L);
    Ok((Phi, Gamma))
}

/// The sampled torque estimator (design §5).
#[derive(Clone, Debug, PartialEq)]
pub struct TorqueEstimator {
    J_1: f64,
    T: f64,
    method: Discretization,
    gains: EstimatorGains,
    Phi: Matrix3<f64>,
    Gamma: Matrix3x2<f64>,
    /// `[omega_1_hat, m_hat, mdot_hat]`
    x: Vector3<f64>,
}

impl TorqueEstimator {
    /// Builds the estimator for motor inertia `J_1` and sample time `T`, state zero,
    /// discretized by [`Discretization::PoleMapped`].
    pub fn new(J_1: f64, gains: EstimatorGains, T: f64) -> Result<Self, String> {
        Self::with_discretization(J_1, gains, T, Discretization::PoleMapped)
    }

    pub fn with_discretization(
        J_1: f64,
        gains: EstimatorGains,
        T: f64,
        method: Discretization,
    ) -> Result<Self, String> {
        if !(J_1.is_finite() && J_1 > 0.0 && T.is_finite() && T > 0.0) {
            return Err(format!(
                "estimator: need J_1 > 0 and T > 0 (got {J_1}, {T})"
            ));
        }
        let mut e = TorqueEstimator {
            J_1,
            T,
            method,
            gains,
            Phi: Matrix3::identity(),
            Gamma: Matrix3x2::zeros(),
            x: Vector3::zeros(),
        };
        e.retune(J_1, gains)?;
        Ok(e)
    }

    /// New gains (and/or `J_1`); the state is kept, so `m_hat` is continuous.
    pub fn retune(&mut self, J_1: f64, gains: EstimatorGains) -> Result<(), String> {
        let ok = [gains.K_1e, gains.K_2e, gains.K_3e, gains.T_eo]
            .iter()
            .all(|v| v.is_finite() && *v > 0.0);
        if !ok || !J_1.is_finite() || J_1 <= 0.0 {
            return Err(format!("estimator: invalid gains {gains:?} or J_1 {J_1}"));
        }
        let (Phi, Gamma) = match self.method {
            Discretization::PoleMapped => pole_mapped(J_1, &gains, self.T)?,
            Discretization::ZohObserver => {
                let (A, B) = continuous_matrices(J_1, &gains);
                zoh(J_1, &A, &B, self.T)
            }
        };
        if !(Phi.iter().chain(Gamma.iter()).all(|v| v.is_finite())) {
            return Err("estimator: discretization is not finite".into());
        }
        self.J_1 = J_1;
        self.gains = gains;
        self.Phi = Phi;
        self.Gamma = Gamma;
        Ok(())
    }

    /// One sample: advances the state with `omega_1(k)` and the motor torque `m_1` held
    /// over `[kT, (k+1)T)`; returns the new `m_hat((k+1)T)`.
    pub fn step(&mut self, omega_1: f64, m_1: f64) -> f64 {
        self.x = self.Phi * self.x + self.Gamma * Vector2::new(m_1, omega_1);
        self.x[1]
    }

    /// Bumpless (re)initialization: `omega_1_hat = omega_1`, `m_hat` given, `mdot_hat = 0`.
    pub fn reset(&mut self, omega_1: f64, m_hat: f64) {
        self.x = Vector3::new(omega_1, m_hat, 0.0);
    }

    /// Estimated drill-string torque `m_hat` (N.m).
    pub fn m_hat(&self) -> f64 {
        self.x[1]
    }
    /// Estimated motor speed `omega_1_hat` (rad/s).
    pub fn omega_1_hat(&self) -> f64 {
        self.x[0]
    }
    /// Estimated torque rate (N.m/s).
    pub fn mdot_hat(&self) -> f64 {
        self.x[2]
    }
    pub fn gains(&self) -> &EstimatorGains {
        &self.gains
    }
    pub fn T(&self) -> f64 {
        self.T
    }
    /// The discrete matrices `(Phi, Gamma)`.
    pub fn discrete(&self) -> (&Matrix3<f64>, &Matrix3x2<f64>) {
        (&self.Phi, &self.Gamma)
    }
    /// Full state `[omega_1_hat, m_hat, mdot_hat]` (for state serialization).
    pub fn state(&self) -> [f64; 3] {
        [self.x[0], self.x[1], self.x[2]]
    }
    pub fn set_state(&mut self, x: [f64; 3]) {
        self.x = Vector3::from(x);
    }
}

/// In a state layout: `[omega_1_hat, m_hat, mdot_hat]` (gains and matrices are derived).
impl crate::codec::Scalars for TorqueEstimator {
    const N: usize = 3;
    fn put(&self, out: &mut Vec<f64>) {
        out.extend_from_slice(&self.state());
    }
    fn take(&mut self, v: &[f64]) -> Result<(), String> {
        self.x = Vector3::new(v[0], v[1], v[2]);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::design::TwoMass;
    use crate::control::tuning::{tune_pi_m, DampingRatios, PiGains};
    use crate::geometry::Geometry;
    use std::ops::AddAssign;

    const J_1: f64 = 3000.0;

    fn default_gains(T: f64) -> EstimatorGains {
        let m = TwoMass::from_geometry(&Geometry::default(), J_1);
        tune_estimator(J_1, m.Omega_0(), 8.0, 0.5, 0.5, T).unwrap()
    }

    #[test]
    fn gains_give_the_design_polynomial() {
        let g = default_gains(0.005);
        // error polynomial s^3 + a2 s^2 + a1 s + a0: T_eo = a1/a0, D_2o, D_3o
        let (a2, a1, a0) = (g.K_1e, g.K_2e / J_1, g.K_3e / J_1);
        assert!((a1 / a0 - g.T_eo).abs() < 1e-12 * g.T_eo);
        assert!((a2 * a0 / (a1 * a1) - 0.5).abs() < 1e-12);
        assert!((a1 / (a2 * a2) - 0.5).abs() < 1e-12);
        // T_eo never below 4 T
        let slow = tune_estimator(J_1, 10.0, 8.0, 0.5, 0.5, 0.02).unwrap();
        assert_eq!(slow.T_eo, 0.08);
        // the A matrix has that characteristic polynomial (error dynamics = A)
        let (A, _) = continuous_matrices(J_1, &g);
        let ev = A.complex_eigenvalues();
        let p: nalgebra::Complex<f64> = ev.iter().map(|l| -*l).product();
        // (unbalanced Schur on a matrix with entries 1/J_1 .. K_3e: ~1e-8 relative)
        assert!((p.re / a0 - 1.0).abs() < 1e-6, "{ev:?} {p} {a0}");
        assert!((-ev.iter().map(|l| l.re).sum::<f64>() / a2 - 1.0).abs() < 1e-6);
        assert!(tune_estimator(J_1, 1.0, 8.0, 1.5, 0.5, 0.005)
            .unwrap_err()
            .contains("D_2o"));
    }

    #[test]
    fn zoh_matches_fine_integration_of_the_continuous_observer() {
        let g = default_gains(0.01);
        let (A, B) = continuous_matrices(J_1, &g);
        let (Phi, Gamma) = zoh(J_1, &A, &B, 0.01);
        // RK4 with 1000 sub-steps over one sample from x0 with constant u
        let x0 = Vector3::new(2.0, 1.0e4, -3.0e3);
        let u = Vector2::new(2.0e4, 2.5);
        let f = |x: &Vector3<f64>| A * x + B * u;
        let (mut x, h) = (x0, 1e-5);
        for _ in 0..1000 {
            let k1 = f(&x);
            let k2 = f(&(x + k1 * (h / 2.0)));
            let k3 = f(&(x + k2 * (h / 2.0)));
            let k4 = f(&(x + k3 * h));
            x += (k1 + 2.0 * k2 + 2.0 * k3 + k4) * (h / 6.0);
        }
        let xd = Phi * x0 + Gamma * u;
        for i in 0..3 {
            assert!(
                (xd[i] - x[i]).abs() < 1e-9 * (1.0 + x[i].abs()),
                "{xd} vs {x}"
            );
        }
    }

    /// Step in the true string torque on a rigid inertia `J_1`: the sampled estimator's
    /// error follows the analytic error response `[0 1 0] exp(A_e t) [0, M_0, 0]`.
    #[test]
    fn error_response_to_torque_step_matches_error_polynomial() {
        for method in [Discretization::PoleMapped, Discretization::ZohObserver] {
            for T in [0.001, 0.005, 0.01, 0.02] {
                let g = default_gains(T);
                let mut est = TorqueEstimator::with_discretization(J_1, g, T, method).unwrap();
                let (A, _) = continuous_matrices(J_1, &g);
                let M_0 = 2.0e4;
                let omega_0 = 6.0;
                est.reset(omega_0, 0.0);
                // continuous plant J_1 domega_1/dt = m_1 - m, m = M_0 from t = 0, m_1 held
                let (mut omega_1, n_sub) = (omega_0, 50);
                let (mut worst, mut worst_shift) = (0.0_f64, 0.0_f64);
                let n = (2.0 / T) as usize; // 2 s, ~15 T_eo
                for k in 0..n {
                    let t = k as f64 * T;
                    let e = M_0 - est.m_hat();
                    let e_analytic = (A * t).exp()[(1, 1)] * M_0;
                    let e_shift = (A * (t - T / 2.0).max(0.0)).exp()[(1, 1)] * M_0;
                    worst = worst.max((e - e_analytic).abs());
                    worst_shift = worst_shift.max((e - e_shift).abs());
                    // a drive torque the observer must not mistake for string torque
                    let m_1 = 5.0e3 * (3.0 * t).sin() + if k % 40 < 20 { 1.0e4 } else { 0.0 };
                    est.step(omega_1, m_1); // omega_1 sampled at t_k, m_1 held
                    let h = T / n_sub as f64;
                    for _ in 0..n_sub {
                        omega_1 += h * (m_1 - M_0) / J_1; // exact for held torque
                    }
                }
                let e_end = M_0 - est.m_hat();
                eprintln!(
                    "{method:?} T = {:>2.0} ms (T_eo = {:.3} s): max |e - e_analytic| = \
                     {:.3} % of M_0, against the T/2-delayed response {:.3} %, final {:.2e} %",
                    T * 1e3,
                    g.T_eo,
                    100.0 * worst / M_0,
                    100.0 * worst_shift / M_0,
                    100.0 * e_end / M_0
                );
                match method {
                    // exact design poles, drive torque fully rejected; only the numerator of
                    // the sampled error response differs, by O(T/T_eo): ~0.65 T/T_eo
                    // (2.5 % at the default 5 ms)
                    Discretization::PoleMapped => {
                        assert!(worst < 0.8 * T / g.T_eo * M_0, "T = {T}: deviation {worst}");
                        assert!(
                            T > 0.005 || worst < 0.03 * M_0,
                            "T = {T}: deviation {worst}"
                        );
                        assert!(e_end.abs() < 1e-5 * M_0, "not converged: {e_end}");
                    }
                    // holding omega_1 delays it by T/2 and lets the drive torque leak into m_hat
                    Discretization::ZohObserver => {
                        assert!(worst < 1.0 * T / g.T_eo * M_0, "T = {T}: {worst}");
                    }
                }
            }
        }
    }

    #[test]
    fn pole_mapped_discretization_has_the_design_poles() {
        for T in [0.001, 0.005, 0.02] {
            let g = default_gains(T);
            let est = TorqueEstimator::new(J_1, g, T).unwrap();
            let (A, _) = continuous_matrices(J_1, &g);
            let mut want: Vec<_> = A
                .complex_eigenvalues()
                .iter()
                .map(|l| (l * T).exp())
                .collect();
            let mut got: Vec<_> = est
                .discrete()
                .0
                .complex_eigenvalues()
                .iter()
                .copied()
                .collect();
            let key = |z: &nalgebra::Complex<f64>| (z.im * 1e6).round() as i64;
            want.sort_by_key(key);
            got.sort_by_key(key);
            for (a, b) in want.iter().zip(&got) {
                assert!((a - b).norm() < 1e-6, "T = {T}: {want:?} vs {got:?}");
            }
        }
    }

    /// ZOH discretization of the two-mass plant `[omega_1, omega_2, dalpha, m_1]` with the
    /// `T_sigma` lag and input `m_1R` (test helper).
    fn plant_zoh(m: &TwoMass, T_sigma: f64, T: f64) -> (SMatrix<f64, 4, 4>, SMatrix<f64, 4, 1>) {
        let mut M = SMatrix::<f64, 5, 5>::zeros();
        M[(0, 2)] = -m.c / m.J_1;
        M[(0, 3)] = 1.0 / m.J_1;
        M[(1, 2)] = m.c / m.J_2;
        M[(2, 0)] = 1.0;
        M[(2, 1)] = -1.0;
        M[(3, 3)] = -1.0 / T_sigma;
        M[(3, 4)] = 1.0 / T_sigma;
        let E = (M * T).exp();
        (
            E.fixed_view::<4, 4>(0, 0).into(),
            E.fixed_view::<4, 1>(0, 4).into(),
        )
    }

    /// Spectral radius of the sampled loop: plant (exact ZOH), PI_m (forward-rectangle
    /// integrator), estimator `(Phi, Gamma)` fed with `omega_1(k)` and a motor torque.
    fn loop_radius(
        m: &TwoMass,
        T_sigma: f64,
        T: f64,
        g: &PiGains,
        Phi: &Matrix3<f64>,
        Gamma: &Matrix3x2<f64>,
        interval_average: bool,
    ) -> f64 {
        let (Pp, Gp) = plant_zoh(m, T_sigma, T);
        // z = [omega_1, omega_2, dalpha, m_1, x_I, omega_1_hat, m_hat, mdot_hat]
        let mut u = SMatrix::<f64, 1, 8>::zeros(); // m_1R = -K_R omega_1 + x_I - K_m m_hat
        u[0] = -g.K_R;
        u[4] = 1.0;
        u[6] = -g.K_m;
        let mut F = SMatrix::<f64, 8, 8>::zeros();
        F.fixed_view_mut::<4, 4>(0, 0).copy_from(&Pp);
        let Gu = Gp * u;
        F.fixed_view_mut::<4, 8>(0, 0).add_assign(&Gu);
        F[(4, 4)] = 1.0;
        F[(4, 0)] = -g.K_R * T / g.T_I;
        F.fixed_view_mut::<3, 3>(5, 5).copy_from(Phi);
        // torque input of the estimator: the interval average of the lagged torque,
        // a_avg m_1(k) + (1 - a_avg) m_1R(k), as the controller feeds it
        // (or the sampled m_1(k) held over the sample when `interval_average` is false)
        let a_avg = if interval_average {
            T_sigma / T * (1.0 - (-T / T_sigma).exp())
        } else {
            1.0
        };
        let mut m_in = u * (1.0 - a_avg);
        m_in[3] += a_avg;
        for i in 0..3 {
            for j in 0..8 {
                F[(5 + i, j)] += Gamma[(i, 0)] * m_in[j];
            }
            F[(5 + i, 0)] += Gamma[(i, 1)];
        }
        F.complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max)
    }

    #[test]
    fn sampled_loop_stability_zoh_vs_forward_euler() {
        // c of the default rig, J_2 chosen so that the tuning gives K_m ~ 20
        let base = TwoMass::from_geometry(&Geometry::default(), J_1);
        let m = TwoMass {
            J_2: 2.0 * J_1 / 21.0,
            ..base
        };
        let T_sigma = 0.01;
        for T in [0.001, 0.002, 0.005, 0.01, 0.02] {
            let g = tune_pi_m(&m, T_sigma + T / 2.0, &DampingRatios::default()).unwrap();
            assert!((g.K_m - 20.0).abs() < 1.0, "K_m = {}", g.K_m);
            let eg = tune_estimator(J_1, m.Omega_0(), 8.0, 0.5, 0.5, T).unwrap();
            let est = TorqueEstimator::new(J_1, eg, T).unwrap();
            let zo = TorqueEstimator::with_discretization(J_1, eg, T, Discretization::ZohObserver)
                .unwrap();
            let (A, B) = continuous_matrices(J_1, &eg);
            let (Phi_eu, Gamma_eu) = (Matrix3::identity() + A * T, B * T);
            let r_est = est
                .discrete()
                .0
                .complex_eigenvalues()
                .iter()
                .map(|l| l.norm())
                .fold(0.0, f64::max);
            let r = |(Phi, Gamma): (&Matrix3<f64>, &Matrix3x2<f64>), avg: bool| {
                loop_radius(&m, T_sigma, T, &g, Phi, Gamma, avg)
            };
            let (pm_a, pm_s) = (r(est.discrete(), true), r(est.discrete(), false));
            let (zo_a, zo_s) = (r(zo.discrete(), true), r(zo.discrete(), false));
            let (eu_a, eu_s) = (
                r((&Phi_eu, &Gamma_eu), true),
                r((&Phi_eu, &Gamma_eu), false),
            );
            eprintln!(
                "T = {:>2.0} ms, K_m = {:.2}, |z| estimator {r_est:.4}; loop |z|max \
                 [interval-average torque / sampled m_1(k)]: pole-mapped {pm_a:.5}/{pm_s:.5}, \
                 ZOH observer {zo_a:.5}/{zo_s:.5}, forward Euler {eu_a:.5}/{eu_s:.5}",
                T * 1e3,
                g.K_m,
            );
            assert!(r_est < 1.0);
            // the controller's configuration: stable over 1..20 ms
            assert!(pm_a < 1.0, "T = {T}: unstable loop ({pm_a})");
            assert!(zo_a < 1.0, "T = {T}: unstable loop ({zo_a})");
            if T <= 0.01 {
                // the design §5 setting (sampled torque, ZOH of the continuous observer): ZOH
                // stable ... (the pole-mapped variant relies on the interval-average torque
                // and is not meant for the sampled one: it goes unstable from 5 ms)
                assert!(zo_s < 1.0, "T = {T}: {zo_s}");
            }
            if T == 0.01 {
                // ... and forward Euler is not
                assert!(eu_s > 1.0, "forward Euler unexpectedly stable ({eu_s})");
            }
        }
    }
}
