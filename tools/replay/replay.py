#!/usr/bin/env python3
"""Replay recorded plant inputs through two FMUs and compare every output bit.

    # once: run the plant of every paper case, store the 13 FMU inputs at every 1 ms sample
    python tools/replay/replay.py record --out target/replay
    # once: the same for the default subset of the robustness campaign (`campaign_subset`),
    # or for every campaign case whose name contains each TEXT (or is named with --case)
    python tools/replay/replay.py record --campaign --out target/replay-campaign
    python tools/replay/replay.py record --campaign --match _h20ms --match brush --out DIR
    # compare two builds (e.g. before and after a refactor); paper cases at a host step of 1 ms
    python tools/replay/replay.py compare --fmu-a old.fmu --fmu-b dist/RoadAdhesionEstimator.fmu \
        --recordings target/replay --step 0.001
    # campaign recordings: the same replay must be the campaign run itself (driver.run_scenario)
    python tools/replay/replay.py check --fmu dist/RoadAdhesionEstimator.fmu \
        --recordings target/replay-campaign

The plant does not read the estimator's outputs, so a recording made once drives any build.
The default campaign subset (28 cases of 10 s) records in about 12 s and compares two FMUs in
about 9 s; `--duration` records less of each case. A recording holds the inputs at the
plant's 1 ms step and its case: a paper case (`roadsim.paper.Case`) or a campaign case
(`roadsim.robustness.Case`, every field).

The FMU is fed by `roadsim.driver.Host`, the host of `run_scenario` itself: at a
communication step h every input is the recorded sample at each communication point, held
in between; with the torque as the interval mean, `motorTorque` is the mean of the samples
of the interval the point ends. h must be a whole number of recording samples.
- A paper case is replayed with the parameters `roadsim.paper.setup` gives it, at `--step`
  (default 1 ms), the torque sampled.
- A campaign case is replayed exactly as the campaign runs it (`robustness.run`): with its
  own FMU parameters (`robustness.fmu_parameters`: the plant's estimator parameters, its
  table, `motorTorqueIntervalMean`), its own host step and torque input; `--step` does not
  apply. `check` shows that this is the run: it runs `run_scenario` on the case for the
  recording's length and requires the recorded inputs and the replay's outputs to be its
  own, bit for bit.

`--set NAME=VALUE` sets an FMU parameter over the case's on both FMUs, `--set-b` on FMU B
only (a deliberate difference: the comparison must then fail). Every output both FMUs have
is compared (those only one has are named), Reals as their 64-bit pattern, Integers and
Booleans exactly; `compare` exits 1 on any difference and prints, per case, the steps
compared, the first differing step and the largest difference of each Real output.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from roadsim import model_description, paper, robustness
from roadsim.driver import OUTPUTS_BOOL, OUTPUTS_INT, OUTPUTS_REAL, Estimator, Host, output_row, run_scenario
from roadsim.params import PlantParams
from roadsim.plant import VehiclePlant
from roadsim.sensors import SIGNALS

ROOT = Path(__file__).resolve().parents[2]

RECORD_STEP = 1e-3

Case = paper.Case | robustness.Case
KINDS = {"paper": paper.Case, "campaign": robustness.Case}


def campaign_subset() -> list[robustness.Case]:
    """The default campaign cases of `record --campaign`: 28 of `robustness.cases()`, 10 s
    each, per plant (`ours`, `brush`) with `hil` sensors unless named:
    - 1 ms: the μ drop (80 km/h sine) and rise (30 km/h steps), `hil3x` (80 km/h ramp, μ 0.85)
      and `sim` (30 km/h double lane change, μ 1): each sensor set and both μ steps;
    - each held host step 2, 5, 10, 20 ms with the torque sampled and as the interval mean
      (8 runs, roads and manoeuvres varied over them, μ steps among them);
    - the other plant's table at 1 ms (80 km/h steps, μ 0.5) and at 20 ms with the interval
      mean (30 km/h double lane change, μ 1), where the table monitor must flag it.
    Every path of the estimator the campaign exercises (AUKF, rack, blend, the table
    monitor, both torque inputs) in about a minute of recording."""
    out = []
    for plant in ("ours", "brush"):
        other = "brush" if plant == "ours" else "ours"
        out += [
            robustness.Case(plant, 80, "drop", "sine"),
            robustness.Case(plant, 30, "rise", "steps"),
            robustness.Case(plant, 80, "0.85", "ramp", "hil3x"),
            robustness.Case(plant, 30, "1", "dlc", "sim"),
        ]
        held = [(30, "0.2", "steps"), (80, "0.5", "ramp"), (30, "1", "sine"), (80, "drop", "dlc")]
        for h, (speed, road, manoeuvre) in zip(robustness.HOST_STEPS[1:], held):
            for torque in robustness.TORQUES:
                out.append(robustness.Case(plant, speed, road, manoeuvre, "hil", h, torque=torque))
        out += [
            robustness.Case(plant, 80, "0.5", "steps", "hil", 1e-3, other),
            robustness.Case(plant, 30, "1", "dlc", "hil", 20e-3, other, "mean"),
        ]
    return out


def campaign_cases(match: list[str] | None = None, names: list[str] | None = None) -> list[robustness.Case]:
    """The cases of `robustness.cases()` named in `names` (all without) whose names contain every
    TEXT of `match`; with neither, `campaign_subset()`."""
    if not match and not names:
        return campaign_subset()
    return [c for c in robustness.cases() if (not names or c.name in names) and all(m in c.name for m in match or ())]


def _plant_and_scenario(case: Case):
    if isinstance(case, robustness.Case):
        plant = robustness.make_plant(case.plant)
        return plant, robustness.scenario(case, plant)
    plant = VehiclePlant(PlantParams.from_estimator(tire_shape=case.tire_shape), mode=case.mode)
    return plant, paper.scenario(case)


def record_case(case: Case, duration: float | None = None) -> np.ndarray:
    """The FMU inputs of one case, shape (samples, 13) in `SIGNALS` order, at RECORD_STEP."""
    plant, scenario = _plant_and_scenario(case)
    plant.reset(scenario, RECORD_STEP)
    n = int(round((duration or scenario.duration) / RECORD_STEP))
    rows = np.empty((n, len(SIGNALS)))
    for k in range(n):
        m = plant.sensors()
        rows[k] = [m[s] for s in SIGNALS]
        plant.step(RECORD_STEP)
    return rows


def _kind(case: Case) -> str:
    return "campaign" if isinstance(case, robustness.Case) else "paper"


def save_recording(out: Path, case: Case, inputs: np.ndarray) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{case.name}.npz"
    np.savez(path, inputs=inputs, case=json.dumps(dataclasses.asdict(case)), kind=_kind(case),
             signals=np.array(SIGNALS))
    return path


def load_recording(path: Path) -> tuple[Case, np.ndarray]:
    with np.load(path) as z:
        if tuple(z["signals"]) != SIGNALS:
            raise ValueError(f"{path}: recorded signals {tuple(z['signals'])} are not {SIGNALS}")
        kind = str(z["kind"]) if "kind" in z.files else "paper"  # recordings before campaigns
        return KINDS[kind](**json.loads(str(z["case"]))), z["inputs"]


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


def feeding(case: Case, step: float | None = None) -> tuple[dict, float, str]:
    """(FMU parameters, host step [s], torque input) a case is replayed with: a paper case's
    `paper.setup` at `step` (default RECORD_STEP), torque sampled; a campaign case's own
    (`robustness.fmu_parameters`, `host_step`, `torque`), which a different `step` contradicts."""
    if isinstance(case, robustness.Case):
        if step is not None and abs(step - case.host_step) > 1e-12:
            raise ValueError(f"{case.name} runs at its own host step {case.host_step} s, not {step} s")
        return robustness.fmu_parameters(case, robustness.make_plant(case.plant)), case.host_step, case.torque
    return paper.setup(case.mode, case.filter_type), step or RECORD_STEP, "sample"


def run(fmu: str, case: Case, inputs: np.ndarray, step: float | None = None, parameters: dict | None = None,
        max_steps: int | None = None, outputs: Outputs | None = None) -> np.ndarray:
    """Outputs after each doStep, shape (steps, outputs): Reals as float64, then Integers and
    Booleans as float64 (exact); `outputs` as names by type, default the committed interface's.
    The case's `feeding`, with `parameters` over its own."""
    base, host_step, torque = feeding(case, step)
    stride = int(round(host_step / RECORD_STEP))
    if stride < 1 or abs(stride * RECORD_STEP - host_step) > 1e-12:
        raise ValueError(f"step {host_step} s is not a whole number of {RECORD_STEP} s samples")
    n = len(range(0, len(inputs), stride))
    if max_steps is not None:
        n = min(n, max_steps)
    outputs = outputs or (OUTPUTS_REAL, OUTPUTS_INT, OUTPUTS_BOOL)
    host = Host(RECORD_STEP, host_step, torque)
    est = Estimator(fmu, {**base, **(parameters or {})}, outputs=outputs)
    out = np.empty((n, sum(len(names) for names in outputs)))
    k = 0
    try:
        for row in inputs[:n * stride].tolist():
            step_outputs = host.feed(est, dict(zip(SIGNALS, row)))
            if step_outputs is not None:
                out[k] = output_row(step_outputs)
                k += 1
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


def against_run(fmu: str, case: robustness.Case, inputs: np.ndarray) -> dict:
    """The replay of a campaign recording against the campaign run itself: `run_scenario` on
    the case (plant, parameters, host step, torque as `robustness.run` gives them) for the
    recording's length. {"inputs": the samples whose recorded inputs differ from the run's,
    "outputs": `differences` of the replay's outputs and the run's at each doStep}."""
    plant = robustness.make_plant(case.plant)
    scenario = dataclasses.replace(robustness.scenario(case, plant), duration=len(inputs) * RECORD_STEP)
    res = run_scenario(fmu, plant, scenario, RECORD_STEP, robustness.fmu_parameters(case, plant),
                       host_step=case.host_step, torque=case.torque)
    recorded = np.column_stack([res.inputs[s] for s in SIGNALS])
    outputs = tuple(model_description.outputs(fmu, type=t) for t in ("Real", "Integer", "Boolean"))
    stride = int(round(case.host_step / RECORD_STEP))
    ran = np.column_stack([res.outputs[n] for n in sum(outputs, ())])[::stride]
    differ = (recorded.view(np.uint64) != inputs.view(np.uint64)).any(axis=1)
    return {"inputs": int(differ.sum()),
            "outputs": differences(run(fmu, case, inputs, outputs=outputs), ran, outputs)}


def parse_sets(items: list[str] | None) -> dict:
    """NAME=VALUE pairs as FMU parameters: `true`/`false` as Booleans, the rest as text, which
    `Estimator.set` converts to the variable's type."""
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise SystemExit(f"--set: {item!r} is not NAME=VALUE")
        out[name] = {"true": True, "false": False}.get(value.lower(), value)
    return out


def _recordings(args) -> list[Path]:
    paths = sorted(Path(args.recordings).glob("*.npz"))
    if args.case:
        paths = [p for p in paths if p.stem in args.case]
    if args.match:
        paths = [p for p in paths if all(m in p.stem for m in args.match)]
    return paths


def cmd_record(args) -> int:
    if args.campaign:
        cases = campaign_cases(args.match, args.case)
    elif args.match:
        print("--match selects campaign cases: use it with --campaign", file=sys.stderr)
        return 2
    else:
        cases = [c for c in paper.cases() if not args.case or c.name in args.case]
    if not cases:
        print("no case selected", file=sys.stderr)
        return 2
    for case in cases:
        path = save_recording(Path(args.out), case, record_case(case, args.duration))
        print(f"recorded {case.name} -> {path}", flush=True)
    return 0


def cmd_compare(args) -> int:
    paths = _recordings(args)
    if not paths:
        print(f"no recordings in {args.recordings} (run `record` first)", file=sys.stderr)
        return 2
    outputs, only = shared_outputs(args.fmu_a, args.fmu_b)
    if only:
        print(f"not compared (in one FMU only): {', '.join(only)}", flush=True)
    both, b_only = parse_sets(args.set), parse_sets(args.set_b)
    total, failed = 0, 0
    for path in paths:
        case, inputs = load_recording(path)
        step = None if isinstance(case, robustness.Case) else args.step
        _, host_step, torque = feeding(case, step)
        a = run(args.fmu_a, case, inputs, step, both, max_steps=args.max_steps, outputs=outputs)
        b = run(args.fmu_b, case, inputs, step, {**both, **b_only}, max_steps=args.max_steps, outputs=outputs)
        d = differences(a, b, outputs)
        total += d["steps"]
        failed += d["differing_steps"] > 0
        verdict = "bit-identical" if d["differing_steps"] == 0 else (
            f"{d['differing_steps']} steps differ, first at step {d['first_step']}, max |diff| {d['max_abs']}")
        print(f"{case.name}: {d['steps']} steps at {host_step:g} s, torque {torque}: {verdict}", flush=True)
    print(f"{len(paths)} cases, {total} steps, {len(paths) - failed} bit-identical, {failed} differ")
    return 1 if failed else 0


def cmd_check(args) -> int:
    paths = _recordings(args)
    checked, failed = 0, 0
    for path in paths:
        case, inputs = load_recording(path)
        if not isinstance(case, robustness.Case):
            continue
        d = against_run(args.fmu, case, inputs)
        checked += 1
        bad = d["inputs"] or d["outputs"]["differing_steps"]
        failed += bool(bad)
        verdict = "replay is the run, bit for bit" if not bad else (
            f"{d['inputs']} input samples and {d['outputs']['differing_steps']} output steps differ "
            f"(first {d['outputs']['first_step']})")
        print(f"{case.name}: {d['outputs']['steps']} steps: {verdict}", flush=True)
    if not checked:
        print(f"no campaign recordings in {args.recordings}", file=sys.stderr)
        return 2
    print(f"{checked} campaign cases, {checked - failed} reproduce run_scenario, {failed} do not")
    return 1 if failed else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record", help="run the plant of the paper (or campaign) cases and store the FMU inputs")
    r.add_argument("--out", help="directory (default: target/replay, with --campaign target/replay-campaign)")
    r.add_argument("--campaign", action="store_true",
                   help="campaign cases (default: campaign_subset(); with --match: those of robustness.cases())")
    r.add_argument("--match", action="append", metavar="TEXT",
                   help="with --campaign: every campaign case whose name contains each TEXT (repeatable)")
    r.add_argument("--case", action="append",
                   help="case name (repeatable; default: all paper cases; with --campaign: of robustness.cases())")
    r.add_argument("--duration", type=float, help="seconds to record (default: the whole scenario)")
    c = sub.add_parser("compare", help="replay recordings through two FMUs and compare the outputs")
    c.add_argument("--fmu-a", required=True)
    c.add_argument("--fmu-b", required=True)
    c.add_argument("--step", type=float, default=RECORD_STEP,
                   help="communication step of paper cases [s] (campaign cases run at their own)")
    c.add_argument("--set", action="append", metavar="NAME=VALUE", help="FMU parameter on both (repeatable)")
    c.add_argument("--set-b", action="append", metavar="NAME=VALUE", help="FMU parameter on B only (repeatable)")
    c.add_argument("--max-steps", type=int, help="compare only the first N communication steps")
    k = sub.add_parser("check", help="campaign recordings: the replay reproduces run_scenario bit for bit")
    k.add_argument("--fmu", required=True)
    for p in (c, k):
        p.add_argument("--recordings", default=str(ROOT / "target" / "replay"))
        p.add_argument("--case", action="append", help="case name (repeatable; default: every recording)")
        p.add_argument("--match", action="append", metavar="TEXT",
                       help="only recordings whose name contains each TEXT (repeatable)")
    args = ap.parse_args(argv)
    if args.cmd == "record":
        args.out = args.out or str(ROOT / "target" / ("replay-campaign" if args.campaign else "replay"))
        return cmd_record(args)
    return cmd_compare(args) if args.cmd == "compare" else cmd_check(args)


if __name__ == "__main__":
    sys.exit(main())
