"""The two file-level steps of the closures rules (workflow/rules/closures.smk) and the files each
writes: :func:`run_case_fits` (case_fits.csv and the per-case figures) and :func:`run_closures`
(closures.yaml in the closure-file format, comparison.csv, collapse.csv, the collapse figures).
"""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from .. import closures as cl
from ..io import write_csv
from . import plots
from .settings import settings_with_defaults
from .tables import collapse_table, fit_cases, fit_closures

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


def run_case_fits(cases: dict, settings: dict, outdir) -> pd.DataFrame:
    """Per-case step: write case_fits.csv and the fit figures under ``outdir``."""
    outdir = Path(outdir)
    s = settings_with_defaults(settings)
    table, fits, data = fit_cases(cases, s)
    write_csv(outdir / "case_fits.csv", table)
    for name in cases:
        row = table.loc[table["case"] == name].iloc[0]
        plots.plot_case(data.get(name), fits.get(name), outdir / "figures" / "fits" / f"{name}.png", name, str(row.get("reason", "")))
    plots.plot_overlay(fits, data, outdir / OVERLAY_FIGURE[s["kind"]], s["kind"])
    return table


def run_closures(case_fits_csv, settings: dict, outdir):
    """Sweep step: closures.yaml (closure-file format), comparison.csv, collapse.csv, figures."""
    outdir = Path(outdir)
    s = settings_with_defaults(settings)
    table = pd.read_csv(case_fits_csv, dtype={"reason": str, "case": str})
    if "reason" in table:
        table["reason"] = table["reason"].fillna("")
    closure, fits, comparison = fit_closures(table, s)
    figs = CLOSURE_FIGURES[s["kind"]]
    if s["kind"] == "mono":
        plots.plot_collapse(fits["stage1"], outdir / figs["stage1"], ylabel="K_V1 = V_b0+/(h0+)^n")
        plots.plot_collapse(fits["stage1_geometric"], outdir / figs["stage1_geometric"], ylabel="K_V2 = V_b0+/(V_bgII+ (h0+)^n)")
        plots.plot_phi_h0(fits["phi_m"], outdir / figs["phi_m_h0"])
        plots.plot_delta_phi(fits["delta_phi"], outdir / figs["delta_phi"])
        plots.plot_collapse(fits["phi_m"], outdir / figs["phi_m"], ylabel="phi_m/(h0+)^n  (= c K_phi)")
    else:
        plots.plot_poly_stage1(fits["stage1"], outdir / figs["stage1"])
        plots.plot_collapse(fits["stage1"], outdir / figs["stage1_search"], band=0.08, ylabel="K_v1 = V_b0+/(R_r^m (h0+)^n)")
        plots.plot_collapse(fits["stage1_geometric"], outdir / figs["stage1_geometric"], band=0.08, ylabel="K_v2 = V_b0+/(V_bg+ R_r^m (h0+)^n)")
        plots.plot_collapse(fits["phi_m1"], outdir / figs["phi_m1"], band=0.13, ylabel="K_phi_m1 = phi_m1/(R_r^m (h0+)^n)")
        plots.plot_collapse(fits["phi_m2"], outdir / figs["phi_m2"], band=0.13, ylabel="K_phi_m2 = phi_m2/(R_r^m (h0+)^n)")
    write_csv(outdir / "comparison.csv", comparison)
    write_csv(outdir / "collapse.csv", collapse_table(fits))
    cl.dump(closure, outdir / "closures.yaml")
    return closure
