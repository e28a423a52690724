"""Rack-force table calibration for any plant (command line: `python -m roadsim.calibrate`).

- `protocol`: what the sweep needs from a vehicle, and building it in any process (PlantSpec)
- `fmu_plant`: a co-simulation plant FMU behind that protocol (a JSON map of its variables)
- `sweep`: one self-checked (speed, μ) curve
- `checks`: the self-checks on every record
- `run`: all curves, on local processes or a Dask cluster
- `table`: the table file (format version 3: the curves and the vehicle record)
- `report`: results/calibration/<name>/ (report.md, plots, held-state check)
"""
from .protocol import PlantSpec
from .run import MUS, SPEEDS_KMH, calibrate
from .sweep import ANGLES, calibrate_curve

__all__ = ["ANGLES", "MUS", "PlantSpec", "SPEEDS_KMH", "calibrate", "calibrate_curve"]
