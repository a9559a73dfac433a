"""The regime stage of a study: the cfddem runs' outputs -> results/<study>/regime/.

Per run (results/<study>/cfddem/<run>/): summary.json (the run, the stop rule's record, the
steady estimate of the slip velocity over v_t: MSER-5 truncation and 20 batch means,
:mod:`wetbridge.regime.steady`; the spanning fraction), agglomerates.csv (one row per output
interval), slip.csv (the liquid totals over time).

Products (:func:`write_stage`):

* ``runs.csv``: one row per run: parameters, steady slip (m/s and over v_t) with its 95%
  half-width, tau, the batch length over tau (below ~10 the interval is likely too narrow: the
  stop rule's condition, see :mod:`wetbridge.regime.steady`), the transient's end, what ended the run (tolerance / t_end) and when, the
  share of the run time to t_end that the stop saved, the spanning fraction, the final
  agglomerate statistics, the retention statistics (non-uniform initial liquid);
* through :func:`wetbridge.regime.verdict.write_outputs`: ``regime_map.csv`` / ``.png`` (uniform
  liquid, models A/B/C, the smallest h0+ if several; one ``regime_map_h0+<h0>.csv`` per h0+ when
  there are several), ``slip_vs_Bo.png``, ``slip_vs_BoCa.png`` (and ``slip_vs_Bo_h0.png``),
  ``liquid_partition.png`` (surface against bridge liquid over time, every wet run; more than
  24 runs: ``liquid_partition_<k>.png`` per 24);
* ``impacts.csv``: the impact statistics of every run with ``impacts: true`` (means of v_n/u_t,
  v_t/u_t, fractions with v_t > v_n and v_t < v_n, after the transient).

**Retention statistics** (non-uniform initial liquid: ``liquid`` wetted_fraction or wet_spot):
the spread of the surface liquid between particles (coefficient of variation,
:func:`wetbridge.regime.verdict.liquid_spread`) and the particle-weighted mean agglomerate size,
each averaged over the output intervals after the end of the transient of the slip series, with
a Student-t 95% half-width that treats the outputs as independent samples (they are vtk_every
apart, many correlation times of the slip series in the demo and the thesis study; NaN below 2
outputs). The verdict of the cell compares model C with A and B by the rule of the map.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from ..cfddem.scene import STEADY_DEFAULTS
from ..io import write_csv, write_json

RETENTION_STATISTICS = {"liquid_spread": "liquid_spread", "agglomerate_size": "mean_size_weighted"}
PARTITION_PANELS = 24


def _mean_hw(v) -> tuple[float, float]:
    v = np.asarray(v, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return math.nan, math.nan
    if v.size < 2:
        return float(v.mean()), math.nan
    return float(v.mean()), float(stats.t.ppf(0.975, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size))


def run_row(run_dir) -> dict:
    """One row of runs.csv from a run folder."""
    run_dir = Path(run_dir)
    s = json.loads((run_dir / "summary.json").read_text())
    r, st, stop = s["run"], s["steady"], s.get("stop") or {}
    agg = pd.read_csv(run_dir / "agglomerates.csv")
    late = agg[agg.t_over_tref >= st["t_transient"]]
    t_end, t_stop = s["t_over_tref_t_end"], s["t_over_tref_end"]
    row = {"run": r["name"], "model": r["model"], "Bo": r["Bo"], "BoCa": r["BoCa"], "h0": r["h0_plus"],
           "liquid": r["liquid"], "wet_fraction": r["wet_fraction"], "n_particles": s["derived"]["n_particles"],
           "slip_over_vt": st["mean"], "slip_over_vt_hw": st["halfwidth"],
           "slip": st["mean"] * r["v_t"], "slip_hw": st["halfwidth"] * r["v_t"],
           "steady": st["steady"], "t_transient": st["t_transient"], "tau_samples": st["tau"],
           "batch_over_tau": st["n_used"] / st["batches"] / st["tau"] if st["tau"] and st["tau"] > 0 else math.nan,
           "min_batch_tau": float((r.get("steady") or {}).get("min_batch_tau", STEADY_DEFAULTS["min_batch_tau"])),
           "stop_reason": stop.get("reason"), "t_stop": t_stop, "t_end": t_end,
           "saved_fraction": (t_end - t_stop) / t_end if t_end > 0 else 0.0,
           "cpu_s": s["timing"].get("cpu_s"), "spanning": s["spanning_fraction"],
           "false_fluidization": s["false_fluidization"],
           "largest_fraction_final": s["agglomerates_final"]["largest_fraction"],
           "clusters_final": s["agglomerates_final"]["clusters"],
           "bridge_liquid_fraction_final": s["bridge_liquid_fraction_final"]}
    for name, col in RETENTION_STATISTICS.items():
        row[name], row[f"{name}_hw"] = _mean_hw(late[col]) if col in late else (math.nan, math.nan)
    imp = s.get("impacts") or {}
    if imp.get("enabled"):
        for k in ("n", "mean_vn", "mean_vt", "median_vn", "median_vt", "mean_angle_deg", "fraction_vt_gt_vn",
                  "fraction_vt_lt_vn"):
            row[f"impacts_{k}"] = imp.get(k)
    return row


def runs_table(run_dirs) -> pd.DataFrame:
    return pd.DataFrame([run_row(d) for d in run_dirs])


def _map_input(runs: pd.DataFrame) -> pd.DataFrame:
    """Uniform-liquid runs of models A, B, C; several runs of one (Bo, BoCa, h0, model) are an
    error naming them."""
    m = runs[(runs.liquid == "uniform") & runs.model.isin(["A", "B", "C"])].copy()
    # a run whose batches are shorter than its stop rule asks (batch_over_tau < min_batch_tau) has
    # an interval that covers the mean less often than stated: no usable interval, so no verdict
    # rests on it (compare() gives 'unresolved' for an infinite half-width)
    if "batch_over_tau" in m:
        short = ~(m.batch_over_tau >= m.min_batch_tau)
        m.loc[short, "slip_hw"] = math.inf
    dup = m[m.duplicated(["Bo", "BoCa", "h0", "model"], keep=False)]
    if len(dup):
        raise ValueError(f"regime: several uniform runs for one cell and model: {sorted(dup.run)}; "
                         "give them different Bo, BoCa, h0_plus or model")
    return m


def _retention_input(runs: pd.DataFrame) -> pd.DataFrame:
    nu = runs[(runs.liquid != "uniform") & runs.model.isin(["A", "B", "C"])]
    rows = []
    for r in nu.itertuples():
        for name in RETENTION_STATISTICS:
            rows.append({"Bo": r.Bo, "BoCa": r.BoCa, "model": r.model, "statistic": f"{name} ({r.liquid})",
                         "value": getattr(r, name), "value_hw": getattr(r, f"{name}_hw")})
    return pd.DataFrame(rows)


def write_stage(run_dirs, outdir) -> dict:
    """All regime products of a study (module docstring); returns {product: path}."""
    from . import plots, verdict

    outdir = Path(outdir)
    run_dirs = [Path(d) for d in run_dirs]
    runs = runs_table(run_dirs)
    out = {"runs": outdir / "runs.csv"}
    write_csv(out["runs"], runs)
    mapped = _map_input(runs)
    ret = _retention_input(runs)
    series = {}
    for d, r in zip(run_dirs, runs.itertuples()):
        if r.model != "dry":
            df = pd.read_csv(d / "slip.csv")
            series[r.run] = pd.DataFrame({"t/t_ref": df.t_over_tref, "surface": df.surface_liquid_m3,
                                          "bridges": df.bridge_liquid_m3})
    many = len(series) > PARTITION_PANELS
    out.update(verdict.write_outputs(mapped, outdir, retention=ret if len(ret) else None, series=None))
    names = list(series)
    for k in range(0, len(names), PARTITION_PANELS):
        path = outdir / (f"liquid_partition_{k // PARTITION_PANELS + 1}.png" if many else "liquid_partition.png")
        plots.liquid_partition({n: series[n] for n in names[k:k + PARTITION_PANELS]}, path, t="t/t_ref",
                               surface="surface", bridge="bridges")
        out[path.stem] = path
    if mapped.h0.nunique() > 1:
        for h0, grp in mapped.groupby("h0"):
            sub = ret
            path = outdir / f"regime_map_h0+{h0:g}.csv"
            verdict.write_map(verdict.map_cells(grp, sub if len(sub) else None), path)
            out[path.stem] = path
    imp_cols = [c for c in runs.columns if c.startswith("impacts_")]
    out["impacts"] = outdir / "impacts.csv"
    imp = runs[["run", "model", "liquid"] + imp_cols].dropna(subset=imp_cols[:1]) if imp_cols else \
        pd.DataFrame(columns=["run", "model", "liquid"])
    write_csv(out["impacts"], imp)
    stopped = runs.stop_reason == "tolerance"
    report = {"runs": int(len(runs)), "stopped_by_tolerance": int(stopped.sum()),
              "t_run_sum": float(runs.t_stop.sum()), "t_end_sum": float(runs.t_end.sum()),
              "saved_fraction": float(1.0 - runs.t_stop.sum() / runs.t_end.sum()) if len(runs) else 0.0,
              "cells": int(len(pd.read_csv(out["regime_map_csv"]))) if len(mapped) else 0}
    out["report"] = outdir / "regime.json"
    write_json(out["report"], report)
    return {k: str(v) for k, v in out.items()}
