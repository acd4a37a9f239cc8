//! Top drive (design §1.3): first-order torque loop and drive limits.

/// Torque-loop lag over a step `h`, discretized exactly:
/// `T_sigma dm_1/dt = -m_1 + m_1R` gives `m_1(h) = m_1R + (m_1 - m_1R) exp(-h / T_sigma)`.
/// Returns the factor `exp(-h / T_sigma)` (0 for an ideal loop, `T_sigma = 0`).
pub fn lag_factor(h: f64, T_sigma: f64) -> f64 {
    if T_sigma > 0.0 {
        (-h / T_sigma).exp()
    } else {
        0.0
    }
}

/// Torque the drive actually delivers for the torque-loop output `m_1` at speed `omega_1`
/// (design §1.3): `|m_1| <= M_max_drive`, and when braking (`m_1 omega_1 < 0`)
/// `|m_1| <= min(M_max_drive, P_brake / |omega_1|)`. The excess is not delivered.
pub fn delivered_torque(m_1: f64, omega_1: f64, M_max_drive: f64, P_brake: f64) -> f64 {
    let mut lim = M_max_drive;
    if m_1 * omega_1 < 0.0 {
        lim = lim.min(P_brake / omega_1.abs());
    }
    m_1.clamp(-lim, lim)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lag_is_exact_exponential() {
        let T_sigma = 0.01;
        let a = lag_factor(0.004, T_sigma);
        // two half steps equal one full step
        let b = lag_factor(0.002, T_sigma);
        assert!((a - b * b).abs() < 1e-15);
        assert!((a - (-0.4f64).exp()).abs() < 1e-15);
        assert_eq!(lag_factor(0.001, 0.0), 0.0);
    }

    #[test]
    fn braking_power_is_limited_but_motoring_is_not() {
        let (M, P) = (50e3, 150e3);
        // motoring at 10 rad/s: full torque
        assert_eq!(delivered_torque(40e3, 10.0, M, P), 40e3);
        // braking at 10 rad/s: at most 15 kN.m
        assert_eq!(delivered_torque(-40e3, 10.0, M, P), -15e3);
        assert_eq!(delivered_torque(40e3, -10.0, M, P), 15e3);
        // braking slowly: torque limit governs
        assert_eq!(delivered_torque(-80e3, 0.5, M, P), -50e3);
        assert_eq!(delivered_torque(80e3, 0.0, M, P), 50e3);
    }
}
