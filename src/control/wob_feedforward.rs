//! Weight-on-bit feedforward (design §11.6).
//!
//! A sliding bit's torque follows the weight on bit, `M_b = k W` (the Coulomb level of the
//! bit friction, §1.4; N.m per tonne). PI_m carries a load only through its integral part,
//! `(1 + K_m)` times the load (§3.2), so a WoB ramp sags the motor until the integral part
//! has caught up, and the sag lets the bit stick (§11.1). With the weight measured (the
//! driller's hook-load reading), the bit torque that a change of the weight brings goes into
//! the integral part at once:
//!
//! ```text
//! x_I += (1 + K_m) k (W_f(k) - W_f(k-1))                                       (11.3)
//! ```
//!
//! with `W_f` the reading through a lag of [`WOB_LAG`].
//!
//! The weight is an input of the loop, not one of its states: with the weight constant the
//! loop is the design's, and its damping (S1) is unchanged.
//!
//! `k` is identified while the loop drills steadily, as the regression through the origin
//! of `m_hat - m_off` on `W` with exponential forgetting (11.4); `m_off` is the string torque
//! turning steadily off bottom (the off-bottom torque a driller zeroes), 0 until it has been
//! seen. A change of `k` moves nothing by itself: only changes of the weight on bottom are
//! fed (a lift is left to PI_m).

/// Time constant (s) of the lag through which the weight reading is fed (11.3).
pub const WOB_LAG: f64 = 0.1;
/// Smallest weight (t) whose drilling enters the identification.
pub const W_MIN: f64 = 1.0;
/// The weight counts as steady within this fraction of its low-pass (time constant
/// `1/Omega_01`).
pub const STEADY_W: f64 = 0.02;
/// Forgetting time constant of the identification, in first-mode periods.
pub const FORGET_PERIODS: f64 = 4.0;
/// Steady drilling (first-mode periods) before the identified `k` is put in use.
pub const MIN_DATA_PERIODS: f64 = 1.0;

/// What the feedforward needs of one sample.
#[derive(Clone, Copy, Debug)]
pub struct WobInputs {
    /// weight on bit (t)
    pub W: f64,
    pub bit_on_bottom: bool,
    /// string torque estimate (N.m)
    pub m_hat: f64,
    /// the loop turns steadily: the motor near a non-zero reference, the bit turning, no
    /// supervisor, hold, auto-tuner or identification acting
    pub steady: bool,
    /// sample time (s)
    pub T: f64,
    /// first-mode period `2 pi / Omega_01` of the design model (s)
    pub period: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct WobFeedforward {
    /// bit torque per weight in use (N.m/t)
    k: f64,
    /// the weight fed at the last sample (t, the reading through `WOB_LAG`), 0 off bottom
    W_last: f64,
    /// low-pass of the weight (t)
    W_lp: f64,
    /// forgetting sums of (11.4)
    S_mW: f64,
    S_WW: f64,
    /// steady drilling seen (s)
    t_data: f64,
    /// off-bottom torque (N.m)
    m_off: f64,
}

impl WobFeedforward {
    /// Starts with `k` (N.m/t; 0 when unknown: no feedforward until identified).
    pub fn new(k: f64) -> Self {
        WobFeedforward {
            k,
            W_last: 0.0,
            W_lp: 0.0,
            S_mW: 0.0,
            S_WW: 0.0,
            t_data: 0.0,
            m_off: 0.0,
        }
    }

    /// Bit torque per weight in use (N.m/t).
    pub fn k(&self) -> f64 {
        self.k
    }

    /// The weight fed at the last sample (t): the reading through [`WOB_LAG`], 0 off bottom.
    pub fn W_fed(&self) -> f64 {
        self.W_last
    }

    /// Off-bottom torque in use (N.m).
    pub fn m_off(&self) -> f64 {
        self.m_off
    }

    /// One sample: the change of the bit torque that the weight's change on bottom since the
    /// last sample brings (N.m), `k (W(k) - W(k-1))` of (11.3), 0 off bottom; updates the
    /// identification (11.4).
    pub fn step(&mut self, u: &WobInputs) -> f64 {
        if u.bit_on_bottom && !u.W.is_finite() {
            // a non-finite reading: nothing fed, nothing learned, the last weight held
            return 0.0;
        }
        let W = if u.bit_on_bottom { u.W.max(0.0) } else { 0.0 };
        // a lift (the bit leaving the bottom) is not fed: the string torque at the top falls
        // only as the unloading travels up the string, and PI_m takes it as without the
        // feedforward
        let (dM, W_fed) = if u.bit_on_bottom {
            // the reading through the lag WOB_LAG: a reading's noise would otherwise pass to
            // the command as (1 + K_m) k times its change from one sample to the next
            let b = (-u.T / WOB_LAG).exp();
            let W_fed = b * self.W_last + (1.0 - b) * W;
            (self.k * (W_fed - self.W_last), W_fed)
        } else {
            (0.0, 0.0)
        };
        self.W_last = W_fed;
        let a = (-u.T * 2.0 * std::f64::consts::PI / u.period).exp();
        self.W_lp = a * self.W_lp + (1.0 - a) * W;
        if !u.steady {
            return dM;
        }
        if !u.bit_on_bottom {
            self.m_off = a * self.m_off + (1.0 - a) * u.m_hat;
        } else if W >= W_MIN && (W - self.W_lp).abs() <= STEADY_W * W {
            // (11.4): k = sum (m_hat - m_off) W / sum W^2, forgetting over FORGET_PERIODS
            let l = (-u.T / (FORGET_PERIODS * u.period)).exp();
            self.S_mW = l * self.S_mW + (u.m_hat - self.m_off) * W * u.T;
            self.S_WW = l * self.S_WW + W * W * u.T;
            self.t_data += u.T;
            if self.t_data >= MIN_DATA_PERIODS * u.period {
                self.k = (self.S_mW / self.S_WW).max(0.0);
            }
        }
        dM
    }

    /// The magnitudes of the state (for the plausibility check of a state read).
    pub fn magnitudes(&self) -> [f64; 7] {
        [
            self.k,
            self.W_last,
            self.W_lp,
            self.S_mW,
            self.S_WW,
            self.t_data,
            self.m_off,
        ]
    }

    /// A state read is consistent: finite, no negative weights, sums or durations.
    pub fn check(&self) -> Result<(), String> {
        if !self.magnitudes().iter().all(|v| v.is_finite()) {
            return Err("controller state: non-finite WoB feedforward quantity".into());
        }
        if [self.k, self.W_last, self.W_lp, self.S_WW, self.t_data]
            .iter()
            .any(|v| *v < 0.0)
        {
            return Err("controller state: negative WoB feedforward quantity".into());
        }
        Ok(())
    }
}

crate::state_codec! {
    WobFeedforward;
    [k, W_last, W_lp, S_mW, S_WW, t_data, m_off]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(W: f64, m_hat: f64, steady: bool) -> WobInputs {
        WobInputs {
            W,
            bit_on_bottom: true,
            m_hat,
            steady,
            T: 0.01,
            period: 20.0,
        }
    }

    /// With the bit torque `k W + m_off`, steady drilling identifies `k` after one first-mode
    /// period, and only changes of the weight are fed, at the identified `k`.
    #[test]
    fn identifies_the_bit_torque_per_weight_and_feeds_its_changes() {
        let (k, m_off) = (530.0, 1200.0);
        let mut f = WobFeedforward::new(0.0);
        // off bottom, turning: the off-bottom torque
        for _ in 0..3000 {
            let u = WobInputs {
                bit_on_bottom: false,
                ..inputs(10.0, m_off, true)
            };
            assert_eq!(f.step(&u), 0.0);
        }
        assert!((f.m_off() - m_off).abs() < 1.0, "{}", f.m_off());
        // on bottom at 10 t: the first sample feeds nothing (k unknown), nor does the
        // identification put in use after one period
        assert_eq!(f.step(&inputs(10.0, 10.0 * k + m_off, true)), 0.0);
        // (the weight's low-pass settles within 2 % in 13 s, then one period of 20 s)
        let mut fed = 0.0;
        for _ in 0..4000 {
            fed += f.step(&inputs(10.0, 10.0 * k + m_off, true));
        }
        assert_eq!(fed, 0.0);
        assert!((f.k() - k).abs() < 1e-4 * k, "{}", f.k());
        // a change of the weight is fed at k, through the lag of WOB_LAG (0.1 s: 1 - e^-0.1
        // of it in the first sample of 10 ms, all of it within 2 s); unsteady samples do not
        // move k
        let k_in_use = f.k();
        let first = f.step(&inputs(12.0, 0.0, false));
        assert!((first - 2.0 * k_in_use * (1.0 - (-0.1f64).exp())).abs() < 1e-9 * k);
        let fed: f64 = first
            + (0..199)
                .map(|_| f.step(&inputs(12.0, 0.0, false)))
                .sum::<f64>();
        assert!((fed - 2.0 * k_in_use).abs() < 1e-6 * k, "{fed}");
        assert_eq!(f.k(), k_in_use);
        // a non-finite reading feeds nothing and leaves k as it is
        assert_eq!(f.step(&inputs(f64::NAN, 0.0, true)), 0.0);
        assert!((f.k() - k).abs() < 1e-4 * k);
        // lifting the bit feeds nothing, and the weight starts from 0 when it is back
        let u = WobInputs {
            bit_on_bottom: false,
            ..inputs(12.0, m_off, false)
        };
        assert_eq!(f.step(&u), 0.0);
        let fed: f64 = (0..200).map(|_| f.step(&inputs(1.0, 0.0, false))).sum();
        assert!((fed - f.k()).abs() < 1e-6 * k, "{fed}");
    }

    /// Drilling below the smallest weight, or with the weight still changing, does not enter
    /// the identification.
    #[test]
    fn light_or_changing_weights_are_not_identified() {
        let mut f = WobFeedforward::new(0.0);
        for _ in 0..5000 {
            f.step(&inputs(0.5, 300.0, true));
        }
        assert_eq!(f.k(), 0.0);
        for i in 0..5000 {
            let W = 1.0 + 0.002 * i as f64;
            f.step(&inputs(W, 500.0 * W, true));
        }
        assert_eq!(f.k(), 0.0);
    }
}
