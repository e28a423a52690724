"""Held steady states: the reference a calibrated table must match.

At a held δ the car settles into steady cornering; the ESO rackForce averaged over the last
WINDOW seconds is what the table claims for that (v, μ, δ). δ ramps in RAMP s and is held;
past the tire peak a lightly damped yaw mode rings for ~10 s on the first plant, so the hold
lasts DURATION s.
"""
from __future__ import annotations

import numpy as np

from ..scenario import Scenario, constant
from . import checks
from .protocol import PlantSpec, plant_facts
from .sweep import SPEED_BANDWIDTH, STEP, close_plant, record_run

DURATION = 20.0
WINDOW = 5.0
RAMP = 2.0


def held_force(spec: PlantSpec, fmu_path: str, speed: float, mu: float, angle: float,
               est_params: dict | None = None) -> dict:
    """{"force": mean ESO rackForce at the held δ, "steady": the self-checks passed}."""
    plant = spec.build()
    facts = plant_facts(plant, spec, None)
    if facts.speed_hold:
        plant.hold_speed(SPEED_BANDWIDTH)
    sc = Scenario(name="held", duration=DURATION, speed=speed, mu=constant(mu), preset="none",
                  delta=lambda t: min(t / RAMP, 1.0) * angle)
    params = facts.fmu_parameters(est_params)
    rec = record_run(plant, fmu_path, params, sc, facts.name, watch=False)
    close_plant(plant)
    last = rec["time"] >= DURATION - WINDOW
    bad = checks.violations({k: v[last] for k, v in rec["inputs"].items()}, rec["delta_cmd"][last],
                            rec["force"][last], speed, STEP)
    return {"force": float(np.mean(rec["force"][last])),
            "steady": not any(m.any() for m in bad.values())}
