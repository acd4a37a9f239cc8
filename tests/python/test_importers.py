"""The closed loop in importers we did not write: fmpy's own SSP runner, libcosim
(libcosimpy: from the OSP file, from the SSP package, from explicit connections) and Ecos
(ecospy: in-process, from the SSP package, and through its proxyfmu server, one process per
FMU instance). Every run is the default drilling scenario S2 (60 rpm, WoB ramp to 15 t over
20 s, controller mode 1, 30 s at h = 5 ms) and must reproduce the fmpy master
(drillsim.master.simulate) step by step. The drivable package (the one the CLI writes, with
system connectors) is driven through those connectors alone, in S2 with every operator input
moving (DRIVER), by fmpy.ssp and by libcosim.

Start-up semantics of the importers, as measured here:
- master, libcosim, Ecos: the inputs of the first step are the FMUs' outputs after
  initialization (all zero for these FMUs), the operator's inputs at t are set before the step
  from t.
- fmpy.ssp.simulate_ssp: every connector starts at 0.0 and is written to the FMU before each
  step from the value the connections carried after the previous step, so a system input given
  as f(t) reaches the FMU one step late, and its row labelled t holds the values after the step
  to t + h. The test feeds WoB(t + h) and gives the constant operator inputs as an SSP parameter
  set (start values): then the runs agree (WoB(0) = 0 = the connector's start value).
  Driven through the system connectors alone, every operator input is 0 (false) in the first
  step: the master reproduces that with the same operator, zero at t = 0 (delayed_operator).
- libcosim 0.0.6 refuses an SSD whose connections start or end at the system (its
  ssp_parser requires startElement and endElement): the drivable package is run by libcosim
  from the package's FMUs and component connections, with the system connectors resolved from
  the SSD by this test (run_libcosim_system).
"""
from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

from drillsim import master, structure

H = 0.005
T_END = 30.0
N = int(round(T_END / H))
OMEGA_R_OP = 2.0 * math.pi  # 60 rpm


def wob(t: float) -> float:
    """S2: weight on bit ramped to 15 t over 20 s."""
    return 15.0 * min(t / 20.0, 1.0)


def operator(t: float):
    return {"omega_R_op": OMEGA_R_OP, "WoB": wob(t), "bit_on_bottom": True}


# constant operator inputs and the controller mode, as start values
START = {"controller.omega_R_op": OMEGA_R_OP, "controller.bit_on_bottom": True,
         "controller.mode": 1}
SIGNALS = ["plant.omega_1", "plant.omega_2", "plant.m", "plant.m_1", "plant.m_f2",
           "controller.m_1R", "controller.m_hat", "controller.omega_R"]
# within 1e-6 relative (all importers here agree from the very first step)
REL = 1e-6


@pytest.fixture(scope="module")
def reference():
    """The fmpy master run; row k + 1 is the state after the k-th step."""
    r = master.simulate(operator, T_END, H, controller_params={"mode": 1}, record=SIGNALS)
    assert len(r.t) == N + 1
    # the drilling case: the bit sticks in the WoB ramp and slips later, so every importer
    # goes through the stick/slip switching (a discontinuity that would amplify differences)
    w2 = r["plant.omega_2"]
    turning = int(np.argmax(w2 > 0.5 * OMEGA_R_OP))
    stuck = turning + np.flatnonzero(w2[turning:] == 0.0)
    assert turning > 0 and len(stuck) * H >= 2.0, "the bit never sticks for 2 s once turning"
    assert w2[stuck[-1]:].max() > 2.0 * OMEGA_R_OP
    return {s: r[s][1:] for s in SIGNALS}


def assert_agrees(name: str, got: dict, ref: dict, first: int = 0, signals=SIGNALS) -> None:
    """Each signal within REL of the master's from step `first` on, relative to the sample
    (with a floor of 1e-3 of the signal's peak, for zero crossings)."""
    worst = {}
    for s in signals:
        a = np.asarray(got[s], dtype=float)[first:N]
        b = ref[s][first:N]
        assert a.shape == b.shape, f"{name}: {s} has {a.shape} samples, master {b.shape}"
        peak = np.abs(ref[s]).max()
        scale = np.maximum(np.abs(b), 1e-3 * peak) if peak > 0 else np.ones_like(b)
        err = np.abs(a - b) / scale
        worst[s] = float(err.max())
        k = int(err.argmax())
        assert err.max() <= REL, (
            f"{name}: {s} differs at t = {(first + k + 1) * H:.3f} s: {a[k]!r} vs master {b[k]!r}"
        )
    print(f"{name}: worst relative difference {max(worst.values()):.2e} ({worst})")


def vrs(fmu: Path) -> dict:
    from fmpy import read_model_description

    return {v.name: v.valueReference for v in read_model_description(str(fmu)).modelVariables}


@pytest.fixture(scope="module")
def vr():
    return {"plant": vrs(master.PLANT_FMU), "controller": vrs(master.CONTROLLER_FMU)}


@pytest.fixture(scope="module")
def ssp(tmp_path_factory) -> Path:
    """The closed S2 package for libcosim and Ecos (no system connectors, which both refuse):
    operator inputs are start values (component parameter sets named S2) and WoB is set by
    the importer's own API."""
    return structure.write_ssp(
        tmp_path_factory.mktemp("ssp") / "S2.ssp", system_inputs=(), system_outputs=(),
        observe=SIGNALS, parameters=START, parameter_set_name="S2", stop_time=T_END)


@pytest.fixture(scope="module")
def ssp_with_input(tmp_path_factory) -> Path:
    """The S2 package for fmpy.ssp, whose runner feeds time functions only to system inputs:
    WoB is a system input connector."""
    return structure.write_ssp(
        tmp_path_factory.mktemp("ssp") / "S2_input.ssp", system_inputs=("WoB",),
        system_outputs=(), observe=SIGNALS, parameters=START, parameter_set_name="S2",
        stop_time=T_END)


@pytest.fixture(scope="module")
def drivable_ssp(tmp_path_factory) -> Path:
    """The package `python -m drillsim.structure OUT` writes (default FMUs and parameters)."""
    out = tmp_path_factory.mktemp("cli")
    structure.main([str(out)])
    return out / f"{structure.SYSTEM_NAME}.ssp"


# S2 with every operator input moving, through the system connectors: the speed reference
# stepped to 60 rpm, the S2 weight ramp, the bit on bottom from 0.5 s (the stuck-bit hold
# engaged), the operator's torque limit lowered from 50 to 35 kN.m at 22 s and an auto-tune
# request (a rising edge) at 26 s
M_MAX_LOW, T_M_MAX, T_AUTOTUNE = 35e3, 22.0, 26.0


def driver(t: float) -> dict:
    return {"omega_R_op": OMEGA_R_OP, "WoB": wob(t), "bit_on_bottom": t >= 0.5,
            "M_max_op": 50e3 if t < T_M_MAX else M_MAX_LOW, "autotune": t >= T_AUTOTUNE}


def delayed_operator(t: float) -> dict:
    """`driver` as fmpy.ssp's system inputs deliver it when fed driver(t + h): every
    connector is 0 (false) in the first step."""
    return {k: type(v)(0) for k, v in driver(t).items()} if t == 0.0 else driver(t)


OUTPUTS = [".".join(structure.SYSTEM_OUTPUTS[n]) for n in structure.SYSTEM_OUTPUTS]


def master_driven(operator) -> dict:
    r = master.simulate(operator, T_END, H, record=OUTPUTS)
    assert len(r.t) == N + 1
    return {s: r[s][1:] for s in OUTPUTS}


def assert_every_input_acts(name: str, got: dict) -> None:
    """What a dead wire would leave at its start value shows in the outputs: the speed
    reference in use is the operator's until the bit is put on bottom, then the stuck-bit
    hold takes it down to the motor speed; the weight loads the bit; the lowered torque limit
    is the one in use (less the reserve M_res); the auto-tune request leaves state 0."""
    k = lambda t: int(round(t / H))  # noqa: E731  (row k: after the step to (k + 1) h)
    assert (got["controller.omega_R"][1:k(0.5) - 1] == OMEGA_R_OP).all(), name
    assert got["controller.omega_R"][k(0.5) + 1] < 0.8 * OMEGA_R_OP, name
    assert got["plant.m_f2"][k(20.0):].max() > 5e3, name
    assert got["controller.M_max"][k(T_M_MAX) - 2] > M_MAX_LOW, name
    assert got["controller.M_max"][k(T_M_MAX) + 2:].max() < M_MAX_LOW, name
    assert (got["controller.autotune_state"][:k(T_AUTOTUNE) - 1] == 0).all(), name
    assert (got["controller.autotune_state"][k(T_AUTOTUNE) + 2:] != 0).all(), name


# --- the structure files themselves -----------------------------------------------------------

def test_ssp_package_follows_the_master_connections_and_validates(tmp_path):
    from fmpy.ssp.ssd import get_connections, read_ssd

    p = structure.write_ssp(tmp_path / "a.ssp")  # by default: the drivable package
    ssd = read_ssd(str(p))  # validates against the SSP 1.0 schema shipped with fmpy
    got = {((a.parent.name, a.name), (b.parent.name, b.name))
           for a, b in get_connections(ssd.system)}
    expected = {(a, b) for a, b in master.CONNECTIONS}
    expected |= {((structure.SYSTEM_NAME, op), target)
                 for op, target in master.OPERATOR_INPUTS.items()}
    # the weight reaches the plant and the controller's weight reading
    expected |= {((structure.SYSTEM_NAME, op), target)
                 for op, target in master.OPERATOR_INPUTS_ALSO.items()}
    assert ((structure.SYSTEM_NAME, "WoB"), ("controller", "WoB")) in expected
    # every main output (the master's default record) is a system output
    expected |= {((inst, var), (structure.SYSTEM_NAME, var))
                 for inst, var in (r.split(".", 1) for r in master.DEFAULT_RECORD)}
    assert got == expected
    with zipfile.ZipFile(p) as z:
        for fmu in (master.PLANT_FMU, master.CONTROLLER_FMU):
            assert z.read(f"resources/{fmu.name}") == fmu.read_bytes()
    # deterministic: the same inputs give a byte-identical package
    q = structure.write_ssp(tmp_path / "b.ssp")
    assert p.read_bytes() == q.read_bytes()


def system_connectors(ssp: Path) -> dict:
    """name -> (kind, type, unit) of the system's own connectors, and the SSD's units as
    name -> {attribute: value} of their BaseUnit."""
    ns = {"ssd": structure.NS_SSD, "ssc": structure.NS_SSC}
    with zipfile.ZipFile(ssp) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    conns = {}
    for c in root.findall("ssd:System/ssd:Connectors/ssd:Connector", ns):
        (ty,) = list(c)
        conns[c.get("name")] = (c.get("kind"), ty.tag.split("}")[1], ty.get("unit"))
    units = {u.get("name"): dict(u.find("ssc:BaseUnit", ns).attrib)
             for u in root.findall("ssd:Units/ssc:Unit", ns)}
    return conns, units


def test_the_cli_package_has_the_operator_inputs_and_main_outputs_with_units(drivable_ssp):
    from fmpy import read_model_description

    conns, units = system_connectors(drivable_ssp)
    inputs = {n for n, (kind, *_) in conns.items() if kind == "input"}
    assert inputs == {"omega_R_op", "WoB", "bit_on_bottom", "M_max_op", "autotune"}
    outputs = {n for n, (kind, *_) in conns.items() if kind == "output"}
    assert outputs == {r.split(".", 1)[1] for r in master.DEFAULT_RECORD}
    # the contract's units (README variable tables), in SI base units with their factor
    assert conns["omega_R_op"] == ("input", "Real", "rad/s")
    assert conns["WoB"] == ("input", "Real", "t")
    assert conns["M_max_op"] == ("input", "Real", "N.m")
    assert conns["bit_on_bottom"] == ("input", "Boolean", None)
    assert conns["autotune"] == ("input", "Boolean", None)
    assert conns["m_1R"] == ("output", "Real", "N.m")
    assert conns["omega_2"] == ("output", "Real", "rad/s")
    assert conns["backspin_state"] == ("output", "Integer", None)
    assert units["t"] == {"kg": "1", "factor": "1000.0"}
    assert units["rad/s"] == {"rad": "1", "s": "-1"}
    assert units["N.m"] == {"kg": "1", "m": "2", "s": "-2"}
    # each connector has its variable's type and unit, and every unit used is defined
    vars_ = {inst: {v.name: v for v in read_model_description(str(f)).modelVariables}
             for inst, f in (("plant", master.PLANT_FMU), ("controller", master.CONTROLLER_FMU))}
    for name, (kind, ty, unit) in conns.items():
        targets = (structure.input_targets(name) if kind == "input"
                   else [structure.SYSTEM_OUTPUTS[name]])
        for inst, var in targets:
            v = vars_[inst][var]
            assert (v.type, v.unit if v.type == "Real" else None) == (ty, unit), (name, inst)
        assert unit is None or unit in units, name


def test_the_cli_closed_package_has_no_system_connectors(tmp_path):
    structure.main([str(tmp_path), "--closed"])
    conns, _ = system_connectors(tmp_path / f"{structure.SYSTEM_NAME}.ssp")
    assert conns == {}


def test_ssp_parameter_sets_are_valid_ssv_bound_to_components(ssp):
    from fmpy.ssp.ssd import read_ssd, read_ssv

    ps = read_ssv(str(ssp), resource="resources/S2_controller.ssv")  # schema-validated
    assert ps.name == "S2"
    assert {p.name: p.type for p in ps.parameters} == {
        "omega_R_op": "Real", "bit_on_bottom": "Boolean", "mode": "Integer"}
    ssd = read_ssd(str(ssp))
    bound = {e.name: [b.source for b in e.parameterBindings] for e in ssd.system.elements}
    assert bound == {"plant": [], "controller": ["resources/S2_controller.ssv"]}


def fmpy_parameter_set(ssp: Path):
    """fmpy's simulate_ssp takes one parameter set with "instance.variable" names; build it from
    the component-level sets of the package."""
    from fmpy.ssp.ssd import ParameterSet, read_ssd, read_ssv

    out = ParameterSet(name="S2")
    for e in read_ssd(str(ssp)).system.elements:
        for b in e.parameterBindings:
            for p in read_ssv(str(ssp), resource=b.source).parameters:
                p.name = f"{e.name}.{p.name}"
                out.parameters.append(p)
    return out


def test_osp_file_connects_what_the_master_connects(tmp_path):
    p = structure.write_osp(tmp_path, H, START)
    root = ET.parse(p).getroot()
    ns = {"o": structure.NS_OSP}
    conns = {tuple((v.get("simulator"), v.get("name")) for v in c.findall("o:Variable", ns))
             for c in root.findall("o:Connections/o:VariableConnection", ns)}
    assert conns == {(a, b) for a, b in master.CONNECTIONS}
    sims = {s.get("name"): s.get("source") for s in root.findall("o:Simulators/o:Simulator", ns)}
    assert sims == {"plant": master.PLANT_FMU.name, "controller": master.CONTROLLER_FMU.name}
    for src in sims.values():
        assert (tmp_path / src).read_bytes() == (master.FMU_DIR / src).read_bytes()


def test_unknown_variable_in_a_structure_is_refused(tmp_path):
    with pytest.raises(KeyError, match="no variable"):
        structure.write_osp(tmp_path, H, {"plant.no_such_thing": 1.0})


# --- fmpy.ssp ---------------------------------------------------------------------------------

def test_fmpy_ssp_runner(ssp_with_input, reference):
    from fmpy.ssp.simulation import simulate_ssp

    ps = fmpy_parameter_set(ssp_with_input)
    assert len(ps.parameters) == len(START)
    # simulate_ssp hands a system input to the FMU one step late (module docstring)
    r = simulate_ssp(str(ssp_with_input), stop_time=T_END, step_size=H, parameter_set=ps,
                     input={"WoB": lambda t: wob(t + H)})
    # its loop `while time < stop_time` with time accumulated by += h may add a step
    assert len(r) in (N, N + 1)
    assert_agrees("fmpy.ssp", {s: r[s] for s in SIGNALS}, reference)


def test_fmpy_ssp_drives_the_cli_package_through_its_system_connectors(drivable_ssp):
    from fmpy.ssp.simulation import simulate_ssp

    # no parameter set: every operator input through the system input connectors (fed one
    # step ahead, module docstring), every result read from the system output connectors;
    # the runner's time is a sum of steps, the driver gets the grid point k h it stands for
    r = simulate_ssp(str(drivable_ssp), stop_time=T_END, step_size=H,
                     input={name: (lambda t, name=name: driver((round(t / H) + 1) * H)[name])
                            for name in master.OPERATOR_INPUTS})
    assert len(r) in (N, N + 1)
    got = {o: np.asarray(r[o.split(".", 1)[1]][:N], dtype=float) for o in OUTPUTS}
    assert_every_input_acts("fmpy.ssp (system connectors)", got)
    # the same calls in the same order as the master's: the same result to the bit
    ref = master_driven(delayed_operator)
    for o in OUTPUTS:
        assert np.array_equal(got[o], ref[o]), o


# --- libcosim ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def cosim():
    from libcosimpy import CosimLogging

    CosimLogging.log_output_level(CosimLogging.CosimLogLevel.ERROR)
    import libcosimpy.CosimExecution as E
    import libcosimpy.CosimManipulator as M
    import libcosimpy.CosimObserver as O
    import libcosimpy.CosimSlave as S

    return E, M, O, S


def run_cosim(cosim, ex, vr) -> dict:
    """Steps `ex` over S2 (WoB through an override manipulator) and reads SIGNALS after each
    step."""
    _, M, O, _ = cosim
    idx = {i: ex.slave_index_from_instance_name(i) for i in ("plant", "controller")}
    man = M.CosimManipulator.create_override()
    obs = O.CosimObserver.create_last_value()
    assert ex.add_manipulator(man) and ex.add_observer(obs)
    rows = []
    for k in range(N):
        man.slave_real_values(idx["plant"], [vr["plant"]["WoB"]], [wob(k * H)])
        assert ex.step(1), f"libcosim step {k} failed"
        rows.append([obs.last_real_values(idx[i], [vr[i][v]])[0]
                     for i, v in (s.split(".", 1) for s in SIGNALS)])
    rows = np.array(rows)
    return {s: rows[:, j] for j, s in enumerate(SIGNALS)}


def test_libcosim_from_osp_file(cosim, tmp_path, vr, reference):
    E = cosim[0]
    osp = structure.write_osp(tmp_path, H, START)
    ex = E.CosimExecution.from_osp_config_file(str(osp))
    assert ex.num_slaves() == 2
    assert_agrees("libcosim (OSP)", run_cosim(cosim, ex, vr), reference)


def test_libcosim_explicit_connections(cosim, vr, reference):
    E, _, _, S = cosim
    ex = E.CosimExecution.from_step_size(int(round(H * 1e9)))
    idx = {}
    for inst, fmu in (("plant", master.PLANT_FMU), ("controller", master.CONTROLLER_FMU)):
        idx[inst] = ex.add_local_slave(S.CosimLocalSlave(str(fmu), inst))
        assert idx[inst] >= 0
    for (a, av), (b, bv) in master.CONNECTIONS:
        assert ex.connect_real_variables(idx[a], vr[a][av], idx[b], vr[b][bv]) == 0
    c = idx["controller"]
    assert ex.real_initial_value(c, vr["controller"]["omega_R_op"], OMEGA_R_OP)
    assert ex.boolean_initial_value(c, vr["controller"]["bit_on_bottom"], True)
    assert ex.integer_initial_value(c, vr["controller"]["mode"], 1)
    assert_agrees("libcosim (connections)", run_cosim(cosim, ex, vr), reference)


def test_libcosim_from_ssp_package(cosim, ssp, vr, reference):
    E = cosim[0]
    ex = E.CosimExecution.from_ssp_file(str(ssp), int(round(H * 1e9)))
    assert ex.num_slaves() == 2
    assert_agrees("libcosim (SSP)", run_cosim(cosim, ex, vr), reference)


def run_libcosim_system(cosim, ssp: Path, workdir: Path, operator) -> dict:
    """The SSP's system, as the SSD describes it, in libcosim: its components (the package's
    FMUs) and component-to-component connections as libcosim's SSP loader makes them; the
    system connectors, which that loader refuses, resolved here: each input's value at t is
    set on every component connector the SSD connects it to (override manipulator) before
    the step from t, and each output is read after the step from the component connector
    connected to it. Returns {"instance.variable": samples} of the system outputs."""
    from fmpy import read_model_description
    from fmpy.ssp.ssd import get_connections, read_ssd

    E, M, O, S = cosim
    ssd = read_ssd(str(ssp))
    system = ssd.system
    with zipfile.ZipFile(ssp) as z:
        z.extractall(workdir)
    ex = E.CosimExecution.from_step_size(int(round(H * 1e9)))
    idx, var = {}, {}
    for c in system.elements:
        idx[c.name] = ex.add_local_slave(S.CosimLocalSlave(str(workdir / c.source), c.name))
        assert idx[c.name] >= 0
        var[c.name] = {v.name: v for v in
                       read_model_description(str(workdir / c.source)).modelVariables}
    drives, shows = {}, {}
    for a, b in get_connections(system):
        if a.parent is system:
            drives.setdefault(a.name, []).append((b.parent.name, b.name))
        elif b.parent is system:
            shows[b.name] = (a.parent.name, a.name)
        else:
            va, vb = var[a.parent.name][a.name], var[b.parent.name][b.name]
            connect = {"Real": ex.connect_real_variables, "Integer": ex.connect_integer_variables,
                       "Boolean": ex.connect_boolean_variables}[va.type]
            assert connect(idx[a.parent.name], va.valueReference,
                           idx[b.parent.name], vb.valueReference) == 0
    assert set(drives) == {c.name for c in system.connectors if c.kind == "input"}
    assert set(shows) == {c.name for c in system.connectors if c.kind == "output"}
    man = M.CosimManipulator.create_override()
    obs = O.CosimObserver.create_last_value()
    assert ex.add_manipulator(man) and ex.add_observer(obs)
    setter = {"Real": man.slave_real_values, "Integer": man.slave_integer_values,
              "Boolean": man.slave_boolean_values}
    getter = {"Real": obs.last_real_values, "Integer": obs.last_integer_values,
              "Boolean": obs.last_boolean_values}
    rows = {name: [] for name in shows}
    for k in range(N):
        for name, value in operator(k * H).items():
            for inst, v in drives[name]:
                vv = var[inst][v]
                setter[vv.type](idx[inst], [vv.valueReference], [value])
        assert ex.step(1), f"libcosim step {k} failed"
        for name, (inst, v) in shows.items():
            vv = var[inst][v]
            rows[name].append(getter[vv.type](idx[inst], [vv.valueReference])[0])
    return {f"{shows[n][0]}.{shows[n][1]}": np.array(rows[n], dtype=float) for n in shows}


def test_libcosim_drives_the_cli_package_through_its_system_connectors(
        cosim, drivable_ssp, tmp_path):
    got = run_libcosim_system(cosim, drivable_ssp, tmp_path, driver)
    assert set(got) == set(OUTPUTS)
    assert_every_input_acts("libcosim (system connectors)", got)
    assert_agrees("libcosim (system connectors)", got, master_driven(driver), signals=OUTPUTS)


def test_libcosim_0_0_6_refuses_connections_to_the_system_connectors(cosim, drivable_ssp):
    """Why run_libcosim_system resolves the system connectors itself: libcosim's own SSP
    loader does not load the drivable package (if a later libcosim does, this fails and the
    test above can load it with from_ssp_file)."""
    E = cosim[0]
    with pytest.raises(AssertionError, match="Unable to create execution"):
        E.CosimExecution.from_ssp_file(str(drivable_ssp), int(round(H * 1e9)))


# --- Ecos -------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def ecos():
    import ecospy
    from ecospy.lib import EcosLib

    EcosLib.set_log_level("err")
    return ecospy


def run_ecos(sim) -> dict:
    rows = []
    for k in range(N):
        sim.set_real("plant::WoB", wob(k * H))
        sim.step()
        rows.append([sim.get_real(s.replace(".", "::")) for s in SIGNALS])
    rows = np.array(rows)
    return {s: rows[:, j] for j, s in enumerate(SIGNALS)}


def ecos_structure(ecos, uri):
    ss = ecos.EcosSimulationStructure()
    for inst, fmu in (("plant", master.PLANT_FMU), ("controller", master.CONTROLLER_FMU)):
        ss.add_model(inst, uri(fmu))
    for (a, av), (b, bv) in master.CONNECTIONS:
        ss.make_real_connection(f"{a}::{av}", f"{b}::{bv}")
    ss.add_parameter_set("S2", {k.replace(".", "::"): v for k, v in START.items()})
    return ss


def child_processes(name: str) -> list[int]:
    """PIDs of this process's children whose command is `name`."""
    me, out = os.getpid(), []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        comm = stat[stat.index("(") + 1:stat.rindex(")")]
        ppid = int(stat[stat.rindex(")") + 2:].split()[1])
        if ppid == me and comm == name:
            out.append(int(d.name))
    return out


def test_ecos_in_process(ecos, reference):
    with ecos_structure(ecos, str) as ss:
        sim = ecos.EcosSimulation(structure=ss, step_size=H)
        sim.init(parameter_set="S2")
        got = run_ecos(sim)
        assert sim.get_time() == pytest.approx(T_END, abs=1e-9)
        sim.terminate()
        sim.free()
    assert_agrees("Ecos (in-process)", got, reference)


def test_ecos_proxyfmu_runs_each_fmu_in_its_own_process(ecos, reference):
    proxy = Path(ecos.__file__).parent / "binaries" / "proxyfmu"
    assert os.access(proxy, os.X_OK), f"{proxy} is not executable (make venv sets the bit)"
    before = set(child_processes("proxyfmu"))
    with ecos_structure(ecos, lambda p: f"proxyfmu://localhost?file={p}") as ss:
        sim = ecos.EcosSimulation(structure=ss, step_size=H)
        servers = set(child_processes("proxyfmu")) - before
        assert len(servers) == 2, f"expected one proxyfmu server per instance, got {servers}"
        sim.init(parameter_set="S2")
        got = run_ecos(sim)
        sim.terminate()
        sim.free()
    assert_agrees("Ecos (proxyfmu)", got, reference)


def test_ecos_from_ssp_package(ecos, ssp, reference):
    sim = ecos.EcosSimulation(ssp_path=str(ssp), step_size=H)
    sim.init(parameter_set="S2")
    got = run_ecos(sim)
    sim.terminate()
    sim.free()
    assert_agrees("Ecos (SSP)", got, reference)


# --- a bug these importers found --------------------------------------------------------------

def test_plant_result_does_not_jump_when_h_is_off_by_rounding():
    """libcosim computes h = t_(k+1) - t_k from an integer-nanosecond clock, so h differs from
    0.005 by an ulp in some steps; the plant once took an extra internal sub-step then (the
    result changed by 1e-4 relative). Now the run with such h equals the one with exact h."""
    from drillsim.master import Slave

    def run(h_of_k):
        s = Slave(master.PLANT_FMU, "p")
        try:
            s.fmu.setupExperiment(startTime=0.0)
            s.fmu.enterInitializationMode()
            s.fmu.exitInitializationMode()
            s.set("m_1R", 40e3)
            s.set("WoB", 5.0)
            t = 0.0
            for k in range(20):
                h = h_of_k(k)
                s.fmu.doStep(t, h)
                t += h
            return s.get("m"), s.get("omega_1")
        finally:
            s.close()

    exact = run(lambda k: H)
    rounded = run(lambda k: (k + 1) * H - k * H)  # 0.005 +- 1 ulp in some steps
    assert any((k + 1) * H - k * H != H for k in range(20))  # the test does exercise it
    for a, b in zip(exact, rounded):
        assert abs(a - b) <= 1e-12 * abs(a)
