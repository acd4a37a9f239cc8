//! The DrillStringController FMU binary: the generic FMI 2.0 API over the controller's
//! variable table.
#![allow(non_snake_case)]
drillstring::export_fmi2!(drillstring::fmus::controller::ControllerFmu);
