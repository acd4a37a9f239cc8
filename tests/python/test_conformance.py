"""FMI 2.0 conformance of both FMUs through fmpy: validation, and each refusal of the generic
layer returns the documented status and logs a message naming the call; nothing crashes."""
from __future__ import annotations

import math
import subprocess
import sys
import textwrap
from ctypes import POINTER, byref, c_double, c_int, c_uint, c_void_p

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2LastSuccessfulTime
from fmpy.validation import validate_fmu

from conftest import LoggedSlave, ROOT, fmu_path

WARNING, DISCARD, ERROR = 1, 2, 3


def expect_error(call, *args, **kwargs) -> None:
    with pytest.raises(FMICallException) as e:
        call(*args, **kwargs)
    assert e.value.status == ERROR, e.value


@pytest.fixture
def slave(any_fmu):
    """A LoggedSlave of each FMU, closed after the test."""
    s = LoggedSlave(any_fmu)
    try:
        yield s
    finally:
        s.close()


@pytest.fixture(params=["DrillStringPlant", "DrillStringController", "FirstOrderLag"])
def any_slave(request):
    """A LoggedSlave of each FMU and of the FMI layer's example, for the layer's behaviour."""
    s = LoggedSlave(fmu_path(request.param))
    try:
        yield s
    finally:
        s.close()


def test_validate_fmu_is_clean(any_fmu):
    assert validate_fmu(str(any_fmu)) == []


def test_wrong_guid_is_refused_and_logged(any_fmu):
    with pytest.raises(Exception, match="Failed to instantiate"):
        LoggedSlave(any_fmu, guid="{00000000-0000-0000-0000-000000000000}")


def test_wrong_guid_log_message(slave):
    # instantiate through a LoggedSlave to keep its logger, then a second, wrong one
    s = slave
    comp = s.fmu.fmi2Instantiate(b"bad", 1, b"{wrong}", b"file:///tmp", byref(s.callbacks), 0, 1)
    assert not comp
    assert any("wrong GUID" in m for _, _, m in s.messages), s.messages
    comp = s.fmu.fmi2Instantiate(b"me", 0, s.md.guid.encode(), b"", byref(s.callbacks), 0, 1)
    assert not comp
    assert any("Co-Simulation only" in m for _, _, m in s.messages)


def test_do_step_before_initialization(slave):
    s = slave
    expect_error(s.fmu.doStep, 0.0, 0.01)
    assert "fmi2DoStep: illegal call sequence in state instantiated" in s.text()


def test_set_output_is_refused(slave):
    s = slave
    s.init()
    out = next(v for v in s.md.modelVariables if v.causality == "output" and v.type == "Real")
    expect_error(s.fmu.setReal, [out.valueReference], [1.0])
    assert f"'{out.name}'" in s.text() and "may not be set" in s.text()


def test_set_fixed_parameter_after_init_is_refused(slave):
    s = slave
    s.init()
    expect_error(s.fmu.setReal, [s.vr("J_1")], [2000.0])
    assert "'J_1'" in s.text() and "stepComplete" in s.text()


def test_unknown_value_reference(slave):
    s = slave
    s.init()
    expect_error(s.fmu.getReal, [100000])
    assert "unknown value reference 100000" in s.text()


def test_nan_and_out_of_range_are_refused(slave):
    s = slave
    expect_error(s.fmu.setReal, [s.vr("J_1")], [float("nan")])
    assert "'J_1' is not finite" in s.text()
    s.fmu.reset()
    expect_error(s.fmu.setReal, [s.vr("J_1")], [-5.0])
    assert "'J_1' is below its min" in s.text()
    s.fmu.reset()
    # a refused call changes nothing: the start value is still in place
    s.init()
    assert s.get("J_1") == 3000.0


@pytest.mark.parametrize("h", [0.0, -0.01, float("nan")])
def test_non_positive_step_is_refused(slave, h):
    s = slave
    s.init()
    expect_error(s.fmu.doStep, 0.0, h)
    assert "communicationStepSize" in s.text()


def test_wrong_communication_point_is_refused(slave):
    s = slave
    s.init()
    s.fmu.doStep(0.0, 0.01)
    expect_error(s.fmu.doStep, 0.05, 0.01)
    assert "does not match the FMU's time 0.01" in s.text()
    # after an error only reset/free/get are allowed: a further step is refused
    expect_error(s.fmu.doStep, 0.01, 0.01)
    assert "illegal call sequence in state error" in s.text()


def test_step_past_stop_time_is_refused(slave):
    s = slave
    s.init(stop=0.1)
    s.fmu.doStep(0.0, 0.1)
    expect_error(s.fmu.doStep, 0.1, 0.01)
    assert "stop time" in s.text()


def test_partial_and_variable_steps_land_exactly(slave):
    s = slave
    s.init()
    t = 0.0
    for h in [0.0037, 0.01, 0.0001, 0.123, 0.005]:
        s.fmu.doStep(t, h)
        t += h
    v = c_double()
    s.fmu.fmi2GetRealStatus(s.fmu.component, fmi2LastSuccessfulTime, byref(v))
    assert v.value == t


def test_corrupt_serialized_state_is_refused(slave):
    s = slave
    s.init()
    s.fmu.doStep(0.0, 0.01)
    state = s.fmu.getFMUstate()
    good = bytes(s.fmu.serializeFMUstate(state))
    bad = bytearray(good)
    bad[len(bad) // 2] ^= 0xFF
    for blob, msg in [
        (bytes(bad), "checksum"),
        (good[:-20], "checksum"),
        (b"garbage-that-is-not-a-state", "bad magic"),
        (b"", "bad magic"),
    ]:
        expect_error(s.fmu.deSerializeFMUstate, blob)
        assert msg in s.text(), s.text()
        s.fmu.reset()
    s.fmu.freeFMUstate(state)


def run_steps(s: LoggedSlave, n: int, h: float, t0: float = 0.0, inputs=None) -> list:
    out = []
    names = [v.name for v in s.md.modelVariables if v.causality == "output" and v.type == "Real"]
    vrs = [s.vr(n_) for n_ in names]
    t = t0
    for k in range(n):
        for name, f in (inputs or {}).items():
            s.set(name, f(t))
        s.fmu.doStep(t, h)
        t = t0 + (k + 1) * h
        out.append(s.fmu.getReal(vrs))
    return out


PLANT_INPUTS = {"m_1R": lambda t: 20e3 * math.sin(2.0 * t), "WoB": lambda t: 10.0}
CONTROLLER_INPUTS = {
    "omega_R_op": lambda t: 6.0,
    "omega_1": lambda t: 6.0 + math.sin(3.0 * t),
    "m_1": lambda t: 1e4,
}


def inputs_for(md) -> dict:
    return {"DrillStringPlant": PLANT_INPUTS, "DrillStringController": CONTROLLER_INPUTS,
            "FirstOrderLag": {"u": lambda t: 1.0}}[md.modelName]


def test_interleaved_instances_equal_single(any_fmu):
    a, b, c = LoggedSlave(any_fmu, "a"), LoggedSlave(any_fmu, "b"), LoggedSlave(any_fmu, "c")
    try:
        inp = inputs_for(a.md)
        for s in (a, b, c):
            s.init()
        alone = run_steps(c, 200, 0.005, inputs=inp)
        ra, rb = [], []
        for k in range(200):
            ra += run_steps(a, 1, 0.005, t0=k * 0.005, inputs=inp)
            rb += run_steps(b, 1, 0.005, t0=k * 0.005, inputs=inp)
        assert ra == alone and rb == alone
        assert np.ptp(np.array(alone)) > 0  # something actually moved
    finally:
        for s in (a, b, c):
            s.close()


def test_reset_and_rerun_is_identical(slave):
    s = slave
    inp = inputs_for(s.md)
    s.init()
    first = run_steps(s, 200, 0.005, inputs=inp)
    s.fmu.reset()
    s.init()
    assert run_steps(s, 200, 0.005, inputs=inp) == first


def test_get_set_state_continues_identically(slave):
    s = slave
    inp = inputs_for(s.md)
    s.init()
    run_steps(s, 100, 0.005, inputs=inp)
    state = s.fmu.getFMUstate()
    ref = run_steps(s, 100, 0.005, t0=0.5, inputs=inp)
    s.fmu.setFMUstate(state)
    assert run_steps(s, 100, 0.005, t0=0.5, inputs=inp) == ref
    s.fmu.freeFMUstate(state)


CHILD = textwrap.dedent(
    """
    import sys, json, math
    sys.path.insert(0, {tests!r})
    from conftest import LoggedSlave
    from test_conformance import run_steps, inputs_for
    s = LoggedSlave({path!r})
    s.init()
    blob = open({blob!r}, 'rb').read()
    st = s.fmu.deSerializeFMUstate(blob)
    s.fmu.setFMUstate(st)
    out = run_steps(s, 100, 0.005, t0=0.5, inputs=inputs_for(s.md))
    print(json.dumps(out))
    s.close()
    """
)


def test_serialized_state_continues_in_a_fresh_process(any_fmu, tmp_path):
    import json

    s = LoggedSlave(any_fmu)
    try:
        inp = inputs_for(s.md)
        s.init()
        run_steps(s, 100, 0.005, inputs=inp)
        state = s.fmu.getFMUstate()
        blob = tmp_path / "state.bin"
        blob.write_bytes(bytes(s.fmu.serializeFMUstate(state)))
        ref = run_steps(s, 100, 0.005, t0=0.5, inputs=inp)
        s.fmu.freeFMUstate(state)
    finally:
        s.close()
    code = CHILD.format(tests=str(ROOT / "tests" / "python"), path=str(any_fmu), blob=str(blob))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(r.stdout) == ref


def test_unsupported_functions_refuse_with_log(slave):
    s = slave
    s.init()
    res = s.fmu.dll.fmi2CancelStep(s.fmu.component)
    assert res == ERROR
    assert "fmi2CancelStep: not supported" in s.text()


def test_debug_logging_switches_categories(any_fmu):
    s = LoggedSlave(any_fmu, logging_on=False)
    try:
        expect_error(s.fmu.doStep, 0.0, 0.01)
        # loggingOn = false: no debug logging, but the error is logged with its reason
        assert s.messages == [
            (ERROR, "logStatusError", "fmi2DoStep: illegal call sequence in state instantiated")
        ]
        s.fmu.reset()
        s.fmu.setDebugLogging(True, ["logEvents"])
        s.init()
        assert "initialization complete" in s.text()
        assert all(c in ("logStatusError", "logEvents") for _, c, _ in s.messages), s.messages
    finally:
        s.close()


@pytest.mark.parametrize("name", ["DrillStringPlant", "DrillStringController", "FirstOrderLag"])
def test_wrong_guid_and_errors_are_logged_with_logging_off(name):
    s = LoggedSlave(fmu_path(name), logging_on=False)
    try:
        comp = s.fmu.fmi2Instantiate(b"bad", 1, b"{wrong}", b"", byref(s.callbacks), 0, 0)
        assert not comp
        assert any("wrong GUID" in m for _, _, m in s.messages), s.messages
        n = len(s.messages)
        expect_error(s.fmu.doStep, 0.0, 0.01)
        assert s.messages[n:] == [
            (ERROR, "logStatusError", "fmi2DoStep: illegal call sequence in state instantiated")
        ]
    finally:
        s.close()


def test_fmu_state_right_after_instantiation(any_slave):
    s = any_slave
    state = s.fmu.getFMUstate()
    blob = bytes(s.fmu.serializeFMUstate(state))
    s.fmu.setFMUstate(state)
    s.fmu.freeFMUstate(state)
    # the instance goes on: set-up and initialization are accepted
    s.init()
    s.fmu.doStep(0.0, 0.01)
    # and a fresh state from the bytes takes it back to instantiated
    s.fmu.setFMUstate(s.fmu.deSerializeFMUstate(blob))
    s.init()
    s.fmu.doStep(0.0, 0.01)


def measured_inputs(md) -> list:
    return [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf", "above max"])
def test_bad_input_values_are_survived_and_reported(any_slave, bad):
    s = any_slave
    s.init()
    inp = inputs_for(s.md)
    run_steps(s, 20, 0.005, inputs=inp)
    for v in measured_inputs(s.md):
        if bad == "above max" and v.max is None:
            continue
        x = 10.0 * abs(float(v.max)) + 1.0 if bad == "above max" else float(bad)
        before = s.get(v.name)
        n = len(s.messages)
        s.fmu.setReal([v.valueReference], [x])  # fmi2Warning: fmpy does not raise
        new = s.messages[n:]
        assert any(st == WARNING and f"'{v.name}'" in m and "input not taken" in m
                   for st, _, m in new), new
        assert s.get(v.name) == before
    # the slave rides through on the last good values
    out = run_steps(s, 20, 0.005, t0=0.1)
    assert np.isfinite(np.array(out)).all()
    if s.md.modelName == "DrillStringController":
        # the controller was told and reports it after the next step (logEvents)
        assert "input sample(s) rejected before this step" in s.text()


def test_a_parameter_bad_value_is_still_an_error(slave):
    s = slave
    expect_error(s.fmu.setReal, [s.vr("J_1")], [float("nan")])
    assert "'J_1' is not finite" in s.text()


def test_derivative_calls_are_ignored_with_discard(any_slave):
    s = any_slave
    s.init()
    dll, c = s.fmu.dll, s.fmu.component
    vr = (c_uint * 1)(measured_inputs(s.md)[0].valueReference)
    order, value = (c_int * 1)(1), (c_double * 1)(0.0)
    for f in (dll.fmi2SetRealInputDerivatives, dll.fmi2GetRealOutputDerivatives):
        f.argtypes = [c_void_p, POINTER(c_uint), c_int, POINTER(c_int), POINTER(c_double)]
        assert f(c, vr, 1, order, value) == DISCARD
    assert "ignoring function call" in s.text()
    s.fmu.doStep(0.0, 0.01)  # the instance goes on


def test_an_instance_of_the_other_fmu_is_refused(plant_path, controller_path):
    p, c = LoggedSlave(plant_path, "p"), LoggedSlave(controller_path, "c")
    try:
        p.init()
        c.init()
        f = c.fmu.dll.fmi2DoStep
        f.argtypes = [c_void_p, c_double, c_double, c_int]
        assert f(p.fmu.component, 0.0, 0.01, 1) == ERROR
        g = c.fmu.dll.fmi2Reset
        g.argtypes = [c_void_p]
        assert g(p.fmu.component) == ERROR
        p.fmu.doStep(0.0, 0.01)  # untouched
        c.fmu.doStep(0.0, 0.01)
    finally:
        p.close()
        c.close()


def test_percent_in_messages_is_not_a_format(any_fmu):
    # an instance name with printf directives must arrive verbatim in the log
    s = LoggedSlave(any_fmu, name="%s%n%x")
    try:
        expect_error(s.fmu.doStep, 0.0, 0.01)
        assert s.messages and all(m for _, _, m in s.messages)
    finally:
        s.close()


def test_simulate_fmu_runs_the_plant(plant_path):
    """fmpy's own driver: constant torque, no friction. The string's mean speed follows the
    rigid-body law omega = m t / J_total (the torsional modes ring around it)."""
    r = simulate_fmu(
        str(plant_path), stop_time=20.0, output_interval=0.01,
        start_values={"m_1R": 5000.0, "WoB": 0.0, "zeta_s": 0.05},
        output=["omega_1", "omega_2", "m_1"],
    )
    from drillsim.rig import total_inertia  # noqa: E402

    J = total_inertia()
    t = r["time"]
    m = t > 10.0
    # mean speed over the window vs. the rigid-body speed at the window centre
    expected = 5000.0 * np.mean(t[m]) / J
    assert abs(np.mean(r["omega_1"][m]) / expected - 1.0) < 0.02
    assert abs(np.mean(r["omega_2"][m]) / expected - 1.0) < 0.02
    assert np.allclose(r["m_1"][t > 1.0], 5000.0, rtol=1e-6)


def test_absurd_step_is_discarded_not_run_for_ever(slave):
    s = slave
    s.init()
    state = s.fmu.getFMUstate()
    with pytest.raises(FMICallException) as e:
        s.fmu.doStep(0.0, 1e300)
    assert e.value.status == DISCARD
    assert "exceeds this FMU's maximum of 3600 s" in s.text()
    # the master restores the state and steps shorter
    s.fmu.setFMUstate(state)
    s.fmu.doStep(0.0, 0.01)
    s.fmu.freeFMUstate(state)
