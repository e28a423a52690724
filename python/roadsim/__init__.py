"""roadsim: a vehicle + steer-by-wire plant, a co-simulation driver for the estimator FMU,
rack-table calibration and the paper's experiments. See docs/experiments.md."""
from .params import PlantParams
from .plant import PlantProtocol, VehiclePlant
from .scenario import DEG, KMH, Ramp, Scenario, Steps, constant
from .sensors import PRESETS, Sensors

__all__ = [
    "PlantParams", "PlantProtocol", "VehiclePlant", "Scenario", "Steps", "Ramp", "constant",
    "DEG", "KMH", "PRESETS", "Sensors",
]
