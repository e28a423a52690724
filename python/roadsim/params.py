"""Vehicle and actuator numbers shared with the estimator, read from its interface.

The estimator's parameter table (`src/estimator/params.rs`) is the single source of truth for
Table 1/2, I_z and the kinematic ratio δ = rackToWheelRatio · X_r; the committed
modelDescription.xml is generated from it, and the plant reads the same defaults from there
(or from a built FMU's), so the two can never silently disagree. Numbers the paper does not
give and only the plant needs (wheel inertia, trails, aero, ...) live in `PlantParams` with
their justification.
"""
from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from . import model_description, tir
from .model_description import ROOT

__all__ = ["ROOT", "MODES", "SHAPES", "DerivedQuantities", "PlantParams", "estimator_defaults", "fmu_defaults",
           "shape_index"]

# The tire's μ modes (`PlantParams.packed`'s `mode`; docs in roadsim.tire) and resultant-curve
# shapes (`PlantParams.tire_shape`). Their one home: roadsim.tire imports them from here.
MODES = ("peak", "force")
SHAPES = ("mf", "dugoff")


def shape_index(shape: str) -> int:
    """Index of a resultant-curve name in SHAPES (the form the kernels take)."""
    if shape not in SHAPES:
        raise ValueError(f"unknown tire shape {shape!r}; use one of {SHAPES}")
    return SHAPES.index(shape)


def estimator_defaults(source: str | Path = model_description.COMMITTED) -> dict[str, float]:
    """FMI name -> default of every numeric parameter, from the committed modelDescription.xml."""
    return model_description.parameter_defaults(source)


def fmu_defaults(fmu_path: str) -> dict[str, float]:
    """FMI name -> start value of every numeric parameter in a built FMU's modelDescription."""
    return model_description.parameter_defaults(fmu_path)


class DerivedQuantities:
    """Quantities every plant's parameter set derives from its fields the same way (mass, a, b,
    gravity, g_m, r_p, m_r, j_m, b_r, b_m)."""

    @property
    def wheelbase(self) -> float:
        """a + b [m]."""
        return self.a + self.b

    @property
    def rack_gain(self) -> float:
        """G_m / r_p: motor angle per rack metre [rad/m]."""
        return self.g_m / self.r_p

    @property
    def rack_mass_eq(self) -> float:
        """Motor and rack seen rigidly from the rack (quasi-static shaft) [kg]."""
        return self.m_r + self.j_m * self.rack_gain**2

    @property
    def rack_damping_eq(self) -> float:
        """Motor and rack damping seen rigidly from the rack [N s/m]."""
        return self.b_r + self.b_m * self.rack_gain**2

    @property
    def nominal_load(self) -> float:
        """Static load of one wheel of an evenly loaded car, m g / 4 [N] (the tire's F_z,nom)."""
        return self.mass * self.gravity / 4.0


@dataclass(frozen=True)
class PlantParams(DerivedQuantities):
    """Every number of the plant. Shared ones come from the estimator's table (`from_estimator`)."""

    # --- shared with the estimator (Table 1, Table 2, I_z, kinematic ratio) ---
    mass: float
    a: float
    b: float
    h_cg: float
    track: float
    wheel_radius: float
    c_x: float  # longitudinal slip stiffness per wheel at the nominal load [N per unit slip]
    c_y: float  # cornering stiffness per wheel at the nominal load [N/rad]
    i_z: float
    gravity: float
    j_m: float
    b_m: float
    k_m: float
    g_m: float
    r_p: float
    m_r: float
    b_r: float
    rack_to_wheel: float  # δ = rack_to_wheel · X_r [rad/m]

    # --- plant-only choices (not in the paper) ---
    wheel_inertia: float = 1.2  # wheel + brake disc + half shaft [kg m²], typical passenger car
    roll_stiffness_front: float = 0.55  # front share of lateral load transfer (front-heavy roll stiffness)
    # Magic-Formula shape of the resultant force vs normalised combined slip (C: shape, E: curvature).
    mf_c: float = 1.4
    mf_e: float = -0.3
    # Shape of the resultant-force curve: "mf" (the test plant) or "dugoff" (diagnostic only: the
    # estimator's own normalised Dugoff curve, to attribute the AUKF's small-angle error to the
    # tire-model form; see docs/experiments.md).
    tire_shape: str = "mf"
    # A `.tir` Magic Formula file for the tire forces instead of the curve above (roadsim.tir).
    tire_file: str | None = None
    # Pneumatic trail t_p = t0·sqrt(Fz/Fzn)·cos(C_t·atan(B_t·ψ)): zero at ψ = 2.5, just before the
    # force peak (ψ ≈ 2.9), slightly negative beyond, as measured tires do.
    trail0: float = 0.035  # [m]
    trail_c: float = 1.2
    trail_b: float = 1.49
    caster_trail: float = 0.020  # mechanical trail [m]
    kingpin_jacking: float = 0.0067  # scrub radius 0.03 m · sin(13° KPI) [m]: weight-jacking arm
    rolling_resistance: float = 0.012
    drag_area: float = 0.66  # C_d·A [m²]
    air_density: float = 1.2
    # Tire slip regularisation speed: below it slips are computed against this speed, which makes
    # the tire a damper (no spurious slip at standstill).
    v_reg: float = 0.5  # [m/s]
    # Actuator limits and position controller (δ tracking).
    motor_torque_max: float = 10.0  # [N m]
    steer_bandwidth_hz: float = 10.0
    steer_damping: float = 0.8
    steer_integral: float = 6.0  # integral corner [1/s]
    steer_deriv_tau: float = 0.004  # derivative filter [s]
    steer_rate_max: float = 0.7  # reference slew rate of δ [rad/s] (40°/s at the road wheels)
    steer_acc_max: float = 20.0  # reference acceleration of δ [rad/s²]
    # Drive/brake PI on v_x, equal torque on the four wheels (AWD keeps it symmetric).
    speed_kp: float = 2.0  # [1/s] (times m·R)
    speed_ki: float = 1.0  # [1/s²] (times m·R)
    drive_torque_max: float = 1500.0  # per wheel [N m]

    def packed(self, mode: str) -> np.ndarray:
        """Every number as a one-element structured array, the form the compiled kernels take.

        Fields: the float fields above, the derived quantities (wheelbase, rack_gain, ...), the
        `.tir` coefficients `tir_*` (`roadsim.tir.packed_values`, zeros without `tire_file`),
        `force_mode` (1 for μ mode `force`, 0 for `peak`) and `shape` (index in SHAPES).
        """
        if mode not in MODES:
            raise ValueError(f"unknown tire mode {mode!r}; use one of {MODES}")
        values = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("tire_shape", "tire_file")}
        values.update(tir.packed_values(self.tire_file))
        values.update(wheelbase=self.wheelbase, rack_gain=self.rack_gain, rack_mass_eq=self.rack_mass_eq,
                      rack_damping_eq=self.rack_damping_eq, nominal_load=self.nominal_load)
        dtype = [(k, np.float64) for k in values] + [("force_mode", np.int64), ("shape", np.int64)]
        out = np.zeros(1, dtype=dtype)
        for k, v in values.items():
            out[k] = v
        out["force_mode"] = mode == "force"
        out["shape"] = shape_index(self.tire_shape)
        return out

    @classmethod
    def from_values(cls, v: dict[str, float], **overrides: float | str) -> PlantParams:
        """Shared numbers from a dict keyed by FMI parameter names; `overrides` by field name."""
        names = dict(
            mass="vehicleMass", a="cgToFrontAxle", b="cgToRearAxle", h_cg="cgHeight",
            track="trackWidth", wheel_radius="wheelRadius", c_x="longitudinalStiffness",
            c_y="corneringStiffness", i_z="yawInertia", gravity="gravity", j_m="motorInertia",
            b_m="motorDamping", k_m="shaftStiffness", g_m="gearboxRatio", r_p="pinionRadius",
            m_r="rackMass", b_r="rackDamping", rack_to_wheel="rackToWheelRatio",
        )
        return cls(**{k: float(v[n]) for k, n in names.items()}, **overrides)

    @classmethod
    def from_estimator(cls, **overrides: float | str) -> PlantParams:
        """Shared numbers from the committed modelDescription.xml; plant-only ones from the defaults above."""
        return cls.from_values(estimator_defaults(), **overrides)

    @classmethod
    def from_fmu(cls, fmu_path: str, **overrides: float | str) -> PlantParams:
        """Shared numbers from an FMU's modelDescription start values."""
        return cls.from_values(fmu_defaults(fmu_path), **overrides)
