#!/usr/bin/env python3
"""Replay recorded plant inputs through two FMUs and compare every output bit.

    # once: run the plant of every paper case, store the 13 FMU inputs at every 1 ms sample
    python tools/replay/replay.py record --out target/replay
    # compare two builds (e.g. before and after a refactor) at a host step of 1 ms
    python tools/replay/replay.py compare --fmu-a old.fmu --fmu-b dist/RoadAdhesionEstimator.fmu \
        --recordings target/replay --step 0.001

The plant does not read the estimator's outputs, so a recording made once drives any build.
A case is replayed with the parameters `roadsim.paper.setup` gives it. At a communication
step h the inputs are the recorded sample at each communication point (a host that samples
and holds them); h must be a whole number of recording samples. Every output both FMUs have
is compared (those only one has are named), Reals as their 64-bit pattern, Integers and
Booleans exactly; `compare` exits 1 on any
difference and prints, per case, the steps compared, the first differing step and the
largest difference of each Real output.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from roadsim import model_description, paper
from roadsim.driver import OUTPUTS_BOOL, OUTPUTS_INT, OUTPUTS_REAL, Estimator
from roadsim.params import PlantParams
from roadsim.plant import VehiclePlant
from roadsim.sensors import SIGNALS

ROOT = Path(__file__).resolve().parents[2]

RECORD_STEP = 1e-3


def record_case(case: paper.Case, duration: float | None = None) -> np.ndarray:
    """The FMU inputs of one case, shape (samples, 13) in `SIGNALS` order, at RECORD_STEP."""
    scenario = paper.scenario(case)
    plant = VehiclePlant(PlantParams.from_estimator(tire_shape=case.tire_shape), mode=case.mode)
    plant.reset(scenario, RECORD_STEP)
    n = int(round((duration or scenario.duration) / RECORD_STEP))
    rows = np.empty((n, len(SIGNALS)))
    for k in range(n):
        m = plant.sensors()
        rows[k] = [m[s] for s in SIGNALS]
        plant.step(RECORD_STEP)
    return rows


def save_recording(out: Path, case: paper.Case, inputs: np.ndarray) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{case.name}.npz"
    np.savez(path, inputs=inputs, case=json.dumps(case.__dict__), signals=np.array(SIGNALS))
    return path


def load_recording(path: Path) -> tuple[paper.Case, np.ndarray]:
    with np.load(path) as z:
        if tuple(z["signals"]) != SIGNALS:
            raise ValueError(f"{path}: recorded signals {tuple(z['signals'])} are not {SIGNALS}")
        return paper.Case(**json.loads(str(z["case"]))), z["inputs"]


Outputs = tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...]]


def shared_outputs(fmu_a: str, fmu_b: str) -> tuple[Outputs, tuple[str, ...]]:
    """The (Real, Integer, Boolean) outputs both FMUs have, in `fmu_a`'s order, and the names
    only one of them has (an interface change between the builds)."""
    shared, only = [], []
    for typ in ("Real", "Integer", "Boolean"):
        a, b = model_description.outputs(fmu_a, typ), model_description.outputs(fmu_b, typ)
        shared.append(tuple(n for n in a if n in b))
        only += [n for n in a + b if n not in a or n not in b]
    return (shared[0], shared[1], shared[2]), tuple(only)


def run(fmu: str, case: paper.Case, inputs: np.ndarray, step: float, parameters: dict | None = None,
        max_steps: int | None = None, outputs: Outputs | None = None) -> np.ndarray:
    """Outputs after each doStep, shape (steps, outputs): Reals as float64, then Integers and
    Booleans as float64 (exact); `outputs` as names by type, default the committed interface's."""
    stride = int(round(step / RECORD_STEP))
    if stride < 1 or abs(stride * RECORD_STEP - step) > 1e-12:
        raise ValueError(f"step {step} s is not a whole number of {RECORD_STEP} s samples")
    samples = inputs[::stride]
    if max_steps is not None:
        samples = samples[:max_steps]
    outputs = outputs or (OUTPUTS_REAL, OUTPUTS_INT, OUTPUTS_BOOL)
    est = Estimator(fmu, {**paper.setup(case.mode, case.filter_type), **(parameters or {})},
                    outputs=outputs)
    out = np.empty((len(samples), sum(len(names) for names in outputs)))
    try:
        for k, row in enumerate(samples):
            reals, ints, bools = est.step(k * step, step, dict(zip(SIGNALS, row.tolist())))
            out[k] = list(reals) + [float(i) for i in ints] + [1.0 if b else 0.0 for b in bools]
    finally:
        est.close()
    return out


def differences(a: np.ndarray, b: np.ndarray, outputs: Outputs | None = None) -> dict:
    """Bitwise comparison of two output arrays of equal shape, columns `outputs` as in `run`."""
    differ = a.view(np.uint64) != b.view(np.uint64)
    rows = np.flatnonzero(differ.any(axis=1))
    names = sum(outputs or (OUTPUTS_REAL, OUTPUTS_INT, OUTPUTS_BOOL), ())
    with np.errstate(invalid="ignore"):
        delta = np.abs(a - b)
    return {
        "steps": len(a),
        "differing_steps": int(len(rows)),
        "first_step": int(rows[0]) if len(rows) else None,
        "max_abs": {n: float(np.nanmax(delta[:, i])) for i, n in enumerate(names) if differ[:, i].any()},
    }


def cmd_record(args) -> int:
    cases = [c for c in paper.cases() if not args.case or c.name in args.case]
    for case in cases:
        path = save_recording(Path(args.out), case, record_case(case, args.duration))
        print(f"recorded {case.name} -> {path}", flush=True)
    return 0


def cmd_compare(args) -> int:
    paths = sorted(Path(args.recordings).glob("*.npz"))
    if args.case:
        paths = [p for p in paths if p.stem in args.case]
    if not paths:
        print(f"no recordings in {args.recordings} (run `record` first)", file=sys.stderr)
        return 2
    outputs, only = shared_outputs(args.fmu_a, args.fmu_b)
    if only:
        print(f"not compared (in one FMU only): {', '.join(only)}", flush=True)
    total, failed = 0, 0
    for path in paths:
        case, inputs = load_recording(path)
        a = run(args.fmu_a, case, inputs, args.step, max_steps=args.max_steps, outputs=outputs)
        b = run(args.fmu_b, case, inputs, args.step, max_steps=args.max_steps, outputs=outputs)
        d = differences(a, b, outputs)
        total += d["steps"]
        failed += d["differing_steps"] > 0
        verdict = "bit-identical" if d["differing_steps"] == 0 else (
            f"{d['differing_steps']} steps differ, first at step {d['first_step']}, max |diff| {d['max_abs']}")
        print(f"{case.name}: {d['steps']} steps at {args.step:g} s: {verdict}", flush=True)
    print(f"{len(paths)} cases, {total} steps, {len(paths) - failed} bit-identical, {failed} differ")
    return 1 if failed else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record", help="run the plant of the paper cases and store the FMU inputs")
    r.add_argument("--out", default=str(ROOT / "target" / "replay"))
    r.add_argument("--case", action="append", help="case name (repeatable; default: all paper cases)")
    r.add_argument("--duration", type=float, help="seconds to record (default: the whole scenario)")
    c = sub.add_parser("compare", help="replay recordings through two FMUs and compare the outputs")
    c.add_argument("--fmu-a", required=True)
    c.add_argument("--fmu-b", required=True)
    c.add_argument("--recordings", default=str(ROOT / "target" / "replay"))
    c.add_argument("--step", type=float, default=RECORD_STEP, help="communication step [s]")
    c.add_argument("--case", action="append", help="case name (repeatable; default: every recording)")
    c.add_argument("--max-steps", type=int, help="compare only the first N communication steps")
    args = ap.parse_args(argv)
    return cmd_record(args) if args.cmd == "record" else cmd_compare(args)


if __name__ == "__main__":
    sys.exit(main())
