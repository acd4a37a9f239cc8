//! Eigenvalues of the sampled closed loop around an operating point (design §10.6): the
//! one-sample map `x(k+1) = F(x(k))` of a [`Rig`] (plant and controller coupled by the
//! master), linearized by central differences over the continuous states of both blocks,
//! its eigenvalues `z_i` mapped to `s_i = ln(z_i) / h`, and the first and second torsional
//! modes: the loop's two slowest complex pairs ([`torsional_modes`]; [`Linearization::nearest`]
//! finds the pair of a given frequency, [`design_pairs`] the two-mass design's poles).
//!
//! The state is `[theta (nodes), omega (nodes), m_1]` of the plant
//! (`Plant::continuous_state`), `[x_I, omega_1_hat, m_hat, mdot_hat, m_1_model]` of the
//! controller (`Controller::loop_state`) and, with a Jacobi master, the command the plant
//! holds. The discrete logic (supervisors, identification, watchdog, their counters and
//! flags) is not perturbed: the operating point must be one where it does not switch, which
//! [`Linearization::of_rig`] checks on the perturbed samples (the controller's discrete
//! outputs unchanged). Off bottom (`WoB = 0`) the bit has no friction and, with the drive's
//! and the controller's limits not reached, the map is affine: central differences are then
//! exact to rounding for any step, and the step only has to be small against the limits'
//! distances. On bottom the Stribeck slip curve is smooth while the bit turns (negative
//! damping), so a point with the bit slipping steadily is also admissible; a stuck bit is not.
//!
//! Coordinates are scaled (a speed `omega_s`, an angle `omega_s / Omega_0`, a torque
//! `J_1 Omega_0 omega_s`, a torque rate `J_1 Omega_0^2 omega_s`) so that the Jacobian's
//! entries are of comparable size for the Schur decomposition; the eigenvalues do not depend
//! on it.

use crate::{Operator, Rig, Scheme};
use drillstring::control::controller::Controller;
use drillstring::control::tuning::closed_loop_matrix;
use drillstring::plant::chain::{Boundary, Chain};
use drillstring::plant::Plant;
use nalgebra::{Complex, DMatrix, DVector};

/// A continuous-time mode of the sampled loop: `s = ln(z) / h`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// eigenvalue of the one-sample map
    pub z: Complex<f64>,
    /// `ln(z) / h` (1/s), upper half-plane for a complex pair
    pub s: Complex<f64>,
}

impl Mode {
    pub fn of(z: Complex<f64>, h: f64) -> Mode {
        Mode { z, s: z.ln() / h }
    }
    /// Undamped natural frequency `|s|` (rad/s).
    pub fn omega_n(&self) -> f64 {
        self.s.norm()
    }
    /// Damping ratio `-Re s / |s|`.
    pub fn zeta(&self) -> f64 {
        -self.s.re / self.s.norm()
    }
    /// Damped frequency `Im s` (rad/s).
    pub fn omega_d(&self) -> f64 {
        self.s.im
    }
}

/// The linearized one-sample map of a loop at an operating point.
#[derive(Clone, Debug)]
pub struct Linearization {
    /// sample time of the map (s)
    pub h: f64,
    /// Jacobian of the map in scaled coordinates (`x = scale .* xi`)
    pub A: DMatrix<f64>,
    /// the scale of each coordinate
    pub scale: Vec<f64>,
    /// eigenvalues of `A`
    pub z: Vec<Complex<f64>>,
}

/// Central-difference Jacobian of `f` at `x0` in the coordinates `x = scale .* xi`: column
/// `j` from `f(x0 +- scale_j e_j)`.
pub fn jacobian(
    x0: &[f64],
    scale: &[f64],
    mut f: impl FnMut(&[f64]) -> Result<Vec<f64>, String>,
) -> Result<DMatrix<f64>, String> {
    let n = x0.len();
    let mut A = DMatrix::zeros(n, n);
    let mut x = x0.to_vec();
    for j in 0..n {
        x[j] = x0[j] + scale[j];
        let fp = f(&x)?;
        x[j] = x0[j] - scale[j];
        let fm = f(&x)?;
        x[j] = x0[j];
        for i in 0..n {
            A[(i, j)] = (fp[i] - fm[i]) / (2.0 * scale[i]);
        }
    }
    Ok(A)
}

/// Scales of the plant's continuous state for a speed scale `omega_s`.
fn plant_scales(plant: &Plant, omega_s: f64) -> Vec<f64> {
    let n = plant.n_nodes();
    let W = plant.natural_frequencies().Omega_0;
    let J_1 = plant.params().J_1;
    let mut s = vec![omega_s / W; n];
    s.extend(std::iter::repeat_n(omega_s, n));
    s.push(J_1 * W * omega_s);
    s
}

/// The plant's state with the angles shifted so that the top drive's is 0 (the map does
/// not depend on a common angle, and small steps of large angles lose digits).
fn plant_state(plant: &Plant) -> Vec<f64> {
    let mut x = plant.continuous_state();
    let theta_1 = x[0];
    for t in &mut x[..plant.n_nodes()] {
        *t -= theta_1;
    }
    x
}

impl Linearization {
    fn new(h: f64, A: DMatrix<f64>, scale: Vec<f64>) -> Linearization {
        let z = A.clone().complex_eigenvalues().iter().copied().collect();
        Linearization { h, A, scale, z }
    }

    /// The open-loop plant over one step `h` with the command `m_1R` and `WoB` held.
    pub fn of_plant(plant: &Plant, m_1R: f64, WoB: f64, h: f64) -> Result<Self, String> {
        let mut base = plant.clone();
        base.set_inputs(m_1R, WoB);
        let x0 = plant_state(&base);
        let scale = plant_scales(&base, 1e-3);
        let A = jacobian(&x0, &scale, |x| {
            let mut p = base.clone();
            p.set_continuous_state(x)?;
            p.advance(h);
            Ok(p.continuous_state())
        })?;
        Ok(Self::new(h, A, scale))
    }

    /// The closed loop of `rig` over one sample with the operator's inputs `op` held, around
    /// the rig's present state (speed scale `omega_s`, rad/s; 1e-3 is small against the
    /// limits at 60 rpm). Refused when a perturbed sample changes the controller's discrete
    /// outputs (supervisor, identification, watchdog, stuck-bit states) or the bit's stick
    /// state: the point is not one the linearization describes.
    pub fn of_rig(rig: &Rig, op: &Operator, omega_s: f64) -> Result<Self, String> {
        let mut base = rig.clone();
        let mut x0 = plant_state(&base.plant);
        base.plant.set_continuous_state(&x0)?;
        let mut scale = plant_scales(&base.plant, omega_s);
        let W = base.plant.natural_frequencies().Omega_0;
        let M = base.plant.params().J_1 * W * omega_s;
        x0.extend(base.ctrl.loop_state());
        scale.extend([M, omega_s, M, M * W, M]);
        if base.scheme == Scheme::Jacobi {
            x0.push(base.m_1R);
            scale.push(M);
        }
        let discrete = |r: &Rig| {
            let o = r.ctrl.outputs();
            (
                o.backspin_state,
                o.autotune_state,
                o.J_1_ident,
                o.watchdog_state,
                o.bit_stuck,
                r.plant.outputs().bit_stuck,
                o.J_1_hat.to_bits(),
                o.K_R.to_bits(),
            )
        };
        let mut nominal = base.clone();
        nominal.step(op);
        let want = discrete(&nominal);
        let A = jacobian(&x0, &scale, |x| {
            let mut r = base.clone();
            set_rig_state(&mut r, x)?;
            r.step(op);
            if discrete(&r) != want {
                return Err(format!(
                    "the perturbed sample switched the discrete logic: {:?} against {want:?}",
                    discrete(&r)
                ));
            }
            Ok(rig_state(&r))
        })?;
        Ok(Self::new(rig.h, A, scale))
    }

    /// All modes, `s` in the upper half-plane or on the real axis (one per complex pair),
    /// by ascending `|s|`; eigenvalues within `1e-6` of `z = 1` are left out: the string's
    /// angle, which nothing feeds back, and for the open plant its rigid-body speed (a Jordan
    /// block at `z = 1` that rounding splits by ~1e-8).
    pub fn modes(&self) -> Vec<Mode> {
        let mut m: Vec<Mode> = self
            .z
            .iter()
            .filter(|z| z.im >= 0.0 && (**z - 1.0).norm() > 1e-6)
            .map(|z| Mode::of(*z, self.h))
            .collect();
        m.sort_by(|a, b| a.omega_n().total_cmp(&b.omega_n()));
        m
    }

    /// The complex pairs (`Im s > 0`), by ascending `|s|`.
    pub fn oscillatory(&self) -> Vec<Mode> {
        self.modes()
            .into_iter()
            .filter(|m| m.s.im > 1e-9 * m.s.norm())
            .collect()
    }

    /// The complex pair nearest in frequency (`|s|`, relative) to `omega` (rad/s).
    pub fn nearest(&self, omega: f64) -> Option<Mode> {
        self.oscillatory().into_iter().min_by(|a, b| {
            let d = |m: &Mode| (m.omega_n() / omega).ln().abs();
            d(a).total_cmp(&d(b))
        })
    }

    /// Largest `|z|` of the modes (the string's angle, `z = 1`, left out): below 1 for a
    /// stable loop.
    pub fn spectral_radius(&self) -> f64 {
        self.modes().iter().map(|m| m.z.norm()).fold(0.0, f64::max)
    }

    /// `A^k xi` in scaled coordinates from a perturbation `dx` of the physical state.
    pub fn propagate(&self, dx: &[f64], k: usize) -> Vec<f64> {
        let mut xi =
            DVector::from_iterator(dx.len(), dx.iter().zip(&self.scale).map(|(d, s)| d / s));
        for _ in 0..k {
            xi = &self.A * xi;
        }
        xi.iter().zip(&self.scale).map(|(x, s)| x * s).collect()
    }
}

/// The torsional frequencies of the plant's lumped chain (rad/s, ascending, design §1.6)
/// with the boundary `b`; the free-free rigid-body mode left out.
pub fn chain_frequencies(plant: &Plant, b: Boundary) -> Vec<f64> {
    let w: Vec<f64> = Chain::from_params(plant.params())
        .eigenvalues(b)
        .into_iter()
        .map(|l| l.max(0.0).sqrt())
        .collect();
    let top = w.last().copied().unwrap_or(0.0);
    w.into_iter().filter(|x| *x > 1e-6 * top).collect()
}

/// The closed-loop poles the design expects (design §4.2-4.5): the eigenvalues of the
/// continuous two-mass loop (`closed_loop_matrix`) of the controller's design model and
/// gains in use, with `T_Sigma = T_sigma + T/2` and an ideal estimate; complex pairs in the
/// upper half-plane, by ascending `|s|`.
pub fn design_pairs(ctrl: &Controller) -> Vec<Complex<f64>> {
    let T_Sigma = ctrl.params().T_Sigma();
    let mut p: Vec<Complex<f64>> = closed_loop_matrix(ctrl.design(), T_Sigma, ctrl.gains())
        .complex_eigenvalues()
        .iter()
        .copied()
        .filter(|s| s.im > 1e-9 * s.norm())
        .collect();
    p.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    p
}

/// The loop's first and second torsional modes: its two slowest complex pairs. For a loop
/// that leaves the string's modes in place they are the plant's first two natural
/// frequencies (the open plant: free-free; the stiff PI, which practically clamps the top:
/// fixed-top; `tests/linearize.rs` checks both to 1 %). PI_m splits the string's first mode
/// into two pairs, the images of the design's two closed-loop pairs ([`design_pairs`]): on
/// the default rig at 0.46 and 1.34 rad/s about `Omega_02` = 0.92 rad/s, where the two-mass
/// design puts them at 0.86 and 0.99 rad/s; the string's second mode follows above the
/// plant's second natural frequency (design §10.6). A loop with fewer than two pairs is
/// refused.
pub fn torsional_modes(lin: &Linearization) -> Result<[Mode; 2], String> {
    match lin.oscillatory()[..] {
        [m1, m2, ..] => Ok([m1, m2]),
        _ => Err("the loop has fewer than two complex pairs".into()),
    }
}

/// The same perturbation `dx` (physical units) of the rig's state propagated `k` samples by
/// the nonlinear map and by the linearization: returns both differences from the
/// unperturbed trajectory, for a check of the linearization.
pub fn perturbation_check(
    rig: &Rig,
    op: &Operator,
    lin: &Linearization,
    dx: &[f64],
    k: usize,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let mut base = rig.clone();
    let x0 = plant_state(&base.plant);
    base.plant.set_continuous_state(&x0)?;
    let mut pert = base.clone();
    let mut x = rig_state(&pert);
    if x.len() != dx.len() {
        return Err(format!(
            "perturbation of {} values for {}",
            dx.len(),
            x.len()
        ));
    }
    for (a, d) in x.iter_mut().zip(dx) {
        *a += d;
    }
    set_rig_state(&mut pert, &x)?;
    for _ in 0..k {
        base.step(op);
        pert.step(op);
    }
    let nl = rig_state(&pert)
        .iter()
        .zip(rig_state(&base))
        .map(|(a, b)| a - b)
        .collect();
    Ok((nl, lin.propagate(dx, k)))
}

/// The continuous state of a rig: the plant's, the controller's loop states and, with a
/// Jacobi master, the command the plant holds (module comment).
pub fn rig_state(r: &Rig) -> Vec<f64> {
    let mut x = r.plant.continuous_state();
    x.extend(r.ctrl.loop_state());
    if r.scheme == Scheme::Jacobi {
        x.push(r.m_1R);
    }
    x
}

/// Sets the state [`rig_state`] returns.
pub fn set_rig_state(r: &mut Rig, x: &[f64]) -> Result<(), String> {
    let n_p = 2 * r.plant.n_nodes() + 1;
    let n = n_p + 5 + (r.scheme == Scheme::Jacobi) as usize;
    if x.len() != n {
        return Err(format!("rig state: {n} values expected (got {})", x.len()));
    }
    r.plant.set_continuous_state(&x[..n_p])?;
    let c = &x[n_p..n_p + 5];
    r.ctrl.set_loop_state([c[0], c[1], c[2], c[3], c[4]]);
    if r.scheme == Scheme::Jacobi {
        r.m_1R = x[n_p + 5];
    }
    Ok(())
}
