"""The controller runs at its own sample time T at the instants k T, inside any communication
step, with inputs held (zero-order hold): its samples do not depend on the master's step."""
import math

import pytest

from conftest import LoggedSlave

T = 0.005


def run(path, h: float, t_end: float = 2.0, params=None):
    """Controller alone; the input is a function of the communication time. Returns m_1R
    after each communication step, keyed by the time at the end of the step."""
    s = LoggedSlave(path)
    try:
        s.init(params or {})
        out = {}
        n = int(round(t_end / h))
        for k in range(n):
            t = k * h
            s.set("omega_R_op", 6.0)
            s.set("omega_1", 6.0 + 0.5 * math.sin(3.0 * t))
            s.fmu.doStep(t, h)
            out[round((k + 1) * h, 9)] = s.get("m_1R")
        return out
    finally:
        s.close()


def test_samples_are_independent_of_a_finer_communication_step(controller_path):
    ref = run(controller_path, T)
    for div in (2, 5):
        fine = run(controller_path, T / div)
        # at every controller instant the outputs agree exactly
        for t, v in ref.items():
            assert fine[t] == v, (div, t)


def test_outputs_are_held_between_samples(controller_path):
    fine = run(controller_path, T / 5, t_end=0.2)
    times = sorted(fine)
    for a, b in zip(times, times[1:]):
        # the sample at k T happens in the step that starts at k T: values change only on
        # steps whose start is a sample instant
        start = round(a, 9)
        if abs(start / T - round(start / T)) > 1e-6:
            assert fine[b] == fine[a], (a, b)


@pytest.mark.parametrize("T_param", [0.001, 0.02])
def test_other_sample_times(controller_path, T_param):
    ref = run(controller_path, T_param, params={"T": T_param}, t_end=1.0)
    fine = run(controller_path, T_param / 4, params={"T": T_param}, t_end=1.0)
    for t, v in ref.items():
        assert fine[t] == v
