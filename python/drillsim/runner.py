"""The native closed-loop runner (`drillsim-run`, the workspace crate `runner/`) from Python.

`Runner` keeps one `drillsim-run --serve` process with both FMUs imported; each `run` sends
a scenario (the scenarios/*.json format, as a dict) on a line and reads back the recorded
signals of its cases as float64 arrays. The runner connects the FMUs and drives the
operator exactly as `drillsim.master.simulate` with `drillsim.scenarios.Operator` does (the
fmpy master, kept as the independent cross-check; tests/python/test_runner.py compares them),
so its signals go to the same metrics (`drillsim.metrics`).

If the runner process dies (a crash inside an FMU), the call raises `RunnerError` with its
stderr and the next call starts a fresh process.
"""
from __future__ import annotations

import atexit
import json
import os
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional

import numpy as np

from .master import CONTROLLER_FMU, PLANT_FMU, ROOT, Result

# cargo build --release -p drillsim-runner writes it there ($CARGO_TARGET_DIR honoured)
RUNNER_BIN = Path(os.environ.get("DRILLSIM_RUNNER") or
                  Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target") / "release" /
                  "drillsim-run")


class RunnerError(RuntimeError):
    pass


@dataclass
class Run:
    label: str
    result: Result
    starts: Dict[str, float]
    h: float


class Runner:
    """A `drillsim-run --serve` process for one pair of FMUs."""

    def __init__(self, plant_fmu: os.PathLike = PLANT_FMU,
                 controller_fmu: os.PathLike = CONTROLLER_FMU,
                 binary: os.PathLike = RUNNER_BIN):
        self.cmd = [str(binary), "--serve", "--plant-fmu", str(plant_fmu),
                    "--controller-fmu", str(controller_fmu)]
        if not Path(binary).exists():
            raise FileNotFoundError(f"{binary} missing: run `make runner` (cargo build "
                                    "--release -p drillsim-runner)")
        self.proc: Optional[subprocess.Popen] = None
        self._stderr = None

    def _start(self) -> subprocess.Popen:
        if self.proc is None or self.proc.poll() is not None:
            self._stderr = tempfile.TemporaryFile()
            self.proc = subprocess.Popen(self.cmd, stdin=subprocess.PIPE,
                                         stdout=subprocess.PIPE, stderr=self._stderr)
        return self.proc

    def _died(self, what: str) -> RunnerError:
        p = self.proc
        self.proc = None
        if p is not None:
            try:
                rc = p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
                rc = p.wait()
        else:
            rc = None
        err = b""
        if self._stderr is not None:
            self._stderr.seek(0)
            err = self._stderr.read()[-2000:]
        return RunnerError(f"drillsim-run {what} (exit status {rc}): "
                           f"{err.decode(errors='replace').strip()}")

    def run(self, scenario: Mapping[str, Any], comm_step: Optional[float] = None,
            scheme: Optional[str] = None, record_step: Optional[float] = None) -> List[Run]:
        """The runs of every case of `scenario`, in its case order. comm_step, scheme,
        record_step override the scenario's for every case (comm_step used as given, also
        above the controller's T)."""
        p = self._start()
        over = {k: v for k, v in (("comm_step", comm_step), ("scheme", scheme),
                                  ("record_step", record_step)) if v is not None}
        req = {"scenario": scenario, **over} if over else scenario
        line = json.dumps(req, allow_nan=False, separators=(",", ":")) + "\n"
        try:
            p.stdin.write(line.encode())
            p.stdin.flush()
        except (BrokenPipeError, OSError):
            raise self._died("stopped") from None
        head = p.stdout.readline()
        if not head:
            raise self._died("stopped")
        reply = json.loads(head)
        if not reply["ok"]:
            raise RunnerError(reply["error"])
        runs = []
        for r in reply["runs"]:
            cols = len(r["columns"]) + 1
            n = r["rows"] * cols * 8
            buf = p.stdout.read(n)
            if len(buf) != n:
                raise self._died("stopped mid-reply")
            data = np.frombuffer(buf, dtype="<f8").reshape(r["rows"], cols)
            res = Result(data[:, 0].copy(),
                         {name: data[:, i + 1].copy() for i, name in enumerate(r["columns"])})
            runs.append(Run(r["label"], res, dict(r["starts"]), float(r["h"])))
        return runs

    def close(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.stdin.close()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc = None

    def __enter__(self) -> "Runner":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


_SHARED: Dict[tuple, Runner] = {}  # (binary, plant, controller) -> Runner, in this process


def shared(plant_fmu: os.PathLike = PLANT_FMU, controller_fmu: os.PathLike = CONTROLLER_FMU,
           binary: os.PathLike = RUNNER_BIN) -> Runner:
    """The runner of this process for these FMUs (started on first use, kept for the others;
    a Dask worker or a process-pool worker keeps one for all its cases)."""
    key = (str(binary), str(plant_fmu), str(controller_fmu))
    r = _SHARED.get(key)
    if r is None:
        r = _SHARED[key] = Runner(plant_fmu, controller_fmu, binary)
    return r


@atexit.register
def close_shared() -> None:
    while _SHARED:
        _SHARED.popitem()[1].close()
