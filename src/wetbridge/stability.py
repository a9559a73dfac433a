"""The stability stage: stress test of the DNS runs (docs/physics.md §2; thesis 4.2.2).

Every DNS case of the folders ``stability.dns_dirs`` (each laid out as the dns stage writes it:
``<dir>/work/<case>/`` with case.json, init.json, run_status.json, log.interFoam and the monitor
output postProcessing/wbLiquid, wbUmax) is classified as

``stable``    the run completed (end time or a physical stop: film rupture, bridge growth) and
              stayed within the thresholds: max|U| <= ``u_stable_max`` (sigma/mu_l; the
              capillary flow of a filling bridge is O(0.1)), liquid drift <= ``liquid_drift_max``
              (relative change of the solver's volIntegrate of alpha.water over the run), alpha
              within [-alpha_tol, 1 + alpha_tol] (the Min/Max(alpha.water) interFoam logs);
``unstable``  completed, but one of the thresholds was exceeded (the reason says which);
``diverged``  the run was stopped by the monitor of wetbridge.dns.run (max|U| > u_blowup, wall
              alpha or alpha out of bounds) or the solver died (floating point exception, NaN,
              non-zero exit);
``failed``    anything else: a mesh or initialisation error, a missing solver, the CPU budget
              exceeded (``dns.run.cpu_budget``: a result of the case); also a run that has no
              result yet: interrupted (a signal, a killed driver, ``dns.run.wall_limit``: the
              same command resumes it, wetbridge.dns.run) or never started, the reason says which.

For each case: the scene parameters, the status and reason, the time of blow-up (the first t+
with max|U| > u_stable_max, else the last time step the solver reached), the liquid drift,
max|U| (over the run and at its end; for a scene without physical flow this is the spurious
current), the largest Courant and interface Courant numbers from the log (with each step's own
dt), the range of alpha, the bridge volume at the end (``V_b_end_plus`` from the dns stage's
bridge.csv) and the solver's CPU time. A case that is not stable keeps its diagnostics (when it
went wrong, the Courant numbers up to then) but gets no conservation, velocity or bridge
numbers: a blown-up run is reported, never turned into results.

:func:`stability_map` condenses the cases per group (mesh type, film height, Re, density ratio,
adaptive or fixed dt): the largest dt+ up to which every tested dt+ is stable, the smallest
that is not, whether the ``reference_dt`` run is stable, and the V_b+ spread across the stable
dt+ of the ladder (relative to the smallest dt+); :func:`map_figure` draws it. ``Vb_dev_rel``
(:func:`add_accuracy`) is each stable case's V_b+ at the end against the smallest dt+ of its
group: a time step can be stable and still inaccurate.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from .dns.foam import alpha_extremes, cpu_seconds, parse_log, read_dat
from .dns.run import INTERRUPTED_RECORD
from .schema_defaults import stage_defaults

STATUSES = ("stable", "unstable", "diverged", "failed")
DEFAULTS = stage_defaults("stability", drop=("enabled", "dns_dirs"))
SCENE_COLUMNS = ["mesh_type", "h1", "h2", "S", "dx_over_h", "Re", "rho_ratio", "mu_ratio", "dt", "max_co", "t_end",
                 "symmetric"]
COLUMNS = (["case"] + SCENE_COLUMNS + ["cells", "status", "reason", "stop", "t_reached_plus", "blowup_t_plus",
           "liquid_drift_rel", "umax_max", "umax_end", "co_max", "alpha_co_max", "alpha_min", "alpha_max",
           "dt_min_plus", "dt_max_plus", "n_steps", "V_b_end_plus", "V_b_t_plus", "Vb_dev_rel", "cpu_s", "run_dir"])
GROUP_KEYS = ["mesh_type", "h1", "h2", "S", "dx_over_h", "Re", "rho_ratio", "mu_ratio", "adaptive"]
DIVERGED_MARKS = ("diverged", "floating point", "out of bounds", "max |U|", "nan")


class StabilityError(ValueError):
    """Bad input of the stability stage (a folder without DNS runs, a malformed file)."""


def check_config(section: dict) -> list[str]:
    """Cross-key checks of config['stability'] (the schema checks types and ranges)."""
    p = []
    if not section.get("enabled"):
        return p
    dirs = section.get("dns_dirs") or []
    if len(set(dirs)) != len(dirs):
        p.append(f"stability.dns_dirs: {dirs} lists a folder twice")
    for d in dirs:
        if d.startswith("/") or ".." in Path(d).parts:
            p.append(f"stability.dns_dirs: {d!r} must be a folder inside study.results (relative, no '..')")
    return p


def thresholds(section: dict | None = None) -> dict:
    out = dict(DEFAULTS)
    for k in DEFAULTS:
        if section and section.get(k) is not None:
            out[k] = float(section[k])
    return out


def _read_json(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        return None


def _series(case_dir: Path, name: str, fname: str, column: int = 1):
    """The function object's series over all its start folders (a resumed run), sorted by time."""
    ts, vs = [], []
    for f in sorted((case_dir / "postProcessing" / name).glob(f"*/{fname}")):
        try:
            t, v = read_dat(f, column)
        except (ValueError, IndexError) as exc:
            raise StabilityError(f"{f}: not a {fname} file of OpenFOAM v1912 ({exc})") from None
        ts.append(t)
        vs.append(v)
    if not ts:
        return np.array([]), np.array([])
    t, v = np.concatenate(ts), np.concatenate(vs)
    o = np.argsort(t, kind="stable")
    return t[o], v[o]


def _is_diverged(reason: str) -> bool:
    r = reason.lower()
    return any(m.lower() in r for m in DIVERGED_MARKS)


def case_record(case_dir: str | Path, thr: dict | None = None, results_dir: str | Path | None = None) -> dict:
    """One row of the summary for the run folder ``case_dir`` (see the module docstring).

    ``results_dir`` (default: ``case_dir``/../../<case>) holds the dns stage's bridge.csv.
    """
    thr = thresholds() if thr is None else thr
    case_dir = Path(case_dir)
    scene = _read_json(case_dir / "case.json") or {}
    t_ref = (scene.get("solver") or {}).get("t_ref") or 1.0
    rec = {c: np.nan for c in COLUMNS}
    rec.update({"case": case_dir.name, "run_dir": str(case_dir), "reason": "", "stop": ""})
    for k in SCENE_COLUMNS:
        if k in scene:
            rec[k] = scene[k]
    init = _read_json(case_dir / "init.json") or {}
    rec["cells"] = init.get("cells", np.nan)
    st = _read_json(case_dir / "run_status.json")
    if st is None:
        intr = _read_json(case_dir / INTERRUPTED_RECORD)
        if intr is not None:   # no result yet: resumed by the same command
            rec.update(status="failed", t_reached_plus=intr.get("t_reached_plus", np.nan),
                       reason=f"interrupted, no result yet: {intr.get('reason', '')}")
        else:
            rec.update(status="failed", reason="no run_status.json (the run did not start)")
        return rec
    reason = str(st.get("reason", ""))
    rec["stop"] = st.get("stop") or ""
    rec["t_reached_plus"] = st.get("t_reached_plus", np.nan)
    # the solver log: Courant numbers, time steps, alpha bounds, CPU time
    logf = case_dir / "log.interFoam"
    text = logf.read_text(errors="replace") if logf.exists() else ""
    deltaT0 = (scene.get("solver") or {}).get("deltaT")
    log = parse_log(text, deltaT0=deltaT0)
    if len(log):
        rec["n_steps"] = int(len(log))
        rec["co_max"] = float(np.nanmax(log["co_max_new"].to_numpy(float))) if log["co_max_new"].notna().any() else np.nan
        rec["alpha_co_max"] = (float(np.nanmax(log["alpha_co_max_new"].to_numpy(float)))
                               if log["alpha_co_max_new"].notna().any() else np.nan)
        rec["dt_min_plus"] = float(log["deltaT"].min() / t_ref)
        rec["dt_max_plus"] = float(log["deltaT"].max() / t_ref)
        if any(np.isnan(log[c].to_numpy(float)).any() for c in ("co_max", "alpha_co_max")):
            reason = reason or "NaN Courant number in the log"
    bounds = alpha_extremes(text)   # the monitor's reader (NaN stays NaN)
    if bounds:
        rec["alpha_min"], rec["alpha_max"] = bounds[1], bounds[2]
    rec["cpu_s"] = cpu_seconds(text)   # summed over the segments of a resumed run
    tu, umax = _series(case_dir, "wbUmax", "fieldMinMax.dat", column=4)
    over = np.nonzero(~(umax <= thr["u_stable_max"]))[0]
    if st.get("status") != "ok":
        rec["status"] = "diverged" if _is_diverged(reason) else "failed"
        rec["reason"] = reason
        if rec["status"] == "diverged":
            rec["blowup_t_plus"] = float(tu[over[0]] / t_ref) if len(over) else rec["t_reached_plus"]
        return rec
    # completed: check the thresholds
    tl, liq = _series(case_dir, "wbLiquid", "volFieldValue.dat")
    problems = []
    if not len(umax) or not len(liq):
        problems.append("no monitor output (postProcessing/wbUmax, wbLiquid)")
    if len(over):
        problems.append(f"max|U| {umax[over[0]]:.3g} > u_stable_max {thr['u_stable_max']:g} at t+ = {tu[over[0]] / t_ref:.4g}")
    drift = float(np.max(np.abs(liq / liq[0] - 1.0))) if len(liq) and liq[0] > 0 else np.nan
    if len(liq) and not (drift <= thr["liquid_drift_max"]):
        problems.append(f"liquid drift {drift:.3g} > liquid_drift_max {thr['liquid_drift_max']:g}")
    tol = thr["alpha_tol"]
    if bounds and not (rec["alpha_min"] >= -tol and rec["alpha_max"] <= 1.0 + tol):
        problems.append(f"alpha.water in [{rec['alpha_min']:.3g}, {rec['alpha_max']:.3g}], beyond tolerance {tol:g}")
    if problems:
        rec["status"] = "unstable"
        rec["reason"] = "; ".join(problems)
        rec["blowup_t_plus"] = float(tu[over[0]] / t_ref) if len(over) else np.nan
        return rec
    rec["status"] = "stable"
    rec["reason"] = reason
    rec["liquid_drift_rel"] = drift
    rec["umax_max"] = float(umax.max())
    rec["umax_end"] = float(umax[-1])
    res = Path(results_dir) if results_dir else case_dir.parent.parent / case_dir.name
    try:
        b = pd.read_csv(res / "bridge.csv")
        if len(b) and "V_b_plus" in b:
            rec["V_b_end_plus"] = float(b["V_b_plus"].iloc[-1])
            rec["V_b_t_plus"] = float(b["t_plus"].iloc[-1])
    except (FileNotFoundError, pd.errors.EmptyDataError):
        pass
    return rec


def summarise(dns_dirs: list[str | Path], thr: dict | None = None) -> pd.DataFrame:
    """The summary table of every run folder ``<dir>/work/<case>`` of ``dns_dirs``."""
    rows = []
    for d in dns_dirs:
        work = Path(d) / "work"
        cases = sorted(p for p in work.glob("*") if (p / "case.json").exists()) if work.is_dir() else []
        if not cases:
            raise StabilityError(f"stability.dns_dirs: {d} holds no DNS runs (expected {work}/<case>/case.json)")
        rows += [case_record(c, thr) for c in cases]
    df = pd.DataFrame(rows, columns=COLUMNS)
    return add_accuracy(df)


def add_accuracy(df: pd.DataFrame) -> pd.DataFrame:
    """``Vb_dev_rel``: V_b+ at the end relative to the stable run with the smallest dt+ of the
    same group (GROUP_KEYS: same scene but dt): the time-step error, not a stability measure."""
    df = df.copy()
    df["Vb_dev_rel"] = np.nan
    key = df.assign(adaptive=df["max_co"].fillna(0) > 0)
    for _, g in key.groupby(GROUP_KEYS, dropna=False):
        ok = g[(g["status"] == "stable") & g["V_b_end_plus"].notna()].sort_values("dt")
        ok = ok[np.isclose(ok["V_b_t_plus"], ok["V_b_t_plus"].max())]  # compared at one time
        if len(ok):
            df.loc[ok.index, "Vb_dev_rel"] = ok["V_b_end_plus"] / ok["V_b_end_plus"].iloc[0] - 1.0
    return df


def stability_map(summary: pd.DataFrame, reference_dt: float = DEFAULTS["reference_dt"]) -> pd.DataFrame:
    """Per group (GROUP_KEYS): dt+ tested, the largest dt+ up to which all are stable
    (``dt_stable_max``, NaN if the smallest is not), the smallest dt+ that is not
    (``dt_first_not_stable``), the status at ``reference_dt`` and the V_b+ spread over the
    stable ladder relative to its smallest dt+ (``Vb_spread_rel``: accuracy, not stability)."""
    df = summary.copy()
    df["adaptive"] = df["max_co"].fillna(0) > 0
    out = []
    for key, g in df.groupby(GROUP_KEYS, dropna=False, sort=True):
        g = g.sort_values("dt")
        ok = (g["status"] == "stable").to_numpy()
        dts = g["dt"].to_numpy(float)
        first_bad = int(np.argmin(ok)) if not ok.all() else len(ok)
        ref = g[np.isclose(g["dt"], reference_dt)]
        vb = g.loc[g["status"] == "stable", "V_b_end_plus"].to_numpy(float)
        row = dict(zip(GROUP_KEYS, key))
        row.update({
            "n_cases": len(g), "dt_tested": " ".join(f"{v:g}" for v in dts),
            "statuses": " ".join(g["status"]),
            "dt_stable_max": float(dts[first_bad - 1]) if first_bad > 0 else np.nan,
            "dt_first_not_stable": float(dts[first_bad]) if first_bad < len(ok) else np.nan,
            "reference_status": ref["status"].iloc[0] if len(ref) else "",
            "Vb_spread_rel": (float((np.nanmax(vb) - np.nanmin(vb)) / vb[0]) if len(vb) > 1 and vb[0] > 0 else np.nan),
            "umax_max": float(g["umax_max"].max()) if g["umax_max"].notna().any() else np.nan,
            "liquid_drift_max": float(g["liquid_drift_rel"].max()) if g["liquid_drift_rel"].notna().any() else np.nan,
        })
        out.append(row)
    return pd.DataFrame(out)


def map_figure(smap: pd.DataFrame, path: str | Path, reference_dt: float = DEFAULTS["reference_dt"]) -> None:
    """Re x density ratio, one panel per (mesh type, film, adaptive): marker = stable (o) /
    not stable (x) at ``reference_dt``, annotated with the largest stable dt+ of the ladder."""
    from .io import pyplot, save_figure

    plt = pyplot()
    panels = list(smap.groupby(["mesh_type", "h1", "adaptive"], sort=True))
    n = max(len(panels), 1)
    ncol = min(3, n)
    nrow = math.ceil(n / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.4 * ncol, 3.6 * nrow + 0.4), squeeze=False)
    for ax in axes.flat[len(panels):]:
        ax.axis("off")
    for ax, ((mesh, h, adaptive), g) in zip(axes.flat, panels):
        for _, r in g.iterrows():
            st = r["reference_status"] or ("stable" if r["statuses"].split()[0] == "stable" else "other")
            good = st == "stable"
            ax.scatter(r["Re"], r["rho_ratio"], marker="o" if good else "x", s=80,
                       c="tab:green" if good else "tab:red")
            if adaptive:
                label = "adaptive: " + r["statuses"].split()[0]
            elif math.isnan(r["dt_stable_max"]):
                label = "none stable (" + r["statuses"].split()[0] + ")"
            else:
                label = f"dt+ <= {r['dt_stable_max']:g}" + ("\n(all tested)" if math.isnan(r["dt_first_not_stable"]) else
                                                           f"\n(not: {r['dt_first_not_stable']:g})")
            ax.annotate(label, (r["Re"], r["rho_ratio"]), textcoords="offset points", xytext=(6, 4), fontsize=7)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(1e-3, 1e5)
        ax.set_ylim(5, 2000)
        ax.set_xlabel("Re")
        ax.set_ylabel("rho_l / rho_g")
        ax.set_title(f"{mesh}, h+ = {h:g}{', max_co' if adaptive else ''}", fontsize=9)
    fig.suptitle(f"marker: o stable / x not stable at dt+ = {reference_dt:g} (or the only dt+); "
                 "label: largest dt+ with every smaller one stable", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
