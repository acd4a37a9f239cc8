"""`make bench`: collects the criterion figures of `cargo bench` (benches/*.rs), runs
the timed co-simulations and the Python baselines, and writes out/bench.json and out/bench.md.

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
- baselines: the same plant in NumPy (vectorized, the integrator of src/plant/model.rs:
  leapfrog drift-kick-drift, exact torque lag, braking-power limit, step-wise Karnopp bit
  friction) and as an ODE for `scipy.integrate.solve_ivp` (RK45, restarted every 5 ms
  communication step, classical Karnopp stick band), both replaying the plant inputs of the
  fmpy run; each is checked against the plant FMU's trajectory before its time is used.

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

from drillsim import master, rig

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
    for mod in ("numpy", "scipy", "fmpy", "libcosimpy"):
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


# --- the plant in NumPy and as an ODE for solve_ivp --------------------------------------------

class Chain:
    """src/plant/chain.rs: lumped chain (half of each element's inertia to each end node),
    eigenfrequencies and the internal step of src/plant/model.rs."""

    def __init__(self, p: dict):
        G, rho = rig.G, rig.RHO
        J, k = [p["J_1"]], []
        for s, n in (("dp", p["n_dp"]), ("hw", p["n_hw"]), ("c", p["n_c"])):
            length = p[f"l_{s}"]
            if length <= 0 or n == 0:
                continue
            Ip = rig.polar_moment(p[f"d_o_{s}"], p[f"d_i_{s}"])
            le = length / n
            ke, je = G * Ip / le, rho * Ip * le
            for _ in range(n):
                J[-1] += 0.5 * je
                J.append(0.5 * je)
                k.append(ke)
        J[-1] += p["J_tool"]
        self.J, self.k = np.array(J), np.array(k)
        n = len(J)
        K = np.zeros((n, n))
        for e, ke in enumerate(k):
            K[e, e] += ke
            K[e + 1, e + 1] += ke
            K[e, e + 1] -= ke
            K[e + 1, e] -= ke
        s = 1.0 / np.sqrt(self.J)
        A = K * np.outer(s, s)
        free = np.sort(np.linalg.eigvalsh(A))
        fixed_top = np.sort(np.linalg.eigvalsh(A[1:, 1:]))
        self.Omega_02 = math.sqrt(max(fixed_top[0], 0.0))
        self.omega_max = math.sqrt(max(free[-1], 0.0))
        self.beta = 2.0 * p["zeta_s"] / self.Omega_02
        b = self.beta
        limit = -b + math.sqrt(b * b + 4.0 / self.omega_max**2)
        self.h_int = min(p["h_max"], 0.8 * limit)
        self.d = b * self.k


# the plant FMU's parameter start values
PLANT_DEFAULT = dict(rig.PLANT)


def friction_levels(WoB: float, p: dict) -> tuple[float, float]:
    F_n = max(WoB, 0.0) * 1000.0 * 9.81
    return p["mu_s"] * F_n * p["r_bit"], p["mu_c"] * F_n * p["r_bit"]


def delivered(m_1: float, omega_1: float, p: dict) -> float:
    lim = p["M_max_drive"]
    if m_1 * omega_1 < 0.0:
        lim = min(lim, p["P_brake"] / abs(omega_1))
    return min(max(m_1, -lim), lim)


def numpy_plant(inputs: np.ndarray, p: dict = PLANT_DEFAULT, omega_init: float = OMEGA_OP):
    """The integrator of src/plant/model.rs, vectorized over the nodes: per internal step
    drift h/2 (all nodes), element torques (elastic at mid-step angles, damping at the old
    speeds), kick (bit node: Karnopp step of src/plant/friction.rs), drift h/2. Returns
    omega_2 after every communication step."""
    ch = Chain(p)
    J, inv_J, k, d = ch.J, 1.0 / ch.J, ch.k, ch.d
    theta = np.zeros_like(J)
    omega = np.full_like(J, omega_init)
    J_b = J[-1]
    m_1 = 0.0
    n = max(math.ceil(H / ch.h_int * (1.0 - 1e-12)), 1)
    dt = H / n
    hh = 0.5 * dt
    Ts = p["T_sigma"]
    e_half, e_full = math.exp(-0.5 * dt / Ts), math.exp(-dt / Ts)
    net = np.empty_like(J)
    out = np.empty(len(inputs))
    for j, (m_1R, WoB) in enumerate(inputs):
        M_S, M_C = friction_levels(WoB, p)
        m_1R = min(max(m_1R, -p["M_max_drive"]), p["M_max_drive"])
        for _ in range(n):
            m_mid = m_1R + (m_1 - m_1R) * e_half
            m_1 = m_1R + (m_1 - m_1R) * e_full
            ext = delivered(m_mid, omega[0], p)
            theta += hh * omega
            tau = k * (theta[:-1] - theta[1:]) + d * (omega[:-1] - omega[1:])
            net[0] = ext
            net[1:] = tau
            net[:-1] -= tau
            m_net = net[-1]
            w_b = omega[-1]
            omega[:-1] += dt * inv_J[:-1] * net[:-1]
            # bit node (design §1.4), the step-wise Karnopp test of friction.rs
            if M_S <= 0.0:
                omega[-1] = w_b + dt * m_net / J_b
            else:
                m_req = m_net + J_b * w_b / dt
                if abs(m_req) <= M_S:
                    omega[-1] = 0.0
                else:
                    s = math.copysign(1.0, m_req)
                    F = (M_C + (M_S - M_C) * math.exp(-abs(w_b) / p["omega_str"])
                         if w_b * s > 0.0 else M_S)
                    omega[-1] = w_b + dt * (m_net - s * F) / J_b
            theta += hh * omega
        out[j] = omega[-1]
    return out


def scipy_plant(inputs: np.ndarray, p: dict = PLANT_DEFAULT, omega_init: float = OMEGA_OP,
                rtol: float = 1e-6, atol: float = 1e-6, eps: float = 1e-3):
    """The same chain, drive and friction as an ODE `[theta, omega, m_1]` for
    `scipy.integrate.solve_ivp` (RK45), restarted at every communication step with the held
    inputs. The bit friction is Karnopp's classical model: inside the band `|omega_2| < eps`
    the bit is held (friction = net torque) while that is below `M_S`."""
    from scipy.integrate import solve_ivp
    ch = Chain(p)
    J, inv_J, k, d = ch.J, 1.0 / ch.J, ch.k, ch.d
    nn = len(J)
    Ts = p["T_sigma"]

    def rhs(_t, x, m_1R, M_S, M_C):
        theta, omega, m_1 = x[:nn], x[nn:2 * nn], x[-1]
        tau = k * (theta[:-1] - theta[1:]) + d * (omega[:-1] - omega[1:])
        net = np.zeros(nn)
        net[0] = delivered(m_1, omega[0], p)
        net[1:] += tau
        net[:-1] -= tau
        w_b = omega[-1]
        if M_S > 0.0:
            if abs(w_b) < eps and abs(net[-1]) <= M_S:
                net[-1] = 0.0
            else:
                s = math.copysign(1.0, w_b) if abs(w_b) >= eps else math.copysign(1.0, net[-1])
                net[-1] -= s * (M_C + (M_S - M_C) * math.exp(-abs(w_b) / p["omega_str"]))
        dx = np.empty_like(x)
        dx[:nn] = omega
        dx[nn:2 * nn] = net * inv_J
        dx[-1] = (m_1R - m_1) / Ts
        return dx

    x = np.concatenate([np.zeros(nn), np.full(nn, omega_init), [0.0]])
    out = np.empty(len(inputs))
    nfev = 0
    for j, (m_1R, WoB) in enumerate(inputs):
        M_S, M_C = friction_levels(WoB, p)
        m_1R = min(max(m_1R, -p["M_max_drive"]), p["M_max_drive"])
        sol = solve_ivp(rhs, (j * H, (j + 1) * H), x, method="RK45", rtol=rtol, atol=atol,
                        args=(m_1R, M_S, M_C))
        x = sol.y[:, -1]
        nfev += sol.nfev
        out[j] = x[2 * nn - 1]
    return out, nfev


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
    run (None when it failed), the reference of the runner and the baselines."""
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


def baseline_figures(args: argparse.Namespace, ref, fig: dict, errors: Dict[str, str]) -> None:
    """The NumPy and solve_ivp plants replaying the fmpy run's plant inputs, into `fig`."""
    # baselines, replaying the plant inputs of the fmpy run (Jacobi: the m_1R read at t_k is
    # what the plant holds over [t_k, t_k+1))
    base = {}
    if ref is not None:
        inputs = np.column_stack([ref["controller.m_1R"][:-1], [wob(k * H) for k in range(N)]])
        w2_fmu = ref["plant.omega_2"][1:]
        try:
            wall, times, w2 = median_time(lambda: numpy_plant(inputs), args.repeat)
            base["numpy"] = {"sim_s": T_END, "wall_s": wall, "rtf": T_END / wall,
                             "max_dev_omega_2": float(np.abs(w2 - w2_fmu).max())}
        except Exception as e:  # noqa: BLE001
            errors["numpy"] = repr(e)
        try:
            m = int(round(args.scipy_seconds / H))
            wall, times, (w2, nfev) = median_time(lambda: scipy_plant(inputs[:m]), 1)
            base["scipy_solve_ivp_RK45"] = {
                "sim_s": m * H, "wall_s": wall, "rtf": m * H / wall, "nfev": nfev,
                "max_dev_omega_2": float(np.abs(w2 - w2_fmu[:m]).max())}
        except Exception as e:  # noqa: BLE001
            errors["scipy"] = repr(e)
    rust_rtf = fig.get("plant_rtf_default")
    for b in base.values():
        b["rust_over_this"] = rust_rtf / b["rtf"] if rust_rtf else None
    fig["baselines"] = base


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
    ap.add_argument("--scipy-seconds", type=float, default=10.0,
                    help="simulated seconds of the (slow) solve_ivp baseline")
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
    ref = master_figures(args, crit, crit_dir, fig, errors)
    baseline_figures(args, ref, fig, errors)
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
        L.append(f"| plant baseline {name} ({fmt(b['sim_s'], '.0f')} s simulated) | RTF "
                 f"{fmt(b['rtf'], '.2f')}; Rust is {fmt(b['rust_over_this'], '.0f')}x faster "
                 f"(max deviation of omega_2 from the FMU {fmt(b['max_dev_omega_2'], '.1e')} "
                 f"rad/s) | | |")
    return "\n".join(L) + "\n"


if __name__ == "__main__":
    sys.exit(main())
