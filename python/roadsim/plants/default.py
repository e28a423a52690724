"""The first plant (`roadsim.plant.VehiclePlant`) with the calibration capabilities.

`make(mode="peak", tire_file=None)` is the `--plant` factory; `mode` is the plant's tire μ
scaling (`peak` physical, `force` CarSim-like; see roadsim.tire), `tire_file` a `.tir` the
plant's tires are read from (roadsim.tir). The plant itself is unchanged:
this wrapper names it, gives its wheelbase, and rebuilds it with a stiffer speed loop
for `hold_speed`.
"""
from __future__ import annotations

import os
from dataclasses import replace

from ..params import PlantParams
from ..plant import VehiclePlant


class DefaultPlant:
    def __init__(self, mode: str = "peak", params: PlantParams | None = None):
        self.mode = mode
        self.plant = VehiclePlant(params or PlantParams.from_estimator(), mode=mode)
        tir = self.plant.p.tire_file
        self.name = (f"roadsim.plant.VehiclePlant (Magic-Formula tire{' on ' + os.path.basename(tir) if tir else ''}, "
                     f"mode '{mode}')")
        self.reset = self.plant.reset
        self.sensors = self.plant.sensors
        self.step = self.plant.step
        self.truth = self.plant.truth
        self.mu_sensitivity = self.plant.mu_sensitivity

    @property
    def wheelbase(self) -> float:
        return self.plant.p.wheelbase

    def hold_speed(self, bandwidth: float) -> None:
        """A critically damped PI at `bandwidth` [1/s] (the loop's gains are per unit m·R)."""
        p = replace(self.plant.p, speed_kp=2.0 * bandwidth, speed_ki=bandwidth * bandwidth)
        self.__init__(self.mode, p)

    def estimator_parameters(self) -> dict:
        return {}  # the estimator's defaults are this plant's numbers (one source: params.rs)


def make(mode: str = "peak", tire_file: str | None = None) -> DefaultPlant:
    return DefaultPlant(mode, PlantParams.from_estimator(tire_file=tire_file) if tire_file else None)
