"""The native runner (drillsim-run) against the fmpy master: a sample of the default study
(sweeps/default.json, including an auto-tuning case, where the driller reacts to
autotune_state) gives the same metrics within 1e-9 relative through both, and the same phase
start times, as do scenario cases with communication-step overrides; the command line writes
CSV with the runner's signals; a bad scenario file is refused with its file, line, column and
the valid keys."""
from __future__ import annotations

import json
import subprocess

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT, fmu_path
from drillsim import sweep as S
from drillsim.runner import RUNNER_BIN, Runner, RunnerError

REL = 1e-9
FLOAT_METRICS = [k for k in S.METRICS if k != "wall_s"]


@pytest.fixture(scope="module")
def fmus():
    return fmu_path("DrillStringPlant"), fmu_path("DrillStringController")


def sample_cases():
    """8 cases spread over the default study, plus its first auto-tuning case and a mode 1
    case with a +30 % J_1 error (the chattering loop)."""
    cases = S.expand(S.load(ROOT / "sweeps" / "default.json"))
    out = S.subsample(cases, 8)
    out.append(next(c for c in cases if c["autotune"] and c["mode"] == 1))
    out.append(next(c for c in cases if c["group"] == "J_1 error" and c["mode"] == 1
                    and c["J_1_error"] == 0.3))
    return out


def same(a: float, b: float) -> bool:
    if np.isnan(a) or np.isnan(b):
        return bool(np.isnan(a) and np.isnan(b))
    if np.isinf(a) or np.isinf(b):
        return a == b
    return abs(a - b) <= REL * max(abs(a), abs(b), 1e-300)


@pytest.mark.parametrize("case", sample_cases(), ids=lambda c: f"{c['group']}-{c['case_id']}")
def test_runner_and_fmpy_master_give_the_same_metrics(case, fmus):
    sc = S.case_scenario(case)
    res_f, starts_f = S.simulate_fmpy(sc, *fmus)
    res_r, starts_r = S.simulate_runner(sc, *fmus)
    assert starts_r.keys() == starts_f.keys()
    assert all(same(starts_r[k], starts_f[k]) for k in starts_f), (starts_r, starts_f)
    assert np.array_equal(res_r.t, res_f.t)
    a = S.case_metrics(case, res_r, starts_r)
    b = S.case_metrics(case, res_f, starts_f)
    assert a.keys() == b.keys() and "SSS" in a
    bad = {k: (a[k], b[k]) for k in a if not same(a[k], b[k])}
    assert not bad, bad
    if case["autotune"]:
        # the reactive driller: he put the bit on bottom when autotune_state asked for it
        assert "bit_on_bottom" in starts_r and starts_r["drill"] > starts_r["bit_on_bottom"]
        assert np.any(res_r["controller.autotune_state"] == 2)


def test_run_case_rows_agree_between_backends(fmus):
    """The sweep's result rows (status, verdict, metrics) through both backends."""
    case = sample_cases()[-1]
    a = S.run_case(case, *fmus, backend="runner")
    b = S.run_case(case, *fmus, backend="fmpy")
    assert a["status"] == b["status"] == "ok"
    assert all(same(a[k], b[k]) for k in FLOAT_METRICS), (a, b)


@pytest.mark.parametrize("sid,label,kw", [
    ("S1", "mode 1 (PI + torque feedback)", {}),
    ("S2", "mode 4, 60 rpm", {"h": 0.02, "record_step": 0.02}),  # h = 4 T, as given
    ("S2", "mode 1, 60 rpm", {"h": 0.00125, "record_step": 0.005, "scheme": "jacobi"}),
])
def test_scenario_runs_agree_between_backends(sid, label, kw):
    """drillsim.scenarios.run_case (make demo, the scenario tests) through the runner and
    through the fmpy master, with the communication-step and scheme overrides."""
    from drillsim import scenarios as Sc

    sc = Sc.load(sid)
    case = next(c for c in Sc.cases(sc) if c["label"] == label)
    a = Sc.run_case(sc, case, backend="runner", **kw)
    b = Sc.run_case(sc, case, backend="fmpy", **kw)
    assert a.starts == b.starts and np.array_equal(a.result.t, b.result.t)
    assert a.metrics.keys() == b.metrics.keys()
    bad = {k: (a.metrics[k], b.metrics[k]) for k in a.metrics if not same(a.metrics[k],
                                                                        b.metrics[k])}
    assert not bad, bad


def test_cli_writes_csv_of_the_runner_signals(tmp_path, fmus):
    sc_path = ROOT / "scenarios" / "S2_drilling.json"
    label = "mode 1, 60 rpm"
    r = subprocess.run([str(RUNNER_BIN), str(sc_path), "--case", label, "--out", str(tmp_path),
                        "--plant-fmu", str(fmus[0]), "--controller-fmu", str(fmus[1])],
                       capture_output=True, text=True, check=True)
    csv = tmp_path / "s2_mode_1_60_rpm.csv"
    assert csv.exists(), r.stdout
    df = pd.read_csv(csv)
    sc = json.loads(sc_path.read_text())
    sc["cases"] = [c for c in sc["cases"] if c["label"] == label]
    with Runner(*fmus) as run:
        ref = run.run(sc)[0]
    assert len(df) == len(ref.result.t) == 7001  # 70 s recorded every 10 ms, both ends
    assert np.array_equal(df["time"].to_numpy(), ref.result.t)
    for k, v in ref.result.signals.items():
        assert np.array_equal(df[k].to_numpy(), v), k  # CSV floats round-trip exactly
    # the physics is there: the bit turns at the 60 rpm the driller asks for
    w2 = df["plant.omega_2"].to_numpy()[df["time"] >= 50.0]
    assert abs(w2.mean() / (2 * np.pi) - 1.0) < 0.05


def test_bad_scenario_file_names_file_line_column_and_keys(tmp_path, fmus):
    sc = json.loads((ROOT / "scenarios" / "S2_drilling.json").read_text())
    sc["comm_stpe"] = 0.005
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(sc, indent=1))
    line = next(i for i, ln in enumerate(p.read_text().splitlines(), 1) if "comm_stpe" in ln)
    r = subprocess.run([str(RUNNER_BIN), str(p), "--out", str(tmp_path)], capture_output=True,
                       text=True)
    assert r.returncode != 0
    assert f"{p}:{line}:" in r.stderr, r.stderr
    assert "unknown field `comm_stpe`" in r.stderr and "`comm_step`" in r.stderr, r.stderr
    # a bad value inside a phase table: the position and what was expected
    sc = json.loads((ROOT / "scenarios" / "S2_drilling.json").read_text())
    sc["operator"]["phases"][0]["WoB"] = "fifteen"
    p.write_text(json.dumps(sc, indent=1))
    r = subprocess.run([str(RUNNER_BIN), str(p)], capture_output=True, text=True)
    assert r.returncode != 0 and "a table:" in r.stderr and f"{p}:" in r.stderr, r.stderr
    # over --serve the same message comes back as an error reply, and the process goes on
    with Runner(*fmus) as run:
        with pytest.raises(RunnerError, match="unknown field `comm_stpe`"):
            run.run({**json.loads((ROOT / "scenarios" / "S2_drilling.json").read_text()),
                     "comm_stpe": 1})
        sc = S.case_scenario(S._resolve("g", {}, {"duration": 2.0, "settled": [1.0, 2.0]}))
        assert len(run.run(sc)[0].result.t) == 201


def test_unknown_variable_is_refused(fmus):
    sc = S.case_scenario(S._resolve("g", {}, {"duration": 1.0, "settled": [0.5, 1.0],
                                              "plant": {"no_such_parameter": 1.0}}))
    with Runner(*fmus) as run:
        with pytest.raises(RunnerError, match="no variable \"no_such_parameter\""):
            run.run(sc)
