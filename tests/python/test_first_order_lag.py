"""The example FMU of the FMI layer (fmi2-cs/examples/first_order_lag), packaged by `make fmus`:
fmpy validates it, simulates its step response, and sees a discarded step."""
from __future__ import annotations

import numpy as np
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from conftest import LoggedSlave, fmu_path

DISCARD = 2


def test_validate_fmu_is_clean():
    assert validate_fmu(str(fmu_path("FirstOrderLag"))) == []


def test_step_response_is_exact():
    r = simulate_fmu(
        str(fmu_path("FirstOrderLag")),
        start_values={"u": 1.0, "K": 2.0, "T": 0.5},
        output=["y"],
    )
    assert r["time"][-1] == 5.0  # the default experiment
    np.testing.assert_allclose(r["y"], 2.0 * (1.0 - np.exp(-r["time"] / 0.5)), rtol=0, atol=1e-12)


def test_a_discarded_step_is_logged_in_its_category():
    s = LoggedSlave(fmu_path("FirstOrderLag"))
    try:
        s.init()
        s.set("u", 1.0)
        s.set("y_max", 0.1)
        res = s.fmu.dll.fmi2DoStep(s.fmu.component, 0.0, 1.0, 1)
        assert res == DISCARD
        assert any(
            c == "logStatusDiscard" and "fmi2DoStep: y would reach" in m for _, c, m in s.messages
        )
    finally:
        s.close()
