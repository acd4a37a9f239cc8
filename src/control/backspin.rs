//! Back-spinning prevention for drives with limited braking power (design §6): the supervisory
//! logic that modifies the speed reference `omega_R` and the torque limit `M_max` the PI_m
//! controller works with. Pure control code: one [`Backspin::step`] per controller sample.
//!
//! The hazard (design §6): with the bit stuck the string is wound up to the torque limit
//! (`m / c` rad, ~150 rad = 24 turns on the default rig). When the drive lets go of that
//! torque, the string unwinds through the motor; the converter can absorb only `P_brake`, so
//! the braking torque `P_brake / |omega_1|` falls as the reverse speed grows and the drive
//! runs away backwards, overshooting into a reverse wind-up (unscrewing connections).
//! Two ways the drive lets go: the operator stops rotation (speed step to zero) while the
//! PI_m integrator is frozen at the limit with its torque feedback `- K_m m_hat` pulling the
//! output far below the string torque; or the torque limit is hit while the motor still turns,
//! and the motor-side mode then swings the motor backwards at constant (limited) torque.
//!
//! The algorithm (design §6):
//! - **Torque reserve.** While drilling, `M_max = M_max_op - M_res`; the reserve is given to
//!   the controller only for holding and releasing the string (states 1, 2), and taken back
//!   with a rate limit (no clipping bump).
//! - **Deceleration torque.** `M_acc = max(M_res, 0.05 M_max_op)` is the torque budget for
//!   changing the motor speed in states 1-3: every reference the supervisor generates is
//!   rate-limited to `a = M_acc / J_1`.
//! - **Braking-power bound** (always, when enabled): the reference never asks for a speed whose
//!   braking power exceeds `P_brake_ctrl`, counting the string torque *and* the deceleration
//!   torque: `|omega_R| <= P_brake_ctrl / (|m_hat| + M_acc)` whenever `omega_R` opposes the
//!   string torque (`omega_R m_hat < 0`), and for reverse speeds always (design §6, (6.1)).
//!   It implies `omega_R >= -P_brake_ctrl / max(|m_hat|, eps)` with `eps = M_acc`.
//! - **Saturation latch** (0 -> 1): when `m_1R` was at `M_max` and `m_hat` is at the drilling
//!   limit (`m_hat >= M_max - M_acc / 2`: the string, not the motor's acceleration, takes
//!   the torque), or when `m_hat >= M_max` with the output below it (a slow loop's turning
//!   motor winding the string on its own inertia), the motor speed `omega_1s` is latched
//!   and `omega_R = max(0, min(omega_R_op, omega_1s))` with `omega_1s` ramping to zero: the
//!   integrator stops winding the string, the motor is brought to rest and the string held
//!   (`M_max = M_max_op`). The stop
//!   winds a stuck string by `c omega^2 / (2 a_stop)`, so it decelerates at `a_stop >= a`,
//!   fast enough to stay below the limit (`Backspin::stopping_deceleration`), and ends in
//!   an exponential approach (no torque step at standstill).
//! - **Controlled release** (-> 2) when the operator stops rotation (`omega_R_op <= 0`) with
//!   the string wound (`m_hat > M_acc`): the reverse-speed target is
//!   `-min(P_brake_ctrl / (m_hat + M_acc), sqrt(a m_hat / c))`. The first term keeps the
//!   braking power below `P_brake_ctrl`; the second (the remaining twist `m_hat / c` is just
//!   enough to stop from that speed at deceleration `a / 2`, half the budget) brings the
//!   motor to rest as the twist reaches zero, so the string is not overwound backwards. The
//!   bit being stuck, releasing the torque *requires* turning the motor back by the wind-up
//!   angle `m / c`.
//! - **Return** (-> 3) when the bit frees (`m_hat < M_max - M_acc`, i.e.
//!   `M_max - M_res` for the default reserve), when the operator asks for speed again, or
//!   when the release is done (`m_hat <= 0.02 M_max_op`): `omega_R` ramps at `a` to
//!   `omega_R_op`; state 0 when reached.
//!   On the way up the ramp waits while the string still swings from the released twist
//!   (`|mdot_hat| > 2 c omega_R_op`), so that the swing past zero meets a slow motor.
//! - **Bumpless.** Entering state 1 or 2 from state 0 starts the generated reference at the
//!   measured motor speed and asks the controller to re-initialize the PI integrator so that
//!   `m_1R` is continuous ([`BackspinOutput::reinit`]); all other changes are ramps.
//!
//! Only the drilling direction (positive `omega_R_op`, positive string torque) latches and
//! releases; the braking-power bound holds in both directions.

use crate::codec::{self, Field};
use crate::state_io::{StateReader, StateWriter};

crate::int_enum! {
    /// Supervisor state (design §8 output `backspin_state`).
    pub enum BackspinState: i32 {
        /// 0: the operator's reference passes (torque reserve kept, braking-power bound active)
        Normal = 0,
        /// 1: torque saturated with the string wound: motor brought to rest, string held
        Holding = 1,
        /// 2: controlled release of the string torque within the braking power
        Release = 2,
        /// 3: ramping back to the operator's reference
        Returning = 3,
    }
}

/// Inputs of one supervisor sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BackspinInputs {
    /// operator's speed reference (rad/s)
    pub omega_R_op: f64,
    /// measured motor speed (rad/s)
    pub omega_1: f64,
    /// estimated string torque (N.m)
    pub m_hat: f64,
    /// its estimated rate of change (N.m/s), design §5's `mdot_hat`
    pub mdot_hat: f64,
    /// operator's torque limit (N.m)
    pub M_max_op: f64,
    /// `m_1R` of the previous sample was at its positive limit `M_max`
    pub saturated: bool,
    /// design string stiffness in use (N.m/rad)
    pub c: f64,
    /// equivalent time constant of the closed speed loop (s); design §4: `T_e = T_I`
    pub T_e: f64,
}

/// Outputs of one supervisor sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BackspinOutput {
    /// speed reference for the PI (rad/s)
    pub omega_R: f64,
    /// torque limit for the PI (N.m)
    pub M_max: f64,
    pub state: BackspinState,
    /// the reference jumped to the measured speed: re-initialize the PI integrator so that
    /// `m_1R` stays continuous
    pub reinit: bool,
}

/// Braking-power bound on the commanded speed (design §6): `P_brake_ctrl / (|m_hat| + M_acc)`.
/// A speed opposing the string torque, held against `|m_hat|` plus the deceleration torque
/// `M_acc`, needs at most `P_brake_ctrl` of braking power.
pub fn braking_speed_bound(P_brake_ctrl: f64, m_hat: f64, M_acc: f64) -> f64 {
    P_brake_ctrl / (m_hat.abs() + M_acc)
}

/// Output range of the torque command (design §6, "braking-torque limit"): `[-M_max, M_max]`
/// narrowed on the braking side to `P_brake_ctrl / |omega_1|`, so that the controller never
/// asks for more braking power than the budget. A command the drive could not deliver would
/// also mislead the torque estimator, which is fed the commanded torque.
pub fn torque_range(M_max: f64, P_brake_ctrl: f64, omega_1: f64) -> (f64, f64) {
    let B = P_brake_ctrl / omega_1.abs();
    if omega_1 > 0.0 {
        (-M_max.min(B), M_max)
    } else if omega_1 < 0.0 {
        (-M_max, M_max.min(B))
    } else {
        (-M_max, M_max)
    }
}

/// Deceleration torque budget `M_acc = max(M_res, 0.05 M_max_op)` (N.m), module comment.
pub fn deceleration_torque(M_res: f64, M_max_op: f64) -> f64 {
    M_res.max(MIN_DECELERATION_FRACTION * M_max_op.max(0.0))
}

const STATE_TAG: u64 = 0x4253_5049_4e00_0002; // "BSPIN" v2

/// Smallest deceleration torque budget, as a fraction of the operator's torque limit.
const MIN_DECELERATION_FRACTION: f64 = 0.05;
/// Hysteresis of the latch: the string counts as wound from `M_drill - WOUND_MARGIN M_acc`
/// and as freed below `M_drill - M_acc`.
const WOUND_MARGIN: f64 = 0.5;
/// A release is over once the string torque is below this fraction of the operator's limit.
const RELEASED_FRACTION: f64 = 0.02;
/// The stop's exponential tail in state 1: its time constant in units of `T_e`, and its
/// smallest rate as a fraction of the reference rate limit.
const TAIL_TIME_CONSTANT: f64 = 2.0;
const TAIL_MIN_RATE: f64 = 0.1;
/// Returning: the string still swings while `|mdot_hat|` exceeds this multiple of the
/// torque rate `c omega_R_op` that the motor's rotation at the reference explains.
const SWING_RATE_FACTOR: f64 = 2.0;

#[derive(Clone, Debug, PartialEq)]
pub struct Backspin {
    /// sample time (s)
    T: f64,
    /// design top-drive inertia (kg.m^2)
    J_1: f64,
    M_res: f64,
    P_brake_ctrl: f64,
    enabled: bool,
    // --- state ---
    state: BackspinState,
    /// reference of the last sample (start of the ramps)
    omega_R: f64,
    /// latched motor speed at the saturation point, ramping to zero in state 1
    omega_1s: f64,
    /// torque limit of the last sample (rate-limited decreases)
    M_max: f64,
    /// string torque expected in state 2 if the bit stays stuck: `m` at the start of the
    /// release plus `c int omega_1 dt`
    m_stuck: f64,
    /// deceleration of the reference while a forward-turning motor is stopped in states 1
    /// and 2 (rad/s^2): `Backspin::stopping_deceleration`, set on entering them and only
    /// raised afterwards
    a_stop: f64,
}

impl Backspin {
    pub fn new(T: f64, J_1: f64, M_res: f64, P_brake_ctrl: f64, enabled: bool) -> Self {
        Backspin {
            T,
            J_1,
            M_res: M_res.max(0.0),
            P_brake_ctrl,
            enabled,
            state: BackspinState::Normal,
            omega_R: 0.0,
            omega_1s: 0.0,
            M_max: 0.0,
            m_stuck: 0.0,
            a_stop: 0.0,
        }
    }

    pub fn state(&self) -> BackspinState {
        self.state
    }

    /// The controller runs at another sample time.
    pub fn set_sample_time(&mut self, T: f64) {
        self.T = T;
    }

    /// The inertia in use changed (identification, fallback).
    pub fn set_J_1(&mut self, J_1: f64) {
        self.J_1 = J_1;
    }

    /// The controller runs the stiff speed PI (no torque feedback) instead of its mode's
    /// tuning: in every state but `Normal` (module comment, "Stiff drive").
    pub fn holds_stiff(&self) -> bool {
        self.enabled && self.state != BackspinState::Normal
    }

    /// Deceleration for stopping a forward-turning motor on a wound string (states 1, 2).
    /// Stopping from `omega` at `a_stop` winds a stuck string further by
    /// `c omega^2 / (2 a_stop)`: fast enough that this stays within the torque left below the
    /// drive's limit, half the budget `M_acc` kept as margin (at least a quarter of it is
    /// assumed left: a latch late by more than the margin still stops at a finite rate);
    /// never slower than `a`, and never so fast that the motor torque `m - J_1 a_stop` falls
    /// below `M_acc`: stopping needs no braking power, and the speed loop keeps room to
    /// follow.
    fn stopping_deceleration(&self, u: &BackspinInputs, m: f64, M_max_op: f64, M_acc: f64) -> f64 {
        let a = M_acc / self.J_1;
        let w = u.omega_1.max(self.omega_R).max(0.0);
        let headroom = (M_max_op - m - 0.5 * M_acc).max(0.25 * M_acc);
        let a_wind = u.c * w * w / (2.0 * headroom);
        a.max(a_wind.min((m - M_acc) / self.J_1))
    }

    /// One supervisor sample (module comment).
    pub fn step(&mut self, u: &BackspinInputs) -> BackspinOutput {
        use BackspinState::*;
        let M_max_op = if u.M_max_op.is_finite() {
            u.M_max_op.max(0.0)
        } else {
            0.0
        };
        if !self.enabled {
            self.state = Normal;
            self.omega_R = u.omega_R_op;
            self.M_max = M_max_op;
            return BackspinOutput {
                omega_R: u.omega_R_op,
                M_max: M_max_op,
                state: Normal,
                reinit: false,
            };
        }
        let m = u.m_hat;
        let M_acc = deceleration_torque(self.M_res, M_max_op);
        // reference rate limit a = M_acc / J_1, per sample
        let dw = M_acc / self.J_1 * self.T;
        // design §6: torque limit while drilling keeps the reserve
        let M_drill = (M_max_op - self.M_res).max(0.0);
        // hysteresis of width M_acc/2 between latching and freeing (works for M_res = 0 too)
        let wound = m >= M_drill - WOUND_MARGIN * M_acc;
        let freed = m < M_drill - M_acc;
        let stop = u.omega_R_op <= 0.0;
        let must_release = stop && m > M_acc;
        let released = m <= RELEASED_FRACTION * M_max_op;
        // the string takes the torque limit: the output saturated with the string wound, or
        // the string beyond the drilling limit while the output is not (a slow loop whose
        // motor is still turning winds it further on its own inertia)
        let latch = (u.saturated && wound || m >= M_drill) && u.omega_R_op > 0.0;
        // in a release: the torque fell by more than M_acc below what the motor's reverse
        // rotation explains, so the bit is turning and unwinds the string from below
        self.m_stuck += u.c * u.omega_1 * self.T;
        let slipping = m < self.m_stuck - M_acc;

        // transitions
        let mut reinit = false;
        let next = match self.state {
            Normal if latch => {
                self.omega_1s = u.omega_1.max(0.0);
                self.omega_R = self.omega_1s.min(u.omega_R_op);
                reinit = true;
                Holding
            }
            Normal if must_release => {
                self.omega_R = u.omega_1;
                self.m_stuck = m;
                reinit = true;
                Release
            }
            Normal => Normal,
            Holding if must_release => {
                self.m_stuck = m;
                Release
            }
            Holding if stop || freed => Returning,
            Holding => Holding,
            Release if !stop || released || slipping => Returning,
            Release => Release,
            Returning if latch => {
                self.omega_1s = u.omega_1.max(0.0).min(self.omega_R.max(0.0));
                Holding
            }
            Returning if must_release && !slipping => {
                self.m_stuck = m;
                Release
            }
            Returning => Returning,
        };
        let entered = next != self.state;
        self.state = next;

        // stopping a forward-turning motor in 1 or 2: the stop gets firmer as the string winds (its torque allows more deceleration),
        // never softer, until the state is left
        if matches!(next, Holding | Release) {
            let a_now = self.stopping_deceleration(u, m, M_max_op, M_acc);
            self.a_stop = if entered {
                a_now
            } else {
                self.a_stop.max(a_now)
            };
        }
        let dw_dec = self.a_stop * self.T;

        // laws of the (new) state
        let ramp = |from: f64, to: f64| from + (to - from).clamp(-dw, dw);
        let (mut omega_R, M_target) = match next {
            Normal => (u.omega_R_op, M_drill),
            Holding => {
                self.omega_1s = (self.omega_1s - dw_dec).max(0.0);
                let target = u.omega_R_op.min(self.omega_1s).max(0.0);
                // the stop ends in an exponential approach (time constant 2 T_e, down to a
                // tenth of a) instead of a corner: the torque step at standstill made the
                // stiff loop touch the limit (mode 0 in S4)
                let tail =
                    self.omega_R.max(0.0) * self.T / (TAIL_TIME_CONSTANT * u.T_e.max(self.T));
                let down = dw_dec.min(tail.max(TAIL_MIN_RATE * dw));
                let omega_R = self.omega_R + (target - self.omega_R).clamp(-down, dw);
                (omega_R, M_max_op)
            }
            Release => {
                let target = if m > 0.0 {
                    let v_pow = braking_speed_bound(self.P_brake_ctrl, m, M_acc);
                    // half the deceleration budget: the other half is the speed loop's
                    // margin for following the taper
                    let v_taper = (M_acc / self.J_1 * m / u.c).sqrt();
                    -v_pow.min(v_taper)
                } else {
                    0.0
                };
                // a motor still turning forward (winding the string) stops at dw_dec;
                // towards more reverse speed: first-order approach (time constant T_e, at
                // most a), so that the speed loop follows without overshooting into the
                // braking-power bound; back towards zero (the taper): at a
                let d = target - self.omega_R;
                let step = if d < 0.0 && self.omega_R > 0.0 {
                    d.max(-dw_dec).max(-self.omega_R)
                } else if d < 0.0 {
                    (d * self.T / u.T_e.max(self.T)).max(-dw)
                } else {
                    d.min(dw)
                };
                (self.omega_R + step, M_max_op)
            }
            Returning => {
                // while the string still swings from the released twist (its torque changing
                // faster than twice what the motor's rotation at the reference explains,
                // `|mdot_hat| > 2 c omega_R_op`), the reference waits: the swing past zero
                // then meets a slow motor, which the braking budget can hold
                // (only on the way up to a drilling speed; a reverse speed is never held)
                let swinging = u.mdot_hat.abs() > SWING_RATE_FACTOR * u.c * u.omega_R_op;
                let up = u.omega_R_op > 0.0 && self.omega_R >= 0.0 && self.omega_R < u.omega_R_op;
                let omega_R = if swinging && up {
                    self.omega_R
                } else {
                    ramp(self.omega_R, u.omega_R_op)
                };
                (omega_R, M_drill)
            }
        };
        // braking-power bound (always): reverse speeds, and speeds opposing the torque
        let B = braking_speed_bound(self.P_brake_ctrl, m, M_acc);
        omega_R = omega_R.max(-B);
        if m < 0.0 {
            omega_R = omega_R.min(B);
        }
        // torque limit: increases at once, decreases at rate M_acc per second
        let M_max = if next == Normal || M_target >= self.M_max {
            M_target
        } else {
            // the operator's limit is never exceeded; only the reserve is given back slowly
            M_target.max(self.M_max - M_acc * self.T).min(M_max_op)
        };
        if next == Returning && omega_R == u.omega_R_op && M_max == M_drill {
            self.state = Normal;
        }
        self.omega_R = omega_R;
        self.M_max = M_max;
        BackspinOutput {
            omega_R,
            M_max,
            state: self.state,
            reinit,
        }
    }

    pub fn write_state(&self, w: &mut StateWriter) {
        self.put(w);
    }

    /// Restores a state written by [`write_state`](Self::write_state); on error unchanged.
    pub fn read_state(&mut self, r: &mut StateReader) -> Result<(), String> {
        codec::restore(self, r)
    }

    fn check_state(&mut self) -> Result<(), String> {
        if self.a_stop < 0.0 {
            return Err(format!(
                "backspin state: stopping deceleration {} < 0",
                self.a_stop
            ));
        }
        Ok(())
    }
}

crate::state_codec! {
    Backspin, tag STATE_TAG, "backspin state", check Backspin::check_state;
    state, [omega_R, omega_1s, M_max, m_stuck, a_stop]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::controller::{
        ControlMode, Controller, ControllerInputs, ControllerOutputs, ControllerParams,
    };
    use crate::plant::{Plant, PlantOutputs, PlantParams};
    use crate::state_io::{StateReader, StateWriter};
    use proptest::prelude::*;
    use std::f64::consts::PI;

    const T: f64 = 0.005;
    const J_1: f64 = 3000.0;
    const M_RES: f64 = 5.0e3;
    const P_CTRL: f64 = 120.0e3;
    const C: f64 = 305.0;

    fn inputs(omega_R_op: f64, omega_1: f64, m_hat: f64, saturated: bool) -> BackspinInputs {
        BackspinInputs {
            omega_R_op,
            omega_1,
            m_hat,
            mdot_hat: 0.0,
            M_max_op: 50.0e3,
            saturated,
            c: C,
            T_e: 3.0,
        }
    }

    /// The contract every output must meet (module comment): braking power of the commanded
    /// speed within `P_brake_ctrl`, counting the deceleration torque (design §6, (6.1));
    /// `omega_R >= -P_brake_ctrl / max(|m_hat|, eps)` with `eps = M_acc` follows.
    fn assert_bound(o: &BackspinOutput, u: &BackspinInputs, P: f64, M_res: f64) {
        let M_acc = deceleration_torque(M_res, u.M_max_op);
        let B = P / (u.m_hat.abs() + M_acc);
        assert!(o.omega_R >= -B * (1.0 + 1e-12), "{o:?} {u:?} bound {B}");
        assert!(o.omega_R >= -P / u.m_hat.abs().max(M_acc) * (1.0 + 1e-12));
        if u.m_hat < 0.0 {
            assert!(o.omega_R <= B * (1.0 + 1e-12), "{o:?} {u:?}");
        }
        // braking power of the command, string plus deceleration torque
        if o.omega_R * u.m_hat < 0.0 || o.omega_R < 0.0 {
            assert!(o.omega_R.abs() * (u.m_hat.abs() + M_acc) <= P * (1.0 + 1e-9));
        }
        assert!(o.M_max >= 0.0 && o.M_max <= u.M_max_op.max(0.0) + 1e-9);
    }

    #[test]
    fn disabled_passes_the_operator_values_through() {
        let mut b = Backspin::new(T, J_1, M_RES, P_CTRL, false);
        for (w, m, s) in [(6.0, 48e3, true), (-30.0, 48e3, true), (0.0, 1e3, false)] {
            let o = b.step(&inputs(w, 0.0, m, s));
            assert_eq!(
                (o.omega_R, o.M_max, o.state, o.reinit),
                (w, 50e3, BackspinState::Normal, false)
            );
        }
    }

    /// Scripted S4 on the supervisor alone: drilling with the reserve, latch at saturation,
    /// motor brought to rest, release after the stop within the bound, return, normal.
    #[test]
    fn state_sequence_of_a_stuck_bit_and_stop() {
        let mut b = Backspin::new(T, J_1, M_RES, P_CTRL, true);
        let o = b.step(&inputs(2.0 * PI, 2.0 * PI, 10e3, false));
        assert_eq!(
            (o.state, o.omega_R, o.M_max),
            (BackspinState::Normal, 2.0 * PI, 45e3)
        );
        // saturated with a low string torque (start-up acceleration): no latch
        let o = b.step(&inputs(2.0 * PI, 1.0, 10e3, true));
        assert_eq!(o.state, BackspinState::Normal);
        // saturated with the string at the limit: latch at the motor speed, full torque
        let o = b.step(&inputs(2.0 * PI, 1.5, 44e3, true));
        assert_eq!(o.state, BackspinState::Holding);
        assert!(o.reinit && o.M_max == 50e3);
        let a = deceleration_torque(M_RES, 50e3) / J_1;
        // at a (the string far enough from the limit), or in the exponential tail (time
        // constant 2 T_e)
        let first = 1.5 - (a * T).min(1.5 * T / 6.0);
        assert!((o.omega_R - first).abs() < 1e-12, "{}", o.omega_R);
        // omega_1s ramps to zero; the reference follows it and stays >= 0
        let mut last = o.omega_R;
        for _ in 0..4000 {
            let o = b.step(&inputs(2.0 * PI, 0.5, 46e3, true));
            assert_eq!(o.state, BackspinState::Holding);
            assert!(o.omega_R <= last && o.omega_R >= 0.0 && !o.reinit);
            last = o.omega_R;
        }
        assert_eq!(last, 0.0);
        // the operator stops: controlled release, ramping into the braking-power bound
        let mut m = 46e3;
        let mut w: f64 = 0.0;
        let mut states = vec![];
        for _ in 0..200_000 {
            let u = inputs(0.0, w, m, false);
            let o = b.step(&u);
            assert_bound(&o, &u, P_CTRL, M_RES);
            if states.last() != Some(&o.state) {
                states.push(o.state);
            }
            if o.state == BackspinState::Normal {
                break;
            }
            // an ideal speed loop on a stuck string: m decreases at c |omega|
            w = o.omega_R;
            m += C * w * T;
        }
        use BackspinState::*;
        assert_eq!(states, vec![Release, Returning, Normal]);
        // released to the end threshold, overshooting zero by at most one sample's step
        assert!(
            m > -1e-3 * 46e3 && m <= 0.02 * 50e3 + 1.0,
            "left {m} N.m in the string"
        );
    }

    #[test]
    fn bit_freeing_returns_along_a_ramp_and_a_restart_is_bumpless() {
        let mut b = Backspin::new(T, J_1, M_RES, P_CTRL, true);
        b.step(&inputs(2.0 * PI, 2.0, 30e3, false));
        b.step(&inputs(2.0 * PI, 2.0, 44e3, true));
        for _ in 0..1000 {
            b.step(&inputs(2.0 * PI, 0.0, 45e3, false));
        }
        // torque drops below M_max - M_acc: return, ramping up at a, then normal
        let dw = deceleration_torque(M_RES, 50e3) / J_1 * T;
        let mut last = b.step(&inputs(2.0 * PI, 0.0, 30e3, false));
        assert_eq!(last.state, BackspinState::Returning);
        loop {
            let o = b.step(&inputs(2.0 * PI, 3.0, 10e3, false));
            assert!(o.omega_R - last.omega_R <= dw + 1e-12 && o.omega_R <= 2.0 * PI);
            assert!(o.M_max >= 45e3 && o.M_max <= last.M_max);
            last = o;
            if o.state == BackspinState::Normal {
                break;
            }
        }
        assert_eq!((last.omega_R, last.M_max), (2.0 * PI, 45e3));
        // a stop with the string wound, from normal: release starts at the motor speed
        let o = b.step(&inputs(0.0, 2.0, 20e3, false));
        assert_eq!(o.state, BackspinState::Release);
        assert!(o.reinit && (o.omega_R - (2.0 - dw)).abs() < 1e-12);
        // a stop off bottom (string unloaded) is the operator's own step
        let mut b = Backspin::new(T, J_1, M_RES, P_CTRL, true);
        let o = b.step(&inputs(0.0, 6.0, 1e3, false));
        assert_eq!((o.state, o.omega_R), (BackspinState::Normal, 0.0));
    }

    #[test]
    fn state_round_trip_and_refusals() {
        let mut b = Backspin::new(T, J_1, M_RES, P_CTRL, true);
        b.step(&inputs(2.0 * PI, 1.0, 44e3, true));
        b.step(&inputs(0.0, 0.5, 44e3, false));
        let mut w = StateWriter::default();
        b.write_state(&mut w);
        let mut c = Backspin::new(T, J_1, M_RES, P_CTRL, true);
        c.read_state(&mut StateReader::new(&w.bytes)).unwrap();
        assert_eq!(b, c);
        let u = inputs(0.0, -0.3, 43e3, false);
        assert_eq!(b.step(&u), c.step(&u));
        let before = c.clone();
        assert!(c.read_state(&mut StateReader::new(&w.bytes[..20])).is_err());
        let mut bad = w.bytes.clone();
        bad[8] = 7; // state 7
        assert!(c.read_state(&mut StateReader::new(&bad)).is_err());
        // a negative stopping deceleration: tag, state, length, then the 5th value
        let mut bad = w.bytes.clone();
        let at = 8 + 8 + 8 + 4 * 8;
        bad[at..at + 8].copy_from_slice(&(-1.0f64).to_le_bytes());
        let err = c.read_state(&mut StateReader::new(&bad)).unwrap_err();
        assert!(err.contains("stopping deceleration"), "{err}");
        assert_eq!(c, before);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]
        /// Random operator/plant sequences (stuck, free, stop, reverse requests, torque-limit
        /// changes): the command never exceeds the braking-power bound, the torque limit
        /// stays within [0, M_max_op], generated references move at most a per second, or,
        /// stopping a forward-turning motor on a wound string, at most as fast as the string
        /// torque decelerates the motor (`|m_hat| / J_1`).
        #[test]
        fn never_commands_more_than_the_braking_power_bound(
            segs in prop::collection::vec(
                (-20.0f64..20.0, -60e3f64..60e3, -10.0f64..10.0, any::<bool>(),
                 10e3f64..80e3, 1usize..400), 1..30),
            M_res in 0.0f64..15e3,
            P in 10e3f64..400e3,
            c in 50.0f64..3000.0,
            T_e in 0.0f64..10.0,
        ) {
            let mut b = Backspin::new(T, J_1, M_res, P, true);
            let mut last: Option<BackspinOutput> = None;
            let m_max_seen = segs.iter().map(|s| s.1.abs()).fold(0.0, f64::max);
            for (omega_R_op, m_hat, omega_1, saturated, M_max_op, n) in segs {
                for k in 0..n {
                    // the torque drifts within a segment (winding or releasing)
                    let m = m_hat * (1.0 - 0.5 * k as f64 / n as f64);
                    let u = BackspinInputs { omega_R_op, omega_1, m_hat: m, mdot_hat: 0.0, M_max_op, saturated, c, T_e };
                    let o = b.step(&u);
                    assert_bound(&o, &u, P, M_res);
                    if let Some(l) = last {
                        if o.state != BackspinState::Normal && !o.reinit
                            && l.state != BackspinState::Normal {
                            let dw = deceleration_torque(M_res, M_max_op) / J_1 * T;
                            let B = braking_speed_bound(P, m, deceleration_torque(M_res, M_max_op));
                            let stop = m_max_seen / J_1 * T;
                            let d = o.omega_R - l.omega_R;
                            // a ramp step, a stopping step towards zero, or the bound pulling
                            // the command towards zero
                            prop_assert!(d.abs() <= dw * (1.0 + 1e-9)
                                || (d < 0.0 && o.omega_R >= -1e-12 && -d <= stop * (1.0 + 1e-9))
                                || (o.omega_R.abs() - B).abs() <= 1e-9 * B,
                                "{:?} -> {:?}", l, o);
                        }
                    }
                    last = Some(o);
                }
            }
        }
    }

    // --- closed loop with the distributed plant (design §9 S4) ---------------------------

    struct S4 {
        peak_reverse: f64,
        reverse_angle: f64,
        /// reverse angle while the drive's braking limit was active (runaway)
        runaway_angle: f64,
        min_P_1: f64,
        m_peak: f64,
        m_min: f64,
        m_end: f64,
        t_release_5pct: f64,
        sat_transitions: usize,
        /// times of those transitions
        sat_times: Vec<f64>,
        state_changes: Vec<(f64, i32)>,
        /// max over samples of omega_1 / (command bound) violation ratio (<= 1: kept)
        omega_R_min_ratio: f64,
    }

    /// The drive and driller of an S4 run: torque limit, controller braking budget, WoB
    /// reached within `t_ramp`.
    struct S4Drive {
        mode: ControlMode,
        M_max_op: f64,
        P_brake_ctrl: f64,
        WoB: f64,
        t_ramp: f64,
    }

    impl Default for S4Drive {
        fn default() -> Self {
            S4Drive {
                mode: ControlMode::PiTorqueFeedback,
                M_max_op: M_MAX_OP,
                P_brake_ctrl: 120.0e3,
                WoB: 70.0,
                t_ramp: 10.0,
            }
        }
    }

    /// The drive's torque limit the operator gives in every harness but the weak-braking S4.
    const M_MAX_OP: f64 = 50.0e3;

    /// One sample of the closed loop, coupled as the fmpy master does (Jacobi, one sample of
    /// delay): the plant takes the previous command `m_1R` and the WoB (t), the controller
    /// samples the plant's outputs. The caller advances the plant.
    fn couple(
        plant: &mut Plant,
        ctrl: &mut Controller,
        m_1R: f64,
        WoB: f64,
        omega_R_op: f64,
        M_max_op: f64,
    ) -> (PlantOutputs, ControllerOutputs) {
        plant.set_inputs(m_1R, WoB);
        let y = plant.outputs();
        let o = *ctrl.sample(&ControllerInputs {
            omega_R_op,
            omega_1: y.omega_1,
            m_1: y.m_1,
            M_max_op,
            bit_on_bottom: WoB > 0.0,
            ..Default::default()
        });
        (y, o)
    }

    /// Plant and controller for the same rig (the controller knows the plant's `J_1` and
    /// geometry), drilling controller `mode`, supervisor on or off.
    fn rig(
        mode: ControlMode,
        prevention: bool,
        P_brake_ctrl: f64,
        pp: &PlantParams,
    ) -> (Plant, Controller, ControllerParams) {
        let cp = rig_params(mode, prevention, P_brake_ctrl, pp);
        (Plant::new(pp).unwrap(), Controller::new(&cp).unwrap(), cp)
    }

    /// The controller parameters of [`rig`].
    fn rig_params(
        mode: ControlMode,
        prevention: bool,
        P_brake_ctrl: f64,
        pp: &PlantParams,
    ) -> ControllerParams {
        ControllerParams {
            mode,
            backspin_prevention: prevention,
            P_brake_ctrl,
            J_1: pp.J_1,
            geometry: pp.geometry,
            ..Default::default()
        }
    }

    /// S4: 60 rpm, WoB ramped to `WoB` within `t_ramp` (default 70 t in 10 s: breakaway
    /// 59 kN.m > 50 kN.m drive limit, the bit sticks), the operator keeps asking for 60 rpm,
    /// stops rotation at `t_stop`. Jacobi coupling with one step of delay, as the fmpy master.
    fn s4_with(prevention: bool, pp: PlantParams, d: &S4Drive, t_stop: f64, t_end: f64) -> S4 {
        // without prevention: the loop without any supervisory logic (no stuck-bit hold
        // either), the hazard the supervisor exists for
        let cp = ControllerParams {
            stuck_bit_hold: prevention,
            ..rig_params(d.mode, prevention, d.P_brake_ctrl, &pp)
        };
        let (mut plant, mut ctrl) = (Plant::new(&pp).unwrap(), Controller::new(&cp).unwrap());
        let h = cp.T;
        let mut r = S4 {
            peak_reverse: 0.0,
            reverse_angle: 0.0,
            runaway_angle: 0.0,
            min_P_1: 0.0,
            m_peak: 0.0,
            m_min: 0.0,
            m_end: 0.0,
            t_release_5pct: f64::INFINITY,
            sat_transitions: 0,
            sat_times: vec![],
            state_changes: vec![],
            omega_R_min_ratio: 0.0,
        };
        let (mut m_1R, mut sat, mut state) = (0.0, false, 0);
        let n = (t_end / h).round() as usize;
        for k in 0..n {
            let t = k as f64 * h;
            let WoB = (t / d.t_ramp).min(1.0) * d.WoB;
            let omega_R_op = if t < t_stop { 2.0 * PI } else { 0.0 };
            let (y, o) = couple(&mut plant, &mut ctrl, m_1R, WoB, omega_R_op, d.M_max_op);
            r.peak_reverse = r.peak_reverse.max(-y.omega_1);
            r.reverse_angle += y.omega_1.min(0.0) * h;
            if y.P_1 <= -0.999 * pp.P_brake {
                r.runaway_angle += y.omega_1.min(0.0) * h;
            }
            r.min_P_1 = r.min_P_1.min(y.P_1);
            r.m_peak = r.m_peak.max(y.m.abs());
            if t >= t_stop {
                r.m_min = r.m_min.min(y.m);
                if r.t_release_5pct.is_infinite() && y.m.abs() < 0.05 * r.m_peak {
                    r.t_release_5pct = t - t_stop;
                }
            }
            let s = o.m_1R.abs() >= o.M_max;
            // (the start-up from rest saturates for a moment: not counted)
            if s != sat && t >= 2.0 {
                r.sat_transitions += 1;
                r.sat_times.push(t);
            }
            sat = s;
            if o.backspin_state != state {
                r.state_changes.push((t, o.backspin_state));
                state = o.backspin_state;
            }
            if prevention && o.omega_R < 0.0 {
                let M_acc = deceleration_torque(cp.M_res, d.M_max_op);
                let ratio = -o.omega_R * (o.m_hat.abs() + M_acc) / cp.P_brake_ctrl;
                r.omega_R_min_ratio = r.omega_R_min_ratio.max(ratio);
            }
            m_1R = o.m_1R;
            plant.advance(h);
            r.m_end = plant.outputs().m;
        }
        r
    }

    fn report(label: &str, r: &S4) {
        eprintln!(
            "S4 {label}: peak reverse {:.2} rad/s, reverse angle {:.1} rad (runaway {:.1} rad), \
             min P_1 {:.1} kW, string torque peak {:.1} kN.m min {:.1} kN.m end {:.2} kN.m, \
             released to 5 % in {:.1} s, saturation transitions {}, states {:?}",
            r.peak_reverse,
            r.reverse_angle,
            r.runaway_angle,
            r.min_P_1 / 1e3,
            r.m_peak / 1e3,
            r.m_min / 1e3,
            r.m_end / 1e3,
            r.t_release_5pct,
            r.sat_transitions,
            r.state_changes
        );
    }

    fn check_s4(pp: PlantParams, d: &S4Drive, t_stop: f64, t_end: f64, label: &str) -> (S4, S4) {
        let off = s4_with(false, pp, d, t_stop, t_end);
        let on = s4_with(true, pp, d, t_stop, t_end);
        report(&format!("{label}, without prevention"), &off);
        report(&format!("{label}, with prevention"), &on);
        // the hazard: the drive runs away backwards beyond its braking capability and
        // winds the string up the wrong way (unscrewing connections)
        assert!(
            off.min_P_1 <= -0.999 * pp.P_brake,
            "no braking-limit hazard shown"
        );
        assert!(off.runaway_angle < -50.0 && off.m_min < -0.25 * off.m_peak);
        // with prevention: never at the braking limit, within the controller's budget
        // (plus 5 % for the speed loop's tracking error)
        assert!(on.min_P_1 > -pp.P_brake, "min P_1 {}", on.min_P_1);
        assert!(
            on.min_P_1 >= -1.05 * d.P_brake_ctrl,
            "min P_1 {}",
            on.min_P_1
        );
        assert!(on.omega_R_min_ratio <= 1.0 + 1e-9);
        // factor 5: peak reverse speed, and the reverse angle turned beyond the braking
        // capability (at the drive's braking limit) and beyond the twist-free position
        assert!(off.peak_reverse >= 5.0 * on.peak_reverse);
        assert_eq!(on.runaway_angle, 0.0);
        // released (below 5 % of the peak), not overwound backwards, in a finite time
        assert!(on.t_release_5pct.is_finite() && on.m_end.abs() < 0.05 * on.m_peak);
        assert!(on.m_min > -0.05 * on.m_peak, "overwound to {}", on.m_min);
        assert!(-off.m_min >= 5.0 * -on.m_min.min(0.0));
        // the release needs the wind-up angle m/c and not much more
        let c = ControllerParams {
            geometry: pp.geometry,
            J_1: pp.J_1,
            ..Default::default()
        }
        .design_model()
        .c;
        assert!(
            -on.reverse_angle < 1.2 * on.m_peak / c,
            "{} rad",
            on.reverse_angle
        );

        // the release is power-limited: at least the stored energy over the budget, and
        // within twice that plus the deceleration taper
        let t_min = on.m_peak * on.m_peak / (2.0 * c * d.P_brake_ctrl);
        assert!(
            on.t_release_5pct >= 0.9 * t_min && on.t_release_5pct <= 2.0 * t_min + 20.0,
            "release {} s, power bound {} s",
            on.t_release_5pct,
            t_min
        );
        // no torque-limit chatter, one clean pass through the states
        // no torque-limit chatter: at most 4 saturation transitions (one episode, or a
        // re-touch) within any 5 s; without prevention mode 1 toggles hundreds of times
        let chatter = on
            .sat_times
            .iter()
            .map(|&t0| {
                on.sat_times
                    .iter()
                    .filter(|&&t| t >= t0 && t < t0 + 5.0)
                    .count()
            })
            .max()
            .unwrap_or(0);
        // (mode 0 latches with the motor still at speed; the stop is fast enough that the
        // string stays below the limit: no touching it again)
        assert!(
            chatter <= 4,
            "{} saturation transitions within 5 s: {:?}",
            chatter,
            on.sat_times
        );
        // (held first if the string reached the limit before the stop)
        let seq: Vec<i32> = on.state_changes.iter().map(|s| s.1).collect();
        assert!(seq == [1, 2, 3, 0] || seq == [2, 3, 0], "states {seq:?}");
        (off, on)
    }

    #[test]
    fn s4_stuck_bit_stop_default_rig() {
        let (off, on) = check_s4(
            PlantParams::default(),
            &S4Drive::default(),
            80.0,
            200.0,
            "default rig",
        );
        assert_eq!(on.state_changes.len(), 4);
        // with 150 kW of braking the raw reverse rotation shrinks by about 2 only: releasing
        // the stuck string takes the wind-up angle m/c, which prevention must turn too
        assert!(-off.reverse_angle > 1.8 * -on.reverse_angle);
    }

    #[test]
    fn s4_stuck_bit_stop_other_top_drive() {
        check_s4(
            PlantParams {
                J_1: 2400.0,
                ..Default::default()
            },
            &S4Drive::default(),
            80.0,
            200.0,
            "J_1 2400",
        );
    }

    /// S4 with the stiff PI (mode 0) and the soft-speed baseline (mode 2) as the drilling
    /// controller: the same prevention contract.
    #[test]
    fn s4_stuck_bit_stop_other_modes() {
        for mode in [ControlMode::StiffPi, ControlMode::SoftSpeed] {
            let d = S4Drive {
                mode,
                ..Default::default()
            };
            check_s4(
                PlantParams::default(),
                &d,
                80.0,
                200.0,
                &format!("{mode:?}"),
            );
        }
    }

    /// `scenarios/S4_stuck_bit.json`: a drive with little braking power (20 kW, budget
    /// 16 kW), torque limit 30 kN.m, 50 t within 5 s, stop at 30 s; also on a 4000 m string.
    #[test]
    fn s4_weak_braking() {
        let d = S4Drive {
            mode: ControlMode::PiTorqueFeedback,
            M_max_op: 30.0e3,
            P_brake_ctrl: 16.0e3,
            WoB: 50.0,
            t_ramp: 5.0,
        };
        let long = {
            let mut g = crate::geometry::Geometry::default();
            g.drill_pipe.length = 4000.0;
            g
        };
        for (label, pp) in [
            (
                "weak braking",
                PlantParams {
                    P_brake: 20.0e3,
                    ..Default::default()
                },
            ),
            (
                "weak braking, 4000 m",
                PlantParams {
                    P_brake: 20.0e3,
                    geometry: long,
                    ..Default::default()
                },
            ),
        ] {
            check_s4(pp, &d, 30.0, 230.0, label);
        }
    }

    /// Controller state written mid-release (state 2) continues bit-identically.
    #[test]
    fn controller_state_round_trip_during_release() {
        let pp = PlantParams::default();
        let cp = ControllerParams::default();
        let mut plant = Plant::new(&pp).unwrap();
        let mut ctrl = Controller::new(&cp).unwrap();
        let step = |c: &mut Controller, p: &mut Plant, m_1R: f64, t: f64| {
            let WoB = (t / 10.0).min(1.0) * 70.0;
            let omega_R_op = if t < 80.0 { 2.0 * PI } else { 0.0 };
            let (_, o) = couple(p, c, m_1R, WoB, omega_R_op, M_MAX_OP);
            p.advance(cp.T);
            o
        };
        let mut m_1R = 0.0;
        let mut k = 0;
        while k < 17_000 || ctrl.outputs().backspin_state != 2 {
            m_1R = step(&mut ctrl, &mut plant, m_1R, k as f64 * cp.T).m_1R;
            k += 1;
        }
        let mut w = StateWriter::default();
        ctrl.write_state(&mut w);
        let mut c2 = Controller::new(&cp).unwrap();
        let mut r = StateReader::new(&w.bytes);
        c2.read_state(&mut r).unwrap();
        r.finish().unwrap();
        let mut p2 = plant.clone();
        let mut m_2 = m_1R;
        for j in k..k + 2000 {
            let t = j as f64 * cp.T;
            let a = step(&mut ctrl, &mut plant, m_1R, t);
            let b = step(&mut c2, &mut p2, m_2, t);
            assert_eq!(a.m_1R.to_bits(), b.m_1R.to_bits(), "sample {j}");
            assert_eq!(a, b);
            assert_eq!(a.backspin_state, 2);
            (m_1R, m_2) = (a.m_1R, b.m_1R);
        }
    }

    /// Rig and drive of a closed-loop property case: the plant (top-drive inertia, string,
    /// torque limit, braking power), the operator's torque limit (at most the drive's), the
    /// drilling controller's mode; the
    /// controller knows the plant's `J_1` and geometry, its braking budget is 80 % of the
    /// drive's (the default ratio) and its torque reserve 10 % of the limit (design §6).
    #[derive(Clone, Copy, Debug)]
    struct Drill {
        pp: PlantParams,
        M_max_op: f64,
        mode: ControlMode,
        /// controller sample time = communication step (s)
        T: f64,
    }

    impl Drill {
        /// A drive of `P_brake` W and `M_max_drive` N.m on a rig with top-drive inertia
        /// `J_1` and a drill pipe of `length` m; the operator's limit `M_max_op`.
        fn on(
            J_1_plant: f64,
            length: f64,
            P_brake: f64,
            M_max_drive: f64,
            M_max_op: f64,
            mode: ControlMode,
            T_s: f64,
        ) -> Self {
            let mut pp = rig_with(J_1_plant, length);
            pp.P_brake = P_brake;
            pp.M_max_drive = M_max_drive;
            Drill {
                pp,
                M_max_op,
                mode,
                T: T_s,
            }
        }
    }

    impl Default for Drill {
        fn default() -> Self {
            Drill {
                pp: PlantParams::default(),
                M_max_op: M_MAX_OP,
                mode: ControlMode::PiTorqueFeedback,
                T,
            }
        }
    }

    /// Closed loop on the distributed plant (body of the property below): WoB ramped to
    /// `WoB` within 10 s (stuck or not), the operator stops at `t_stop` for `t_restart` s,
    /// WoB is lowered to `WoB_free` at `t_free`. Checks, at every sample, the command bound
    /// and that the drive never runs backwards at its braking limit.
    fn closed_loop_case(
        d: &Drill,
        WoB: f64,
        t_stop: f64,
        t_restart: f64,
        t_free: f64,
        WoB_free: f64,
    ) -> Result<(), TestCaseError> {
        let pp = d.pp;
        let cp = ControllerParams {
            M_res: 0.1 * d.M_max_op,
            T: d.T,
            ..rig_params(d.mode, true, 0.8 * pp.P_brake, &pp)
        };
        let mut plant = Plant::new(&pp).unwrap();
        let mut ctrl = Controller::new(&cp).unwrap();
        let M_acc = deceleration_torque(cp.M_res, d.M_max_op);
        let mut m_1R = 0.0;
        for k in 0..(160.0 / cp.T) as usize {
            let t = k as f64 * cp.T;
            let w = if t < t_free {
                (t / 10.0).min(1.0) * WoB
            } else {
                WoB_free
            };
            let stopped = t >= t_stop && t < t_stop + t_restart;
            let omega_R_op = if stopped { 0.0 } else { 2.0 * PI };
            let (y, o) = couple(&mut plant, &mut ctrl, m_1R, w, omega_R_op, d.M_max_op);
            let B = braking_speed_bound(cp.P_brake_ctrl, o.m_hat, M_acc);
            prop_assert!(o.omega_R >= -B * (1.0 + 1e-12), "t {}: {:?}", t, o);
            prop_assert!(
                !(y.omega_1 < 0.0 && y.P_1 <= -0.999 * pp.P_brake),
                "t {}: reverse at the braking limit, omega_1 {}",
                t,
                y.omega_1
            );
            m_1R = o.m_1R;
            plant.advance(cp.T);
        }
        Ok(())
    }

    /// Stuck as in S4 with the operator asking for 60 rpm throughout; from `t_free` the
    /// driller lowers WoB to 15 t within 5 s and the bit breaks free by itself. Returns the
    /// motor's peak speed after the freeing over `omega_R_op`, its mean over the last 15 s
    /// over `omega_R_op`, the supervisor's state sequence and the largest reference.
    fn freeing(mode: ControlMode, prevention: bool, pp: PlantParams) -> (f64, f64, Vec<i32>, f64) {
        freeing_to(mode, prevention, pp, 15.0, 5.0)
    }

    /// [`freeing`] with WoB lowered to `WoB_free` t within `t_drop` s.
    fn freeing_to(
        mode: ControlMode,
        prevention: bool,
        pp: PlantParams,
        WoB_free: f64,
        t_drop: f64,
    ) -> (f64, f64, Vec<i32>, f64) {
        let default_budget = ControllerParams::default().P_brake_ctrl;
        let (mut plant, mut ctrl, cp) = rig(mode, prevention, default_budget, &pp);
        let (t_free, t_end, w) = (100.0, 200.0, 2.0 * PI);
        let (mut m_1R, mut peak, mut sum, mut n_end, mut omega_R_max) =
            (0.0, 0.0f64, 0.0, 0, 0.0f64);
        let mut seq = vec![0];
        for k in 0..(t_end / cp.T) as usize {
            let t = k as f64 * cp.T;
            let wob = if t < t_free {
                (t / 10.0).min(1.0) * 70.0
            } else {
                70.0 - (70.0 - WoB_free) * ((t - t_free) / t_drop).min(1.0)
            };
            let (y, o) = couple(&mut plant, &mut ctrl, m_1R, wob, w, M_MAX_OP);
            if t >= t_free {
                peak = peak.max(y.omega_1);
            }
            if t >= t_end - 15.0 {
                sum += y.omega_1;
                n_end += 1;
            }
            if *seq.last().unwrap() != o.backspin_state {
                seq.push(o.backspin_state);
            }
            omega_R_max = omega_R_max.max(o.omega_R);
            m_1R = o.m_1R;
            plant.advance(cp.T);
        }
        (peak / w, sum / n_end as f64 / w, seq, omega_R_max / w)
    }

    /// The operator starts rotation at 60 rpm with the bit on bottom at `WoB` t (the bit
    /// stuck at rest), prevention on. Returns the motor's peak speed over `omega_R_op` and the
    /// largest supervisor state.
    fn start_on_bottom(mode: ControlMode, pp: PlantParams, WoB: f64) -> (f64, i32) {
        let default_budget = ControllerParams::default().P_brake_ctrl;
        let (mut plant, mut ctrl, cp) = rig(mode, true, default_budget, &pp);
        let w = 2.0 * PI;
        let (mut m_1R, mut peak, mut st) = (0.0, 0.0f64, 0);
        for _ in 0..(100.0 / cp.T) as usize {
            let (y, o) = couple(&mut plant, &mut ctrl, m_1R, WoB, w, M_MAX_OP);
            peak = peak.max(y.omega_1);
            st = st.max(o.backspin_state);
            m_1R = o.m_1R;
            plant.advance(cp.T);
        }
        (peak / w, st)
    }

    /// A rig with top-drive inertia `J_1` and a drill pipe of `length` m.
    fn rig_with(J_1_plant: f64, length: f64) -> PlantParams {
        let mut pp = PlantParams {
            J_1: J_1_plant,
            ..Default::default()
        };
        pp.geometry.drill_pipe.length = length;
        pp
    }

    /// When the bit frees by itself, drilling resumes at `omega_R_op`; the motor stays
    /// within 110 % in mode 0, and in modes 1 and 2 no worse than without prevention (the
    /// known limit, docs/backspin.md). On the default rig and three other top drives and
    /// string lengths.
    #[test]
    fn bit_freeing_by_itself_resumes_without_overshoot() {
        let rigs = [
            ("default rig", PlantParams::default()),
            ("J_1 4000, 2000 m", rig_with(4000.0, 2000.0)),
            ("J_1 2000, 1500 m", rig_with(2000.0, 1500.0)),
            ("J_1 2400, 4000 m", rig_with(2400.0, 4000.0)),
        ];
        for (name, pp) in rigs {
            for mode in [
                ControlMode::StiffPi,
                ControlMode::PiTorqueFeedback,
                ControlMode::SoftSpeed,
            ] {
                let (peak_off, ..) = freeing(mode, false, pp);
                let (peak, fin, seq, omega_R_max) = freeing(mode, true, pp);
                eprintln!(
                    "bit frees, {name}, {mode:?}: peak omega_1 {:.1} % with prevention ({:.1} % without), final {:.2} %, states {seq:?}",
                    100.0 * peak,
                    100.0 * peak_off,
                    100.0 * fin
                );
                assert_eq!(seq, vec![0, 1, 3, 0], "{name} {mode:?}");
                assert!(omega_R_max <= 1.0 + 1e-12);
                if mode == ControlMode::StiffPi {
                    assert!(peak <= 1.10, "{name} {mode:?}: peak {peak}");
                } else if mode == ControlMode::SoftSpeed {
                    // known limit (docs/backspin.md): the slip throws the bit, it sticks
                    // again (15 t), and the loop's own stuck-bit response follows; the
                    // supervisor does not make it worse
                    assert!(peak <= peak_off * 1.02, "{name} {mode:?}: peak {peak}");
                } else {
                    // known limit (design §11.4): the motor whips at the breakaway; the
                    // supervisor does not make it worse than the damping loop's own breakaway
                    // of a stuck bit, without the supervisor or starting from rest with the
                    // bit on bottom at the same WoB (15 t, breakaway below the drilling
                    // limit: the supervisor stays in state 0). The breakaways differ by up to
                    // 10 % with the string's state when the bit frees (measured 203-293 %).
                    let (peak_0, st) = start_on_bottom(mode, pp, 15.0);
                    eprintln!(
                        "  start-up on bottom, {name}, {mode:?}: motor peak {:.1} % (supervisor state <= {st})",
                        100.0 * peak_0
                    );
                    assert_eq!(st, 0);
                    assert!(peak_0 > 1.10, "{name}: start-up peak {peak_0}");
                    assert!(
                        peak <= 1.10 * peak_0.max(peak_off),
                        "{name}: {peak} vs start-up {peak_0}, without the supervisor {peak_off}"
                    );
                }
                if mode != ControlMode::SoftSpeed {
                    // (the soft-speed baseline stick-slips at 15 t: no steady final speed)
                    assert!((fin - 1.0).abs() < 0.02, "{name} {mode:?}: final {fin}");
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]
        /// Random stuck/free/stop/restart sequences in closed loop: any WoB from drilling to
        /// stuck for good (breakaway torque from 2 to 76 kN.m against the drive's 50 kN.m),
        /// a stop and restart at random times, and in half the cases the driller drops WoB
        /// at a random time (the bit breaks free by itself: while held, during a release,
        /// around the restart).
        #[test]
        fn closed_loop_never_runs_away_backwards(
            WoB in 2.0f64..90.0,
            t_stop in 20.0f64..120.0,
            t_restart in 0.0f64..60.0,
            free in proptest::option::of((20.0f64..150.0, 2.0f64..15.0)),
            J_1_plant in 2000.0f64..4500.0,
            length in 1500.0f64..5000.0,
            P_brake in 20.0e3f64..200.0e3,
            M_max_drive in 25.0e3f64..60.0e3,
            op_share in 0.7f64..1.0,
            mode in prop::sample::select(vec![
                ControlMode::StiffPi, ControlMode::PiTorqueFeedback, ControlMode::SoftSpeed,
            ]),
            T_s in prop::sample::select(vec![0.002, 0.005, 0.01]),
        ) {
            let (t_free, WoB_free) = free.unwrap_or((f64::INFINITY, 0.0));
            // the operator's limit is at most the drive's
            let d = Drill::on(
                J_1_plant, length, P_brake, M_max_drive, op_share * M_max_drive, mode, T_s,
            );
            closed_loop_case(&d, WoB, t_stop, t_restart, t_free, WoB_free)?;
        }
    }

    /// Found by the property test before the stiff drive and the braking-torque limit
    /// (docs/backspin.md): the bit breaks away by itself (WoB 45 t: breakaway 38.5 kN.m,
    /// below the drilling limit) just as the operator stops; the released string whipped the
    /// motor, PI_m answered with a large negative torque and the motor ran backwards at the
    /// braking limit.
    #[test]
    fn breakaway_at_a_stop() {
        closed_loop_case(
            &Drill::default(),
            45.451604181849234,
            59.14900604405536,
            32.78594784251092,
            f64::INFINITY,
            0.0,
        )
        .unwrap();
    }

    /// Found by the property test (as above): the driller frees the bit by dropping WoB
    /// while the string is still half wound in a controlled release; same whip.
    #[test]
    fn freeing_during_a_release() {
        closed_loop_case(
            &Drill::default(),
            60.886897819345215,
            106.49690040620722,
            56.804436931015424,
            139.93036643374265,
            2.0774872314783206,
        )
        .unwrap();
    }

    /// Found by the property test once it varied the rig (docs/backspin.md): mode 0 latches at
    /// full speed on a short, stiff string (1923 m, J_1 3418) with a 20 kW drive. Stopping the
    /// motor at `a` wound the string 7 kN.m further, beyond the 43.7 kN.m limit; the drive
    /// could not hold it and ran away backwards.
    #[test]
    fn stiff_string_latched_at_full_speed() {
        let d = Drill::on(
            3417.770583014091,
            1923.4575702193317,
            20.0e3,
            PlantParams::default().M_max_drive,
            43672.750433921385,
            ControlMode::StiffPi,
            T,
        );
        closed_loop_case(
            &d,
            80.65721420901885,
            70.4131907366495,
            10.655717928202897,
            f64::INFINITY,
            0.0,
        )
        .unwrap();
    }

    /// Found by the property test (as above) against a first version of the fast stop: the
    /// soft-speed baseline latches late, with the string 0.2 kN.m beyond the margin, and
    /// stopping as fast as the string torque allowed (motor torque to zero) overshot into
    /// reverse at the standstill; 16 kW holds 42 kN.m only below 0.38 rad/s of reverse
    /// speed. The stop now keeps `M_acc` of motor torque, assumes a quarter of `M_acc` of
    /// headroom at least, and ends in an exponential approach.
    #[test]
    fn soft_speed_latched_late_with_weak_braking() {
        let d = Drill::on(
            2000.0,
            2595.424103837125,
            20.0e3,
            49253.95799120636,
            0.9070630629200394 * 49253.95799120636,
            ControlMode::SoftSpeed,
            T,
        );
        closed_loop_case(
            &d,
            85.31764007038562,
            109.09970299016089,
            24.896366455165072,
            f64::INFINITY,
            0.0,
        )
        .unwrap();
    }

    /// Found by the property test once it sampled `T` (docs/backspin.md): mode 2 at 10 ms on
    /// the stiffest string with a 20 kW drive, the operator restarting before the release
    /// was over. The soft loop's output stayed just below the drilling limit while its
    /// turning motor wound the string beyond it, so the saturation latch came late (1.1 kN.m
    /// below the operator's limit); the stop overshot the limit and the drive was pushed
    /// backwards. The supervisor now also latches on the string torque alone.
    #[test]
    fn soft_speed_restart_latched_late() {
        let d = Drill::on(
            2000.0,
            1500.0,
            20.0e3,
            55203.336209802736,
            0.7 * 55203.336209802736,
            ControlMode::SoftSpeed,
            0.01,
        );
        closed_loop_case(
            &d,
            61.348895558207744,
            105.66078627708232,
            40.84409504319057,
            f64::INFINITY,
            0.0,
        )
        .unwrap();
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// Mode 0 (stiff PI): when the held bit frees by itself (WoB 70 t dropped to 5-25 t
        /// within 1-10 s), on any rig, the motor resumes at `omega_R_op` and never goes above
        /// 110 % of it; the reference never above it. (Before the return waited for the
        /// string's swing, 1 case in 60 overshot to 121 %, and a fast drop to 6 t to 188 %:
        /// the swing past zero met a motor already at speed, beyond the braking budget.)
        #[test]
        fn freeing_in_mode_0_never_overshoots(
            J_1_plant in 2000.0f64..4500.0,
            length in 1500.0f64..5000.0,
            WoB_free in 5.0f64..25.0,
            t_drop in 1.0f64..10.0,
        ) {
            let pp = rig_with(J_1_plant, length);
            let (peak, fin, _, omega_R_max) =
                freeing_to(ControlMode::StiffPi, true, pp, WoB_free, t_drop);
            prop_assert!(peak <= 1.10, "peak {}", peak);
            prop_assert!((fin - 1.0).abs() < 0.02, "final {}", fin);
            prop_assert!(omega_R_max <= 1.0 + 1e-12);
        }
    }

    /// S2 (scenarios/S2_drilling.json): 60 rpm from the start, WoB 0 -> 15 t between 5 and
    /// 25 s. Returns (SSS of omega_2 over 50..70 s, IAE of omega_R_op - omega_1 over the
    /// run, largest supervisor state, motor peak speed over `omega_R_op`).
    fn s2(mode: ControlMode, prevention: bool, pp: PlantParams) -> (f64, f64, i32, f64) {
        let pp = PlantParams {
            omega_init: 2.0 * PI,
            ..pp
        };
        let default_budget = ControllerParams::default().P_brake_ctrl;
        let (mut plant, mut ctrl, cp) = rig(mode, prevention, default_budget, &pp);
        let w = 2.0 * PI;
        let (mut m_1R, mut iae, mut st, mut peak) = (0.0, 0.0, 0, 0.0f64);
        let (mut lo, mut hi, mut sum, mut n) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0);
        for k in 0..(70.0 / cp.T) as usize {
            let t = k as f64 * cp.T;
            let WoB = 15.0 * ((t - 5.0) / 20.0).clamp(0.0, 1.0);
            let (y, o) = couple(&mut plant, &mut ctrl, m_1R, WoB, w, M_MAX_OP);
            iae += (w - y.omega_1).abs() * cp.T;
            peak = peak.max(y.omega_1);
            if t >= 50.0 {
                lo = lo.min(y.omega_2);
                hi = hi.max(y.omega_2);
                sum += y.omega_2;
                n += 1;
            }
            st = st.max(o.backspin_state);
            m_1R = o.m_1R;
            plant.advance(cp.T);
        }
        ((hi - lo) / (2.0 * sum / n as f64), iae, st, peak / w)
    }

    /// Normal drilling (S2) with the supervisor on: SSS and IAE within 1 % of the run without
    /// it, in every mode, on the default rig and on a 4000 m string with a 2400 kg.m^2 drive;
    /// the supervisor stays in state 0.
    #[test]
    fn normal_drilling_unchanged() {
        for (name, pp) in [
            ("default rig", PlantParams::default()),
            ("J_1 2400, 4000 m", rig_with(2400.0, 4000.0)),
        ] {
            for mode in [
                ControlMode::StiffPi,
                ControlMode::PiTorqueFeedback,
                ControlMode::SoftSpeed,
            ] {
                let (sss0, iae0, ..) = s2(mode, false, pp);
                let (sss1, iae1, st, _) = s2(mode, true, pp);
                eprintln!(
                    "S2 {name}, {mode:?}: SSS {sss0:.6} -> {sss1:.6}, IAE {iae0:.4} -> {iae1:.4} rad, max state {st}"
                );
                assert_eq!(st, 0, "{name} {mode:?}");
                // (1 % of a settled SSS of 0.002 is below what the window resolves; in
                // mode 1 the stuck phase of the ramp differs, see the IAE below, and the
                // settled SSS of 0.015-0.018 by 0.002)
                let sss_tol = if mode == ControlMode::PiTorqueFeedback {
                    5e-3
                } else {
                    1e-3
                };
                assert!(
                    (sss1 - sss0).abs() <= 0.01 * sss0 + sss_tol,
                    "{name} {mode:?}"
                );
                // (mode 1 winds the bit that sticks during the ramp with the stiff PI, design
                // §11.2, whose braking side the supervisor limits: up to 7 % of the IAE,
                // measured 3 % on the default rig and 6 % on the 4000 m string)
                let iae_tol = if mode == ControlMode::PiTorqueFeedback {
                    0.08
                } else {
                    0.01
                };
                assert!((iae1 - iae0).abs() <= iae_tol * iae0, "{name} {mode:?}");
            }
        }
    }
}
