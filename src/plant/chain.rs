//! The lumped element chain (design §1.2) and its eigenfrequencies (design §1.6).
//!
//! Element scheme: each section of length `l` with `n` elements has elements of length
//! `l_e = l / n`, stiffness `k_e = G I_p / l_e` and inertia `rho I_p l_e`; half of each
//! element's inertia goes to each of its two end nodes (lumped mass matrix). Node 0 is the
//! top drive and also carries `J_1`; the last node is the bit and also carries `J_tool`.
//! A section of zero length contributes no elements. With `N` elements there are `N + 1`
//! nodes. This scheme under-estimates the frequencies by about `(k l_e)^2 / 24` (wave number
//! `k`), i.e. it converges with the square of the element length.

use crate::geometry::Geometry;
use nalgebra::DMatrix;

use super::{NaturalFrequencies, PlantParams};

/// Node inertias and element stiffnesses of the lumped chain.
#[derive(Clone, Debug)]
pub struct Chain {
    /// node inertias, top (index 0) to bit (last), kg.m^2
    pub J: Vec<f64>,
    /// element stiffnesses `k_e` between node `e` and `e + 1`, N.m/rad
    pub k: Vec<f64>,
    /// element lengths `l_e` (m)
    pub l: Vec<f64>,
    /// element outer radii `d_o / 2` (m): the radius at which the string touches the wall
    pub r_o: Vec<f64>,
}

/// The free-free modes of a chain, mass-normalized: `K Phi = J Phi diag(omega^2)`,
/// `Phi^T J Phi = I`, ascending frequencies, index 0 the rigid-body mode.
#[derive(Clone, Debug)]
pub struct Modes {
    /// modal frequencies (rad/s), `omega[0] = 0`
    pub omega: Vec<f64>,
    /// mode shapes, one per column
    pub phi: DMatrix<f64>,
}

impl Modes {
    /// `J Phi diag(f_i) Phi^T J`, with `f_0 = 0` for the rigid-body mode.
    fn modal_matrix(&self, J: &[f64], f: impl Fn(f64) -> f64) -> DMatrix<f64> {
        let n = J.len();
        let mut jp = self.phi.clone();
        for (i, &j) in J.iter().enumerate() {
            jp.row_mut(i).scale_mut(j);
        }
        let mut scaled = jp.clone();
        scaled.column_mut(0).fill(0.0);
        for m in 1..n {
            scaled.column_mut(m).scale_mut(f(self.omega[m]));
        }
        scaled * jp.transpose()
    }

    /// Constant modal damping matrix `C = J Phi diag(2 zeta omega_i) Phi^T J` (design (1.5a)):
    /// every flexible mode gets the damping ratio `zeta`, the rigid-body mode none.
    pub fn modal_damping(&self, J: &[f64], zeta: f64) -> DMatrix<f64> {
        self.modal_matrix(J, |w| 2.0 * zeta * w)
    }

    /// The exact solution operator over `dt` of the damping alone, `J omega' = -C omega`:
    /// `E = exp(-J^-1 C dt) = I + Phi diag(exp(-2 zeta omega_i dt) - 1) Phi^T J` (design §1.5).
    pub fn modal_decay(&self, J: &[f64], zeta: f64, dt: f64) -> DMatrix<f64> {
        let n = J.len();
        let mut E = self.modal_matrix(J, |w| (-2.0 * zeta * w * dt).exp_m1());
        // E = I + Phi diag(..) Phi^T J: J Phi diag Phi^T J is that times J on the left
        for i in 0..n {
            E.row_mut(i).scale_mut(1.0 / J[i]);
            E[(i, i)] += 1.0;
        }
        E
    }
}

/// Which node, if any, is held fixed for an eigenvalue problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Boundary {
    FreeFree,
    /// top node fixed (`theta_1 = 0`): gives `Omega_02`
    FixedTop,
    /// bit node fixed: gives `Omega_01`
    FixedBit,
}

impl Chain {
    /// Builds the chain of design §1.2 for the geometry and element counts `[n_dp, n_hw, n_c]`.
    pub fn new(g: &Geometry, J_1: f64, counts: [usize; 3]) -> Chain {
        let mut J = vec![J_1];
        let (mut k, mut l, mut r_o) = (Vec::new(), Vec::new(), Vec::new());
        for (s, &n) in g.sections().iter().zip(counts.iter()) {
            if s.length <= 0.0 || n == 0 {
                continue;
            }
            let l_e = s.length / n as f64;
            let k_e = g.G * s.polar_moment() / l_e;
            let j_e = g.rho * s.polar_moment() * l_e;
            for _ in 0..n {
                *J.last_mut().expect("chain has a top node") += 0.5 * j_e;
                J.push(0.5 * j_e);
                k.push(k_e);
                l.push(l_e);
                r_o.push(0.5 * s.d_o);
            }
        }
        *J.last_mut().expect("chain has a bit node") += g.J_tool;
        Chain { J, k, l, r_o }
    }

    /// The shares of the nodes in a quantity `f(l_e, r_o)` of the elements, lumped like the
    /// inertias (half of each element to each of its end nodes), but with the top-drive node's
    /// half moved to node 1 and the bit node's half to the node above it (design §1.7): the
    /// distribution of the wall contact and of the viscous drag along the string. Zero at the
    /// top and bit nodes; sums to the string's total.
    pub fn along_string(&self, f: impl Fn(f64, f64) -> f64) -> Vec<f64> {
        let n = self.n_nodes();
        let mut w = vec![0.0; n];
        for (e, (&l_e, &r)) in self.l.iter().zip(&self.r_o).enumerate() {
            let half = 0.5 * f(l_e, r);
            w[e.max(1)] += half;
            w[(e + 1).min(n - 2)] += half;
        }
        w
    }

    /// The free-free modes ([`Modes`]).
    pub fn free_free_modes(&self) -> Modes {
        let (A, _) = self.normalized_stiffness(Boundary::FreeFree);
        let eig = A.symmetric_eigen();
        let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let n = self.n_nodes();
        let phi = DMatrix::from_fn(n, n, |i, m| {
            eig.eigenvectors[(i, order[m])] / self.J[i].sqrt()
        });
        let mut omega: Vec<f64> = order
            .iter()
            .map(|&m| eig.eigenvalues[m].max(0.0).sqrt())
            .collect();
        omega[0] = 0.0;
        Modes { omega, phi }
    }

    /// The chain of a parameter set.
    pub fn from_params(p: &PlantParams) -> Chain {
        Chain::new(&p.geometry, p.J_1, [p.n_dp, p.n_hw, p.n_c])
    }

    pub fn n_nodes(&self) -> usize {
        self.J.len()
    }

    /// Stiffness matrix `K` of the free-free chain (N+1 x N+1, tridiagonal).
    pub fn stiffness_matrix(&self) -> DMatrix<f64> {
        let n = self.n_nodes();
        let mut K = DMatrix::zeros(n, n);
        for (e, &k_e) in self.k.iter().enumerate() {
            K[(e, e)] += k_e;
            K[(e + 1, e + 1)] += k_e;
            K[(e, e + 1)] -= k_e;
            K[(e + 1, e)] -= k_e;
        }
        K
    }

    /// Mass-normalized stiffness `M^-1/2 K M^-1/2` with the boundary's fixed node removed,
    /// and the indices of the remaining nodes.
    pub fn normalized_stiffness(&self, b: Boundary) -> (DMatrix<f64>, Vec<usize>) {
        let n = self.n_nodes();
        let keep: Vec<usize> = match b {
            Boundary::FreeFree => (0..n).collect(),
            Boundary::FixedTop => (1..n).collect(),
            Boundary::FixedBit => (0..n - 1).collect(),
        };
        let K = self.stiffness_matrix();
        let m = keep.len();
        let A = DMatrix::from_fn(m, m, |i, j| {
            let (a, c) = (keep[i], keep[j]);
            K[(a, c)] / (self.J[a] * self.J[c]).sqrt()
        });
        (A, keep)
    }

    /// Eigenvalues `omega^2` (ascending) of the chain with the given boundary.
    pub fn eigenvalues(&self, b: Boundary) -> Vec<f64> {
        let (A, _) = self.normalized_stiffness(b);
        let mut ev: Vec<f64> = A.symmetric_eigenvalues().iter().copied().collect();
        ev.sort_by(|a, c| a.total_cmp(c));
        ev
    }

    /// `Omega_01`, `Omega_02`, `Omega_0` of the lumped chain (design §1.6).
    pub fn natural_frequencies(&self) -> NaturalFrequencies {
        let first = |ev: Vec<f64>, i: usize| ev.get(i).map_or(f64::NAN, |l| l.max(0.0).sqrt());
        NaturalFrequencies {
            Omega_01: first(self.eigenvalues(Boundary::FixedBit), 0),
            Omega_02: first(self.eigenvalues(Boundary::FixedTop), 0),
            // index 0 is the rigid-body mode (omega = 0)
            Omega_0: first(self.eigenvalues(Boundary::FreeFree), 1),
        }
    }
}

/// Spectral radius of one step `h` of the integrator of [`super::model`] (drift h/2; kick
/// h with the elastic torque at the mid-step angles and the damping trapezoidal, i.e. at
/// the mean of the old and new speeds; drift h/2) applied to the modal oscillator
/// `x'' + 2 zeta omega x' + omega^2 x = 0`.
///
/// The chain's damping is stiffness-proportional (`D = beta K`, design §1.2), so the chain's
/// modes decouple under the scheme and each one is such an oscillator with
/// `zeta = beta omega / 2`.
pub fn step_spectral_radius(omega: f64, zeta: f64, h: f64) -> f64 {
    // With q = (omega h)^2, g = 2 zeta omega h, s = 1 + g/2, u = 1 - g/2 the step matrix on
    // (x, h v) is
    //   x' = (1 - q/(2s)) x + (1/2 + (u - q/2)/(2s)) h v,   h v' = (-q x + (u - q/2) h v)/s,
    // whose characteristic polynomial is s l^2 - (2 - q) l + u, with discriminant
    // q (q - 4) + g^2 (closed forms: no cancellation for the rigid-body mode).
    let q = (omega * h) * (omega * h);
    let g = 2.0 * zeta * omega * h;
    let (s, u) = (1.0 + 0.5 * g, 1.0 - 0.5 * g);
    let disc = q * (q - 4.0) + g * g;
    if disc >= 0.0 {
        let r = disc.sqrt();
        let b = 2.0 - q;
        ((b + r) / (2.0 * s)).abs().max(((b - r) / (2.0 * s)).abs())
    } else {
        // complex pair: |l|^2 = u / s (> 0 here: disc < 0 gives 4 s u = 4 - g^2 > (2 - q)^2)
        (u / s).sqrt()
    }
}

/// Stability limit of the step for the modes up to `omega_max`: `h = 2 / omega_max`.
///
/// From [`step_spectral_radius`] (Jury conditions for `s l^2 - (2 - q) l + u`): `|u| < s`
/// for every `g > 0`, and `|2 - q| <= s + u = 2` iff `omega h <= 2`. The trapezoidal damping
/// removes the damping from the condition: it is the undamped leapfrog limit for any
/// `zeta >= 0`, monotone in `omega`, so the highest mode of the chain decides.
pub fn stability_limit(omega_max: f64) -> f64 {
    if omega_max <= 0.0 {
        return f64::INFINITY;
    }
    2.0 / omega_max
}

/// Internal step: `h_max`, or 80 % of the stability limit of the highest mode if smaller
/// (`omega_max h <= 1.6`).
pub fn stable_step(omega_max: f64, h_max: f64) -> f64 {
    h_max.min(0.8 * stability_limit(omega_max))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_conserves_total_inertia_and_compliance() {
        let g = Geometry::default();
        let ch = Chain::new(&g, 3000.0, [40, 4, 4]);
        assert_eq!(ch.n_nodes(), 49);
        let J_tot: f64 = ch.J.iter().sum();
        let expected = 3000.0 + g.J_tool + g.string_inertia();
        assert!((J_tot / expected - 1.0).abs() < 1e-12);
        let compliance: f64 = ch.k.iter().map(|k| 1.0 / k).sum();
        assert!((compliance * g.stiffness_c() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn zero_length_sections_add_no_elements() {
        let mut g = Geometry::default();
        g.hwdp.length = 0.0;
        let ch = Chain::new(&g, 3000.0, [10, 4, 4]);
        assert_eq!(ch.k.len(), 14);
    }

    /// One step of the scheme of [`super::super::model`] on the modal oscillator.
    fn modal_step(w: f64, z: f64, h: f64, x: f64, v: f64) -> (f64, f64) {
        let xh = x + 0.5 * h * v;
        // (1 + h zeta omega) (v1 - v) = h (-omega^2 xh - 2 zeta omega v)
        let v1 = v + h * (-w * w * xh - 2.0 * z * w * v) / (1.0 + h * z * w);
        (xh + 0.5 * h * v1, v1)
    }

    #[test]
    fn closed_form_step_matrix_matches_the_scheme() {
        // apply drift-kick-drift to the unit vectors and compare trace and determinant
        for (w, z, h) in [(30.0, 0.4, 0.01), (600.0, 6.0, 1e-3), (100.0, 0.0, 0.015)] {
            let (a, c) = modal_step(w, z, h, 1.0, 0.0);
            let (b, d) = modal_step(w, z, h, 0.0, 1.0);
            let (tr, det) = (a + d, a * d - b * c);
            let (q, g) = ((w * h) * (w * h), 2.0 * z * w * h);
            let s = 1.0 + 0.5 * g;
            assert!((det - (1.0 - 0.5 * g) / s).abs() < 1e-12, "{w} {z} {h}");
            assert!((tr - (2.0 - q) / s).abs() < 1e-12, "{w} {z} {h}");
            // eigenvalues of the 2x2 step matrix against the closed-form radius
            let disc = tr * tr - 4.0 * det;
            let rho = if disc >= 0.0 {
                (0.5 * (tr + disc.sqrt()))
                    .abs()
                    .max((0.5 * (tr - disc.sqrt())).abs())
            } else {
                det.sqrt()
            };
            let r = step_spectral_radius(w, z, h);
            assert!((r - rho).abs() < 1e-9, "{w} {z} {h}: {r} vs {rho}");
        }
    }

    #[test]
    fn integrator_stability_limit_is_two_with_any_damping() {
        // leapfrog: stable for omega h < 2, unstable above
        assert!(step_spectral_radius(1.0, 0.0, 1.99) <= 1.0 + 1e-12);
        assert!(step_spectral_radius(1.0, 0.0, 2.01) > 1.0);
        // trapezoidal damping does not shrink the limit, whatever zeta (an explicit damping
        // term would: omega^2 h (h + 2 beta) <= 4, i.e. omega h <= 0.1 at zeta = 10) ...
        for z in [0.01, 0.3, 1.0, 10.0, 1e3] {
            assert!(step_spectral_radius(1.0, z, 1.999) < 1.0, "zeta {z}");
            assert!(step_spectral_radius(1.0, z, 2.001) > 1.0, "zeta {z}");
        }
        // ... and it damps: radius < 1 inside the limit
        assert!(step_spectral_radius(1.0, 0.1, 1.0) < 0.95);
        let h = stable_step(100.0, 1.0);
        assert!((h - 0.8 * 0.02).abs() < 1e-12, "h = {h}");
        assert_eq!(stable_step(100.0, 1e-3), 1e-3);
        assert_eq!(stability_limit(0.0), f64::INFINITY);
        // lower modes are stable at the step of the highest, with stiffness-proportional
        // damping zeta = beta omega / 2 (heavily overdamped at the top here)
        let (w, beta) = (670.0, 0.02);
        let h_s = stable_step(w, 1.0);
        for w_low in [0.0, 1.0, 30.0, 100.0, 400.0, 669.0, 670.0] {
            let r = step_spectral_radius(w_low, 0.5 * beta * w_low, h_s);
            assert!(r <= 1.0 + 1e-12, "omega {w_low}: {r}");
        }
    }

    #[test]
    fn damping_is_second_order_accurate() {
        // decay per unit time of the modal oscillator against exp(-zeta omega): halving h
        // divides the error by ~4
        let (w, z) = (10.0, 0.05);
        let err = |h: f64| {
            let r = step_spectral_radius(w, z, h);
            (r.ln() / h + z * w).abs()
        };
        let (e1, e2) = (err(0.02), err(0.01));
        assert!(e2 < 0.3 * e1 && e2 > 0.2 * e1, "{e1} {e2}");
    }
}
