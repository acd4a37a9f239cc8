"""Robustness studies at scale: parameter sweeps of the closed loop on Dask.

    python -m drillsim.sweep sweeps/default.json --out out/sweep/default.parquet \
        [--scheduler tcp://host:port] [--workers N] [--sample N] [--no-progress]

A sweep file (JSON) holds
- `base`: the parameters of every case (the case keys below) and the simulation settings;
- `groups`: named parameter groups, each a `grid` (`{"key": [values...]}`, the cartesian
  product in the file's key order) or a `random` block (`{"n": N, "seed": S, "params":
  {"key": {"uniform": [a, b]} | {"loguniform": [a, b]} | {"choice": [...]}}}`), with
  optional `base` overrides for the group (e.g. a longer run for auto-tuning).

Case keys (SI, names as in the FMUs where they exist):
  l_dp (m, the real string, plant), l_dp_ctrl (m, the length the controller assumes; null =
  l_dp), WoB (t, final weight on bit), rpm (drilling speed), mu_s, friction_ratio
  (mu_c / mu_s, plant), J_1 (plant, kg.m2), J_1_error (relative error of the controller's
  J_1: J_1_ctrl = J_1 (1 + J_1_error)), k_T (the drive's torque constant relative to the
  controller's model, plant: the shaft torque is k_T times the command), T_sigma (plant
  torque lag, s), T_sigma_ctrl (the controller's model of it; null = T_sigma), T (controller sample time, s), mode (0-5, design §3.3),
  autotune (bool), plant / controller (dicts of further FMU parameters, e.g. n_dp, h_max).
Settings: duration (s of drilling), comm_step (s; the communication step used is
  min(comm_step, T)), scheme, wob_ramp ([t0, t1] s after the drilling start: WoB from 0
  to its final value), settled ([t0, t1] s after the drilling start: the design §9 settled
  window), record_step (s), autotune_budget (s allowed for the auto-tuning procedure).

Each case is one closed-loop co-simulation of the two packaged FMUs, written as a one-case
scenario (`case_scenario`, the scenarios/*.json format) and run by the native runner
`drillsim-run` (runner/, `drillsim.runner`; one `--serve` process per worker keeps both FMUs
imported); `--backend fmpy` runs the same scenario through the fmpy master
(`drillsim.master.simulate` with `drillsim.scenarios.Operator`), the independent cross-check
(tests/python/test_runner.py: same metrics within 1e-9). Both FMUs get the case's geometry
(plant l_dp = the case's l_dp, controller l_dp = l_dp_ctrl).
The operator drills at `rpm` with the bit on bottom from t = 0 (plant initial speed = rpm)
and ramps the WoB. With `autotune`, he first follows the auto-tuning procedure of design §7.2
(as scenario S3: 60 rpm off bottom, autotune pressed at 2 s, rotation stopped and bit put on
bottom with 5 t on autotune_state 2, bit lifted on 5) and starts drilling when the tuning
has ended (4 done, -1 failed; or 0: it never started). The case records the outcome in
`autotune_result`; a case whose tuning did not complete is marked, never counted as tuned.

Metrics (design §9, `drillsim.metrics`) per case, over the drilling phase: SSS of omega_2 over
the settled window, IAE of omega_R_op - omega_1 over the drilling phase, peak string torque
max |m| over the drilling phase and peak-to-peak over the settled window, estimator RMS error
m_hat - m over the settled window, stuck fraction (share of settled-window samples with
bit_stuck), mean bit speed and its relative error from the reference, peak-to-peak of the
torque command m_1R over the settled window, the verdict `stick_slip_free` (1/0,
`drillsim.metrics.stick_slip_free`: SSS < 0.1 and a healthy loop), back-spin peak reverse
speed.

Results: one row per case in a Parquet file. Every completed case goes at once to a journal
beside it; the Parquet file is rewritten atomically (temporary file + os.replace) from file
and journal every 10 s and at the end (see ResultStore), so that a crash or an interruption
loses at most the cases in flight. Cases are identified by `case_id`, a stable hash of the case's
resolved parameters (its group included); rerunning the same command skips the cases already
in the file. The FMUs' SHA-256 are stored per row; resuming with different FMUs is refused.

Execution: an embedded dask.distributed LocalCluster (one single-threaded worker process per
core, or --workers N), or an existing cluster (--scheduler). The FMUs travel to the workers
as bytes in a worker plugin that writes them, and the runner executable, to a worker-local
temporary directory (no shared file system; the workers must be Linux x86-64 like the FMUs'
binaries), and is re-run by every worker that joins later (e.g. one restarted after a
crash); with --scheduler the drillsim package itself is uploaded as a zip. A runner process
that dies (a crash in an FMU) gives its case status `error`; the next case starts a new one. A lost
worker's cases are recomputed by the scheduler; a case that kills its worker repeatedly is
recorded with status `killed_worker`. `--workers 0` runs serially in this process.
"""
from __future__ import annotations

import argparse
import hashlib
import io
import itertools
import json
import math
import os
import sys
import tempfile
import time
import zipfile
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional

import numpy as np

from . import metrics as M
from .master import CONTROLLER_FMU, PLANT_FMU, ROOT, simulate
from .metrics import SSS_FREE  # noqa: F401 (the report's threshold, re-exported)
from . import rig, runner
from .inputs import InputError, check_keys, check_parameters, load_json, report_and_exit
from .runner import RUNNER_BIN
from .scenarios import RPM, Operator, case_setup

SWEEP_DIR = ROOT / "sweeps"

# case keys, their types and defaults (the defaults are the FMUs' start values, design §8,
# and the S2 drilling)
CASE_KEYS: Dict[str, Any] = {
    "l_dp": rig.PLANT["l_dp"], "l_dp_ctrl": None, "WoB": 15.0, "rpm": 60.0,
    "mu_s": rig.PLANT["mu_s"], "friction_ratio": rig.PLANT["mu_c"] / rig.PLANT["mu_s"],
    "J_1": rig.PLANT["J_1"], "J_1_error": 0.0, "k_T": rig.PLANT["k_T"],
    "T_sigma": rig.PLANT["T_sigma"], "T_sigma_ctrl": None, "T": rig.CONTROLLER["T"],
    "mode": rig.CONTROLLER["mode"], "autotune": False, "startup": False,
}
SETTINGS: Dict[str, Any] = {
    "duration": 40.0, "comm_step": 0.005, "scheme": "gauss-seidel", "wob_ramp": [2.0, 12.0],
    "settled": [25.0, 40.0], "record_step": 0.01, "autotune_budget": 300.0,
}
INT_KEYS = ("mode",)
BOOL_KEYS = ("autotune", "startup")
# with `startup`, the string starts at rest with the bit off bottom; the driller sets the
# speed at t = 1 s and starts drilling (bit on bottom, WoB ramp) STARTUP_S after t = 0
STARTUP_S = 10.0
RECORD = ["plant.omega_1", "plant.omega_2", "plant.m", "controller.m_hat", "plant.bit_stuck",
          "controller.autotune_state", "controller.Omega_01_hat", "controller.Omega_02_hat",
          "controller.m_1R"]
METRICS = ["SSS", "IAE_omega_1", "m_peak", "m_p2p", "estimator_rms", "stuck_fraction",
           "omega_2_mean", "speed_error", "m_1R_p2p", "stick_slip_free", "backspin_speed",
           "t_drill", "Omega_01_hat", "Omega_02_hat", "autotune_state_final", "wall_s"]


# --- sweep definition -> cases ------------------------------------------------------------


def _norm(key: str, v: Any) -> Any:
    """Canonical types, so that 3000 and 3000.0 give the same case (and the same hash)."""
    if v is None:
        return None
    if key in INT_KEYS:
        if float(v) != int(v):
            raise ValueError(f"{key} must be an integer, got {v!r}")
        return int(v)
    if key in BOOL_KEYS:
        if not isinstance(v, bool):
            raise ValueError(f"{key} must be true/false, got {v!r}")
        return v
    if key in ("plant", "controller"):
        return {k: (float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else x)
                for k, x in sorted(dict(v).items())}
    if key == "scheme":
        return str(v)
    if isinstance(v, (list, tuple)):
        return [float(x) for x in v]
    return float(v)


def _round_sig(x: float, sig: int = 6) -> float:
    return float(f"{x:.{sig}g}")


def _sample(rng: np.random.Generator, spec: Mapping[str, Any]) -> Any:
    if "uniform" in spec:
        a, b = spec["uniform"]
        return _round_sig(rng.uniform(a, b))
    if "loguniform" in spec:
        a, b = spec["loguniform"]
        return _round_sig(math.exp(rng.uniform(math.log(a), math.log(b))))
    if "choice" in spec:
        vals = spec["choice"]
        return vals[int(rng.integers(len(vals)))]
    raise ValueError(f"unknown distribution {spec!r}")


def case_id(case: Mapping[str, Any]) -> str:
    """Stable hash of the resolved case (sorted-key JSON, exact float repr)."""
    s = json.dumps(case, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(s.encode()).hexdigest()[:16]


def _resolve(group: str, base: Mapping[str, Any], over: Mapping[str, Any]) -> Dict[str, Any]:
    unknown = set(over) - set(CASE_KEYS) - set(SETTINGS) - {"plant", "controller"}
    if unknown:
        raise InputError(f"group {group!r}: unknown case keys {sorted(unknown)}; valid keys: "
                         f"{', '.join(list(CASE_KEYS) + list(SETTINGS) + ['plant', 'controller'])}")
    c: Dict[str, Any] = {**CASE_KEYS, **SETTINGS, "plant": {}, "controller": {}}
    for src in (base, over):
        for k, v in src.items():
            if k in ("plant", "controller"):
                c[k] = {**c[k], **v}
            else:
                c[k] = v
    c = {k: _norm(k, v) for k, v in c.items()}
    c["group"] = group
    return c


def expand(sweep: Mapping[str, Any]) -> List[Dict[str, Any]]:
    """All cases of a sweep definition, in file order, each with its `case_id`."""
    base = dict(sweep.get("base", {}))
    unknown = set(base) - set(CASE_KEYS) - set(SETTINGS) - {"plant", "controller"}
    if unknown:
        raise InputError(f"base: unknown keys {sorted(unknown)}; valid keys: "
                         f"{', '.join(list(CASE_KEYS) + list(SETTINGS) + ['plant', 'controller'])}")
    out: List[Dict[str, Any]] = []
    seen = set()
    for g in sweep["groups"]:
        name = g["name"]
        gbase = {**base, **g.get("base", {})}
        if "plant" in g.get("base", {}) or "controller" in g.get("base", {}):
            for k in ("plant", "controller"):
                gbase[k] = {**base.get(k, {}), **g.get("base", {}).get(k, {})}
        overs: List[Dict[str, Any]] = []
        if "grid" in g:
            keys = list(g["grid"])
            for combo in itertools.product(*(g["grid"][k] for k in keys)):
                overs.append(dict(zip(keys, combo)))
        elif "random" in g:
            r = g["random"]
            rng = np.random.default_rng(int(r["seed"]))
            for _ in range(int(r["n"])):
                overs.append({k: _sample(rng, spec) for k, spec in r["params"].items()})
        else:
            raise ValueError(f"group {name!r}: needs `grid` or `random`")
        for o in overs:
            c = _resolve(name, gbase, o)
            c["case_id"] = case_id(c)
            if c["case_id"] in seen:  # a grid listing a value twice: one case
                continue
            seen.add(c["case_id"])
            out.append(c)
    return out


SWEEP_KEYS = ("name", "description", "base", "groups")
GROUP_KEYS = ("name", "grid", "random", "base")


def load(path: os.PathLike) -> Dict[str, Any]:
    """A sweep definition; a malformed file or an unknown key is an `InputError` that says
    where (file, line, column) and what is valid."""
    d = load_json(path)
    check_keys(path, "sweep", d, SWEEP_KEYS)
    if not isinstance(d.get("groups"), list):
        raise InputError(f"{path}: sweep: `groups` must be a list of groups")
    for g in d["groups"]:
        check_keys(path, f"group {g.get('name', '?')!r}" if isinstance(g, dict) else "group",
                   g, GROUP_KEYS)
    try:
        expand(d)
    except InputError as e:
        raise InputError(f"{path}: {e}") from None
    except (ValueError, TypeError, KeyError) as e:
        raise InputError(f"{path}: {e}") from None
    d["_path"] = str(path)
    return d


def check_cases(sweep: Mapping[str, Any], plant_fmu: os.PathLike = PLANT_FMU,
                controller_fmu: os.PathLike = CONTROLLER_FMU) -> None:
    """Every case's FMU parameters within the ranges the modelDescriptions declare (the FMU
    would refuse the case at run time, in the middle of the study)."""
    path = sweep.get("_path")
    for c in expand(sweep):
        plant, ctrl = fmu_params(c)
        check_parameters(path, f"group {c['group']!r}: DrillStringPlant", plant, plant_fmu)
        check_parameters(path, f"group {c['group']!r}: DrillStringController", ctrl,
                         controller_fmu)


def subsample(cases: List[Dict[str, Any]], n: int) -> List[Dict[str, Any]]:
    """n cases evenly spread over the list (every group represented in proportion)."""
    if n >= len(cases):
        return list(cases)
    idx = np.unique(np.round(np.linspace(0, len(cases) - 1, n)).astype(int))
    return [cases[i] for i in idx]


# --- one case -------------------------------------------------------------------------


def fmu_params(case: Mapping[str, Any]) -> tuple[Dict[str, Any], Dict[str, Any]]:
    """Plant and controller parameters of a case (FMU variable names, SI)."""
    omega_op = case["rpm"] * RPM
    plant = {
        "l_dp": case["l_dp"], "J_1": case["J_1"], "T_sigma": case["T_sigma"],
        "mu_s": case["mu_s"], "mu_c": case["friction_ratio"] * case["mu_s"],
        "k_T": case["k_T"],
        "omega_init": (60.0 * RPM) if case["autotune"] else (
            0.0 if case["startup"] else omega_op),
        **case["plant"],
    }
    l_ctrl = case["l_dp"] if case["l_dp_ctrl"] is None else case["l_dp_ctrl"]
    t_sig_ctrl = case["T_sigma"] if case["T_sigma_ctrl"] is None else case["T_sigma_ctrl"]
    ctrl = {
        "l_dp": l_ctrl, "J_1": case["J_1"] * (1.0 + case["J_1_error"]),
        "T_sigma": t_sig_ctrl, "T": case["T"], "mode": case["mode"],
        **case["controller"],
    }
    return plant, ctrl


def operator_phases(case: Mapping[str, Any]) -> List[Dict[str, Any]]:
    """The driller (scenarios.Operator phases): drill at rpm with a WoB ramp; with
    autotune, first the design §7.2 procedure as in scenario S3."""
    t0, t1 = case["wob_ramp"]
    drill = {"name": "drill",
             "omega_R_op": {"unit": "rpm", "points": [[0, case["rpm"]]]},
             "WoB": [[0, 0.0], [t0, 0.0], [t1, case["WoB"]]],
             "M_max_op": [[0, 50000.0]], "bit_on_bottom": [[0, True]],
             "autotune": [[0, False]]}
    if not case["autotune"] and case["startup"]:
        # a start from rest off bottom (the controller identifies J_1 on it), then drilling
        start = {"name": "startup", "start": {"t": 0},
                 "omega_R_op": {"unit": "rpm", "points": [[0, 0.0], [1.0, 0.0],
                                                          [1.0, case["rpm"]]]},
                 "WoB": [[0, 0.0]], "M_max_op": [[0, 50000.0]],
                 "bit_on_bottom": [[0, False]], "autotune": [[0, False]]}
        return [start, {**drill, "start": {"t": STARTUP_S}}]
    if not case["autotune"]:
        return [{**drill, "start": {"t": 0}}]
    return [
        {"name": "off_bottom", "start": {"t": 0},
         "omega_R_op": {"unit": "rpm", "points": [[0, 60]]}, "WoB": [[0, 0.0]],
         "M_max_op": [[0, 50000.0]], "bit_on_bottom": [[0, False]],
         "autotune": [[0, False], [2.0, True]]},
        {"name": "bit_on_bottom", "start": {"signal": "controller.autotune_state", "in": [2]},
         "omega_R_op": {"unit": "rpm", "points": [[0, 60], [5.0, 0]]},
         "WoB": [[0, 0.0], [5.0, 0.0], [7.0, 5.0]],
         "bit_on_bottom": [[0, False], [7.0, True]]},
        {"name": "bit_off_bottom", "start": {"signal": "controller.autotune_state", "in": [5]},
         "WoB": [[0, 0.0]], "bit_on_bottom": [[0, False]]},
        {**drill, "start": {"signal": "controller.autotune_state", "in": [0, 4, -1],
                            "not_before": 5.0}},
    ]


def case_scenario(case: Mapping[str, Any]) -> Dict[str, Any]:
    """The case as a one-case scenario (the scenarios/*.json format): what the runner and the
    fmpy master both simulate."""
    plant, ctrl = fmu_params(case)
    T = case["T"]
    return {
        "id": "sweep", "rig": {"plant": plant, "controller": ctrl},
        "operator": {"phases": operator_phases(case)},
        "cases": [{"label": case.get("case_id", "case")}],
        "duration": case["duration"] + (case["autotune_budget"] if case["autotune"] else 0.0)
        + (STARTUP_S if case["startup"] and not case["autotune"] else 0.0),
        "comm_step": min(case["comm_step"], T), "input_step": T, "scheme": case["scheme"],
        "record_step": case["record_step"], "record": RECORD,
    }


def simulate_fmpy(sc: Mapping[str, Any], plant_fmu: os.PathLike = PLANT_FMU,
                  controller_fmu: os.PathLike = CONTROLLER_FMU):
    """The one case of scenario `sc` through the fmpy master (`drillsim.master.simulate` with
    `drillsim.scenarios.Operator`): the independent cross-check of the runner. Returns the
    recorded signals and the phase start times."""
    case = sc["cases"][0]
    plant, ctrl, phases = case_setup(sc, case)
    op = Operator(phases, sc["input_step"])
    h = sc["comm_step"]
    every = max(1, int(round(max(h, sc["record_step"]) / h)))
    res = simulate(op, sc["duration"], h, plant_params=plant, controller_params=ctrl,
                   record=sc["record"], record_every=every, scheme=sc["scheme"],
                   feedback=op.feedback, plant_fmu=plant_fmu, controller_fmu=controller_fmu)
    return res, dict(op.starts)


def simulate_runner(sc: Mapping[str, Any], plant_fmu: os.PathLike = PLANT_FMU,
                    controller_fmu: os.PathLike = CONTROLLER_FMU,
                    runner_bin: os.PathLike = RUNNER_BIN):
    """The one case of scenario `sc` through the native runner (one `drillsim-run --serve`
    process per worker process, kept for all its cases)."""
    run = runner.shared(plant_fmu, controller_fmu, runner_bin).run(sc)[0]
    return run.result, run.starts


def close_runners() -> None:
    runner.close_shared()


def run_case(case: Mapping[str, Any], plant_fmu: os.PathLike = PLANT_FMU,
             controller_fmu: os.PathLike = CONTROLLER_FMU, backend: str = "runner",
             runner_bin: os.PathLike = RUNNER_BIN) -> Dict[str, Any]:
    """Simulate one case and return its result row (case parameters + metrics + status).
    backend "runner" (the native runner, default) or "fmpy" (the fmpy master).
    A simulation error does not raise: the row carries status 'error' and the message."""
    t_wall = time.perf_counter()
    row: Dict[str, Any] = {k: np.nan for k in METRICS}
    row["status"], row["message"], row["autotune_result"] = "ok", "", "not requested"
    try:
        sc = case_scenario(case)
        if backend == "runner":
            res, starts = simulate_runner(sc, plant_fmu, controller_fmu, runner_bin)
        elif backend == "fmpy":
            res, starts = simulate_fmpy(sc, plant_fmu, controller_fmu)
        else:
            raise ValueError(f"unknown backend {backend!r}")
        row.update(case_metrics(case, res, starts))
        if case["autotune"]:
            st = res["controller.autotune_state"]
            if np.any(st == 4):
                row["autotune_result"] = "done"
            elif np.any(st == -1):
                row["autotune_result"] = "failed"
            elif np.all(st == 0):
                row["autotune_result"] = "never started"
            else:
                row["autotune_result"] = "unfinished"
            if row["autotune_result"] != "done":
                row["status"] = "autotune " + row["autotune_result"]
        if "drill" not in starts:  # the tuning outlasted its budget: no metrics
            row["status"] = "no drilling phase" + (
                f" (autotune {row['autotune_result']})" if case["autotune"] else "")
    except Exception as e:  # recorded, not raised: the sweep goes on (deterministic errors)
        row["status"] = "error"
        row["message"] = f"{type(e).__name__}: {e}"[:2000]
    row["wall_s"] = time.perf_counter() - t_wall
    return row


def case_metrics(case: Mapping[str, Any], res, starts: Mapping[str, float]) -> Dict[str, float]:
    """design §9 metrics of one run over the drilling phase and its settled window."""
    out: Dict[str, float] = {}
    t = res.t
    if "drill" not in starts:
        return out
    td = starts["drill"]
    out["t_drill"] = td
    w1, w2 = res["plant.omega_1"], res["plant.omega_2"]
    m, m_hat = res["plant.m"], res["controller.m_hat"]
    d = t >= td - 1e-9
    s = (t >= td + case["settled"][0] - 1e-9) & (t <= td + case["settled"][1] + 1e-9)
    omega_R_op = case["rpm"] * RPM  # constant while drilling
    v = M.settled_verdict(w2[s], res["controller.m_1R"][s], omega_R_op)
    out["SSS"], out["speed_error"], out["m_1R_p2p"] = v["SSS"], v["speed_error"], v["m_1R_p2p"]
    out["stick_slip_free"] = float(v["stick_slip_free"])  # 1 / 0 (NaN: no settled window)
    out["IAE_omega_1"] = M.iae(t[d], omega_R_op - w1[d])
    out["m_peak"] = M.torque_peak(m[d])
    out["m_p2p"] = M.torque_peak_to_peak(m[s])
    out["estimator_rms"] = M.estimator_rms_error(m_hat[s], m[s])
    out["stuck_fraction"] = stuck_fraction(res["plant.bit_stuck"][s])
    out["omega_2_mean"] = float(np.mean(w2[s]))
    out["backspin_speed"] = M.backspin_peak_speed(w1[d])
    out["Omega_01_hat"] = float(res["controller.Omega_01_hat"][-1])
    out["Omega_02_hat"] = float(res["controller.Omega_02_hat"][-1])
    out["autotune_state_final"] = float(res["controller.autotune_state"][-1])
    return out


def stuck_fraction(bit_stuck: np.ndarray) -> float:
    """Share of the samples at which the bit is held by static friction (not in metrics.py)."""
    return float(np.mean(np.asarray(bit_stuck, dtype=float) > 0.5))


# --- results file -----------------------------------------------------------------------


class ResultStore:
    """The Parquet file of a sweep, with a journal beside it.

    Each completed case is appended at once as a JSON line to the journal
    (`.<name>.journal`); at most every `compact_s` seconds, and on close, the Parquet file is
    rewritten atomically (temporary file + os.replace) with all rows and the journal emptied.
    A crash therefore loses no completed case (a torn last journal line is ignored), and the
    rewrite cost stays bounded however many cases finish. Loading merges file and journal."""

    def __init__(self, path: os.PathLike, compact_s: float = 10.0):
        import pyarrow.parquet as pq

        self.path = Path(path)
        self.journal = self.path.with_name(f".{self.path.name}.journal")
        self.compact_s = compact_s
        self.rows: List[Dict[str, Any]] = []
        if self.path.exists():
            self.rows = pq.read_table(self.path).to_pylist()
        self.done = {r["case_id"] for r in self.rows}
        if len(self.done) != len(self.rows):
            raise RuntimeError(f"{self.path}: duplicate case_id rows")
        pending = False
        if self.journal.exists():
            for line in self.journal.read_text().splitlines():
                try:
                    r = json.loads(line)
                except json.JSONDecodeError:  # torn last line of a crashed writer
                    continue
                if r["case_id"] not in self.done:
                    self.done.add(r["case_id"])
                    self.rows.append(r)
                    pending = True
        if pending:
            self.flush()
        self._t_flush = time.monotonic()

    def fmu_digests(self) -> set:
        return {(r["plant_fmu_sha256"], r["controller_fmu_sha256"]) for r in self.rows}

    def add(self, rows: Iterable[Dict[str, Any]]) -> int:
        """Store the rows of cases not yet stored; returns how many were new."""
        new = [r for r in rows if r["case_id"] not in self.done]
        if not new:
            return 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.journal, "a") as f:
            f.write("".join(json.dumps(r) + "\n" for r in new))
        for r in new:
            self.done.add(r["case_id"])
        self.rows.extend(new)
        if time.monotonic() - self._t_flush >= self.compact_s:
            self.flush()
        return len(new)

    def flush(self) -> None:
        """Rewrite the Parquet file with every row, then empty the journal (a crash between
        the two leaves journal rows that are already in the file: skipped on load)."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        if not self.rows:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        table = pa.Table.from_pylist(self.rows, schema=_schema(self.rows))
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, self.path)  # atomic: a crash leaves the previous complete file
        self.journal.unlink(missing_ok=True)
        self._t_flush = time.monotonic()

    def close(self) -> None:
        self.flush()


def _schema(rows: List[Dict[str, Any]]):
    import pyarrow as pa

    fields = []
    for k in rows[0]:
        v = next((r[k] for r in rows if r.get(k) is not None), None)
        if isinstance(v, bool):
            ty = pa.bool_()
        elif isinstance(v, int):
            ty = pa.int64()
        elif isinstance(v, str):
            ty = pa.string()
        else:
            ty = pa.float64()
        fields.append(pa.field(k, ty))
    return pa.schema(fields)


def flat_row(case: Mapping[str, Any], result: Mapping[str, Any],
             digests: tuple[str, str]) -> Dict[str, Any]:
    """One Parquet row: case keys, settings as JSON, result, FMU digests."""
    row: Dict[str, Any] = {"case_id": case["case_id"], "group": case["group"]}
    for k in CASE_KEYS:
        row[k] = case[k]
    row["l_dp_ctrl"] = case["l_dp"] if case["l_dp_ctrl"] is None else case["l_dp_ctrl"]
    row["T_sigma_ctrl"] = case["T_sigma"] if case["T_sigma_ctrl"] is None else \
        case["T_sigma_ctrl"]
    row["case_json"] = json.dumps({k: v for k, v in case.items() if k != "case_id"},
                                  sort_keys=True)
    for k in METRICS:
        row[k] = float(result.get(k, np.nan))
    for k in ("status", "message", "autotune_result", "backend"):
        row[k] = str(result.get(k, ""))
    row["plant_fmu_sha256"], row["controller_fmu_sha256"] = digests
    row["worker_pid"] = int(result.get("worker_pid", os.getpid()))
    return row


# --- Dask -------------------------------------------------------------------------------

_FMU_PATHS: Dict[str, str] = {}  # sha256 -> path of the FMU (or runner) file on this worker


try:
    from distributed.diagnostics.plugin import WorkerPlugin as _WorkerPluginBase
except ImportError:  # dask not installed: serial execution only
    _WorkerPluginBase = object


class FMUFiles(_WorkerPluginBase):
    """Worker plugin carrying the FMU files (and the runner executable) as bytes; each worker
    (also one that joins or is restarted later) writes them to its own temporary directory."""

    name = "drillsim-fmus"

    def __init__(self, blobs: Mapping[str, bytes], executables: Iterable[str] = ()):
        self.blobs = dict(blobs)  # sha256 -> bytes
        self.executables = set(executables)  # the digests among them that are programs
        self.dir: Optional[str] = None

    def setup(self, worker=None):
        self.dir = tempfile.mkdtemp(prefix="drillsim-fmus-")
        for digest, data in self.blobs.items():
            if hashlib.sha256(data).hexdigest() != digest:
                raise RuntimeError("FMU bytes corrupted in transfer")
            if digest in self.executables:
                p = Path(self.dir) / f"{digest}-drillsim-run"
                p.write_bytes(data)
                p.chmod(0o755)
            else:
                p = Path(self.dir) / f"{digest}.fmu"
                p.write_bytes(data)
            _FMU_PATHS[digest] = str(p)

    def teardown(self, worker=None):
        import shutil

        close_runners()
        for digest in self.blobs:
            _FMU_PATHS.pop(digest, None)
        if self.dir:
            shutil.rmtree(self.dir, ignore_errors=True)


def _run_on_worker(case: Dict[str, Any], digests: tuple[str, str], backend: str = "runner",
                   runner_digest: Optional[str] = None) -> Dict[str, Any]:
    need = list(digests) + ([runner_digest] if backend == "runner" else [])
    missing = [d for d in need if d not in _FMU_PATHS]
    if missing:
        raise RuntimeError(f"files {missing} not installed on this worker")
    kw = {"runner_bin": _FMU_PATHS[runner_digest]} if backend == "runner" else {}
    res = run_case(case, _FMU_PATHS[digests[0]], _FMU_PATHS[digests[1]], backend=backend, **kw)
    res["worker_pid"] = os.getpid()
    res["backend"] = backend
    return res


def _package_zip() -> str:
    """The drillsim package as a zip (for client.upload_file on a remote cluster)."""
    pkg = Path(__file__).resolve().parent
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for p in sorted(pkg.glob("*.py")):
            z.write(p, f"drillsim/{p.name}")
    path = Path(tempfile.mkdtemp(prefix="drillsim-pkg-")) / "drillsim_pkg.zip"
    path.write_bytes(buf.getvalue())
    return str(path)


class Progress:
    """Progress bar with rate and ETA (tqdm if available, else a plain line)."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.n, self.t0 = total, 0, time.perf_counter()
        self.bar = None
        self.enabled = enabled
        if enabled:
            try:
                from tqdm import tqdm

                self.bar = tqdm(total=total, unit="case", smoothing=0.05, file=sys.stderr)
            except ImportError:
                pass

    def update(self, k: int) -> None:
        self.n += k
        if self.bar is not None:
            self.bar.update(k)
        elif self.enabled:
            el = time.perf_counter() - self.t0
            rate = self.n / el if el > 0 else 0.0
            eta = (self.total - self.n) / rate if rate > 0 else float("inf")
            print(f"\r{self.n}/{self.total} cases  {rate:.2f} cases/s  ETA {eta:.0f} s",
                  end="", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.enabled:
            print(file=sys.stderr)


def run_sweep(sweep: Mapping[str, Any] | List[Dict[str, Any]], out: os.PathLike,
              workers: Optional[int] = None, scheduler: Optional[str] = None,
              plant_fmu: os.PathLike = PLANT_FMU, controller_fmu: os.PathLike = CONTROLLER_FMU,
              sample: Optional[int] = None, progress: bool = True,
              on_batch: Optional[Callable[[Any, int], None]] = None,
              allow_fmu_change: bool = False, backend: str = "runner",
              runner_bin: os.PathLike = RUNNER_BIN) -> Dict[str, Any]:
    """Run the cases of `sweep` (a definition, or a list of cases from `expand`) not yet in
    `out`; returns a summary (cases total / run / skipped, wall time, cases/s).
    workers: LocalCluster worker processes (default: all cores); 0 = serial in this process.
    backend: "runner" (the native runner, shipped to the workers with the FMUs) or "fmpy".
    on_batch(client, n_done): called after each stored batch (tests use it to kill a worker)."""
    if backend not in ("runner", "fmpy"):
        raise ValueError(f"unknown backend {backend!r}")
    cases = expand(sweep) if isinstance(sweep, Mapping) else list(sweep)
    if sample is not None:
        cases = subsample(cases, sample)
    # the FMUs are read once: every case of this run uses these bytes, even if the files
    # are rebuilt meanwhile
    blobs = [Path(plant_fmu).read_bytes(), Path(controller_fmu).read_bytes()]
    digests = (hashlib.sha256(blobs[0]).hexdigest(), hashlib.sha256(blobs[1]).hexdigest())
    files = dict(zip(digests, blobs))
    runner_digest = None
    if backend == "runner":
        if not Path(runner_bin).exists():
            raise FileNotFoundError(f"{runner_bin} missing: run `make runner`")
        exe = Path(runner_bin).read_bytes()
        runner_digest = hashlib.sha256(exe).hexdigest()
        files[runner_digest] = exe
    plugin = FMUFiles(files, executables=[runner_digest] if runner_digest else [])
    task = (digests, backend, runner_digest)
    store = ResultStore(out)
    old = store.fmu_digests() - {digests}
    if old and not allow_fmu_change:
        raise RuntimeError(f"{out} holds results of other FMUs {sorted(old)}; use a new --out "
                           "(or --allow-fmu-change to mix them)")
    todo = [c for c in cases if c["case_id"] not in store.done]
    summary = {"cases": len(cases), "skipped": len(cases) - len(todo), "run": 0}
    t0 = time.perf_counter()
    bar = Progress(len(todo), progress)
    try:
        if todo and workers == 0 and scheduler is None:
            local = plugin
            local.setup()
            try:
                for c in todo:
                    store.add([flat_row(c, _run_on_worker(c, *task), digests)])
                    summary["run"] += 1
                    bar.update(1)
                    if on_batch:
                        on_batch(None, summary["run"])
            finally:
                local.teardown()
        elif todo:
            summary["run"] = _run_dask(todo, store, plugin, task, digests, workers, scheduler,
                                       bar, on_batch)
    finally:
        store.close()
        bar.close()
    el = time.perf_counter() - t0
    summary.update(wall_s=el, cases_per_s=(summary["run"] / el if el > 0 else 0.0),
                   stored=len(store.rows))
    return summary


def _run_dask(todo, store, plugin, task, digests, workers, scheduler, bar, on_batch) -> int:
    import logging

    from distributed import Client, LocalCluster, as_completed
    from distributed.scheduler import KilledWorker

    cluster = None
    if scheduler:
        client = Client(scheduler)
        client.upload_file(_package_zip())  # the workers need not have drillsim installed
    else:
        n = workers or os.cpu_count() or 1
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.ERROR)
        client = Client(cluster)
    n_run = 0
    try:
        client.register_plugin(plugin, name=FMUFiles.name)
        by_key = {}
        futures = []
        for c in todo:
            f = client.submit(_run_on_worker, c, *task, key=f"drillsim-case-{c['case_id']}",
                              pure=False)
            by_key[f.key] = c
            futures.append(f)
        for batch in as_completed(futures).batches():
            rows = []
            for f in batch:
                c = by_key[f.key]
                try:
                    res = f.result()
                except KilledWorker as e:  # this case crashed its worker again and again
                    res = {"status": "killed_worker", "message": str(e)[:2000]}
                # any other exception is the machinery's (run_case records simulation
                # errors itself): it ends the sweep, the stored cases stay
                rows.append(flat_row(c, res, digests))
                f.release()
            k = store.add(rows)
            n_run += k
            bar.update(k)
            if on_batch:
                on_batch(client, n_run)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return n_run


# --- CLI --------------------------------------------------------------------------------


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m drillsim.sweep", description=__doc__.split(
        "\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep", help="sweep definition (JSON), e.g. sweeps/default.json")
    ap.add_argument("--out", required=True, help="results Parquet file (resumed if present)")
    ap.add_argument("--scheduler", help="address of an existing Dask scheduler")
    ap.add_argument("--workers", type=int, help="LocalCluster worker processes (default: "
                    "all cores; 0: serial in this process)")
    ap.add_argument("--sample", type=int, help="run only N cases spread evenly over the sweep")
    ap.add_argument("--plant-fmu", default=str(PLANT_FMU))
    ap.add_argument("--controller-fmu", default=str(CONTROLLER_FMU))
    ap.add_argument("--backend", choices=("runner", "fmpy"), default="runner",
                    help="runner: the native closed-loop runner (drillsim-run, default); "
                    "fmpy: the fmpy master (the cross-check, 100x slower)")
    ap.add_argument("--runner", default=str(RUNNER_BIN), help="the drillsim-run executable")
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument("--allow-fmu-change", action="store_true",
                    help="resume a file whose rows came from other FMU builds")
    a = ap.parse_args(argv)
    try:
        sw = load(a.sweep)
        check_cases(sw, a.plant_fmu, a.controller_fmu)
    except InputError as e:
        return report_and_exit(e)
    s = run_sweep(sw, a.out, workers=a.workers, scheduler=a.scheduler,
                  plant_fmu=a.plant_fmu, controller_fmu=a.controller_fmu, sample=a.sample,
                  progress=not a.no_progress, allow_fmu_change=a.allow_fmu_change,
                  backend=a.backend, runner_bin=a.runner)
    print(f"{a.out}: {s['cases']} cases, {s['skipped']} already done, {s['run']} run in "
          f"{s['wall_s']:.1f} s ({s['cases_per_s']:.2f} cases/s), {s['stored']} stored")
    return 0


if __name__ == "__main__":
    # run the imported module's main, not this __main__ copy: the functions sent to the
    # workers must be pickled by reference to drillsim.sweep (whose _FMU_PATHS the plugin
    # fills), not by value from __main__
    from drillsim import sweep as _sweep

    try:
        sys.exit(_sweep.main())
    except KeyboardInterrupt:
        print("\ninterrupted; completed cases are in the results file, rerun to resume",
              file=sys.stderr)
        sys.exit(130)
