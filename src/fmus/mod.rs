//! The two FMUs: each is one variable table (the single source of truth for every variable's
//! name, value reference, causality, unit, range and start value) binding the physics or the
//! controller to the generic FMI layer. Nothing here implements physics or FMI mechanics.
//!
//! The rig parameters both FMUs take (the string geometry of design §1.1, `J_1`, `T_sigma`) are
//! declared once, in `variable_table!`, and spliced into each table.

/// A fixed Real parameter of model `$M`, stored at `m.p.<field path>`.
macro_rules! param {
    ($M:ty, $name:literal, $desc:literal, $($field:ident).+, $start:expr, $lo:expr, $hi:expr, $unit:literal) => {
        $crate::fmi2::Variable::real(
            $name,
            $desc,
            $crate::fmi2::Causality::Parameter,
            $crate::fmi2::Variability::Fixed,
            |m: &$M| m.p.$($field).+,
        )
        .start_real($start, |m: &mut $M, v| m.p.$($field).+ = v)
        .range($lo, $hi)
        .unit($unit, None)
    };
}

/// The variable table of `$M`: `head` entries, then the rig parameters shared by both FMUs
/// (declared only here), then `tail` entries. `$M` keeps its parameters in a field `p` with
/// `geometry`, `J_1` and `T_sigma`.
macro_rules! variable_table {
    ($M:ty; [$($head:expr),* $(,)?]; rig; [$($tail:expr),* $(,)?]) => {
        &[
            $($head,)*
            // rig geometry (design §1.1) and top drive (design §1.3)
            param!($M, "l_dp", "Drill-pipe length", geometry.drill_pipe.length, 3000.0, 0.0, 20000.0, "m"),
            param!($M, "d_o_dp", "Drill-pipe outer diameter", geometry.drill_pipe.d_o, 0.127, 1e-3, 2.0, "m"),
            param!($M, "d_i_dp", "Drill-pipe inner diameter", geometry.drill_pipe.d_i, 0.1086, 0.0, 2.0, "m"),
            param!($M, "l_hw", "HWDP length", geometry.hwdp.length, 150.0, 0.0, 20000.0, "m"),
            param!($M, "d_o_hw", "HWDP outer diameter", geometry.hwdp.d_o, 0.127, 1e-3, 2.0, "m"),
            param!($M, "d_i_hw", "HWDP inner diameter", geometry.hwdp.d_i, 0.0762, 0.0, 2.0, "m"),
            param!($M, "l_c", "Drill-collar length", geometry.collars.length, 150.0, 0.0, 20000.0, "m"),
            param!($M, "d_o_c", "Drill-collar outer diameter", geometry.collars.d_o, 0.2032, 1e-3, 2.0, "m"),
            param!($M, "d_i_c", "Drill-collar inner diameter", geometry.collars.d_i, 0.0714, 0.0, 2.0, "m"),
            param!($M, "J_tool", "Tool (bit + BHA lumped) inertia", geometry.J_tool, 50.0, 1e-6, f64::INFINITY, "kg.m2"),
            param!($M, "G", "Shear modulus of the string", geometry.G, 79.3e9, 1e6, f64::INFINITY, "Pa"),
            param!($M, "rho", "Density of the string", geometry.rho, 7850.0, 1.0, f64::INFINITY, "kg/m3"),
            param!($M, "J_1", "Top-drive inertia (drill-string side)", J_1, 3000.0, 1e-6, f64::INFINITY, "kg.m2"),
            param!($M, "T_sigma", "Torque-loop lag time constant", T_sigma, 0.01, 0.0, 10.0, "s"),
            $($tail,)*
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
