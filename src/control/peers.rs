//! The industrial peers of PI_m as Aarsnes, di Meglio and Shor publish them ("Benchmarking of
//! industrial stick-slip mitigation controllers", IFAC-PapersOnLine 51(8), 2018), design §4.7:
//! the stiff speed PI (mode 0), SoftTorque (mode 2) and ZTorque (mode 3). Each is a speed PI
//! without torque feedback (`K_m = 0`) whose gains are pure functions of the drill pipe's
//! torsional impedance `Z` (1.3), the top-drive inertia `J_1` and the first mode; ZTorque adds
//! the reference correction [`ZTorque`], the band-passed pipe torque over `Z`.

use super::tuning::PiGains;

/// Stiff PI, proportional gain over the pipe impedance (4.16).
pub const STIFF_KP_PER_Z: f64 = 100.0;
/// Stiff PI, integral gain over the top-drive inertia (1/s^2), (4.16).
pub const STIFF_KI_PER_J_1: f64 = 5.0;
/// SoftTorque, proportional gain over the pipe impedance (4.17).
pub const SOFT_KP_PER_Z: f64 = 4.0;
/// ZTorque's band-pass: high-pass time constant (s), (4.19).
pub const Z_TORQUE_T_HP: f64 = 10.0;
/// ZTorque's band-pass: the published low-pass time constant (s), (4.19).
pub const Z_TORQUE_T_LP: f64 = 1e-3;
/// ZTorque's low-pass is at least this many samples long (4.19): a 1 ms lag filters nothing
/// at a 5 ms sample, and the pipe torque of (4.18) is an average over one sample already.
pub const Z_TORQUE_LP_SAMPLES: f64 = 2.0;

fn positive(law: &str, name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("{law}: {name} must be > 0 (got {v})"))
    }
}

/// `(K_p, K_i)` of `m_1R = K_p e + K_i int e` as [`PiGains`] (`K_R = K_p`, `T_I = K_p / K_i`).
fn pi_gains(K_p: f64, K_i: f64) -> PiGains {
    PiGains {
        K_R: K_p,
        T_I: K_p / K_i,
        K_m: 0.0,
    }
}

/// Mode 0 and ZTorque's speed loop, the published stiff PI (4.16): `K_p = 100 Z`,
/// `K_i = 5 J_1` (1/s^2 times the inertia).
pub fn tune_stiff_published(Z: f64, J_1: f64) -> Result<PiGains, String> {
    positive("stiff PI", "Z", Z)?;
    positive("stiff PI", "J_1", J_1)?;
    Ok(pi_gains(STIFF_KP_PER_Z * Z, STIFF_KI_PER_J_1 * J_1))
}

/// Mode 2, SoftTorque (4.17): `K_p = 4 Z`, `K_i = Omega_c^2 J_1` with `Omega_c = 2 pi f_c` the
/// first mode (design model: the fixed-top `Omega_02`), so that the integrator's spring and the
/// top-drive inertia resonate at the first mode, where the top's impedance is `K_p` alone.
pub fn tune_soft_torque(Z: f64, J_1: f64, Omega_c: f64) -> Result<PiGains, String> {
    positive("SoftTorque", "Z", Z)?;
    positive("SoftTorque", "J_1", J_1)?;
    positive("SoftTorque", "Omega_c", Omega_c)?;
    Ok(pi_gains(SOFT_KP_PER_Z * Z, Omega_c * Omega_c * J_1))
}

/// The pipe torque at the top over the sample that ended now (4.18): the drive's torque
/// averaged over the sample, less the inertia torque of the speed change over it,
/// `m_p(k) = m_1_avg(k-1, k) - J_1 (omega_1(k) - omega_1(k-1)) / T`. Both terms are averages
/// over the same interval, so that the drive's torque cancels exactly (the top's momentum
/// balance integrated over the sample) and only the string's torque remains.
pub fn pipe_torque(m_1_avg: f64, J_1: f64, omega_1: f64, omega_1_last: f64, T: f64) -> f64 {
    m_1_avg - J_1 * (omega_1 - omega_1_last) / T
}

/// ZTorque's reference correction (4.19): the pipe torque (4.18), or a measured one, through
/// the band-pass of the high-pass `Z_TORQUE_T_HP` and the low-pass
/// `max(Z_TORQUE_T_LP, Z_TORQUE_LP_SAMPLES T)`, sampled at `T`. The speed reference of the
/// stiff PI is lowered by its output over `Z` (4.20).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ZTorque {
    /// a sample has been taken since the reset
    started: bool,
    /// the motor speed of the last sample (rad/s)
    omega_1_last: f64,
    /// the pipe torque of the last sample (N.m)
    m_p_last: f64,
    /// high-pass output (N.m)
    y_hp: f64,
    /// band-pass output (N.m)
    y_bp: f64,
}

impl ZTorque {
    /// Start from rest at the motor speed `omega_1`: no torque has passed the filter.
    pub fn reset(&mut self, omega_1: f64) {
        *self = ZTorque {
            omega_1_last: omega_1,
            ..ZTorque::default()
        };
    }

    /// One sample: the pipe torque `m_p` (N.m) of the sample that ended now into the
    /// band-pass; returns its output (N.m). The first sample after a reset only sets the
    /// high-pass's input (a torque present at the start is not a change).
    pub fn step(&mut self, m_p: f64, omega_1: f64, T: f64) -> f64 {
        if !self.started {
            self.m_p_last = m_p;
            self.started = true;
        }
        // (4.19): high-pass by the rectangle rule, low-pass exactly for a held input
        let a_hp = Z_TORQUE_T_HP / (Z_TORQUE_T_HP + T);
        self.y_hp = a_hp * (self.y_hp + m_p - self.m_p_last);
        let a_lp = (-T / Z_TORQUE_T_LP.max(Z_TORQUE_LP_SAMPLES * T)).exp();
        self.y_bp = a_lp * self.y_bp + (1.0 - a_lp) * self.y_hp;
        self.m_p_last = m_p;
        self.omega_1_last = omega_1;
        self.y_bp
    }

    /// The motor speed of the last sample (rad/s), for (4.18).
    pub fn omega_1_last(&self) -> f64 {
        self.omega_1_last
    }

    /// The band-pass output of the last sample (N.m).
    pub fn output(&self) -> f64 {
        self.y_bp
    }

    /// The state's magnitudes, for the plausibility check of a state read.
    pub fn magnitudes(&self) -> [f64; 4] {
        [self.omega_1_last, self.m_p_last, self.y_hp, self.y_bp]
    }
}

crate::state_codec! {
    ZTorque;
    [started, omega_1_last, m_p_last, y_hp, y_bp]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Geometry;

    /// The gains follow (4.16) and (4.17) for the default string and drive.
    #[test]
    fn gains_follow_the_published_formulas() {
        let g = Geometry::DEFAULT;
        let Z = g.drill_pipe_impedance();
        // Z = I_p sqrt(G rho) = 1.18836e-5 m^4 sqrt(79.3e9 Pa 7850 kg/m3) = 296.50 N.m.s/rad
        assert!((Z - 296.50).abs() < 0.01, "{Z}");
        let J_1 = 3000.0;
        let s = tune_stiff_published(Z, J_1).unwrap();
        assert!((s.K_R - 100.0 * Z).abs() < 1e-9 * s.K_R);
        assert!((s.K_R / s.T_I - 5.0 * J_1).abs() < 1e-9 * J_1);
        assert_eq!(s.K_m, 0.0);
        let Omega_c = 2.0 * std::f64::consts::PI * 0.15;
        let t = tune_soft_torque(Z, J_1, Omega_c).unwrap();
        assert!((t.K_R - 4.0 * Z).abs() < 1e-9 * t.K_R);
        assert!((t.K_R / t.T_I - Omega_c * Omega_c * J_1).abs() < 1e-9 * J_1);
        assert_eq!(t.K_m, 0.0);
        assert!(tune_soft_torque(Z, J_1, 0.0).is_err());
        assert!(tune_stiff_published(f64::NAN, J_1).is_err());
    }

    /// The band-pass passes a step of the pipe torque within a few low-pass time constants and
    /// lets it go with the high-pass's 10 s; a torque present at the start passes nothing.
    #[test]
    fn band_pass_passes_changes_and_forgets_the_mean() {
        let T = 0.005;
        let mut z = ZTorque::default();
        z.reset(0.0);
        assert_eq!(z.step(5e3, 0.0, T), 0.0);
        for _ in 0..100 {
            assert_eq!(z.step(5e3, 0.0, T), 0.0);
        }
        // a step of 1 kN.m: after 20 samples (10 low-pass time constants) the output is the
        // step less the high-pass's decay over 0.1 s (1 %)
        let mut y = 0.0;
        for _ in 0..20 {
            y = z.step(6e3, 0.0, T);
        }
        assert!((y - 1e3 * (-0.1f64 / 10.0).exp()).abs() < 2.0, "{y}");
        // after 30 s (three high-pass time constants) 5 % is left
        for _ in 0..6000 {
            y = z.step(6e3, 0.0, T);
        }
        assert!((y / 1e3 - (-3.0f64).exp()).abs() < 0.005, "{y}");
    }

    /// (4.18) is the top's momentum balance over a sample: with a constant drive torque and
    /// pipe torque, the speed change gives the pipe torque back.
    #[test]
    fn pipe_torque_is_the_momentum_balance() {
        let (J_1, T, m_1, m) = (3000.0, 0.005, 12e3, 9e3);
        let w0 = 6.0;
        let w1 = w0 + (m_1 - m) * T / J_1;
        assert!((pipe_torque(m_1, J_1, w1, w0, T) - m).abs() < 1e-6);
    }
}
