"""Per-case fit of the two-particle filling model (4.6-4.7, A.1-A.3) through its analytical
solution (A.11-A.20, :func:`wetbridge.filling.analytic_two_particle`) to one DNS series window:
free phi_m1, phi_m2 and, if asked, the filling rate a, per case (:func:`fit_case`) or one a
shared by a sweep (:func:`fit_joint`). Uncertainties from the Jacobian covariance
s^2 (J^T J)^-1 or a moving-block residual bootstrap that also re-draws the initial condition.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy import optimize, stats

from ..filling import analytic_two_particle
from .inputs import SERIES, FitError, Series
from .settings import PUBLISHED_A


def model_series(t, t0, y0, a, phi1, phi2):
    """(V_b, L_p1, L_p2) of the filling model from the state y0 at t0 (A.18-A.20)."""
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


def fit_case(series: Series, a="free", a_published=PUBLISHED_A["mono"], keys=("V_b", "L_p1", "L_p2"), n_bootstrap=0,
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


def fit_joint(series_list, a_published=PUBLISHED_A["mono"], keys=("V_b", "L_p1", "L_p2"), n_bootstrap=0, bootstrap_block=10, seed=0):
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
