"""The FMI 3.0 FMUs (target/fmu/fmi3/<id>.fmu, `make fmus`) through fmpy, an importer we did
not write: its validation is clean, its simulate_fmu gives the FMI 2.0 FMUs' default
experiments to the bit, and its FMI3Slave (FMU3Slave) driven in the closed loop of
python/drillsim/master.py (same connections, same order) gives the FMI 2.0 loop's m_1R and
bit speed to the bit. One model, two exports: fmi2-cs/README.md."""
from __future__ import annotations

import shutil

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import FMU_DIR, fmu_path
from drillsim import master

IDS = ["DrillStringPlant", "DrillStringController"]


def fmi3_path(name: str):
    p = FMU_DIR / "fmi3" / f"{name}.fmu"
    if not p.exists():
        pytest.fail(f"{p} missing: run `make fmus` first")
    return p


@pytest.mark.parametrize("name", IDS)
def test_fmi3_fmu_validates_and_declares_what_it_supports(name):
    p = fmi3_path(name)
    assert validate_fmu(str(p)) == []
    md = read_model_description(str(p))
    md2 = read_model_description(str(fmu_path(name)))
    assert md.fmiVersion == "3.0"
    assert md.guid == md2.guid  # fmpy reads instantiationToken into guid
    cs = md.coSimulation
    assert cs.modelIdentifier == name
    # fmpy reads FMI 3.0's canGetAndSetFMUState into FMI 2.0's spelling
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.canHandleVariableCommunicationStepSize
    assert not cs.hasEventMode
    # the same variables, value references, types, units and display units (time aside)
    v3 = {v.name: v for v in md.modelVariables if v.causality != "independent"}
    v2 = {v.name: v for v in md2.modelVariables}
    assert list(v3) == list(v2)
    types = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
    for n, a in v2.items():
        b = v3[n]
        assert (b.valueReference, b.type, b.causality, b.variability, b.start) == (
            a.valueReference, types[a.type], a.causality, a.variability, a.start), n
        assert (b.unit, b.displayUnit) == (a.unit, a.displayUnit), n
    (t,) = [v for v in md.modelVariables if v.causality == "independent"]
    assert t.name == "time" and t.valueReference == len(v2)
    de, de2 = md.defaultExperiment, md2.defaultExperiment
    assert (de.startTime, de.stopTime, de.stepSize) == (de2.startTime, de2.stopTime, de2.stepSize)


@pytest.mark.parametrize("name", IDS)
def test_fmi3_default_experiment_is_bit_identical_to_fmi2(name):
    r3 = simulate_fmu(str(fmi3_path(name)))
    r2 = simulate_fmu(str(fmu_path(name)))
    assert r3.dtype.names == r2.dtype.names
    assert len(r3) == len(r2) > 100
    for n in r2.dtype.names:
        assert np.array_equal(r3[n].view(np.uint64) if r3[n].dtype == np.float64 else r3[n],
                              r2[n].view(np.uint64) if r2[n].dtype == np.float64 else r2[n]), n


class Slave3:
    """One FMI 3.0 instance with name-based access (the counterpart of master.Slave)."""

    def __init__(self, path, instance_name: str):
        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        self.fmu.instantiate()

    def set(self, name, value):
        v = self.vars[name]
        if v.type == "Float64":
            self.fmu.setFloat64([v.valueReference], [float(value)])
        elif v.type == "Int32":
            self.fmu.setInt32([v.valueReference], [int(value)])
        else:
            self.fmu.setBoolean([v.valueReference], [bool(value)])

    def get(self, name):
        v = self.vars[name]
        if v.type == "Float64":
            return self.fmu.getFloat64([v.valueReference])[0]
        if v.type == "Int32":
            return self.fmu.getInt32([v.valueReference])[0]
        return bool(self.fmu.getBoolean([v.valueReference])[0])

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def s2(t: float):
    """S2 (design §8): 60 rpm from rest, WoB ramped 0 -> 15 t over 20 s."""
    return {"omega_R_op": 6.283, "WoB": min(15.0, 15.0 * t / 20.0)}


RECORD = ["controller.m_1R", "plant.omega_2", "plant.omega_1", "plant.m_1"]


def closed_loop_fmi3(operator, t_end: float, h: float = 0.005):
    """master.simulate's Jacobi loop (its CONNECTIONS, OPERATOR_INPUTS and order) over the FMI
    3.0 FMUs."""
    slaves = {"plant": Slave3(fmi3_path("DrillStringPlant"), "plant"),
              "controller": Slave3(fmi3_path("DrillStringController"), "controller")}
    try:
        for s in slaves.values():
            s.fmu.enterInitializationMode(startTime=0.0, stopTime=t_end + 10 * h)

        def exchange(t):
            for name, value in operator(t).items():
                inst, var = master.OPERATOR_INPUTS[name]
                slaves[inst].set(var, value)
                if name in master.OPERATOR_INPUTS_ALSO:
                    inst, var = master.OPERATOR_INPUTS_ALSO[name]
                    slaves[inst].set(var, value)
            values = [slaves[a].get(av) for (a, av), _ in master.CONNECTIONS]
            for (_, (b, bv)), v in zip(master.CONNECTIONS, values):
                slaves[b].set(bv, v)

        exchange(0.0)
        for s in slaves.values():
            s.fmu.exitInitializationMode()
        n = int(round(t_end / h))
        rows = []
        for k in range(n + 1):
            t = k * h
            exchange(t)
            rows.append([float(slaves[r.split(".")[0]].get(r.split(".", 1)[1])) for r in RECORD])
            if k == n:
                break
            for s in slaves.values():
                event, terminate, early, last = s.fmu.doStep(t, h)
                assert not (event or terminate or early) and last == t + h
        return np.array(rows)
    finally:
        for s in slaves.values():
            s.close()


def test_fmi3_closed_loop_gives_the_fmi2_m_1R_and_bit_speed_to_the_bit():
    t_end = 10.0
    r2 = master.simulate(s2, t_end, record=RECORD)
    r3 = closed_loop_fmi3(s2, t_end)
    assert r3.shape == (len(r2.t), len(RECORD))
    for j, name in enumerate(RECORD):
        assert np.array_equal(r3[:, j].view(np.uint64), r2[name].view(np.uint64)), name
    # a loop that moved: the string spun up from rest and the command changed
    assert r3[-1, 2] > 3.0 and np.ptp(r3[:, 0]) > 0.0
