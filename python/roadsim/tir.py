"""Magic Formula tire from a `.tir` property file (MF-Tyre 5.2 / PAC2002), for the test plant.

Written independently of the estimator's Rust reader (src/estimator/tire/tir.rs and
tire/magic_formula.rs): its own line parser and its own evaluation of the same published
equations, so that the cross-check (tests/python/test_tir_cross_check.py) compares two
implementations, not one with itself.

Model (zero camber, no turn slip, nominal pressure; F_z0 = FNOMIN·LFZO, dfz = F_z/F_z0 − 1):

    F_x0 = D_x sin(C_x atan(B_x κ − E_x (B_x κ − atan B_x κ))),  K_x = F_z (PKX1 + PKX2 dfz) exp(PKX3 dfz)
    F_y0 = D_y sin(C_y atan(B_y t − E_y (B_y t − atan B_y t))),  t = tan α,
           K_y = PKY1 F_z0 sin(PKY4 atan(F_z / (PKY2 F_z0)))
    F_x = G_xα F_x0,  F_y = G_yκ F_y0  (cosine weighting functions with RBX*, RCX1, REX*, RBY*, RCY1, REY*)

The plant reads the same keys as the estimator and ignores the same ones (shifts, camber,
PEY3, moments; resources/README.md). Road friction: LMUX = LMUY = 1 and the road's μ scales
the peak (`peak` mode) or the whole curve (`force` mode), see `roadsim.tire`.

The evaluation is a scalar numba kernel (`magic_formula`) on the plant's packed parameter
record, whose `tir_*` fields `packed_values` fills from a file.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import lru_cache
from pathlib import Path

from numba import njit

SUPPORTED_FITTYP = (6, 21, 61, 62)


class TirError(ValueError):
    """A `.tir` file the plant cannot use; the message names the defect."""


def read_sections(text: str) -> dict[str, dict[str, str]]:
    """{SECTION: {KEY: value text}} with names upper-cased, comments ($, !) and quotes removed.

    Lines without '=' (table rows such as [SHAPE]'s) are skipped; a repeated key keeps its
    last value.
    """
    sections: dict[str, dict[str, str]] = {}
    current = None
    for number, raw in enumerate(text.splitlines(), start=1):
        cut = len(raw)
        for mark in ("$", "!"):
            pos = raw.find(mark)
            if pos >= 0:
                cut = min(cut, pos)
        line = raw[:cut].strip()
        if not line:
            continue
        if line.startswith("["):
            if not line.endswith("]"):
                raise TirError(f"line {number}: section header without ']'")
            current = line[1:-1].strip().upper()
            sections.setdefault(current, {})
            continue
        key, sep, value = line.partition("=")
        if not sep:
            continue
        key = key.strip().upper()
        if not key:
            raise TirError(f"line {number}: '=' without a key")
        sections.setdefault(current or "", {})[key] = value.strip().strip("'\"")
    return sections


class _Keys:
    def __init__(self, sections):
        self.s = sections

    def get(self, section: str, key: str, default=None) -> float:
        text = self.s.get(section, {}).get(key)
        if text is None:
            if default is None:
                raise TirError(f"missing key {key} in section [{section}]")
            return float(default)
        try:
            value = float(text)
        except ValueError:
            raise TirError(f"[{section}] {key} = {text!r} is not a number") from None
        if not math.isfinite(value):
            raise TirError(f"[{section}] {key} = {text!r} is not a finite number")
        return value


def _check(what: str, value: float, lo: float, hi: float) -> float:
    if not lo <= value <= hi:
        raise TirError(f"{what} = {value} outside [{lo}, {hi}]")
    return value


@dataclass(frozen=True)
class MagicFormulaTire:
    """The coefficients of one `.tir` file, scalings folded in, magnitudes in the estimator's
    sign convention (F_y has the sign of tan α, F_x of κ)."""

    fz0: float
    cx: float
    dx1: float
    dx2: float
    ex1: float
    ex2: float
    ex3: float
    ex4: float
    kx1: float
    kx2: float
    kx3: float
    cy: float
    dy1: float
    dy2: float
    ey1: float
    ey2: float
    ky1: float
    ky2: float
    ky4: float
    bxa1: float
    bxa2: float
    cxa: float
    exa1: float
    exa2: float
    byk1: float
    byk2: float
    cyk: float
    eyk1: float
    eyk2: float

    @classmethod
    def from_text(cls, text: str) -> MagicFormulaTire:
        k = _Keys(read_sections(text))
        fittyp = k.get("MODEL", "FITTYP")
        if fittyp not in SUPPORTED_FITTYP:
            raise TirError(f"FITTYP = {fittyp:g} is not a supported Magic Formula version {SUPPORTED_FITTYP}")
        sc = lambda key: _check(key, k.get("SCALING_COEFFICIENTS", key, 1.0), 0.0, 10.0)  # noqa: E731
        lo, la = "LONGITUDINAL_COEFFICIENTS", "LATERAL_COEFFICIENTS"
        fnomin = _check("FNOMIN", k.get("VERTICAL", "FNOMIN"), 100.0, 1e5)
        fz0 = fnomin * _check("LFZO", k.get("SCALING_COEFFICIENTS", "LFZO", 1.0), 0.1, 10.0)
        # ISO files give PDY1/PKY1 negative: friction as |PDY1 + PDY2 dfz|, oriented by PDY1.
        sdx = math.copysign(1.0, k.get(lo, "PDX1"))
        sdy = math.copysign(1.0, k.get(la, "PDY1"))
        t = cls(
            fz0=fz0,
            cx=_check("PCX1*LCX", k.get(lo, "PCX1") * sc("LCX"), 0.1, 2.0),
            dx1=sdx * k.get(lo, "PDX1"), dx2=sdx * k.get(lo, "PDX2", 0),
            ex1=k.get(lo, "PEX1") * sc("LEX"), ex2=k.get(lo, "PEX2", 0) * sc("LEX"),
            ex3=k.get(lo, "PEX3", 0) * sc("LEX"), ex4=k.get(lo, "PEX4", 0),
            kx1=k.get(lo, "PKX1") * sc("LKX"), kx2=k.get(lo, "PKX2", 0), kx3=k.get(lo, "PKX3", 0),
            cy=_check("PCY1*LCY", k.get(la, "PCY1") * sc("LCY"), 0.1, 2.0),
            dy1=sdy * k.get(la, "PDY1"), dy2=sdy * k.get(la, "PDY2", 0),
            ey1=k.get(la, "PEY1") * sc("LEY"), ey2=k.get(la, "PEY2", 0) * sc("LEY"),
            ky1=abs(k.get(la, "PKY1")) * sc("LKY"),
            ky2=_check("PKY2", k.get(la, "PKY2"), 0.01, 100.0),
            ky4=_check("PKY4", k.get(la, "PKY4", 2.0), 0.1, 10.0),
            bxa1=_check("RBX1*LXAL", k.get(lo, "RBX1") * sc("LXAL"), 0.0, 1e3), bxa2=k.get(lo, "RBX2"),
            cxa=_check("RCX1", k.get(lo, "RCX1"), 0.0, 2.0),
            exa1=k.get(lo, "REX1", 0), exa2=k.get(lo, "REX2", 0),
            byk1=_check("RBY1*LYKA", k.get(la, "RBY1") * sc("LYKA"), 0.0, 1e3), byk2=k.get(la, "RBY2"),
            cyk=_check("RCY1", k.get(la, "RCY1"), 0.0, 2.0),
            eyk1=k.get(la, "REY1", 0), eyk2=k.get(la, "REY2", 0),
        )
        _check("friction PDX1 at FNOMIN", t.dx1, 0.1, 3.0)
        _check("friction PDY1 at FNOMIN", t.dy1, 0.1, 3.0)
        _check("PKX1*FNOMIN (longitudinal stiffness)", t.kx1 * fz0, 1e3, 1e9)
        _check("cornering stiffness at FNOMIN", t.cornering_stiffness(fz0), 1e3, 1e7)
        _check("PEX1 (E_x at FNOMIN, driving)", t.ex1 * (1 - t.ex4), -1e3, 1.0)
        _check("PEX1 (E_x at FNOMIN, braking)", t.ex1 * (1 + t.ex4), -1e3, 1.0)
        _check("PEY1 (E_y at FNOMIN)", t.ey1, -1e3, 1.0)
        _check("REX1", t.exa1, -1e3, 1.0)
        _check("REY1", t.eyk1, -1e3, 1.0)
        _check("friction at 2 FNOMIN (PDX1 + PDX2)", t.dx1 + t.dx2, 1e-3, 10.0)
        _check("friction at 2 FNOMIN (PDY1 + PDY2)", t.dy1 + t.dy2, 1e-3, 10.0)
        _check("longitudinal stiffness at 2 FNOMIN", 2 * fz0 * (t.kx1 + t.kx2) * math.exp(t.kx3), 1.0, 1e10)
        return t

    @classmethod
    def from_file(cls, path) -> MagicFormulaTire:
        return _load(str(Path(path).resolve()))

    def cornering_stiffness(self, fz: float) -> float:
        """K_y at load fz [N/rad]."""
        return self.ky1 * self.fz0 * math.sin(self.ky4 * math.atan(max(fz, 0.0) / (self.ky2 * self.fz0)))


@lru_cache(maxsize=16)
def _load(path: str) -> MagicFormulaTire:
    return MagicFormulaTire.from_text(Path(path).read_text())


def packed_values(path: str | None) -> dict[str, float]:
    """The `tir_*` fields of the plant's packed record: the file's coefficients and
    `tir_on` = 1, or zeros (and `tir_on` = 0) without a file."""
    t = MagicFormulaTire.from_file(path) if path else None
    out = {f"tir_{f.name}": (getattr(t, f.name) if t else 0.0) for f in fields(MagicFormulaTire)}
    out["tir_on"] = 1.0 if t else 0.0
    return out


@njit(cache=True)
def _shaped(bx, e):
    return bx - e * (bx - math.atan(bx))


@njit(cache=True)
def _curve(k, c, d, e, x):
    """D sin(C atan(B x − E(B x − atan B x))) with B = K/(C D); 0 where D or K is 0."""
    if d <= 0.0 or k <= 0.0:
        return 0.0
    return d * math.sin(c * math.atan(_shaped(k / (c * d) * x, e)))


@njit(cache=True)
def magic_formula(q, fz, kappa, tan_alpha, mu_scale):
    """Combined-slip (F_x, F_y, D_x, D_y, K_x, K_y) of the `.tir` in record `q` at load fz, MF slip
    κ and tan α; `mu_scale` multiplies the peak friction only (LMUX = LMUY = mu_scale)."""
    fz = max(fz, 0.0)
    dfz = fz / q.tir_fz0 - 1.0
    dx = max(q.tir_dx1 + q.tir_dx2 * dfz, 0.0) * mu_scale * fz
    dy = max(q.tir_dy1 + q.tir_dy2 * dfz, 0.0) * mu_scale * fz
    kx = max(fz * (q.tir_kx1 + q.tir_kx2 * dfz) * math.exp(q.tir_kx3 * dfz), 0.0)
    ky = q.tir_ky1 * q.tir_fz0 * math.sin(q.tir_ky4 * math.atan(fz / (q.tir_ky2 * q.tir_fz0)))
    sgn = 1.0 if kappa >= 0.0 else -1.0
    ex = min((q.tir_ex1 + q.tir_ex2 * dfz + q.tir_ex3 * dfz * dfz) * (1.0 - q.tir_ex4 * sgn), 1.0)
    ey = min(q.tir_ey1 + q.tir_ey2 * dfz, 1.0)
    fx0 = _curve(kx, q.tir_cx, dx, ex, kappa)
    fy0 = _curve(ky, q.tir_cy, dy, ey, tan_alpha)
    bxa = q.tir_bxa1 * math.cos(math.atan(q.tir_bxa2 * kappa))
    exa = min(q.tir_exa1 + q.tir_exa2 * dfz, 1.0)
    byk = q.tir_byk1 * math.cos(math.atan(q.tir_byk2 * tan_alpha))
    eyk = min(q.tir_eyk1 + q.tir_eyk2 * dfz, 1.0)
    gxa = max(math.cos(q.tir_cxa * math.atan(_shaped(bxa * tan_alpha, exa))), 0.0)
    gyk = max(math.cos(q.tir_cyk * math.atan(_shaped(byk * kappa, eyk))), 0.0)
    return gxa * fx0, gyk * fy0, dx, dy, kx, ky


@njit(cache=True)
def plant_wheel(q, fz, kappa, tan_alpha, mu):
    """The plant's tire (`roadsim.tire.wheel_forces` contract) on the record's `.tir`.

    μ scales the peak (`peak` mode: LMUX = LMUY = μ, the stiffnesses stay) or the whole curve
    (`force`). The aligning moment keeps the plant's own collapsing trail (`roadsim.tire`),
    driven by the same normalised combined slip ψ = |(K_x σ_x/D_x, K_y σ_y/D_y)|,
    σ = (κ, tan α)/(1 + κ): the file's Mz coefficients are not read, and the rack-force tables
    calibrated with that trail stay valid. Returns (F_x, F_y, M_z, utilisation |F|/(μ F_z)).
    """
    fz = max(fz, 0.0)
    if q.force_mode:
        fx, fy, dx, dy, kx, ky = magic_formula(q, fz, kappa, tan_alpha, 1.0)
        fx, fy = mu * fx, mu * fy
    else:
        fx, fy, dx, dy, kx, ky = magic_formula(q, fz, kappa, tan_alpha, mu)
    denom = 1.0 + kappa
    psi = math.hypot(kx * kappa / denom / max(dx, 1e-6), ky * tan_alpha / denom / max(dy, 1e-6))
    t_p = q.trail0 * math.sqrt(fz / q.nominal_load) * math.cos(q.trail_c * math.atan(q.trail_b * psi))
    util = math.hypot(fx, fy) / max(mu * fz, 1e-6)
    return fx, fy, -t_p * fy, util


@njit(cache=True)
def magic_formula_flat(packed, fz, kappa, tan_alpha, out):
    """`magic_formula` at μ scale 1 over flat arrays; out[0] = F_x, out[1] = F_y (the cross-check)."""
    q = packed[0]
    for i in range(fz.size):
        r = magic_formula(q, fz[i], kappa[i], tan_alpha[i], 1.0)
        out[0, i], out[1, i] = r[0], r[1]
