//! Distributed-parameter natural frequencies (design §1.6): each section obeys the torsional
//! wave equation `G I_p theta'' = rho I_p theta_tt`; for `theta = Theta(x) e^(i omega t)` the
//! state `(Theta, T)` with `T = G I_p Theta'` is carried through a section of length `l` by
//!
//! ```text
//! [Theta]      [ cos kl            sin kl / (G I_p k) ] [Theta]
//! [  T  ](l) = [ -G I_p k sin kl   cos kl             ] [  T  ](0),   k = omega sqrt(rho/G)
//! ```
//!
//! A disk of inertia `J` at a point adds `T+ = T- - omega^2 J Theta`. The frequencies are the
//! first (non-zero) roots of the boundary residuals, found by a scan and bisection.

use super::NaturalFrequencies;
use crate::geometry::{Geometry, Section};

/// Transfer matrix of one uniform section at `omega` (identity for zero length).
fn section_transfer(s: &Section, G: f64, rho: f64, omega: f64) -> [[f64; 2]; 2] {
    if s.length <= 0.0 {
        return [[1.0, 0.0], [0.0, 1.0]];
    }
    let GIp = G * s.polar_moment();
    let k = omega * (rho / G).sqrt();
    let (sn, cs) = (k * s.length).sin_cos();
    [[cs, sn / (GIp * k)], [-GIp * k * sn, cs]]
}

/// `(Theta, T)` just above the tool, starting from `start` at the top (below `J_1`).
fn propagate(g: &Geometry, omega: f64, start: [f64; 2]) -> [f64; 2] {
    let mut v = start;
    for s in g.sections() {
        let t = section_transfer(&s, g.G, g.rho, omega);
        v = [
            t[0][0] * v[0] + t[0][1] * v[1],
            t[1][0] * v[0] + t[1][1] * v[1],
        ];
    }
    v
}

/// Residual of the free-bit condition `T(L-) - omega^2 J_tool Theta(L) = 0`.
fn free_bit(g: &Geometry, omega: f64, v: [f64; 2]) -> f64 {
    v[1] - omega * omega * g.J_tool * v[0]
}

/// First root of `f` above zero; `omega_lb` is a lower bound of that root.
fn first_root(f: impl Fn(f64) -> f64, omega_lb: f64) -> f64 {
    let mut lo = 0.1 * omega_lb;
    let mut f_lo = f(lo);
    let ratio = 1.002;
    for _ in 0..40_000 {
        let hi = lo * ratio;
        let f_hi = f(hi);
        if f_lo == 0.0 {
            return lo;
        }
        if f_lo.signum() != f_hi.signum() {
            let (mut a, mut b, fa) = (lo, hi, f_lo);
            for _ in 0..200 {
                let mid = 0.5 * (a + b);
                if mid <= a || mid >= b {
                    break;
                }
                let fm = f(mid);
                if fm == 0.0 {
                    return mid;
                }
                if fm.signum() == fa.signum() {
                    a = mid;
                } else {
                    b = mid;
                }
            }
            return 0.5 * (a + b);
        }
        lo = hi;
        f_lo = f_hi;
    }
    f64::NAN
}

/// `Omega_01`, `Omega_02`, `Omega_0` of the distributed-parameter string (design §1.6).
pub fn analytic_frequencies(geometry: &Geometry, J_1: f64) -> NaturalFrequencies {
    let g = geometry;
    // Rayleigh lower bound for all three: every inertia lumped at the far end of the series
    // stiffness c.
    let omega_lb = (g.stiffness_c() / (J_1 + g.J_tool + g.string_inertia())).sqrt();
    let top_free = |w: f64| [1.0, -w * w * J_1];
    // fixed bit, J_1 at the top: Theta(L) = 0
    let Omega_01 = first_root(|w| propagate(g, w, top_free(w))[0], omega_lb);
    // fixed top: Theta(0) = 0, free bit with J_tool
    let Omega_02 = first_root(|w| free_bit(g, w, propagate(g, w, [0.0, 1.0])), omega_lb);
    // free-free: J_1 free at the top, J_tool free at the bit (the root at 0 is skipped:
    // the residual keeps its sign on (0, Omega_0))
    let Omega_0 = first_root(|w| free_bit(g, w, propagate(g, w, top_free(w))), omega_lb);
    NaturalFrequencies {
        Omega_01,
        Omega_02,
        Omega_0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn rel(a: f64, b: f64) -> f64 {
        (a / b - 1.0).abs()
    }

    /// A single uniform drill-pipe section, HWDP and collars of zero length.
    fn single_section(J_tool: f64, rho: f64) -> Geometry {
        let mut g = Geometry::default();
        g.hwdp.length = 0.0;
        g.collars.length = 0.0;
        g.J_tool = J_tool;
        g.rho = rho;
        g
    }

    #[test]
    fn fixed_free_shaft_quarter_wave() {
        // fixed top, negligible tool inertia: Omega_02 = pi/2 sqrt(G/rho) / L
        let g = single_section(1e-9, 7850.0);
        let nf = analytic_frequencies(&g, 3000.0);
        let exact = 0.5 * PI * (g.G / g.rho).sqrt() / g.drill_pipe.length;
        assert!(rel(nf.Omega_02, exact) < 1e-6, "{} vs {exact}", nf.Omega_02);
        // fixed bit, J_1 -> negligible: the same quarter wave seen from the other end
        let nf = analytic_frequencies(&g, 1e-9);
        assert!(rel(nf.Omega_01, exact) < 1e-6, "{} vs {exact}", nf.Omega_01);
        // free-free, both end inertias negligible: half wave
        assert!(rel(nf.Omega_0, 2.0 * exact) < 1e-6, "{}", nf.Omega_0);
    }

    #[test]
    fn two_mass_limit_for_massless_string() {
        // string inertia -> 0: omega = sqrt(c / J)
        let g = single_section(50.0, 1e-6);
        let J_1 = 3000.0;
        let c = g.stiffness_c();
        let nf = analytic_frequencies(&g, J_1);
        assert!(rel(nf.Omega_01, (c / J_1).sqrt()) < 1e-6);
        assert!(rel(nf.Omega_02, (c / g.J_tool).sqrt()) < 1e-6);
        let Omega_0 = (c * (J_1 + g.J_tool) / (J_1 * g.J_tool)).sqrt();
        assert!(rel(nf.Omega_0, Omega_0) < 1e-6);
    }

    #[test]
    fn frequencies_are_ordered_and_fall_with_length() {
        let mut last = f64::INFINITY;
        for l in [1000.0, 3000.0, 5000.0] {
            let nf = analytic_frequencies(&Geometry::with_drill_pipe_length(l), 3000.0);
            assert!(nf.Omega_01 < nf.Omega_0 && nf.Omega_02 < nf.Omega_0);
            assert!(nf.Omega_02 < last);
            last = nf.Omega_02;
        }
    }
}
