//! A random driller (design §10.3, §11.8): operator protocols as drillers drive a rig, for the
//! property test `tests/driller.rs`. A protocol is a list of segments in time; each segment
//! says what the driller does (start from rest by one of the [`Start`] profiles, apply the
//! weight by a ramp, by steps or by hand, pick up off bottom and go back, stop and restart,
//! change the speed or the torque limit while drilling) and ends with the driller holding
//! still, so that the last window is settled.

use crate::coupling::Operator;
use crate::starts::{Start, RPM};

/// A deterministic generator (64-bit LCG), one per protocol.
#[derive(Clone, Debug)]
pub struct Lcg(u64);

impl Lcg {
    pub fn new(seed: u64) -> Self {
        Lcg(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x2545_F491_4F6C_DD1D)
    }
    /// Uniform on [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    pub fn pick(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n - 1)
    }
}

/// How the driller brings the weight on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WeightOn {
    /// a linear ramp over `T_ramp` (s)
    Ramp { T_ramp: f64 },
    /// steps of `step` (t) every `dt` (s)
    Steps { step: f64, dt: f64 },
    /// by hand over `T_ramp`: overshooting by `overshoot` (a fraction) and settling over a
    /// few seconds, with a slow wobble of the brake
    Hand { T_ramp: f64, overshoot: f64 },
}

impl WeightOn {
    /// The weight (t) `t` s after the driller began to apply `W`.
    pub fn weight(&self, W: f64, t: f64) -> f64 {
        if t < 0.0 {
            return 0.0;
        }
        match *self {
            WeightOn::Ramp { T_ramp } => W * (t / T_ramp).min(1.0),
            WeightOn::Steps { step, dt } => (step * ((t / dt).floor() + 1.0)).min(W),
            WeightOn::Hand { T_ramp, overshoot } => {
                let ramp = ((1.0 + overshoot) * t / T_ramp).min(1.0 + overshoot);
                let settle = if t > T_ramp / (1.0 + overshoot) {
                    let s = t - T_ramp / (1.0 + overshoot);
                    overshoot * (1.0 - (-s / 3.0).exp())
                } else {
                    0.0
                };
                let wobble = 0.02 * (2.0 * std::f64::consts::PI * t / 7.0).sin();
                (W * (ramp - settle + wobble * ramp)).max(0.0)
            }
        }
    }

    /// Time until the weight is on and steady (s).
    pub fn duration(&self, W: f64) -> f64 {
        match *self {
            WeightOn::Ramp { T_ramp } => T_ramp,
            WeightOn::Steps { step, dt } => ((W / step).ceil() - 1.0).max(0.0) * dt,
            WeightOn::Hand { T_ramp, .. } => T_ramp + 15.0,
        }
    }

    fn random(r: &mut Lcg) -> Self {
        match r.pick(3) {
            0 => WeightOn::Ramp {
                T_ramp: r.range(5.0, 120.0),
            },
            1 => WeightOn::Steps {
                step: r.range(1.0, 5.0),
                dt: r.range(2.0, 8.0),
            },
            _ => WeightOn::Hand {
                T_ramp: r.range(5.0, 30.0),
                overshoot: r.range(0.0, 0.2),
            },
        }
    }
}

/// One thing the driller does, from `t0` (s) on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Segment {
    /// at rest, the bit off bottom
    Rest,
    /// a start from rest to `omega` (bit off bottom)
    StartUp { start: Start, omega: f64 },
    /// the weight brought on to `W` (t) while turning at `omega`
    Drill { omega: f64, W: f64, how: WeightOn },
    /// the bit picked up off bottom (turning at `omega`)
    PickUp { omega: f64 },
    /// the speed reference moved from `from` to `to` over `T_ramp` while drilling at `W`
    SpeedChange {
        from: f64,
        to: f64,
        T_ramp: f64,
        W: f64,
    },
    /// the rotation stopped (bit off bottom), then restarted by `start` to `omega`
    StopRestart { omega: f64, rest: f64, start: Start },
}

/// A protocol: segments with their start times, the torque limits, and the end.
#[derive(Clone, Debug)]
pub struct Protocol {
    pub segments: Vec<(f64, Segment)>,
    /// the torque limit before and after `t_limit`
    pub M_max: (f64, f64),
    pub t_limit: f64,
    pub t_end: f64,
    /// the driller holds still from here to `t_end` (the settled window is its last 20 s)
    pub t_still: f64,
    /// the speed and weight of the settled window
    pub omega: f64,
    pub W: f64,
}

impl Protocol {
    /// A random protocol within `W_max` (t) of final weight and speeds within `rpm` (rpm): a
    /// rest, a start from rest, turning off bottom, the weight on, then two or three of: a
    /// pick-up and back on, a speed change while drilling, a stop and a restart off bottom;
    /// the driller then holds still for at least 40 s.
    pub fn random(seed: u64, W_max: f64, rpm: (f64, f64)) -> Protocol {
        let r = &mut Lcg::new(seed);
        let random_start = |r: &mut Lcg| {
            let every = Start::every();
            every[r.pick(every.len())]
        };
        let mut omega = r.range(rpm.0, rpm.1) * RPM;
        let mut W = r.range(3.0, W_max);
        let mut t = 0.0;
        let mut segments = vec![(t, Segment::Rest)];
        t += r.range(1.0, 3.0);
        let start = random_start(r);
        segments.push((t, Segment::StartUp { start, omega }));
        t += start.duration(omega) + r.range(8.0, 15.0);
        let how = WeightOn::random(r);
        segments.push((t, Segment::Drill { omega, W, how }));
        t += how.duration(W) + r.range(10.0, 20.0);
        for _ in 0..2 + r.pick(2) {
            match r.pick(3) {
                0 => {
                    segments.push((t, Segment::PickUp { omega }));
                    t += r.range(8.0, 15.0);
                    let how = WeightOn::random(r);
                    segments.push((t, Segment::Drill { omega, W, how }));
                    t += how.duration(W) + r.range(10.0, 20.0);
                }
                1 => {
                    let to = r.range(rpm.0, rpm.1) * RPM;
                    let T_ramp = r.range(0.0, 10.0);
                    segments.push((
                        t,
                        Segment::SpeedChange {
                            from: omega,
                            to,
                            T_ramp,
                            W,
                        },
                    ));
                    omega = to;
                    t += T_ramp + r.range(10.0, 20.0);
                }
                _ => {
                    segments.push((t, Segment::PickUp { omega }));
                    t += r.range(8.0, 12.0);
                    let start = random_start(r);
                    let rest = r.range(1.0, 10.0);
                    segments.push((t, Segment::StopRestart { omega, rest, start }));
                    t += 2.0 + rest + start.duration(omega) + r.range(8.0, 15.0);
                    let how = WeightOn::random(r);
                    W = r.range(3.0, W_max);
                    segments.push((t, Segment::Drill { omega, W, how }));
                    t += how.duration(W) + r.range(10.0, 20.0);
                }
            }
        }
        let t_limit = r.range(segments[2].0, t);
        let M_max = (50e3, r.range(35e3, 60e3));
        let t_still = t;
        Protocol {
            segments,
            M_max,
            t_limit,
            t_end: t + 40.0,
            t_still,
            omega,
            W,
        }
    }

    /// The driller's inputs at `t`.
    pub fn operator(&self, t: f64) -> Operator {
        let i = self
            .segments
            .iter()
            .rposition(|(t0, _)| *t0 <= t)
            .unwrap_or(0);
        let (t0, seg) = self.segments[i];
        let s = t - t0;
        let (omega_R_op, WoB, bit_on_bottom) = match seg {
            Segment::Rest => (0.0, 0.0, false),
            Segment::StartUp { start, omega } => (start.reference(omega, s), 0.0, false),
            Segment::Drill { omega, W, how } => (omega, how.weight(W, s), true),
            Segment::PickUp { omega } => (omega, 0.0, false),
            Segment::SpeedChange {
                from,
                to,
                T_ramp,
                W,
            } => {
                let f = if T_ramp > 0.0 {
                    (s / T_ramp).min(1.0)
                } else {
                    1.0
                };
                (from + (to - from) * f, W, true)
            }
            Segment::StopRestart { omega, rest, start } => {
                // a 2 s ramp down, the rest, the restart
                let w = if s < 2.0 {
                    omega * (1.0 - s / 2.0)
                } else if s < 2.0 + rest {
                    0.0
                } else {
                    start.reference(omega, s - 2.0 - rest)
                };
                (w, 0.0, false)
            }
        };
        Operator {
            omega_R_op,
            WoB,
            bit_on_bottom,
            M_max_op: if t < self.t_limit {
                self.M_max.0
            } else {
                self.M_max.1
            },
            autotune: false,
        }
    }

    /// The times (s) of the protocol's starts from rest with the bit off bottom, and the
    /// time at which each start's identification window has surely ended.
    pub fn starts(&self) -> Vec<(f64, f64)> {
        self.segments
            .iter()
            .filter_map(|&(t0, seg)| match seg {
                Segment::StartUp { .. } => Some((t0, t0 + 8.0)),
                Segment::StopRestart { rest, .. } => Some((t0 + 2.0 + rest, t0 + 2.0 + rest + 8.0)),
                _ => None,
            })
            .collect()
    }
}
