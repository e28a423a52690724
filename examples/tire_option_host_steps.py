#!/usr/bin/env python3
"""The tire option at host steps of 5 and 20 ms: S1 sim, plant on resources/paper_car.tir,
estimator with the same file and with Dugoff (roadsim.paper set-up; the plant steps at the host
step too).

    python examples/tire_option_host_steps.py --fmu dist/RoadAdhesionEstimator.fmu
"""
from __future__ import annotations

import argparse

from roadsim import paper
from roadsim.driver import run_scenario
from roadsim.metrics import scenario_metrics, valid_violations
from roadsim.params import PlantParams
from roadsim.plant import VehiclePlant


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fmu", default="dist/RoadAdhesionEstimator.fmu")
    ap.add_argument("--steps-ms", default="5,20")
    args = ap.parse_args(argv)
    print("| host step | μ | estimator tire | small rel. | large rel. | valid & > 10 % off |")
    print("|---|---|---|---|---|---|")
    for step in (float(s) * 1e-3 for s in args.steps_ms.split(",")):
        for mu in paper.MUS:
            for tire in ("tir", "dugoff"):
                case = paper.Case("S1", mu, "sim", 1, "force", tire=tire)
                plant = VehiclePlant(PlantParams.from_estimator(tire_file=str(paper.TIR)), mode="force")
                res = run_scenario(args.fmu, plant, paper.scenario(case), step,
                                   paper.setup("force", 1, tire, table=paper.TIR_TABLE))
                m = scenario_metrics(res, paper.segments("S1"))
                print(f"| {step * 1e3:g} ms | {mu} | {tire} | {100 * m['small'].rel_err:.1f} % | "
                      f"{100 * m['large'].rel_err:.1f} % | {valid_violations(res)['violations']} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
