//! The two FMUs: each is one variable table (the single source of truth for every variable's
//! name, value reference, causality, unit and range) binding the physics or the controller to
//! the generic FMI layer. Nothing here implements physics or FMI mechanics.
//!
//! A table has one row per variable, in value-reference order (the value reference is the
//! row's index): `kind(name, field, ..., unit, description)`, the kinds being the row macros
//! below and those of each model. A parameter's start value is not written in the table: it
//! is its field in the model's const default (`PlantParams::DEFAULT`,
//! `ControllerParams::DEFAULT`), which is also the parameters' `Default`; so are the
//! controller's inputs (`ControllerInputs::DEFAULT`). Only the plant's inputs, which no
//! default struct holds, have a start column.
//!
//! The rig parameters both FMUs take (the string geometry of design §1.1, `J_1`, `T_sigma`) are
//! declared once, in `variable_table!`, and spliced into each table.

/// Open side of a range.
pub(crate) const INF: f64 = f64::INFINITY;
/// Speeds: SI unit and display unit.
pub(crate) const RAD_S: (&str, Option<&str>) = ("rad/s", Some("rpm"));
/// Torques: SI unit and display unit.
pub(crate) const NM: (&str, Option<&str>) = ("N.m", Some("kN.m"));

/// The unit column of a row: a `(unit, display unit)` const such as [`NM`], or a unit literal
/// without a display unit.
macro_rules! unit {
    ($u:literal) => {
        ($u, None::<&str>)
    };
    ($u:ident) => {
        $u
    };
}

/// The items both FMUs' `Fmi2Model` impls share: the version and generation tool of this
/// crate, a step of one hour of simulated time at most, the variable table `VARIABLES` and
/// units `UNITS` of the model's module, the default experiment of both FMUs.
macro_rules! common_model_items {
    () => {
        const VERSION: &'static str = env!("CARGO_PKG_VERSION");
        const GENERATION_TOOL: &'static str =
            concat!(env!("CARGO_PKG_NAME"), " ", env!("CARGO_PKG_VERSION"));
        /// one hour of simulated time per communication step at most
        const MAX_STEP_SIZE: f64 = 3600.0;

        fn variables() -> &'static [V<Self>] {
            VARIABLES
        }
        fn units() -> &'static [UnitDef] {
            UNITS
        }
        fn default_experiment() -> DefaultExperiment {
            super::DEFAULT_EXPERIMENT
        }
    };
}

/// Row `param(name, field, min, max, unit, description)`: a fixed Real parameter of model
/// `$M` at `m.p.<field>` (a field path), start value `$D.<field>` (`$D` the model's const
/// default).
macro_rules! param {
    ($M:ty, $D:expr; $name:literal, $($f:ident).+, $lo:expr, $hi:expr, $unit:tt, $desc:literal) => {
        $crate::fmi2::Variable::real(
            $name,
            $desc,
            $crate::fmi2::Causality::Parameter,
            $crate::fmi2::Variability::Fixed,
            |m: &$M| m.p.$($f).+,
        )
        .start_real($D.$($f).+, |m: &mut $M, v| m.p.$($f).+ = v)
        .range($lo, $hi)
        .unit(unit!($unit).0, unit!($unit).1)
    };
}

/// Row `flag(name, field, description)`: a fixed Boolean parameter of model `$M` at
/// `m.p.<field>`, start value `$D.<field>`.
macro_rules! flag {
    ($M:ty, $D:expr; $name:literal, $($f:ident).+, $desc:literal) => {
        $crate::fmi2::Variable::boolean(
            $name,
            $desc,
            $crate::fmi2::Causality::Parameter,
            $crate::fmi2::Variability::Fixed,
            |m: &$M| m.p.$($f).+,
        )
        .start_boolean($D.$($f).+, |m: &mut $M, v| m.p.$($f).+ = v)
    };
}

/// The variable table of `$M`, whose parameters `m.p` default to `$D`: the `head` rows, then
/// the rig parameters shared by both FMUs (declared only here), then the `tail` rows. The
/// parameters have `geometry`, `J_1` and `T_sigma` fields. Each row `kind(columns)` expands
/// to `kind!($M, $D; columns)`.
macro_rules! variable_table {
    ($M:ty, $D:expr; [$($hk:ident($($h:tt)*)),* $(,)?]; rig; [$($tk:ident($($t:tt)*)),* $(,)?]) => {
        &[
            $($hk!($M, $D; $($h)*),)*
            // rig geometry (design §1.1) and top drive (design §1.3)
            //             name       field                        min   max            unit     description
            param!($M, $D; "l_dp",    geometry.drill_pipe.length,  0.0,  20000.0,       "m",     "Drill-pipe length"),
            param!($M, $D; "d_o_dp",  geometry.drill_pipe.d_o,     1e-3, 2.0,           "m",     "Drill-pipe outer diameter"),
            param!($M, $D; "d_i_dp",  geometry.drill_pipe.d_i,     0.0,  2.0,           "m",     "Drill-pipe inner diameter"),
            param!($M, $D; "l_hw",    geometry.hwdp.length,        0.0,  20000.0,       "m",     "HWDP length"),
            param!($M, $D; "d_o_hw",  geometry.hwdp.d_o,           1e-3, 2.0,           "m",     "HWDP outer diameter"),
            param!($M, $D; "d_i_hw",  geometry.hwdp.d_i,           0.0,  2.0,           "m",     "HWDP inner diameter"),
            param!($M, $D; "l_c",     geometry.collars.length,     0.0,  20000.0,       "m",     "Drill-collar length"),
            param!($M, $D; "d_o_c",   geometry.collars.d_o,        1e-3, 2.0,           "m",     "Drill-collar outer diameter"),
            param!($M, $D; "d_i_c",   geometry.collars.d_i,        0.0,  2.0,           "m",     "Drill-collar inner diameter"),
            param!($M, $D; "J_tool",  geometry.J_tool,             1e-6, f64::INFINITY, "kg.m2", "Tool (bit + BHA lumped) inertia"),
            param!($M, $D; "G",       geometry.G,                  1e6,  f64::INFINITY, "Pa",    "Shear modulus of the string"),
            param!($M, $D; "rho",     geometry.rho,                1.0,  f64::INFINITY, "kg/m3", "Density of the string"),
            param!($M, $D; "J_1",     J_1,                         1e-6, f64::INFINITY, "kg.m2", "Top-drive inertia (drill-string side)"),
            param!($M, $D; "T_sigma", T_sigma,                     0.0,  10.0,          "s",     "Torque-loop lag time constant"),
            $($tk!($M, $D; $($t)*),)*
        ]
    };
}

pub mod controller;
pub mod plant;
pub mod units;

/// DefaultExperiment of both FMUs: 60 s of drilling at the controller's default sample time
/// `T` = 5 ms as the communication step (the closed loop needs `h <= T`, docs/validation.md).
pub const DEFAULT_EXPERIMENT: crate::fmi2::model::DefaultExperiment =
    crate::fmi2::model::DefaultExperiment {
        start_time: 0.0,
        stop_time: 60.0,
        step_size: 0.005,
    };
