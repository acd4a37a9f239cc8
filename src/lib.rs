//! Drill-string torsional-vibration active damping.
//!
//! Direction of dependencies (checked by `tests/architecture.rs`):
//! - [`geometry`], [`plant`], [`control`] are physics and control: they know nothing of FMI.
//! - [`fmi2`] is a generic FMI 2.0 co-simulation layer: it knows nothing of drill strings.
//! - [`fmus`] binds the two: one variable table per FMU (the single source of truth for each
//!   variable's name, value reference, unit, start value).
//! - [`state_io`] and [`codec`] are the portable state bytes: each block of [`plant`] and
//!   [`control`] declares its serialized fields once ([`state_codec!`](crate::state_codec));
//!   the FMU state of [`fmi2`] carries them.
//! - `fuzzing` (hidden) interprets the inputs of the cargo-fuzz targets of `fuzz/` for them and
//!   for `tests/fuzz_regressions.rs`; nothing else uses it.
#![allow(non_snake_case)] // names follow the paper's symbols: J_1, K_R, Omega_02, ...

pub mod codec;
pub mod control;
pub mod fmi2;
pub mod fmus;
#[doc(hidden)]
pub mod fuzzing;
pub mod geometry;
pub mod plant;
pub mod sim;
pub mod state_io;
