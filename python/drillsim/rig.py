"""The default rig of design §8 for checks made outside the FMUs: the start values of the
FMUs' parameters and inputs, read from their modelDescription (the checked-in
modelDescription/<id>.xml, which `fmu_build --check-xml` and tests/model_description.rs keep
equal to the packaged FMUs'). Python holds no copy of a default; the Rust variable tables
(src/fmus/) are the one place each is declared."""
from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Dict, Union

MD_DIR = Path(__file__).resolve().parents[2] / "modelDescription"
Value = Union[float, int, bool]


@functools.lru_cache(maxsize=None)
def start_values(model_id: str) -> Dict[str, Value]:
    """name -> start value of every parameter and input of the FMU, typed as declared."""
    root = ET.parse(MD_DIR / f"{model_id}.xml").getroot()
    out: Dict[str, Value] = {}
    for v in root.iter("ScalarVariable"):
        if v.get("causality") not in ("parameter", "input"):
            continue
        ty = v[0]
        start = ty.get("start")
        if start is None:
            continue
        if ty.tag == "Real":
            out[v.get("name")] = float(start)
        elif ty.tag == "Integer":
            out[v.get("name")] = int(start)
        elif ty.tag == "Boolean":
            out[v.get("name")] = start == "true"
    return out


PLANT = start_values("DrillStringPlant")
CONTROLLER = start_values("DrillStringController")

G = PLANT["G"]
RHO = PLANT["rho"]
# the string geometry and the inertias at its ends
DEFAULT = {k: PLANT[k] for k in (
    "l_dp", "d_o_dp", "d_i_dp", "l_hw", "d_o_hw", "d_i_hw", "l_c", "d_o_c", "d_i_c",
    "J_tool", "J_1")}


def polar_moment(d_o: float, d_i: float) -> float:
    return math.pi * (d_o**4 - d_i**4) / 32.0


def total_inertia(rig: dict | None = None) -> float:
    """J_1 + string + tool (kg.m2)."""
    r = {**DEFAULT, **(rig or {})}
    j = r["J_1"] + r["J_tool"]
    for s in ("dp", "hw", "c"):
        j += RHO * polar_moment(r[f"d_o_{s}"], r[f"d_i_{s}"]) * r[f"l_{s}"]
    return j


def series_stiffness(rig: dict | None = None) -> float:
    """Series torsional stiffness of the three sections, design §2 (N.m/rad)."""
    r = {**DEFAULT, **(rig or {})}
    return 1.0 / sum(r[f"l_{s}"] / (G * polar_moment(r[f"d_o_{s}"], r[f"d_i_{s}"]))
                     for s in ("dp", "hw", "c"))
