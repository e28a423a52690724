"""The rack-table file (format version 2, resources/README.md): build, write, read.

Version 2 adds `plant` (the calibrated vehicle) and `maxAngle[speed][mu]`: each curve holds
data for |δ| ≤ maxAngle and null beyond it (the sweep stopped there, or δ_max(v) ended it);
a null maxAngle means no data at all (every sweep of that curve failed its self-checks).
Version 1 files have no such limit (they held the last value flat) and are refused.
"""
from __future__ import annotations

import json

FORMAT = "road-adhesion-rack-table"
VERSION = 2


class TableError(ValueError):
    pass


def build(curves, speeds, mus, angles, plant: str, description: str) -> dict:
    index = {(c.speed, c.mu): c for c in curves}
    force, max_angle = [], []
    for v in speeds:
        force.append([index[(v, mu)].force for mu in mus])
        max_angle.append([index[(v, mu)].max_angle for mu in mus])
    return {
        "format": FORMAT, "version": VERSION, "description": description, "plant": plant,
        "mu": list(mus), "speeds": list(speeds), "angles": [float(a) for a in angles],
        "maxAngle": max_angle, "force": force,
    }


def write(table: dict, path: str) -> None:
    with open(path, "w") as fh:
        json.dump(table, fh, separators=(",", ":"))
        fh.write("\n")


def load(path: str) -> dict:
    """A version-2 table, checked: null exactly beyond each curve's maxAngle."""
    with open(path) as fh:
        t = json.load(fh)
    if t.get("format") != FORMAT:
        raise TableError(f"{path}: not a rack table (format {t.get('format')!r})")
    if t.get("version") != VERSION:
        raise TableError(
            f"{path}: rack table version {t.get('version')} is not supported (this is version "
            f"{VERSION}); version 1 has no per-curve valid angle and held values flat beyond the "
            "sweep: re-calibrate with `python -m roadsim.calibrate --plant ... --out ...`")
    for i, row in enumerate(t["force"]):
        for j, curve in enumerate(row):
            top = t["maxAngle"][i][j]
            for a, f in zip(t["angles"], curve):
                if (f is None) != (top is None or a > top + 1e-12):
                    raise TableError(f"{path}: force[{i}][{j}] at {a:.5f} rad is "
                                     f"{'null' if f is None else f} with maxAngle {top}")
    return t
