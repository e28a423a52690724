#!/usr/bin/env python3
"""CPU time of the Python plant per 1 ms step, the way the co-simulation driver calls it.

    .venv/bin/python tools/profile/plant_step_cost.py [--repeats 5] [--duration 10]

Drives `VehiclePlant` alone (no FMU) through the paper's S1 manoeuvre (50 km/h, μ = 0.85,
`sim` sensors), cut to `--duration` seconds, in both tire modes: per step `sensors()`,
`truth()` and `step()`, as `driver.run_scenario` does. Prints the median over the repeats of
this process's CPU time per step (less sensitive than wall time to other jobs on a shared
machine) and the wall time. The first, untimed run pays any one-off start-up (imports, JIT).
A measurement, not a test: nothing is asserted.
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time

from roadsim import paper
from roadsim.plant import VehiclePlant

STEP = 1e-3


def run(mode: str, duration: float) -> tuple[float, float, int]:
    """(wall s, CPU s, steps) of one plant-only run of S1 cut to `duration`."""
    case = paper.Case("S1", 0.85, "sim", 1, mode)
    sc = dataclasses.replace(paper.scenario(case), duration=duration)
    plant = VehiclePlant(mode=mode)
    n = int(round(sc.duration / STEP))
    t0, c0 = time.perf_counter(), time.process_time()
    plant.reset(sc, STEP)
    for _ in range(n):
        plant.sensors()
        plant.truth()
        plant.step(STEP)
    return time.perf_counter() - t0, time.process_time() - c0, n


def main(argv=None) -> int:
    """Print the median CPU and wall µs per plant step for each tire mode."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run")
    args = ap.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs; "
          f"S1 mu 0.85 sim cut to {args.duration:g} s, step {STEP * 1e3:g} ms, median of {args.repeats}")
    for mode in ("force", "peak"):
        run(mode, 0.05)
        walls, cpus = [], []
        for _ in range(args.repeats):
            w, c, n = run(mode, args.duration)
            walls.append(w / n)
            cpus.append(c / n)
        print(f"{mode:5s}: CPU {statistics.median(cpus) * 1e6:7.1f} us/step, "
              f"wall {statistics.median(walls) * 1e6:7.1f} us/step")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
