"""The full calibration: every (speed, μ) curve, on local processes or a Dask cluster."""
from __future__ import annotations

import os
import time

from ..scenario import KMH
from . import table
from .protocol import PlantSpec, plant_facts
from .sweep import ANGLES, BAND, SLOW, SMOOTH, SPEED_BANDWIDTH, SWEEP_TIME, calibrate_curve

SPEEDS_KMH = tuple(range(0, 125, 5))
MUS = (0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)


def _task(args):
    spec, fmu_path, speed, mu, wheelbase, est_params = args
    return calibrate_curve(spec, fmu_path, speed, mu, wheelbase, est_params)


def execute(func, tasks, processes: int, scheduler: str | None, ordered: bool = False):
    """func(task) for every task, yielded as they complete (in order if `ordered`): on the Dask
    scheduler at `scheduler`, else on `processes` local worker processes."""
    if scheduler:
        from distributed import Client, as_completed

        with Client(scheduler) as client:
            futures = client.map(func, tasks, pure=False)
            for fut in (futures if ordered else as_completed(futures)):
                yield fut.result()
        return
    if processes <= 1 or len(tasks) <= 1:
        for t in tasks:
            yield func(t)
        return
    from multiprocessing import get_context

    # spawn: a worker builds its plant from the PlantSpec alone (no state inherited by fork)
    with get_context("spawn").Pool(min(processes, len(tasks))) as pool:
        yield from (pool.imap if ordered else pool.imap_unordered)(func, tasks)


def calibrate(spec: PlantSpec, fmu_path: str, speeds_kmh=SPEEDS_KMH, mus=MUS, processes: int = 2,
              scheduler: str | None = None, wheelbase: float | None = None,
              est_params: dict | None = None, progress: bool = True):
    """(table dict in format version 3, list of Curve) for the plant built by `spec`."""
    from tqdm import tqdm

    facts = plant_facts(spec.build(), spec, wheelbase)
    fmu_path = os.path.abspath(fmu_path)
    speeds = [round(v * KMH, 6) for v in speeds_kmh]
    tasks = [(spec, fmu_path, v, mu, wheelbase, est_params) for v in speeds for mu in mus]
    t0 = time.time()
    curves = []
    for c in tqdm(execute(_task, tasks, processes, scheduler), total=len(tasks), disable=not progress,
                  desc=f"calibrate {facts.name}"):
        curves.append(c)
    curves.sort(key=lambda c: (c.speed, c.mu))
    hold = (f"speed held at {SPEED_BANDWIDTH:g}/s" if facts.speed_hold
            else "the plant's own speed loop (no hold_speed)")
    description = (
        f"plant {facts.name}: ESO rackForce of the estimator FMU vs delta, self-checked slow sweep "
        f"up and down to min(15 deg, 2g*L/v^2) (L = {facts.wheelbase:g} m) in {SWEEP_TIME:g} s, "
        f"{SLOW:g}x slower where v^2*delta/L is in {BAND[0]:g}-{BAND[1]:g} mu*g, {hold}, "
        f"branches smoothed over {SMOOTH:g} s and averaged; null beyond each curve's maxAngle; "
        f"`python -m roadsim.calibrate --plant {spec.factory}`")
    vehicle = table.vehicle_record(fmu_path, facts.fmu_parameters(est_params))
    tab = table.build(curves, speeds, mus, ANGLES, facts.name, description, vehicle)
    return tab, curves, time.time() - t0
