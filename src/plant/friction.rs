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
//! reverse the speed within the step. A bit whose speed reverses within the step (a net
//! torque beyond `M_S` against its motion) has the step split at the zero crossing: friction
//! against the old motion until the bit rests, then against the new one (`M_S`, breaking
//! away), so the friction does no positive work in any part of the step (design (1.13a)).
//!
//! The wall contact along the string (design §1.7) is [`wall_step`].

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
    if omega_2 * s < 0.0 {
        return reversing_step(omega_2, m_net, J_b, h, M_S, M_C, omega_str);
    }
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

/// The step of [`bit_step`] in which the bit's speed reverses (`m_req` beyond `M_S` against
/// the motion), split at the zero crossing (design (1.13a)): until `tau_1 = J_b omega_2 /
/// (s_0 F_1 - m_net)` the friction `s_0 F_1` (slip friction at the old speed, `s_0` the old
/// direction) opposes the motion; from rest, `|m_net| > M_S` breaks the bit away the other
/// way against `M_S` for the rest of the step. `m_f2` is the mean friction over the step.
fn reversing_step(
    omega_2: f64,
    m_net: f64,
    J_b: f64,
    h: f64,
    M_S: f64,
    M_C: f64,
    omega_str: f64,
) -> BitStep {
    let s_0 = omega_2.signum();
    let F_1 = slip_magnitude(omega_2, M_S, M_C, omega_str);
    // |m_req| > M_S against the motion: m_net < -(M_S + J_b |omega_2| / h) in the direction
    // of the motion, so s_0 F_1 - m_net has the sign of omega_2 and 0 < tau_1 < h
    let tau_1 = (J_b * omega_2 / (s_0 * F_1 - m_net)).clamp(0.0, h);
    let m_f2 = (tau_1 * s_0 * F_1 - (h - tau_1) * s_0 * M_S) / h;
    BitStep {
        omega_2: (h - tau_1) * (m_net + s_0 * M_S) / J_b,
        m_f2,
        stuck: false,
    }
}

/// One wall-friction step of a node (design (1.19)): the backward-Euler step of Coulomb
/// friction of limit `F` (N.m) on a node of inertia `J` from the speed `omega_free` the
/// rest of the step gave it, i.e. `J (omega' - omega_free) = -h F sgn(omega')` with the
/// sign set-valued at rest. The node stops (`omega' = 0`) when friction can stop it within
/// the step, `|omega_free| <= h F / J`; otherwise friction takes `h F / J` off its speed. It
/// never reverses the speed nor raises the node's kinetic energy.
#[inline]
pub fn wall_step(omega_free: f64, J: f64, h: f64, F: f64) -> f64 {
    let dw = h * F / J;
    if omega_free.abs() <= dw {
        0.0
    } else {
        omega_free - dw.copysign(omega_free)
    }
}

/// Friction torque and stick flag of the bit at speed `omega_2` under the net string torque
/// `m_net`, at an instant (no step): the limit of [`bit_step`] for a step of zero length. A
/// bit at rest is held (`m_f2 = m_net`) while `|m_net| <= M_S` and breaks away against
/// `M_S` beyond; a turning bit slips with the slip friction of its speed; no weight on bit,
/// no friction.
pub fn bit_friction_now(
    omega_2: f64,
    m_net: f64,
    M_S: f64,
    M_C: f64,
    omega_str: f64,
) -> (f64, bool) {
    if M_S <= 0.0 {
        (0.0, false)
    } else if omega_2 == 0.0 && m_net.abs() <= M_S {
        (m_net, true)
    } else if omega_2 == 0.0 {
        (m_net.signum() * M_S, false)
    } else {
        (
            omega_2.signum() * slip_magnitude(omega_2, M_S, M_C, omega_str),
            false,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn friction_now_is_the_zero_step_limit_of_bit_step() {
        let (J_b, M_S, M_C, w_s) = (300.0, 1000.0, 600.0, 1.1);
        for (omega_2, m_net) in [
            (0.0, 0.0),
            (0.0, 400.0),
            (0.0, -1500.0),
            (2.0, 100.0),
            (-0.5, 0.0),
        ] {
            let now = bit_friction_now(omega_2, m_net, M_S, M_C, w_s);
            let b = bit_step(omega_2, m_net, J_b, 1e-12, M_S, M_C, w_s);
            assert_eq!(now, (b.m_f2, b.stuck), "omega_2 {omega_2}, m_net {m_net}");
        }
        assert_eq!(bit_friction_now(0.0, 400.0, M_S, M_C, w_s), (400.0, true));
        assert_eq!(bit_friction_now(3.0, 0.0, 0.0, 0.0, w_s), (0.0, false));
    }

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

    /// The step in which the bit reverses, integrated finely in time with the same law
    /// (friction against the motion, `M_S` from rest), against the split step: the same end
    /// speed and the same friction impulse, and the friction's work is negative.
    #[test]
    fn reversing_step_is_split_at_the_zero_crossing() {
        let (J_b, h, M_S, M_C, w_s) = (300.0, 1e-3, 1000.0, 600.0, 1.1);
        for (omega_2, m_net) in [(0.01, -5e3), (0.002, -2e4), (-0.01, 6e3), (0.5, -5e5)] {
            let r = bit_step(omega_2, m_net, J_b, h, M_S, M_C, w_s);
            assert!(!r.stuck);
            assert!(r.omega_2 * omega_2 < 0.0, "{omega_2}, {m_net}: {r:?}");
            // the split step in closed form
            let s_0 = omega_2.signum();
            let F_1 = slip_magnitude(omega_2, M_S, M_C, w_s);
            let tau_1 = J_b * omega_2 / (s_0 * F_1 - m_net);
            assert!(tau_1 > 0.0 && tau_1 < h);
            // the friction's work: -F_1 |omega| over the first part (mean speed omega_2 / 2),
            // -M_S |omega| over the second; both negative
            let work =
                -F_1 * 0.5 * omega_2.abs() * tau_1 - M_S * 0.5 * r.omega_2.abs() * (h - tau_1);
            assert!(work < 0.0);
            // a fine integration of the same law: speed and impulse agree
            let n = 100_000;
            let dt = h / n as f64;
            let (mut w, mut impulse) = (omega_2, 0.0);
            for _ in 0..n {
                let f = if w * s_0 > 0.0 { s_0 * F_1 } else { -s_0 * M_S };
                w += dt * (m_net - f) / J_b;
                impulse += dt * f;
            }
            assert!(
                (w - r.omega_2).abs() < 1e-4 * r.omega_2.abs(),
                "{w} vs {}",
                r.omega_2
            );
            assert!(
                (impulse - h * r.m_f2).abs() < 1e-4 * (h * M_S),
                "{impulse} vs {}",
                h * r.m_f2
            );
            // not the friction of the new direction over the whole step
            assert!((r.m_f2 + s_0 * M_S).abs() > 1e-3 * M_S);
        }
    }

    #[test]
    fn wall_step_stops_or_slows_and_never_reverses() {
        let (J, h, F) = (10.0, 1e-3, 200.0); // h F / J = 0.02 rad/s
        assert_eq!(wall_step(0.015, J, h, F), 0.0);
        assert_eq!(wall_step(-0.02, J, h, F), 0.0);
        assert!((wall_step(0.5, J, h, F) - 0.48).abs() < 1e-15);
        assert!((wall_step(-0.5, J, h, F) + 0.48).abs() < 1e-15);
        assert_eq!(wall_step(0.3, J, h, 0.0), 0.3);
    }
}
