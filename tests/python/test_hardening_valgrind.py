"""Valgrind memcheck over 1000 instantiate/step/serialize/free cycles of the built FMU
(issue 5), through the small C driver in tools/valgrind/. About 1 minute on the 2-core CI
machine, so it runs with every `make test`.

Passes with 0 memcheck errors (invalid reads/writes, uninitialised values) and 0 bytes
definitely or indirectly lost; the driver itself checks every call's fmi2Status."""
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CYCLES = int(os.environ.get("RAE_VALGRIND_CYCLES", "1000"))


@pytest.mark.skipif(shutil.which("valgrind") is None or shutil.which("gcc") is None,
                    reason="valgrind and gcc are needed (apt-get install valgrind gcc)")
def test_memcheck_1000_cycles_no_leak_no_invalid_access(fmu_path):
    run = subprocess.run(["bash", str(ROOT / "tools/valgrind/run.sh"), fmu_path, str(CYCLES)],
                         capture_output=True, text=True, timeout=900)
    out = run.stdout + run.stderr
    assert run.returncode == 0, out[-4000:]
    summary = re.search(r"memcheck driver: (\d+) cycles, (\d+) steps", out)
    assert summary and int(summary.group(1)) == CYCLES, out[-2000:]
    # The driver's own count: 100 steps per cycle, every one checked for finite outputs.
    assert int(summary.group(2)) == 100 * CYCLES
    assert "0 errors, 0 bytes definitely or indirectly lost" in out
