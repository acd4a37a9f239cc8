//! Stuck-bit hold (design §11): while the bit is stuck on bottom, the string is wound by the
//! stiff speed PI at the reference speed instead of by PI_m.
//!
//! PI_m carries `(1 + K_m)` times the string torque in its integral part. With the bit stuck
//! the string is a spring `c` at the top and PI_m settles at
//! `omega_1 = omega_R K_I / (K_I + (1 + K_m) c)` (a third of the reference on the default
//! rig): the string winds slowly, the weight keeps rising, and the bit breaks free later, at a
//! larger breakaway torque, with more twist energy to release. The stiff PI holds the
//! reference, so the string winds at `c omega_R` and the bit frees as early as the breakaway
//! torque allows. PI_m (the damper the design places at the top) takes over again once the
//! bit turns faster than the reference, i.e. while it overshoots after the breakaway: that is
//! when its damping is needed.
//!
//! The bit speed is estimated from the motor side only: `m = c (phi_1 - phi_2)` gives the
//! quasi-static bit speed `omega_2_hat = omega_1 - mdot_hat / c` (design §11.1), with
//! `mdot_hat` from the torque estimator and `c` from the design model. The hold engages when,
//! with the bit on bottom, the string loaded in the turning direction, `omega_2_hat` falls
//! below [`ENGAGE`] of the reference (or at once on a start from rest), and it releases when
//! `omega_2_hat` exceeds [`RELEASE`] of it while the motor turns at [`ENGAGE`] of the
//! reference or faster, when the reference reverses or stops, or when the bit leaves the
//! bottom. A bit speed estimate above the reference with the motor nearly at rest is the
//! estimator's transient of a start from rest, not a bit that turns.
//!
//! Two rules keep the hold from ending on a transient it caused itself (design §11.2). It
//! engages only with the motor at or below the reference: above it (PI_m's overshoot, as
//! when the back-spin supervisor hands the string back) the stiff PI would brake the motor
//! to the reference with a torque step. And it does not release before it has lasted
//! [`MIN_HOLD_ESTIMATOR_TIMES`] estimator time constants `T_eo`: the torque step with which
//! the stiff PI takes over disturbs `mdot_hat` for about that long, and (11.1) reads the
//! swing as the bit turning faster than the reference. A release on such a reading, one
//! tool-side period of wait after it, would leave the stuck string to PI_m, which stalls.
//!
//! A start from rest with the bit on bottom engages the hold in its first sample: the bit is
//! held by its static friction and the string is not yet wound, so `m_hat` is zero and the
//! loaded-string condition cannot hold. Without it PI_m would answer the step of the
//! reference with its proportional part, the drive's full torque for the first samples, and
//! the hold engaging a few samples later would brake that back with a torque reversal. The
//! hold's ramp takes the motor up at [`HOLD_ACCEL_FRACTION`] of the drive's acceleration
//! instead.

/// Engage below this fraction of `|omega_R|` (bit speed estimate).
pub const ENGAGE: f64 = 0.35;
/// Release above this fraction of `|omega_R|` (bit speed estimate).
pub const RELEASE: f64 = 1.0;

/// The hold does not release before it has lasted this many estimator time constants
/// `T_eo` (design §11.2): the estimator's transient of the hold's own torque step.
pub const MIN_HOLD_ESTIMATOR_TIMES: f64 = 3.0;

/// A motor slower than this fraction of `|omega_R|` is at rest: a start from rest with the bit
/// on bottom engages the hold at once, whatever the string's torque estimate (design §11.2).
pub const AT_REST: f64 = 0.02;

/// The hold's reference approaches the speed reference at this fraction of the drive's
/// torque limit over the inertia (rad/s^2 per N.m/kg.m^2): the stiff PI takes the motor from
/// the speed it had when the hold engaged to the reference without a torque kick.
pub const HOLD_ACCEL_FRACTION: f64 = 0.1;

/// The hold lets go when the string torque reaches this fraction of the drive's torque limit:
/// a string that the drive cannot wind further belongs to the back-spin supervisor
/// (design §6), and a stiff loop pressing against the limit would chatter on it.
pub const HOLD_TORQUE_FRACTION: f64 = 0.8;
/// ... and engages only below this fraction (hysteresis against toggling at the limit).
pub const ENGAGE_TORQUE_FRACTION: f64 = 0.6;

/// Inputs of one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StuckBitInputs {
    /// speed reference in use (rad/s)
    pub omega_R: f64,
    /// measured motor speed (rad/s)
    pub omega_1: f64,
    /// estimated string torque (N.m) and its rate (N.m/s)
    pub m_hat: f64,
    pub mdot_hat: f64,
    /// string stiffness of the design model (N.m/rad)
    pub c: f64,
    pub bit_on_bottom: bool,
    /// the hold reference's rate of approach (rad/s per sample)
    pub d_omega: f64,
    /// time constant of the approach's end (s): within `tau_end d_omega / T` of `omega_R`
    /// the reference approaches it exponentially
    pub tau_end: f64,
    /// the drive's torque limit in use (N.m)
    pub M_max: f64,
    /// sample time (s) and the time after a release during which the hold does not engage
    /// again (s)
    pub T: f64,
    pub dwell: f64,
    /// the torque estimator's time constant `T_eo` (s)
    pub T_eo: f64,
    /// the hold does not release on the overshoot before it has lasted this long (s; the
    /// breakaway schedule's minimum, design §11.7)
    pub min_hold: f64,
}

/// The detector: one flag with hysteresis.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StuckBit {
    stuck: bool,
    /// speed reference of the hold (rad/s)
    omega_hold: f64,
    /// time left before the hold may engage again (s)
    wait: f64,
    /// time since the hold engaged (s)
    held: f64,
}

impl StuckBit {
    /// Quasi-static bit speed estimate (11.1) from the motor speed, the string torque's
    /// estimated rate and the string stiffness, rad/s.
    pub fn omega_2_hat(omega_1: f64, mdot_hat: f64, c: f64) -> f64 {
        omega_1 - mdot_hat / c
    }

    /// One sample; returns the speed reference while the hold is on. It engages at the
    /// measured motor speed and approaches `omega_R` by `d_omega` per sample.
    pub fn step(&mut self, u: &StuckBitInputs) -> Option<f64> {
        let s = u.omega_R.signum();
        let w_R = u.omega_R.abs();
        // the bit speed estimate in the turning direction
        let w_2 = s * Self::omega_2_hat(u.omega_1, u.mdot_hat, u.c);
        let turning = w_R > 0.0
            && u.bit_on_bottom
            && u.c > 0.0
            && s * u.m_hat < HOLD_TORQUE_FRACTION * u.M_max;
        self.wait = (self.wait - u.T).max(0.0);
        let engage = !self.stuck
            && self.wait <= 0.0
            && w_2 < ENGAGE * w_R
            && s * u.omega_1 <= w_R
            && (s * u.m_hat > 0.0 || u.omega_1.abs() < AT_REST * w_R)
            && s * u.m_hat < ENGAGE_TORQUE_FRACTION * u.M_max;
        if engage {
            // from the motor speed in the turning direction, not below 0 (the engagement
            // condition keeps it at or below omega_R)
            self.omega_hold = s * (s * u.omega_1).max(0.0);
            self.held = 0.0;
        } else if self.stuck {
            self.held += u.T;
        }
        let was = self.stuck;
        let overshoot = w_2 > RELEASE * w_R
            && s * u.omega_1 >= ENGAGE * w_R
            && self.held >= (MIN_HOLD_ESTIMATOR_TIMES * u.T_eo).max(u.min_hold);
        self.stuck = turning && (engage || (self.stuck && !overshoot));
        if !self.stuck {
            if was {
                // a bit that sticks again within a tool-side period is PI_m's to damp:
                // toggling between the two tunings at that rate would pump the string
                self.wait = u.dwell;
            }
            return None;
        }
        // a ramp at `d_omega` that ends in an exponential approach: the drive's acceleration
        // fades out instead of stopping at once. A step of acceleration puts the torque
        // estimate's inertia error `(J_1 - J_1_hat) domega_1/dt` into `mdot_hat` as a spike,
        // which reads as the bit breaking free (omega_2_hat above the reference) while it
        // is still stuck.
        let d = u.omega_R - self.omega_hold;
        let rate = if u.tau_end > 0.0 {
            (d.abs() * u.T / u.tau_end).min(u.d_omega)
        } else {
            u.d_omega
        };
        self.omega_hold += d.clamp(-rate, rate);
        Some(self.omega_hold)
    }

    pub fn stuck(&self) -> bool {
        self.stuck
    }

    pub fn omega_hold(&self) -> f64 {
        self.omega_hold
    }

    pub fn wait(&self) -> f64 {
        self.wait
    }

    pub fn held(&self) -> f64 {
        self.held
    }

    /// Forges the wait and the hold's age (a test of the state checks).
    #[cfg(test)]
    pub(crate) fn forge_times(&mut self, wait: f64, held: f64) {
        self.wait = wait;
        self.held = held;
    }
}

crate::state_codec! {
    StuckBit;
    [stuck, omega_hold, wait, held]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(omega_1: f64, mdot_hat: f64) -> StuckBitInputs {
        StuckBitInputs {
            omega_R: 6.0,
            omega_1,
            m_hat: 10e3,
            mdot_hat,
            c: 300.0,
            bit_on_bottom: true,
            d_omega: 0.5,
            tau_end: 0.0,
            M_max: 50e3,
            T: 0.01,
            dwell: 0.05,
            T_eo: 0.0,
            min_hold: 0.0,
        }
    }

    #[test]
    fn engages_on_a_winding_string_and_releases_on_the_overshoot() {
        let mut d = StuckBit::default();
        // bit turning at the motor speed: the string's torque is steady
        assert_eq!(d.step(&inputs(6.0, 0.0)), None);
        // the string winds at c omega_1 (motor sagged to 2 rad/s): the bit stands still; the
        // hold starts at the motor speed and approaches the reference by d_omega per sample
        assert_eq!(d.step(&inputs(2.0, 300.0 * 2.0)), Some(2.5));
        assert_eq!(d.step(&inputs(2.5, 300.0 * 2.5)), Some(3.0));
        // hysteresis: the bit at half the reference keeps the hold
        assert_eq!(d.step(&inputs(6.0, 300.0 * 3.0)), Some(3.5));
        for _ in 0..10 {
            d.step(&inputs(6.0, 300.0 * 6.0));
        }
        assert_eq!(d.omega_hold(), 6.0);
        // the string unwinds after the breakaway: the bit turns faster than the reference
        assert_eq!(d.step(&inputs(6.0, -300.0 * 1.0)), None);
        assert!(!d.stuck());
        // a bit that sticks again at once is left to PI_m for the dwell (5 samples)
        for _ in 0..4 {
            assert_eq!(d.step(&inputs(6.0, 300.0 * 6.0)), None);
        }
        assert_eq!(d.step(&inputs(6.0, 300.0 * 6.0)), Some(6.0));
    }

    #[test]
    fn a_fast_bit_estimate_with_the_motor_at_rest_keeps_the_hold() {
        let mut d = StuckBit::default();
        // start from rest: the hold engages on the winding string
        assert!(d.step(&inputs(0.1, 300.0 * 0.1)).is_some());
        // the estimator's transient: mdot_hat far below zero reads as a bit at 5 times the
        // reference while the motor barely turns
        assert!(d.step(&inputs(0.1, -300.0 * 30.0)).is_some());
        assert!(d.stuck());
        // the same estimate with the motor at ENGAGE of the reference releases
        assert_eq!(d.step(&inputs(ENGAGE * 6.0, -300.0 * 30.0)), None);
    }

    #[test]
    fn a_motor_above_the_reference_does_not_engage_the_hold() {
        // the string winds (bit stuck) while the motor overshoots the reference (6 rad/s):
        // the hold waits until PI_m has brought the motor back to the reference
        let mut d = StuckBit::default();
        assert_eq!(d.step(&inputs(6.5, 300.0 * 6.5)), None);
        assert_eq!(d.step(&inputs(6.0, 300.0 * 6.0)), Some(6.0));
        // the same in the reverse direction
        let mut d = StuckBit::default();
        let reverse = |omega_1: f64| StuckBitInputs {
            omega_R: -6.0,
            m_hat: -10e3,
            ..inputs(omega_1, 300.0 * omega_1)
        };
        assert_eq!(d.step(&reverse(-6.5)), None);
        assert_eq!(d.step(&reverse(-5.0)), Some(-5.5));
    }

    #[test]
    fn the_hold_outlasts_the_estimator_transient_of_its_own_torque_step() {
        // T_eo 0.1 s: no release within 3 T_eo (30 samples) of the engagement
        let u = |omega_1: f64, mdot_hat: f64| StuckBitInputs {
            T_eo: 0.1,
            ..inputs(omega_1, mdot_hat)
        };
        let mut d = StuckBit::default();
        assert!(d.step(&u(6.0, 300.0 * 6.0)).is_some());
        // mdot_hat swings below zero: (11.1) reads the bit at 2 times the reference
        for k in 1..=29 {
            assert!(d.step(&u(6.0, -300.0 * 6.0)).is_some(), "sample {k}");
        }
        assert!((d.held() - 0.29).abs() < 1e-9, "{}", d.held());
        // from 3 T_eo on the same reading releases (within the sample's rounding)
        let released = (0..2).any(|_| d.step(&u(6.0, -300.0 * 6.0)).is_none());
        assert!(released && !d.stuck());
    }

    #[test]
    fn a_start_from_rest_on_bottom_engages_at_once() {
        // motor at rest, string not wound (m_hat zero): the hold starts at rest and ramps
        let mut d = StuckBit::default();
        let rest = StuckBitInputs {
            m_hat: 0.0,
            ..inputs(0.0, 0.0)
        };
        assert_eq!(d.step(&rest), Some(0.5));
        // the same unloaded string with the motor turning is a bit that turns with it
        let mut d = StuckBit::default();
        assert_eq!(
            d.step(&StuckBitInputs {
                omega_1: 2.0 * AT_REST * 6.0,
                ..rest
            }),
            None
        );
        // and off bottom a start from rest is PI_m's
        let mut d = StuckBit::default();
        assert_eq!(
            d.step(&StuckBitInputs {
                bit_on_bottom: false,
                ..rest
            }),
            None
        );
    }

    #[test]
    fn never_engages_off_bottom_at_rest_or_against_the_load() {
        let mut d = StuckBit::default();
        let stuck = inputs(6.0, 300.0 * 6.0);
        for u in [
            StuckBitInputs {
                bit_on_bottom: false,
                ..stuck
            },
            StuckBitInputs {
                omega_R: 0.0,
                ..stuck
            },
            // a string loaded against the turning direction is not held by the bit
            StuckBitInputs {
                m_hat: -1e3,
                ..stuck
            },
            // a string wound close to the drive's limit is the supervisor's
            StuckBitInputs {
                m_hat: 41e3,
                ..stuck
            },
        ] {
            assert_eq!(d.step(&u), None, "{u:?}");
        }
        // reverse rotation: the same physics with the signs turned
        let reverse = StuckBitInputs {
            omega_R: -6.0,
            omega_1: -6.0,
            m_hat: -10e3,
            mdot_hat: -300.0 * 6.0,
            ..stuck
        };
        assert_eq!(d.step(&reverse), Some(-6.0));
        // lifting the bit releases the hold at once
        assert_eq!(
            d.step(&StuckBitInputs {
                bit_on_bottom: false,
                ..reverse
            }),
            None
        );
    }
}
