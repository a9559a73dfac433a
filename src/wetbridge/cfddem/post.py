"""Outputs of a CFD-DEM run (``results/cfddem/<run>/``) from its case folder.

* ``slip.csv``: the time series of the run, one row every ``sample_every`` t_ref: t [s], t/t_ref,
  the domain-averaged slip velocity along gravity (gas-volume-weighted interstitial gas velocity
  minus mass-weighted particle velocity, projected on -g: positive for settling particles) in m/s
  and over v_t, both phase velocities, bridges per particle (2 bridges/N), surface and bridge
  liquid totals (m^3) and their sum, bridges formed/ruptured/lost so far, the total momentum of
  gas + particles and its scale, the gas and coupling CPU seconds.
* ``liquid.csv``: the liquid partition of the final state by bridges per particle (particles,
  surface liquid, bridge liquid held by them).
* ``snapshot.png`` (like Fig. 6.5: a slice of the bed, particles coloured by their bridges and by
  their surface liquid; dry runs by the vertical velocity), ``slip.png`` (slip/v_t and bridges per
  particle against t/t_ref).
* ``agglomerates.csv``: one row per output interval (step, t/t_ref and
  :meth:`wetbridge.regime.agglomerates.Agglomerates.summary`: clusters, largest, largest_fraction,
  mean_size = M1/M0 and mean_size_weighted = M2/M1 of the size distribution, singles, bonds,
  spans, span_dim; liquid_spread: coefficient of variation of the surface liquid), from
  :func:`wetbridge.cfddem.run.probe`; ``agglomerates.png`` (Fig. 6.5-like, the final state,
  particles coloured by the size of their agglomerate, the largest in red);
* ``impacts.png`` (runs with ``impacts: true``): histograms of the impact speeds at contact onset
  over v_t after the transient (:mod:`wetbridge.regime.impacts`);
* ``summary.json``: the run, derived values, the final/late-time averages, the stop rule's record
  (``stop``: reason tolerance | t_end, t_stop, mean, half-width, transient end, tau), the steady
  estimate of the whole series (``steady``), the spanning fraction after the transient and the
  false-fluidization flag (> 0.5), the impact statistics, conservation checks and the VTK files (particles with their liquid: ``case/post/particles_<step>.vtk``; gas field
  on its grid: ``case/post/gas_<step>.vtk``; both legacy VTK, ParaView's legacy reader).
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from ..io import pyplot, save_figure, write_csv, write_json
from .case import CUMULATIVE, SERIES
from .scene import CfdDemError, Run

def read_series(case) -> pd.DataFrame:
    """The raw series of a case from the thermo rows of its log (all chunks and resumed segments,
    fix wet/bridge's counters continued across resumes): columns step and SERIES."""
    from ..dem.runner import thermo_series

    log = Path(case) / "log.liggghts"
    if not log.exists():
        raise CfdDemError(f"cfddem: no log.liggghts in {case}")
    raw = thermo_series(log.read_text(errors="replace"), cumulative=[_header(n) for n in CUMULATIVE])
    if raw.shape[1] != 2 + len(SERIES):
        raise CfdDemError(f"cfddem: the thermo rows of {log} have {raw.shape[1]} columns, not step, atoms and {SERIES}")
    raw.columns = ["step", "atoms"] + SERIES   # by position: LIGGGHTS cuts headers to 8 characters
    return raw


def _header(name: str) -> str:
    """The thermo header LIGGGHTS prints for the variable s_<name> (its first 8 characters)."""
    return f"s_{name}"[:8]


def slip_table(raw: pd.DataFrame, run: Run) -> pd.DataFrame:
    n = run.n_particles
    t = raw.step * run.dt_p
    df = pd.DataFrame({
        "step": raw.step.astype(int), "t_s": t, "t_over_tref": t / run.t_ref,
        "slip_m_s": raw.slip, "slip_over_vt": raw.slip / run.v_t,
        "u_gas_x": raw.u_gx, "u_gas_y": raw.u_gy, "u_gas_z": raw.u_gz,
        "v_part_x": raw.v_px, "v_part_y": raw.v_py, "v_part_z": raw.v_pz,
        "bridges_per_particle": 2.0 * raw.bridges / n,
        "surface_liquid_m3": raw.surface_liquid, "bridge_liquid_m3": raw.bridge_liquid,
        "total_liquid_m3": raw.surface_liquid + raw.bridge_liquid,
        "bridges_formed": raw.formed, "bridges_ruptured": raw.ruptured, "bridges_lost": raw.lost,
        "momentum_x": raw.mom_x, "momentum_y": raw.mom_y, "momentum_z": raw.mom_z, "momentum_scale": raw.mom_scale,
        "gas_cpu_s": raw.gas_cpu_s, "coupling_cpu_s": raw.coupling_cpu_s,
    })
    return df


def read_dump(path) -> tuple[int, pd.DataFrame]:
    """Last snapshot of a LIGGGHTS custom dump: (step, atoms table)."""
    lines = Path(path).read_text().splitlines()
    heads = [i for i, l in enumerate(lines) if l.startswith("ITEM: TIMESTEP")]
    if not heads:
        raise CfdDemError(f"cfddem: no snapshot in {path}")
    h = heads[-1]
    step = int(lines[h + 1])
    n = int(lines[h + 3])
    cols_line = next(i for i in range(h, len(lines)) if lines[i].startswith("ITEM: ATOMS"))
    cols = lines[cols_line].split()[2:]
    data = np.array([l.split() for l in lines[cols_line + 1: cols_line + 1 + n]], dtype=float)
    if data.shape != (n, len(cols)):
        raise CfdDemError(f"cfddem: the last snapshot of {path} is incomplete")
    return step, pd.DataFrame(data, columns=cols)


def liquid_partition(atoms: pd.DataFrame, run: Run) -> pd.DataFrame:
    if not run.wet:
        return pd.DataFrame({"bridges": [0], "particles": [len(atoms)], "surface_liquid_m3": [0.0],
                             "bridge_liquid_m3": [0.0]})
    k = atoms["f_wb[3]"].round().astype(int)
    g = atoms.groupby(k)
    return pd.DataFrame({"bridges": g.size().index, "particles": g.size().values,
                         "surface_liquid_m3": g["f_wb[1]"].sum().values, "bridge_liquid_m3": g["f_wb[2]"].sum().values})


def snapshot_figure(atoms: pd.DataFrame, run: Run, step: int, path) -> None:
    """A slab |z - L_z/2| < 2 d_p of the bed seen along z (as Fig. 6.5)."""
    plt = pyplot()
    box = run.box_m
    slab = atoms[np.abs(atoms.z - 0.5 * box[2]) < 2.0 * run.d_p]
    if run.wet:
        panels = [("f_wb[3]", "bridges per particle", "viridis"),
                  ("f_wb[1]", "surface liquid / initial film liquid", "Blues")]
    else:
        panels = [("vy", "v_y / v_t", "coolwarm")]
    aspect = min(box[1] / box[0], 6.0)
    fig, axes = plt.subplots(1, len(panels), figsize=(2.9 * len(panels), 1.9 * aspect + 1.0), squeeze=False,
                             layout="constrained")
    # marker area in points^2 that draws a particle at its size (from the axes' width in points)
    for ax, (col, label, cmap) in zip(axes[0], panels):
        vals = slab[col].to_numpy()
        if col == "f_wb[1]":
            from ..scaling import film_to_liquid

            vals = vals / float(film_to_liquid(run.h0_plus, 0.5 * run.d_p))
        elif col == "vy":
            vals = vals / run.v_t
        ax.set_xlim(0, box[0] * 1e3)
        ax.set_ylim(0, box[1] * 1e3)
        ax.set_aspect("equal")
        fig.canvas.draw()
        bbox = ax.get_window_extent()
        pts_per_m = bbox.width / fig.dpi * 72.0 / (box[0] * 1e3)
        size = (run.d_p * 1e3 * pts_per_m) ** 2
        sc = ax.scatter(slab.x * 1e3, slab.y * 1e3, c=vals, s=max(size, 0.5), cmap=cmap, linewidths=0)
        fig.colorbar(sc, ax=ax, label=label, shrink=0.6)
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm] (gravity -y)")
    fig.suptitle(f"{run.name}: model {run.model}, Bo {run.Bo:g}, BoCa {run.BoCa:g}, h0+ {run.h0_plus:g}\n"
                 f"t/t_ref = {step * run.dt_p / run.t_ref:.3g}, slab |z - L_z/2| < 2 d_p", fontsize=8)
    save_figure(fig, path)


def slip_figure(df: pd.DataFrame, run: Run, path) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    ax.plot(df.t_over_tref, df.slip_over_vt, color="C0")
    ax.set_xlabel("t / t_ref (t_ref = v_t/g)")
    ax.set_ylabel("slip velocity / v_t", color="C0")
    if run.wet:
        ax2 = ax.twinx()
        ax2.plot(df.t_over_tref, df.bridges_per_particle, color="C1")
        ax2.set_ylabel("bridges per particle", color="C1")
    ax.set_title(f"{run.name}: model {run.model}, Bo {run.Bo:g}, BoCa {run.BoCa:g}, N {run.n_particles}", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)


def _latest(post: Path, pattern: str, outdir: Path) -> str | None:
    files = sorted(post.glob(pattern), key=lambda p: int(re.findall(r"(\d+)\.vtk$", p.name)[0]))
    return str(files[-1].relative_to(outdir)) if files else None


def impact_outputs(case, outdir, run: Run, t_min_s: float) -> dict:
    """impacts.png and the statistics (wetbridge.regime.impacts) of the onsets after the transient
    (t >= t_min_s), speeds over v_t; {"enabled": False} when the run has no impact log."""
    from ..regime import impacts

    if not run.impacts:
        return {"enabled": False}
    df = impacts.read(Path(case) / "post" / "impacts")
    df["t"] = df["step"] * run.dt_p     # the fix's t restarts at every run command (each chunk)
    st = impacts.statistics(df, run.v_t, t_min=t_min_s)
    impacts.figure(st, Path(outdir) / "impacts.png", title=f"{run.name}: {st['n']} impacts after the transient, "
                   f"v_t > v_n in {100 * st['fraction_vt_gt_vn']:.0f}%")
    out = {"enabled": True, "onsets_logged": int(len(df))}
    out.update({k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in st.items()})
    return out


def write_outputs(case, outdir, run: Run, timing: dict) -> dict:
    case, outdir = Path(case), Path(outdir)
    from ..scaling import film_to_liquid

    from ..regime import plots as regime_plots
    from ..regime.steady import estimate
    from ..regime.verdict import spanning_fraction

    timing = dict(timing)
    pr = timing.pop("probe", None)
    stop = timing.pop("stop", None)
    steps = int(timing.get("steps", run.n_steps))
    raw = read_series(case)
    df = slip_table(raw[raw.step <= steps], run)
    step, atoms = read_dump(case / "post" / "particles.dump")
    if step != steps:
        raise CfdDemError(f"cfddem {run.name}: the final dump is at step {step}, not {steps}")
    est = estimate(df.t_over_tref, df.slip_over_vt)
    agg = pd.read_csv(case / "agglomerates.csv")
    agg = agg[agg.step <= steps]
    part = liquid_partition(atoms, run)
    n_wet = int((atoms.type == 1).sum()) if run.wet else 0
    liquid0 = n_wet * float(film_to_liquid(run.h0_plus, 0.5 * run.d_p))
    late = df[df.t_over_tref >= 0.5 * df.t_over_tref.iloc[-1]]
    mom = np.sqrt(df.momentum_x**2 + df.momentum_y**2 + df.momentum_z**2)
    summary = {
        "run": run.to_dict(), "derived": run.derived(), "steps": int(df.step.iloc[-1]),
        "t_over_tref_end": float(df.t_over_tref.iloc[-1]), "timing": timing,
        "slip_over_vt_final": float(df.slip_over_vt.iloc[-1]),
        "slip_over_vt_late_mean": float(late.slip_over_vt.mean()),
        "bridges_per_particle_final": float(df.bridges_per_particle.iloc[-1]),
        "wet_particles": n_wet, "liquid_initial_m3": liquid0,
        "liquid_drift_rel_max": float(np.max(np.abs(df.total_liquid_m3 - liquid0)) / liquid0) if liquid0 else 0.0,
        "bridge_liquid_fraction_final": float(df.bridge_liquid_m3.iloc[-1] / df.total_liquid_m3.iloc[-1])
        if liquid0 else 0.0,
        "momentum_over_scale_max": float(np.max(mom / df.momentum_scale)) if run.gas else None,
        "gas_cpu_s": float(df.gas_cpu_s.iloc[-1]), "coupling_cpu_s": float(df.coupling_cpu_s.iloc[-1]),
        "vtk_particles": _latest(case / "post", "particles_[0-9]*.vtk", outdir),
        "vtk_gas": _latest(case / "post", "gas_*.vtk", outdir) if run.gas else None,
        "stop": stop,
        "steady": est.to_dict(),
        "t_over_tref_t_end": run.n_steps * run.dt_p / run.t_ref,
        "agglomerates_final": {k: (v.item() if hasattr(v, "item") else v) for k, v in agg.iloc[-1].items()},
        "spanning_fraction": spanning_fraction(agg.t_over_tref, agg.spans.astype(bool), est.t_transient),
    }
    summary["false_fluidization"] = bool(summary["spanning_fraction"] > 0.5)
    summary["impacts"] = impact_outputs(case, outdir, run, est.t_transient * run.t_ref)
    write_csv(outdir / "agglomerates.csv", agg)
    if pr is not None:
        a = pr["agglomerates"]
        regime_plots.snapshot(pr["x"] * 1e3, a, outdir / "agglomerates.png", axis=2,
                              title=f"{run.name}\nt/t_ref {pr['step'] * run.dt_p / run.t_ref:.3g}: {a.n_clusters} "
                                    f"agglomerates,\nlargest {a.largest} ({'spans' if a.false_fluidization else 'does not span'}); x, y [mm]")
    write_csv(outdir / "slip.csv", df)
    write_csv(outdir / "liquid.csv", part)
    snapshot_figure(atoms, run, step, outdir / "snapshot.png")
    slip_figure(df, run, outdir / "slip.png")
    write_json(outdir / "summary.json", summary)
    return summary
