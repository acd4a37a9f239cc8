//! Controller side (design §2-7): design model, tuning, estimator, PI + torque feedback; no FMI.
pub mod autotune;
pub mod backspin;
pub mod breakaway;
pub mod controller;
pub mod design;
pub mod estimator;
pub mod freq_estimator;
pub mod identify;
pub mod on_bottom;
pub mod peers;
pub mod pi_controller;
pub mod stuck_bit;
pub mod tuning;
pub mod watchdog;
pub mod wob_feedforward;
