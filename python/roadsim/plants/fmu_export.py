"""Package the first plant (roadsim.plant.VehiclePlant) as a co-simulation FMU with pythonfmu.

    python -m roadsim.plants.fmu_export --out dist/RoadsimPlant.fmu

writes the FMU and, next to it, its calibration map (RoadsimPlant.map.json, see
roadsim.calibration.fmu_plant). The FMU carries the roadsim package, the estimator's
interface and the plant's numbers (the estimator's defaults at build time) in its
resources; it runs in a host that has Python 3 with numpy and numba (pythonfmu runs the
Python code in the host's interpreter).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

from ..sensors import SIGNALS

# FMU output name of each estimator input: the plant's own names, so the map is exercised.
OUTPUTS = {
    "frontWheelAngle": "steer.delta", "vehicleSpeed": "body.vx",
    "longitudinalAcceleration": "body.ax", "lateralAcceleration": "body.ay",
    "yawRate": "body.yawRate", "sideslipAngle": "body.beta",
    "wheelSpeedFL": "wheel.omegaFL", "wheelSpeedFR": "wheel.omegaFR",
    "wheelSpeedRL": "wheel.omegaRL", "wheelSpeedRR": "wheel.omegaRR",
    "motorAngle": "sbw.motorAngle", "rackPosition": "sbw.rackPosition", "motorTorque": "sbw.motorTorque",
}
assert tuple(OUTPUTS) == SIGNALS

SLAVE = '''"""The roadsim VehiclePlant as an FMI 2.0 co-simulation slave (built by roadsim.plants.fmu_export)."""
import json
import math
import os
import sys

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String

OUTPUTS = {outputs!r}


class RoadsimPlant(Fmi2Slave):
    author = "RoadAdhesionEstimator"
    description = "roadsim VehiclePlant: 3-DOF body, wheel spins, Magic-Formula tires, Table 1 SbW rack"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        here = os.path.join(self.resources, "lib")
        if here not in sys.path:
            sys.path.insert(0, here)
        self.deltaCommand = 0.0
        self.speedSetpoint = 0.0
        self.mu = 1.0
        self.speedBandwidth = 0.0
        self.tireMode = "peak"
        for name in ("deltaCommand", "speedSetpoint", "mu"):
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        self.register_variable(Real("speedBandwidth", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))
        self.register_variable(String("tireMode", causality=Fmi2Causality.parameter,
                                      variability=Fmi2Variability.fixed))
        self._values = dict.fromkeys(OUTPUTS.values(), 0.0)
        for signal, name in OUTPUTS.items():
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        getter=lambda n=name: self._values[n]))
        self.plant = None

    def exit_initialization_mode(self):
        from dataclasses import replace

        from roadsim.params import PlantParams
        from roadsim.plant import VehiclePlant
        from roadsim.scenario import Scenario

        with open(os.path.join(self.resources, "plant_values.json")) as fh:
            p = PlantParams.from_values(json.load(fh))
        if self.speedBandwidth > 0.0:
            bw = self.speedBandwidth
            p = replace(p, speed_kp=2.0 * bw, speed_ki=bw * bw)
        self.sc = Scenario(name="fmu", duration=math.inf, speed=self.speedSetpoint,
                           delta=lambda t: self.deltaCommand, mu=lambda t: self.mu, preset="none")
        self.plant = VehiclePlant(p, mode=self.tireMode)
        self.plant.reset(self.sc, 1e-3)
        self._publish()

    def _publish(self):
        m = self.plant.sensors()
        for signal, name in OUTPUTS.items():
            self._values[name] = m[signal]

    def do_step(self, current_time, step_size):
        self.sc.speed = self.speedSetpoint
        self.plant.step(step_size)
        self._publish()
        return True
'''


def plant_map(fmu_name: str, wheelbase: float) -> dict:
    return {
        "name": f"roadsim VehiclePlant as FMU ({fmu_name})",
        "wheelbase": wheelbase,
        "inputs": {"steering": "deltaCommand", "speed": "speedSetpoint", "mu": "mu"},
        "outputs": dict(OUTPUTS),
        "parameters": {"tireMode": "peak"},
        "speedHold": "speedBandwidth",
    }


def build(out: str, mode: str = "peak") -> tuple[str, str]:
    """(FMU path, map path)."""
    from pythonfmu.builder import FmuBuilder

    from ..model_description import COMMITTED
    from ..params import PlantParams, estimator_defaults

    out = os.path.abspath(out)
    root = Path(__file__).resolve().parents[1]  # python/roadsim
    with tempfile.TemporaryDirectory(prefix="roadsim-plant-fmu-") as tmp:
        script = os.path.join(tmp, "roadsim_plant.py")
        with open(script, "w") as fh:
            fh.write(SLAVE.format(outputs=OUTPUTS))
        values = os.path.join(tmp, "plant_values.json")
        with open(values, "w") as fh:
            json.dump(estimator_defaults(), fh)
        # resources/lib/roadsim and resources/modelDescription/: roadsim finds the estimator's
        # interface two levels above itself, as in the repository.
        lib = os.path.join(tmp, "lib")
        shutil.copytree(root, os.path.join(lib, "roadsim"), ignore=shutil.ignore_patterns("__pycache__"))
        md = os.path.join(tmp, "modelDescription")
        os.makedirs(md)
        shutil.copy(COMMITTED, md)
        built = FmuBuilder.build_FMU(script, dest=tmp, project_files=[values, lib, md])
        os.makedirs(os.path.dirname(out), exist_ok=True)
        shutil.move(str(built), out)
    m = plant_map(os.path.basename(out), PlantParams.from_estimator().wheelbase)
    m["parameters"]["tireMode"] = mode
    map_path = os.path.splitext(out)[0] + ".map.json"
    with open(map_path, "w") as fh:
        json.dump(m, fh, indent=2)
        fh.write("\n")
    return out, map_path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m roadsim.plants.fmu_export", description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="dist/RoadsimPlant.fmu")
    ap.add_argument("--mode", choices=("peak", "force"), default="peak", help="tire μ scaling in the map")
    args = ap.parse_args(argv)
    fmu, map_path = build(args.out, args.mode)
    print(f"wrote {fmu} and {map_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
