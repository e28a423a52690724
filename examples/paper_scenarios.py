#!/usr/bin/env python3
"""Reproduce the paper's experiments (Tables 3/4, Figs. 7, 9, 13, 14) with the FMU under fmpy.

    python examples/paper_scenarios.py --fmu dist/RoadAdhesionEstimator.fmu --out results

Runs S1 and S2 at 50 km/h, μ ∈ {0.85, 0.32}, sensor presets sim and hil, AUKF+rack and (S2)
the plain UKF, for both plant tire modes (force: CarSim-like, peak: physical), and the tire
option (plant on resources/paper_car.tir, estimator on the same file, on the file with PKY1 or
PCY1 off by ±10 %, or on Dugoff; `--no-tires` skips it). Writes
results/table.md (ours beside the paper's), PNG plots and per-run CSV files, and prints the table.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np

from roadsim import paper
from roadsim.metrics import WINDOW, scenario_metrics, valid_violations
from roadsim.scenario import DEG

SEGMENT_NAMES = {"S1": ("2.22°", "11.11°"), "S2": ("2.78°", "3.89°")}


def _run(args):
    fmu, case, out = args
    res = paper.run_case(fmu, case, out)
    # Keep only what the report and plots need (smaller pickles between processes).
    keep_t = {k: res.truth[k] for k in ("time", "mu", "delta", "utilMax")}
    return case, keep_t, dict(res.outputs), res.wall_time


def pct(x):
    return "—" if x is None or not math.isfinite(x) else f"{100 * x:.1f}%"


def num(x, fmt="{:.3f}"):
    return "—" if x is None or not math.isfinite(x) else fmt.format(x)


class Run:
    def __init__(self, case, truth, outputs, wall):
        self.case, self.truth, self.outputs, self.wall_time = case, truth, outputs, wall
        self.m = scenario_metrics(self, paper.segments(case.scenario))
        self.m_aukf = scenario_metrics(self, paper.segments(case.scenario), signal="muAukf")
        self.m_rack = scenario_metrics(self, paper.segments(case.scenario), signal="muRack")
        # A filterType = 0 run stands for the paper's "UKF algorithm": its filter output alone
        # (muAukf carries the plain UKF there), not the segmented fusion.
        self.m_ukf = self.m_aukf
        self.violations = valid_violations(self)

    @property
    def time(self):
        return self.truth["time"]


def comparison_table(runs, preset, scenario, mode, title):
    lines = [f"### {title}", "",
             f"Scenario {scenario} ({' → '.join(('0°',) + SEGMENT_NAMES[scenario])}), 50 km/h, preset `{preset}`, "
             f"plant mode `{mode}`, AUKF + rack (segmented). Steady-state window: last {WINDOW:g} s of each level.", "",
             "| μ | segment | paper rel. | ours rel. | paper abs. | ours abs. | ours bias | t to ±10% | valid share |",
             "|---|---|---|---|---|---|---|---|---|"]
    for mu in paper.MUS:
        r = runs[paper.Case(scenario, mu, preset, 1, mode)]
        for seg, label in zip(("small", "large"), SEGMENT_NAMES[scenario]):
            pr, pa = paper.PAPER[(preset, mu)][seg]
            m = r.m[seg]
            lines.append(f"| {mu} | {seg} ({label}) | {pct(pr)} | **{pct(m.rel_err)}** | {pa} | {num(m.abs_err)} | "
                         f"{num(m.bias, '{:+.3f}')} | {num(m.t_conv, '{:.2f} s')} | {pct(m.valid_share)} |")
    return lines


def full_table(runs, mode):
    lines = [f"### All runs, plant mode `{mode}`", "",
             "Fused μ (`mu`), and the AUKF (`muAukf`) and rack (`muRack`) estimates alone; rel. = mean |error| / μ "
             f"over the last {WINDOW:g} s of the level.", "",
             "| run | segment | fused rel. | fused abs. | AUKF rel. | rack rel. | t to ±10% | valid share "
             "| valid & >10% off |",
             "|---|---|---|---|---|---|---|---|---|"]
    for case, r in runs.items():
        if case.mode != mode or case.tire_shape != "mf" or case.tire:
            continue
        for seg in ("small", "large"):
            m = r.m[seg]
            lines.append(f"| {case.name} | {seg} | {pct(m.rel_err)} | {num(m.abs_err)} | "
                         f"{pct(r.m_aukf[seg].rel_err)} | "
                         f"{pct(r.m_rack[seg].rel_err)} | {num(m.t_conv, '{:.2f} s')} | {pct(m.valid_share)} | "
                         f"{r.violations['violations']} |")
    return lines


def ukf_table(runs, mode):
    lines = [f"### S2: AUKF + rack vs plain UKF (filterType 0), plant mode `{mode}`", "",
             "Plain UKF = the filterType 0 run's filter output (`muAukf`) over the whole range, as in the paper.", "",
             "| preset | μ | segment | AUKF+rack rel. | UKF rel. | AUKF+rack better |", "|---|---|---|---|---|---|"]
    for preset in paper.PRESETS:
        for mu in paper.MUS:
            a = runs[paper.Case("S2", mu, preset, 1, mode)]
            u = runs[paper.Case("S2", mu, preset, 0, mode)]
            for seg in ("small", "large"):
                ea, eu = a.m[seg].rel_err, u.m_ukf[seg].rel_err
                lines.append(f"| {preset} | {mu} | {seg} | {pct(ea)} | {pct(eu)} | {'yes' if ea < eu else 'no'} |")
    return lines


def attribution_table(runs):
    lines = ["### Attribution: the small-angle AUKF error on the estimator's own tire curve", "",
             "S1, plant mode `force`, AUKF output (`muAukf`) at 2.22°. Same plant, sensors and seed; only the "
             "tire's resultant-force curve differs: the test plant's Magic Formula vs the estimator's normalised "
             "Dugoff curve (`roadsim.paper.attribution_cases`). The difference is what the tire-model form costs. "
             "Only the AUKF is compared: the rack table was calibrated on the Magic-Formula plant, so these runs' "
             "rack segments are not meaningful and are left out of every other table.", "",
             "| preset | μ | paper rel. | Magic-Formula plant | Dugoff-curve plant |", "|---|---|---|---|---|"]
    for preset in paper.PRESETS:
        for mu in paper.MUS:
            mf = runs[paper.Case("S1", mu, preset, 1, "force")].m_aukf["small"].rel_err
            dg = runs[paper.Case("S1", mu, preset, 1, "force", "dugoff")].m_aukf["small"].rel_err
            pr = paper.PAPER[(preset, mu)]["small"][0] if preset == "sim" else None
            lines.append(f"| {preset} | {mu} | {pct(pr)} | {pct(mf)} | {pct(dg)} |")
    return lines


TIRE_LABELS = {"tir": "same .tir", "tir_ky+10": "PKY1 +10 %", "tir_ky-10": "PKY1 −10 %",
               "tir_c+10": "PCY1 +10 %", "tir_c-10": "PCY1 −10 %", "dugoff": "Dugoff"}


def tire_tables(runs, mode):
    """The tire option: one row per scenario, preset, μ and level; one column per estimator tire."""
    tires = list(paper.ESTIMATOR_TIRES)
    head = "| scenario | preset | μ | segment | " + " | ".join(TIRE_LABELS[t] for t in tires) + " |"
    rule = "|---|---|---|---|" + "---|" * len(tires)
    out = [f"### Tire option: plant on `resources/paper_car.tir`, plant mode `{mode}`", "",
           "The plant's tire forces come from the shipped `.tir` (Magic Formula, `roadsim.tir`); the estimator "
           "runs with the same file (tireModel 1), with the file's cornering stiffness PKY1 or lateral shape "
           "factor PCY1 scaled by ±10 % (a user's fit error), or with Dugoff (tireModel 0, the default). "
           "AUKF + rack, segmented; tireFileError (the file's stated error) 0.01 for the same file, 0.10 for "
           "the ±10 % files (`roadsim.paper.TIRE_FILE_ERROR`); rack table `resources/rack_table_force_tir.json`, "
           "calibrated on this plant (`roadsim.paper.TIR_TABLE`), in every run. "
           f"rel. = mean |error| / μ over the last {WINDOW:g} s of the level.", ""]
    for title, cell in (
        ("Fused μ (`mu`), rel. error", lambda r, seg: pct(r.m[seg].rel_err)),
        ("AUKF alone (`muAukf`), rel. error", lambda r, seg: pct(r.m_aukf[seg].rel_err)),
        ("valid share / samples of the level flagged valid while > 10 % off", lambda r, seg:
            f"{pct(r.m[seg].valid_share)} / {level_violations(r, seg)}"),
    ):
        out += [f"**{title}**", "", head, rule]
        for scenario in paper.LEVELS:
            for preset in paper.PRESETS:
                for mu in paper.MUS:
                    for seg, label in zip(("small", "large"), SEGMENT_NAMES[scenario]):
                        cells = [cell(runs[paper.Case(scenario, mu, preset, 1, mode, tire=t)], seg) for t in tires]
                        out.append(f"| {scenario} | {preset} | {mu} | {seg} ({label}) | " + " | ".join(cells) + " |")
        out.append("")
    return out


def level_violations(r, seg):
    """Samples of one steering level flagged valid while the fused μ is > 10 % off."""
    t0, t1 = next((a, b) for name, a, b in paper.segments(r.case.scenario) if name == seg)
    t, o = r.time, r.outputs
    w = (t >= t0) & (t < t1) & (o["valid"] > 0.5)
    return int((np.abs(o["mu"][w] - r.truth["mu"][w]) > 0.10 * r.truth["mu"][w]).sum())


def second_plant_table(runs):
    """S1 sim on the brush plant: Dugoff vs a Magic Formula fitted to the brush tire."""
    out = ["### Tire option on the second plant (`roadsim.plants.brush`)", "",
           "S1, preset `sim`, brush-tire compact car (μ scales only the peak: physical, like plant mode `peak`), "
           "estimator with the car's numbers (`BrushPlant.estimator_parameters()`), default gates "
           "(minTireUtilisation 0.5). Estimator tire: Dugoff with the brush tire's C_α, C_κ, or the Magic Formula "
           "`tests/fixtures/tir/brush_compact.tir` fitted to the brush curve (its header gives the fit). "
           "The shipped rack table is the first car's, so only the small (AUKF) level is compared.", "",
           "| μ | estimator tire | AUKF rel. (2.22°) | fused rel. (2.22°) | valid share (2.22°) "
           "| samples at 2.22° flagged valid while > 10 % off |",
           "|---|---|---|---|---|---|"]
    for mu in paper.MUS:
        for t in ("tir", "dugoff"):
            r = runs[paper.Case("S1", mu, "sim", 1, "peak", tire=t, plant="brush")]
            m, ma = r.m["small"], r.m_aukf["small"]
            label = "Magic Formula fit" if t == "tir" else "Dugoff"
            out.append(f"| {mu} | {label} | {pct(ma.rel_err)} | {pct(m.rel_err)} | {pct(m.valid_share)} "
                       f"| {level_violations(r, 'small')} |")
    return out


def plot(runs, mode, fig, scenario, preset, with_ukf, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig_, axes = plt.subplots(1, 2, figsize=(13, 4.6), sharey=False)
    for ax, mu in zip(axes, paper.MUS):
        r = runs[paper.Case(scenario, mu, preset, 1, mode)]
        t, o = r.time, r.outputs
        seg = o["segment"]
        for code, color in ((1, "#fff2cc"), (2, "#dde8f8")):
            ax.fill_between(t, 0, 1.3, where=seg == code, color=color, step="post", lw=0,
                            label={1: "blend segment", 2: "rack segment"}[code])
        ax.plot(t, r.truth["mu"], "k--", lw=1.5, label="true μ")
        ax.plot(t, o["muAukf"], color="tab:green", lw=0.9, alpha=0.8, label="AUKF μ")
        ax.plot(t, o["muRack"], color="tab:purple", lw=0.9, alpha=0.8, label="rack μ")
        ax.plot(t, o["mu"], color="tab:red", lw=1.6, label="fused μ (AUKF + rack)")
        if with_ukf:
            u = runs[paper.Case(scenario, mu, preset, 0, mode)]
            ax.plot(u.time, u.outputs["muAukf"], color="tab:orange", lw=1.2, label="plain UKF μ")
        inval = o["valid"] < 0.5
        ax.fill_between(t, 0, 0.04, where=inval, color="grey", step="post", lw=0, label="valid = false")
        ax.set_ylim(0, 1.3)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("road adhesion coefficient μ")
        ax.set_title(f"({'ab'[paper.MUS.index(mu)]}) μ = {mu}, {scenario}, {preset}, plant `{mode}`")
        ax2 = ax.twinx()
        ax2.plot(t, r.truth["delta"] / DEG, color="tab:blue", lw=0.8, alpha=0.6)
        ax2.set_ylabel("front wheel angle δ [°]", color="tab:blue")
        ax2.set_ylim(0, max(12.0, 1.1 * r.truth["delta"].max() / DEG))
    axes[0].legend(loc="upper left", fontsize=7, ncol=2)
    fig_.suptitle(f"Fig. {fig} analogue")
    fig_.tight_layout()
    fig_.savefig(path, dpi=110)
    plt.close(fig_)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("--fmu", default="dist/RoadAdhesionEstimator.fmu")
    ap.add_argument("--out", default="results")
    ap.add_argument("--modes", default="force,peak", help="plant tire modes, comma separated")
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--no-tires", action="store_true", help="skip the tire-option runs")
    args = ap.parse_args(argv)
    modes = tuple(args.modes.split(","))
    os.makedirs(args.out, exist_ok=True)
    t0 = time.time()
    cases = paper.cases(modes) + (paper.attribution_cases() if "force" in modes else [])
    tires = "force" in modes and not args.no_tires
    if tires:
        cases += paper.tire_cases("force") + paper.second_plant_cases()
    todo = [(os.path.abspath(args.fmu), c, args.out) for c in cases]
    with Pool(args.processes) as pool:
        raw = pool.map(_run, todo)
    runs = {case: Run(case, tr, out, wall) for case, tr, out, wall in raw}
    wall = time.time() - t0

    lines = ["# Paper experiments: ours vs the paper", "",
             f"Generated by `python examples/paper_scenarios.py --fmu {args.fmu} --out {args.out}` "
             f"({len(runs)} runs, {wall:.0f} s wall). Reproducing mode: `force` (see docs/experiments.md).", ""]
    for mode in modes:
        lines += comparison_table(runs, "sim", "S1", mode, f"Table 3 analogue (simulation), plant `{mode}`") + [""]
        lines += comparison_table(runs, "hil", "S2", mode, f"Table 4 analogue (HIL preset), plant `{mode}`") + [""]
        lines += ukf_table(runs, mode) + [""]
        if mode == "force":
            lines += attribution_table(runs) + [""]
            if tires:
                lines += tire_tables(runs, mode) + second_plant_table(runs) + [""]
    for mode in modes:
        lines += full_table(runs, mode) + [""]
    text = "\n".join(lines)
    Path(args.out, "table.md").write_text(text + "\n")

    for mode in modes:
        plot(runs, mode, 7, "S1", "sim", False, os.path.join(args.out, f"fig7_S1_sim_{mode}.png"))
        plot(runs, mode, 9, "S2", "sim", True, os.path.join(args.out, f"fig9_S2_sim_vs_ukf_{mode}.png"))
        plot(runs, mode, 13, "S2", "hil", False, os.path.join(args.out, f"fig13_S2_hil_{mode}.png"))
        plot(runs, mode, 14, "S2", "hil", True, os.path.join(args.out, f"fig14_S2_hil_vs_ukf_{mode}.png"))
    print(text)
    print(f"\nwrote {args.out}/table.md and plots; {len(runs)} runs in {wall:.0f} s "
          f"(mean FMU co-simulation {np.mean([r.wall_time for r in runs.values()]):.1f} s per 13 s run)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
