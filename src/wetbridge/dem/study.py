"""DEM products of the pipeline: binary wet collisions for models A, B, C (demo) and a small bed.

``binary_collisions(settings, outdir)`` runs the Table 6.2 pair of Figs. 6.1-6.2 (D(0) =
D_rup, approach at u_t) in LIGGGHTS with fix wet/bridge for each model and compares the
approach phase with the Python solution of 6.20-6.21 (:mod:`wetbridge.collision`, reduced
mass m/2 for the gap, the same forces). After contact LIGGGHTS resolves the spring-dashpot
contact (6.3-6.4) where the Python model uses an instantaneous rebound (e = 0.9), so only
the approach phase is compared number by number.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..io import save_figure, write_csv, write_json, write_text
from . import inputs, scenes
from ..schema_defaults import stage_defaults
from .runner import DemError, run_chunked, thermo_series

BINARY_DEFAULTS = stage_defaults("dem", "binary")


def binary_outputs(models) -> list[str]:
    return [f"binary_{m}.csv" for m in models] + ["binary_summary.json", "binary_collision.png"]


def load_closure(spec: str):
    from .. import closures

    if spec in ("published", "mono"):
        return closures.published("mono")
    if spec == "poly":
        return closures.published("poly")
    return closures.from_yaml(spec)


def _run_until_rupture(inp, n_max, every):
    """Run in chunks until the bridge ruptured after contact (or n_max steps)."""
    df = scenes.run_binary(inp, n_max, every)
    touched = np.flatnonzero(df.D.values < 0)
    if touched.size:
        after = np.flatnonzero((np.arange(len(df)) > touched[0]) & (df.bridges.values == 0))
        if after.size:
            df = df.iloc[: after[0] + 1]
    return df


def binary_collisions(settings: dict, outdir) -> dict:
    from .. import collision

    s = {**BINARY_DEFAULTS, **(settings or {})}
    outdir = Path(outdir)
    clo = load_closure(s["closure"])
    theta = math.radians(s["contact_angle_deg"])
    summary = {"settings": s, "models": {}}
    frames = {}
    for model in s["models"]:
        if model not in ("A", "B", "C"):
            raise DemError(f"dem.binary.models: {model!r} is not allowed; allowed: A, B, C")
        traj, p, vb, d_rup = collision.binary_collision(model, s["h0_plus"], Bo=s["Bo"], BoCa=s["BoCa"], theta=theta)
        D0 = d_rup(0.0)
        dt = D0 / p.v_t / s["steps_per_crossing"]
        case = outdir / f"case_{model}"
        inp = scenes.binary_case(case, model=model, h1=s["h0_plus"], h2=s["h0_plus"], R1=p.R, R2=p.R,
                                 D0=D0 * (1 - 1e-9), u_rel=p.v_t, sigma=p.sigma, mu=p.mu_l, dt=dt, form_gap=D0,
                                 rho_p=p.rho_p, closure=clo, vtk_every=s["vtk_every"], contact_angle=theta)
        n_max = int(s["max_crossings"] * s["steps_per_crossing"])
        df = _run_until_rupture(inp, n_max, max(1, s["steps_per_crossing"] // 200))
        df["V_b_plus"] = df.V_b / p.R**3
        df["D_plus"] = df.D / p.R
        df["u_over_ut"] = df.u_approach / p.v_t
        # Python solution on the approach phase
        app = df[df.D > 0]
        app = app[app.t < traj.event("contact")[1]] if traj.event("contact") else app
        Dpy, vpy = traj.segments[0].sol(app.t.values)
        dev_D = float(np.max(np.abs(app.D.values - Dpy)) / D0)
        dev_v = float(np.max(np.abs(app.u_approach.values + vpy)) / p.v_t)
        ruptured = bool(df.bridges.iloc[-1] == 0 and (df.D.values < 0).any())
        summary["models"][model] = {
            "D_rup0_plus": D0 / p.R, "dt": dt, "steps": int(df.step.iloc[-1]),
            "approach_max_dev_D_over_Drup": dev_D, "approach_max_dev_u_over_ut": dev_v,
            "impact_speed_over_ut_dem": float(app.u_approach.iloc[-1] / p.v_t) if len(app) else float("nan"),
            "impact_speed_over_ut_python": float(-traj.event("contact")[3] / p.v_t) if traj.event("contact") else None,
            "outcome_dem": "rupture" if ruptured else "capture_or_running",
            "outcome_python": traj.outcome,
            "V_b_plus_final": float(df.V_b_plus.iloc[-1 if not ruptured else -2]),
        }
        write_csv(outdir / f"binary_{model}.csv", df)
        # the Python reference over the whole DEM run (bounces after a capture included)
        ref = collision.binary_collision(model, s["h0_plus"], Bo=s["Bo"], BoCa=s["BoCa"], t_end=float(df.t.iloc[-1]),
                                         max_rebounds=1000, theta=theta)[0]
        frames[model] = (df, ref, p, vb)
    _figure(frames, outdir / "binary_collision.png")
    write_json(outdir / "binary_summary.json", summary)
    return summary


def _figure(frames, path):
    """Gap, approach speed and bridge volume of each model: LIGGGHTS (solid, marked) and the Python
    solution of 6.20-6.21 (dashed) over the whole DEM run; widths and markers differ so that models
    with the same approach (B and C) stay visible."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    from ..collision import MODEL_STYLE as style

    dark = {"A": "navy", "B": "saddlebrown", "C": "darkgreen"}
    fig, ax = plt.subplots(1, 3, figsize=(13, 4.5))
    for z, (model, (df, traj, p, vb)) in enumerate(frames.items()):
        color, marker, lw = style.get(model, ("k", "x", 1.0))
        tt = df.t.values * 1e3
        mark = {"marker": marker, "markevery": max(1, len(tt) // 12), "ms": 5, "mfc": "none"}
        for a, y in zip(ax, (df.D_plus, df.u_over_ut, df.V_b_plus)):
            a.plot(tt, y, "-", color=color, lw=lw, zorder=2 + z, **mark)
        tp = traj.t * 1e3
        ax[0].plot(tp, traj.x / p.R, "--", color=dark.get(model, "k"), lw=0.8, zorder=10)
        ax[1].plot(tp, -traj.v / p.v_t, "--", color=dark.get(model, "k"), lw=0.8, zorder=10)
        ax[2].plot(tp, [vb(t) for t in traj.t], "--", color=dark.get(model, "k"), lw=0.8, zorder=10)
    ax[0].set_ylabel("gap D/R (< 0: contact overlap)")
    ax[1].set_ylabel("approach speed / u_t")
    ax[2].set_ylabel("bridge volume V_b/R^3")
    for a in ax:
        a.set_xlabel("t [ms]")
    handles = [Line2D([], [], color=c, marker=m, mfc="none", lw=w, label=f"model {k}: LIGGGHTS")
               for k, (c, m, w) in style.items() if k in frames]
    handles += [Line2D([], [], color=dark[k], ls="--", lw=0.8, label=f"model {k}: Python 6.20-6.21 (rebound e = 0.9)")
                for k in style if k in frames]
    fig.legend(handles=handles, loc="lower center", ncol=len(frames), fontsize=7.5, frameon=False)
    fig.suptitle("Binary wet collision, LIGGGHTS fix wet/bridge vs Python (Table 6.2 pair; docs/physics.md §8)")
    fig.tight_layout(rect=(0, 0.13, 1, 1))
    save_figure(fig, path)


# ---------------------------------------------------------------- small wet bed
BED_DEFAULTS = stage_defaults("dem", "bed")
BED_OUTPUTS = ["bed_totals.csv", "bed_summary.json"]


BED_COLUMNS = ["step", "atoms", "ke", "surface_liquid", "bridge_liquid", "bridges", "formed", "ruptured", "lost"]


def _thermo(log_text: str) -> pd.DataFrame:
    """The bed's thermo series over all chunks and resumed segments (fix wet/bridge's counters
    formed / ruptured / lost continued across resumes)."""
    df = thermo_series(log_text, cumulative=("wb[4]", "wb[5]", "wb[6]"))
    df.columns = BED_COLUMNS[: len(df.columns)]
    return df


def bed_vtu(case, outdir, dt):
    """The bed's VTK dumps ``case/post/bed_<step>.vtk`` as ``outdir/bed_particles.pvd`` + .vtu, the
    fix's per-atom outputs named surface_liquid, bridge_liquid, bridges (:mod:`wetbridge.vtkio`)."""
    from ..vtkio import dem_snapshots

    return dem_snapshots(Path(case) / "post", outdir, "bed_particles", dt, "bed_")


def bed(settings: dict, outdir) -> dict:
    """Small wet bed (cubic lattice, random velocities) with fix wet/bridge; VTK snapshots in
    ``outdir/case/post`` and as a ParaView series ``outdir/bed_particles.pvd`` (:func:`bed_vtu`),
    totals over time, liquid conservation.

    Run by :func:`wetbridge.dem.runner.run_chunked`: a restart file every ``restart_every``
    steps (0: steps / 20), a progress line at least once a minute on stdout (the rule's log), and
    a run interrupted from outside (:class:`wetbridge.dem.runner.RunInterrupted`, raised) resumes
    from its last restart file when called again with the same settings."""

    s = {**BED_DEFAULTS, **(settings or {})}
    outdir = Path(outdir)
    sig, mu = inputs.liquid_from_groups(s["Bo"], s["BoCa"])
    n = int(s["n_side"])
    every = max(1, int(s["steps"]) // 50)
    case = outdir / "case"
    inp = scenes.bed_case(case, model=s["model"], n_side=(n, n, n), h0=s["h0_plus"], sigma=sig, mu=mu,
                          closure=load_closure(s["closure"]), v_rms=s["v_rms"], dt=s["dt"], periodic=s["periodic"],
                          vtk_every=s["vtk_every"], thermo_every=every,
                          contact_angle=math.radians(s["contact_angle_deg"]))
    write_text(inp, inp.read_text() + "thermo_modify format float %.17g\n")
    res = run_chunked(inp.name, int(s["steps"]), cwd=case, restart_every=int(s["restart_every"]) or None,
                      nprocs=int(s["nprocs"]), label=f"dem bed ({n}^3 particles, model {s['model']})")
    wall = res["wall_s"]
    bed_vtu(case, outdir, s["dt"])
    df = _thermo((case / "log.liggghts").read_text(errors="replace"))  # LIGGGHTS may print non-UTF-8 bytes
    total = df.surface_liquid + df.bridge_liquid
    drift = float(np.max(np.abs(total - total.iloc[0])) / total.iloc[0])
    natoms = n**3
    summary = {
        "settings": s, "atoms": natoms, "wall_s": wall, "cpu_s": res["cpu_s"], "resumed_from_step": res["resumed_from"],
        "particle_steps_per_s": natoms * (s["steps"] - (res["resumed_from"] or 0)) / wall,  # this call's steps
        "liquid_drift_rel": drift, "bridges_final": float(df.bridges.iloc[-1]),
        "bridges_per_particle": 2.0 * float(df.bridges.iloc[-1]) / natoms,
        "formed": float(df.formed.iloc[-1]), "ruptured": float(df.ruptured.iloc[-1]),
        "lost": float(df.lost.iloc[-1]),
        "bridge_liquid_fraction": float(df.bridge_liquid.iloc[-1] / total.iloc[-1]),
    }
    write_csv(outdir / "bed_totals.csv", df)
    write_json(outdir / "bed_summary.json", summary)
    return summary
