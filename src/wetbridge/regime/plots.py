"""Figures of the regime analysis (all written atomically through wetbridge.io).

* :func:`regime_map` -- Fig. 6.17: Bo against BoCa on log axes, each cell coloured by its
  verdict (C differs / similar / false fluidization / undecided), retention cells ringed.
  BoCa = 0 (no viscous force) sits on its own column left of the smallest positive BoCa.
* :func:`slip_against` -- Figs. 6.6-6.8, 6.12-6.13, 6.16: steady slip velocity with its 95%
  interval against Bo or BoCa, one panel per value of the other group (or per h0+), one
  line per model.
* :func:`liquid_partition` -- Fig. 6.14's partition as series: surface against bridge liquid
  over time, one panel per run.
* :func:`snapshot` -- Fig. 6.5: particles coloured by agglomerate (largest one marked).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..io import pyplot, save_figure

COLOURS = {"C differs": "#d62728", "similar": "#1f77b4", "false fluidization": "#222222", "undecided": "#bbbbbb"}
MODEL_STYLE = {"A": dict(color="#1f77b4", marker="o"), "B": dict(color="#2ca02c", marker="s"),
               "C": dict(color="#d62728", marker="^")}


def _log_positions(values, zero_at=None):
    """Positions on a log axis; 0 is placed one decade below the smallest positive value."""
    v = np.asarray(values, float)
    if zero_at is None:
        pos = v[v > 0]
        zero_at = 10 ** (math.floor(math.log10(pos.min())) - 1) if pos.size else 1.0
    return np.where(v > 0, v, zero_at), zero_at


def _label_zero(ax, zero_at):
    """x ticks of a log axis with the position of 0 labelled "0"."""
    lo, hi = ax.get_xlim()
    ticks = [t for t in ax.get_xticks() if lo <= t <= hi and t > zero_at * 1.5]
    ax.set_xticks([zero_at] + ticks)
    ax.set_xticklabels(["0"] + [f"$10^{{{int(round(math.log10(t)))}}}$" for t in ticks])
    ax.set_xlim(lo, hi)


def _edges(centres):
    """Cell edges on a log axis: geometric midpoints, half a spacing beyond the ends."""
    c = np.log10(np.asarray(sorted(set(centres)), float))
    if c.size == 1:
        return 10 ** np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return 10 ** np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def regime_map(cells: pd.DataFrame, path, title: str | None = None) -> None:
    """Fig. 6.17 from :func:`wetbridge.regime.verdict.map_cells` rows."""
    from matplotlib.patches import Patch, Rectangle
    from matplotlib.lines import Line2D

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 4.8))
    if len(cells):
        bx, zero_at = _log_positions(cells["BoCa"])
        by = np.asarray(cells["Bo"], float)
        if np.any(by <= 0):
            raise ValueError("regime map: Bo must be > 0 on the log axis")
        ex, ey = _edges(bx), _edges(by)
        ux, uy = np.log10(sorted(set(bx))), np.log10(sorted(set(by)))
        for x, y, v, ret in zip(bx, by, cells["verdict"], cells.get("retention", [""] * len(cells))):
            i, j = int(np.argmin(abs(ux - math.log10(x)))), int(np.argmin(abs(uy - math.log10(y))))
            ax.add_patch(Rectangle((ex[i], ey[j]), ex[i + 1] - ex[i], ey[j + 1] - ey[j], facecolor=COLOURS[v],
                                   alpha=0.35, edgecolor="white"))
            ax.plot(x, y, marker="o", ms=7, color=COLOURS[v], mec="k", mew=0.5)
            if v == "undecided":
                ax.text(x, y, "?", ha="center", va="center", fontsize=7)
            if ret == "retention":
                ax.plot(x, y, marker="o", ms=14, mfc="none", mec="#2ca02c", mew=2)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(ex[0], ex[-1])
        ax.set_ylim(ey[0], ey[-1])
        if np.any(np.asarray(cells["BoCa"], float) <= 0):
            _label_zero(ax, zero_at)
    ax.set_xlabel("BoCa")
    ax.set_ylabel("Bo")
    handles = [Patch(facecolor=c, alpha=0.6, label=v) for v, c in COLOURS.items()]
    handles.append(Line2D([], [], marker="o", ls="", ms=10, mfc="none", mec="#2ca02c", mew=2, label="retention"))
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), framealpha=0.9)
    ax.set_title(title or "regime map (model C vs A, B: 10% beyond the 95% intervals)", fontsize=9)
    save_figure(fig, path, bbox_inches="tight")


def slip_against(runs: pd.DataFrame, x: str, path, panel: str, value: str = "slip", hw: str = "slip_hw",
                 ylabel: str = r"$\langle v_{slip} \rangle$ [m/s]") -> None:
    """Steady slip (``value`` +- ``hw``) against ``x`` ('Bo' or 'BoCa'), one panel per value of
    ``panel`` (e.g. 'BoCa', 'Bo' or 'h0'), one line per model. Zero x values sit one decade below
    the smallest positive one (labelled 0)."""
    plt = pyplot()
    keys = sorted(runs[panel].unique()) if len(runs) else [None]
    zero_at = _log_positions(runs[x])[1] if len(runs) else 1.0     # one place of x = 0 for all panels
    has_zero = bool(len(runs)) and bool(np.any(np.asarray(runs[x], float) <= 0))
    fig, axes = plt.subplots(1, len(keys), figsize=(3.6 * len(keys), 3.2), squeeze=False, sharey=True)
    for ax, k in zip(axes[0], keys):
        sub = runs[runs[panel] == k] if k is not None else runs
        if len(sub):
            sub = sub.assign(_x=_log_positions(sub[x], zero_at)[0])
            for m, g in sub.groupby("model"):
                g = g.sort_values("_x")
                ax.errorbar(g["_x"], g[value], yerr=g[hw], capsize=3, lw=1, label=f"model {m}",
                            **MODEL_STYLE.get(m, {}))
            ax.set_xscale("log")
            if has_zero:
                ax.set_xlim(zero_at / 2, max(float(sub["_x"].max()) * 2, zero_at * 20))
                _label_zero(ax, zero_at)
        ax.set_xlabel(x)
        ax.set_title(f"{panel} = {k:g}" if k is not None else "", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(ylabel)
    axes[0][0].legend(fontsize=7)
    save_figure(fig, path, bbox_inches="tight")


def liquid_partition(series: dict, path, t: str = "t", surface: str = "surface_liquid",
                     bridge: str = "bridge_liquid") -> None:
    """Surface and bridge liquid (fractions of the total) over time; ``series``: run name ->
    DataFrame of the run's slip series."""
    plt = pyplot()
    names = list(series)
    n = max(1, len(names))
    cols = min(n, 4)
    rows = int(math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 2.6 * rows), squeeze=False, sharey=True)
    for ax, name in zip(axes.flat, names):
        df = series[name]
        tot = (df[surface] + df[bridge]).replace(0, np.nan)
        ax.plot(df[t], df[surface] / tot, label="surface", color="#1f77b4")
        ax.plot(df[t], df[bridge] / tot, label="bridges", color="#d62728")
        ax.set_title(str(name), fontsize=8)
        ax.set_xlabel(t)
        ax.set_ylim(0, 1)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    axes[0][0].set_ylabel("fraction of the liquid")
    axes[0][0].legend(fontsize=7)
    save_figure(fig, path, bbox_inches="tight")


def snapshot(x, agg, path, axis: int = 2, title: str = "") -> None:
    """Fig. 6.5-like projection of the particles (dropping ``axis``), coloured by agglomerate
    size; the largest agglomerate in red (black outline if it spans the domain)."""
    plt = pyplot()
    x = np.asarray(x, float)
    keep = [a for a in range(3) if a != axis]
    size = agg.sizes[agg.labels]
    fig, ax = plt.subplots(figsize=(3.2, 6.0))
    big = agg.labels == 0
    sc = ax.scatter(x[~big, keep[0]], x[~big, keep[1]], c=np.log10(size[~big]), s=2, cmap="viridis",
                    vmin=0, vmax=max(1.0, math.log10(max(agg.largest, 2))))
    ax.scatter(x[big, keep[0]], x[big, keep[1]], s=2, color="#d62728",
               edgecolors="k" if agg.false_fluidization else "none", linewidths=0.2)
    fig.colorbar(sc, ax=ax, label="log10 agglomerate size")
    ax.set_aspect("equal")
    ax.set_title(title or f"largest {agg.largest} ({'spans' if agg.false_fluidization else 'does not span'})",
                 fontsize=8)
    save_figure(fig, path, bbox_inches="tight")
