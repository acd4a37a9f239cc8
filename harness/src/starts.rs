//! The ways an operator starts the string from rest (design §10.3): the speed reference over
//! the time since the start, for the identification's tests, the examples and the driller
//! generator. Every profile ends at the operator's speed `omega` and is monotone but for
//! [`Start::Paused`]'s pause.

use std::f64::consts::PI;

/// One revolution per minute (rad/s).
pub const RPM: f64 = PI / 30.0;

/// A start from rest to the speed `omega`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// the reference jumps to `omega`
    Step,
    /// a linear ramp over `T_ramp` (s)
    Ramp { T_ramp: f64 },
    /// an HMI knob: clicks of `click` (rad/s) every `dt` (s), the first at the start
    Staircase { click: f64, dt: f64 },
    /// a smooth start over `T_s` (s): `omega (1 - cos(pi t / T_s)) / 2`
    SCurve { T_s: f64 },
    /// a ramp over `T_ramp` that the operator holds at `fraction` of `omega` for `pause` s
    Paused {
        T_ramp: f64,
        fraction: f64,
        pause: f64,
    },
}

impl Start {
    /// The operator's reference `t` seconds after the start (0 before it).
    pub fn reference(&self, omega: f64, t: f64) -> f64 {
        if t < 0.0 {
            return 0.0;
        }
        let w = omega.abs();
        let r = match *self {
            Start::Step => w,
            Start::Ramp { T_ramp } => w * (t / T_ramp).min(1.0),
            Start::Staircase { click, dt } => (click * ((t / dt).floor() + 1.0)).min(w),
            Start::SCurve { T_s } => {
                if t >= T_s {
                    w
                } else {
                    0.5 * w * (1.0 - (PI * t / T_s).cos())
                }
            }
            Start::Paused {
                T_ramp,
                fraction,
                pause,
            } => {
                let t_hold = fraction * T_ramp;
                let t_ramp = if t < t_hold {
                    t
                } else {
                    (t - pause).max(t_hold)
                };
                w * (t_ramp / T_ramp).min(1.0)
            }
        };
        r * omega.signum()
    }

    /// Time from the start until the reference reaches `omega` (s).
    pub fn duration(&self, omega: f64) -> f64 {
        match *self {
            Start::Step => 0.0,
            Start::Ramp { T_ramp } => T_ramp,
            Start::Staircase { click, dt } => ((omega.abs() / click).ceil() - 1.0).max(0.0) * dt,
            Start::SCurve { T_s } => T_s,
            Start::Paused { T_ramp, pause, .. } => T_ramp + pause,
        }
    }

    /// The profiles of the identification's tests (design §10.3): a step; ramps of 0.5 to
    /// 30 s; staircases of 1 to 10 rpm per click every 0.2 to 2 s; an S-curve; a ramp paused
    /// partway.
    pub fn every() -> Vec<Start> {
        let mut v = vec![Start::Step];
        for T_ramp in [0.5, 2.0, 5.0, 10.0, 20.0, 30.0] {
            v.push(Start::Ramp { T_ramp });
        }
        for (click, dt) in [(1.0, 0.2), (5.0, 0.5), (10.0, 2.0), (1.0, 2.0), (5.0, 2.0)] {
            v.push(Start::Staircase {
                click: click * RPM,
                dt,
            });
        }
        v.push(Start::SCurve { T_s: 8.0 });
        v.push(Start::Paused {
            T_ramp: 10.0,
            fraction: 0.3,
            pause: 5.0,
        });
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_profile_starts_at_rest_and_reaches_the_speed_at_its_duration() {
        let omega = 60.0 * RPM;
        for s in Start::every() {
            assert_eq!(s.reference(omega, -1e-3), 0.0, "{s:?}");
            assert!(s.reference(omega, 1e-3) > 0.0, "{s:?}");
            let d = s.duration(omega);
            assert!(
                (s.reference(omega, d + 1e-9) - omega).abs() < 1e-12,
                "{s:?}"
            );
            if d > 0.3 {
                assert!(s.reference(omega, d - 0.25) < omega, "{s:?}");
            }
            assert_eq!(s.reference(-omega, 1.0), -s.reference(omega, 1.0));
        }
    }
}
