//! Bit-rock friction (design §1.4): Stribeck slip curve with Karnopp-type sticking.
//!
//! The stick test is done per internal step in the velocity domain, which removes the
//! chattering of a fixed velocity band: with `omega_free = omega_2 + h m_net / J_b` the bit
//! speed the step would give without friction, the bit sticks when the friction needed to
//! stop it within the step, `m_req = J_b omega_free / h`, is at most `M_S`; then
//! `omega_2 = 0` exactly and `m_f2 = m_req` (= the net torque on the bit once it rests).
//! This is Karnopp's model with the stick band `|omega_free| <= eps = h M_S / J_b`, i.e. the
//! speed change static friction can produce in one step: a bit that would cross zero within
//! the step is always caught. Otherwise it slips in the direction of `omega_free` with the
//! slip friction evaluated at the old speed (`M_S` when starting from rest), which cannot
//! reverse the speed within the step.

/// Static and Coulomb friction torques `(M_S, M_C)` for `WoB` in tonnes (design §1.4);
/// a negative `WoB` (bit lifted) gives no friction.
pub fn friction_levels(WoB: f64, mu_s: f64, mu_c: f64, r_bit: f64) -> (f64, f64) {
    let F_n = WoB.max(0.0) * 1000.0 * 9.81;
    (mu_s * F_n * r_bit, mu_c * F_n * r_bit)
}

/// Slip friction magnitude `M_C + (M_S - M_C) exp(-|omega_2| / omega_str)` (design §1.4).
pub fn slip_magnitude(omega_2: f64, M_S: f64, M_C: f64, omega_str: f64) -> f64 {
    M_C + (M_S - M_C) * (-omega_2.abs() / omega_str).exp()
}

/// Result of one friction step of the bit node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BitStep {
    /// new bit speed
    pub omega_2: f64,
    /// friction torque acting against the bit
    pub m_f2: f64,
    pub stuck: bool,
}

/// One step `h` of the bit node with inertia `J_b`, speed `omega_2` and net string torque
/// `m_net` (everything but friction), see the module comment.
#[inline]
pub fn bit_step(
    omega_2: f64,
    m_net: f64,
    J_b: f64,
    h: f64,
    M_S: f64,
    M_C: f64,
    omega_str: f64,
) -> BitStep {
    if M_S <= 0.0 {
        return BitStep {
            omega_2: omega_2 + h * m_net / J_b,
            m_f2: 0.0,
            stuck: false,
        };
    }
    let m_req = m_net + J_b * omega_2 / h;
    if m_req.abs() <= M_S {
        return BitStep {
            omega_2: 0.0,
            m_f2: m_req,
            stuck: true,
        };
    }
    let s = m_req.signum();
    let F = if omega_2 * s > 0.0 {
        slip_magnitude(omega_2, M_S, M_C, omega_str)
    } else {
        M_S
    };
    let m_f2 = s * F;
    BitStep {
        omega_2: omega_2 + h * (m_net - m_f2) / J_b,
        m_f2,
        stuck: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_follow_wob() {
        let (M_S, M_C) = friction_levels(10.0, 0.8, 0.5, 0.108);
        assert!((M_S - 0.8 * 10e3 * 9.81 * 0.108).abs() < 1e-9);
        assert!((M_C - 0.5 * 10e3 * 9.81 * 0.108).abs() < 1e-9);
        assert_eq!(friction_levels(-1.0, 0.8, 0.5, 0.108), (0.0, 0.0));
    }

    #[test]
    fn slip_curve_runs_from_static_to_coulomb() {
        assert_eq!(slip_magnitude(0.0, 10.0, 6.0, 1.1), 10.0);
        assert!((slip_magnitude(-100.0, 10.0, 6.0, 1.1) - 6.0).abs() < 1e-12);
    }

    #[test]
    fn bit_is_caught_when_crossing_zero_and_never_reversed_by_friction() {
        let (J_b, h, M_S, M_C) = (300.0, 1e-3, 1000.0, 600.0);
        // slow bit, small torque: caught at exactly zero
        let r = bit_step(1e-3, 100.0, J_b, h, M_S, M_C, 1.1);
        assert!(r.stuck && r.omega_2 == 0.0);
        // at rest, torque above M_S: breaks away in the torque's direction
        let r = bit_step(0.0, -1500.0, J_b, h, M_S, M_C, 1.1);
        assert!(!r.stuck && r.omega_2 < 0.0 && r.m_f2 == -M_S);
        // fast bit decelerating: friction never reverses its speed
        let r = bit_step(2.0, -1e4, J_b, h, M_S, M_C, 1.1);
        assert!(!r.stuck && r.omega_2 > 0.0 && r.omega_2 < 2.0);
        // no weight on bit: no friction
        let r = bit_step(0.0, 5.0, J_b, h, 0.0, 0.0, 1.1);
        assert!(!r.stuck && r.m_f2 == 0.0 && r.omega_2 > 0.0);
    }
}
