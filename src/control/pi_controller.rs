//! Sampled PI speed controller with drill-string torque feedback (design §3).
//!
//! `m_1R = K_R (1 + 1/(T_I s)) (omega_R - omega_1) - K_m m_hat`, clipped to `+-M_max`.
//!
//! Discretization: the integral part `x_I` (N.m) is integrated with the explicit (forward)
//! rectangle rule, `x_I(k+1) = x_I(k) + (K_R T/T_I) e(k)`: the output at sample `k` uses
//! `x_I(k)` only, so there is no algebraic loop and the anti-windup decision is made on the
//! output actually sent. Its phase lag (T/2 in the integral path) is negligible because
//! `T_I >= 4 T_sigma >> T` in every mode.
//!
//! Anti-windup: clamping (conditional integration) plus a bound on the integral part.
//! (1) While the output is clipped, the integrator does not integrate in the direction that
//! drives further into the limit. (2) The integral part net of the torque feedback,
//! `x_I - K_m m_bound`, is kept within `+-M_max`: with `K_m ~ 10..25` the integrator carries
//! `(1 + K_m) m` in steady state (design §3 note), so the bound has to act on the sum, not on
//! `x_I` alone. `m_bound` is `m_hat` itself ([`step_within`](PiController::step_within)) or,
//! after the breakaway of a stuck bit, a slow version of it
//! ([`step_bounded`](PiController::step_bounded)): at breakaway `m_hat` drops by the
//! difference of static and Coulomb friction within a second, a bound on `m_hat` itself cuts
//! `x_I` by `K_m` times that drop, and a moment later, when the string torque comes back, the
//! loop lacks exactly that integral part and the bit sticks again (design §11.3). Without the
//! bound, on the other hand, PI_m with a model inertia above the drive's winds its integral
//! part up and runs the motor away instead of chattering between the limits, which the
//! watchdog (design §10.4) recognizes. Clamping was chosen over back-calculation because it
//! has no extra tuning constant and keeps the integrator at a meaningful value
//! (back-calculation with the large `K_R` of the stiff mode would drag `x_I` far negative
//! during a long acceleration and make the approach sluggish).

use super::tuning::PiGains;

#[derive(Clone, Debug, PartialEq)]
pub struct PiController {
    gains: PiGains,
    /// sample time (s)
    T: f64,
    /// integral part (N.m)
    x_I: f64,
}

impl PiController {
    pub fn new(gains: PiGains, T: f64) -> Result<Self, String> {
        gains.validate()?;
        if !(T.is_finite() && T > 0.0) {
            return Err(format!("PI: sample time T must be > 0 (got {T})"));
        }
        Ok(PiController { gains, T, x_I: 0.0 })
    }

    /// One sample with speed error `e = omega_R - omega_1`, estimated string torque `m_hat`
    /// and torque limit `M_max >= 0`; returns the clipped `m_1R`.
    pub fn step(&mut self, e: f64, m_hat: f64, M_max: f64) -> f64 {
        self.step_within(e, m_hat, -M_max, M_max, M_max)
    }

    /// [`step`](Self::step) with an asymmetric output range `lo <= m_1R <= hi`
    /// (`lo <= 0 <= hi`) inside the drive's limit `M_I >= max(-lo, hi)`, which bounds the
    /// integral part net of the torque feedback. The back-spin supervisor (design §6) narrows
    /// the output range (torque reserve, braking side); bounding the net integral part by
    /// that narrower range would change the linear loop whenever the net part passes it with
    /// the output inside (a speed error of the other sign): with the drive's limit, the
    /// supervisor changes nothing while the output is not clipped.
    pub fn step_within(&mut self, e: f64, m_hat: f64, lo: f64, hi: f64, M_I: f64) -> f64 {
        self.step_bounded(e, m_hat, lo, hi, M_I, m_hat)
    }

    /// [`step_within`](Self::step_within) with the integral part net of the torque feedback
    /// bounded against `m_bound` (a slow version of `m_hat`) instead of `m_hat` itself:
    /// `|x_I - K_m m_bound| <= M_I`.
    pub fn step_bounded(
        &mut self,
        e: f64,
        m_hat: f64,
        lo: f64,
        hi: f64,
        M_I: f64,
        m_bound: f64,
    ) -> f64 {
        let PiGains { K_R, T_I, K_m } = self.gains;
        // design §3: m_1R = K_R e + x_I - K_m m_hat, clipped to [lo, hi]
        let v = K_R * e + self.x_I - K_m * m_hat;
        // max/min rather than clamp: never panics, even on a non-finite limit
        let m_1R = v.max(lo).min(hi);
        // forward-rectangle integration, conditional on not pushing into the limit
        let dx = K_R * self.T / T_I * e;
        let into_limit = (v >= hi && dx > 0.0) || (v <= lo && dx < 0.0);
        if !into_limit {
            self.x_I += dx;
        }
        let (lo_I, hi_I) = (lo.min(-M_I), hi.max(M_I));
        self.x_I = self.x_I.max(lo_I + K_m * m_bound).min(hi_I + K_m * m_bound);
        m_1R
    }

    /// The unclipped output the next `step` would produce for these inputs (before clipping).
    pub fn output(&self, e: f64, m_hat: f64) -> f64 {
        self.gains.K_R * e + self.x_I - self.gains.K_m * m_hat
    }

    /// Bumpless re-initialization: sets the integral part so that the output for the given
    /// error and torque estimate equals `m_1R_now`.
    pub fn reinit(&mut self, m_1R_now: f64, e: f64, m_hat: f64) {
        self.x_I = m_1R_now - self.gains.K_R * e + self.gains.K_m * m_hat;
    }

    /// Gain switch (auto-tuner, mode change) keeping `m_1R` continuous: new gains, then
    /// [`reinit`](Self::reinit) with the last output and the inputs it was computed from.
    pub fn switch_gains(
        &mut self,
        gains: PiGains,
        m_1R_now: f64,
        e: f64,
        m_hat: f64,
    ) -> Result<(), String> {
        gains.validate()?;
        self.gains = gains;
        self.reinit(m_1R_now, e, m_hat);
        Ok(())
    }

    pub fn gains(&self) -> &PiGains {
        &self.gains
    }
    /// Integral part (N.m).
    pub fn x_I(&self) -> f64 {
        self.x_I
    }
    pub fn set_x_I(&mut self, x_I: f64) {
        self.x_I = x_I;
    }
}

/// In a state layout: the integral part (the gains are parameters).
impl crate::codec::Scalars for PiController {
    const N: usize = 1;
    fn put(&self, out: &mut Vec<f64>) {
        out.push(self.x_I);
    }
    fn take(&mut self, v: &[f64]) -> Result<(), String> {
        self.x_I = v[0];
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::tuning::tune_stiff_pi;

    const M_MAX: f64 = 50.0e3;

    #[test]
    fn leaves_the_limit_at_once_when_the_error_reverses() {
        let g = PiGains {
            K_R: 8000.0,
            T_I: 3.0,
            K_m: 15.0,
        };
        for m_hat in [0.0, 2.0e4, -1.0e4] {
            let mut pi = PiController::new(g, 0.005).unwrap();
            pi.reinit(0.0, 0.0, m_hat);
            // 60 s of saturation with a large positive error
            let mut m = 0.0;
            for _ in 0..12_000 {
                m = pi.step(5.0, m_hat, M_MAX);
            }
            assert_eq!(m, M_MAX);
            // the integral part net of torque feedback is at most the limit (no windup)
            assert!(pi.x_I() - g.K_m * m_hat <= M_MAX + 1e-6);
            // a naive integrator would hold ~ K_R T/T_I e * 12000 = 8e5 N.m here
            let m = pi.step(-0.01, m_hat, M_MAX);
            assert!(m < M_MAX, "still clipped after the error reversed: {m}");
            // only the proportional step K_R (5 + 0.01) left the output; the integral part
            // kept its pre-saturation value
            assert!(m >= -M_MAX);
        }
    }

    /// Rigid inertia, stiff PI, a speed step large enough to saturate for ~0.6 s:
    /// with anti-windup the overshoot stays small; a naive integrator overshoots hugely.
    #[test]
    fn no_windup_overshoot_on_saturated_speed_step() {
        let (J, T) = (3000.0, 0.005);
        let g = tune_stiff_pi(J, 0.01 + T / 2.0, 0.5, 0.5).unwrap();
        let run = |anti_windup: bool| -> (f64, usize) {
            let mut pi = PiController::new(g, T).unwrap();
            let (mut omega, mut m_1, mut peak, mut sat) = (0.0, 0.0, 0.0_f64, 0);
            let omega_R = 10.0;
            for _ in 0..1000 {
                let e = omega_R - omega;
                let m_1R = if anti_windup {
                    pi.step(e, 0.0, M_MAX)
                } else {
                    let v = pi.output(e, 0.0).clamp(-M_MAX, M_MAX);
                    pi.set_x_I(pi.x_I() + g.K_R * T / g.T_I * e);
                    v
                };
                sat += (m_1R.abs() >= M_MAX) as usize;
                // T_sigma lag and inertia, fine Euler
                for _ in 0..50 {
                    let h = T / 50.0;
                    m_1 += h * (m_1R - m_1) / 0.01;
                    omega += h * m_1 / J;
                }
                peak = peak.max(omega);
            }
            ((peak - omega_R) / omega_R, sat)
        };
        let (os_aw, sat_aw) = run(true);
        let (os_naive, _) = run(false);
        eprintln!(
            "overshoot with anti-windup {:.2} %, naive {:.1} %",
            100.0 * os_aw,
            100.0 * os_naive
        );
        assert!(sat_aw > 100, "the test must saturate ({sat_aw} samples)");
        assert!(os_aw < 0.05, "overshoot {os_aw}");
        assert!(os_naive > 4.0 * os_aw.max(0.01));
    }

    #[test]
    fn gain_switch_is_bumpless() {
        let mut pi = PiController::new(
            PiGains {
                K_R: 8000.0,
                T_I: 3.0,
                K_m: 15.0,
            },
            0.005,
        )
        .unwrap();
        let (e, m_hat) = (0.3, 1.2e4);
        // an integral part that carries the torque feedback: the output moves, unclipped
        pi.reinit(-3000.0, 0.0, m_hat);
        let mut m = 0.0;
        for _ in 0..50 {
            m = pi.step(e, m_hat, M_MAX);
        }
        let next_old = pi.output(e, m_hat);
        pi.switch_gains(
            PiGains {
                K_R: 14000.0,
                T_I: 1.7,
                K_m: 19.0,
            },
            next_old,
            e,
            m_hat,
        )
        .unwrap();
        let next_new = pi.step(e, m_hat, M_MAX);
        assert!(
            (next_new - next_old).abs() < 1e-9 * M_MAX,
            "{next_old} -> {next_new}"
        );
        assert!(m != next_new); // the test drove a moving output
        assert!(pi
            .switch_gains(
                PiGains {
                    K_R: -1.0,
                    T_I: 1.0,
                    K_m: 0.0
                },
                0.0,
                0.0,
                0.0
            )
            .is_err());
    }
}
