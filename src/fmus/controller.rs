//! DrillStringController FMU: the variable table of design §8 over
//! [`crate::control::controller::Controller`], and the sample-time scheduling: the controller
//! runs at its own period `T` inside any communication step (inputs held, outputs held).

use super::units::UNITS;
use super::{INF, NM, RAD_S};
use crate::control::controller::{
    ControlMode, Controller, ControllerInputs, ControllerOutputs, ControllerParams,
};
use crate::fmi2::{
    Causality::*, DefaultExperiment, Fmi2Model, Fmi2Result, InputFault, RejectedInput, UnitDef,
    Variability::*, Variable as V,
};
use crate::state_io::{StateReader, StateWriter};

#[derive(Clone)]
pub struct ControllerFmu {
    pub p: ControllerParams,
    /// user override of the design J_2 / c (0 = computed from the geometry)
    pub J_2_override: f64,
    pub c_override: f64,
    pub u: ControllerInputs,
    ctrl: Option<Controller>,
    /// index of the next controller sample (negative before t = 0): it runs at `k T`
    next_sample: Option<i64>,
    /// auto-tuner state of the last sample and the log messages of its transitions
    autotune_state: i32,
    /// auto-tuner state changes not yet logged: (time, outputs then, failure reason), a
    /// fixed array so that stepping never allocates; the text is only formatted when the
    /// host has logEvents on
    log: [(f64, ControllerOutputs, Option<&'static str>); LOG_CAPACITY],
    log_len: usize,
    /// the first communication step longer than `T` and `VALIDATED_STEP` (its start, its
    /// length, whether it got a sample designed for it), to be logged; whether it has been
    /// seen since initialization
    long_step: Option<(f64, f64, bool)>,
    long_step_seen: bool,
    /// measurement samples the FMI layer did not take since the last step (NaN or out of
    /// range: a sensor fault; the controller runs on the last good sample), their number and
    /// the last one, logged after the next step
    rejected: (u32, Option<RejectedInput>),
}

/// Sample indices stay below 2^53 (exact integers in f64), see `do_step`.
const MAX_SAMPLE_INDEX: f64 = 9_007_199_254_740_992.0;

/// Row `input(name, field, min, max, unit, description)`: a continuous Real input at
/// `m.u.<field>`, start value `ControllerInputs::DEFAULT.<field>`.
macro_rules! input {
    ($M:ty, $D:expr; $name:literal, $f:ident, $lo:expr, $hi:expr, $unit:tt, $desc:literal) => {
        V::real($name, $desc, Input, Continuous, |m: &$M| m.u.$f)
            .start_real(ControllerInputs::DEFAULT.$f, |m: &mut $M, v| m.u.$f = v)
            .range($lo, $hi)
            .unit(unit!($unit).0, unit!($unit).1)
    };
}

/// Row `bool_input(name, field, description)`: a discrete Boolean input at `m.u.<field>`,
/// start value `ControllerInputs::DEFAULT.<field>`.
macro_rules! bool_input {
    ($M:ty, $D:expr; $name:literal, $f:ident, $desc:literal) => {
        V::boolean($name, $desc, Input, Discrete, |m: &$M| m.u.$f)
            .start_boolean(ControllerInputs::DEFAULT.$f, |m: &mut $M, v| m.u.$f = v)
    };
}

/// Row `output(name, field, unit, description)`: a discrete Real output at `m.out().<field>`.
macro_rules! output {
    ($M:ty, $D:expr; $name:literal, $f:ident, $unit:tt, $desc:literal) => {
        V::real($name, $desc, Output, Discrete, |m: &$M| m.out().$f)
            .unit(unit!($unit).0, unit!($unit).1)
    };
}

/// Row `int_output(name, field [as i32], min, max, description)`: a discrete Integer output
/// at `m.out().<field>`.
macro_rules! int_output {
    ($M:ty, $D:expr; $name:literal, $f:ident $(as $t:ty)?, $lo:expr, $hi:expr, $desc:literal) => {
        V::integer($name, $desc, Output, Discrete, |m: &$M| m.out().$f $(as $t)?)
            .integer_range($lo, $hi)
    };
}

/// Row `calculated(name, field, unit, description)`: a calculated parameter, the design
/// value `<field>` in use at start (0 before initialization).
macro_rules! calculated {
    ($M:ty, $D:expr; $name:literal, $f:ident, $unit:tt, $desc:literal) => {
        V::real($name, $desc, CalculatedParameter, Fixed, |m: &$M| {
            m.ctrl.as_ref().map_or(0.0, |c| c.design().$f)
        })
        .unit(unit!($unit).0, unit!($unit).1)
    };
}

/// Row `design_override(name, field, default, unit, description)`: a fixed Real parameter
/// at `m.<field>` that overrides the design value `m.p.<default>` when > 0; its start value
/// is `$D.<default>`, 0 for none (computed from the geometry).
macro_rules! design_override {
    ($M:ty, $D:expr; $name:literal, $f:ident, $p:ident, $unit:tt, $desc:literal) => {
        V::real($name, $desc, Parameter, Fixed, |m: &$M| m.$f)
            .start_real(
                match $D.$p {
                    Some(v) => v,
                    None => 0.0,
                },
                |m: &mut $M, v| m.$f = v,
            )
            .range(0.0, INF)
            .unit(unit!($unit).0, unit!($unit).1)
    };
}

/// Row `mode(name, field, min, max, description)`: the fixed Integer parameter of the
/// [`ControlMode`] at `m.p.<field>`, start value `$D.<field>`. (The layer refuses a code
/// outside `[min, max]` before the setter; the setter's fallback is never reached.)
macro_rules! mode {
    ($M:ty, $D:expr; $name:literal, $f:ident, $lo:expr, $hi:expr, $desc:literal) => {
        V::integer($name, $desc, Parameter, Fixed, |m: &$M| m.p.$f.code()).start_integer(
            $D.$f.code(),
            $lo,
            $hi,
            |m: &mut $M, v| {
                m.p.$f = ControlMode::from_code(v.into()).unwrap_or(ControlMode::SoftSpeed)
            },
        )
    };
}

#[rustfmt::skip]
static VARIABLES: &[V<ControllerFmu>] = variable_table!(ControllerFmu, ControllerParams::DEFAULT;
[
    // inputs (design §8); the start values are those of ControllerInputs::DEFAULT
    //               name                           field                        min      max     unit           description
    input(           "omega_R_op",                  omega_R_op,                  -100.0,  100.0,  RAD_S,         "Operator's speed reference"),
    input(           "omega_1",                     omega_1,                     -1000.0, 1000.0, RAD_S,         "Measured motor speed"),
    input(           "m_1",                         m_1,                         -1e7,    1e7,    NM,            "Measured motor torque (used if use_measured_torque)"),
    input(           "M_max_op",                    M_max_op,                    0.0,     1e7,    NM,            "Operator's torque limit"),
    bool_input(      "autotune",                    autotune,                                                    "Rising edge starts auto-tuning"),
    bool_input(      "bit_on_bottom",               bit_on_bottom,                                               "Driller's indication: bit on bottom"),
    // outputs (design §8)
    //               name                           field                                         unit           description
    output(          "m_1R",                        m_1R,                                         NM,            "Motor torque command"),
    output(          "m_hat",                       m_hat,                                        NM,            "Estimated drill-string torque"),
    output(          "omega_R",                     omega_R,                                      RAD_S,         "Speed reference in use (after back-spin logic)"),
    output(          "M_max",                       M_max,                                        NM,            "Torque limit in use"),
    output(          "Omega_01_hat",                Omega_01_hat,                                 RAD_S,         "Motor-side natural frequency in use"),
    output(          "Omega_02_hat",                Omega_02_hat,                                 RAD_S,         "Tool-side natural frequency in use"),
    output(          "J_2_hat",                     J_2_hat,                                      "kg.m2",       "Tool-side inertia in use"),
    output(          "c_hat",                       c_hat,                                        "N.m/rad",     "String stiffness in use"),
    output(          "K_R",                         K_R,                                          "N.m.s/rad",   "Speed-controller proportional gain"),
    output(          "T_I",                         T_I,                                          "s",           "Speed-controller integral time"),
    output(          "K_m",                         K_m,                                          "1",           "Torque-feedback gain"),
    output(          "K_1e",                        K_1e,                                         "1/s",         "Estimator speed gain"),
    output(          "K_2e",                        K_2e,                                         "N.m/rad",     "Estimator torque gain"),
    output(          "K_3e",                        K_3e,                                         "N.m/(rad.s)", "Estimator torque-derivative gain"),
    //               name                           field                        min      max     unit           description
    int_output(      "backspin_state",              backspin_state,              0,       3,                     "0 normal, 1 torque-saturated/holding, 2 controlled release, 3 returning"),
    int_output(      "autotune_state",              autotune_state,              -1,      6,                     "0 idle, 1 identifying Omega_02, 2 waiting for bit on bottom, 3 identifying Omega_01, 4 done, 5 waiting for bit off bottom, 6 identifying J_1 (start rotation), -1 failed"),
    output(          "J_1_hat",                     J_1_hat,                                      "kg.m2",       "Top-drive inertia in use (identified, less the bias; fallback fraction of it while the watchdog holds the fallback)"),
    output(          "J_1_id",                      J_1_id,                                       "kg.m2",       "Last accepted identification of J_1 / k_T (0 before the first)"),
    output(          "T_sigma_hat",                 T_sigma_hat,                                  "s",           "Torque-lag time constant in use (identified from the reported torque m_1 on a start, or the parameter T_sigma)"),
    int_output(      "J_1_ident",                   J_1_ident,                   -8,      2,                     "Last J_1 identification: 0 none, 1 accepted, 2 running, -1 bit on bottom, -2 string ringing, -3 window too short, -4 impedance off, -5 residual, -6 interrupted, -7 saturated, -8 implausible"),
    int_output(      "watchdog_state",              watchdog_state,              0,       2,                     "0 full design, 1 fallback tuning for fallback_ratio J_1 (chattering command detected), 2 soft-speed PI (the fallback chattered too)"),
    // calculated parameters: the design values in use at start (design §2)
    //               name                           field                                         unit           description
    calculated(      "J_2",                         J_2,                                          "kg.m2",       "Design tool-side inertia"),
    calculated(      "c",                           c,                                            "N.m/rad",     "Design string stiffness"),
    // parameters; the start values are those of ControllerParams::DEFAULT
    //               name                           field                        min      max     unit           description
    param(           "T",                           T,                           1e-4,    0.1,    "s",           "Controller sample time"),
];
// the rig parameters shared with the other FMU (super::variable_table)
rig;
[
    //               name                           field                        default          unit           description
    design_override( "J_2_override",                J_2_override,                J_2,             "kg.m2",       "Design J_2 if > 0 (0: computed from the geometry)"),
    design_override( "c_override",                  c_override,                  c,               "N.m/rad",     "Design c if > 0 (0: computed from the geometry)"),
    //               name                           field                        min      max     unit           description
    param(           "D_2",                         D_2,                         0.05,    2.0,    "1",           "Damping-optimum ratio D_2 of the speed loop"),
    param(           "D_3",                         D_3,                         0.05,    2.0,    "1",           "Damping-optimum ratio D_3 of the speed loop"),
    param(           "D_4",                         D_4,                         0.05,    2.0,    "1",           "Damping-optimum ratio D_4 of the speed loop"),
    param(           "D_2o",                        D_2o,                        0.05,    2.0,    "1",           "Damping-optimum ratio D_2 of the estimator"),
    param(           "D_3o",                        D_3o,                        0.05,    2.0,    "1",           "Damping-optimum ratio D_3 of the estimator"),
    param(           "r_EM",                        r_EM,                        0.5,     100.0,  "1",           "Estimator-to-drive frequency ratio"),
    mode(            "mode",                        mode,                        0,       5,                     "0 stiff PI (published), 1 PI + torque feedback, 2 SoftTorque (published), 3 ZTorque (published), 4 stiff PI (damping optimum), 5 soft speed (K_R = Z)"),
    param(           "M_res",                       M_res,                       0.0,     1e7,    "N.m",         "Safe torque reserve kept for holding the string"),
    param(           "P_brake_ctrl",                P_brake_ctrl,                1e-3,    INF,    "W",           "Braking power the controller may use: reverse-speed bound and braking-torque limit"),
    flag(            "backspin_prevention",         backspin_prevention,                                         "Back-spin prevention on"),
    flag(            "use_measured_torque",         use_measured_torque,                                         "Estimator uses the measured m_1 instead of the modelled command"),
    // J_1 identification, watchdog (design §10)
    flag(            "identify_J_1",                identify.enabled,                                            "Identify J_1 / k_T at each start of rotation from rest with the bit off bottom"),
    param(           "identify_accel_fraction",     identify.accel_fraction,     0.01,    1.0,    "1",           "Inertia torque of the identification ramp over the torque limit"),
    param(           "identify_bias",               identify.bias,               0.0,     0.5,    "1",           "The inertia put in use is (1 - identify_bias) times the identified one"),
    param(           "identify_Z_tolerance",        identify.Z_tolerance,        0.01,    1.0,    "1",           "Accepted relative deviation of the identified string impedance from the geometry's"),
    param(           "identify_max_residual",       identify.max_residual,       0.001,   1.0,    "1",           "Accepted identification fit residual over the peak torque"),
    flag(            "watchdog",                    watchdog,                                                    "Loop-health watchdog: a chattering command switches to the fallback tuning"),
    param(           "fallback_ratio",              fallback_ratio,              0.3,     1.0,    "1",           "The fallback tuning assumes fallback_ratio times the inertia in use"),
    // auto-tuner settings (docs/autotune.md)
    param(           "autotune_delta_omega_a",      autotune.delta_omega_a,      1e-3,    10.0,   "rad/s",       "Auto-tune: speed step of experiment (a)"),
    param(           "autotune_delta_omega_b",      autotune.delta_omega_b,      1e-3,    10.0,   "rad/s",       "Auto-tune: motor speed swing of the torque pulse of experiment (b)"),
    param(           "autotune_omega_stop",         autotune.omega_stop,         1e-4,    10.0,   "rad/s",       "Auto-tune: speeds below this count as rotation stopped"),
    param(           "autotune_min_periods",        autotune.min_periods,        0.5,     100.0,  "1",           "Auto-tune: periods of the identified mode the estimator must have seen"),
    param(           "autotune_timeout_periods",    autotune.timeout_periods,    1.0,     1000.0, "1",           "Auto-tune: experiment timeout in expected periods"),
    param(           "autotune_settle_periods",     autotune.settle_periods,     0.0,     100.0,  "1",           "Auto-tune: expected periods a waiting condition must hold"),
    param(           "autotune_wait_timeout",       autotune.wait_timeout,       1.0,     1e6,    "s",           "Auto-tune: longest wait for the driller"),
    param(           "autotune_freq_range",         autotune.freq_range,         1.01,    100.0,  "1",           "Auto-tune: accepted ratio of identified to expected frequency"),
    param(           "autotune_max_zeta",           autotune.max_zeta,           1e-3,    1.0,    "1",           "Auto-tune: largest accepted damping ratio of an identified mode"),
    param(           "autotune_max_hold_ratio",     autotune.max_hold_ratio,     1e-3,    10.0,   "1",           "Auto-tune: held-bit test of (b), |mean omega_1| over rms"),
    param(           "autotune_abort_speed_factor", autotune.abort_speed_factor, 1.0,     1000.0, "1",           "Auto-tune: motor speed aborting (b), in units of autotune_delta_omega_b"),
    // stuck-bit hold (design §11); last in the table, so that the value references above
    // keep the numbers they had before it existed
    flag(            "stuck_bit_hold",              stuck_bit_hold,                                              "Stuck-bit hold: with the bit stuck on bottom the stiff speed PI winds the string at the reference (mode 1)"),
    int_output(      "bit_stuck",                   bit_stuck as i32,            0,       1,                     "1 while the stuck-bit hold is on (bit speed estimate below 0.35 of the reference until it exceeds the reference), else 0"),
    // coupling (design §10.5)
    flag(            "command_delayed",             command_delayed,                                             "The master passes m_1R to the drive one communication step late (Jacobi: both FMUs step from the values exchanged at the step's start); the estimator and the tuning then contain that delay. A start from rest with m_1 connected identifies it"),
    int_output(      "command_delay",               command_delayed as i32,      0,       1,                     "1 while the estimator and the tuning assume the drive gets each command one sample late (command_delayed, or identified from m_1 on a start; communication steps of T up to the longest sample time, 0.1 s), else 0"),
    // weight-on-bit feedforward (design §11.6)
    input(           "WoB",                         WoB,                         0.0,     500.0,  "t",           "Measured weight on bit (the driller's hook-load reading; used with bit_on_bottom)"),
    flag(            "WoB_feedforward",             WoB_feedforward,                                             "Weight-on-bit feedforward: the bit torque a change of WoB brings goes into PI_m's integral part at once (mode 1)"),
    param(           "k_WoB",                       k_WoB,                       0.0,     1e5,    "N.m/t",       "Bit torque per tonne of WoB at the start (0: unknown until identified while drilling steadily)"),
    output(          "k_WoB_hat",                   k_WoB_hat,                                    "N.m/t",       "Bit torque per tonne of WoB in use by the feedforward (identified while drilling steadily, or k_WoB)"),
    // breakaway schedule (design §11.7)
    flag(            "breakaway_schedule",          breakaway_schedule,                                          "Breakaway schedule: when the stuck-bit hold releases, the stiff speed PI brakes, then holds a plateau scaled by the released twist, then hands back to PI_m (mode 1; needs WoB and a known k_WoB)"),
    int_output(      "breakaway",                   breakaway as i32,            0,       1,                     "1 while the breakaway schedule runs (from the stuck-bit hold's release until PI_m takes over), else 0"),
    // identification on any start (design §10.3)
    // the on-bottom state (design §11.8)
    int_output(      "on_bottom",                   on_bottom,                   0,       3,                     "0 off bottom, else on bottom as the controller takes it, by: 1 bit_on_bottom (wired: seen true once), 2 the WoB reading (wired: seen at 1 t once; on from 1 t, off below 0.5 t), 3 the torque signature (string torque 3 % of M_max_op above the off-bottom torque learned at the reference, off below 1.5 %)"),
    param(           "identify_speed",              identify.speed,              0.1,     100.0,  "rad/s",       "Least speed the identification window ramps to: a start whose reference is lower when the motor leaves rest (a ramp, a staircase) is taken to it, then joins the operator's reference"),
]);

static ZERO_OUT: std::sync::OnceLock<ControllerOutputs> = std::sync::OnceLock::new();

/// Capacity of the pending-event queue; further events before the host drains it are dropped.
const LOG_CAPACITY: usize = 16;

/// Log line of an auto-tuner state change (design §7.2: "reason logged").
fn autotune_message(t: f64, o: &ControllerOutputs, failure: Option<&'static str>) -> String {
    let what = match o.autotune_state {
        0 => "idle (cancelled)".to_string(),
        1 => "identifying Omega_02 (bit off bottom, stiff speed step)".to_string(),
        2 => "waiting: stop rotation and put the bit on bottom".to_string(),
        3 => "identifying Omega_01 (bit held on bottom, torque pulse)".to_string(),
        4 => format!(
            "done, new tuning active: Omega_01 = {:.5} rad/s, Omega_02 = {:.5} rad/s, \
             c = {:.2} N.m/rad, J_2 = {:.2} kg.m2, K_R = {:.1}, T_I = {:.4} s, K_m = {:.3}",
            o.Omega_01_hat, o.Omega_02_hat, o.c_hat, o.J_2_hat, o.K_R, o.T_I, o.K_m
        ),
        5 => "waiting: lift the bit off bottom".to_string(),
        6 => "identifying J_1: start rotation (bit off bottom)".to_string(),
        _ => format!("FAILED, old tuning kept: {}", failure.unwrap_or("unknown")),
    };
    format!("t = {t:.3} s: autotune_state {}: {what}", o.autotune_state)
}

/// Longest communication step (s) longer than `T` on which the controller's design for the
/// step is validated (S2 healthy on six rigs under both masters, design §10.5); the first
/// longer one is logged.
const VALIDATED_STEP: f64 = 0.03;

impl ControllerFmu {
    /// Queues the log line of an auto-tuner state change seen at time `t`.
    fn note_autotune(&mut self, s: i32, t: f64) {
        if s == self.autotune_state {
            return;
        }
        self.autotune_state = s;
        let Some(ctrl) = self.ctrl.as_ref() else {
            return;
        };
        if self.log_len < LOG_CAPACITY {
            let failure = ctrl.autotune_failure().map(|f| f.reason());
            self.log[self.log_len] = (t, *ctrl.outputs(), failure);
            self.log_len += 1;
        }
    }

    /// The outputs of the last sample (zero before initialization). Before the first
    /// sample the FMU's output variables show the start values instead (`out`).
    pub fn outputs(&self) -> &ControllerOutputs {
        match &self.ctrl {
            Some(c) => c.outputs(),
            None => ZERO_OUT.get_or_init(ControllerOutputs::default),
        }
    }

    /// The controller (after initialization).
    pub fn controller(&self) -> Option<&Controller> {
        self.ctrl.as_ref()
    }

    /// The values of the output variables: before the first sample the start values for
    /// the present inputs ([`Controller::start_outputs`]), then those of the last sample.
    fn out(&self) -> ControllerOutputs {
        match &self.ctrl {
            Some(c) => c.start_outputs(&self.u),
            None => ControllerOutputs::default(),
        }
    }
}

impl Fmi2Model for ControllerFmu {
    const MODEL_IDENTIFIER: &'static str = "DrillStringController";
    const MODEL_NAME: &'static str = "DrillStringController";
    const DESCRIPTION: &'static str = "Drill-string active damping: PI speed controller with \
        estimator-based drill-string torque feedback, damping-optimum tuning, back-spin \
        prevention and auto-tuning";
    const STATE_VERSION: u32 = 2;
    common_model_items!();

    fn documentation() -> &'static str {
        include_str!("controller.html")
    }
    fn blank() -> Self {
        ControllerFmu {
            p: ControllerParams::default(),
            J_2_override: 0.0,
            c_override: 0.0,
            u: ControllerInputs::default(),
            ctrl: None,
            next_sample: None,
            autotune_state: 0,
            log: [(0.0, ControllerOutputs::default(), None); LOG_CAPACITY],
            log_len: 0,
            long_step: None,
            long_step_seen: false,
            rejected: (0, None),
        }
    }
    fn initialize(&mut self) -> Fmi2Result {
        self.p.J_2 = (self.J_2_override > 0.0).then_some(self.J_2_override);
        self.p.c = (self.c_override > 0.0).then_some(self.c_override);
        self.ctrl = Some(Controller::new(&self.p)?);
        self.next_sample = None;
        self.autotune_state = 0;
        self.log_len = 0;
        self.long_step = None;
        self.long_step_seen = false;
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64) -> Fmi2Result {
        let ctrl = self.ctrl.as_mut().ok_or("controller not initialized")?;
        let T = self.p.T;
        // sample indices are exact in f64 (and fit i64) below 2^53 in magnitude only: beyond, k T stops
        // growing with k and the loop below would never end (e.g. a start time of 1e300 s)
        if t.abs().max((t + h).abs()) / T >= MAX_SAMPLE_INDEX {
            return Err(format!(
                "time {:e} s is beyond the range of the sample clock ({MAX_SAMPLE_INDEX:e} \
                 samples of T = {T} s)",
                t + h
            )
            .into());
        }
        // sample instants are k T; tolerance so that a communication grid of multiples of T
        // hits every sample exactly once despite rounding
        let eps = 1e-6 * T;
        // design §10.5: a communication step longer than T brings one new measurement: the
        // controller runs one sample on it, designed for the period h it actually gets (up to
        // the longest sample time a design takes); a master that passes the command one step
        // late then delays it by that one sample
        let stretched = h > T + eps
            && ctrl.set_delay_of_one_sample(true).is_ok()
            && ctrl.set_sample_time(h).is_ok();
        if h > T + eps && h > VALIDATED_STEP && !self.long_step_seen {
            self.long_step_seen = true;
            self.long_step = Some((t, h, stretched));
        }
        if stretched {
            let s = ctrl.sample(&self.u).autotune_state;
            self.note_autotune(s, t);
            self.next_sample = Some(((t + h - eps) / T).ceil() as i64);
            return Ok(());
        }
        // a step of one sample delays the command by it, a shorter one by a fraction of a
        // sample; on a longer step that no design takes, the samples run at T on the inputs
        // held over it
        ctrl.set_delay_of_one_sample(h >= T - eps && h <= T + eps)?;
        if ctrl.sample_time() != T {
            ctrl.set_sample_time(T)?;
        }
        let mut k = self.next_sample.unwrap_or(((t - eps) / T).ceil() as i64);
        while (k as f64) * T < t + h - eps {
            let s = self
                .ctrl
                .as_mut()
                .expect("initialized")
                .sample(&self.u)
                .autotune_state;
            self.note_autotune(s, k as f64 * T);
            k += 1;
        }
        self.next_sample = Some(k);
        Ok(())
    }
    fn input_rejected(&mut self, input: &RejectedInput) {
        self.rejected = (self.rejected.0.saturating_add(1), Some(*input));
    }
    fn take_log(&mut self) -> Option<String> {
        if let (n, Some(r)) = std::mem::take(&mut self.rejected) {
            let why = match r.fault {
                InputFault::NotFinite => "not finite".to_string(),
                InputFault::BelowMin(m) => format!("below {m}"),
                InputFault::AboveMax(m) => format!("above {m}"),
            };
            return Some(format!(
                "{n} input sample(s) rejected before this step, the last {} = {} ({why}): the \
                 controller ran on the last good sample",
                r.name, r.value
            ));
        }
        if let Some((t, h, stretched)) = self.long_step.take() {
            let T = self.p.T;
            let how = if stretched {
                format!("it gets one sample designed for a sample time of {h} s")
            } else {
                format!(
                    "no design takes it: the samples run at T = {T} s on the inputs held over it"
                )
            };
            return Some(format!(
                "t = {t:.3} s: communication step {h} s is longer than {VALIDATED_STEP} s, the \
                 longest step the controller's design for a step is validated for; {how}"
            ));
        }
        if self.log_len == 0 {
            return None;
        }
        let (t, o, failure) = self.log[0];
        self.log.copy_within(1..self.log_len, 0);
        self.log_len -= 1;
        Some(autotune_message(t, &o, failure))
    }
    fn clear_log(&mut self) {
        self.rejected = (0, None);
        self.long_step = None;
        self.log_len = 0;
    }
    fn check_restored_time(&self, time: f64) -> Result<(), String> {
        // the next sample index is the first at or after the time (do_step), up to the
        // layer's tolerance on communication points; anything else is a foreign or edited
        // state: its next step would run (or skip) the samples of the whole difference
        let (Some(_), Some(k)) = (&self.ctrl, self.next_sample) else {
            return Ok(());
        };
        let T = self.p.T;
        let expected = ((time - 1e-6 * T) / T).ceil();
        let slack = 2.0 + 1e-9 * time.abs().max(1.0) / T;
        if (k as f64 - expected).abs() > slack {
            return Err(format!(
                "serialized controller state: next sample {k} (at {:e} s) does not follow \
                 the time {time:e} s (sample {expected:e} expected, T = {T} s)",
                k as f64 * T
            ));
        }
        Ok(())
    }
    fn write_state(&self, w: &mut StateWriter) {
        w.bool(self.ctrl.is_some());
        if let Some(c) = &self.ctrl {
            c.write_state(w);
        }
        w.bool(self.next_sample.is_some());
        w.i64(self.next_sample.unwrap_or(0));
    }
    fn read_state(&mut self, r: &mut StateReader) -> Result<(), String> {
        if r.bool()? {
            self.initialize()?;
            let c = self.ctrl.as_mut().expect("just built");
            c.read_state(r)?;
            self.autotune_state = c.outputs().autotune_state;
        } else {
            self.ctrl = None;
        }
        let has = r.bool()?;
        let k = r.i64()?;
        self.next_sample = has.then_some(k);
        Ok(())
    }
}
