//! Damping-optimum tuning of the PI speed controller with torque feedback (design §4) and the
//! two baseline tunings (design §9). Pure functions: plant parameters and D's in, gains out.
//!
//! Continuous-time design only; the sampled execution lives in `pi_controller.rs`.

use super::design::TwoMass;
use nalgebra::Matrix5;

/// Requested damping-optimum characteristic ratios `D_2, D_3, D_4` (design §4; optimum 0.5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DampingRatios {
    pub D_2: f64,
    pub D_3: f64,
    pub D_4: f64,
}

impl Default for DampingRatios {
    fn default() -> Self {
        DampingRatios {
            D_2: 0.5,
            D_3: 0.5,
            D_4: 0.5,
        }
    }
}

/// Gains of `m_1R = K_R (1 + 1/(T_I s)) (omega_R - omega_1) - K_m m_hat` (design §3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PiGains {
    /// proportional gain (N.m.s/rad)
    pub K_R: f64,
    /// integral time constant (s)
    pub T_I: f64,
    /// torque-feedback gain (-)
    pub K_m: f64,
}

impl PiGains {
    /// Rejects gains the sampled controller cannot run (non-finite, `K_R <= 0`, `T_I <= 0`).
    pub fn validate(&self) -> Result<(), String> {
        if !(self.K_R.is_finite() && self.K_R > 0.0) {
            return Err(format!(
                "gains: K_R must be finite and > 0 (got {})",
                self.K_R
            ));
        }
        if !(self.T_I.is_finite() && self.T_I > 0.0) {
            return Err(format!(
                "gains: T_I must be finite and > 0 (got {})",
                self.T_I
            ));
        }
        if !(self.K_m.is_finite() && self.K_m > -1.0) {
            return Err(format!(
                "gains: K_m must be finite and > -1 (got {})",
                self.K_m
            ));
        }
        Ok(())
    }
}

fn check_ratios(D: &DampingRatios) -> Result<(), String> {
    for (name, v) in [("D_2", D.D_2), ("D_3", D.D_3), ("D_4", D.D_4)] {
        if !(v.is_finite() && v > 0.0 && v < 1.0) {
            return Err(format!(
                "damping optimum: {name} must be in (0, 1) (got {v})"
            ));
        }
    }
    Ok(())
}

/// Characteristic polynomial `A(s) = sum a_i s^i` of the loop of design §2-3 (two-mass plant,
/// torque lag `T_sigma`, PI + ideal torque feedback `K_m m`), coefficients `[a_0, .., a_5]`.
/// design §4.2 gives it for `d = 0`; the `d` terms here follow from the same derivation
/// (`c -> c + d s` in the string impedance).
pub fn closed_loop_polynomial(model: &TwoMass, T_sigma: f64, gains: &PiGains) -> [f64; 6] {
    let TwoMass { J_1, J_2, c, d } = *model;
    let PiGains { K_R, T_I, K_m } = *gains;
    let J = J_1 + J_2;
    [
        // design §4: a0 = K_R c
        K_R * c,
        // a1 = K_R T_I c (+ K_R d)
        K_R * (T_I * c + d),
        // a2 = T_I c (J_1 + (1+K_m) J_2) + K_R J_2 (+ K_R T_I d)
        T_I * c * (J_1 + (1.0 + K_m) * J_2) + K_R * (J_2 + T_I * d),
        // a3 = T_I (K_R J_2 + T_sigma c (J_1 + J_2)) (+ T_I d (J_1 + (1+K_m) J_2))
        T_I * (K_R * J_2 + T_sigma * c * J) + T_I * d * (J_1 + (1.0 + K_m) * J_2),
        // a4 = J_1 J_2 T_I (+ T_I T_sigma (J_1 + J_2) d)
        J_1 * J_2 * T_I + T_I * T_sigma * J * d,
        // a5 = J_1 J_2 T_I T_sigma
        J_1 * J_2 * T_I * T_sigma,
    ]
}

/// Equivalent time constant and characteristic ratios of a polynomial (design §4):
/// returns `(T_e, [D_2, D_3, D_4, D_5])` with `T_e = a_1/a_0`, `D_i = a_i a_(i-2)/a_(i-1)^2`.
pub fn characteristic_ratios(a: &[f64; 6]) -> (f64, [f64; 4]) {
    let D = |i: usize| a[i] * a[i - 2] / (a[i - 1] * a[i - 1]);
    (a[1] / a[0], [D(2), D(3), D(4), D(5)])
}

/// Linear closed-loop state matrix of the loop of [`closed_loop_polynomial`], states
/// `[omega_1, omega_2, dalpha, m_1, x_I]` (`x_I` the integral part in N.m), for eigenvalue
/// checks. Its characteristic polynomial is `A(s)/a_5`. Needs `T_sigma > 0`.
pub fn closed_loop_matrix(model: &TwoMass, T_sigma: f64, gains: &PiGains) -> Matrix5<f64> {
    let TwoMass { J_1, J_2, c, d } = *model;
    let PiGains { K_R, T_I, K_m } = *gains;
    // m = c dalpha + d (omega_1 - omega_2);  m_1R = -K_R omega_1 + x_I - K_m m (omega_R = 0)
    let m = [d, -d, c, 0.0, 0.0];
    let mut A = Matrix5::zeros();
    for j in 0..5 {
        // J_1 domega_1/dt = m_1 - m
        A[(0, j)] = -m[j] / J_1;
        // J_2 domega_2/dt = m
        A[(1, j)] = m[j] / J_2;
        // T_sigma dm_1/dt = -m_1 + m_1R
        A[(3, j)] = -K_m * m[j] / T_sigma;
    }
    A[(0, 3)] += 1.0 / J_1;
    A[(2, 0)] = 1.0;
    A[(2, 1)] = -1.0;
    A[(3, 0)] += -K_R / T_sigma;
    A[(3, 3)] += -1.0 / T_sigma;
    A[(3, 4)] += 1.0 / T_sigma;
    // dx_I/dt = (K_R/T_I) (omega_R - omega_1)
    A[(4, 0)] = -K_R / T_I;
    A
}

/// Closed form of design §4 for `T_sigma -> 0`:
/// `T_I = 1/(Omega_02 D_2 sqrt(D_3))`, `K_R = J_1 Omega_02/(D_4 sqrt(D_3))`,
/// `1 + K_m = (J_1/J_2) ((1 - D_2 D_3 - D_3 D_4)/(D_3 D_4))`.
///
/// The `- D_3 D_4` term comes from the `J_1` in `a_2` (design §4.3, (4.9); the form without
/// it, `(1 - D_2 D_3)/(D_4 D_3)`, contradicts the all-0.5 value `K_m = 2 J_1/J_2 - 1`, design
/// §12); the tests check the D's.
pub fn tune_pi_m_closed_form(model: &TwoMass, D: &DampingRatios) -> Result<PiGains, String> {
    model.validate()?;
    check_ratios(D)?;
    let DampingRatios { D_2, D_3, D_4 } = *D;
    let w = model.Omega_02();
    let q = (model.J_1 / model.J_2) * (1.0 - D_2 * D_3 - D_3 * D_4) / (D_3 * D_4);
    if q <= 0.0 {
        return Err(format!(
            "damping optimum: D_2 = {D_2}, D_3 = {D_3}, D_4 = {D_4} need 1 + K_m <= 0 \
             (require D_3 (D_2 + D_4) < 1)"
        ));
    }
    Ok(PiGains {
        K_R: model.J_1 * w / (D_4 * D_3.sqrt()),
        T_I: 1.0 / (w * D_2 * D_3.sqrt()),
        K_m: q - 1.0,
    })
}

/// Exact damping-optimum tuning of the PI_m loop for `T_sigma >= 0` (design §4, `d = 0`).
///
/// Method. Scale time by `Omega_02` and write `y = Omega_02 T_I`, `k = K_R/(J_1 Omega_02)`,
/// `s' = Omega_02 T_sigma (1 + r_M)`, `P = J_1/J_2`, `q = 1 + K_m`. The normalized
/// coefficients are `a_0 = k`, `a_1 = k y`, `a_2 = y (1 + q/P) + k`, `a_3 = y (k + s')`,
/// `a_4 = y`. `a_2` is free through `q`, so the three conditions reduce to
/// `D_2: a_2 = D_2 k y^2`, then `D_3` and `D_4` give `k + s' = 1/(D_2 D_3 D_4 y)` and
/// ```text
///   g(y) = s' D_2^3 D_3^2 D_4 y^3 - D_2^2 D_3 y^2 + 1 = 0
/// ```
/// a cubic in `y`. `g(0) = 1`, `g` falls until `y* = 2/(3 s' D_2 D_3 D_4)`; the smallest
/// positive root (the one that tends to the closed form `1/(D_2 sqrt(D_3))` as
/// `T_sigma -> 0`) lies in `[1/(D_2 sqrt(D_3)), y*]` and exists iff `g(y*) <= 0`, i.e.
/// `s' <= 2/(3 D_4 sqrt(3 D_3))` (1.089 at all 0.5). It is found by bisection (g monotone
/// there), then `k`, `q` follow and the D's are verified on the polynomial.
/// The string damping `d` of the model is ignored by the design (design §4 sets `d = 0`).
pub fn tune_pi_m(model: &TwoMass, T_sigma: f64, D: &DampingRatios) -> Result<PiGains, String> {
    model.validate()?;
    check_ratios(D)?;
    if !(T_sigma.is_finite() && T_sigma >= 0.0) {
        return Err(format!(
            "damping optimum: T_sigma must be >= 0 (got {T_sigma})"
        ));
    }
    let DampingRatios { D_2, D_3, D_4 } = *D;
    let w = model.Omega_02();
    let P = model.J_1 / model.J_2;
    let s = w * T_sigma * (1.0 + model.r_M());
    let y0 = 1.0 / (D_2 * D_3.sqrt());
    let y = if s == 0.0 {
        y0
    } else {
        let A = s * D_2.powi(3) * D_3 * D_3 * D_4;
        let B = D_2 * D_2 * D_3;
        let g = |y: f64| (A * y - B) * y * y + 1.0;
        let y_star = 2.0 * B / (3.0 * A);
        if g(y_star) > 0.0 {
            let s_max = 2.0 / (3.0 * D_4 * (3.0 * D_3).sqrt());
            return Err(format!(
                "damping optimum: no positive solution for T_sigma = {T_sigma} s: need \
                 Omega_02 T_sigma (1 + J_2/J_1) <= {s_max:.4} (got {s:.4}); reduce T_sigma \
                 or relax D_4/D_3"
            ));
        }
        // g(y0) = s' A' y0^3 > 0 and g(y*) <= 0, g decreasing on [y0, y*]
        let (mut lo, mut hi) = (y0, y_star);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if g(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-15 * hi {
                break;
            }
        }
        0.5 * (lo + hi)
    };
    let k = 1.0 / (D_2 * D_3 * D_4 * y) - s;
    let q = P * (D_2 * k * y - k / y - 1.0);
    if k.is_nan() || k <= 0.0 {
        return Err(format!(
            "damping optimum: K_R <= 0 for T_sigma = {T_sigma} s (no admissible root)"
        ));
    }
    if q.is_nan() || q <= 0.0 {
        return Err(format!(
            "damping optimum: D_2 = {D_2}, D_3 = {D_3}, D_4 = {D_4} need 1 + K_m = {q:.4} <= 0 \
             (require roughly D_3 (D_2 + D_4) < 1)"
        ));
    }
    let gains = PiGains {
        K_R: k * model.J_1 * w,
        T_I: y / w,
        K_m: q - 1.0,
    };
    // verify the three conditions on the polynomial actually used (d = 0)
    let a = closed_loop_polynomial(&TwoMass { d: 0.0, ..*model }, T_sigma, &gains);
    let (_, Ds) = characteristic_ratios(&a);
    for (i, (got, want)) in Ds.iter().zip([D_2, D_3, D_4]).enumerate() {
        if (got - want).abs().is_nan() || (got - want).abs() > 1e-9 {
            return Err(format!(
                "damping optimum: verification failed, D_{} = {got} instead of {want}",
                i + 2
            ));
        }
    }
    Ok(gains)
}

/// Mode 0 baseline: the stiff speed loop of today's rigs (pure PI, `K_m = 0`).
///
/// Damping optimum of the rigid motor loop `1/(J_1 s (1 + T_sigma s))` with PI
/// (`A(s) = T_sigma T_I J_1 s^3 + T_I J_1 s^2 + K_R T_I s + K_R`):
/// `D_3 = T_sigma K_R/J_1`, `D_2 = J_1/(K_R T_I)`, hence `K_R = D_3 J_1/T_sigma`,
/// `T_I = T_sigma/(D_2 D_3)` (at 0.5: `K_R = J_1/(2 T_sigma)`, `T_I = 4 T_sigma`, the
/// symmetric optimum). The inertia is `J_1`, not `J_1 + J_2`: at this loop's crossover
/// (~`1/(4 T_sigma)`, tens of rad/s) the string is a soft spring far above `Omega_0`, so the
/// motor sees only its own inertia. The top is then nearly clamped and the fixed-top string
/// mode `Omega_02` is left practically undamped, which is the point of the baseline.
pub fn tune_stiff_pi(J_1: f64, T_sigma: f64, D_2: f64, D_3: f64) -> Result<PiGains, String> {
    if !(J_1.is_finite() && J_1 > 0.0) {
        return Err(format!("stiff PI: J_1 must be > 0 (got {J_1})"));
    }
    if !(T_sigma.is_finite() && T_sigma > 0.0) {
        return Err(format!(
            "stiff PI: T_sigma (+ T/2) must be > 0 (got {T_sigma})"
        ));
    }
    check_ratios(&DampingRatios { D_2, D_3, D_4: 0.5 })?;
    Ok(PiGains {
        K_R: D_3 * J_1 / T_sigma,
        T_I: T_sigma / (D_2 * D_3),
        K_m: 0.0,
    })
}

/// Mode 2 baseline: industrial "soft speed" PI (design §9). Proportional gain equal to the
/// drill pipe's characteristic impedance `K_R = Z = I_p sqrt(G rho)` (the top absorbs the
/// torsional wave), integral gain such that the integrator "spring" cancels the top-drive
/// inertia at the string's first fixed-top mode: `K_R/T_I = J_1 Omega^2`; `K_m = 0`.
pub fn tune_soft_speed(Z: f64, J_1: f64, Omega: f64) -> Result<PiGains, String> {
    for (name, v) in [("Z", Z), ("J_1", J_1), ("Omega", Omega)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("soft speed: {name} must be > 0 (got {v})"));
        }
    }
    Ok(PiGains {
        K_R: Z,
        T_I: Z / (J_1 * Omega * Omega),
        K_m: 0.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Geometry;

    const T_SIGMA: f64 = 0.01;

    fn rigs() -> [(f64, TwoMass); 3] {
        [3000.0, 1000.0, 5000.0].map(|l| {
            (
                l,
                TwoMass::from_geometry(&Geometry::with_drill_pipe_length(l), 3000.0),
            )
        })
    }

    /// Damping ratio of the slowest complex pair and the minimum over all complex pairs.
    pub(crate) fn dominant_damping(model: &TwoMass, T_sigma: f64, g: &PiGains) -> (f64, f64) {
        let ev = closed_loop_matrix(model, T_sigma, g).complex_eigenvalues();
        assert!(ev.iter().all(|l| l.re < 0.0), "unstable: {ev:?}");
        let mut dom = (f64::INFINITY, 1.0);
        let mut zmin: f64 = 1.0;
        for l in ev.iter().filter(|l| l.im.abs() > 1e-9 * l.norm()) {
            let zeta = -l.re / l.norm();
            zmin = zmin.min(zeta);
            if l.norm() < dom.0 {
                dom = (l.norm(), zeta);
            }
        }
        (dom.1, zmin)
    }

    #[test]
    fn exact_tuning_meets_damping_optimum_for_three_lengths() {
        for (l, m) in rigs() {
            let g = tune_pi_m(&m, T_SIGMA, &DampingRatios::default()).unwrap();
            let a = closed_loop_polynomial(&m, T_SIGMA, &g);
            let (T_e, D) = characteristic_ratios(&a);
            for (i, Di) in D[..3].iter().enumerate() {
                assert!((Di - 0.5).abs() < 1e-6, "l = {l}: D_{} = {Di}", i + 2);
            }
            assert!(
                (T_e / g.T_I - 1.0).abs() < 1e-12,
                "T_e = {T_e}, T_I = {}",
                g.T_I
            );
            let (zeta, zmin) = dominant_damping(&m, T_SIGMA, &g);
            eprintln!(
                "l = {l} m: K_R = {:.1}, T_I = {:.4}, K_m = {:.3}, D_5 = {:.2e}, \
                 dominant zeta = {zeta:.4}, min zeta = {zmin:.4}",
                g.K_R, g.T_I, g.K_m, D[3]
            );
            assert!(zeta >= 0.65, "l = {l}: dominant zeta = {zeta}");
            // the characteristic polynomial of the state matrix is A(s)/a_5
            let ev = closed_loop_matrix(&m, T_SIGMA, &g).complex_eigenvalues();
            let prod: f64 = ev
                .iter()
                .map(|l| -*l)
                .product::<nalgebra::Complex<f64>>()
                .re;
            assert!((prod / (a[0] / a[5]) - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn other_damping_ratios_are_reproduced() {
        for (_, m) in rigs() {
            for D in [
                DampingRatios {
                    D_2: 0.4,
                    D_3: 0.45,
                    D_4: 0.6,
                },
                DampingRatios {
                    D_2: 0.6,
                    D_3: 0.5,
                    D_4: 0.4,
                },
                DampingRatios {
                    D_2: 0.35,
                    D_3: 0.3,
                    D_4: 0.35,
                },
            ] {
                for T_sigma in [0.0, 0.01, 0.05] {
                    let g = tune_pi_m(&m, T_sigma, &D).unwrap();
                    let (T_e, Ds) = characteristic_ratios(&closed_loop_polynomial(&m, T_sigma, &g));
                    assert!((Ds[0] - D.D_2).abs() < 1e-6, "{D:?}: {Ds:?}");
                    assert!((Ds[1] - D.D_3).abs() < 1e-6, "{D:?}: {Ds:?}");
                    assert!((Ds[2] - D.D_4).abs() < 1e-6, "{D:?}: {Ds:?}");
                    assert!((T_e / g.T_I - 1.0).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn exact_solution_converges_to_closed_form() {
        let (_, m) = rigs()[0];
        for D in [
            DampingRatios::default(),
            DampingRatios {
                D_2: 0.4,
                D_3: 0.45,
                D_4: 0.6,
            },
        ] {
            let cf = tune_pi_m_closed_form(&m, &D).unwrap();
            // T_sigma = 0 is the closed form itself
            let g0 = tune_pi_m(&m, 0.0, &D).unwrap();
            assert!((g0.K_R / cf.K_R - 1.0).abs() < 1e-12 && (g0.T_I / cf.T_I - 1.0).abs() < 1e-12);
            assert!((g0.K_m - cf.K_m).abs() < 1e-12);
            let mut prev = f64::INFINITY;
            for T_sigma in [1e-1, 1e-2, 1e-3, 1e-4, 1e-6] {
                let g = tune_pi_m(&m, T_sigma, &D).unwrap();
                let err = [
                    (g.K_R, cf.K_R),
                    (g.T_I, cf.T_I),
                    (1.0 + g.K_m, 1.0 + cf.K_m),
                ]
                .iter()
                .map(|(a, b)| (a / b - 1.0).abs())
                .fold(0.0, f64::max);
                // O(T_sigma) convergence
                assert!(
                    err < prev && err < 5.0 * T_sigma * m.Omega_02(),
                    "{T_sigma}: {err}"
                );
                prev = err;
            }
        }
        // all 0.5: the design §4 values
        let cf = tune_pi_m_closed_form(&m, &DampingRatios::default()).unwrap();
        let w = m.Omega_02();
        assert!((cf.T_I - 2.0 * 2f64.sqrt() / w).abs() < 1e-12);
        assert!((cf.K_R - 2.0 * 2f64.sqrt() * m.J_1 * w).abs() < 1e-9);
        assert!((cf.K_m - (2.0 * m.J_1 / m.J_2 - 1.0)).abs() < 1e-12);
    }

    #[test]
    fn infeasible_requests_are_refused_with_reason() {
        let (_, m) = rigs()[1];
        // T_sigma far too slow for the string mode
        let e = tune_pi_m(&m, 5.0, &DampingRatios::default()).unwrap_err();
        assert!(
            e.contains("no positive solution") && e.contains("T_sigma"),
            "{e}"
        );
        // D's that need negative virtual inertia
        let e = tune_pi_m(
            &m,
            0.01,
            &DampingRatios {
                D_2: 0.9,
                D_3: 0.9,
                D_4: 0.9,
            },
        )
        .unwrap_err();
        assert!(e.contains("1 + K_m"), "{e}");
        assert!(tune_pi_m(
            &m,
            0.01,
            &DampingRatios {
                D_2: 0.0,
                ..Default::default()
            }
        )
        .unwrap_err()
        .contains("D_2"));
        assert!(tune_pi_m(&m, -1.0, &DampingRatios::default()).is_err());
    }

    #[test]
    fn baselines_have_the_documented_structure() {
        let (_, m) = rigs()[0];
        // stiff PI: symmetric optimum of the motor loop, its own D's are 0.5
        let g = tune_stiff_pi(m.J_1, T_SIGMA, 0.5, 0.5).unwrap();
        assert_eq!(g.K_m, 0.0);
        assert!((g.T_I - 4.0 * T_SIGMA).abs() < 1e-15);
        let a = [g.K_R, g.K_R * g.T_I, g.T_I * m.J_1, T_SIGMA * g.T_I * m.J_1];
        assert!((a[2] * a[0] / (a[1] * a[1]) - 0.5).abs() < 1e-12);
        assert!((a[3] * a[1] / (a[2] * a[2]) - 0.5).abs() < 1e-12);
        // ... and it leaves the string mode nearly undamped on the two-mass model
        let (_, zmin) = dominant_damping(&m, T_SIGMA, &g);
        assert!(zmin < 0.02, "stiff PI string-mode damping {zmin}");
        // soft speed: integrator spring cancels J_1 at Omega_02
        let Z = Geometry::default().drill_pipe_impedance();
        let s = tune_soft_speed(Z, m.J_1, m.Omega_02()).unwrap();
        let w = m.Omega_02();
        assert!((s.K_R / s.T_I / w - m.J_1 * w).abs() < 1e-9 * m.J_1 * w);
        assert_eq!(s.K_R, Z);
        let (_, zsoft) = dominant_damping(&m, T_SIGMA, &s);
        eprintln!("stiff PI min zeta {zmin:.4}, soft speed min zeta {zsoft:.4}");
        assert!(zsoft > zmin);
    }
}
