"""Magic-Formula-type combined-slip tire with a collapsing pneumatic trail.

Deliberately not the estimator's Dugoff model. Per wheel:

- theoretical slips σ_x = κ/(1+κ), σ_y = tan α/(1+κ);
- normalised slips ψ_x = C_κ σ_x / D, ψ_y = C_α σ_y / D, ψ = |(ψ_x, ψ_y)|;
- resultant F = D · sin(C·atan(Bψ − E(Bψ − atan Bψ))) with B = 1/C, so dF/dσ = C_α at
  zero slip and |F| ≤ D: the friction circle holds by construction;
- F_x = F ψ_x/ψ, F_y = F ψ_y/ψ (isotropic in normalised slip: combined slip);
- pneumatic trail t_p = t0·sqrt(Fz/Fzn)·cos(C_t·atan(B_t ψ)) and aligning moment
  M_z = −t_p F_y: the trail collapses as the tire saturates, which is what makes the
  rack force depend on μ before the lateral force does.

μ modes (docs/experiments.md, The plant):
- `peak`  D = μ F_z; stiffnesses do not depend on μ (physical: ice and asphalt have nearly
  the same cornering stiffness).
- `force` D = F_z and every force and moment is multiplied by μ (the whole curve scales,
  CarSim-like): cornering stiffness ∝ μ, so μ is visible at small slip.

The kernels are scalar and compiled with numba (`wheel_forces` is called from `vehicle`'s
compiled ODE); `forces` and `resultant` are their array forms for tests and analysis.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike

# The μ modes and curve names live with the numbers that select them (PlantParams.packed
# validates and packs them); they are re-exported here, where the kernels read them.
from .params import MODES, SHAPES, PlantParams, shape_index
from .tir import plant_wheel

__all__ = ["MODES", "SHAPES", "shape_index", "resultant_one", "stiffness", "wheel_forces", "forces",
           "resultant"]


@njit(cache=True)
def resultant_one(psi: float, c: float, e: float, shape: int) -> float:
    """Normalised resultant force F/D over the normalised combined slip ψ (slope 1 at 0, ≤ 1).

    shape 0 (`mf`): sin(C atan(Bψ − E(Bψ − atan Bψ))), B = 1/C. shape 1 (`dugoff`): Dugoff's
    f(L) with L = 1/(2ψ), i.e. ψ up to ψ = 0.5, then 1 − 1/(4ψ) (diagnostic: the estimator's
    own curve).
    """
    if shape == 0:
        bpsi = psi / c
        return math.sin(c * math.atan(bpsi - e * (bpsi - math.atan(bpsi))))
    return psi if psi <= 0.5 else 1.0 - 0.25 / max(psi, 0.5)


@njit(cache=True)
def stiffness(fz: float, fz_nom: float, c_x: float, c_y: float) -> tuple[float, float]:
    """Load-dependent slip stiffnesses (C_κ, C_α): C_κ linear in load, C_α sub-linear (2r/(1+r))."""
    r = max(fz, 0.0) / fz_nom
    return c_x * r, c_y * 2.0 * r / (1.0 + r)


@njit(cache=True)
def wheel_forces(q: np.void, fz: float, kappa: float, tan_alpha: float,
                 mu: float) -> tuple[float, float, float, float]:
    """(F_x, F_y, M_z, utilisation |F|/(μ F_z)) of one tire, in its wheel frame.

    `q` is the record of `PlantParams.packed` (the tire's numbers, μ mode and curve shape).
    """
    if q.tir_on:
        return plant_wheel(q, fz, kappa, tan_alpha, mu)
    fz = max(fz, 0.0)
    c_k, c_a = stiffness(fz, q.nominal_load, q.c_x, q.c_y)
    denom = 1.0 + kappa
    sx = kappa / denom
    sy = tan_alpha / denom
    if q.force_mode:
        d = fz
        scale = mu
    else:
        d = mu * fz
        scale = 1.0
    d_safe = max(d, 1e-6)
    psi_x = c_k * sx / d_safe
    psi_y = c_a * sy / d_safe
    psi = math.hypot(psi_x, psi_y)
    f_res = d * resultant_one(psi, q.mf_c, q.mf_e, q.shape)
    # F/ψ → D as ψ → 0 (slope 1 of the normalised curve at the origin).
    ratio = f_res / max(psi, 1e-12) if psi > 1e-9 else d
    fx = scale * ratio * psi_x
    fy = scale * ratio * psi_y
    t_p = q.trail0 * math.sqrt(fz / q.nominal_load) * math.cos(q.trail_c * math.atan(q.trail_b * psi))
    mz = -t_p * fy
    util = f_res / d_safe  # scale cancels: |F|/(μ F_z) in both modes
    return fx, fy, mz, util


@njit(cache=True)
def _forces_flat(packed, fz, kappa, tan_alpha, mu, out):
    q = packed[0]
    for i in range(fz.size):
        out[0, i], out[1, i], out[2, i], out[3, i] = wheel_forces(q, fz[i], kappa[i], tan_alpha[i], mu[i])


@njit(cache=True)
def _resultant_flat(psi, c, e, shape, out):
    for i in range(psi.size):
        out[i] = resultant_one(psi[i], c, e, shape)


def forces(p: PlantParams, fz: ArrayLike, kappa: ArrayLike, tan_alpha: ArrayLike, mu: ArrayLike,
           mode: str) -> tuple[np.ndarray, ...]:
    """Array form of `wheel_forces` for a PlantParams `p`; the arguments broadcast.

    Returns (F_x, F_y, M_z, utilisation), each of the broadcast shape.
    """
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (fz, kappa, tan_alpha, mu)))
    flat = [np.ascontiguousarray(a).ravel() for a in arrays]
    out = np.empty((4, flat[0].size))
    _forces_flat(p.packed(mode), *flat, out)
    return tuple(row.reshape(arrays[0].shape) for row in out)


def resultant(psi: ArrayLike, c: float, e: float, shape: str = "mf") -> np.ndarray:
    """Array form of `resultant_one`, with the curve by name (`mf` or `dugoff`)."""
    psi = np.asarray(psi, dtype=float)
    out = np.empty(psi.size)
    _resultant_flat(np.ascontiguousarray(psi).ravel(), float(c), float(e), shape_index(shape), out)
    return out.reshape(psi.shape)
