"""design §6 / design §9 S4: back-spin prevention, closed loop with both FMUs (fmpy master).

S4: 60 rpm, WoB ramped to 70 t within 10 s, so the breakaway torque M_S = mu_s WoB g r_bit =
59 kN.m exceeds the drive's torque limit (50 kN.m): the bit sticks and the string winds up
while the operator keeps asking for 60 rpm; at t = 80 s (string at the torque limit) the
operator stops rotation (omega_R_op -> 0). Plant braking power P_brake = 150 kW (default),
controller budget P_brake_ctrl = 120 kW (80 %, default).

Every operator sets `bit_on_bottom` while the bit is on bottom, as a driller wires it, so the
stuck-bit hold (design §11.2, mode 1) is engaged wherever the bit sticks.

Run with `-s` to see the figures (docs/backspin.md quotes them):
    PYTHONPATH=python .venv/bin/python -m pytest -q -s tests/python/test_backspin.py
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import fmu_path
from drillsim import metrics as M
from drillsim import rig as defaults
from drillsim.master import simulate

RPM60 = 2.0 * math.pi
H = 0.005
# the FMUs' start values (the drive's braking power, the controller's budget and reserve, the
# operator's torque limit)
P_BRAKE = defaults.PLANT["P_brake"]
P_BRAKE_CTRL = defaults.CONTROLLER["P_brake_ctrl"]
M_RES = defaults.CONTROLLER["M_res"]
M_MAX_OP = defaults.CONTROLLER["M_max_op"]
RECORD = [
    "plant.omega_1", "plant.omega_2", "plant.m", "plant.m_1", "plant.P_1",
    "controller.m_1R", "controller.m_hat", "controller.omega_R", "controller.M_max",
    "controller.backspin_state",
]
T_STOP = 80.0


def s4_operator(t: float) -> dict:
    """S4: the bit on bottom (the driller's indication) from t = 0, when the weight comes on."""
    return {"omega_R_op": RPM60 if t < T_STOP else 0.0, "WoB": min(t / 10.0, 1.0) * 70.0,
            "M_max_op": M_MAX_OP, "bit_on_bottom": True}


def free_operator(t: float) -> dict:
    """Stuck as in S4, the operator keeps asking for 60 rpm; from t = 100 s the driller
    lowers WoB to 15 t within 5 s and the bit breaks free by itself."""
    wob = min(t / 10.0, 1.0) * 70.0 if t < 100.0 else 70.0 - 55.0 * min((t - 100.0) / 5.0, 1.0)
    return {"omega_R_op": RPM60, "WoB": wob, "M_max_op": M_MAX_OP, "bit_on_bottom": True}


def s2_operator(t: float) -> dict:
    """S2: 60 rpm, WoB ramped 0 -> 15 t between 5 and 25 s (scenarios/S2_drilling.json); the
    bit put on bottom when the weight starts to come on."""
    return {"omega_R_op": RPM60, "WoB": 15.0 * min(max((t - 5.0) / 20.0, 0.0), 1.0),
            "M_max_op": M_MAX_OP, "bit_on_bottom": t >= 5.0}


def run(operator, t_end, prevention, rig=None, mode=1, plant_extra=None, hold=True):
    """The closed loop; `hold`: the stuck-bit hold (on by default, engaged by the operator's
    bit_on_bottom)."""
    fmu_path("DrillStringPlant"), fmu_path("DrillStringController")
    rig = rig or {}
    plant = {**rig, **(plant_extra or {})}
    ctrl = {**rig, "backspin_prevention": prevention, "mode": mode, "stuck_bit_hold": hold}
    return simulate(operator, t_end, H, plant_params=plant, controller_params=ctrl,
                    record=RECORD)


def design_c(rig: dict) -> float:
    """Series stiffness of the string (design §2), for the wind-up angle m / c."""
    return defaults.series_stiffness(rig)


def s4_figures(r, label: str) -> dict:
    t, w1, m = r.t, r["plant.omega_1"], r["plant.m"]
    after = t >= T_STOP
    peak = float(np.max(np.abs(m)))
    below = np.nonzero(np.abs(m[after]) < 0.05 * peak)[0]
    limited = r["plant.P_1"] <= -0.999 * P_BRAKE
    sat = np.abs(r["controller.m_1R"]) >= r["controller.M_max"]
    st = r["controller.backspin_state"].astype(int)
    seq = [int(st[0])] + [int(s) for i, s in enumerate(st[1:]) if s != st[i]]
    M_acc = max(M_RES, 0.05 * M_MAX_OP)
    omega_R, m_hat = r["controller.omega_R"], r["controller.m_hat"]
    f = {
        "peak_reverse": M.backspin_peak_speed(w1),
        "reverse_angle": M.backspin_angle(t, w1),
        "runaway_angle": M.backspin_angle(t, np.where(limited, w1, 0.0)),
        "P_1_min": float(np.min(r["plant.P_1"])),
        "m_peak": peak,
        "m_min_after_stop": float(np.min(m[after])),
        "m_end": float(m[-1]),
        "t_release_5pct": float(t[after][below[0]] - T_STOP) if len(below) else math.inf,
        # (the start-up from rest saturates for a moment: not counted)
        "saturation_transitions": int(np.count_nonzero(np.diff(sat[t >= 2.0].astype(int)))),
        "states": seq,
        # the command's braking power (string + deceleration torque) over the budget
        "command_bound_ratio": float(np.max(np.where(
            omega_R < 0, -omega_R * (np.abs(m_hat) + M_acc) / P_BRAKE_CTRL, 0.0))),
        # the motor's braking power over the budget
        "motor_bound_ratio": float(np.max(np.where(
            w1 < 0, -w1 * np.abs(m) / P_BRAKE_CTRL, 0.0))),
    }
    print(f"\nS4 {label}: " + ", ".join(
        f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in f.items()))
    return f


RIGS = {
    "default rig": {},
    "J_1 2400": {"J_1": 2400.0},
}


@pytest.fixture(scope="module", params=list(RIGS))
def s4_pair(request):
    """S4 with the supervisor (back-spin prevention and the stuck-bit hold, the defaults) and
    without any supervisory logic, the hazard it exists for (as tests/backspin.rs): with
    the hold on and prevention off, the J_1 2400 rig holds the wound string after the stop
    instead of running away (2.7 rad/s reverse, 47.8 kN.m still in the string at 200 s)."""
    rig = RIGS[request.param]
    off = s4_figures(run(s4_operator, 200.0, False, rig, hold=False),
                     f"{request.param}, without prevention")
    on = s4_figures(run(s4_operator, 200.0, True, rig), f"{request.param}, with prevention")
    return request.param, rig, off, on


def test_without_prevention_the_drive_runs_away_backwards(s4_pair):
    _, _, off, on = s4_pair
    # beyond the braking capability: the drive sits at its power limit while reversing,
    # and the runaway winds the string up the wrong way (unscrewing connections)
    assert off["P_1_min"] <= -0.999 * P_BRAKE
    assert off["runaway_angle"] < -50.0
    assert off["m_min_after_stop"] < -0.5 * off["m_peak"]
    # factor 5: peak reverse speed; reverse angle turned at the braking limit (the runaway)
    # and reverse wind-up of the string (beyond its twist-free position)
    assert off["peak_reverse"] >= 5.0 * on["peak_reverse"]
    assert on["runaway_angle"] == 0.0
    assert -off["m_min_after_stop"] >= 5.0 * max(-on["m_min_after_stop"], 0.0)
    # the raw reverse angle shrinks by about 2 only: releasing a stuck string takes the
    # wind-up angle m / c (docs/backspin.md); the runaway part, beyond that, is gone
    assert -off["reverse_angle"] > 1.8 * -on["reverse_angle"]


def test_with_prevention_the_release_stays_within_the_braking_power(s4_pair):
    name, rig, _, on = s4_pair
    assert on["P_1_min"] > -P_BRAKE  # never at the drive's limit
    assert on["P_1_min"] >= -1.05 * P_BRAKE_CTRL  # within the controller's budget (+5 %)
    assert on["command_bound_ratio"] <= 1.0 + 1e-9  # the promised bound on omega_R
    assert on["motor_bound_ratio"] <= 1.0  # and the motor stays inside it
    # released below 5 % of the peak, not overwound backwards, at the pace the braking
    # budget allows: the twist energy m^2 / (2 c) needs at least t_min at P_brake_ctrl
    c = design_c(rig)
    t_min = on["m_peak"] ** 2 / (2 * c * P_BRAKE_CTRL)
    print(f"{name}: released to 5 % in {on['t_release_5pct']:.1f} s (power bound {t_min:.1f} s)")
    assert 0.9 * t_min <= on["t_release_5pct"] <= 2 * t_min + 20.0
    assert abs(on["m_end"]) < 0.05 * on["m_peak"]
    assert on["m_min_after_stop"] > -0.05 * on["m_peak"]
    assert -on["reverse_angle"] < 1.2 * on["m_peak"] / c
    # no torque-limit chatter: at most one saturation episode after the start-up (enter +
    # leave, twice for a 1-sample re-touch), one clean pass through the states
    assert on["saturation_transitions"] <= 4
    assert on["states"] == [0, 1, 2, 3, 0], name


@pytest.mark.parametrize("mode", [4, 1, 5])
def test_bit_freeing_by_itself_resumes_drilling(mode):
    res = {p: run(free_operator, 200.0, p, mode=mode) for p in (True, False)}
    r = res[True]
    t, w1 = r.t, r["plant.omega_1"]
    omega_R, st = r["controller.omega_R"], r["controller.backspin_state"].astype(int)
    seq = [int(st[0])] + [int(s) for i, s in enumerate(st[1:]) if s != st[i]]
    freed = t >= 100.0
    peak = {p: float(np.max(res[p]["plant.omega_1"][freed])) / RPM60 for p in res}
    final = float(np.mean(w1[t >= 185.0])) / RPM60
    print(f"\nbit frees, mode {mode}: states {seq}, peak omega_1 after freeing "
          f"{100 * peak[True]:.1f} % of omega_R_op with prevention ({100 * peak[False]:.1f} % "
          f"without), final mean {100 * final:.2f} %")
    assert seq == [0, 1, 3, 0]
    # the reference returns along the ramp and never overshoots the operator's
    assert np.max(omega_R) <= RPM60 * (1 + 1e-12)
    ret = st == 3
    assert np.all(np.diff(omega_R[ret]) >= -1e-12)
    if mode != 5:  # the soft-speed baseline stick-slips at 15 t: no steady final speed
        assert abs(final - 1.0) < 0.02
    if mode == 4:
        # the stiff loop follows the reference: no overshoot above 110 %
        assert peak[True] <= 1.10
    elif mode == 5:
        # known limit (docs/backspin.md): the slip throws the bit, it sticks again, and the
        # damping loop's own stuck-bit response (speed sag, then whip) follows; the
        # supervisor does not make it worse
        assert peak[True] <= peak[False] * 1.02
    if mode == 1:
        # the stuck-bit hold has wound the string at the reference: PI_m whips the motor at
        # the breakaway higher than without the supervisor (253.5 % against 214.2 %,
        # docs/backspin.md), as on a start-up on bottom; no more than 10 % above the larger
        # of the two (the claim of docs/backspin.md and tests/backspin.rs)
        # ... and it is PI_m's own breakaway of a bit stuck at 15 t: starting rotation with
        # the bit on bottom (breakaway below the drilling limit, supervisor in state 0)
        # gives the same motor peak
        r0 = run(lambda t: {"omega_R_op": RPM60, "WoB": 15.0, "M_max_op": M_MAX_OP,
                            "bit_on_bottom": True},
                 100.0, True, mode=1)
        peak_0 = float(np.max(r0["plant.omega_1"])) / RPM60
        print(f"start-up on bottom at 15 t, mode 1: motor peak {100 * peak_0:.1f} %")
        assert int(np.max(r0["controller.backspin_state"])) == 0
        assert peak_0 > 1.10
        assert abs(peak[True] - peak_0) <= 0.02 * peak_0
        assert peak[True] <= 1.10 * max(peak_0, peak[False])


@pytest.mark.parametrize("mode", [4, 1, 5])
def test_normal_drilling_unchanged(mode):
    """S2 (bit on bottom from 5 s, the stuck-bit hold engaged in mode 1) with back-spin
    prevention off and on: modes 4 and 5 bit-identical; mode 1, whose stuck-bit hold the
    braking limit touches, 0.8 % more IAE (43.1 -> 43.5 rad), SSS 0.0002 both."""
    figs, rs = {}, {}
    for p in (False, True):
        r = simulate(s2_operator, 70.0, H, plant_params={"omega_init": RPM60},
                     controller_params={"backspin_prevention": p, "mode": mode}, record=RECORD)
        t = r.t
        win = (t >= 50.0) & (t <= 70.0)
        rs[p] = r
        figs[p] = (M.stick_slip_severity(r["plant.omega_2"][win]),
                   M.iae(t, RPM60 - r["plant.omega_1"]),
                   int(np.max(r["controller.backspin_state"])))
    (sss0, iae0, _), (sss1, iae1, st1) = figs[False], figs[True]
    print(f"\nS2 mode {mode}, 60 rpm: SSS {sss0:.5f} -> {sss1:.5f}, IAE {iae0:.4f} -> "
          f"{iae1:.4f} rad (prevention off -> on, {100 * (iae1 / iae0 - 1):+.2f} %)")
    assert st1 == 0
    if mode == 1:
        assert abs((iae1 / iae0 - 1) - 0.008) <= 0.001
        assert round(iae0, 1) == 43.1 and round(iae1, 1) == 43.5
        assert max(sss0, sss1) < 0.00025
    else:
        # every signal but the limit in use (M_max: the reserve M_res with prevention on)
        for s in RECORD:
            if s != "controller.M_max":
                assert np.array_equal(rs[False][s], rs[True][s]), s


def test_short_stiff_string_weak_drive_mode_0():
    """The case the Rust property test found once it varied the rig
    (`stiff_string_latched_at_full_speed`), through both FMUs: mode 4 latches at full speed
    on a 1923 m string (c = 476 N.m/rad) with a 20 kW drive and a 43.7 kN.m limit; WoB
    80.7 t (stuck), stop at 70.4 s for 10.7 s, then 60 rpm again. Without prevention the
    drive runs away backwards; with it, never, and the command keeps the braking-power bound.
    """
    M_max_op, P_brake, t_stop, t_off = 43672.75, 20e3, 70.41, 10.66
    M_acc = max(0.1 * M_max_op, 0.05 * M_max_op)

    def operator(t):
        stopped = t_stop <= t < t_stop + t_off
        return {"omega_R_op": 0.0 if stopped else RPM60, "WoB": min(t / 10.0, 1.0) * 80.66,
                "M_max_op": M_max_op, "bit_on_bottom": True}

    rig = {"J_1": 3417.77, "l_dp": 1923.46}
    res = {}
    for p in (False, True):
        res[p] = simulate(
            operator, 160.0, H, plant_params={**rig, "P_brake": P_brake},
            controller_params={**rig, "mode": 4, "backspin_prevention": p,
                               "P_brake_ctrl": 0.8 * P_brake, "M_res": 0.1 * M_max_op},
            record=RECORD)
    runaway = {p: bool(np.any((r["plant.omega_1"] < 0) & (r["plant.P_1"] <= -0.999 * P_brake)))
               for p, r in res.items()}
    on = res[True]
    bound = 0.8 * P_brake / (np.abs(on["controller.m_hat"]) + M_acc)
    print(f"\nshort stiff string, mode 4, 20 kW: runaway without {runaway[False]}, with "
          f"{runaway[True]}; peak reverse {M.backspin_peak_speed(res[False]['plant.omega_1']):.2f}"
          f" -> {M.backspin_peak_speed(on['plant.omega_1']):.2f} rad/s")
    assert runaway[False]
    assert not runaway[True]
    assert np.all(on["controller.omega_R"] >= -bound * (1 + 1e-12))
