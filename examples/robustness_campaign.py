"""Robustness campaign (roadsim.robustness): writes results/robustness.md.

    python examples/robustness_campaign.py --fmu dist/RoadAdhesionEstimator.fmu \
        [--baseline /work/baseline/RoadAdhesionEstimator.fmu] [--full] [--workers 2] [--only ours]

`--baseline`: runs the same cases of our plant with another FMU (today's main) and lists
both valid shares side by side.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

from roadsim import robustness as rb


def fmt_row(r: dict, base: dict | None) -> str:
    mm = r.get("mismatch_time")
    mm = "" if mm is None else ("never" if mm != mm else f"{mm:.2f}")
    b = "" if base is None else f"{100 * base['valid_share']:.1f} | {base['violations']}"
    return (f"| {r['name']} | {100 * r['valid_share']:.1f} | {r['violations']} | {r['in_window']} | "
            f"{100 * r['worst']:.1f} | {100 * r['steady_err']:.2f} | {mm} | {b} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--fmu", default="dist/RoadAdhesionEstimator.fmu")
    ap.add_argument("--baseline", default=None)
    ap.add_argument("--out", default="results/robustness.md")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--only", default=None, help="one plant")
    args = ap.parse_args(argv)

    plants = (args.only,) if args.only else rb.available_plants()
    shown = plants + tuple(p for p in rb.table_less_plants() if not args.only)
    case_list = rb.cases(plants, full=args.full)
    if args.only:
        case_list = [c for c in case_list if c.plant == args.only]
    t0, c0 = time.time(), time.process_time()
    rows = rb.run_all(case_list, args.fmu, args.workers)
    wall = time.time() - t0
    base_rows = {}
    if args.baseline:
        ours = [c for c in case_list if c.plant == "ours"]
        for c, r in zip(ours, rb.run_all(ours, args.baseline, args.workers)):
            base_rows[c.name] = r
    wall_all = time.time() - t0
    cpu_children = os.times().children_user + os.times().children_system
    cpu = time.process_time() - c0 + cpu_children

    lines = [
        "# Robustness campaign",
        "",
        f"Generated {rb.timestamp()} by `python examples/robustness_campaign.py --fmu {args.fmu}"
        + (f" --baseline {args.baseline}" if args.baseline else "") + (" --full" if args.full else "")
        + (f" --only {args.only}" if args.only else "") + "`.",
        f"Plants with their own table: {', '.join(plants)}; without one (run with ours, wrong-table "
        f"runs only): {', '.join(rb.table_less_plants()) or 'none'}. {len(rows)} runs; campaign wall {wall:.0f} s "
        f"(all, with baseline: {wall_all:.0f} s, CPU {cpu:.0f} s, {args.workers} workers, nice 10, "
        "on a shared 2-core machine).",
        "",
        f"A sample counts as wrong when `valid` is true and |μ − μ_true| > {100 * rb.TOLERANCE:g} % of "
        f"μ_true; the {rb.DETECTION_WINDOW:g} s after a μ step (the stated detection window) is "
        "counted separately (`in window`). Steady error: mean relative |error| over the last "
        f"{rb.STEADY:g} s, valid or not.",
        "",
    ]
    s = rb.summary(rows)
    lines += ["## Totals", "",
              "| set | runs | valid share % | valid > 10 % off | in window |", "|---|---|---|---|---|",
              f"| all | {s['runs']} | {100 * s['valid_share']:.1f} | {s['violations']} | {s['in_window']} |"]
    for p in shown:
        for label, sel in (("own table", lambda r: r["table"] == r["plant"]),
                           ("wrong table", lambda r: r["table"] != r["plant"])):
            sub = [r for r in rows if r["plant"] == p and sel(r)]
            if sub:
                t = rb.summary(sub)
                lines.append(f"| {p}, {label} | {t['runs']} | {100 * t['valid_share']:.1f} | "
                             f"{t['violations']} | {t['in_window']} |")
    if base_rows:
        b = rb.summary(list(base_rows.values()))
        lines.append(f"| ours, baseline FMU ({args.baseline}) | {b['runs']} | "
                     f"{100 * b['valid_share']:.1f} | {b['violations']} | {b['in_window']} |")
    agree = rb.host_step_agreement(rows)
    if agree:
        lines += ["", "## Host-step agreement (against the 1 ms run of the same case)", "",
                  "| host step | runs | max abs Δ steady error [points] | max abs Δ valid share [points] |"
                  " runs beyond 1 pt / 10 pt |", "|---|---|---|---|---|"]
        for h in rb.HOST_STEPS[1:]:
            a = [x for x in agree if x["host_step"] == h]
            if a:
                ds = max(abs(x["d_steady"]) for x in a)
                dv = max(abs(x["d_valid"]) for x in a)
                nb = sum(abs(x["d_steady"]) > 1.0 or abs(x["d_valid"]) > 10.0 for x in a)
                lines.append(f"| {h * 1e3:g} ms | {len(a)} | {ds:.2f} | {dv:.1f} | {nb} |")
    lines += ["", "## Runs", "",
              "| run | valid % | valid > 10 % off | in window | worst valid error % | steady error % |"
              " tableMismatch first [s] | baseline valid % / > 10 % off |",
              "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(fmt_row(r, base_rows.get(r["name"])))
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    with open(os.path.splitext(args.out)[0] + ".json", "w") as fh:
        json.dump(dict(rows=rows, baseline=base_rows, wall=wall, cpu=cpu), fh, indent=1)
    print("\n".join(lines[:30]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
