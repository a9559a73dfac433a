"""The DNS stage's products of one case: ``bridge.csv``, ``bridge.png`` (the DNS against the
published closures' prediction, docs/physics.md §3, §5-§6) and the interface series
``interface.pvd``, from :func:`wetbridge.dns.extract.extract_case`.

Kept apart from :mod:`wetbridge.dns.extract` because the figure reads the published closures:
the monitor of a running case uses the extractor, and its job must not depend on them.
"""
from __future__ import annotations

from pathlib import Path

from .extract import _load_case, _scales, conservation_error, extract_case, write_interface_series


def write_outputs(case_dir, outdir, **kwargs) -> dict:
    """Write ``outdir/bridge.csv``, ``outdir/bridge.png`` and the interface series
    ``outdir/interface.pvd`` (:func:`write_interface_series`) atomically; return a summary.

    Summary: ``rupture_time_plus`` (None if no rupture), ``ruptured_particle``,
    ``max_conservation_error`` (relative, None without volFieldValue data), ``n_samples``.
    """
    from ..io import pyplot, save_figure, write_csv

    plt = pyplot()

    curves = []
    frame, det = extract_case(case_dir, return_details=True, interfaces=curves, **kwargs)
    outdir = Path(outdir)
    write_csv(outdir / "bridge.csv", frame)
    # the interface of every sample kept in bridge.csv (none after a rupture), for ParaView
    write_interface_series(outdir, curves[:len(frame)], _scales(_load_case(Path(case_dir))[1]).length)
    poly = _poly(case_dir)
    unit = "R_eff^3" if poly else "R^3"
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True)
    series = (("V_b", ax1, "k", "o", "V_b (bridge)"), ("L_p1", ax2, "tab:blue", "D", "L_p1 (particle 1)"),
              ("L_p2", ax2, "tab:red", "^", "L_p2 (particle 2)"))
    step = max(1, len(frame) // 40)
    for key, ax, color, marker, label in series:
        ax.plot(frame["t_plus"], frame[f"{key}_plus"], "-", color=color, lw=0.9, marker=marker, ms=3.5, mfc="none",
                markevery=step, zorder=3, label=f"{label}, DNS")
    pred, note = published_prediction(case_dir, frame["t_plus"].to_numpy())
    if pred is not None:
        for key, ax, color, _, _ in series:
            ax.plot(frame["t_plus"], pred[key], "-", color=color, lw=4, alpha=0.3, zorder=2,
                    label=f"{key}, published closures" + (f" ({note})" if note and key == "V_b" else ""))
    for ax in (ax1, ax2):
        if det["rupture_time_plus"] is not None:
            ax.axvline(det["rupture_time_plus"], color="grey", lw=0.8, label="film rupture")
        ax.set_ylabel(f"volume / {unit}")
        ax.legend(fontsize=7)
    ax2.set_xlabel("t+")
    ax1.set_title(f"{Path(case_dir).name}: bridge and film volumes, DNS vs the published closures\n"
                  "(stage I at t+ = 1, then the filling model; docs/physics.md §3, §5-§6)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, outdir / "bridge.png")
    return {
        "rupture_time_plus": det["rupture_time_plus"],
        "ruptured_particle": det["ruptured_particle"],
        "max_conservation_error": conservation_error(frame),
        "n_samples": int(len(frame)),
    }


def published_prediction(case_dir, t_plus):
    """The published closures' prediction for the case (:func:`wetbridge.closures.predict_scene`)."""
    from ..closures import predict_scene

    return predict_scene(_load_case(Path(case_dir))[1], t_plus)


def _poly(case_dir) -> bool:
    _, scene, _ = _load_case(Path(case_dir))
    return float(scene["R1"]) != float(scene["R2"])
