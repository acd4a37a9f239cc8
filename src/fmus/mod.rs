//! The two FMUs: each is one variable table (the single source of truth for every variable's
//! name, value reference, causality, unit, range and start value) binding the physics or the
//! controller to the generic FMI layer. Nothing here implements physics or FMI mechanics.

pub mod controller;
pub mod plant;
pub mod units;
