//! Which drive PI_m runs in a sample: the auto-tuner's experiments (design §7.2), the
//! identification of `J_1` and the torque lag, the loop-health watchdog and its fallback
//! (design §10), the bumpless switches between them.

use super::*;
use crate::control::autotune::AutotuneState;
use crate::control::identify::REST_BAND;

/// An identified torque lag within this fraction of the lag the identification window's
/// torque model used confirms that model, and with it the fitted impedance.
const LAG_CONFIRMED: f64 = 0.1;

impl Controller {
    /// design §7.2 hook: one auto-tuner sample; applies the drive it asks for with bumpless
    /// switches (mode gains <-> stiff PI of experiment (a): gain switch keeping `m_1R`;
    /// torque mode of experiment (b) -> speed loop: integrator re-initialized at the held
    /// torque) and re-tunes to an identified model. Returns the speed reference and, in
    /// torque mode, the torque command.
    pub(super) fn autotune_drive(
        &mut self,
        u: &ControllerInputs,
        omega_R: f64,
        m_hat: f64,
    ) -> (f64, Option<f64>) {
        let cmd = self.at.step(
            &AutotuneInputs {
                autotune: u.autotune,
                bit_on_bottom: u.bit_on_bottom,
                omega_R_op: u.omega_R_op,
                omega_1: u.omega_1,
                m_hat,
                m_1R_last: self.out.m_1R,
                identify_J_1: self.p.identify.enabled,
                J_1_running: self.id.result() == IdentResult::Running,
            },
            &self.model,
        );
        let mut drive = cmd.drive;
        if let Some(model) = cmd.identified {
            // design §7.2 c: retune (sections 4-5) and switch bumplessly; old tuning on refusal
            if self.retune(model).is_err() {
                self.at.fail(AutotuneFailure::RetuneRefused);
                drive = Drive::Normal;
            }
        }
        let (kind, omega_R, torque) = match drive {
            Drive::Normal => (DRIVE_NORMAL, omega_R, None),
            Drive::StiffSpeed { omega_R } => (DRIVE_STIFF, omega_R, None),
            Drive::Torque { m_1R } => (DRIVE_TORQUE, omega_R, Some(m_1R)),
        };
        let prev = self.drive;
        self.drive = kind;
        if kind != prev && kind != DRIVE_TORQUE {
            self.follow_wanted_mode();
            if prev == DRIVE_TORQUE {
                // the speed loop takes over at the torque the drive holds now
                self.pi.reinit(self.out.m_1R, omega_R - u.omega_1, m_hat);
            }
        }
        (omega_R, torque)
    }

    /// `J_1` identification hook (design §10): one identifier sample while the
    /// supervisor and the auto-tuner are idle; applies the drive it asks for (the stiff
    /// loop holding the motor at rest, the torque command of its window, the ramp after it;
    /// bumpless switches) and, on an accepted identification, puts the identified torque
    /// lag and `(1 - bias)` times the identified inertia in use (leaving a fallback).
    /// Returns the speed reference and, in the window, the torque command.
    pub(super) fn identify(
        &mut self,
        u: &ControllerInputs,
        omega_R: f64,
        m_hat: f64,
        M_max: f64,
    ) -> (f64, Option<f64>) {
        let allowed = self.drive == DRIVE_NORMAL
            && (!self.at.running() || self.at.state() == AutotuneState::IdentifyingJ1)
            && self.bs.state() == crate::control::backspin::BackspinState::Normal;
        let saturated = self.last_M_max > 0.0 && self.out.m_1R.abs() >= self.last_M_max;
        self.id.observe_drive(u.m_1, self.out.m_1R);
        let (drive, id) = self.id.step(
            u.omega_R_op,
            u.omega_1,
            m_hat,
            self.est.mdot_hat(),
            (self.m_1_last, self.m_1_last_late, self.p.command_delayed),
            u.bit_on_bottom,
            self.p.J_1,
            self.p.T_sigma,
            M_max,
            saturated,
            allowed,
        );
        let (omega_R, stiff, torque) = match drive {
            IdentDrive::Idle => (omega_R, false, None),
            IdentDrive::Hold if u.omega_R_op.abs() <= REST_BAND => (0.0, true, None),
            IdentDrive::Hold => (omega_R, true, None),
            IdentDrive::Ramp { omega_R } => (omega_R, false, None),
            IdentDrive::Torque { omega_R, m_1R } => (omega_R, false, Some(m_1R)),
        };
        if let Some(id) = id {
            // the torque lag the window's torque model used, against the identified one
            let lag_in_use = self.p.T_sigma;
            let lag_confirmed = id
                .T_sigma
                .is_none_or(|T_sigma| (T_sigma / lag_in_use - 1.0).abs() <= LAG_CONFIRMED);
            if let (Some(T_sigma), Some(delayed)) = (id.T_sigma, id.delayed) {
                // the lag model and the tuning take the drive's identified torque lag, and
                // the delay of the command the reported torque showed (design §10.5)
                let _ = self.set_master_delays(delayed, T_sigma);
            }
            let J_1 = (1.0 - self.p.identify.bias) * id.J_1;
            let model = self.identified_model(J_1, id.Z, lag_confirmed);
            if self.retune(model).is_ok() {
                // the supervisor's stopping rates use the drive's inertia: the identified
                // one (never the fallback's design value)
                self.bs.set_J_1(J_1);
                self.J_1_full = J_1;
                self.fallback = Fallback::Full;
                self.suspended = Fallback::Full;
                self.wd.reset(self.out.m_1R);
            }
        }
        self.out.J_1_ident = self.id.result() as i32;
        self.out.J_1_id = self.id.last().map_or(0.0, |l| l.J_1);
        if stiff != self.id_stiff {
            self.id_stiff = stiff;
            self.follow_wanted_mode();
        }
        if self.id_torque && torque.is_none() {
            // the speed loop takes over at the torque the window ended with
            self.pi.reinit(self.out.m_1R, omega_R - u.omega_1, m_hat);
        }
        self.id_torque = torque.is_some();
        (omega_R, torque)
    }

    /// The design model after an identification of `J_1 / k_T` (in use: `J_1`) and of the
    /// string's impedance `Z` in the command's units (design §10.3): `Z / Z_geo` is the
    /// command's scale of the string torque, `1 / k_T`, and the string's parameters of the
    /// geometry's model (`c`, `J_2`, `d`) take the same scale, so that the whole model is in
    /// the command's units (its frequencies are unchanged). The scale is 1 when `Z` could not
    /// be fitted (it is the geometry's then) and when the torque lag identified in the same
    /// window differs from the one the window's torque model used (`lag_confirmed` false):
    /// the lag error biases the fitted `Z` (by 7 % for a 40 ms drive against a 10 ms model).
    /// After the auto-tuner has identified the frequencies (design §7.2) the model is the
    /// one they give with the new inertia, `c = J_1 Omega_01^2` (the frequencies are the
    /// physical ones; `c` from the old inertia would not be).
    fn identified_model(&self, J_1: f64, Z: f64, lag_confirmed: bool) -> TwoMass {
        let (w01, w02) = self.at.identified();
        if w01.is_some() || w02.is_some() {
            let m = TwoMass::from_frequencies(
                J_1,
                w01.unwrap_or_else(|| self.model.Omega_01()),
                w02.unwrap_or_else(|| self.model.Omega_02()),
            );
            if m.validate().is_ok() {
                return m;
            }
        }
        if !lag_confirmed {
            return TwoMass { J_1, ..self.model };
        }
        let scale = Z / self.id.Z_geo();
        let g = self.p.design_model();
        TwoMass {
            J_1,
            c: scale * g.c,
            J_2: scale * g.J_2,
            d: scale * g.d,
        }
    }

    /// Watchdog hook (design §10): while the full PI + torque-feedback design runs,
    /// a chattering command switches to the fallback tuning (the design for
    /// `fallback_ratio` times the inertia in use); if that chatters too, to the soft-speed
    /// PI (no torque feedback). Bumpless; an accepted identification restores the full
    /// design.
    pub(super) fn check_health(&mut self, m_1R: f64, M_max: f64) {
        let watched = self.p.watchdog
            && self.fallback != Fallback::SoftSpeed
            && (self.active == ControlMode::PiTorqueFeedback || self.stuck.stuck())
            && !self.at.running();
        if !watched {
            self.wd.reset(m_1R);
            return;
        }
        // a swing of a quarter of the limit; five of them within two tool-side periods
        // (at most 1.5 s, so that the fallback is in place within 2 s)
        let window = (4.0 * std::f64::consts::PI / self.model.Omega_02()).min(1.5);
        if self.wd.step(m_1R, 0.25 * M_max, window) {
            // the oscillation takes a few of its periods to die out under the new tuning
            self.wd.hold_off(m_1R, 2.0 * window);
            if self.fallback == Fallback::Full {
                let model = TwoMass {
                    J_1: self.p.fallback_ratio * self.model.J_1,
                    ..self.model
                };
                let J_1_full = self.model.J_1;
                if self.retune(model).is_ok() {
                    self.fallback = Fallback::Reduced;
                    self.J_1_full = J_1_full;
                }
            } else {
                // wanted_mode is the soft-speed PI from now on
                self.fallback = Fallback::SoftSpeed;
                self.follow_wanted_mode();
            }
        }
    }

    /// The tuning the PI should run: the stiff speed PI while the auto-tuner's experiment
    /// (a) asks for it (design §7.2), while the back-spin supervisor holds, releases or
    /// returns the string ([`Backspin::holds_stiff`], design §6), while the stuck-bit hold or
    /// the breakaway schedule runs (design §11.2, §11.7), the mode's tuning otherwise.
    pub(super) fn wanted_mode(&self) -> ControlMode {
        if self.drive == DRIVE_STIFF
            || self.bs.holds_stiff()
            || self.id_stiff
            || self.stuck.stuck()
            || self.breakaway.active()
        {
            ControlMode::StiffPi
        } else if self.fallback == Fallback::SoftSpeed {
            ControlMode::SoftSpeed
        } else {
            self.p.mode
        }
    }

    /// Switches to [`wanted_mode`](Self::wanted_mode) if another tuning runs, continuing
    /// from the command the present gains would give next for the last sample's inputs.
    pub(super) fn follow_wanted_mode(&mut self) {
        let want = self.wanted_mode();
        if want != self.active {
            let m_next = self
                .pi
                .output(self.last_e, self.last_m_hat)
                .clamp(-self.last_M_max, self.last_M_max);
            self.switch_mode(want, m_next, self.last_e, self.last_m_hat);
        }
    }

    /// Bumpless switch to the tuning of `mode`: the next output for error `e` and estimate
    /// `m_hat` equals `m_1R_now`. Stiff gains depend on `J_1` and `T_Sigma` only and the mode
    /// gains were accepted before, so neither can fail here; the old gains stay if they did.
    pub(super) fn switch_mode(&mut self, mode: ControlMode, m_1R_now: f64, e: f64, m_hat: f64) {
        if let Ok(gains) = mode_gains(&self.p, &self.model, mode) {
            if self.pi.switch_gains(gains, m_1R_now, e, m_hat).is_ok() {
                self.active = mode;
            }
        }
        self.report_design();
    }

    /// Auto-tuner outputs: state, and the identified frequencies of this run as soon as
    /// each is known (`c_hat`, `J_2_hat` from them by design §7.2); the design values otherwise.
    pub(super) fn report_autotune(&mut self) {
        self.out.autotune_state = self.at.state() as i32;
        let (w01, w02) = self.at.identified();
        if w01.is_some() || w02.is_some() {
            let m = TwoMass::from_frequencies(
                self.model.J_1,
                w01.unwrap_or_else(|| self.model.Omega_01()),
                w02.unwrap_or_else(|| self.model.Omega_02()),
            );
            let o = &mut self.out;
            o.Omega_01_hat = m.Omega_01();
            o.Omega_02_hat = m.Omega_02();
            o.c_hat = m.c;
            o.J_2_hat = m.J_2;
        } else {
            let m = self.model;
            let o = &mut self.out;
            o.Omega_01_hat = m.Omega_01();
            o.Omega_02_hat = m.Omega_02();
            o.c_hat = m.c;
            o.J_2_hat = m.J_2;
        }
    }
}
