"""An fmpy FMU2Slave co-simulation master that connects the two FMUs by variable NAME.

Value references and types are read from each FMU's modelDescription; nothing is hard-coded.
The connection list is data (CONNECTIONS) so that other masters (SSP, OSP) can be generated
from the same list.
"""
from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, Iterable, List, Mapping, Optional

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = Path(__file__).resolve().parents[2]
# where fmu_build writes them: $CARGO_TARGET_DIR/fmu, else target/fmu in the workspace
FMU_DIR = Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target") / "fmu"
PLANT_FMU = FMU_DIR / "DrillStringPlant.fmu"
CONTROLLER_FMU = FMU_DIR / "DrillStringController.fmu"

# (from instance, from variable) -> (to instance, to variable)
CONNECTIONS = [
    (("controller", "m_1R"), ("plant", "m_1R")),
    (("plant", "omega_1"), ("controller", "omega_1")),
    (("plant", "m_1"), ("controller", "m_1")),
]


class Slave:
    """One FMU instance with name-based access."""

    def __init__(self, fmu_path: os.PathLike, instance_name: str, callbacks=None):
        """callbacks: an fmpy fmi2CallbackFunctions (to capture the FMU's log), or None."""
        self.path = Path(fmu_path)
        self.md = read_model_description(str(self.path))
        self.unzipdir = extract(str(self.path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        kwargs = dict(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.fmu = FMU2Slave(**kwargs)
        self.fmu.instantiate(loggingOn=callbacks is not None, callbacks=callbacks)

    def _vr(self, name: str):
        try:
            v = self.vars[name]
        except KeyError:
            raise KeyError(f"{self.md.modelName} has no variable {name!r}") from None
        return v.valueReference, v.type

    def set(self, name: str, value) -> None:
        vr, ty = self._vr(name)
        if ty == "Real":
            self.fmu.setReal([vr], [float(value)])
        elif ty == "Integer":
            self.fmu.setInteger([vr], [int(value)])
        elif ty == "Boolean":
            self.fmu.setBoolean([vr], [bool(value)])
        else:
            raise TypeError(f"{name}: unsupported type {ty}")

    def get(self, name: str):
        vr, ty = self._vr(name)
        if ty == "Real":
            return self.fmu.getReal([vr])[0]
        if ty == "Integer":
            return self.fmu.getInteger([vr])[0]
        if ty == "Boolean":
            return bool(self.fmu.getBoolean([vr])[0])
        raise TypeError(f"{name}: unsupported type {ty}")

    def get_many(self, names: Iterable[str]) -> List[float]:
        return [float(self.get(n)) for n in names]

    def close(self) -> None:
        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()
        shutil.rmtree(self.unzipdir, ignore_errors=True)


# Operator inputs: name -> (instance, variable)
OPERATOR_INPUTS = {
    "omega_R_op": ("controller", "omega_R_op"),
    "M_max_op": ("controller", "M_max_op"),
    "autotune": ("controller", "autotune"),
    "bit_on_bottom": ("controller", "bit_on_bottom"),
    "WoB": ("plant", "WoB"),
}

# Operator inputs that the controller reads as well: the driller's weight reading, for the
# controller's weight-on-bit feedforward (docs/design.md §11.6)
OPERATOR_INPUTS_ALSO = {"WoB": ("controller", "WoB")}


@dataclass
class Result:
    t: np.ndarray
    signals: Dict[str, np.ndarray]

    def __getitem__(self, key: str) -> np.ndarray:
        return self.signals[key]

    def to_csv(self, path: os.PathLike) -> None:
        names = list(self.signals)
        data = np.column_stack([self.t] + [self.signals[n] for n in names])
        np.savetxt(path, data, delimiter=",", header=",".join(["time"] + names), comments="",
                   fmt="%.10g")


DEFAULT_RECORD = [
    "plant.omega_1", "plant.omega_2", "plant.m", "plant.m_1", "plant.m_f2", "plant.P_1",
    "plant.delta_alpha", "plant.theta_1", "plant.bit_stuck",
    "controller.m_1R", "controller.m_hat", "controller.omega_R", "controller.M_max",
    "controller.backspin_state", "controller.autotune_state",
    "controller.Omega_01_hat", "controller.Omega_02_hat",
]


def simulate(
    operator: Callable[[float], Mapping[str, float]],
    t_end: float,
    h: float = 0.005,
    plant_params: Optional[Mapping[str, float]] = None,
    controller_params: Optional[Mapping[str, float]] = None,
    record: Iterable[str] = DEFAULT_RECORD,
    record_every: int = 1,
    plant_fmu: os.PathLike = PLANT_FMU,
    controller_fmu: os.PathLike = CONTROLLER_FMU,
    scheme: str = "jacobi",
    feedback: Iterable[str] = (),
) -> Result:
    """Closed loop: at each communication point read outputs, pass them along CONNECTIONS and
    the operator's inputs, then step both FMUs by h.

    scheme "jacobi" (default): both FMUs step from the values exchanged at t, so the
    controller's command reaches the plant one communication step later.
    scheme "gauss-seidel": the controller steps first and the plant then steps with the
    controller's fresh output; for h <= T (T a multiple of h) the plant then sees the exact
    zero-order hold of the controller's samples at k T, the sampled-data loop the controller's
    estimator models, independent of h.
    feedback: if given ("inst.var" names), the operator is called as operator(t, values)
    with those outputs at t, so that it can react to the FMUs (e.g. to autotune_state)."""
    feedback = list(feedback)
    if scheme not in ("jacobi", "gauss-seidel"):
        raise ValueError(f"unknown scheme {scheme!r}")
    slaves = {
        "plant": Slave(plant_fmu, "plant"),
        "controller": Slave(controller_fmu, "controller"),
    }
    record = list(record)
    try:
        for s in slaves.values():
            s.fmu.setupExperiment(startTime=0.0, stopTime=t_end + 10 * h)
        for name, value in (plant_params or {}).items():
            slaves["plant"].set(name, value)
        for name, value in (controller_params or {}).items():
            slaves["controller"].set(name, value)
        for s in slaves.values():
            s.fmu.enterInitializationMode()

        def exchange(t: float) -> None:
            if feedback:
                fb = {f: slaves[f.split(".")[0]].get(f.split(".", 1)[1]) for f in feedback}
                inputs = operator(t, fb)
            else:
                inputs = operator(t)
            for name, value in inputs.items():
                inst, var = OPERATOR_INPUTS[name]
                slaves[inst].set(var, value)
                if name in OPERATOR_INPUTS_ALSO:
                    inst, var = OPERATOR_INPUTS_ALSO[name]
                    slaves[inst].set(var, value)
            values = [slaves[a].get(av) for (a, av), _ in CONNECTIONS]
            for ((_, _), (b, bv)), v in zip(CONNECTIONS, values):
                slaves[b].set(bv, v)

        exchange(0.0)
        for s in slaves.values():
            s.fmu.exitInitializationMode()
        n = int(round(t_end / h))
        ts, rows = [], []
        for k in range(n + 1):
            t = k * h
            exchange(t)
            if k % record_every == 0:
                ts.append(t)
                rows.append([float(slaves[r.split(".")[0]].get(r.split(".", 1)[1])) for r in record])
            if k == n:
                break
            if scheme == "jacobi":
                for s in slaves.values():
                    s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            else:
                slaves["controller"].fmu.doStep(currentCommunicationPoint=t,
                                                communicationStepSize=h)
                for (a, av), (b, bv) in CONNECTIONS:
                    if a == "controller":
                        slaves[b].set(bv, slaves[a].get(av))
                slaves["plant"].fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        data = np.array(rows)
        return Result(np.array(ts), {r: data[:, i] for i, r in enumerate(record)})
    finally:
        for s in slaves.values():
            s.close()
