"""The paper's experiments (Sections 4.1–5.3) as scenarios, estimator set-ups and reference values.

- S1 (Figs. 6–7, Table 3): δ = 0 → 2.22° → 11.11° at 50 km/h.
- S2 (Figs. 8–9, 12–14, Table 4): δ = 0 → 2.78° → 3.89° at 50 km/h, AUKF+rack vs plain UKF.
Each at μ ∈ {0.85, 0.32}, sensor preset `sim` (CarSim co-simulation) or `hil` (the HIL rig).

Timing (the paper's figures give none we can read): 1 s straight, then each steering level is
held for SEGMENT seconds; metrics use the last `metrics.WINDOW` seconds of each level.

Estimator set-up per plant mode (`setup(mode)`):
- `force` (CarSim-like, μ scales the whole tire curve): μ is observable at small slip, so the
  excitation gate is lowered to minTireUtilisation = 0.1 (not 0: below ~10 % utilisation the
  tire forces are of the size of what the model leaves out, aero drag ≈ 0.04 m/s² and IMU bias
  0.02 m/s², and straight driving pulls μ to muMin), and the rack table calibrated in this mode
  (resources/rack_table_force.json) is selected through rackTableFile.
- `peak` (physical): the FMU's defaults and its shipped table (resources/rack_table.json).

Tire option (`tire_cases`): the plant on the shipped resources/paper_car.tir, the estimator with
the same file (tireModel 1), with the file's cornering stiffness (PKY1) or lateral shape factor
(PCY1) off by ±10 % (a user's fit error), or with Dugoff (tireModel 0).
"""
from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from .params import ROOT
from .scenario import DEG, KMH, Scenario, Steps, constant

if TYPE_CHECKING:
    from .driver import Results

SPEED = 50 * KMH
STRAIGHT = 1.0
SEGMENT = 6.0
MUS = (0.85, 0.32)
PRESETS = ("sim", "hil")
LEVELS = {"S1": (2.22, 11.11), "S2": (2.78, 3.89)}
TABLES = {"peak": ROOT / "resources" / "rack_table.json", "force": ROOT / "resources" / "rack_table_force.json"}
TIR = ROOT / "resources" / "paper_car.tir"
# A user's Magic Formula fit of the second plant's brush tire (the file's header says how).
BRUSH_TIR = ROOT / "tests" / "fixtures" / "tir" / "brush_compact.tir"
# The estimator's tire in the tire-option runs: the plant's own file, the file with one key scaled
# (key, factor), or Dugoff.
ESTIMATOR_TIRES = {
    "tir": None,
    "tir_ky+10": ("PKY1", 1.1), "tir_ky-10": ("PKY1", 0.9),
    "tir_c+10": ("PCY1", 1.1), "tir_c-10": ("PCY1", 0.9),
    "dugoff": None,
}
# tireFileError per estimator tire: what the user knows of the file's error. The vehicle model
# reads the very file (0.01, for what the plant has besides the tire: trail, load-transfer lag,
# drag); a fit known to be good to 10 % (0.10). Dugoff keeps tireModelError's default.
TIRE_FILE_ERROR = {"tir": 0.01, "tir_ky+10": 0.10, "tir_ky-10": 0.10, "tir_c+10": 0.10, "tir_c-10": 0.10}
# Rack table for the plant on paper_car.tir: calibrated on that plant (5 speeds around 50 km/h,
# `python -m roadsim.calibrate --plant roadsim.plants.default:make --plant-arg mode=force
# --plant-arg tire_file=resources/paper_car.tir --speeds 40,45,50,55,60
# --out resources/rack_table_force_tir.json`).
TIR_TABLE = ROOT / "resources" / "rack_table_force_tir.json"

# Paper values: relative and absolute error per segment (Table 3: simulation of S1; Table 4: HIL
# of S2). Table 4's 9.4 % at μ = 0.32 does not match its own 0.017 absolute error (= 5.3 %).
PAPER = {
    ("sim", 0.85): {"small": (0.029, 0.025), "large": (0.059, 0.05)},
    ("sim", 0.32): {"small": (0.053, 0.017), "large": (0.0625, 0.02)},
    ("hil", 0.85): {"small": (0.023, 0.02), "large": (0.059, 0.05)},
    ("hil", 0.32): {"small": (0.094, 0.017), "large": (0.0625, 0.02)},
}


@dataclass(frozen=True)
class Case:
    """One run of the paper's experiments: manoeuvre, road μ, sensors, filter, plant mode, tire curve."""

    scenario: str  # S1 / S2
    mu: float
    preset: str
    filter_type: int = 1  # 1 AUKF (+rack, segmented), 0 plain UKF
    mode: str = "force"
    tire_shape: str = "mf"  # "dugoff": the attribution runs (see `attribution_cases`)
    # "": the plant's own curve, estimator Dugoff. Else the plant runs on paper_car.tir and the
    # estimator on ESTIMATOR_TIRES[tire] (see `tire_cases`).
    tire: str = ""
    plant: str = ""  # "": roadsim.plant.VehiclePlant; "brush": roadsim.plants.brush (peak physics)

    @property
    def name(self) -> str:
        """File-name-safe identifier, e.g. `S1_mu0.85_sim_aukf_force`."""
        f = "aukf" if self.filter_type == 1 else "ukf"
        shape = "" if self.tire_shape == "mf" else f"_{self.tire_shape}tire"
        tire = f"_plant-tir_est-{self.tire}" if self.tire else ""
        if self.plant:
            return f"{self.scenario}_mu{self.mu:g}_{self.preset}_{f}_{self.plant}_est-{self.tire or 'dugoff'}"
        return f"{self.scenario}_mu{self.mu:g}_{self.preset}_{f}_{self.mode}{shape}{tire}"


def segments(name: str = "S1") -> list[tuple[str, float, float]]:
    """[(segment name, t0, t1)] of a paper scenario."""
    t1 = STRAIGHT + SEGMENT
    return [("straight", 0.0, STRAIGHT), ("small", STRAIGHT, t1), ("large", t1, t1 + SEGMENT)]


def scenario(case: Case) -> Scenario:
    """The Scenario of a case: straight, then the two steering levels, noise seed 7."""
    small, large = LEVELS[case.scenario]
    prof = Steps([(0.0, 0.0), (STRAIGHT, small * DEG), (STRAIGHT + SEGMENT, large * DEG)])
    return Scenario(name=case.name, duration=STRAIGHT + 2 * SEGMENT, speed=SPEED, delta=prof,
                    mu=constant(case.mu), preset=case.preset, seed=7, segments=segments(case.scenario))


def estimator_tire_file(tire: str, base: Path = TIR) -> str:
    """The `.tir` file of an ESTIMATOR_TIRES entry: `base` itself, or a copy with one key
    scaled, written to the temporary folder."""
    edit = ESTIMATOR_TIRES[tire]
    if edit is None:
        return str(base)
    key, factor = edit
    lines = []
    for line in base.read_text().splitlines():
        name, sep, rest = line.partition("=")
        if sep and name.strip() == key:
            value = float(rest.split("$")[0])
            line = f"{name}= {value * factor!r} $ {key} x {factor} (roadsim.paper.ESTIMATOR_TIRES)"
        lines.append(line)
    path = Path(tempfile.gettempdir()) / "roadsim-tir" / f"{base.stem}_{tire}.tir"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def setup(mode: str, filter_type: int = 1, tire: str = "", tir: Path = TIR, table: Path | None = None) -> dict:
    """FMU parameters for a plant mode and estimator tire (see module docstring for why); `table`
    replaces the mode's rack table."""
    params = {"filterType": filter_type}
    if tire and tire != "dugoff":
        params["tireModel"] = 1
        params["tireFile"] = estimator_tire_file(tire, tir)
        params["tireFileError"] = TIRE_FILE_ERROR[tire]
    if mode == "force":
        params["minTireUtilisation"] = 0.1
    if table is not None:
        params["rackTableFile"] = str(table)
    elif mode != "peak" and os.path.isfile(TABLES[mode]):
        params["rackTableFile"] = str(TABLES[mode])
    return params


def cases(modes: tuple[str, ...] = ("force", "peak")) -> list[Case]:
    """Every case of the paper's tables, per plant mode: S1 AUKF, S2 AUKF and S2 plain UKF."""
    out = []
    for mode in modes:
        for preset in PRESETS:
            for mu in MUS:
                out.append(Case("S1", mu, preset, 1, mode))
                out.append(Case("S2", mu, preset, 1, mode))
                out.append(Case("S2", mu, preset, 0, mode))
    return out


def attribution_cases() -> list[Case]:
    """S1 on a plant whose tire curve is the estimator's own normalised Dugoff curve.

    Everything else stays the test plant's (combined slip, load-dependent stiffness, wheel
    spins, load-transfer lag, drag, sensors), so the difference to the Magic-Formula runs is
    the error that the tire-curve form alone causes in the small-angle AUKF.
    """
    return [Case("S1", mu, preset, 1, "force", "dugoff") for preset in PRESETS for mu in MUS]


def tire_cases(mode: str = "force") -> list[Case]:
    """S1 and S2 (AUKF + rack), sim and hil, both μ, with the plant on paper_car.tir and each
    estimator tire of ESTIMATOR_TIRES."""
    return [Case(s, mu, preset, 1, mode, tire=t) for t in ESTIMATOR_TIRES for s in LEVELS
            for preset in PRESETS for mu in MUS]


def second_plant_cases() -> list[Case]:
    """S1 (sim) on the brush plant, estimator with Dugoff and with a Magic Formula fitted to the
    brush tire (BRUSH_TIR): the small-angle check on a plant whose tire is not a Magic Formula."""
    return [Case("S1", mu, "sim", 1, "peak", tire=t, plant="brush") for t in ("tir", "dugoff") for mu in MUS]


def run_case(fmu_path: str, case: Case, csv_dir: str | None = None) -> Results:
    """Run one case; returns roadsim.driver.Results."""
    from .driver import run_scenario
    from .params import PlantParams
    from .plant import VehiclePlant

    csv_path = os.path.join(csv_dir, case.name + ".csv") if csv_dir else None
    if case.plant == "brush":
        from .plants.brush import BrushPlant

        plant = BrushPlant()
        fmu_params = plant.estimator_parameters() | setup(case.mode, case.filter_type, case.tire, BRUSH_TIR)
        return run_scenario(fmu_path, plant, scenario(case), 1e-3, fmu_params, csv_path)
    params = PlantParams.from_estimator(tire_shape=case.tire_shape,
                                        tire_file=str(TIR) if case.tire else None)
    table = TIR_TABLE if case.tire and case.mode == "force" else None
    return run_scenario(fmu_path, VehiclePlant(params, mode=case.mode), scenario(case), 1e-3,
                        setup(case.mode, case.filter_type, case.tire, table=table), csv_path)
