//! FMI 3.0 co-simulation from the same models: a model implementing [`Fmi2Model`](crate::Fmi2Model)
//! gets every `fmi3*` C function with [`export_fmi3!`](crate::export_fmi3), and an FMI 3.0
//! modelDescription.xml from the same variable table ([`xml::model_description_fmi3`]
//! (crate::xml::model_description_fmi3)). The instance, its life cycle, the guard, the
//! typed statuses and the logging rules are those of the FMI 2.0 layer; this module adds
//! FMI 3.0's C types, its call table and the functions whose arguments differ.
//!
//! One library exports one version: the FMI 3.0 symbols go into a cdylib of their own
//! (`binaries/x86_64-linux/<id>.so` of the FMI 3.0 FMU), beside the FMI 2.0 one.

pub mod api;
mod export;
pub mod state_machine;
pub mod types;
