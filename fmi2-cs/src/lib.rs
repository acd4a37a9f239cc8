//! A generic FMI 2.0 co-simulation layer, with FMI 3.0 beside it. It knows nothing of the
//! models it serves: a model implements [`Fmi2Model`] (one variable table plus life-cycle
//! hooks) and a cdylib calls [`export_fmi2!`](crate::export_fmi2) to get every FMI 2.0 C
//! function, or
//! [`export_fmi3!`](crate::export_fmi3) (in another cdylib) to get every FMI 3.0 one from the
//! same model ([`fmi3`]).

pub mod api;
pub mod docs;
mod export;
pub mod fmi3;
pub mod instance;
pub mod logging;
pub mod model;
pub mod serialization;
pub mod snapshot;
pub mod state_machine;
pub mod status;
pub mod types;
pub mod xml;

pub use logging::LogCategory;
pub use model::{
    Causality, DefaultExperiment, Fmi2Model, Initial, InputFault, Kind, RejectedInput, UnitDef,
    ValueType, Variability, Variable,
};
pub use state_io;
pub use status::{Fmi2Error, Fmi2Result};
