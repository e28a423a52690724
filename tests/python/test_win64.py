"""The win64 binary of the two-platform FMU (`make dist`): what the DLL exports and imports,
and one C driver (tools/windows/replay.c), built with gcc for linux64 and with mingw for
win64, replaying a paper scenario's recorded inputs through both libraries, the win64 one
under wine. The outputs agree bit for bit in the integer outputs and to 1e-12 in the reals
(the two C math libraries differ by an ulp; see the test). The other host tests (fmpy validate, libcosim,
fmutool in test_fmi_hosts.py) run on the same --fmu, so in CI they check this FMU too.

Needs binaries/win64 in the FMU, mingw (x86_64-w64-mingw32-gcc, -objdump), wine, gcc and nm.
Without them the tests skip; RAE_REQUIRE_WIN64=1 (set by .ci/run) makes that a failure.

Run: `.venv/bin/python -m pytest -q tests/python/test_win64.py --fmu dist/RoadAdhesionEstimator.fmu`
"""
import importlib.util
import os
import re
import shutil
import subprocess
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, supported_platforms

ROOT = Path(__file__).resolve().parents[2]
TOOLS = ROOT / "tools" / "windows"
MINGW_GCC = "x86_64-w64-mingw32-gcc"
MINGW_OBJDUMP = "x86_64-w64-mingw32-objdump"
DLL = "binaries/win64/RoadAdhesionEstimator.dll"
SO = "binaries/linux64/RoadAdhesionEstimator.so"
REAL_OUTPUTS = ["mu", "muAukf", "muFL", "muFR", "muRL", "muRR", "muRack", "muStd", "rackForce"]
# The FMI 2.0 C API has 44 functions (fmi2Functions.h); the FMU exports all of them.
FMI2_FUNCTIONS = 44
# DLLs present on every Windows 10+ install; anything else (libgcc_s, libwinpthread, a
# C++ runtime) would have to ship beside the FMU and is refused.
SYSTEM_DLLS = {"kernel32.dll", "ntdll.dll", "msvcrt.dll", "bcryptprimitives.dll", "advapi32.dll",
               "userenv.dll", "ws2_32.dll", "bcrypt.dll", "synchronization.dll"}


def require(ok, reason):
    """Skip without the win64 tools, unless CI demands them (RAE_REQUIRE_WIN64=1)."""
    if ok:
        return
    if os.environ.get("RAE_REQUIRE_WIN64") == "1":
        pytest.fail(f"RAE_REQUIRE_WIN64=1 but {reason}")
    pytest.skip(reason)


def run(cmd, timeout=300, **kw):
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=timeout, **kw)


def windows_path(p):
    """Wine's Z: drive maps the Unix root."""
    return "Z:" + str(p).replace("/", "\\")


def windows_uri(p):
    return "file:///Z:" + str(p).replace("%", "%25").replace(" ", "%20")


@pytest.fixture(scope="module")
def md(fmu_path):
    return read_model_description(fmu_path)


@pytest.fixture(scope="module")
def fmu_dir(fmu_path, tmp_path_factory):
    """The FMU unpacked into a folder whose name has a space (percent-encoded in URIs)."""
    with zipfile.ZipFile(fmu_path) as z:
        require(DLL in z.namelist(), f"{fmu_path} has no {DLL}; build it with `make dist`")
        root = tmp_path_factory.mktemp("win64") / "unpacked fmu"
        z.extractall(root)
    return root


@pytest.fixture(scope="module")
def wine(fmu_dir, tmp_path_factory):
    """A fresh wine prefix, initialised once (the slow part), and the env to run in it.
    Asks for fmu_dir first, so that an FMU without win64 skips before the slow part."""
    missing = [t for t in ("wine", "wineboot", "wineserver", MINGW_GCC, MINGW_OBJDUMP, "gcc", "nm")
               if shutil.which(t) is None]
    require(not missing, f"{', '.join(missing)} not found (apt-get install wine64 gcc-mingw-w64-x86-64 gcc binutils)")
    env = dict(os.environ, WINEPREFIX=str(tmp_path_factory.mktemp("wineprefix")), WINEDEBUG="-all",
               WINEARCH="win64", WINEDLLOVERRIDES="mscoree,mshtml=")  # no Mono/Gecko installer
    start = time.perf_counter()
    init = run(["wineboot", "--init"], env=env, timeout=600)
    assert init.returncode == 0, init.stdout + init.stderr
    print(f"wine prefix initialised in {time.perf_counter() - start:.1f} s")
    yield env
    run(["wineserver", "-k"], env=env, timeout=60)


@pytest.fixture(scope="module")
def drivers(wine, tmp_path_factory):
    """replay.exe with the ProcessPrng shim beside it, and the same driver for Linux."""
    out = tmp_path_factory.mktemp("drivers")
    builds = [
        [MINGW_GCC, "-O1", "-Wall", "-Wextra", "-Werror", "-o", out / "replay.exe", TOOLS / "replay.c"],
        [MINGW_GCC, "-shared", "-O2", "-Wall", "-Wextra", "-Werror", "-o", out / "bcryptprimitives.dll",
         TOOLS / "processprng.c", "-ladvapi32"],
        ["gcc", "-O1", "-Wall", "-Wextra", "-Werror", "-o", out / "replay", TOOLS / "replay.c", "-ldl"],
    ]
    for cmd in builds:
        r = run(cmd)
        assert r.returncode == 0, r.stdout + r.stderr
    return out


def dll_table(dll, section):
    """Names in objdump -p's export table ("exports") or its import DLL list ("imports")."""
    r = run([MINGW_OBJDUMP, "-p", dll])
    assert r.returncode == 0, r.stderr
    if section == "imports":
        return [m.lower() for m in re.findall(r"DLL Name: (\S+)", r.stdout)]
    table = r.stdout.split("[Ordinal/Name Pointer] Table", 1)[1].split("\n\n", 1)[0]
    return re.findall(r"\]\s+(\S+)", table)


def test_fmu_carries_both_platforms(fmu_path, md, fmu_dir):
    # FMI 2.0 lists no platforms in modelDescription.xml: a host takes them from the
    # binaries/<platform>/<modelIdentifier>.<ext> files, as fmpy does here.
    assert md.coSimulation.modelIdentifier == "RoadAdhesionEstimator"
    assert {"linux64", "win64"} <= set(supported_platforms(fmu_path))
    assert (fmu_dir / DLL).is_file() and (fmu_dir / SO).is_file()


def test_win64_exports_exactly_the_linux64_fmi2_functions(wine, fmu_dir):
    exports = dll_table(fmu_dir / DLL, "exports")
    nm = run(["nm", "-D", "--defined-only", fmu_dir / SO])
    linux = [line.split()[-1] for line in nm.stdout.splitlines() if " T " in line]
    assert len(exports) == FMI2_FUNCTIONS, exports
    assert all(e.startswith("fmi2") for e in exports), exports
    assert sorted(exports) == sorted(linux)


def test_win64_imports_only_system_dlls(wine, fmu_dir):
    imports = dll_table(fmu_dir / DLL, "imports")
    assert "kernel32.dll" in imports, imports
    foreign = [d for d in imports if d not in SYSTEM_DLLS and not d.startswith("api-ms-win-")]
    assert not foreign, foreign


def replay(drivers, wine, platform, lib, uri, md, inputs, outputs, settings=(), timeout=600):
    """Runs tools/windows/replay.c's driver for one platform; returns the CompletedProcess."""
    by_name = {v.name: v for v in md.modelVariables}
    from roadsim.sensors import SIGNALS

    def vr_list(names):
        return ",".join(str(by_name[n].valueReference) for n in names)

    args = [lib, uri, md.guid, inputs, outputs, "0.001", vr_list(SIGNALS), vr_list(REAL_OUTPUTS),
            vr_list(["segment"]), vr_list(["valid"])]
    kinds = {"Real": "r", "Integer": "i", "Enumeration": "i", "Boolean": "b", "String": "s"}
    args += [f"{kinds[by_name[n].type]}:{by_name[n].valueReference}={v}" for n, v in settings]
    if platform == "win64":
        win = [windows_path(a) if isinstance(a, Path) else a for a in args]
        return run(["wine", drivers / "replay.exe", *win], env=wine, timeout=timeout)
    return run([drivers / "replay", *args], timeout=timeout)


@pytest.fixture(scope="module")
def paper_inputs(tmp_path_factory):
    """S1 at mu = 0.32, 'sim' sensors, CarSim-like plant: its 13 FMU inputs at every 1 ms
    sample for 13 s, recorded by tools/replay (the plant does not read the FMU's outputs),
    as raw float64 rows for the C driver."""
    from roadsim import paper

    spec = importlib.util.spec_from_file_location("replay_tool", ROOT / "tools" / "replay" / "replay.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    case = paper.Case("S1", 0.32, "sim", 1, "force")
    rows = tool.record_case(case)
    path = tmp_path_factory.mktemp("paper") / "S1_inputs.f64"
    np.ascontiguousarray(rows, dtype="<f8").tofile(path)
    return path, case, len(rows)


def test_paper_scenario_agrees_on_linux64_and_win64(drivers, wine, fmu_dir, md, paper_inputs):
    from roadsim import paper

    inputs, case, n = paper_inputs
    params = paper.setup(case.mode, case.filter_type)
    outs = {}
    for platform, lib, to_path in [("linux64", fmu_dir / SO, str), ("win64", fmu_dir / DLL, windows_path)]:
        # The paper's set-up, its force-mode table given as an absolute path in the platform's form.
        settings = [(k, v) for k, v in params.items() if k != "rackTableFile"]
        settings.append(("rackTableFile", to_path(fmu_dir / "resources" / "rack_table_force.json")))
        uri = (f"file://{fmu_dir}/resources".replace(" ", "%20") if platform == "linux64"
               else windows_uri(fmu_dir / "resources"))
        out = inputs.with_name(f"outputs_{platform}.f64")
        start = time.perf_counter()
        r = replay(drivers, wine, platform, lib, uri, md, inputs, out, settings)
        assert r.returncode == 0, r.stdout + r.stderr[-3000:]
        assert f"replay: {n} steps" in r.stdout, r.stdout
        # What fmi2GetVersion and fmi2GetTypesPlatform return (FMI 2.0: "2.0", "default").
        assert "replay: FMI 2.0, types platform default" in r.stdout, r.stdout
        print(f"{platform}: {n} steps in {time.perf_counter() - start:.1f} s")
        outs[platform] = out.read_bytes()
    linux = np.frombuffer(outs["linux64"], dtype="<f8").reshape(n, -1)
    win = np.frombuffer(outs["win64"], dtype="<f8").reshape(n, -1)
    # The run means something: finite, mu moved off its start value, the rack segment reached.
    assert np.all(np.isfinite(linux))
    assert np.ptp(linux[:, 0]) > 0.1 and linux[-1, len(REAL_OUTPUTS)] == 2
    k = len(REAL_OUTPUTS)
    # segment and valid: identical at every step (a flipped decision would be a real divergence).
    assert np.array_equal(linux[:, k:], win[:, k:])
    # Reals: not bit for bit. glibc's and mingw/msvcrt's sin, cos, tan, atan, exp, log, pow,
    # hypot differ by 1-2 ulp on some arguments (tools/windows/libm_compare.sh), and the AUKF
    # carries that (measured: <= 7e-15 of the output's range, bounded over 13 s;
    # docs/windows.md). 1e-12 leaves 140x margin and is 1e9 below the 1e-3 that matters for mu.
    scale = np.max(np.abs(linux[:, :k]), axis=0)
    worst = np.max(np.abs(linux[:, :k] - win[:, :k]), axis=0) / scale
    print("max |linux64 - win64| / max |output|:", dict(zip(REAL_OUTPUTS, worst.round(18))))
    assert np.all(worst <= 1e-12), dict(zip(REAL_OUTPUTS, worst))


@pytest.fixture(scope="module")
def short_inputs(paper_inputs):
    """The first 0.2 s of the paper inputs: enough to initialise and step."""
    path, _, _ = paper_inputs
    short = path.with_name("short.f64")
    short.write_bytes(path.read_bytes()[:200 * 13 * 8])
    return short


@pytest.fixture(scope="module")
def resources_elsewhere(fmu_dir, tmp_path_factory):
    """The DLL with no usable resources beside it, and the tables in another folder: a
    resource URI that parses wrong cannot fall back and succeed."""
    root = tmp_path_factory.mktemp("elsewhere")
    (root / "binaries" / "win64").mkdir(parents=True)
    shutil.copy(fmu_dir / DLL, root / "binaries" / "win64")
    (root / "resources").mkdir()
    tables = root / "my resources 100%"
    shutil.copytree(fmu_dir / "resources", tables)
    return root / DLL, tables


@pytest.mark.parametrize("form", ["file:///Z:/", "file:/Z:/", "file://localhost/Z:/", "Z:\\", "Z:/"])
def test_drive_letter_resource_locations_work_under_wine(drivers, wine, md, resources_elsewhere,
                                                        short_inputs, form):
    dll, tables = resources_elsewhere
    rel = str(tables).lstrip("/")
    if form.startswith("file:"):
        uri = form + rel.replace("%", "%25").replace(" ", "%20")
    else:
        uri = form + rel.replace("/", form[-1])
    r = replay(drivers, wine, "win64", dll, uri, md, short_inputs, short_inputs.with_name("o.f64"))
    assert r.returncode == 0, f"{uri}: {r.stdout}{r.stderr[-2000:]}"
    assert "fmuResourceLocation ignored" not in r.stderr, r.stderr


def test_without_a_location_the_dll_finds_the_resources_beside_itself(drivers, wine, md, fmu_dir,
                                                                     short_inputs):
    # GetModuleFileNameW gives <fmu>/binaries/win64/RoadAdhesionEstimator.dll.
    r = replay(drivers, wine, "win64", fmu_dir / DLL, "-", md, short_inputs, short_inputs.with_name("o.f64"))
    assert r.returncode == 0, r.stdout + r.stderr[-2000:]
    assert "no fmuResourceLocation given" in r.stderr, r.stderr


@pytest.mark.parametrize("table, error", [
    ("Z:{dir}/rack_table_force.json", None),
    ("file:///Z:{dir}/rack_table_force.json", None),
    ("rack_table_force.json", None),
    ("Z:\\no such dir\\rack_table.json", "cannot open"),
    ("Z:rack_table.json", "current folder"),
])
def test_rack_table_file_takes_windows_paths(drivers, wine, md, fmu_dir, short_inputs, table, error):
    table = table.format(dir=str(fmu_dir / "resources").replace(" ", "%20" if "file:" in table else " "))
    r = replay(drivers, wine, "win64", fmu_dir / DLL, windows_uri(fmu_dir / "resources"), md, short_inputs,
               short_inputs.with_name("o.f64"), [("rackTableFile", table)])
    if error is None:
        assert r.returncode == 0, f"{table}: {r.stdout}{r.stderr[-2000:]}"
    else:
        assert r.returncode == 1 and "fmi2ExitInitializationMode" in r.stderr, r.stderr[-2000:]
        assert error in r.stderr, r.stderr[-2000:]
