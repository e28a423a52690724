"""Magic-Formula-type combined-slip tire with a collapsing pneumatic trail.

Deliberately not the estimator's Dugoff model. Per wheel (all arrays broadcast, last
axis = FL, FR, RL, RR):

- theoretical slips σ_x = κ/(1+κ), σ_y = tan α/(1+κ);
- normalised slips ψ_x = C_κ σ_x / D, ψ_y = C_α σ_y / D, ψ = |(ψ_x, ψ_y)|;
- resultant F = D · sin(C·atan(Bψ − E(Bψ − atan Bψ))) with B = 1/C, so dF/dσ = C_α at
  zero slip and |F| ≤ D: the friction circle holds by construction;
- F_x = F ψ_x/ψ, F_y = F ψ_y/ψ (isotropic in normalised slip: combined slip);
- pneumatic trail t_p = t0·sqrt(Fz/Fzn)·cos(C_t·atan(B_t ψ)) and aligning moment
  M_z = −t_p F_y: the trail collapses as the tire saturates, which is what makes the
  rack force depend on μ before the lateral force does.

μ modes (method notes §7):
- `peak`  D = μ F_z; stiffnesses do not depend on μ (physical: ice and asphalt have nearly
  the same cornering stiffness).
- `force` D = F_z and every force and moment is multiplied by μ (the whole curve scales,
  CarSim-like): cornering stiffness ∝ μ, so μ is visible at small slip.
"""
from __future__ import annotations

import numpy as np

MODES = ("peak", "force")
SHAPES = ("mf", "dugoff")


def resultant(psi, c, e, shape: str = "mf"):
    """Normalised resultant force F/D over the normalised combined slip ψ (slope 1 at 0, ≤ 1).

    `mf`: sin(C atan(Bψ − E(Bψ − atan Bψ))), B = 1/C. `dugoff`: Dugoff's f(L) with L = 1/(2ψ),
    i.e. ψ up to ψ = 0.5, then 1 − 1/(4ψ) (diagnostic: the estimator's own curve).
    """
    if shape == "mf":
        bpsi = psi / c
        return np.sin(c * np.arctan(bpsi - e * (bpsi - np.arctan(bpsi))))
    if shape == "dugoff":
        return np.where(psi <= 0.5, psi, 1.0 - 0.25 / np.maximum(psi, 0.5))
    raise ValueError(f"unknown tire shape {shape!r}; use one of {SHAPES}")


def stiffness(fz, fz_nom, c_x, c_y):
    """Load-dependent slip stiffnesses per wheel: C_κ linear in load, C_α sub-linear (2r/(1+r))."""
    r = np.maximum(fz, 0.0) / fz_nom
    return c_x * r, c_y * 2.0 * r / (1.0 + r)


def forces(p, fz, kappa, tan_alpha, mu, mode: str):
    """Tire forces and aligning moment in the wheel frame.

    Returns (F_x, F_y, M_z, utilisation |F|/(μ F_z)). `p` is a PlantParams.
    """
    fz = np.maximum(fz, 0.0)
    c_k, c_a = stiffness(fz, p.nominal_load, p.c_x, p.c_y)
    denom = 1.0 + kappa
    sx = kappa / denom
    sy = tan_alpha / denom
    if mode == "peak":
        d = mu * fz
        scale = 1.0
    elif mode == "force":
        d = fz
        scale = mu
    else:
        raise ValueError(f"unknown tire mode {mode!r}; use one of {MODES}")
    d_safe = np.maximum(d, 1e-6)
    psi_x = c_k * sx / d_safe
    psi_y = c_a * sy / d_safe
    psi = np.hypot(psi_x, psi_y)
    f_res = d * resultant(psi, p.mf_c, p.mf_e, p.tire_shape)
    # F/ψ → D as ψ → 0 (slope 1 of the normalised curve at the origin).
    ratio = np.where(psi > 1e-9, f_res / np.maximum(psi, 1e-12), d)
    fx = scale * ratio * psi_x
    fy = scale * ratio * psi_y
    t_p = p.trail0 * np.sqrt(fz / p.nominal_load) * np.cos(p.trail_c * np.arctan(p.trail_b * psi))
    mz = -t_p * fy
    util = f_res / d_safe  # scale cancels: |F|/(μ F_z) in both modes
    return fx, fy, mz, util
