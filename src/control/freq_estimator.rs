//! Adaptive Kalman-filter estimator of the frequency and damping of an oscillating signal
//! (design §7.1). Pure Rust, no FMI, no allocation per sample.
//!
//! # Signal path (design §7.1)
//! 1. **Low-pass + decimation**: the input (sample time `T_s`) is block-averaged over `M`
//!    samples (integrate-and-dump, a boxcar low-pass with zeros at every multiple of the
//!    decimated sample rate). `M = round(2 pi / (Omega_expected * samples_per_period * T_s))`,
//!    `T_f = M T_s`. The block average of a damped sinusoid `Re(c e^(s t))` is exactly
//!    `Re(c' e^(s k T_f))`, so the poles are preserved (no filter transient, no phase
//!    distortion of the model), and block-averaged white noise stays white at `T_f` with
//!    variance `sigma^2 / M` (used by the bias compensation below).
//!    Default 12 samples per *expected* period: for a true frequency up to 3x off from
//!    `Omega_expected` the true period still spans 4 to 36 decimated samples, well inside
//!    (0, Nyquist).
//! 2. **High-pass**: the signal's mean is removed implicitly by a third Kalman state `b` (a
//!    constant term of the AR model, measurement row `[y_(k-1), y_(k-2), 1]`). For an offset
//!    `d`, `y_k - d` is AR(2), i.e. `y_k = a_1 y_(k-1) + a_2 y_(k-2) + d (1 - a_1 - a_2)`: an
//!    exact DC rejection without the long transient of an IIR high-pass placed well below the
//!    (uncertain) frequency. Slow drift of the mean is followed by the random walk of `b`.
//! 3. **AR(2) Kalman filter**: states `[a_1, a_2, b]` are random walks (variance `q` per
//!    decimated sample for `a_1`, `a_2`; `q_b * R_hat` for `b`). Measurement
//!    `y_k = a_1 y_(k-1) + a_2 y_(k-2) + b + e_k`, `R_hat = var(e_k)` estimated on-line with
//!    exponential forgetting (Sage-Husa: post-fit residual^2 + its covariance part).
//! 4. **Bias compensation** (optional, default on): white measurement noise `v` on the
//!    regressors biases least squares towards zero (`E[phi phi^T] = R_s + sigma_v^2 D`,
//!    `D = diag(1, 1, 0)`), which shifts the frequency by about `sigma_v^2/P_s * cot(theta)
//!    / theta` (relative) — ~1 % at 20 dB SNR when the true period spans ~25 decimated
//!    samples. The update is done in information form with `(phi phi^T - sigma_v^2 D) / R`
//!    instead of `phi phi^T / R` (bias-compensated least squares with the Kalman filter's own
//!    weighting). `sigma_v^2 = sigma_in^2 / M`, `sigma_in^2` from the third difference of the
//!    input at `T_s` (`var = 20 sigma_in^2` for white noise; the oscillation itself, at
//!    `Omega T_s << 1`, contributes `~(Omega T_s)^6`). Assumes broadband (white) noise at the
//!    input; used only when `M >= 8`, the signal power exceeds 10 `sigma_v^2` and the
//!    corrected information matrix stays positive definite.
//! 5. **Adaptation** (design §7.1, change detection): the normalized innovation
//!    `nu^2 / S` (`S = R_hat + phi^T P phi`) is smoothed over `innovation_window` decimated
//!    samples; when the smoothed value exceeds `inflate_threshold` (an abrupt change: its
//!    expectation is 1 while the model fits), `P` is inflated back to its initial size so the
//!    estimate re-converges from the new data; the convergence history restarts.
//!
//! # Estimates
//! Discrete poles `z = r e^(+-j theta)`, `r = sqrt(-a_2)`, `theta = arccos(a_1 / (2 r))`;
//! continuous `s = ln(z) / T_f` gives `Omega_n = |s| = sqrt(ln(r)^2 + theta^2) / T_f`,
//! `zeta = -Re(s)/|s| = -ln(r) / (Omega_n T_f)`, damped frequency `Omega_d = theta / T_f`
//! (design §7.1 `Omega = arccos(a_1 / (2 sqrt(-a_2))) / T_f`; equivalently
//! `-a_2 = exp(-2 zeta Omega_n T_f)`).
//!
//! # Quality indicators (for the auto-tuner, design §7.2)
//! - `oscillating`: complex poles and signal energy clearly above the model's residual
//!   (`prediction_gain = var(y_f) / R_hat >= min_prediction_gain`) and RMS above `min_rms`.
//!   Pure noise gives a gain ~1, a constant signal has no energy: both report `false`.
//! - `sigma_Omega`: 1-sigma of `Omega_d` propagated from the covariance of `[a_1, a_2]`.
//!   Conservative: the filter treats the AR(2) equation error as white, but it is MA(2) with
//!   its zeros at the signal poles; measured errors are ~5x smaller. Use it as a trend.
//! - `converged`: oscillating, at least `min_periods` periods seen since the last (re)start
//!   (reset, inflation or re-decimation), and over the last `conv_window` decimated samples
//!   the spread `(max - min)/mean` of `Omega_d` below `conv_tol`.

use crate::codec::{self, Field};
use crate::state_io::{StateReader, StateResult, StateWriter};
use std::f64::consts::PI;

/// Largest `conv_window` (the history is a fixed array: no allocation per sample).
pub const CONV_WINDOW_MAX: usize = 64;

/// Bias compensation is applied in a step only while its correction `sigma_v^2 / R` is below
/// this fraction of the smallest eigenvalue of the `[a_1, a_2]` information (early on the
/// information is mostly prior and the subtraction would make the update ill-conditioned).
const BC_MAX_STEP_FRACTION: f64 = 0.05;

/// Variance of `a_1`, `a_2` after a re-decimation (the mapped poles are a good prior).
const REDECIMATE_P_A: f64 = 1e-2;

/// Version tag of the serialized state.
const STATE_VERSION: u64 = 1;

/// Configuration (SI units). Build with [`FreqEstimatorConfig::new`] and adjust fields.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreqEstimatorConfig {
    /// Input sample time (s).
    pub T_s: f64,
    /// Expected frequency (rad/s), known within a factor ~3; sets the decimation.
    pub Omega_expected: f64,
    /// Initial decimated samples per expected period (design §7.1: 10-30). Default 10.
    pub samples_per_period: f64,
    /// Samples per *estimated* period after re-decimation (0 = never re-decimate). Default 6.
    pub refined_samples_per_period: f64,
    /// Random-walk variance of `a_1`, `a_2` per decimated sample. Default 1e-8.
    pub q: f64,
    /// Random-walk variance of the offset state `b`, relative to `R_hat`. Default 1e-2.
    pub q_b: f64,
    /// Initial (and inflated) variance of `a_1`, `a_2`. Default 10.
    pub p0: f64,
    /// Threshold on the smoothed normalized innovation (expectation 1). Default 10.
    pub inflate_threshold: f64,
    /// Smoothing of the normalized innovation (decimated samples). Default 4.
    pub innovation_window: f64,
    /// Decimated samples before change detection is armed after a (re)start. Default 8.
    pub detect_holdoff: u64,
    /// Memory of the measurement-noise estimate `R_hat` (decimated samples). Default 50.
    pub R_memory: f64,
    /// Bias compensation for white noise on the regressors. Default true.
    pub bias_compensation: bool,
    /// Window (decimated samples) of the `converged` test, 2..=CONV_WINDOW_MAX. Default 8.
    pub conv_window: usize,
    /// Relative tolerance of the `converged` test. Default 2e-3.
    pub conv_tol: f64,
    /// Periods seen since the last (re)start before `converged` may be true. Default 1.5.
    pub min_periods: f64,
    /// `var(y_f) / R_hat` needed to report an oscillation. Default 20.
    pub min_prediction_gain: f64,
    /// RMS (units of the input) needed to report an oscillation. Default 0.
    pub min_rms: f64,
}

impl FreqEstimatorConfig {
    /// Defaults for everything but the sample time and the expected frequency.
    pub fn new(T_s: f64, Omega_expected: f64) -> Self {
        FreqEstimatorConfig {
            T_s,
            Omega_expected,
            samples_per_period: 10.0,
            refined_samples_per_period: 6.0,
            q: 1e-8,
            q_b: 1e-2,
            p0: 10.0,
            inflate_threshold: 10.0,
            innovation_window: 4.0,
            detect_holdoff: 8,
            R_memory: 50.0,
            bias_compensation: true,
            conv_window: 8,
            conv_tol: 2e-3,
            min_periods: 1.5,
            min_prediction_gain: 20.0,
            min_rms: 0.0,
        }
    }
}

/// One estimate (design §7.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreqEstimate {
    /// Damped frequency `theta / T_f` (rad/s); 0 when the poles are not complex.
    pub Omega_d: f64,
    /// Natural frequency `|s|` (rad/s); 0 when the poles are not complex.
    pub Omega_n: f64,
    /// Damping ratio `-Re(s)/|s|`; 0 when the poles are not complex.
    pub zeta: f64,
    /// 1-sigma uncertainty of `Omega_d` (rad/s) from the Kalman covariance.
    pub sigma_Omega: f64,
    /// An oscillation is present (complex poles, enough signal energy).
    pub oscillating: bool,
    /// The estimate is stable (see module doc).
    pub converged: bool,
    /// Periods of the estimated frequency seen since the last (re)start.
    pub periods_seen: f64,
}

type M3 = [[f64; 3]; 3];

/// Inverse of a symmetric 3x3 matrix, `None` unless positive definite (leading minors).
fn inv_spd3(m: &M3) -> Option<M3> {
    let m00 = m[0][0];
    let minor2 = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
    let c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
    let c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
    let det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
    if !(m00 > 0.0 && minor2 > 0.0 && det > 0.0 && det.is_finite()) {
        return None;
    }
    let c11 = m[0][0] * m[2][2] - m[0][2] * m[2][0];
    let c12 = -(m[0][0] * m[1][2] - m[0][2] * m[1][0]);
    let c22 = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let inv = [
        [c00 / det, c01 / det, c02 / det],
        [c01 / det, c11 / det, c12 / det],
        [c02 / det, c12 / det, c22 / det],
    ];
    if inv.iter().flatten().all(|x| x.is_finite()) {
        Some(inv)
    } else {
        None
    }
}

/// Smallest eigenvalue of the upper-left 2x2 block of a symmetric matrix.
fn lambda_min2(m: &M3) -> f64 {
    let h = 0.5 * (m[0][0] + m[1][1]);
    let d = 0.5 * (m[0][0] - m[1][1]);
    h - (d * d + m[0][1] * m[0][1]).sqrt()
}

fn mat_vec(m: &M3, v: &[f64; 3]) -> [f64; 3] {
    let mut r = [0.0; 3];
    for i in 0..3 {
        r[i] = m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2];
    }
    r
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn symmetrize(m: &mut M3) {
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        let v = 0.5 * (m[i][j] + m[j][i]);
        m[i][j] = v;
        m[j][i] = v;
    }
}

/// Poles of the AR(2) model → (Omega_d, Omega_n, zeta, dOmega_d/d[a_1, a_2]) (design §7.1).
fn ar2_to_modal(a_1: f64, a_2: f64, T_f: f64) -> Option<(f64, f64, f64, [f64; 2])> {
    // complex poles z = r e^(+-j theta) iff a_1^2 + 4 a_2 < 0
    let disc = a_1 * a_1 + 4.0 * a_2;
    if disc.is_nan() || disc >= 0.0 {
        return None;
    }
    let r = (-a_2).sqrt();
    let c = (a_1 / (2.0 * r)).clamp(-1.0, 1.0);
    let theta = c.acos();
    let ln_r = r.ln();
    // s = ln(z)/T_f = (ln r + j theta)/T_f
    let Omega_n = (ln_r * ln_r + theta * theta).sqrt() / T_f;
    let Omega_d = theta / T_f;
    let zeta = -ln_r / (Omega_n * T_f);
    let s = (1.0 - c * c).sqrt().max(1e-12);
    let g = [
        -1.0 / s / T_f / (2.0 * r),
        -1.0 / s / T_f * a_1 / (4.0 * r * r * r),
    ];
    Some((Omega_d, Omega_n, zeta, g))
}

/// Adaptive AR(2) Kalman frequency estimator (design §7.1). See the module documentation.
#[derive(Clone, Debug)]
pub struct FreqEstimator {
    cfg: FreqEstimatorConfig,
    /// Initial decimation factor (from the configuration).
    M0: u64,
    // --- dynamic state (serialized) ---
    /// Current decimation factor and decimated sample time `T_f = M T_s`.
    M: u64,
    T_f: f64,
    /// Re-decimations since `new`/`reset`.
    redecimations: u64,
    /// Valid entries of `u_hist`; whether the Kalman prior has been set.
    hist_len: u64,
    started: bool,
    /// Block-average accumulator and count.
    acc: f64,
    acc_n: u64,
    /// Last three inputs (for the third difference) and their count (saturating at 3).
    y_hist: [f64; 3],
    n_in: u64,
    /// Input noise variance estimate (third difference / 20) and its update count.
    sigma2_in: f64,
    n_sigma: u64,
    /// Decimated samples `y_f(k-1)`, `y_f(k-2)`, `y_f(k-3)` and their total count.
    u_hist: [f64; 3],
    n_dec: u64,
    /// Kalman state `[a_1, a_2, b]`, covariance, measurement noise variance.
    theta: [f64; 3],
    P: M3,
    R_hat: f64,
    /// Kalman updates in total and since the last (re)start.
    n_upd: u64,
    n_since: u64,
    /// Smoothed normalized innovation.
    eta: f64,
    inflations: u64,
    /// Exponential mean / variance of the decimated signal.
    u_mean: f64,
    u_var: f64,
    /// Whether the last update applied the bias compensation.
    bc_active: bool,
    /// Ring buffer of `Omega_d` (0 = none) since the last (re)start.
    conv_buf: [f64; CONV_WINDOW_MAX],
    conv_len: u64,
    conv_pos: u64,
}

impl FreqEstimator {
    pub fn new(cfg: &FreqEstimatorConfig) -> Result<Self, String> {
        let c = cfg;
        let pos = |v: f64, name: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("FreqEstimator: {name} must be finite and > 0"))
            }
        };
        pos(c.T_s, "T_s")?;
        pos(c.Omega_expected, "Omega_expected")?;
        pos(c.samples_per_period, "samples_per_period")?;
        pos(c.p0, "p0")?;
        pos(c.inflate_threshold, "inflate_threshold")?;
        pos(c.innovation_window, "innovation_window")?;
        pos(c.R_memory, "R_memory")?;
        pos(c.conv_tol, "conv_tol")?;
        if !(c.q.is_finite() && c.q >= 0.0 && c.q_b.is_finite() && c.q_b >= 0.0) {
            return Err("FreqEstimator: q, q_b must be finite and >= 0".into());
        }
        if !(c.min_periods.is_finite()
            && c.min_periods >= 0.0
            && c.min_prediction_gain.is_finite()
            && c.min_prediction_gain >= 0.0
            && c.min_rms.is_finite()
            && c.min_rms >= 0.0)
        {
            return Err(
                "FreqEstimator: min_periods, min_prediction_gain, min_rms must be finite and >= 0"
                    .into(),
            );
        }
        if !(2..=CONV_WINDOW_MAX).contains(&c.conv_window) {
            return Err(format!(
                "FreqEstimator: conv_window must be in 2..={CONV_WINDOW_MAX}"
            ));
        }
        // design §7.1 decimation: T_f = M T_s ~ expected period / samples_per_period
        let T_period = 2.0 * PI / c.Omega_expected;
        let M_real = (T_period / (c.samples_per_period * c.T_s)).round();
        if !(M_real.is_finite() && M_real < 1e12) {
            return Err("FreqEstimator: decimation factor out of range".into());
        }
        let M = (M_real as u64).max(1);
        let T_f = M as f64 * c.T_s;
        if T_period / T_f < 3.0 {
            return Err(format!(
                "FreqEstimator: input sample time {} s too coarse for Omega_expected {} rad/s \
                 (needs >= 3 samples per expected period)",
                c.T_s, c.Omega_expected
            ));
        }
        if !(c.refined_samples_per_period == 0.0 || c.refined_samples_per_period >= 3.0) {
            return Err("FreqEstimator: refined_samples_per_period must be 0 or >= 3".into());
        }
        let mut e = FreqEstimator {
            cfg: *c,
            M0: M,
            M,
            T_f,
            redecimations: 0,
            hist_len: 0,
            started: false,
            acc: 0.0,
            acc_n: 0,
            y_hist: [0.0; 3],
            n_in: 0,
            sigma2_in: 0.0,
            n_sigma: 0,
            u_hist: [0.0; 3],
            n_dec: 0,
            theta: [0.0; 3],
            P: [[0.0; 3]; 3],
            R_hat: 0.0,
            n_upd: 0,
            n_since: 0,
            eta: 1.0,
            inflations: 0,
            u_mean: 0.0,
            u_var: 0.0,
            bc_active: false,
            conv_buf: [0.0; CONV_WINDOW_MAX],
            conv_len: 0,
            conv_pos: 0,
        };
        e.reset();
        Ok(e)
    }

    /// Back to the state after `new` (configuration kept).
    pub fn reset(&mut self) {
        self.M = self.M0;
        self.T_f = self.M0 as f64 * self.cfg.T_s;
        self.redecimations = 0;
        self.hist_len = 0;
        self.started = false;
        self.acc = 0.0;
        self.acc_n = 0;
        self.y_hist = [0.0; 3];
        self.n_in = 0;
        self.sigma2_in = 0.0;
        self.n_sigma = 0;
        self.u_hist = [0.0; 3];
        self.n_dec = 0;
        self.theta = [0.0; 3];
        self.P = [[0.0; 3]; 3];
        self.R_hat = 0.0;
        self.n_upd = 0;
        self.n_since = 0;
        self.eta = 1.0;
        self.inflations = 0;
        self.u_mean = 0.0;
        self.u_var = 0.0;
        self.bc_active = false;
        self.conv_buf = [0.0; CONV_WINDOW_MAX];
        self.conv_len = 0;
        self.conv_pos = 0;
    }

    pub fn config(&self) -> &FreqEstimatorConfig {
        &self.cfg
    }
    /// Decimated sample time `T_f` (s).
    pub fn T_f(&self) -> f64 {
        self.T_f
    }
    /// Current decimation factor `M` (`T_f = M T_s`).
    pub fn decimation(&self) -> u64 {
        self.M
    }
    /// Number of re-decimations (switches of `T_f` to the estimated frequency).
    pub fn redecimation_count(&self) -> u64 {
        self.redecimations
    }
    /// AR(2) parameters `[a_1, a_2]` and the offset state `b`.
    pub fn ar_parameters(&self) -> [f64; 3] {
        self.theta
    }
    /// Trace of the covariance of `[a_1, a_2]` (0 before the filter started).
    pub fn covariance_trace(&self) -> f64 {
        self.P[0][0] + self.P[1][1]
    }
    /// Number of covariance inflations (detected abrupt changes) since `new`/`reset`.
    pub fn inflation_count(&self) -> u64 {
        self.inflations
    }
    /// Decimated updates since the last (re)start (reset or inflation).
    pub fn updates_since_restart(&self) -> u64 {
        self.n_since
    }
    /// Estimated measurement noise variance `R_hat` of the AR(2) equation error.
    pub fn R_hat(&self) -> f64 {
        self.R_hat
    }
    /// `var(y_f) / R_hat`: ~1 for noise, large for a clean oscillation.
    pub fn prediction_gain(&self) -> f64 {
        if self.R_hat > 0.0 {
            self.u_var / self.R_hat
        } else {
            0.0
        }
    }
    /// Smoothed normalized innovation (expectation 1 while the model fits).
    pub fn normalized_innovation(&self) -> f64 {
        self.eta
    }
    /// Whether the last update used the bias compensation.
    pub fn bias_compensation_active(&self) -> bool {
        self.bc_active
    }
    /// Whether an oscillation is currently detected.
    pub fn oscillation_present(&self) -> bool {
        self.estimate().is_some_and(|e| e.oscillating)
    }
    /// Whether the estimate is converged (see module doc).
    pub fn converged(&self) -> bool {
        self.estimate().is_some_and(|e| e.converged)
    }

    /// One input sample (at `T_s`). `Some(..)` when a decimated Kalman update happened.
    pub fn update(&mut self, y: f64) -> Option<FreqEstimate> {
        if !y.is_finite() {
            return None; // a non-finite sample is ignored (never poisons the state)
        }
        self.update_noise(y);
        // design §7.1 low-pass + decimation: block average over M input samples
        self.acc += y;
        self.acc_n += 1;
        if self.acc_n < self.M {
            return None;
        }
        let u = self.acc / self.M as f64;
        self.acc = 0.0;
        self.acc_n = 0;
        self.update_decimated(u)
    }

    /// Input noise variance from the third difference (white noise: var = 20 sigma^2).
    fn update_noise(&mut self, y: f64) {
        if self.n_in >= 3 {
            let d = y - 3.0 * self.y_hist[0] + 3.0 * self.y_hist[1] - self.y_hist[2];
            self.n_sigma += 1;
            // memory: one expected period of input samples (at least 100)
            let mem = (self.M as f64 * self.cfg.samples_per_period).max(100.0);
            let alpha = (1.0 / self.n_sigma as f64).max(1.0 / mem);
            self.sigma2_in += alpha * (d * d / 20.0 - self.sigma2_in);
        } else {
            self.n_in += 1;
        }
        self.y_hist = [y, self.y_hist[0], self.y_hist[1]];
    }

    fn update_decimated(&mut self, u: f64) -> Option<FreqEstimate> {
        // signal statistics (memory: ~3 initial expected periods, covers a 3x lower frequency)
        self.n_dec += 1;
        let alpha_v = (1.0 / self.n_dec as f64).max(1.0 / (3.0 * self.cfg.samples_per_period));
        let d = u - self.u_mean;
        self.u_mean += alpha_v * d;
        self.u_var = (1.0 - alpha_v) * (self.u_var + alpha_v * d * d);

        let need = if self.started { 2 } else { 3 };
        if self.hist_len < need {
            self.u_hist = [u, self.u_hist[0], self.u_hist[1]];
            self.hist_len += 1;
            if !self.started && self.hist_len == 3 {
                self.start_filter();
            }
            return None;
        }
        let phi = [self.u_hist[0], self.u_hist[1], 1.0];
        self.u_hist = [u, self.u_hist[0], self.u_hist[1]];
        self.kalman_step(&phi, u);
        let est = self.estimate();
        // convergence history
        let w = CONV_WINDOW_MAX as u64;
        self.conv_buf[self.conv_pos as usize] = est.map_or(0.0, |e| e.Omega_d);
        self.conv_pos = (self.conv_pos + 1) % w;
        self.conv_len = (self.conv_len + 1).min(w);
        if let Some(e) = est {
            self.maybe_redecimate(&e);
        }
        self.estimate()
    }

    /// Relative spread `(max - min)/mean` of the last `n` entries of the Omega_d history.
    fn recent_spread(&self, n: usize) -> Option<f64> {
        if (self.conv_len as usize) < n {
            return None;
        }
        let w = CONV_WINDOW_MAX;
        let (mut lo, mut hi, mut sum) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
        for i in 0..n {
            let v = self.conv_buf[(self.conv_pos as usize + w - 1 - i) % w];
            lo = lo.min(v);
            hi = hi.max(v);
            sum += v;
        }
        (lo > 0.0).then(|| (hi - lo) / (sum / n as f64))
    }

    /// Adaptive decimation: once a coarse, stable oscillation is seen whose period spans
    /// outside [N_r/1.5, 1.5 N_r] decimated samples (`N_r = refined_samples_per_period`),
    /// switch `T_f` to `N_r` samples per estimated period. The LS AR(2) estimate at 20 dB
    /// is far more accurate at ~5-8 samples per period than at 20+ (noise on the regressors,
    /// conditioning), while the initial decimation must stay safe for a true frequency up to
    /// 3x above the expected one. The poles are mapped exactly, `z' = z^(M'/M)`.
    fn maybe_redecimate(&mut self, e: &FreqEstimate) {
        let N_r = self.cfg.refined_samples_per_period;
        if N_r == 0.0 || !e.oscillating || self.n_since < 6 || e.Omega_d <= 0.0 {
            return;
        }
        if !self.recent_spread(4).is_some_and(|s| s < 0.05) {
            return;
        }
        let N_est = 2.0 * PI / (e.Omega_d * self.T_f);
        if (N_r / 1.5..=N_r * 1.5).contains(&N_est) {
            return;
        }
        let M_new = (2.0 * PI / (e.Omega_d * N_r * self.cfg.T_s)).round();
        let M_new = (M_new.max(1.0) as u64).clamp((self.M0 / 4).max(1), self.M0 * 4);
        if M_new == self.M {
            return;
        }
        let rho = M_new as f64 / self.M as f64;
        let [a_1, a_2, b] = self.theta;
        let r = (-a_2).sqrt();
        let theta = (a_1 / (2.0 * r)).clamp(-1.0, 1.0).acos();
        let (r_n, theta_n) = (r.powf(rho), (theta * rho).min(0.9 * PI));
        let (a_1n, a_2n) = (2.0 * r_n * theta_n.cos(), -r_n * r_n);
        let den = 1.0 - a_1 - a_2;
        let mean = if den.abs() > 1e-6 {
            b / den
        } else {
            self.u_mean
        };
        let gain = (1.0 + a_1n * a_1n + a_2n * a_2n) / (1.0 + a_1 * a_1 + a_2 * a_2);
        self.R_hat = (self.R_hat * gain / rho).max(self.R_floor());
        self.theta = [a_1n, a_2n, mean * (1.0 - a_1n - a_2n)];
        let pb = self.cfg.p0 * (self.u_var + self.u_mean * self.u_mean + self.R_hat);
        self.P = [
            [REDECIMATE_P_A, 0.0, 0.0],
            [0.0, REDECIMATE_P_A, 0.0],
            [0.0, 0.0, pb],
        ];
        self.M = M_new;
        self.T_f = M_new as f64 * self.cfg.T_s;
        self.acc = 0.0;
        self.acc_n = 0;
        self.hist_len = 0;
        self.redecimations += 1;
        self.restart_history();
    }

    /// Prior of the Kalman filter once three decimated samples give the signal scale.
    fn start_filter(&mut self) {
        let [u0, u1, u2] = self.u_hist;
        let scale2 =
            u0 * u0 + u1 * u1 + u2 * u2 + (u0 - u1).powi(2) + (u1 - u2).powi(2) + f64::MIN_POSITIVE;
        // prior: undamped oscillation at the expected frequency, weak (p0)
        let theta_e = self.cfg.Omega_expected * self.T_f;
        let a_1 = 2.0 * theta_e.cos();
        let a_2 = -1.0;
        self.theta = [a_1, a_2, (1.0 - a_1 - a_2) * (u0 + u1 + u2) / 3.0];
        self.P = [
            [self.cfg.p0, 0.0, 0.0],
            [0.0, self.cfg.p0, 0.0],
            [0.0, 0.0, self.cfg.p0 * scale2],
        ];
        self.R_hat = 1e-4 * scale2;
        self.n_since = 0;
        self.eta = 1.0;
        self.started = true;
    }

    /// Restart the convergence bookkeeping (after an inflation).
    fn restart_history(&mut self) {
        self.n_since = 0;
        self.conv_len = 0;
        self.conv_pos = 0;
        self.eta = 1.0;
    }

    fn R_floor(&self) -> f64 {
        1e-14 * (self.u_mean * self.u_mean + self.u_var) + f64::MIN_POSITIVE.sqrt()
    }

    fn kalman_step(&mut self, phi: &[f64; 3], u: f64) {
        let cfg = self.cfg;
        // prediction: random walk
        let mut Pm = self.P;
        Pm[0][0] += cfg.q;
        Pm[1][1] += cfg.q;
        Pm[2][2] += cfg.q_b * self.R_hat;
        // innovation (design §7.1 measurement row [y_(k-1), y_(k-2)], plus 1 for the offset b)
        let nu = u - dot(phi, &self.theta);
        let Pphi = mat_vec(&Pm, phi);
        let S = self.R_hat + dot(phi, &Pphi);
        let nis = if S > 0.0 { nu * nu / S } else { 0.0 };
        // design §7.1 adaptation: inflate the covariance on an abrupt change
        self.eta += (nis - self.eta) / cfg.innovation_window.max(1.0);
        if self.n_since >= cfg.detect_holdoff && self.eta > cfg.inflate_threshold {
            let pb = cfg.p0 * (self.u_var + self.u_mean * self.u_mean + self.R_hat);
            Pm[0][0] += cfg.p0;
            Pm[1][1] += cfg.p0;
            Pm[2][2] += pb;
            self.inflations += 1;
            self.restart_history();
        }
        let R = self.R_hat.max(self.R_floor());
        // bias compensation: noise variance of the block average (white input noise)
        let sigma2_v = self.sigma2_in / self.M as f64;
        let want_bc = cfg.bias_compensation
            && self.M >= 8
            && self.n_sigma >= 3 * self.M
            && self.u_var > 10.0 * sigma2_v
            && sigma2_v > 0.0;
        self.bc_active = false;
        let done = self.information_update(&Pm, phi, nu, R, want_bc, sigma2_v);
        if !done {
            // covariance-form fallback (standard Kalman update)
            let K = [Pphi[0] / S, Pphi[1] / S, Pphi[2] / S];
            if S > 0.0 && K.iter().all(|x| x.is_finite()) {
                for i in 0..3 {
                    self.theta[i] += K[i] * nu;
                    for j in 0..3 {
                        Pm[i][j] -= K[i] * Pphi[j];
                    }
                }
                symmetrize(&mut Pm);
            }
            self.P = Pm;
        }
        self.update_measurement_noise(phi, u);
    }

    /// The information-form update of `theta` and `P` from the predicted covariance `Pm`,
    /// with the bias compensation of the block average's noise `sigma2_v` first when
    /// `want_bc` (dropped when its correction is too large or the update not finite).
    /// Returns whether an update was applied.
    fn information_update(
        &mut self,
        Pm: &[[f64; 3]; 3],
        phi: &[f64; 3],
        nu: f64,
        R: f64,
        want_bc: bool,
        sigma2_v: f64,
    ) -> bool {
        if let Some(Ym) = inv_spd3(Pm) {
            for &bc in if want_bc {
                &[true, false][..]
            } else {
                &[false][..]
            } {
                let c = if bc { sigma2_v } else { 0.0 };
                let mut Y = Ym;
                for i in 0..3 {
                    for j in 0..3 {
                        Y[i][j] += phi[i] * phi[j] / R;
                    }
                }
                if bc {
                    // apply only while this step's correction is small against the
                    // information gathered in the weakest [a_1, a_2] direction
                    if c / R > BC_MAX_STEP_FRACTION * lambda_min2(&Y) {
                        continue;
                    }
                    Y[0][0] -= c / R;
                    Y[1][1] -= c / R;
                }
                if let Some(P) = inv_spd3(&Y) {
                    // theta = theta^- + P (phi nu + c D theta^-) / R
                    let g = [
                        phi[0] * nu + c * self.theta[0],
                        phi[1] * nu + c * self.theta[1],
                        phi[2] * nu,
                    ];
                    let dth = mat_vec(&P, &g);
                    let th = [
                        self.theta[0] + dth[0] / R,
                        self.theta[1] + dth[1] / R,
                        self.theta[2] + dth[2] / R,
                    ];
                    if th.iter().all(|x| x.is_finite()) {
                        self.theta = th;
                        self.P = P;
                        symmetrize(&mut self.P);
                        self.bc_active = bc;
                        return true;
                    }
                }
            }
        }
        false
    }

    /// On-line measurement noise `R_hat` after the update.
    fn update_measurement_noise(&mut self, phi: &[f64; 3], u: f64) {
        // on-line measurement noise (Sage-Husa): E[eps_post^2 + phi^T P phi] = R
        self.n_upd += 1;
        self.n_since += 1;
        let eps = u - dot(phi, &self.theta);
        let pp = dot(phi, &mat_vec(&self.P, phi));
        let alpha = (1.0 / self.n_upd as f64).max(1.0 / self.cfg.R_memory);
        // residual clipped at 5 sigma: one outlier must not ruin R_hat for R_memory samples
        let eps2 = (eps * eps).min(25.0 * self.R_hat);
        self.R_hat += alpha * (eps2 + pp.max(0.0) - self.R_hat);
        self.R_hat = self.R_hat.max(self.R_floor());
    }

    /// The current estimate; `None` before the Kalman filter has run.
    pub fn estimate(&self) -> Option<FreqEstimate> {
        if self.n_upd == 0 {
            return None;
        }
        let cfg = &self.cfg;
        let [a_1, a_2, _] = self.theta;
        let energetic = self.prediction_gain() >= cfg.min_prediction_gain
            && self.u_var.sqrt() >= cfg.min_rms
            && self.u_var > 0.0;
        let Some((Omega_d, Omega_n, zeta, g)) = ar2_to_modal(a_1, a_2, self.T_f) else {
            return Some(FreqEstimate {
                Omega_d: 0.0,
                Omega_n: 0.0,
                zeta: 0.0,
                sigma_Omega: f64::INFINITY,
                oscillating: false,
                converged: false,
                periods_seen: 0.0,
            });
        };
        let var = g[0] * g[0] * self.P[0][0]
            + 2.0 * g[0] * g[1] * self.P[0][1]
            + g[1] * g[1] * self.P[1][1];
        let sigma_Omega = var.max(0.0).sqrt();
        let periods_seen = self.n_since as f64 * Omega_d * self.T_f / (2.0 * PI);
        let oscillating = energetic;
        let converged = oscillating
            && periods_seen >= cfg.min_periods
            && self
                .recent_spread(cfg.conv_window)
                .is_some_and(|sp| sp <= cfg.conv_tol);
        Some(FreqEstimate {
            Omega_d,
            Omega_n,
            zeta,
            sigma_Omega,
            oscillating,
            converged,
            periods_seen,
        })
    }

    /// Serializes the dynamic state (the configuration is not written; `read_state` checks
    /// that the decimation and the convergence window match).
    pub fn write_state(&self, w: &mut StateWriter) {
        self.put(w);
    }

    /// Restores a state written by [`write_state`](Self::write_state) by an estimator with
    /// the same configuration. On error `self` is left unchanged.
    pub fn read_state(&mut self, r: &mut StateReader) -> StateResult<()> {
        codec::restore(self, r)
    }

    /// The configuration a state must have been written with (`M0`, `conv_window`).
    fn base_decimation(&self) -> u64 {
        self.M0
    }
    fn check_base_decimation(&mut self, M0: u64) -> StateResult<()> {
        if M0 == self.M0 {
            Ok(())
        } else {
            Err("FreqEstimator state: written with another configuration".into())
        }
    }
    fn conv_window(&self) -> u64 {
        self.cfg.conv_window as u64
    }
    fn check_conv_window(&mut self, n: u64) -> StateResult<()> {
        if n == self.conv_window() {
            Ok(())
        } else {
            Err("FreqEstimator state: written with another configuration".into())
        }
    }

    /// The ranges of a state just read, and the decimated sample time of its decimation.
    fn check_state(&mut self) -> StateResult<()> {
        if self.M == 0 || self.M > 4 * self.M0 {
            return Err("FreqEstimator state: decimation out of range".into());
        }
        self.T_f = self.M as f64 * self.cfg.T_s;
        if self.acc_n >= self.M
            || self.n_in > 3
            || self.hist_len > 3
            || self.conv_len > CONV_WINDOW_MAX as u64
            || self.conv_pos >= CONV_WINDOW_MAX as u64
        {
            return Err("FreqEstimator state: counters out of range".into());
        }
        Ok(())
    }
}

crate::state_codec! {
    FreqEstimator, tag STATE_VERSION, "FreqEstimator state", check FreqEstimator::check_state;
    (FreqEstimator::base_decimation, FreqEstimator::check_base_decimation),
    (FreqEstimator::conv_window, FreqEstimator::check_conv_window),
    M, redecimations, hist_len, started, acc, acc_n, y_hist, n_in, sigma2_in, n_sigma, u_hist,
    n_dec, theta, P, R_hat, n_upd, n_since, eta, inflations, u_mean, u_var, bc_active,
    conv_buf, conv_len, conv_pos
}

#[cfg(test)]
mod tests;
