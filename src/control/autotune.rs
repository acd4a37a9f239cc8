//! Auto-tuning procedure (design §7.2): two identification experiments driven by the operator
//! inputs `autotune` (rising edge) and `bit_on_bottom`, then the two-mass model
//! `c = J_1 Omega_01^2`, `J_2 = c / Omega_02^2` for the re-tuning of design §4-5.
//!
//! The [`Autotuner`] is a state machine sampled with the controller (period `T`). It does
//! not drive anything itself: each sample it returns an [`AutotuneCommand`] telling the
//! controller which drive to apply ([`Drive`]) and, once both frequencies are identified,
//! the new design model. The controller does the bumpless switching.
//!
//! # Experiments
//! (a) `Omega_02` (state 1), bit off bottom: the controller switches to the stiff speed PI
//!     (design §9 mode 4, the top is then practically fixed: motor impedance ~1e6 N.m.s/rad
//!     against the pipe's ~300) and adds a speed step `delta_omega_a` (in the direction of
//!     rotation), ramped over a quarter of the expected period so that the higher string
//!     modes are hardly excited. The tool-side mode rings at `Omega_02`; the estimated string
//!     torque `m_hat` is fed to the adaptive AR(2) Kalman estimator (design §7.1). When it has
//!     converged, the step is ramped out over exactly one identified period (which leaves
//!     that mode unexcited), then the normal gains return bumplessly.
//! (b) `Omega_01` (state 3), bit on bottom held by static friction, rotation stopped: the
//!     drive goes to torque mode, `m_1R = m_hold + pulse`, `m_hold` the torque the drive
//!     delivered when the experiment began (the string torque, motor at rest). The pulse
//!     lasts a quarter of the expected period, its height is `J_1 delta_omega_b / tau`
//!     (a motor speed swing of about `delta_omega_b`, a string-torque swing of about
//!     `J_1 delta_omega_b Omega_01`, ~100 N.m on the default rig: far below the breakaway
//!     torque for any weight on bit the driller would call "on bottom"). With the motor free
//!     and the bit fixed the motor-side mode rings at `Omega_01`; `omega_1` is fed to the
//!     estimator. The bit is judged held when the motor speed has no mean over the
//!     estimation window (`|mean| <= max_hold_ratio * rms`): a free or slipping bit lets the
//!     impulse carry the whole string along (a mean speed `~ J_1 delta_omega_b / J_total`).
//!
//! # Operator sequence (see docs/autotune.md)
//! Rising edge of `autotune` in state 0, 4 or -1 starts; a rising edge while running cancels
//! (state 0, old tuning kept). Bit off bottom with rotation stopped and the controller's `J_1`
//! identification on: state 6 first, the identification (design §10.3) on the driller's start
//! of rotation, then (a). Bit off bottom otherwise: (a) at once; bit on bottom with rotation
//! stopped (`|omega_R_op|`, `|omega_1| < omega_stop`): (b) at once; otherwise the state tells
//! the driller what to do: 2 = put the bit on bottom with rotation stopped (or lift it off if
//! (a) is still to do), 5 = lift the bit off bottom. A waiting condition must hold for
//! `settle_periods` expected periods (debounce, lets the transient of lifting/landing pass)
//! before the experiment starts.
//!
//! # Failures (state -1, old tuning kept, reason in [`AutotuneFailure`])
//! No oscillation / no convergence within `timeout_periods`; identified frequency outside
//! the estimator's range or too strongly damped; `Omega_01 >= Omega_02` (inconsistent:
//! `J_2 >= J_1`); bit not held in (b); the driller changed the bit position or the speed
//! reference during an experiment; waiting longer than `wait_timeout`; re-tuning refused.

use super::design::TwoMass;
use super::freq_estimator::{FreqEstimator, FreqEstimatorConfig};
use crate::codec::{self, Field};
use crate::state_io::{StateReader, StateWriter};
use std::f64::consts::PI;

/// Configuration of the procedure (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AutotuneConfig {
    /// Speed step of experiment (a) (rad/s). Default 0.5.
    pub delta_omega_a: f64,
    /// Motor speed swing the torque pulse of experiment (b) aims at (rad/s). Default 0.1.
    pub delta_omega_b: f64,
    /// `|omega_R_op|` and `|omega_1|` below this count as "rotation stopped" (rad/s).
    /// Default 0.05.
    pub omega_stop: f64,
    /// Periods of the identified mode the estimator must have seen. Default 3.
    pub min_periods: f64,
    /// Experiment timeout in expected periods. Default 30 (10 periods at 3x the period).
    pub timeout_periods: f64,
    /// A waiting condition must hold this many expected periods. Default 0.5.
    pub settle_periods: f64,
    /// Longest wait for the driller in states 2 and 5 (s). Default 900.
    pub wait_timeout: f64,
    /// Accepted ratio between identified and expected frequency (either way). Default 3.5.
    pub freq_range: f64,
    /// Largest accepted damping ratio of an identified mode. Default 0.2.
    pub max_zeta: f64,
    /// Held-bit test of (b): `|mean omega_1| <= max_hold_ratio * rms(omega_1 - mean)`.
    /// Default 0.5.
    pub max_hold_ratio: f64,
    /// Motor speed beyond which (b) is aborted as "bit not held", in units of
    /// `delta_omega_b`. Default 10.
    pub abort_speed_factor: f64,
}

impl AutotuneConfig {
    /// The defaults documented on the fields: the `Default` and the start values of the
    /// controller FMU's `autotune_*` parameters.
    pub const DEFAULT: AutotuneConfig = AutotuneConfig {
        delta_omega_a: 0.5,
        delta_omega_b: 0.1,
        omega_stop: 0.05,
        min_periods: 3.0,
        timeout_periods: 30.0,
        settle_periods: 0.5,
        wait_timeout: 900.0,
        freq_range: 3.5,
        max_zeta: 0.2,
        max_hold_ratio: 0.5,
        abort_speed_factor: 10.0,
    };
}

impl Default for AutotuneConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl AutotuneConfig {
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("delta_omega_a", self.delta_omega_a),
            ("delta_omega_b", self.delta_omega_b),
            ("omega_stop", self.omega_stop),
            ("min_periods", self.min_periods),
            ("timeout_periods", self.timeout_periods),
            ("wait_timeout", self.wait_timeout),
            ("max_zeta", self.max_zeta),
            ("max_hold_ratio", self.max_hold_ratio),
            ("abort_speed_factor", self.abort_speed_factor),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("autotune: {name} = {v} must be finite and > 0"));
            }
        }
        if !(self.settle_periods.is_finite() && self.settle_periods >= 0.0) {
            return Err("autotune: settle_periods must be finite and >= 0".into());
        }
        if !(self.freq_range.is_finite() && self.freq_range > 1.0) {
            return Err("autotune: freq_range must be > 1".into());
        }
        Ok(())
    }
}

crate::int_enum! {
    /// `autotune_state` (design §7.2).
    pub enum AutotuneState: i32 {
        Idle = 0,
        IdentifyingOmega02 = 1,
        WaitingBitOnBottom = 2,
        IdentifyingOmega01 = 3,
        Done = 4,
        WaitingBitOffBottom = 5,
        /// the J_1 identification (design §10.3) as the procedure's first step: bit off
        /// bottom, rotation stopped, waiting for the driller's start of rotation
        IdentifyingJ1 = 6,
        Failed = -1,
    }
}

crate::int_enum! {
    /// Why auto-tuning failed (state -1); the old tuning is kept.
    pub enum AutotuneFailure: u8 {
        /// (a): no oscillation of the string torque found within the timeout
        NoOscillationOmega02 = 1,
        /// (b): no oscillation of the motor speed found within the timeout
        NoOscillationOmega01 = 2,
        /// (a): an oscillation, but the estimate did not converge within the timeout
        NotConvergedOmega02 = 3,
        /// (b): an oscillation, but the estimate did not converge within the timeout
        NotConvergedOmega01 = 4,
        /// an identified frequency is outside the range the estimator was set up for, or the
        /// mode is too strongly damped to be the string's free mode
        ImplausibleFrequency = 5,
        /// `Omega_01 >= Omega_02` would mean `J_2 >= J_1`
        Inconsistent = 6,
        /// (b): the motor speed drifted (bit slipping or free)
        BitNotHeld = 7,
        /// the bit was put on bottom during (a)
        BitLandedDuringOmega02 = 8,
        /// the bit was lifted or rotation commanded during (b)
        InterruptedOmega01 = 9,
        /// the driller did not establish the next experiment's condition in time
        WaitTimeout = 10,
        /// the identified model was refused by the tuning (design §4-5)
        RetuneRefused = 11,
    }
}

impl AutotuneFailure {
    /// One-line reason for the log.
    pub fn reason(self) -> &'static str {
        use AutotuneFailure::*;
        match self {
            NoOscillationOmega02 => {
                "experiment (a): no tool-side oscillation found in the string torque"
            }
            NoOscillationOmega01 => {
                "experiment (b): no motor-side oscillation found in the motor speed"
            }
            NotConvergedOmega02 => "experiment (a): Omega_02 estimate did not converge in time",
            NotConvergedOmega01 => "experiment (b): Omega_01 estimate did not converge in time",
            ImplausibleFrequency => {
                "identified frequency outside the expected range or too strongly damped"
            }
            Inconsistent => "estimates inconsistent: Omega_01 >= Omega_02 (J_2 >= J_1)",
            BitNotHeld => {
                "experiment (b): bit not held by static friction (motor drifted, or its \
                 oscillation was friction-damped: the bit slipped)"
            }
            BitLandedDuringOmega02 => "experiment (a) interrupted: bit put on bottom",
            InterruptedOmega01 => {
                "experiment (b) interrupted: bit lifted off bottom or rotation commanded"
            }
            WaitTimeout => "timeout waiting for the driller to move the bit",
            RetuneRefused => "re-tuning refused the identified model",
        }
    }
}

/// What the controller applies in this sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drive {
    /// normal operation: the mode's gains, the supervisor's speed reference
    Normal,
    /// experiment (a): stiff speed PI (mode 4 gains) with this speed reference
    StiffSpeed { omega_R: f64 },
    /// experiment (b): this torque command, speed loop open
    Torque { m_1R: f64 },
}

/// The auto-tuner's request for one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AutotuneCommand {
    pub drive: Drive,
    /// both frequencies identified and consistent: re-tune to this model now
    pub identified: Option<TwoMass>,
}

/// Measurements and operator inputs of one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AutotuneInputs {
    pub autotune: bool,
    pub bit_on_bottom: bool,
    pub omega_R_op: f64,
    pub omega_1: f64,
    /// estimated string torque of this sample
    pub m_hat: f64,
    /// torque command of the previous sample
    pub m_1R_last: f64,
    /// the controller identifies `J_1` at a start from rest (`identify_J_1`): the
    /// procedure begins with that step when started off bottom at rest
    pub identify_J_1: bool,
    /// the `J_1` identification is running
    pub J_1_running: bool,
}

crate::int_enum! {
    /// Sub-phases of an experiment.
    enum Phase: u8 {
        Excite = 0,
        Estimate = 1,
        RampOut = 2,
    }
}

const STATE_TAG: u64 = 0x4154_554e_4500_0001; // "ATUNE" v1

/// The auto-tuning state machine (design §7.2). See the module documentation.
#[derive(Clone, Debug)]
pub struct Autotuner {
    cfg: AutotuneConfig,
    T: f64,
    state: AutotuneState,
    failure: Option<AutotuneFailure>,
    last_autotune: bool,
    /// samples in the current state / sub-phase
    n: u64,
    phase: Phase,
    n_phase: u64,
    /// samples the waiting condition has held; samples waited
    n_cond: u64,
    n_wait: u64,
    /// identified natural frequencies of this run (rad/s)
    Omega_01_id: Option<f64>,
    Omega_02_id: Option<f64>,
    /// expected frequency of the running experiment (from the design model at its start)
    Omega_exp: f64,
    est: Option<FreqEstimator>,
    /// (a): step direction and speed offset reached when the ramp-out began
    dir: f64,
    offset_0: f64,
    /// (b): held torque and pulse height
    m_hold: f64,
    pulse: f64,
    /// (b): sums of omega_1 over the estimation window (held-bit test)
    s_n: u64,
    s_1: f64,
    s_2: f64,
    /// (b): motor angle since the start of the experiment (rad)
    theta_1: f64,
    /// durations of the last completed experiments (a), (b) (s); 0 = not run
    durations: [f64; 2],
}

impl Autotuner {
    pub fn new(cfg: &AutotuneConfig, T: f64) -> Result<Self, String> {
        cfg.validate()?;
        if !(T.is_finite() && T > 0.0) {
            return Err(format!("autotune: sample time T = {T} must be > 0"));
        }
        Ok(Autotuner {
            cfg: *cfg,
            T,
            state: AutotuneState::Idle,
            failure: None,
            last_autotune: false,
            n: 0,
            phase: Phase::Excite,
            n_phase: 0,
            n_cond: 0,
            n_wait: 0,
            Omega_01_id: None,
            Omega_02_id: None,
            Omega_exp: 0.0,
            est: None,
            dir: 1.0,
            offset_0: 0.0,
            m_hold: 0.0,
            pulse: 0.0,
            s_n: 0,
            s_1: 0.0,
            s_2: 0.0,
            theta_1: 0.0,
            durations: [0.0; 2],
        })
    }

    pub fn config(&self) -> &AutotuneConfig {
        &self.cfg
    }
    pub fn state(&self) -> AutotuneState {
        self.state
    }
    /// The reason of the last failure while in state -1.
    pub fn failure(&self) -> Option<AutotuneFailure> {
        self.failure
    }
    /// Frequencies identified in the current/last run: `(Omega_01, Omega_02)` (rad/s).
    pub fn identified(&self) -> (Option<f64>, Option<f64>) {
        (self.Omega_01_id, self.Omega_02_id)
    }
    /// Durations of the last experiments (a) and (b) (s), from entering state 1 (3) to
    /// leaving it; 0 when not run.
    pub fn durations(&self) -> [f64; 2] {
        self.durations
    }
    /// The running frequency estimator (during an experiment).
    pub fn frequency_estimator(&self) -> Option<&FreqEstimator> {
        self.est.as_ref()
    }

    /// Ends the run as failed (used by the controller when re-tuning is refused).
    pub fn fail(&mut self, f: AutotuneFailure) {
        self.state = AutotuneState::Failed;
        self.failure = Some(f);
        self.est = None;
        self.Omega_01_id = None;
        self.Omega_02_id = None;
    }

    fn t(&self, n: u64) -> f64 {
        n as f64 * self.T
    }

    fn enter(&mut self, s: AutotuneState) {
        self.state = s;
        self.n = 0;
        self.phase = Phase::Excite;
        self.n_phase = 0;
        self.n_cond = 0;
        self.est = None;
    }

    fn period(Omega: f64) -> f64 {
        2.0 * PI / Omega
    }

    fn stopped(&self, u: &AutotuneInputs) -> bool {
        u.omega_R_op.abs() < self.cfg.omega_stop && u.omega_1.abs() < self.cfg.omega_stop
    }

    /// Starts experiment (a) with the expected `Omega_02` of `model`.
    fn start_a(&mut self, u: &AutotuneInputs, model: &TwoMass) -> Result<(), AutotuneFailure> {
        self.enter(AutotuneState::IdentifyingOmega02);
        self.Omega_exp = model.Omega_02();
        self.dir = if u.omega_R_op < 0.0 { -1.0 } else { 1.0 };
        self.offset_0 = 0.0;
        self.est = Some(self.new_estimator()?);
        Ok(())
    }

    /// Starts experiment (b) with the expected `Omega_01` of `model`.
    fn start_b(&mut self, u: &AutotuneInputs, model: &TwoMass) -> Result<(), AutotuneFailure> {
        self.enter(AutotuneState::IdentifyingOmega01);
        self.Omega_exp = model.Omega_01();
        self.m_hold = u.m_1R_last;
        let tau = 0.25 * Self::period(self.Omega_exp);
        self.pulse = model.J_1 * self.cfg.delta_omega_b / tau;
        self.s_n = 0;
        self.s_1 = 0.0;
        self.s_2 = 0.0;
        self.theta_1 = 0.0;
        self.est = Some(self.new_estimator()?);
        Ok(())
    }

    /// The controller runs at another sample time; only while no experiment runs.
    pub fn set_sample_time(&mut self, T: f64) -> Result<(), String> {
        if self.running() {
            return Err("autotune: sample time cannot change during an experiment".into());
        }
        self.T = T;
        Ok(())
    }

    /// An experiment or a wait for the driller is in progress.
    pub fn running(&self) -> bool {
        !matches!(
            self.state,
            AutotuneState::Idle | AutotuneState::Done | AutotuneState::Failed
        )
    }

    fn new_estimator(&self) -> Result<FreqEstimator, AutotuneFailure> {
        let cfg = FreqEstimatorConfig::new(self.T, self.Omega_exp);
        FreqEstimator::new(&cfg).map_err(|_| AutotuneFailure::ImplausibleFrequency)
    }

    /// One sample (design §7.2). `model` is the design model in use (expected frequencies).
    pub fn step(&mut self, u: &AutotuneInputs, model: &TwoMass) -> AutotuneCommand {
        use AutotuneState::*;
        let edge = u.autotune && !self.last_autotune;
        self.last_autotune = u.autotune;
        let mut cmd = AutotuneCommand {
            drive: Drive::Normal,
            identified: None,
        };
        if edge {
            match self.state {
                Idle | Done | Failed => {
                    self.failure = None;
                    self.Omega_01_id = None;
                    self.Omega_02_id = None;
                    self.durations = [0.0; 2];
                    self.n_wait = 0;
                    if u.identify_J_1 && !u.bit_on_bottom && self.stopped(u) {
                        // design §7.2: J_1 first, at the driller's start of rotation
                        self.enter(IdentifyingJ1);
                    } else {
                        self.enter(WaitingBitOffBottom);
                        // no debounce for the start: the driller has just said where the
                        // bit is
                        if let Err(f) = self.try_start(u, model, true) {
                            self.fail(f);
                        }
                    }
                }
                _ => {
                    // a second press cancels; the old tuning stays
                    self.enter(Idle);
                    return cmd;
                }
            }
        }
        let r = match self.state {
            Idle | Done | Failed => Ok(()),
            WaitingBitOnBottom | WaitingBitOffBottom => self.wait(u, model),
            IdentifyingJ1 => self.run_j(u, model),
            IdentifyingOmega02 => self.run_a(u, model, &mut cmd),
            IdentifyingOmega01 => self.run_b(u, model, &mut cmd),
        };
        if let Err(f) = r {
            self.fail(f);
            cmd.drive = Drive::Normal;
            cmd.identified = None;
        }
        cmd
    }

    /// From a waiting state: start the pending experiment whose condition holds (after the
    /// debounce unless `now`), else show what the driller has to do.
    fn try_start(
        &mut self,
        u: &AutotuneInputs,
        model: &TwoMass,
        now: bool,
    ) -> Result<(), AutotuneFailure> {
        let need_a = self.Omega_02_id.is_none();
        let need_b = self.Omega_01_id.is_none();
        let cond_a = need_a && !u.bit_on_bottom;
        let cond_b = need_b && u.bit_on_bottom && self.stopped(u);
        let Omega_next = if need_a && !u.bit_on_bottom {
            model.Omega_02()
        } else {
            model.Omega_01()
        };
        let settle = self.cfg.settle_periods * Self::period(Omega_next);
        if cond_a || cond_b {
            self.n_cond += 1;
        } else {
            self.n_cond = 0;
        }
        if (cond_a || cond_b) && (now || self.t(self.n_cond) >= settle) {
            self.n_wait = 0;
            return if cond_a {
                self.start_a(u, model)
            } else {
                self.start_b(u, model)
            };
        }
        // what the driller has to do next: on bottom (rotating) -> stop rotation; the only
        // pending experiment decides otherwise
        self.state = if need_b && (u.bit_on_bottom || !need_a) {
            AutotuneState::WaitingBitOnBottom
        } else {
            AutotuneState::WaitingBitOffBottom
        };
        Ok(())
    }

    fn wait(&mut self, u: &AutotuneInputs, model: &TwoMass) -> Result<(), AutotuneFailure> {
        self.count_wait()?;
        self.try_start(u, model, false)
    }

    /// One more sample of waiting for the driller; fails after `wait_timeout`.
    fn count_wait(&mut self) -> Result<(), AutotuneFailure> {
        self.n_wait += 1;
        if self.t(self.n_wait) > self.cfg.wait_timeout {
            return Err(AutotuneFailure::WaitTimeout);
        }
        Ok(())
    }

    /// The J_1 step (design §7.2): the controller's identification runs on the driller's
    /// start of rotation from rest; once the motor turns and the identification no longer
    /// runs (accepted, or refused: a refused one changes nothing), the frequency experiments
    /// follow with the inertia then in use. A bit put on bottom skips the step.
    fn run_j(&mut self, u: &AutotuneInputs, model: &TwoMass) -> Result<(), AutotuneFailure> {
        self.count_wait()?;
        let turning = u.omega_1.abs() >= self.cfg.omega_stop;
        if u.bit_on_bottom || (turning && !u.J_1_running) {
            self.enter(AutotuneState::WaitingBitOffBottom);
            self.n_wait = 0;
            return self.try_start(u, model, false);
        }
        Ok(())
    }

    /// Checks an estimate at the end of an experiment (design §7.2 plausibility).
    fn accept(&self, Omega_n: f64, zeta: f64) -> Result<f64, AutotuneFailure> {
        let r = self.cfg.freq_range;
        if !(Omega_n.is_finite()
            && Omega_n >= self.Omega_exp / r
            && Omega_n <= self.Omega_exp * r
            && zeta < self.cfg.max_zeta)
        {
            return Err(AutotuneFailure::ImplausibleFrequency);
        }
        Ok(Omega_n)
    }

    /// Feeds the estimator; `Some((Omega_n, zeta))` once converged over `min_periods`,
    /// `Err` at the timeout.
    fn estimate(
        &mut self,
        y: f64,
        no_osc: AutotuneFailure,
        not_conv: AutotuneFailure,
    ) -> Result<Option<(f64, f64)>, AutotuneFailure> {
        let est = self
            .est
            .as_mut()
            .expect("estimator exists during an experiment");
        est.update(y);
        if let Some(e) = est.estimate() {
            if e.converged && e.periods_seen >= self.cfg.min_periods {
                return Ok(Some((e.Omega_n, e.zeta)));
            }
        }
        if self.n as f64 * self.T > self.cfg.timeout_periods * Self::period(self.Omega_exp) {
            return Err(if est.oscillation_present() {
                not_conv
            } else {
                no_osc
            });
        }
        Ok(None)
    }

    /// After an experiment: next experiment, or the identified model.
    fn finish_experiment(
        &mut self,
        u: &AutotuneInputs,
        model: &TwoMass,
        cmd: &mut AutotuneCommand,
    ) -> Result<(), AutotuneFailure> {
        let k = usize::from(self.state == AutotuneState::IdentifyingOmega01);
        self.durations[k] = self.t(self.n);
        self.est = None;
        match (self.Omega_01_id, self.Omega_02_id) {
            (Some(w01), Some(w02)) => {
                if w01 >= w02 {
                    return Err(AutotuneFailure::Inconsistent);
                }
                // design §7.2: c = J_1 Omega_01^2, J_2 = c / Omega_02^2
                let m = TwoMass::from_frequencies(model.J_1, w01, w02);
                if m.validate().is_err() {
                    return Err(AutotuneFailure::Inconsistent);
                }
                cmd.identified = Some(m);
                self.enter(AutotuneState::Done);
                Ok(())
            }
            _ => {
                self.enter(AutotuneState::WaitingBitOffBottom);
                self.n_wait = 0;
                self.try_start(u, model, false)
            }
        }
    }

    /// Experiment (a), see the module documentation.
    fn run_a(
        &mut self,
        u: &AutotuneInputs,
        model: &TwoMass,
        cmd: &mut AutotuneCommand,
    ) -> Result<(), AutotuneFailure> {
        if u.bit_on_bottom {
            return Err(AutotuneFailure::BitLandedDuringOmega02);
        }
        self.n += 1;
        self.n_phase += 1;
        let T_exp = Self::period(self.Omega_exp);
        let tau_up = 0.25 * T_exp;
        let d = self.cfg.delta_omega_a;
        let offset = match self.phase {
            Phase::Excite => {
                let off = d * (self.t(self.n_phase) / tau_up).min(1.0);
                // estimation starts a quarter period after the ramp (higher modes decay)
                if self.t(self.n_phase) >= 2.0 * tau_up {
                    self.phase = Phase::Estimate;
                    self.n_phase = 0;
                }
                off
            }
            Phase::Estimate => {
                let r = self.estimate(
                    u.m_hat,
                    AutotuneFailure::NoOscillationOmega02,
                    AutotuneFailure::NotConvergedOmega02,
                )?;
                if let Some((w, zeta)) = r {
                    self.Omega_02_id = Some(self.accept(w, zeta)?);
                    self.phase = Phase::RampOut;
                    self.n_phase = 0;
                    self.offset_0 = d;
                    self.est = None;
                }
                d
            }
            Phase::RampOut => {
                // ramp out over one identified period: no net excitation of that mode
                let T_id = Self::period(self.Omega_02_id.unwrap_or(self.Omega_exp));
                let x = self.t(self.n_phase) / T_id;
                if x >= 1.0 {
                    return self.finish_experiment(u, model, cmd);
                }
                self.offset_0 * (1.0 - x)
            }
        };
        cmd.drive = Drive::StiffSpeed {
            omega_R: u.omega_R_op + self.dir * offset,
        };
        Ok(())
    }

    /// Experiment (b), see the module documentation.
    fn run_b(
        &mut self,
        u: &AutotuneInputs,
        model: &TwoMass,
        cmd: &mut AutotuneCommand,
    ) -> Result<(), AutotuneFailure> {
        if !u.bit_on_bottom || u.omega_R_op.abs() >= self.cfg.omega_stop {
            return Err(AutotuneFailure::InterruptedOmega01);
        }
        if u.omega_1.abs() > self.cfg.abort_speed_factor * self.cfg.delta_omega_b {
            return Err(AutotuneFailure::BitNotHeld);
        }
        self.n += 1;
        self.n_phase += 1;
        // held bit: the motor swings about its rest angle by ~delta_omega_b / Omega_01; a free
        // or slipping bit lets the string turn on
        self.theta_1 += u.omega_1 * self.T;
        let theta_max = 4.0 * self.cfg.freq_range * self.cfg.delta_omega_b / self.Omega_exp;
        if self.theta_1.abs() > theta_max {
            return Err(AutotuneFailure::BitNotHeld);
        }
        let tau = 0.25 * Self::period(self.Omega_exp);
        let mut m_1R = self.m_hold;
        if self.phase == Phase::Excite {
            if self.t(self.n_phase) <= tau {
                m_1R += self.pulse;
            } else if self.t(self.n_phase) >= 1.5 * tau {
                self.phase = Phase::Estimate;
                self.n_phase = 0;
            }
        } else {
            let w = u.omega_1;
            self.s_n += 1;
            self.s_1 += w;
            self.s_2 += w * w;
            let r = self.estimate(
                w,
                AutotuneFailure::NoOscillationOmega01,
                AutotuneFailure::NotConvergedOmega01,
            );
            // held-bit test: no mean motor speed over the window (at the end, and as the
            // reason of a timeout)
            let n = self.s_n as f64;
            let mean = self.s_1 / n;
            let rms = (self.s_2 / n - mean * mean).max(0.0).sqrt();
            // a motor-side mode damped far beyond the string's structural damping means
            // energy lost at the bit: it slips (a held bit leaves only ~zeta_s Omega_01/Omega_02)
            let slipping = self
                .est
                .as_ref()
                .and_then(|e| e.estimate())
                .is_some_and(|e| {
                    e.oscillating
                        && e.periods_seen >= self.cfg.min_periods
                        && e.zeta > self.cfg.max_zeta
                });
            let drifted = slipping || mean.abs() > self.cfg.max_hold_ratio * rms;
            let r = r.map_err(|e| {
                if drifted {
                    AutotuneFailure::BitNotHeld
                } else {
                    e
                }
            })?;
            if let Some((w01, zeta)) = r {
                if drifted {
                    return Err(AutotuneFailure::BitNotHeld);
                }
                self.Omega_01_id = Some(self.accept(w01, zeta)?);
                // back to the speed loop (the controller re-initializes it bumplessly)
                return self.finish_experiment(u, model, cmd);
            }
        }
        cmd.drive = Drive::Torque { m_1R };
        Ok(())
    }

    /// The drive the current state asks for without advancing it (for state restore).
    pub fn is_stiff(&self) -> bool {
        self.state == AutotuneState::IdentifyingOmega02
    }

    /// Serializes the dynamic state (configuration and `T` are parameters).
    pub fn write_state(&self, w: &mut StateWriter) {
        self.put(w);
    }

    /// Restores a state written by [`write_state`](Self::write_state); on error `self` is
    /// unchanged.
    pub fn read_state(&mut self, r: &mut StateReader) -> Result<(), String> {
        codec::restore(self, r)
    }

    /// The running experiment's frequency estimator: a flag, then its state.
    fn put_estimator(&self, w: &mut StateWriter) {
        w.bool(self.est.is_some());
        if let Some(e) = &self.est {
            e.put(w);
        }
    }

    /// Reads the estimator into one set up for the expected frequency read before it.
    fn take_estimator(&mut self, r: &mut StateReader) -> Result<(), String> {
        self.est = if r.bool()? {
            if !(self.Omega_exp.is_finite() && self.Omega_exp > 0.0) {
                return Err("autotune state: bad expected frequency".into());
            }
            let mut e = FreqEstimator::new(&FreqEstimatorConfig::new(self.T, self.Omega_exp))?;
            e.take(r)?;
            Some(e)
        } else {
            None
        };
        Ok(())
    }
}

/// The failure of a failed run, 0 for none.
impl Field for Option<AutotuneFailure> {
    fn put(&self, w: &mut StateWriter) {
        w.u64(self.map_or(0, |f| f.code() as u64));
    }
    fn take(&mut self, r: &mut StateReader) -> Result<(), String> {
        *self = match r.u64()? {
            0 => None,
            v => Some(
                AutotuneFailure::from_code(v as i64).ok_or("autotune state: bad failure code")?,
            ),
        };
        Ok(())
    }
}

crate::state_codec! {
    Autotuner, tag STATE_TAG, "autotune state";
    state, failure, last_autotune, n, phase, n_phase, n_cond, n_wait, Omega_01_id, Omega_02_id,
    [Omega_exp, dir, offset_0, m_hold, pulse, s_1, s_2, theta_1],
    s_n, durations,
    {Autotuner::put_estimator, Autotuner::take_estimator}
}
