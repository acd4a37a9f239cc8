//! A first-order lag `T dy/dt = K u - y` as an FMI 2.0 co-simulation FMU: the smallest complete
//! model of `fmi2-cs` (one state, five variables, a tunable parameter, a step that can be
//! discarded).
//!
//! The step is exact for an input held over the step (zero-order hold):
//! `y(t + h) = K u + (y(t) - K u) exp(-h / T)`.
#![allow(non_snake_case)]

use fmi2_cs::state_io::{StateReader, StateWriter};
use fmi2_cs::{
    Causality::*, DefaultExperiment, Fmi2Error, Fmi2Model, Fmi2Result, UnitDef, Variability::*,
    Variable as V,
};

/// The start value of every variable, declared once: the variable table below applies them.
pub const DEFAULT: Lag = Lag {
    u: 0.0,
    K: 1.0,
    T: 1.0,
    y_0: 0.0,
    y_max: 100.0,
    y: 0.0,
};

/// The model's fields: parameters, input and the one state (the output `y`).
#[derive(Clone, Debug, PartialEq)]
pub struct Lag {
    pub u: f64,
    pub K: f64,
    pub T: f64,
    pub y_0: f64,
    pub y_max: f64,
    pub y: f64,
}

#[rustfmt::skip]
static VARIABLES: &[V<Lag>] = &[
    V::real("u", "Input", Input, Continuous, |m: &Lag| m.u)
        .start_real(DEFAULT.u, |m: &mut Lag, v| m.u = v),
    V::real("y", "Output, the state of the lag", Output, Continuous, |m: &Lag| m.y),
    V::real("K", "Gain", Parameter, Fixed, |m: &Lag| m.K)
        .start_real(DEFAULT.K, |m: &mut Lag, v| m.K = v).range(-1e6, 1e6),
    V::real("T", "Time constant", Parameter, Fixed, |m: &Lag| m.T)
        .start_real(DEFAULT.T, |m: &mut Lag, v| m.T = v).range(1e-6, 1e6).unit("s", None),
    V::real("y_0", "Initial output", Parameter, Fixed, |m: &Lag| m.y_0)
        .start_real(DEFAULT.y_0, |m: &mut Lag, v| m.y_0 = v).range(-1e6, 1e6),
    V::real("y_max", "A step that would take |y| above y_max is discarded", Parameter, Tunable,
        |m: &Lag| m.y_max)
        .start_real(DEFAULT.y_max, |m: &mut Lag, v| m.y_max = v).range(0.0, f64::INFINITY),
];

static UNITS: &[UnitDef] = &[UnitDef {
    name: "s",
    kg: 0,
    m: 0,
    s: 1,
    rad: 0,
    factor: 1.0,
    display: &[],
}];

impl Fmi2Model for Lag {
    const MODEL_IDENTIFIER: &'static str = "FirstOrderLag";
    const MODEL_NAME: &'static str = "FirstOrderLag";
    const DESCRIPTION: &'static str = "First-order lag T dy/dt = K u - y";
    const VERSION: &'static str = env!("CARGO_PKG_VERSION");
    const STATE_VERSION: u32 = 1;

    fn variables() -> &'static [V<Self>] {
        VARIABLES
    }
    fn units() -> &'static [UnitDef] {
        UNITS
    }
    fn default_experiment() -> DefaultExperiment {
        DefaultExperiment {
            start_time: 0.0,
            stop_time: 5.0,
            step_size: 0.1,
        }
    }
    fn documentation() -> &'static str {
        "<h2>Equations</h2>\n<p><code>T dy/dt = K u - y</code>, <code>y(0) = y_0</code>; each \
         step is exact for the input held over the step: <code>y(t + h) = K u + (y(t) - K u) \
         exp(-h / T)</code>. A step that would take <code>|y|</code> above \
         <code>y_max</code> is discarded (fmi2Discard): the time stays, the master may restore \
         an FMU state and retry.</p>"
    }
    fn blank() -> Self {
        DEFAULT
    }
    fn initialize(&mut self) -> Fmi2Result {
        self.y = self.y_0;
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64) -> Fmi2Result {
        let target = self.K * self.u;
        let y = target + (self.y - target) * (-h / self.T).exp();
        if y.abs() > self.y_max {
            return Err(Fmi2Error::Discard(format!(
                "y would reach {y} beyond y_max = {}",
                self.y_max
            )));
        }
        self.y = y;
        Ok(())
    }
    fn write_state(&self, w: &mut StateWriter) {
        w.f64(self.y);
    }
    fn read_state(&mut self, r: &mut StateReader) -> Result<(), String> {
        self.y = r.finite()?;
        Ok(())
    }
}

fmi2_cs::export_fmi2!(Lag);
