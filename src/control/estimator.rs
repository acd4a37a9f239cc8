//! Drill-string torque estimator: 3rd-order Luenberger observer with a ramp disturbance
//! model (SPEC 5), damping-optimum gains, exact zero-order-hold discretization.
//!
//! Continuous design (SPEC 5), with `e = omega_1 - omega_1_hat`:
//! ```text
//! domega_1_hat/dt = (m_1 - m_hat)/J_1 + K_1e e
//! dm_hat/dt       = mdot_hat - K_2e e
//! dmdot_hat/dt    = -K_3e e
//! ```
//! Discrete execution: `x(k+1) = Phi x(k) + Gamma [m_1(k), omega_1(k)]` with
//! `Phi = exp(A T)`, `Gamma = int_0^T exp(A t) dt B` (inputs held over the sample), both from
//! one matrix exponential of the augmented matrix `[[A, B], [0, 0]] T`, computed once at
//! construction / retune. `step` is allocation-free (fixed-size nalgebra types).

use nalgebra::{Matrix3, Matrix3x2, SMatrix, Vector2, Vector3};

/// Observer gains (SPEC 5) and the equivalent time constant they were designed for.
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

/// Damping-optimum estimator gains (SPEC 5): error polynomial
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
    // SPEC 5: T_eo = 1/(r_EM Omega_0), never below 4 T
    let T_eo = (1.0 / (r_EM * Omega_0)).max(4.0 * T);
    Ok(EstimatorGains {
        K_1e: 1.0 / (D_3o * D_2o * T_eo),
        K_2e: J_1 / (D_3o * D_2o * D_2o * T_eo * T_eo),
        K_3e: J_1 / (D_3o * D_2o * D_2o * T_eo.powi(3)),
        T_eo,
    })
}

/// Continuous observer matrices: state `[omega_1_hat, m_hat, mdot_hat]`, input
/// `[m_1, omega_1]` (SPEC 5).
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

/// The sampled torque estimator (SPEC 5).
#[derive(Clone, Debug, PartialEq)]
pub struct TorqueEstimator {
    J_1: f64,
    T: f64,
    gains: EstimatorGains,
    Phi: Matrix3<f64>,
    Gamma: Matrix3x2<f64>,
    /// `[omega_1_hat, m_hat, mdot_hat]`
    x: Vector3<f64>,
}

impl TorqueEstimator {
    /// Builds the estimator for motor inertia `J_1` and sample time `T`, state zero.
    pub fn new(J_1: f64, gains: EstimatorGains, T: f64) -> Result<Self, String> {
        if !(J_1.is_finite() && J_1 > 0.0 && T.is_finite() && T > 0.0) {
            return Err(format!(
                "estimator: need J_1 > 0 and T > 0 (got {J_1}, {T})"
            ));
        }
        let mut e = TorqueEstimator {
            J_1,
            T,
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
        let (A, B) = continuous_matrices(J_1, &gains);
        let (Phi, Gamma) = zoh(J_1, &A, &B, self.T);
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
        for T in [0.001, 0.005, 0.01] {
            let g = default_gains(T);
            let mut est = TorqueEstimator::new(J_1, g, T).unwrap();
            let (A, _) = continuous_matrices(J_1, &g);
            let M_0 = 2.0e4;
            let omega_0 = 6.0;
            est.reset(omega_0, 0.0);
            // continuous plant J_1 domega_1/dt = m_1 - m, m = M_0 from t = 0, m_1 held (ZOH)
            let (mut omega_1, n_sub) = (omega_0, 50);
            let (mut worst, mut peak, mut worst2) = (0.0_f64, 0.0_f64, 0.0_f64);
            let n = (1.0 / T) as usize; // 1 s, several T_eo
            for k in 0..n {
                let t = k as f64 * T;
                let e_analytic = (A * t).exp()[(1, 1)] * M_0;
                let e_shift = (A * (t - T / 2.0).max(0.0)).exp()[(1, 1)] * M_0;
                worst2 = worst2.max((M_0 - est.m_hat() - e_shift).abs());
                let e = M_0 - est.m_hat();
                worst = worst.max((e - e_analytic).abs());
                peak = peak.max(e.abs());
                // a drive torque the observer must not mistake for string torque
                let m_1 = 5.0e3 * (3.0 * t).sin();
                est.step(omega_1, m_1); // omega_1 sampled at t_k, m_1 held over the sample
                let h = T / n_sub as f64;
                for _ in 0..n_sub {
                    omega_1 += h * (m_1 - M_0) / J_1; // exact for piecewise-constant torque
                }
            }
            eprintln!(
                "T = {T}: max |e - e_analytic| = {:.3} % of M_0, shifted {:.3} %",
                100.0 * worst / M_0,
                100.0 * worst2 / M_0
            );
            // Sampling omega_1 and holding it over the sample delays it by T/2 relative to
            // the ZOH assumption; against the error response delayed by T/2 the sampled
            // estimator agrees to well under 1 %, and the undelayed one within T/(2 T_eo)-ish.
            assert!(
                worst2 < 0.01 * M_0,
                "T = {T}: deviation from delayed response {worst2}"
            );
            assert!(worst < 0.1 * M_0, "T = {T}: deviation {worst}");
            assert!(peak <= 1.0001 * M_0);
            // residual: the same T/2 effect on the varying drive torque, ~ T dm_1/dt
            let e_end = M_0 - est.m_hat();
            assert!(e_end.abs() < 1e-2 * M_0, "not converged: {e_end}");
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
            let (Phi, Gamma) = est.discrete();
            // the estimator alone: discrete eigenvalues inside the unit circle
            let r_est = Phi
                .complex_eigenvalues()
                .iter()
                .map(|l| l.norm())
                .fold(0.0, f64::max);
            let (A, B) = continuous_matrices(J_1, &eg);
            let (Phi_eu, Gamma_eu) = (Matrix3::identity() + A * T, B * T);
            let r = |avg: bool| {
                (
                    loop_radius(&m, T_sigma, T, &g, Phi, Gamma, avg),
                    loop_radius(&m, T_sigma, T, &g, &Phi_eu, &Gamma_eu, avg),
                )
            };
            let ((zoh_s, eul_s), (zoh_a, eul_a)) = (r(false), r(true));
            eprintln!(
                "T = {:>2.0} ms: K_m = {:.2}, T_eo = {:.4}, |z| estimator {r_est:.4}; loop \
                 |z|max with sampled m_1(k): ZOH {zoh_s:.5}, Euler {eul_s:.5}; with \
                 interval-average torque: ZOH {zoh_a:.5}, Euler {eul_a:.5}",
                T * 1e3,
                g.K_m,
                eg.T_eo
            );
            assert!(r_est < 1.0);
            // the controller's feed (interval average of the lagged torque): stable 1..20 ms
            assert!(zoh_a < 1.0, "T = {T}: unstable ZOH loop ({zoh_a})");
            if T <= 0.01 {
                // the SPEC 5 setting (sampled torque): ZOH stable, forward Euler is not
                assert!(zoh_s < 1.0, "T = {T}: unstable ZOH loop ({zoh_s})");
            }
            if T == 0.01 {
                assert!(eul_s > 1.0, "forward Euler unexpectedly stable ({eul_s})");
            }
        }
    }
}
