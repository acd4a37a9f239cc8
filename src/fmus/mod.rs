//! The two FMUs: variable tables binding the physics/control to the generic FMI layer.
