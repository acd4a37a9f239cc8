//! Drill-string torsional-vibration active damping.
//!
//! Direction of dependencies (checked by `tests/architecture.rs`):
//! - [`geometry`], [`plant`], [`control`] are physics and control: they know nothing of FMI.
//! - [`fmi2`] is the generic FMI 2.0 co-simulation layer, the workspace crate `fmi2-cs`
//!   (re-exported here): it depends on no drill-string crate, so it cannot know one.
//! - [`state_io`] is the state byte format (the crate `state-io`), shared by the models'
//!   state save/restore and by the FMI layer's state serialization.
//! - [`fmus`] binds the two: one variable table per FMU (the single source of truth for each
//!   variable's name, value reference, unit, start value).
//! - [`state_io`] and [`codec`] are the portable state bytes: each block of [`plant`] and
//!   [`control`] declares its serialized fields once ([`state_codec!`](crate::state_codec));
//!   the FMU state of [`fmi2`] carries them.
//! - The closed loops of the tests, benches and examples (plant, controller, a master, a
//!   scripted driller) and the decoding of the fuzz inputs are the dev-only workspace crate
//!   `harness/` (`drillstring-harness`): nothing of them is in a shipped FMU.
#![allow(non_snake_case)] // names follow the paper's symbols: J_1, K_R, Omega_02, ...

pub mod codec;
pub mod control;
pub use fmi2_cs as fmi2;
pub use fmi2_cs::export_fmi2;
pub use fmi2_cs::export_fmi3;
pub mod fmus;
pub mod geometry;
pub mod plant;
pub use state_io;
