//! Two-mass design model of the drill-string drive (design §2).
//!
//! `J_1 domega_1/dt = m_1 - m`, `J_2 domega_2/dt = m - m_f2`, `m = c dalpha + d domega`.
//! This is the controller's *design* model; the plant (src/plant) is distributed.

use crate::geometry::Geometry;

/// Two-mass design model: motor-side inertia `J_1`, tool-side inertia `J_2` (kg.m^2),
/// string stiffness `c` (N.m/rad), string damping `d` (N.m.s/rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoMass {
    pub J_1: f64,
    pub J_2: f64,
    pub c: f64,
    pub d: f64,
}

impl TwoMass {
    /// Design values from geometry (design §2): `c = (sum l_k/(G I_p,k))^-1`,
    /// `J_2 = J_tool + J_c + J_hw + J_dp/3`, `d = 0`.
    pub fn from_geometry(geometry: &Geometry, J_1: f64) -> Self {
        TwoMass {
            J_1,
            J_2: geometry.J_2_design(),
            c: geometry.stiffness_c(),
            d: 0.0,
        }
    }

    /// Motor-side (fixed-bit) natural frequency, design §2: `Omega_01^2 = c/J_1` (rad/s).
    pub fn Omega_01(&self) -> f64 {
        (self.c / self.J_1).sqrt()
    }

    /// Tool-side (fixed-top) natural frequency, design §2: `Omega_02^2 = c/J_2` (rad/s).
    pub fn Omega_02(&self) -> f64 {
        (self.c / self.J_2).sqrt()
    }

    /// Free-free natural frequency, design §2: `Omega_0^2 = Omega_01^2 + Omega_02^2` (rad/s).
    pub fn Omega_0(&self) -> f64 {
        (self.c * (self.J_1 + self.J_2) / (self.J_1 * self.J_2)).sqrt()
    }

    /// Inertia ratio, design §2: `r_M = J_2/J_1 = Omega_01^2/Omega_02^2`.
    pub fn r_M(&self) -> f64 {
        self.J_2 / self.J_1
    }

    /// The model from identified frequencies (design §7.2): `c = J_1 Omega_01^2`,
    /// `J_2 = c/Omega_02^2`.
    pub fn from_frequencies(J_1: f64, Omega_01: f64, Omega_02: f64) -> Self {
        let c = J_1 * Omega_01 * Omega_01;
        TwoMass {
            J_1,
            J_2: c / (Omega_02 * Omega_02),
            c,
            d: 0.0,
        }
    }

    /// Rejects non-physical values, naming the offending one.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [("J_1", self.J_1), ("J_2", self.J_2), ("c", self.c)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "two-mass model: {name} must be finite and > 0 (got {v})"
                ));
            }
        }
        if !(self.d.is_finite() && self.d >= 0.0) {
            return Err(format!(
                "two-mass model: d must be finite and >= 0 (got {})",
                self.d
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frequencies_of_default_rig() {
        let m = TwoMass::from_geometry(&Geometry::default(), 3000.0);
        // design §2 identities
        let (w01, w02, w0) = (m.Omega_01(), m.Omega_02(), m.Omega_0());
        assert!((w0 * w0 - (w01 * w01 + w02 * w02)).abs() < 1e-12 * w0 * w0);
        assert!((m.r_M() - (w01 / w02).powi(2)).abs() < 1e-12);
        // hand calculation: c ~ 305 N.m/rad, J_2 ~ 363 kg.m^2 -> Omega_02 ~ 0.916 rad/s
        assert!((m.c - 304.7).abs() < 2.0, "c = {}", m.c);
        assert!((m.J_2 - 363.0).abs() < 3.0, "J_2 = {}", m.J_2);
        assert!((w02 - 0.916).abs() < 0.01, "Omega_02 = {w02}");
        // the identification inverse (design §7.2) reproduces the model
        let back = TwoMass::from_frequencies(m.J_1, w01, w02);
        assert!((back.c / m.c - 1.0).abs() < 1e-12 && (back.J_2 / m.J_2 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn longer_string_is_softer() {
        let short = TwoMass::from_geometry(&Geometry::with_drill_pipe_length(1000.0), 3000.0);
        let long = TwoMass::from_geometry(&Geometry::with_drill_pipe_length(5000.0), 3000.0);
        assert!(long.c < short.c && long.J_2 > short.J_2);
        assert!(long.Omega_02() < short.Omega_02());
        assert!(TwoMass { J_2: -1.0, ..short }
            .validate()
            .unwrap_err()
            .contains("J_2"));
    }
}
