"""The plant's `.tir` Magic Formula (roadsim.tir) against the estimator's (Rust), and the reader's errors.

The Rust side is the committed table tests/fixtures/tir/*_f0.csv written by
`cargo run --example tir_forces -- FILE`; tests/core_magic_formula.rs keeps it current.
Tolerance 1e-9 · F_z per force component: both evaluate the same double-precision formulas
and differ only by rounding and libm (measured: 2.3e-16 · F_z at worst); a wrong coefficient, sign
or combined-slip term moves the forces by far more than that.
"""
from pathlib import Path

import numpy as np
import pytest

from roadsim.params import PlantParams
from roadsim.tir import MagicFormulaTire, TirError, magic_formula_flat

ROOT = Path(__file__).resolve().parents[2]
FIX = ROOT / "tests" / "fixtures" / "tir"
CASES = [(ROOT / "resources" / "paper_car.tir", FIX / "paper_car_f0.csv"),
         (FIX / "load_dependent.tir", FIX / "load_dependent_f0.csv")]


@pytest.mark.parametrize("tir,table", CASES, ids=lambda p: Path(p).name)
def test_plant_tire_matches_the_estimators(tir, table):
    packed = PlantParams.from_estimator(tire_file=str(tir)).packed("force")
    rows = np.loadtxt(table, delimiter=",", skiprows=1)
    assert len(rows) >= 500
    fz, lam, alpha, fx_rs, fy_rs = rows.T
    # The estimator's λ = (ωR − v)/max(ωR, v), the MF's κ = (ωR − v)/v.
    kappa = np.where(lam > 0, lam / (1 - lam), lam)
    out = np.empty((2, fz.size))
    magic_formula_flat(packed, fz, kappa, np.tan(alpha), out)
    fx, fy = out
    err = np.maximum(np.abs(fx - fx_rs), np.abs(fy - fy_rs)) / np.maximum(fz, 1.0)
    worst = err.argmax()
    assert err.max() <= 1e-9, f"worst at row {worst}: {rows[worst]} vs ({fx[worst]}, {fy[worst]})"
    # The table is not trivially zero: it reaches the friction peak (μ_y F_z ≥ 0.78 F_z at 9 kN
    # in both files).
    assert np.abs(fy_rs).max() > 0.75 * fz.max()


def _edit(key, value):
    text = (FIX / "load_dependent.tir").read_text()
    out = []
    for line in text.splitlines():
        if line.split("=")[0].strip() == key:
            line = f"{key} = {value}" if value is not None else ""
        out.append(line)
    return "\n".join(out)


@pytest.mark.parametrize("key,value,reason", [
    ("FITTYP", "5", "FITTYP = 5"),
    ("FNOMIN", "20", "FNOMIN = 20"),
    ("FNOMIN", None, "missing key FNOMIN in section [VERTICAL]"),
    ("PKY1", "-0.001", "cornering stiffness at FNOMIN"),
    ("PKX1", "1e7", "PKX1*FNOMIN"),
    ("PCY1", "x1.3", "is not a number"),
    ("PEY1", "nan", "is not a finite number"),
    ("RBY2", None, "missing key RBY2"),
    ("PDY2", "0.95", "friction at 2 FNOMIN (PDY1 + PDY2)"),
])
def test_each_defect_is_named(key, value, reason):
    with pytest.raises(TirError, match=None) as e:
        MagicFormulaTire.from_text(_edit(key, value))
    assert reason in str(e.value)


def test_section_syntax_errors():
    with pytest.raises(TirError, match="without"):
        MagicFormulaTire.from_text("[MODEL\nFITTYP = 6\n")
    with pytest.raises(TirError, match="without a key"):
        MagicFormulaTire.from_text("[MODEL]\n = 6\n")
