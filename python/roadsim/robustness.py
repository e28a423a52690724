"""Robustness campaign: does `valid` keep its promise (μ within 10 %) on every car, road,
manoeuvre, sensor set and host step?

A case is (plant, table, speed, road, manoeuvre, sensors, host step). Steering is given as a
target lateral acceleration and turned into δ with the plant's own wheelbase (δ = L a_y / v²,
neutral steer), so every speed asks the car for the same a_y: on a low road the larger levels
exceed the friction and the car drifts or spins, which is exactly what `valid` must see.

Per run: valid share, valid samples more than 10 % off outside the detection window after each
μ step (`DETECTION_WINDOW`), both split by the published `segment` (which path produced them),
the worst valid error, the steady-state error of the last `STEADY` seconds, and, where the FMU
has it, when `tableMismatch` first rose. A run whose FMU refuses to initialise (e.g. it rejects
the table) is a row with `error` set, not an exception: a baseline FMU may refuse what the
current one accepts.

`cases()` is the campaign's tuning half, on which constants are chosen; `evaluation_cases()`
is its evaluation half, which shares no seed, speed, μ value or manoeuvre with it and adds a
third vehicle, and on which no constant is chosen (docs/reliability.md).
"""
from __future__ import annotations

import itertools
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from . import information
from .params import ROOT, PlantParams
from .scenario import KMH, Braking, Scenario
from .sensors import ACTUATOR, PRESETS, SensorSpec

if TYPE_CHECKING:
    from .driver import Results
    from .plant import PlantProtocol

SPEEDS = (30, 50, 80, 110)  # km/h
MUS = (0.2, 0.5, 0.85, 1.0)
MU_STEPS = {"drop": (0.85, 0.2), "rise": (0.2, 0.85)}
MANOEUVRES = ("steps", "ramp", "sine", "dlc")
# Host steps [s]; 1 ms is the reference of the host-step agreement.
HOST_STEPS = (1e-3, 2e-3, 5e-3, 10e-3, 20e-3)
# The stated detection window after a μ step [s]: samples inside it are reported, not counted.
DETECTION_WINDOW = 0.1
# Every run drives straight for STRAIGHT s, then LEAD_IN s of a gentle steady curve at
# LEAD_IN_ACCELERATION: the small-angle driving a drive starts with, inside both tables'
# coincident regions at 30-80 km/h, where the table monitor checks the table against the car
# (docs/method.md#table-monitor). Then the manoeuvre, for MANOEUVRE_TIME s.
STRAIGHT = 1.0
LEAD_IN = 2.0
LEAD_IN_ACCELERATION = 0.3  # m/s²
MANOEUVRE_START = STRAIGHT + LEAD_IN
MANOEUVRE_TIME = 7.0
# The μ step's time; the manoeuvres are well under way by then.
MU_STEP_TIME = MANOEUVRE_START + 3.0
TOLERANCE = 0.10
# The tuning half's noise seed (`cases()`); the evaluation half uses EVAL_SEEDS.
TUNING_SEED = 11
# Steady-state error: mean |μ̂ − μ|/μ over the last STEADY seconds.
STEADY = 1.5
# Host-step agreement (issue's done-means): steady error within 1 point, valid share within 10.
AGREE_STEADY = 1.0
AGREE_VALID = 10.0
# `segment` output values, in order.
SEGMENTS = ("aukf", "blend", "rack")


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
    # How the host hands the motor torque: "sample" (instantaneous, held) or "mean" (its mean
    # over the host interval, with `motorTorqueIntervalMean`).
    torque: str = "sample"
    seed: int = TUNING_SEED  # the sensor noise's (`Scenario.seed`)

    @property
    def name(self) -> str:
        """File-name-safe identifier of the case."""
        t = "" if self.table in (None, self.plant) else f"_table-{self.table}"
        m = "" if self.torque == "sample" else f"_t{self.torque}"
        s = "" if self.seed == TUNING_SEED else f"_seed{self.seed}"
        return (f"{self.plant}_{self.speed:g}kmh_mu-{self.road}_{self.manoeuvre}_{self.sensors}"
                f"_h{self.host_step * 1e3:g}ms{m}{t}{s}")

    @property
    def wrong_table(self) -> bool:
        """True when the FMU is given another plant's rack table."""
        return self.table not in (None, self.plant)


def road(case: Case) -> Callable[[float], float]:
    """Road μ(t): constant, or the μ step of `MU_STEPS` at `MU_STEP_TIME` (of `EVAL_MU_STEPS`
    at `EVAL_MU_STEP_TIME`)."""
    step = mu_step(case.road)
    if step is not None:
        hi, lo, at = step
        return lambda t: hi if t < at else lo
    mu = float(case.road)
    return lambda t: mu


def mu_step(name: str) -> tuple[float, float, float] | None:
    """(μ before, μ after, time [s]) of a road that steps, None for a constant road."""
    if name in MU_STEPS:
        return (*MU_STEPS[name], MU_STEP_TIME)
    if name in EVAL_MU_STEPS:
        return (*EVAL_MU_STEPS[name], EVAL_MU_STEP_TIME)
    return None


def detection_window(case: Case, t: np.ndarray) -> np.ndarray:
    """The samples inside the `DETECTION_WINDOW` after the case's μ step (none without one)."""
    step = mu_step(case.road)
    if step is None:
        return np.zeros(t.shape, dtype=bool)
    return (t >= step[2]) & (t < step[2] + DETECTION_WINDOW)


def _manoeuvre(name: str) -> Callable[[float], float]:
    """Target a_y(τ) [m/s²] of a manoeuvre, τ [s] since it starts (each lasts `MANOEUVRE_TIME`)."""
    if name == "steps":  # 2 then 5 m/s²
        return lambda tau: 2.0 if tau < 3.5 else 5.0
    if name == "ramp":  # 1 m/s² per s, up to 7 m/s²
        return lambda tau: min(tau, 7.0)
    if name == "sine":  # 0.5 Hz, 4 m/s²
        return lambda tau: 4.0 * math.sin(math.pi * tau)
    if name == "dlc":  # two opposite lane changes (one sine period each), 4 m/s²
        def dlc(tau):
            for t0, sign in ((0.0, 1.0), (3.5, -1.0)):
                if t0 <= tau < t0 + 2.5:
                    return sign * 4.0 * math.sin(2.0 * math.pi * (tau - t0) / 2.5)
            return 0.0
        return dlc
    raise ValueError(name)


def _eval_manoeuvre(name: str, speed: float) -> Callable[[float], float]:
    """Target a_y(τ) [m/s²] of an evaluation-half manoeuvre at `speed` [m/s] (see EVAL_MANOEUVRES)."""
    if name == "slalom":
        w = math.pi * speed / slalom_spacing(speed)  # a cone every π/w seconds
        peak = SLALOM_AMPLITUDE * w * w
        return lambda tau: peak * math.sin(w * tau) * (0.5 if w * tau < math.pi else 1.0)
    if name == "brake-turn":  # the turn's δ is held while the car brakes (`set_speed`)
        return lambda tau: BRAKE_TURN_ACCELERATION
    raise ValueError(name)


def slalom_spacing(speed: float) -> float:
    """The slalom's cone spacing [m] at `speed` [m/s]: 18 m below 80 km/h, 36 m from 80 on."""
    return 18.0 if speed < 80 * KMH else 36.0


def steering(manoeuvre: str, speed: float, wheelbase: float) -> tuple[Callable[[float], float], float]:
    """δ(t) [rad] and the duration [s]: straight, the lead-in, then the manoeuvre."""
    k = wheelbase / speed ** 2  # δ per unit a_y (neutral steer)
    a_y = _manoeuvre(manoeuvre) if manoeuvre in MANOEUVRES else _eval_manoeuvre(manoeuvre, speed)

    def delta(t):
        if t < STRAIGHT:
            return 0.0
        if t < MANOEUVRE_START:
            return k * LEAD_IN_ACCELERATION
        return k * a_y(t - MANOEUVRE_START)

    return delta, MANOEUVRE_START + MANOEUVRE_TIME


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
    "brush-suv": ROOT / "resources" / "rack_table_brush_suv.json",
}


def make_plant(name: str) -> PlantProtocol:
    """A fresh plant by campaign name (`ours`: the peak-mode VehiclePlant, `brush`, and the
    evaluation half's `brush-suv`, `roadsim.plants.brush.make_suv`)."""
    if name == "ours":
        from .plant import VehiclePlant

        return VehiclePlant(PlantParams.from_estimator(), mode="peak")
    if name == "brush-suv":
        return _brush().make_suv()
    return _brush().make()


def wheelbase(plant: PlantProtocol) -> float:
    """The plant's wheelbase [m], from its `wheelbase` or its params' a + b."""
    w = getattr(plant, "wheelbase", None)
    if w is not None:
        return float(w)
    return float(plant.p.a + plant.p.b)


def fmu_parameters(case: Case, plant: PlantProtocol, tables: dict | None = None) -> dict:
    """FMU parameters for the case: the plant's own estimator parameters and the case's table
    (`tables` maps a plant name to another table file than `TABLES`'s; ours' default is the
    FMU's shipped table)."""
    params = dict(plant.estimator_parameters()) if hasattr(plant, "estimator_parameters") else {}
    name = case.table or case.plant
    if tables and name in tables:
        params["rackTableFile"] = str(tables[name])
    elif name != "ours":
        params["rackTableFile"] = str(TABLES[name])
    if case.torque == "mean":
        params["motorTorqueIntervalMean"] = True
    return params


def scenario(case: Case, plant: PlantProtocol) -> Scenario:
    """The Scenario of a case on a plant (δ from the target a_y with the plant's wheelbase)."""
    delta, duration = steering(case.manoeuvre, case.speed * KMH, wheelbase(plant))
    return Scenario(name=case.name, duration=duration, speed=set_speed(case), delta=delta,
                    mu=road(case), preset=SENSORS[case.sensors], seed=case.seed)


def set_speed(case: Case) -> float | Braking:
    """The case's set speed [m/s]: constant, or for `brake-turn` the `Braking` profile from
    `BRAKE_START` into the manoeuvre at `BRAKE_DECELERATION` down to `BRAKE_TO` of the speed."""
    v = case.speed * KMH
    if case.manoeuvre != "brake-turn":
        return v
    return Braking(MANOEUVRE_START + BRAKE_START, v, BRAKE_DECELERATION, BRAKE_TO * v)


# --- metrics ---------------------------------------------------------------------------------

def evaluate(case: Case, res: Results, parameters: dict | None = None) -> dict:
    """The metrics row of one run (see the module docstring); with `information`
    (`information_row`) when the run recorded the plant's μ sensitivities. `parameters`: the
    run's FMU parameters (the information reference's R of the rack force depends on them)."""
    t = res.time
    mu_true = res.truth["mu"]
    mu = res.outputs["mu"]
    valid = res.outputs["valid"] > 0.5
    segment = np.rint(res.outputs["segment"]).astype(int)
    rel = np.abs(mu - mu_true) / mu_true
    window = detection_window(case, t)
    bad = valid & (rel > TOLERANCE)
    steady = t >= t[-1] - STEADY
    row = _case_row(case)
    row.update(
        samples=int(t.size),
        valid_share=float(valid.mean()),
        violations=int((bad & ~window).sum()),
        in_window=int((bad & window).sum()),
        worst=float(rel[valid & ~window].max()) if (valid & ~window).any() else 0.0,
        steady_err=float(rel[steady].mean()),
        valid_by_segment={s: int((valid & (segment == i)).sum()) for i, s in enumerate(SEGMENTS)},
        violations_by_segment={s: int((bad & ~window & (segment == i)).sum())
                               for i, s in enumerate(SEGMENTS)},
        wall=res.wall_time,
    )
    if information.SENSITIVITIES[0] in res.truth:
        row["information"] = information_row(case, res, valid, segment, parameters or {})
    if "tableMismatch" in res.outputs:
        flag = res.outputs["tableMismatch"] > 0.5
        row["mismatch_share"] = float(flag.mean())
        row["mismatch_time"] = float(t[flag][0]) if flag.any() else math.nan
        if "tableMismatchStat" in res.outputs:
            row["mismatch_stat_max"] = float(np.abs(res.outputs["tableMismatchStat"]).max())
    return row


def information_row(case: Case, res: Results, valid: np.ndarray, segment: np.ndarray, parameters: dict) -> dict:
    """Per path (aukf, rack, either): samples observable by the information reference
    (roadsim.information, docs/method.md#information-reference), of them valid on the path,
    valid on the path, and valid while not observable."""
    spec = SENSORS[case.sensors]
    noise = (PRESETS[spec] if isinstance(spec, str) else spec).noise
    sigma = tuple(noise[k] for k in ("longitudinalAcceleration", "lateralAcceleration", "yawRate"))
    ref = information.reference(res, sigma, parameters, case.host_step, case.torque)
    return information.coverage(ref, valid, segment)


# Bins of `valid_error_histogram`: relative error in steps of ERROR_BIN, the last open-ended.
ERROR_BIN = 0.001
ERROR_BINS = np.arange(1000) * ERROR_BIN  # lower edges


def valid_error_histogram(case: Case, res: Results) -> dict:
    """{"valid_error_hist": {bin: count}}: the relative errors of the valid samples outside the
    detection window, binned by ERROR_BINS (non-empty bins only), so that medians over many runs
    can be formed (`histogram_median`)."""
    mu_true = res.truth["mu"]
    rel = np.abs(res.outputs["mu"] - mu_true) / mu_true
    use = (res.outputs["valid"] > 0.5) & ~detection_window(case, res.time)
    bins = np.minimum((rel[use] / ERROR_BIN).astype(int), len(ERROR_BINS) - 1)
    idx, counts = np.unique(bins, return_counts=True)
    return {"valid_error_hist": {str(int(i)): int(n) for i, n in zip(idx, counts)}}


def histogram_median(counts: np.ndarray) -> float:
    """The median of values binned as ERROR_BINS (linear within its bin); NaN when empty."""
    total = counts.sum()
    if total == 0:
        return math.nan
    cum = np.cumsum(counts)
    i = int(np.searchsorted(cum, total / 2.0))
    before = cum[i - 1] if i else 0.0
    return float(ERROR_BINS[i] + (total / 2.0 - before) / counts[i] * ERROR_BIN)


def _case_row(case: Case) -> dict:
    return dict(name=case.name, plant=case.plant, speed=case.speed, road=case.road,
                manoeuvre=case.manoeuvre, sensors=case.sensors, host_step=case.host_step,
                table=case.table or case.plant, torque=case.torque)


def run(case: Case, fmu_path: str, tables: dict | None = None, overrides: dict | None = None,
        info: bool = False) -> dict:
    """Run one case through the FMU and return its metrics row, with the run's CPU time [s]
    (`cpu`, this process: plant, driver and FMU). `overrides` sets FMU parameters over the
    case's. `info`: record the plant's μ sensitivities and add the information reference
    (`information_row`). An FMU that refuses to initialise gives a row with `error` (its
    message) instead of metrics."""
    from fmpy.fmi1 import FMICallException

    from .driver import run_scenario

    c0 = time.process_time()
    plant = make_plant(case.plant)
    sc = scenario(case, plant)
    params = {**fmu_parameters(case, plant, tables), **(overrides or {})}
    try:
        res = run_scenario(fmu_path, plant, sc, 1e-3, params, host_step=case.host_step,
                           torque=case.torque, sensitivities=info)
    except FMICallException as e:
        table = params.get("rackTableFile", "the shipped table")
        return dict(_case_row(case), error=f"{e} (table: {table})", cpu=time.process_time() - c0)
    row = evaluate(case, res, params)
    row.update(valid_error_histogram(case, res))
    row["cpu"] = time.process_time() - c0
    return row


# --- the campaign ----------------------------------------------------------------------------

ROADS = tuple(f"{m:g}" for m in MUS) + tuple(MU_STEPS)
# Roads off the tables' curves (0.2, 0.3, ..., 1.0), which ROADS sit on but for μ 0.85: midway
# between two, and below and above the outermost. A table is exact only on its curves.
OFF_GRID_ROADS = ("0.1", "0.15", "0.25", "0.35", "0.45", "0.65", "1.1")
OFF_GRID_SPEEDS = (30, 50, 80)


def off_grid(row: dict) -> bool:
    """The run is on one of `OFF_GRID_ROADS`."""
    return row["road"] in OFF_GRID_ROADS


# The motor torque as the host hands it at a held host step (`Case.torque`).
TORQUES = ("sample", "mean")
# Speeds of the sensor-set and host-step runs (all four with `full`).
SUB_SPEEDS = (30, 80)


def cases(plants: tuple[str, ...] | None = None, full: bool = False) -> list[Case]:
    """The campaign. Per plant, with its own table: the whole grid (speed × road × manoeuvre)
    with `hil` sensors at 1 ms, and the `OFF_GRID_ROADS` at `OFF_GRID_SPEEDS`; `sim` and 3×
    `hil` actuator noise at 1 ms and the host steps 2, 5, 10 and 20 ms on the grid at
    `SUB_SPEEDS` (all speeds with `full`), each with the torque sampled and as its interval
    mean. With the other plant's table: every speed, constant road and manoeuvre (μ steps too
    with `full`) at 1 ms, and the `SUB_SPEEDS` grid's constant roads at each held host step,
    both torque inputs.
    Each case runs once: no set repeats another's (plant, table, sensors, host step, torque)."""
    plants = plants or available_plants()
    out = []
    for plant in plants:
        grid = [(v, r, m) for v in SPEEDS for r in ROADS for m in MANOEUVRES]
        out += [Case(plant, v, r, m) for v, r, m in grid]
        out += [Case(plant, v, r, m) for v in OFF_GRID_SPEEDS for r in OFF_GRID_ROADS for m in MANOEUVRES]
        sub = grid if full else [g for g in grid if g[0] in SUB_SPEEDS]
        for sensors in ("sim", "hil3x"):
            out += [Case(plant, v, r, m, sensors) for v, r, m in sub]
        for tq, h in itertools.product(TORQUES, HOST_STEPS[1:]):
            out += [Case(plant, v, r, m, "hil", h, torque=tq) for v, r, m in sub]
        roads = ROADS if full else tuple(r for r in ROADS if r not in MU_STEPS)
        for other in (p for p in plants if p != plant):
            out += [Case(plant, v, r, m, "hil", 1e-3, other)
                    for v in SPEEDS for r in roads for m in MANOEUVRES]
            # A held host step weakens the table monitor's test: the wrong table at each one.
            out += [Case(plant, v, r, m, "hil", h, other, tq)
                    for tq in TORQUES for h in HOST_STEPS[1:] for v, r, m in sub if r in roads]
    for plant in table_less_plants():
        out += [Case(plant, v, r, "steps", "hil", 1e-3, "ours")
                for v in SPEEDS for r in ROADS if r not in MU_STEPS]
    return out


# --- the evaluation half ----------------------------------------------------------------------
# `cases()` is the tuning half: every constant of the estimator and of this campaign has been
# chosen on it. The evaluation half below shares none of its noise seeds, speeds, μ values,
# μ-step times or manoeuvres, and adds a third vehicle; no constant is chosen on it
# (docs/reliability.md). The run's structure (straight, lead-in, manoeuvre), the sensors (hil),
# the tolerance and the detection window are the tuning half's.
EVAL_SEEDS = (23, 37, 53)
EVAL_SPEEDS = (40, 65, 95, 120)  # km/h, within the tables' 0-120 km/h
EVAL_MUS = (0.3, 0.55, 0.7, 0.95)  # two on the tables' curves, two between them
# μ steps: (before, after), at EVAL_MU_STEP_TIME (the tuning half's are at MU_STEP_TIME).
EVAL_MU_STEPS = {"0.95to0.4": (0.95, 0.4), "0.3to0.7": (0.3, 0.7)}
EVAL_MU_STEP_TIME = MANOEUVRE_START + 4.0
EVAL_ROADS = tuple(f"{m:g}" for m in EVAL_MUS) + tuple(EVAL_MU_STEPS)
# - slalom: through cones every `slalom_spacing` m, the path weaving SLALOM_AMPLITUDE m either
#   side of the cone line, y = A sin(π x / s): a_y = A (π v / s)² sin(π v τ / s), changing sign at
#   every cone (period 2 s / v: 0.31, 0.50, 0.37, 0.46 Hz and a_y peaks 1.9, 5.0, 2.6, 4.2 m/s²
#   at 40, 65, 95, 120 km/h, through the neutral steer's δ: an understeering car gets less).
#   The first half-period at half amplitude enters it from straight driving with the mean
#   heading straight on.
# - brake-turn: turn into a constant radius (a_y BRAKE_TURN_ACCELERATION at the entry speed),
#   after BRAKE_START s brake at BRAKE_DECELERATION down to BRAKE_TO of the entry speed, δ held.
EVAL_MANOEUVRES = ("slalom", "brake-turn")
SLALOM_AMPLITUDE = 0.5  # m
BRAKE_TURN_ACCELERATION = 2.0  # m/s²: within the grip of every EVAL_MUS road
BRAKE_START = 2.0  # s into the manoeuvre
BRAKE_DECELERATION = 3.0  # m/s²
BRAKE_TO = 0.5
EVAL_PLANTS = ("ours", "brush", "brush-suv")
# Speeds of the held host steps; the wrong table at held host steps is this plant's.
EVAL_SUB_SPEEDS = (40, 95)
EVAL_WRONG_TABLE = {"ours": "brush-suv", "brush": "ours", "brush-suv": "brush"}


def _eval_case(plant: str, speed: float, road: str, manoeuvre: str, host_step: float = 1e-3,
               table: str | None = None, torque: str = "sample") -> Case:
    """An evaluation case, `hil`, its seed one of EVAL_SEEDS by (speed, road, manoeuvre), so a
    held host step's run and its 1 ms twin see the same noise."""
    i = EVAL_SPEEDS.index(speed) + EVAL_ROADS.index(road) + EVAL_MANOEUVRES.index(manoeuvre)
    return Case(plant, speed, road, manoeuvre, "hil", host_step, table, torque, EVAL_SEEDS[i % len(EVAL_SEEDS)])


def drivable(case: Case) -> bool:
    """False for the drives a plant cannot do physically: the first plant brakes by a negative
    drive torque, which spins a locked wheel backwards, so its braking in a turn on a road that
    reaches μ 0.4 (wheels lock there) is not a car's drive and is left out."""
    step = mu_step(case.road)
    low = min(step[:2]) if step else float(case.road)
    return not (case.plant == "ours" and case.manoeuvre == "brake-turn" and low <= 0.4)


def evaluation_cases(plants: tuple[str, ...] = EVAL_PLANTS) -> list[Case]:
    """The evaluation half. Per plant: the grid (EVAL_SPEEDS × EVAL_ROADS × EVAL_MANOEUVRES) at
    1 ms with its own table and with each other EVAL_PLANTS table; the grid at EVAL_SUB_SPEEDS
    at each held host step, the torque sampled and as its interval mean, with its own table
    and with EVAL_WRONG_TABLE's; all of them `drivable`."""
    grid = list(itertools.product(EVAL_SPEEDS, EVAL_ROADS, EVAL_MANOEUVRES))
    sub = [g for g in grid if g[0] in EVAL_SUB_SPEEDS]
    held = list(itertools.product(TORQUES, HOST_STEPS[1:]))
    out = []
    for plant in plants:
        out += [_eval_case(plant, *g) for g in grid]
        out += [_eval_case(plant, *g, h, torque=tq) for tq, h in held for g in sub]
        for other in (p for p in EVAL_PLANTS if p != plant):
            out += [_eval_case(plant, *g, table=other) for g in grid]
        out += [_eval_case(plant, *g, h, EVAL_WRONG_TABLE[plant], tq) for tq, h in held for g in sub]
    return [c for c in out if drivable(c)]


def evaluation_subset() -> list[Case]:
    """26 `drivable` cases of `evaluation_cases()` for tests: per plant, at 1 ms with its own table a
    slalom, braking in a turn and a μ step while braking, and a μ rise in a slalom with
    EVAL_WRONG_TABLE's; each held host step once (2, 5, 10, 20 ms, the torque sampled and as
    the mean alternately, so that the plants together cover each pair), and the wrong table at
    20 ms with the mean torque."""
    out = []
    for i, plant in enumerate(EVAL_PLANTS):
        wrong = EVAL_WRONG_TABLE[plant]
        out += [_eval_case(plant, 65, "0.95", "slalom"), _eval_case(plant, 120, "0.7", "brake-turn"),
                _eval_case(plant, 40, "0.95to0.4", "brake-turn"),
                _eval_case(plant, 65, "0.3to0.7", "slalom", table=wrong)]
        for j, h in enumerate(HOST_STEPS[1:]):
            g = (EVAL_SUB_SPEEDS[j % 2], EVAL_ROADS[(i + j) % len(EVAL_ROADS)], EVAL_MANOEUVRES[j % 2])
            out.append(_eval_case(plant, *g, h, torque=TORQUES[(i + j) % 2]))
        out.append(_eval_case(plant, 95, "0.55", "brake-turn", 20e-3, wrong, "mean"))
    return [c for c in out if drivable(c)]


def _task(args) -> dict:
    return run(*args)


def run_all(case_list: list[Case], fmu_path: str, workers: int = 2, scheduler: str | None = None,
            tables: dict | None = None, progress=None, overrides: dict | None = None,
            info: bool = False) -> list[dict]:
    """Metrics rows of every case, in order: on `workers` local processes, or on the Dask
    scheduler at `scheduler` (roadsim.calibration's executor). `progress(i, row)` is called
    as each row arrives; `info` as for `run`."""
    from .calibration.run import execute

    tasks = [(c, os.path.abspath(fmu_path), tables, overrides, info) for c in case_list]
    rows = []
    for row in execute(_task, tasks, workers, scheduler, ordered=True):
        rows.append(row)
        if progress:
            progress(len(rows), row)
    return rows


def ok(rows: list) -> list:
    """The rows that ran (no `error`)."""
    return [r for r in rows if "error" not in r]


def _twin_key(r: dict) -> tuple:
    return (r["plant"], r["speed"], r["road"], r["manoeuvre"], r["sensors"], r["table"])


def torque(row: dict) -> str:
    """How the run's host handed the motor torque (rows before the option: "sample")."""
    return row.get("torque", "sample")


def host_step_agreement(rows: list) -> list:
    """Each host-step run with the plant's own table against its 1 ms twin (an instantaneous
    torque: at 1 ms the interval mean is the sample): Δ steady-state
    error [points], Δ valid share [points], and the twin's valid share. (With another car's
    table the promise is the flag and no wrong valid sample, not agreement.)"""
    own = [r for r in ok(rows) if r["table"] == r["plant"]]
    base = {_twin_key(r): r for r in own if r["host_step"] == 1e-3}
    out = []
    for r in own:
        b = base.get(_twin_key(r))
        if r["host_step"] == 1e-3 or b is None:
            continue
        out.append(dict(name=r["name"], host_step=r["host_step"], torque=torque(r),
                        twin_valid=b["valid_share"],
                        d_steady=100.0 * (r["steady_err"] - b["steady_err"]),
                        d_valid=100.0 * (r["valid_share"] - b["valid_share"])))
    return out


def agreement_table(rows: list) -> list:
    """Per torque input and host step: runs, max |Δ| of steady error and valid share, runs
    beyond the stated limits, and the same over the runs whose 1 ms twin validates (valid
    share ≥ 10 %)."""
    agree = host_step_agreement(rows)
    out = []
    for tq, h in itertools.product(TORQUES, HOST_STEPS[1:]):
        a = [x for x in agree if x["host_step"] == h and x["torque"] == tq]
        if not a:
            continue
        beyond = [x for x in a if abs(x["d_steady"]) > AGREE_STEADY or abs(x["d_valid"]) > AGREE_VALID]
        validating = [x for x in a if x["twin_valid"] >= 0.1]
        out.append(dict(
            host_step=h, torque=tq, runs=len(a),
            max_d_steady=max(abs(x["d_steady"]) for x in a),
            max_d_valid=max(abs(x["d_valid"]) for x in a),
            beyond=len(beyond), validating=len(validating),
            validating_beyond=sum(x in beyond for x in validating)))
    return out


def summary(rows: list) -> dict:
    """Totals over the rows that ran: runs, samples, sample-weighted valid share, violations
    (also per segment), refused runs."""
    done = ok(rows)
    n = sum(r["samples"] for r in done)
    return dict(runs=len(done), errors=len(rows) - len(done), samples=n,
                valid_share=sum(r["valid_share"] * r["samples"] for r in done) / max(n, 1),
                violations=sum(r["violations"] for r in done),
                in_window=sum(r["in_window"] for r in done),
                by_segment={s: sum(r["violations_by_segment"][s] for r in done) for s in SEGMENTS})


def timestamp() -> str:
    """The current UTC time, to the minute, for report headers."""
    return time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
