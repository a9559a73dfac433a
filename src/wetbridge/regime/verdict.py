"""The regime map's verdict per (Bo, BoCa) cell (thesis 6.4.7, Fig. 6.17).

Inputs per cell and model (A, B, C): the steady-state slip velocity v with the half-width h
of its 95% interval (:mod:`wetbridge.regime.steady`), and the fraction of the steady samples
in which one agglomerate spans the periodic domain (:mod:`wetbridge.regime.agglomerates`).

**Comparison of C with a model X** (:func:`compare`). The relative difference
``r = (v_C - v_X) / v_X`` has the half-width (first-order propagation of the two independent
intervals, combined in quadrature) ``h_r = sqrt(h_C^2 + (v_C/v_X)^2 h_X^2) / |v_X|``. With the
threshold ``thr`` = 10% (thesis 6.4.7):

* ``differs``  if ``|r| - h_r > thr``   (the whole interval of r lies beyond +-thr),
* ``similar``  if ``|r| + h_r <= thr``  (the whole interval lies within +-thr),
* ``unresolved`` otherwise (the uncertainty straddles the threshold), or if a value is missing.

**Verdict of a cell** (:func:`cell_verdict`), first match wins:

1. ``false fluidization``: in some model's run one agglomerate spans the domain in more than
   half of the steady samples (the bed is one agglomerate, thesis Fig. 6.5 f);
2. ``C differs``: C differs from every one of A, B that was run (no simpler model reproduces
   C: model C is needed);
3. ``similar``: C is similar to at least one of A, B (that model suffices);
4. ``undecided``: otherwise (C differs from one and is unresolved against the other, or is
   unresolved against all) -- not guessed.

**Retention** (:func:`retention_verdict`, non-uniform initial liquid): for each statistic
given (e.g. the spread of surface liquid between particles, the mean agglomerate size, each
with its half-width), C is compared with A and B by the same rule; ``retention`` if for some
statistic C differs from all of A, B; ``no retention`` if for every statistic C is similar to
one of them; ``undecided`` otherwise; empty if the cell has no such runs.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

THRESHOLD = 0.10
MODELS = ("A", "B", "C")
VERDICTS = ("false fluidization", "C differs", "similar", "undecided")


class VerdictError(ValueError):
    pass


def compare(v_c, h_c, v_x, h_x, threshold: float = THRESHOLD) -> tuple[str, float, float]:
    """(outcome, r, h_r) of model C against model X; outcome 'differs' | 'similar' | 'unresolved'."""
    vals = [float(v) if v is not None else math.nan for v in (v_c, h_c, v_x, h_x)]
    v_c, h_c, v_x, h_x = vals
    if not (math.isfinite(v_c) and math.isfinite(v_x)) or any(math.isnan(h) for h in (h_c, h_x)) \
            or v_x == 0.0 or h_c < 0 or h_x < 0:
        return "unresolved", math.nan, math.nan
    if math.isinf(h_c) or math.isinf(h_x):  # a run without a usable interval (too short): no verdict
        return "unresolved", (v_c - v_x) / v_x, math.inf
    r = (v_c - v_x) / v_x
    h_r = math.sqrt(h_c**2 + (v_c / v_x) ** 2 * h_x**2) / abs(v_x)
    if abs(r) - h_r > threshold:
        return "differs", r, h_r
    if abs(r) + h_r <= threshold:
        return "similar", r, h_r
    return "unresolved", r, h_r


def _fmt(model, out, r, h_r):
    if not math.isfinite(r):
        return f"C vs {model}: missing"
    if math.isinf(h_r):
        return f"C vs {model}: {100 * r:+.1f}%, no usable interval (batches shorter than the stop rule asks)"
    return f"C vs {model}: {100 * r:+.1f}% +- {100 * h_r:.1f}% ({out})"


def _against(values: dict, threshold: float):
    """values: model -> (v, h). Returns ({X: outcome}, [reason parts])."""
    outs, parts = {}, []
    v_c, h_c = values.get("C", (math.nan, math.nan))
    for X in ("A", "B"):
        if X not in values:
            continue
        out, r, h_r = compare(v_c, h_c, *values[X], threshold=threshold)
        outs[X] = out
        parts.append(_fmt(X, out, r, h_r))
    return outs, parts


def cell_verdict(slip: dict, spanning: dict | None = None, threshold: float = THRESHOLD) -> tuple[str, str]:
    """(verdict, reason) of one cell. ``slip``: model -> (mean, half-width); ``spanning``:
    model -> fraction of steady samples with a spanning agglomerate (NaN/None: not known)."""
    spanning = spanning or {}
    ff = {m: f for m, f in spanning.items() if f is not None and math.isfinite(float(f)) and float(f) > 0.5}
    if ff:
        return "false fluidization", "spanning agglomerate in " + ", ".join(
            f"{m} ({100 * float(f):.0f}% of steady samples)" for m, f in sorted(ff.items()))
    if "C" not in slip:
        return "undecided", "no model C run"
    outs, parts = _against(slip, threshold)
    if not outs:
        return "undecided", "no model A or B run to compare with"
    reason = "; ".join(parts)
    if all(o == "differs" for o in outs.values()):
        return "C differs", reason
    if any(o == "similar" for o in outs.values()):
        return "similar", reason
    return "undecided", reason


def retention_verdict(stats: dict, threshold: float = THRESHOLD) -> tuple[str, str]:
    """(verdict, reason) from non-uniform initial liquid runs: ``stats``: statistic name ->
    {model: (mean, half-width)}. Empty verdict if there are none."""
    if not stats:
        return "", ""
    found, all_similar, parts = False, True, []
    for name, values in sorted(stats.items()):
        outs, p = _against(values, threshold)
        parts.append(f"{name}: " + ("; ".join(p) if p else "no model A/B/C comparison"))
        if outs and all(o == "differs" for o in outs.values()):
            found = True
        if not (outs and any(o == "similar" for o in outs.values())):
            all_similar = False
    if found:
        return "retention", " | ".join(parts)
    if all_similar:
        return "no retention", " | ".join(parts)
    return "undecided", " | ".join(parts)


def map_cells(runs: pd.DataFrame, retention: pd.DataFrame | None = None, threshold: float = THRESHOLD) -> pd.DataFrame:
    """The regime map: one row per (Bo, BoCa) cell.

    ``runs``: one row per run with columns Bo, BoCa, model (A/B/C), slip (steady mean), slip_hw
    (95% half-width) and optionally spanning (fraction of steady samples with a spanning
    agglomerate) and h0 (the map is drawn at one film height: pass the runs of one h0).
    ``retention``: optional rows Bo, BoCa, model, statistic, value, value_hw from non-uniform
    initial liquid runs. Several runs of one (cell, model) are an error (average them first).
    Output columns: Bo, BoCa, slip_A, slip_A_hw, slip_B, ..., spanning_A, ..., verdict, reason,
    retention, retention_reason.
    """
    need = {"Bo", "BoCa", "model", "slip", "slip_hw"}
    miss = need - set(runs.columns)
    if miss:
        raise VerdictError(f"map_cells: runs lack columns {sorted(miss)} (need {sorted(need)})")
    bad = sorted(set(runs["model"]) - set(MODELS))
    if bad:
        raise VerdictError(f"map_cells: model must be one of {MODELS}, got {bad}")
    if "h0" in runs.columns and runs["h0"].nunique() > 1:
        raise VerdictError(f"map_cells: runs of several h0 ({sorted(runs['h0'].unique())}); map one h0 at a time")
    dup = runs.duplicated(["Bo", "BoCa", "model"])
    if dup.any():
        r = runs[dup].iloc[0]
        raise VerdictError(f"map_cells: several runs for Bo={r.Bo}, BoCa={r.BoCa}, model {r.model}")
    ret = {}
    if retention is not None and len(retention):
        for (bo, boca), grp in retention.groupby(["Bo", "BoCa"]):
            st: dict = {}
            for row in grp.itertuples():
                st.setdefault(row.statistic, {})[row.model] = (row.value, row.value_hw)
            ret[(bo, boca)] = st
    rows = []
    for (bo, boca), grp in runs.groupby(["Bo", "BoCa"], sort=True):
        slip = {r.model: (r.slip, r.slip_hw) for r in grp.itertuples()}
        span = {r.model: getattr(r, "spanning", math.nan) for r in grp.itertuples()} if "spanning" in grp else {}
        verdict, reason = cell_verdict(slip, span, threshold)
        rv, rr = retention_verdict(ret.get((bo, boca), {}), threshold)
        row = dict(Bo=bo, BoCa=boca)
        for m in MODELS:
            row[f"slip_{m}"], row[f"slip_{m}_hw"] = slip.get(m, (math.nan, math.nan))
        for m in MODELS:
            row[f"spanning_{m}"] = span.get(m, math.nan)
        row.update(verdict=verdict, reason=reason, retention=rv, retention_reason=rr)
        rows.append(row)
    return pd.DataFrame(rows)


def write_map(cells: pd.DataFrame, path) -> None:
    """regime_map.csv, atomically."""
    from ..io import write_csv

    write_csv(path, cells, float_format="%.6g")


def spanning_fraction(t, spans, t_transient: float) -> float:
    """Fraction of the samples at t >= t_transient in which an agglomerate spans the domain."""
    t = np.asarray(t, float)
    s = np.asarray(spans, bool)
    m = t >= t_transient
    return float(s[m].mean()) if m.any() else math.nan


def write_outputs(runs: pd.DataFrame, outdir, retention: pd.DataFrame | None = None, series: dict | None = None,
                  threshold: float = THRESHOLD) -> dict:
    """The regime products of one study in ``outdir``: regime_map.csv and regime_map.png (runs at
    the smallest h0 if several), slip_vs_Bo.png / slip_vs_BoCa.png (panels per BoCa / Bo and, if
    h0 varies, slip_vs_Bo_h0.png with panels per h0) and, given the runs' series (name -> slip
    series DataFrame), liquid_partition.png. Returns the paths by product."""
    from pathlib import Path

    from . import plots

    outdir = Path(outdir)
    out = {}
    mapped = runs
    if "h0" in runs.columns and runs["h0"].nunique() > 1:
        mapped = runs[runs["h0"] == runs["h0"].min()]
    cells = map_cells(mapped, retention, threshold)
    out["regime_map_csv"] = outdir / "regime_map.csv"
    write_map(cells, out["regime_map_csv"])
    out["regime_map"] = outdir / "regime_map.png"
    h0 = f" at h0+ = {mapped['h0'].iloc[0]:g}" if "h0" in mapped.columns and len(mapped) else ""
    plots.regime_map(cells, out["regime_map"], title=f"regime map{h0} (C vs A, B: 10% beyond the 95% intervals)")
    out["slip_vs_Bo"] = outdir / "slip_vs_Bo.png"
    plots.slip_against(mapped, "Bo", out["slip_vs_Bo"], panel="BoCa")
    out["slip_vs_BoCa"] = outdir / "slip_vs_BoCa.png"
    plots.slip_against(mapped, "BoCa", out["slip_vs_BoCa"], panel="Bo")
    if "h0" in runs.columns and runs["h0"].nunique() > 1:
        out["slip_vs_Bo_h0"] = outdir / "slip_vs_Bo_h0.png"
        plots.slip_against(runs, "Bo", out["slip_vs_Bo_h0"], panel="h0")
    if series:
        out["liquid_partition"] = outdir / "liquid_partition.png"
        plots.liquid_partition(series, out["liquid_partition"])
    return out


def liquid_spread(liquid) -> float:
    """Spread of the surface liquid between particles: coefficient of variation std(L)/mean(L)
    over the particles (0: uniform; sqrt(1/f - 1) for a fraction f wetted equally, the rest dry).
    A statistic for :func:`retention_verdict`, e.g. its steady mean or its value at a fixed time."""
    L = np.asarray(liquid, float).ravel()
    m = L.mean() if L.size else math.nan
    return float(L.std() / m) if m > 0 else math.nan
