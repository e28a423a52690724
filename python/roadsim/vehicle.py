"""Planar vehicle body, four wheel-spin DOFs and the steer-by-wire rack, as one ODE.

State x = [v_x, v_y, r, ω_FL, ω_FR, ω_RL, ω_RR, X_r, V_r]. Frame: x forward, y left, yaw
counter-clockwise; left wheels at y = +t/2; δ positive left, δ = rack_to_wheel · X_r on both
front wheels (parallel steer, no Ackermann: the estimator assumes the same).

Held over one communication step (zero-order hold): wheel loads, road μ per wheel, wheel
drive torques, motor torque T_m.

Rack: the shaft is treated quasi-statically (docs/experiments.md, The plant): motor and rack move rigidly,
    (m_r + J_m (G_m/r_p)²) Ẍ_r + (B_r + B_m (G_m/r_p)²) Ẋ_r + F_e = T_m G_m/r_p,
and `actuator.shaft_twist` adds the twist T_shaft/K_m back to the motor angle. The shaft's
32 kHz mode is singularly perturbed away; its static effect is kept.

Rack force F_e (tire side, resisting, positive for positive δ in steady cornering): the
kingpin moment of each front wheel through the steering arm. By virtual work,
F_e dX_r = Σ M_kp dδ, so the effective steering arm is 1/rack_to_wheel (0.125 m at 8 rad/m):
    M_kp = (t_p + t_c) F_y + k_j F_z sin δ
with t_p the pneumatic trail (aligning moment M_z = −t_p F_y), t_c the caster (mechanical)
trail and k_j F_z sin δ the kingpin-inclination weight-jacking moment, which restores
towards straight ahead on both wheels and does not depend on μ.

The ODE, its Jacobian and the ROS2 step are scalar numba kernels on one state vector; the
numbers come in as the record of `PlantParams.packed`. Per-state quantities the plant reports
(accelerations, rack force, per-wheel forces and slips) are written to an `aux` vector laid out
by the AUX_* indices below.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from .tire import wheel_forces

if TYPE_CHECKING:
    from .params import PlantParams

N_STATE = 9
VX, VY, R, W0, XR, VR = 0, 1, 2, 3, 7, 8
# aux layout: scalars, then FL, FR, RL, RR blocks of each per-wheel quantity.
AUX_AX, AUX_AY, AUX_F_RACK, AUX_DELTA = 0, 1, 2, 3
AUX_FX, AUX_FY, AUX_MZ, AUX_UTIL, AUX_KAPPA, AUX_ALPHA = 4, 8, 12, 16, 20, 24
N_AUX = 28
# Finite-difference scales of the Jacobian per state (h = 1e-7 · max(|x|, scale)).
FD_SCALE = np.array([1.0, 0.1, 0.1, 10.0, 10.0, 10.0, 10.0, 1e-3, 1e-2])
ROS2_GAMMA = 1.0 + 1.0 / math.sqrt(2.0)


@njit(cache=True)
def loads(packed: np.ndarray, ax: float, ay: float, fz: np.ndarray) -> None:
    """Quasi-static wheel loads into `fz` from body accelerations (a_y > 0 unloads the left wheels)."""
    q = packed[0]
    g = q.mass * q.gravity / (2.0 * q.wheelbase)
    dlong = q.mass * ax * q.h_cg / (2.0 * q.wheelbase)
    dlat = q.mass * ay * q.h_cg / q.track
    kf = q.roll_stiffness_front
    fz[0] = max(g * q.b - dlong - kf * dlat, 0.0)
    fz[1] = max(g * q.b - dlong + kf * dlat, 0.0)
    fz[2] = max(g * q.a + dlong - (1 - kf) * dlat, 0.0)
    fz[3] = max(g * q.a + dlong + (1 - kf) * dlat, 0.0)


def static_loads(p: PlantParams) -> np.ndarray:
    """Wheel loads FL, FR, RL, RR at rest [N] of a PlantParams `p`."""
    fz = np.empty(4)
    loads(p.packed("peak"), 0.0, 0.0, fz)
    return fz


@njit(cache=True)
def evaluate(packed: np.ndarray, x: np.ndarray, fz: np.ndarray, mu: np.ndarray, t_wheel: float,
             t_motor: float, xdot: np.ndarray, aux: np.ndarray) -> None:
    """Time derivative of the state `x` into `xdot`, and the tire/rack quantities into `aux`.

    fz, mu: per-wheel loads and road μ; t_wheel: drive torque on each wheel; t_motor: T_m.
    """
    q = packed[0]
    vx, vy, r = x[VX], x[VY], x[R]
    half = q.track / 2.0
    delta = q.rack_to_wheel * x[XR]
    cs_f, sn_f = math.cos(delta), math.sin(delta)
    sum_x = sum_y = mom = m_kp = 0.0
    for i in range(4):
        px = q.a if i < 2 else -q.b
        py = half if i % 2 == 0 else -half
        cs, sn = (cs_f, sn_f) if i < 2 else (1.0, 0.0)
        # Contact-point velocity in the body frame, then in the wheel frame.
        vwx = vx - r * py
        vwy = vy + r * px
        v_long = vwx * cs + vwy * sn
        v_lat = -vwx * sn + vwy * cs
        v_ref = max(abs(v_long), q.v_reg)
        omega = x[W0 + i]
        kappa = (omega * q.wheel_radius - v_long) / v_ref
        tan_alpha = -v_lat / v_ref
        fx, fy, mz, util = wheel_forces(q, fz[i], kappa, tan_alpha, mu[i])
        f_x = fx * cs - fy * sn
        f_y = fx * sn + fy * cs
        sum_x += f_x
        sum_y += f_y
        mom += px * f_y - py * f_x
        if i < 2:
            # Kingpin moment of a front wheel; the rack sees it through the steering arm 1/rack_to_wheel.
            m_kp += -mz + q.caster_trail * fy + q.kingpin_jacking * fz[i] * math.sin(delta)
        # Rolling resistance as a wheel moment, smoothed through zero spin.
        m_rr = q.rolling_resistance * fz[i] * q.wheel_radius * math.tanh(omega / 0.5)
        xdot[W0 + i] = (t_wheel - q.wheel_radius * fx - m_rr) / q.wheel_inertia
        aux[AUX_FX + i], aux[AUX_FY + i], aux[AUX_MZ + i] = fx, fy, mz
        aux[AUX_UTIL + i], aux[AUX_KAPPA + i], aux[AUX_ALPHA + i] = util, kappa, math.atan(tan_alpha)
    drag = 0.5 * q.air_density * q.drag_area * vx * abs(vx)
    f_rack = q.rack_to_wheel * m_kp
    vr = x[VR]
    xdot[VX] = (sum_x - drag) / q.mass + r * vy
    xdot[VY] = sum_y / q.mass - r * vx
    xdot[R] = mom / q.i_z
    xdot[XR] = vr
    xdot[VR] = (t_motor * q.rack_gain - q.rack_damping_eq * vr - f_rack) / q.rack_mass_eq
    aux[AUX_AX] = (sum_x - drag) / q.mass
    aux[AUX_AY] = sum_y / q.mass
    aux[AUX_F_RACK] = f_rack
    aux[AUX_DELTA] = delta


@njit(cache=True)
def jacobian(packed: np.ndarray, x: np.ndarray, fz: np.ndarray, mu: np.ndarray, t_wheel: float,
             t_motor: float, jac: np.ndarray) -> None:
    """Finite-difference Jacobian ∂f/∂x into `jac` (forward differences, FD_SCALE steps)."""
    f_base = np.empty(N_STATE)
    f_pert = np.empty(N_STATE)
    aux = np.empty(N_AUX)
    xp = x.copy()
    evaluate(packed, x, fz, mu, t_wheel, t_motor, f_base, aux)
    for j in range(N_STATE):
        h = 1e-7 * max(abs(x[j]), FD_SCALE[j])
        xp[j] = x[j] + h
        evaluate(packed, xp, fz, mu, t_wheel, t_motor, f_pert, aux)
        xp[j] = x[j]
        for i in range(N_STATE):
            jac[i, j] = (f_pert[i] - f_base[i]) / h


def ros2_matrix(jac: np.ndarray, dt: float) -> np.ndarray:
    """W⁻¹ = (I − γ dt J)⁻¹ of the ROS2 step (reused while the Jacobian is)."""
    return np.linalg.inv(np.eye(N_STATE) - ROS2_GAMMA * dt * jac)


@njit(cache=True)
def _mat_vec(m, v, out):
    for i in range(N_STATE):
        acc = 0.0
        for j in range(N_STATE):
            acc += m[i, j] * v[j]
        out[i] = acc


@njit(cache=True)
def advance(packed: np.ndarray, x: np.ndarray, dt: float, fz: np.ndarray, mu: np.ndarray, t_wheel: float,
            t_motor: float, w_inv: np.ndarray, f0: np.ndarray | None, xdot: np.ndarray,
            aux: np.ndarray) -> None:
    """One L-stable 2-stage Rosenbrock step (ROS2, γ = 1 + 1/√2, Verwer et al. 1999) of `x` in
    place, then the next step's loads into `fz` and f(x) with them into `xdot`, `aux`.

    The longitudinal slip dynamics are stiff (C_κ R²/(I_w v) ≈ 10⁵ 1/s with Table 2's C_x), so
    explicit schemes at 1 ms fail; ROS2 is second order on the slow body and rack modes and damps
    the stiff slip mode to its quasi-static value. ROS2 keeps order 2 for any approximation of
    the Jacobian (it is a W-method), so `w_inv` (`ros2_matrix`) may be a few steps old. `f0` is
    f(x) with these inputs, or None to evaluate it here.

    The loads are quasi-static from the accelerations at the step's start (`aux` on entry):
    load transfer lagged one step breaks the algebraic loop (it stands in for the suspension's
    much slower dynamics).
    """
    ax, ay = aux[AUX_AX], aux[AUX_AY]
    if f0 is None:
        f0 = np.empty(N_STATE)
        evaluate(packed, x, fz, mu, t_wheel, t_motor, f0, aux)
    k1 = np.empty(N_STATE)
    k2 = np.empty(N_STATE)
    x1 = np.empty(N_STATE)
    _mat_vec(w_inv, f0, k1)
    for i in range(N_STATE):
        x1[i] = x[i] + dt * k1[i]
    f1 = np.empty(N_STATE)
    evaluate(packed, x1, fz, mu, t_wheel, t_motor, f1, aux)
    for i in range(N_STATE):
        f1[i] -= 2.0 * k1[i]
    _mat_vec(w_inv, f1, k2)
    for i in range(N_STATE):
        x[i] += dt * (1.5 * k1[i] + 0.5 * k2[i])
    loads(packed, ax, ay, fz)
    evaluate(packed, x, fz, mu, t_wheel, t_motor, xdot, aux)


@njit(cache=True)
def torque_step_f0(packed: np.ndarray, xdot: np.ndarray, d_wheel: float, d_motor: float, f0: np.ndarray) -> None:
    """f(x) after a change of the (linear) torque inputs, from f(x) before it (`xdot`)."""
    q = packed[0]
    for i in range(N_STATE):
        f0[i] = xdot[i]
    for i in range(4):
        f0[W0 + i] += d_wheel / q.wheel_inertia
    f0[VR] += d_motor * q.rack_gain / q.rack_mass_eq
