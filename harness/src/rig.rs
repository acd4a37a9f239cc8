//! The plant and controller blocks in one loop, without the FMU wrappers.

use crate::coupling::{Operator, Scheme};
use drillstring::control::controller::{
    ControlMode, Controller, ControllerInputs, ControllerOutputs, ControllerParams,
};
use drillstring::geometry::{Geometry, Section};
use drillstring::plant::friction::{friction_levels, slip_magnitude};
use drillstring::plant::{Damping, Plant, PlantOutputs, PlantParams};

/// Plant and controller of one rig, stepped at the controller's sample time `h`.
///
/// With [`Scheme::Jacobi`] (the fmpy master's exchange): at every sample the plant takes the
/// command `m_1R` of the previous sample and the operator's WoB, the controller samples the
/// plant's outputs, then the plant advances by `h`. With [`Scheme::GaussSeidel`] the plant
/// advances with the command of the same sample.
#[derive(Clone)]
pub struct Rig {
    pub plant: Plant,
    pub ctrl: Controller,
    pub scheme: Scheme,
    /// communication step = the controller's sample time (s)
    pub h: f64,
    /// the command the plant holds over the next step (N.m)
    pub m_1R: f64,
}

impl Rig {
    /// Both blocks built from their parameters, the plant at rest with no command.
    pub fn new(pp: &PlantParams, cp: &ControllerParams, scheme: Scheme) -> Result<Self, String> {
        Ok(Rig {
            plant: Plant::new(pp)?,
            ctrl: Controller::new(cp)?,
            scheme,
            h: cp.T,
            m_1R: 0.0,
        })
    }

    /// The plant's damping model (design §1.2): chosen in the plant's parameters,
    /// `Rig::new(&pp.with_damping(Damping::Modal(0.01)), &cp, scheme)`.
    pub fn damping(&self) -> Damping {
        self.plant.params().damping()
    }

    /// What the controller samples: the plant's motor speed and drive torque, the operator's
    /// values.
    pub fn controller_inputs(y: &PlantOutputs, op: &Operator) -> ControllerInputs {
        ControllerInputs {
            omega_R_op: op.omega_R_op,
            omega_1: y.omega_1,
            m_1: y.m_1,
            M_max_op: op.M_max_op,
            bit_on_bottom: op.bit_on_bottom,
            autotune: op.autotune,
            WoB: op.WoB,
            ..ControllerInputs::DEFAULT
        }
    }

    /// One sample with the operator's inputs: returns the plant's outputs the controller
    /// sampled and the controller's outputs; the plant has advanced by `h` afterwards.
    pub fn step(&mut self, op: &Operator) -> (PlantOutputs, ControllerOutputs) {
        if self.scheme == Scheme::Jacobi {
            self.plant.set_inputs(self.m_1R, op.WoB);
        }
        let y = self.plant.outputs();
        let o = *self.ctrl.sample(&Rig::controller_inputs(&y, op));
        self.m_1R = o.m_1R;
        if self.scheme == Scheme::GaussSeidel {
            self.plant.set_inputs(self.m_1R, op.WoB);
        }
        self.plant.advance(self.h);
        (y, o)
    }
}

/// What a speed step off bottom does to the torque estimate: the largest command change per
/// sample and the largest error of `m_hat` against the plant's string torque (N.m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepEstimate {
    pub command_step: f64,
    pub m_hat_error: f64,
}

impl Rig {
    /// Turning off bottom at `omega_R` until `t_step`, then at `1.1 omega_R` for one second:
    /// the [`StepEstimate`] over that second.
    pub fn speed_step_estimate(&mut self, omega_R: f64, t_step: f64) -> StepEstimate {
        let mut e = StepEstimate {
            command_step: 0.0,
            m_hat_error: 0.0,
        };
        let mut last = 0.0;
        for k in 0..((t_step + 1.0) / self.h) as usize {
            let t = k as f64 * self.h;
            let w = if t < t_step { omega_R } else { 1.1 * omega_R };
            let (y, o) = self.step(&Operator::drilling(w, 0.0, 50e3));
            if t >= t_step {
                e.m_hat_error = e.m_hat_error.max((o.m_hat - y.m).abs());
                e.command_step = e.command_step.max((o.m_1R - last).abs());
            }
            last = o.m_1R;
        }
        e
    }
}

impl Operator {
    /// Drilling at `omega_R_op` with `WoB` (t) under the torque limit `M_max_op`: the bit on
    /// bottom whenever it carries weight, no auto-tune.
    pub fn drilling(omega_R_op: f64, WoB: f64, M_max_op: f64) -> Self {
        Operator {
            omega_R_op,
            WoB,
            M_max_op,
            bit_on_bottom: WoB > 0.0,
            autotune: false,
        }
    }
}

/// The plant's sliding bit torque per tonne of WoB at the bit speed `omega` (N.m/t, design
/// §1.4): what the weight-on-bit feedforward identifies while drilling at `omega`.
pub fn bit_torque_per_tonne(pp: &PlantParams, omega: f64) -> f64 {
    let (M_S, M_C) = friction_levels(1.0, pp.mu_s, pp.mu_c, pp.r_bit);
    slip_magnitude(omega, M_S, M_C, pp.omega_str)
}

/// When the weight of the back-spin freeing test starts to drop (s, [`freeing_weight`]).
pub const FREEING_START: f64 = 100.0;

/// The weight (t) of the back-spin freeing test at `t` (s): ramped to 70 t within 10 s (beyond
/// the drive's limit: the back-spin supervisor holds the stuck string), and from
/// [`FREEING_START`] lowered to `WoB_free` within `t_drop` s, when the bit frees by itself.
pub fn freeing_weight(t: f64, WoB_free: f64, t_drop: f64) -> f64 {
    if t < FREEING_START {
        (t / 10.0).min(1.0) * 70.0
    } else {
        70.0 - (70.0 - WoB_free) * ((t - FREEING_START) / t_drop).min(1.0)
    }
}

/// Strings and bits other than the default's, on the default rig's pipe length and drive: longer
/// or stiffer collars, 5.5" pipe, a heavier tool, bits of other static and sliding friction.
pub fn other_strings_and_bits() -> Vec<(&'static str, PlantParams)> {
    let g = Geometry::DEFAULT;
    let plant = |geometry: Geometry, mu_s: f64, mu_c: f64| PlantParams {
        geometry,
        mu_s,
        mu_c,
        ..PlantParams::default()
    };
    let mut collars = g;
    collars.collars.length = 300.0;
    let mut wide = g;
    wide.collars.d_o = 0.2413;
    let mut pipe = g;
    (pipe.drill_pipe.d_o, pipe.drill_pipe.d_i) = (0.1397, 0.1214);
    let mut tool = g;
    tool.J_tool = 150.0;
    vec![
        ("collars 300 m", plant(collars, 0.8, 0.5)),
        ("9.5\" collars", plant(wide, 0.8, 0.5)),
        ("5.5\" pipe", plant(pipe, 0.8, 0.5)),
        ("J_tool 150 kg.m2", plant(tool, 0.8, 0.5)),
        ("mu_s 0.7", plant(g, 0.7, 0.5)),
        ("mu_s 0.9", plant(g, 0.9, 0.5)),
        ("mu_s 0.5, mu_c 0.3", plant(g, 0.5, 0.3)),
    ]
}

/// The damping models a controller is to be healthy on (design §1.2), each with the first
/// fixed-top mode's or every mode's ratio: today's stiffness-proportional 1 %, constant modal
/// 0.5 %, 1 % and 3 %, mass-proportional 1 %, Rayleigh 0.5 % + 0.5 %. Apply one with
/// [`PlantParams::with_damping`].
pub fn damping_variants() -> [(&'static str, Damping); 6] {
    [
        (
            "stiffness-proportional 1 %",
            Damping::StiffnessProportional(0.01),
        ),
        ("modal 0.5 %", Damping::Modal(0.005)),
        ("modal 1 %", Damping::Modal(0.01)),
        ("modal 3 %", Damping::Modal(0.03)),
        ("mass-proportional 1 %", Damping::MassProportional(0.01)),
        (
            "Rayleigh 0.5 % + 0.5 %",
            Damping::Rayleigh {
                zeta_s: 0.005,
                zeta_mass: 0.005,
            },
        ),
    ]
}

/// The plant of a rig: a drill pipe of `length` m, a top drive of inertia `J_1` (kg.m^2), the
/// rest default.
pub fn known_plant(length: f64, J_1: f64) -> PlantParams {
    PlantParams {
        geometry: Geometry::with_drill_pipe_length(length),
        J_1,
        ..PlantParams::default()
    }
}

/// Plant and controller parameters of a rig whose controller knows the drive: the plant of
/// [`known_plant`], drilling mode `mode`, the rest default.
pub fn known_rig(length: f64, J_1: f64, mode: ControlMode) -> (PlantParams, ControllerParams) {
    let pp = known_plant(length, J_1);
    let geometry = pp.geometry;
    let cp = ControllerParams {
        geometry,
        J_1,
        mode,
        ..ControllerParams::default()
    };
    (pp, cp)
}

/// The drill pipe of the wells of Aarsnes and Shor (J. Petroleum Sci. Eng. 163, 2018, and
/// their published model `parameters_WellA.m`, `parameters_WellB.m`): OD 146.529 mm,
/// ID 123.024 mm, shear modulus 61 GPa, density 7850 kg/m3.
const AARSNES_PIPE: (f64, f64) = (0.146529, 0.123024);
const AARSNES_G: f64 = 61e9;
/// Their top drive's measured inertia (kg.m^2).
pub const AARSNES_J_1: f64 = 2900.0;

/// One section of the length and the summed polar moment and area of `parts`
/// (`(length, OD, ID)`, m): the same inertia and weight per metre on average.
fn averaged_section(parts: &[(f64, f64, f64)]) -> Section {
    let l: f64 = parts.iter().map(|p| p.0).sum();
    let area = |p: &(f64, f64, f64)| std::f64::consts::PI / 4.0 * (p.1 * p.1 - p.2 * p.2);
    let moment = |p: &(f64, f64, f64)| {
        Section {
            length: p.0,
            d_o: p.1,
            d_i: p.2,
        }
        .polar_moment()
    };
    let A = parts.iter().map(|p| p.0 * area(p)).sum::<f64>() / l;
    let I_p = parts.iter().map(|p| p.0 * moment(p)).sum::<f64>() / l;
    // d_o^2 - d_i^2 = 4 A / pi and d_o^4 - d_i^4 = 32 I_p / pi, so d_o^2 + d_i^2 = 8 I_p / A
    let (dif, sum) = (4.0 * A / std::f64::consts::PI, 8.0 * I_p / A);
    Section {
        length: l,
        d_o: (0.5 * (sum + dif)).sqrt(),
        d_i: (0.5 * (sum - dif)).sqrt(),
    }
}

/// A well of Aarsnes and Shor at measured depth `MD` (m) with the BHA `hwdp` (the thin-walled
/// parts, above) and `collars` (the rest) of their model; see [`well_a`].
fn aarsnes_well(MD: f64, hwdp: &[(f64, f64, f64)], collars: &[(f64, f64, f64)]) -> PlantParams {
    let (hwdp, collars) = (averaged_section(hwdp), averaged_section(collars));
    let pipe = Section {
        length: MD - hwdp.length - collars.length,
        d_o: AARSNES_PIPE.0,
        d_i: AARSNES_PIPE.1,
    };
    PlantParams {
        geometry: Geometry {
            drill_pipe: pipe,
            hwdp,
            collars,
            G: AARSNES_G,
            ..Geometry::DEFAULT
        },
        J_1: AARSNES_J_1,
        ..PlantParams::default()
    }
}

/// Well A of Aarsnes and Shor (2018, §4, Fig. 4), the synthetic well the benchmark of Aarsnes,
/// di Meglio and Shor (IFAC-PapersOnLine 51(8), 2018) runs its controllers on: vertical to
/// 1500 m, built at 3 deg/30 m to 60 deg, a 1000 m lateral, so MD 3100 m (TVD 2500 m); their
/// pipe and top drive; their 230 m BHA (`parameters_Synthetic_Case.m`), its 6" parts
/// (OD 150.2 mm, ID 96.8 mm, 171.7 m) as the HWDP section, its 8" and 8.75" parts (58.7 m)
/// as one collar section of their averaged polar moment and area. Assumed where the source
/// has no counterpart in this plant (design §1): one shear modulus for the whole string (the
/// pipe's 61 GPa; the BHA's 67 GPa makes its small compliance 9 % smaller), the default
/// tool inertia, structural damping and drive (lag, limits); the wall friction their model
/// distributes along the string is not in this plant (its friction is at the bit).
pub fn well_a() -> PlantParams {
    aarsnes_well(
        3100.0,
        &[
            (19.080, 0.150167, 0.096799),
            (57.240, 0.150167, 0.096799),
            (95.400, 0.150167, 0.096799),
        ],
        &[
            (10.240, 0.206375, 0.076200),
            (9.750, 0.206248, 0.069850),
            (38.750, 0.222392, 0.095964),
        ],
    )
}

/// Well B of Aarsnes and Shor (2018, §5.3), a field well, at the deeper of the two depths of
/// their field data (2235 m MD); the BHA of `parameters_WellB.m` (its 5.9" part of 48.7 m as
/// the HWDP section, its 7.4" to 9.7" parts of 210.4 m as the collars; the 259 m of the
/// listed parts stand for the 230 m BHA their model uses, so the pipe is 1976 m). The
/// assumptions of [`well_a`].
pub fn well_b() -> PlantParams {
    aarsnes_well(
        2235.0,
        &[(48.700, 0.150473, 0.096207)],
        &[
            (114.800, 0.187322, 0.098912),
            (56.700, 0.209550, 0.071438),
            (38.880, 0.247280, 0.123391),
        ],
    )
}

/// The rigs by name: `default` (design §8), `well_a`, `well_b` ([`well_a`], [`well_b`]),
/// `l<length>_J<J_1>` ([`known_plant`], e.g. `l2000_J4000`).
pub fn named_plant(name: &str) -> Option<PlantParams> {
    match name {
        "default" => Some(PlantParams::default()),
        "well_a" => Some(well_a()),
        "well_b" => Some(well_b()),
        _ => {
            let (l, J_1) = name.strip_prefix('l')?.split_once("_J")?;
            Some(known_plant(l.parse().ok()?, J_1.parse().ok()?))
        }
    }
}

/// Plant and controller parameters of the named rig ([`named_plant`]) whose controller knows
/// the string and the drive, in mode `mode`, the rest default.
pub fn named_rig(name: &str, mode: ControlMode) -> Option<(PlantParams, ControllerParams)> {
    let pp = named_plant(name)?;
    let cp = ControllerParams {
        geometry: pp.geometry,
        J_1: pp.J_1,
        mode,
        ..ControllerParams::default()
    };
    Some((pp, cp))
}

/// The four rigs of the large-signal and wiring tests (string length m, top-drive inertia
/// kg.m^2): the default rig, a short string with a light drive, a short one with a heavy
/// drive, a long one.
pub const FOUR_RIGS: [(f64, f64); 4] = [
    (3000.0, 3000.0),
    (1500.0, 2000.0),
    (2000.0, 5000.0),
    (5000.0, 3000.0),
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ClosedLoop;
    use drillstring::control::controller::ControlMode;
    use std::f64::consts::PI;

    /// Rigs and FMU loops on each damping model of [`damping_variants`]: the plant carries
    /// the model it was built with, and mode 1 turns the string off bottom on it.
    #[test]
    fn loops_are_built_on_each_damping_model() {
        let (pp, cp) = known_rig(3000.0, 3000.0, ControlMode::PiTorqueFeedback);
        let op = Operator::drilling(2.0 * PI, 0.0, 50e3);
        for (name, d) in damping_variants() {
            let pd = pp.with_damping(d);
            let mut rig = Rig::new(&pd, &cp, Scheme::Jacobi).unwrap();
            assert_eq!(rig.damping(), d, "{name}");
            let mut w_sum = 0.0;
            let n = (5.0 / rig.h) as usize;
            for k in 0..4 * n {
                let (y, _) = rig.step(&op);
                if k >= 3 * n {
                    w_sum += y.omega_1;
                }
            }
            let w_mean = w_sum / n as f64;
            assert!((w_mean / (2.0 * PI) - 1.0).abs() < 0.05, "{name}: {w_mean}");
            let cl = ClosedLoop::new(&pd, &cp, cp.T, Scheme::Jacobi).unwrap();
            assert_eq!(cl.plant.p.damping(), d, "{name}");
        }
        // the models differ in the plant
        let C = |d: Damping| {
            drillstring::plant::Plant::new(&pp.with_damping(d))
                .unwrap()
                .damping_matrix()
        };
        let [a, b, ..] = damping_variants().map(|(_, d)| C(d));
        assert!((a - b).amax() > 0.0);
    }

    /// The sampled open plant (`linearize`, one 5 ms step) on constant modal damping: its
    /// first free-free modes have the requested damping ratio, on a short and a long string
    /// (design (1.5a), (1.14a)); the tool a controller's eigenvalue test on the chain uses.
    #[test]
    fn the_linearized_plant_has_the_requested_modal_damping() {
        use crate::linearize::Linearization;
        for l in [1000.0, 6000.0] {
            for zeta in [0.005, 0.01, 0.03] {
                let pp = known_plant(l, 3000.0).with_damping(Damping::Modal(zeta));
                let plant = Plant::new(&pp).unwrap();
                let lin = Linearization::of_plant(&plant, 0.0, 0.0, 0.005).unwrap();
                let modes = lin.oscillatory();
                for m in modes.iter().take(4) {
                    assert!(
                        (m.zeta() / zeta - 1.0).abs() < 0.01,
                        "{l} m, zeta_modal {zeta}: mode at {} rad/s has zeta {}",
                        m.omega_n(),
                        m.zeta()
                    );
                }
            }
        }
    }
}
