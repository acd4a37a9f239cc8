"""Metrics of SPEC 9, each a pure function of sampled signals."""
from __future__ import annotations

import numpy as np


def window(t: np.ndarray, x: np.ndarray, t0: float, t1: float | None = None) -> np.ndarray:
    m = t >= t0
    if t1 is not None:
        m &= t <= t1
    return x[m]


def stick_slip_severity(omega_2: np.ndarray) -> float:
    """SSS = (max omega_2 - min omega_2) / (2 mean omega_2) over a settled window."""
    mean = float(np.mean(omega_2))
    if mean == 0.0:
        return float("inf")
    return float((np.max(omega_2) - np.min(omega_2)) / (2.0 * mean))


def iae(t: np.ndarray, err: np.ndarray) -> float:
    """Integral of the absolute error (trapezoidal)."""
    a = np.abs(err)
    return float(np.sum(0.5 * (a[1:] + a[:-1]) * np.diff(t)))


def log_decrement_damping(t: np.ndarray, x: np.ndarray, n_peaks: int = 4) -> float:
    """Damping ratio of the dominant oscillation of x from the logarithmic decrement of its
    successive positive peaks (about its final value)."""
    y = x - x[-1]
    idx = [i for i in range(1, len(y) - 1) if y[i] > y[i - 1] and y[i] >= y[i + 1] and y[i] > 0]
    if len(idx) < 2:
        return 1.0  # no oscillation: aperiodic
    peaks = y[idx][: n_peaks + 1]
    peaks = peaks[peaks > 1e-12 * np.max(np.abs(y))]
    if len(peaks) < 2:
        return 1.0
    delta = np.log(peaks[0] / peaks[-1]) / (len(peaks) - 1)
    return float(delta / np.sqrt(4 * np.pi**2 + delta**2))


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))
