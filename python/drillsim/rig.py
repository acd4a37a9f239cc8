"""The default rig of design §8 as plain numbers (for checks made outside the FMUs)."""
from __future__ import annotations

import math

G = 79.3e9
RHO = 7850.0
DEFAULT = {
    "l_dp": 3000.0, "d_o_dp": 0.127, "d_i_dp": 0.1086,
    "l_hw": 150.0, "d_o_hw": 0.127, "d_i_hw": 0.0762,
    "l_c": 150.0, "d_o_c": 0.2032, "d_i_c": 0.0714,
    "J_tool": 50.0, "J_1": 3000.0,
}


def polar_moment(d_o: float, d_i: float) -> float:
    return math.pi * (d_o**4 - d_i**4) / 32.0


def total_inertia(rig: dict | None = None) -> float:
    """J_1 + string + tool (kg.m2)."""
    r = {**DEFAULT, **(rig or {})}
    j = r["J_1"] + r["J_tool"]
    for s in ("dp", "hw", "c"):
        j += RHO * polar_moment(r[f"d_o_{s}"], r[f"d_i_{s}"]) * r[f"l_{s}"]
    return j
