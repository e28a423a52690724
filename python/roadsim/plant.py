"""The vehicle + steer-by-wire plant, behind the small protocol the co-simulation driver uses.

Plant protocol (any object with these four methods can be driven by `driver.run_scenario`):

    reset(scenario, dt)    -> None   initial state for the scenario (time 0), step size dt
    sensors()              -> dict   measurements now, keyed by the FMU input names
                                     (frontWheelAngle, vehicleSpeed, ..., motorTorque)
    step(dt)               -> None   advance by dt (controllers sample the current sensors)
    truth()                -> dict   true signals now (at least "mu"; anything else is logged)

`sensors()` is called exactly once per step, before `step()`: it is where noise is drawn.

Optional, for the information reference (roadsim.information):

    mu_sensitivity()       -> dict   ∂/∂μ of (a_x, a_y, ṙ, F_e) at the current
                                     true state, keyed by `information.SENSITIVITIES`: all four wheels'
                                     road μ perturbed by ±`information.MU_EPS` (central difference), the
                                     state (so the slips) and the loads held, through the
                                     plant's own force and moment sums.
"""
from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from . import actuator, vehicle
from .information import MU_EPS, SENSITIVITIES
from .params import PlantParams
from .scenario import Scenario
from .sensors import Sensors

# Steps between Jacobian refreshes of the ROS2 integrator (a W-method: order 2 with any
# Jacobian approximation; the Jacobian drifts slowly with speed, δ and loads).
JACOBIAN_EVERY = 5


class PlantProtocol(Protocol):
    """What `driver.run_scenario` drives (see the module docstring)."""

    def reset(self, scenario: Scenario, dt: float) -> None:
        """Initial state for the scenario (time 0), step size dt."""

    def sensors(self) -> dict:
        """Measurements now, keyed by the FMU input names."""

    def step(self, dt: float) -> None:
        """Advance by dt (controllers sample the current sensors)."""

    def truth(self) -> dict:
        """True signals now (at least `mu`)."""


def _mu4(value) -> tuple[float, float, float, float]:
    """Road μ per wheel (FL, FR, RL, RR) from a scenario's scalar or 4-value μ."""
    if isinstance(value, (float, int)) or np.ndim(value) == 0:
        v = float(value)
        return v, v, v, v
    a, b, c, d = (float(m) for m in np.reshape(value, 4))
    return a, b, c, d


class VehiclePlant:
    """Planar 3-DOF body, 4 wheel spins, quasi-static load transfer, Magic-Formula tires and a
    Table 1 steer-by-wire rack (quasi-static shaft), integrated with ROS2 at the step size.

    mode: tire μ scaling, `peak` (physical) or `force` (CarSim-like), see `tire`.
    """

    def __init__(self, params: PlantParams | None = None, mode: str = "peak"):
        self.p = params or PlantParams.from_estimator()
        self.mode = mode
        self.packed = self.p.packed(mode)
        self.steer = actuator.SteerController(self.p)
        self.drive = actuator.SpeedController(self.p)

    # --- protocol ---
    def reset(self, scenario: Scenario, dt: float = 1e-3) -> None:
        """Initial state for `scenario`: straight running at its set speed, time 0, step `dt`."""
        p = self.p
        self.sc = scenario
        self.t = 0.0
        v = scenario.set_speed(0.0)
        x = np.zeros(vehicle.N_STATE)
        x[vehicle.VX] = v
        x[vehicle.W0:vehicle.W0 + 4] = v / p.wheel_radius
        self.x = x
        self.fz = np.empty(4)
        vehicle.loads(self.packed, 0.0, 0.0, self.fz)
        self.xdot = np.empty(vehicle.N_STATE)
        self.aux = np.zeros(vehicle.N_AUX)
        self._f0 = np.empty(vehicle.N_STATE)
        self._jac = np.empty((vehicle.N_STATE, vehicle.N_STATE))
        self.steer.reset(0.0)
        self.drive.reset()
        self.sens = Sensors(scenario.preset, scenario.seed)
        self.sens.reset(dt)
        self.t_motor = 0.0
        self.t_wheel = self.drive.feedforward(v) / 4.0
        self.mu = _mu4(scenario.mu(0.0))
        self._mu_arr = np.array(self.mu)
        self.delta_cmd = scenario.delta(0.0)
        vehicle.evaluate(self.packed, x, self.fz, self._mu_arr, self.t_wheel, self.t_motor, self.xdot, self.aux)
        self._refresh()
        self._meas = None
        self._jac_age = 0

    def sensors(self) -> dict:
        """Measurements now (FMU input names); draws this step's sensor noise."""
        self._meas = self.sens.measure(self._clean())
        return self._meas

    def step(self, dt: float) -> None:
        """Advance by `dt`: the controllers sample the measurements of `sensors()`, then ROS2."""
        sc = self.sc
        meas = self._meas if self._meas is not None else self.sensors()
        self._meas = None
        self.delta_cmd = sc.delta(self.t)
        t_motor = self.steer.command(self.delta_cmd, meas["rackPosition"], dt)
        t_wheel = self.drive.command(sc.set_speed(self.t), self._xs[vehicle.VX], dt,
                                     sc.set_acceleration(self.t))
        mu = _mu4(sc.mu(self.t))
        # f(x) from the last refresh (same state and loads), corrected for the new torques;
        # a new μ changes f itself, so then it is evaluated afresh.
        f0 = None
        if mu == self.mu:
            f0 = self._f0
            vehicle.torque_step_f0(self.packed, self.xdot, t_wheel - self.t_wheel, t_motor - self.t_motor, f0)
        else:
            self._mu_arr[:] = mu
        self.t_motor, self.t_wheel, self.mu = t_motor, t_wheel, mu
        if self._jac_age % JACOBIAN_EVERY == 0:
            vehicle.jacobian(self.packed, self.x, self.fz, self._mu_arr, t_wheel, t_motor, self._jac)
            self._w_inv = vehicle.ros2_matrix(self._jac, dt)
        self._jac_age += 1
        vehicle.advance(self.packed, self.x, dt, self.fz, self._mu_arr, t_wheel, t_motor, self._w_inv, f0,
                        self.xdot, self.aux)
        self.t += dt
        self._refresh()

    def truth(self) -> dict:
        """True signals now: μ per wheel, body and rack states, loads, slips, utilisation."""
        x, a, fz, mu = self._xs, self._aux, self._fz, self.mu
        util = a[vehicle.AUX_UTIL:vehicle.AUX_UTIL + 4]
        alpha = a[vehicle.AUX_ALPHA:vehicle.AUX_ALPHA + 4]
        return {
            "time": self.t, "mu": (mu[0] + mu[1] + mu[2] + mu[3]) / 4.0,
            "muFL": mu[0], "muFR": mu[1], "muRL": mu[2], "muRR": mu[3],
            "delta": self.delta, "deltaCommand": self.delta_cmd,
            "vx": x[vehicle.VX], "vy": x[vehicle.VY], "yawRate": x[vehicle.R],
            "yawAcc": self._xdot_r, "beta": self.beta, "ax": self.ax, "ay": self.ay,
            "rackPosition": x[vehicle.XR], "rackVelocity": x[vehicle.VR],
            "motorAngle": self.theta_m, "motorTorque": self.t_motor, "rackForce": self.f_rack,
            "alphaFL": alpha[0], "alphaFR": alpha[1], "alphaRL": alpha[2], "alphaRR": alpha[3],
            "utilFL": util[0], "utilFR": util[1], "utilRL": util[2], "utilRR": util[3],
            "utilMax": max(util),
            "utilMostLoaded": util[max(range(4), key=fz.__getitem__)],
            "fzFL": fz[0], "fzFR": fz[1], "fzRL": fz[2], "fzRR": fz[3],
            "kappaFL": a[vehicle.AUX_KAPPA], "kappaRL": a[vehicle.AUX_KAPPA + 2],
        }

    def mu_sensitivity(self) -> dict:
        """∂/∂μ of (a_x, a_y, ṙ, F_e) at the current state (module docstring)."""
        xdot, aux = np.empty(vehicle.N_STATE), np.empty(vehicle.N_AUX)
        out = []
        for sign in (1.0, -1.0):
            vehicle.evaluate(self.packed, self.x, self.fz, self._mu_arr + sign * MU_EPS, self.t_wheel,
                             self.t_motor, xdot, aux)
            out.append((aux[vehicle.AUX_AX], aux[vehicle.AUX_AY], xdot[vehicle.R], aux[vehicle.AUX_F_RACK]))
        return {k: float(p - m) / (2.0 * MU_EPS) for k, p, m in zip(SENSITIVITIES, *out)}

    # --- internals ---
    def _refresh(self):
        """Derived quantities at the current state (accelerations, rack force, motor angle).

        Reads the arrays once into Python floats: the protocol methods then index lists.
        """
        p = self.p
        self._xs = x = self.x.tolist()
        self._aux = a = self.aux.tolist()
        self._fz = self.fz.tolist()
        xdot_vr = float(self.xdot[vehicle.VR])
        self._xdot_r = float(self.xdot[vehicle.R])
        self.ax, self.ay = a[vehicle.AUX_AX], a[vehicle.AUX_AY]
        self.f_rack = a[vehicle.AUX_F_RACK]
        self.delta = a[vehicle.AUX_DELTA]
        self.beta = math.atan2(x[vehicle.VY], max(abs(x[vehicle.VX]), 1e-3))
        twist = actuator.shaft_twist(p, xdot_vr, x[vehicle.VR], self.f_rack)
        self.theta_m = p.rack_gain * x[vehicle.XR] + twist

    def _clean(self) -> dict:
        x = self._xs
        return {
            "frontWheelAngle": self.delta, "vehicleSpeed": x[vehicle.VX],
            "longitudinalAcceleration": self.ax, "lateralAcceleration": self.ay,
            "yawRate": x[vehicle.R], "sideslipAngle": self.beta,
            "wheelSpeedFL": x[vehicle.W0], "wheelSpeedFR": x[vehicle.W0 + 1],
            "wheelSpeedRL": x[vehicle.W0 + 2], "wheelSpeedRR": x[vehicle.W0 + 3],
            "motorAngle": self.theta_m, "rackPosition": x[vehicle.XR], "motorTorque": self.t_motor,
        }
