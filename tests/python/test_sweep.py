"""Parameter sweeps on Dask: the 200-case sweep sweeps/ci.json run on a 2-worker
LocalCluster must give exactly the results of the same cases run serially (the FMUs are
deterministic), resume without rerunning stored cases, survive an interruption and a worker
killed mid-sweep with every case stored exactly once."""
from __future__ import annotations

import hashlib
import math
import os
import shutil
import signal
import time

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT, fmu_path
from drillsim import sweep as S

CI_SWEEP = ROOT / "sweeps" / "ci.json"
# columns that must be bit-identical between runs (all but wall time and worker pid)
EXACT = [c for c in S.METRICS if c != "wall_s"] + ["status", "message", "autotune_result"]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """Private copies of the FMUs: another `make fmus` during the test must not mix builds."""
    d = tmp_path_factory.mktemp("fmus")
    out = []
    for name in ("DrillStringPlant", "DrillStringController"):
        p = d / f"{name}.fmu"
        shutil.copyfile(fmu_path(name), p)
        out.append(p)
    return tuple(out)


@pytest.fixture(scope="module")
def cases():
    c = S.expand(S.load(CI_SWEEP))
    assert len(c) == 200
    return c


class Interrupt(Exception):
    pass


@pytest.fixture(scope="module")
def serial(tmp_path_factory, fmus, cases):
    """The reference: all 200 cases serially in this process, interrupted after 60 cases
    (an exception out of the sweep loop, as a Ctrl-C would be) and then resumed."""
    out = tmp_path_factory.mktemp("serial") / "serial.parquet"

    def stop(_client, n):
        if n == 60:
            raise Interrupt

    with pytest.raises(Interrupt):
        S.run_sweep(cases, out, workers=0, plant_fmu=fmus[0], controller_fmu=fmus[1],
                    progress=False, on_batch=stop)
    df = pd.read_parquet(out)
    assert len(df) == 60, "every case completed before the interruption is stored"
    assert list(df.case_id) == [c["case_id"] for c in cases[:60]]
    s = S.run_sweep(cases, out, workers=0, plant_fmu=fmus[0], controller_fmu=fmus[1],
                    progress=False)
    assert (s["skipped"], s["run"], s["stored"]) == (60, 140, 200)
    return pd.read_parquet(out).set_index("case_id").sort_index()


def assert_same(df, ref):
    df = df.set_index("case_id").sort_index()
    assert list(df.index) == list(ref.index)
    for col in EXACT:
        a, b = df[col].to_numpy(), ref[col].to_numpy()
        if a.dtype.kind == "f":
            assert np.array_equal(a, b, equal_nan=True), col
        else:
            assert list(a) == list(b), col


def test_serial_results_are_physical(serial, cases):
    """The reference itself: every case simulated, metrics finite, and the SSS spread shows
    that the sweep covers stick-slip and stick-slip-free cases (not a constant)."""
    assert (serial.status == "ok").all(), serial[serial.status != "ok"][["status", "message"]]
    assert np.isfinite(serial.IAE_omega_1).all() and (serial.m_peak > 0).all()
    assert (serial.stuck_fraction.between(0, 1)).all()
    assert serial.SSS.min() < 0.1 < serial.SSS.max()
    # the verdict per case is drillsim.metrics.stick_slip_free of its settled figures, and
    # the study has both verdicts
    from drillsim import metrics as M

    free = serial.stick_slip_free.to_numpy()
    assert set(np.unique(free)) == {0.0, 1.0}
    assert np.array_equal(free == 1.0, M.stick_slip_free(serial.SSS, serial.speed_error,
                                                         serial.m_1R_p2p))
    assert (serial.SSS[free == 1.0] < 0.1).all() and (serial.m_1R_p2p[free == 1.0] < 20e3).all()
    # the J_1 error really reaches the controller: same plant, different controller J_1
    j = serial[(serial.group == "J_1 error") & (serial.l_dp == 1500.0) & (serial["mode"] == 1)]
    assert j.J_1_error.nunique() == 3 and j.IAE_omega_1.nunique() == 3


def test_dask_equals_serial_and_resumes(tmp_path, fmus, cases, serial):
    out = tmp_path / "dask.parquet"
    s1 = S.run_sweep(cases, out, workers=2, plant_fmu=fmus[0], controller_fmu=fmus[1],
                     progress=False, sample=50)
    assert (s1["run"], s1["stored"]) == (50, 50)
    s2 = S.run_sweep(cases, out, workers=2, plant_fmu=fmus[0], controller_fmu=fmus[1],
                     progress=False)
    assert (s2["skipped"], s2["run"], s2["stored"]) == (50, 150, 200)
    df = pd.read_parquet(out)
    assert df.case_id.is_unique
    assert df.worker_pid.nunique() >= 2, "both workers ran cases"
    assert_same(df, serial)
    print(f"dask 2 workers: {s2['cases_per_s']:.2f} cases/s (150 cases, incl. cluster start)")


def _runner_pids():
    """On a worker: the pids of its drillsim-run processes."""
    from drillsim import runner

    return [r.proc.pid for r in runner._SHARED.values() if r.proc is not None]


def _installed():
    """On a worker: the digests of the files the plugin installed."""
    from drillsim import sweep

    return sorted(sweep._FMU_PATHS)


def _alive(pid: int) -> bool:
    """pid exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/status") as f:
            return not any(ln.startswith("State:") and "Z" in ln.split()[1] for ln in f)
    except FileNotFoundError:
        return False


def test_worker_killed_mid_sweep(tmp_path, fmus, cases, serial):
    """SIGKILL one of the two worker processes while cases are in flight: the nanny restarts
    it, the restarted worker gets the FMUs and the runner again and computes a case as the
    others do, the scheduler recomputes the killed worker's cases, its runner process ends
    with it, and every case is stored exactly once, with the same results."""
    sub = cases
    out = tmp_path / "killed.parquet"
    killed = {}
    digests = tuple(hashlib.sha256(p.read_bytes()).hexdigest() for p in fmus)
    task = (digests, "runner", hashlib.sha256(S.RUNNER_BIN.read_bytes()).hexdigest())

    def kill_one(client, n):
        if n >= 10 and not killed:
            pids = client.run(os.getpid)
            addr, pid = sorted(pids.items())[0]
            runners = client.run(_runner_pids, workers=[addr])[addr]
            files = client.run(_installed, workers=[addr])[addr]
            os.kill(pid, signal.SIGKILL)
            killed.update(addr=addr, pid=pid, at=n, runners=runners, files=files)
            # the nanny restarts it; the plugin installs the files on the newcomer
            deadline = time.monotonic() + 60
            while True:
                ws = client.scheduler_info()["workers"]
                if len(ws) == 2 and addr not in ws:
                    break
                assert time.monotonic() < deadline, "no restarted worker within 60 s"
                time.sleep(0.05)
            installed = client.run(_installed)
            assert all(v == files for v in installed.values()), (installed, files)
            # the restarted worker computes a case as the others do
            (new,) = set(ws) - set(pids)
            f = client.submit(S._run_on_worker, sub[0], *task, workers=[new], pure=False)
            killed["newcomer"] = f.result()

    s = S.run_sweep(sub, out, workers=2, plant_fmu=fmus[0], controller_fmu=fmus[1],
                    progress=False, on_batch=kill_one)
    assert killed and killed["at"] < len(sub) - 10, "the kill happened mid-sweep"
    assert len(killed["files"]) == 3 and killed["runners"], "FMUs + runner, one runner process"
    with pytest.raises(ProcessLookupError):
        os.kill(killed["pid"], 0)
    assert not any(_alive(p) for p in killed["runners"]), "the runner ended with its worker"
    df = pd.read_parquet(out)
    assert len(df) == len(sub) == s["stored"] and df.case_id.is_unique
    assert set(df.case_id) == {c["case_id"] for c in sub}
    new = killed["newcomer"]
    assert new["worker_pid"] != killed["pid"] and new["status"] == "ok", new
    ref = serial.loc[sub[0]["case_id"]]
    assert all(new[k] == ref[k] or (np.isnan(new[k]) and np.isnan(ref[k]))
               for k in EXACT if isinstance(new[k], float)), (new, ref)
    assert (df.backend == "runner").all()
    assert_same(df, serial.loc[sorted(c["case_id"] for c in sub)])


def test_case_identity_and_parameters(cases):
    """Case ids are stable hashes of the parameters: int and float spellings agree, any
    change of a parameter changes the id, random groups are reproducible from the seed."""
    sw = S.load(CI_SWEEP)
    assert [c["case_id"] for c in S.expand(sw)] == [c["case_id"] for c in cases]
    one = {"name": "t", "groups": [{"name": "g", "grid": {"l_dp": [3000], "mode": [1.0]}}]}
    two = {"name": "t", "groups": [{"name": "g", "grid": {"l_dp": [3000.0], "mode": [1]}}]}
    assert S.expand(one)[0]["case_id"] == S.expand(two)[0]["case_id"]
    c = dict(S.expand(one)[0])
    ids = {c["case_id"]}
    for k, v in [("l_dp", 3001.0), ("J_1_error", 0.1), ("T", 0.01), ("autotune", True),
                 ("duration", 41.0), ("group", "h")]:
        d = {**c, k: v}
        d.pop("case_id")
        ids.add(S.case_id(d))
    assert len(ids) == 7
    # the mapping of case keys onto the two FMUs
    case = S._resolve("g", {}, {"l_dp": 4000, "l_dp_ctrl": 1000, "J_1_error": -0.3,
                                "friction_ratio": 0.5, "mu_s": 0.9, "T_sigma": 0.02})
    plant, ctrl = S.fmu_params(case)
    assert (plant["l_dp"], ctrl["l_dp"]) == (4000.0, 1000.0)
    assert math.isclose(ctrl["J_1"], 0.7 * plant["J_1"])
    assert math.isclose(plant["mu_c"], 0.45) and plant["T_sigma"] == ctrl["T_sigma"] == 0.02


def test_autotune_case_is_marked_when_not_done(fmus):
    """An auto-tuning case whose procedure cannot finish within its budget is marked as
    such and carries no metrics (never reported as a tuned result)."""
    case = S._resolve("g", {}, {"autotune": True, "autotune_budget": 6.0, "duration": 4.0,
                                "l_dp_ctrl": 1000.0, "settled": [2.0, 4.0]})
    row = S.run_case(case, *fmus)
    assert row["autotune_result"] in ("unfinished", "never started", "failed"), row
    assert row["status"] != "ok"
    if row["status"].startswith("no drilling phase"):
        assert math.isnan(row["SSS"])


def test_store_loses_no_completed_case(tmp_path):
    """Completed cases are journalled at once: a writer killed before its next Parquet
    rewrite (no close) loses none, a torn journal line and a stale temporary file from a
    crash are ignored, and no case id is ever stored twice."""
    out = tmp_path / "r.parquet"
    row = {"case_id": "a", "x": 1.0, "plant_fmu_sha256": "p", "controller_fmu_sha256": "c"}
    st = S.ResultStore(out, compact_s=1e9)
    assert st.add([row, {**row, "case_id": "b", "x": float("inf")}]) == 2
    st.flush()
    assert st.add([{**row, "case_id": "c"}, row]) == 1  # journalled only, then "killed"
    with open(st.journal, "a") as f:
        f.write('{"case_id": "d", "x"')  # torn line
    (tmp_path / ".r.parquet.999.tmp").write_bytes(b"garbage from a crash")
    st2 = S.ResultStore(out)
    assert st2.done == {"a", "b", "c"} and not st2.journal.exists()
    assert st2.add([row]) == 0
    df = pd.read_parquet(out)
    assert sorted(df.case_id) == ["a", "b", "c"] and np.isinf(df.x[df.case_id == "b"]).all()
