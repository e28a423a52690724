"""What the calibration sweep needs from a vehicle, and how it builds one in any process.

A calibration plant is an object with the co-simulation driver's four methods
(`roadsim.plant.PlantProtocol`):

    reset(scenario, dt)   initial state at time 0 for `scenario`; the sweep passes
                          scenario.preset = "none" (exact sensors: honour it if the plant
                          has sensor models) and a constant scenario.speed and mu(t)
    sensors() -> dict     the 13 estimator inputs now (roadsim.sensors.SIGNALS, SI units)
    step(dt)              advance by dt; the steering command is scenario.delta(t) and the
                          speed set-point scenario.speed
    truth() -> dict       anything to log ({} is fine)

and these optional capabilities, each with its fallback:

    name: str                        names the plant in the table; fallback: the factory string
    wheelbase: float                 [m] sets the sweep's angle range δ_max(v) = 2 g L / v²;
                                     fallback: `--wheelbase`; neither is an error
    hold_speed(bandwidth) -> None    stiffen the speed loop to `bandwidth` [1/s] for the sweep
                                     (a dynamometer-like hold); fallback: the plant's own loop,
                                     and the speed self-check truncates any sweep that drifts
    estimator_parameters() -> dict   FMU parameters describing this vehicle (mass, geometry,
                                     the SbW actuator, rackToWheelRatio) for the estimator's
                                     observer; fallback: the FMU's defaults plus `--estimator-param`

Workers build the plant from a `PlantSpec` (an importable "module:factory" plus keyword
arguments), so nothing depends on module globals or on how worker processes start.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field

from ..sensors import SIGNALS

REQUIRED = ("reset", "sensors", "step", "truth")


@dataclass(frozen=True)
class PlantSpec:
    """How to build the plant: `factory` is "module:callable" (called with `kwargs`), or
    "fmu:PATH" with `kwargs = {"map": MAP}` for a co-simulation plant FMU."""

    factory: str
    kwargs: dict = field(default_factory=dict)

    def build(self):
        if self.factory.startswith("fmu:"):
            from .fmu_plant import FmuPlant

            return FmuPlant(self.factory[4:], **self.kwargs)
        module, sep, attr = self.factory.partition(":")
        if not sep or not module or not attr:
            raise ValueError(f"--plant wants MODULE:FACTORY, got {self.factory!r}")
        obj = importlib.import_module(module)
        for part in attr.split("."):
            obj = getattr(obj, part)
        plant = obj(**self.kwargs)
        missing = [m for m in REQUIRED if not callable(getattr(plant, m, None))]
        if missing:
            raise TypeError(f"plant from {self.factory} lacks {', '.join(missing)} "
                            "(see roadsim.calibration.protocol)")
        return plant


@dataclass(frozen=True)
class PlantFacts:
    """What the sweep learned about the plant through its capabilities (or the fallbacks)."""

    name: str
    wheelbase: float
    speed_hold: bool
    estimator_parameters: dict

    def fmu_parameters(self, est_params: dict | None = None) -> dict:
        """The estimator FMU parameters the calibration sets: the plant's, then `--estimator-param`."""
        return {**self.estimator_parameters, **(est_params or {})}


def plant_facts(plant, spec: PlantSpec, wheelbase: float | None = None) -> PlantFacts:
    name = getattr(plant, "name", None) or spec.factory
    if wheelbase is None:
        wheelbase = getattr(plant, "wheelbase", None)
    if wheelbase is None:
        raise ValueError(f"plant {name} has no `wheelbase` capability: pass --wheelbase METRES")
    wheelbase = float(wheelbase)
    if not 0.5 <= wheelbase <= 20.0:
        raise ValueError(f"wheelbase {wheelbase} m is outside 0.5–20 m")
    est = getattr(plant, "estimator_parameters", None)
    return PlantFacts(name=str(name), wheelbase=wheelbase,
                      speed_hold=callable(getattr(plant, "hold_speed", None)),
                      estimator_parameters=dict(est()) if callable(est) else {})


def check_sensors(meas: dict, name: str) -> None:
    """The first sample must carry every estimator input (a clear error, not a KeyError later)."""
    missing = [s for s in SIGNALS if s not in meas]
    if missing:
        raise ValueError(f"plant {name}: sensors() lacks {', '.join(missing)}")
