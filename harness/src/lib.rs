//! The closed-loop harness of the drill-string models, for tests, benches and examples (a
//! dev-dependency of `drillstring`, never shipped in an FMU):
//! - [`Rig`]: the plant and the controller blocks (`drillstring::plant::Plant`,
//!   `drillstring::control::controller::Controller`) coupled sample by sample, as the
//!   masters couple the FMUs, with the driller's inputs of every sample ([`Operator`]); the
//!   plant's [`Damping`] model is chosen in its parameters (`PlantParams::with_damping`,
//!   the set to test on: [`damping_variants`]);
//! - [`ClosedLoop`]: the two FMU models of `drillstring::fmus` stepped by a Gauss-Seidel or
//!   Jacobi master, with measurement noise and a recorder;
//! - [`CApiLoop`]: the same exchange over the FMI 2.0 C functions of two [`Slave`]s, the
//!   in-process entry points ([`InProcess`]) or a test's dlopen'ed library;
//! - [`breakaway`]: the lowest motor peak any top could reach after a breakaway, a linear
//!   programme over the top's speed history on the plant's string (design §11.5);
//! - [`linearize`]: eigenvalues of the sampled closed loop of a [`Rig`] around an operating
//!   point (design §10.6);
//! - [`two_mass`]: the controller on the linear two-mass model of its design;
//! - [`Health`] of a settled window, and the scripted drillers of the design's scenarios
//!   ([`startup_operator`], [`s2_drilling`], [`s2_envelope`]);
//! - [`starts`]: the operator's ways of starting the string from rest (step, ramps,
//!   staircases, S-curve, paused ramp);
//! - [`fuzzing`]: the decoding of the inputs of the cargo-fuzz targets of `fuzz/`, shared with
//!   `tests/fuzz_regressions.rs`.
#![allow(non_snake_case)] // names follow the paper's symbols: J_1, WoB, omega_R_op, ...

pub mod breakaway;
mod c_api;
mod coupling;
pub mod driller;
mod fmu_loop;
pub mod fuzzing;
pub mod golden;
pub mod linearize;
mod rig;
pub mod starts;
pub mod two_mass;

pub use c_api::{vr, CApiLoop, InProcess, Slave};
pub use coupling::{Operator, Scheme};
pub use drillstring::plant::Damping;
pub use fmu_loop::{
    largest_passing, s2_drilling, s2_envelope, s2_envelope_wired, s2_record, s2_record_coupled,
    s2_record_next_stand, s2_record_wired, startup_operator, ClosedLoop, Health, Point, Wiring,
    HEALTHY_M_1R_P2P,
};
pub use rig::{
    bit_torque_per_tonne, damping_variants, freeing_weight, known_plant, known_rig, named_plant,
    named_rig, other_strings_and_bits, well_a, well_b, Rig, StepEstimate, AARSNES_J_1, FOUR_RIGS,
    FREEING_START,
};
