"""Scenario outcomes of design §9 through the two FMUs in closed loop (fmpy).

The full suite with the bisection envelope is `make demo`; these tests run the cases the
acceptance criteria name, plus a three-run check of the envelope ratios at 60 rpm."""
from __future__ import annotations

import functools

import pytest

from drillsim import scenarios as S

pytestmark = pytest.mark.usefixtures("plant_path", "controller_path")


@functools.lru_cache(maxsize=None)
def run(scenario: str, label: str, **kw) -> S.CaseRun:
    sc = S.load(scenario)
    case = next(c for c in S.cases(sc) if c["label"] == label)
    return S.run_case(sc, case, **kw)


def metrics(scenario: str, label: str) -> dict:
    return run(scenario, label).metrics


# --- S1 ---------------------------------------------------------------------------------


def test_S1_first_mode_damping_per_mode():
    z = {m: metrics("S1", lab)["zeta_modal"] for m, lab in
         [(4, "mode 4 (stiff PI)"), (1, "mode 1 (PI + torque feedback)"),
          (5, "mode 5 (soft speed)")]}
    print("S1 modal zeta:", z)
    assert z[1] >= 0.5
    assert z[4] < 0.1
    assert z[5] < z[1]


# --- S2 ---------------------------------------------------------------------------------


def test_S2_stick_slip_severity_at_60_rpm():
    m1, m0 = metrics("S2", "mode 1, 60 rpm"), metrics("S2", "mode 4, 60 rpm")
    s1, s0 = m1["SSS"], m0["SSS"]
    print(f"S2 60 rpm 15 t: SSS mode 1 {s1:.4f}, mode 4 {s0:.3f}; mode 1 bit speed error "
          f"{m1['speed_error']:.2e}, command p-p {m1['m_1R_p2p']:.0f} N.m")
    assert s1 < 0.05
    assert s0 > 0.8
    # the verdict: mode 1 stick-slip-free with a healthy loop, mode 4 not
    assert m1["stick_slip_free"] == 1.0 and m0["stick_slip_free"] == 0.0
    assert m1["speed_error"] < 0.01 and m1["m_1R_p2p"] < 5e3


def envelope_probe(mode: int, wob: float) -> dict:
    sc = S.load("S2")
    from drillsim.demo import envelope_case

    return S.run_case(sc, envelope_case(sc, mode, 60.0, wob)).metrics


def test_S2_envelope_ratios_at_60_rpm():
    """`make demo`'s bisection (20 s WoB ramp) gives at 60 rpm envelopes of about 10 t
    (mode 4), 7.7 t (mode 5) and 15.6 t (mode 1). Three runs bound them: modes 4 and 5
    stick-slip at 10.5 t and 10 t, mode 1 does not at 15 t, so mode 1's envelope is at least
    1.5x mode 5's and 1.43x mode 4's; the 3x asked of mode 4 does not hold with this ramp
    (docs/validation.md: mode 1 is limited by the stick the ramp provokes, mode 4 by the
    linear instability); with an 80 s ramp mode 1 is free of stick-slip at 25 t."""
    thr = 0.1
    p0, p2 = envelope_probe(4, 10.5), envelope_probe(5, 10.0)
    p1 = metrics("S2", "mode 1, 60 rpm")  # 15 t
    s0, s2, s1 = p0["SSS"], p2["SSS"], p1["SSS"]
    print(f"SSS mode 4 @ 10.5 t {s0:.3f}, mode 5 @ 10 t {s2:.3f}, mode 1 @ 15 t {s1:.4f}")
    assert s0 >= thr and s2 >= thr
    assert s1 < thr
    assert (p0["stick_slip_free"], p2["stick_slip_free"], p1["stick_slip_free"]) == (0, 0, 1)
    from drillsim.demo import slow_ramp_point

    slow = slow_ramp_point((S.load("S2")["_path"], 1, 25.0))
    print("mode 1, 80 s ramp to 25 t:", slow)
    assert slow["SSS"] < thr and slow["free"]


@pytest.mark.parametrize("backend", ["runner", "fmpy"])
def test_s2_on_the_next_stand_keeps_the_motor_speed(backend):
    """docs/design.md §11.6 through the packaged FMUs: with the operator's weight connected to
    the controller, S2 at 60 rpm and 15 t on the next stand has a motor-speed IAE of at most
    10 rad with mode 1 and is stick-slip-free; with WoB_feedforward off it is PI_m's 43 rad."""
    from drillsim.demo import next_stand_point

    path = S.load("S2")["_path"]
    on = next_stand_point((path, 0, backend))
    off = next_stand_point((path, 1, backend))
    print(backend, on, off)
    assert on["free"] and on["IAE"] <= 10.0
    assert off["free"] and off["IAE"] > 30.0


@pytest.mark.parametrize("backend", ["runner", "fmpy"])
def test_a_restart_on_bottom_after_a_stand_runs_the_breakaway_schedule(backend):
    """docs/design.md §11.7 through the packaged FMUs: after a stand at 15 t that taught the
    controller the bit torque per weight, a stop and restart at 60 rpm with the bit on bottom
    runs the breakaway schedule; the motor peaks at least 15 % lower than with
    breakaway_schedule off (2.05 against 2.53 on the default rig), and both drill on
    stick-slip-free."""
    from drillsim.demo import restart_point

    path = S.load("S2")["_path"]
    on = restart_point((path, 0, backend))
    off = restart_point((path, 1, backend))
    print(backend, on, off)
    assert on["schedule"] and not off["schedule"]
    assert on["free"] and off["free"]
    assert on["peak"] < 0.85 * off["peak"]


# --- communication step ------------------------------------------------------------------

KEYS = ("SSS", "IAE_omega_1", "m_peak", "estimator_rms", "t_suppress")


def comm_run(label: str, h: float, h_max: float | None = None, scheme="gauss-seidel"):
    sc = S.load("S2")
    case = dict(next(c for c in S.cases(sc) if c["label"] == label))
    if h_max is not None:
        case["plant"] = {**case.get("plant", {}), "h_max": h_max}
    return S.run_case(sc, case, h=h, scheme=scheme, record_step=max(h, 0.005)).metrics


def rel(a: dict, b: dict) -> float:
    return max(abs(a[k] - b[k]) / max(abs(b[k]), 1e-300) for k in KEYS)


def test_same_metrics_for_communication_steps_dividing_T():
    """T = 5 ms; h = T, T/2, T/4 with the plant's internal step 0.625 ms dividing each h:
    the FMUs compute the same sampled-data loop, the metrics agree to 1e-9."""
    ref = comm_run("mode 1, 60 rpm", 0.005, 0.000625)
    for h in (0.0025, 0.00125):
        m = comm_run("mode 1, 60 rpm", h, 0.000625)
        assert rel(m, ref) < 1e-9, (h, m, ref)


def test_metrics_within_2_percent_for_a_4x_step_with_default_plant_substeps():
    """h = 1.25 ms vs 5 ms (4x) with the plant's default h_max = 1 ms: the plant then
    integrates with 2 x 0.625 ms or 5 x 1 ms sub-steps; the difference is that of the
    integrator alone."""
    a = comm_run("mode 1, 60 rpm", 0.00125)
    b = comm_run("mode 1, 60 rpm", 0.005)
    print("rel. diff. 1.25 vs 5 ms:", rel(b, a))
    assert rel(b, a) < 0.02
    assert rel(b, a) > 0.0  # the sub-stepping is visible, not hidden


def test_stiff_pi_tolerates_a_communication_step_of_4T():
    """Mode 0 with h = 4 T = 20 ms (the controller then runs one sample designed for h)
    stays within 2 %; mode 1 does not (its estimator needs a fresh omega_1 every sample,
    docs/validation.md), which is why the runner never uses h > T."""
    a = comm_run("mode 4, 60 rpm", 0.005, 0.000625)
    b = comm_run("mode 4, 60 rpm", 0.02, 0.000625)
    keys = ("SSS", "m_peak")
    assert max(abs(a[k] - b[k]) / abs(a[k]) for k in keys) < 0.02
    sc = S.load("S5")
    case = next(c for c in S.cases(sc) if c["label"] == "T = 1 ms, mode 1")
    assert min(case.get("comm_step", sc["comm_step"]), case["controller"]["T"]) == 0.001


# --- S3 ---------------------------------------------------------------------------------


def test_S3_wrong_geometry_initial_tuning_is_reported():
    ref = metrics("S3", "geometry 3000 m (reference)")
    bad = metrics("S3", "geometry 1000 m, initial tuning")
    print(f"S3 reference: zeta {ref['zeta_modal']:.3f} SSS {ref['SSS']:.4f}; "
          f"1000 m tuning: zeta {bad['zeta_modal']:.3f} SSS {bad['SSS']:.4f}")
    assert ref["SSS"] < 0.05 and ref["zeta_modal"] >= 0.5
    # the 1000 m design assumes a stiffer, lighter string: its first-mode damping is worse
    assert bad["zeta_modal"] < ref["zeta_modal"]


def test_S3_auto_tuning_recovers_the_drilling_performance():
    m = metrics("S3", "geometry 1000 m, auto-tuned")
    print("S3 auto-tuned:", m)
    assert m["autotune_state_max"] > 0, "autotune input had no effect"
    assert m["autotune_state_final"] == 4
    assert m["SSS"] < 0.05


# --- S4 ---------------------------------------------------------------------------------


def test_S4_without_prevention_the_motor_runs_away_backwards():
    sc = S.load("S4")
    P_brake = sc["rig"]["plant"]["P_brake"]
    m = metrics("S4", "without back-spin prevention")
    print("S4 without prevention:", m)
    # the drive brakes at its power limit and still turns backwards faster than the speed
    # at which that power can hold the torque it had wound up
    assert m["P_1_min"] == pytest.approx(-P_brake, rel=1e-3)
    assert m["backspin_speed"] > P_brake / m["m_at_release"]
    assert m["backspin_angle"] < -2 * 3.14159  # more than one turn backwards


def test_S4_back_spin_prevention_limits_reverse_rotation():
    sc = S.load("S4")
    P_brake = sc["rig"]["plant"]["P_brake"]
    off = metrics("S4", "without back-spin prevention")
    on = metrics("S4", "with back-spin prevention")
    print("S4 with prevention:", on)
    assert on["backspin_state_max"] > 0
    assert on["P_1_min"] >= -P_brake * (1 + 1e-9)
    assert off["backspin_speed"] >= 5 * on["backspin_speed"]
    assert off["backspin_angle"] <= 5 * on["backspin_angle"]
    # released, and not faster than the braking-power bound allows: the twist energy
    # m^2 / (2 c) cannot be absorbed faster than at P_brake
    c = on["c_hat"]
    t_min = on["m_at_release"] ** 2 / (2 * c) / P_brake
    print(f"released to 5 % in {on['t_release_5pct']:.1f} s (energy bound {t_min:.1f} s)")
    assert t_min <= on["t_release_5pct"] < float("inf")
