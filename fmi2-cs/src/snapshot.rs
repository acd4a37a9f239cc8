//! A copy of an instance's state taken by fmi2GetFMUstate: what fmi2SetFMUstate restores and
//! what fmi2SerializeFMUstate writes.

use crate::model::Fmi2Model;
use crate::state_machine::State;

/// A snapshot from fmi2GetFMUstate.
#[derive(Clone)]
pub struct Snapshot<M: Fmi2Model> {
    pub magic: u64,
    pub model: M,
    pub state: State,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub initialized: bool,
    /// the last fmi2DoStep before the snapshot completed (false after a discarded step)
    pub last_step_ok: bool,
}

pub const SNAPSHOT_MAGIC: u64 = 0x4653_4d55_3253_4e50; // "FSMU2SNP"
