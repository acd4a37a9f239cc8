//! Drill-string plant (design §1): distributed lumped chain, top drive, bit friction. No FMI here.
//!
//! - [`chain`]: the lumped element chain (design §1.2), its eigenfrequencies (design §1.6)
//!   and free-free modes (the constant modal damping of design §1.2).
//! - [`analytic`]: distributed-parameter (wave-equation) frequencies by transfer matrices.
//! - [`drive`]: top-drive torque loop and drive limits (design §1.3).
//! - [`friction`]: bit-rock Stribeck friction with Karnopp-type sticking (design §1.4), and
//!   the wall contact along the string (design §1.7).
//! - [`model`]: [`Plant`], the time integrator (design §1.5) and state serialization.
//!
//! Sign conventions: angles and speeds positive in the drilling direction; the string torque
//! of an element is `k_e (theta_upper - theta_lower) + d_e (omega_upper - omega_lower)`, so a
//! string wound up by the top drive carries positive torque; `m_f2` is the torque the rock
//! exerts against the bit (positive when it opposes positive rotation).

pub mod analytic;
pub mod chain;
pub mod drive;
pub mod friction;
pub mod model;

#[cfg(test)]
mod tests;

pub use analytic::analytic_frequencies;
pub use model::Plant;

use crate::geometry::{Geometry, J_1_DEFAULT, T_SIGMA_DEFAULT};

/// Largest total number of elements accepted: `Plant::new` runs dense O(N^3) eigen-solves.
pub const MAX_ELEMENTS: usize = 1000;

/// Largest work of one simulated second accepted by [`Plant::new`], in node updates
/// (internal steps per second times nodes; each internal step is two passes over the nodes).
/// It is the work of the largest chain ([`MAX_ELEMENTS`]) at the smallest `h_max` the FMU
/// declares (1e-6 s), about 3 s of one core per simulated second. The internal step also
/// shrinks with the highest eigenfrequency of the chain (stability), which the declared
/// ranges of `G`, `rho`, the lengths and the inertias do not bound: a shear modulus of 1e160 Pa
/// is in range and needs steps of ~1e-77 s, so a 10 ms communication step would never end.
pub const MAX_WORK_PER_SECOND: f64 = (MAX_ELEMENTS + 1) as f64 / 1e-6;

crate::int_enum! {
    /// Damping model of the string (design §1.2, plant parameter `damping_model`).
    pub enum DampingModel: i32 {
        /// 0: stiffness-proportional `D = beta K`, `zeta_s` at the first fixed-top mode (1.5)
        StiffnessProportional = 0,
        /// 1: constant modal damping, `zeta_modal` at every flexible free-free mode (1.5a)
        Modal = 1,
        /// 2: mass-proportional drag of the string to the borehole, `zeta_mass` at the first
        /// fixed-top mode (1.5b)
        MassProportional = 2,
        /// 3: Rayleigh, the sum of 0 and 2: `zeta_s + zeta_mass` at the first fixed-top mode
        /// (1.5c)
        Rayleigh = 3,
    }
}

/// A damping model with its damping ratios: a view of the fields `damping_model`, `zeta_s`,
/// `zeta_modal` and `zeta_mass` of [`PlantParams`] ([`PlantParams::with_damping`],
/// [`PlantParams::damping`]), design §1.2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Damping {
    /// `zeta_s` at the first fixed-top mode, `zeta_i = zeta_s omega_i / Omega_02` (1.5)
    StiffnessProportional(f64),
    /// `zeta_modal` at every flexible mode of the free-free chain (1.5a)
    Modal(f64),
    /// `zeta_mass` at the first fixed-top mode, `zeta_i = zeta_mass Omega_02 / omega_i` (1.5b)
    MassProportional(f64),
    /// the stiffness-proportional share `zeta_s` plus the mass-proportional share
    /// `zeta_mass` at the first fixed-top mode (1.5c)
    Rayleigh { zeta_s: f64, zeta_mass: f64 },
}

/// Parameters of the plant FMU (design §8, DrillStringPlant parameters). All SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantParams {
    /// string geometry (design §1.1)
    pub geometry: Geometry,
    /// top-drive inertia `J_1` (kg.m^2), design §1.3
    pub J_1: f64,
    /// torque-loop lag `T_sigma` (s), design §1.3; 0 means an ideal torque loop
    pub T_sigma: f64,
    /// drive torque limit `M_max_drive` (N.m), design §1.3
    pub M_max_drive: f64,
    /// braking power limit `P_brake` (W), design §1.3
    pub P_brake: f64,
    /// torque-constant ratio `k_T` (1): the shaft torque is `k_T` times the torque the drive
    /// is commanded and reports (`m_1`); `M_max_drive` bounds the reported torque, `P_brake`
    /// the shaft power. 1 for a drive whose nameplate torque constant is exact.
    pub k_T: f64,
    /// drill-pipe element count (design §1.2)
    pub n_dp: usize,
    /// HWDP element count (design §1.2)
    pub n_hw: usize,
    /// collar element count (design §1.2)
    pub n_c: usize,
    /// damping model (design §1.2)
    pub damping_model: DampingModel,
    /// stiffness-proportional damping ratio of the first fixed-top mode `zeta_s` (design
    /// §1.2; models 0 and 3)
    pub zeta_s: f64,
    /// damping ratio of every flexible mode `zeta_modal` (design §1.2; model 1)
    pub zeta_modal: f64,
    /// mass-proportional damping ratio of the first fixed-top mode `zeta_mass` (design §1.2;
    /// models 2 and 3)
    pub zeta_mass: f64,
    /// sliding (Coulomb) friction coefficient of the string on the borehole wall `mu_wall`
    /// (design §1.7)
    pub mu_wall: f64,
    /// static friction coefficient of the string on the wall `mu_wall_s` (design §1.7)
    pub mu_wall_s: f64,
    /// side (normal) force of the string on the wall per length `w_side` (N/m), design §1.7;
    /// 0 is a vertical well without wall contact
    pub w_side: f64,
    /// viscous off-bottom torque coefficient `c_off` of the whole string (N.m.s/rad), design
    /// §1.7: a rigid rotation at `Omega` costs `c_off Omega`
    pub c_off: f64,
    /// static friction coefficient `mu_s` (design §1.4)
    pub mu_s: f64,
    /// Coulomb friction coefficient `mu_c` (design §1.4)
    pub mu_c: f64,
    /// effective bit radius `r_bit` (m), design §1.4
    pub r_bit: f64,
    /// Stribeck velocity `omega_str` (rad/s), design §1.4
    pub omega_str: f64,
    /// initial speed of the whole string (rad/s)
    pub omega_init: f64,
    /// upper bound of the fixed internal step (s), design §1.5
    pub h_max: f64,
}

impl PlantParams {
    /// The default rig of design §8 with the default plant parameters of design §1: the
    /// `Default` and the start values of the plant FMU's parameters.
    pub const DEFAULT: PlantParams = PlantParams {
        geometry: Geometry::DEFAULT,
        J_1: J_1_DEFAULT,
        T_sigma: T_SIGMA_DEFAULT,
        M_max_drive: 50e3,
        P_brake: 150e3,
        k_T: 1.0,
        n_dp: 40,
        n_hw: 4,
        n_c: 4,
        damping_model: DampingModel::StiffnessProportional,
        zeta_s: 0.01,
        zeta_modal: 0.01,
        zeta_mass: 0.01,
        mu_wall: 0.25,
        mu_wall_s: 0.3,
        w_side: 0.0,
        c_off: 0.0,
        mu_s: 0.8,
        mu_c: 0.5,
        r_bit: 0.108,
        omega_str: 1.1,
        omega_init: 0.0,
        h_max: 1e-3,
    };
}

impl PlantParams {
    /// These parameters with the damping model and ratio(s) of `d` (the other ratios kept).
    pub fn with_damping(self, d: Damping) -> PlantParams {
        let mut p = self;
        match d {
            Damping::StiffnessProportional(z) => {
                p.damping_model = DampingModel::StiffnessProportional;
                p.zeta_s = z;
            }
            Damping::Modal(z) => {
                p.damping_model = DampingModel::Modal;
                p.zeta_modal = z;
            }
            Damping::MassProportional(z) => {
                p.damping_model = DampingModel::MassProportional;
                p.zeta_mass = z;
            }
            Damping::Rayleigh { zeta_s, zeta_mass } => {
                p.damping_model = DampingModel::Rayleigh;
                p.zeta_s = zeta_s;
                p.zeta_mass = zeta_mass;
            }
        }
        p
    }

    /// The damping model and the ratio(s) it uses.
    pub fn damping(&self) -> Damping {
        match self.damping_model {
            DampingModel::StiffnessProportional => Damping::StiffnessProportional(self.zeta_s),
            DampingModel::Modal => Damping::Modal(self.zeta_modal),
            DampingModel::MassProportional => Damping::MassProportional(self.zeta_mass),
            DampingModel::Rayleigh => Damping::Rayleigh {
                zeta_s: self.zeta_s,
                zeta_mass: self.zeta_mass,
            },
        }
    }
}

impl Default for PlantParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

fn positive(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("{name} must be finite and > 0 (got {v})"))
    }
}

fn non_negative(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(format!("{name} must be finite and >= 0 (got {v})"))
    }
}

impl PlantParams {
    /// Rejects non-physical parameters; the message names the offending parameter.
    pub fn validate(&self) -> Result<(), String> {
        self.geometry.validate()?;
        positive("J_1", self.J_1)?;
        non_negative("T_sigma", self.T_sigma)?;
        positive("M_max_drive", self.M_max_drive)?;
        positive("P_brake", self.P_brake)?;
        if !(self.k_T.is_finite() && (0.1..=10.0).contains(&self.k_T)) {
            return Err(format!("k_T must be in [0.1, 10] (got {})", self.k_T));
        }
        for (name, n) in [("n_dp", self.n_dp), ("n_hw", self.n_hw), ("n_c", self.n_c)] {
            if n == 0 {
                return Err(format!("{name} (element count) must be >= 1 (got 0)"));
            }
        }
        let total = self.n_dp.saturating_add(self.n_hw).saturating_add(self.n_c);
        if total > MAX_ELEMENTS {
            return Err(format!(
                "n_dp + n_hw + n_c must be <= {MAX_ELEMENTS} (got {total})"
            ));
        }
        for (name, z) in [
            ("zeta_s", self.zeta_s),
            ("zeta_modal", self.zeta_modal),
            ("zeta_mass", self.zeta_mass),
        ] {
            non_negative(name, z)?;
            if z >= 1.0 {
                return Err(format!("{name} must be < 1 (got {z})"));
            }
        }
        non_negative("mu_wall", self.mu_wall)?;
        non_negative("mu_wall_s", self.mu_wall_s)?;
        if self.mu_wall > self.mu_wall_s {
            return Err(format!(
                "mu_wall must not exceed mu_wall_s (got mu_wall={}, mu_wall_s={})",
                self.mu_wall, self.mu_wall_s
            ));
        }
        non_negative("w_side", self.w_side)?;
        non_negative("c_off", self.c_off)?;
        non_negative("mu_s", self.mu_s)?;
        non_negative("mu_c", self.mu_c)?;
        if self.mu_c > self.mu_s {
            return Err(format!(
                "mu_c must not exceed mu_s (got mu_c={}, mu_s={})",
                self.mu_c, self.mu_s
            ));
        }
        positive("r_bit", self.r_bit)?;
        positive("omega_str", self.omega_str)?;
        if !self.omega_init.is_finite() {
            return Err(format!(
                "omega_init must be finite (got {})",
                self.omega_init
            ));
        }
        positive("h_max", self.h_max)?;
        Ok(())
    }
}

/// Outputs of the plant (design §8, DrillStringPlant outputs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantOutputs {
    /// top-drive (motor) speed `omega_1` (rad/s)
    pub omega_1: f64,
    /// bit speed `omega_2` (rad/s)
    pub omega_2: f64,
    /// string torque at the top `m` (torque in the first element, elastic + damping), N.m
    pub m: f64,
    /// delivered motor torque `m_1` (N.m), after the drive limits of design §1.3
    pub m_1: f64,
    /// bit friction torque `m_f2` (N.m) of the last internal step
    pub m_f2: f64,
    /// total twist `delta_alpha = theta_1 - theta_2` (rad)
    pub delta_alpha: f64,
    /// motor angle `theta_1` (rad)
    pub theta_1: f64,
    /// bit angle `theta_2` (rad)
    pub theta_2: f64,
    /// motor power `P_1 = m_1 omega_1` (W), negative when braking
    pub P_1: f64,
    /// bit held by static friction in the last internal step
    pub bit_stuck: bool,
}

/// The three natural frequencies of design §1.6 (rad/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NaturalFrequencies {
    /// first mode with the bit fixed (motor-side mode, J_1 at the top)
    pub Omega_01: f64,
    /// first mode with the top fixed (tool-side mode)
    pub Omega_02: f64,
    /// first non-zero free-free mode
    pub Omega_0: f64,
}

/// Modal two-mass equivalent of design §7.2: `c = J_1 Omega_01^2`, `J_2 = c / Omega_02^2`.
/// Returns `(c, J_2)` in (N.m/rad, kg.m^2).
pub fn modal_two_mass(nf: &NaturalFrequencies, J_1: f64) -> (f64, f64) {
    let c = J_1 * nf.Omega_01 * nf.Omega_01;
    (c, c / (nf.Omega_02 * nf.Omega_02))
}
