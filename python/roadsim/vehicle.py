"""Planar vehicle body, four wheel-spin DOFs and the steer-by-wire rack, as one ODE.

State x = [v_x, v_y, r, ω_FL, ω_FR, ω_RL, ω_RR, X_r, V_r]. Frame: x forward, y left, yaw
counter-clockwise; left wheels at y = +t/2; δ positive left, δ = rack_to_wheel · X_r on both
front wheels (parallel steer, no Ackermann: the estimator assumes the same).

Held over one communication step (zero-order hold): wheel loads, road μ per wheel, wheel
drive torques, motor torque T_m.

Rack: the shaft is treated quasi-statically (method notes §5): motor and rack move rigidly,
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
"""
from __future__ import annotations

import numpy as np

from . import tire

N_STATE = 9
VX, VY, R, W0, XR, VR = 0, 1, 2, 3, 7, 8


def wheel_positions(p):
    """(x_i, y_i) of FL, FR, RL, RR relative to the CG."""
    half = p.track / 2.0
    return np.array([p.a, p.a, -p.b, -p.b]), np.array([half, -half, half, -half])


def static_loads(p):
    g = p.mass * p.gravity / (2.0 * p.wheelbase)
    return np.array([g * p.b, g * p.b, g * p.a, g * p.a])


def loads(p, ax, ay):
    """Quasi-static wheel loads from body accelerations (a_y > 0 left turn unloads the left wheels)."""
    fz = static_loads(p).copy()
    dlong = p.mass * ax * p.h_cg / (2.0 * p.wheelbase)
    dlat = p.mass * ay * p.h_cg / p.track
    fz += np.array([-dlong, -dlong, dlong, dlong])
    kf = p.roll_stiffness_front
    fz += np.array([-kf * dlat, kf * dlat, -(1 - kf) * dlat, (1 - kf) * dlat])
    return np.maximum(fz, 0.0)


def evaluate(p, x, fz, mu, t_wheel, t_motor, mode):
    """Time derivative of a batch of states x (shape (n, 9)) and the tire/rack quantities.

    Returns (xdot, aux) where aux holds per-state arrays: body forces, rack force, slips.
    """
    x = np.atleast_2d(x)
    vx, vy, r = x[:, VX:VX + 1], x[:, VY:VY + 1], x[:, R:R + 1]
    omega = x[:, W0:W0 + 4]
    xr, vr = x[:, XR], x[:, VR]
    px, py = wheel_positions(p)
    delta = p.rack_to_wheel * xr
    steer = np.zeros((x.shape[0], 4))
    steer[:, 0] = delta
    steer[:, 1] = delta
    cs, sn = np.cos(steer), np.sin(steer)
    # Contact-point velocity in the body frame, then in each wheel frame.
    vwx = vx - r * py
    vwy = vy + r * px
    v_long = vwx * cs + vwy * sn
    v_lat = -vwx * sn + vwy * cs
    v_ref = np.maximum(np.abs(v_long), p.v_reg)
    kappa = (omega * p.wheel_radius - v_long) / v_ref
    tan_alpha = -v_lat / v_ref
    fx, fy, mz, util = tire.forces(p, fz, kappa, tan_alpha, mu, mode)
    fX = fx * cs - fy * sn
    fY = fx * sn + fy * cs
    drag = 0.5 * p.air_density * p.drag_area * vx[:, 0] * np.abs(vx[:, 0])
    sum_x = fX.sum(axis=1)
    sum_y = fY.sum(axis=1)
    mom = (px * fY - py * fX).sum(axis=1)
    # Kingpin moments of the front wheels → rack force through the steering arm 1/rack_to_wheel.
    m_kp = -mz[:, :2] + p.caster_trail * fy[:, :2] + p.kingpin_jacking * fz[:2] * np.sin(delta)[:, None]
    f_rack = p.rack_to_wheel * m_kp.sum(axis=1)
    # Rolling resistance as a wheel moment, smoothed through zero spin.
    m_rr = p.rolling_resistance * fz * p.wheel_radius * np.tanh(omega / 0.5)

    xdot = np.empty_like(x)
    xdot[:, VX] = (sum_x - drag) / p.mass + r[:, 0] * vy[:, 0]
    xdot[:, VY] = sum_y / p.mass - r[:, 0] * vx[:, 0]
    xdot[:, R] = mom / p.i_z
    xdot[:, W0:W0 + 4] = (t_wheel - p.wheel_radius * fx - m_rr) / p.wheel_inertia
    xdot[:, XR] = vr
    xdot[:, VR] = (t_motor * p.rack_gain - p.rack_damping_eq * vr - f_rack) / p.rack_mass_eq
    aux = dict(
        ax=(sum_x - drag) / p.mass, ay=sum_y / p.mass, f_rack=f_rack, fx=fx, fy=fy, mz=mz,
        util=util, kappa=kappa, alpha=np.arctan(tan_alpha), delta=delta,
    )
    return xdot, aux


def jacobian(p, x, fz, mu, t_wheel, t_motor, mode):
    """Finite-difference Jacobian ∂f/∂x (one batched evaluation of the 9 perturbed states)."""
    scale = np.array([1.0, 0.1, 0.1, 10.0, 10.0, 10.0, 10.0, 1e-3, 1e-2])
    h = 1e-7 * np.maximum(np.abs(x), scale)
    fb, _ = evaluate(p, np.vstack([x, x + np.diag(h)]), fz, mu, t_wheel, t_motor, mode)
    return ((fb[1:] - fb[0]) / h[:, None]).T


def input_gain(p, d_wheel, d_motor):
    """Change of xdot for a change of the (linear) torque inputs: wheel torques and T_m."""
    out = np.zeros(N_STATE)
    out[W0:W0 + 4] = d_wheel / p.wheel_inertia
    out[VR] = d_motor * p.rack_gain / p.rack_mass_eq
    return out


ROS2_GAMMA = 1.0 + 1.0 / np.sqrt(2.0)


def ros2_matrix(jac, dt):
    """W⁻¹ = (I − γ dt J)⁻¹ of the ROS2 step (reused while the Jacobian is)."""
    return np.linalg.inv(np.eye(N_STATE) - ROS2_GAMMA * dt * jac)


def ros2_step(p, x, dt, fz, mu, t_wheel, t_motor, mode, w_inv, f0=None):
    """One L-stable 2-stage Rosenbrock step (ROS2, γ = 1 + 1/√2, Verwer et al. 1999).

    The longitudinal slip dynamics are stiff (C_κ R²/(I_w v) ≈ 10⁵ 1/s with Table 2's C_x), so
    explicit schemes at 1 ms fail; ROS2 is second order on the slow body and rack modes and damps
    the stiff slip mode to its quasi-static value. ROS2 keeps order 2 for any approximation of
    the Jacobian (it is a W-method), so `w_inv` (`ros2_matrix`) may be a few steps old. `f0`, if
    given, is f(x) with these inputs (saves one evaluation).
    """
    if f0 is None:
        f0 = evaluate(p, x, fz, mu, t_wheel, t_motor, mode)[0][0]
    k1 = w_inv @ f0
    f1, _ = evaluate(p, x + dt * k1, fz, mu, t_wheel, t_motor, mode)
    k2 = w_inv @ (f1[0] - 2.0 * k1)
    return x + dt * (1.5 * k1 + 0.5 * k2)
