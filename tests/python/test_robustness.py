"""Robustness of PI_m through the packaged FMUs (design §10): the first-mode damping after
the controller identified its J_1 on a start from rest, and at communication steps longer
than the sample time. (The identification itself, its refusals and the watchdog are tested
in-process by tests/robustness.rs.)"""
from __future__ import annotations

import functools

import pytest

from drillsim import scenarios as S

pytestmark = pytest.mark.usefixtures("plant_path", "controller_path")


def start_and_step(J_1_error: float) -> dict:
    """S1 preceded by a start from rest: the string at rest off bottom, 60 rpm from t = 1 s,
    the speed step to 70 rpm at t = 20 s; the controller is given J_1 (1 + J_1_error)."""
    sc = S.load("S1")
    sc = {**sc, "rig": {"plant": {"omega_init": 0.0},
                        "controller": {"J_1": 3000.0 * (1.0 + J_1_error)}},
          "operator": {"phases": [{
              "name": "step", "start": {"t": 0},
              "omega_R_op": {"unit": "rpm", "points": [[0, 0], [1.0, 0], [1.0, 60],
                                                       [20.0, 60], [20.0, 70]]},
              "WoB": [[0, 0.0]], "M_max_op": [[0, 50000.0]], "bit_on_bottom": [[0, False]]}]},
          "windows": {"step": {"phase": "step", "from": 20.0, "to": 58.0}},
          "duration": 58.0}
    return sc


@functools.lru_cache(maxsize=None)
def zeta_after_start(J_1_error: float) -> float:
    sc = start_and_step(J_1_error)
    return S.run_case(sc, {"label": "mode 1", "controller": {"mode": 1}}).metrics["zeta_modal"]


@pytest.mark.parametrize("J_1_error", [-0.3, 0.3])
def test_first_mode_damping_after_identification_from_a_30_percent_error(J_1_error):
    exact = zeta_after_start(0.0)
    z = zeta_after_start(J_1_error)
    print(f"J_1 error {J_1_error:+}: first-mode damping {z:.3f} (exact J_1: {exact:.3f})")
    assert z >= 0.5
    assert abs(z / exact - 1.0) < 0.1


@functools.lru_cache(maxsize=None)
def s1_mode1(h: float) -> dict:
    sc = S.load("S1")
    case = next(c for c in S.cases(sc) if c["label"].startswith("mode 1"))
    return S.run_case(sc, case, h=h).metrics


@pytest.mark.parametrize("h", [0.01, 0.02])
def test_longer_communication_steps_keep_the_damping(h):
    """T = 5 ms, h = 2T and 4T (Gauss-Seidel, as the scenarios): S1 first-mode damping within
    10 % of h = T, S2 at 60 rpm stick-slip-free (design §10.5)."""
    z_T, z_h = s1_mode1(0.005)["zeta_modal"], s1_mode1(h)["zeta_modal"]
    sc = S.load("S2")
    case = next(c for c in S.cases(sc) if c["label"] == "mode 1, 60 rpm")
    m = S.run_case(sc, case, h=h).metrics
    print(f"h = {h} s: S1 zeta {z_h:.3f} (h = T: {z_T:.3f}), S2 SSS {m['SSS']:.4f}")
    assert abs(z_h / z_T - 1.0) < 0.1
    assert m["SSS"] < 0.1 and m["stick_slip_free"] == 1.0
