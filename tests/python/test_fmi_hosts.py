"""The built FMU in real FMI hosts: fmpy (validation, simulation, FMU2Slave), libcosim
(through FMI Library's stricter rules), and fmu-manipulation-toolbox's XSD check.

Run: `.venv/bin/python -m pytest -q tests/python/test_fmi_hosts.py --fmu dist/RoadAdhesionEstimator.fmu`
"""
import json
import math
import shutil
import subprocess
import sys
import zipfile
from ctypes import byref
from pathlib import Path

import numpy as np
import pytest
from fmpy import calloc, extract, free, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.validation import validate_fmu

from roadsim import PlantParams, model_description

INPUT_NAMES = list(model_description.inputs())
REAL_OUTPUTS = list(model_description.outputs(type="Real"))


def cornering(speed: float, delta: float) -> dict[str, float]:
    """Kinematically consistent steady cornering of the default vehicle (the modelDescription's
    geometry and gear ratios): yaw rate v·δ/L, a_y = v·r, free-rolling wheels, the rack at
    δ/rackToWheelRatio, and a steady rack force of 60 kN per rad of δ on the motor."""
    p = PlantParams.from_estimator()
    yaw_rate = speed * delta / p.wheelbase
    omega = speed / p.wheel_radius
    rack = delta / p.rack_to_wheel
    return dict(zip(INPUT_NAMES, [
        delta, speed, 0.0, speed * yaw_rate, yaw_rate, 0.0, omega, omega, omega, omega,
        rack * p.rack_gain, rack, 60_000.0 * delta / p.rack_gain,
    ], strict=True))


@pytest.fixture(scope="module")
def md(fmu_path):
    return read_model_description(fmu_path)


@pytest.fixture(scope="module")
def unzipped(fmu_path, tmp_path_factory):
    return extract(fmu_path, unzipdir=str(tmp_path_factory.mktemp("fmu")))


def vrs(md, names):
    by_name = {v.name: v.valueReference for v in md.modelVariables}
    return [by_name[n] for n in names]


class Recorder:
    """fmi2 callbacks whose logger records (status, category, message)."""

    def __init__(self, printf_proxy=False):
        self.lines = []

        def log(env, name, status, category, message):
            self.lines.append((status, category.decode(), message.decode()))

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        if printf_proxy:
            # fmpy's C proxy runs vsnprintf on the message, as C hosts do.
            from fmpy.logging import addLoggerProxy
            addLoggerProxy(byref(self.callbacks))

    def categories(self):
        return {c for _, c, _ in self.lines}


def new_slave(md, unzipped, name="estimator", recorder=None, logging_on=False):
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    slave.instantiate(callbacks=None if recorder is None else recorder.callbacks, loggingOn=logging_on)
    return slave


def initialize(slave):
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()


def drive(slave, md, t, steps, h=0.01):
    """Steps a steering sweep through all three segments; returns outputs per step."""
    in_vrs = vrs(md, INPUT_NAMES)
    out_vrs = vrs(md, REAL_OUTPUTS)
    trace = []
    for _ in range(steps):
        delta = [0.02, 0.05, 0.09, 0.05][int(t / 0.25 + 1e-9) % 4]
        u = cornering(20.0, delta)
        slave.setReal(in_vrs, [u[n] for n in INPUT_NAMES])
        slave.doStep(t, h)
        t += h
        trace.append(slave.getReal(out_vrs))
    return np.array(trace), t


def test_archive_layout(fmu_path, md):
    with zipfile.ZipFile(fmu_path) as z:
        names = z.namelist()
        table = json.loads(z.read("resources/rack_table.json"))
        html = z.read("documentation/index.html").decode()
    for required in ["modelDescription.xml", "binaries/linux64/RoadAdhesionEstimator.so",
                     "resources/rack_table.json", "resources/README.md", "documentation/index.html"]:
        assert required in names
    # FMI archive paths: no leading ./ or /, no backslashes.
    assert not [n for n in names if n.startswith(("/", "./")) or "\\" in n]
    assert table["format"] == "road-adhesion-rack-table"
    # The documentation lists every variable of the interface.
    missing = [v.name for v in md.modelVariables if f"<code>{v.name}</code>" not in html]
    assert not missing, missing


def test_fmpy_validate_reports_no_problems(fmu_path):
    problems = validate_fmu(fmu_path)
    assert problems == [], problems


def test_simulate_fmu_runs_10_s_with_validation(fmu_path, md):
    start = cornering(20.0, 0.07)
    res = simulate_fmu(fmu_path, stop_time=10.0, validate=True, start_values=start,
                       output=list(model_description.outputs()))
    # DefaultExperiment stepSize 0.01 s: 1001 output points from 0 to 10 s.
    assert len(res) == 1001
    assert res["time"][-1] == pytest.approx(10.0, abs=1e-9)
    for name in REAL_OUTPUTS:
        assert np.all(np.isfinite(res[name])), name
    # |delta| = 0.07 rad > angleHigh (3.2 deg = 0.0559 rad): the rack segment.
    assert res["segment"][-1] == 2
    # mu is clamped to [muMin, muMax] = [0.05, 1.2].
    assert np.all((res["mu"] >= 0.05) & (res["mu"] <= 1.2))


def test_libcosim_loads_and_steps(fmu_path, md, capfd):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    # Only warnings and worse reach stderr: FMI Library must have nothing to say.
    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_step_size(step_size=int(1e6))  # 1 ms in ns
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=fmu_path, instance_name="estimator"))
    assert index >= 0, "libcosim refused the FMU"
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    for name, value in cornering(20.0, 0.07).items():
        assert execution.real_initial_value(index, vrs(md, [name])[0], value)
    assert execution.simulate_until(target_time=int(1e9))  # 1 s
    assert execution.status().current_time == int(1e9)
    values = observer.last_real_values(index, vrs(md, REAL_OUTPUTS))
    assert all(math.isfinite(v) for v in values), values
    assert observer.last_integer_values(index, vrs(md, ["segment"])) == [2]
    del execution
    complaints = capfd.readouterr().err
    assert "[warning]" not in complaints and "[error]" not in complaints, complaints


def test_fmutool_check_passes(fmu_path):
    fmutool = shutil.which("fmutool", path=str(Path(sys.executable).parent))
    assert fmutool, "fmutool is installed with fmu_manipulation_toolbox (requirements.txt)"
    run = subprocess.run([fmutool, "-input", fmu_path, "-check"], capture_output=True, text=True, timeout=120)
    out = run.stdout + run.stderr
    assert run.returncode == 0, out
    assert "compliant with FMI-2.0" in out, out
    assert "No semantic error" in out, out
    assert "ERROR" not in out, out


def test_serialize_round_trip_continues_identically(md, unzipped):
    a = new_slave(md, unzipped, "a")
    initialize(a)
    _, t = drive(a, md, 0.0, 50)
    state = a.getFMUstate()
    blob = a.serializeFMUstate(state)
    a.freeFMUstate(state)
    expected, _ = drive(a, md, t, 50)
    a.terminate()
    a.freeInstance()

    # A fresh instance that never initialized continues from the bytes alone.
    b = new_slave(md, unzipped, "b")
    restored = b.deSerializeFMUstate(blob)
    b.setFMUstate(restored)
    b.freeFMUstate(restored)
    continued, _ = drive(b, md, t, 50)
    b.terminate()
    b.freeInstance()
    # Bit-identical: the same state, inputs and ticks.
    assert np.array_equal(continued, expected)


@pytest.mark.parametrize("location", [None, b"http://example.com/resources"])
def test_resources_fall_back_to_the_folder_beside_the_library(md, unzipped, location):
    # Checklist 15: no or an unusable fmuResourceLocation -> binaries/linux64/../../resources.
    rec = Recorder()
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="fallback")
    s.callbacks = rec.callbacks
    s.component = s.fmi2Instantiate(b"fallback", 1, md.guid.encode(), location, byref(rec.callbacks), 0, 1)
    assert s.component, rec.lines
    initialize(s)
    s.doStep(0.0, 0.01)
    assert math.isfinite(s.getReal(vrs(md, ["mu"]))[0])
    s.terminate()
    s.freeInstance()
    assert any(c == "logStatusWarning" and "beside the library" in m for _, c, m in rec.lines), rec.lines


def _save_in_this_process(fmu_path, out_dir):
    """Runs 0.5 s, saves the serialized state, then runs 0.5 s more and saves the outputs."""
    md = read_model_description(fmu_path)
    unzipped = extract(fmu_path, unzipdir=str(Path(out_dir) / "fmu"))
    a = new_slave(md, unzipped, "saver")
    initialize(a)
    _, t = drive(a, md, 0.0, 50)
    state = a.getFMUstate()
    (Path(out_dir) / "state.bin").write_bytes(a.serializeFMUstate(state))
    a.freeFMUstate(state)
    expected, _ = drive(a, md, t, 50)
    np.save(Path(out_dir) / "expected.npy", expected)
    (Path(out_dir) / "t.txt").write_text(repr(t))
    a.terminate()
    a.freeInstance()


def test_serialized_state_restores_in_another_process(fmu_path, md, unzipped, tmp_path):
    # Checklist 17: the bytes are self-contained, no pointers into the saving process.
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import test_fmi_hosts as t; "
            "t._save_in_this_process(sys.argv[2], sys.argv[3])")
    run = subprocess.run([sys.executable, "-c", code, str(Path(__file__).parent), fmu_path, str(tmp_path)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    t = float((tmp_path / "t.txt").read_text())
    b = new_slave(md, unzipped, "restorer")
    restored = b.deSerializeFMUstate((tmp_path / "state.bin").read_bytes())
    b.setFMUstate(restored)
    b.freeFMUstate(restored)
    continued, _ = drive(b, md, t, 50)
    b.terminate()
    b.freeInstance()
    assert np.array_equal(continued, np.load(tmp_path / "expected.npy"))


def test_logger_callback_receives_the_categories(md, unzipped):
    rec = Recorder(printf_proxy=True)
    s = new_slave(md, unzipped, recorder=rec, logging_on=True)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    # A '%' in a message must survive the host's printf.
    s.setString(vrs(md, ["rackTableFile"]), ["/no/such/100%.json"])
    with pytest.raises(FMICallException):
        s.exitInitializationMode()
    s.setString(vrs(md, ["rackTableFile"]), [""])
    s.exitInitializationMode()
    s.doStep(0.0, 0.01)
    s.doStep(0.01 + 1e-7, 0.01)  # jitter below half a tick: warning
    with pytest.raises(FMICallException):
        s.doStep(0.02, 0.0)  # h = 0: error
    s.terminate()
    s.freeInstance()
    assert {"logEvents", "logStatusWarning", "logStatusError"} <= rec.categories(), rec.lines
    assert any("100%.json" in m for _, _, m in rec.lines), rec.lines
    declared = {c for c in md.logCategories} if isinstance(next(iter(md.logCategories), None), str) \
        else {c.name for c in md.logCategories}
    assert rec.categories() <= declared
