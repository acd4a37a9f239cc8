//! DrillStringPlant FMU: the variable table of design §8 over [`crate::plant::Plant`].

use super::units::UNITS;
use crate::fmi2::{
    Causality::*, DefaultExperiment, Fmi2Model, Fmi2Result, UnitDef, Variability::*, Variable as V,
};
use crate::plant::{NaturalFrequencies, Plant, PlantOutputs, PlantParams};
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

const INF: f64 = f64::INFINITY;
const NO_DISPLAY: Option<&str> = None;
const RAD_S: (&str, Option<&str>) = ("rad/s", Some("rpm"));
const NM: (&str, Option<&str>) = ("N.m", Some("kN.m"));

macro_rules! count {
    ($name:literal, $desc:literal, $field:ident, $start:expr) => {
        V::integer($name, $desc, Parameter, Fixed, |m: &PlantFmu| {
            m.p.$field as i32
        })
        .start_integer($start, 1, 2000, |m: &mut PlantFmu, v| {
            m.p.$field = v as usize
        })
    };
}

macro_rules! output {
    ($name:literal, $desc:literal, $field:ident, $unit:expr) => {
        V::real($name, $desc, Output, Continuous, |m: &PlantFmu| {
            m.out.$field
        })
        .unit($unit.0, $unit.1)
    };
}

static VARIABLES: &[V<PlantFmu>] = variable_table!(PlantFmu;
[
    // inputs
    V::real(
        "m_1R",
        "Motor torque command",
        Input,
        Continuous,
        |m: &PlantFmu| m.m_1R,
    )
    .start_real(0.0, |m: &mut PlantFmu, v| m.m_1R = v)
    .range(-1e7, 1e7)
    .unit(NM.0, NM.1),
    V::real("WoB", "Weight on bit", Input, Continuous, |m: &PlantFmu| {
        m.WoB
    })
    .start_real(0.0, |m: &mut PlantFmu, v| m.WoB = v)
    .range(0.0, 500.0)
    .unit("t", NO_DISPLAY),
    // outputs
    output!("omega_1", "Motor (top-drive) speed", omega_1, RAD_S),
    output!("omega_2", "Bit (tool) speed", omega_2, RAD_S),
    output!("m", "String torque at the top", m, NM),
    output!(
        "m_1",
        "Motor torque the drive reports, after torque and braking-power limits (shaft torque k_T m_1)",
        m_1,
        NM
    ),
    output!("m_f2", "Bit friction torque", m_f2, NM),
    output!(
        "delta_alpha",
        "Total twist theta_1 - theta_2",
        delta_alpha,
        ("rad", NO_DISPLAY)
    ),
    output!("theta_1", "Motor angle", theta_1, ("rad", NO_DISPLAY)),
    output!("theta_2", "Bit angle", theta_2, ("rad", NO_DISPLAY)),
    output!(
        "P_1",
        "Motor shaft power k_T m_1 omega_1 (negative when braking)",
        P_1,
        ("W", NO_DISPLAY)
    ),
    V::boolean(
        "bit_stuck",
        "Bit held by static friction",
        Output,
        Discrete,
        |m: &PlantFmu| m.out.bit_stuck,
    ),
    // calculated parameters: lumped-chain eigenfrequencies (design §1.6)
    V::real(
        "Omega_01",
        "Motor-side natural frequency (bit fixed)",
        CalculatedParameter,
        Fixed,
        |m: &PlantFmu| m.nf.Omega_01,
    )
    .unit(RAD_S.0, RAD_S.1),
    V::real(
        "Omega_02",
        "Tool-side natural frequency (top fixed)",
        CalculatedParameter,
        Fixed,
        |m: &PlantFmu| m.nf.Omega_02,
    )
    .unit(RAD_S.0, RAD_S.1),
    V::real(
        "Omega_0",
        "Free-free natural frequency",
        CalculatedParameter,
        Fixed,
        |m: &PlantFmu| m.nf.Omega_0,
    )
    .unit(RAD_S.0, RAD_S.1),
];
// the rig parameters shared with the other FMU (super::rig_parameters)
rig;
[
    param!(
        PlantFmu,
        "M_max_drive",
        "Drive torque limit",
        M_max_drive,
        50e3,
        1e-3,
        INF,
        "N.m"
    ),
    param!(
        PlantFmu,
        "P_brake",
        "Converter braking-power limit",
        P_brake,
        150e3,
        1e-3,
        INF,
        "W"
    ),
    param!(
        PlantFmu,
        "k_T",
        "Torque-constant ratio: shaft torque over the commanded and reported torque m_1",
        k_T,
        1.0,
        0.1,
        10.0,
        "1"
    ),
    // discretization and damping (design §1.2, 1.5)
    count!("n_dp", "Number of drill-pipe elements", n_dp, 40),
    count!("n_hw", "Number of HWDP elements", n_hw, 4),
    count!("n_c", "Number of drill-collar elements", n_c, 4),
    param!(
        PlantFmu,
        "zeta_s",
        "Structural damping ratio of the first fixed-top mode",
        zeta_s,
        0.01,
        0.0,
        0.99,
        "1"
    ),
    param!(
        PlantFmu,
        "h_max",
        "Upper bound of the fixed internal integration step",
        h_max,
        1e-3,
        1e-6,
        0.1,
        "s"
    ),
    // bit friction (design §1.4)
    param!(
        PlantFmu,
        "mu_s",
        "Static friction coefficient",
        mu_s,
        0.8,
        0.0,
        10.0,
        "1"
    ),
    param!(
        PlantFmu,
        "mu_c",
        "Coulomb friction coefficient",
        mu_c,
        0.5,
        0.0,
        10.0,
        "1"
    ),
    param!(
        PlantFmu,
        "r_bit",
        "Effective bit radius",
        r_bit,
        0.108,
        1e-4,
        10.0,
        "m"
    ),
    param!(
        PlantFmu,
        "omega_str",
        "Stribeck velocity",
        omega_str,
        1.1,
        1e-6,
        INF,
        "rad/s"
    ),
    param!(
        PlantFmu,
        "omega_init",
        "Initial speed of the whole string",
        omega_init,
        0.0,
        -100.0,
        100.0,
        "rad/s"
    ),]);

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
    const VERSION: &'static str = env!("CARGO_PKG_VERSION");
    const GENERATION_TOOL: &'static str =
        concat!(env!("CARGO_PKG_NAME"), " ", env!("CARGO_PKG_VERSION"));
    const STATE_VERSION: u32 = 1;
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
