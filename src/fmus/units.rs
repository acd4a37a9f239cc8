//! Unit definitions shared by both FMUs. Internally everything is SI; display units (rpm, kN.m)
//! exist only here, in the modelDescription.

use crate::fmi2::UnitDef;
use std::f64::consts::PI;

const fn unit(name: &'static str, kg: i32, m: i32, s: i32, rad: i32) -> UnitDef {
    UnitDef {
        name,
        kg,
        m,
        s,
        rad,
        factor: 1.0,
        display: &[],
    }
}

/// rpm per rad/s
pub const RPM_PER_RAD_S: f64 = 60.0 / (2.0 * PI);

pub static UNITS: &[UnitDef] = &[
    UnitDef {
        name: "rad/s",
        kg: 0,
        m: 0,
        s: -1,
        rad: 1,
        factor: 1.0,
        display: &[("rpm", RPM_PER_RAD_S)],
    },
    UnitDef {
        name: "N.m",
        kg: 1,
        m: 2,
        s: -2,
        rad: 0,
        factor: 1.0,
        display: &[("kN.m", 1e-3)],
    },
    unit("rad", 0, 0, 0, 1),
    unit("s", 0, 0, 1, 0),
    unit("m", 0, 1, 0, 0),
    unit("kg.m2", 1, 2, 0, 0),
    unit("N.m/rad", 1, 2, -2, -1),
    unit("N.m.s/rad", 1, 2, -1, -1),
    unit("N.m/(rad.s)", 1, 2, -3, -1),
    unit("1/s", 0, 0, -1, 0),
    unit("W", 1, 2, -3, 0),
    unit("Pa", 1, -1, -2, 0),
    unit("N/m", 1, 0, -2, 0),
    unit("kg/m3", 1, -3, 0, 0),
    // weight on bit is given in tonnes (design §1.4); 1 t = 1000 kg
    UnitDef {
        name: "t",
        kg: 1,
        m: 0,
        s: 0,
        rad: 0,
        factor: 1000.0,
        display: &[],
    },
    // bit torque per weight on bit (design §11.6): N.m per tonne = 1e-3 m2/s2
    UnitDef {
        name: "N.m/t",
        kg: 0,
        m: 2,
        s: -2,
        rad: 0,
        factor: 1e-3,
        display: &[],
    },
    unit("1", 0, 0, 0, 0),
];
