//! In-place identification of the top-drive inertia `J_1`, in the units of the torque
//! command (so that it identifies `J_1 / k_T` and absorbs a torque-constant error), from a
//! start of rotation with the bit off bottom (design §10).
//!
//! Until the torsional wave that the start sends down the string comes back from the first
//! impedance change (`t_r = 2 l_top / sqrt(G/rho)`, `l_top` the length of the top section),
//! the motor sees a semi-infinite string of characteristic impedance `Z = I_p sqrt(G rho)`:
//! the string torque at the top is `Z (omega_1 - omega_1(0))`. The motor equation integrated
//! from the start,
//! ```text
//! int_0^t (m_1 - m_0) dtau = J_1 Delta omega_1(t) + Z int_0^t Delta omega_1 dtau,
//! ```
//! with `m_0` the torque that held the string at rest before the start (a residual twist),
//! is linear in `J_1` and `Z`. (A fitted constant torque would be collinear with `J_1` on a
//! constant-acceleration ramp: `J_1 a t + m_0 t`.) A constant `b_0` is fitted beside them:
//! an error of the torque-lag model shifts the integrated torque by `Delta T_sigma m_1` once
//! the start transient has passed, which a fit with `Delta omega ~ t` and `int Delta omega ~
//! t^2` alone would turn into an inertia error of `4 b_0 / (a t_w)` (1 % for a 33 % lag
//! error on a 2.5 km string).
//! A least-squares fit over the window `[0, 0.9 t_r]` of a short speed ramp under the stiff
//! speed loop gives `J_1`; `Z` comes out as a by-product and checks the geometry.
//! Integrating keeps the fit insensitive to speed noise (no differentiation) and to the
//! torque lag (its error is `Delta T_sigma m_1(t)`, small against `J_1 Delta omega_1`).
//!
//! Plausibility (a refused identification changes nothing): the bit must be off bottom, the
//! string at rest (no ringing torque), the window long enough, the command unsaturated, the
//! identified `Z` within 25 % of the geometry's, and the fit residual (as a torque, over
//! tenths of the window) within 3 % of the peak torque.

use crate::codec;
use crate::geometry::Geometry;
use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

/// Settings of the identification (FMU parameters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdentifyConfig {
    /// identify at each start of rotation from rest with the bit off bottom
    pub enabled: bool,
    /// inertia torque of the identification ramp, as a fraction of the operator's limit
    pub accel_fraction: f64,
    /// the inertia put in use is `(1 - bias)` times the identified one (benign side)
    pub bias: f64,
    /// accepted deviation of the identified `Z` from the geometry's
    pub Z_tolerance: f64,
    /// accepted fit residual, as a fraction of the peak torque
    pub max_residual: f64,
    /// least speed the window ramps to (rad/s): a start whose reference is still lower when
    /// the motor leaves rest (a ramp, a staircase, an S-curve) is taken to this speed in the
    /// window, then joins the operator's reference (design §10.3)
    pub speed: f64,
}

impl IdentifyConfig {
    /// The `Default` and the start values of the controller FMU's `identify_*` parameters.
    pub const DEFAULT: IdentifyConfig = IdentifyConfig {
        enabled: true,
        accel_fraction: 0.4,
        bias: 0.015,
        Z_tolerance: 0.25,
        max_residual: 0.03,
        speed: 4.0,
    };
}

impl Default for IdentifyConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl IdentifyConfig {
    pub fn validate(&self) -> Result<(), String> {
        for (name, v, lo, hi) in [
            ("accel_fraction", self.accel_fraction, 0.01, 1.0),
            ("bias", self.bias, 0.0, 0.5),
            ("Z_tolerance", self.Z_tolerance, 0.01, 1.0),
            ("max_residual", self.max_residual, 0.001, 1.0),
            ("speed", self.speed, 0.1, 100.0),
        ] {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err(format!("identify: {name} = {v} must be in [{lo}, {hi}]"));
            }
        }
        Ok(())
    }
}

crate::int_enum! {
    /// Outcome of the last identification (`J_1_ident` output).
    pub enum IdentResult: i32 {
        /// none attempted yet
        None = 0,
        /// accepted: the inertia in use is the identified one (less the bias)
        Accepted = 1,
        /// running (the ramp is on)
        Running = 2,
        BitOnBottom = -1,
        Ringing = -2,
        WindowTooShort = -3,
        ImpedanceOff = -4,
        Residual = -5,
        Interrupted = -6,
        Saturated = -7,
        Implausible = -8,
    }
}

/// Number of grid points (tenths of the window plus its start) for the residual check.
const GRID: usize = 11;
/// Longest torque lag the lag fit accepts (s).
const MAX_T_SIGMA: f64 = 0.5;
/// Smallest share of the string (`Z int Delta omega`) in the impulse for `Z` to be fitted.
const MIN_Z_SHARE: f64 = 0.05;
/// Largest string torque at rest, as a fraction of the torque limit, for the string to count
/// as relaxed.
const RELAXED_FRACTION: f64 = 0.1;
/// Shortest interval of the residual check (s).
const MIN_INTERVAL: f64 = 0.25;
/// Largest p2p of the estimated string torque at rest, as a fraction of the ramp's inertia
/// torque, for the string to count as not ringing.
const RING_FRACTION: f64 = 0.05;
/// An operator's reference within this band (rad/s) asks for rest: the hold keeps the motor
/// still in it, a start leaves it.
pub const REST_BAND: f64 = 0.1;
/// The motor counts as at rest below this fraction of the operator's new reference.
const REST_FRACTION: f64 = 0.01;
/// Motor speed that ends a hold (rad/s).
const HOLD_RELEASE_SPEED: f64 = 0.2;
/// A target the operator's reference passes within this fraction of the window raises the
/// window's rate; later only its target (design §10.3).
const RATE_CHANGE_FRACTION: f64 = 0.25;
/// After the window the ramp waits for an operator's reference below it that rose within this
/// time (s): a ramp, or a staircase between its clicks (design §10.3).
const TAIL_WAIT: f64 = 2.5;
/// Time at rest before a start counts as a start from rest (s).
const REST_TIME: f64 = 0.5;

/// Means over the rest before a start, in blocks of `REST_TIME / 2`: the torque that held the
/// string (the mean of the drive torque over the rest, so that speed noise through the
/// stiff loop does not enter the fit as a constant torque) and the drift of the estimated
/// string torque between the last two blocks (a string that still rings).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
struct RestBlocks {
    /// current block: samples, sums of m_1 and m_hat
    n: f64,
    m_1: f64,
    m_hat: f64,
    /// completed blocks (at most 2 counted), means of the last two (`b2` the newest), and
    /// the sums of m_1 and samples over the two
    complete: f64,
    b1_m_hat: f64,
    b2_m_hat: f64,
    b1_m_1: f64,
    b1_n: f64,
    b2_m_1: f64,
    b2_n: f64,
}

impl RestBlocks {
    fn add(&mut self, m_1: f64, m_hat: f64, block: f64) {
        self.n += 1.0;
        self.m_1 += m_1;
        self.m_hat += m_hat;
        if self.n >= block {
            self.b1_m_hat = self.b2_m_hat;
            self.b1_m_1 = self.b2_m_1;
            self.b1_n = self.b2_n;
            self.b2_m_hat = self.m_hat / self.n;
            self.b2_m_1 = self.m_1;
            self.b2_n = self.n;
            self.complete = (self.complete + 1.0).min(2.0);
            self.n = 0.0;
            self.m_1 = 0.0;
            self.m_hat = 0.0;
        }
    }

    fn mean_m_1(&self) -> f64 {
        (self.b1_m_1 + self.b2_m_1 + self.m_1) / (self.b1_n + self.b2_n + self.n).max(1.0)
    }

    fn drift(&self) -> f64 {
        (self.b2_m_hat - self.b1_m_hat).abs()
    }

    fn to_array(self) -> [f64; 10] {
        [
            self.n,
            self.m_1,
            self.m_hat,
            self.complete,
            self.b1_m_hat,
            self.b2_m_hat,
            self.b1_m_1,
            self.b1_n,
            self.b2_m_1,
            self.b2_n,
        ]
    }

    fn from_array(a: &[f64]) -> Self {
        RestBlocks {
            n: a[0],
            m_1: a[1],
            m_hat: a[2],
            complete: a[3],
            b1_m_hat: a[4],
            b2_m_hat: a[5],
            b1_m_1: a[6],
            b1_n: a[7],
            b2_m_1: a[8],
            b2_n: a[9],
        }
    }
}

/// What the identifier asks of the drive in this sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum IdentDrive {
    /// nothing: normal control
    Idle,
    /// at rest with the bit off bottom, ready for the next start: the stiff speed loop
    /// holds the motor (a loop whose inertia is too high could not even stand still), still
    /// while the operator's reference is within [`REST_BAND`] (the first part of a ramp), on
    /// it otherwise
    Hold,
    /// this speed reference (the ramp) under the normal tuning, after the window until the
    /// ramp reaches the operator's reference
    Ramp { omega_R: f64 },
    /// the window: this torque command, the ramp's feedforward (inertia, impedance, rest
    /// torque) with a soft speed feedback, on this ramp reference
    Torque { omega_R: f64, m_1R: f64 },
}

/// An accepted identification.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Identified {
    /// identified inertia `J_1 / k_T` (kg.m^2)
    pub J_1: f64,
    /// identified impedance (N.m.s/rad)
    pub Z: f64,
    /// torque that held the string at rest before the start (N.m)
    pub m_0: f64,
    /// the drive's torque-lag time constant, identified from its reported torque (s); None
    /// when the reported torque follows the command as a first-order lag neither in the
    /// same sample nor one sample late (not connected, or a delay of a fraction of a sample)
    pub T_sigma: Option<f64>,
    /// whether the drive gets each command one sample late (a master that steps both FMUs
    /// from the values exchanged at the step's start): the lag of the delayed command fits
    /// the reported torque better than that of the command itself; None with `T_sigma`
    pub delayed: Option<bool>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Identifier {
    cfg: IdentifyConfig,
    T: f64,
    /// impedance and reflection time of the top section (geometry)
    Z_geo: f64,
    t_r: f64,
    /// the stiff loop holds the motor at rest; the statistics of the rest before a start
    holding: bool,
    blocks: RestBlocks,
    running: bool,
    /// after the window: the ramp goes on under the normal tuning
    tail: bool,
    /// samples since the start, start speed, ramp rate and target
    k: u64,
    omega_0: f64,
    a: f64,
    omega_target: f64,
    /// the ramp passes `omega_base` at sample `k_base` (the start, or the sample its rate or
    /// target last changed); the fastest rate it may take (rad/s^2)
    omega_base: f64,
    k_base: u64,
    a_max: f64,
    /// rate of the ramp after the window (the window's last), and the operator's reference of
    /// the last sample
    a_tail: f64,
    omega_op_last: f64,
    /// time since the operator's reference last rose (s)
    t_rise: f64,
    /// integrals: int m_1, int Delta omega_1; last Delta omega_1
    I_m: f64,
    I_w: f64,
    dw_last: f64,
    peak: f64,
    /// torque at rest before the start (N.m)
    m_0: f64,
    /// the fit starts after the torque lag's start transient (s)
    t_skip: f64,
    /// normal equations of [Delta omega, int Delta omega, 1] -> int (m_1 - m_0)
    A: Matrix3<f64>,
    b: Vector3<f64>,
    /// the same integrated torque and right side with the torque of the command one sample
    /// late (design §10.5): the fit takes the one the reported torque confirms
    I_m_late: f64,
    b_late: Vector3<f64>,
    /// residual grid: (t, int m, Delta omega, int Delta omega, int m one sample late)
    grid: [[f64; 5]; GRID],
    n_grid: usize,
    result: IdentResult,
    last: Option<Identified>,
    /// lag fit of the reported torque: sums of x^2, x y, y^2 with x = m_1(k) - m_1R(k),
    /// y = m_1(k+1) - m_1R(k); the same with the command one sample late, m_1R(k-1), in
    /// `lag_late`; the reported torque of the last and of this sample, the last command and
    /// the one before
    lag: [f64; 3],
    lag_late: [f64; 3],
    meas_prev: f64,
    meas: f64,
    cmd_last: f64,
    cmd_prev: f64,
}

/// The top section (first with a length) of the geometry: its impedance and the round trip
/// time of a torsional wave over it.
pub fn top_section_wave(g: &Geometry) -> (f64, f64) {
    let c_wave = (g.G / g.rho).sqrt();
    let top = g
        .sections()
        .into_iter()
        .find(|s| s.length > 0.0)
        .unwrap_or(g.drill_pipe);
    (top.impedance(g.G, g.rho), 2.0 * top.length / c_wave)
}

impl Identifier {
    pub fn new(cfg: &IdentifyConfig, geometry: &Geometry, T: f64) -> Self {
        let (Z_geo, t_r) = top_section_wave(geometry);
        Identifier {
            cfg: *cfg,
            T,
            Z_geo,
            t_r,
            blocks: RestBlocks::default(),
            holding: false,
            running: false,
            tail: false,
            k: 0,
            omega_0: 0.0,
            a: 0.0,
            omega_target: 0.0,
            omega_base: 0.0,
            k_base: 0,
            a_max: 0.0,
            a_tail: 0.0,
            omega_op_last: 0.0,
            t_rise: 0.0,
            I_m: 0.0,
            I_w: 0.0,
            dw_last: 0.0,
            peak: 0.0,
            m_0: 0.0,
            t_skip: 0.0,
            A: Matrix3::zeros(),
            b: Vector3::zeros(),
            I_m_late: 0.0,
            b_late: Vector3::zeros(),
            grid: [[0.0; 5]; GRID],
            n_grid: 0,
            result: IdentResult::None,
            last: None,
            lag: [0.0; 3],
            lag_late: [0.0; 3],
            meas_prev: 0.0,
            meas: 0.0,
            cmd_last: 0.0,
            cmd_prev: 0.0,
        }
    }

    /// Intervals of the residual check: tenths of the fit window, each at least
    /// `MIN_INTERVAL` long (speed noise over a shorter one looks like a torque residual), at
    /// least 3.
    fn intervals(&self) -> usize {
        (((self.window() - self.t_skip) / MIN_INTERVAL) as usize).clamp(3, GRID - 1)
    }

    /// Length of the fit window (s).
    pub fn window(&self) -> f64 {
        0.9 * self.t_r
    }

    /// Shortest usable window: 40 samples, and long enough for the torque lag to settle.
    fn min_window(&self, T_sigma: f64) -> f64 {
        (40.0 * self.T).max(20.0 * T_sigma).max(0.2)
    }

    /// The drive's reported torque now (command units; what the `m_1` input carries) and
    /// the command of the last sample: data of the torque-lag fit, given before each
    /// [`step`](Self::step).
    pub fn observe_drive(&mut self, m_1_reported: f64, m_1R_last: f64) {
        self.meas = m_1_reported;
        self.cmd_prev = self.cmd_last;
        self.cmd_last = m_1R_last;
    }

    pub fn result(&self) -> IdentResult {
        self.result
    }

    /// The top section's impedance from the geometry (N.m.s/rad), against which the fitted
    /// `Z` is checked.
    pub fn Z_geo(&self) -> f64 {
        self.Z_geo
    }

    pub fn last(&self) -> Option<Identified> {
        self.last
    }

    /// Forgets a running identification (supervisor took over).
    pub fn interrupt(&mut self) {
        self.tail = false;
        if self.running {
            self.running = false;
            self.result = IdentResult::Interrupted;
        }
    }

    /// Re-targets the sample time (the controller runs at another period).
    pub fn set_sample_time(&mut self, T: f64) {
        if self.running {
            self.interrupt();
        }
        self.T = T;
    }

    /// One sample. `m_1` is the torque over the sample that ended now (command units), with
    /// the command reaching the drive in the same sample, `m_1_late` the same one sample late,
    /// `delayed` which of the two the controller uses; `J_1` the nameplate inertia (ramp
    /// rate, feedforward, plausibility), `T_sigma` the torque lag in use, `M_max` the limit in
    /// use, `saturated` whether the last command was clipped. `allowed`: the supervisor and
    /// auto-tuner are idle. Returns the drive it wants and, at the end of an accepted window,
    /// the identification.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        omega_R_op: f64,
        omega_1: f64,
        m_hat: f64,
        mdot_hat: f64,
        (m_1, m_1_late, delayed): (f64, f64, bool),
        bit_on_bottom: bool,
        J_1: f64,
        T_sigma: f64,
        M_max: f64,
        saturated: bool,
        allowed: bool,
    ) -> (IdentDrive, Option<Identified>) {
        if !self.cfg.enabled {
            return (IdentDrive::Idle, None);
        }
        if self.running {
            return self.run(
                omega_R_op,
                omega_1,
                (m_1, m_1_late, delayed),
                bit_on_bottom,
                saturated,
                allowed,
                J_1,
            );
        }
        if self.tail {
            self.k += 1;
            if omega_R_op.abs() > self.omega_op_last.abs()
                && omega_R_op.signum() == self.omega_op_last.signum()
            {
                self.t_rise = 0.0;
            } else {
                self.t_rise += self.T;
            }
            // the operator's reference rose within the last TAIL_WAIT (a ramp, a staircase
            // between its clicks)
            let rising = self.t_rise < TAIL_WAIT;
            self.omega_op_last = omega_R_op;
            if omega_R_op != self.omega_target && omega_R_op.abs() > REST_BAND {
                // the operator's reference moved: the ramp waits where it is for a reference
                // that rises towards it, and turns towards any other at the window's rate
                let here = self.ramp(self.k - 1);
                let ahead = here.abs() > omega_R_op.abs() && here.signum() == omega_R_op.signum();
                if rising && ahead {
                    self.retarget(self.k - 1, here, 0.0);
                } else {
                    self.retarget(self.k - 1, omega_R_op, self.a_tail);
                }
            }
            let w = self.ramp(self.k);
            if omega_R_op.abs() <= REST_BAND || !allowed || w == omega_R_op {
                self.tail = false;
            } else {
                return (IdentDrive::Ramp { omega_R: w }, None);
            }
        }
        // at rest: the motor stands still and the string is relaxed (a wound string, e.g. on
        // a stuck bit, is not at rest: the supervisor's business, not the identifier's)
        let at_rest = omega_1.abs() <= 0.05_f64.max(REST_FRACTION * omega_R_op.abs())
            && m_hat.abs() <= RELAXED_FRACTION * M_max
            && allowed;
        let starting = omega_R_op.abs() > REST_BAND && omega_1.abs() <= 0.05;
        if starting && self.blocks.complete == 2.0 && allowed {
            // a start from rest: the operator's reference left zero
            let a = self.cfg.accel_fraction * M_max / J_1;
            let torque = J_1 * a;
            // the string torque drifted between the last two blocks at rest by more than the
            // threshold, or would drift by as much over the window at the smaller of that
            // rate and the estimated rate mdot_hat (noise makes mdot_hat alone unreliable)
            let rate = self.blocks.drift() / (0.5 * REST_TIME);
            let ringing = self.blocks.drift() > RING_FRACTION * torque
                || rate.min(mdot_hat.abs()) * self.window() > RING_FRACTION * torque;
            let m_0 = self.blocks.mean_m_1();
            self.blocks = RestBlocks::default();
            self.result = if bit_on_bottom {
                IdentResult::BitOnBottom
            } else if self.window() < self.min_window(T_sigma) {
                IdentResult::WindowTooShort
            } else if ringing {
                IdentResult::Ringing
            } else {
                self.start(omega_R_op, omega_1, a, m_0, T_sigma);
                IdentResult::Running
            };
            if self.running {
                return (
                    IdentDrive::Torque {
                        omega_R: self.omega_0,
                        m_1R: self.feedforward(self.omega_0, omega_1, J_1),
                    },
                    None,
                );
            }
            return (IdentDrive::Idle, None);
        }
        if at_rest && omega_R_op.abs() <= REST_BAND {
            self.blocks
                .add(m_1, m_hat, (0.5 * REST_TIME / self.T).ceil());
            if !bit_on_bottom {
                self.holding = true;
                return (IdentDrive::Hold, None);
            }
        } else {
            self.blocks = RestBlocks::default();
        }
        // a hold lasts, with hysteresis, until the operator starts, the bit is put on bottom,
        // the motor is turned away or the string winds (no toggling of the tuning at the edge
        // of the rest conditions)
        self.holding &= omega_R_op.abs() <= REST_BAND
            && !bit_on_bottom
            && allowed
            && omega_1.abs() <= HOLD_RELEASE_SPEED
            && m_hat.abs() <= 2.0 * RELAXED_FRACTION * M_max;
        if self.holding {
            return (IdentDrive::Hold, None);
        }
        (IdentDrive::Idle, None)
    }

    fn start(&mut self, omega_R_op: f64, omega_1: f64, a: f64, m_0: f64, T_sigma: f64) {
        self.running = true;
        self.m_0 = m_0;
        // the stiff loop takes up the ramp within a few torque-lag constants
        self.t_skip = (8.0 * T_sigma + 2.0 * self.T).min(0.2 * self.window());
        self.k = 0;
        self.omega_0 = omega_1;
        self.omega_base = omega_1;
        self.k_base = 0;
        self.a_max = a;
        // ramp to the operator's reference, at least to the identification speed (10.5a),
        // never faster than a; slower when the target is reached well within the window
        let target = omega_R_op.signum() * omega_R_op.abs().max(self.cfg.speed);
        self.omega_target = target;
        self.a = self.window_rate(target) * (target - omega_1).signum();
        self.I_m = 0.0;
        self.I_w = 0.0;
        self.dw_last = 0.0;
        self.peak = 0.0;
        self.A = Matrix3::zeros();
        self.b = Vector3::zeros();
        self.I_m_late = 0.0;
        self.b_late = Vector3::zeros();
        self.grid = [[0.0; 5]; GRID];
        self.n_grid = 0;
        self.lag = [0.0; 3];
        self.lag_late = [0.0; 3];
        self.meas_prev = self.meas;
    }

    /// Torque command of the window for ramp reference `omega_R` and speed `omega_1`:
    /// `m_0 + J_1 a + Z (omega_R - omega_0)` makes the motor follow the ramp; the speed
    /// feedback `3 J_1 / t_w` corrects a wrong `J_1` within a third of the window. Being
    /// soft, it passes little speed noise into the torque (a stiff loop would put `K_R`
    /// times the noise into the integrated torque of the fit).
    fn feedforward(&self, omega_R: f64, omega_1: f64, J_1: f64) -> f64 {
        let K_fb = 3.0 * J_1 / self.window();
        self.m_0 + J_1 * self.a + self.Z_geo * (omega_R - self.omega_0) + K_fb * (omega_R - omega_1)
    }

    /// Rate of the window's ramp to `target` (rad/s^2): reached at 0.8 of the window, never
    /// faster than `a_max`.
    fn window_rate(&self, target: f64) -> f64 {
        self.a_max
            .min((target - self.omega_0).abs() / (0.8 * self.window()))
    }

    /// The ramp turns at sample `k` (where it is then) towards `target` at `rate`.
    fn retarget(&mut self, k: u64, target: f64, rate: f64) {
        self.omega_base = self.ramp(k);
        self.k_base = k;
        self.omega_target = target;
        self.a = rate * (target - self.omega_base).signum();
    }

    /// The ramp reference `k` samples after the start.
    fn ramp(&self, k: u64) -> f64 {
        let w = self.omega_base + self.a * (k - self.k_base) as f64 * self.T;
        if self.a >= 0.0 {
            w.min(self.omega_target)
        } else {
            w.max(self.omega_target)
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn run(
        &mut self,
        omega_R_op: f64,
        omega_1: f64,
        (m_1, m_1_late, delayed): (f64, f64, bool),
        bit_on_bottom: bool,
        saturated: bool,
        allowed: bool,
        J_1: f64,
    ) -> (IdentDrive, Option<Identified>) {
        // the operator stops or reverses: the window ends (a reference that moves on in the
        // same direction does not end it)
        let stopped =
            omega_R_op.abs() <= REST_BAND || omega_R_op.signum() != self.omega_target.signum();
        if bit_on_bottom || !allowed || stopped {
            self.running = false;
            self.result = IdentResult::Interrupted;
            return (IdentDrive::Idle, None);
        }
        if omega_R_op.abs() > self.omega_target.abs() {
            // the operator's reference passed the window's target (a ramp, a staircase): the
            // window's ramp takes the new target; in the first part of the window at the rate
            // that reaches it within the window, later at its rate (a step of the
            // acceleration within the fit excites the string's dispersion, design §10.3)
            let early = (self.k as f64) * self.T < RATE_CHANGE_FRACTION * self.window();
            let rate = if early {
                self.window_rate(omega_R_op).max(self.a.abs())
            } else {
                self.a.abs()
            };
            self.retarget(self.k, omega_R_op, rate);
        }
        if saturated {
            self.running = false;
            self.result = IdentResult::Saturated;
            return (IdentDrive::Idle, None);
        }
        // the sample that ended now: torque over it, speed at its end
        self.k += 1;
        let t = self.k as f64 * self.T;
        let dw = omega_1 - self.omega_0;
        self.I_m += (m_1 - self.m_0) * self.T;
        self.I_m_late += (m_1_late - self.m_0) * self.T;
        self.I_w += 0.5 * (self.dw_last + dw) * self.T;
        self.dw_last = dw;
        self.peak = self.peak.max((m_1 - self.m_0).abs());
        // first-order lag of the reported torque over the sample that ended now, towards the
        // command of that sample and towards the one before (design §10.5)
        for (sums, cmd) in [
            (&mut self.lag, self.cmd_last),
            (&mut self.lag_late, self.cmd_prev),
        ] {
            let (x, y) = (self.meas_prev - cmd, self.meas - cmd);
            if x.is_finite() && y.is_finite() {
                sums[0] += x * x;
                sums[1] += x * y;
                sums[2] += y * y;
            }
        }
        self.meas_prev = self.meas;
        let w = self.window();
        if t >= self.t_skip - 0.5 * self.T {
            let phi = Vector3::new(dw, self.I_w, 1.0);
            self.A += phi * phi.transpose();
            self.b += phi * self.I_m;
            self.b_late += phi * self.I_m_late;
        }
        let next_grid =
            self.t_skip + self.n_grid as f64 * (w - self.t_skip) / self.intervals() as f64;
        if self.n_grid <= self.intervals() && t >= next_grid - 0.5 * self.T {
            self.grid[self.n_grid] = [t, self.I_m, dw, self.I_w, self.I_m_late];
            self.n_grid += 1;
        }
        if t + 0.5 * self.T < w {
            let omega_R = self.ramp(self.k);
            return (
                IdentDrive::Torque {
                    omega_R,
                    m_1R: self.feedforward(omega_R, omega_1, J_1),
                },
                None,
            );
        }
        self.running = false;
        self.tail = true;
        self.a_tail = self.a.abs();
        self.omega_op_last = omega_R_op;
        self.t_rise = 0.0;
        let (result, id) = self.fit(J_1, delayed);
        self.result = result;
        if let Some(id) = id {
            self.last = Some(id);
        }
        // the ramp goes on from where the window left it (the tail)
        let w = self.ramp(self.k);
        if w == omega_R_op {
            (IdentDrive::Idle, id)
        } else {
            (IdentDrive::Ramp { omega_R: w }, id)
        }
    }

    /// Least squares over the window and the plausibility checks, with the torque of the
    /// command's delay the reported torque shows, or without it the one in use (`delayed`).
    fn fit(&self, J_1: f64, delayed: bool) -> (IdentResult, Option<Identified>) {
        let lag = self.lag_model();
        let (b, I_m, col) = if lag.map_or(delayed, |(_, late)| late) {
            (self.b_late, self.I_m_late, 4)
        } else {
            (self.b, self.I_m, 1)
        };
        // scale the columns to O(1) before inverting
        let s = Vector3::new(
            1.0 / self.A[(0, 0)].sqrt().max(1e-300),
            1.0 / self.A[(1, 1)].sqrt().max(1e-300),
            1.0 / self.A[(2, 2)].sqrt().max(1e-300),
        );
        let S = Matrix3::from_diagonal(&s);
        let As = S * self.A * S;
        let Some(inv) = As.try_inverse() else {
            return (IdentResult::Implausible, None);
        };
        let x = S * (inv * (S * b));
        // the string's share of the impulse: on a short window (a short top section) it is
        // a few percent, too little to identify Z under speed noise, and a free Z then
        // spoils J: Z is taken from the geometry and J refitted (without the Z check)
        let share = self.Z_geo * self.I_w / I_m.abs().max(1e-300);
        let (J, Z) = if share >= MIN_Z_SHARE {
            (x[0], x[1])
        } else {
            let Ar = Matrix2::new(
                self.A[(0, 0)],
                self.A[(0, 2)],
                self.A[(2, 0)],
                self.A[(2, 2)],
            );
            let br = Vector2::new(
                b[0] - self.Z_geo * self.A[(0, 1)],
                b[2] - self.Z_geo * self.A[(2, 1)],
            );
            let s = Vector2::new(s[0], s[2]);
            let S = Matrix2::from_diagonal(&s);
            let Some(inv) = (S * Ar * S).try_inverse() else {
                return (IdentResult::Implausible, None);
            };
            ((S * (inv * (S * br)))[0], self.Z_geo)
        };
        let m_0 = self.m_0;
        if !(J.is_finite() && J > 0.5 * J_1 && J < 2.0 * J_1) {
            return (IdentResult::Implausible, None);
        }
        if (Z / self.Z_geo - 1.0).abs() > self.cfg.Z_tolerance {
            return (IdentResult::ImpedanceOff, None);
        }
        // residual as a torque: change of the integrated residual over each tenth
        let res = |g: &[f64; 5]| g[col] - (J * g[2] + Z * g[3]);
        let mut worst: f64 = 0.0;
        for i in 1..self.n_grid {
            let (a, b) = (&self.grid[i - 1], &self.grid[i]);
            let dt = b[0] - a[0];
            if dt > 0.0 {
                worst = worst.max(((res(b) - res(a)) / dt).abs());
            }
        }
        if worst > self.cfg.max_residual * self.peak {
            return (IdentResult::Residual, None);
        }
        (
            IdentResult::Accepted,
            Some(Identified {
                J_1: J,
                Z,
                m_0,
                T_sigma: lag.map(|(T_sigma, _)| T_sigma),
                delayed: lag.map(|(_, delayed)| delayed),
            }),
        )
    }

    /// The torque lag of the reported torque and whether it follows the command one sample
    /// late: the better of the two fits of [`lag_fit`](Self::lag_fit), if either is accepted.
    fn lag_model(&self) -> Option<(f64, bool)> {
        match (self.lag_fit(&self.lag), self.lag_fit(&self.lag_late)) {
            (Some((T_sigma, r2)), Some((late, r2_late))) => Some(if r2_late > r2 {
                (late, true)
            } else {
                (T_sigma, false)
            }),
            (Some((T_sigma, _)), None) => Some((T_sigma, false)),
            (None, Some((late, _))) => Some((late, true)),
            (None, None) => None,
        }
    }

    /// The torque-lag time constant from the sums of a lag fit: `y = exp(-T/T_sigma) x` by
    /// least squares, accepted when it explains at least 98 % of `y` and gives a lag of at
    /// most `MAX_T_SIGMA` (a reported torque that does not move gives `y = x`, an infinite
    /// lag); with the share of `y` it explains.
    fn lag_fit(&self, sums: &[f64; 3]) -> Option<(f64, f64)> {
        let [xx, xy, yy] = *sums;
        if !(xx > 0.0 && yy > 0.0) {
            return None;
        }
        let a = xy / xx;
        let r2 = 1.0 - (yy - 2.0 * a * xy + a * a * xx) / yy;
        if !(r2 >= 0.98 && a >= 0.0 && a <= (-self.T / MAX_T_SIGMA).exp()) {
            return None;
        }
        Some((if a < 1e-12 { 0.0 } else { -self.T / a.ln() }, r2))
    }

    /// The last identification's inertia, impedance and offset, and whether there is one.
    fn last_head(&self) -> [f64; 4] {
        self.last.map_or([0.0; 4], |l| [l.J_1, l.Z, l.m_0, 1.0])
    }
    fn set_last_head(&mut self, v: [f64; 4]) -> Result<(), String> {
        let mut has = false;
        codec::Scalars::take(&mut has, &v[3..])?;
        self.last = has.then_some(Identified {
            J_1: v[0],
            Z: v[1],
            m_0: v[2],
            T_sigma: None,
            delayed: None,
        });
        Ok(())
    }

    /// The last identification's torque lag, -1 for none.
    fn last_T_sigma(&self) -> f64 {
        self.last.and_then(|l| l.T_sigma).unwrap_or(-1.0)
    }
    fn set_last_T_sigma(&mut self, v: f64) -> Result<(), String> {
        if !(v == -1.0 || (0.0..=MAX_T_SIGMA).contains(&v)) {
            return Err(format!("identifier state: identified T_sigma {v}"));
        }
        if let Some(l) = &mut self.last {
            l.T_sigma = (v >= 0.0).then_some(v);
        }
        Ok(())
    }

    /// The last identification's command delay: -1 for none, 0 or 1 sample.
    fn last_delayed(&self) -> f64 {
        self.last
            .and_then(|l| l.delayed)
            .map_or(-1.0, |d| f64::from(u8::from(d)))
    }
    fn set_last_delayed(&mut self, v: f64) -> Result<(), String> {
        if ![-1.0, 0.0, 1.0].contains(&v) {
            return Err(format!("identifier state: identified command delay {v}"));
        }
        if let Some(l) = &mut self.last {
            l.delayed = (v >= 0.0).then_some(v == 1.0);
        }
        Ok(())
    }

    fn check_state(&mut self) -> Result<(), String> {
        if self.n_grid > GRID {
            return Err(format!("identifier state: grid count {}", self.n_grid));
        }
        // every value is finite (read as such)
        if self.T <= 0.0 {
            return Err(format!("identifier state: sample time {}", self.T));
        }
        if let Some(l) = self.last.filter(|l| l.J_1 <= 0.0) {
            return Err(format!("identifier state: identified J_1 {}", l.J_1));
        }
        if ![0.0, 1.0, 2.0].contains(&self.blocks.complete) || self.blocks.n < 0.0 {
            return Err("identifier state: rest blocks".into());
        }
        Ok(())
    }
}

/// As 10 values of the identifier's state.
impl codec::Scalars for RestBlocks {
    const N: usize = 10;
    fn put(&self, out: &mut Vec<f64>) {
        out.extend_from_slice(&self.to_array());
    }
    fn take(&mut self, v: &[f64]) -> Result<(), String> {
        *self = RestBlocks::from_array(v);
        Ok(())
    }
}

// the first three slots are unused (0)
crate::state_codec! {
    Identifier, check Identifier::check_state;
    [
        _, _, _, running, k, omega_0, a, omega_target, I_m, I_w, dw_last, peak, A, b, n_grid,
        result, (Identifier::last_head, Identifier::set_last_head), T, tail, m_0, t_skip,
        blocks, holding, lag, meas_prev, meas, cmd_last,
        (Identifier::last_T_sigma, Identifier::set_last_T_sigma),
        lag_late, cmd_prev, (Identifier::last_delayed, Identifier::set_last_delayed),
        I_m_late, b_late, omega_base, k_base, a_max, a_tail, omega_op_last, t_rise
    ],
    grid
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::Field;
    use crate::state_io::{StateReader, StateWriter};

    fn bytes(id: &Identifier) -> Vec<u8> {
        let mut w = StateWriter::default();
        id.put(&mut w);
        w.bytes
    }

    #[test]
    fn state_layout_is_67_values_and_the_grid() {
        let mut id = Identifier::new(&IdentifyConfig::default(), &Geometry::default(), 0.01);
        id.k = 7;
        id.result = IdentResult::Residual;
        id.last = Some(Identified {
            J_1: 3000.0,
            Z: 2.0,
            m_0: 1.0,
            T_sigma: Some(0.02),
            delayed: Some(true),
        });
        id.cmd_prev = 4.0;
        let b = bytes(&id);
        assert_eq!(b.len(), 8 + 67 * 8 + GRID * (8 + 5 * 8));
        let at = |i: usize| f64::from_le_bytes(b[8 + 8 * i..16 + 8 * i].try_into().unwrap());
        assert_eq!(
            (
                at(4),
                at(25),
                at(26),
                at(29),
                at(30),
                at(51),
                at(55),
                at(56)
            ),
            (7.0, -5.0, 3000.0, 1.0, 0.01, 0.02, 4.0, 1.0)
        );
        let mut back = Identifier::new(&IdentifyConfig::default(), &Geometry::default(), 0.01);
        back.take(&mut StateReader::new(&b)).unwrap();
        assert_eq!(bytes(&back), b);
        assert_eq!(back.last, id.last);
        // a torque lag outside its range is refused
        let mut bad = b.clone();
        bad[8 + 8 * 51..16 + 8 * 51].copy_from_slice(&0.9f64.to_le_bytes());
        let e = back.take(&mut StateReader::new(&bad)).unwrap_err();
        assert!(e.contains("T_sigma"), "{e}");
        // so is a command delay other than none, 0 or 1 sample
        let mut bad = b.clone();
        bad[8 + 8 * 56..16 + 8 * 56].copy_from_slice(&0.5f64.to_le_bytes());
        let e = back.take(&mut StateReader::new(&bad)).unwrap_err();
        assert!(e.contains("command delay"), "{e}");
    }
}
