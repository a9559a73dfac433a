"""Closures across a sweep (sec. 4.4.1-4.4.2, mono 4.14-4.22; 5.4.1-5.4.2, poly 5.10-5.23), all of the form

    y = R_r^m (h0+)^n P(s),   s = S+/h0+,   P(s) = sum_k c_k s^k,

with the exponents (m, n) searched on a grid for the best collapse (smallest RMS relative
deviation of K = y / (R_r^m h0^n) from P(s)), then polished together with the c_k by relative
least squares that gives their 95 % intervals (:func:`fit_collapse`); and the linear
phi_m1 - phi_m2 = d (h2+ - h1+) of 4.20 (:func:`fit_delta_phi`). What the sweep cannot identify
(one h0+ -> n; one R_r -> m; too few cases) is fixed at the published value and flagged.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
from scipy import optimize, stats

from .case_fit import _covariance
from .inputs import FitError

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
