"""Shared fixtures: the packaged FMUs (built by `make fmus`) and an fmpy slave whose log
messages are captured."""
from __future__ import annotations

import os
import shutil
import sys
from ctypes import byref
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi1 import calloc, free  # noqa: E402

# where fmu_build writes them: $CARGO_TARGET_DIR/fmu, else target/fmu in the workspace
FMU_DIR = Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target") / "fmu"
PLANT = FMU_DIR / "DrillStringPlant.fmu"
CONTROLLER = FMU_DIR / "DrillStringController.fmu"


def fmu_path(name: str) -> Path:
    p = FMU_DIR / f"{name}.fmu"
    if not p.exists():
        pytest.fail(f"{p} missing: run `make fmus` first")
    return p


class LoggedSlave:
    """An FMU2Slave with a logger that records (status, category, message)."""

    def __init__(self, path: Path, name: str = "inst", logging_on: bool = True, guid=None):
        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages: list[tuple[int, str, str]] = []

        def log(env, instance, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self._log = fmi2CallbackLoggerTYPE(log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._log
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(byref(self.callbacks))
        except Exception:  # pragma: no cover - older fmpy formats itself
            pass
        self.fmu = FMU2Slave(
            guid=guid or self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)

    def vr(self, name: str) -> int:
        return self.vars[name].valueReference

    def text(self) -> str:
        return "\n".join(m for _, _, m in self.messages)

    def init(self, params=None, stop=None):
        self.fmu.setupExperiment(startTime=0.0, stopTime=stop)
        for k, v in (params or {}).items():
            self.set(k, v)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, name, value):
        v = self.vars[name]
        if v.type == "Real":
            self.fmu.setReal([v.valueReference], [value])
        elif v.type == "Integer":
            self.fmu.setInteger([v.valueReference], [value])
        else:
            self.fmu.setBoolean([v.valueReference], [value])

    def get(self, name):
        v = self.vars[name]
        if v.type == "Real":
            return self.fmu.getReal([v.valueReference])[0]
        if v.type == "Integer":
            return self.fmu.getInteger([v.valueReference])[0]
        return self.fmu.getBoolean([v.valueReference])[0]

    def close(self):
        try:
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.dir, ignore_errors=True)


@pytest.fixture(params=["DrillStringPlant", "DrillStringController"])
def any_fmu(request) -> Path:
    return fmu_path(request.param)


@pytest.fixture
def plant_path() -> Path:
    return fmu_path("DrillStringPlant")


@pytest.fixture
def controller_path() -> Path:
    return fmu_path("DrillStringController")
