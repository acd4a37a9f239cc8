"""Scenarios of design §9 as data (scenarios/*.json) and their runner.

A scenario file holds:
- `rig`: `plant` and `controller` parameter dicts common to every case (FMU variable names;
  a key ending in `_rpm` is converted to rad/s under the name without the suffix);
- `operator`: ordered `phases`; each phase has tables (one per operator input:
  `omega_R_op`, `WoB`, `M_max_op`, `bit_on_bottom`, `autotune`) as `[[t, value], ...]`
  with t relative to the phase start (numbers: piecewise linear, held after the last
  point; booleans: piecewise constant), an optional `unit` per table (`rpm`), and a `start`
  condition (`{"t": 0}` for the first phase, or `{"signal": "controller.autotune_state",
  "in": [2]}`: the phase starts at the first communication point where the condition
  holds, so the operator reacts to the controller like a driller reading its display);
- `cases`: the variants to compare side by side (`label`, plant/controller overrides,
  optional operator overrides per phase), e.g. the controller modes;
- `duration`, `comm_step`, `scheme`, and `windows` for the metrics (times relative to a
  phase start: `{"phase": "drill", "from": 45, "to": 65}`).

Operator inputs are sampled on the grid `input_step` (default: the controller's sample time
T), so that a change of the communication step h <= T does not change what the FMUs see.
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional

import numpy as np

from . import metrics as M
from .inputs import InputError, check_keys, check_parameters, load_json
from .master import ROOT, DEFAULT_RECORD, Result, simulate

SCENARIO_DIR = ROOT / "scenarios"
RPM = math.pi / 30.0
INPUTS = ("omega_R_op", "WoB", "M_max_op", "bit_on_bottom", "autotune")
BOOLEAN_INPUTS = ("bit_on_bottom", "autotune")
RECORD = list(dict.fromkeys(DEFAULT_RECORD + [
    "controller.J_2_hat", "controller.c_hat", "controller.K_R", "controller.T_I",
    "controller.K_m", "controller.breakaway",
]))


def load(name_or_path: str | Path) -> dict:
    """A scenario by file path or by id prefix (`S1` finds scenarios/S1_*.json)."""
    p = Path(name_or_path)
    if not p.exists():
        hits = sorted(SCENARIO_DIR.glob(f"{name_or_path}_*.json"))
        if len(hits) != 1:
            raise FileNotFoundError(f"scenario {name_or_path!r}: {hits}")
        p = hits[0]
    sc = load_json(p)
    check_keys(p, "scenario", sc, SCENARIO_KEYS)
    check_keys(p, "rig", sc.get("rig", {}), ("plant", "controller"))
    for c in sc.get("cases", []) + sc.get("variants", []):
        check_keys(p, f"case {c.get('label', '?')!r}", c,
                   ("label", "plant", "controller", "operator", "duration", "comm_step"))
    sc["_path"] = str(p)
    return sc


# the top-level keys of a scenario file (the runner's `Scenario`, runner/src/scenario.rs)
SCENARIO_KEYS = ("id", "title", "description", "rig", "operator", "cases", "variants", "modes",
                 "duration", "comm_step", "scheme", "input_step", "record_step", "record",
                 "windows", "plots", "envelope", "slow_ramp", "next_stand", "restart",
                 "modal_f_max")


def check_scenario(sc: dict, plant_fmu, controller_fmu) -> None:
    """Every case's FMU parameters exist and lie within the modelDescription's ranges."""
    for case in cases(sc):
        plant, ctrl, _ = case_setup(sc, case)
        where = f"case {case.get('label', '?')!r}"
        check_parameters(sc.get("_path"), f"{where}: DrillStringPlant", plant, plant_fmu)
        check_parameters(sc.get("_path"), f"{where}: DrillStringController", ctrl,
                         controller_fmu)


def all_scenarios() -> List[dict]:
    return [load(p) for p in sorted(SCENARIO_DIR.glob("S*_*.json"))]


def si_params(d: Mapping[str, Any]) -> Dict[str, Any]:
    """`{"omega_init_rpm": 60}` -> `{"omega_init": 6.283...}`; other keys unchanged."""
    out = {}
    for k, v in d.items():
        if k.startswith("_"):
            continue
        if k.endswith("_rpm"):
            out[k[:-4]] = float(v) * RPM
        else:
            out[k] = v
    return out


class Table:
    """Piecewise-linear (numbers) or piecewise-constant (booleans) table of one input."""

    def __init__(self, spec: Any, boolean: bool):
        if isinstance(spec, dict):
            unit, pts = spec.get("unit"), spec["points"]
        else:
            unit, pts = None, spec
        if not isinstance(pts, list):
            pts = [[0.0, pts]]
        scale = RPM if unit == "rpm" else 1.0
        if unit not in (None, "rpm", "rad/s", "t", "N.m"):
            raise ValueError(f"unknown unit {unit!r}")
        self.t = np.array([float(p[0]) for p in pts])
        self.v = np.array([float(p[1]) * (1.0 if boolean else scale) for p in pts])
        self.boolean = boolean
        if np.any(np.diff(self.t) < 0):
            raise ValueError("table times must not decrease")

    def __call__(self, t: float):
        if self.boolean:
            i = int(np.searchsorted(self.t, t, side="right")) - 1
            return bool(self.v[max(i, 0)])
        return float(np.interp(t, self.t, self.v))


class Operator:
    """The driller: phases of input tables, each started by time or by a controller state."""

    def __init__(self, phases: List[dict], input_step: float):
        self.phases = []
        for ph in phases:
            tables = {k: Table(v, k in BOOLEAN_INPUTS) for k, v in ph.items() if k in INPUTS}
            self.phases.append((ph.get("name", f"phase{len(self.phases)}"),
                                ph.get("start", {"t": 0.0}), tables))
        self.input_step = input_step
        self.starts: Dict[str, float] = {}
        self.i = -1
        self.current: Dict[str, Table] = {}
        self._offsets: Dict[str, float] = {}  # input -> start time of the phase it comes from
        self.feedback = sorted({ph[1]["signal"] for ph in self.phases if "signal" in ph[1]})

    def _ready(self, start: dict, t: float, fb: Mapping[str, float]) -> bool:
        prev = self.starts[self.phases[self.i][0]] if self.i >= 0 else 0.0
        if "signal" in start:
            return fb.get(start["signal"]) in start["in"] and \
                t >= prev + float(start.get("not_before", 0.0)) - 1e-9
        return t >= prev + float(start.get("t", 0.0)) - 1e-9

    def _maybe_advance(self, t: float, fb: Mapping[str, float]) -> None:
        """The next phase starts when its condition holds; a later phase whose (signal)
        condition holds first is jumped to, skipping the ones in between (e.g. a driller who
        is never asked to put the bit on bottom goes straight on to drilling)."""
        while self.i + 1 < len(self.phases):
            for j in range(self.i + 1, len(self.phases)):
                start = self.phases[j][1]
                if (j == self.i + 1 or "signal" in start) and self._ready(start, t, fb):
                    break
            else:
                return
            name, _, tables = self.phases[j]
            self.i = j
            self.starts[name] = t
            self.current = {**self.current, **tables}  # unspecified inputs keep their tables
            self._offsets.update({k: t for k in tables})

    def __call__(self, t: float, fb: Optional[Mapping[str, float]] = None) -> Dict[str, Any]:
        # design §9 inputs held on the controller's sample grid (see module comment)
        tq = math.floor(t / self.input_step + 1e-9) * self.input_step
        self._maybe_advance(tq, fb or {})
        return {k: tab(tq - self._offsets[k]) for k, tab in self.current.items()}


@dataclass
class CaseRun:
    scenario: str
    label: str
    result: Result
    starts: Dict[str, float]
    metrics: Dict[str, float] = field(default_factory=dict)
    params: Dict[str, Dict[str, Any]] = field(default_factory=dict)


def fmu_paths() -> Dict[str, Path]:
    """The FMUs to use: $DRILLSIM_FMU_DIR (a snapshot, so that a rebuild of target/fmu
    during a long run does not change the FMUs half-way) or the master's defaults."""
    d = os.environ.get("DRILLSIM_FMU_DIR")
    if not d:
        return {}
    return {"plant_fmu": Path(d) / "DrillStringPlant.fmu",
            "controller_fmu": Path(d) / "DrillStringController.fmu"}


def case_setup(sc: dict, case: dict):
    plant = si_params({**sc["rig"].get("plant", {}), **case.get("plant", {})})
    ctrl = si_params({**sc["rig"].get("controller", {}), **case.get("controller", {})})
    phases = [dict(p) for p in sc["operator"]["phases"]]
    for name, over in case.get("operator", {}).items():
        for p in phases:
            if p.get("name") == name:
                p.update(over)
    return plant, ctrl, phases


def run_case(sc: dict, case: dict, h: Optional[float] = None, scheme: Optional[str] = None,
             record_step: Optional[float] = None, backend: str = "runner") -> CaseRun:
    """Simulate one case of a scenario and compute its metrics. backend "runner": the native
    runner drillsim-run (default); "fmpy": the fmpy master with `Operator`, its independent
    cross-check (the same signals, tests/python/test_runner.py)."""
    plant, ctrl, phases = case_setup(sc, case)
    T = float(ctrl.get("T", 0.005))
    # communication step: the scenario's, but never above T (the controller must see a
    # fresh measurement at each of its samples, docs/validation.md)
    h = float(h if h is not None else min(case.get("comm_step", sc.get("comm_step", T)), T))
    op = Operator(phases, float(sc.get("input_step", T)))
    rec_dt = record_step if record_step is not None else max(h, sc.get("record_step", 0.01))
    every = max(1, int(round(rec_dt / h)))
    t_end = float(case.get("duration", sc["duration"]))
    scheme = scheme or sc.get("scheme", "gauss-seidel")
    if backend == "fmpy":
        res = simulate(op, t_end, h, plant_params=plant, controller_params=ctrl,
                       record=RECORD, record_every=every, scheme=scheme,
                       feedback=op.feedback, **fmu_paths())
        starts = dict(op.starts)
    elif backend == "runner":
        from . import runner

        one = {k: v for k, v in sc.items() if not k.startswith("_")
               and k not in ("cases", "variants", "modes")}
        one["cases"], one["record"] = [case], RECORD
        r = runner.shared(**{k: v for k, v in fmu_paths().items()}).run(
            one, comm_step=h, scheme=scheme, record_step=rec_dt)[0]
        res, starts = r.result, r.starts
    else:
        raise ValueError(f"unknown backend {backend!r}")
    run = CaseRun(sc["id"], case["label"], res, starts, params={"plant": plant,
                                                                "controller": ctrl})
    # op's tables replay the reference omega_R_op from the phase starts (compute_metrics)
    run.metrics = compute_metrics(sc, run, op)
    return run


def _window(sc: dict, run: CaseRun, key: str):
    w = sc.get("windows", {}).get(key)
    if w is None:
        return None
    base = run.starts.get(w.get("phase", ""), 0.0) if "phase" in w else 0.0
    if "phase" in w and w["phase"] not in run.starts:
        return None  # that phase never started
    return base + float(w["from"]), base + float(w["to"])


def compute_metrics(sc: dict, run: CaseRun, op: Operator) -> Dict[str, float]:
    """design §9 metrics over the windows the scenario defines (absent windows: metric absent)."""
    r, t = run.result, run.result.t
    w1, w2 = r["plant.omega_1"], r["plant.omega_2"]
    m, m_hat = r["plant.m"], r["controller.m_hat"]
    omega_R_op = np.array([op_value(op, run, ti, "omega_R_op") for ti in t])
    out: Dict[str, float] = {}
    out["IAE_omega_1"] = M.iae(t, omega_R_op - w1)
    out["m_peak"] = M.torque_peak(m)
    out["backspin_speed"] = M.backspin_peak_speed(w1)
    out["backspin_angle"] = M.backspin_angle(t, w1)
    out["P_1_min"] = float(np.min(r["plant.P_1"]))
    out["estimator_rms"] = M.estimator_rms_error(m_hat, m)
    out["autotune_state_final"] = float(r["controller.autotune_state"][-1])
    out["autotune_state_max"] = float(np.max(r["controller.autotune_state"]))
    out["backspin_state_max"] = float(np.max(r["controller.backspin_state"]))
    for k in ("Omega_01_hat", "Omega_02_hat", "J_2_hat", "c_hat"):
        out[k] = float(r[f"controller.{k}"][-1])
    st = _window(sc, run, "step")
    if st:
        mode = M.modal_damping(t, w2, *st, f_max=sc.get("modal_f_max", 3.0))
        out["zeta_modal"] = mode.zeta
        out["Omega_modal"] = mode.omega_n
        sel = (t >= st[0]) & (t <= st[1])
        out["zeta_logdec_m_hat"] = M.log_decrement_damping(t[sel], m_hat[sel])
    se = _window(sc, run, "settled")
    if se:
        sel = (t >= se[0]) & (t <= se[1])
        # the verdict against the mean reference the driller gave over the window
        v = M.settled_verdict(w2[sel], r["controller.m_1R"][sel], float(np.mean(omega_R_op[sel])))
        out["SSS"], out["speed_error"], out["m_1R_p2p"] = v["SSS"], v["speed_error"], \
            v["m_1R_p2p"]
        out["stick_slip_free"] = float(v["stick_slip_free"])  # 1 / 0
        out["m_p2p"] = M.torque_peak_to_peak(m[sel])
        out["estimator_rms_settled"] = M.estimator_rms_error(m_hat[sel], m[sel])
        out["omega_2_mean"] = float(np.mean(w2[sel]))
    sp = _window(sc, run, "suppress")
    if sp:
        out["t_suppress"] = M.suppression_time(t[t <= sp[1]], w2[t <= sp[1]], sp[0])
    rel = _window(sc, run, "release")
    if rel:
        sel = (t >= rel[0]) & (t <= rel[1])
        out["backspin_speed"] = M.backspin_peak_speed(w1[sel])
        out["backspin_angle"] = M.backspin_angle(t[sel], w1[sel])
        ms = m[sel]
        pk = float(np.max(np.abs(m[t <= rel[0]]))) if np.any(t <= rel[0]) else M.torque_peak(m)
        out["m_at_release"] = pk
        # released: |m| below 5 % of its peak from then on (a string swinging through zero
        # is not released)
        above = np.nonzero(np.abs(ms) >= 0.05 * pk)[0]
        if len(above) == 0:
            out["t_release_5pct"] = 0.0
        elif above[-1] == len(ms) - 1:
            out["t_release_5pct"] = float("inf")
        else:
            out["t_release_5pct"] = float(t[sel][above[-1] + 1] - rel[0])
    return out


def op_value(op: Operator, run: CaseRun, t: float, name: str) -> float:
    """The operator's input `name` at t, replayed from the phase start times of the run."""
    val = 0.0
    for pname, _, tables in op.phases:
        if pname in run.starts and run.starts[pname] <= t + 1e-12 and name in tables:
            val = tables[name](t - run.starts[pname])
    return float(val)


def cases(sc: dict) -> List[dict]:
    """The scenario's cases: the explicit `cases`, then every `variants` x `modes`."""
    out = list(sc.get("cases", []))
    for v in sc.get("variants", []):
        for mode in sc.get("modes", [None]):
            c = {k: (dict(x) if isinstance(x, dict) else x) for k, x in v.items()}
            if mode is not None:
                c["controller"] = {**v.get("controller", {}), "mode": mode}
                c["label"] = f"{v['label']}, mode {mode}"
                c["variant"], c["mode"] = v["label"], mode
            out.append(c)
    return out


def run_scenario(sc: dict, **kw) -> List[CaseRun]:
    return [run_case(sc, c, **kw) for c in cases(sc)]
