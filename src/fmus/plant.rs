//! DrillStringPlant FMU: the variable table of design §8 over [`crate::plant::Plant`].

use super::units::UNITS;
use super::{INF, NM, RAD_S};
use crate::fmi2::{
    Causality::*, DefaultExperiment, Fmi2Model, Fmi2Result, UnitDef, Variability::*, Variable as V,
};
use crate::plant::{DampingModel, NaturalFrequencies, Plant, PlantOutputs, PlantParams};
use crate::state_io::{StateReader, StateWriter};

#[derive(Clone)]
pub struct PlantFmu {
    pub p: PlantParams,
    /// input: motor torque command (N.m)
    pub m_1R: f64,
    /// input: weight on bit (t)
    pub WoB: f64,
    plant: Option<Plant>,
    out: PlantOutputs,
    nf: NaturalFrequencies,
}

impl PlantFmu {
    /// The outputs after the last step (at rest before initialization).
    pub fn outputs(&self) -> PlantOutputs {
        self.out
    }
}

/// Row `input(name, field, start, min, max, unit, description)`: a continuous Real input at
/// `m.<field>` (the plant takes its inputs from the master; no default struct holds them).
macro_rules! input {
    ($M:ty, $D:expr; $name:literal, $f:ident, $start:expr, $lo:expr, $hi:expr, $unit:tt, $desc:literal) => {
        V::real($name, $desc, Input, Continuous, |m: &$M| m.$f)
            .start_real($start, |m: &mut $M, v| m.$f = v)
            .range($lo, $hi)
            .unit(unit!($unit).0, unit!($unit).1)
    };
}

/// Row `output(name, field, unit, description)`: a continuous Real output at `m.out.<field>`.
macro_rules! output {
    ($M:ty, $D:expr; $name:literal, $f:ident, $unit:tt, $desc:literal) => {
        V::real($name, $desc, Output, Continuous, |m: &$M| m.out.$f)
            .unit(unit!($unit).0, unit!($unit).1)
    };
}

/// Row `bool_output(name, field, description)`: a discrete Boolean output at `m.out.<field>`.
macro_rules! bool_output {
    ($M:ty, $D:expr; $name:literal, $f:ident, $desc:literal) => {
        V::boolean($name, $desc, Output, Discrete, |m: &$M| m.out.$f)
    };
}

/// Row `calculated(name, field, unit, description)`: a calculated parameter at `m.nf.<field>`.
macro_rules! calculated {
    ($M:ty, $D:expr; $name:literal, $f:ident, $unit:tt, $desc:literal) => {
        V::real($name, $desc, CalculatedParameter, Fixed, |m: &$M| m.nf.$f)
            .unit(unit!($unit).0, unit!($unit).1)
    };
}

/// Row `count(name, field, min, max, description)`: a fixed Integer parameter at `m.p.<field>`
/// (an element count), start value `$D.<field>`.
macro_rules! count {
    ($M:ty, $D:expr; $name:literal, $f:ident, $lo:expr, $hi:expr, $desc:literal) => {
        V::integer($name, $desc, Parameter, Fixed, |m: &$M| m.p.$f as i32).start_integer(
            $D.$f as i32,
            $lo,
            $hi,
            |m: &mut $M, v| m.p.$f = v as usize,
        )
    };
}

/// Row `damping(name, field, min, max, description)`: the fixed Integer parameter of the
/// [`DampingModel`] at `m.p.<field>`, start value `$D.<field>`. (The layer refuses a code
/// outside `[min, max]` before the setter; the setter's fallback is never reached.)
macro_rules! damping {
    ($M:ty, $D:expr; $name:literal, $f:ident, $lo:expr, $hi:expr, $desc:literal) => {
        V::integer($name, $desc, Parameter, Fixed, |m: &$M| m.p.$f.code()).start_integer(
            $D.$f.code(),
            $lo,
            $hi,
            |m: &mut $M, v| {
                m.p.$f =
                    DampingModel::from_code(v.into()).unwrap_or(DampingModel::StiffnessProportional)
            },
        )
    };
}

#[rustfmt::skip]
static VARIABLES: &[V<PlantFmu>] = variable_table!(PlantFmu, PlantParams::DEFAULT;
[
    // inputs
    //           name           field        start min     max    unit     description
    input(       "m_1R",        m_1R,        0.0,  -1e7,   1e7,   NM,      "Motor torque command"),
    input(       "WoB",         WoB,         0.0,  0.0,    500.0, "t",     "Weight on bit"),
    // outputs
    //           name           field                             unit     description
    output(      "omega_1",     omega_1,                          RAD_S,   "Motor (top-drive) speed"),
    output(      "omega_2",     omega_2,                          RAD_S,   "Bit (tool) speed"),
    output(      "m",           m,                                NM,      "String torque at the top"),
    output(      "m_1",         m_1,                              NM,      "Motor torque the drive reports, after torque and braking-power limits (shaft torque k_T m_1)"),
    output(      "m_f2",        m_f2,                             NM,      "Bit friction torque"),
    output(      "delta_alpha", delta_alpha,                      "rad",   "Total twist theta_1 - theta_2"),
    output(      "theta_1",     theta_1,                          "rad",   "Motor angle"),
    output(      "theta_2",     theta_2,                          "rad",   "Bit angle"),
    output(      "P_1",         P_1,                              "W",     "Motor shaft power k_T m_1 omega_1 (negative when braking)"),
    bool_output( "bit_stuck",   bit_stuck,                                 "Bit held by static friction"),
    // calculated parameters: lumped-chain eigenfrequencies (design §1.6)
    calculated(  "Omega_01",    Omega_01,                         RAD_S,   "Motor-side natural frequency (bit fixed)"),
    calculated(  "Omega_02",    Omega_02,                         RAD_S,   "Tool-side natural frequency (top fixed)"),
    calculated(  "Omega_0",     Omega_0,                          RAD_S,   "Free-free natural frequency"),
];
// the rig parameters shared with the other FMU (super::variable_table)
rig;
[
    // top drive (design §1.3); the start values are those of PlantParams::DEFAULT
    //           name           field              min     max    unit     description
    param(       "M_max_drive", M_max_drive,       1e-3,   INF,   "N.m",   "Drive torque limit"),
    param(       "P_brake",     P_brake,           1e-3,   INF,   "W",     "Converter braking-power limit"),
    param(       "k_T",         k_T,               0.1,    10.0,  "1",     "Torque-constant ratio: shaft torque over the commanded and reported torque m_1"),
    // discretization and damping (design §1.2, 1.5)
    count(       "n_dp",        n_dp,              1,      2000,           "Number of drill-pipe elements"),
    count(       "n_hw",        n_hw,              1,      2000,           "Number of HWDP elements"),
    count(       "n_c",         n_c,               1,      2000,           "Number of drill-collar elements"),
    param(       "zeta_s",      zeta_s,            0.0,    0.99,  "1",     "Stiffness-proportional damping ratio of the first fixed-top mode (damping_model 0 and 3)"),
    param(       "h_max",       h_max,             1e-6,   0.1,   "s",     "Upper bound of the fixed internal integration step"),
    // bit friction (design §1.4)
    param(       "mu_s",        mu_s,              0.0,    10.0,  "1",     "Static friction coefficient"),
    param(       "mu_c",        mu_c,              0.0,    10.0,  "1",     "Coulomb friction coefficient"),
    param(       "r_bit",       r_bit,             1e-4,   10.0,  "m",     "Effective bit radius"),
    param(       "omega_str",   omega_str,         1e-6,   INF,   "rad/s", "Stribeck velocity"),
    param(       "omega_init",  omega_init,        -100.0, 100.0, "rad/s", "Initial speed of the whole string"),
    // damping models (design §1.2), wall contact and off-bottom torque (design §1.7)
    damping(     "damping_model", damping_model,   0,      3,              "Damping model: 0 stiffness-proportional (zeta_s), 1 constant modal (zeta_modal), 2 mass-proportional drag (zeta_mass), 3 Rayleigh (zeta_s + zeta_mass)"),
    param(       "zeta_modal",  zeta_modal,        0.0,    0.99,  "1",     "Damping ratio of every flexible free-free mode (damping_model 1)"),
    param(       "zeta_mass",   zeta_mass,         0.0,    0.99,  "1",     "Mass-proportional damping ratio of the first fixed-top mode (damping_model 2 and 3)"),
    param(       "mu_wall",     mu_wall,           0.0,    10.0,  "1",     "Sliding friction coefficient of the string on the borehole wall"),
    param(       "mu_wall_s",   mu_wall_s,         0.0,    10.0,  "1",     "Static friction coefficient of the string on the borehole wall (>= mu_wall)"),
    param(       "w_side",      w_side,            0.0,    1e6,   "N/m",   "Side force of the string on the wall per length (0: vertical, no wall contact)"),
    param(       "c_off",       c_off,             0.0,    INF,   "N.m.s/rad", "Viscous off-bottom torque of the whole string per unit speed"),
]);

const ZERO_OUT: PlantOutputs = PlantOutputs {
    omega_1: 0.0,
    omega_2: 0.0,
    m: 0.0,
    m_1: 0.0,
    m_f2: 0.0,
    delta_alpha: 0.0,
    theta_1: 0.0,
    theta_2: 0.0,
    P_1: 0.0,
    bit_stuck: false,
};

impl Fmi2Model for PlantFmu {
    const MODEL_IDENTIFIER: &'static str = "DrillStringPlant";
    const MODEL_NAME: &'static str = "DrillStringPlant";
    const DESCRIPTION: &'static str = "Distributed (lumped-chain) drill string with top drive, \
        torque and braking-power limits, and stick-slip bit friction";
    const STATE_VERSION: u32 = 1;
    common_model_items!();

    fn documentation() -> &'static str {
        include_str!("plant.html")
    }
    fn blank() -> Self {
        PlantFmu {
            p: PlantParams::default(),
            m_1R: 0.0,
            WoB: 0.0,
            plant: None,
            out: ZERO_OUT,
            nf: NaturalFrequencies {
                Omega_01: 0.0,
                Omega_02: 0.0,
                Omega_0: 0.0,
            },
        }
    }
    fn initialize(&mut self) -> Fmi2Result {
        let mut plant = Plant::new(&self.p)?;
        plant.set_inputs(self.m_1R, self.WoB);
        // the outputs at the start time: the bit friction of the initial state too
        plant.settle_friction();
        self.out = plant.outputs();
        self.nf = plant.natural_frequencies();
        self.plant = Some(plant);
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64) -> Fmi2Result {
        let plant = self.plant.as_mut().ok_or("plant not initialized")?;
        plant.set_inputs(self.m_1R, self.WoB);
        plant.advance(h);
        self.out = plant.outputs();
        Ok(())
    }
    fn write_state(&self, w: &mut StateWriter) {
        w.bool(self.plant.is_some());
        if let Some(p) = &self.plant {
            p.write_state(w);
        }
    }
    fn read_state(&mut self, r: &mut StateReader) -> Result<(), String> {
        if r.bool()? {
            let mut plant = Plant::new(&self.p)?;
            plant.read_state(r)?;
            self.out = plant.outputs();
            self.nf = plant.natural_frequencies();
            self.plant = Some(plant);
        } else {
            self.plant = None;
            self.out = ZERO_OUT;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi2::model::Kind;
    use crate::plant::Damping;

    fn set(m: &mut PlantFmu, name: &str, v: f64) {
        let var = VARIABLES.iter().find(|v| v.name == name).expect(name);
        match var.kind {
            Kind::Real { set: Some(s), .. } => s(m, v),
            Kind::Integer { set: Some(s), .. } => s(m, v as i32),
            _ => panic!("{name} is not a settable Real or Integer"),
        }
    }

    /// The damping and wall parameters (design §1.2, 1.7) set through the variable table reach
    /// the plant's parameters, and they come after the variables that existed before them
    /// (whose value references are their positions: unchanged).
    #[test]
    fn damping_and_wall_parameters_reach_the_plant() {
        let mut m = PlantFmu::blank();
        let new = [
            ("damping_model", 3.0),
            ("zeta_modal", 0.03),
            ("zeta_mass", 0.02),
            ("mu_wall", 0.2),
            ("mu_wall_s", 0.4),
            ("w_side", 120.0),
            ("c_off", 50.0),
        ];
        for (name, v) in new {
            set(&mut m, name, v);
        }
        set(&mut m, "zeta_s", 0.004);
        assert_eq!(
            m.p.damping(),
            Damping::Rayleigh {
                zeta_s: 0.004,
                zeta_mass: 0.02
            }
        );
        let p = m.p;
        assert_eq!(
            (p.zeta_modal, p.mu_wall, p.mu_wall_s, p.w_side, p.c_off),
            (0.03, 0.2, 0.4, 120.0, 50.0)
        );
        m.initialize().unwrap();
        assert!(m.plant.as_ref().unwrap().alpha() > 0.0);
        let names: Vec<&str> = VARIABLES.iter().map(|v| v.name).collect();
        let tail: Vec<&str> = new.iter().map(|(n, _)| *n).collect();
        assert_eq!(names[names.len() - tail.len()..], tail[..]);
    }
}
