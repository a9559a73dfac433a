"""The convergence stage: run time against error of the DNS + closures chain.

One reference scene is run at several grid levels (dx/h1), and at one level with further time
steps. The levels' time step is one dt+ (``dt_exponent`` 0) or refined with the mesh,
dt+ proportional to (dx/h1)^dt_exponent (1: a constant Courant number; 2: a constant viscous
number nu dt/dx^2), so that the extrapolated value is that of dx -> 0 and dt -> 0 together.
Per quantity (V_b+ at given t+, interpolated in bridge.csv; the fitted
phi_m1, phi_m2 of the filling model 4.6-4.7 and the stage-I volume V_b0+ = V_b+(t+ = 1) of
case_fits.csv, sec. 4.4.1) the three finest grid levels give a Richardson extrapolation

    f(h) = f0 + C h^p,

with the observed order p solved from the three values (any level ratios). When p is not
defined (non-monotone sequence) or lies outside ``order_range``, f0 comes from the two finest
levels with the stated ``fallback_order`` and the quantity is flagged. Each setting's error is
``|f - f0| / |f0|`` against the grid-extrapolated value (along the levels' dt(dx)); the
time-step variants are measured against the same value, and, if there are two or more of them
beside the level with the same dx, a Richardson extrapolation in dt gives their own order
(a diagnostic of the temporal error at that level's dt).

Cost of a setting = the CPU seconds of its interFoam run (the last ``ExecutionTime`` of each run
segment of log.interFoam, summed over restarts; with ``cost_t_end`` only up to that t+, so that
runs that went further are costed over the same window), beside its cells and wall time.

The Pareto table lists every setting with its cost and its largest error over the quantities;
non-dominated settings are flagged; the recommended setting is the cheapest whose largest error
is at most ``tolerance`` (recommended.json also lists the cheapest at 1, 2, 5 and 10%:
``by_tolerance``). ``dns.resolution.from`` reads that file as the DNS stage's default dx/h, dt. The thesis's setup (uniform mesh, dx/h 0.1, dt+ 5e-3, t+ 100) is
costed from a short run (CPU s per step after ``skip_steps`` start-up steps, times the steps of
its t_end) and given the error of the model E(h) = |C| h^p at its dx/h (the graded mesh at the
same film resolution; ``grading_check`` compares graded and uniform V_b(t) over a short window).
Speed-up at equal error = the thesis setup's CPU s per simulated t+ / that of the cheapest measured
setting whose error is at most the thesis setup's; if none reaches it, ours is our graded mesh at
the thesis's dx/h at the levels' dt there (dt(dx) above), its CPU s per step measured on a short run
(``thesis.graded_case``) or, without one, extrapolated with a power law cost(h) = A h^-q fitted to
the grid levels (flagged).
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .dns.foam import solver_steps
from .schema_defaults import stage_defaults

#: quantities this stage knows; V_b is evaluated at each of ``times``
QUANTITIES = ("V_b", "phi_m1", "phi_m2", "V_b0")
#: the case_fits.csv column of each fitted quantity (wetbridge.fitting.case_row)
FIT_COLUMNS = {"phi_m1": "phi_m1", "phi_m2": "phi_m2", "V_b0": "V_b0_plus"}

DEFAULTS = stage_defaults("convergence")


class ConvergenceError(ValueError):
    """Input this stage cannot use (names the case, file or key)."""


def settings_with_defaults(section: dict | None) -> dict:
    """``section`` over :data:`DEFAULTS` (the schema's defaults, for calls outside the workflow);
    the nested blocks (thesis, grading_check) are merged key by key."""
    s = dict(section or {})
    merged = {k: ({**v, **(s.get(k) or {})} if isinstance(v, dict) else s.get(k, v)) for k, v in DEFAULTS.items()}
    return json.loads(json.dumps({**s, **merged}))


# --------------------------------------------------------------------------- config checks
def dt_coefficient(scene: dict, exponent: float) -> float:
    """dt+ / (dx_over_h)^exponent of a scene: the same at every grid level (``dt_exponent``)."""
    return float(scene["dt"]) / float(scene["dx_over_h"]) ** exponent


def level_dt(levels: list[dict], exponent: float, dx_over_h: float) -> float:
    """The levels' time step at ``dx_over_h``: dt+ = k (dx/h1)^exponent, k from the finest level."""
    finest = min(levels, key=lambda sc: float(sc["dx_over_h"]))
    return dt_coefficient(finest, exponent) * float(dx_over_h) ** exponent


def check_config(section: dict) -> list[str]:
    """Cross-key checks of config['convergence'] (the schema checks types and ranges)."""
    s = settings_with_defaults(section)
    if not s["enabled"]:
        return []
    p = []
    levels, dts = list(s["levels"]), list(s["dt_variants"])
    if len(levels) < 3:
        p.append(f"convergence.levels: Richardson extrapolation needs at least 3 grid levels (DNS case names), got {len(levels)}: {levels}")
    for key, names in (("levels", levels), ("dt_variants", dts)):
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            p.append(f"convergence.{key}: case(s) {dup} listed twice")
    both = sorted(set(levels) & set(dts))
    if both:
        p.append(f"convergence.dt_variants: case(s) {both} are also grid levels; a case is one or the other")
    lo, hi = s["order_range"]
    if not 0 < lo < hi:
        p.append(f"convergence.order_range: must be [low, high] with 0 < low < high, got {s['order_range']}")
    if not s["quantities"]:
        p.append(f"convergence.quantities: empty; allowed: a subset of {list(QUANTITIES)}")
    if "V_b" in s["quantities"] and not s["times"]:
        p.append("convergence.times: quantity V_b needs at least one t+ (e.g. [1.0, 10.0, 20.0])")
    th = s["thesis"].get("case")
    if th is not None and th in set(levels) | set(dts):
        p.append(f"convergence.thesis.case: {th!r} is also a grid level or dt variant; the thesis setup is a separate (short) run")
    gc = s["thesis"].get("graded_case")
    if gc is not None and (th is None or gc == th):
        p.append(f"convergence.thesis.graded_case: {gc!r} needs thesis.case set to another (the thesis setup's) short run")
    g = s["grading_check"]
    if (g.get("graded") is None) != (g.get("uniform") is None):
        p.append("convergence.grading_check: give both graded and uniform (case names), or neither")
    return p


def check_cases(section: dict, scenes: dict) -> list[str]:
    """Checks against the DNS scenes (name -> dict of scene keys, e.g. ``Scene.to_dict()``):
    every named case exists; the grid levels differ in dx_over_h only (and in neck_cells, when
    neck_cells x dx_over_h is the same at every level: the neck refinement scaled with the mesh)
    and in dt as dt+ = k (dx_over_h)^dt_exponent with one k (one dt for ``dt_exponent`` 0); each
    dt variant has the dx_over_h and neck_cells of a level and another dt than that level;
    every time lies within the t_end of three levels and of every dt variant."""
    s = settings_with_defaults(section)
    p = []
    known = sorted(scenes)
    named = [("levels", n) for n in s["levels"]] + [("dt_variants", n) for n in s["dt_variants"]]
    for k in ("case", "graded_case"):
        if s["thesis"].get(k):
            named.append((f"thesis.{k}", s["thesis"][k]))
    for k in ("graded", "uniform"):
        if s["grading_check"].get(k):
            named.append((f"grading_check.{k}", s["grading_check"][k]))
    for key, n in named:
        if n not in scenes:
            p.append(f"convergence.{key}: {n!r} is not a DNS case of this study; DNS cases: {known}")
    if p:
        return p
    # neck_cells may differ between levels when it scales as 1/dx_over_h (the neck wall cell a fixed
    # fraction of dx: every cell of the mesh refined by the same ratio), checked below
    ignore = {"name", "dx_over_h", "dt", "t_end", "write_interval", "sample_interval", "neck_cells"}
    th, gc = s["thesis"].get("case"), s["thesis"].get("graded_case")
    if th and gc:
        if scenes[gc]["dx_over_h"] != scenes[th]["dx_over_h"]:
            p.append(f"convergence.thesis.graded_case: {gc!r} has dx_over_h {scenes[gc]['dx_over_h']}, the thesis setup {th!r} "
                     f"{scenes[th]['dx_over_h']}; it is our mesh at the thesis's film resolution")
        if scenes[gc].get("mesh_grading", "graded") != "graded":
            p.append(f"convergence.thesis.graded_case: {gc!r} has mesh_grading {scenes[gc].get('mesh_grading')!r}; allowed: graded")
    levels = [scenes[n] for n in s["levels"]]
    if levels:
        ref = levels[0]
        for n, sc in zip(s["levels"], levels):
            diff = sorted(k for k in ref if k not in ignore and sc.get(k) != ref.get(k))
            if diff:
                p.append(f"convergence.levels: {n!r} differs from {s['levels'][0]!r} in {diff}; the levels may differ in dx_over_h only (and neck_cells scaled with it)")
        dxs = [sc["dx_over_h"] for sc in levels]
        if len(set(dxs)) != len(dxs):
            p.append(f"convergence.levels: two levels have the same dx_over_h ({dxs})")
        # the levels' time step: one dt (dt_exponent 0) or dt+ = k (dx_over_h)^dt_exponent with one k
        e = float(s["dt_exponent"])
        ks = [dt_coefficient(sc, e) for sc in levels]
        if max(ks) - min(ks) > 1e-6 * max(ks):
            got = ", ".join(f"{n}: {sc.get('dt')}" for n, sc in zip(s["levels"], levels))
            if e == 0:
                p.append(f"convergence.levels: the levels share one dt (dt_exponent 0), got {got}")
            else:
                want = ", ".join(f"{n}: {ks[0] * float(sc['dx_over_h']) ** e:.10g}" for n, sc in zip(s["levels"], levels))
                p.append(f"convergence.levels: dt / dx_over_h^{e:g} (dt_exponent {e:g}) must be the same at every level, "
                         f"got dt {got}; from {s['levels'][0]!r}: {want}")
        # a systematic refinement: neck wall cell / dx = neck_film / (neck_cells dx_over_h) the same
        # at every level (or the refinement off at every level)
        prods = [float(sc.get("neck_cells") or 0.0) * sc["dx_over_h"] for sc in levels]
        if any(prods) and (min(prods) == 0 or max(prods) - min(prods) > 1e-6 * max(prods)):
            got = ", ".join(f"{n}: {sc.get('neck_cells', 0)} x {sc['dx_over_h']}" for n, sc in zip(s["levels"], levels))
            p.append(f"convergence.levels: neck_cells x dx_over_h must be the same at every level (the neck wall cell a fixed "
                     f"fraction of dx, so that every cell is refined by the same ratio), got {got}")
        level_by_dx = {sc["dx_over_h"]: sc for sc in levels}   # the level a dt variant belongs to
        for n in s["dt_variants"]:
            sc = scenes[n]
            own = level_by_dx.get(sc["dx_over_h"])
            if own is None:
                p.append(f"convergence.dt_variants: {n!r} has dx_over_h {sc['dx_over_h']}, not that of a level ({dxs})")
            else:
                if sc.get("neck_cells", 0) != own.get("neck_cells", 0):
                    p.append(f"convergence.dt_variants: {n!r} has neck_cells {sc.get('neck_cells', 0)}, the level with its dx_over_h "
                             f"{own.get('neck_cells', 0)}; a dt variant differs from that level in dt only")
                if sc.get("dt") == own.get("dt"):
                    p.append(f"convergence.dt_variants: {n!r} has the dt {sc.get('dt')} of the level with its dx_over_h; a dt variant needs another dt")
            diff = sorted(k for k in ref if k not in ignore and sc.get(k) != ref.get(k))
            if diff:
                p.append(f"convergence.dt_variants: {n!r} differs from the levels in {diff}")
        if "V_b" in s["quantities"]:
            # a level may stop before a time (a fine level costed over a shorter window) as long as
            # three levels reach it; a dt variant compares at every time
            for t in s["times"]:
                reach = [n for n in s["levels"] if scenes[n]["t_end"] + 1e-9 >= t]
                if len(reach) < 3:
                    p.append(f"convergence.times: t+ {t:g} is reached (t_end) by {len(reach)} grid level(s) {reach}; "
                             "Richardson extrapolation needs 3")
            for n in s["dt_variants"]:
                late = [t for t in s["times"] if t > scenes[n]["t_end"] + 1e-9]
                if late:
                    p.append(f"convergence.times: t+ {late} beyond t_end {scenes[n]['t_end']} of dt variant {n!r}")
    return p


# --------------------------------------------------------------------------- Richardson
@dataclass
class Richardson:
    """f(h) = f0 + C h^p from the levels ``h`` (coarse to fine) and values ``f``."""
    f0: float
    p: float            # order used (observed, or the fallback)
    C: float
    p_observed: float   # nan when the sequence gives none
    flag: str           # ok | order_out_of_range | oscillatory | no_order | converged | missing
    note: str
    h: tuple
    f: tuple

    def error_model(self, h: float) -> float:
        """Relative error |C| h^p / |f0| of the model at ``h``."""
        if not (math.isfinite(self.C) and math.isfinite(self.f0)) or self.f0 == 0:
            return float("nan")
        return abs(self.C) * h**self.p / abs(self.f0)


def _ratio(p, h1, h2, h3):
    return (h1**p - h2**p) / (h2**p - h3**p)


def observed_order(h, f, p_max: float = 20.0) -> float:
    """Order p with (f1 - f2)/(f2 - f3) = (h1^p - h2^p)/(h2^p - h3^p), h1 > h2 > h3; nan if the
    differences change sign (non-monotone) or p would exceed ``p_max`` or fall below 0.01."""
    from scipy.optimize import brentq

    (h1, h2, h3), (f1, f2, f3) = h, f
    if not h1 > h2 > h3 > 0:
        raise ValueError(f"levels must be strictly decreasing and positive, got {h}")
    d12, d23 = f1 - f2, f2 - f3
    if d23 == 0 or d12 == 0 or (d12 > 0) != (d23 > 0):
        return float("nan")
    R = d12 / d23
    lo, hi = 0.01, p_max
    g_lo, g_hi = _ratio(lo, h1, h2, h3) - R, _ratio(hi, h1, h2, h3) - R
    if g_lo * g_hi > 0:
        return float("nan")
    return float(brentq(lambda p: _ratio(p, h1, h2, h3) - R, lo, hi, xtol=1e-12))


def richardson(h, f, order_range=(0.5, 4.0), fallback_order: float = 1.0, rtol_converged: float = 1e-12) -> Richardson:
    """Richardson extrapolation from the three finest of the levels ``h`` (values ``f``).

    Levels with a non-finite value are left out first; fewer than three finite values give
    flag ``missing`` (f0 nan). The observed order from the three finest is used when it lies
    within ``order_range``; otherwise f0 = f3 + (f3 - f2)/((h2/h3)^p - 1) with ``fallback_order``.
    """
    pairs = sorted(((float(a), float(b)) for a, b in zip(h, f) if math.isfinite(b)), key=lambda x: -x[0])
    if len(pairs) < 3:
        return Richardson(float("nan"), float("nan"), float("nan"), float("nan"), "missing",
                          f"{len(pairs)} level(s) with a value; Richardson needs 3", tuple(a for a, _ in pairs),
                          tuple(b for _, b in pairs))
    (h1, f1), (h2, f2), (h3, f3) = pairs[-3:]
    hs, fs = (h1, h2, h3), (f1, f2, f3)
    scale = max(abs(f1), abs(f2), abs(f3), 1e-300)
    if abs(f1 - f2) <= rtol_converged * scale and abs(f2 - f3) <= rtol_converged * scale:
        return Richardson(f3, float("nan"), 0.0, float("nan"), "converged", "the three finest levels agree", hs, fs)
    p_obs = observed_order(hs, fs)
    lo, hi = order_range
    if math.isfinite(p_obs) and lo <= p_obs <= hi:
        p, flag, note = p_obs, "ok", f"observed order {p_obs:.3g}"
    else:
        p = float(fallback_order)
        fb = f"fallback p = {p:g} from the two finest levels (not in the asymptotic range: the error is an estimate under that assumption)"
        if math.isfinite(p_obs):
            flag, note = "order_out_of_range", f"observed order {p_obs:.3g} outside {list(order_range)}: {fb}"
        elif (f1 - f2) * (f2 - f3) < 0:
            flag, note = "oscillatory", f"changes {f1 - f2:.3g}, {f2 - f3:.3g} between the levels change sign: {fb}"
        else:
            flag, note = "no_order", (f"changes {f1 - f2:.3g}, {f2 - f3:.3g} between the levels do not shrink as h^p with p > 0 "
                                      f"for these level ratios: {fb}")
    C = (f2 - f3) / (h2**p - h3**p)
    f0 = f3 - C * h3**p
    return Richardson(float(f0), float(p), float(C), float(p_obs), flag, note, hs, fs)


# --------------------------------------------------------------------------- inputs
def run_cost(case_work: str | Path, t_plus_until: float | None = None) -> dict:
    """CPU seconds (ExecutionTime, summed over run segments), steps, cells and wall time of a case.

    ``t_plus_until``: cost of the run up to this t+ only (the last step at or before it; a run
    that went further is costed as if it had stopped there). t+ = time / t_ref of case.json."""
    d = Path(case_work)
    log = d / "log.interFoam"
    if not log.exists():
        raise ConvergenceError(f"{log}: no interFoam log (the run did not start)")
    segs = solver_steps(log.read_text(errors="replace"))
    t_ref = 1.0
    if (d / "case.json").exists():
        t_ref = float(json.loads((d / "case.json").read_text()).get("solver", {}).get("t_ref", 1.0))
    if t_plus_until is not None:
        t_max = t_plus_until * t_ref * (1 + 1e-9)
        segs = [[st for st in seg if st[0] <= t_max] for seg in segs]
        segs = [seg for seg in segs if seg]
    cpu = sum(s[-1][1] for s in segs)
    clock = sum(s[-1][2] for s in segs)
    steps = sum(len(s) for s in segs)
    out = {"cpu_s": cpu, "clock_s": clock, "steps": steps, "segments": len(segs),
           "t_reached": segs[-1][-1][0] / t_ref if segs else float("nan")}
    init = d / "init.json"
    out["cells"] = int(json.loads(init.read_text())["cells"]) if init.exists() else None
    st = d / "run_status.json"
    if st.exists():
        status = json.loads(st.read_text())
        out.update(run_status=status.get("status"), run_reason=status.get("reason", ""), wall_s=status.get("wall_time_s"))
    return out


def step_cost(case_work: str | Path, skip_steps: int = 5) -> dict:
    """CPU s per time step of a (short) run: (ExecutionTime at the last step - at step
    ``skip_steps``) / the steps between, in the last run segment (start-up excluded)."""
    log = Path(case_work) / "log.interFoam"
    if not log.exists():
        raise ConvergenceError(f"{log}: no interFoam log (the run did not start)")
    segs = solver_steps(log.read_text(errors="replace"))
    if not segs or len(segs[-1]) < skip_steps + 2:
        n = len(segs[-1]) if segs else 0
        raise ConvergenceError(f"{log}: {n} time steps; the cost per step needs more than skip_steps + 1 = {skip_steps + 1}")
    s = segs[-1]
    n = len(s) - 1 - skip_steps
    per = (s[-1][1] - s[skip_steps][1]) / n
    return {"cpu_per_step_s": per, "measured_steps": n, "startup_cpu_s": s[skip_steps][1] - skip_steps * per,
            "steps_run": len(s)}


def value_at(frame: pd.DataFrame, t: float, column: str = "V_b_plus") -> float:
    """``column`` at t+ = ``t`` by linear interpolation; nan if the series does not reach t. A
    series whose last sample lies less than one sample spacing before t (a run to t_end = t whose
    dt does not divide the sample interval samples every whole number of steps, so its last
    sample falls short of t_end) gives the line through its last two samples at t."""
    if frame.empty:
        return float("nan")
    tt = frame["t_plus"].to_numpy(float)
    yy = frame[column].to_numpy(float)
    ok = np.isfinite(tt) & np.isfinite(yy)
    tt, yy = tt[ok], yy[ok]
    if tt.size == 0 or t < tt[0] - 1e-9:
        return float("nan")
    if t > tt[-1] + 1e-9:
        if tt.size < 2 or t - tt[-1] >= tt[-1] - tt[-2]:
            return float("nan")
        return float(yy[-1] + (yy[-1] - yy[-2]) * (t - tt[-1]) / (tt[-1] - tt[-2]))
    return float(np.interp(t, tt, yy))


def quantity_names(settings: dict) -> list[str]:
    out = []
    for q in settings["quantities"]:
        if q == "V_b":
            out += [f"V_b(t+={t:g})" for t in settings["times"]]
        else:
            out.append(q)
    return out


def case_values(name: str, frame: pd.DataFrame, fits: pd.DataFrame, settings: dict) -> dict:
    """The quantities of one case (nan where the series or the fit has none, or where phi_m was
    fitted over a window ending before the last of ``times``)."""
    vals = {}
    for q in settings["quantities"]:
        if q == "V_b":
            for t in settings["times"]:
                vals[f"V_b(t+={t:g})"] = value_at(frame, t)
        else:
            row = fits[fits["case"] == name]
            ok = not row.empty and row["status"].iloc[0] == "fitted" and FIT_COLUMNS[q] in row
            if ok and q != "V_b0" and "t_last" in row and settings["times"]:
                # phi_m fitted over a shorter window (a run cut early) does not compare
                ok = float(row["t_last"].iloc[0]) >= 0.95 * max(settings["times"])
            vals[q] = float(row[FIT_COLUMNS[q]].iloc[0]) if ok else float("nan")
    return vals


# --------------------------------------------------------------------------- tables
def pareto_flags(cost, error) -> list[bool]:
    """True for the non-dominated points (no other point at most as costly and at most as wrong,
    and better in one); a point without a finite error (a quantity missing) is never on the front."""
    cost = np.asarray(cost, float)
    err = np.where(np.isfinite(np.asarray(error, float)), np.asarray(error, float), np.inf)
    out = []
    for i in range(len(cost)):
        dom = (cost <= cost[i]) & (err <= err[i]) & ((cost < cost[i]) | (err < err[i]))
        out.append(bool(np.isfinite(err[i]) and not dom.any()))
    return out


def recommend(table: pd.DataFrame, tolerance: float, cost: str = "cpu_s", error: str = "max_rel_error"):
    """Index of the cheapest row whose ``error`` is at most ``tolerance`` (None if none is)."""
    ok = table[np.isfinite(table[error].astype(float)) & (table[error] <= tolerance)]
    if ok.empty:
        return None
    return ok[cost].astype(float).idxmin()


def cost_model(h, cost):
    """cost(h) = A h^-q, least squares in log-log; returns (A, q)."""
    h, cost = np.asarray(h, float), np.asarray(cost, float)
    slope, intercept = np.polyfit(np.log(h), np.log(cost), 1)
    return float(math.exp(intercept)), float(-slope)


def analyse(cases: dict, fits: pd.DataFrame, settings: dict) -> dict:
    """The study from the inputs of each case.

    ``cases``: name -> dict(scene=case.json dict, frame=bridge.csv DataFrame, cost=:func:`run_cost`
    dict; for the thesis case also step=:func:`step_cost` dict). Returns the convergence table,
    the Pareto table and the recommendation (dict for recommended.json).
    """
    s = settings_with_defaults(settings)
    qnames = quantity_names(s)
    lo_hi = tuple(s["order_range"])
    levels = sorted(s["levels"], key=lambda n: -float(cases[n]["scene"]["dx_over_h"]))
    settings_names = levels + list(s["dt_variants"])
    vals = {n: case_values(n, cases[n]["frame"], fits, s) for n in settings_names}
    h = [float(cases[n]["scene"]["dx_over_h"]) for n in levels]
    e_dt = float(s["dt_exponent"])
    level_dts = {n: float(cases[n]["scene"]["dt"]) for n in levels}
    dt_basis = (f"at the levels' dt+ {level_dts[levels[0]]:g}" if e_dt == 0 else
                f"along the levels' dt+ = k (dx/h1)^{e_dt:g}: " + ", ".join(f"{n} {v:.4g}" for n, v in level_dts.items()))

    rich = {q: richardson(h, [vals[n][q] for n in levels], lo_hi, s["fallback_order"]) for q in qnames}

    # time-step diagnostic: the dt variants plus the level with their dx
    dt_rich = {}
    by_dx = {}
    for n in s["dt_variants"]:
        by_dx.setdefault(float(cases[n]["scene"]["dx_over_h"]), []).append(n)
    for dx, names in by_dx.items():
        base = [n for n in levels if float(cases[n]["scene"]["dx_over_h"]) == dx]
        group = base + names
        if len(group) >= 3:
            dts = [float(cases[n]["scene"]["dt"]) for n in group]
            dt_rich[dx] = {q: richardson(dts, [vals[n][q] for n in group], lo_hi, s["fallback_order"]) for q in qnames}

    # the change to the next finer level (an estimate that assumes no order): |f(h) - f(h_finer)| / |f(h_finer)|
    change = {}
    for q in qnames:
        fin = [n for n in levels if math.isfinite(vals[n][q])]
        for a, b in zip(fin[:-1], fin[1:]):
            change[(a, q)] = abs(vals[a][q] - vals[b][q]) / abs(vals[b][q]) if vals[b][q] else float("nan")
    rows = []
    for n in settings_names:
        sc, c = cases[n]["scene"], cases[n]["cost"]
        for q in qnames:
            r = rich[q]
            v = vals[n][q]
            err = abs(v - r.f0) / abs(r.f0) if (math.isfinite(v) and math.isfinite(r.f0) and r.f0 != 0) else float("nan")
            dtr = dt_rich.get(float(sc["dx_over_h"]), {}).get(q)
            rows.append({
                "case": n, "role": "level" if n in levels else "dt_variant", "dx_over_h": float(sc["dx_over_h"]),
                "dt": float(sc["dt"]), "cells": c.get("cells"), "cpu_s": c["cpu_s"], "quantity": q, "value": v,
                "extrapolated": r.f0, "rel_error": err, "order": r.p, "order_observed": r.p_observed,
                "order_flag": r.flag, "richardson_levels": " ".join(f"{x:g}" for x in r.h),
                "rel_change_to_finer": change.get((n, q), float("nan")),
                "dt_extrapolated": dtr.f0 if dtr else float("nan"), "dt_order_observed": dtr.p_observed if dtr else float("nan"),
                "dt_order_flag": dtr.flag if dtr else "",
                "note": r.note + ("" if math.isfinite(v) else "; no value (series too short, or the case was not fitted)"),
            })
    conv = pd.DataFrame(rows)

    prow = []
    for n in settings_names:
        sc, c = cases[n]["scene"], cases[n]["cost"]
        sub = conv[conv["case"] == n].set_index("quantity")["rel_error"]
        errs = sub.to_numpy(float)
        worst = float(np.max(errs)) if np.all(np.isfinite(errs)) else float("inf")
        wq = sub.idxmax() if np.all(np.isfinite(errs)) else ", ".join(sub.index[~np.isfinite(errs)])
        row = {"case": n, "role": "level" if n in levels else "dt_variant", "dx_over_h": float(sc["dx_over_h"]),
               "dt": float(sc["dt"]), "mesh_grading": sc.get("mesh_grading", "graded"), "t_costed": c["t_reached"],
               "cells": c.get("cells"), "steps": c["steps"], "cpu_s": c["cpu_s"], "clock_s": c["clock_s"],
               "cpu_s_per_t_plus": c["cpu_s"] / c["t_reached"],
               "max_rel_error": worst, "worst_quantity": wq}
        row.update({f"err_{q}": float(sub[q]) for q in qnames})
        ch = conv[conv["case"] == n]["rel_change_to_finer"].to_numpy(float)
        row["max_rel_change_to_finer"] = float(np.max(ch)) if ch.size and np.all(np.isfinite(ch)) else float("nan")
        prow.append(row)
    pareto = pd.DataFrame(prow)
    pareto["pareto"] = pareto_flags(pareto["cpu_s"], pareto["max_rel_error"])
    pareto["within_tolerance"] = pareto["max_rel_error"] <= s["tolerance"]
    best = recommend(pareto, s["tolerance"])
    pareto["recommended"] = [i == best for i in pareto.index]

    rec = {"tolerance": s["tolerance"], "quantities": qnames, "levels_dt": level_dts, "dt_exponent": e_dt,
           "richardson": {q: {k: v for k, v in asdict(r).items()} for q, r in rich.items()},
           "order_range": list(lo_hi), "fallback_order": s["fallback_order"],
           "cost_basis": "CPU s = interFoam ExecutionTime (log.interFoam, summed over run segments)",
           "error_basis": "relative error |f - f0|/|f0| against the Richardson-extrapolated f0 of the three finest grid levels "
                          f"({dt_basis}); per setting the largest over the quantities"}
    flagged = {q: r.note for q, r in rich.items() if r.flag != "ok"}
    if flagged:
        rec["richardson_flags"] = flagged
    if dt_rich:
        rec["dt_study"] = {f"dx_over_h {dx:g}": {q: {"dt_extrapolated": r.f0, "order_observed": r.p_observed, "flag": r.flag,
                                                      "dt_levels": list(r.h), "note": r.note}
                                                  for q, r in d.items()} for dx, d in dt_rich.items()}
        # temporal error at the levels' dt: the level value against the dt-extrapolated one
        for dx, d in dt_rich.items():
            base = [n for n in levels if float(cases[n]["scene"]["dx_over_h"]) == dx]
            if base:
                rec["dt_study"][f"dx_over_h {dx:g}"]["temporal_error_at_levels_dt"] = {
                    q: (abs(vals[base[0]][q] - r.f0) / abs(r.f0) if math.isfinite(r.f0) and r.f0 else float("nan"))
                    for q, r in d.items()}
    # the same choice at other tolerances (what a looser or stricter study would recommend)
    rec["by_tolerance"] = {}
    for tol in sorted({0.01, 0.02, 0.05, 0.1, float(s["tolerance"])}):
        j = recommend(pareto, tol)
        rec["by_tolerance"][f"{tol:g}"] = None if j is None else {
            "case": pareto.loc[j, "case"], "dx_over_h": pareto.loc[j, "dx_over_h"], "dt": pareto.loc[j, "dt"],
            "cpu_s": pareto.loc[j, "cpu_s"], "t_costed": pareto.loc[j, "t_costed"], "max_rel_error": pareto.loc[j, "max_rel_error"]}
    if best is None:
        rec["setting"] = None
        rec["status"] = f"no setting reaches the tolerance {s['tolerance']:g}; finest: {levels[-1]}"
    else:
        b = pareto.loc[best]
        rec["setting"] = {"case": b["case"], "dx_over_h": b["dx_over_h"], "dt": b["dt"], "mesh_grading": b["mesh_grading"],
                          "cells": b["cells"], "cpu_s": b["cpu_s"], "t_costed": b["t_costed"],
                          "cpu_s_per_t_plus": b["cpu_s_per_t_plus"]}
        rec["errors"] = {q: b[f"err_{q}"] for q in qnames}
        rec["max_rel_error"] = b["max_rel_error"]
        # against Richardson values that rest on the fallback order (no observed order in range) the
        # error is an estimate under that order, and a coarse dt can land near them by cancellation
        rec["status"] = "ok" if not flagged else (
            f"within tolerance against Richardson values of which {sorted(flagged)} have no observed order in "
            f"{list(lo_hi)} (fallback order {s['fallback_order']:g} assumed): an estimate, not a measured error")

    # thesis setup and the speed-up
    th = s["thesis"].get("case")
    if th:
        rec["thesis"] = thesis_setup(cases[th], rich, s, levels, cases, pareto, best)
    g = s["grading_check"]
    if g.get("graded") and g.get("uniform"):
        rec["grading_check"] = grading_difference(cases[g["graded"]]["frame"], cases[g["uniform"]]["frame"],
                                                  g["graded"], g["uniform"])
    return {"convergence": conv, "pareto": pareto, "recommended": rec}


def thesis_setup(case: dict, rich: dict, s: dict, levels: list, cases: dict, pareto: pd.DataFrame, best) -> dict:
    """Cost (from a short run) and error (model at its dx/h) of the thesis's setup, and the
    speed-ups at equal error and at the tolerance.

    Costs compare per simulated t+ (CPU s / t+), i.e. over the same window: the thesis setup ran to
    t+ ``thesis.t_end``, our settings to their own t_end. ``speedup_equal_error`` = thesis CPU s per
    t+ / ours, for the cheapest measured setting whose largest error is at most the thesis setup's
    modelled error. If none reaches it, ours is our graded mesh at the thesis's dx/h: its CPU s per
    step measured on the short run ``thesis.graded_case`` (else extrapolated from the levels with a
    power law, flagged) at the levels' dt at that dx/h (:func:`level_dt`)."""
    sc, st = case["scene"], case["step"]
    t_end = float(s["thesis"]["t_end"])
    dt = float(sc["dt"])
    n_steps = int(round(t_end / dt))
    cost = st["cpu_per_step_s"] * n_steps
    thesis_per_t = cost / t_end
    dx = float(sc["dx_over_h"])
    errs = {q: r.error_model(dx) for q, r in rich.items()}
    finite = [v for v in errs.values() if math.isfinite(v)]
    err = max(finite) if finite and len(finite) == len(errs) else float("nan")
    out = {"case": sc["name"], "dx_over_h": dx, "dt": dt, "mesh_grading": sc.get("mesh_grading"), "t_end": t_end,
           "cells": case["cost"].get("cells"), "steps": n_steps, "cpu_per_step_s": st["cpu_per_step_s"],
           "measured_steps": st["measured_steps"], "cpu_s_extrapolated": cost, "cpu_s_per_t_plus": thesis_per_t,
           "cost_how": f"CPU s per step {st['cpu_per_step_s']:.4g} (ExecutionTime over {st['measured_steps']} measured steps after "
                       f"{s['thesis']['skip_steps']} start-up steps of a {st['steps_run']}-step run) x {n_steps} steps (t+ {t_end:g} / dt+ {dt:g})",
           "errors_model": errs, "max_rel_error_model": err,
           "error_how": f"E(h) = |C| h^p / |f0| of the grid levels' Richardson fit, at h = dx/h1 = {dx:g} (graded mesh at the same film "
                        "resolution; its temporal error at dt+ " f"{dt:g} is not included)"}
    flagged = sorted(q for q, r in rich.items() if r.flag != "ok")
    if flagged:
        out["error_model_flagged"] = (f"the Richardson fit of {flagged} has no usable observed order (fallback p): the thesis setup's "
                                      "error and so the speed-up at equal error rest on that assumed order")
    ok = pareto[np.isfinite(pareto["max_rel_error"]) & (pareto["max_rel_error"] <= err)] if math.isfinite(err) else pareto.iloc[0:0]
    if not ok.empty:
        j = ok["cpu_s"].idxmin()
        ours_per_t = float(pareto.loc[j, "cpu_s_per_t_plus"])
        out["speedup_equal_error"] = thesis_per_t / ours_per_t
        out["equal_error_setting"] = pareto.loc[j, "case"]
        out["our_cpu_s_per_t_plus"] = ours_per_t
        out["speedup_equal_error_how"] = (f"thesis CPU s per t+ {thesis_per_t:.4g} / that of {pareto.loc[j, 'case']} {ours_per_t:.4g} "
                                          f"(cheapest measured setting with max error {pareto.loc[j, 'max_rel_error']:.3g} <= the "
                                          f"thesis setup's {err:.3g})")
        out["speedup_equal_error_flag"] = "measured"
        out["speedup_own_windows"] = cost / float(pareto.loc[j, "cpu_s"])
        out["speedup_own_windows_how"] = (f"thesis CPU s to t+ {t_end:g} / {pareto.loc[j, 'case']}'s to t+ "
                                          f"{float(pareto.loc[j, 't_costed']):.3g}")
    else:
        lv = pareto[pareto["role"] == "level"]
        dt_ours = level_dt([cases[n]["scene"] for n in levels], float(s["dt_exponent"]), dx)
        gc = s["thesis"].get("graded_case")
        if gc:
            per_step = float(cases[gc]["step"]["cpu_per_step_s"])
            out["our_cells"] = cases[gc]["cost"].get("cells")
            how = (f"{gc}: our graded mesh at dx/h1 {dx:g}, CPU s per step {per_step:.4g} measured on a short run "
                   f"({cases[gc]['step']['measured_steps']} steps)")
            out["speedup_equal_error_flag"] = "per-step cost measured; error from the Richardson model"
        else:
            A, q = cost_model(lv["dx_over_h"], lv["cpu_s"] / lv["steps"])
            per_step = A * dx ** -q
            out["cost_model"] = {"A": A, "q": q}
            Ac, qc = cost_model(lv["dx_over_h"], lv["cells"].astype(float))
            out["our_cells"] = Ac * dx ** -qc
            how = f"CPU s per step at dx/h1 {dx:g} extrapolated from the levels with {A:.4g} (dx/h1)^-{q:.3g} = {per_step:.4g}"
            out["speedup_equal_error_flag"] = "extrapolated"
        ours_per_t = per_step / dt_ours
        out["our_cpu_s_per_t_plus"] = ours_per_t
        out["speedup_equal_error"] = thesis_per_t / ours_per_t
        out["equal_error_setting"] = f"graded at dx/h1 {dx:g}, dt+ {dt_ours:g} (the levels' dt at that dx/h1)"
        out["speedup_equal_error_how"] = (f"no measured setting reaches the thesis setup's error {err:.3g}; {how}, at the levels' "
                                          f"dt+ {dt_ours:g}: {ours_per_t:.4g} CPU s per t+ against the thesis's {thesis_per_t:.4g}")
        out["factors"] = {"per_step": st["cpu_per_step_s"] / per_step, "steps": dt_ours / dt,
                          "how": f"speed-up = (thesis CPU s per step / ours at dx/h1 {dx:g}: uniform vs graded mesh) x "
                                 f"(our dt+ {dt_ours:g} / the thesis's {dt:g})"}
    if best is not None:
        ours_per_t = float(pareto.loc[best, "cpu_s_per_t_plus"])
        out["speedup_at_tolerance"] = thesis_per_t / ours_per_t
        out["speedup_at_tolerance_how"] = f"thesis CPU s per t+ / that of the recommended {pareto.loc[best, 'case']}"
    return out


def grading_difference(graded: pd.DataFrame, uniform: pd.DataFrame, gname: str, uname: str) -> dict:
    """max |V_b,graded - V_b,uniform| / V_b,uniform over the common samples (t+ > 0)."""
    if graded.empty or uniform.empty:
        return {"graded": gname, "uniform": uname, "status": "missing series"}
    u = uniform[uniform["t_plus"] > 0]
    t = u["t_plus"].to_numpy(float)
    t = t[(t >= graded["t_plus"].min()) & (t <= graded["t_plus"].max())]
    if t.size == 0:
        return {"graded": gname, "uniform": uname, "status": "no common samples"}
    vg = np.interp(t, graded["t_plus"], graded["V_b_plus"])
    vu = np.interp(t, uniform["t_plus"], uniform["V_b_plus"])
    rel = np.abs(vg - vu) / np.abs(vu)
    i = int(np.argmax(rel))
    return {"graded": gname, "uniform": uname, "status": "ok", "t_plus_window": [float(t[0]), float(t[-1])],
            "max_rel_difference_V_b": float(rel[i]), "at_t_plus": float(t[i]), "final_rel_difference_V_b": float(rel[-1]),
            "n_samples": int(t.size)}


# --------------------------------------------------------------------------- figure and files
def plot_pareto(pareto: pd.DataFrame, rec: dict, path) -> None:
    """Largest error against cost per simulated t+ (CPU s / t+: the same basis for settings that
    ran to different t_end and for the thesis setup)."""
    from .io import pyplot, save_figure

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    fin = pareto[np.isfinite(pareto["max_rel_error"])]
    for role, mk in (("level", "o"), ("dt_variant", "s")):
        sub = fin[fin["role"] == role]
        ax.loglog(sub["cpu_s_per_t_plus"], sub["max_rel_error"], mk, mfc="none", color="k", label=f"{role.replace('_', ' ')} (dx/h1, dt+)")
    for _, r in fin.iterrows():
        ax.annotate(f"{r['dx_over_h']:g}, {r['dt']:g}", (r["cpu_s_per_t_plus"], r["max_rel_error"]), textcoords="offset points",
                    xytext=(4, 4), fontsize=7)
    par = fin[fin["pareto"]].sort_values("cpu_s_per_t_plus")
    ax.loglog(par["cpu_s_per_t_plus"], par["max_rel_error"], "-", color="tab:blue", lw=0.8, label="non-dominated")
    ax.axhline(rec["tolerance"], color="tab:red", ls="--", lw=0.8, label=f"tolerance {rec['tolerance']:g}")
    if rec.get("setting"):
        b = rec["setting"]
        ax.loglog([b["cpu_s_per_t_plus"]], [rec["max_rel_error"]], "*", color="tab:red", ms=13, label=f"recommended: {b['case']}")
    th = rec.get("thesis")
    if th and math.isfinite(th.get("max_rel_error_model", float("nan"))):
        ax.loglog([th["cpu_s_per_t_plus"]], [th["max_rel_error_model"]], "D", color="tab:green",
                  label="thesis setup (cost per step measured, error model)")
        if "our_cpu_s_per_t_plus" in th and th.get("speedup_equal_error_flag") != "measured":
            ax.loglog([th["our_cpu_s_per_t_plus"]], [th["max_rel_error_model"]], "D", mfc="none", color="tab:green",
                      label=f"ours at the thesis's dx/h1 ({th['speedup_equal_error_flag'].split(';')[0]})")
        ax.set_title(f"speed-up at equal error x{th['speedup_equal_error']:.3g}"
                     + ("; error model from a fallback order" if th.get("error_model_flagged") else ""), fontsize=9)
    ax.set_xlabel("cost per simulated t+ [CPU s, interFoam ExecutionTime]")
    ax.set_ylabel("max relative error over the quantities")
    ax.legend(fontsize=7)
    ax.grid(True, which="both", lw=0.3)
    save_figure(fig, path)


def output_files() -> list[str]:
    """Files of the stage (relative to <results>/convergence)."""
    return ["convergence.csv", "pareto.csv", "pareto.png", "recommended.json"]


def load_cases(settings: dict, dns_dir, work_dir) -> dict:
    """The per-case inputs of :func:`analyse` from <results>/dns/<case>/{case.json, bridge.csv}
    and <results>/dns/work/<case>/{log.interFoam, init.json, run_status.json}."""
    s = settings_with_defaults(settings)
    names = list(s["levels"]) + list(s["dt_variants"])
    extra = [s["thesis"].get("case"), s["thesis"].get("graded_case"), s["grading_check"].get("graded"),
             s["grading_check"].get("uniform")]
    out = {}
    for n in names + [x for x in extra if x]:
        if n in out:
            continue
        meta_p = Path(dns_dir) / n / "case.json"
        csv_p = Path(dns_dir) / n / "bridge.csv"
        for p in (meta_p, csv_p):
            if not p.exists():
                raise ConvergenceError(f"{p}: missing (case {n!r} of convergence)")
        frame = pd.read_csv(csv_p)
        if "t_plus" not in frame or "V_b_plus" not in frame:
            raise ConvergenceError(f"{csv_p}: needs the columns t_plus and V_b_plus, has {list(frame.columns)}")
        item = {"scene": json.loads(meta_p.read_text()), "frame": frame, "cost": run_cost(Path(work_dir) / n, s["cost_t_end"])}
        if n in (s["thesis"].get("case"), s["thesis"].get("graded_case")):
            item["step"] = step_cost(Path(work_dir) / n, int(s["thesis"]["skip_steps"]))
        out[n] = item
    return out


def run_study(settings: dict, dns_dir, work_dir, case_fits, outdir) -> dict:
    """Read the inputs, analyse, write convergence.csv, pareto.csv, pareto.png, recommended.json."""
    from .io import write_csv, write_json

    cases = load_cases(settings, dns_dir, work_dir)
    if case_fits is None:
        fits = pd.DataFrame(columns=["case", "status"])
    else:
        fits = pd.read_csv(case_fits)
        for col in ("case", "status"):
            if col not in fits:
                raise ConvergenceError(f"{case_fits}: lacks the column {col!r} (closures case_fits.csv format)")
    res = analyse(cases, fits, settings)
    out = Path(outdir)
    write_csv(out / "convergence.csv", res["convergence"])
    write_csv(out / "pareto.csv", res["pareto"])
    plot_pareto(res["pareto"], res["recommended"], out / "pareto.png")
    write_json(out / "recommended.json", finite_or_none(res["recommended"]))
    return res


def finite_or_none(obj):
    """A copy with NaN/inf floats as None (strict JSON)."""
    if isinstance(obj, dict):
        return {k: finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_or_none(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def summary_text(res: dict) -> str:
    """The tables and the recommendation as text (the rule's log)."""
    pd.set_option("display.width", 250)
    conv = res["convergence"][["case", "quantity", "value", "extrapolated", "rel_error", "order", "order_flag"]]
    par = res["pareto"].drop(columns=[c for c in res["pareto"] if c.startswith("err_")])
    rec = finite_or_none(res["recommended"])
    brief = {k: rec.get(k) for k in ("status", "setting", "max_rel_error", "tolerance", "by_tolerance", "richardson_flags",
                                      "grading_check")}
    if rec.get("thesis"):
        brief["thesis"] = {k: v for k, v in rec["thesis"].items() if k != "errors_model"}
    return "\n\n".join([conv.to_string(index=False), par.to_string(index=False), json.dumps(brief, indent=1)])
