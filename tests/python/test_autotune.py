"""design §7.2/7.3 and scenario S3: auto-tuning in closed loop with both FMUs (fmpy master).

The driller is a time script (docs/autotune.md): off bottom at 60 rpm, press `autotune`;
later stop rotation, then put the bit on bottom with rotation stopped. The auto-tuner waits
in state 2 for as long as the script needs, so the script only has to be late enough.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import fmu_path
from drillsim import rig
from drillsim.master import simulate
from drillsim.metrics import stick_slip_severity, window

W60 = 2.0 * math.pi
J_1 = rig.PLANT["J_1"]  # the plant's top-drive inertia (its start value)
RECORD = [
    "plant.omega_1", "plant.omega_2", "plant.bit_stuck", "plant.Omega_01", "plant.Omega_02",
    "controller.m_1R", "controller.autotune_state", "controller.Omega_01_hat",
    "controller.Omega_02_hat", "controller.J_2_hat", "controller.c_hat", "controller.K_m",
]
T_PRESS, T_STOP, T_LAND = 40.0, 150.0, 180.0  # steady rotation at T_PRESS; (a) over by T_STOP
T_DONE = 360.0                                  # (b) ends before this


def procedure(t_drill: float | None = None, omega: float = W60, wob_max: float = 15.0):
    """The driller of docs/autotune.md; from `t_drill` on, the S2/S3 drilling scenario:
    lift off, `omega` (60 rpm) for 30 s, WoB ramped 0 -> `wob_max` (15 t) over 20 s, held."""
    def op(t: float):
        if t_drill is not None and t >= t_drill:
            return dict(drilling_only(t - t_drill, omega, wob_max), autotune=True)
        on_bottom = t >= T_LAND
        return {
            "omega_R_op": W60 if t < T_STOP else 0.0,
            "WoB": 5.0 if on_bottom else 0.0,
            "bit_on_bottom": on_bottom,
            "autotune": t >= T_PRESS,
        }
    return op


def drilling_only(t: float, omega: float = W60, wob_max: float = 15.0):
    return {"omega_R_op": omega, "WoB": wob_max * min(max((t - 30.0) / 20.0, 0.0), 1.0),
            "bit_on_bottom": t >= 30.0}


def state_durations(r) -> dict[int, float]:
    s = r["controller.autotune_state"]
    dt = r.t[1] - r.t[0]
    return {k: float(np.sum(s == k) * dt) for k in (1, 3)}


@pytest.fixture(scope="module", autouse=True)
def fmus():
    fmu_path("DrillStringPlant")
    fmu_path("DrillStringController")


@pytest.mark.parametrize("l_plant,l_ctrl", [(1000.0, 3000.0), (3000.0, 1000.0),
                                            (5000.0, 5000.0), (5000.0, 3000.0)])
def test_identifies_the_plant_eigenfrequencies(l_plant, l_ctrl):
    r = simulate(procedure(), T_DONE, h=0.005, plant_params={"l_dp": l_plant},
                 controller_params={"l_dp": l_ctrl}, record=RECORD, record_every=20)
    s = r["controller.autotune_state"]
    assert s[-1] == 4, f"final state {s[-1]}"
    # design §7.2 order: (a) first (bit off bottom), then 2 (waiting), then (b), then done
    seen = [int(v) for i, v in enumerate(s) if i == 0 or v != s[i - 1]]
    assert seen == [0, 1, 2, 3, 4], seen
    W01, W02 = r["plant.Omega_01"][-1], r["plant.Omega_02"][-1]
    # modal two-mass equivalent from the plant's lumped-chain eigenfrequencies (design §7.2)
    c = J_1 * W01**2
    J_2 = c / W02**2
    w01, w02 = r["controller.Omega_01_hat"][-1], r["controller.Omega_02_hat"][-1]
    c_hat, J_2_hat = r["controller.c_hat"][-1], r["controller.J_2_hat"][-1]
    d = state_durations(r)
    n_a, n_b = d[1] * W02 / (2 * math.pi), d[3] * W01 / (2 * math.pi)
    print(f"\nplant {l_plant:.0f} m, controller {l_ctrl:.0f} m: "
          f"Omega_01 {w01:.4f}/{W01:.4f} ({100 * (w01 / W01 - 1):+.3f} %), "
          f"Omega_02 {w02:.4f}/{W02:.4f} ({100 * (w02 / W02 - 1):+.3f} %), "
          f"c {c_hat:.1f}/{c:.1f} ({100 * (c_hat / c - 1):+.2f} %), "
          f"J_2 {J_2_hat:.1f}/{J_2:.1f} ({100 * (J_2_hat / J_2 - 1):+.2f} %); "
          f"(a) {d[1]:.1f} s = {n_a:.1f} periods, (b) {d[3]:.1f} s = {n_b:.1f} periods")
    assert abs(w01 / W01 - 1) < 0.01
    assert abs(w02 / W02 - 1) < 0.01
    assert abs(c_hat / c - 1) < 0.05
    assert abs(J_2_hat / J_2 - 1) < 0.10
    assert n_a < 10 and n_b < 10
    # the plant held the bit by static friction throughout experiment (b)
    assert np.all(r["plant.bit_stuck"][s == 3] > 0.5)


def test_s3_autotuning_from_a_wrong_geometry():
    """design §9 S3: 1000 m assumed, 3000 m real; §7.3: the retuned loop suppresses
    stick-slip where the wrong geometry's tuning does not. Drilling at 40 rpm with the WoB
    ramped to 10 t, an operating point where the wrong tuning stick-slips (at 60 rpm / 15 t
    neither does: SSS 0.007 before)."""
    geo = dict(plant_params={"l_dp": 3000.0}, controller_params={"l_dp": 1000.0})
    rec = ["plant.omega_2", "controller.autotune_state", "controller.K_m",
           "controller.Omega_02_hat"]
    w40, wob = 40.0 * math.pi / 30.0, 10.0
    before = simulate(lambda t: drilling_only(t, w40, wob), 90.0, record=rec, **geo)
    t_drill = T_DONE
    after = simulate(procedure(t_drill, w40, wob), t_drill + 90.0, record=rec, **geo)
    assert after["controller.autotune_state"][-1] == 4
    sss_0 = stick_slip_severity(window(before.t, before["plant.omega_2"], 70.0, 90.0))
    sss_1 = stick_slip_severity(window(after.t, after["plant.omega_2"], t_drill + 70.0,
                                       t_drill + 90.0))
    d = state_durations(after)
    print(f"\nS3: K_m {before['controller.K_m'][-1]:.2f} -> {after['controller.K_m'][-1]:.2f}; "
          f"SSS (40 rpm, 10 t, t 70-90 s) {sss_0:.4f} -> {sss_1:.4f}; "
          f"experiments (a) {d[1]:.1f} s, (b) {d[3]:.1f} s")
    assert sss_0 > 1.0, "the wrong tuning should stick-slip here"
    assert sss_1 < 0.05


def test_s3_off_bottom_damping_improves():
    """The initial (wrong-geometry) tuning damps the first mode poorly; after auto-tuning an
    off-bottom speed step rings much less (S1 metric: modal damping of omega_2)."""
    from drillsim.metrics import modal_damping

    geo = dict(plant_params={"l_dp": 3000.0}, controller_params={"l_dp": 1000.0})
    rec = ["plant.omega_2", "controller.autotune_state"]

    def step_at(t0):
        def op(t):
            if t < t0:
                return procedure()(t)
            return {"omega_R_op": W60 + (1.0 if t >= t0 + 20.0 else 0.0), "WoB": 0.0,
                    "bit_on_bottom": False, "autotune": True}
        return op

    b = simulate(step_at(0.0), 80.0, record=rec, **geo)
    a = simulate(step_at(T_DONE), T_DONE + 80.0, record=rec, **geo)
    assert a["controller.autotune_state"][-1] == 4
    zb = modal_damping(b.t, b["plant.omega_2"], 20.0, 80.0)
    za = modal_damping(a.t, a["plant.omega_2"], T_DONE + 20.0, T_DONE + 80.0)
    print(f"\nS3 off-bottom step, first mode: {abs(zb.s):.3f} rad/s zeta {zb.zeta:.3f} -> "
          f"{abs(za.s):.3f} rad/s zeta {za.zeta:.3f}")
    assert zb.zeta < 0.35
    assert za.zeta > 0.5


def test_bit_not_held_fails_logged_and_keeps_tuning():
    """The driller says 'on bottom' but there is no weight on bit: (b) finds the motor
    drifting, autotune_state -1, old tuning kept."""
    def op(t):
        d = procedure()(t)
        d["WoB"] = 0.0
        return d

    rec = ["controller.autotune_state", "controller.K_m", "controller.c_hat"]
    r = simulate(op, 250.0, record=rec, record_every=20)
    s = r["controller.autotune_state"]
    assert s[-1] == -1
    assert 3 in s
    assert r["controller.K_m"][-1] == r["controller.K_m"][0]
    assert r["controller.c_hat"][-1] == r["controller.c_hat"][0]


def test_state_changes_and_failure_reason_are_logged(controller_path):
    """The controller FMU logs every auto-tuner state change (logEvents), the failure with
    its reason. Controller alone: bit 'on bottom', rotation stopped, but the measured motor
    speed creeps on after the torque pulse (a bit that is not held)."""
    from conftest import LoggedSlave

    s = LoggedSlave(controller_path)
    try:
        s.init(stop=400.0)
        s.set("bit_on_bottom", True)
        s.set("omega_1", 0.0)
        h = 0.05
        t = 0.0
        for k in range(int(300.0 / h)):
            s.set("autotune", t >= 1.0)
            s.set("omega_1", 0.04 if t >= 10.0 else 0.0)
            s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            t = (k + 1) * h
            if s.get("autotune_state") == -1:
                break
        assert s.get("autotune_state") == -1
        text = s.text()
        print("\n" + "\n".join(m for m in text.splitlines() if "autotune" in m))
        assert "autotune_state 3: identifying Omega_01" in text
        assert "autotune_state -1: FAILED, old tuning kept: experiment (b): bit not held" in text
        cats = {c for _, c, m in s.messages if "autotune_state" in m}
        assert cats == {"logEvents"}
    finally:
        s.close()
