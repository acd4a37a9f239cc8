//! The one exchange of a communication step, shared by the in-process loop of the FMU models
//! ([`ClosedLoop`](crate::ClosedLoop)) and the loop over the C functions
//! ([`CApiLoop`](crate::CApiLoop)): the controller measures the plant's `omega_1` and `m_1`
//! (through `measure`: noise, a disconnected torque), the plant gets the controller's `m_1R`
//! and the driller's `WoB`, both step in the order of the [`Scheme`].

use drillstring::control::controller::ControllerInputs;

/// The operator's inputs at one communication point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Operator {
    pub omega_R_op: f64,
    pub WoB: f64,
    pub M_max_op: f64,
    pub bit_on_bottom: bool,
    pub autotune: bool,
}

impl Default for Operator {
    fn default() -> Self {
        Operator {
            omega_R_op: 0.0,
            WoB: 0.0,
            M_max_op: 50e3,
            bit_on_bottom: false,
            autotune: false,
        }
    }
}

/// Exchange order of the master.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scheme {
    /// the controller steps first, the plant then steps with its fresh `m_1R`
    GaussSeidel,
    /// both step from the values exchanged at `t` (the command arrives one step later)
    Jacobi,
}

/// The two FMUs of a closed loop as the exchange sees them.
pub(crate) trait Pair {
    /// The plant's outputs the controller measures: `(omega_1, m_1)`.
    fn feedback(&mut self) -> Result<(f64, f64), String>;
    fn set_controller_inputs(&mut self, u: &ControllerInputs) -> Result<(), String>;
    /// The controller's torque command `m_1R`.
    fn command(&mut self) -> Result<f64, String>;
    fn set_plant_inputs(&mut self, m_1R: f64, WoB: f64) -> Result<(), String>;
    fn step_controller(&mut self, t: f64, h: f64) -> Result<(), String>;
    fn step_plant(&mut self, t: f64, h: f64) -> Result<(), String>;
}

/// One communication step `[t, t + h]` of `pair` with the operator's inputs `op`.
pub(crate) fn exchange(
    pair: &mut impl Pair,
    scheme: Scheme,
    t: f64,
    h: f64,
    op: &Operator,
    measure: impl FnOnce(f64, f64, f64) -> (f64, f64, f64),
) -> Result<(), String> {
    let (omega_1, m_1) = pair.feedback()?;
    // what the controller reads: the plant's speed and torque, the operator's weight
    let (omega_1, m_1, WoB_read) = measure(omega_1, m_1, op.WoB);
    pair.set_controller_inputs(&ControllerInputs {
        omega_R_op: op.omega_R_op,
        omega_1,
        m_1,
        M_max_op: op.M_max_op,
        autotune: op.autotune,
        bit_on_bottom: op.bit_on_bottom,
        WoB: WoB_read,
        ..ControllerInputs::DEFAULT
    })?;
    match scheme {
        Scheme::GaussSeidel => {
            pair.step_controller(t, h)?;
            let m_1R = pair.command()?;
            pair.set_plant_inputs(m_1R, op.WoB)?;
            pair.step_plant(t, h)?;
        }
        Scheme::Jacobi => {
            let m_1R = pair.command()?;
            pair.set_plant_inputs(m_1R, op.WoB)?;
            pair.step_controller(t, h)?;
            pair.step_plant(t, h)?;
        }
    }
    Ok(())
}
