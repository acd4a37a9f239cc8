//! Drill-string geometry (design §1.1) and the two-mass design values derived from it (design §2).
//!
//! Shared by the plant (which discretizes each section) and the controller (which needs the
//! initial design values `c` and `J_2`). All SI, referred to the drill-string side.

use std::f64::consts::PI;

/// Shear modulus of steel (N/m^2), design §1.1.
pub const G_STEEL: f64 = 79.3e9;
/// Density of steel (kg/m^3), design §1.1.
pub const RHO_STEEL: f64 = 7850.0;
/// Top-drive inertia `J_1` of the default rig (kg.m^2), design §1.1: the default of the plant's
/// and of the controller's `J_1`.
pub const J_1_DEFAULT: f64 = 3000.0;
/// Torque-loop lag `T_sigma` of the default rig (s), design §1.3: the default of the plant's
/// and of the controller's `T_sigma`.
pub const T_SIGMA_DEFAULT: f64 = 0.01;

/// One uniform tubular section of the string.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// length `l` (m)
    pub length: f64,
    /// outer diameter `d_o` (m)
    pub d_o: f64,
    /// inner diameter `d_i` (m)
    pub d_i: f64,
}

impl Section {
    /// Polar moment `I_p = pi (d_o^4 - d_i^4) / 32` (m^4), design §1.1.
    pub fn polar_moment(&self) -> f64 {
        PI * (self.d_o.powi(4) - self.d_i.powi(4)) / 32.0
    }
    /// Section torsional stiffness `G I_p / l` (N.m/rad), design §1.1.
    pub fn stiffness(&self, G: f64) -> f64 {
        G * self.polar_moment() / self.length
    }
    /// Section inertia `rho I_p l` (kg.m^2), design §1.1.
    pub fn inertia(&self, rho: f64) -> f64 {
        rho * self.polar_moment() * self.length
    }
    /// Compliance `l / (G I_p)` (rad/(N.m)); zero for a zero-length section.
    pub fn compliance(&self, G: f64) -> f64 {
        self.length / (G * self.polar_moment())
    }
    /// Characteristic torsional impedance `Z = I_p sqrt(G rho)` (N.m.s/rad), design §9.
    pub fn impedance(&self, G: f64, rho: f64) -> f64 {
        self.polar_moment() * (G * rho).sqrt()
    }
    fn check(&self, name: &str) -> Result<(), String> {
        let finite = self.length.is_finite() && self.d_o.is_finite() && self.d_i.is_finite();
        if !finite || self.length < 0.0 || self.d_o <= 0.0 || self.d_i < 0.0 || self.d_i >= self.d_o
        {
            return Err(format!(
                "{name}: need length >= 0, d_o > d_i >= 0 (got l={}, d_o={}, d_i={})",
                self.length, self.d_o, self.d_i
            ));
        }
        Ok(())
    }
}

/// The string from the top drive down: drill pipes, HWDP, collars, tool (design §1.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    pub drill_pipe: Section,
    pub hwdp: Section,
    pub collars: Section,
    /// tool (bit and BHA lumped) inertia `J_tool` (kg.m^2)
    pub J_tool: f64,
    /// shear modulus `G` (N/m^2)
    pub G: f64,
    /// density `rho` (kg/m^3)
    pub rho: f64,
}

impl Geometry {
    /// The default rig of design §8: 3000 m of 5" pipe, 150 m HWDP, 150 m collars, J_tool 50.
    /// The start values of the geometry parameters of both FMUs.
    pub const DEFAULT: Geometry = Geometry {
        drill_pipe: Section {
            length: 3000.0,
            d_o: 0.127,
            d_i: 0.1086,
        },
        hwdp: Section {
            length: 150.0,
            d_o: 0.127,
            d_i: 0.0762,
        },
        collars: Section {
            length: 150.0,
            d_o: 0.2032,
            d_i: 0.0714,
        },
        J_tool: 50.0,
        G: G_STEEL,
        rho: RHO_STEEL,
    };
}

impl Default for Geometry {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl Geometry {
    /// The default rig with another drill-pipe length (m).
    pub fn with_drill_pipe_length(length: f64) -> Self {
        let mut g = Self::default();
        g.drill_pipe.length = length;
        g
    }

    /// Sections top to bottom.
    pub fn sections(&self) -> [Section; 3] {
        [self.drill_pipe, self.hwdp, self.collars]
    }

    /// Rejects non-physical geometry with a message naming the offending quantity.
    pub fn validate(&self) -> Result<(), String> {
        self.drill_pipe.check("drill pipe")?;
        self.hwdp.check("HWDP")?;
        self.collars.check("collars")?;
        if self.drill_pipe.length + self.hwdp.length + self.collars.length <= 0.0 {
            return Err("string has zero length".into());
        }
        if !(self.J_tool.is_finite() && self.J_tool > 0.0) {
            return Err(format!("J_tool must be > 0 (got {})", self.J_tool));
        }
        if !(self.G.is_finite() && self.G > 0.0 && self.rho.is_finite() && self.rho > 0.0) {
            return Err(format!(
                "G and rho must be > 0 (got {}, {})",
                self.G, self.rho
            ));
        }
        Ok(())
    }

    /// Series stiffness `c = (sum l_k / (G I_p,k))^-1` (N.m/rad), design §2.
    pub fn stiffness_c(&self) -> f64 {
        1.0 / self
            .sections()
            .iter()
            .map(|s| s.compliance(self.G))
            .sum::<f64>()
    }

    /// Total string inertia (pipes, HWDP, collars) without the tool (kg.m^2).
    pub fn string_inertia(&self) -> f64 {
        self.sections().iter().map(|s| s.inertia(self.rho)).sum()
    }

    /// Design tool-side inertia `J_2 = J_tool + J_c + J_hw + J_dp/3` (kg.m^2), design §2
    /// (the 1/3 share of the drill pipe: design §2, (2.8)).
    pub fn J_2_design(&self) -> f64 {
        self.J_tool
            + self.collars.inertia(self.rho)
            + self.hwdp.inertia(self.rho)
            + self.drill_pipe.inertia(self.rho) / 3.0
    }

    /// Characteristic impedance of the drill pipe (N.m.s/rad), used by the soft-speed baseline.
    pub fn drill_pipe_impedance(&self) -> f64 {
        self.drill_pipe.impedance(self.G, self.rho)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polar_moment_of_5in_pipe() {
        let s = Geometry::default().drill_pipe;
        // pi/32 (0.127^4 - 0.1086^4), worked by hand: 1.1877e-5 m^4
        assert!((s.polar_moment() - 1.1877e-5).abs() < 1e-8);
    }

    #[test]
    fn series_stiffness_is_below_each_section() {
        let g = Geometry::default();
        let c = g.stiffness_c();
        for s in g.sections() {
            assert!(c < s.stiffness(g.G));
        }
        // drill pipe dominates the compliance: c within 10 % of its own stiffness
        assert!((c / g.drill_pipe.stiffness(g.G) - 1.0).abs() < 0.1);
    }

    #[test]
    fn invalid_geometry_is_refused() {
        let mut g = Geometry::default();
        g.drill_pipe.d_i = 0.2;
        assert!(g.validate().unwrap_err().contains("drill pipe"));
        let g = Geometry {
            J_tool: f64::NAN,
            ..Geometry::default()
        };
        assert!(g.validate().is_err());
    }
}
