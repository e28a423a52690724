"""The calibration's execution paths give the same table: a co-simulation plant FMU against the
same plant in process, and a Dask cluster against local processes."""
import json
import subprocess
import sys

import numpy as np

from roadsim import calibrate as cli
from roadsim.calibration import PlantSpec, calibrate
from roadsim.plants import fmu_export


def test_plant_fmu_calibration_matches_the_in_process_plant(fmu_path, tmp_path):
    # The first plant packaged with pythonfmu and calibrated through `--plant-fmu --map` must
    # give the in-process table: the FMU runs the same plant code and FMI passes doubles
    # unchanged, so the only allowed difference is the file's 1 mN rounding. The FMU side runs
    # as a user would run it, as its own process (which must also exit cleanly).
    plant_fmu, map_path = fmu_export.build(str(tmp_path / "RoadsimPlant.fmu"))
    common = ["--fmu", fmu_path, "--speeds", "30", "--mus", "0.6", "--processes", "1",
              "--report", "none", "--quiet"]
    run = subprocess.run([sys.executable, "-m", "roadsim.calibrate", "--plant-fmu", plant_fmu,
                          "--map", map_path, "--out", str(tmp_path / "fmu.json")] + common,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    cli.main(["--plant", "roadsim.plants.default:make", "--out", str(tmp_path / "py.json")] + common)
    a = json.loads((tmp_path / "fmu.json").read_text())
    b = json.loads((tmp_path / "py.json").read_text())
    assert a["maxAngle"] == b["maxAngle"] and a["maxAngle"][0][0] is not None
    fa = np.array(a["force"][0][0], dtype=float)
    fb = np.array(b["force"][0][0], dtype=float)
    assert np.nanmax(np.abs(fa - fb)) <= 1e-3
    assert a["plant"].startswith("roadsim VehiclePlant as FMU")


def test_a_map_without_an_estimator_input_is_a_clear_error(tmp_path):
    from roadsim.calibration.fmu_plant import FmuPlant

    plant_fmu = tmp_path / "p.fmu"
    plant_fmu.write_bytes(b"")
    m = fmu_export.plant_map("p.fmu", 2.6)
    del m["outputs"]["yawRate"]
    try:
        FmuPlant(str(plant_fmu), m)
    except ValueError as e:
        assert "yawRate" in str(e)
    else:
        raise AssertionError("a map lacking yawRate was accepted")


def test_dask_cluster_gives_the_local_table_bit_for_bit(fmu_path):
    # Sweeps are deterministic (exact sensors, no randomness): where they run must not matter.
    from distributed import LocalCluster

    spec = PlantSpec("roadsim.plants.brush:make")
    grid = dict(speeds_kmh=(30, 60), mus=(0.4,), progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        on_dask, _, _ = calibrate(spec, fmu_path, scheduler=cluster.scheduler_address, **grid)
    local, _, _ = calibrate(spec, fmu_path, processes=2, **grid)
    assert on_dask == local
