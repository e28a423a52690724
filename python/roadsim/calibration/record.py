"""Adds the vehicle record (format version 3) to a table calibrated before the record existed.

`python -m roadsim.calibration.record TABLE --plant MODULE:FACTORY [--plant-arg KEY=VALUE]
[--estimator-param NAME=VALUE] [--fmu FMU]`, with the plant and the parameters of the table's
own calibration command: the record is what `python -m roadsim.calibrate` writes for them
(`table.vehicle_record`), and every other field and value of the file stays as it was. Used once
on the shipped tables (resources/README.md); a new calibration writes the record itself.
"""
from __future__ import annotations

from .table import VERSION, load, vehicle_record, write


def add_vehicle_record(path: str, fmu_parameters: dict, fmu_path: str) -> dict:
    """Writes the `vehicle` record into the table at `path` (as version 3), every other field
    and value unchanged: for a table calibrated before the record existed, with the parameters
    its calibration ran the FMU with (`fmu_parameters`, defaults from `fmu_path`)."""
    t = load(path)
    record = vehicle_record(fmu_path, fmu_parameters)
    out = {}
    for key, value in t.items():
        if key != "vehicle":
            out[key] = VERSION if key == "version" else value
        if key == "plant":
            out["vehicle"] = record
    write(out, path)
    return out


def main(argv=None) -> int:
    """`python -m roadsim.calibration.record TABLE --plant MODULE:FACTORY [--plant-arg K=V]
    [--estimator-param NAME=VALUE] [--fmu FMU]`: add the vehicle record to a calibrated table,
    from the plant's estimator_parameters() and the --estimator-param its calibration used."""
    import argparse

    from ..calibrate import _pairs
    from .protocol import PlantSpec, plant_facts

    ap = argparse.ArgumentParser(prog="python -m roadsim.calibration.record", description=main.__doc__)
    ap.add_argument("table")
    ap.add_argument("--plant", required=True, metavar="MODULE:FACTORY")
    ap.add_argument("--plant-arg", action="append", metavar="KEY=VALUE")
    ap.add_argument("--estimator-param", action="append", metavar="NAME=VALUE")
    ap.add_argument("--fmu", default="dist/RoadAdhesionEstimator.fmu")
    args = ap.parse_args(argv)
    spec = PlantSpec(args.plant, _pairs(args.plant_arg, "--plant-arg"))
    facts = plant_facts(spec.build(), spec)
    params = facts.fmu_parameters(_pairs(args.estimator_param, "--estimator-param"))
    t = add_vehicle_record(args.table, params, args.fmu)
    print(f"{args.table}: vehicle record {t['vehicle']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
