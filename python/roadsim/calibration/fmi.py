"""A co-simulation FMU instance driven through fmpy's raw ctypes calls.

fmpy's checked wrappers build new ctypes arrays and log on every call; a calibration makes
one SetReal, DoStep and GetReal per millisecond for tens of thousands of steps, so this
class preallocates the buffers once and checks the returned status itself.
"""
from __future__ import annotations

import ctypes
import os
import tempfile

_UNZIPPED: dict = {}


def _unzipped(fmu_path: str):
    from fmpy import extract, read_model_description

    key = (os.path.abspath(fmu_path), os.stat(fmu_path).st_mtime_ns)
    if key not in _UNZIPPED:
        md = read_model_description(key[0])
        _UNZIPPED[key] = (md, extract(key[0], unzipdir=tempfile.mkdtemp(prefix="roadsim-cal-fmu-")))
    return _UNZIPPED[key]


class Channel:
    """Preallocated value references and values for one group of Real variables."""

    def __init__(self, refs):
        self.n = len(refs)
        self.refs = (ctypes.c_uint * self.n)(*refs)
        self.values = (ctypes.c_double * self.n)()


class Slave:
    def __init__(self, fmu_path: str, parameters: dict, instance: str):
        from fmpy.fmi2 import FMU2Slave

        md, unzip = _unzipped(fmu_path)
        self.path = fmu_path
        self.vars = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        for name, value in parameters.items():
            self.set(name, value)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        dll = self.fmu.dll
        self.comp = self.fmu.component
        self._set, self._get, self._step = dll.fmi2SetReal, dll.fmi2GetReal, dll.fmi2DoStep

    def ref(self, name: str) -> int:
        v = self.vars.get(name)
        if v is None:
            raise KeyError(f"{os.path.basename(self.path)} has no variable {name!r}")
        return v.valueReference

    def channel(self, names) -> Channel:
        return Channel([self.ref(n) for n in names])

    def set(self, name: str, value) -> None:
        """Any scalar, typed by the model description (before or after initialisation)."""
        v, vr = self.vars.get(name), [self.ref(name)]
        if v.type == "Real":
            self.fmu.setReal(vr, [float(value)])
        elif v.type in ("Integer", "Enumeration"):
            self.fmu.setInteger(vr, [int(value)])
        elif v.type == "Boolean":
            self.fmu.setBoolean(vr, [bool(value)])
        elif v.type == "String":
            self.fmu.setString(vr, [str(value)])
        else:
            raise TypeError(f"cannot set {name} of type {v.type}")

    def _check(self, status, what: str, t: float):
        if status:
            raise RuntimeError(f"{os.path.basename(self.path)}: {what} returned status {status} "
                               f"at t = {t:.3f} s")

    def put(self, ch: Channel, values, t: float) -> None:
        ch.values[:] = values
        self._check(self._set(self.comp, ch.refs, ch.n, ch.values), "fmi2SetReal", t)

    def take(self, ch: Channel, t: float):
        self._check(self._get(self.comp, ch.refs, ch.n, ch.values), "fmi2GetReal", t)
        return ch.values

    def step(self, t: float, dt: float) -> None:
        self._check(self._step(self.comp, t, dt, 1), "fmi2DoStep", t)

    def close(self) -> None:
        # fmi2FreeInstance without fmpy's dlclose: a pythonfmu FMU's library holds Python state
        # of this interpreter, and unloading it corrupts the heap at exit. The library stays
        # loaded (once per process) until the process ends.
        self.fmu.terminate()
        self.fmu.fmi2FreeInstance(self.comp)
