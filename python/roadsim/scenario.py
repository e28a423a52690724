"""Scenario description: speed, road μ, commanded δ, noise preset, duration."""
from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

KMH = 1.0 / 3.6
DEG = math.pi / 180.0


class Steps:
    """Piecewise-constant profile: value v_i from time t_i on (t_0 should be 0)."""

    def __init__(self, points: Sequence[tuple[float, float]]):
        self.t = [float(p[0]) for p in points]
        self.v = [float(p[1]) for p in points]

    def __call__(self, t: float) -> float:
        """The value at time t."""
        return self.v[max(bisect.bisect_right(self.t, t) - 1, 0)]

    def __repr__(self):
        return f"Steps({list(zip(self.t, self.v))})"


class Ramp:
    """v0 until t0, then rising at `rate` per second up to v1."""

    def __init__(self, t0: float, v0: float, rate: float, v1: float):
        self.t0, self.v0, self.rate, self.v1 = t0, v0, rate, v1

    def __call__(self, t: float) -> float:
        """The value at time t."""
        return min(self.v0 + max(t - self.t0, 0.0) * self.rate, self.v1)


class Braking:
    """A speed profile: v0 until t0, then falling at `deceleration` [m/s²] down to v1."""

    def __init__(self, t0: float, v0: float, deceleration: float, v1: float):
        self.t0, self.v0, self.deceleration, self.v1 = t0, v0, deceleration, v1
        self.t1 = t0 + (v0 - v1) / deceleration  # where v1 is reached

    def __call__(self, t: float) -> float:
        """The set speed at time t [m/s]."""
        return max(self.v0 - max(t - self.t0, 0.0) * self.deceleration, self.v1)

    def slope(self, t: float) -> float:
        """dv/dt at time t [m/s²] (the speed controllers feed it forward)."""
        return -self.deceleration if self.t0 <= t < self.t1 else 0.0

    def __repr__(self):
        return f"Braking({self.t0}, {self.v0}, {self.deceleration}, {self.v1})"


@dataclass
class Scenario:
    """What the plant is asked to do.

    delta: commanded front wheel angle [rad] as a function of time (the SbW position
    controller tracks it); mu: road friction, scalar or 4 per-wheel values, as a function of
    time; speed: set speed held by the drive PI [m/s], a number or a profile v(t) (e.g.
    `Braking`; the plants read it through `set_speed` and feed a profile's `slope(t)`
    forward, `set_acceleration`); preset: sensor preset name.
    """

    name: str
    duration: float
    speed: float | Callable[[float], float]
    delta: Callable[[float], float]
    mu: Callable[[float], float | Sequence[float]]
    preset: str = "sim"
    seed: int = 1
    # Segments [(name, t_start, t_end)] the metrics evaluate (optional).
    segments: list = field(default_factory=list)

    def set_speed(self, t: float) -> float:
        """The set speed at time t [m/s]: `speed`, or the profile's value."""
        return self.speed(t) if callable(self.speed) else self.speed

    def set_acceleration(self, t: float) -> float:
        """The set speed's rate at time t [m/s²]: 0 for a number or a profile without `slope`."""
        slope = getattr(self.speed, "slope", None)
        return slope(t) if slope is not None else 0.0


def constant(value: float | Sequence[float]) -> Callable[[float], float | Sequence[float]]:
    """A profile that is `value` at every time."""
    return lambda t: value
