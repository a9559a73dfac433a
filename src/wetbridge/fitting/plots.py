"""Figures of the closures stage (matplotlib Agg, atomic writes through wetbridge.io): per case the
DNS series with the fitted model and the published closures' prediction (Figs. 4.10-4.14, 5.8-5.9),
and across the sweep the collapse plots with the exponent-search score (Figs. 4.8-4.9, 4.15-4.17,
5.6-5.7, 5.10-5.11).
"""
from __future__ import annotations

import numpy as np

from .. import closures
from ..io import pyplot, save_figure
from .case_fit import CaseFit
from .collapse import COEFFS, CollapseFit, LinearFit
from .inputs import CaseData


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
        # what the thesis's closures predict for this pair, under the data (thick, translucent)
        tt = np.linspace(1.0, max(float(f["t_plus"].max()), 1.0), 300)
        pred, note = closures.predict_scene(case.meta, tt)
        if pred is not None:
            lab = "published closures" + (f" ({note})" if note else "")
            axes[0].plot(tt, pred["V_b"], "-", color="tab:red", lw=4, alpha=0.3, zorder=1, label=lab)
            axes[1].plot(tt, pred["L_p1"], "-", color="k", lw=4, alpha=0.3, zorder=1, label=lab)
            axes[1].plot(tt, pred["L_p2"], "-", color="tab:blue", lw=4, alpha=0.3, zorder=1)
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
        ax.plot(fr["t_plus"][::step], fr["V_b_plus"][::step], "o", mfc="none", ms=3.5, color=c, label=lab, zorder=3)
        tt = np.linspace(f.series.t0, f.series.t[-1], 200)
        ax.plot(tt, f.model(tt)["V_b"], "-", color=c, zorder=2)
        tp = np.linspace(1.0, max(float(fr["t_plus"].max()), 1.0), 200)
        pred, _ = closures.predict_scene(case.meta, tp)
        if pred is not None:
            ax.plot(tp, pred["V_b"], ":", color=c, lw=1.6, zorder=2)
    if not fits:
        ax.text(0.5, 0.5, "no fitted case", transform=ax.transAxes, ha="center")
    ax.set_xlabel("t+")
    ax.set_ylabel("V_b+" + (" (over R_eff^3)" if kind == "poly" else ""))
    ax.set_title("bridge volume: DNS (symbols), fitted model (solid),\npublished closures from t+ = 1 (dotted; "
                 "docs/physics.md §6)", fontsize=9)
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
        c0, n = f.published["c0"], f.published["n"]
        law = f"{c0:g} h0+" if n == 1 else f"{c0:g} (h0+)^{n:g}"
        ax.plot(hh, c0 * hh**n, ":", color="tab:gray", label=f"published {law} (4.19)")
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
