"""Filling-model fits per DNS case and closures across sweeps (SPEC §5-§6; thesis 4.4, 5.4).

Two steps, each a pure function of its input plus a thin file layer:

1. **Per case** (:func:`fit_case`, :func:`fit_joint`): the two-particle filling model
   (4.6-4.7, A.1-A.3) with its analytical solution (A.11-A.20, via
   :func:`wetbridge.filling.analytic_two_particle`) is fitted by
   :func:`scipy.optimize.least_squares` to the DNS series ``V_b+, L_p1+, L_p2+`` for
   ``t+ >= t_start`` (1: the end of stage I, sec. 4.2.4), the initial condition being the
   data at ``t_start`` (linear interpolation). Free: ``phi_m1, phi_m2`` and, if asked, the
   filling rate ``a`` (one per case, or one shared by all cases of a sweep: a joint fit).
   The stage-I volume is ``V_b0+ = V_b+(t+ = 1)``. Uncertainties: the Jacobian covariance
   ``s^2 (J^T J)^-1`` and, if asked, a moving-block residual bootstrap (which also
   re-draws the initial condition). Quality: RMS and R^2 per series and overall.

2. **Across a sweep** (:func:`fit_collapse`, :func:`fit_closures`): the closures of
   sec. 4.4.1-4.4.2 (mono: 4.14-4.22) and 5.4.1-5.4.2 (poly: 5.10-5.23) are all of the form

       y = R_r^m (h0+)^n P(s),   s = S+/h0+,   P(s) = sum_k c_k s^k,

   with the exponents (m, n) **searched** on a grid for the best collapse (smallest RMS
   relative deviation of y from the model, i.e. of K = y / (R_r^m h0^n) from P(s)), then
   polished together with the c_k by a relative least-squares fit that gives their 95 %
   intervals. A quantity that the sweep cannot identify (one film height -> n; one size
   ratio -> m; too few cases for the free parameters) is fixed at the thesis's published
   value and flagged as such; nothing is invented.

Units (SPEC §1): lengths (h, S) over R2, volumes over R_eff^3, times over
``t_ref = R_eff mu_l / sigma`` (R_eff = R for a monodisperse pair), as the DNS writes them.
"""
from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import optimize, stats

from .io import pyplot, save_figure, write_csv

#: columns bridge.csv must have (DNS post-processing, SPEC §3)
REQUIRED_COLUMNS = (
    "t_plus",
    "V_b_plus",
    "L_p1_plus",
    "L_p2_plus",
    "liquid_total_plus",
    "neck1_angle_deg",
    "neck2_angle_deg",
    "h_neck1_plus",
    "h_neck2_plus",
)
#: keys case.json must have (lengths over R2 = 1)
REQUIRED_META = ("R1", "R2", "h1", "h2", "S", "Re", "rho_ratio", "mu_ratio", "dx_over_h", "status")
#: case.json status values that mean "the run finished and its series is usable"
OK_STATUS = frozenset({"ok", "done", "complete", "completed", "finished", "success", "converged", "ruptured"})
#: status values that mean "the run failed": the case is skipped with this reason
FAILED_STATUS = frozenset({"failed", "error", "crashed", "diverged", "aborted", "incomplete", "running", "pending"})

#: published filling rate a_i: 0.025 (chapter 4, sec. 4.4.2), 0.01 (chapter 5, sec. 5.4.2)
PUBLISHED_A = {"mono": 0.025, "poly": 0.01}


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
    """CaseSkipped unless case.json's status says the run finished (see :data:`OK_STATUS`)."""
    if "status" not in meta:
        raise FitInputError(name, f"neither case.json nor status.json gives the run 'status'; required keys: {list(REQUIRED_META)}")
    status = str(meta["status"]).strip().lower()
    if status in FAILED_STATUS or status not in OK_STATUS:
        reason = next((str(meta[k]) for k in ("reason", "message", "error", "failure") if meta.get(k)), "")
        raise CaseSkipped(name, f"status {meta['status']!r} (not one of {sorted(OK_STATUS)})" + (f": {reason}" if reason else ""))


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

    Rupture (SPEC §3: data after rupture is discarded): the first sample at which either neck
    film ``h_neck_i+`` is below ``rupture_cells`` grid cells (``dx+ = dx_over_h * min(h1, h2)``
    unless case.json gives ``dx``; the DNS extraction truncates at 0.5 cells the same way)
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
    t_rup = None
    if rupture_cells is not None and rupture_cells > 0:
        neck = np.minimum(f["h_neck1_plus"].to_numpy(float), f["h_neck2_plus"].to_numpy(float))
        below = np.flatnonzero(np.isfinite(neck) & (neck < rupture_cells * dx) & (t > 0))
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


# ----------------------------------------------------------------------------------------
# per-case fit of the filling model (4.6-4.7, A.11-A.20)
# ----------------------------------------------------------------------------------------


def model_series(t, t0, y0, a, phi1, phi2):
    """(V_b, L_p1, L_p2) of the filling model from the state y0 at t0 (A.18-A.20)."""
    from .filling import analytic_two_particle

    L1, L2, Vb = analytic_two_particle(np.asarray(t, float) - t0, y0["L_p1"], y0["L_p2"], y0["V_b"], a, a, phi1, phi2)
    return {"V_b": np.asarray(Vb, float), "L_p1": np.asarray(L1, float), "L_p2": np.asarray(L2, float)}


@dataclasses.dataclass
class CaseFit:
    """Result of the filling-model fit of one case."""

    case: str
    a: float
    phi_m1: float
    phi_m2: float
    a_mode: str  # "fixed", "free" or "shared"
    se: dict  # parameter -> standard error (Jacobian covariance)
    ci: dict  # parameter -> (lo, hi), 95 %
    ci_method: str
    V_b0: float
    L_p1_0: float
    L_p2_0: float
    quality: dict  # rms, rms_V_b, r2, r2_V_b, r2_L_p1, r2_L_p2, n_points
    series: Series
    n_bootstrap: int = 0
    draws: dict | None = None  # bootstrap: parameter -> replicate estimates (array), else None

    def model(self, t=None):
        t = self.series.t if t is None else t
        return model_series(t, self.series.t0, self.series.y0, self.a, self.phi_m1, self.phi_m2)


def _stack(y: dict, keys):
    return np.concatenate([np.asarray(y[k], float) for k in keys])


def _quality(series: Series, model: dict, keys) -> dict:
    q = {"n_points": int(series.t.size)}
    ss_res_all = ss_tot_all = 0.0
    res_all = []
    for k in keys:
        r = model[k] - series.y[k]
        ss_res = float(np.sum(r**2))
        ss_tot = float(np.sum((series.y[k] - np.mean(series.y[k])) ** 2))
        q[f"rms_{k}"] = math.sqrt(ss_res / r.size)
        q[f"r2_{k}"] = 1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan")
        ss_res_all += ss_res
        ss_tot_all += ss_tot
        res_all.append(r)
    res_all = np.concatenate(res_all)
    q["rms"] = math.sqrt(float(np.mean(res_all**2)))
    q["r2"] = 1.0 - ss_res_all / ss_tot_all if ss_tot_all > 0 else float("nan")
    return q


def _covariance(jac, residual, n_par):
    """s^2 (J^T J)^-1 with s^2 = |r|^2/(N - p); NaN when there are no degrees of freedom."""
    jac = np.asarray(jac.todense() if hasattr(jac, "todense") else jac, float)
    dof = residual.size - n_par
    if dof <= 0:
        return np.full((n_par, n_par), np.nan), dof
    s2 = float(residual @ residual) / dof
    return np.linalg.pinv(jac.T @ jac) * s2, dof


def _starts():
    """Starting points (phi_m1, phi_m2) of the per-case fit; the best end point is kept."""
    phis = (0.1, 0.4, 1.5)
    return [(p1, p2) for p1 in phis for p2 in phis if abs(math.log(p1 / p2)) < 1.5]


_PHI_BOUNDS = (1e-6, 100.0)
_A_BOUNDS = (1e-6, 10.0)


def _fit_one(series: Series, keys, a_fixed, a_start, x_start=None, y=None, y0=None):
    """Least squares for one series (scipy OptimizeResult); ``a_fixed`` None: a is free."""
    y = series.y if y is None else y
    y0 = series.y0 if y0 is None else y0
    data = _stack(y, keys)

    def resid(x):
        a = a_fixed if a_fixed is not None else x[2]
        m = model_series(series.t, series.t0, y0, a, x[0], x[1])
        return _stack(m, keys) - data

    lo = [_PHI_BOUNDS[0]] * 2 + ([] if a_fixed is not None else [_A_BOUNDS[0]])
    hi = [_PHI_BOUNDS[1]] * 2 + ([] if a_fixed is not None else [_A_BOUNDS[1]])
    starts = [x_start] if x_start is not None else [list(s) + ([] if a_fixed is not None else [a_start]) for s in _starts()]
    best = None
    for x0 in starts:
        res = optimize.least_squares(resid, np.clip(x0, lo, hi), bounds=(lo, hi), x_scale="jac", method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12)
        if best is None or res.cost < best.cost:
            best = res
    return best


def _percentile_interval(draws):
    """(lo, hi) arrays: the central 95 % of bootstrap replicates (rows), per column: their 2.5th and
    97.5th percentiles (the intervals of fit_case and fit_joint)."""
    draws = np.asarray(draws, float)
    return np.percentile(draws, 2.5, axis=0), np.percentile(draws, 97.5, axis=0)


def _block_indices(rng, n, block):
    block = max(1, min(int(block), n))
    n_blocks = int(math.ceil(n / block))
    starts = rng.integers(0, n - block + 1, size=n_blocks)
    idx = (starts[:, None] + np.arange(block)[None, :]).ravel()[:n]
    return idx


def _bootstrap_case(series, keys, fitted: dict, a_fixed, n_boot, block, rng):
    """Moving-block residual bootstrap; each replicate's initial condition carries its resampled
    residual at t_start (the model starts at y0), so the noise of the initial condition counts."""
    model = model_series(series.t, series.t0, series.y0, fitted["a"], fitted["phi_m1"], fitted["phi_m2"])
    resid = {k: series.y[k] - model[k] for k in keys}
    names = ["phi_m1", "phi_m2"] + ([] if a_fixed is not None else ["a"])
    x_best = [fitted[n] for n in names]
    out = []
    for _ in range(n_boot):
        idx = _block_indices(rng, series.t.size, block)
        ystar = {k: model[k] + resid[k][idx] for k in keys}
        for k in SERIES:
            if k not in ystar:
                ystar[k] = series.y[k]
        # the model starts at y0, so the replicate's initial condition carries the resampled
        # residual of its first sample (this propagates the noise of the initial condition)
        y0 = {k: float(series.y0[k] + ystar[k][0] - series.y[k][0]) if k in keys else series.y0[k] for k in SERIES}
        res = _fit_one(series, keys, a_fixed, fitted["a"], x_start=x_best, y=ystar, y0=y0)
        out.append(res.x)
    return names, np.array(out)


def fit_case(series: Series, a="free", a_published=0.025, keys=("V_b", "L_p1", "L_p2"), n_bootstrap=0,
             bootstrap_block=10, seed=0) -> CaseFit:
    """Fit phi_m1, phi_m2 (and a if ``a == "free"``; a number fixes it) to one case.

    Returns a :class:`CaseFit` with the Jacobian standard errors, 95 % intervals (bootstrap
    percentiles if ``n_bootstrap > 0``, else +-t_0.975 * se) and the fit quality.
    """
    keys = tuple(keys)
    a_fixed = None if a == "free" else float(a)
    res = _fit_one(series, keys, a_fixed, a_published)
    names = ["phi_m1", "phi_m2"] + ([] if a_fixed is not None else ["a"])
    cov, dof = _covariance(res.jac, res.fun, len(names))
    fitted = dict(zip(names, map(float, res.x)))
    fitted.setdefault("a", a_fixed)
    se = {n: float(math.sqrt(max(cov[i, i], 0.0))) if np.isfinite(cov[i, i]) else float("nan") for i, n in enumerate(names)}
    tq = stats.t.ppf(0.975, dof) if dof > 0 else float("nan")
    ci = {n: (fitted[n] - tq * se[n], fitted[n] + tq * se[n]) for n in names}
    method, by_name = "jacobian", None
    if n_bootstrap > 0:
        rng = np.random.default_rng(seed)
        bnames, draws = _bootstrap_case(series, keys, fitted, a_fixed, n_bootstrap, bootstrap_block, rng)
        lo, hi = _percentile_interval(draws)
        ci = {n: (float(lo[i]), float(hi[i])) for i, n in enumerate(bnames)}
        by_name = {n: draws[:, i] for i, n in enumerate(bnames)}
        method = f"block bootstrap ({n_bootstrap} replicates, blocks of {bootstrap_block})"
    model = model_series(series.t, series.t0, series.y0, fitted["a"], fitted["phi_m1"], fitted["phi_m2"])
    return CaseFit(case=series.case, a=fitted["a"], phi_m1=fitted["phi_m1"], phi_m2=fitted["phi_m2"],
                   a_mode="free" if a_fixed is None else "fixed", se=se, ci=ci, ci_method=method,
                   V_b0=series.y0["V_b"], L_p1_0=series.y0["L_p1"], L_p2_0=series.y0["L_p2"],
                   quality=_quality(series, model, keys), series=series, n_bootstrap=int(n_bootstrap), draws=by_name)


def fit_joint(series_list, a_published=0.025, keys=("V_b", "L_p1", "L_p2"), n_bootstrap=0, bootstrap_block=10, seed=0):
    """Joint fit of one filling rate ``a`` shared by all cases, with phi_m1, phi_m2 per case.

    Returns ``(fits, a, a_se, a_ci)``; each :class:`CaseFit` carries the shared a.
    """
    keys = tuple(keys)
    series_list = list(series_list)
    if not series_list:
        raise FitError("joint fit of a shared a: no usable cases")
    K = len(series_list)
    # start each case from its own fit at the published a
    starts = [_fit_one(s, keys, a_published, a_published).x for s in series_list]
    datas = [_stack(s.y, keys) for s in series_list]
    sizes = [d.size for d in datas]

    def resid_of(x, ys=None, y0s=None):
        out = []
        for j, s in enumerate(series_list):
            y0 = s.y0 if y0s is None else y0s[j]
            data = datas[j] if ys is None else _stack(ys[j], keys)
            m = model_series(s.t, s.t0, y0, x[0], x[1 + 2 * j], x[2 + 2 * j])
            out.append(_stack(m, keys) - data)
        return np.concatenate(out)

    sparsity = np.zeros((sum(sizes), 1 + 2 * K), dtype=int)
    sparsity[:, 0] = 1
    row = 0
    for j, n in enumerate(sizes):
        sparsity[row:row + n, 1 + 2 * j:3 + 2 * j] = 1
        row += n
    lo = [_A_BOUNDS[0]] + [_PHI_BOUNDS[0]] * 2 * K
    hi = [_A_BOUNDS[1]] + [_PHI_BOUNDS[1]] * 2 * K
    x0 = np.clip(np.concatenate([[a_published]] + [np.asarray(s) for s in starts]), lo, hi)

    def solve(x_start, ys=None, y0s=None):
        return optimize.least_squares(lambda x: resid_of(x, ys, y0s), x_start, bounds=(lo, hi), x_scale="jac",
                                      jac_sparsity=sparsity, method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12)

    res = solve(x0)
    cov, dof = _covariance(res.jac, res.fun, res.x.size)
    se = np.sqrt(np.clip(np.diag(cov), 0, None))
    tq = stats.t.ppf(0.975, dof) if dof > 0 else float("nan")
    ci = np.stack([res.x - tq * se, res.x + tq * se], axis=1)
    method, draws = "jacobian (joint)", None
    if n_bootstrap > 0:
        rng = np.random.default_rng(seed)
        models = [model_series(s.t, s.t0, s.y0, res.x[0], res.x[1 + 2 * j], res.x[2 + 2 * j]) for j, s in enumerate(series_list)]
        draws = []
        for _ in range(n_bootstrap):
            ys, y0s = [], []
            for j, s in enumerate(series_list):
                idx = _block_indices(rng, s.t.size, bootstrap_block)
                ystar = {k: models[j][k] + (s.y[k] - models[j][k])[idx] for k in keys}
                y0s.append({k: float(s.y0[k] + (ystar[k][0] - s.y[k][0])) if k in ystar else s.y0[k] for k in SERIES})
                ys.append(ystar)
            draws.append(solve(res.x, ys, y0s).x)
        draws = np.array(draws)
        ci = np.stack(_percentile_interval(draws), axis=1)
        method = f"block bootstrap (joint, {n_bootstrap} replicates, blocks of {bootstrap_block})"
    a = float(res.x[0])
    fits = []
    for j, s in enumerate(series_list):
        p1, p2 = float(res.x[1 + 2 * j]), float(res.x[2 + 2 * j])
        model = model_series(s.t, s.t0, s.y0, a, p1, p2)
        fits.append(CaseFit(case=s.case, a=a, phi_m1=p1, phi_m2=p2, a_mode="shared",
                            se={"a": float(se[0]), "phi_m1": float(se[1 + 2 * j]), "phi_m2": float(se[2 + 2 * j])},
                            ci={"a": tuple(ci[0]), "phi_m1": tuple(ci[1 + 2 * j]), "phi_m2": tuple(ci[2 + 2 * j])},
                            ci_method=method, V_b0=s.y0["V_b"], L_p1_0=s.y0["L_p1"], L_p2_0=s.y0["L_p2"],
                            quality=_quality(s, model, keys), series=s, n_bootstrap=int(n_bootstrap),
                            draws=None if draws is None else {"a": draws[:, 0], "phi_m1": draws[:, 1 + 2 * j],
                                                             "phi_m2": draws[:, 2 + 2 * j]}))
    return fits, a, float(se[0]), tuple(map(float, ci[0]))


# ----------------------------------------------------------------------------------------
# closures across a sweep: y = R_r^m (h0+)^n P(s), s = S+/h0+ (4.14-4.22, 5.10-5.23)
# ----------------------------------------------------------------------------------------

COEFFS = ("c0", "c1", "c2", "c3")


def n_distinct(x, rtol=1e-6) -> int:
    """Number of distinct values of ``x`` (values closer than ``rtol`` of the spread/scale merge)."""
    x = np.sort(np.asarray(x, float)[np.isfinite(np.asarray(x, float))])
    if x.size == 0:
        return 0
    scale = max(np.max(np.abs(x)), 1e-12)
    return int(1 + np.sum(np.diff(x) > rtol * scale))


@dataclasses.dataclass
class CollapseFit:
    """A closure y = R_r^m (h0+)^n sum_k c_k s^k fitted to a sweep.

    ``status[p]`` is ``"fitted"`` or ``"fixed: <why>"`` for p in m, n, c0..; ``ci[p]`` its 95 %
    interval (NaN when fixed or without degrees of freedom); ``profile`` the collapse score
    (RMS relative deviation) over the searched exponent grid.
    """

    name: str
    label: str
    m: float
    n: float
    coeffs: dict
    powers: tuple
    status: dict
    se: dict
    ci: dict
    rms_rel: float
    max_rel: float
    n_cases: int
    dof: int
    profile: dict
    data: pd.DataFrame
    published: dict
    notes: list = dataclasses.field(default_factory=list)

    def poly(self, s):
        s = np.asarray(s, float)
        return sum(self.coeffs.get(f"c{k}", 0.0) * s**k for k in range(len(COEFFS)))

    def predict(self, h0, s, R_r=1.0):
        return np.asarray(R_r, float) ** self.m * np.asarray(h0, float) ** self.n * self.poly(s)

    def K(self, y=None, h0=None, R_r=None):
        """The collapsed variable K = y / (R_r^m h0^n) (e.g. K_V1 of 4.14, K_phi of 4.21)."""
        d = self.data
        y = d["y"] if y is None else y
        h0 = d["h0"] if h0 is None else h0
        R_r = d["R_r"] if R_r is None else R_r
        return np.asarray(y, float) / (np.asarray(R_r, float) ** self.m * np.asarray(h0, float) ** self.n)

    def fitted(self, p) -> bool:
        return self.status.get(p) == "fitted"


def _mode_value(mode, published, what):
    """("search", None) | ("fixed", (value, reason))."""
    if mode is None or mode == "search":
        return "search", None
    if mode == "published":
        return "fixed", (float(published), f"fixed: published value (configured {what}: published)")
    return "fixed", (float(mode), f"fixed: configured value {what} = {float(mode):g}")


def _grid(lo, hi, step):
    n = int(round((hi - lo) / step)) + 1
    return np.linspace(lo, hi, max(n, 1))


def fit_collapse(frame: pd.DataFrame, name: str, label: str = "", m="search", n="search", powers=(0, 1),
                 published: dict | None = None, m_range=(-3.0, 3.0), n_range=(-1.0, 3.0), step=0.01,
                 relative: bool = False) -> CollapseFit:
    """Fit ``y = R_r^m (h0+)^n P(s)`` to the rows of ``frame`` (columns case, y, h0, s, R_r).

    ``m``/``n``: ``"search"`` (grid search for the best collapse, then polished), ``"published"``
    or a number (fixed). ``powers``: the powers of s in P (e.g. (0, 1) for 4.15, (0, 2) for 5.15).
    Exponents and coefficients the sweep cannot identify are fixed at ``published`` and flagged.
    ``relative``: P is read as c0 (1 + k s + ...) (the mobility form 4.21-4.22, 5.19): a
    coefficient that must be fixed keeps the published ratio c_k/c0 (e.g. k = -0.32), not c_k.
    """
    published = dict(published or {})
    pub = {"m": float(published.get("m", 0.0)), "n": float(published.get("n", 0.0))}
    for c in COEFFS:
        pub[c] = float(published.get(c, 0.0))
    powers = tuple(sorted(set(int(p) for p in powers)))
    if 0 not in powers:
        raise FitError(f"{name}: powers {list(powers)} must include 0 (the constant term c0)")
    if any(p < 0 or p >= len(COEFFS) for p in powers):
        raise FitError(f"{name}: powers must be in 0..{len(COEFFS) - 1}, got {list(powers)}")
    d = frame.loc[:, ["case", "y", "h0", "s", "R_r"]].copy()
    notes = []
    bad = ~(np.isfinite(d["y"]) & (d["y"] > 0) & np.isfinite(d["h0"]) & (d["h0"] > 0) & np.isfinite(d["s"]) & (d["R_r"] > 0))
    if bad.any():
        notes.append(f"excluded (y not a positive number): {list(d.loc[bad, 'case'])}")
        d = d.loc[~bad]
    d = d.reset_index(drop=True)
    N = len(d)
    y, h0, s, R_r = (d[c].to_numpy(float) for c in ("y", "h0", "s", "R_r"))

    status, value = {}, {}
    for p, mode, data_, what in (("m", m, R_r, "size ratio R_r"), ("n", n, h0, "film height h0+")):
        kind_, fixed = _mode_value(mode, pub[p], p)
        if kind_ == "fixed":
            value[p], status[p] = fixed
        elif N == 0:
            value[p], status[p] = pub[p], "fixed: published value (no usable cases)"
        elif n_distinct(data_) < 2:
            value[p], status[p] = pub[p], f"fixed: published value (not identifiable: one {what} in the sweep)"
        else:
            status[p] = "fitted"
    nonconst = [k for k in powers if k > 0]
    for k in range(len(COEFFS)):
        c = f"c{k}"
        if k not in powers:
            value[c], status[c] = 0.0, f"fixed: 0 (s^{k} not in the model)"
        elif N == 0:
            value[c], status[c] = pub[c], "fixed: published value (no usable cases)"
        elif k > 0 and n_distinct(s) < len(nonconst) + 1:
            value[c], status[c] = pub[c], "fixed: published value (not identifiable: S+/h0+ not varied enough)"
        else:
            status[c] = "fitted"
    # degrees of freedom: fix exponents first, then the highest powers, until dof >= 1
    order = ["m", "n"] + [f"c{k}" for k in reversed(nonconst)]
    free = [p for p in ("m", "n") + tuple(f"c{k}" for k in powers) if status[p] == "fitted"]
    for p in order:
        if N - len(free) >= 1 or N == 0:
            break
        if p in free:
            free.remove(p)
            value[p], status[p] = pub[p], f"fixed: published value (too few cases: {N} for the free parameters)"
    exps = [p for p in ("m", "n") if status[p] == "fitted"]
    cfree = [k for k in powers if status[f"c{k}"] == "fitted"]
    cfixed = [k for k in range(len(COEFFS)) if status[f"c{k}"] != "fitted"]
    ratio = {}
    if relative and 0 in cfree and pub["c0"] != 0:
        for k in cfixed:
            if k > 0 and k in powers and status[f"c{k}"].startswith("fixed: published"):
                ratio[k] = pub[f"c{k}"] / pub["c0"]
                status[f"c{k}"] = status[f"c{k}"].replace("fixed: published value", f"fixed: published value of c{k}/c0 = {ratio[k]:g}")
        cfixed = [k for k in cfixed if k not in ratio]

    def column(k):
        """s^k; the c0 column carries the terms held at a fixed ratio c_k/c0."""
        return (1.0 + sum(r * s**q for q, r in ratio.items())) * np.ones_like(s) if k == 0 else s**k

    profile = {}
    rng = {"m": m_range, "n": n_range}
    if N > 0 and cfree:
        fixed_part = sum(value[f"c{k}"] * s**k for k in cfixed)
        S_free = np.stack([column(k) for k in cfree], axis=-1)

        def scan(gm, gn):
            """Collapse score on the grid gm x gn: weighted linear least squares for the free c_k
            at every grid point at once (normal equations of the small q x q problems)."""
            M, Nn = np.meshgrid(gm, gn, indexing="ij")
            g = R_r[None, None, :] ** M[..., None] * h0[None, None, :] ** Nn[..., None]  # (gm, gn, N)
            A = g[..., None] * S_free[None, None] / y[None, None, :, None]
            b = 1.0 - g * fixed_part[None, None, :] / y[None, None, :]
            AtA = np.einsum("...ji,...jk->...ik", A, A)
            Atb = np.einsum("...ji,...j->...i", A, b)
            AtA = AtA + 1e-14 * np.trace(AtA, axis1=-2, axis2=-1)[..., None, None] * np.eye(len(cfree))
            coef = np.linalg.solve(AtA, Atb[..., None])[..., 0]
            rel = np.einsum("...ji,...i->...j", A, coef) - b
            return np.sqrt(np.mean(rel**2, axis=-1)), coef

        fixed_grid = {p: np.array([value[p]]) for p in ("m", "n") if p not in exps}
        if len(exps) == 2:
            # two exponents: a coarse scan of the whole box, then the fine step around its best point
            coarse = max(step, 0.05)
            grids = {p: _grid(*rng[p], coarse) for p in exps}
            score, coef = scan(grids["m"], grids["n"])
            i, j = np.unravel_index(np.nanargmin(score), score.shape)
            profile = {"m": grids["m"], "n": grids["n"], "score": score, "searched": exps}
            centre = {"m": grids["m"][i], "n": grids["n"][j]}
            grids = {p: _grid(max(rng[p][0], centre[p] - 2 * coarse), min(rng[p][1], centre[p] + 2 * coarse), step) for p in exps}
        else:
            grids = {p: _grid(*rng[p], step) for p in exps}
        grids.update(fixed_grid)
        score, coef = scan(grids["m"], grids["n"])
        i, j = np.unravel_index(np.nanargmin(score), score.shape)
        if len(exps) < 2:
            profile = {"m": grids["m"], "n": grids["n"], "score": score, "searched": exps}
        x0 = [grids[p][(i, j)[("m", "n").index(p)]] for p in exps] + list(coef[i, j])

        def model(x):
            v = dict(value)
            for q, p in enumerate(exps):
                v[p] = x[q]
            P = fixed_part + sum(x[len(exps) + q] * column(k) for q, k in enumerate(cfree))
            return R_r ** v["m"] * h0 ** v["n"] * P

        lo = [rng[p][0] for p in exps] + [-np.inf] * len(cfree)
        hi = [rng[p][1] for p in exps] + [np.inf] * len(cfree)
        res = optimize.least_squares(lambda x: model(x) / y - 1.0, np.clip(np.asarray(x0, float), lo, hi), bounds=(lo, hi),
                                     method="trf", x_scale="jac", xtol=1e-14, ftol=1e-14, gtol=1e-14)
        for q, p in enumerate(exps):
            value[p] = float(res.x[q])
            if min(abs(value[p] - rng[p][0]), abs(value[p] - rng[p][1])) < step / 2:
                notes.append(f"{p} = {value[p]:.3g}: best collapse at the edge of the searched range {list(rng[p])}")
        for q, k in enumerate(cfree):
            value[f"c{k}"] = float(res.x[len(exps) + q])
        for k, r in ratio.items():
            value[f"c{k}"] = r * value["c0"]
        names = exps + [f"c{k}" for k in cfree]
        cov, dof = _covariance(res.jac, res.fun, len(names))
        rel = res.fun
    else:
        names, dof = [], N
        cov = np.zeros((0, 0))
        rel = (R_r ** value["m"] * h0 ** value["n"] * sum(value[f"c{k}"] * s**k for k in range(len(COEFFS)))) / y - 1.0 if N else np.zeros(0)
    se, ci = {}, {}
    tq = stats.t.ppf(0.975, dof) if dof > 0 else float("nan")
    for q, p in enumerate(names):
        se[p] = float(math.sqrt(max(cov[q, q], 0.0))) if np.isfinite(cov[q, q]) else float("nan")
        ci[p] = (value[p] - tq * se[p], value[p] + tq * se[p])
    cov_named = {(p, r): float(cov[a_, b_]) for a_, p in enumerate(names) for b_, r in enumerate(names)}
    if N and dof == 0:
        notes.append(f"as many free parameters as cases ({N}): no uncertainty")
    out = CollapseFit(name=name, label=label, m=float(value["m"]), n=float(value["n"]),
                      coeffs={f"c{k}": float(value[f"c{k}"]) for k in range(len(COEFFS))}, powers=powers,
                      status=status, se=se, ci=ci, rms_rel=float(np.sqrt(np.mean(rel**2))) if N else float("nan"),
                      max_rel=float(np.max(np.abs(rel))) if N else float("nan"), n_cases=N, dof=int(dof),
                      profile=profile, data=d, published=pub, notes=notes)
    out.cov = cov_named
    return out


def collapse_score(frame: pd.DataFrame, m: float, n: float, powers=(0, 1)) -> float:
    """RMS relative deviation of y from the best R_r^m h0^n P(s) at fixed exponents (m, n)."""
    y, h0, s, R_r = (frame[c].to_numpy(float) for c in ("y", "h0", "s", "R_r"))
    g = R_r**m * h0**n
    A = np.stack([g * s**k / y for k in powers], axis=1)
    coef, *_ = np.linalg.lstsq(A, np.ones_like(y), rcond=None)
    return float(np.sqrt(np.mean((A @ coef - 1.0) ** 2)))


@dataclasses.dataclass
class LinearFit:
    """dphi = phi_m1 - phi_m2 = d (h2+ - h1+) through the origin (4.20, signed)."""

    d: float
    se: float
    ci: tuple
    status: str
    n_cases: int
    rms: float
    data: pd.DataFrame
    published: float


def fit_delta_phi(frame: pd.DataFrame, published: float) -> LinearFit:
    """Fit phi_m1 - phi_m2 = d (h2+ - h1+) (4.20); particle 1 has less liquid, so d > 0 means
    the particle with less liquid has the larger mobility, as the thesis finds."""
    d_ = frame.loc[:, ["case", "dh", "dphi"]].dropna().reset_index(drop=True)
    x, y = d_["dh"].to_numpy(float), d_["dphi"].to_numpy(float)
    if not np.any(np.abs(x) > 1e-12):
        return LinearFit(float(published), float("nan"), (float("nan"),) * 2,
                         "fixed: published value (not identifiable: h1 = h2 in every case)", len(d_), float("nan"), d_, float(published))
    d = float(x @ y / (x @ x))
    r = y - d * x
    # only the cases with h1 != h2 inform the slope and its scatter (an equal-film case has
    # phi_m1 = phi_m2 by symmetry, often exactly)
    unequal = np.abs(x) > 1e-12
    dof = int(unequal.sum()) - 1
    if dof > 0:
        se = math.sqrt(float(r[unequal] @ r[unequal]) / dof / float(x @ x))
        tq = stats.t.ppf(0.975, dof)
        ci = (d - tq * se, d + tq * se)
    else:
        se, ci = float("nan"), (float("nan"), float("nan"))
    return LinearFit(d, se, ci, "fitted", len(x), float(np.sqrt(np.mean(r**2))), d_, float(published))


# ----------------------------------------------------------------------------------------
# settings, the case table and the closure set
# ----------------------------------------------------------------------------------------

#: defaults of the closures config section (workflow/schemas/closures.schema.yaml holds the same)
DEFAULTS = {
    "kind": "mono",
    "t_start": 1.0,
    "t_end": 100.0,
    "min_points": 10,
    "series": ["V_b", "L_p1", "L_p2"],
    "rupture_cells": 0.5,
    "max_conservation_error": 0.05,
    "ic_window": 0.0,
    "skip_bad_cases": False,
    "a": {"mode": "fixed", "value": None},
    "bootstrap": {"n": 0, "block": 10, "seed": 0},
    "search": {"m": [-3.0, 3.0], "n": [-1.0, 3.0], "step": 0.01},
    "collapse": {},
}

#: the closures fitted across a sweep, per kind: name -> (label, default m, n, powers)
CLOSURES = {
    "mono": {
        "stage1": ("K_V1 = V_b0+/(h0+)^n", 0.0, "search", (0, 1)),
        "stage1_geometric": ("V_b0+/V_bgII+ = (h0+)^n K_V2", 0.0, "search", (0, 1)),
        "phi_m": ("phi_m = (phi_m1+phi_m2)/2 = c (h0+)^n (1 + k s)", 0.0, "search", (0, 1)),
    },
    "poly": {
        "stage1": ("K_v1 = V_b0+/(R_r^m (h0+)^n)", "search", "search", (0, 1)),
        "stage1_geometric": ("V_b0+/V_bg+ = R_r^m (h0+)^n K_v2", "search", "search", (0, 2)),
        "phi_m1": ("K_phi_m1 = phi_m1/(R_r^m (h0+)^n)", "search", "search", (0, 1)),
        "phi_m2": ("K_phi_m2 = phi_m2/(R_r^m (h0+)^n)", "search", "search", (0, 1)),
    },
}

#: thesis equations of each closure, per kind
EQUATIONS = {
    "mono": {"stage1": "4.14-4.15", "stage1_geometric": "4.16-4.17", "phi_m": "4.18-4.19, 4.21-4.22", "delta_phi": "4.20", "a": "sec. 4.4.2"},
    "poly": {"stage1": "5.10-5.12", "stage1_geometric": "5.14-5.16", "phi_m1": "5.18-5.20", "phi_m2": "5.21-5.23", "a": "sec. 5.4.2"},
}


def settings_with_defaults(settings: dict | None) -> dict:
    out = json.loads(json.dumps(DEFAULTS))
    for k, v in (settings or {}).items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k].update(v)
        else:
            out[k] = v
    return out


def check_config(section: dict) -> list[str]:
    """Cross-key checks of the ``closures`` config section that the schema cannot express."""
    s = settings_with_defaults(section)
    p = []
    if s.get("t_end") is not None and s["t_end"] <= s["t_start"]:
        p.append(f"closures.t_end: must be above t_start ({s['t_end']} <= {s['t_start']})")
    for key in ("m", "n"):
        r = s["search"].get(key)
        if r is not None and (len(r) != 2 or r[0] >= r[1]):
            p.append(f"closures.search.{key}: must be [low, high] with low < high, got {r}")
        elif r is not None and s["search"]["step"] > (r[1] - r[0]):
            p.append(f"closures.search.step: {s['search']['step']} is larger than the range of search.{key} {r}")
    a = s["a"]
    if a.get("mode") in ("free", "shared") and a.get("value") is not None:
        p.append(f"closures.a.value: only used with a.mode = fixed (a.mode is {a['mode']!r}); remove it")
    kind = s["kind"]
    for name, block in (s.get("collapse") or {}).items():
        if name not in CLOSURES.get(kind, {}):
            p.append(f"closures.collapse.{name}: not a {kind} closure; allowed: {sorted(CLOSURES.get(kind, {}))}")
            continue
        powers = block.get("powers")
        if powers is not None and 0 not in powers:
            p.append(f"closures.collapse.{name}.powers: must include 0 (the constant term), got {powers}")
        if kind == "mono" and block.get("m") not in (None, 0, 0.0):
            p.append(f"closures.collapse.{name}.m: must be 0 for kind mono (R_r = 1), got {block.get('m')!r}")
    return p


def _geometric_volume(R1, h1, R2, h2, S):
    """Type II geometric volume over R_eff^3 (4.13, App. B; 5.2): NaN with the reason if it fails."""
    try:
        from . import geometry
    except ImportError as exc:  # pragma: no cover - geometry is part of the package
        return float("nan"), f"wetbridge.geometry not available: {exc}"
    try:
        V = float(geometry.type2_volume(R1, h1, R2, h2, S))
    except ValueError as exc:
        return float("nan"), f"type II volume: {exc}"
    R_eff = 2.0 * R1 * R2 / (R1 + R2)
    return V / R_eff**3, ""


def case_row(case: CaseData, fit: CaseFit | None = None, reason: str = "") -> dict:
    """One row of case_fits.csv."""
    m = case.meta
    R1, R2, h1, h2, S = (float(m[k]) for k in ("R1", "R2", "h1", "h2", "S"))
    row = {
        "case": case.name, "status": "fitted" if fit is not None else "skipped", "reason": reason,
        "R1": R1, "R2": R2, "R_r": R1 / R2, "h1_plus": h1 / R2, "h2_plus": h2 / R2, "h0_plus": case.h0,
        "dh_plus": case.dh, "S_plus": case.S, "S_over_h0": case.S / case.h0,
        "Re": m.get("Re"), "rho_ratio": m.get("rho_ratio"), "mu_ratio": m.get("mu_ratio"), "dx_over_h": m.get("dx_over_h"),
        "dns_status": m.get("status"),
        # SPEC §1 / eq. 5.2: lengths over R2, volumes (V_b0, L_p, V_bg) over R_eff^3 (= R^3 mono)
        "volume_scale": "R^3" if R1 == R2 else "R_eff^3",
    }
    vbg, why = _geometric_volume(R1, h1, R2, h2, S)
    row["V_bg_plus"] = vbg
    if why:
        row["reason"] = "; ".join(x for x in (row["reason"], why) if x)
    if fit is None:
        return row
    row.update({"a_mode": fit.a_mode, "a": fit.a})
    for p in ("a", "phi_m1", "phi_m2"):
        if p != "a":
            row[p] = getattr(fit, p)
        row[f"{p}_se"] = fit.se.get(p, float("nan"))
        lo, hi = fit.ci.get(p, (float("nan"), float("nan")))
        row[f"{p}_lo"], row[f"{p}_hi"] = float(lo), float(hi)
    row["ci_method"] = fit.ci_method
    at_bound = [f"{p} = {getattr(fit, p):.3g}" for p, (lo, hi) in (("phi_m1", _PHI_BOUNDS), ("phi_m2", _PHI_BOUNDS), ("a", _A_BOUNDS))
                if getattr(fit, p) <= lo * 1.001 or getattr(fit, p) >= hi * 0.999]
    if at_bound:
        row["reason"] = "; ".join(x for x in (row["reason"], f"fitted parameter at its bound: {', '.join(at_bound)}") if x)
    row.update({"V_b0_plus": fit.V_b0, "L_p1_0_plus": fit.L_p1_0, "L_p2_0_plus": fit.L_p2_0})
    try:
        from .filling import long_time_limit

        row["V_b_inf_plus"] = float(long_time_limit(fit.L_p1_0, fit.L_p2_0, fit.V_b0, fit.a, fit.a, fit.phi_m1, fit.phi_m2)[2])
    except ValueError:
        row["V_b_inf_plus"] = float("nan")
    s = fit.series
    row.update({"t_first": float(s.t[0]), "t_last": float(s.t[-1]), "t_rupture": s.t_rupture if s.t_rupture is not None else float("nan"),
                "conservation_error": s.conservation_error})
    row.update(fit.quality)
    return row


def fit_cases(cases: dict, settings: dict | None = None):
    """Fit every case of a sweep. ``cases``: name -> case directory (or :class:`CaseData`).

    Returns ``(table, fits, data)``: the rows of case_fits.csv as a DataFrame, the
    :class:`CaseFit` per fitted case and the :class:`CaseData` per readable case. Malformed
    input raises :class:`FitInputError` (unless ``skip_bad_cases``); failed or too-short runs
    are skipped and listed with their reason.
    """
    s = settings_with_defaults(settings)
    kind = s["kind"]
    rows, series, data = {}, {}, {}
    for name, src in cases.items():
        try:
            case = src if isinstance(src, CaseData) else read_case(src, name)
        except CaseSkipped as exc:
            rows[name] = {"case": name, "status": "skipped", "reason": exc.problem}
            continue
        except FitInputError as exc:
            if not s["skip_bad_cases"]:
                raise
            rows[name] = {"case": name, "status": "skipped", "reason": f"malformed input: {exc.problem}"}
            continue
        if (kind == "mono") != (abs(case.R_r - 1.0) <= 1e-9):
            # a case of the other kind is not part of this closure (e.g. the demo's mixed cases)
            need = "R1 = R2" if kind == "mono" else "R1 < R2"
            rows[name] = case_row(case, None, f"R1/R2 = {case.R_r:g}: not a {kind} case ({need}); not part of this {kind} closure")
            continue
        data[name] = case
        try:
            series[name] = fit_window(case, s["t_start"], s["t_end"], s["min_points"], s["rupture_cells"],
                                      s["max_conservation_error"], s["ic_window"])
        except CaseSkipped as exc:
            rows[name] = case_row(case, None, exc.problem)
        except FitInputError as exc:
            if not s["skip_bad_cases"]:
                raise
            rows[name] = case_row(case, None, f"malformed input: {exc.problem}")
    a_cfg = s["a"]
    a_pub = PUBLISHED_A[kind]
    keys = tuple(s["series"])
    boot = s["bootstrap"]
    fits = {}
    if series:
        if a_cfg["mode"] == "shared" and len(series) >= 1:
            joint, *_ = fit_joint(list(series.values()), a_pub, keys, boot["n"], boot["block"], boot["seed"])
            fits = {f.case: f for f in joint}
        else:
            a = "free" if a_cfg["mode"] == "free" else float(a_cfg["value"] if a_cfg.get("value") is not None else a_pub)
            for j, (name, ser) in enumerate(series.items()):
                fits[name] = fit_case(ser, a, a_pub, keys, boot["n"], boot["block"], boot["seed"] + j)
                if a_cfg["mode"] == "fixed":
                    fits[name].ci_method += f"; a fixed at {a:g}" + (" (published)" if a_cfg.get("value") is None else "")
    for name, f in fits.items():
        rows[name] = case_row(data[name], f)
    table = pd.DataFrame([rows[n] for n in cases])
    return table, fits, data


def _published_blocks(kind):
    from . import closures

    return closures.published(kind)


def _sweep_frame(table, y, kind):
    d = pd.DataFrame({"case": table["case"], "y": y, "h0": table["h0_plus"], "s": table["S_over_h0"],
                      "R_r": table["R_r"] if kind == "poly" else 1.0})
    return d


def fit_closures(table: pd.DataFrame, settings: dict | None = None):
    """Fit the closures of a sweep from the case table (case_fits.csv).

    Returns ``(closure, fits, comparison)``: a :class:`wetbridge.closures.Closure` in the
    closure-file format (with the fit provenance under ``fit``), the
    :class:`CollapseFit`/:class:`LinearFit` per closure, and the comparison table.
    """
    from . import closures as cl

    s = settings_with_defaults(settings)
    kind = s["kind"]
    pub = _published_blocks(kind)
    ok = table.loc[table["status"] == "fitted"].reset_index(drop=True)
    skipped = {r["case"]: r.get("reason", "") for _, r in table.loc[table["status"] != "fitted"].iterrows()}
    if ok.empty:
        raise FitError(f"no fitted DNS case in the sweep ({len(table)} cases; skipped: {skipped}): no closure can be fitted")
    rng = s["search"]
    fits = {}
    for name, (label, m0, n0, powers0) in CLOSURES[kind].items():
        cfg = dict((s.get("collapse") or {}).get(name) or {})
        m, n, powers = cfg.get("m", m0), cfg.get("n", n0), tuple(cfg.get("powers", powers0))
        if name == "stage1":
            y, p = ok["V_b0_plus"], dict(pub.stage1)
        elif name == "stage1_geometric":
            y, p = ok["V_b0_plus"] / ok["V_bg_plus"], dict(pub.stage1_geometric or {})
        else:
            part = {"phi_m": "particle1", "phi_m1": "particle1", "phi_m2": "particle2"}[name]
            y = 0.5 * (ok["phi_m1"] + ok["phi_m2"]) if name == "phi_m" else ok[name]
            mob = pub.mobility[part]
            p = {"m": mob["m"], "n": mob["n"], "c0": mob["coeff"], "c1": mob["coeff"] * mob["k"], "c2": 0.0}
        fits[name] = fit_collapse(_sweep_frame(ok, y, kind), name, label, m, n, powers, p, tuple(rng["m"]), tuple(rng["n"]),
                                  rng["step"], relative=name.startswith("phi_m"))
    if kind == "mono":
        d_pub = pub.mobility["particle1"]["dh_coeff"] - pub.mobility["particle2"]["dh_coeff"]
        fits["delta_phi"] = fit_delta_phi(pd.DataFrame({"case": ok["case"], "dh": ok["dh_plus"], "dphi": ok["phi_m1"] - ok["phi_m2"]}), d_pub)

    # a: the filling rate the mobilities belong to
    a_mode = s["a"]["mode"]
    if a_mode == "fixed":
        a_val = float(s["a"]["value"]) if s["a"].get("value") is not None else PUBLISHED_A[kind]
        a_status = "fixed: published value (closures.a.mode = fixed)" if s["a"].get("value") is None else f"fixed: configured value {a_val:g}"
        a_ci = None
    elif a_mode == "shared":
        a_val = float(ok["a"].iloc[0])
        a_status, a_ci = "fitted (joint fit, shared by all cases)", (float(ok["a_lo"].iloc[0]), float(ok["a_hi"].iloc[0]))
    else:
        a_val = float(np.median(ok["a"]))
        a_status = f"fitted per case (free); the closure carries the median of {len(ok)} cases"
        a_ci = (float(np.min(ok["a"])), float(np.max(ok["a"]))) if len(ok) > 1 else (float(ok["a_lo"].iloc[0]), float(ok["a_hi"].iloc[0]))

    def block(f: CollapseFit):
        return {"m": f.m, "n": f.n, "c0": f.coeffs["c0"], "c1": f.coeffs["c1"], "c2": f.coeffs["c2"]}

    unc, status, rms = {}, {}, {}

    def note_block(prefix, f: CollapseFit, keys=("m", "n", "c0", "c1", "c2")):
        for k in keys:
            status[f"{prefix}.{k}"] = f.status[k]
            if f.fitted(k) and np.all(np.isfinite(f.ci.get(k, (np.nan, np.nan)))):
                unc[f"{prefix}.{k}"] = [float(x) for x in f.ci[k]]
        rms[prefix] = f.rms_rel

    def mobility_block(f: CollapseFit, prefix, dh_coeff):
        c0, c1 = f.coeffs["c0"], f.coeffs["c1"]
        k = c1 / c0 if c0 != 0 else float("nan")
        status[f"{prefix}.coeff"] = f.status["c0"]
        status[f"{prefix}.m"], status[f"{prefix}.n"] = f.status["m"], f.status["n"]
        status[f"{prefix}.k"] = f.status["c1"]
        for q in ("m", "n"):
            if f.fitted(q) and np.all(np.isfinite(f.ci[q])):
                unc[f"{prefix}.{q}"] = [float(x) for x in f.ci[q]]
        if f.fitted("c0") and np.all(np.isfinite(f.ci["c0"])):
            unc[f"{prefix}.coeff"] = [float(x) for x in f.ci["c0"]]
        if f.fitted("c1") and f.dof > 0:
            var = (c1 / c0**2) ** 2 * f.cov[("c0", "c0")] + (1 / c0) ** 2 * f.cov[("c1", "c1")] - 2 * c1 / c0**3 * f.cov[("c0", "c1")]
            se = math.sqrt(max(var, 0.0))
            tq = stats.t.ppf(0.975, f.dof)
            unc[f"{prefix}.k"] = [k - tq * se, k + tq * se]
        rms[prefix] = f.rms_rel
        return {"coeff": c0, "m": f.m, "n": f.n, "k": k, "dh_coeff": dh_coeff}

    stage1 = block(fits["stage1"])
    note_block("stage1", fits["stage1"])
    geo = block(fits["stage1_geometric"])
    note_block("stage1_geometric", fits["stage1_geometric"])
    if kind == "mono":
        dfit = fits["delta_phi"]
        half = 0.5 * dfit.d
        mob1 = mobility_block(fits["phi_m"], "mobility.particle1", half)
        mob2 = dict(mob1, dh_coeff=-half)
        for q in ("coeff", "m", "n", "k"):
            status[f"mobility.particle2.{q}"] = status[f"mobility.particle1.{q}"]
            if f"mobility.particle1.{q}" in unc:
                unc[f"mobility.particle2.{q}"] = list(unc[f"mobility.particle1.{q}"])
        status["mobility.particle1.dh_coeff"] = status["mobility.particle2.dh_coeff"] = dfit.status
        if dfit.status == "fitted" and np.all(np.isfinite(dfit.ci)):
            unc["mobility.particle1.dh_coeff"] = [0.5 * dfit.ci[0], 0.5 * dfit.ci[1]]
            unc["mobility.particle2.dh_coeff"] = [-0.5 * dfit.ci[1], -0.5 * dfit.ci[0]]
        rms["mobility.particle2"] = rms["mobility.particle1"]
    else:
        mob1 = mobility_block(fits["phi_m1"], "mobility.particle1", 0.0)
        mob2 = mobility_block(fits["phi_m2"], "mobility.particle2", 0.0)
        for p_ in ("particle1", "particle2"):
            status[f"mobility.{p_}.dh_coeff"] = "fixed: 0 (equal films h1 = h2 in chapter 5)"
    status["a"] = a_status
    if a_ci is not None and np.all(np.isfinite(a_ci)):
        unc["a"] = [float(x) for x in a_ci]

    h0r = [float(ok["h0_plus"].min()), float(ok["h0_plus"].max())]
    sr = [float(ok["S_over_h0"].min()), float(ok["S_over_h0"].max())]
    rr = [float(ok["R_r"].min()), float(ok["R_r"].max())] if kind == "poly" else [1.0, 1.0]
    today = _dt.datetime.now(_dt.timezone.utc).date().isoformat()
    study = s.get("study", "")
    names = list(ok["case"])
    fixed = sorted(k for k, v in status.items() if v.startswith("fixed: published") and ("not identifiable" in v or "too few" in v))
    notes = [f"{name}: {n_}" for name, f in fits.items() if isinstance(f, CollapseFit) for n_ in f.notes]
    if fixed:
        notes.insert(0, f"too few / too similar cases for {len(fixed)} coefficient(s); fixed at the published values: {', '.join(fixed)}")
    source = (f"fitted by wetbridge.fitting on {today} to {len(names)} DNS case(s)"
              + (f" of study {study}" if study else "") + f": {', '.join(names)}"
              + f"; a {status['a']}; published reference: {pub.source}")
    extra = {"fit": {
        "date": today, "study": study, "cases": names, "skipped": skipped,
        "method": "per-case least squares of the analytical filling model (A.11-A.20) for t+ >= t_start; "
                  "closures y = R_r^m h0^n P(S/h0) with exponents searched on a grid (best collapse = smallest RMS relative deviation), "
                  "then relative least squares; 95% intervals from the Jacobian covariance (t distribution)",
        "t_start": s["t_start"], "t_end": s["t_end"], "a_mode": a_mode,
        "status": status, "rms_relative": {k: float(v) for k, v in rms.items()}, "notes": notes,
        "validity_dh_plus": [float(ok["dh_plus"].min()), float(ok["dh_plus"].max())],
    }}
    closure_dict = {"kind": kind, "source": source, "a": a_val,
                    "validity": {"h0_plus": h0r, "S_over_h0": sr, "R_r": rr},
                    "stage1": stage1, "stage1_geometric": geo,
                    "mobility": {"particle1": mob1, "particle2": mob2},
                    "uncertainty": unc, **extra}
    bad = [f"{k}={v}" for blk in ("stage1", "stage1_geometric") for k, v in closure_dict[blk].items() if not np.isfinite(v)]
    bad += [f"mobility.{p_}.{k}={v}" for p_ in ("particle1", "particle2") for k, v in closure_dict["mobility"][p_].items() if not np.isfinite(v)]
    if bad:
        raise FitError(f"closure fit gave non-finite coefficients ({', '.join(bad)}); the sweep data are listed in case_fits.csv")
    closure = cl.from_dict(closure_dict, where="fitted closure")
    comparison = comparison_table(closure, pub, kind, status, fits)
    return closure, fits, comparison


def comparison_table(fitted, pub, kind, status, fits) -> pd.DataFrame:
    """Each fitted constant beside the thesis's published one (comparison.csv)."""
    eq = EQUATIONS[kind]
    rows = []

    def add(key, fv, pv, equation):
        lo, hi = fitted.uncertainty.get(key, (float("nan"), float("nan")))
        rel = (fv - pv) / abs(pv) if pv not in (0, 0.0) else float("nan")
        inside = bool(lo <= pv <= hi) if np.isfinite(lo) and np.isfinite(hi) else None
        rows.append({"coefficient": key, "equation": equation, "fitted": fv, "ci95_lo": lo, "ci95_hi": hi,
                     "published": pv, "relative_difference": rel, "published_inside_ci": inside, "status": status.get(key, "")})

    add("a", fitted.a, pub.a, eq["a"])
    for blk in ("stage1", "stage1_geometric"):
        fb, pb = getattr(fitted, blk), getattr(pub, blk) or {}
        for k in ("m", "n", "c0", "c1", "c2"):
            add(f"{blk}.{k}", fb[k], pb.get(k, 0.0), eq[blk])
    for p_ in ("particle1", "particle2"):
        name = "phi_m" if kind == "mono" else ("phi_m1" if p_ == "particle1" else "phi_m2")
        for k in ("coeff", "m", "n", "k", "dh_coeff"):
            add(f"mobility.{p_}.{k}", fitted.mobility[p_][k], pub.mobility[p_][k], eq["delta_phi"] if k == "dh_coeff" and kind == "mono" else eq[name])
    if kind == "mono":
        f = fits["delta_phi"]
        rows.append({"coefficient": "delta_phi.d (|phi_m1-phi_m2| = d |h2-h1|)", "equation": eq["delta_phi"], "fitted": f.d,
                     "ci95_lo": f.ci[0], "ci95_hi": f.ci[1], "published": f.published,
                     "relative_difference": (f.d - f.published) / f.published,
                     "published_inside_ci": bool(f.ci[0] <= f.published <= f.ci[1]) if np.all(np.isfinite(f.ci)) else None,
                     "status": f.status})
    return pd.DataFrame(rows)


# ----------------------------------------------------------------------------------------
# figures (matplotlib Agg) and the two file-level steps of the rules
# ----------------------------------------------------------------------------------------

#: closure figures written by :func:`write_closures`, per kind (relative to results/closures)
CLOSURE_FIGURES = {
    "mono": {
        "stage1": "figures/fig4_8_K_V1.png",
        "stage1_geometric": "figures/fig4_9_K_V2.png",
        "phi_m_h0": "figures/fig4_15_phi_m_h0.png",
        "delta_phi": "figures/fig4_16_delta_phi.png",
        "phi_m": "figures/fig4_17_K_phi.png",
    },
    "poly": {
        "stage1": "figures/fig5_6_K_v1.png",
        "stage1_search": "figures/fig5_6_K_v1_exponent_search.png",
        "stage1_geometric": "figures/fig5_7_K_v2.png",
        "phi_m1": "figures/fig5_10_K_phi_m1.png",
        "phi_m2": "figures/fig5_11_K_phi_m2.png",
    },
}
#: overlay of all bridge volumes over time (Figs. 4.12, 4.14, 5.9)
OVERLAY_FIGURE = {"mono": "figures/fig4_12_bridge_volume.png", "poly": "figures/fig5_9_bridge_volume.png"}


def case_outputs(kind: str, case_names) -> list[str]:
    """Files of the per-case step (relative to results/closures)."""
    return ["case_fits.csv", OVERLAY_FIGURE[kind]] + [f"figures/fits/{c}.png" for c in case_names]


def closure_outputs(kind: str) -> list[str]:
    """Files of the sweep step (relative to results/closures)."""
    return ["closures.yaml", "comparison.csv", "collapse.csv"] + list(CLOSURE_FIGURES[kind].values())


def _case_title(case: CaseData) -> str:
    t = f"{case.name}: h1+ {float(case.meta['h1']):g}, h2+ {float(case.meta['h2']):g}, S+ {case.S:g}"
    return t + (f", R_r {case.R_r:g}" if case.R_r < 1 else "")


def plot_case(case: CaseData | None, fit: CaseFit | None, path, name: str, reason: str = ""):
    """DNS series (symbols) and the fitted model (lines), as Figs. 4.10-4.11, 4.13, 5.8."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 3.6))
    if case is not None:
        f = case.frame
        step = max(1, len(f) // 60)
        axes[0].plot(f["t_plus"][::step], f["V_b_plus"][::step], "o", mfc="none", color="tab:red", ms=4, label="V_b+ (DNS)")
        axes[1].plot(f["t_plus"][::step], f["L_p1_plus"][::step], "D", mfc="none", color="k", ms=4, label="L_p1+ (DNS)")
        axes[1].plot(f["t_plus"][::step], f["L_p2_plus"][::step], "^", mfc="none", color="tab:blue", ms=4, label="L_p2+ (DNS)")
        fig.suptitle(_case_title(case), fontsize=9)
    if fit is not None:
        tt = np.linspace(fit.series.t0, fit.series.t[-1], 300)
        mdl = fit.model(tt)
        axes[0].plot(tt, mdl["V_b"], "-", color="tab:red", label="model")
        axes[1].plot(tt, mdl["L_p1"], "-", color="k", label="model")
        axes[1].plot(tt, mdl["L_p2"], "-", color="tab:blue")
        axes[0].set_title(f"phi_m1 = {fit.phi_m1:.3g}, phi_m2 = {fit.phi_m2:.3g}, a = {fit.a:.3g} ({fit.a_mode}); R^2 = {fit.quality['r2']:.4f}", fontsize=8)
        for ax in axes:
            ax.axvline(fit.series.t0, color="0.6", lw=0.8, ls=":")
            if fit.series.t_rupture is not None:
                ax.axvline(fit.series.t_rupture, color="tab:orange", lw=0.8, ls="--")
    else:
        axes[0].set_title(f"{name}: not fitted: {reason}"[:110], fontsize=8)
        if case is None:
            fig.suptitle(name, fontsize=9)
    axes[0].set_ylabel("V_b+")
    axes[1].set_ylabel("L_p+")
    for ax in axes:
        ax.set_xlabel("t+")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def plot_overlay(fits: dict, data: dict, path, kind: str):
    """Bridge volume over time of all fitted cases (Figs. 4.12, 4.14, 5.9)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    colors = plt.cm.viridis(np.linspace(0, 0.9, max(len(fits), 1)))
    for c, (name, f) in zip(colors, fits.items()):
        case = data[name]
        fr = case.frame
        step = max(1, len(fr) // 40)
        lab = f"h0+ {case.h0:g}, S+ {case.S:g}" + (f", R_r {case.R_r:g}" if kind == "poly" else "")
        ax.plot(fr["t_plus"][::step], fr["V_b_plus"][::step], "o", mfc="none", ms=3.5, color=c, label=lab)
        tt = np.linspace(f.series.t0, f.series.t[-1], 200)
        ax.plot(tt, f.model(tt)["V_b"], "-", color=c)
    if not fits:
        ax.text(0.5, 0.5, "no fitted case", transform=ax.transAxes, ha="center")
    ax.set_xlabel("t+")
    ax.set_ylabel("V_b+" + (" (over R_eff^3)" if kind == "poly" else ""))
    ax.set_title("bridge volume: DNS (symbols), fitted model (lines)", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def _status_text(f: CollapseFit):
    parts = []
    for p in ("m", "n"):
        if f.status[p] != "fitted" and not f.status[p].startswith("fixed: configured value m = 0"):
            parts.append(f"{p}: {f.status[p]}")
    return "\n".join(parts)


def plot_collapse(f: CollapseFit, path, band: float | None = None, ylabel="K"):
    """K = y/(R_r^m h0^n) against S+/h0+ with the fitted P(s) (Figs. 4.8, 4.9, 4.17, 5.6, 5.7, 5.10, 5.11),
    and the collapse score over the searched exponent(s)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.0), gridspec_kw={"width_ratios": [1.4, 1]})
    ax = axes[0]
    d = f.data
    if len(d):
        K = f.K()
        groups = d.groupby(["h0", "R_r"]).groups
        markers = "osD^v<>ph*"
        for i, ((h0, rr), idx) in enumerate(groups.items()):
            lab = f"h0+ {h0:g}" + (f", R_r {rr:g}" if rr != 1.0 else "")
            ax.plot(d.loc[idx, "s"], K[idx], markers[i % len(markers)], mfc="none", label=lab)
        ss = np.linspace(0, max(float(d["s"].max()), 0.05) * 1.05, 100)
        ax.plot(ss, f.poly(ss), "k-", label="fit")
        if band:
            ax.plot(ss, f.poly(ss) * (1 + band), "k--", lw=0.6)
            ax.plot(ss, f.poly(ss) * (1 - band), "k--", lw=0.6, label=f"+-{band:.0%}")
        pub = f.published
        ax.plot(ss, sum(pub[f"c{k}"] * ss**k for k in range(len(COEFFS))), ":", color="tab:gray",
                label=f"published (m {pub['m']:g}, n {pub['n']:g})")
    else:
        ax.text(0.5, 0.5, "no usable case", transform=ax.transAxes, ha="center")
    ax.set_xlabel("S+/h0+")
    ax.set_ylabel(ylabel)
    ttl = f"{f.label}: m = {f.m:.3g}, n = {f.n:.3g}, RMS rel. {f.rms_rel:.2%}"
    ax.set_title(ttl, fontsize=8)
    st = _status_text(f)
    if st:
        ax.text(0.02, 0.02, st, transform=ax.transAxes, fontsize=6, va="bottom", color="tab:red")
    ax.legend(fontsize=6)
    ax = axes[1]
    prof = f.profile
    if prof and len(prof.get("searched", [])) == 2:
        cs = ax.contourf(prof["n"], prof["m"], np.log10(prof["score"] + 1e-16), 30)
        fig.colorbar(cs, ax=ax, label="log10 RMS rel. deviation")
        ax.plot([f.n], [f.m], "r+", ms=12)
        ax.set_xlabel("n (exponent of h0+)")
        ax.set_ylabel("m (exponent of R_r)")
    elif prof and len(prof.get("searched", [])) == 1:
        p = prof["searched"][0]
        x = prof[p]
        sc = prof["score"].ravel()
        ax.semilogy(x, sc + 1e-16, "-")
        ax.axvline(getattr(f, p), color="r", lw=0.8)
        ax.set_xlabel(f"{p} (searched exponent)")
        ax.set_ylabel("RMS relative deviation")
    else:
        ax.text(0.5, 0.5, "exponents not searched\n(fixed: see closures.yaml fit.status)", transform=ax.transAxes, ha="center", fontsize=8)
        ax.set_axis_off()
    ax.set_title("collapse score over the searched exponents", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)


def plot_poly_stage1(f: CollapseFit, path):
    """Fig. 5.6: V_b0+ normalised (a) by R_r^m only, (b) by (h0+)^n only, (c) by both (K_v1),
    with the +-8 % band of the thesis."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13.0, 4.0), sharex=True)
    d = f.data
    ss = np.linspace(0, max(float(d["s"].max()) if len(d) else 0.0, 0.05) * 1.05, 50)
    panels = (("(a) V_b0+/R_r^m", d["R_r"] ** f.m, "h0"), ("(b) V_b0+/(h0+)^n", d["h0"] ** f.n, "R_r"),
              ("(c) K_v1 = V_b0+/(R_r^m (h0+)^n)", d["R_r"] ** f.m * d["h0"] ** f.n, None))
    for ax, (title, norm, group) in zip(axes, panels):
        if len(d):
            K = d["y"] / norm
            keys = [group] if group else ["h0", "R_r"]
            for i, (g, idx) in enumerate(d.groupby(keys if len(keys) > 1 else keys[0]).groups.items()):
                g = g if isinstance(g, tuple) else (g,)
                ax.plot(d.loc[idx, "s"], K[idx], "osD^v<>ph*"[i % 10], mfc="none", label=", ".join(f"{k} {v:g}" for k, v in zip(keys, g)))
        if group is None:
            ax.plot(ss, f.poly(ss), "k-", label="fit")
            ax.plot(ss, 1.08 * f.poly(ss), "k--", lw=0.6)
            ax.plot(ss, 0.92 * f.poly(ss), "k--", lw=0.6, label="+-8%")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("S+/h0+")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6)
    fig.suptitle(f"{f.label}: m = {f.m:.3g} ({f.status['m']}), n = {f.n:.3g} ({f.status['n']})"[:160], fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)


def plot_phi_h0(f: CollapseFit, path):
    """phi_m against h0+ at S = 0 with c (h0+)^n (Fig. 4.15)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    d = f.data
    at0 = d["s"].abs() < 1e-12
    if at0.any():
        ax.plot(d.loc[at0, "h0"], d.loc[at0, "y"], "o", mfc="none", label="DNS fits, S = 0")
        hh = np.linspace(0, d["h0"].max() * 1.1, 50)
        ax.plot(hh, f.coeffs["c0"] * hh**f.n, "k-", label=f"{f.coeffs['c0']:.3g} (h0+)^{f.n:.3g}")
        ax.plot(hh, f.published["c0"] * hh ** f.published["n"], ":", color="tab:gray", label="published 5 h0+ (4.19)")
    else:
        ax.text(0.5, 0.5, "no case with S = 0 in the sweep", transform=ax.transAxes, ha="center")
    ax.set_xlabel("h0+")
    ax.set_ylabel("phi_m")
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def plot_delta_phi(f: LinearFit, path):
    """phi_m1 - phi_m2 against h2+ - h1+ (Fig. 4.16, signed)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    d = f.data
    ax.plot(d["dh"], d["dphi"], "o", mfc="none", label="DNS fits")
    xx = np.linspace(0, max(float(d["dh"].max()) if len(d) else 0.0, 0.01) * 1.1, 20)
    ax.plot(xx, f.d * xx, "k-", label=f"fit: {f.d:.3g} dh ({f.status})"[:70])
    ax.plot(xx, f.published * xx, ":", color="tab:gray", label=f"published {f.published:g} dh (4.20)")
    ax.set_xlabel("h2+ - h1+")
    ax.set_ylabel("phi_m1 - phi_m2")
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def _collapse_table(fits) -> pd.DataFrame:
    rows = []
    for name, f in fits.items():
        if isinstance(f, CollapseFit):
            K = f.K() if len(f.data) else []
            pred = f.predict(f.data["h0"], f.data["s"], f.data["R_r"]) if len(f.data) else []
            for i, r in f.data.iterrows():
                rows.append({"closure": name, "case": r["case"], "h0_plus": r["h0"], "S_over_h0": r["s"], "R_r": r["R_r"],
                             "y": r["y"], "K": K[i], "y_fit": pred[i], "relative_deviation": pred[i] / r["y"] - 1.0, "m": f.m, "n": f.n})
        else:
            for _, r in f.data.iterrows():
                rows.append({"closure": name, "case": r["case"], "dh_plus": r["dh"], "y": r["dphi"], "y_fit": f.d * r["dh"]})
    return pd.DataFrame(rows)


def run_case_fits(cases: dict, settings: dict, outdir) -> pd.DataFrame:
    """Per-case step: write case_fits.csv and the fit figures under ``outdir``."""
    outdir = Path(outdir)
    s = settings_with_defaults(settings)
    table, fits, data = fit_cases(cases, s)
    write_csv(outdir / "case_fits.csv", table)
    for name in cases:
        row = table.loc[table["case"] == name].iloc[0]
        plot_case(data.get(name), fits.get(name), outdir / "figures" / "fits" / f"{name}.png", name, str(row.get("reason", "")))
    plot_overlay(fits, data, outdir / OVERLAY_FIGURE[s["kind"]], s["kind"])
    return table


def run_closures(case_fits_csv, settings: dict, outdir):
    """Sweep step: closures.yaml (closure-file format), comparison.csv, collapse.csv, figures."""
    from . import closures as cl
    outdir = Path(outdir)
    s = settings_with_defaults(settings)
    table = pd.read_csv(case_fits_csv, dtype={"reason": str, "case": str})
    if "reason" in table:
        table["reason"] = table["reason"].fillna("")
    closure, fits, comparison = fit_closures(table, s)
    figs = CLOSURE_FIGURES[s["kind"]]
    if s["kind"] == "mono":
        plot_collapse(fits["stage1"], outdir / figs["stage1"], ylabel="K_V1 = V_b0+/(h0+)^n")
        plot_collapse(fits["stage1_geometric"], outdir / figs["stage1_geometric"], ylabel="K_V2 = V_b0+/(V_bgII+ (h0+)^n)")
        plot_phi_h0(fits["phi_m"], outdir / figs["phi_m_h0"])
        plot_delta_phi(fits["delta_phi"], outdir / figs["delta_phi"])
        plot_collapse(fits["phi_m"], outdir / figs["phi_m"], ylabel="phi_m/(h0+)^n  (= c K_phi)")
    else:
        plot_poly_stage1(fits["stage1"], outdir / figs["stage1"])
        plot_collapse(fits["stage1"], outdir / figs["stage1_search"], band=0.08, ylabel="K_v1 = V_b0+/(R_r^m (h0+)^n)")
        plot_collapse(fits["stage1_geometric"], outdir / figs["stage1_geometric"], band=0.08, ylabel="K_v2 = V_b0+/(V_bg+ R_r^m (h0+)^n)")
        plot_collapse(fits["phi_m1"], outdir / figs["phi_m1"], band=0.13, ylabel="K_phi_m1 = phi_m1/(R_r^m (h0+)^n)")
        plot_collapse(fits["phi_m2"], outdir / figs["phi_m2"], band=0.13, ylabel="K_phi_m2 = phi_m2/(R_r^m (h0+)^n)")
    write_csv(outdir / "comparison.csv", comparison)
    write_csv(outdir / "collapse.csv", _collapse_table(fits))
    cl.dump(closure, outdir / "closures.yaml")
    return closure
