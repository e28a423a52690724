"""The vehicle + steer-by-wire plant, behind the small protocol the co-simulation driver uses.

Plant protocol (any object with these four methods can be driven by `driver.run_scenario`):

    reset(scenario, dt)    -> None   initial state for the scenario (time 0), step size dt
    sensors()              -> dict   measurements now, keyed by the FMU input names
                                     (frontWheelAngle, vehicleSpeed, ..., motorTorque)
    step(dt)               -> None   advance by dt (controllers sample the current sensors)
    truth()                -> dict   true signals now (at least "mu"; anything else is logged)

`sensors()` is called exactly once per step, before `step()`: it is where noise is drawn.
"""
from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from . import actuator, vehicle
from .params import PlantParams
from .scenario import Scenario
from .sensors import Sensors

# Steps between Jacobian refreshes of the ROS2 integrator (a W-method: order 2 with any
# Jacobian approximation; the Jacobian drifts slowly with speed, δ and loads).
JACOBIAN_EVERY = 5


class PlantProtocol(Protocol):
    def reset(self, scenario: Scenario, dt: float) -> None: ...
    def sensors(self) -> dict: ...
    def step(self, dt: float) -> None: ...
    def truth(self) -> dict: ...


def _mu4(value) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    return np.full(4, float(arr)) if arr.ndim == 0 else arr.reshape(4)


class VehiclePlant:
    """Planar 3-DOF body, 4 wheel spins, quasi-static load transfer, Magic-Formula tires and a
    Table 1 steer-by-wire rack (quasi-static shaft), integrated with ROS2 at the step size.

    mode: tire μ scaling, `peak` (physical) or `force` (CarSim-like), see `tire`.
    """

    def __init__(self, params: PlantParams | None = None, mode: str = "peak"):
        self.p = params or PlantParams.from_estimator()
        self.mode = mode
        self.steer = actuator.SteerController(self.p)
        self.drive = actuator.SpeedController(self.p)

    # --- protocol ---
    def reset(self, scenario: Scenario, dt: float = 1e-3) -> None:
        p = self.p
        self.sc = scenario
        self.t = 0.0
        v = scenario.speed
        x = np.zeros(vehicle.N_STATE)
        x[vehicle.VX] = v
        x[vehicle.W0:vehicle.W0 + 4] = v / p.wheel_radius
        self.x = x
        self.ax = self.ay = 0.0
        self.fz = vehicle.loads(p, 0.0, 0.0)
        self.steer.reset(0.0)
        self.drive.reset()
        self.sens = Sensors(scenario.preset, scenario.seed)
        self.sens.reset(dt)
        self.t_motor = 0.0
        self.t_wheel = np.full(4, self.drive.feedforward(v) / 4.0)
        self.mu = _mu4(scenario.mu(0.0))
        self.delta_cmd = scenario.delta(0.0)
        self._refresh()
        self._meas = None
        self._jac_age = 0

    def sensors(self) -> dict:
        self._meas = self.sens.measure(self._clean())
        return self._meas

    def step(self, dt: float) -> None:
        p, sc = self.p, self.sc
        meas = self._meas if self._meas is not None else self.sensors()
        self._meas = None
        self.delta_cmd = sc.delta(self.t)
        t_motor = self.steer.command(self.delta_cmd, meas["rackPosition"], dt)
        t_wheel = np.full(4, self.drive.command(sc.speed, self.x[vehicle.VX], dt))
        mu = _mu4(sc.mu(self.t))
        # f(x) from the last refresh (same state and loads), corrected for the new torques.
        f0 = self.xdot + vehicle.input_gain(p, t_wheel - self.t_wheel, t_motor - self.t_motor)
        if not np.array_equal(mu, self.mu):
            f0 = None
        self.t_motor, self.t_wheel, self.mu = t_motor, t_wheel, mu
        if self._jac_age % JACOBIAN_EVERY == 0:
            jac = vehicle.jacobian(p, self.x, self.fz, mu, t_wheel, t_motor, self.mode)
            self._w_inv = vehicle.ros2_matrix(jac, dt)
        self._jac_age += 1
        self.x = vehicle.ros2_step(p, self.x, dt, self.fz, mu, t_wheel, t_motor, self.mode, self._w_inv, f0)
        self.t += dt
        # Loads for the next step from the accelerations at this step's start: quasi-static
        # transfer lagged one step to break the algebraic loop (it stands in for the
        # suspension's much slower dynamics).
        self.fz = vehicle.loads(p, self.ax, self.ay)
        self._refresh()

    def truth(self) -> dict:
        p, x, a = self.p, self.x, self.aux
        return {
            "time": self.t, "mu": float(self.mu.mean()),
            "muFL": self.mu[0], "muFR": self.mu[1], "muRL": self.mu[2], "muRR": self.mu[3],
            "delta": self.delta, "deltaCommand": self.delta_cmd,
            "vx": x[vehicle.VX], "vy": x[vehicle.VY], "yawRate": x[vehicle.R],
            "yawAcc": self.xdot[vehicle.R], "beta": self.beta, "ax": self.ax, "ay": self.ay,
            "rackPosition": x[vehicle.XR], "rackVelocity": x[vehicle.VR],
            "motorAngle": self.theta_m, "motorTorque": self.t_motor, "rackForce": self.f_rack,
            "alphaFL": a["alpha"][0, 0], "alphaFR": a["alpha"][0, 1],
            "alphaRL": a["alpha"][0, 2], "alphaRR": a["alpha"][0, 3],
            "utilFL": a["util"][0, 0], "utilFR": a["util"][0, 1],
            "utilRL": a["util"][0, 2], "utilRR": a["util"][0, 3],
            "utilMax": float(a["util"][0].max()),
            "utilMostLoaded": float(a["util"][0, int(np.argmax(self.fz))]),
            "fzFL": self.fz[0], "fzFR": self.fz[1], "fzRL": self.fz[2], "fzRR": self.fz[3],
            "kappaFL": a["kappa"][0, 0], "kappaRL": a["kappa"][0, 2],
        }

    # --- internals ---
    def _refresh(self):
        """Derived quantities at the current state (accelerations, rack force, motor angle)."""
        p, x = self.p, self.x
        xdot, aux = vehicle.evaluate(p, x, self.fz, self.mu, self.t_wheel, self.t_motor, self.mode)
        self.xdot, self.aux = xdot[0], aux
        self.ax, self.ay = float(aux["ax"][0]), float(aux["ay"][0])
        self.f_rack = float(aux["f_rack"][0])
        self.delta = float(aux["delta"][0])
        self.beta = math.atan2(x[vehicle.VY], max(abs(x[vehicle.VX]), 1e-3))
        twist = actuator.shaft_twist(p, self.xdot[vehicle.VR], x[vehicle.VR], self.f_rack)
        self.theta_m = p.rack_gain * x[vehicle.XR] + twist

    def _clean(self) -> dict:
        x = self.x
        w = x[vehicle.W0:vehicle.W0 + 4]
        return {
            "frontWheelAngle": self.delta, "vehicleSpeed": x[vehicle.VX],
            "longitudinalAcceleration": self.ax, "lateralAcceleration": self.ay,
            "yawRate": x[vehicle.R], "sideslipAngle": self.beta,
            "wheelSpeedFL": w[0], "wheelSpeedFR": w[1], "wheelSpeedRL": w[2], "wheelSpeedRR": w[3],
            "motorAngle": self.theta_m, "rackPosition": x[vehicle.XR], "motorTorque": self.t_motor,
        }
