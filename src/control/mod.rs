//! Controller side (SPEC 2-7): design model, tuning, estimator, PI + torque feedback. No FMI here.
