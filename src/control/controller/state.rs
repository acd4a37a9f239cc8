//! The controller's state save/restore: the fields of the state declared once
//! ([`state_codec!`](crate::state_codec)), the plausibility checks of a state read, and the
//! parts rebuilt from it.

use super::*;

impl Controller {
    /// Serializes the dynamic state (parameters are not part of it; the design model is,
    /// since the auto-tuner may have changed it).
    pub fn write_state(&self, w: &mut StateWriter) {
        self.put(w);
    }

    /// Restores a state written by [`write_state`](Self::write_state) of a controller with
    /// the same parameters; all-or-nothing (on error the controller is unchanged).
    pub fn read_state(&mut self, r: &mut StateReader) -> Result<(), String> {
        let mut c = self.clone();
        c.take(r)?;
        c.rebuild_restored(self)?;
        *self = c;
        Ok(())
    }

    /// The plausibility of a state just read.
    fn check_state(&mut self) -> Result<(), String> {
        let o = &self.out;
        if IdentResult::from_code(o.J_1_ident as i64).is_none()
            || !(0..=2).contains(&o.watchdog_state)
        {
            return Err("controller state: identification/watchdog output".into());
        }
        if self.suspended != Fallback::Full && self.fallback != Fallback::Full {
            // the level is suspended only while the full design's estimator runs
            return Err("controller state: watchdog level both suspended and in use".into());
        }
        let model = self.model;
        model.validate()?;
        // a state of this controller never holds magnitudes like these; refusing them keeps
        // a forged (checksum-valid) state from driving the arithmetic into inf/NaN
        const PLAUSIBLE: f64 = 1e12;
        let outputs = [
            o.m_1R,
            o.m_hat,
            o.omega_R,
            o.M_max,
            o.Omega_01_hat,
            o.Omega_02_hat,
            o.J_2_hat,
            o.c_hat,
            o.K_R,
            o.T_I,
            o.K_m,
            o.K_1e,
            o.K_2e,
            o.K_3e,
        ];
        let internal = [
            self.pi.x_I(),
            self.m_1_model,
            self.last_e,
            self.last_m_hat,
            self.last_M_max,
            self.m_bound,
            self.m_rel,
            self.stuck.omega_hold(),
            self.stuck.wait(),
            self.stuck.held(),
            self.m_1R_late,
            self.m_1_model_late,
            self.m_1_last_late,
        ];
        let implausible = |v: &f64| v.abs() > PLAUSIBLE;
        self.ff.check()?;
        self.breakaway.check()?;
        self.ob.check()?;
        if !(0..=3).contains(&self.out.on_bottom) {
            return Err("controller state: on-bottom output".into());
        }
        if !self.zt.magnitudes().iter().all(|v| v.is_finite()) {
            return Err("controller state: non-finite ZTorque band-pass".into());
        }
        if internal
            .iter()
            .chain(&self.est.state())
            .chain(&self.ff.magnitudes())
            .chain(&self.zt.magnitudes())
            .chain(&outputs)
            .any(implausible)
        {
            return Err("controller state: implausible magnitude".into());
        }
        // the inertia in use: identified (within 2x of the parameter, less the bias) or the
        // fallback's fraction of it
        let ratio = model.J_1 / self.p.J_1;
        let full = self.J_1_full / self.p.J_1;
        if !((0.1..=2.5).contains(&ratio) && full > 0.1 && full <= 2.5) {
            return Err(format!(
                "controller state: J_1 in use {} kg.m2 is implausible for the parameter {} kg.m2",
                model.J_1, self.p.J_1
            ));
        }
        if self.stuck.wait() < 0.0 || self.stuck.held() < 0.0 {
            return Err("controller state: negative stuck-bit hold time".into());
        }
        if [self.J_1_full, self.m_1_last, o.J_1_hat, o.J_1_id]
            .iter()
            .any(implausible)
        {
            return Err("controller state: implausible magnitude".into());
        }
        // the auto-tuner's identified frequencies are reported (report_autotune) as the
        // two-mass model they give with the stored model's value for a missing one: it must be
        // a valid model (an identified frequency of 0 gives c = J_2 = 0, Omega_02_hat = NaN)
        let (w01, w02) = self.at.identified();
        if w01.is_some() || w02.is_some() {
            let id = TwoMass::from_frequencies(
                model.J_1,
                w01.unwrap_or_else(|| model.Omega_01()),
                w02.unwrap_or_else(|| model.Omega_02()),
            );
            if id.validate().is_err() || !(id.Omega_01().is_finite() && id.Omega_02() < PLAUSIBLE) {
                return Err(format!(
                    "controller state: identified frequencies {w01:?}, {w02:?} rad/s are not \
                     a valid two-mass model"
                ));
            }
        }
        Ok(())
    }

    /// After [`Field::take`]: the parts that derive from the state read (PI gains, the
    /// estimator's discretization, the lag weights for the stored sample time and model),
    /// built as a parameter change builds them from the instance `old` the state was read
    /// into; the integral part, estimator state and outputs are those read.
    fn rebuild_restored(&mut self, old: &Controller) -> Result<(), String> {
        let (model, x_I, x, out) = (self.model, self.pi.x_I(), self.est.state(), self.out);
        let mut timed = old.clone();
        // the delay model in use follows from the master's delay and the steps (design §10.5)
        let delayed = self.master_delays && self.delay_applies;
        timed.retime(self.p.T, self.p.T_sigma, delayed)?;
        self.p = timed.p;
        self.model = timed.model;
        self.pi = timed.pi;
        self.est = timed.est;
        self.a_lag = timed.a_lag;
        self.a_avg = timed.a_avg;
        self.active = timed.active;
        self.bs.set_J_1(self.J_1_full);
        let mode = self.wanted_mode();
        if model != self.model {
            self.est
                .retune(model.J_1, Self::estimator_gains(&self.p, &model)?)?;
            self.model = model;
        }
        if model != old.model || mode != self.active {
            // the PI gains for the stored model and the tuning its drive/supervisor runs
            let gains = mode_gains(&self.p, &model, mode)?;
            self.pi = PiController::new(gains, self.p.T)?;
            self.active = mode;
        }
        self.pi.set_x_I(x_I);
        self.est.set_state(x);
        self.out = ControllerOutputs {
            T_sigma_hat: self.p.T_sigma,
            command_delayed: self.p.command_delayed,
            bit_stuck: self.stuck.stuck(),
            breakaway: self.breakaway.active(),
            k_WoB_hat: self.ff.k(),
            ..out
        };
        Ok(())
    }
}

crate::state_codec! {
    Controller, tag STATE_TAG, "controller state", check Controller::check_state;
    initialized,
    [model.J_1, model.J_2, model.c, model.d],
    [pi, m_1_model, last_e, last_m_hat, last_M_max],
    [est],
    [
        out.m_1R, out.m_hat, out.omega_R, out.M_max, out.Omega_01_hat, out.Omega_02_hat,
        out.J_2_hat, out.c_hat, out.K_R, out.T_I, out.K_m, out.K_1e, out.K_2e, out.K_3e
    ],
    out.backspin_state, out.autotune_state,
    // design §7.2: the drive the auto-tuner asked for, its state; design §6: the back-spin
    // supervisor's; identification, watchdog and the fallback they set
    drive, at, bs, id, wd, id_stiff, id_torque, fallback, suspended,
    [J_1_full, m_1_last, out.J_1_hat, out.J_1_id],
    out.J_1_ident, out.watchdog_state,
    p.T, p.T_sigma,
    // design §11: the stuck-bit hold and PI_m's integral bound after its release
    stuck, m_bound, m_rel,
    // design §10.5: the command a master with one step of delay applies next, the torque
    // model of that delay, whether the master delays it and whether that is one sample (the
    // delay model in use is both)
    [m_1R_late, m_1_model_late, m_1_last_late], master_delays, delay_applies,
    // design §11.6: the weight-on-bit feedforward and its identification
    ff,
    // design §11.7: the breakaway schedule
    breakaway,
    // design §11.8: the on-bottom state
    ob, steady_last, out.on_bottom,
    // design §4.7: ZTorque's band-pass
    zt
}
