"""Metrics of design §9, each a pure function of sampled signals (numpy only).

First-mode damping is computed two ways:
- `log_decrement_damping`: the design §9 definition, logarithmic decrement of successive peaks.
  On the distributed plant the raw signal carries wave-propagation components (higher
  string modes, reflections of the torsional wave) whose wiggles create extra local peaks
  and bias the decrement; it is kept as the design's figure.
- `modal_damping` (matrix-pencil modal fit): fits a sum of damped exponentials to the
  response and returns the dominant oscillatory pair. This separates the first mode from the
  wave components, so the validation report uses it as "first-mode damping".
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional

import numpy as np


def window(t: np.ndarray, x: np.ndarray, t0: float, t1: float | None = None) -> np.ndarray:
    m = t >= t0
    if t1 is not None:
        m &= t <= t1
    return x[m]


def stick_slip_severity(omega_2: np.ndarray) -> float:
    """SSS = (max omega_2 - min omega_2) / (2 mean omega_2) over a settled window (design §9)."""
    mean = float(np.mean(omega_2))
    if mean == 0.0:
        return float("inf")
    return float((np.max(omega_2) - np.min(omega_2)) / (2.0 * mean))


# --- the stick-slip-free verdict ----------------------------------------------------------

SSS_FREE = 0.1  # design §9 / S2: stick-slip-free needs SSS < 0.1 over the settled window
SPEED_TOL = 0.05  # and the mean bit speed within 5 % of the reference
# and the torque command m_1R within 20 kN.m peak to peak (40 % of the default M_max 50 kN.m):
# a loop that chatters its command turns the bit smoothly but too fast, with a tiny SSS
M_CMD_P2P_MAX = 20e3


def speed_error(omega_2: np.ndarray, omega_ref: float) -> float:
    """Relative error of the mean bit speed, |mean omega_2 - omega_ref| / |omega_ref|."""
    if omega_ref == 0.0:
        return float("inf")
    return float(abs(np.mean(omega_2) - omega_ref) / abs(omega_ref))


def healthy(speed_err, m_cmd_p2p):
    """The loop is healthy over the settled window: mean bit speed within SPEED_TOL of the
    reference and the torque command's peak-to-peak below M_CMD_P2P_MAX (N.m). Scalars or
    arrays (elementwise); NaN (no settled window) is not healthy."""
    return np.logical_and(np.less_equal(speed_err, SPEED_TOL),
                          np.less(m_cmd_p2p, M_CMD_P2P_MAX))


def stick_slip_free(sss, speed_err, m_cmd_p2p):
    """The stick-slip-free verdict of every report, test and sweep: SSS < SSS_FREE and a
    healthy loop (`healthy`). Scalars or arrays (elementwise); NaN counts as not free."""
    return np.logical_and(np.less(sss, SSS_FREE), healthy(speed_err, m_cmd_p2p))


def settled_verdict(omega_2: np.ndarray, m_1R: np.ndarray, omega_ref: float) -> dict:
    """The settled-window figures behind the verdict: SSS, speed error, command
    peak-to-peak, healthy and stick_slip_free (bools)."""
    sss = stick_slip_severity(omega_2)
    err = speed_error(omega_2, omega_ref)
    p2p = torque_peak_to_peak(m_1R)
    return {"SSS": sss, "speed_error": err, "m_1R_p2p": p2p,
            "healthy": bool(healthy(err, p2p)),
            "stick_slip_free": bool(stick_slip_free(sss, err, p2p))}


def iae(t: np.ndarray, err: np.ndarray) -> float:
    """Integral of the absolute error (trapezoidal), e.g. of omega_R_op - omega_1 (design §9)."""
    a = np.abs(err)
    return float(np.sum(0.5 * (a[1:] + a[:-1]) * np.diff(t)))


def log_decrement_damping(t: np.ndarray, x: np.ndarray, n_peaks: int = 4) -> float:
    """Damping ratio of the dominant oscillation of x from the logarithmic decrement over
    n_peaks periods (design §9). Amplitudes are taken peak to next trough, so the result does
    not depend on the (possibly not yet reached) final value; 1.0 when x does not
    oscillate. Every local extremum counts, which is why wiggles of higher modes fool it."""
    x = np.asarray(x, dtype=float)
    d = np.diff(x)
    ext = [i for i in range(1, len(x) - 1) if d[i - 1] * d[i] < 0 or (d[i - 1] != 0 and d[i] == 0)]
    if len(ext) < 3:
        return 1.0  # no oscillation: aperiodic
    amp = np.abs(np.diff(x[ext]))  # half-cycle swings
    n = min(2 * n_peaks, len(amp) - 1)
    if n < 2 or amp[n] <= 0 or amp[0] <= 0:
        return 1.0
    delta = 2.0 * np.log(amp[0] / amp[n]) / n  # per period (two half-cycles)
    return float(delta / np.sqrt(4 * np.pi**2 + delta**2))


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


# --- matrix-pencil modal fit ------------------------------------------------------------


@dataclass
class Mode:
    s: complex  # continuous-time pole (1/s)
    amplitude: float  # |residue| of the pair (signal units; both halves of the pair)
    energy: float  # integral of the pair's squared contribution over the fitted window

    @property
    def omega_n(self) -> float:
        """Undamped natural frequency |s| (rad/s)."""
        return float(abs(self.s))

    @property
    def omega_d(self) -> float:
        """Damped frequency Im s (rad/s)."""
        return float(abs(self.s.imag))

    @property
    def zeta(self) -> float:
        """Damping ratio -Re s / |s|."""
        return float(-self.s.real / abs(self.s)) if self.s != 0 else 1.0


def matrix_pencil(y: np.ndarray, dt: float, order: int, pencil: Optional[int] = None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Matrix-pencil fit y_k ~ sum_i R_i z_i^k (Hua & Sarkar 1990). Returns the continuous
    poles s_i = ln(z_i)/dt and residues R_i (complex), `order` of them."""
    y = np.asarray(y, dtype=float)
    n = len(y)
    L = pencil if pencil is not None else n // 3
    if not (order <= L <= n - order):
        raise ValueError("pencil parameter out of range")
    Y = np.lib.stride_tricks.sliding_window_view(y, L + 1)  # (n-L) x (L+1) Hankel
    _, _, Vh = np.linalg.svd(Y, full_matrices=False)
    V = Vh[:order].conj().T  # (L+1) x order, dominant right singular vectors
    V1, V2 = V[:-1], V[1:]
    z = np.linalg.eigvals(np.linalg.pinv(V1) @ V2)
    Z = np.vander(z, n, increasing=True).T  # n x order
    R, *_ = np.linalg.lstsq(Z, y.astype(complex), rcond=None)
    s = np.log(z.astype(complex)) / dt
    return s, R


def modal_fit(t: np.ndarray, x: np.ndarray, t0: float, t1: float, dt_fit: float = 0.05,
              order: int = 8, f_max: Optional[float] = None) -> List[Mode]:
    """Oscillatory modes of x over [t0, t1] by the matrix pencil, after resampling to dt_fit
    (block mean, which also low-passes the wave components above the fit's Nyquist rate).
    Returns the oscillatory pairs (Im s > 0, below f_max rad/s if given), most energetic
    first. The constant (final value) and real poles are fitted but not returned."""
    sel = (t >= t0) & (t <= t1)
    tt, xx = t[sel], x[sel]
    dt = float(np.median(np.diff(tt)))
    k = max(1, int(round(dt_fit / dt)))
    m = len(xx) // k
    y = xx[: m * k].reshape(m, k).mean(axis=1)
    s, R = matrix_pencil(y, k * dt, order)
    T_win = m * k * dt
    modes = []
    for si, ri in zip(s, R):
        if si.imag <= 1e-9:
            continue
        if f_max is not None and si.imag > f_max:
            continue
        a = 2.0 * abs(ri)  # the pair contributes 2 |R| e^{sigma t} cos(...)
        sig = si.real
        if abs(sig) < 1e-12:
            e = 0.5 * a**2 * T_win
        else:
            e = 0.5 * a**2 * (np.exp(2 * sig * T_win) - 1.0) / (2 * sig)
        modes.append(Mode(complex(si), float(a), float(e)))
    modes.sort(key=lambda md: -md.energy)
    return modes


def modal_damping(t: np.ndarray, x: np.ndarray, t0: float, t1: float, **kw) -> Mode:
    """The dominant oscillatory pair of x over [t0, t1] (see `modal_fit`); a Mode with
    zeta 1 and s = -1 when the response has no oscillatory component."""
    modes = modal_fit(t, x, t0, t1, **kw)
    return modes[0] if modes else Mode(complex(-1.0, 0.0), 0.0, 0.0)


# --- stick-slip, torque, back-spin, estimator ------------------------------------------


def suppression_time(t: np.ndarray, omega_2: np.ndarray, t0: float, band: float = 0.1,
                     t_ref: Optional[float] = None) -> float:
    """Time after t0 to suppress stick-slip: from t0 to the last instant at which omega_2
    leaves the band +-band*mean about its mean over the final quarter (the settled speed),
    or at which the bit is stuck. 0 when it never leaves it after t0; inf when it is still
    outside the band in the final 10 % of the record (not suppressed)."""
    sel = t >= t0
    tt, w = t[sel], omega_2[sel]
    ref = float(np.mean(w[int(0.75 * len(w)):])) if t_ref is None else t_ref
    out = np.abs(w - ref) > band * abs(ref)
    if not out.any():
        return 0.0
    t_last = float(tt[np.nonzero(out)[0][-1]])
    if t_last >= tt[0] + 0.9 * (tt[-1] - tt[0]):
        return float("inf")
    return t_last - t0


def torque_peak(m: np.ndarray) -> float:
    """Peak string torque max |m| (N.m)."""
    return float(np.max(np.abs(m)))


def torque_peak_to_peak(m: np.ndarray) -> float:
    """Peak-to-peak string torque max m - min m (N.m)."""
    return float(np.max(m) - np.min(m))


def backspin_peak_speed(omega_1: np.ndarray) -> float:
    """Peak reverse motor speed max(0, -min omega_1) (rad/s, >= 0)."""
    return float(max(0.0, -np.min(omega_1)))


def backspin_angle(t: np.ndarray, omega_1: np.ndarray) -> float:
    """Back-spin angle int min(omega_1, 0) dt (rad, <= 0), trapezoidal (design §9)."""
    r = np.minimum(omega_1, 0.0)
    return float(np.sum(0.5 * (r[1:] + r[:-1]) * np.diff(t)))


def estimator_rms_error(m_hat: np.ndarray, m: np.ndarray) -> float:
    """RMS of m_hat - m (N.m)."""
    return rms(np.asarray(m_hat) - np.asarray(m))
