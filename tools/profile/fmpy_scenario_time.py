#!/usr/bin/env python3
"""Wall time of one 10 s paper scenario through fmpy, plant included (issue 6 target: < 5 s).

    .venv/bin/python tools/profile/fmpy_scenario_time.py [--fmu dist/RoadAdhesionEstimator.fmu] [--repeats 3]

Runs the paper's S1 manoeuvre (50 km/h, μ = 0.85, `sim` sensors, force-mode plant, AUKF +
rack) cut to 10 s (1 s straight, 6 s at 2.22°, 3 s at 11.11°) with roadsim's co-simulation
driver at a 1 ms communication step, and splits the time: the plant alone on the same
scenario, and the rest (fmpy's setReal/doStep/getReal calls, logging, instantiation).
Prints medians over the repeats, wall time and this process's CPU time (the latter is less
sensitive to other jobs on a shared machine). A measurement, not a test: nothing is asserted.
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import sys
import time

from roadsim import paper
from roadsim.driver import run_scenario
from roadsim.plant import VehiclePlant

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

DURATION = 10.0
STEP = 1e-3


def scenario():
    case = paper.Case("S1", 0.85, "sim", 1, "force")
    return case, dataclasses.replace(paper.scenario(case), duration=DURATION)


def plant_only(sc) -> tuple[float, float]:
    plant = VehiclePlant(mode="force")
    t0, c0 = time.perf_counter(), time.process_time()
    plant.reset(sc, STEP)
    for _ in range(int(round(sc.duration / STEP))):
        plant.sensors()
        plant.step(STEP)
        plant.truth()
    return time.perf_counter() - t0, time.process_time() - c0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu", default=os.path.join(ROOT, "dist", "RoadAdhesionEstimator.fmu"))
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    case, sc = scenario()
    full, full_cpu, plant, plant_cpu = [], [], [], []
    for _ in range(args.repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        res = run_scenario(args.fmu, VehiclePlant(mode="force"), sc, STEP, paper.setup("force", 1))
        full.append(time.perf_counter() - t0)
        full_cpu.append(time.process_time() - c0)
        w, c = plant_only(sc)
        plant.append(w)
        plant_cpu.append(c)
    med = statistics.median
    f, fc, p, pc = med(full), med(full_cpu), med(plant), med(plant_cpu)
    print(f"scenario {case.name} cut to {DURATION:g} s, step {STEP * 1e3:g} ms, {len(res.time)} steps, "
          f"median of {args.repeats}")
    print(f"full co-simulation (fmpy + FMU + plant + logging): wall {f:.2f} s, CPU {fc:.2f} s")
    print(f"  plant alone: wall {p:.2f} s, CPU {pc:.2f} s")
    print(f"  FMU calls through fmpy and the driver: wall {f - p:.2f} s, CPU {fc - pc:.2f} s")
    print(f"  final mu {res.outputs['mu'][-1]:.3f} (truth {res.truth['mu'][-1]:.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
