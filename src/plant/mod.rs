//! Drill-string plant (SPEC 1): distributed lumped chain, top drive, bit friction. No FMI here.
