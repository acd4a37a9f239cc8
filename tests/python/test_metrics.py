"""design §9 metrics on signals with known answers."""
from __future__ import annotations

import math

import numpy as np
import pytest

from drillsim import metrics as M

T = np.arange(0.0, 60.0, 0.005)


def damped(t, wn, zeta, a=1.0, phase=0.0):
    wd = wn * math.sqrt(1 - zeta**2)
    return a * np.exp(-zeta * wn * t) * np.cos(wd * t + phase)


def test_stick_slip_severity_of_a_sinusoid_about_its_mean():
    w = 5.0 + 2.0 * np.sin(2 * math.pi / 6.0 * T)  # 10 whole periods
    assert M.stick_slip_severity(w) == pytest.approx(0.4, rel=1e-4)
    assert M.stick_slip_severity(np.full(10, 3.0)) == 0.0
    # full stick-slip: 0 .. 2 mean -> SSS 1
    w = 1.0 + np.cos(2 * math.pi / 6.0 * T)
    assert M.stick_slip_severity(w) == pytest.approx(1.0, rel=1e-3)


def test_a_chattering_loop_with_tiny_sss_is_not_stick_slip_free():
    """A bit turning smoothly (SSS 0.01) but 10 % too fast while the torque command chatters
    between -15 and +45 kN.m: the broken loop a stick-slip metric alone reports as healthy."""
    ref = 2 * math.pi  # 60 rpm
    w2 = 1.10 * ref * (1.0 + 0.01 * np.sin(2 * math.pi * 0.5 * T))
    m_1R = 15e3 + 30e3 * np.sign(np.sin(2 * math.pi * 20.0 * T))
    v = M.settled_verdict(w2, m_1R, ref)
    assert v["SSS"] == pytest.approx(0.01, rel=1e-3)
    assert v["speed_error"] == pytest.approx(0.10, rel=1e-3)
    assert v["m_1R_p2p"] == pytest.approx(60e3)
    assert not v["healthy"] and not v["stick_slip_free"]
    # each condition alone fails the verdict
    smooth = np.full_like(T, 15e3)
    assert not M.settled_verdict(w2, smooth, ref)["stick_slip_free"]  # 10 % too fast
    assert not M.settled_verdict(w2 / 1.1, m_1R, ref)["stick_slip_free"]  # chatter
    ok = M.settled_verdict(w2 / 1.1, smooth + 1e3 * np.sin(T), ref)
    assert ok["healthy"] and ok["stick_slip_free"]
    # stick-slip with a healthy command and mean speed is still not free
    w_ss = ref * (1.0 + 0.5 * np.sin(2 * math.pi / 6.0 * T))
    v = M.settled_verdict(w_ss, smooth, ref)
    assert v["healthy"] and not v["stick_slip_free"]


def test_verdict_bounds_and_arrays():
    """The thresholds are the stated ones (5 % speed, 20 kN.m command p-p, SSS 0.1),
    elementwise over arrays (the sweep report), and a missing window (NaN) is not free."""
    sss = np.array([0.099, 0.101, 0.05, 0.05, 0.05, np.nan])
    err = np.array([0.049, 0.0, 0.051, 0.0, 0.0, 0.0])
    p2p = np.array([19.9e3, 0.0, 0.0, 20.1e3, 0.0, 0.0])
    assert list(M.stick_slip_free(sss, err, p2p)) == [True, False, False, False, True, False]
    assert list(M.healthy(err, p2p)) == [True, True, False, False, True, True]
    assert not M.stick_slip_free(0.01, np.nan, 0.0)


def test_iae_of_constant_and_sinusoidal_errors():
    t = np.linspace(0, 3, 301)
    assert M.iae(t, np.full_like(t, -2.0)) == pytest.approx(6.0)
    t = np.linspace(0, 2 * math.pi / 1.5, 20001)
    assert M.iae(t, np.sin(1.5 * t)) == pytest.approx(4 / 1.5, rel=1e-6)


@pytest.mark.parametrize("zeta", [0.01, 0.05, 0.2])
def test_log_decrement_of_a_damped_oscillation(zeta):
    x = 1.0 + damped(T, 0.9, zeta)
    assert M.log_decrement_damping(T, x) == pytest.approx(zeta, rel=0.02)


def test_matrix_pencil_recovers_poles_and_residues():
    dt = 0.05
    k = np.arange(600)
    s_true = [complex(-0.009, 0.9), complex(-0.3, 1.5)]
    y = 2.0 + sum(a * np.exp(s * k * dt) + a * np.exp(s.conjugate() * k * dt)
                  for a, s in zip((0.5, 0.2), s_true)).real
    s, R = M.matrix_pencil(y, dt, order=5)
    for st in s_true:
        assert np.min(np.abs(s - st)) < 1e-6
    assert np.min(np.abs(s)) < 1e-8  # the constant is a pole at s = 0
    i0 = int(np.argmin(np.abs(s)))
    assert R[i0].real == pytest.approx(2.0, rel=1e-8)


@pytest.mark.parametrize("wn,zeta", [(0.5, 0.6), (0.92, 0.01), (1.7, 0.3)])
def test_modal_damping_finds_the_dominant_pair(wn, zeta):
    x = 6.0 + damped(T, wn, zeta, 1.0) + damped(T, 3.5 * wn, 0.05, 0.15, 0.4)
    m = M.modal_damping(T, x, 0.0, 40.0)
    assert m.omega_n == pytest.approx(wn, rel=1e-3)
    assert m.zeta == pytest.approx(zeta, rel=1e-2, abs=1e-4)


def test_log_decrement_is_fooled_by_a_wiggle_that_the_modal_fit_ignores():
    """The reason the report's first-mode damping is the modal fit: a small fast
    component (like the wave reflections on the distributed string) creates extra peaks."""
    x = damped(T, 0.9, 0.01) + 0.3 * damped(T, 6.0, 0.02, 1.0, 1.0)
    ld = M.log_decrement_damping(T, x)
    md = M.modal_damping(T, x, 0.0, 40.0, f_max=3.0)
    assert abs(ld - 0.01) > 0.02  # off by more than twice the true value
    assert md.zeta == pytest.approx(0.01, rel=0.05)


def test_modal_damping_of_an_aperiodic_response():
    x = 1.0 - np.exp(-0.5 * T)
    m = M.modal_damping(T, x, 0.0, 40.0, order=2)
    assert m.zeta == 1.0 or m.energy < 1e-10


def test_suppression_time():
    w = 6.0 + 3.0 * np.sin(2.0 * T) * (T < 12.0)
    ts = M.suppression_time(T, w, 2.0)
    # last excursion beyond +-0.6 before t = 12 s
    assert 11.0 < ts + 2.0 <= 12.0
    assert M.suppression_time(T, np.full_like(T, 6.0), 0.0) == 0.0
    assert math.isinf(M.suppression_time(T, 6.0 + 3.0 * np.sin(2.0 * T), 0.0))


def test_torque_peaks():
    m = 1e4 + 3e3 * np.sin(T)
    m[5000] = -2.5e4  # a reverse spike counts by magnitude
    assert M.torque_peak(m) == -(-2.5e4)
    m = 1e4 + 3e3 * np.sin(T)
    assert M.torque_peak_to_peak(m) == pytest.approx(6e3, rel=1e-6)


def test_backspin_speed_and_angle():
    t = np.linspace(0, 10, 10001)
    w = np.where((t > 2) & (t < 4), -3.0, 5.0)
    assert M.backspin_peak_speed(w) == 3.0
    assert M.backspin_angle(t, w) == pytest.approx(-6.0, rel=1e-3)
    assert M.backspin_peak_speed(np.abs(w)) == 0.0
    assert M.backspin_angle(t, np.abs(w)) == 0.0
    # half-wave: int over the negative lobes of sin = -2 per period
    t = np.linspace(0, 4 * math.pi, 40001)
    assert M.backspin_angle(t, np.sin(t)) == pytest.approx(-4.0, rel=1e-6)


def test_estimator_rms_error():
    m = 1e4 * np.ones_like(T)
    assert M.estimator_rms_error(m + 3.0 * np.sin(2 * math.pi * T), m) == pytest.approx(
        3.0 / math.sqrt(2), rel=1e-6)
