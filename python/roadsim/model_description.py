"""The estimator's interface as its modelDescription.xml states it: variables, I/O names, defaults.

The committed `modelDescription/modelDescription.xml` is generated from `src/fmi2/variables.rs`
and `src/estimator/params.rs` (`make fmu`; a Rust test keeps it in sync), so Python reads the
parameter defaults and the input and output names here instead of keeping copies. The same
reader takes a built `.fmu` (its `modelDescription.xml` entry).
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = ROOT / "modelDescription" / "modelDescription.xml"
TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration")


@dataclass(frozen=True)
class Variable:
    """One ScalarVariable: its name, value reference, causality, type element and start text."""

    name: str
    value_reference: int
    causality: str
    variability: str
    type: str
    start: str | None


def _parse(xml: bytes | str) -> tuple[Variable, ...]:
    out = []
    for sv in ET.fromstring(xml).iter("ScalarVariable"):
        typ = next(child for child in sv if child.tag in TYPES)
        out.append(Variable(
            name=sv.attrib["name"], value_reference=int(sv.attrib["valueReference"]),
            causality=sv.attrib.get("causality", "local"), variability=sv.attrib.get("variability", "continuous"),
            type=typ.tag, start=typ.attrib.get("start"),
        ))
    return tuple(out)


@lru_cache(maxsize=8)
def _variables_cached(path: str, stamp: int) -> tuple[Variable, ...]:
    if zipfile.is_zipfile(path):
        with zipfile.ZipFile(path) as z:
            return _parse(z.read("modelDescription.xml"))
    return _parse(Path(path).read_bytes())


def variables(source: str | Path = COMMITTED) -> tuple[Variable, ...]:
    """Every ScalarVariable, in file order, of a modelDescription.xml or a `.fmu` archive."""
    path = str(Path(source).resolve())
    return _variables_cached(path, Path(path).stat().st_mtime_ns)


def inputs(source: str | Path = COMMITTED) -> tuple[str, ...]:
    """Names of the input variables, in file order (the order the sensor noise is drawn in)."""
    return tuple(v.name for v in variables(source) if v.causality == "input")


def outputs(source: str | Path = COMMITTED, type: str | None = None) -> tuple[str, ...]:
    """Names of the output variables in file order; only those of one type element if given."""
    return tuple(v.name for v in variables(source)
                 if v.causality == "output" and (type is None or v.type == type))


def _number(v: Variable) -> float:
    if v.type == "Boolean":
        return 1.0 if v.start in ("true", "1") else 0.0
    return float(v.start)


def parameter_defaults(source: str | Path = COMMITTED) -> dict[str, float]:
    """Parameter name -> start value of every numeric parameter (Booleans as 1.0 / 0.0)."""
    return {v.name: _number(v) for v in variables(source)
            if v.causality == "parameter" and v.type in ("Real", "Integer", "Boolean") and v.start is not None}
