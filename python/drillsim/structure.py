"""System-structure files for the closed loop, generated from master.CONNECTIONS.

The fmpy master (master.py) connects the two FMUs by variable name from the list
CONNECTIONS; this module writes the same closed loop for tools we did not write:

- an SSP 1.0 package (`.ssp`: a zip with `SystemStructure.ssd` and both FMUs under
  `resources/`, optionally parameter sets `resources/<name>_<instance>.ssv` bound to the
  components), read by fmpy.ssp, libcosim and Ecos. By default the system has connectors of
  its own: the operator's inputs (master.OPERATOR_INPUTS, the weight to the plant and to the
  controller's reading) and the main outputs (SYSTEM_OUTPUTS), with their units, so that a
  tool drives the closed loop from outside; a package without them (`system_inputs=()`,
  `system_outputs=()`, CLI `--closed`) is for the importers that refuse connections to the
  system's own connectors (libcosim 0.0.6, Ecos 0.7.2);
- an `OspSystemStructure.xml` for the Open Simulation Platform (libcosim), next to the FMUs.

Connector kinds and types come from each FMU's modelDescription; nothing is written down twice.
"""
from __future__ import annotations

import os
import shutil
import zipfile
from pathlib import Path
from typing import Dict, Iterable, List, Mapping, Optional, Sequence, Tuple
from xml.sax.saxutils import quoteattr

from fmpy import read_model_description

from .master import (
    CONNECTIONS, CONTROLLER_FMU, DEFAULT_RECORD, OPERATOR_INPUTS, OPERATOR_INPUTS_ALSO, PLANT_FMU,
)

SYSTEM_NAME = "DrillStringClosedLoop"
NS_SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
NS_SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
NS_SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
NS_OSP = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
FMU_MIME = "application/x-fmu-sharedlibrary"

# SSP and OSP type element names for the modelDescription types our FMUs use
_TYPES = {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean"}

# The system's output connectors: the master's default record, each named by its variable
# (system connector name -> (instance, variable))
SYSTEM_OUTPUTS = {r.split(".", 1)[1]: tuple(r.split(".", 1)) for r in DEFAULT_RECORD}
if len(SYSTEM_OUTPUTS) != len(DEFAULT_RECORD) or set(SYSTEM_OUTPUTS) & set(OPERATOR_INPUTS):
    raise ValueError("system connector names must be unique")

# the SI base units of ssc:BaseUnit, as in FMI 2.0's BaseUnit
_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def _fmus(plant_fmu: os.PathLike, controller_fmu: os.PathLike) -> Dict[str, Path]:
    return {"plant": Path(plant_fmu), "controller": Path(controller_fmu)}


def _variables(fmus: Mapping[str, Path]) -> Dict[str, Dict[str, object]]:
    return {
        inst: {v.name: v for v in read_model_description(str(p)).modelVariables}
        for inst, p in fmus.items()
    }


def _unit_definitions(fmus: Mapping[str, Path]) -> Dict[str, Tuple[Tuple[int, ...], float, float]]:
    """unit name -> (base exponents in _BASE order, factor, offset), from the FMUs'
    UnitDefinitions; a name the two FMUs define differently is refused."""
    out: Dict[str, Tuple[Tuple[int, ...], float, float]] = {}
    for inst, p in fmus.items():
        for u in read_model_description(str(p)).unitDefinitions:
            b = u.baseUnit
            d = ((tuple(int(getattr(b, k)) for k in _BASE), float(b.factor), float(b.offset))
                 if b is not None else ((0,) * len(_BASE), 1.0, 0.0))
            if out.setdefault(u.name, d) != d:
                raise ValueError(f"unit {u.name!r} defined differently in {inst}")
    return out


def _connector_type(v) -> Tuple[str, Optional[str]]:
    """(SSP type, unit or None) of a connector for variable v: a Real carries its unit."""
    ty = _TYPES[v.type]
    return ty, (v.unit if ty == "Real" else None)


def _type_xml(ty: Tuple[str, Optional[str]]) -> str:
    name, unit = ty
    return f"<ssc:{name} unit={quoteattr(unit)}/>" if unit else f"<ssc:{name}/>"


def _var(vars_: Mapping[str, Mapping[str, object]], inst: str, name: str):
    try:
        return vars_[inst][name]
    except KeyError:
        raise KeyError(f"{inst} has no variable {name!r}") from None


def _literal(ty: str, value) -> str:
    if ty == "Real":
        return repr(float(value))
    if ty == "Integer":
        return str(int(value))
    if ty == "Boolean":
        return "true" if bool(value) else "false"
    raise TypeError(f"unsupported type {ty}")


def input_targets(op: str) -> List[Tuple[str, str]]:
    """The component variables an operator input drives: its own (master.OPERATOR_INPUTS) and
    those that read it as well (master.OPERATOR_INPUTS_ALSO: the controller's weight reading)."""
    return [OPERATOR_INPUTS[op]] + ([OPERATOR_INPUTS_ALSO[op]] if op in OPERATOR_INPUTS_ALSO else [])


def component_connectors(
    vars_: Mapping[str, Mapping[str, object]],
    system_inputs: Iterable[str],
    observe: Iterable[str],
    system_outputs: Iterable[str] = (),
) -> Dict[str, Dict[str, Tuple[str, Tuple[str, Optional[str]]]]]:
    """instance -> {variable: (kind, (type, unit))} for every variable the structure must
    expose: both ends of each CONNECTION, the component side of each system input and system
    output (SYSTEM_OUTPUTS), and the outputs listed in `observe` ("instance.variable")."""
    out: Dict[str, Dict[str, Tuple[str, Tuple[str, Optional[str]]]]] = {inst: {} for inst in vars_}

    def add(inst: str, name: str) -> None:
        v = _var(vars_, inst, name)
        if v.causality not in ("input", "output"):
            return  # SSP connectors of kind parameter are not signals; not observed here
        out[inst][name] = (v.causality, _connector_type(v))

    for (a, av), (b, bv) in CONNECTIONS:
        add(a, av)
        add(b, bv)
    for op in system_inputs:
        for target in input_targets(op):
            add(*target)
    for name in system_outputs:
        add(*SYSTEM_OUTPUTS[name])
    for r in observe:
        inst, name = r.split(".", 1)
        add(inst, name)
    return out


def system_connectors(
    vars_: Mapping[str, Mapping[str, object]],
    system_inputs: Sequence[str],
    system_outputs: Sequence[str],
) -> List[Tuple[str, str, Tuple[str, Optional[str]]]]:
    """(name, kind, (type, unit)) of the system's own connectors: each input takes the
    type and unit of the variable it drives (all its targets agree), each output those of the
    variable it shows."""
    out = []
    for op in system_inputs:
        types = {_connector_type(_var(vars_, *t)) for t in input_targets(op)}
        if len(types) != 1:
            raise ValueError(f"the targets of {op} differ in type or unit: {types}")
        out.append((op, "input", types.pop()))
    for name in system_outputs:
        v = _var(vars_, *SYSTEM_OUTPUTS[name])
        if v.causality != "output":
            raise ValueError(f"{SYSTEM_OUTPUTS[name]} is not an output")
        out.append((name, "output", _connector_type(v)))
    return out


def ssv_xml(
    inst: str,
    parameters: Mapping[str, object],
    vars_: Mapping[str, Mapping[str, object]],
    name: str = "parameters",
) -> str:
    """An SSP parameter set for the component `inst`: keys are its variable names."""
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<ssv:ParameterSet xmlns:ssv="{NS_SSV}" version="1.0" name={quoteattr(name)}>',
        "  <ssv:Parameters>",
    ]
    for var, value in parameters.items():
        ty = _var(vars_, inst, var).type
        lines.append(
            f"    <ssv:Parameter name={quoteattr(var)}>"
            f'<ssv:{_TYPES[ty]} value="{_literal(ty, value)}"/></ssv:Parameter>'
        )
    lines += ["  </ssv:Parameters>", "</ssv:ParameterSet>", ""]
    return "\n".join(lines)


def ssd_xml(
    fmus: Mapping[str, Path],
    system_inputs: Sequence[str] = tuple(OPERATOR_INPUTS),
    observe: Iterable[str] = DEFAULT_RECORD,
    parameter_sets: Optional[Mapping[str, str]] = None,
    start_time: float = 0.0,
    stop_time: Optional[float] = None,
    system_outputs: Sequence[str] = tuple(SYSTEM_OUTPUTS),
) -> str:
    """SystemStructure.ssd (SSP 1.0) of the closed loop. `system_inputs` are names of
    master.OPERATOR_INPUTS exposed as system input connectors, each connected to every
    component variable that reads it (input_targets); `system_outputs` are names of
    SYSTEM_OUTPUTS exposed as system output connectors. Real connectors carry the unit of
    their variable, defined under ssd:Units from the FMUs' UnitDefinitions. Connections from
    and to the system's own connectors are read by fmpy.ssp, but refused by libcosim 0.0.6
    and Ecos 0.7.2: for those, pass both as (). `parameter_sets` maps an instance to the
    resource path of the .ssv bound to that component (component-level bindings are the form
    all three tools read)."""
    vars_ = _variables(fmus)
    comps = component_connectors(vars_, system_inputs, observe, system_outputs)
    sys_conns = system_connectors(vars_, system_inputs, system_outputs)
    L = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<ssd:SystemStructureDescription xmlns:ssd="{NS_SSD}" xmlns:ssc="{NS_SSC}" '
        f'version="1.0" name="{SYSTEM_NAME}">',
        f'  <ssd:System name="{SYSTEM_NAME}">',
    ]
    if sys_conns:
        L.append("    <ssd:Connectors>")
        for name, kind, ty in sys_conns:
            L.append(f'      <ssd:Connector name="{name}" kind="{kind}">{_type_xml(ty)}'
                     "</ssd:Connector>")
        L.append("    </ssd:Connectors>")
    L.append("    <ssd:Elements>")
    for inst, path in fmus.items():
        L.append(
            f'      <ssd:Component name="{inst}" type="{FMU_MIME}" '
            f'source="resources/{path.name}">'
        )
        L.append("        <ssd:Connectors>")
        for name, (kind, ty) in comps[inst].items():
            L.append(f'          <ssd:Connector name="{name}" kind="{kind}">{_type_xml(ty)}'
                     "</ssd:Connector>")
        L.append("        </ssd:Connectors>")
        if parameter_sets and inst in parameter_sets:
            L += [
                "        <ssd:ParameterBindings>",
                f"          <ssd:ParameterBinding source={quoteattr(parameter_sets[inst])}/>",
                "        </ssd:ParameterBindings>",
            ]
        L.append("      </ssd:Component>")
    L += ["    </ssd:Elements>", "    <ssd:Connections>"]
    for (a, av), (b, bv) in CONNECTIONS:
        L.append(
            f'      <ssd:Connection startElement="{a}" startConnector="{av}" '
            f'endElement="{b}" endConnector="{bv}"/>'
        )
    for op in system_inputs:
        for inst, var in input_targets(op):
            L.append(
                f'      <ssd:Connection startConnector="{op}" endElement="{inst}" '
                f'endConnector="{var}"/>'
            )
    for name in system_outputs:
        inst, var = SYSTEM_OUTPUTS[name]
        L.append(
            f'      <ssd:Connection startElement="{inst}" startConnector="{var}" '
            f'endConnector="{name}"/>'
        )
    L += ["    </ssd:Connections>", "  </ssd:System>"]
    units = _unit_definitions(fmus)
    used = sorted({unit for cs in comps.values() for _, (_, unit) in cs.values() if unit}
                  | {unit for _, _, (_, unit) in sys_conns if unit})
    if used:
        L.append("  <ssd:Units>")
        for u in used:
            if u not in units:
                raise KeyError(f"unit {u!r} is not defined in the FMUs' UnitDefinitions")
            exps, factor, offset = units[u]
            attrs = "".join(f' {k}="{e}"' for k, e in zip(_BASE, exps) if e)
            if factor != 1.0:
                attrs += f' factor="{factor!r}"'
            if offset != 0.0:
                attrs += f' offset="{offset!r}"'
            L.append(f'    <ssc:Unit name={quoteattr(u)}><ssc:BaseUnit{attrs}/></ssc:Unit>')
        L.append("  </ssd:Units>")
    stop = "" if stop_time is None else f' stopTime="{float(stop_time)!r}"'
    L += [f'  <ssd:DefaultExperiment startTime="{float(start_time)!r}"{stop}/>',
          "</ssd:SystemStructureDescription>", ""]
    return "\n".join(L)


def split_parameters(parameters: Mapping[str, object]) -> Dict[str, Dict[str, object]]:
    """{"instance.variable": value} -> {instance: {variable: value}}."""
    out: Dict[str, Dict[str, object]] = {}
    for key, value in parameters.items():
        inst, var = key.split(".", 1)
        out.setdefault(inst, {})[var] = value
    return out


def write_ssp(
    path: os.PathLike,
    plant_fmu: os.PathLike = PLANT_FMU,
    controller_fmu: os.PathLike = CONTROLLER_FMU,
    system_inputs: Sequence[str] = tuple(OPERATOR_INPUTS),
    observe: Iterable[str] = DEFAULT_RECORD,
    parameters: Optional[Mapping[str, object]] = None,
    parameter_set_name: str = "parameters",
    stop_time: Optional[float] = None,
    system_outputs: Sequence[str] = tuple(SYSTEM_OUTPUTS),
) -> Path:
    """Writes the SSP package (system connectors as in ssd_xml: by default all the operator's
    inputs and all SYSTEM_OUTPUTS). `parameters` ("instance.variable" -> value) go into one
    parameter set per component, resources/<parameter_set_name>_<instance>.ssv, bound to that
    component and named `parameter_set_name`."""
    fmus = _fmus(plant_fmu, controller_fmu)
    vars_ = _variables(fmus)
    per_inst = split_parameters(parameters or {})
    for inst, ps in per_inst.items():
        if inst not in fmus:
            raise KeyError(f"no instance {inst!r}")
        for var in ps:
            _var(vars_, inst, var)
    ssv = {inst: f"resources/{parameter_set_name}_{inst}.ssv" for inst in per_inst}
    ssd = ssd_xml(fmus, system_inputs, observe, ssv, stop_time=stop_time,
                  system_outputs=system_outputs)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # fixed timestamps: the same inputs give a byte-identical package (STYLE: determinism)
    stamp = (1980, 1, 1, 0, 0, 0)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr(zipfile.ZipInfo("SystemStructure.ssd", stamp), ssd)
        for p in fmus.values():
            z.writestr(zipfile.ZipInfo(f"resources/{p.name}", stamp), p.read_bytes())
        for inst, res in ssv.items():
            z.writestr(zipfile.ZipInfo(res, stamp),
                       ssv_xml(inst, per_inst[inst], vars_, parameter_set_name))
    return path


def osp_xml(
    fmus: Mapping[str, Path],
    step_size: float,
    initial_values: Optional[Mapping[str, object]] = None,
    start_time: float = 0.0,
) -> str:
    """OspSystemStructure.xml (OSP-IS 0.1): both simulators with the same step, the
    CONNECTIONS as variable connections, `initial_values` ("instance.variable" -> value)."""
    vars_ = _variables(fmus)
    per_inst: Dict[str, Dict[str, object]] = {inst: {} for inst in fmus}
    for inst, ps in split_parameters(initial_values or {}).items():
        for var, value in ps.items():
            _var(vars_, inst, var)
            per_inst[inst][var] = value
    L = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<OspSystemStructure xmlns="{NS_OSP}" version="0.1">',
        f"  <StartTime>{float(start_time)!r}</StartTime>",
        f"  <BaseStepSize>{float(step_size)!r}</BaseStepSize>",
        "  <Algorithm>fixedStep</Algorithm>",
        "  <Simulators>",
    ]
    for inst, path in fmus.items():
        L.append(f'    <Simulator name="{inst}" source="{path.name}" stepSize="{float(step_size)!r}">')
        if per_inst[inst]:
            L.append("      <InitialValues>")
            for var, value in per_inst[inst].items():
                ty = vars_[inst][var].type
                L.append(
                    f'        <InitialValue variable="{var}">'
                    f'<{_TYPES[ty]} value="{_literal(ty, value)}"/></InitialValue>'
                )
            L.append("      </InitialValues>")
        L.append("    </Simulator>")
    L += ["  </Simulators>", "  <Connections>"]
    for (a, av), (b, bv) in CONNECTIONS:
        L += [
            "    <VariableConnection>",
            f'      <Variable simulator="{a}" name="{av}"/>',
            f'      <Variable simulator="{b}" name="{bv}"/>',
            "    </VariableConnection>",
        ]
    L += ["  </Connections>", "</OspSystemStructure>", ""]
    return "\n".join(L)


def write_osp(
    directory: os.PathLike,
    step_size: float,
    initial_values: Optional[Mapping[str, object]] = None,
    plant_fmu: os.PathLike = PLANT_FMU,
    controller_fmu: os.PathLike = CONTROLLER_FMU,
) -> Path:
    """Writes `directory`/OspSystemStructure.xml with copies of both FMUs beside it (OSP
    resolves `source` relative to the file)."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    fmus = _fmus(plant_fmu, controller_fmu)
    for p in fmus.values():
        shutil.copyfile(p, d / p.name)
    out = d / "OspSystemStructure.xml"
    out.write_text(osp_xml(fmus, step_size, initial_values))
    return out


def main(argv: Optional[Sequence[str]] = None) -> None:
    """`python -m drillsim.structure OUTDIR`: the closed-loop SSP and OSP files for the default
    FMUs (default parameters). The SSP has system connectors for the operator's inputs and the
    main outputs, through which an importer drives it; with --closed it has none (the
    operator's inputs are then set by the importer on each FMU, as in the OSP file)."""
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--step", type=float, default=0.005)
    ap.add_argument("--closed", action="store_true",
                    help="no system connectors (for libcosim 0.0.6 and Ecos 0.7.2, which "
                         "refuse connections to them)")
    a = ap.parse_args(argv)
    none = dict(system_inputs=(), system_outputs=()) if a.closed else {}
    ssp = write_ssp(a.out / f"{SYSTEM_NAME}.ssp", **none)
    osp = write_osp(a.out / "osp", a.step)
    print(ssp)
    print(osp)


if __name__ == "__main__":
    main()
