//! Loop-health watchdog (design §10): flags a torque command that chatters, the
//! signature of a PI + torque-feedback loop whose model inertia is above the drive's (the
//! torque feedback then acts as a negative inertia and the loop oscillates at a frequency
//! well above the string's first mode, between the torque limits).
//!
//! A swing is a reversal of the command by more than `swing` (N.m) from its last extreme
//! (peak detection with hysteresis). The loop is unhealthy when `SWINGS` swings fall within
//! `window` seconds: `SWINGS / 2` oscillation periods faster than `window / (SWINGS / 2)`.
//! A damped transient (a speed step, a breakaway) has at most two swings of that size, and
//! stick-slip oscillates at about the tool-side frequency, slower than the window allows.

/// Swings within the window that make the loop unhealthy.
pub const SWINGS: usize = 5;

#[derive(Clone, Debug, PartialEq)]
pub struct Watchdog {
    T: f64,
    /// time since start (s)
    t: f64,
    /// +1 rising, -1 falling, 0 not yet known
    dir: f64,
    /// extreme of the present direction
    ext: f64,
    /// times of the last swings, oldest first
    times: [f64; SWINGS],
    n: usize,
    /// swings before this time are not counted (s)
    hold: f64,
}

impl Watchdog {
    pub fn new(T: f64) -> Self {
        Watchdog {
            T,
            t: 0.0,
            dir: 0.0,
            ext: 0.0,
            times: [0.0; SWINGS],
            n: 0,
            hold: 0.0,
        }
    }

    /// Forgets the swings seen so far.
    pub fn reset(&mut self, m_1R: f64) {
        self.dir = 0.0;
        self.ext = m_1R;
        self.n = 0;
    }

    /// Forgets the swings seen so far and ignores those of the next `t` seconds (the
    /// transient of a change of tuning).
    pub fn hold_off(&mut self, m_1R: f64, t: f64) {
        self.reset(m_1R);
        self.hold = self.t + t;
    }

    pub fn set_sample_time(&mut self, T: f64) {
        self.T = T;
    }

    /// One sample of the command `m_1R`; `swing` the reversal that counts (N.m), `window`
    /// the time (s) within which `SWINGS` swings make the loop unhealthy. Returns true when
    /// it is.
    pub fn step(&mut self, m_1R: f64, swing: f64, window: f64) -> bool {
        self.t += self.T;
        let reversed = if self.dir == 0.0 {
            // direction not known yet: the first departure by more than a swing sets it
            if (m_1R - self.ext).abs() > swing {
                self.dir = (m_1R - self.ext).signum();
                self.ext = m_1R;
            }
            false
        } else if (m_1R - self.ext) * self.dir > 0.0 {
            self.ext = m_1R;
            false
        } else if (self.ext - m_1R) * self.dir > swing {
            self.dir = -self.dir;
            self.ext = m_1R;
            true
        } else {
            false
        };
        if reversed && self.t >= self.hold {
            if self.n == SWINGS {
                self.times.copy_within(1.., 0);
                self.n -= 1;
            }
            self.times[self.n] = self.t;
            self.n += 1;
        }
        self.n == SWINGS && self.t - self.times[0] <= window
    }

    fn check_state(&mut self) -> Result<(), String> {
        if !(self.T > 0.0 && [-1.0, 0.0, 1.0].contains(&self.dir) && self.n <= SWINGS) {
            return Err("watchdog state: implausible".into());
        }
        Ok(())
    }
}

crate::state_codec! {
    Watchdog, check Watchdog::check_state;
    [T, t, dir, ext, n, hold, times]
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: f64 = 0.005;

    fn run(w: &mut Watchdog, f: impl Fn(f64) -> f64, t_end: f64) -> Option<f64> {
        let n = (t_end / T) as usize;
        (0..n).find_map(|k| {
            let t = k as f64 * T;
            w.step(f(t), 10e3, 1.5).then_some(t)
        })
    }

    #[test]
    fn flags_a_limit_cycle_within_one_and_a_half_seconds() {
        // the +10 % J_1 limit cycle: 10.7 rad/s between -18 and +45 kN.m
        let mut w = Watchdog::new(T);
        let t = run(&mut w, |t| 13.5e3 + 31.5e3 * (10.7 * t).sin(), 5.0).expect("flagged");
        // five swings are two periods and a half-period's start: 1.3 s at 10.7 rad/s
        assert!(t < 1.5, "flagged at {t} s");
    }

    #[test]
    fn ignores_stick_slip_and_damped_transients() {
        // stick-slip at 2 rad/s with the full torque swing
        let mut w = Watchdog::new(T);
        assert_eq!(run(&mut w, |t| 20e3 + 20e3 * (2.0 * t).sin(), 60.0), None);
        // a step response ringing at 10 rad/s with damping 0.3
        let mut w = Watchdog::new(T);
        let f = |t: f64| 30e3 * (-0.3 * 10.0 * t).exp() * (10.0 * t).cos();
        assert_eq!(run(&mut w, f, 10.0), None);
        // small fast noise below the swing threshold
        let mut w = Watchdog::new(T);
        assert_eq!(run(&mut w, |t| 4e3 * (40.0 * t).sin(), 10.0), None);
    }
}
