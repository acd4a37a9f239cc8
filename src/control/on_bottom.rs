//! The bit's on-bottom state (design §11.8): the driller's `bit_on_bottom` where it is wired,
//! else the weight reading where that is wired, else the torque signature.
//!
//! An input an importer leaves unconnected keeps its start value (`false`, 0 t), so the
//! controller cannot tell "not wired" from "off bottom" at once. It takes an input as wired
//! from the first sample it shows the bit on bottom: `bit_on_bottom` true, or the weight
//! reading (through the lag [`W_LAG`]) at [`W_ON`] or more; from then on that input alone
//! decides (`bit_on_bottom` before the weight). Until one of them is seen, the state comes
//! from the torque signature: the string torque estimate `m_hat` above the off-bottom torque
//! `m_off` by [`SIGNATURE_ON`] of the torque limit (a sliding bit's torque or a stuck bit's
//! wind-up), off again below [`SIGNATURE_OFF`]. `m_off` is the mean of `m_hat` over
//! [`LEARN_PERIODS`] first-mode periods of steady turning at one reference with the bit off
//! bottom (in use from [`LEARN_MIN`] periods on), learned anew after every change of the reference off bottom (the last one stays in
//! use until the new one is complete) and frozen on bottom (a tracking filter would follow a
//! slow weight ramp and never see it). Off bottom it speaks only once a quarter period of
//! the present turning has been learned from. At rest with a
//! relaxed string (`|m_hat|` below [`SIGNATURE_OFF`] of the limit) the signature says off
//! bottom: a stuck bit keeps the string wound.

/// Weight reading (t, through [`W_LAG`]) at which the bit is on bottom, and below which it
/// is off again.
pub const W_ON: f64 = 1.0;
pub const W_OFF: f64 = 0.5;
/// Time constant of the lag of the weight reading (s): 0.3 t RMS of reading noise becomes
/// 0.05 t, far from the thresholds.
pub const W_LAG: f64 = 0.1;
/// Torque above the off-bottom torque, as a fraction of the torque limit, at which the
/// signature says on bottom, and below which it says off again.
pub const SIGNATURE_ON: f64 = 0.03;
pub const SIGNATURE_OFF: f64 = 0.015;
/// First-mode periods of steady turning over which the off-bottom torque is learned, and
/// after which the mean so far is put in use (a weight that comes on soon after the string
/// reached its speed stops the steady turning within a period).
pub const LEARN_PERIODS: f64 = 1.0;
pub const LEARN_MIN: f64 = 0.25;

crate::int_enum! {
    /// What the on-bottom state comes from (`on_bottom` output).
    pub enum OnBottomSource: i32 {
        /// the driller's `bit_on_bottom`
        Input = 1,
        /// the weight reading `WoB`
        Weight = 2,
        /// the torque signature
        Signature = 3,
    }
}

/// What the state needs of one sample.
#[derive(Clone, Copy, Debug)]
pub struct OnBottomInputs {
    pub bit_on_bottom: bool,
    /// weight reading (t)
    pub W: f64,
    /// string torque estimate (N.m)
    pub m_hat: f64,
    /// speed reference in use (rad/s)
    pub omega_R: f64,
    /// the loop turned steadily in the last sample (the WoB feedforward's condition)
    pub steady: bool,
    /// torque limit in use (N.m)
    pub M_max: f64,
    /// sample time and first-mode period `2 pi / Omega_01` (s)
    pub T: f64,
    pub period: f64,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct OnBottom {
    /// `bit_on_bottom` / the weight has shown the bit on bottom (wired)
    input_seen: bool,
    weight_seen: bool,
    /// the weight reading through `W_LAG` (t) and its hysteresis state
    W_f: f64,
    weight_on: bool,
    /// the signature's state and the off-bottom torque it compares with (N.m), once one has
    /// been learned (`have`); the mean being learned at the present reference (N.m), the
    /// steady time that went into it (s) and that reference (rad/s)
    signature_on: bool,
    m_off: f64,
    have: bool,
    m_new: f64,
    learned: f64,
    omega_learned: f64,
    on: bool,
}

impl OnBottom {
    /// One sample; returns whether the bit is on bottom.
    pub fn step(&mut self, u: &OnBottomInputs) -> bool {
        self.input_seen |= u.bit_on_bottom;
        if u.W.is_finite() {
            let b = (-u.T / W_LAG).exp();
            self.W_f = b * self.W_f + (1.0 - b) * u.W.max(0.0);
        }
        self.weight_on = self.W_f >= if self.weight_on { W_OFF } else { W_ON };
        self.weight_seen |= self.weight_on;
        self.signature(u);
        self.on = if self.input_seen {
            u.bit_on_bottom
        } else if self.weight_seen {
            self.weight_on
        } else {
            self.signature_on
        };
        self.on
    }

    fn signature(&mut self, u: &OnBottomInputs) {
        let s = u.omega_R.signum();
        if u.omega_R == 0.0 {
            self.learned = 0.0;
            if u.m_hat.abs() < SIGNATURE_OFF * u.M_max {
                self.signature_on = false;
            }
            return;
        }
        let learning = LEARN_PERIODS * u.period;
        // off bottom, the signature speaks again once the turning since the last rest or
        // change of the reference has been learned from (a string still swinging after a
        // stop, or a start's transient, is no bit on bottom)
        if self.have && (self.signature_on || self.learned >= LEARN_MIN * u.period) {
            let excess = s * (u.m_hat - self.m_off);
            let threshold = if self.signature_on {
                SIGNATURE_OFF
            } else {
                SIGNATURE_ON
            };
            self.signature_on = excess > threshold * u.M_max;
        }
        if self.signature_on {
            return;
        }
        if u.omega_R != self.omega_learned {
            // a new reference off bottom: its off-bottom torque is learned anew (the last one
            // stays in use meanwhile)
            self.learned = 0.0;
            self.omega_learned = u.omega_R;
        }
        if u.steady && self.learned < learning {
            // (11.9): the running mean of m_hat over the learning time
            self.learned += u.T;
            self.m_new += (u.m_hat - self.m_new) * u.T / self.learned;
            if self.learned >= LEARN_MIN * u.period {
                self.m_off = self.m_new;
                self.have = true;
            }
        }
    }

    pub fn on(&self) -> bool {
        self.on
    }

    /// What the state comes from now.
    pub fn source(&self) -> OnBottomSource {
        if self.input_seen {
            OnBottomSource::Input
        } else if self.weight_seen {
            OnBottomSource::Weight
        } else {
            OnBottomSource::Signature
        }
    }

    /// The signature's off-bottom torque in use (N.m).
    pub fn m_off(&self) -> f64 {
        self.m_off
    }

    /// A state read is consistent: finite and no negative times or weights.
    pub fn check(&self) -> Result<(), String> {
        let v = [
            self.W_f,
            self.m_off,
            self.m_new,
            self.learned,
            self.omega_learned,
        ];
        if !v.iter().all(|x| x.is_finite()) || self.W_f < 0.0 || self.learned < 0.0 {
            return Err("controller state: on-bottom state".into());
        }
        Ok(())
    }
}

crate::state_codec! {
    OnBottom;
    [
        input_seen, weight_seen, W_f, weight_on, signature_on, m_off, have, m_new, learned,
        omega_learned, on
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(bit_on_bottom: bool, W: f64, m_hat: f64, omega_R: f64) -> OnBottomInputs {
        OnBottomInputs {
            bit_on_bottom,
            W,
            m_hat,
            omega_R,
            steady: true,
            M_max: 50e3,
            T: 0.005,
            period: 5.0,
        }
    }

    fn run(ob: &mut OnBottom, u: &OnBottomInputs, t: f64) -> bool {
        for _ in 0..(t / u.T).round() as usize {
            ob.step(u);
        }
        ob.on()
    }

    #[test]
    fn the_signature_sees_a_slow_weight_ramp_and_the_lift() {
        let mut ob = OnBottom::default();
        // 6 s off bottom at 6 rad/s and 2 kN.m of off-bottom torque: learned, off
        assert!(!run(&mut ob, &inputs(false, 0.0, 2e3, 6.0), 6.0));
        assert!((ob.m_off() - 2e3).abs() < 1e-9);
        assert_eq!(ob.source(), OnBottomSource::Signature);
        // a slow ramp of the bit torque: 20 N.m/s; on when 1.5 kN.m above, within 1 %
        let mut t = 0.0;
        while !ob.on() {
            t += 0.005;
            ob.step(&inputs(false, 0.0, 2e3 + 20.0 * t, 6.0));
            assert!(t < 200.0);
        }
        assert!((20.0 * t / 1.5e3 - 1.0).abs() < 0.01, "{t}");
        // on while above 0.75 kN.m, off below (the lift)
        assert!(run(&mut ob, &inputs(false, 0.0, 2e3 + 800.0, 6.0), 1.0));
        assert!(!run(&mut ob, &inputs(false, 0.0, 2e3 + 700.0, 6.0), 0.01));
    }

    #[test]
    fn a_wired_input_decides_from_its_first_true() {
        let mut ob = OnBottom::default();
        run(&mut ob, &inputs(false, 0.0, 2e3, 6.0), 6.0);
        // the weight reading: on at 1 t through its lag, off below 0.5 t
        assert!(run(&mut ob, &inputs(false, 1.2, 2e3, 6.0), 1.0));
        assert_eq!(ob.source(), OnBottomSource::Weight);
        // the weight decides now, whatever the torque
        assert!(!run(&mut ob, &inputs(false, 0.3, 30e3, 6.0), 1.0));
        assert!(run(&mut ob, &inputs(true, 0.0, 2e3, 6.0), 0.005));
        assert_eq!(ob.source(), OnBottomSource::Input);
        assert!(!run(&mut ob, &inputs(false, 20.0, 30e3, 6.0), 0.005));
    }

    #[test]
    fn rest_with_a_relaxed_string_is_off_bottom() {
        let mut ob = OnBottom::default();
        run(&mut ob, &inputs(false, 0.0, 2e3, 6.0), 6.0);
        assert!(run(&mut ob, &inputs(false, 0.0, 10e3, 6.0), 0.1));
        // stopped with the string wound: still on; relaxed: off
        assert!(run(&mut ob, &inputs(false, 0.0, 10e3, 0.0), 1.0));
        assert!(!run(&mut ob, &inputs(false, 0.0, 100.0, 0.0), 0.01));
        // a new reference is learned anew; the last off-bottom torque is in use until a
        // quarter period has been learned
        assert!(!run(&mut ob, &inputs(false, 0.0, 2.5e3, 4.0), 1.2));
        assert!((ob.m_off() - 2e3).abs() < 1e-9);
        assert!(!run(&mut ob, &inputs(false, 0.0, 2.5e3, 4.0), 0.1));
        assert!((ob.m_off() - 2.5e3).abs() < 1e-6);
        assert!(run(&mut ob, &inputs(false, 0.0, 4.1e3, 4.0), 0.005));
    }
}
