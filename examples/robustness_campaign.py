"""Robustness campaign (roadsim.robustness): writes results/robustness.md and .json.

    nice -n 10 python examples/robustness_campaign.py --fmu dist/RoadAdhesionEstimator.fmu \
        [--half tune | --half eval [--subset]] \
        [--baseline OTHER.fmu] [--full] [--workers 2 | --scheduler ADDRESS] [--only ours] \
        [--match TEXT] [--regex PATTERN] [--table brush=PATH] [--baseline-table brush=PATH] \
        [--set NAME=VALUE] [--baseline-set NAME=VALUE] [--information]

`--half tune` (the default): the tuning half, `robustness.cases()`, on which the constants
are chosen. `--half eval`: the evaluation half, `robustness.evaluation_cases()` (other seeds,
speeds, roads and manoeuvres, and a third vehicle; no constant is chosen on it), written to
results/robustness-eval.md and .json; `--subset`: only `robustness.evaluation_subset()`.

`--baseline`: runs the same cases with another FMU (e.g. the last release) and lists both side
by side; a case that FMU refuses (e.g. a table it cannot read) is listed as refused.
`--match`: only the cases whose name contains TEXT (a partial campaign, e.g. `_h20ms`);
`--regex`: only those whose name matches PATTERN (Python `re.search`).
`--table PLANT=PATH`: use PATH as PLANT's table instead of the shipped one; `--baseline-table`
the same for the baseline FMU only (e.g. a table in a form an older build reads).
`--set NAME=VALUE`: an FMU parameter over every case's (e.g. `esoHeldInput=false`);
`--baseline-set` the same for the baseline FMU.
`--information`: record the plants' μ sensitivities and report the information reference
(roadsim.information, docs/method.md#information-reference): per path, plant, host step and
manoeuvre, the share of samples where μ is observable and the coverage, the share of those that
are valid, beside the valid share.
The report is written after the campaign's own runs and again after the baseline's.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import sys
import time

import numpy as np

from roadsim import information
from roadsim import robustness as rb

# Runs listed in the report's worst-runs section.
TOP = 25


def pct(x: float) -> str:
    return f"{100 * x:.1f}"


def segs(d: dict) -> str:
    return " / ".join(str(d[s]) for s in rb.SEGMENTS)


def fmt_row(r: dict, base: dict | None) -> str:
    if "error" in r:
        cells = ["refused"] + [""] * 6
    else:
        mm = r.get("mismatch_time")
        mm = "" if mm is None else ("never" if mm != mm else f"{mm:.2f}")
        cells = [pct(r["valid_share"]), str(r["violations"]), str(r["in_window"]),
                 segs(r["violations_by_segment"]), pct(r["worst"]), f"{100 * r['steady_err']:.2f}", mm]
    if base is None:
        b = ["", ""]
    elif "error" in base:
        b = ["refused", ""]
    else:
        b = [pct(base["valid_share"]), str(base["violations"])]
    return "| " + " | ".join([r["name"]] + cells + b) + " |"


def step_label(h: float, torque: str) -> str:
    """A host step, and the torque input where it is the interval mean."""
    return f"{h * 1e3:g} ms" + (", mean torque" if torque == "mean" else "")


def by_step(rows: list):
    """(host step, torque input, rows) for each host step and torque input among `rows`."""
    for h, tq in sorted({(r["host_step"], rb.torque(r)) for r in rows}):
        yield h, tq, [r for r in rows if r["host_step"] == h and rb.torque(r) == tq]


def sets(rows: list) -> list:
    """(label, rows) of the report's totals: per plant, its own table per sensor set and host
    step, then the other plant's table."""
    out = [("all", rows)]
    for p in dict.fromkeys(r["plant"] for r in rows):
        mine = [r for r in rows if r["plant"] == p and r["table"] == p]
        for sensors in dict.fromkeys(r["sensors"] for r in mine):
            for h, tq, sub in by_step([r for r in mine if r["sensors"] == sensors and not rb.off_grid(r)]):
                out.append((f"{p}, own table, {sensors}, {step_label(h, tq)}", sub))
        off = [r for r in mine if rb.off_grid(r)]
        if off:
            out.append((f"{p}, own table, hil, 1 ms, roads off the table's curves", off))
        for t in dict.fromkeys(r["table"] for r in rows if r["plant"] == p and r["table"] != p):
            theirs = [r for r in rows if r["plant"] == p and r["table"] == t]
            for h, tq, sub in by_step(theirs):
                out.append((f"{p}, table of {t} (wrong), {step_label(h, tq)}", sub))
    return out


def totals_lines(rows: list, base_rows: dict) -> list:
    lines = ["| set | runs | refused | valid share % | valid > 10 % off | in window |"
             " off by segment (aukf / blend / rack) | baseline: refused | valid share % | valid > 10 % off |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for label, sub in sets(rows):
        s = rb.summary(sub)
        line = (f"| {label} | {s['runs']} | {s['errors']} | {pct(s['valid_share'])} | {s['violations']} | "
                f"{s['in_window']} | {segs(s['by_segment'])} |")
        b = [base_rows[r["name"]] for r in sub if r["name"] in base_rows]
        if b:
            t = rb.summary(b)
            line += f" {t['errors']} | {pct(t['valid_share'])} | {t['violations']} |"
        else:
            line += " | | |"
        lines.append(line)
    return lines


def agreement_lines(rows: list, base_rows: dict) -> list:
    lines = [f"| host step | runs | max abs Δ steady error [points] | max abs Δ valid share [points] | "
             f"runs beyond {rb.AGREE_STEADY:g} pt / {rb.AGREE_VALID:g} pt | of which the 1 ms twin validates "
             "(≥ 10 %): runs / beyond | baseline: runs beyond |",
             "|---|---|---|---|---|---|---|"]
    base = {(a["host_step"], a["torque"]): a for a in rb.agreement_table(list(base_rows.values()))}
    for a in rb.agreement_table(rows):
        b = base.get((a["host_step"], a["torque"]))
        lines.append(f"| {step_label(a['host_step'], a['torque'])} | {a['runs']} | {a['max_d_steady']:.2f} | "
                     f"{a['max_d_valid']:.1f} | {a['beyond']} | {a['validating']} / {a['validating_beyond']} | "
                     f"{'' if b is None else b['beyond']} |")
    return lines


def criteria_lines(rows: list, base_rows: dict) -> list:
    done = rb.ok(rows)
    own = [r for r in done if r["table"] == r["plant"]]
    wrong = [r for r in done if r["table"] != r["plant"]]
    bad = [r for r in done if r["violations"]]
    lines = [f"- Valid samples more than 10 % off (outside the detection window): {sum(r['violations'] for r in done)} "
             f"in {len(bad)} of {len(done)} runs ({sum(r['violations'] for r in own)} with the plant's own table, "
             f"{sum(r['violations'] for r in wrong)} with the other's)."]
    for h, tq, at in by_step([r for r in wrong if "mismatch_time" in r]):
        # The lead-in, and so small-angle driving, starts at rb.STRAIGHT in every run.
        soon = sum(r["mismatch_time"] <= rb.STRAIGHT + 1.0 for r in at)
        times = sorted(r["mismatch_time"] - rb.STRAIGHT for r in at if r["mismatch_time"] == r["mismatch_time"])
        when = (f" ({times[0]:.2f}–{times[-1]:.2f} s after the lead-in starts, median {times[len(times) // 2]:.2f} s)"
                if times else "")
        lines.append(f"- Wrong table, {step_label(h, tq)}: `tableMismatch` raised within 1 s of small-angle driving "
                     f"in {soon} of {len(at)} runs, at all in {len(times)}{when}.")
    if own and "mismatch_time" in own[0]:
        raised = sum(r["mismatch_time"] == r["mismatch_time"] for r in own)
        z = max(r.get("mismatch_stat_max", 0.0) for r in own)
        lines.append(f"- Own table: `tableMismatch` raised in {raised} of {len(own)} runs; largest |tableMismatchStat| "
                     f"{z:.2f} (the flag rises at 2, `rack::monitor::RAISE_AT`).")
    agree = rb.agreement_table(rows)
    if agree:
        lines.append("- Host-step agreement: runs beyond the limits per host step "
                     + ", ".join(f"{step_label(a['host_step'], a['torque'])} {a['beyond']} of {a['runs']}"
                                 for a in agree) + ".")
    ours = [r for r in own if r["plant"] == "ours" and r["sensors"] == "hil" and r["host_step"] == 1e-3
            and not rb.off_grid(r)]
    base = [base_rows[r["name"]] for r in ours if r["name"] in base_rows and "error" not in base_rows[r["name"]]]
    if base:
        lines.append(f"- Valid share on our plant with its own table, hil, 1 ms: "
                     f"{pct(rb.summary(ours)['valid_share'])} %, baseline {pct(rb.summary(base)['valid_share'])} %.")
    return lines


def information_lines(rows: list) -> list:
    """The information reference's table: per plant, host step, manoeuvre (and all) and path,
    sample-weighted shares over the runs that recorded it."""
    done = [r for r in rb.ok(rows) if "information" in r]
    lines = ["| plant | host step | manoeuvre | runs | path | valid % | observable % | of it published by the path % |"
             " coverage % | valid, not observable % |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for p in dict.fromkeys(r["plant"] for r in done):
        for h, tq, at in by_step([r for r in done if r["plant"] == p]):
            groups = [(m, [r for r in at if r["manoeuvre"] == m]) for m in dict.fromkeys(r["manoeuvre"] for r in at)]
            for m, sub in groups + [("all", at)]:
                n = sum(r["samples"] for r in sub)
                for path in (*information.PATHS, "either"):
                    c = {k: sum(r["information"][path][k] for r in sub) for k in sub[0]["information"][path]}
                    pub, cov = ((pct(c["published"] / c["observable"]), pct(c["covered"] / c["observable"]))
                                if c["observable"] else ("–", "–"))
                    lines.append(f"| {p} | {step_label(h, tq)} | {m} | {len(sub)} | {path} | {pct(c['valid'] / n)} | "
                                 f"{pct(c['observable'] / n)} | {pub} | {cov} | {pct(c['valid_unobservable'] / n)} |")
    return lines


def median_valid_error(rows: list) -> float:
    """The median relative error of the rows' valid samples outside the detection window, from
    their `valid_error_hist` (NaN without valid samples)."""
    counts = np.zeros(len(rb.ERROR_BINS))
    for r in rows:
        for i, n in r["valid_error_hist"].items():
            counts[int(i)] += n
    return rb.histogram_median(counts)


def vehicle_lines(rows: list) -> list:
    """Per vehicle, table (own or wrong) and host step: runs, valid share, valid samples more
    than 10 % off outside the window, median valid error."""
    lines = ["| vehicle | table | host step | runs | valid share % | valid > 10 % off | median valid error % |",
             "|---|---|---|---|---|---|---|"]
    done = rb.ok(rows)
    for p in dict.fromkeys(r["plant"] for r in done):
        for own in (True, False):
            mine = [r for r in done if r["plant"] == p and (r["table"] == p) == own]
            for h, tq, sub in by_step(mine):
                s, med = rb.summary(sub), median_valid_error(sub)
                lines.append(f"| {p} | {'own' if own else 'wrong'} | {step_label(h, tq)} | {s['runs']} | "
                             f"{pct(s['valid_share'])} | {s['violations']} | {'–' if med != med else pct(med)} |")
    return lines


def report(args, rows, base_rows, timing) -> list:
    cmd = " ".join(["python examples/robustness_campaign.py"] + sys.argv[1:])
    plants = list(dict.fromkeys(r["plant"] for r in rows))
    s = rb.summary(rows)
    lines = [
        "# Robustness campaign" + (": the evaluation half" if args.half == "eval" else ""),
        "",
        f"Generated {rb.timestamp()} by `{cmd}`.",
        f"Plants: {', '.join(plants)}, each with its own table and with "
        f"{'each other' if args.half == 'eval' else 'the other'}'s. {len(rows)} runs "
        f"({s['errors']} refused by the FMU). Run time: campaign {timing['wall']:.0f} s wall, "
        f"{timing['cpu']:.0f} s CPU"
        + (f"; baseline {timing['base_wall']:.0f} s wall, {timing['base_cpu']:.0f} s CPU" if base_rows else "")
        + f"; {timing['workers']}; load average {timing['load'][0]:.1f} at the start, "
        f"{timing['load'][1]:.1f} at the end ({os.cpu_count()} cores).",
        "",
        f"A sample counts as wrong when `valid` is true and |μ − μ_true| > {100 * rb.TOLERANCE:g} % of "
        f"μ_true; the {rb.DETECTION_WINDOW:g} s after a μ step (the stated detection window) is "
        "counted separately (`in window`). `off by segment`: the wrong samples by the published "
        "`segment` (the path that produced μ). Steady error: mean relative |error| over the last "
        f"{rb.STEADY:g} s, valid or not. Valid share: sample-weighted over the set's runs.",
        "",
        "## Totals",
        "",
    ]
    lines += totals_lines(rows, base_rows)
    if any("information" in r for r in rows):
        lines += ["", "## Information reference", "",
                  "Observable: 2/√J ≤ 5 % of μ, J the Fisher information about μ in the samples the FMU "
                  "receives over the path's window, from the plant's truth and the sensor noise, model "
                  "error not counted (docs/method.md#information-reference). Valid: `valid` with the "
                  "published `segment` the path's or the blend (both sources then valid); `either`: any "
                  "segment, observable by either path. Published: the share of the observable samples "
                  "whose published `segment` is the path's (or the blend); coverage: the share of them "
                  "that are valid on the path. Shares of all samples but those two.", ""]
        lines += information_lines(rows)
    if args.half == "eval":
        lines += ["", "## Per vehicle and host step", "",
                  "Median valid error: over the valid samples outside the detection window (– where "
                  "there are none).", ""]
        lines += vehicle_lines(rows)
    lines += ["", "## Criteria (issue's done-means)", ""] + criteria_lines(rows, base_rows)
    lines += ["", "## Host-step agreement (each run against its 1 ms twin)", ""]
    lines += agreement_lines(rows, base_rows)
    worst = sorted((r for r in rb.ok(rows) if r["violations"]), key=lambda r: -r["violations"])
    if worst:
        lines += ["", f"## Runs with valid samples more than 10 % off ({len(worst)}, most first)", "",
                  "| run | valid > 10 % off | off by segment (aukf / blend / rack) | worst valid error % |",
                  "|---|---|---|---|"]
        lines += [f"| {r['name']} | {r['violations']} | {segs(r['violations_by_segment'])} | {pct(r['worst'])} |"
                  for r in worst[:TOP]]
        if len(worst) > TOP:
            lines.append(f"| … {len(worst) - TOP} more (table below) | | | |")
    refused = [r for r in rows if "error" in r]
    if refused:
        lines += ["", "## Refused runs", "", f"{len(refused)} runs; the first: `{refused[0]['error']}`."]
    lines += ["", "## Runs", "",
              "| run | valid % | valid > 10 % off | in window | off by segment | worst valid error % |"
              " steady error % | tableMismatch first [s] | baseline valid % | baseline > 10 % off |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    lines += [fmt_row(r, base_rows.get(r["name"])) for r in rows]
    return lines


def write(args, rows, base_rows, timing):
    lines = report(args, rows, base_rows, timing)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    with open(os.path.splitext(args.out)[0] + ".json", "w") as fh:
        json.dump(dict(rows=rows, baseline=base_rows, timing=timing), fh, separators=(",", ":"))
    return lines


def progress(label: str, total: int):
    t0 = time.time()

    def show(i: int, row: dict) -> None:
        state = row.get("error", "")[:60] or f"valid {pct(row['valid_share'])} %, {row['violations']} off"
        print(f"[{label} {i}/{total} {time.time() - t0:.0f} s] {row['name']}: {state}", flush=True)
    return show


def parameters(items: list) -> dict:
    """`NAME=VALUE` items as FMU parameters: true/false as Booleans, anything else a number."""
    out = {}
    for item in items:
        name, value = item.split("=", 1)
        out[name] = value == "true" if value in ("true", "false") else float(value)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", default="dist/RoadAdhesionEstimator.fmu")
    ap.add_argument("--baseline", default=None)
    ap.add_argument("--half", choices=("tune", "eval"), default="tune",
                    help="the tuning half (robustness.cases) or the evaluation half")
    ap.add_argument("--subset", action="store_true", help="with --half eval: robustness.evaluation_subset()")
    ap.add_argument("--out", default=None,
                    help="report (default results/robustness.md, with --half eval results/robustness-eval.md)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler")
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--only", default=None, help="one plant")
    ap.add_argument("--match", default=None, help="only cases whose name contains this")
    ap.add_argument("--regex", default=None, help="only cases whose name matches this (re.search)")
    ap.add_argument("--table", action="append", default=[], metavar="PLANT=PATH")
    ap.add_argument("--baseline-table", action="append", default=[], metavar="PLANT=PATH")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="FMU parameter for the campaign's FMU (true/false or a number)")
    ap.add_argument("--baseline-set", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--information", action="store_true",
                    help="record the plants' μ sensitivities and report the information reference")
    args = ap.parse_args(argv)
    if args.subset and args.half != "eval":
        ap.error("--subset goes with --half eval")
    args.out = args.out or ("results/robustness-eval.md" if args.half == "eval" else "results/robustness.md")

    tables = dict(t.split("=", 1) for t in args.table) or None
    base_tables = dict(t.split("=", 1) for t in args.baseline_table) or tables
    overrides, base_overrides = parameters(args.set), parameters(args.baseline_set)
    if args.half == "tune":
        case_list = rb.cases(full=args.full)
    else:
        case_list = rb.evaluation_subset() if args.subset else rb.evaluation_cases()
    if args.only:
        case_list = [c for c in case_list if c.plant == args.only]
    if args.match:
        case_list = [c for c in case_list if args.match in c.name]
    if args.regex:
        case_list = [c for c in case_list if re.search(args.regex, c.name)]
    where = f"Dask {args.scheduler}" if args.scheduler else f"{args.workers} local processes"
    timing = dict(workers=where, load=[os.getloadavg()[0], 0.0])

    def campaign(fmu, label, tables, overrides):
        t0, c0 = time.time(), time.process_time()
        rows = rb.run_all(case_list, fmu, args.workers, args.scheduler, tables,
                          progress(label, len(case_list)), overrides, args.information)
        # Worker CPU is each row's own; the parent's is the report's share.
        cpu = sum(r["cpu"] for r in rows) + time.process_time() - c0
        return rows, time.time() - t0, cpu

    rows, timing["wall"], timing["cpu"] = campaign(args.fmu, "campaign", tables, overrides)
    timing["load"][1] = os.getloadavg()[0]
    write(args, rows, {}, timing)
    base_rows = {}
    if args.baseline:
        base, timing["base_wall"], timing["base_cpu"] = campaign(args.baseline, "baseline", base_tables, base_overrides)
        base_rows = {r["name"]: r for r in base}
        timing["load"][1] = os.getloadavg()[0]
    lines = write(args, rows, base_rows, timing)
    print("\n".join(lines[:40]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
