//! In-process closed loop of the two FMU models (no C API): the plant and controller models of
//! `drillstring::fmus` stepped by a Gauss-Seidel or Jacobi master, as the Python masters
//! connect the packaged FMUs (controller `m_1R` -> plant; plant `omega_1`, `m_1` -> controller;
//! the exchange of `coupling`, shared with the loop over the C functions). Used by the
//! robustness tests and experiments; records every communication point. The health metrics of a
//! settled window are in [`Health`].

use crate::coupling::{self, Operator, Pair, Scheme};
use drillstring::control::controller::{ControllerInputs, ControllerOutputs, ControllerParams};
use drillstring::fmi2::Fmi2Model;
use drillstring::fmus::controller::ControllerFmu;
use drillstring::fmus::plant::PlantFmu;
use drillstring::plant::{PlantOutputs, PlantParams};

/// One recorded communication point.
#[derive(Clone, Copy, Debug)]
pub struct Point {
    pub t: f64,
    pub plant: PlantOutputs,
    pub ctrl: ControllerOutputs,
}

/// A closed loop of the two models.
pub struct ClosedLoop {
    pub plant: PlantFmu,
    pub ctrl: ControllerFmu,
    pub t: f64,
    pub h: f64,
    pub scheme: Scheme,
    /// RMS of white noise added to the controller's speed measurement (rad/s)
    pub omega_noise: f64,
    /// the controller's `m_1` input is left at 0 (the drive's torque not connected)
    pub disconnect_m_1: bool,
    /// RMS of white noise added to the controller's weight reading (t; the plant gets the
    /// operator's weight)
    pub WoB_noise: f64,
    /// which of the driller's signals reach the controller
    pub wiring: Wiring,
    rng: u64,
}

/// The driller's signals wired to the controller beside the motor speed and torque (design
/// §11.8): an unwired `bit_on_bottom` reads false, an unwired `WoB` reads 0 t.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Wiring {
    pub bit_on_bottom: bool,
    pub WoB: bool,
}

impl Wiring {
    /// Every input wired.
    pub const ALL: Wiring = Wiring {
        bit_on_bottom: true,
        WoB: true,
    };
    /// Speed and torque only.
    pub const SPEED_TORQUE: Wiring = Wiring {
        bit_on_bottom: false,
        WoB: false,
    };
}

/// A standard normal deviate from a 64-bit LCG (Box-Muller), deterministic per seed.
fn gauss(state: &mut u64) -> f64 {
    let mut u = || {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let (a, b) = (u(), u());
    (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
}

impl ClosedLoop {
    /// Both models initialized with these parameters (the controller's `J_2`/`c` overrides
    /// as in `p.J_2`/`p.c`).
    pub fn new(
        plant: &PlantParams,
        ctrl: &ControllerParams,
        h: f64,
        scheme: Scheme,
    ) -> Result<Self, String> {
        let mut pf = PlantFmu::blank();
        pf.p = *plant;
        pf.initialize()?;
        let mut cf = ControllerFmu::blank();
        cf.p = ctrl.clone();
        cf.J_2_override = ctrl.J_2.unwrap_or(0.0);
        cf.c_override = ctrl.c.unwrap_or(0.0);
        cf.initialize()?;
        Ok(ClosedLoop {
            plant: pf,
            ctrl: cf,
            t: 0.0,
            h,
            scheme,
            omega_noise: 0.0,
            disconnect_m_1: false,
            WoB_noise: 0.0,
            wiring: Wiring::ALL,
            rng: 0x2011,
        })
    }

    pub fn plant_outputs(&self) -> PlantOutputs {
        self.plant.outputs()
    }

    pub fn ctrl_outputs(&self) -> ControllerOutputs {
        *self.ctrl.outputs()
    }

    /// One communication step with the operator's inputs at `t`.
    pub fn step(&mut self, op: &Operator) -> Result<(), String> {
        let noise = if self.omega_noise > 0.0 {
            self.omega_noise * gauss(&mut self.rng)
        } else {
            0.0
        };
        let WoB_noise = if self.WoB_noise > 0.0 {
            self.WoB_noise * gauss(&mut self.rng)
        } else {
            0.0
        };
        let disconnect_m_1 = self.disconnect_m_1;
        let (scheme, t, h, wiring) = (self.scheme, self.t, self.h, self.wiring);
        let op = Operator {
            bit_on_bottom: op.bit_on_bottom && wiring.bit_on_bottom,
            ..*op
        };
        coupling::exchange(self, scheme, t, h, &op, |omega_1, m_1, WoB| {
            let m_1 = if disconnect_m_1 { 0.0 } else { m_1 };
            let WoB = if wiring.WoB { WoB + WoB_noise } else { 0.0 };
            (omega_1 + noise, m_1, WoB)
        })?;
        self.t += self.h;
        Ok(())
    }

    /// Runs until `t_end` with the operator `op(t, controller outputs)`, recording every
    /// `every`-th communication point (the first one included).
    pub fn run(
        &mut self,
        t_end: f64,
        every: usize,
        mut op: impl FnMut(f64, &ControllerOutputs) -> Operator,
    ) -> Result<Vec<Point>, String> {
        let n = ((t_end - self.t) / self.h).round() as usize;
        let mut rec = Vec::with_capacity(n / every.max(1) + 1);
        for k in 0..n {
            let o = op(self.t, self.ctrl.outputs());
            if k % every.max(1) == 0 {
                rec.push(Point {
                    t: self.t,
                    plant: self.plant.outputs(),
                    ctrl: *self.ctrl.outputs(),
                });
            }
            self.step(&o)?;
        }
        Ok(rec)
    }
}

impl Pair for ClosedLoop {
    fn feedback(&mut self) -> Result<(f64, f64), String> {
        let y = self.plant.outputs();
        Ok((y.omega_1, y.m_1))
    }
    fn set_controller_inputs(&mut self, u: &ControllerInputs) -> Result<(), String> {
        self.ctrl.u = *u;
        Ok(())
    }
    fn command(&mut self) -> Result<f64, String> {
        Ok(self.ctrl.outputs().m_1R)
    }
    fn set_plant_inputs(&mut self, m_1R: f64, WoB: f64) -> Result<(), String> {
        self.plant.m_1R = m_1R;
        self.plant.WoB = WoB;
        Ok(())
    }
    fn step_controller(&mut self, t: f64, h: f64) -> Result<(), String> {
        Ok(self.ctrl.do_step(t, h)?)
    }
    fn step_plant(&mut self, t: f64, h: f64) -> Result<(), String> {
        Ok(self.plant.do_step(t, h)?)
    }
}

/// Health of a settled window: the stick-slip severity of the bit speed, the mean bit speed
/// against the reference, the peak-to-peak of the torque command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Health {
    /// `(max omega_2 - min omega_2) / (2 mean omega_2)`
    pub SSS: f64,
    /// mean bit speed over the reference, minus 1
    pub speed_error: f64,
    /// peak-to-peak of `m_1R` (N.m)
    pub m_1R_p2p: f64,
}

/// Largest torque-command peak-to-peak of a healthy settled window (N.m).
pub const HEALTHY_M_1R_P2P: f64 = 20e3;

impl Health {
    /// Over the points with `from <= t <= to`, against the speed reference `omega_ref`.
    pub fn of(rec: &[Point], from: f64, to: f64, omega_ref: f64) -> Health {
        let w: Vec<&Point> = rec.iter().filter(|p| p.t >= from && p.t <= to).collect();
        let (mut lo, mut hi, mut sum) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
        let (mut mlo, mut mhi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in &w {
            lo = lo.min(p.plant.omega_2);
            hi = hi.max(p.plant.omega_2);
            sum += p.plant.omega_2;
            mlo = mlo.min(p.ctrl.m_1R);
            mhi = mhi.max(p.ctrl.m_1R);
        }
        let mean = sum / w.len().max(1) as f64;
        Health {
            SSS: (hi - lo) / (2.0 * mean),
            speed_error: mean / omega_ref - 1.0,
            m_1R_p2p: mhi - mlo,
        }
    }

    /// SSS < 0.1, mean bit speed within 5 %, command peak-to-peak below 20 kN.m.
    pub fn stick_slip_free(&self) -> bool {
        self.SSS < 0.1 && self.speed_error.abs() <= 0.05 && self.m_1R_p2p < HEALTHY_M_1R_P2P
    }
}

/// Start-up as a driller does it: the string at rest with the bit off bottom; the speed
/// reference `omega` from `t = 1 s`; the bit on bottom at `t = 10 s` and the weight ramped from
/// 0 to `WoB` over 20 s from `t = 12 s`.
pub fn startup_operator(omega: f64, WoB: f64) -> impl FnMut(f64, &ControllerOutputs) -> Operator {
    move |t, _| Operator {
        omega_R_op: if t < 1.0 { 0.0 } else { omega },
        WoB: WoB * ((t - 12.0) / 20.0).clamp(0.0, 1.0),
        bit_on_bottom: t >= 10.0,
        ..Operator::default()
    }
}

/// The S2 drilling protocol on a rig: the string turning at `omega` with the bit on bottom
/// from `t = 0`, the weight ramped from 0 to `WoB` (t) over `t = 5..25 s`, 70 s recorded at
/// every controller sample.
pub fn s2_record(
    plant: &PlantParams,
    ctrl: &ControllerParams,
    omega: f64,
    WoB: f64,
) -> Result<Vec<Point>, String> {
    s2_record_coupled(plant, ctrl, omega, WoB, ctrl.T, Scheme::GaussSeidel)
}

/// [`s2_record`] under a master of communication step `h` and exchange `scheme`, recorded at
/// every communication point.
pub fn s2_record_coupled(
    plant: &PlantParams,
    ctrl: &ControllerParams,
    omega: f64,
    WoB: f64,
    h: f64,
    scheme: Scheme,
) -> Result<Vec<Point>, String> {
    s2_loop(plant, ctrl, omega, h, scheme)?.run(70.0, 1, |t, _| s2_operator(omega, WoB, t))
}

/// [`s2_record`] with only the driller's signals of `wiring` reaching the controller.
pub fn s2_record_wired(
    plant: &PlantParams,
    ctrl: &ControllerParams,
    omega: f64,
    WoB: f64,
    wiring: Wiring,
) -> Result<Vec<Point>, String> {
    let mut cl = s2_loop(plant, ctrl, omega, ctrl.T, Scheme::GaussSeidel)?;
    cl.wiring = wiring;
    cl.run(70.0, 1, |t, _| s2_operator(omega, WoB, t))
}

/// The largest final WoB (t) of [`s2_record_wired`] that is stick-slip-free over `50..70 s`,
/// by bisection on `[0, WoB_max]` to `tol` (t); `WoB_max` when even that is stick-slip-free.
pub fn s2_envelope_wired(
    plant: &PlantParams,
    ctrl: &ControllerParams,
    omega: f64,
    WoB_max: f64,
    tol: f64,
    wiring: Wiring,
) -> Result<f64, String> {
    let ok = |wob_t: f64| -> Result<bool, String> {
        let rec = s2_record_wired(plant, ctrl, omega, wob_t, wiring)?;
        Ok(Health::of(&rec, 50.0, 70.0, omega).stick_slip_free())
    };
    if ok(WoB_max)? {
        return Ok(WoB_max);
    }
    largest_passing(0.0, WoB_max, tol, ok)
}

/// The closed loop of the S2 protocols: the string turning at `omega` from the start.
fn s2_loop(
    plant: &PlantParams,
    ctrl: &ControllerParams,
    omega: f64,
    h: f64,
    scheme: Scheme,
) -> Result<ClosedLoop, String> {
    let p = PlantParams {
        omega_init: omega,
        ..*plant
    };
    ClosedLoop::new(&p, ctrl, h, scheme)
}

/// The S2 driller at `t` (s since the protocol started): the string turning at `omega`, the bit
/// on bottom, the weight ramped from 0 to `WoB` (t) over `5..25 s`.
fn s2_operator(omega: f64, WoB: f64, t: f64) -> Operator {
    Operator {
        omega_R_op: omega,
        WoB: WoB * ((t - 5.0) / 20.0).clamp(0.0, 1.0),
        bit_on_bottom: true,
        ..Operator::default()
    }
}

/// The S2 protocol on the next stand (design §11.6): [`s2_record`]'s protocol drilling on
/// for 150 s, the bit lifted off bottom (WoB 0) for 20 s with the string turning, then the
/// S2 protocol again (bit on bottom, the weight ramped over 5..25 s of it), recorded at every
/// controller sample with the times of the second S2 (0..70 s). The controller carries what
/// it learned on the first stand (the bit torque per weight of the feedforward); its weight
/// reading has white noise of RMS `WoB_noise` (t).
pub fn s2_record_next_stand(
    plant: &PlantParams,
    ctrl: &ControllerParams,
    omega: f64,
    WoB: f64,
    WoB_noise: f64,
) -> Result<Vec<Point>, String> {
    let mut cl = s2_loop(plant, ctrl, omega, ctrl.T, Scheme::GaussSeidel)?;
    cl.WoB_noise = WoB_noise;
    let (t_lift, t_2) = (150.0, 170.0);
    cl.run(t_2, usize::MAX, |t, _| {
        let drilling = s2_operator(omega, WoB, t);
        if t < t_lift {
            drilling
        } else {
            Operator {
                WoB: 0.0,
                bit_on_bottom: false,
                ..drilling
            }
        }
    })?;
    let rec = cl.run(t_2 + 70.0, 1, |t, _| s2_operator(omega, WoB, t - t_2))?;
    Ok(rec
        .into_iter()
        .map(|p| Point { t: p.t - t_2, ..p })
        .collect())
}

/// [`s2_record`]'s health over the settled window `50..70 s` and the IAE of the motor speed
/// against `omega` (rad) over the whole run.
pub fn s2_drilling(
    plant: &PlantParams,
    ctrl: &ControllerParams,
    omega: f64,
    WoB: f64,
) -> Result<(Health, f64), String> {
    let rec = s2_record(plant, ctrl, omega, WoB)?;
    let iae = rec
        .iter()
        .map(|p| (p.plant.omega_1 - omega).abs() * ctrl.T)
        .sum();
    Ok((Health::of(&rec, 50.0, 70.0, omega), iae))
}

/// The largest final WoB (t) of [`s2_drilling`] that is stick-slip-free (health criterion, the
/// envelope of [`s2_envelope_wired`] with every input wired),
/// by bisection on `[0, WoB_max]` to `tol` (t); `WoB_max` when even that is stick-slip-free.
pub fn s2_envelope(
    plant: &PlantParams,
    ctrl: &ControllerParams,
    omega: f64,
    WoB_max: f64,
    tol: f64,
) -> Result<f64, String> {
    s2_envelope_wired(plant, ctrl, omega, WoB_max, tol, Wiring::ALL)
}

/// Bisection on `[lo, hi]` to `tol` for the largest value that passes `ok`, assuming `lo`
/// passes and `hi` fails (an envelope search); returns the last passing probe, or `lo`.
pub fn largest_passing<E>(
    mut lo: f64,
    mut hi: f64,
    tol: f64,
    mut ok: impl FnMut(f64) -> Result<bool, E>,
) -> Result<f64, E> {
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        if ok(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(lo)
}
