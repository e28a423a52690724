"""Co-simulation driver: runs the estimator FMU (fmpy FMU2Slave) against a plant.

    results = run_scenario(fmu_path, plant, scenario, step=1e-3, parameters={})
    results.write_csv("run.csv")

Each communication step k (t_k = k·step):
  1. m = plant.sensors()                 measurements at t_k (FMU input names)
  2. FMU inputs ← m; doStep(t_k, step)   the estimator processes them
  3. log truth(t_k), m, FMU outputs
  4. plant.step(step)                    plant to t_{k+1}, its controllers use m

`plant` is any object implementing `roadsim.plant.PlantProtocol`. `parameters` maps FMU
parameter names to values (Real/Integer/Boolean/String, types taken from the
modelDescription), set before initialisation.
"""
from __future__ import annotations

import csv
import os
import shutil
import tempfile
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from . import model_description
from .sensors import SIGNALS

if TYPE_CHECKING:
    from .plant import PlantProtocol
    from .scenario import Scenario

OUTPUTS_REAL = model_description.outputs(type="Real")
OUTPUTS_INT = model_description.outputs(type="Integer")
OUTPUTS_BOOL = model_description.outputs(type="Boolean")

_EXTRACTED: dict[str, tuple] = {}


@dataclass
class Results:
    """Time series of one run: truth (plant), inputs (what the FMU saw), outputs (FMU)."""

    scenario: str
    step: float
    truth: dict = field(default_factory=dict)
    inputs: dict = field(default_factory=dict)
    outputs: dict = field(default_factory=dict)
    wall_time: float = 0.0

    @property
    def time(self) -> np.ndarray:
        """Sample times [s]."""
        return self.truth["time"]

    def write_csv(self, path: str) -> None:
        """One row per step; columns truth.*, in.*, out.*."""
        cols = ([("truth." + k, v) for k, v in self.truth.items()]
                + [("in." + k, v) for k, v in self.inputs.items()]
                + [("out." + k, v) for k, v in self.outputs.items()])
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow([c for c, _ in cols])
            for row in zip(*[v for _, v in cols]):
                w.writerow([f"{x:.9g}" for x in row])


def _fmu(fmu_path: str):
    """(model description, unzip dir), extracted once per process and FMU file version."""
    from fmpy import extract, read_model_description

    key = os.path.abspath(fmu_path)
    stamp = os.stat(key).st_mtime_ns
    hit = _EXTRACTED.get(key)
    if hit is None or hit[2] != stamp:
        if hit is not None:
            shutil.rmtree(hit[1], ignore_errors=True)
        md = read_model_description(key)
        unzip = extract(key, unzipdir=tempfile.mkdtemp(prefix="roadsim-fmu-"))
        _EXTRACTED[key] = (md, unzip, stamp)
    return _EXTRACTED[key][:2]


class Estimator:
    """A thin, reusable handle on one FMU instance (instantiate → parameters → initialise)."""

    def __init__(self, fmu_path: str, parameters: dict | None = None, instance: str = "estimator",
                 outputs: tuple[Sequence[str], Sequence[str], Sequence[str]] | None = None):
        """`outputs`: the (Real, Integer, Boolean) output names `step` returns; default all of the
        committed interface's."""
        from fmpy.fmi2 import FMU2Slave

        md, unzip = _fmu(fmu_path)
        self.vars = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        for name, value in (parameters or {}).items():
            self.set(name, value)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.vr_in = [self._vr(n) for n in SIGNALS]
        reals, ints, bools = outputs or (OUTPUTS_REAL, OUTPUTS_INT, OUTPUTS_BOOL)
        self.vr_real = [self._vr(n) for n in reals]
        self.vr_int = [self._vr(n) for n in ints]
        self.vr_bool = [self._vr(n) for n in bools]

    def _vr(self, name: str) -> int:
        if name not in self.vars:
            raise KeyError(f"FMU has no variable {name!r}")
        return self.vars[name].valueReference

    def set(self, name: str, value: float | int | bool | str) -> None:
        """Set a variable by name, with the setter of its modelDescription type."""
        v = self.vars.get(name)
        if v is None:
            raise KeyError(f"FMU has no variable {name!r}")
        if v.type == "Real":
            self.fmu.setReal([v.valueReference], [float(value)])
        elif v.type in ("Integer", "Enumeration"):
            self.fmu.setInteger([v.valueReference], [int(value)])
        elif v.type == "Boolean":
            self.fmu.setBoolean([v.valueReference], [bool(value)])
        elif v.type == "String":
            self.fmu.setString([v.valueReference], [str(value)])
        else:
            raise TypeError(f"cannot set {name} of type {v.type}")

    def start_value(self, name: str) -> float:
        """The modelDescription start value of a numeric variable."""
        return float(self.vars[name].start)

    def step(self, t: float, dt: float, inputs: dict) -> tuple:
        """Set the inputs, run doStep, return (reals, ints, bools)."""
        self.fmu.setReal(self.vr_in, [inputs[n] for n in SIGNALS])
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
        return (self.fmu.getReal(self.vr_real), self.fmu.getInteger(self.vr_int),
                self.fmu.getBoolean(self.vr_bool))

    def close(self) -> None:
        """Terminate and free the instance."""
        self.fmu.terminate()
        self.fmu.freeInstance()


def output_row(step_outputs: tuple) -> list[float]:
    """One doStep's (reals, ints, bools) as one row of floats: Integers and Booleans exact."""
    reals, ints, bools = step_outputs
    return list(reals) + [float(i) for i in ints] + [1.0 if b else 0.0 for b in bools]


class Host:
    """The host between a plant sampled every `step` and the FMU stepped every `host_step`.

    `feed` takes the plant's measurements of each sample k (t_k = k·step) in turn. At every
    `host_step / step`-th sample (k = 0, every, 2·every, ...) it sets the FMU inputs and runs
    doStep(t_k, every·step), returning (reals, ints, bools); in between it returns None (the
    host holds the inputs it last handed). `torque="sample"`: `motorTorque` as sampled;
    `"mean"`: the mean of the samples of the interval the sample ends, (k − every, k] (fewer at
    the start), for `motorTorqueIntervalMean`; the other signals are always the sample.
    `run_scenario` and tools/replay feed the FMU through this, so a replay of recorded
    measurements is the run's own feeding.
    """

    def __init__(self, step: float, host_step: float | None = None, torque: str = "sample"):
        if torque not in ("sample", "mean"):
            raise ValueError(f"torque: {torque!r} (sample | mean)")
        self.step = step
        self.every = max(int(round((host_step or step) / step)), 1)
        self.torque = torque
        self._torques: deque[float] = deque(maxlen=self.every)
        self._k = 0

    def feed(self, est: Estimator, meas: dict) -> tuple | None:
        """Hand the next sample's measurements (FMU input names); the FMU's outputs if it stepped."""
        k = self._k
        self._k += 1
        self._torques.append(meas["motorTorque"])
        if k % self.every:
            return None
        sample = meas if self.torque == "sample" else {
            **meas, "motorTorque": sum(self._torques) / len(self._torques)}
        return est.step(k * self.step, self.every * self.step, sample)


def run_scenario(fmu_path: str, plant: PlantProtocol, scenario: Scenario, step: float = 1e-3,
                 parameters: dict | None = None, csv_path: str | None = None,
                 host_step: float | None = None, torque: str = "sample",
                 sensitivities: bool = False) -> Results:
    """Run `scenario` on `plant` with the estimator FMU in the loop; optionally write CSV.

    Returns a `Results` whose truth/inputs/outputs are dicts of numpy arrays, one sample per
    plant step (outputs logged after the doStep that consumed the sample's inputs).
    `host_step` (a multiple of `step`, default `step`): the FMU's communication step. The plant
    still runs at `step`; the FMU sees every `host_step / step`-th measurement, held by the host
    in between, like a slower host (Simulink block rate) on the same car. `torque="mean"`: the
    host hands `motorTorque` as the mean of the plant's samples over the interval the sample
    ends (an average before the FMU, for `motorTorqueIntervalMean`); the other signals stay
    instantaneous samples. The feeding is `Host`'s. `sensitivities`: the truth log also holds
    the plant's `mu_sensitivity()` at each sample (roadsim.information; off by default, it
    costs two more force evaluations per sample).
    """
    import time as _time

    t0 = _time.perf_counter()
    n = int(round(scenario.duration / step))
    # The FMU's own outputs: another build (a baseline) may have fewer or more than ours.
    names = tuple(model_description.outputs(fmu_path, type=t) for t in ("Real", "Integer", "Boolean"))
    host = Host(step, host_step, torque)
    est = Estimator(fmu_path, parameters, outputs=names)
    try:
        plant.reset(scenario, step)
        truth_rows, in_rows, out_rows = [], [], []
        for _ in range(n):
            meas = plant.sensors()
            step_outputs = host.feed(est, meas)
            if step_outputs is not None:
                row = output_row(step_outputs)
            truth = plant.truth()
            if sensitivities:
                truth.update(plant.mu_sensitivity())
            truth_rows.append(truth)
            in_rows.append(meas)
            out_rows.append(row)
            plant.step(step)
    finally:
        est.close()
    res = Results(scenario=scenario.name, step=step)
    res.truth = {k: np.array([r[k] for r in truth_rows], dtype=float) for k in truth_rows[0]}
    res.truth["time"] = np.arange(n) * step  # the sample's own time, not the plant's post-step time
    res.inputs = {k: np.array([r[k] for r in in_rows], dtype=float) for k in SIGNALS}
    out = np.array(out_rows, dtype=float)
    for i, name in enumerate(sum(names, ())):
        res.outputs[name] = out[:, i]
    res.wall_time = _time.perf_counter() - t0
    if csv_path:
        res.write_csv(csv_path)
    return res
