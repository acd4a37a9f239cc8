//! The composite drill-string controller (design §3-6, 8) that the FMI wrapper drives: design
//! model, tuning for the selected mode, torque estimator, supervisor hook, sampled PI_m.
//!
//! One call of [`Controller::sample`] is one controller sample at period `T` (the wrapper
//! does the timing). Order within a sample `k`:
//! 1. supervisor (design §6 hook): `omega_R`, `M_max` from the operator's values;
//! 2. `m_hat(k)` from the estimator state (data up to `k-1`);
//! 3. PI_m: `m_1R(k)` from `omega_R - omega_1(k)` and `m_hat(k)`, clipped to `+-M_max`;
//! 4. estimator advanced to `k+1` with `omega_1(k)` and the motor torque over the coming
//!    sample: the interval average of the `T_sigma` lag driven by the held, clipped
//!    `m_1R(k)` from the lag-model state (or from the measured `m_1(k)` when
//!    `use_measured_torque`). Feeding the interval average instead of the sampled torque is
//!    what keeps the `K_m ~ 20` loop stable up to `T = 20 ms` (see the estimator tests).
//!
//! Sampling is accounted for in the tuning by the sum of small time constants
//! `T_Sigma = T_sigma + T/2` (the ZOH's half-sample delay), in every mode; with
//! `command_delayed` (a Jacobi master, design §10.5) the drive gets `m_1R(k)` one sample
//! late: step 4 feeds the estimator the command of sample `k-1`, and `T_Sigma` adds `T`.

use super::autotune::{AutotuneConfig, AutotuneFailure, AutotuneInputs, Autotuner, Drive};
use super::backspin::{torque_range, Backspin, BackspinInputs};
use super::breakaway::{BreakawaySchedule, Release, MIN_HOLD_PERIODS};
use super::design::TwoMass;
use super::estimator::{tune_estimator, EstimatorGains, TorqueEstimator};
use super::identify::{IdentDrive, IdentResult, Identifier, IdentifyConfig};
use super::on_bottom::{OnBottom, OnBottomInputs};
use super::peers::{pipe_torque, tune_soft_torque, tune_stiff_published, ZTorque};
use super::pi_controller::PiController;
use super::stuck_bit::{StuckBit, StuckBitInputs, HOLD_ACCEL_FRACTION};
use super::tuning::{tune_pi_m, tune_soft_speed, tune_stiff_pi, DampingRatios, PiGains};
use super::watchdog::Watchdog;
use super::wob_feedforward::{WobFeedforward, WobInputs};
use crate::codec::Field;
use crate::geometry::{Geometry, J_1_DEFAULT, T_SIGMA_DEFAULT};
use crate::state_io::{StateReader, StateWriter};

crate::int_enum! {
    /// Control mode (design §8 parameter `mode`, §3.3).
    pub enum ControlMode: i32 {
        /// 0: the stiff speed PI as published (Aarsnes, di Meglio & Shor 2018), design §4.7
        StiffPublished = 0,
        /// 1: PI + estimator-based torque feedback, damping-optimum tuning (the paper)
        PiTorqueFeedback = 1,
        /// 2: SoftTorque as published, design §4.7
        SoftTorque = 2,
        /// 3: ZTorque as published: the stiff PI of mode 0 with the reference lowered by the
        /// band-passed pipe torque over `Z`, design §4.7
        ZTorque = 3,
        /// 4: pure PI tuned by the damping optimum as a stiff speed loop, design §4.6 (the
        /// loop the supervisors hold the string with in every mode)
        StiffPi = 4,
        /// 5: "soft speed" PI with `K_R = Z`, design §4.6 (the watchdog's last fallback)
        SoftSpeed = 5,
    }
}

impl ControlMode {
    pub fn from_i32(v: i32) -> Result<Self, String> {
        Self::from_code(v as i64).ok_or_else(|| format!("mode must be 0 to 5 (got {v})"))
    }
}

/// Controller parameters (design §8).
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerParams {
    /// sample time (s)
    pub T: f64,
    /// top-drive inertia (kg.m^2)
    pub J_1: f64,
    /// torque-loop lag (s)
    pub T_sigma: f64,
    pub geometry: Geometry,
    /// design tool-side inertia override (None = from geometry)
    pub J_2: Option<f64>,
    /// design stiffness override (None = from geometry)
    pub c: Option<f64>,
    pub D_2: f64,
    pub D_3: f64,
    pub D_4: f64,
    pub D_2o: f64,
    pub D_3o: f64,
    /// estimator-to-drive frequency ratio
    pub r_EM: f64,
    pub mode: ControlMode,
    /// safe torque reserve (N.m), design §6
    pub M_res: f64,
    /// braking power for a controlled release (W), design §6
    pub P_brake_ctrl: f64,
    pub backspin_prevention: bool,
    /// estimator uses the measured `m_1` instead of the modelled command
    pub use_measured_torque: bool,
    /// auto-tuning procedure (design §7.2)
    pub autotune: AutotuneConfig,
    /// in-place identification of `J_1` at each start from rest (design §10)
    pub identify: IdentifyConfig,
    /// loop-health watchdog with the fallback tuning (design §10)
    pub watchdog: bool,
    /// the fallback tuning assumes `fallback_ratio` times the inertia in use
    pub fallback_ratio: f64,
    /// stuck-bit hold: the stiff PI winds a stuck string at the reference (design §11)
    pub stuck_bit_hold: bool,
    /// the master passes each command to the drive one sample late (Jacobi coupling): the
    /// estimator's torque input and the tuning's `T_Sigma` contain that delay (design §10.5).
    /// The start value of what the controller assumes; an identification (design §10.3)
    /// with the drive's reported torque connected replaces it.
    pub command_delayed: bool,
    /// weight-on-bit feedforward (11.3) into PI_m's integral part (design §11.6)
    pub WoB_feedforward: bool,
    /// bit torque per weight at the start (N.m/t; 0: unknown until identified, 11.4)
    pub k_WoB: f64,
    /// breakaway schedule (11.5) after the stuck-bit hold releases, while the weight on bit
    /// is read and its bit torque `k` known (design §11.7)
    pub breakaway_schedule: bool,
}

impl ControllerParams {
    /// The default controller for the default rig of design §8: the `Default` and the start
    /// values of the controller FMU's parameters.
    pub const DEFAULT: ControllerParams = ControllerParams {
        T: 0.005,
        J_1: J_1_DEFAULT,
        T_sigma: T_SIGMA_DEFAULT,
        geometry: Geometry::DEFAULT,
        J_2: None,
        c: None,
        D_2: 0.5,
        D_3: 0.5,
        D_4: 0.5,
        D_2o: 0.5,
        D_3o: 0.5,
        r_EM: 8.0,
        mode: ControlMode::PiTorqueFeedback,
        // 10 % of the default M_max_op = 50 kN.m
        M_res: 5.0e3,
        // 80 % of the default drive's 150 kW
        P_brake_ctrl: 120.0e3,
        backspin_prevention: true,
        use_measured_torque: false,
        autotune: AutotuneConfig::DEFAULT,
        identify: IdentifyConfig::DEFAULT,
        watchdog: true,
        fallback_ratio: FALLBACK_RATIO,
        stuck_bit_hold: true,
        command_delayed: false,
        WoB_feedforward: true,
        k_WoB: 0.0,
        breakaway_schedule: true,
    };
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Default fallback inertia ratio: the fallback tuning is the full design for `0.76 J_1`,
/// stable for a drive whose `J_1 / k_T` lies between `1 / 1.3` and more than `1.3` times the
/// inertia in use (design §10).
pub const FALLBACK_RATIO: f64 = 0.76;

fn in_range(name: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), String> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(format!("{name} = {v} {unit} is out of range [{lo}, {hi}]"))
    }
}

fn open_unit(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 && v < 1.0 {
        Ok(())
    } else {
        Err(format!("{name} = {v} must be in (0, 1)"))
    }
}

impl ControllerParams {
    /// Refuses out-of-range parameters with a message naming them.
    pub fn validate(&self) -> Result<(), String> {
        in_range("T", self.T, 1e-4, 0.1, "s")?;
        if !(self.J_1.is_finite() && self.J_1 > 0.0) {
            return Err(format!("J_1 = {} kg.m2 must be > 0", self.J_1));
        }
        in_range("T_sigma", self.T_sigma, 0.0, 1.0, "s")?;
        self.geometry
            .validate()
            .map_err(|e| format!("geometry: {e}"))?;
        if let Some(v) = self.J_2 {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("J_2 = {v} kg.m2 must be > 0"));
            }
        }
        if let Some(v) = self.c {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("c = {v} N.m/rad must be > 0"));
            }
        }
        open_unit("D_2", self.D_2)?;
        open_unit("D_3", self.D_3)?;
        open_unit("D_4", self.D_4)?;
        open_unit("D_2o", self.D_2o)?;
        open_unit("D_3o", self.D_3o)?;
        in_range("r_EM", self.r_EM, 1.0, 1000.0, "")?;
        in_range("M_res", self.M_res, 0.0, 1e9, "N.m")?;
        if !(self.P_brake_ctrl.is_finite() && self.P_brake_ctrl > 0.0) {
            return Err(format!(
                "P_brake_ctrl = {} W must be > 0",
                self.P_brake_ctrl
            ));
        }
        self.autotune.validate()?;
        self.identify.validate()?;
        in_range("fallback_ratio", self.fallback_ratio, 0.3, 1.0, "")?;
        in_range("k_WoB", self.k_WoB, 0.0, 1e5, "N.m/t")?;
        Ok(())
    }

    /// The design model: geometry values (design §2) with the overrides applied.
    pub fn design_model(&self) -> TwoMass {
        let mut m = TwoMass::from_geometry(&self.geometry, self.J_1);
        if let Some(J_2) = self.J_2 {
            m.J_2 = J_2;
        }
        if let Some(c) = self.c {
            m.c = c;
        }
        m
    }

    /// Sum of small time constants used by the tuning: `T_Sigma = T_sigma + T/2`, plus `T`
    /// when the command reaches the drive a sample late.
    pub fn T_Sigma(&self) -> f64 {
        // (10.8): a command applied one sample late adds the dead time T
        let delay = if self.command_delayed { self.T } else { 0.0 };
        self.T_sigma + 0.5 * self.T + delay
    }
}

/// Controller inputs (design §8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerInputs {
    pub omega_R_op: f64,
    pub omega_1: f64,
    pub m_1: f64,
    pub M_max_op: f64,
    pub autotune: bool,
    pub bit_on_bottom: bool,
    pub WoB: f64,
    /// pipe torque at the top measured by a torque sub (N.m), for ZTorque (design §4.7);
    /// `None` or not finite: not measured, ZTorque takes (4.18)
    pub m_pipe: Option<f64>,
}

impl ControllerInputs {
    /// At rest with the operator's torque limit of the default rig: the `Default` and the
    /// start values of the controller FMU's inputs.
    pub const DEFAULT: ControllerInputs = ControllerInputs {
        omega_R_op: 0.0,
        omega_1: 0.0,
        m_1: 0.0,
        M_max_op: 50.0e3,
        autotune: false,
        bit_on_bottom: false,
        WoB: 0.0,
        m_pipe: None,
    };
}

impl Default for ControllerInputs {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Controller outputs (design §8).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControllerOutputs {
    pub m_1R: f64,
    pub m_hat: f64,
    pub omega_R: f64,
    pub M_max: f64,
    pub Omega_01_hat: f64,
    pub Omega_02_hat: f64,
    pub J_2_hat: f64,
    pub c_hat: f64,
    pub K_R: f64,
    pub T_I: f64,
    pub K_m: f64,
    pub K_1e: f64,
    pub K_2e: f64,
    pub K_3e: f64,
    pub backspin_state: i32,
    pub autotune_state: i32,
    /// inertia in use (kg.m^2)
    pub J_1_hat: f64,
    /// last accepted identification of `J_1 / k_T` (kg.m^2), 0 before the first
    pub J_1_id: f64,
    /// outcome of the last identification ([`IdentResult`])
    pub J_1_ident: i32,
    /// 0 full design, 1 fallback tuning, 2 soft-speed PI (watchdog)
    pub watchdog_state: i32,
    /// the stuck-bit hold is on (design §11)
    pub bit_stuck: bool,
    /// the breakaway schedule runs (design §11.7)
    pub breakaway: bool,
    /// the estimator and the tuning assume the drive gets each command a sample late
    /// (design §10.5)
    pub command_delayed: bool,
    /// torque-lag time constant in use (s): the parameter or the identified one
    pub T_sigma_hat: f64,
    /// bit torque per weight on bit in use by the feedforward (N.m/t, design §11.6)
    pub k_WoB_hat: f64,
    /// the bit is on bottom as the controller takes it (design §11.8): 0 off bottom, else
    /// what says so ([`OnBottomSource`](super::on_bottom::OnBottomSource): 1 `bit_on_bottom`,
    /// 2 the weight, 3 the signature)
    pub on_bottom: i32,
}

/// PI gains of `mode` for design model `model` (pure).
pub fn mode_gains(
    p: &ControllerParams,
    model: &TwoMass,
    mode: ControlMode,
) -> Result<PiGains, String> {
    match mode {
        ControlMode::StiffPi => tune_stiff_pi(model.J_1, p.T_Sigma(), p.D_2, p.D_3),
        ControlMode::PiTorqueFeedback => tune_pi_m(
            model,
            p.T_Sigma(),
            &DampingRatios {
                D_2: p.D_2,
                D_3: p.D_3,
                D_4: p.D_4,
            },
        ),
        ControlMode::SoftSpeed => tune_soft_speed(
            p.geometry.drill_pipe_impedance(),
            model.J_1,
            model.Omega_02(),
        ),
        ControlMode::StiffPublished | ControlMode::ZTorque => {
            tune_stiff_published(p.geometry.drill_pipe_impedance(), model.J_1)
        }
        ControlMode::SoftTorque => tune_soft_torque(
            p.geometry.drill_pipe_impedance(),
            model.J_1,
            model.Omega_02(),
        ),
    }
}

/// The weight-on-bit feedforward's identification (design §11.6) takes samples with the
/// motor within this fraction of the reference.
const STEADY_SPEED: f64 = 0.05;
/// After the stuck-bit hold releases, PI_m's integral bound follows `m_hat` through a lag of
/// `BOUND_LAG_PERIODS / Omega_02` (design §11.2).
const BOUND_LAG_PERIODS: f64 = 3.0;
/// Share of PI_m's answer to the string's unloading (`K_m` times the drop of `m_hat` since the
/// hold released) that the speed reference gives back at the release, fading to none over a
/// tool-side period (design §11.2).
const BREAKAWAY_SHARE: f64 = 0.3;

const STATE_TAG: u64 = 0x4453_4354_524c_000c; // "DSCTRL" v12: ZTorque's band-pass

#[derive(Clone, Debug)]
pub struct Controller {
    p: ControllerParams,
    model: TwoMass,
    pi: PiController,
    est: TorqueEstimator,
    /// `exp(-T/T_sigma)`: one-sample decay of the torque-lag model
    a_lag: f64,
    /// interval-average weight `(T_sigma/T)(1 - exp(-T/T_sigma))` of the lag's initial value
    a_avg: f64,
    /// state of the discrete `T_sigma` model driven by the clipped `m_1R`, and by the command
    /// of the sample before (design §10.5)
    m_1_model: f64,
    m_1_model_late: f64,
    /// the command of the last sample: with `command_delayed`, the one the drive gets over
    /// the coming sample
    m_1R_late: f64,
    /// the master passes the command a sample late (the parameter, or identified), and the
    /// communication steps are such that this is a delay of one sample; `p.command_delayed`
    /// (the delay model in use) is both
    master_delays: bool,
    delay_applies: bool,
    initialized: bool,
    /// PI inputs and limit of the last sample (for bumpless gain switches)
    last_e: f64,
    last_m_hat: f64,
    last_M_max: f64,
    /// back-spin prevention supervisor (design §6)
    bs: Backspin,
    /// auto-tuner (design §7.2) and the drive it asked for in the last sample
    at: Autotuner,
    drive: DriveKind,
    /// `J_1` identification and the torque over the sample that ended now (its input), with
    /// the command reaching the drive in the same sample and one sample late
    id: Identifier,
    m_1_last: f64,
    m_1_last_late: f64,
    /// the identifier holds the stiff loop at rest / commands the torque of its window
    id_stiff: bool,
    /// stuck-bit detector (design §11)
    stuck: StuckBit,
    /// slow component of m_hat, the reference of PI_m's integral bound (N.m)
    m_bound: f64,
    /// `m_hat` when the hold released (N.m)
    m_rel: f64,
    /// weight-on-bit feedforward and its identification (design §11.6)
    ff: WobFeedforward,
    /// the breakaway schedule after the hold's release (design §11.7)
    breakaway: BreakawaySchedule,
    /// the on-bottom state (design §11.8) and whether the loop turned steadily in the last
    /// sample (the WoB feedforward's condition)
    ob: OnBottom,
    steady_last: bool,
    /// ZTorque's pipe-torque band-pass (design §4.7)
    zt: ZTorque,
    id_torque: bool,
    /// loop-health watchdog; `fallback` while the fallback tuning runs, `J_1_full` the
    /// inertia of the full design then
    wd: Watchdog,
    fallback: Fallback,
    J_1_full: f64,
    /// the watchdog's level while the back-spin supervisor holds the string with the
    /// estimator at `J_1_full` (`fallback` reads `Full` then); it applies again when the
    /// supervisor hands the string back
    suspended: Fallback,
    /// the tuning the PI runs now: `p.mode`, or the stiff PI while the auto-tuner's
    /// experiment (a) or the back-spin supervisor holds the string (derived from `drive` and
    /// the supervisor state, see [`Controller::wanted_mode`])
    active: ControlMode,
    out: ControllerOutputs,
}

/// One-sample decay `exp(-T/T_sigma)` of the torque-lag model and the interval-average
/// weight `(T_sigma/T)(1 - exp(-T/T_sigma))` of its initial value.
fn lag_weights(T: f64, T_sigma: f64) -> (f64, f64) {
    if T_sigma > 0.0 {
        let a = (-T / T_sigma).exp();
        (a, T_sigma / T * (1.0 - a))
    } else {
        (0.0, 0.0)
    }
}

crate::int_enum! {
    /// Which tuning the watchdog left in place (`watchdog_state`).
    enum Fallback: i32 {
        /// the full design for the inertia in use
        Full = 0,
        /// the design for `fallback_ratio` times it
        Reduced = 1,
        /// the soft-speed PI (the reduced design chattered too)
        SoftSpeed = 2,
    }
}

crate::int_enum! {
    /// `Controller::drive`: which drive the auto-tuner asked for (design §7.2).
    enum DriveKind: u8 {
        Normal = 0,
        Stiff = 1,
        Torque = 2,
    }
}

const DRIVE_NORMAL: DriveKind = DriveKind::Normal;
const DRIVE_STIFF: DriveKind = DriveKind::Stiff;
const DRIVE_TORQUE: DriveKind = DriveKind::Torque;

impl Controller {
    pub fn new(p: &ControllerParams) -> Result<Self, String> {
        p.validate()?;
        let model = p.design_model();
        model.validate()?;
        let gains = mode_gains(p, &model, p.mode)?;
        let eg = Self::estimator_gains(p, &model)?;
        let (a_lag, a_avg) = lag_weights(p.T, p.T_sigma);
        let mut c = Controller {
            p: p.clone(),
            model,
            pi: PiController::new(gains, p.T)?,
            est: TorqueEstimator::new(p.J_1, eg, p.T)?,
            a_lag,
            a_avg,
            m_1_model: 0.0,
            m_1_model_late: 0.0,
            m_1R_late: 0.0,
            master_delays: p.command_delayed,
            delay_applies: true,
            initialized: false,
            last_e: 0.0,
            last_m_hat: 0.0,
            last_M_max: 0.0,
            bs: Backspin::new(p.T, p.J_1, p.M_res, p.P_brake_ctrl, p.backspin_prevention),
            at: Autotuner::new(&p.autotune, p.T)?,
            drive: DRIVE_NORMAL,
            id: Identifier::new(&p.identify, &p.geometry, p.T),
            m_1_last: 0.0,
            m_1_last_late: 0.0,
            id_stiff: false,
            stuck: StuckBit::default(),
            m_bound: 0.0,
            m_rel: 0.0,
            ff: WobFeedforward::new(p.k_WoB),
            breakaway: BreakawaySchedule::default(),
            ob: OnBottom::default(),
            steady_last: false,
            zt: ZTorque::default(),
            id_torque: false,
            wd: Watchdog::new(p.T),
            fallback: Fallback::Full,
            suspended: Fallback::Full,
            J_1_full: p.J_1,
            active: p.mode,
            out: ControllerOutputs::default(),
        };
        c.report_design();
        Ok(c)
    }

    fn estimator_gains(p: &ControllerParams, model: &TwoMass) -> Result<EstimatorGains, String> {
        tune_estimator(p.J_1, model.Omega_0(), p.r_EM, p.D_2o, p.D_3o, p.T)
    }

    /// Design values and gains in use -> outputs.
    fn report_design(&mut self) {
        let (m, g, e) = (self.model, *self.pi.gains(), *self.est.gains());
        let o = &mut self.out;
        o.Omega_01_hat = m.Omega_01();
        o.Omega_02_hat = m.Omega_02();
        o.J_2_hat = m.J_2;
        o.c_hat = m.c;
        o.K_R = g.K_R;
        o.T_I = g.T_I;
        o.K_m = g.K_m;
        o.K_1e = e.K_1e;
        o.K_2e = e.K_2e;
        o.K_3e = e.K_3e;
        o.J_1_hat = m.J_1;
        o.T_sigma_hat = self.p.T_sigma;
        o.command_delayed = self.p.command_delayed;
    }

    /// Bumpless start (step 6 of the brief): estimator at the measured speed, torque
    /// states at the present motor torque `m_0` (0, or the measured `m_1` when it is used),
    /// integral part at its steady-state value `(1 + K_m) m_0`, so that with
    /// `omega_R = omega_1` the first `m_1R` equals `m_0`.
    fn first_sample(&mut self, u: &ControllerInputs) {
        let m_0 = if self.p.use_measured_torque {
            u.m_1
        } else {
            0.0
        };
        self.est.reset(u.omega_1, m_0);
        self.m_1_model = m_0;
        self.m_1_model_late = m_0;
        self.m_1R_late = m_0;
        self.pi.reinit(m_0, 0.0, m_0);
        self.zt.reset(u.omega_1);
        self.initialized = true;
    }

    /// Supervisor (design §6): the speed reference and torque limit the PI works with, from
    /// the back-spin prevention logic ([`Backspin`]; with `backspin_prevention` off the
    /// operator's values pass through and `backspin_state` stays 0). When the logic restarts
    /// its reference at the measured speed, the PI integrator is re-initialized so that
    /// `m_1R` continues from its last value (bumpless).
    fn supervisor(&mut self, u: &ControllerInputs) -> (f64, f64) {
        let m_hat = self.est.m_hat();
        let bs = self.bs.step(&BackspinInputs {
            omega_R_op: u.omega_R_op,
            omega_1: u.omega_1,
            m_hat,
            mdot_hat: self.est.mdot_hat(),
            M_max_op: u.M_max_op,
            saturated: self.last_M_max > 0.0 && self.out.m_1R >= self.last_M_max,
            c: self.model.c,
            T_e: self.pi.gains().T_I,
        });
        if bs.state != super::backspin::BackspinState::Normal {
            if self.fallback != Fallback::Full {
                // the supervisor judges the string by m_hat, and it holds with the stiff loop
                // (no torque feedback): the estimator goes back to the drive's inertia
                let model = TwoMass {
                    J_1: self.J_1_full,
                    ..self.model
                };
                if self.retune(model).is_ok() {
                    self.suspended = self.fallback;
                    self.fallback = Fallback::Full;
                }
            }
        } else if self.suspended != Fallback::Full {
            // design §10.4: the string handed back, the tuning the watchdog chose applies
            // again (the switch below then starts the soft-speed PI if that was its level)
            let model = TwoMass {
                J_1: self.p.fallback_ratio * self.J_1_full,
                ..self.model
            };
            if self.retune(model).is_ok() {
                self.fallback = self.suspended;
                self.suspended = Fallback::Full;
            }
        }
        let omega_R = self.stuck_bit_reference(u, &bs, m_hat);
        let e = omega_R - u.omega_1;
        let want = self.wanted_mode();
        if want != self.active {
            // design §6: the string is held by the stiff speed loop (bumpless gain switch)
            self.switch_mode(want, self.out.m_1R, e, m_hat);
        } else if bs.reinit {
            self.pi.reinit(self.out.m_1R, e, m_hat);
        }
        self.out.backspin_state = bs.state as i32;
        (omega_R, bs.M_max)
    }

    /// Stuck-bit hold (design §11.2): the reference of the stiff PI while the hold is on,
    /// the supervisor's otherwise, less the breakaway share (11.2) after a release.
    fn stuck_bit_reference(
        &mut self,
        u: &ControllerInputs,
        bs: &super::backspin::BackspinOutput,
        m_hat: f64,
    ) -> f64 {
        // the hold's wait after a release, and the fade of the breakaway share: one
        // tool-side period
        let dwell = 2.0 * std::f64::consts::PI / self.model.Omega_02();
        // design §11: the stiff PI winds a stuck string (PI_m's tuning only)
        let hold = self.p.stuck_bit_hold
            && self.p.mode == ControlMode::PiTorqueFeedback
            && bs.state == super::backspin::BackspinState::Normal;
        // design §11.7: the breakaway schedule needs the sliding bit's torque at the present
        // weight, and runs on the full design only
        let armed = hold
            && self.p.breakaway_schedule
            && u.bit_on_bottom
            && u.WoB.is_finite()
            && self.ff.k() > 0.0
            && bs.omega_R != 0.0
            && self.fallback == Fallback::Full
            && self.suspended == Fallback::Full;
        let mut omega_R = self
            .stuck
            .step(&StuckBitInputs {
                omega_R: if hold { bs.omega_R } else { 0.0 },
                omega_1: u.omega_1,
                m_hat,
                mdot_hat: self.est.mdot_hat(),
                c: self.model.c,
                bit_on_bottom: u.bit_on_bottom,
                d_omega: HOLD_ACCEL_FRACTION * bs.M_max / self.J_1_full * self.p.T,
                tau_end: 1.0 / self.model.Omega_02(),
                M_max: bs.M_max,
                T: self.p.T,
                dwell,
                T_eo: self.est.gains().T_eo,
                min_hold: if armed { MIN_HOLD_PERIODS * dwell } else { 0.0 },
            })
            .unwrap_or(bs.omega_R);
        let s = bs.omega_R.signum();
        if self.out.bit_stuck && !self.stuck.stuck() {
            self.m_rel = m_hat;
            if armed {
                self.breakaway.release(&Release {
                    m_rel: s * m_hat,
                    M_C: s * self.ff.m_off() + self.ff.k() * self.ff.W_fed(),
                    c: self.model.c,
                    omega_R: bs.omega_R.abs(),
                    period: dwell,
                    J_1: self.J_1_full,
                    M_max: bs.M_max,
                });
            }
        }
        self.out.bit_stuck = self.stuck.stuck();
        if !armed || self.stuck.stuck() {
            self.breakaway.cancel();
        }
        // design §11.7: brake, plateau, then PI_m (the stiff PI runs the schedule)
        let scheduled = self.breakaway.step(self.p.T, dwell, bs.omega_R);
        self.out.breakaway = self.breakaway.active();
        if let Some(w) = scheduled {
            return w;
        }
        // design §11.2: after the breakaway the speed reference gives back a share of PI_m's
        // answer to the string's unloading, fading over the tool-side period of the wait
        // (never through zero: a stop or a reversal ends it; a non-zero reference has the sign
        // `s` of the supervisor's)
        if self.stuck.wait() > 0.0 && self.active == ControlMode::PiTorqueFeedback && omega_R != 0.0
        {
            let share = BREAKAWAY_SHARE * self.stuck.wait() / dwell;
            let PiGains { K_R, K_m, .. } = *self.pi.gains();
            let unloaded = (s * (self.m_rel - m_hat)).max(0.0);
            omega_R = s * (s * omega_R - share * K_m * unloaded / K_R).max(0.0);
        }
        omega_R
    }

    /// ZTorque (design §4.7): the pipe torque of the sample that ended now, measured or from
    /// the top's momentum balance (4.18), through the band-pass (4.19), lowers the stiff
    /// PI's reference by its ratio to `Z` (4.20) while mode 3's tuning runs (a supervisor
    /// holding the string runs its own loop). The band-pass runs in every mode.
    fn z_torque_reference(&mut self, u: &ControllerInputs, omega_R: f64) -> f64 {
        let m_p = match u.m_pipe.filter(|m| m.is_finite()) {
            Some(m) => m,
            None => {
                let w_last = self.zt.omega_1_last();
                pipe_torque(self.m_1_avg(), self.model.J_1, u.omega_1, w_last, self.p.T)
            }
        };
        let m_f = self.zt.step(m_p, u.omega_1, self.p.T);
        if self.active == ControlMode::ZTorque {
            omega_R - m_f / self.p.geometry.drill_pipe_impedance()
        } else {
            omega_R
        }
    }

    /// One controller sample at period `T`. Allocation-free. Non-finite speed/torque
    /// inputs hold the previous outputs and leave the state untouched.
    pub fn sample(&mut self, u: &ControllerInputs) -> &ControllerOutputs {
        if !(u.omega_R_op.is_finite()
            && u.omega_1.is_finite()
            && (!self.p.use_measured_torque || u.m_1.is_finite()))
        {
            return &self.out;
        }
        if !self.initialized {
            self.first_sample(u);
        }
        // design §11.8: the on-bottom state every function below takes as `bit_on_bottom`
        let on_bottom = self.ob.step(&OnBottomInputs {
            bit_on_bottom: u.bit_on_bottom,
            W: u.WoB,
            m_hat: self.est.m_hat(),
            omega_R: u.omega_R_op,
            steady: self.steady_last,
            M_max: u.M_max_op,
            T: self.p.T,
            period: 2.0 * std::f64::consts::PI / self.model.Omega_01(),
        });
        self.out.on_bottom = if on_bottom {
            self.ob.source() as i32
        } else {
            0
        };
        let u = &ControllerInputs {
            bit_on_bottom: on_bottom,
            ..*u
        };
        let (omega_R, M_max) = self.supervisor(u);
        // m_hat(k): estimate of the string torque now (design §5)
        let m_hat = self.est.m_hat();
        // design §7.2: during its experiments the auto-tuner overrides the drive
        let (omega_R, m_1R_torque_mode) = self.autotune_drive(u, omega_R, m_hat);
        let (omega_R, m_1R_identify) = self.identify(u, omega_R, m_hat, M_max);
        let omega_R = self.z_torque_reference(u, omega_R);
        // design §3: m_1R = K_R (1 + 1/(T_I s)) (omega_R - omega_1) - K_m m_hat, clipped
        let e = omega_R - u.omega_1;
        // design §6: with back-spin prevention the braking side is limited to P_brake_ctrl
        let (lo, hi) = if self.p.backspin_prevention {
            torque_range(M_max, self.p.P_brake_ctrl, u.omega_1)
        } else {
            (-M_max, M_max)
        };
        let overridden = m_1R_torque_mode.or(m_1R_identify);
        // design §11.6: the bit torque a change of the weight brings (11.3), fed into PI_m's
        // integral part at once; identified (11.4) while the loop turns steadily
        let omega_2_hat = StuckBit::omega_2_hat(u.omega_1, self.est.mdot_hat(), self.model.c);
        let steady = omega_R != 0.0
            && (u.omega_1 - omega_R).abs() <= STEADY_SPEED * omega_R.abs()
            && omega_2_hat * omega_R.signum() >= 0.5 * omega_R.abs()
            && self.out.backspin_state == 0
            && !self.stuck.stuck()
            && self.stuck.wait() == 0.0
            && !self.at.running()
            && self.drive == DRIVE_NORMAL
            && !self.id_stiff
            && overridden.is_none();
        self.steady_last = steady;
        let dM = self.ff.step(&WobInputs {
            W: u.WoB,
            bit_on_bottom: u.bit_on_bottom,
            m_hat,
            steady,
            T: self.p.T,
            period: 2.0 * std::f64::consts::PI / self.model.Omega_01(),
        });
        if self.p.WoB_feedforward && self.active == ControlMode::PiTorqueFeedback {
            let K_m = self.pi.gains().K_m;
            self.pi.set_x_I(self.pi.x_I() + (1.0 + K_m) * dM);
        }
        let m_1R = match overridden {
            Some(m) => m.max(lo).min(hi),
            None => {
                // design §3.2, §11.2: the integral bound follows m_hat, except after a
                // breakaway (the hold's release), when it follows it slowly
                let a = if self.stuck.wait() > 0.0 {
                    (-self.p.T * self.model.Omega_02() / BOUND_LAG_PERIODS).exp()
                } else {
                    0.0
                };
                self.m_bound = a * self.m_bound + (1.0 - a) * m_hat;
                self.pi
                    .step_bounded(e, m_hat, lo, hi, M_max.max(u.M_max_op), self.m_bound)
            }
        };
        // torque over [kT, (k+1)T): T_sigma lag from its present value towards the command
        // the drive gets over it, m_1R or, one sample late (design §10.5), the last one;
        // both are kept (the identification tells them apart), the estimator gets the one
        // in use
        let [same, late] = [
            (self.m_1_model, m_1R),
            (self.m_1_model_late, self.m_1R_late),
        ]
        .map(|(model, command)| {
            let now = if self.p.use_measured_torque {
                u.m_1
            } else {
                model
            };
            (
                self.a_avg * now + (1.0 - self.a_avg) * command,
                self.a_lag * now + (1.0 - self.a_lag) * command,
            )
        });
        (self.m_1_last, self.m_1_model) = same;
        (self.m_1_last_late, self.m_1_model_late) = late;
        self.m_1R_late = m_1R;
        self.est.step(u.omega_1, self.m_1_avg());
        self.last_e = e;
        self.last_m_hat = m_hat;
        self.last_M_max = M_max;
        self.check_health(m_1R, M_max);
        let o = &mut self.out;
        o.watchdog_state = (self.fallback as i32).max(self.suspended as i32);
        o.k_WoB_hat = self.ff.k();
        o.m_1R = m_1R;
        o.m_hat = m_hat;
        o.omega_R = omega_R;
        o.M_max = M_max;
        self.report_autotune();
        &self.out
    }

    /// The sample time the controller runs at (s): the parameter `T`, or the longer period
    /// set by [`set_sample_time`](Self::set_sample_time).
    pub fn sample_time(&self) -> f64 {
        self.p.T
    }

    /// Runs at sample time `T` from the next sample on: the PI gains (`T_Sigma` includes
    /// `T/2`), the estimator's gains and discretization, the torque-lag model and the
    /// supervisors' rates are those of `T`; the switch is bumpless (the next `m_1R` equals
    /// what the old gains would give, the estimator state is kept). Refused, changing
    /// nothing, when `T` changes while an auto-tuning experiment runs, or when the tuning
    /// fails for `T`.
    pub fn set_sample_time(&mut self, T: f64) -> Result<(), String> {
        self.set_timing(T, self.p.T_sigma)
    }

    /// [`set_sample_time`](Self::set_sample_time) with the torque-lag time constant of the
    /// lag model and the tuning as well. A sample time within `1e-9` (relative) of the one in
    /// use counts as the same: an importer that computes the step as `t_(k+1) - t_k` varies it
    /// by rounding, and each change re-discretizes and re-tunes.
    pub fn set_timing(&mut self, T: f64, T_sigma: f64) -> Result<(), String> {
        self.retime(T, T_sigma, self.p.command_delayed)
    }

    /// Whether a master's delay of the command by a communication step is one sample
    /// (design §10.5: steps of at least one sample that get one sample designed for them) or
    /// not (shorter steps: a fraction of a sample; steps no design takes: samples on held
    /// inputs). The delay model
    /// (10.8) is in use when the master delays the command (the parameter
    /// `command_delayed`, or what an identification found) and this holds; a change takes
    /// effect from the next sample on, bumplessly as in
    /// [`set_sample_time`](Self::set_sample_time). The FMU sets it for each communication
    /// step from the step's length.
    pub fn set_delay_of_one_sample(&mut self, one_sample: bool) -> Result<(), String> {
        self.delay_applies = one_sample;
        self.retime(self.p.T, self.p.T_sigma, self.master_delays && one_sample)
    }

    /// The drive is assumed to get each command one sample late (the delay model is in use).
    pub fn command_delayed(&self) -> bool {
        self.p.command_delayed
    }

    /// The modelled torque over the sample that ended now, under the delay model in use.
    fn m_1_avg(&self) -> f64 {
        if self.p.command_delayed {
            self.m_1_last_late
        } else {
            self.m_1_last
        }
    }

    /// An identification found whether the master delays the command (design §10.3, §10.5):
    /// the delay model follows it, with the identified torque lag.
    fn set_master_delays(&mut self, delays: bool, T_sigma: f64) -> Result<(), String> {
        self.master_delays = delays;
        self.retime(self.p.T, T_sigma, delays && self.delay_applies)
    }

    fn retime(&mut self, T: f64, T_sigma: f64, delayed: bool) -> Result<(), String> {
        if (T - self.p.T).abs() <= 1e-9 * self.p.T
            && T_sigma == self.p.T_sigma
            && delayed == self.p.command_delayed
        {
            return Ok(());
        }
        if !(T.is_finite() && (1e-4..=0.1).contains(&T)) {
            return Err(format!("sample time {T} s is outside [1e-4, 0.1] s"));
        }
        if !(T_sigma.is_finite() && (0.0..=1.0).contains(&T_sigma)) {
            return Err(format!("torque lag {T_sigma} s is outside [0, 1] s"));
        }
        // within the tolerance the sample time stays as it is (only the lag or the delay
        // changed)
        let retimed = (T - self.p.T).abs() > 1e-9 * self.p.T;
        let T = if retimed { T } else { self.p.T };
        let mut p = self.p.clone();
        p.T = T;
        p.T_sigma = T_sigma;
        p.command_delayed = delayed;
        let gains = mode_gains(&p, &self.model, self.active)?;
        let mut est =
            TorqueEstimator::new(self.model.J_1, Self::estimator_gains(&p, &self.model)?, T)?;
        est.set_state(self.est.state());
        let mut at = self.at.clone();
        if retimed {
            at.set_sample_time(T)?;
        }
        let mut pi = PiController::new(*self.pi.gains(), T)?;
        pi.set_x_I(self.pi.x_I());
        if self.initialized {
            let m_next = pi
                .output(self.last_e, self.last_m_hat)
                .clamp(-self.last_M_max, self.last_M_max);
            pi.switch_gains(gains, m_next, self.last_e, self.last_m_hat)?;
        } else {
            pi = PiController::new(gains, T)?;
        }
        let (a_lag, a_avg) = lag_weights(T, p.T_sigma);
        self.p = p;
        self.pi = pi;
        self.est = est;
        self.at = at;
        self.a_lag = a_lag;
        self.a_avg = a_avg;
        if retimed {
            self.bs.set_sample_time(T);
            self.id.set_sample_time(T);
            self.wd.set_sample_time(T);
        }
        self.report_design();
        Ok(())
    }

    /// The auto-tuner (state, identified values, durations of the experiments).
    pub fn autotuner(&self) -> &Autotuner {
        &self.at
    }

    /// Why the last auto-tuning run failed (while `autotune_state` is -1), for the log.
    pub fn autotune_failure(&self) -> Option<AutotuneFailure> {
        self.at.failure()
    }

    pub fn outputs(&self) -> &ControllerOutputs {
        &self.out
    }

    /// The outputs at the start time, before the first sample, for the inputs `u` then:
    /// the start torque `m_0` of the bumpless start as command and estimate (no command has
    /// been given yet), and everything else as the first sample sets it for `u` (speed
    /// reference, torque limit, tuning in use, supervisor and identification states); once a
    /// sample has run, the outputs of the last sample. Works on a copy: the controller itself
    /// is unchanged.
    pub fn start_outputs(&self, u: &ControllerInputs) -> ControllerOutputs {
        if self.initialized {
            return self.out;
        }
        let mut c = self.clone();
        c.first_sample(u);
        let m_0 = c.est.m_hat();
        c.sample(u);
        ControllerOutputs {
            m_1R: m_0,
            m_hat: m_0,
            ..c.out
        }
    }

    /// The continuous states of the sampled loop in normal operation, `[x_I, omega_1_hat,
    /// m_hat, mdot_hat, m_1_model]`: the integral part (3.4), the estimator's state (5.10) and
    /// the torque-lag model (5.12). For a linearization of the loop (the dev harness's
    /// `linearize`): the supervisors', identification's and watchdog's states are discrete
    /// logic or do not feed back while they are settled, and the integral bound's reference
    /// follows `m_hat` without memory except for a tool-side period after a stuck-bit release.
    pub fn loop_state(&self) -> [f64; 5] {
        let [w, m, md] = self.est.state();
        [self.pi.x_I(), w, m, md, self.m_1_model]
    }

    /// Sets the states [`loop_state`](Self::loop_state) returns.
    pub fn set_loop_state(&mut self, x: [f64; 5]) {
        self.pi.set_x_I(x[0]);
        self.est.set_state([x[1], x[2], x[3]]);
        self.m_1_model = x[4];
    }

    /// The design model (`J_1`, `J_2`, `c` in use).
    pub fn design(&self) -> &TwoMass {
        &self.model
    }

    pub fn params(&self) -> &ControllerParams {
        &self.p
    }

    pub fn gains(&self) -> &PiGains {
        self.pi.gains()
    }

    pub fn estimator(&self) -> &TorqueEstimator {
        &self.est
    }

    /// Recomputes all gains (PI for the current mode, estimator) for a new design model
    /// (auto-tuner, design §7.2 c) and switches bumplessly: the next `m_1R` equals what the old
    /// gains would have produced for unchanged inputs, `m_hat` is continuous (estimator
    /// state kept). On error nothing changes.
    pub fn retune(&mut self, model: TwoMass) -> Result<(), String> {
        model.validate()?;
        let gains = mode_gains(&self.p, &model, self.active)?;
        let eg = Self::estimator_gains(&self.p, &model)?;
        let mut est = self.est.clone();
        est.retune(model.J_1, eg)?;
        if self.initialized {
            let m_next = self
                .pi
                .output(self.last_e, self.last_m_hat)
                .clamp(-self.last_M_max, self.last_M_max);
            self.pi
                .switch_gains(gains, m_next, self.last_e, self.last_m_hat)?;
        } else {
            self.pi = PiController::new(gains, self.p.T)?;
        }
        self.est = est;
        self.model = model;
        self.report_design();
        Ok(())
    }
}

mod drive;
mod state;

#[cfg(test)]
mod tests;
