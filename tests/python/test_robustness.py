"""Robustness of PI_m through the packaged FMUs (design §10): the first-mode damping after
the controller identified its J_1 on a start from rest, and at communication steps longer
than the sample time. (The identification itself, its refusals and the watchdog are tested
in-process by tests/robustness.rs.)"""
from __future__ import annotations

import functools

import pytest

from drillsim import metrics as M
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
def modes_after_start(J_1_error: float):
    """The two most energetic closed-loop modes of the bit speed after the step (matrix
    pencil of order 12 over 20-40 s), first mode first."""
    sc = start_and_step(J_1_error)
    r = S.run_case(sc, {"label": "mode 1", "controller": {"mode": 1}})
    modes = M.modal_fit(r.result.t, r.result["plant.omega_2"], 20.0, 40.0, dt_fit=0.02,
                        order=12, f_max=20.0)
    return sorted(modes[:2], key=lambda m: m.omega_n)


@pytest.mark.parametrize("J_1_error", [-0.3, 0.3])
def test_damping_after_identification_from_a_30_percent_error(J_1_error):
    (first0, second0), (first, second) = modes_after_start(0.0), modes_after_start(J_1_error)
    print(f"J_1 error {J_1_error:+}: first mode {first.omega_n:.3f} rad/s zeta {first.zeta:.3f}, "
          f"second {second.omega_n:.3f} rad/s zeta {second.zeta:.3f} (exact J_1: "
          f"{first0.zeta:.3f}, {second0.zeta:.3f})")
    assert first.zeta >= 0.5 and second.zeta >= 0.3
    assert abs(first.zeta / first0.zeta - 1.0) < 0.1
    assert abs(second.zeta / second0.zeta - 1.0) < 0.1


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


@pytest.mark.parametrize("delayed", [True, False])
def test_a_jacobi_master_at_four_samples_needs_the_delay_modelled(delayed):
    """fmpy as a Jacobi master with h = 4T (design §10.5): S2 mode 1 at 60 rpm is healthy
    with command_delayed and chatters without it."""
    sc = S.load("S2")
    case = next(c for c in S.cases(sc) if c["label"] == "mode 1, 60 rpm")
    case = {**case, "controller": {**case.get("controller", {}), "command_delayed": delayed}}
    m = S.run_case(sc, case, h=0.02, scheme="jacobi", backend="fmpy").metrics
    print(f"command_delayed {delayed}: S2 SSS {m['SSS']:.4f}, IAE {m['IAE_omega_1']:.1f} rad")
    assert (m["stick_slip_free"] == 1.0) == delayed
    if delayed:
        assert m["SSS"] < 0.1
