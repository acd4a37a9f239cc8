//! A copy of an instance's state taken by fmi2GetFMUstate: what fmi2SetFMUstate restores and
//! what fmi2SerializeFMUstate writes. The instance owns the FMU states it hands out
//! ([`Held`]): the master's `fmi2FMUstate` is the address of one of them, checked against the
//! instance's list before use, and fmi2FreeInstance frees those the master did not free.

use crate::model::Fmi2Model;
use crate::state_machine::State;
use std::cell::Cell;

/// A snapshot from fmi2GetFMUstate.
#[derive(Clone)]
pub struct Snapshot<M: Fmi2Model> {
    pub model: M,
    pub state: State,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub initialized: bool,
    /// the last fmi2DoStep before the snapshot completed (false after a discarded step)
    pub last_step_ok: bool,
}

thread_local! {
    static LIVE: Cell<usize> = const { Cell::new(0) };
}

/// The number of FMU states handed to a master on this thread and not yet freed (by
/// fmi2FreeFMUstate or with their instance): a leak check for tests. Counted per thread,
/// since tests run in parallel threads and FMI serializes the calls to one instance.
pub fn live_fmu_states() -> usize {
    LIVE.with(|c| c.get())
}

/// An FMU state held by its instance; its address is the `fmi2FMUstate` of the master.
pub struct Held<M: Fmi2Model>(Box<Snapshot<M>>);

impl<M: Fmi2Model> Held<M> {
    pub fn new(s: Snapshot<M>) -> Self {
        LIVE.with(|c| c.set(c.get() + 1));
        Held(Box::new(s))
    }
    /// The handle the master holds.
    pub fn handle(&self) -> *mut std::ffi::c_void {
        &*self.0 as *const Snapshot<M> as *mut std::ffi::c_void
    }
    pub fn get(&self) -> &Snapshot<M> {
        &self.0
    }
    pub fn set(&mut self, s: Snapshot<M>) {
        *self.0 = s;
    }
}

impl<M: Fmi2Model> Drop for Held<M> {
    fn drop(&mut self) {
        let _ = LIVE.try_with(|c| c.set(c.get().saturating_sub(1)));
    }
}
