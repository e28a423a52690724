"""Robustness campaign: does `valid` keep its promise (μ within 10 %) on every car, road,
manoeuvre, sensor set and host step?

A case is (plant, table, speed, road, manoeuvre, sensors, host step). Steering is given as a
target lateral acceleration and turned into δ with the plant's own wheelbase (δ = L a_y / v²,
neutral steer), so every speed asks the car for the same a_y: on a low road the larger levels
exceed the friction and the car drifts or spins, which is exactly what `valid` must see.

Per run: valid share, valid samples more than 10 % off outside the detection window after each
μ step (`DETECTION_WINDOW`), the worst valid error, the steady-state error of the last
`STEADY` seconds, and, where the FMU has it, when `tableMismatch` first rose.
"""
from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from .params import ROOT, PlantParams
from .scenario import KMH, Scenario
from .sensors import ACTUATOR, PRESETS, SensorSpec

if TYPE_CHECKING:
    from .driver import Results
    from .plant import PlantProtocol

SPEEDS = (30, 50, 80, 110)  # km/h
MUS = (0.2, 0.5, 0.85, 1.0)
MU_STEPS = {"drop": (0.85, 0.2), "rise": (0.2, 0.85)}
MANOEUVRES = ("steps", "ramp", "sine", "dlc")
HOST_STEPS = (1e-3, 5e-3, 20e-3)
# The stated detection window after a μ step [s]: samples inside it are reported, not counted.
DETECTION_WINDOW = 0.1
# The μ step's time; the manoeuvres are well under way by then.
MU_STEP_TIME = 4.0
TOLERANCE = 0.10
# Steady-state error: mean |μ̂ − μ|/μ over the last STEADY seconds.
STEADY = 1.5


def _hil_actuator_noise(factor: float) -> SensorSpec:
    hil = PRESETS["hil"]
    noise = {k: (v * factor if k in ACTUATOR else v) for k, v in hil.noise.items()}
    return replace(hil, noise=noise)


SENSORS = {"sim": "sim", "hil": "hil", "hil3x": _hil_actuator_noise(3.0)}


@dataclass(frozen=True)
class Case:
    """One run of the campaign: plant, speed, road, manoeuvre, sensor set, host step, table."""

    plant: str  # "ours" | "brush"
    speed: float  # km/h
    road: str  # "0.2", ..., "drop", "rise"
    manoeuvre: str
    sensors: str = "hil"
    host_step: float = 1e-3
    table: str | None = None  # plant whose table is used; None: the plant's own

    @property
    def name(self) -> str:
        """File-name-safe identifier of the case."""
        t = "" if self.table in (None, self.plant) else f"_table-{self.table}"
        return (f"{self.plant}_{self.speed:g}kmh_mu-{self.road}_{self.manoeuvre}_{self.sensors}"
                f"_h{self.host_step * 1e3:g}ms{t}")

    @property
    def wrong_table(self) -> bool:
        """True when the FMU is given another plant's rack table."""
        return self.table not in (None, self.plant)


def road(case: Case) -> Callable[[float], float]:
    """Road μ(t): constant, or the μ step of `MU_STEPS` at `MU_STEP_TIME`."""
    if case.road in MU_STEPS:
        hi, lo = MU_STEPS[case.road]
        return lambda t: hi if t < MU_STEP_TIME else lo
    mu = float(case.road)
    return lambda t: mu


def steering(manoeuvre: str, speed: float, wheelbase: float) -> tuple[Callable[[float], float], float]:
    """δ(t) [rad] and the duration [s] for a target-a_y profile."""
    k = wheelbase / speed ** 2  # δ per unit a_y (neutral steer)

    if manoeuvre == "steps":  # 2 then 5 m/s²
        return (lambda t: 0.0 if t < 1.0 else (2.0 * k if t < 4.5 else 5.0 * k)), 8.0
    if manoeuvre == "ramp":  # 1 m/s² per s from 1 s, up to 7 m/s²
        return (lambda t: k * min(max(t - 1.0, 0.0), 7.0)), 8.0
    if manoeuvre == "sine":  # 0.5 Hz, 4 m/s²
        return (lambda t: 0.0 if t < 1.0 else 4.0 * k * math.sin(math.pi * (t - 1.0))), 8.0
    if manoeuvre == "dlc":  # two opposite lane changes (one sine period each), 4 m/s²
        def dlc(t):
            for t0, sign in ((1.0, 1.0), (4.5, -1.0)):
                if t0 <= t < t0 + 2.5:
                    return sign * 4.0 * k * math.sin(2.0 * math.pi * (t - t0) / 2.5)
            return 0.0
        return dlc, 8.0
    raise ValueError(manoeuvre)


# --- plants and their tables ----------------------------------------------------------------

def _brush():
    from .plants import brush

    return brush


def available_plants() -> tuple[str, ...]:
    """Plants with their own calibrated table."""
    own = TABLES["brush"].is_file()
    return ("ours", "brush") if own else ("ours",)


def table_less_plants() -> tuple[str, ...]:
    """Plants that exist but have no calibrated table yet: run only with another's table."""
    return () if TABLES["brush"].is_file() else ("brush",)


TABLES = {
    "ours": ROOT / "resources" / "rack_table.json",
    "brush": ROOT / "resources" / "rack_table_plant2.json",
}


def make_plant(name: str) -> PlantProtocol:
    """A fresh plant by campaign name (`ours`: the peak-mode VehiclePlant, `brush`)."""
    if name == "ours":
        from .plant import VehiclePlant

        return VehiclePlant(PlantParams.from_estimator(), mode="peak")
    return _brush().make()


def wheelbase(plant: PlantProtocol) -> float:
    """The plant's wheelbase [m], from its `wheelbase` or its params' a + b."""
    w = getattr(plant, "wheelbase", None)
    if w is not None:
        return float(w)
    return float(plant.p.a + plant.p.b)


def fmu_parameters(case: Case, plant: PlantProtocol) -> dict:
    """FMU parameters for the case: the plant's own estimator parameters and the case's table."""
    params = dict(plant.estimator_parameters()) if hasattr(plant, "estimator_parameters") else {}
    table = TABLES[case.table or case.plant]
    if (case.table or case.plant) != "ours":
        params["rackTableFile"] = str(table)
    return params


def scenario(case: Case, plant: PlantProtocol) -> Scenario:
    """The Scenario of a case on a plant (δ from the target a_y with the plant's wheelbase)."""
    delta, duration = steering(case.manoeuvre, case.speed * KMH, wheelbase(plant))
    return Scenario(name=case.name, duration=duration, speed=case.speed * KMH, delta=delta,
                    mu=road(case), preset=SENSORS[case.sensors], seed=11)


# --- metrics ---------------------------------------------------------------------------------

def evaluate(case: Case, res: Results) -> dict:
    """The metrics row of one run (see the module docstring)."""
    t = res.time
    mu_true = res.truth["mu"]
    mu = res.outputs["mu"]
    valid = res.outputs["valid"] > 0.5
    rel = np.abs(mu - mu_true) / mu_true
    window = np.zeros_like(valid)
    if case.road in MU_STEPS:
        window = (t >= MU_STEP_TIME) & (t < MU_STEP_TIME + DETECTION_WINDOW)
    bad = valid & (rel > TOLERANCE)
    steady = t >= t[-1] - STEADY
    row = dict(
        name=case.name, plant=case.plant, speed=case.speed, road=case.road,
        manoeuvre=case.manoeuvre, sensors=case.sensors, host_step=case.host_step,
        table=case.table or case.plant, samples=int(t.size),
        valid_share=float(valid.mean()),
        violations=int((bad & ~window).sum()),
        in_window=int((bad & window).sum()),
        worst=float(rel[valid & ~window].max()) if (valid & ~window).any() else 0.0,
        steady_err=float(rel[steady].mean()),
        wall=res.wall_time,
    )
    if "tableMismatch" in res.outputs:
        flag = res.outputs["tableMismatch"] > 0.5
        row["mismatch_share"] = float(flag.mean())
        row["mismatch_time"] = float(t[flag][0]) if flag.any() else math.nan
    return row


def run(case: Case, fmu_path: str) -> dict:
    """Run one case through the FMU and return its metrics row."""
    from .driver import run_scenario

    plant = make_plant(case.plant)
    sc = scenario(case, plant)
    res = run_scenario(fmu_path, plant, sc, 1e-3, fmu_parameters(case, plant),
                       host_step=case.host_step)
    return evaluate(case, res)


# --- the campaign ----------------------------------------------------------------------------

ROADS = tuple(f"{m:g}" for m in MUS) + tuple(MU_STEPS)


def cases(plants: tuple[str, ...] | None = None, full: bool = False) -> list[Case]:
    """The campaign. Per plant: the whole grid (speed × road × manoeuvre) with `hil` sensors at
    1 ms; the other sensor sets and host steps on the grid with every second speed (all four
    with `full`); the wrong-table runs on the constant roads, steps manoeuvre."""
    plants = plants or available_plants()
    out = []
    for plant in plants:
        grid = [(v, r, m) for v in SPEEDS for r in ROADS for m in MANOEUVRES]
        out += [Case(plant, v, r, m) for v, r, m in grid]
        sub = grid if full else [g for g in grid if g[0] in (30, 80)]
        for sensors in ("sim", "hil3x"):
            out += [Case(plant, v, r, m, sensors) for v, r, m in sub]
        for h in HOST_STEPS[1:]:
            out += [Case(plant, v, r, m, "hil", h) for v, r, m in sub]
        others = [p for p in plants if p != plant]
        for other in others:
            out += [Case(plant, v, r, "steps", "hil", 1e-3, other)
                    for v in SPEEDS for r in ROADS if r not in MU_STEPS]
    for plant in table_less_plants():
        out += [Case(plant, v, r, "steps", "hil", 1e-3, "ours")
                for v in SPEEDS for r in ROADS if r not in MU_STEPS]
    return out


def run_all(case_list: list[Case], fmu_path: str, workers: int = 2) -> list[dict]:
    """Metrics rows of every case, in order, on `workers` processes (niced)."""
    if workers <= 1:
        return [run(c, fmu_path) for c in case_list]
    from multiprocessing import get_context

    with get_context("fork").Pool(workers, initializer=os.nice, initargs=(10,)) as pool:
        return pool.starmap(run, [(c, fmu_path) for c in case_list], chunksize=1)


def host_step_agreement(rows: list) -> list:
    """Each host-step run against its 1 ms twin: Δ steady-state error [points], Δ valid share."""
    base = {(r["plant"], r["speed"], r["road"], r["manoeuvre"], r["sensors"], r["table"]): r
            for r in rows if r["host_step"] == 1e-3}
    out = []
    for r in rows:
        if r["host_step"] == 1e-3:
            continue
        b = base.get((r["plant"], r["speed"], r["road"], r["manoeuvre"], r["sensors"], r["table"]))
        if b is None:
            continue
        out.append(dict(name=r["name"], host_step=r["host_step"],
                        d_steady=100.0 * (r["steady_err"] - b["steady_err"]),
                        d_valid=100.0 * (r["valid_share"] - b["valid_share"])))
    return out


def summary(rows: list) -> dict:
    """Totals over the rows: runs, samples, sample-weighted valid share, violations."""
    n = sum(r["samples"] for r in rows)
    return dict(runs=len(rows), samples=n,
                valid_share=sum(r["valid_share"] * r["samples"] for r in rows) / max(n, 1),
                violations=sum(r["violations"] for r in rows),
                in_window=sum(r["in_window"] for r in rows))


def timestamp() -> str:
    """The current UTC time, to the minute, for report headers."""
    return time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
