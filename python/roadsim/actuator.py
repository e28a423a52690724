"""Steer-by-wire actuator: δ position controller, quasi-static shaft, and the speed controller.

The actuator's mechanics (Table 1) are integrated in `vehicle.evaluate` with the shaft treated
quasi-statically; this module holds the digital controllers (sampled at the communication
step, zero-order hold) and the shaft twist that turns the rigid motion back into θ_m.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .params import PlantParams


def shaft_twist(p: PlantParams, rack_acc: float, rack_vel: float, f_rack: float) -> float:
    """Static shaft twist θ_m − G_m X_r / r_p [rad].

    From the rack equation, the shaft torque is T_s = (m_r Ẍ_r + B_r Ẋ_r + F_e) r_p / G_m and
    the twist is T_s / K_m (≈ 7·10⁻⁵ rad at 1.4 N·m).
    """
    return (p.m_r * rack_acc + p.b_r * rack_vel + f_rack) / p.rack_gain / p.k_m


class SteerController:
    """PID on the rack position that makes δ = rack_to_wheel · X_r track a commanded δ.

    Gains place the rigid motor+rack (mass M = m_r + J_m (G_m/r_p)², damping B) at the natural
    frequency `steer_bandwidth_hz` with damping `steer_damping`; the integrator carries the
    steady rack force. The derivative acts on the filtered measured position; T_m saturates at
    `motor_torque_max` with conditional integration (anti-windup). The reference is shaped with
    a slew-rate limit `steer_rate_max` (a production SbW road-wheel rate) and an acceleration
    limit `steer_acc_max` (about half of what the torque limit can give the 3.8 t equivalent
    rack), so a commanded step becomes the actuator's real, rate- and torque-limited response.
    """

    def __init__(self, p: PlantParams):
        self.p = p
        w = 2.0 * math.pi * p.steer_bandwidth_hz
        m = p.rack_mass_eq
        self.kp = m * w * w
        self.kd = max(2.0 * p.steer_damping * w * m - p.rack_damping_eq, 0.0)
        self.ki = self.kp * p.steer_integral
        self.reset(0.0)

    def reset(self, x_r: float, rack_force: float = 0.0) -> None:
        """Hold rack position `x_r` at rest, the integrator carrying `rack_force`."""
        self.integral = rack_force / self.ki
        self.ref = x_r * self.p.rack_to_wheel
        self.ref_rate = 0.0
        self.x_prev = x_r
        self.v_filt = 0.0

    def command(self, delta_ref: float, x_r_meas: float, dt: float) -> float:
        """Motor torque T_m [N m] for the commanded δ, from the measured rack position."""
        p = self.p
        v_raw = (x_r_meas - self.x_prev) / dt
        self.x_prev = x_r_meas
        self.v_filt += (v_raw - self.v_filt) * dt / (p.steer_deriv_tau + dt)
        # Reference shaping: slew-rate and acceleration limited, braking in time to stop at δ_cmd.
        gap = delta_ref - self.ref
        v_goal = math.copysign(min(p.steer_rate_max, math.sqrt(2.0 * p.steer_acc_max * abs(gap))), gap)
        dv = p.steer_acc_max * dt
        self.ref_rate += max(-dv, min(dv, v_goal - self.ref_rate))
        if abs(self.ref_rate * dt) >= abs(gap):
            self.ref, self.ref_rate = delta_ref, 0.0
        else:
            self.ref += self.ref_rate * dt
        v_ref = self.ref_rate / p.rack_to_wheel
        err = self.ref / p.rack_to_wheel - x_r_meas
        # PD on the tracking error plus the damping feed-forward of the reference velocity.
        force = (self.kp * err + self.ki * self.integral + self.kd * (v_ref - self.v_filt)
                 + p.rack_damping_eq * v_ref)
        torque = force / p.rack_gain
        limit = p.motor_torque_max
        saturated = abs(torque) > limit
        if not saturated or (torque > 0) != (err > 0):
            self.integral += err * dt
        return max(-limit, min(limit, torque))


class SpeedController:
    """PI drive/brake torque that holds the set speed, equal on the four wheels.

    Gains are scaled by m·R so `speed_kp` [1/s] is the speed loop's bandwidth; the feed-forward
    covers aero drag and rolling resistance so straight running starts in equilibrium, and a
    set speed that changes (a braking profile) with m·R times its rate.
    """

    def __init__(self, p: PlantParams):
        self.p = p
        self.integral = 0.0

    def reset(self) -> None:
        """Clear the integrator."""
        self.integral = 0.0

    def feedforward(self, v: float) -> float:
        """Total wheel torque [N m] that holds speed `v` against aero drag and rolling resistance."""
        p = self.p
        drag = 0.5 * p.air_density * p.drag_area * v * abs(v)
        roll = p.rolling_resistance * p.mass * p.gravity * math.tanh(v / 0.5 / p.wheel_radius)
        return (drag + roll) * p.wheel_radius

    def command(self, v_set: float, v: float, dt: float, a_set: float = 0.0) -> float:
        """Torque per wheel [N m]; `a_set`: the set speed's rate [m/s²], fed forward (m R a_set)."""
        p = self.p
        err = v_set - v
        gain = p.mass * p.wheel_radius
        total = self.feedforward(v_set) + gain * (p.speed_kp * err + p.speed_ki * self.integral)
        if a_set:
            total += gain * a_set
        per_wheel = total / 4.0
        if abs(per_wheel) < p.drive_torque_max or (per_wheel > 0) != (err > 0):
            self.integral += err * dt
        return max(-p.drive_torque_max, min(p.drive_torque_max, per_wheel))
