"""Sensor models: Gaussian noise, constant bias and a pure delay per signal, fixed seed.

Signal names are the FMU's input names. Presets:
- `sim`: low noise, no bias, no delay (the paper's CarSim co-simulation is near ideal).
- `hil`: automotive-grade noise and biases plus CAN/ECU delays, like the paper's HIL rig:
  vehicle signals 5 ms, actuator signals (θ_m, X_r, T_m, from the same ECU, mutually in step) 2 ms.
  Actuator noise: σ_θm = 2e-4 rad (encoder), σ_Xr = 2e-6 m, σ_Tm = 0.02 N·m (current sense);
  IMU: σ_a = 0.05 m/s², bias 0.02 m/s²; yaw rate σ = 0.003 rad/s, bias 0.001 rad/s.
- `none`: exact signals (calibration: the table must be deterministic and noise-free).
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from . import model_description

# The FMU's inputs, in the modelDescription's order (the order the noise is drawn in).
SIGNALS = model_description.inputs()
ACTUATOR = ("motorAngle", "rackPosition", "motorTorque")


@dataclass(frozen=True)
class SensorSpec:
    """Noise σ, constant bias and pure delay per signal name (absent: none)."""

    noise: dict = field(default_factory=dict)  # name -> σ
    bias: dict = field(default_factory=dict)  # name -> constant offset
    delay: dict = field(default_factory=dict)  # name -> seconds


_HIL_NOISE = {
    "frontWheelAngle": 3e-4, "vehicleSpeed": 0.03, "longitudinalAcceleration": 0.05,
    "lateralAcceleration": 0.05, "yawRate": 0.003, "sideslipAngle": 1e-3,
    "wheelSpeedFL": 0.05, "wheelSpeedFR": 0.05, "wheelSpeedRL": 0.05, "wheelSpeedRR": 0.05,
    "motorAngle": 2e-4, "rackPosition": 2e-6, "motorTorque": 0.02,
}
PRESETS = {
    "none": SensorSpec(),
    "sim": SensorSpec(noise={k: 0.1 * v for k, v in _HIL_NOISE.items()}),
    "hil": SensorSpec(
        noise=dict(_HIL_NOISE),
        bias={"longitudinalAcceleration": 0.02, "lateralAcceleration": 0.02, "yawRate": 0.001},
        delay={k: (0.002 if k in ACTUATOR else 0.005) for k in SIGNALS},
    ),
}


class Sensors:
    """Turns clean signals into measurements. Reproducible: one numpy Generator per instance."""

    def __init__(self, preset: str | SensorSpec = "sim", seed: int = 1):
        self.spec = PRESETS[preset] if isinstance(preset, str) else preset
        self.seed = seed
        self.reset(1e-3)

    def reset(self, dt: float) -> None:
        """Restart the noise sequence from the seed; delays in steps of `dt`."""
        self.rng = np.random.default_rng(self.seed)
        self.sigma = [self.spec.noise.get(k, 0.0) for k in SIGNALS]
        self.bias = [self.spec.bias.get(k, 0.0) for k in SIGNALS]
        self.lag = [int(round(self.spec.delay.get(k, 0.0) / dt)) for k in SIGNALS]
        self.history: deque = deque(maxlen=max(self.lag) + 1)

    def measure(self, clean: dict) -> dict:
        """Measurements now, from the clean signal dict (FMU input names)."""
        hist = self.history
        hist.appendleft([float(clean[k]) for k in SIGNALS])
        last = len(hist) - 1
        noise = self.rng.standard_normal(len(SIGNALS)).tolist()
        return {k: hist[min(lag, last)][i] + bias + sigma * n
                for i, (k, lag, bias, sigma, n) in enumerate(zip(SIGNALS, self.lag, self.bias, self.sigma, noise))}
