"""`make bench`: collects the criterion figures of `cargo bench` (benches/*.rs), runs
the timed co-simulations and the Python master's baseline, and writes out/bench.json and out/bench.md.

Everything is measured in this one run on this machine (noted in the output):
- from criterion (medians): controller ns per sample and per fmi2DoStep (dlopen'ed .so), plant
  real-time factor at 1x/2x/4x elements, the native Rust master's 60 s of S2;
- here: 60 s of S2 through the native runner (`drillsim-run --serve` from Python, the sweep's
  path: scenario JSON in, the same 17 signals recorded every step out; the process started
  once, each run instantiates and frees both FMUs as the native master does), its cost per
  simulated second against the native master's; the sweep's throughput (cases/s) on a sample
  of sweeps/default.json with 1 and 2 Dask workers;
- here: 60 s of S2 through the fmpy master (`drillsim.master.simulate`) and through libcosim
  (libcosimpy: stepped from Python with an override manipulator, and run by libcosim alone with
  a scenario file via `simulate_until`), wall time and steps/s, median of `--repeat` runs;
- the baseline: the fmpy master's wall time for the same 60 s of S2 over the same FMUs,
  against which each native path (criterion's native master and runner loop, the runner
  from Python, libcosim) is stated as "N x faster". Python has one plant, the FMU.

S2 here: 60 rpm (string turning at 60 rpm at t = 0), WoB ramped 0 -> 15 t over 0-20 s,
bit on bottom, controller mode 1, T = h = 5 ms, Jacobi exchange, 60 s (12 000 steps).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable, Dict, List, Optional

import numpy as np

from drillsim import master

ROOT = Path(__file__).resolve().parents[2]
H = 0.005
T_END = 60.0
N = int(round(T_END / H))
OMEGA_OP = 2.0 * math.pi  # 60 rpm

# the performance targets (medians)
TARGETS = {
    "controller_sample_ns": 200.0,
    "controller_fmi2DoStep_ns": 1000.0,
    "plant_rtf_default": 2000.0,
    "native_closed_loop_s": 0.1,
    "runner_over_native": 2.0,  # runner cost per simulated second / native master's
}


def wob(t: float) -> float:
    return 15.0 * min(t / 20.0, 1.0)


def operator(t: float) -> dict:
    return {"omega_R_op": OMEGA_OP, "WoB": wob(t), "bit_on_bottom": True}


PLANT_S2 = {"omega_init": OMEGA_OP}
CTRL_S2 = {"mode": 1, "T": H}


def median_time(f: Callable[[], object], repeat: int) -> tuple[float, List[float], object]:
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times, out


# --- machine -----------------------------------------------------------------------------------

def machine() -> dict:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass

    def cmd(*a: str) -> str:
        try:
            return subprocess.run(a, capture_output=True, text=True, check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            return "unavailable"

    versions = {}
    for mod in ("numpy", "fmpy", "libcosimpy"):
        try:
            from importlib.metadata import version
            versions[mod] = version(mod if mod != "fmpy" else "FMPy")
        except Exception:  # noqa: BLE001 - not installed
            versions[mod] = None
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "rustc": cmd("rustc", "--version"),
        "python": platform.python_version(),
        "os": f"{platform.system()} {platform.release()}",
        "packages": versions,
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }


# --- criterion ---------------------------------------------------------------------------------

def target_dir() -> Path:
    return Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))


def criterion_results(crit: Path) -> Dict[str, dict]:
    """full_id -> {median_ns, median_lo_ns, median_hi_ns} from criterion's new/ estimates."""
    out = {}
    for est in crit.glob("**/new/estimates.json"):
        try:
            bench = json.loads((est.parent / "benchmark.json").read_text())
            e = json.loads(est.read_text())["median"]
        except (OSError, KeyError, ValueError):
            continue
        ci = e.get("confidence_interval", {})
        out[bench["full_id"]] = {
            "median_ns": e["point_estimate"],
            "median_lo_ns": ci.get("lower_bound"),
            "median_hi_ns": ci.get("upper_bound"),
        }
    return out


def meta(crit: Path, name: str) -> dict:
    p = crit / "drillstring-meta" / f"{name}.json"
    return json.loads(p.read_text()) if p.exists() else {}


# --- co-simulation masters ---------------------------------------------------------------------

def fmu(name: str) -> Path:
    """`<target>/fmu/<name>.fmu`, where fmu_build writes it (CARGO_TARGET_DIR respected)."""
    return target_dir() / "fmu" / f"{name}.fmu"


def run_fmpy() -> master.Result:
    return master.simulate(operator, T_END, H, plant_params=PLANT_S2, controller_params=CTRL_S2,
                           plant_fmu=fmu("DrillStringPlant"),
                           controller_fmu=fmu("DrillStringController"))


# S2 as a scenario for the runner: the inputs of `operator` (the WoB ramp as a table)
S2_SCENARIO = {
    "id": "bench-S2", "rig": {"plant": PLANT_S2, "controller": CTRL_S2},
    "operator": {"phases": [{"name": "drill", "omega_R_op": [[0, OMEGA_OP]],
                             "WoB": [[0, 0.0], [20.0, 15.0]], "bit_on_bottom": [[0, True]]}]},
    "cases": [{"label": "S2"}], "duration": T_END, "comm_step": H, "scheme": "jacobi",
    "record_step": H, "record": master.DEFAULT_RECORD,
}


def runner_s2(repeat: int):
    """Median wall time of 60 s of S2 through the runner (process started beforehand)."""
    from drillsim.runner import Runner

    with Runner(fmu("DrillStringPlant"), fmu("DrillStringController")) as r:
        r.run(S2_SCENARIO)  # warm-up: process start, FMU import
        return median_time(lambda: r.run(S2_SCENARIO)[0].result, repeat)


def sweep_throughput(n: int, workers: int) -> dict:
    """cases/s of `drillsim.sweep` (runner backend) on n cases of sweeps/default.json spread
    over the study, with a LocalCluster of `workers` processes (cluster start included)."""
    from drillsim import sweep

    cases = sweep.subsample(sweep.expand(sweep.load(ROOT / "sweeps" / "default.json")), n)
    with tempfile.TemporaryDirectory() as td:
        t0 = time.perf_counter()
        s = sweep.run_sweep(cases, Path(td) / "bench.parquet", workers=workers,
                            plant_fmu=fmu("DrillStringPlant"),
                            controller_fmu=fmu("DrillStringController"), progress=False)
        wall = time.perf_counter() - t0
    return {"cases": s["run"], "workers": workers, "wall_s": wall,
            "cases_per_s": s["run"] / wall}


def vrs(fmu: Path) -> dict:
    from fmpy import read_model_description
    return {v.name: v.valueReference for v in read_model_description(str(fmu)).modelVariables}


RECORD_REALS = [s for s in master.DEFAULT_RECORD
                if s.split(".", 1)[1] not in ("bit_stuck", "backspin_state", "autotune_state")]


def libcosim_execution(vr: dict):
    import libcosimpy.CosimExecution as E
    import libcosimpy.CosimSlave as S
    from libcosimpy import CosimLogging
    CosimLogging.log_output_level(CosimLogging.CosimLogLevel.ERROR)
    ex = E.CosimExecution.from_step_size(int(round(H * 1e9)))
    idx = {}
    for inst, path in (("plant", fmu("DrillStringPlant")),
                       ("controller", fmu("DrillStringController"))):
        idx[inst] = ex.add_local_slave(S.CosimLocalSlave(str(path), inst))
        assert idx[inst] >= 0, f"libcosim refused {path}"
    for (a, av), (b, bv) in master.CONNECTIONS:
        assert ex.connect_real_variables(idx[a], vr[a][av], idx[b], vr[b][bv]) == 0
    c, p = idx["controller"], idx["plant"]
    assert ex.real_initial_value(c, vr["controller"]["omega_R_op"], OMEGA_OP)
    assert ex.real_initial_value(c, vr["controller"]["T"], H)
    assert ex.boolean_initial_value(c, vr["controller"]["bit_on_bottom"], True)
    assert ex.integer_initial_value(c, vr["controller"]["mode"], 1)
    assert ex.real_initial_value(p, vr["plant"]["omega_init"], OMEGA_OP)
    return ex, idx


def run_libcosim_stepped(vr: dict) -> np.ndarray:
    """Stepped from Python: WoB(t) through an override manipulator before each step and the
    real signals of DEFAULT_RECORD read from a last-value observer after it."""
    import libcosimpy.CosimManipulator as M
    import libcosimpy.CosimObserver as O
    ex, idx = libcosim_execution(vr)
    man = M.CosimManipulator.create_override()
    obs = O.CosimObserver.create_last_value()
    assert ex.add_manipulator(man) and ex.add_observer(obs)
    groups = {}
    for s in RECORD_REALS:
        inst, var = s.split(".", 1)
        groups.setdefault(inst, []).append(vr[inst][var])
    w2 = np.empty(N)
    j2 = groups["plant"].index(vr["plant"]["omega_2"])
    for k in range(N):
        man.slave_real_values(idx["plant"], [vr["plant"]["WoB"]], [wob(k * H)])
        assert ex.step(1), f"libcosim step {k} failed"
        rows = {i: obs.last_real_values(idx[i], g) for i, g in groups.items()}
        w2[k] = rows["plant"][j2]
    return w2


def run_libcosim_scenario(vr: dict, scenario: Path) -> np.ndarray:
    """libcosim alone: the WoB ramp as a scenario (one override event per step of the ramp),
    omega_2 recorded by a time-series observer, `simulate_until(60 s)` in one call."""
    import libcosimpy.CosimManipulator as M
    import libcosimpy.CosimObserver as O
    from libcosimpy.CosimEnums import CosimVariableType
    ex, idx = libcosim_execution(vr)
    man = M.CosimManipulator.create_scenario_manager()
    obs = O.CosimObserver.create_time_series(buffer_size=N + 10)
    assert ex.add_manipulator(man) and ex.add_observer(obs)
    assert ex.load_scenario(man, str(scenario)), "libcosim refused the scenario"
    assert obs.start_time_series(idx["plant"], vr["plant"]["omega_2"], CosimVariableType.REAL)
    assert ex.simulate_until(int(round(T_END * 1e9))), "simulate_until failed"
    steps, _, values = obs.time_series_real_samples(idx["plant"], vr["plant"]["omega_2"],
                                                    from_step=1, sample_count=N)
    return np.asarray(values, dtype=float)


def write_scenario(path: Path) -> Path:
    n_ramp = int(round(20.0 / H))
    events = [{"time": round(k * H, 9), "variable": "WoB", "value": wob(k * H)}
              for k in range(n_ramp + 1)]
    path.write_text(json.dumps({
        "description": "S2 WoB ramp, 0 -> 15 t over 20 s, one event per 5 ms step",
        "defaults": {"model": "plant", "action": "override"},
        "events": events,
        "end": T_END,
    }))
    return path


# --- report ------------------------------------------------------------------------------------

def fmt(v: Optional[float], spec: str) -> str:
    return "n/a" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def block_figures(crit: Dict[str, dict], crit_dir: Path, fig: dict) -> None:
    """The controller's and the plant's figures (criterion) into `fig`."""
    def c(name: str) -> Optional[float]:
        return crit.get(name, {}).get("median_ns")

    # controller (criterion)
    cm = meta(crit_dir, "controller")
    n_samples = cm.get("samples_per_s2_run", N)
    if c("controller/sample_s2") is not None:
        fig["controller_sample_ns"] = c("controller/sample_s2") / n_samples
    fig["controller_sample_steady_ns"] = c("controller/sample_steady")
    fig["controller_fmi2DoStep_ns"] = c("controller_fmu/fmi2DoStep")
    fig["controller_exchange_ns"] = c("controller_fmu/exchange")
    fig["controller_api_fmi2DoStep_ns"] = c("controller_api/fmi2DoStep")
    # plant (criterion)
    pm = meta(crit_dir, "plant")
    sim_t = pm.get("sim_time", T_END)
    plant = {}
    for s in ("1x", "2x", "4x"):
        ns = c(f"plant/s2_60s/{s}")
        if ns is None:
            continue
        nodes, steps = pm.get(f"{s}_nodes"), pm.get(f"{s}_internal_steps_per_run")
        plant[s] = {
            "nodes": nodes, "h_int": pm.get(f"{s}_h_int"), "wall_s": ns * 1e-9,
            "rtf": sim_t / (ns * 1e-9),
            "ns_per_internal_step": ns / steps if steps else None,
            "ns_per_node_step": ns / (steps * nodes) if steps and nodes else None,
        }
    fig["plant"] = plant
    fig["plant_rtf_default"] = plant.get("1x", {}).get("rtf")
    ns = c("plant_fmu/s2_60s/1x")
    fig["plant_fmu_rtf_default"] = sim_t / (ns * 1e-9) if ns else None


def master_figures(args: argparse.Namespace, crit: Dict[str, dict], crit_dir: Path, fig: dict,
                   errors: Dict[str, str]):
    """The closed-loop masters' figures into `fig` (failures into `errors`); returns the fmpy
    run (None when it failed), the reference of the runner."""
    def c(name: str) -> Optional[float]:
        return crit.get(name, {}).get("median_ns")

    # closed loop: native Rust master (criterion)
    clm = meta(crit_dir, "closed_loop")
    ns = c("closed_loop/native_s2_60s")
    masters = {}
    if ns:
        masters["native Rust (fmi crate)"] = {"wall_s": ns * 1e-9, "steps_per_s": N / (ns * 1e-9),
                                              "sss_40_60": clm.get("sss_40_60"),
                                              "omega_2_end": clm.get("omega_2_end")}
    # fmpy master
    ref = None
    try:
        wall, times, ref = median_time(run_fmpy, args.repeat)
        w2 = ref["plant.omega_2"]
        settled = w2[ref.t >= 40.0]
        masters["fmpy (drillsim.master)"] = {
            "wall_s": wall, "runs_s": times, "steps_per_s": N / wall,
            "sss_40_60": float((settled.max() - settled.min()) / (2 * settled.mean())),
            "omega_2_end": float(w2[-1])}
    except Exception as e:  # noqa: BLE001 - reported, the other figures still count
        errors["fmpy"] = repr(e)
    ns = c("closed_loop/runner_s2_60s")
    if ns:
        rm = meta(crit_dir, "closed_loop_runner")
        masters["runner library (drillsim_runner, criterion)"] = {
            "wall_s": ns * 1e-9, "steps_per_s": N / (ns * 1e-9),
            "max_dev_omega_2_vs_native": rm.get("max_dev_omega_2_vs_native")}
    # the native runner (the sweep's path)
    try:
        wall, times, rres = runner_s2(max(args.repeat, 10))
        masters["runner (drillsim-run --serve, from Python)"] = {
            "wall_s": wall, "runs_s": times, "steps_per_s": N / wall,
            "omega_2_end": float(rres["plant.omega_2"][-1]),
            "max_dev_omega_2_vs_fmpy": (float(np.abs(rres["plant.omega_2"] -
                                                     ref["plant.omega_2"]).max())
                                        if ref is not None else None)}
    except Exception as e:  # noqa: BLE001
        errors["runner"] = repr(e)
    # the sweep's throughput with 1 and 2 workers
    thr = {}
    for w in (1, 2):
        try:
            thr[str(w)] = sweep_throughput(args.sweep_sample, w)
        except Exception as e:  # noqa: BLE001
            errors[f"sweep_{w}_workers"] = repr(e)
    fig["sweep_throughput"] = thr
    # libcosim
    try:
        vr = {"plant": vrs(fmu("DrillStringPlant")),
              "controller": vrs(fmu("DrillStringController"))}
        wall, times, w2 = median_time(lambda: run_libcosim_stepped(vr), args.repeat)
        masters["libcosim (stepped from Python)"] = {
            "wall_s": wall, "runs_s": times, "steps_per_s": N / wall, "omega_2_end": float(w2[-1])}
        with tempfile.TemporaryDirectory() as td:
            scen = write_scenario(Path(td) / "s2_wob.json")
            wall, times, w2 = median_time(lambda: run_libcosim_scenario(vr, scen), args.repeat)
        masters["libcosim (scenario, simulate_until)"] = {
            "wall_s": wall, "runs_s": times, "steps_per_s": N / wall,
            "omega_2_end": float(w2[-1]) if len(w2) else None}
    except Exception as e:  # noqa: BLE001
        errors["libcosim"] = repr(e)
    fig["closed_loop"] = masters
    fig["native_closed_loop_s"] = masters.get("native Rust (fmi crate)", {}).get("wall_s")
    # the runner's cost: its own loop (criterion, same process and conditions as the native
    # master) for the target; through --serve from Python (the sweep's path) beside it
    rw = masters.get("runner library (drillsim_runner, criterion)", {}).get("wall_s")
    sw = masters.get("runner (drillsim-run --serve, from Python)", {}).get("wall_s")
    nw = fig["native_closed_loop_s"]
    fig["runner_s_per_sim_s"] = rw / T_END if rw else None
    fig["runner_serve_s_per_sim_s"] = sw / T_END if sw else None
    fig["native_s_per_sim_s"] = nw / T_END if nw else None
    fig["runner_over_native"] = rw / nw if rw and nw else None
    fig["runner_serve_over_native"] = sw / nw if sw and nw else None
    return ref


def baseline_figures(fig: dict) -> None:
    """The baseline, into `fig`: the fmpy master (Python stepping the same two FMUs, timed above
    in this run) against each native path, as how many times faster the native path runs the
    same 60 s of S2. Python has no plant of its own: every figure is of the packaged FMUs."""
    masters = fig.get("closed_loop", {})
    name = "fmpy (drillsim.master)"
    base = masters.get(name, {}).get("wall_s")
    if not base:
        fig["baselines"] = {}
        return
    faster = {n: {"wall_s": r["wall_s"], "times_faster": base / r["wall_s"]}
              for n, r in masters.items() if n != name and r.get("wall_s")}
    fig["baselines"] = {name: {"wall_s": base, "native": faster}}


def target_checks(fig: dict) -> dict:
    """Each target figure against its bound in TARGETS."""
    checks = {
        "controller_sample_ns": (fig.get("controller_sample_ns"), "<="),
        "controller_fmi2DoStep_ns": (fig.get("controller_fmi2DoStep_ns"), "<="),
        "plant_rtf_default": (fig.get("plant_rtf_default"), ">="),
        "native_closed_loop_s": (fig.get("native_closed_loop_s"), "<="),
        "runner_over_native": (fig.get("runner_over_native"), "<="),
    }
    return {
        k: {"value": v, "target": TARGETS[k], "op": op,
            "met": None if v is None else (v <= TARGETS[k] if op == "<=" else v >= TARGETS[k])}
        for k, (v, op) in checks.items()}


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="out")
    ap.add_argument("--repeat", type=int, default=3, help="runs per timed co-simulation")
    ap.add_argument("--sweep-sample", type=int, default=300,
                    help="cases of sweeps/default.json for the 1- and 2-worker throughput")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    crit_dir = target_dir() / "criterion"
    res: dict = {"machine": machine(), "scenario": {
        "name": "S2", "t_end": T_END, "h": H, "steps": N, "omega_R_op": OMEGA_OP,
        "WoB": "0 -> 15 t over 0-20 s", "mode": 1, "plant_omega_init": OMEGA_OP,
        "exchange": "Jacobi (master.simulate default)"}}
    crit = criterion_results(crit_dir)
    res["criterion"] = crit
    errors: Dict[str, str] = {}
    fig: dict = {}
    block_figures(crit, crit_dir, fig)
    master_figures(args, crit, crit_dir, fig, errors)
    baseline_figures(fig)
    res["figures"] = fig
    res["targets"] = target_checks(fig)
    res["errors"] = errors
    (out / "bench.json").write_text(json.dumps(res, indent=2))
    md = table(res)
    (out / "bench.md").write_text(md)
    print(md)
    if errors:
        print("errors:", errors, file=sys.stderr)
    return 0


def table(res: dict) -> str:
    m, f, t = res["machine"], res["figures"], res["targets"]

    def ok(k: str) -> str:
        met = t[k]["met"]
        return "n/a" if met is None else ("yes" if met else "**no**")

    L = [f"Machine: {m['cpu']}, {m['cores']} cores, {m['rustc']}, Python {m['python']} "
         f"({m['date']}). Medians; criterion for the Rust figures.", "",
         "| figure | value | target | met |", "| --- | --- | --- | --- |",
         f"| controller sample, in-process (mode 1, S2 trace) | "
         f"{fmt(f.get('controller_sample_ns'), '.0f')} ns | <= 200 ns | {ok('controller_sample_ns')} |",
         f"| controller `fmi2DoStep` of one sample (dlopen'ed .so) | "
         f"{fmt(f.get('controller_fmi2DoStep_ns'), '.0f')} ns | <= 1 us | "
         f"{ok('controller_fmi2DoStep_ns')} |",
         f"| controller set 2 inputs + `fmi2DoStep` + get `m_1R` (.so) | "
         f"{fmt(f.get('controller_exchange_ns'), '.0f')} ns | | |",
         f"| controller `fmi2DoStep`, generic api in-process | "
         f"{fmt(f.get('controller_api_fmi2DoStep_ns'), '.0f')} ns | | |"]
    for s, p in f.get("plant", {}).items():
        tgt = ">= 2000" if s == "1x" else ""
        L.append(f"| plant real-time factor, {s} elements ({fmt(p['nodes'], '.0f')} nodes, "
                 f"h_int {fmt(p['h_int'] * 1e3 if p['h_int'] else None, '.3f')} ms) | "
                 f"{fmt(p['rtf'], '.0f')} ({fmt(p['ns_per_node_step'], '.2f')} ns per node "
                 f"and internal step) | {tgt} | {ok('plant_rtf_default') if s == '1x' else ''} |")
    L.append(f"| plant real-time factor through the .so (1x, set + `fmi2DoStep` per 5 ms) | "
             f"{fmt(f.get('plant_fmu_rtf_default'), '.0f')} | | |")
    for name, r in f.get("closed_loop", {}).items():
        tgt = "< 0.1 s" if name.startswith("native") else ""
        met = ok("native_closed_loop_s") if name.startswith("native") else ""
        L.append(f"| closed loop 60 s S2, {name} | {fmt(r['wall_s'], '.3f')} s, "
                 f"{fmt(r['steps_per_s'], '.0f')} steps/s | {tgt} | {met} |")
    def ms(k: str) -> str:
        return fmt(f.get(k) * 1e3 if f.get(k) else None, ".3f")

    L.append(f"| runner cost per simulated second / native master's (criterion, same run) | "
             f"{ms('runner_s_per_sim_s')} ms / {ms('native_s_per_sim_s')} ms = "
             f"{fmt(f.get('runner_over_native'), '.2f')} | <= 2 | {ok('runner_over_native')} |")
    L.append(f"| the same through `drillsim-run --serve` from Python (sweep path, 17 signals x "
             f"12 001 rows returned) | {ms('runner_serve_s_per_sim_s')} ms = "
             f"{fmt(f.get('runner_serve_over_native'), '.2f')} x native | | |")
    for w, r in f.get("sweep_throughput", {}).items():
        L.append(f"| sweep throughput, {w} worker{'s' if w != '1' else ''} ({r['cases']} cases "
                 f"of sweeps/default.json, cluster start included) | "
                 f"{fmt(r['cases_per_s'], '.1f')} cases/s ({fmt(r['wall_s'], '.1f')} s) | | |")
    for name, b in f.get("baselines", {}).items():
        for n, r in b["native"].items():
            k = r["times_faster"]
            rel = (f"{fmt(k, '.0f' if k >= 10 else '.1f')}x faster" if k >= 1
                   else f"{fmt(1.0 / k, '.1f')}x slower")
            L.append(f"| {n} against the baseline {name} ({fmt(b['wall_s'], '.3f')} s) | "
                     f"{rel} | | |")
    return "\n".join(L) + "\n"


if __name__ == "__main__":
    sys.exit(main())
