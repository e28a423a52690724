"""A co-simulation plant FMU (Simulink, CarSim, Modelica, pythonfmu exports) behind the
calibration protocol, configured by a JSON map of its variables:

    {
      "name": "my car (CarSim export 2026-03)",          names the table; default: the file name
      "wheelbase": 2.7,                                    [m] required (or --wheelbase)
      "inputs": {
        "steering": "delta_cmd",                          front-wheel angle command
        "speed": "v_set",                                  speed set-point
        "mu": "mu_road"                                    road μ, if the FMU has such an input
      },
      "muParameter": "mu0",                                or: μ as a parameter (set before init)
      "outputs": {                                         all 13 estimator inputs
        "frontWheelAngle": "steer.delta", ...,
        "motorTorque": {"name": "sbw.Tm", "scale": 1.0, "offset": 0.0}
      },
      "parameters": {"tireMode": "peak"},                  set before initialisation
      "speedHold": "speedBandwidth",                       optional: parameter for `hold_speed`
      "estimatorParameters": {"vehicleMass": 1500.0, ...}  optional: this vehicle's numbers
    }

Any input or output may be a name or {"name", "scale", "offset"} (SI value = scale · FMU value
+ offset for outputs; FMU value = (SI value − offset) / scale for inputs). With neither
"inputs.mu" nor "muParameter", the plant's road is whatever it is configured to: calibrate one
μ at a time (`--mus` with one value, the plant set to it).
"""
from __future__ import annotations

import os

from ..sensors import SIGNALS
from .fmi import Slave


def _spec(entry, where: str):
    if isinstance(entry, str):
        return entry, 1.0, 0.0
    if isinstance(entry, dict) and isinstance(entry.get("name"), str):
        scale = float(entry.get("scale", 1.0))
        if scale == 0.0:
            raise ValueError(f"map {where}: scale 0")
        return entry["name"], scale, float(entry.get("offset", 0.0))
    raise ValueError(f"map {where}: want a variable name or {{\"name\", \"scale\", \"offset\"}}, got {entry!r}")


class FmuPlant:
    def __init__(self, fmu_path: str, map: dict):
        if not os.path.isfile(fmu_path):
            raise FileNotFoundError(f"plant FMU {fmu_path} not found")
        self.path = fmu_path
        self.map = map
        self.name = map.get("name") or os.path.basename(fmu_path)
        if "wheelbase" in map:
            self.wheelbase = float(map["wheelbase"])
        inputs = map.get("inputs", {})
        for key in ("steering", "speed"):
            if key not in inputs:
                raise ValueError(f"map inputs lack {key!r} (the plant's {key} command)")
        self._in = [_spec(inputs["steering"], "inputs.steering"), _spec(inputs["speed"], "inputs.speed")]
        if "mu" in inputs:
            self._in.append(_spec(inputs["mu"], "inputs.mu"))
        outputs = map.get("outputs", {})
        missing = [s for s in SIGNALS if s not in outputs]
        if missing:
            raise ValueError(f"map outputs lack {', '.join(missing)}")
        self._out = [_spec(outputs[s], f"outputs.{s}") for s in SIGNALS]
        self._bandwidth = None
        self.fmu = None

    # --- optional capabilities, present when the map provides them ---
    def hold_speed(self, bandwidth: float) -> None:
        self._bandwidth = float(bandwidth)

    def estimator_parameters(self) -> dict:
        return dict(self.map.get("estimatorParameters", {}))

    def __getattribute__(self, name):
        # The capability exists only if the map names its parameter (protocol: optional).
        if name == "hold_speed" and "speedHold" not in object.__getattribute__(self, "map"):
            raise AttributeError(name)
        return object.__getattribute__(self, name)

    # --- driver protocol ---
    def reset(self, scenario, dt: float = 1e-3) -> None:
        if self.fmu is not None:
            self.fmu.close()
        self.sc, self.t = scenario, 0.0
        params = dict(self.map.get("parameters", {}))
        if self._bandwidth is not None:
            params[self.map["speedHold"]] = self._bandwidth
        if "muParameter" in self.map:
            params[self.map["muParameter"]] = float(scenario.mu(0.0))
        # Inputs at time 0 are start values too: set them before initialisation.
        self.fmu = _PlantSlave(self.path, params, self._in, self._commands(0.0))
        self.outputs = self.fmu.channel([n for n, _, _ in self._out])

    def _commands(self, t: float):
        sc = self.sc
        si = [sc.delta(t), sc.speed]
        if len(self._in) == 3:
            si.append(float(sc.mu(t)))
        return [(v - off) / scale for v, (_, scale, off) in zip(si, self._in)]

    def sensors(self) -> dict:
        raw = self.fmu.take(self.outputs, self.t)
        return {s: scale * raw[i] + off for i, (s, (_, scale, off)) in enumerate(zip(SIGNALS, self._out))}

    def step(self, dt: float) -> None:
        self.fmu.put(self.fmu.commands, self._commands(self.t), self.t)
        self.fmu.step(self.t, dt)
        self.t += dt

    def truth(self) -> dict:
        return {"time": self.t, "mu": float(self.sc.mu(self.t))}

    def close(self) -> None:
        if self.fmu is not None:
            self.fmu.close()
            self.fmu = None


class _PlantSlave(Slave):
    """The plant instance, with its command inputs' start values set before initialisation."""

    def __init__(self, path, params, inputs, start):
        names = [n for n, _, _ in inputs]
        super().__init__(path, {**params, **dict(zip(names, start))}, "plant")
        self.commands = self.channel(names)
