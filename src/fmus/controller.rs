//! DrillStringController FMU: the variable table of design §8 over
//! [`crate::control::controller::Controller`], and the sample-time scheduling: the controller
//! runs at its own period `T` inside any communication step (inputs held, outputs held).

use super::units::UNITS;
use crate::control::controller::{
    ControlMode, Controller, ControllerInputs, ControllerOutputs, ControllerParams,
};
use crate::fmi2::{
    Causality::*, DefaultExperiment, Fmi2Model, Fmi2Result, UnitDef, Variability::*, Variable as V,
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
}

const INF: f64 = f64::INFINITY;
/// Sample indices stay below 2^53 (exact integers in f64), see `do_step`.
const MAX_SAMPLE_INDEX: f64 = 9_007_199_254_740_992.0;
const NO_DISPLAY: Option<&str> = None;
const RAD_S: (&str, Option<&str>) = ("rad/s", Some("rpm"));
const NM: (&str, Option<&str>) = ("N.m", Some("kN.m"));

macro_rules! input {
    ($name:literal, $desc:literal, $field:ident, $start:expr, $lo:expr, $hi:expr, $unit:expr) => {
        V::real($name, $desc, Input, Continuous, |m: &ControllerFmu| {
            m.u.$field
        })
        .start_real($start, |m: &mut ControllerFmu, v| m.u.$field = v)
        .range($lo, $hi)
        .unit($unit.0, $unit.1)
    };
}

macro_rules! output {
    ($name:literal, $desc:literal, $field:ident, $unit:expr) => {
        V::real($name, $desc, Output, Discrete, |m: &ControllerFmu| {
            m.out().$field
        })
        .unit($unit.0, $unit.1)
    };
}

static VARIABLES: &[V<ControllerFmu>] = variable_table!(ControllerFmu;
[
    // inputs (design §8)
    input!(
        "omega_R_op",
        "Operator's speed reference",
        omega_R_op,
        0.0,
        -100.0,
        100.0,
        RAD_S
    ),
    input!(
        "omega_1",
        "Measured motor speed",
        omega_1,
        0.0,
        -1000.0,
        1000.0,
        RAD_S
    ),
    input!(
        "m_1",
        "Measured motor torque (used if use_measured_torque)",
        m_1,
        0.0,
        -1e7,
        1e7,
        NM
    ),
    input!(
        "M_max_op",
        "Operator's torque limit",
        M_max_op,
        50e3,
        0.0,
        1e7,
        NM
    ),
    V::boolean(
        "autotune",
        "Rising edge starts auto-tuning",
        Input,
        Discrete,
        |m: &ControllerFmu| m.u.autotune,
    )
    .start_boolean(false, |m: &mut ControllerFmu, v| m.u.autotune = v),
    V::boolean(
        "bit_on_bottom",
        "Driller's indication: bit on bottom",
        Input,
        Discrete,
        |m: &ControllerFmu| m.u.bit_on_bottom,
    )
    .start_boolean(false, |m: &mut ControllerFmu, v| m.u.bit_on_bottom = v),
    // outputs (design §8)
    output!("m_1R", "Motor torque command", m_1R, NM),
    output!("m_hat", "Estimated drill-string torque", m_hat, NM),
    output!(
        "omega_R",
        "Speed reference in use (after back-spin logic)",
        omega_R,
        RAD_S
    ),
    output!("M_max", "Torque limit in use", M_max, NM),
    output!(
        "Omega_01_hat",
        "Motor-side natural frequency in use",
        Omega_01_hat,
        RAD_S
    ),
    output!(
        "Omega_02_hat",
        "Tool-side natural frequency in use",
        Omega_02_hat,
        RAD_S
    ),
    output!(
        "J_2_hat",
        "Tool-side inertia in use",
        J_2_hat,
        ("kg.m2", NO_DISPLAY)
    ),
    output!(
        "c_hat",
        "String stiffness in use",
        c_hat,
        ("N.m/rad", NO_DISPLAY)
    ),
    output!(
        "K_R",
        "Speed-controller proportional gain",
        K_R,
        ("N.m.s/rad", NO_DISPLAY)
    ),
    output!(
        "T_I",
        "Speed-controller integral time",
        T_I,
        ("s", NO_DISPLAY)
    ),
    output!("K_m", "Torque-feedback gain", K_m, ("1", NO_DISPLAY)),
    output!("K_1e", "Estimator speed gain", K_1e, ("1/s", NO_DISPLAY)),
    output!(
        "K_2e",
        "Estimator torque gain",
        K_2e,
        ("N.m/rad", NO_DISPLAY)
    ),
    output!(
        "K_3e",
        "Estimator torque-derivative gain",
        K_3e,
        ("N.m/(rad.s)", NO_DISPLAY)
    ),
    V::integer(
        "backspin_state",
        "0 normal, 1 torque-saturated/holding, 2 controlled release, 3 returning",
        Output,
        Discrete,
        |m: &ControllerFmu| m.out().backspin_state,
    )
    .integer_range(0, 3),
    V::integer(
        "autotune_state",
        "0 idle, 1 identifying Omega_02, 2 waiting for bit on bottom, 3 identifying Omega_01, \
         4 done, 5 waiting for bit off bottom, -1 failed",
        Output,
        Discrete,
        |m: &ControllerFmu| m.out().autotune_state,
    )
    .integer_range(-1, 5),
    output!(
        "J_1_hat",
        "Top-drive inertia in use (identified, less the bias; fallback fraction of it while the watchdog holds the fallback)",
        J_1_hat,
        ("kg.m2", NO_DISPLAY)
    ),
    output!(
        "J_1_id",
        "Last accepted identification of J_1 / k_T (0 before the first)",
        J_1_id,
        ("kg.m2", NO_DISPLAY)
    ),
    output!(
        "T_sigma_hat",
        "Torque-lag time constant in use (identified from the reported torque m_1 on a start, or the parameter T_sigma)",
        T_sigma_hat,
        ("s", NO_DISPLAY)
    ),
    V::integer(
        "J_1_ident",
        "Last J_1 identification: 0 none, 1 accepted, 2 running, -1 bit on bottom, -2 string ringing, \
         -3 window too short, -4 impedance off, -5 residual, -6 interrupted, -7 saturated, -8 implausible",
        Output,
        Discrete,
        |m: &ControllerFmu| m.out().J_1_ident,
    )
    .integer_range(-8, 2),
    V::integer(
        "watchdog_state",
        "0 full design, 1 fallback tuning for fallback_ratio J_1 (chattering command detected), 2 soft-speed PI (the fallback chattered too)",
        Output,
        Discrete,
        |m: &ControllerFmu| m.out().watchdog_state,
    )
    .integer_range(0, 2),
    // calculated parameters: the design values in use at start (design §2)
    V::real(
        "J_2",
        "Design tool-side inertia",
        CalculatedParameter,
        Fixed,
        |m: &ControllerFmu| m.ctrl.as_ref().map_or(0.0, |c| c.design().J_2),
    )
    .unit("kg.m2", NO_DISPLAY),
    V::real(
        "c",
        "Design string stiffness",
        CalculatedParameter,
        Fixed,
        |m: &ControllerFmu| m.ctrl.as_ref().map_or(0.0, |c| c.design().c),
    )
    .unit("N.m/rad", NO_DISPLAY),
    // parameters
    param!(ControllerFmu, "T", "Controller sample time", T, 0.005, 1e-4, 0.1, "s"),
];
// the rig parameters shared with the other FMU (super::rig_parameters)
rig;
[
    V::real(
        "J_2_override",
        "Design J_2 if > 0 (0: computed from the geometry)",
        Parameter,
        Fixed,
        |m: &ControllerFmu| m.J_2_override,
    )
    .start_real(0.0, |m: &mut ControllerFmu, v| m.J_2_override = v)
    .range(0.0, INF)
    .unit("kg.m2", NO_DISPLAY),
    V::real(
        "c_override",
        "Design c if > 0 (0: computed from the geometry)",
        Parameter,
        Fixed,
        |m: &ControllerFmu| m.c_override,
    )
    .start_real(0.0, |m: &mut ControllerFmu, v| m.c_override = v)
    .range(0.0, INF)
    .unit("N.m/rad", NO_DISPLAY),
    param!(
        ControllerFmu,
        "D_2",
        "Damping-optimum ratio D_2 of the speed loop",
        D_2,
        0.5,
        0.05,
        2.0,
        "1"
    ),
    param!(
        ControllerFmu,
        "D_3",
        "Damping-optimum ratio D_3 of the speed loop",
        D_3,
        0.5,
        0.05,
        2.0,
        "1"
    ),
    param!(
        ControllerFmu,
        "D_4",
        "Damping-optimum ratio D_4 of the speed loop",
        D_4,
        0.5,
        0.05,
        2.0,
        "1"
    ),
    param!(
        ControllerFmu,
        "D_2o",
        "Damping-optimum ratio D_2 of the estimator",
        D_2o,
        0.5,
        0.05,
        2.0,
        "1"
    ),
    param!(
        ControllerFmu,
        "D_3o",
        "Damping-optimum ratio D_3 of the estimator",
        D_3o,
        0.5,
        0.05,
        2.0,
        "1"
    ),
    param!(
        ControllerFmu,
        "r_EM",
        "Estimator-to-drive frequency ratio",
        r_EM,
        8.0,
        0.5,
        100.0,
        "1"
    ),
    V::integer(
        "mode",
        "0 pure PI (stiff), 1 PI + torque feedback, 2 soft-speed baseline",
        Parameter,
        Fixed,
        |m: &ControllerFmu| m.p.mode as i32,
    )
    .start_integer(1, 0, 2, |m: &mut ControllerFmu, v| {
        m.p.mode = match v {
            0 => ControlMode::StiffPi,
            1 => ControlMode::PiTorqueFeedback,
            _ => ControlMode::SoftSpeed,
        }
    }),
    param!(
        ControllerFmu,
        "M_res",
        "Safe torque reserve kept for holding the string",
        M_res,
        5e3,
        0.0,
        1e7,
        "N.m"
    ),
    param!(
        ControllerFmu,
        "P_brake_ctrl",
        "Braking power the controller may use: reverse-speed bound and braking-torque limit",
        P_brake_ctrl,
        120e3,
        1e-3,
        INF,
        "W"
    ),
    V::boolean(
        "backspin_prevention",
        "Back-spin prevention on",
        Parameter,
        Fixed,
        |m: &ControllerFmu| m.p.backspin_prevention,
    )
    .start_boolean(true, |m: &mut ControllerFmu, v| m.p.backspin_prevention = v),
    V::boolean(
        "use_measured_torque",
        "Estimator uses the measured m_1 instead of the modelled command",
        Parameter,
        Fixed,
        |m: &ControllerFmu| m.p.use_measured_torque,
    )
    .start_boolean(false, |m: &mut ControllerFmu, v| {
        m.p.use_measured_torque = v
    }),
    // J_1 identification, watchdog (design §10)
    V::boolean(
        "identify_J_1",
        "Identify J_1 / k_T at each start of rotation from rest with the bit off bottom",
        Parameter,
        Fixed,
        |m: &ControllerFmu| m.p.identify.enabled,
    )
    .start_boolean(true, |m: &mut ControllerFmu, v| m.p.identify.enabled = v),
    param!(ControllerFmu, "identify_accel_fraction", "Inertia torque of the identification ramp over the torque limit", identify.accel_fraction, 0.4, 0.01, 1.0, "1"),
    param!(ControllerFmu, "identify_bias", "The inertia put in use is (1 - identify_bias) times the identified one", identify.bias, 0.03, 0.0, 0.5, "1"),
    param!(ControllerFmu, "identify_Z_tolerance", "Accepted relative deviation of the identified string impedance from the geometry's", identify.Z_tolerance, 0.25, 0.01, 1.0, "1"),
    param!(ControllerFmu, "identify_max_residual", "Accepted identification fit residual over the peak torque", identify.max_residual, 0.03, 0.001, 1.0, "1"),
    V::boolean(
        "watchdog",
        "Loop-health watchdog: a chattering command switches to the fallback tuning",
        Parameter,
        Fixed,
        |m: &ControllerFmu| m.p.watchdog,
    )
    .start_boolean(true, |m: &mut ControllerFmu, v| m.p.watchdog = v),
    param!(ControllerFmu, "fallback_ratio", "The fallback tuning assumes fallback_ratio times the inertia in use", fallback_ratio, 0.76, 0.3, 1.0, "1"),
    // auto-tuner settings (docs/autotune.md)
    param!(ControllerFmu, "autotune_delta_omega_a", "Auto-tune: speed step of experiment (a)", autotune.delta_omega_a, 0.5, 1e-3, 10.0, "rad/s"),
    param!(ControllerFmu, "autotune_delta_omega_b", "Auto-tune: motor speed swing of the torque pulse of experiment (b)", autotune.delta_omega_b, 0.1, 1e-3, 10.0, "rad/s"),
    param!(ControllerFmu, "autotune_omega_stop", "Auto-tune: speeds below this count as rotation stopped", autotune.omega_stop, 0.05, 1e-4, 10.0, "rad/s"),
    param!(ControllerFmu, "autotune_min_periods", "Auto-tune: periods of the identified mode the estimator must have seen", autotune.min_periods, 3.0, 0.5, 100.0, "1"),
    param!(ControllerFmu, "autotune_timeout_periods", "Auto-tune: experiment timeout in expected periods", autotune.timeout_periods, 30.0, 1.0, 1000.0, "1"),
    param!(ControllerFmu, "autotune_settle_periods", "Auto-tune: expected periods a waiting condition must hold", autotune.settle_periods, 0.5, 0.0, 100.0, "1"),
    param!(ControllerFmu, "autotune_wait_timeout", "Auto-tune: longest wait for the driller", autotune.wait_timeout, 900.0, 1.0, 1e6, "s"),
    param!(ControllerFmu, "autotune_freq_range", "Auto-tune: accepted ratio of identified to expected frequency", autotune.freq_range, 3.5, 1.01, 100.0, "1"),
    param!(ControllerFmu, "autotune_max_zeta", "Auto-tune: largest accepted damping ratio of an identified mode", autotune.max_zeta, 0.2, 1e-3, 1.0, "1"),
    param!(ControllerFmu, "autotune_max_hold_ratio", "Auto-tune: held-bit test of (b), |mean omega_1| over rms", autotune.max_hold_ratio, 0.5, 1e-3, 10.0, "1"),
    param!(ControllerFmu, "autotune_abort_speed_factor", "Auto-tune: motor speed aborting (b), in units of autotune_delta_omega_b", autotune.abort_speed_factor, 10.0, 1.0, 1000.0, "1"),
    // stuck-bit hold (design §11); last in the table, so that the value references above
    // keep the numbers they had before it existed
    V::boolean(
        "stuck_bit_hold",
        "Stuck-bit hold: with the bit stuck on bottom the stiff speed PI winds the string at the reference (mode 1)",
        Parameter,
        Fixed,
        |m: &ControllerFmu| m.p.stuck_bit_hold,
    )
    .start_boolean(true, |m: &mut ControllerFmu, v| m.p.stuck_bit_hold = v),
    V::integer(
        "bit_stuck",
        "1 while the stuck-bit hold is on (bit speed estimate below 0.2 of the reference until it exceeds the reference), else 0",
        Output,
        Discrete,
        |m: &ControllerFmu| m.out().bit_stuck as i32,
    )
    .integer_range(0, 1),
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
        _ => format!("FAILED, old tuning kept: {}", failure.unwrap_or("unknown")),
    };
    format!("t = {t:.3} s: autotune_state {}: {what}", o.autotune_state)
}

/// Longest communication step, in sample times, on which the controller runs one sample
/// designed for that step (beyond it runs samples at `T` on the held inputs).
const MAX_STRETCH: f64 = 4.0;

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
    const VERSION: &'static str = env!("CARGO_PKG_VERSION");
    const GENERATION_TOOL: &'static str =
        concat!(env!("CARGO_PKG_NAME"), " ", env!("CARGO_PKG_VERSION"));
    const STATE_VERSION: u32 = 2;
    /// one hour of simulated time per communication step at most
    const MAX_STEP_SIZE: f64 = 3600.0;

    fn variables() -> &'static [V<Self>] {
        VARIABLES
    }
    fn units() -> &'static [UnitDef] {
        UNITS
    }
    fn default_experiment() -> DefaultExperiment {
        super::DEFAULT_EXPERIMENT
    }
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
        }
    }
    fn initialize(&mut self) -> Fmi2Result {
        self.p.J_2 = (self.J_2_override > 0.0).then_some(self.J_2_override);
        self.p.c = (self.c_override > 0.0).then_some(self.c_override);
        self.ctrl = Some(Controller::new(&self.p)?);
        self.next_sample = None;
        self.autotune_state = 0;
        self.log_len = 0;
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
        // a communication step longer than T (up to MAX_STRETCH T) brings one new measurement:
        // the controller runs one sample on it, designed for the period h it actually gets
        if h > T + eps && h <= MAX_STRETCH * T + eps && ctrl.set_sample_time(h).is_ok() {
            let s = ctrl.sample(&self.u).autotune_state;
            self.note_autotune(s, t);
            self.next_sample = Some(((t + h - eps) / T).ceil() as i64);
            return Ok(());
        }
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
    fn take_log(&mut self) -> Option<String> {
        if self.log_len == 0 {
            return None;
        }
        let (t, o, failure) = self.log[0];
        self.log.copy_within(1..self.log_len, 0);
        self.log_len -= 1;
        Some(autotune_message(t, &o, failure))
    }
    fn clear_log(&mut self) {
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
