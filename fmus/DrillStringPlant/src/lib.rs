//! The DrillStringPlant FMU binary: the generic FMI 2.0 API over the plant's variable table.
#![allow(non_snake_case)]
drillstring::export_fmi2!(drillstring::fmus::plant::PlantFmu);
