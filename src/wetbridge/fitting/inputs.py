"""Input contract of the closures stage: one DNS case's ``bridge.csv`` and ``case.json`` (docs/physics.md
§3), read and checked, and the window of its series that the filling model is fitted to
(t+ >= t_start, before rupture; sec. 4.2.4). Failed runs and unusable series are :class:`CaseSkipped`
with their reason; malformed files are :class:`FitInputError` naming the case and the problem.
"""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..contracts import BRIDGE_COLUMNS, OK_STRINGS, RUN_OK, run_status

#: columns bridge.csv must have (DNS post-processing, docs/physics.md §3)
REQUIRED_COLUMNS = tuple(BRIDGE_COLUMNS)
#: keys case.json must have (lengths over R2 = 1)
REQUIRED_META = ("R1", "R2", "h1", "h2", "S", "Re", "rho_ratio", "mu_ratio", "dx_over_h", "status")
SERIES = {"V_b": "V_b_plus", "L_p1": "L_p1_plus", "L_p2": "L_p2_plus"}


class FitInputError(ValueError):
    """A DNS case's files are malformed or unusable; the message names the case and the problem."""

    def __init__(self, case: str, problem: str):
        self.case = case
        self.problem = problem
        super().__init__(f"DNS case {case!r}: {problem}")


class CaseSkipped(FitInputError):
    """A case that ran but cannot be fitted (failed run, ruptured before enough data)."""


class FitError(ValueError):
    """A fit could not be done (bad settings, no usable data); the message says why."""


# ----------------------------------------------------------------------------------------
# input: one DNS case
# ----------------------------------------------------------------------------------------


@dataclasses.dataclass
class CaseData:
    """One DNS case: its series (t+ ascending) and its case.json."""

    name: str
    frame: pd.DataFrame
    meta: dict
    t_rupture: float | None = None  # first t+ at which a neck film is thinner than the threshold
    notes: list = dataclasses.field(default_factory=list)

    @property
    def R_r(self) -> float:
        return float(self.meta["R1"]) / float(self.meta["R2"])

    @property
    def h0(self) -> float:
        """h0+ = (h1+ + h2+)/2 (sec. 4.2.1; lengths over R2)."""
        return 0.5 * (float(self.meta["h1"]) + float(self.meta["h2"])) / float(self.meta["R2"])

    @property
    def S(self) -> float:
        return float(self.meta["S"]) / float(self.meta["R2"])

    @property
    def dh(self) -> float:
        """h2+ - h1+ (>= 0 in the monodisperse convention: particle 1 has less liquid)."""
        return (float(self.meta["h2"]) - float(self.meta["h1"])) / float(self.meta["R2"])


def read_case(case_dir, name: str | None = None) -> CaseData:
    """Read ``bridge.csv`` and ``case.json`` of one case and check them.

    The run status (and its reason) is taken from case.json or, if it has none, from
    ``status.json`` beside it (as the DNS rules write it).

    Raises :class:`FitInputError` (missing file or column, NaN, t+ not increasing, missing
    or unphysical case.json entries) and :class:`CaseSkipped` (status says the run failed).
    """
    case_dir = Path(case_dir)
    name = name or case_dir.name
    csv, meta_path = case_dir / "bridge.csv", case_dir / "case.json"
    for p in (csv, meta_path):
        if not p.exists():
            raise FitInputError(name, f"missing file {p}")
    try:
        meta = json.loads(meta_path.read_text())
    except json.JSONDecodeError as exc:
        raise FitInputError(name, f"{meta_path} is not valid JSON: {exc}") from None
    if not isinstance(meta, dict):
        raise FitInputError(name, f"{meta_path} must hold a JSON object, got {type(meta).__name__}")
    status_path = case_dir / "status.json"  # written beside case.json by the DNS rules (dns_finish)
    if status_path.exists():
        try:
            st = json.loads(status_path.read_text())
        except json.JSONDecodeError as exc:
            raise FitInputError(name, f"{status_path} is not valid JSON: {exc}") from None
        if isinstance(st, dict):
            meta = dict(meta)
            for key in ("status", "reason", "rupture_t_plus", "stop"):
                if key in st and key not in meta:
                    meta[key] = st[key]
    _check_status(name, meta)  # a failed run's bridge.csv may be empty: look at the status first
    try:
        frame = pd.read_csv(csv)
    except (pd.errors.EmptyDataError, pd.errors.ParserError) as exc:
        raise FitInputError(name, f"{csv} cannot be read as CSV: {exc}") from None
    return check_case(name, frame, meta)


def _check_status(name: str, meta: dict) -> None:
    """CaseSkipped unless the run status says the run finished (wetbridge.contracts: ``ok``, or a
    legacy synonym of it that older results may carry)."""
    if "status" not in meta:
        raise FitInputError(name, f"neither case.json nor status.json gives the run 'status'; required keys: {list(REQUIRED_META)}")
    if run_status(meta["status"]) != RUN_OK:
        reason = next((str(meta[k]) for k in ("reason", "message", "error", "failure") if meta.get(k)), "")
        raise CaseSkipped(name, f"status {meta['status']!r} (not one of {list(OK_STRINGS)})" + (f": {reason}" if reason else ""))


def check_case(name: str, frame: pd.DataFrame, meta: dict) -> CaseData:
    """Validate a case's series and metadata (see :func:`read_case`)."""
    missing = [k for k in REQUIRED_META if k not in meta]
    if missing:
        raise FitInputError(name, f"case.json lacks the key(s) {missing}; required: {list(REQUIRED_META)}")
    _check_status(name, meta)
    for key in ("R1", "R2", "h1", "h2", "S", "dx_over_h"):
        try:
            val = float(meta[key])
        except (TypeError, ValueError):
            raise FitInputError(name, f"case.json {key} = {meta[key]!r} is not a number") from None
        if not math.isfinite(val):
            raise FitInputError(name, f"case.json {key} = {val} is not finite")
    R1, R2, h1, h2, S = (float(meta[k]) for k in ("R1", "R2", "h1", "h2", "S"))
    if not (0 < R1 <= R2):
        raise FitInputError(name, f"case.json needs 0 < R1 <= R2 (particle 1 the smaller), got R1={R1}, R2={R2}")
    if not (h1 > 0 and h2 > 0):
        raise FitInputError(name, f"case.json film heights must be > 0, got h1={h1}, h2={h2}")
    if not (0 <= S < 0.5 * (h1 + h2)):
        raise FitInputError(name, f"case.json half gap S must satisfy 0 <= S < h0 = {0.5 * (h1 + h2)}, got S={S}")

    cols = [c for c in REQUIRED_COLUMNS if c not in frame.columns]
    if cols:
        raise FitInputError(name, f"bridge.csv lacks the column(s) {cols}; required: {list(REQUIRED_COLUMNS)}")
    frame = frame.loc[:, list(REQUIRED_COLUMNS)].copy()
    for c in REQUIRED_COLUMNS:
        frame[c] = pd.to_numeric(frame[c], errors="coerce")
    if len(frame) == 0:
        raise FitInputError(name, "bridge.csv has no rows")
    t = frame["t_plus"].to_numpy()
    if not np.all(np.isfinite(t)):
        bad = int(np.flatnonzero(~np.isfinite(t))[0])
        raise FitInputError(name, f"bridge.csv t_plus is not a finite number in row {bad + 1}")
    if np.any(np.diff(t) <= 0):
        bad = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise FitInputError(name, f"bridge.csv t_plus must increase strictly; row {bad + 2} has t+ = {t[bad + 1]} after {t[bad]}")
    return CaseData(name=name, frame=frame.reset_index(drop=True), meta=dict(meta))


@dataclasses.dataclass
class Series:
    """The window of a case that is fitted: t+ >= t_start, before rupture, up to t_end."""

    case: str
    t: np.ndarray
    y: dict  # "V_b", "L_p1", "L_p2" -> arrays on t
    t0: float
    y0: dict  # the same at t0 (interpolated): the initial condition
    conservation_error: float  # max |V_b + L_p1 + L_p2 - total| / total over the window
    t_rupture: float | None


def fit_window(case: CaseData, t_start=1.0, t_end=None, min_points=10, rupture_cells=0.5,
               max_conservation_error=None, ic_window=0.0) -> Series:
    """Cut the series to the fitted window and check it.

    Rupture (docs/physics.md §3: data after rupture is discarded): the first sample at which either neck
    film ``h_neck_i+`` is below ``rupture_cells`` grid cells (``dx+ = dx_over_h * min(h1, h2)``
    unless case.json gives ``dx``; with the neck refinement, the wall cell of each particle's film
    band, case.json ``neck_dx``; the DNS extraction truncates at 0.5 cells the same way)
    ends the usable data. Raises :class:`FitInputError` for NaNs inside the window or a
    series that does not cover ``t_start``; :class:`CaseSkipped` if fewer than ``min_points``
    samples remain after ``t_start`` (e.g. an early rupture) or the liquid is not conserved
    to ``max_conservation_error``.

    Initial condition: the series at ``t_start`` by linear interpolation, or (``ic_window > 0``)
    by a straight line fitted (least squares) to the samples with t_start <= t+ <= t_start +
    ic_window and extrapolated to t_start (one-sided: stage I before t_start follows other
    physics), which keeps a single jump of a coarse-grid neck position from setting the state.
    """
    f = case.frame
    t = f["t_plus"].to_numpy(float)
    if case.meta.get("dx") is not None:
        dx = float(case.meta["dx"]) / float(case.meta["R2"])
    else:
        dx = float(case.meta["dx_over_h"]) * min(float(case.meta["h1"]), float(case.meta["h2"])) / float(case.meta["R2"])
    cells = [dx, dx]
    if case.meta.get("neck_dx") is not None:  # the neck refinement's wall cells (dns_finish)
        nd = case.meta["neck_dx"]
        ok = isinstance(nd, list) and len(nd) == 2 and all(isinstance(v, (int, float)) and v > 0 for v in nd)
        if not ok:
            raise FitInputError(case.name, f"case.json neck_dx = {nd!r}: must be two wall cells > 0 (one per particle)")
        cells = [float(v) / float(case.meta["R2"]) for v in nd]
    t_rup = None
    if rupture_cells is not None and rupture_cells > 0:
        thin = np.zeros(t.size, dtype=bool)
        for i, cell in ((1, cells[0]), (2, cells[1])):
            neck = f[f"h_neck{i}_plus"].to_numpy(float)
            thin |= np.isfinite(neck) & (neck < rupture_cells * cell)
        below = np.flatnonzero(thin & (t > 0))
        if below.size:
            t_rup = float(t[below[0]])
    keep = np.ones_like(t, dtype=bool) if t_rup is None else t < t_rup
    if t_end is not None:
        keep &= t <= t_end
    if t[0] > t_start:
        raise FitInputError(case.name, f"series starts at t+ = {t[0]:g}, after t_start = {t_start:g}: the initial condition at t+ = {t_start:g} cannot be interpolated")
    if t_rup is not None and t_rup <= t_start:
        raise CaseSkipped(case.name, f"film ruptured (neck film < {rupture_cells:g} cells) at t+ = {t_rup:g}, before t_start = {t_start:g}")
    if t[keep][-1] < t_start:
        raise FitInputError(case.name, f"series ends at t+ = {t[keep][-1]:g}, before t_start = {t_start:g}")
    cols = [SERIES[k] for k in SERIES]  # liquid_total_plus may be NaN where the solver wrote no total
    window = keep & (t >= t_start)
    # the samples around t_start are needed for the initial condition too
    i0 = int(np.searchsorted(t, t_start, side="right")) - 1
    around = window.copy()
    around[max(i0, 0)] = True
    for c in cols:
        v = f[c].to_numpy(float)[around]
        if not np.all(np.isfinite(v)):
            bad = np.flatnonzero(around)[np.flatnonzero(~np.isfinite(v))[0]]
            raise FitInputError(case.name, f"bridge.csv {c} is NaN or not a number at t+ = {t[bad]:g} (row {bad + 1})")
        if np.any(v < 0):
            bad = np.flatnonzero(around)[np.flatnonzero(v < 0)[0]]
            raise FitInputError(case.name, f"bridge.csv {c} is negative ({v[v < 0][0]:g}) at t+ = {t[bad]:g}; volumes must be >= 0")
    n = int(window.sum())
    if n < min_points:
        why = f" (the film ruptured at t+ = {t_rup:g})" if t_rup is not None else ""
        raise CaseSkipped(case.name, f"only {n} samples with t+ >= {t_start:g}{why}; at least min_points = {min_points} are needed")
    tw = t[window]
    y = {k: f[c].to_numpy(float)[window] for k, c in SERIES.items()}
    y0 = {k: float(np.interp(t_start, t[keep], f[c].to_numpy(float)[keep])) for k, c in SERIES.items()}
    if ic_window and ic_window > 0:
        near = keep & (t >= t_start - 1e-9) & (t <= t_start + ic_window)
        if near.sum() >= 3:
            for k, c in SERIES.items():
                v = f[c].to_numpy(float)[near]
                if np.all(np.isfinite(v)):
                    slope, icpt = np.polyfit(t[near] - t_start, v, 1)
                    y0[k] = float(icpt)
        else:
            case.notes.append(f"ic_window {ic_window:g}: fewer than 3 samples within it, initial condition interpolated")
    total = f["liquid_total_plus"].to_numpy(float)[window]
    has = np.isfinite(total) & (total > 0)
    cons = float(np.max(np.abs(y["V_b"] + y["L_p1"] + y["L_p2"] - total)[has] / total[has])) if has.any() else float("nan")
    if max_conservation_error is not None and cons > max_conservation_error:
        raise CaseSkipped(case.name, f"liquid not conserved: max |V_b + L_p1 + L_p2 - total|/total = {cons:.3g} > max_conservation_error = {max_conservation_error:g}")
    return Series(case=case.name, t=tw, y=y, t0=float(t_start), y0=y0, conservation_error=cons, t_rupture=t_rup)
