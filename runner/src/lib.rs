//! Closed-loop runner of the packaged drill-string FMUs.
//!
//! It loads `DrillStringPlant.fmu` and `DrillStringController.fmu` through the FMI 2.0 C API
//! (the `fmi` crate), connects them as `drillsim.master` (the fmpy master) does, drives them
//! with the operator of a scenario file (input ramps, stops, the driller who follows
//! `autotune_state`) and returns the recorded signals. Metrics are not computed here: the
//! signals go to `drillsim.metrics` (Python), the one place they are defined.
//!
//! - [`scenario`]: the scenario JSON as typed structs, resolved per case;
//! - [`operator`]: the driller;
//! - [`master`]: the co-simulation loop;
//! - [`output`]: CSV files and the binary frames of `drillsim-run --serve`.

pub mod master;
pub mod operator;
pub mod output;
pub mod scenario;

use std::path::PathBuf;

/// Where `fmu_build` (`make fmus`) writes the FMUs: `$DRILLSIM_FMU_DIR` if set (a snapshot),
/// else `$CARGO_TARGET_DIR/fmu`, else `target/fmu` in this workspace.
pub fn default_fmu_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("DRILLSIM_FMU_DIR") {
        return PathBuf::from(d);
    }
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("..")
                .join("target")
        })
        .join("fmu")
}
