"""Reference results of each FMU, as the Modelica Reference-FMUs ship them: beside the model's
crate, `fmus/<id>/<id>_in.csv` (the inputs) and `fmus/<id>/<id>_ref.csv` (the outputs of the
FMU's default experiment driven by that input file).

The default experiment is the modelDescription's `DefaultExperiment` (start, stop, step
size) with every parameter at its start value. The FMU runs alone, as an importer runs it:
at each communication point t_k it gets the input row of t_k (held over the step), then every
output is read, then it steps by the step size. Outputs are written every `OUTPUT_EVERY`-th
point, numbers in shortest round-trip form (`repr`), so that re-reading gives the same floats.

The input files come from one closed loop of the two FMUs (`drillsim.master.simulate`, the
Jacobi scheme) under `OPERATOR`: the plant's input file holds the controller's command and
the weight on bit it saw, the controller's the plant's outputs and the operator's inputs it
saw. Each FMU alone on its input file therefore repeats its part of that closed loop exactly.

The files stay beside the model's source, as in Reference-FMUs, and are not packaged into the
.fmu: they are outputs of the built FMU (packaging them would make the archive depend on a run
of itself), and FMI 2.0 has no place for them other than free-form documentation.

    python -m drillsim.refs            rewrite the input and reference files
    python -m drillsim.refs --check    re-simulate and compare (exit 1 on a difference)
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path
from typing import Dict, List, Sequence, Tuple

from fmpy import read_model_description

from .master import CONTROLLER_FMU, PLANT_FMU, ROOT, Slave, simulate

FMUS = {"DrillStringPlant": PLANT_FMU, "DrillStringController": CONTROLLER_FMU}
# outputs every 10th communication point (0.05 s at the default step of 5 ms); the inputs
# are written at every point, since the command changes at every sample
OUTPUT_EVERY = 10
RPM = math.pi / 30.0


def OPERATOR(t: float) -> Dict[str, float]:
    """Start-up and drilling: 60 rpm from t = 1 s, bit on bottom at 10 s, the weight ramped
    0 to 15 t over 12-32 s, a speed step down to 40 rpm at 40 s."""
    return {
        "omega_R_op": 0.0 if t < 1.0 else (60.0 if t < 40.0 else 40.0) * RPM,
        "WoB": 15.0 * min(max((t - 12.0) / 20.0, 0.0), 1.0),
        "bit_on_bottom": t >= 10.0,
        "autotune": False,
        "M_max_op": 50e3,
    }


def directory(model_id: str) -> Path:
    return ROOT / "fmus" / model_id


def input_path(model_id: str) -> Path:
    return directory(model_id) / f"{model_id}_in.csv"


def ref_path(model_id: str) -> Path:
    return directory(model_id) / f"{model_id}_ref.csv"


def variables(fmu: Path, causality: str) -> List[Tuple[str, str]]:
    """(name, type) of the FMU's variables of this causality, in declaration order."""
    md = read_model_description(str(fmu))
    return [(v.name, v.type) for v in md.modelVariables if v.causality == causality]


def default_experiment(fmu: Path) -> Tuple[float, float, float]:
    de = read_model_description(str(fmu)).defaultExperiment
    return float(de.startTime), float(de.stopTime), float(de.stepSize)


def fmt(value, ty: str) -> str:
    if ty == "Real":
        return repr(float(value))
    return str(int(value))


def parse(text: str, ty: str):
    if ty == "Real":
        return float(text)
    if ty == "Boolean":
        return int(text) != 0
    return int(text)


def write_csv(path: Path, names: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["time", *names])
        w.writerows(rows)


def read_csv(path: Path) -> Tuple[List[str], List[List[str]]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0][1:], rows[1:]


def grid(fmu: Path) -> List[float]:
    start, stop, h = default_experiment(fmu)
    n = int(round((stop - start) / h))
    return [start + k * h for k in range(n + 1)]


def closed_loop_inputs() -> Dict[str, List[List[str]]]:
    """The input rows of each FMU, recorded from the closed loop under OPERATOR."""
    times = grid(PLANT_FMU)
    if times != grid(CONTROLLER_FMU):
        raise ValueError("the two FMUs' default experiments differ")
    ins = {m: variables(p, "input") for m, p in FMUS.items()}
    inst = {"DrillStringPlant": "plant", "DrillStringController": "controller"}
    record = [f"{inst[m]}.{n}" for m, vs in ins.items() for n, _ in vs]
    res = simulate(OPERATOR, t_end=times[-1], h=times[1] - times[0], record=record)
    out = {}
    for m, vs in ins.items():
        cols = [res[f"{inst[m]}.{n}"] for n, _ in vs]
        out[m] = [[repr(t)] + [fmt(c[k], ty) for c, (_, ty) in zip(cols, vs)]
                  for k, t in enumerate(times)]
    return out


def run(model_id: str) -> Tuple[List[str], List[List[str]]]:
    """The default experiment of one FMU on its checked-in input file: output names, rows."""
    fmu = FMUS[model_id]
    ins = dict(variables(fmu, "input"))
    outs = variables(fmu, "output")
    names, in_rows = read_csv(input_path(model_id))
    if sorted(names) != sorted(ins):
        raise ValueError(f"{input_path(model_id)}: columns {names}, inputs {sorted(ins)}")
    times = grid(fmu)
    start, stop, h = default_experiment(fmu)
    if len(in_rows) != len(times) or any(float(r[0]) != t for r, t in zip(in_rows, times)):
        raise ValueError(f"{input_path(model_id)}: rows are not the grid {start}:{h}:{stop}")
    s = Slave(fmu, model_id)
    rows = []
    try:
        s.fmu.setupExperiment(startTime=start, stopTime=stop)
        s.fmu.enterInitializationMode()

        def apply(row):
            for n, v in zip(names, row[1:]):
                s.set(n, parse(v, ins[n]))

        apply(in_rows[0])
        s.fmu.exitInitializationMode()
        for k, t in enumerate(times):
            apply(in_rows[k])
            if k % OUTPUT_EVERY == 0:
                rows.append([repr(t)] + [fmt(s.get(n), ty) for n, ty in outs])
            if k + 1 < len(times):
                s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    finally:
        s.close()
    return [n for n, _ in outs], rows


def compare(model_id: str) -> List[str]:
    """Differences between a fresh run and the checked-in reference (empty: identical)."""
    names, rows = run(model_id)
    ref_names, ref_rows = read_csv(ref_path(model_id))
    if names != ref_names:
        return [f"{model_id}: outputs {names}, reference has {ref_names}"]
    if len(rows) != len(ref_rows):
        return [f"{model_id}: {len(rows)} rows, reference has {len(ref_rows)}"]
    diffs = []
    for r, q in zip(rows, ref_rows):
        for name, a, b in zip(["time"] + names, r, q):
            if float(a) != float(b):
                diffs.append(f"{model_id} t={r[0]} {name}: {a}, reference {b}")
    return diffs


def write() -> None:
    for model_id, rows in closed_loop_inputs().items():
        write_csv(input_path(model_id), [n for n, _ in variables(FMUS[model_id], "input")],
                  rows)
        print(f"wrote {input_path(model_id).relative_to(ROOT)}")
    for model_id in FMUS:
        names, rows = run(model_id)
        write_csv(ref_path(model_id), names, rows)
        print(f"wrote {ref_path(model_id).relative_to(ROOT)}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="compare instead of writing")
    a = ap.parse_args(argv)
    if not a.check:
        write()
        return 0
    diffs = [d for m in FMUS for d in compare(m)]
    for d in diffs[:20]:
        print(d)
    if diffs:
        print(f"{len(diffs)} differences; after an intended behaviour change run "
              "`make refs` and commit the files")
        return 1
    print("reference results reproduced exactly")
    return 0


if __name__ == "__main__":
    sys.exit(main())
