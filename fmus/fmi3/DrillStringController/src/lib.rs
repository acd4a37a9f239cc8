//! The DrillStringController FMU binary for FMI 3.0: the generic FMI 3.0 API over the controller's
//! variable table, the same model as the FMI 2.0 binary (fmus/DrillStringController).
#![allow(non_snake_case)]
drillstring::export_fmi3!(drillstring::fmus::controller::ControllerFmu);
