"""The rack-table file (format version 3, resources/README.md): build, write, read.

Version 2 added `plant` (the calibrated vehicle) and `maxAngle[speed][mu]`: each curve holds
data for |δ| ≤ maxAngle and null beyond it (the sweep stopped there, or δ_max(v) ended it);
a null maxAngle means no data at all (every sweep of that curve failed its self-checks).
Version 1 files have no such limit (they held the last value flat) and are refused.
Version 3 adds `vehicle`: the estimator parameters the table was calibrated with, which the FMU
compares with its own at initialization (docs/method.md#table-vehicle-record). Version 2 files
(no record) stay readable.
"""
from __future__ import annotations

import json

from ..model_description import parameter_defaults

FORMAT = "road-adhesion-rack-table"
VERSION = 3
READABLE = (2, VERSION)
# The estimator parameters that describe the vehicle as the rack path sees it. The table's force
# is the steady-cornering rack force of a car: its front-axle load and load transfer (mass, CG
# position and height, track width), its steering ratio (rackToWheelRatio: δ ↔ rack travel,
# the arm from tire moments to rack force), all seen through the ESO's actuator model (the
# seven Table 1 parameters) that turns motor torque and positions into that force. Left out:
# wheelRadius, yawInertia, gravity (no term of the steady cornering force or of the ESO) and the
# tire parameters (the AUKF's tire model, not an identification of the tire; a tire change is
# the runtime table monitor's to find).
VEHICLE_PARAMETERS = (
    "vehicleMass", "cgToFrontAxle", "cgToRearAxle", "cgHeight", "trackWidth", "rackToWheelRatio",
    "motorInertia", "motorDamping", "shaftStiffness", "gearboxRatio", "pinionRadius", "rackMass",
    "rackDamping",
)


class TableError(ValueError):
    pass


def vehicle_record(fmu_path: str, fmu_parameters: dict) -> dict:
    """The `vehicle` record: each of VEHICLE_PARAMETERS as the calibration ran the estimator FMU
    at `fmu_path`, i.e. `fmu_parameters` where it sets one, else the FMU's default."""
    defaults = parameter_defaults(fmu_path)
    return {name: float(fmu_parameters.get(name, defaults[name])) for name in VEHICLE_PARAMETERS}


def build(curves, speeds, mus, angles, plant: str, description: str, vehicle: dict) -> dict:
    index = {(c.speed, c.mu): c for c in curves}
    force, max_angle = [], []
    for v in speeds:
        force.append([index[(v, mu)].force for mu in mus])
        max_angle.append([index[(v, mu)].max_angle for mu in mus])
    return {
        "format": FORMAT, "version": VERSION, "description": description, "plant": plant,
        "vehicle": dict(vehicle), "mu": list(mus), "speeds": list(speeds),
        "angles": [float(a) for a in angles], "maxAngle": max_angle, "force": force,
    }


def write(table: dict, path: str) -> None:
    with open(path, "w") as fh:
        json.dump(table, fh, separators=(",", ":"))
        fh.write("\n")


def load(path: str) -> dict:
    """A version-2 or -3 table, checked: null exactly beyond each curve's maxAngle."""
    with open(path) as fh:
        t = json.load(fh)
    if t.get("format") != FORMAT:
        raise TableError(f"{path}: not a rack table (format {t.get('format')!r})")
    if t.get("version") not in READABLE:
        raise TableError(
            f"{path}: rack table version {t.get('version')} is not supported (this reads versions "
            f"{READABLE[0]} to {VERSION}); version 1 has no per-curve valid angle and held values flat "
            "beyond the sweep: re-calibrate with `python -m roadsim.calibrate --plant ... --out ...`")
    if "vehicle" in t and t["version"] < 3:
        raise TableError(f"{path}: a vehicle record needs format version 3, the file says {t['version']}")
    for i, row in enumerate(t["force"]):
        for j, curve in enumerate(row):
            top = t["maxAngle"][i][j]
            for a, f in zip(t["angles"], curve):
                if (f is None) != (top is None or a > top + 1e-12):
                    raise TableError(f"{path}: force[{i}][{j}] at {a:.5f} rad is "
                                     f"{'null' if f is None else f} with maxAngle {top}")
    return t

