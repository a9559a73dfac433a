"""Outputs of the sandbox under ``results/sandbox/<name>/`` (docs/physics.md §12).

* ``bed.json``: the settled bed: particle count (against the count poured), the lowest clearance
  of a particle above the surface (z - r - h(x, y), h by the vertical ray test on the STL,
  :func:`wetbridge.sandbox.case.surface_height`), the bed top (mean over x-y bins of two mean
  diameters of the highest particle top) against the level the poured solids volume fills at
  packing fractions 0.50-0.64 (PHI_RANGE), and the packing fraction that the measured top implies.
* ``front.csv``: one row per output interval of the spreading: t, the front (distance from the
  spot centre, or x - x0 for rain, that 90% of the wet particles lie within), the wet fraction
  (particles whose saturation exceeds ``wet_threshold`` x the initial saturation of a wet particle),
  the totals of fix wet/bridge (surface liquid, bridge liquid, their sum, bridges) from the thermo
  rows at full precision, and the relative liquid error against the liquid put in.
* ``saturation.png``: top views of the saturation (liquid volume over particle volume per x-y
  bin, liquid = film + half of each bridge) at ``maps.panels`` times; ``front.png``: front and wet
  fraction against t; ``particles.pvd`` (+ ``particles/*.vtu``): the spreading for ParaView
  (times there counted from the start of the pour, as LIGGGHTS counts the steps).
* ``summary.json``: status (``ok`` or ``failed`` with its reason), settling, spreading, the
  largest relative liquid error over every thermo row, the cost.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd

from ..io import pyplot, save_figure, write_csv, write_json
from ..scaling import film_to_liquid
from ..vtkio import WET_BRIDGE_FIELDS, _rename, dem_snapshots, read_liggghts_vtk
from . import case as case_mod
from .run import series

#: packing fractions of the expected bed top: random close packing (0.64) down to 0.50, below random
#: loose packing (0.55) because the side walls of a box 10-15 diameters wide loosen the bed near them
PHI_RANGE = (0.50, 0.64)
#: front: the quantile of the wet particles' front coordinates
FRONT_QUANTILE = 0.9
FRONT_COLUMNS = ["step", "t", "front_m", "wet_fraction", "wet_particles", "surface_liquid", "bridge_liquid",
                 "total_liquid", "bridges", "liquid_rel_error"]


def read_dump(path) -> pd.DataFrame:
    """One LIGGGHTS VTK particle dump as a frame sorted by id (x, y, z, radius, type, and the
    fix's surface_liquid, bridge_liquid, bridges when present)."""
    pts, data = read_liggghts_vtk(path)
    data = _rename(data, case_mod.FIX_WB)
    df = pd.DataFrame({"x": pts[:, 0], "y": pts[:, 1], "z": pts[:, 2]})
    for k, v in data.items():
        if np.ndim(v) == 1:
            df[k] = v
    return df.sort_values("id").reset_index(drop=True)


def dumps(post_dir, prefix: str, lo: int = 0, hi: int | None = None) -> list[tuple[int, Path]]:
    """(step, path) of the dumps ``<prefix><step>.vtk`` with lo <= step <= hi, by step."""
    pat = re.compile(rf"{re.escape(prefix)}(\d+)\.vtk")
    found = [(int(m.group(1)), f) for f in Path(post_dir).glob(f"{prefix}*.vtk") if (m := pat.fullmatch(f.name))]
    return sorted((k, f) for k, f in found if k >= lo and (hi is None or k <= hi))


def settled_state(settle_case, st: dict) -> pd.DataFrame:
    f = Path(settle_case) / "post" / f"settle_{st['step']}.vtk"
    if not f.is_file():
        raise FileNotFoundError(f"sandbox: no particle dump of the settled step {st['step']} ({f})")
    return read_dump(f)


def bed_report(settle_case, s: dict, stl, st: dict) -> dict:
    """The settled bed against the surface and the poured volume (see the module header)."""
    v, f = case_mod.read_stl(stl)
    b = case_mod.stl_bounds(stl)
    fp = [b["x"], b["y"]]
    df = settled_state(settle_case, st)
    mp = case_mod.mean_particle(s)
    x, r = df[["x", "y", "z"]].to_numpy(), df["radius"].to_numpy()
    h = case_mod.surface_height(v, f, x[:, 0], x[:, 1])
    clearance = x[:, 2] - r - h
    top = x[:, 2] + r
    cell = 2.0 * mp["d"]
    ix = np.floor((x[:, 0] - fp[0][0]) / cell).astype(int)
    iy = np.floor((x[:, 1] - fp[1][0]) / cell).astype(int)
    tops = pd.Series(top).groupby([ix, iy]).max()
    measured = float(tops.mean())
    vs = float(np.sum(4.0 / 3.0 * math.pi * r**3))
    expected = {str(p): case_mod.expected_bed_top(v, f, fp, vs, p) for p in PHI_RANGE}
    # the packing fraction the measured top implies: solids over the volume between surface and top
    n = 200
    gx = fp[0][0] + (np.arange(n) + 0.5) * (fp[0][1] - fp[0][0]) / n
    gy = fp[1][0] + (np.arange(n) + 0.5) * (fp[1][1] - fp[1][0]) / n
    X, Y = np.meshgrid(gx, gy, indexing="ij")
    hg = case_mod.surface_height(v, f, X.ravel(), Y.ravel())
    dA = (fp[0][1] - fp[0][0]) * (fp[1][1] - fp[1][0]) / n**2
    filled = float(np.nansum(np.maximum(measured - hg, 0.0)) * dA)
    return {"particles": int(len(df)), "poured": int(s["particles"]["count"]), "solids_volume_m3": vs,
            "clearance_min_m": float(np.nanmin(clearance)), "clearance_min_over_d": float(np.nanmin(clearance) / mp["d"]),
            "below_surface_rays_missed": int(np.isnan(h).sum()), "top_mean_m": measured,
            "top_bins": int(len(tops)), "top_expected_m": expected, "phi_implied": vs / filled if filled > 0 else math.nan,
            "phi_range": list(PHI_RANGE), "mean_diameter_m": mp["d"], "step": int(st["step"]), "t_s": float(st["t"])}


def wet_set(settle_case, s: dict, stl, st: dict) -> np.ndarray:
    b = case_mod.stl_bounds(stl)
    df = settled_state(settle_case, st)
    return case_mod.wet_ids(s, [b["x"], b["y"]], df["id"].to_numpy(), df[["x", "y", "z"]].to_numpy(),
                            df["radius"].to_numpy())


def liquid_put_in(settle_case, s: dict, st: dict, wet) -> float:
    """The liquid given to the wet particles: the film h0+ on each, film_to_liquid(h0+, R)."""
    df = settled_state(settle_case, st)
    r = df.set_index("id").loc[np.asarray(wet, int), "radius"].to_numpy()
    return float(np.sum(film_to_liquid(float(s["liquid"]["h0_plus"]), r)))


def front_rows(spread_case, s: dict, stl, dt: float, put_in: float, start: int = 0,
               steps: int | None = None) -> tuple[pd.DataFrame, list]:
    """front.csv's rows and the per-dump frames (step, t, frame) of the spreading run in
    ``spread_case`` (started at step ``start``, ``steps`` long: only its dumps)."""
    b = case_mod.stl_bounds(stl)
    fp = [b["x"], b["y"]]
    ser = series(spread_case).set_index("Step")
    h0 = float(s["liquid"]["h0_plus"])
    s_wet0 = (1.0 + h0) ** 3 - 1.0                      # film_to_liquid(h0, R) / (4/3 pi R^3)
    thr = float(s["liquid"]["wet_threshold"]) * s_wet0
    rows, frames = [], []
    for step, f in dumps(Path(spread_case) / "post", "spread_", start, None if steps is None else start + steps):
        df = read_dump(f)
        vol = 4.0 / 3.0 * math.pi * df["radius"].to_numpy() ** 3
        liq = df["surface_liquid"].to_numpy() + df["bridge_liquid"].to_numpy()
        if step == start and step in ser.index and ser.loc[step, "wb[1]"] == 0.0:
            continue                                    # the fix sets the films at the first step
        sat = liq / vol
        wet = sat > thr
        fc = case_mod.front_of(s, fp, df["x"].to_numpy(), df["y"].to_numpy())
        front = float(np.quantile(fc[wet], FRONT_QUANTILE)) if wet.any() else math.nan
        th = ser.loc[step] if step in ser.index else None
        surf = float(th["wb[1]"]) if th is not None else math.nan
        bri = float(th["wb[2]"]) if th is not None else math.nan
        rows.append({"step": step, "t": (step - start) * dt, "front_m": front, "wet_fraction": float(wet.mean()),
                     "wet_particles": int(wet.sum()), "surface_liquid": surf, "bridge_liquid": bri,
                     "total_liquid": surf + bri, "bridges": float(th["wb[3]"]) if th is not None else math.nan,
                     "liquid_rel_error": (surf + bri - put_in) / put_in})
        frames.append((step, (step - start) * dt, df.assign(saturation=sat)))
    return pd.DataFrame(rows, columns=FRONT_COLUMNS), frames


def conservation(spread_case, put_in: float, start: int = 0, steps: int | None = None) -> dict:
    """The largest |film + bridges - liquid put in| / put in over every thermo row after the
    first (the fix gives the films at the first step) up to step start + steps."""
    ser = series(spread_case)
    ser = ser[(ser.Step > start) & ((ser.Step <= start + steps) if steps is not None else True)]
    tot = ser["wb[1]"].to_numpy() + ser["wb[2]"].to_numpy()
    err = np.abs(tot - put_in) / put_in
    return {"liquid_put_in_m3": put_in, "liquid_rel_error_max": float(err.max()) if len(err) else math.nan,
            "rows": int(len(err)), "lost_liquid_events": float(ser["wb[6]"].max()) if len(ser) else math.nan,
            "formed": float(ser["wb[4]"].iloc[-1]) if len(ser) else 0.0,
            "ruptured": float(ser["wb[5]"].iloc[-1]) if len(ser) else 0.0}


def saturation_figure(path, s: dict, stl, frames, message: str | None = None) -> None:
    """Top views of the saturation per x-y bin at up to ``maps.panels`` times."""
    plt = pyplot()
    b = case_mod.stl_bounds(stl)
    (x0, x1), (y0, y1) = b["x"], b["y"]
    if not frames:
        fig, ax = plt.subplots(figsize=(5, 3))
        ax.text(0.5, 0.5, message or "no spreading", ha="center", va="center", wrap=True)
        ax.set_axis_off()
        save_figure(fig, path)
        return
    k = min(int(s["maps"]["panels"]), len(frames))
    pick = sorted({int(round(i)) for i in np.linspace(0, len(frames) - 1, k)})
    nb = int(s["maps"]["bins"])
    L = max(x1 - x0, y1 - y0)
    nx, ny = max(1, int(round(nb * (x1 - x0) / L))), max(1, int(round(nb * (y1 - y0) / L)))
    fig, axes = plt.subplots(1, len(pick), figsize=(3.2 * len(pick) + 1.0, 3.0), squeeze=False, layout="constrained")
    maps = []
    for i in pick:
        _, _, df = frames[i]
        vol = 4.0 / 3.0 * math.pi * df["radius"].to_numpy() ** 3
        liq = df["saturation"].to_numpy() * vol
        args = dict(bins=[nx, ny], range=[[x0, x1], [y0, y1]])
        lq, _, _ = np.histogram2d(df.x, df.y, weights=liq, **args)
        vs, _, _ = np.histogram2d(df.x, df.y, weights=vol, **args)
        maps.append(np.where(vs > 0, lq / np.where(vs > 0, vs, 1.0), np.nan))
    vmax = max(float(np.nanmax(m)) for m in maps) or 1.0
    for ax, i, m in zip(axes[0], pick, maps):
        im = ax.imshow(m.T, origin="lower", extent=[x0 * 1e3, x1 * 1e3, y0 * 1e3, y1 * 1e3], vmin=0.0, vmax=vmax,
                       cmap="Blues")
        ax.set_title(f"t = {frames[i][1]:.3g} s")
        ax.set_xlabel("x [mm]")
    axes[0][0].set_ylabel("y [mm]")
    fig.colorbar(im, ax=list(axes[0]), label="saturation (liquid / particle volume)")
    save_figure(fig, path)


def front_figure(path, front: pd.DataFrame, s: dict) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(8, 3))
    lab = "front radius [mm]" if s["liquid"]["region"] == "spot" else "front x - x0 [mm]"
    if len(front):
        ax[0].plot(front.t, front.front_m * 1e3, "o-")
        ax[1].plot(front.t, front.wet_fraction, "o-")
    ax[0].set(xlabel="t [s]", ylabel=lab)
    ax[1].set(xlabel="t [s]", ylabel="wet fraction")
    fig.tight_layout()
    save_figure(fig, path)


def write_failed(outdir, s: dict, st: dict, bed: dict) -> dict:
    """A case that did not settle: every output, status failed with the reason."""
    outdir = Path(outdir)
    stl = outdir / "surface" / "surface.stl"
    write_json(outdir / "bed.json", bed)
    write_csv(outdir / "front.csv", pd.DataFrame(columns=FRONT_COLUMNS))
    saturation_figure(outdir / "saturation.png", s, stl, [], message=f"failed: {st['reason']}")
    front_figure(outdir / "front.png", pd.DataFrame(columns=FRONT_COLUMNS), s)
    summary = {"name": s["name"], "status": "failed", "reason": st["reason"], "settle": st, "bed": bed}
    write_json(outdir / "summary.json", summary)
    return summary


def write_outputs(outdir, s: dict, stl, st: dict, bed: dict, sp: dict, wet) -> dict:
    outdir = Path(outdir)
    put_in = liquid_put_in(outdir / "settle", s, st, wet)
    front, frames = front_rows(outdir / "spread", s, stl, sp["dt"], put_in, sp["start"], sp["steps"])
    cons = conservation(outdir / "spread", put_in, sp["start"], sp["steps"])
    write_json(outdir / "bed.json", bed)
    write_csv(outdir / "front.csv", front)
    saturation_figure(outdir / "saturation.png", s, stl, frames)
    front_figure(outdir / "front.png", front, s)
    dem_snapshots(outdir / "spread" / "post", outdir, "particles", sp["dt"], "spread_", fix_id=case_mod.FIX_WB)
    summary = {"name": s["name"], "status": "ok", "reason": "", "settle": {k: v for k, v in st.items() if k != "checks"},
               "settle_checks": st["checks"], "bed": bed, "wet_particles": int(len(wet)),
               "spread": {**sp, "t_end_s": sp["steps"] * sp["dt"]}, "conservation": cons,
               "front_final_m": float(front.front_m.iloc[-1]) if len(front) else math.nan,
               "wet_fraction_final": float(front.wet_fraction.iloc[-1]) if len(front) else math.nan,
               "fields": list(WET_BRIDGE_FIELDS)}
    write_json(outdir / "summary.json", summary)
    return summary
