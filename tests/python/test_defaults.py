"""Python holds no copy of a default: every default the Python side uses (drillsim.rig, the
sweep's case keys) is the start value the packaged FMU declares in its
modelDescription. A copy typed into Python fails here as soon as the Rust default moves."""
from __future__ import annotations

import pytest
from fmpy import read_model_description

from drillsim import rig, sweep
from drillsim.master import CONTROLLER_FMU, PLANT_FMU

pytestmark = pytest.mark.usefixtures("plant_path", "controller_path")


def fmu_starts(path) -> dict:
    """name -> start value of the packaged FMU's parameters and inputs (fmpy's reading)."""
    out = {}
    for v in read_model_description(str(path)).modelVariables:
        if v.causality in ("parameter", "input") and v.start is not None:
            out[v.name] = {"Real": float, "Integer": int,
                           "Boolean": lambda s: s in (True, "true", "1")}[v.type](v.start)
    return out


PLANT, CONTROLLER = fmu_starts(PLANT_FMU), fmu_starts(CONTROLLER_FMU)


def test_rig_holds_every_start_value_of_the_packaged_fmus():
    assert rig.PLANT == PLANT
    assert rig.CONTROLLER == CONTROLLER
    assert {k: type(v) for k, v in rig.CONTROLLER.items()} == \
        {k: type(v) for k, v in CONTROLLER.items()}


def agrees(d: dict, starts: dict) -> list:
    return [f"{k}: {v!r} != {starts[k]!r}" for k, v in d.items() if k in starts and v != starts[k]]


def test_python_defaults_are_the_modelDescription_start_values():
    assert set(rig.DEFAULT) <= set(PLANT)
    assert not agrees(rig.DEFAULT, PLANT)
    assert (rig.G, rig.RHO) == (PLANT["G"], PLANT["rho"])
    # (the case key WoB is the S2 drilling's weight on bit, not the input's start value)
    plant_keys = {k: v for k, v in sweep.CASE_KEYS.items() if k in PLANT and k != "WoB"}
    assert set(plant_keys) == {"l_dp", "mu_s", "J_1", "k_T", "T_sigma"}
    assert not agrees(plant_keys, PLANT)
    assert (sweep.CASE_KEYS["T"], sweep.CASE_KEYS["mode"]) == (CONTROLLER["T"], CONTROLLER["mode"])
    assert sweep.CASE_KEYS["friction_ratio"] == PLANT["mu_c"] / PLANT["mu_s"]


def test_a_diverging_copy_is_reported():
    copy = {**rig.DEFAULT, "l_dp": rig.DEFAULT["l_dp"] + 1.0}
    assert agrees(copy, PLANT) == [f"l_dp: {copy['l_dp']!r} != {PLANT['l_dp']!r}"]
