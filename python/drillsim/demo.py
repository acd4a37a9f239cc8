"""`make demo`: run every scenario of scenarios/*.json through the two FMUs, compute the
design §9 metrics, find the S2 stick-slip-free envelope by bisection, check the communication-
step invariance, and write out/report.html (one self-contained page: tables, scenario
descriptions, figures embedded) and out/report.md with the PNG figures beside it. Every number
in the report is computed from the simulations this run made."""
from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Callable, Dict, List, Optional


from . import metrics as M
from . import report_html
from . import scenarios as S
from .inputs import InputError, report_and_exit
from .figures import plot_envelope, plot_scenario
from .master import CONTROLLER_FMU, PLANT_FMU
from .metrics import M_CMD_P2P_MAX, SPEED_TOL, SSS_FREE

RPM = S.RPM

# metric key -> (column title, scale, format)
COLUMNS = {
    "zeta_modal": ("zeta mode 1 (modal fit)", 1.0, "{:.3f}"),
    "Omega_modal": ("its Omega_n (rad/s)", 1.0, "{:.3f}"),
    "zeta_logdec_m_hat": ("zeta log-decrement m_hat", 1.0, "{:.3f}"),
    "SSS": ("SSS (settled)", 1.0, "{:.3f}"),
    "speed_error": ("bit speed error (settled)", 100.0, "{:.1f} %"),
    "m_1R_p2p": ("p-p m_1R settled (kN.m)", 1e-3, "{:.2f}"),
    "stick_slip_free": ("stick-slip-free", 1.0, None),
    "t_suppress": ("t suppress (s)", 1.0, "{:.1f}"),
    "IAE_omega_1": ("IAE omega_1 (rad)", 1.0, "{:.2f}"),
    "m_peak": ("peak m (kN.m)", 1e-3, "{:.2f}"),
    "m_p2p": ("p-p m settled (kN.m)", 1e-3, "{:.3f}"),
    "estimator_rms": ("RMS m_hat-m (kN.m)", 1e-3, "{:.3f}"),
    "backspin_speed": ("peak reverse speed (rpm)", 1 / RPM, "{:.1f}"),
    "backspin_angle": ("reverse angle (turns)", 1 / (2 * math.pi), "{:.2f}"),
    "P_1_min": ("min P_1 (kW)", 1e-3, "{:.1f}"),
    "t_release_5pct": ("t to m < 5 % peak (s)", 1.0, "{:.1f}"),
    "autotune_state_final": ("autotune_state end", 1.0, "{:.0f}"),
    "Omega_01_hat": ("Omega_01_hat (rad/s)", 1.0, "{:.4f}"),
    "Omega_02_hat": ("Omega_02_hat (rad/s)", 1.0, "{:.4f}"),
    "backspin_state_max": ("max backspin_state", 1.0, "{:.0f}"),
}
SCENARIO_COLUMNS = {
    "S1": ["zeta_modal", "Omega_modal", "zeta_logdec_m_hat", "IAE_omega_1", "m_peak",
           "estimator_rms"],
    "S2": ["SSS", "speed_error", "m_1R_p2p", "stick_slip_free", "t_suppress", "IAE_omega_1",
           "m_peak", "m_p2p", "estimator_rms"],
    "S3": ["zeta_modal", "Omega_modal", "SSS", "stick_slip_free", "t_suppress",
           "autotune_state_final", "Omega_01_hat", "Omega_02_hat", "estimator_rms"],
    "S4": ["backspin_speed", "backspin_angle", "P_1_min", "m_peak", "t_release_5pct",
           "backspin_state_max"],
    "S5": ["zeta_modal", "SSS", "stick_slip_free", "t_suppress", "IAE_omega_1", "m_peak",
           "estimator_rms"],
}
SIGNAL_UNITS = {"omega": ("rpm", 1 / RPM), "Omega": ("rad/s", 1.0), "m": ("kN.m", 1e-3),
                "M": ("kN.m", 1e-3), "P": ("kW", 1e-3)}


def fmt(key: str, v: Optional[float]) -> str:
    if v is None:
        return "-"
    _, scale, f = COLUMNS[key]
    if key == "stick_slip_free":  # the verdict of drillsim.metrics.stick_slip_free
        return "yes" if v == 1.0 else "no"
    if isinstance(v, float) and math.isinf(v):
        return "not reached"
    return f.format(v * scale)


def _run(args):
    path, idx, kw = args
    sc = S.load(path)
    run = S.run_case(sc, S.cases(sc)[idx], **kw)
    return run


def run_all(sc: dict, pool) -> List[S.CaseRun]:
    jobs = [(sc["_path"], i, {}) for i in range(len(S.cases(sc)))]
    return list(pool.map(_run, jobs))


# --- S2 envelope ------------------------------------------------------------------------


def envelope_case(sc: dict, mode: int, rpm: float, wob: float) -> dict:
    t0, t1 = sc["envelope"]["ramp"]
    return {"label": f"mode {mode}, {rpm:g} rpm, {wob:.2f} t",
            "controller": {"mode": mode}, "plant": {"omega_init_rpm": rpm},
            "operator": {"drill": {
                "omega_R_op": {"unit": "rpm", "points": [[0, rpm]]},
                "WoB": [[0, 0.0], [t0, 0.0], [t1, wob]]}}}


def slow_ramp_point(args) -> Dict[str, float]:
    """S2 with a slower WoB ramp (the `slow_ramp` block of the scenario)."""
    path, mode, wob = args
    sc = S.load(path)
    sr = sc["slow_ramp"]
    sc2 = {**sc, "duration": sr["duration"],
           "windows": {"settled": {"phase": "drill", "from": sr["settled"][0],
                                   "to": sr["settled"][1]}}}
    c = envelope_case(sc, mode, sr["rpm"], wob)
    c["operator"]["drill"]["WoB"] = [[0, 0.0], [sr["ramp"][0], 0.0], [sr["ramp"][1], wob]]
    m = S.run_case(sc2, c).metrics
    return {"mode": mode, "WoB": wob, "SSS": m["SSS"], "free": m["stick_slip_free"] == 1.0}


def _second_stand_run(args, key: str, t_2: float, drill: Callable[[float, float], dict]):
    """One case of a scenario's `key` block (`next_stand`, `restart`) run from a string turning at
    the block's rpm, its settled window counted from `t_2`: `args` the scenario's path, the case's
    index and optionally the backend of `scenarios.run_case`; `drill(rpm, WoB)` the operator's
    drill phase. Returns the block, the case and the run."""
    path, i, *backend = args
    sc = S.load(path)
    blk = sc[key]
    sc2 = {**sc, "duration": t_2 + blk["duration"],
           "windows": {"settled": {"phase": "drill", "from": t_2 + blk["settled"][0],
                                   "to": t_2 + blk["settled"][1]}}}
    c = dict(blk["cases"][i])
    c["plant"] = {"omega_init_rpm": blk["rpm"]}
    c["operator"] = {"drill": drill(blk["rpm"], blk["WoB"])}
    run = S.run_case(sc2, c, **({"backend": backend[0]} if backend else {}))
    return blk, c, run


def next_stand_point(args) -> Dict[str, float]:
    """S2 on the next stand (the `next_stand` block of the scenario, docs/design.md §11.6):
    the motor-speed IAE and the metrics of the second stand. `args`: the scenario's path, the
    case's index and optionally the backend of `scenarios.run_case`."""
    sc = S.load(args[0])
    t_lift, t_2 = sc["next_stand"]["lift"]
    r0, r1 = sc["envelope"]["ramp"]
    blk, c, run = _second_stand_run(args, "next_stand", t_2, lambda rpm, wob: {
        "omega_R_op": {"unit": "rpm", "points": [[0, rpm]]},
        "WoB": [[0, 0.0], [r0, 0.0], [r1, wob], [t_lift, wob], [t_lift, 0.0],
                [t_2 + r0, 0.0], [t_2 + r1, wob]],
        "bit_on_bottom": [[0, True], [t_lift, False], [t_2, True]]})
    t, w1 = run.result.t, run.result["plant.omega_1"]
    sel = t >= t_2
    m = run.metrics
    return {"label": c["label"], "IAE": M.iae(t[sel], blk["rpm"] * math.pi / 30.0 - w1[sel]),
            "SSS": m["SSS"], "free": m["stick_slip_free"] == 1.0}


def restart_point(args) -> Dict[str, float]:
    """A stop and restart on bottom after a stand (the `restart` block of the scenario,
    docs/design.md §11.7): the motor peak over the reference after the restart, whether the
    breakaway schedule ran, and the metrics of the settled window after it. `args`: the
    scenario's path, the case's index and optionally the backend of `scenarios.run_case`."""
    sc = S.load(args[0])
    t_stop, t_go = sc["restart"]["stop"]
    r0, r1 = sc["envelope"]["ramp"]
    blk, c, run = _second_stand_run(args, "restart", t_go, lambda rpm, wob: {
        "omega_R_op": {"unit": "rpm", "points": [[0, rpm], [t_stop, rpm], [t_stop, 0],
                                                 [t_go, 0], [t_go, rpm]]},
        "WoB": [[0, 0.0], [r0, 0.0], [r1, wob]],
        "bit_on_bottom": [[0, True]]})
    t, w1 = run.result.t, run.result["plant.omega_1"]
    sel = t >= t_go
    m = run.metrics
    return {"label": c["label"], "peak": float(w1[sel].max()) / (blk["rpm"] * math.pi / 30.0),
            "schedule": bool(run.result["controller.breakaway"][sel].max() > 0.5),
            "SSS": m["SSS"], "free": m["stick_slip_free"] == 1.0}


def envelope_point(args) -> Dict[str, float]:
    """Largest stick-slip-free final WoB (drillsim.metrics.stick_slip_free over the settled
    window: SSS below the threshold and a healthy loop), by bisection on [0, WoB_max]
    (assumes one crossing; every probe is reported)."""
    path, mode, rpm = args
    sc = S.load(path)
    env = sc["envelope"]
    tol, hi = env["tol"], env["WoB_max"]
    if env["SSS_threshold"] != SSS_FREE:
        raise ValueError(f"S2 envelope SSS_threshold {env['SSS_threshold']} is not the "
                         f"verdict's {SSS_FREE}")
    probes = []

    def free(w):
        m = S.run_case(sc, envelope_case(sc, mode, rpm, w)).metrics
        probes.append((w, m["SSS"], m["stick_slip_free"] == 1.0))
        return m["stick_slip_free"] == 1.0

    lo = 0.0
    if free(hi):
        return {"mode": mode, "rpm": rpm, "WoB": hi, "bounded": False, "probes": probes}
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if free(mid):
            lo = mid
        else:
            hi = mid
    return {"mode": mode, "rpm": rpm, "WoB": lo, "WoB_hi": hi, "bounded": True,
            "probes": probes}


# --- communication-step check -------------------------------------------------------------


def comm_step_check(pool) -> List[dict]:
    """S2, mode 1 and mode 4 at 60 rpm, for several communication steps and schemes."""
    sc = S.load("S2")
    base = [c for c in S.cases(sc) if c["label"] in ("mode 1, 60 rpm", "mode 4, 60 rpm")]
    base.sort(key=lambda c: not c["label"].startswith("mode 1"))
    variants = []
    for c in base:
        if c["label"].startswith("mode 1"):
            for h in (0.005, 0.0025, 0.00125):
                variants.append((c, h, "gauss-seidel", 0.000625, False))
            for h in (0.005, 0.0025):
                variants.append((c, h, "gauss-seidel", None, False))
                variants.append((c, h, "jacobi", None, False))
        else:
            variants.append((c, 0.005, "gauss-seidel", 0.000625, False))
        for h in (0.01, 0.02):
            variants.append((c, h, "gauss-seidel", 0.000625, False))
        if c["label"].startswith("mode 1"):
            # a Jacobi master delays the command by a step: without and with the controller's
            # model of that delay (docs/design.md §10.5)
            for delayed in (False, True):
                for h in (0.01, 0.02):
                    variants.append((c, h, "jacobi", 0.000625, delayed))
    jobs = []
    for c, h, scheme, hmax, delayed in variants:
        cc = dict(c)
        if hmax is not None:
            cc["plant"] = {**c.get("plant", {}), "h_max": hmax}
        if delayed:
            cc["controller"] = {**c.get("controller", {}), "command_delayed": True}
        jobs.append((c, h, scheme + (", command_delayed" if delayed else ""), hmax, cc, scheme))
    runs = list(pool.map(_run_comm, [(sc["_path"], cc, h, scheme)
                                     for _, h, _, _, cc, scheme in jobs]))
    return [{"label": c["label"], "h": h, "scheme": label, "h_max": hmax or 1e-3, **m}
            for (c, h, label, hmax, _, _), m in zip(jobs, runs)]


def _run_comm(args):
    path, case, h, scheme = args
    sc = S.load(path)
    # T stays 5 ms; h > T is allowed here on purpose (the 2x and 4x rows)
    run = S.run_case({**sc, "comm_step": h}, {**case, "comm_step": h}, h=h, scheme=scheme,
                     record_step=0.005 if h <= 0.005 else h)
    return {k: run.metrics[k] for k in ("SSS", "IAE_omega_1", "m_peak", "estimator_rms")}


# --- plots: drillsim.figures (plot_scenario, plot_envelope) ------------------------------


# --- report ------------------------------------------------------------------------------


def table(sc: dict, runs: List[S.CaseRun]) -> str:
    cols = SCENARIO_COLUMNS.get(sc["id"], ["SSS", "IAE_omega_1", "m_peak"])
    lines = ["| case | " + " | ".join(COLUMNS[c][0] for c in cols) + " |",
             "|---" * (len(cols) + 1) + "|"]
    for r in runs:
        lines.append(f"| {r.label} | " + " | ".join(fmt(c, r.metrics.get(c)) for c in cols)
                     + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="out")
    ap.add_argument("--jobs", type=int, default=max(1, min(2, os.cpu_count() or 1)))
    ap.add_argument("--only", nargs="*", help="scenario ids to run (default: all)")
    ap.add_argument("--no-envelope", action="store_true")
    ap.add_argument("--no-comm-check", action="store_true",
                    help="skip the communication-step check (quick partial reports)")
    a = ap.parse_args(argv)
    for f in (PLANT_FMU, CONTROLLER_FMU):
        if not Path(f).exists():
            print(f"{f} missing: run `make fmus`", file=sys.stderr)
            return 2
    try:
        for sc in S.all_scenarios():
            S.check_scenario(sc, PLANT_FMU, CONTROLLER_FMU)
    except InputError as e:
        return report_and_exit(e)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    # snapshot of the FMUs: every run of this report uses the same two files
    snap = out / "fmu"
    snap.mkdir(exist_ok=True)
    for f in (PLANT_FMU, CONTROLLER_FMU):
        shutil.copyfile(f, snap / Path(f).name)
    os.environ["DRILLSIM_FMU_DIR"] = str(snap.resolve())
    t_all = time.time()
    md = ["# Validation report (generated by `make demo`)", "",
          "Every number below was computed from the simulations of this run "
          "(scenarios/*.json, python/drillsim/demo.py). Closed loop: the native runner "
          "drillsim-run (the packaged FMUs through the FMI 2.0 C API; the fmpy master gives "
          "the same signals, tests/python/test_runner.py), "
          "controller first then plant (Gauss-Seidel), communication step 5 ms "
          "(never above the controller's T). First-mode damping is the dominant pair of a "
          "matrix-pencil modal fit of omega_2 (docs/validation.md explains why); the design §9 "
          "log decrement of m_hat is shown beside it.", ""]
    summary = []
    with ProcessPoolExecutor(a.jobs) as pool:
        for sc in S.all_scenarios():
            if a.only and sc["id"] not in a.only:
                continue
            t0 = time.time()
            n = len(S.cases(sc))
            print(f"[{sc['id']}] {sc['title']}: {n} cases ...", end="", flush=True)
            runs = run_all(sc, pool)
            if n <= 4:  # recordings of the small scenarios
                for r in runs:
                    r.result.to_csv(out / f"{sc['id']}_{slug(r.label)}.csv")
            figs = plot_scenario(sc, runs, out)
            md += [f"## {sc['id']}: {sc['title']}", "", sc["description"], "",
                   table(sc, runs), ""] + [f"![{f}]({f})" for f in figs] + [""]
            print(f" done in {time.time() - t0:.0f} s")
            summary.append((sc, runs))
            if sc["id"] == "S2" and not a.no_envelope:
                t0 = time.time()
                env_spec = sc["envelope"]
                pts = [(sc["_path"], m, r) for m in env_spec["modes"] for r in env_spec["rpm"]]
                print(f"[S2] envelope: bisection for {len(pts)} (mode, rpm) pairs ...",
                      end="", flush=True)
                env = list(pool.map(envelope_point, pts))
                f = plot_envelope(env, out)
                md += envelope_md(env, env_spec) + [f"![{f}]({f})", ""]
                sr = sc["slow_ramp"]
                slow = list(pool.map(slow_ramp_point, [(sc["_path"], m, w) for m in sr["modes"]
                                                       for w in sr["WoB"]]))
                md += ["### S2 with a slow WoB ramp", "", sr["description"], "",
                       "| mode | " + " | ".join(f"SSS at {w:g} t" for w in sr["WoB"]) + " |",
                       "|---" * (len(sr["WoB"]) + 1) + "|"]
                md += [f"| {m} | " + " | ".join(f"{p['SSS']:.3f}" + ("" if p["free"] else "*")
                                                for p in slow if p["mode"] == m) + " |"
                       for m in sr["modes"]]
                md += ["", "(* = not stick-slip-free: SSS, bit speed or command p-p)"]
                md += [""]
                ns = sc["next_stand"]
                nxt = list(pool.map(next_stand_point, [(sc["_path"], i)
                                                       for i in range(len(ns["cases"]))]))
                md += ["### S2 on the next stand", "", ns["description"], "",
                       "| case | IAE omega_1 (rad) | SSS |", "|---|---|---|"]
                md += [f"| {p['label']} | {p['IAE']:.1f} | {p['SSS']:.4f}"
                       + ("" if p["free"] else "*") + " |" for p in nxt]
                md += [""]
                rs = sc["restart"]
                rst = list(pool.map(restart_point, [(sc["_path"], i)
                                                    for i in range(len(rs["cases"]))]))
                md += ["### S2: restart on bottom after a stand", "", rs["description"], "",
                       "| case | motor peak / reference | breakaway schedule | SSS |",
                       "|---|---|---|---|"]
                md += [f"| {p['label']} | {p['peak']:.2f} | {'ran' if p['schedule'] else '-'} | "
                       f"{p['SSS']:.4f}" + ("" if p["free"] else "*") + " |" for p in rst]
                md += [""]
                print(f" done in {time.time() - t0:.0f} s")
                summary.append(("envelope", env))
        cs = []
        if not a.no_comm_check:
            t0 = time.time()
            print("[h] communication-step check ...", end="", flush=True)
            cs = comm_step_check(pool)
            md += comm_md(cs)
            print(f" done in {time.time() - t0:.0f} s")
    (out / "report.md").write_text("\n".join(md) + "\n")
    (out / "report.html").write_text(report_html.render(md, out), encoding="utf-8")
    print()
    print_summary(summary, cs)
    print(f"\nreport: {out / 'report.html'} and {out / 'report.md'}  "
          f"({time.time() - t_all:.0f} s)")
    return 0


def slug(s: str) -> str:
    return "".join(ch if ch.isalnum() else "_" for ch in s).strip("_")


def envelope_md(env: List[dict], spec: dict) -> List[str]:
    modes = sorted({e["mode"] for e in env})
    rpms = sorted({e["rpm"] for e in env})
    lines = ["### S2 stick-slip-free envelope", "",
             "Largest stick-slip-free final WoB (t): settled SSS < "
             f"{spec['SSS_threshold']}, mean bit speed within {100 * SPEED_TOL:g} % of the "
             f"reference and torque command p-p below {M_CMD_P2P_MAX / 1e3:g} kN.m (window "
             f"50-70 s, WoB ramp over {spec['ramp'][0]:g}-{spec['ramp'][1]:g} s), bisection on "
             f"[0, {spec['WoB_max']:g}] t to {spec['tol']:g} t; '>=' means no stick-slip even "
             "at the upper end of the search.", "",
             "| mode | " + " | ".join(f"{r:g} rpm" for r in rpms) + " |",
             "|---" * (len(rpms) + 1) + "|"]
    for m in modes:
        cells = []
        for r in rpms:
            e = next(e for e in env if e["mode"] == m and e["rpm"] == r)
            cells.append((">= " if not e["bounded"] else "") + f"{e['WoB']:.2f}")
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    lines += ["", "Probes (WoB t: SSS, * = not stick-slip-free), in bisection order:", ""]
    for e in env:
        lines.append(f"- mode {e['mode']}, {e['rpm']:g} rpm: " +
                     ", ".join(f"{w:.2f}: {s:.3f}{'' if ok else '*'}"
                               for w, s, ok in e["probes"]))
    e60 = {e["mode"]: e["WoB"] for e in env if e["rpm"] == 60}
    if 1 in e60:
        ratios = ", ".join(f"mode 1 / mode {m} = {e60[1] / e60[m]:.2f}" if e60[m] > 0
                           else f"mode {m} envelope 0" for m in sorted(e60) if m != 1)
        lines += ["", f"At 60 rpm: {ratios}."]
    return lines + [""]


def comm_md(cs: List[dict]) -> List[str]:
    lines = ["## Communication-step check (S2, 60 rpm)", "",
             "Controller T = 5 ms in every row. `h_max` is the plant's internal-step bound "
             "(the plant splits each communication step into ceil(h/h_max) equal steps).", "",
             "| case | scheme | h (ms) | plant h_max (ms) | SSS | IAE omega_1 | peak m (N.m) "
             "| rel. diff. vs first row |", "|---|---|---|---|---|---|---|---|"]
    ref = {}
    for c in cs:
        key = c["label"]
        if key not in ref:
            ref[key] = c
        r = ref[key]
        d = max(abs(c[k] - r[k]) / max(abs(r[k]), 1e-300) for k in ("SSS", "IAE_omega_1",
                                                                    "m_peak"))
        lines.append(f"| {c['label']} | {c['scheme']} | {c['h'] * 1e3:g} | "
                     f"{c['h_max'] * 1e3:g} | {c['SSS']:.10g} | {c['IAE_omega_1']:.10g} | "
                     f"{c['m_peak']:.10g} | {d:.2e} |")
    return lines + [""]


def print_summary(summary, cs) -> None:
    print("summary")
    for sc, runs in summary:
        if sc == "envelope":
            e60 = {e["mode"]: e["WoB"] for e in runs if e["rpm"] == 60}
            print("  S2 envelope @60 rpm (t): " +
                  ", ".join(f"mode {m} {w:.2f}" for m, w in sorted(e60.items())))
            continue
        keys = SCENARIO_COLUMNS[sc["id"]][:3]
        for r in runs if len(runs) <= 9 else [r for r in runs if r.label.startswith("nominal")]:
            print(f"  {sc['id']} {r.label:38s} " +
                  "  ".join(f"{COLUMNS[k][0].split(' (')[0]}={fmt(k, r.metrics.get(k))}"
                            for k in keys))
    gs = [c for c in cs if c["label"].startswith("mode 1") and c["scheme"] == "gauss-seidel"
          and c["h_max"] == 0.000625 and c["h"] <= 0.005]
    if gs:
        d = max(abs(c["SSS"] - gs[0]["SSS"]) / gs[0]["SSS"] for c in gs)
        print(f"  h = 5/2.5/1.25 ms (Gauss-Seidel, plant h_max 0.625 ms): max rel. diff. "
              f"of SSS {d:.1e}")


if __name__ == "__main__":
    sys.exit(main())
