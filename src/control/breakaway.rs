//! Breakaway schedule (design §11.7): what the top does when a held bit breaks free.
//!
//! When the stuck-bit hold (§11.2) releases, the string's unloading wave `M_S - M_C` has
//! reached the top, and the bit swings up to 3-4.7 times the reference. PI_m, a damper at the
//! top, accelerates with the unloading and whips the motor to 2.2-3.2 times the reference.
//! The lowest peak of any top (§11.5) is reached by a different history: brake when the wave
//! arrives, accelerate to a plateau by the bit's peak, hold it while the bit swings down, and
//! drop back to the reference as the bit reaches the bottom of its swing. In the two-mass
//! picture the plateau is a posicast: a step of the top speed timed to the bit's swing so
//! that the swing ends at the reference instead of in a stick.
//!
//! The schedule runs that history open loop, with the stiff speed PI at the top:
//!
//! ```text
//! omega_R* = BRAKE_FLOOR omega_R  for 0 <= t < BRAKE_PERIODS T_2
//!          = P omega_R        for BRAKE_PERIODS T_2 <= t < PLATEAU_END_PERIODS T_2
//! P = 1 + KAPPA (m_rel - M_C) / (c omega_R T_2)                                  (11.5)
//! ```
//!
//! `t` from the release, `T_2 = 2 pi / Omega_02` the tool-side period, `m_rel` the string
//! torque at the release and `M_C` the torque of the sliding bit at the present weight
//! (`m_off + k W`, §11.6: the schedule needs the weight-on-bit reading and a known `k`).
//! `(m_rel - M_C) / c` is the twist the breakaway releases; over the plateau's length the
//! plateau winds about that twist back in. PI_m takes over at the plateau's end.
//!
//! It runs only where it was validated (§11.7):
//! - the unloading is at least [`MIN_UNLOADING`] of the torque at the release (a bit that
//!   slowed and sped up again under a rising weight releases at about `M_C`);
//! - `P_MIN <= P <= P_MAX`: smaller breakaways gain little, and on long strings a larger
//!   plateau let the bit stick again at the plateau's end;
//! - the drive reaches the plateau from half the reference within [`ACCEL_PERIODS`] of the
//!   tool-side period at the torque margin `M_max - M_C` left by the bit:
//!   `(P - 0.5) omega_R J_1 / (M_max - M_C) <= ACCEL_PERIODS T_2` (11.6);
//! - at most once per [`COOLDOWN_PERIODS`] tool-side periods: a bit that sticks again soon
//!   after a schedule is PI_m's.

/// Plateau gain of (11.5).
pub const KAPPA: f64 = 2.1;
/// The brake lasts this share of the tool-side period from the release.
pub const BRAKE_PERIODS: f64 = 0.06;
/// The brake's reference, as a share of the reference: braking to rest, the stiff PI would
/// carry the motor through zero (a back-spin of the motor on a freeing after the back-spin
/// supervisor's hold).
pub const BRAKE_FLOOR: f64 = 0.1;
/// The plateau ends (PI_m takes over) at this share of the tool-side period from the release.
pub const PLATEAU_END_PERIODS: f64 = 0.575;
/// Smallest unloading `m_rel - M_C`, as a share of `m_rel`, that starts the schedule.
pub const MIN_UNLOADING: f64 = 0.2;
/// Range of plateaus (over the reference) the schedule runs with.
pub const P_MIN: f64 = 1.4;
pub const P_MAX: f64 = 2.3;
/// Longest time (share of the tool-side period) the drive may need to reach the plateau (11.6).
pub const ACCEL_PERIODS: f64 = 0.2;
/// Tool-side periods after a schedule started during which no other one starts.
pub const COOLDOWN_PERIODS: f64 = 3.0;
/// While the schedule is armed, the stuck-bit hold lasts at least this share of the
/// tool-side period: a release earlier than the drill pipe's wave round trip (0.2-0.3 of the
/// period on the rigs measured) is the hold's own transient returning from the stuck bit, and
/// a schedule on a stuck bit winds it further.
pub const MIN_HOLD_PERIODS: f64 = 0.2;

/// What the schedule needs to know at the hold's release, magnitudes in the turning direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Release {
    /// string torque at the release (N.m)
    pub m_rel: f64,
    /// torque of the sliding bit at the present weight, `m_off + k W` (N.m)
    pub M_C: f64,
    /// string stiffness of the design model (N.m/rad)
    pub c: f64,
    /// speed reference (rad/s, > 0)
    pub omega_R: f64,
    /// tool-side period `2 pi / Omega_02` (s)
    pub period: f64,
    /// the drive's inertia (kg.m^2) and torque limit (N.m)
    pub J_1: f64,
    pub M_max: f64,
}

impl Release {
    /// The plateau `P` of (11.5) over the reference, or `None` where the schedule does not
    /// run (the conditions of the module documentation, but the cooldown).
    pub fn plateau(&self) -> Option<f64> {
        let unloading = self.m_rel - self.M_C;
        let valid = [
            self.m_rel,
            self.M_C,
            self.c,
            self.omega_R,
            self.period,
            self.J_1,
        ]
        .iter()
        .all(|v| v.is_finite())
            && self.c > 0.0
            && self.omega_R > 0.0
            && self.period > 0.0
            && self.J_1 > 0.0;
        if !valid || unloading < MIN_UNLOADING * self.m_rel || unloading <= 0.0 {
            return None;
        }
        let P = 1.0 + KAPPA * unloading / (self.c * self.omega_R * self.period);
        let margin = self.M_max - self.M_C;
        // (11.6)
        let reachable = margin > 0.0
            && (P - 0.5) * self.omega_R * self.J_1 / margin <= ACCEL_PERIODS * self.period;
        ((P_MIN..=P_MAX).contains(&P) && reachable).then_some(P)
    }
}

/// The schedule's state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BreakawaySchedule {
    /// running (the stiff PI follows the schedule)
    active: bool,
    /// time since the release (s)
    t: f64,
    /// plateau over the reference
    P: f64,
    /// time left before another schedule may start (s)
    cooldown: f64,
}

impl BreakawaySchedule {
    /// The hold released: starts the schedule when [`Release::plateau`] allows it and no
    /// schedule started within the cooldown. Returns whether it started.
    pub fn release(&mut self, r: &Release) -> bool {
        if self.cooldown > 0.0 {
            return false;
        }
        match r.plateau() {
            Some(P) => {
                *self = BreakawaySchedule {
                    active: true,
                    t: 0.0,
                    P,
                    cooldown: COOLDOWN_PERIODS * r.period,
                };
                true
            }
            None => false,
        }
    }

    /// Stops a running schedule (the hold engaged again, the bit left the bottom, the
    /// supervisor took the string, the reference stopped, the weight reading failed).
    pub fn cancel(&mut self) {
        self.active = false;
    }

    /// One sample of `T` s: the stiff PI's speed reference while the schedule runs, `None`
    /// once it has ended (PI_m's from then on). `omega_R` is the reference in use (signed),
    /// `period` the tool-side period.
    pub fn step(&mut self, T: f64, period: f64, omega_R: f64) -> Option<f64> {
        self.cooldown = (self.cooldown - T).max(0.0);
        if !self.active {
            return None;
        }
        let t = self.t;
        if t >= PLATEAU_END_PERIODS * period {
            self.active = false;
            return None;
        }
        self.t += T;
        Some(if t < BRAKE_PERIODS * period {
            BRAKE_FLOOR * omega_R
        } else {
            self.P * omega_R
        })
    }

    pub fn active(&self) -> bool {
        self.active
    }

    /// Plausibility of a state read: finite, non-negative times, a plateau in range.
    pub fn check(&self) -> Result<(), String> {
        let finite = [self.t, self.P, self.cooldown]
            .iter()
            .all(|v| v.is_finite());
        let plateau = self.P == 0.0 || (P_MIN..=P_MAX).contains(&self.P);
        if !finite
            || self.t < 0.0
            || self.cooldown < 0.0
            || !plateau
            || (self.active && self.P == 0.0)
        {
            return Err("controller state: implausible breakaway schedule".into());
        }
        Ok(())
    }
}

crate::state_codec! {
    BreakawaySchedule;
    [active, t, P, cooldown]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The default rig's start-up at 60 rpm and 15 t (design §11.7).
    fn default_release() -> Release {
        Release {
            m_rel: 14.4e3,
            M_C: 7.95e3,
            c: 305.0,
            omega_R: 2.0 * std::f64::consts::PI,
            period: 6.86,
            J_1: 3000.0,
            M_max: 50e3,
        }
    }

    #[test]
    fn the_plateau_winds_back_the_released_twist() {
        let r = default_release();
        let P = r.plateau().unwrap();
        // (11.5): P - 1 = KAPPA (m_rel - M_C) / (c omega_R T_2)
        let twist = (r.m_rel - r.M_C) / r.c;
        assert!((P - 1.0 - KAPPA * twist / (r.omega_R * r.period)).abs() < 1e-12);
        assert!((P - 2.03).abs() < 0.01, "{P}");
        // the extra angle the plateau turns over its length is about the released twist
        let plateau_length = (PLATEAU_END_PERIODS - BRAKE_PERIODS) * r.period;
        let extra = (P - 1.0) * r.omega_R * plateau_length;
        assert!((extra / twist - 1.08).abs() < 0.01, "{}", extra / twist);
    }

    #[test]
    fn small_unreachable_or_slowdown_releases_are_left_to_pi_m() {
        let r = default_release();
        // a slowdown under a rising weight: released at about the sliding torque
        assert_eq!(
            Release {
                M_C: 0.85 * r.m_rel,
                ..r
            }
            .plateau(),
            None
        );
        // a small breakaway: P below P_MIN
        let small = Release { m_rel: 10e3, ..r };
        assert!(small.m_rel - small.M_C >= MIN_UNLOADING * small.m_rel);
        assert_eq!(small.plateau(), None);
        // a large one on a long string: P above P_MAX
        assert_eq!(Release { c: 150.0, ..r }.plateau(), None);
        // a heavy drive that cannot reach the plateau in time (11.6)
        let heavy = Release { J_1: 8000.0, ..r };
        let P = Release {
            J_1: 3000.0,
            ..heavy
        }
        .plateau()
        .unwrap();
        assert!((P - 0.5) * r.omega_R * 8000.0 / (r.M_max - r.M_C) > ACCEL_PERIODS * r.period);
        assert_eq!(heavy.plateau(), None);
        // no torque margin left, or nonsense inputs
        assert_eq!(Release { M_max: r.M_C, ..r }.plateau(), None);
        assert_eq!(Release { c: f64::NAN, ..r }.plateau(), None);
        assert_eq!(Release { omega_R: 0.0, ..r }.plateau(), None);
    }

    #[test]
    fn brake_plateau_and_hand_over_follow_the_tool_side_period() {
        let r = default_release();
        let P = r.plateau().unwrap();
        let mut s = BreakawaySchedule::default();
        assert!(s.release(&r));
        let T = 0.005;
        let n = (r.period / T) as usize;
        let mut refs = vec![];
        for _ in 0..n {
            refs.push(s.step(T, r.period, -r.omega_R));
        }
        let brake = refs
            .iter()
            .take_while(|w| **w == Some(-BRAKE_FLOOR * r.omega_R))
            .count();
        let plateau = refs[brake..]
            .iter()
            .take_while(|w| **w == Some(-P * r.omega_R))
            .count();
        assert_eq!(brake, (BRAKE_PERIODS * r.period / T).ceil() as usize);
        assert_eq!(
            brake + plateau,
            (PLATEAU_END_PERIODS * r.period / T).ceil() as usize
        );
        assert!(refs[brake + plateau..].iter().all(|w| w.is_none()));
        assert!(!s.active());
        // within the cooldown no second schedule starts; after it one does
        assert!(!s.release(&r));
        for _ in 0..((COOLDOWN_PERIODS - 1.0) * r.period / T) as usize + 1 {
            s.step(T, r.period, r.omega_R);
        }
        assert!(s.release(&r));
        s.cancel();
        assert_eq!(s.step(T, r.period, r.omega_R), None);
    }

    #[test]
    fn a_forged_state_is_refused() {
        let mut s = BreakawaySchedule::default();
        assert!(s.check().is_ok());
        s.release(&default_release());
        assert!(s.check().is_ok());
        for bad in [
            BreakawaySchedule {
                t: -1.0,
                ..s.clone()
            },
            BreakawaySchedule {
                P: 5.0,
                ..s.clone()
            },
            BreakawaySchedule {
                P: 0.0,
                ..s.clone()
            },
            BreakawaySchedule {
                cooldown: f64::NAN,
                ..s.clone()
            },
        ] {
            assert!(bad.check().is_err(), "{bad:?}");
        }
    }
}
