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
/// The release reference approaches its reverse speed with this many times the speed loop's
/// time constant `T_e`: the braking-power bound (design §6) leaves the speed loop `M_acc / |m|`
/// (about 10 %) of overshoot before the braking-torque limit `P_brake_ctrl / |omega_1|` falls
/// below the string torque, and past that point the drive cannot stop the reverse rotation.
const RELEASE_APPROACH: f64 = 8.0;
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

/// What one sample of [`Backspin::step`] reads: the string torque against the limits, and the
/// operator's request.
struct Conditions {
    /// estimated string torque `m_hat` (N.m)
    m: f64,
    /// the operator's torque limit, finite and non-negative (N.m)
    M_max_op: f64,
    /// deceleration torque [`deceleration_torque`] (N.m)
    M_acc: f64,
    /// reference rate limit `a = M_acc / J_1` per sample (rad/s)
    dw: f64,
    /// torque limit while drilling, the reserve kept (N.m)
    M_drill: f64,
    /// the string torque fell below the drilling limit by `M_acc`: the bit turns again
    freed: bool,
    /// the operator asks for no forward rotation
    stop: bool,
    /// a stop with the string wound beyond `M_acc`
    must_release: bool,
    /// the string torque down to the end threshold of a release
    released: bool,
    /// the string takes the torque limit while the operator asks for rotation
    latch: bool,
    /// in a release, the bit turns and unwinds the string from below
    slipping: bool,
}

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
        let M_max_op = if u.M_max_op.is_finite() {
            u.M_max_op.max(0.0)
        } else {
            0.0
        };
        if !self.enabled {
            self.state = BackspinState::Normal;
            self.omega_R = u.omega_R_op;
            self.M_max = M_max_op;
            return BackspinOutput {
                omega_R: u.omega_R_op,
                M_max: M_max_op,
                state: BackspinState::Normal,
                reinit: false,
            };
        }
        let k = self.conditions(u, M_max_op);
        let (next, reinit) = self.transition(u, &k);
        let entered = next != self.state;
        self.state = next;
        self.update_stopping_deceleration(u, &k, entered);
        let (omega_R, M_target) = match next {
            BackspinState::Normal => (u.omega_R_op, k.M_drill),
            BackspinState::Holding => (self.holding_reference(u, &k), M_max_op),
            BackspinState::Release => (self.release_reference(u, &k), M_max_op),
            BackspinState::Returning => (self.returning_reference(u, &k), k.M_drill),
        };
        self.limit(u, &k, omega_R, M_target, reinit)
    }

    /// The quantities of this sample the transitions and laws read; advances the torque
    /// `m_stuck` a stuck bit would have (the motor's rotation winding the string).
    fn conditions(&mut self, u: &BackspinInputs, M_max_op: f64) -> Conditions {
        let m = u.m_hat;
        let M_acc = deceleration_torque(self.M_res, M_max_op);
        // design §6: torque limit while drilling keeps the reserve
        let M_drill = (M_max_op - self.M_res).max(0.0);
        // hysteresis of width M_acc/2 between latching and freeing (works for M_res = 0 too)
        let wound = m >= M_drill - WOUND_MARGIN * M_acc;
        let stop = u.omega_R_op <= 0.0;
        // in a release: the torque fell by more than M_acc below what the motor's reverse
        // rotation explains, so the bit is turning and unwinds the string from below
        self.m_stuck += u.c * u.omega_1 * self.T;
        Conditions {
            m,
            M_max_op,
            M_acc,
            // reference rate limit a = M_acc / J_1, per sample
            dw: M_acc / self.J_1 * self.T,
            M_drill,
            freed: m < M_drill - M_acc,
            stop,
            must_release: stop && m > M_acc,
            released: m <= RELEASED_FRACTION * M_max_op,
            // the string takes the torque limit: the output saturated with the string wound,
            // or the string beyond the drilling limit while the output is not (a slow loop
            // whose motor is still turning winds it further on its own inertia)
            latch: (u.saturated && wound || m >= M_drill) && u.omega_R_op > 0.0,
            slipping: m < self.m_stuck - M_acc,
        }
    }

    /// The next state, and whether the speed loop must be re-initialized to the new
    /// reference (the transitions that take the reference over from the motor).
    fn transition(&mut self, u: &BackspinInputs, k: &Conditions) -> (BackspinState, bool) {
        use BackspinState::*;
        let m = k.m;
        let mut reinit = false;
        let next = match self.state {
            Normal if k.latch => {
                self.omega_1s = u.omega_1.max(0.0);
                self.omega_R = self.omega_1s.min(u.omega_R_op);
                reinit = true;
                Holding
            }
            Normal if k.must_release => {
                self.omega_R = u.omega_1;
                self.m_stuck = m;
                reinit = true;
                Release
            }
            Normal => Normal,
            Holding if k.must_release => {
                self.m_stuck = m;
                Release
            }
            Holding if k.stop || k.freed => Returning,
            Holding => Holding,
            Release if !k.stop || k.released || k.slipping => Returning,
            Release => Release,
            Returning if k.latch => {
                self.omega_1s = u.omega_1.max(0.0).min(self.omega_R.max(0.0));
                Holding
            }
            Returning if k.must_release && !k.slipping => {
                self.m_stuck = m;
                Release
            }
            Returning => Returning,
        };
        (next, reinit)
    }

    /// Stopping a forward-turning motor in 1 or 2: the stop gets firmer as the string winds
    /// (its torque allows more deceleration), never softer, until the state is left.
    fn update_stopping_deceleration(&mut self, u: &BackspinInputs, k: &Conditions, entered: bool) {
        if matches!(self.state, BackspinState::Holding | BackspinState::Release) {
            let a_now = self.stopping_deceleration(u, k.m, k.M_max_op, k.M_acc);
            self.a_stop = if entered {
                a_now
            } else {
                self.a_stop.max(a_now)
            };
        }
    }

    /// Holding: the motor brought to rest along `omega_1s`, at the stopping deceleration.
    fn holding_reference(&mut self, u: &BackspinInputs, k: &Conditions) -> f64 {
        let dw_dec = self.a_stop * self.T;
        self.omega_1s = (self.omega_1s - dw_dec).max(0.0);
        let target = u.omega_R_op.min(self.omega_1s).max(0.0);
        // the stop ends in an exponential approach (time constant 2 T_e, down to a tenth of
        // a) instead of a corner: the torque step at standstill made the stiff loop touch the
        // limit (mode 4 in S4)
        let tail = self.omega_R.max(0.0) * self.T / (TAIL_TIME_CONSTANT * u.T_e.max(self.T));
        let down = dw_dec.min(tail.max(TAIL_MIN_RATE * k.dw));
        self.omega_R + (target - self.omega_R).clamp(-down, k.dw)
    }

    /// Release: the string unwound by reverse rotation, within the braking-power bound and
    /// the deceleration taper.
    fn release_reference(&self, u: &BackspinInputs, k: &Conditions) -> f64 {
        let (m, M_acc, dw) = (k.m, k.M_acc, k.dw);
        let dw_dec = self.a_stop * self.T;
        let target = if m > 0.0 {
            let v_pow = braking_speed_bound(self.P_brake_ctrl, m, M_acc);
            // half the deceleration budget: the other half is the speed loop's margin for
            // following the taper
            let v_taper = (M_acc / self.J_1 * m / u.c).sqrt();
            -v_pow.min(v_taper)
        } else {
            0.0
        };
        // a motor still turning forward (winding the string) stops at dw_dec; towards more
        // reverse speed: first-order approach (time constant T_e, at most a), so that the
        // speed loop follows without overshooting into the braking-power bound; back
        // towards zero (the taper): at a
        let d = target - self.omega_R;
        let step = if d < 0.0 && self.omega_R > 0.0 {
            d.max(-dw_dec).max(-self.omega_R)
        } else if d < 0.0 {
            (d * self.T / (RELEASE_APPROACH * u.T_e).max(self.T)).max(-dw)
        } else {
            d.min(dw)
        };
        self.omega_R + step
    }

    /// Returning: the reference ramped at `a` to the operator's.
    fn returning_reference(&self, u: &BackspinInputs, k: &Conditions) -> f64 {
        // while the string still swings from the released twist (its torque changing faster
        // than twice what the motor's rotation at the reference explains,
        // `|mdot_hat| > 2 c omega_R_op`), the reference waits: the swing past zero then meets
        // a slow motor, which the braking budget can hold (only on the way up to a drilling
        // speed; a reverse speed is never held)
        let swinging = u.mdot_hat.abs() > SWING_RATE_FACTOR * u.c * u.omega_R_op;
        let up = u.omega_R_op > 0.0 && self.omega_R >= 0.0 && self.omega_R < u.omega_R_op;
        if swinging && up {
            self.omega_R
        } else {
            self.omega_R + (u.omega_R_op - self.omega_R).clamp(-k.dw, k.dw)
        }
    }

    /// The braking-power bound on the reference and the torque limit's rate, applied to the
    /// state's law; the return ends in normal once both reach the operator's values.
    fn limit(
        &mut self,
        u: &BackspinInputs,
        k: &Conditions,
        mut omega_R: f64,
        M_target: f64,
        reinit: bool,
    ) -> BackspinOutput {
        // braking-power bound (always): reverse speeds, and speeds opposing the torque
        let B = braking_speed_bound(self.P_brake_ctrl, k.m, k.M_acc);
        omega_R = omega_R.max(-B);
        if k.m < 0.0 {
            omega_R = omega_R.min(B);
        }
        // torque limit: increases at once, decreases at rate M_acc per second
        let M_max = if self.state == BackspinState::Normal || M_target >= self.M_max {
            M_target
        } else {
            // the operator's limit is never exceeded; only the reserve is given back slowly
            M_target.max(self.M_max - k.M_acc * self.T).min(k.M_max_op)
        };
        if self.state == BackspinState::Returning && omega_R == u.omega_R_op && M_max == k.M_drill {
            self.state = BackspinState::Normal;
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
}
