"""Bridge-filling closures as data: stage I volume and stage II mobilities (docs/physics.md §6).

A :class:`Closure` holds the coefficients of one closure set (published in the thesis or
fitted by the pipeline) with its source and validity range. The published sets live in
``src/wetbridge/data/published_closures.yaml``; fitted sets are written in the same format
with :func:`dump` (results/closures/closures.yaml). With ``s = S+/h0+``, ``R_r = R1/R2``
(1 for monodisperse), ``h0+ = (h1+ + h2+)/2`` and ``dh = h2+ - h1+``:

* stage I (t+ = 1), 4.14-4.15 mono, 5.10-5.12 poly::

      V_b0+ = R_r^m (h0+)^n (c0 + c1 s + c2 s^2)

  mono published: m = 0, n = 1.5, c0 = 10.5, c1 = -8.0, so at S = 0 this is model B of
  chapter 6, V_b = 10.5 (h0+)^1.5 (6.10).
* the alternative stage-I form normalised by the type-II geometric volume V_bg+ (4.16-4.17
  mono, K_V2 = V_b0+/(V_bgII+ (h0+)^0.2) = 0.7 s + 2.2; 5.14-5.16 poly)::

      V_b0+ / V_bg+ = R_r^m (h0+)^n (c0 + c1 s + c2 s^2)        (block ``stage1_geometric``)

* stage II mobility, 4.18-4.22 mono, 5.18-5.23 poly::

      phi_mi = coeff R_r^m (h0+)^n (1 + k s) + dh_coeff dh

  mono published: phi_m = (phi_m1 + phi_m2)/2 = 5 h0+ (1 - 0.32 s) (4.19, 4.22) and
  |phi_m1 - phi_m2| = 2.9 |h1+ - h2+| (4.20), split as dh_coeff = +-1.45. The format defines
  dh = |h2+ - h1+| for the thesis convention h1 <= h2 (particle 1 has less liquid and the
  larger mobility); here the signed dh = h2+ - h1+ is used, which equals it under that
  convention and swaps the mobilities with the labels when h1 > h2.

Negative values (only far outside the validity range) are clipped to 0: a bridge volume
and a mobile liquid fraction cannot be negative. Outside ``validity`` a
:class:`ClosureRangeWarning` is issued (``check="warn"``), or a :class:`ClosureRangeError`
raised (``check="raise"``), or nothing (``check="ignore"``, e.g. in DEM loops).

Poly units (5.2): h0+, S+ over R2; volumes over R_eff^3.
"""
from __future__ import annotations

import json
import math
import numbers
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from .io import write_text

PUBLISHED = Path(__file__).resolve().parent / "data" / "published_closures.yaml"

KINDS = ("mono", "poly")
STAGE1_KEYS = ("m", "n", "c0", "c1", "c2")
MOBILITY_KEYS = ("coeff", "m", "n", "k", "dh_coeff")
VALIDITY_KEYS = ("h0_plus", "S_over_h0", "R_r")
PARTICLES = ("particle1", "particle2")
TOP_KEYS = ("kind", "source", "a", "validity", "stage1", "stage1_geometric", "mobility", "uncertainty")


class ClosureError(ValueError):
    """Invalid closure input (names the quantity and the allowed range)."""


class ClosureFileError(ClosureError):
    """Malformed closure file or mapping (names the file and the key)."""


class ClosureRangeError(ClosureError):
    """Closure evaluated outside its validity range with ``check="raise"``."""


class ClosureRangeWarning(UserWarning):
    """Closure evaluated outside its validity range."""


def _out(x):
    x = np.asarray(x, dtype=float)
    return x.item() if x.ndim == 0 else x


@dataclass
class Closure:
    """One closure set (see the module docstring for the formulas and the file format)."""

    kind: str
    source: str
    a: float
    validity: dict
    stage1: dict
    mobility: dict
    stage1_geometric: dict | None = None
    uncertainty: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)

    # ------------------------------------------------------------------ validity
    def out_of_range(self, h0_plus, S_plus=0.0, R_r=1.0) -> list[str]:
        """Messages for every quantity outside ``validity`` (empty list: in range)."""
        h0 = np.asarray(h0_plus, dtype=float)
        s = np.asarray(S_plus, dtype=float) / h0
        rr = np.asarray(R_r, dtype=float)
        msgs = []
        for name, val in (("h0_plus", h0), ("S_over_h0", s), ("R_r", rr)):
            lo, hi = self.validity[name]
            tol = 1e-9 * max(abs(lo), abs(hi), 1.0)
            if np.any(val < lo - tol) or np.any(val > hi + tol):
                bad = val[(val < lo - tol) | (val > hi + tol)] if val.ndim else val
                msgs.append(
                    f"{self.kind} closure: {name} = {np.atleast_1d(bad)[0]:.6g} outside validity "
                    f"[{lo:g}, {hi:g}] ({self.source})"
                )
        return msgs

    def in_range(self, h0_plus, S_plus=0.0, R_r=1.0) -> bool:
        """True if (h0+, S+/h0+, R_r) lie in the validity range."""
        return not self.out_of_range(h0_plus, S_plus, R_r)

    def _check(self, check, h0_plus, S_plus, R_r):
        if check == "ignore":
            return
        if check not in ("warn", "raise"):
            raise ClosureError(f"check must be 'warn', 'raise' or 'ignore', got {check!r}")
        msgs = self.out_of_range(h0_plus, S_plus, R_r)
        if msgs and check == "raise":
            raise ClosureRangeError("; ".join(msgs))
        for m in msgs:
            warnings.warn(m, ClosureRangeWarning, stacklevel=3)

    @staticmethod
    def _inputs(h0_plus, S_plus, R_r):
        h0 = np.asarray(h0_plus, dtype=float)
        S = np.asarray(S_plus, dtype=float)
        rr = np.asarray(R_r, dtype=float)
        if np.any(~(h0 > 0)) or np.any(~np.isfinite(h0)):
            raise ClosureError(f"mean film height h0+ must be finite and > 0, got {h0_plus}")
        if np.any(~(S >= 0)) or np.any(~np.isfinite(S)):
            raise ClosureError(f"half gap S+ must be finite and >= 0, got {S_plus}")
        if np.any(~(rr > 0)) or np.any(rr > 1):
            raise ClosureError(f"radius ratio R_r = R1/R2 must be in (0, 1], got {R_r}")
        return h0, S / h0, rr

    # ------------------------------------------------------------------ stage I
    def stage1_volume(self, h0_plus, S_plus, R_r=1.0, check="warn"):
        """Bridge volume V_b0+ at the end of stage I, t+ = 1 (4.14-4.15 mono, 5.10-5.12 poly).

        ``R_r^m (h0+)^n (c0 + c1 s + c2 s^2)``, s = S+/h0+, clipped at 0.
        """
        h0, s, rr = self._inputs(h0_plus, S_plus, R_r)
        self._check(check, h0, S_plus, rr)
        c = self.stage1
        v = rr ** c["m"] * h0 ** c["n"] * (c["c0"] + c["c1"] * s + c["c2"] * s * s)
        return _out(np.maximum(v, 0.0))

    def model_b_volume(self, h0_plus, check="warn"):
        """Model B of chapter 6 (6.10): the stage-I volume with separation neglected (S = 0).

        For the published mono closure: V_b+ = 10.5 (h0+)^1.5.
        """
        return self.stage1_volume(h0_plus, 0.0, 1.0, check)

    def stage1_geometric_ratio(self, h0_plus, S_plus, R_r=1.0, check="warn"):
        """V_b0+/V_bg+ from the ``stage1_geometric`` block: K_V2 (h0+)^0.2 of 4.16-4.17 (mono),
        5.16 (poly): ``R_r^m (h0+)^n (c0 + c1 s + c2 s^2)``."""
        if not self.stage1_geometric:
            raise ClosureError(f"{self.kind} closure ({self.source}) has no stage1_geometric block")
        h0, s, rr = self._inputs(h0_plus, S_plus, R_r)
        self._check(check, h0, S_plus, rr)
        c = self.stage1_geometric
        return _out(rr ** c["m"] * h0 ** c["n"] * (c["c0"] + c["c1"] * s + c["c2"] * s * s))

    def stage1_volume_geometric(self, h0_plus, S_plus, R_r=1.0, h1_plus=None, h2_plus=None, check="warn"):
        """Stage-I volume via the type-II geometric volume: V_b0+ = ratio * V_bg+ (4.16-4.17, 5.16).

        V_bg is :func:`wetbridge.geometry.type2_volume` for spheres of radius R_r and 1 (units
        of R2) with films h1+, h2+ (default both h0+) and half gap S+, divided by R_eff^3,
        R_eff = 2 R_r/(1 + R_r) (5.1-5.2; = 1 for mono). Scalars only.
        """
        from . import geometry  # lazy: written concurrently by another engineer

        h1 = float(h0_plus if h1_plus is None else h1_plus)
        h2 = float(h0_plus if h2_plus is None else h2_plus)
        ratio = self.stage1_geometric_ratio(h0_plus, S_plus, R_r, check)
        R_eff = 2.0 * R_r / (1.0 + R_r)
        vbg = geometry.type2_volume(float(R_r), h1, 1.0, h2, float(S_plus)) / R_eff**3
        return ratio * vbg

    # ------------------------------------------------------------------ stage II
    def mobilities(self, h1_plus, h2_plus, S_plus, R_r=1.0, check="warn"):
        """Mobility parameters (phi_m1, phi_m2) (4.18-4.22 mono, 5.18-5.23 poly).

        ``phi_mi = coeff R_r^m (h0+)^n (1 + k s) + dh_coeff (h2+ - h1+)``, h0+ = (h1+ + h2+)/2,
        s = S+/h0+, clipped at 0.
        """
        h1 = np.asarray(h1_plus, dtype=float)
        h2 = np.asarray(h2_plus, dtype=float)
        if np.any(~(h1 >= 0)) or np.any(~(h2 >= 0)):
            raise ClosureError(f"film heights h1+, h2+ must be >= 0, got {h1_plus}, {h2_plus}")
        h0, s, rr = self._inputs(0.5 * (h1 + h2), S_plus, R_r)
        self._check(check, h0, S_plus, rr)
        dh = h2 - h1
        out = []
        for p in PARTICLES:
            c = self.mobility[p]
            phi = c["coeff"] * rr ** c["m"] * h0 ** c["n"] * (1.0 + c["k"] * s) + c["dh_coeff"] * dh
            out.append(_out(np.maximum(phi, 0.0)))
        return tuple(out)

    def filling_prediction(self, t_plus, h1_plus, h2_plus, S_plus, R_r=1.0, check="warn") -> dict:
        """What the closure predicts for a pair (docs/physics.md §5-§6): V_b+, L_p1+, L_p2+ at ``t_plus``.

        Stage I gives V_b0+ at t+ = 1 (:meth:`stage1_volume`), half of it taken from each
        particle's film liquid (6.6; particle 1 of radius R_r, particle 2 of radius 1, films h1+,
        h2+ over R2, volumes over R_eff^3, 5.2), as model C of chapter 6 starts a bridge; then the
        filling model (A.18-A.20, :func:`wetbridge.filling.analytic_two_particle`) with the
        closure's mobilities and ``a``. NaN before t+ = 1 (stage I is not resolved in time).
        """
        from .filling import analytic_two_particle
        from .scaling import film_to_liquid

        h1, h2, rr = float(h1_plus), float(h2_plus), float(R_r)
        h0 = 0.5 * (h1 + h2)
        vb0 = float(self.stage1_volume(h0, S_plus, rr, check))
        phi1, phi2 = (float(p) for p in self.mobilities(h1, h2, S_plus, rr, check="ignore"))
        vol = (2.0 * rr / (1.0 + rr)) ** 3
        L1 = float(film_to_liquid(h1 / rr, rr)) / vol - 0.5 * vb0
        L2 = float(film_to_liquid(h2, 1.0)) / vol - 0.5 * vb0
        a = np.atleast_1d(np.asarray(self.a, dtype=float))
        t = np.asarray(t_plus, dtype=float)
        L1t, L2t, Vbt = analytic_two_particle(np.maximum(t - 1.0, 0.0), L1, L2, vb0, float(a[0]), float(a[-1]),
                                              phi1, phi2)
        before = t < 1.0
        return {k: _out(np.where(before, np.nan, np.asarray(v, dtype=float)))
                for k, v in (("V_b", Vbt), ("L_p1", L1t), ("L_p2", L2t))}

    # ------------------------------------------------------------------ export
    def dem_constants(self) -> dict:
        """Flat dict of floats for rendering the LIGGGHTS input (model C, stage I + II).

        Keys: ``a``; ``stage1_m, stage1_n, stage1_c0, stage1_c1, stage1_c2``;
        ``mob1_coeff, mob1_m, mob1_n, mob1_k, mob1_dh_coeff`` and the same with ``mob2_``;
        ``valid_h0_min, valid_h0_max, valid_s_min, valid_s_max, valid_Rr_min, valid_Rr_max``.
        """
        d = {"a": float(self.a)}
        for k in STAGE1_KEYS:
            d[f"stage1_{k}"] = float(self.stage1[k])
        for i, p in enumerate(PARTICLES, 1):
            for k in MOBILITY_KEYS:
                d[f"mob{i}_{k}"] = float(self.mobility[p][k])
        for key, short in (("h0_plus", "h0"), ("S_over_h0", "s"), ("R_r", "Rr")):
            d[f"valid_{short}_min"], d[f"valid_{short}_max"] = map(float, self.validity[key])
        return d

    def to_dict(self) -> dict:
        d = {
            "kind": self.kind,
            "source": self.source,
            "a": float(self.a),
            "validity": {k: [float(v) for v in self.validity[k]] for k in VALIDITY_KEYS},
            "stage1": {k: float(self.stage1[k]) for k in STAGE1_KEYS},
        }
        if self.stage1_geometric:
            d["stage1_geometric"] = {k: float(self.stage1_geometric[k]) for k in STAGE1_KEYS}
        d["mobility"] = {p: {k: float(self.mobility[p][k]) for k in MOBILITY_KEYS} for p in PARTICLES}
        d["uncertainty"] = {str(k): [float(x) for x in v] for k, v in self.uncertainty.items()}
        d.update(self.extra)
        return d

    def to_yaml(self, path=None) -> str:
        """The closure in the closure-file format; written atomically to ``path`` if given."""
        text = _closure_text(self)
        if path is not None:
            write_text(path, text)
        return text


# ---------------------------------------------------------------------- text format
def _num(x) -> str:
    return repr(float(x))


def _flow(d: dict, keys) -> str:
    return "{" + ", ".join(f"{k}: {_num(d[k])}" for k in keys) + "}"


def _closure_lines(c: Closure) -> list[str]:
    lines = [
        f"kind: {c.kind}",
        f"source: {json.dumps(c.source)}",
        f"a: {_num(c.a)}",
        "validity: {" + ", ".join(
            f"{k}: [{_num(c.validity[k][0])}, {_num(c.validity[k][1])}]" for k in VALIDITY_KEYS) + "}",
        f"stage1: {_flow(c.stage1, STAGE1_KEYS)}",
    ]
    if c.stage1_geometric:
        lines.append(f"stage1_geometric: {_flow(c.stage1_geometric, STAGE1_KEYS)}")
    lines.append("mobility:")
    for p in PARTICLES:
        lines.append(f"  {p}: {_flow(c.mobility[p], MOBILITY_KEYS)}")
    lines.append("uncertainty: {" + ", ".join(
        f"{json.dumps(str(k))}: [{_num(v[0])}, {_num(v[1])}]" for k, v in c.uncertainty.items()) + "}")
    if c.extra:
        extra = yaml.safe_dump(_plain(c.extra), default_flow_style=False, sort_keys=False)
        lines.extend(extra.rstrip("\n").split("\n"))
    return lines


def _plain(o):
    """numpy scalars/arrays -> plain Python for yaml.safe_dump."""
    if isinstance(o, dict):
        return {str(k): _plain(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_plain(v) for v in o]
    if isinstance(o, np.ndarray):
        return _plain(o.tolist())
    if isinstance(o, np.generic):
        return o.item()
    return o


def _closure_text(c: Closure) -> str:
    return "\n".join(_closure_lines(c)) + "\n"


def dumps(closures) -> str:
    """Text of one Closure (single-closure file) or of a mapping/list of closures
    ({mono: ..., poly: ...}, as the published file)."""
    if isinstance(closures, Closure):
        return _closure_text(closures)
    items = closures.values() if isinstance(closures, dict) else closures
    out = []
    seen = set()
    for c in items:
        if c.kind in seen:
            raise ClosureError(f"two closures of kind {c.kind!r}: a file holds at most one per kind")
        seen.add(c.kind)
        out.append(f"{c.kind}:")
        out.extend("  " + line for line in _closure_lines(c))
    return "\n".join(out) + "\n"


def dump(closures, path) -> str:
    """Write one Closure or several (mapping/list, at most one per kind) atomically to ``path``."""
    text = dumps(closures)
    write_text(path, text)
    return text


# ---------------------------------------------------------------------- parsing
def _number(v, where, key, positive=False):
    if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
        raise ClosureFileError(f"{where}: key '{key}' must be a finite number, got {v!r}")
    if positive and not v > 0:
        raise ClosureFileError(f"{where}: key '{key}' must be > 0, got {v!r}")
    return float(v)


def _block(d, where, key, keys):
    if not isinstance(d, dict):
        raise ClosureFileError(f"{where}: key '{key}' must be a mapping with keys {', '.join(keys)}, got {d!r}")
    missing = [k for k in keys if k not in d]
    if missing:
        raise ClosureFileError(f"{where}: key '{key}.{missing[0]}' is missing (needs {', '.join(keys)})")
    unknown = [k for k in d if k not in keys]
    if unknown:
        raise ClosureFileError(f"{where}: unknown key '{key}.{unknown[0]}' (allowed: {', '.join(keys)})")
    return {k: _number(d[k], where, f"{key}.{k}") for k in keys}


def from_dict(d: dict, where: str = "closure") -> Closure:
    """Validate a mapping in the closure-file format and build a :class:`Closure`.

    Errors (:class:`ClosureFileError`) name ``where`` and the offending key. Unknown
    top-level keys are kept in ``Closure.extra`` and written back by :func:`dump`.
    """
    if not isinstance(d, dict):
        raise ClosureFileError(f"{where}: a closure must be a mapping, got {type(d).__name__}")
    for key in ("kind", "source", "a", "validity", "stage1", "mobility"):
        if key not in d:
            raise ClosureFileError(f"{where}: key '{key}' is missing")
    kind = d["kind"]
    if kind not in KINDS:
        raise ClosureFileError(f"{where}: key 'kind' must be one of {', '.join(KINDS)}, got {kind!r}")
    source = d["source"]
    if not isinstance(source, str) or not source.strip():
        raise ClosureFileError(f"{where}: key 'source' must be a non-empty string, got {source!r}")
    a = _number(d["a"], where, "a", positive=True)
    val = d["validity"]
    if not isinstance(val, dict):
        raise ClosureFileError(f"{where}: key 'validity' must be a mapping with keys {', '.join(VALIDITY_KEYS)}")
    validity = {}
    for k in VALIDITY_KEYS:
        if k not in val:
            raise ClosureFileError(f"{where}: key 'validity.{k}' is missing")
        v = val[k]
        if not isinstance(v, (list, tuple)) or len(v) != 2:
            raise ClosureFileError(f"{where}: key 'validity.{k}' must be a pair [low, high], got {v!r}")
        lo, hi = (_number(x, where, f"validity.{k}") for x in v)
        if lo > hi:
            raise ClosureFileError(f"{where}: key 'validity.{k}' must have low <= high, got [{lo}, {hi}]")
        validity[k] = (lo, hi)
    unknown = [k for k in val if k not in VALIDITY_KEYS]
    if unknown:
        raise ClosureFileError(f"{where}: unknown key 'validity.{unknown[0]}' (allowed: {', '.join(VALIDITY_KEYS)})")
    stage1 = _block(d["stage1"], where, "stage1", STAGE1_KEYS)
    geo = d.get("stage1_geometric")
    stage1_geometric = None if geo is None else _block(geo, where, "stage1_geometric", STAGE1_KEYS)
    mob = d["mobility"]
    if not isinstance(mob, dict):
        raise ClosureFileError(f"{where}: key 'mobility' must be a mapping with keys particle1, particle2")
    mobility = {}
    for p in PARTICLES:
        if p not in mob:
            raise ClosureFileError(f"{where}: key 'mobility.{p}' is missing")
        mobility[p] = _block(mob[p], where, f"mobility.{p}", MOBILITY_KEYS)
    unknown = [k for k in mob if k not in PARTICLES]
    if unknown:
        raise ClosureFileError(f"{where}: unknown key 'mobility.{unknown[0]}' (allowed: particle1, particle2)")
    unc = d.get("uncertainty") or {}
    if not isinstance(unc, dict):
        raise ClosureFileError(f"{where}: key 'uncertainty' must be a mapping coefficient -> [low, high]")
    uncertainty = {}
    for k, v in unc.items():
        if not isinstance(v, (list, tuple)) or len(v) != 2:
            raise ClosureFileError(f"{where}: key 'uncertainty.{k}' must be a pair [low, high], got {v!r}")
        uncertainty[str(k)] = tuple(_number(x, where, f"uncertainty.{k}") for x in v)
    extra = {k: v for k, v in d.items() if k not in TOP_KEYS}
    return Closure(kind, source, a, validity, stage1, mobility, stage1_geometric, uncertainty, extra)


def loads(text: str, kind: str | None = None, where: str = "closure") -> Closure:
    """Parse closure-file text: a single closure, or a mapping {mono: ..., poly: ...}."""
    try:
        d = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ClosureFileError(f"{where}: not valid YAML: {exc}") from None
    if not isinstance(d, dict):
        raise ClosureFileError(f"{where}: a closure file must hold a mapping, got {type(d).__name__}")
    if kind is not None and kind not in KINDS:
        raise ClosureError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    if "kind" in d:
        c = from_dict(d, where)
        if kind is not None and c.kind != kind:
            raise ClosureFileError(f"{where}: holds a {c.kind!r} closure, {kind!r} requested")
        return c
    kinds = [k for k in d if k in KINDS]
    if not kinds:
        raise ClosureFileError(f"{where}: key 'kind' is missing (nor does it map {'/'.join(KINDS)} to closures)")
    if kind is None:
        if len(kinds) > 1:
            raise ClosureFileError(f"{where}: holds several closures ({', '.join(kinds)}): pass kind=")
        kind = kinds[0]
    if kind not in d:
        raise ClosureFileError(f"{where}: key '{kind}' is missing (holds {', '.join(kinds)})")
    c = from_dict(d[kind], f"{where}[{kind}]")
    if c.kind != kind:
        raise ClosureFileError(f"{where}[{kind}]: key 'kind' is {c.kind!r}, expected {kind!r}")
    return c


def from_yaml(path, kind: str | None = None) -> Closure:
    """Read a closure file (single closure or {mono: ..., poly: ...}; then ``kind`` selects)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ClosureFileError(f"{path}: cannot read closure file: {exc.strerror}") from None
    return loads(text, kind, where=str(path))


def load_all(path) -> dict:
    """All closures of a file as {kind: Closure}."""
    path = Path(path)
    d = yaml.safe_load(path.read_text())
    if isinstance(d, dict) and "kind" in d:
        c = from_dict(d, str(path))
        return {c.kind: c}
    return {k: loads(path.read_text(), k, str(path)) for k in (d or {}) if k in KINDS}


def predict_scene(scene: dict, t_plus):
    """The published closures' prediction (:meth:`Closure.filling_prediction`) for a DNS scene
    (a dict with R1, R2, h1, h2, S in any length unit; mono or poly by the radii) at ``t_plus``:
    (dict V_b, L_p1, L_p2, or None for a single sphere or when no t+ >= 1; a note naming what
    lies outside the closures' validity, '' if nothing). Volumes over R_eff^3 as in bridge.csv."""
    t = np.asarray(t_plus, dtype=float)
    if scene.get("single") or not np.any(t >= 1.0):
        return None, ""
    R1, R2 = float(scene["R1"]), float(scene["R2"])
    h1, h2, S = float(scene["h1"]) / R2, float(scene["h2"]) / R2, float(scene["S"]) / R2
    clo = published("mono" if R1 == R2 else "poly")
    out = clo.out_of_range(0.5 * (h1 + h2), S, R1 / R2)
    try:
        pred = clo.filling_prediction(t, h1, h2, S, R1 / R2, check="ignore")
    except ClosureError as exc:
        return None, str(exc)
    # messages read "<kind> closure: <name> = <value> outside validity [lo, hi] (<source>)"
    names = [m.split(": ", 1)[1].split(" outside")[0] for m in out]
    return pred, ("outside validity: " + ", ".join(names)) if names else ""


def published(kind: str = "mono") -> Closure:
    """The thesis's closure set: ``"mono"`` (ch. 4, AIChE J. 2016) or ``"poly"`` (ch. 5, 2017)."""
    if kind not in KINDS:
        raise ClosureError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    return from_yaml(PUBLISHED, kind)
