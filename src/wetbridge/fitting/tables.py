"""Stage tables of the closures stage: the per-case table (case_fits.csv, one row per DNS case,
fitted or skipped with its reason; :func:`fit_cases`), the closure set fitted across the sweep
in the closure-file format (:func:`fit_closures`), the comparison with the thesis's published
constants (comparison.csv) and the collapse data (collapse.csv). Volumes over R_eff^3, lengths
over R2 (docs/physics.md §1, eq. 5.2).
"""
from __future__ import annotations

import datetime as _dt
import math

import numpy as np
import pandas as pd
import yaml
from scipy import stats

from .. import closures as cl
from .. import geometry
from ..filling import long_time_limit
from .case_fit import _A_BOUNDS, _PHI_BOUNDS, CaseFit, fit_case, fit_joint
from .collapse import CollapseFit, fit_collapse, fit_delta_phi
from .inputs import CaseData, CaseSkipped, FitError, FitInputError, fit_window, read_case
from .settings import CLOSURES, EQUATIONS, PUBLISHED_A, settings_with_defaults


def _geometric_volume(R1, h1, R2, h2, S):
    """Type II geometric volume over R_eff^3 (4.13, App. B; 5.2): NaN with the reason if it fails."""
    try:
        V = float(geometry.type2_volume(R1, h1, R2, h2, S))
    except ValueError as exc:
        return float("nan"), f"type II volume: {exc}"
    R_eff = 2.0 * R1 * R2 / (R1 + R2)
    return V / R_eff**3, ""


#: the thesis's fits of single DNS cases (Figs. 4.10, 4.11, 4.13, 5.8), data/published_figure_fits.yaml
FIGURE_FITS = yaml.safe_load((cl.PUBLISHED.parent / "published_figure_fits.yaml").read_text())


def figure_fit(R_r: float, h1: float, h2: float, S: float) -> dict | None:
    """The thesis figure whose fitted case has this scene (within 1e-9), or None."""
    for f in FIGURE_FITS:
        if all(abs(float(f[k]) - v) <= 1e-9 for k, v in (("R_r", R_r), ("h1", h1), ("h2", h2), ("S", S))):
            return f
    return None


def _fit_columns(fit: CaseFit, suffix: str = "") -> dict:
    """a, phi_m1, phi_m2 with their standard errors and 95 % intervals (case_fits.csv columns)."""
    row = {}
    for p in ("a", "phi_m1", "phi_m2"):
        row[f"{p}{suffix}"] = getattr(fit, p)
        row[f"{p}{suffix}_se"] = fit.se.get(p, float("nan"))
        lo, hi = fit.ci.get(p, (float("nan"), float("nan")))
        row[f"{p}{suffix}_lo"], row[f"{p}{suffix}_hi"] = float(lo), float(hi)
    return row


def case_row(case: CaseData, fit: CaseFit | None = None, reason: str = "", free: CaseFit | None = None) -> dict:
    """One row of case_fits.csv."""
    m = case.meta
    R1, R2, h1, h2, S = (float(m[k]) for k in ("R1", "R2", "h1", "h2", "S"))
    row = {
        "case": case.name, "status": "fitted" if fit is not None else "skipped", "reason": reason,
        "R1": R1, "R2": R2, "R_r": R1 / R2, "h1_plus": h1 / R2, "h2_plus": h2 / R2, "h0_plus": case.h0,
        "dh_plus": case.dh, "S_plus": case.S, "S_over_h0": case.S / case.h0,
        "Re": m.get("Re"), "rho_ratio": m.get("rho_ratio"), "mu_ratio": m.get("mu_ratio"), "dx_over_h": m.get("dx_over_h"),
        "dns_status": m.get("status"),
        # docs/physics.md §1 / eq. 5.2: lengths over R2, volumes (V_b0, L_p, V_bg) over R_eff^3 (= R^3 mono)
        "volume_scale": "R^3" if R1 == R2 else "R_eff^3",
    }
    fig = figure_fit(R1 / R2, h1 / R2, h2 / R2, S / R2)
    if fig is not None:  # the thesis's own fit of this scene
        row.update({"published_figure": fig["figure"], "phi_m1_published": float(fig["phi_m1"]),
                    "phi_m2_published": float(fig["phi_m2"]), "a_published_figure": float(fig["a"])})
    vbg, why = _geometric_volume(R1, h1, R2, h2, S)
    row["V_bg_plus"] = vbg
    if why:
        row["reason"] = "; ".join(x for x in (row["reason"], why) if x)
    if fit is None:
        return row
    row["a_mode"] = fit.a_mode
    row.update(_fit_columns(fit))
    row["ci_method"] = fit.ci_method
    at_bound = [f"{p} = {getattr(fit, p):.3g}" for p, (lo, hi) in (("phi_m1", _PHI_BOUNDS), ("phi_m2", _PHI_BOUNDS), ("a", _A_BOUNDS))
                if getattr(fit, p) <= lo * 1.001 or getattr(fit, p) >= hi * 0.999]
    if at_bound:
        row["reason"] = "; ".join(x for x in (row["reason"], f"fitted parameter at its bound: {', '.join(at_bound)}") if x)
    row.update({"V_b0_plus": fit.V_b0, "L_p1_0_plus": fit.L_p1_0, "L_p2_0_plus": fit.L_p2_0})
    try:
        row["V_b_inf_plus"] = float(long_time_limit(fit.L_p1_0, fit.L_p2_0, fit.V_b0, fit.a, fit.a, fit.phi_m1, fit.phi_m2)[2])
    except ValueError:
        row["V_b_inf_plus"] = float("nan")
    s = fit.series
    row.update({"t_first": float(s.t[0]), "t_last": float(s.t[-1]), "t_rupture": s.t_rupture if s.t_rupture is not None else float("nan"),
                "conservation_error": s.conservation_error})
    row.update(fit.quality)
    if free is not None:  # closures.a.compare_free: the same window with a free
        row.update(_fit_columns(free, "_free"))
        row.update({"r2_free": free.quality.get("r2"), "V_b0_plus_free": free.V_b0})
    return row


def fit_cases(cases: dict, settings: dict | None = None):
    """Fit every case of a sweep. ``cases``: name -> case directory (or :class:`CaseData`).

    Returns ``(table, fits, data)``: the rows of case_fits.csv as a DataFrame, the
    :class:`CaseFit` per fitted case and the :class:`CaseData` per readable case. Malformed
    input raises :class:`FitInputError` (unless ``skip_bad_cases``); failed or too-short runs
    are skipped and listed with their reason.
    """
    s = settings_with_defaults(settings)
    kind = s["kind"]
    rows, series, data = {}, {}, {}
    for name, src in cases.items():
        try:
            case = src if isinstance(src, CaseData) else read_case(src, name)
        except CaseSkipped as exc:
            rows[name] = {"case": name, "status": "skipped", "reason": exc.problem}
            continue
        except FitInputError as exc:
            if not s["skip_bad_cases"]:
                raise
            rows[name] = {"case": name, "status": "skipped", "reason": f"malformed input: {exc.problem}"}
            continue
        if (kind == "mono") != (abs(case.R_r - 1.0) <= 1e-9):
            # a case of the other kind is not part of this closure (e.g. the demo's mixed cases)
            need = "R1 = R2" if kind == "mono" else "R1 < R2"
            rows[name] = case_row(case, None, f"R1/R2 = {case.R_r:g}: not a {kind} case ({need}); not part of this {kind} closure")
            continue
        data[name] = case
        try:
            series[name] = fit_window(case, s["t_start"], s["t_end"], s["min_points"], s["rupture_cells"],
                                      s["max_conservation_error"], s["ic_window"])
        except CaseSkipped as exc:
            rows[name] = case_row(case, None, exc.problem)
        except FitInputError as exc:
            if not s["skip_bad_cases"]:
                raise
            rows[name] = case_row(case, None, f"malformed input: {exc.problem}")
    a_cfg = s["a"]
    a_pub = PUBLISHED_A[kind]
    keys = tuple(s["series"])
    boot = s["bootstrap"]
    fits = {}
    if series:
        if a_cfg["mode"] == "shared" and len(series) >= 1:
            joint, *_ = fit_joint(list(series.values()), a_pub, keys, boot["n"], boot["block"], boot["seed"])
            fits = {f.case: f for f in joint}
        else:
            a = "free" if a_cfg["mode"] == "free" else float(a_cfg["value"] if a_cfg.get("value") is not None else a_pub)
            for j, (name, ser) in enumerate(series.items()):
                fits[name] = fit_case(ser, a, a_pub, keys, boot["n"], boot["block"], boot["seed"] + j)
                if a_cfg["mode"] == "fixed":
                    fits[name].ci_method += f"; a fixed at {a:g}" + (" (published)" if a_cfg.get("value") is None else "")
    free = {}
    if a_cfg["mode"] == "fixed" and a_cfg.get("compare_free"):
        for j, (name, ser) in enumerate(series.items()):
            free[name] = fit_case(ser, "free", a_pub, keys, boot["n"], boot["block"], boot["seed"] + j)
    for name, f in fits.items():
        rows[name] = case_row(data[name], f, free=free.get(name))
    table = pd.DataFrame([rows[n] for n in cases])
    return table, fits, data


def _sweep_frame(table, y, kind):
    d = pd.DataFrame({"case": table["case"], "y": y, "h0": table["h0_plus"], "s": table["S_over_h0"],
                      "R_r": table["R_r"] if kind == "poly" else 1.0})
    return d


def fit_closures(table: pd.DataFrame, settings: dict | None = None):
    """Fit the closures of a sweep from the case table (case_fits.csv).

    Returns ``(closure, fits, comparison)``: a :class:`wetbridge.closures.Closure` in the
    closure-file format (with the fit provenance under ``fit``), the
    :class:`CollapseFit`/:class:`LinearFit` per closure, and the comparison table.
    """
    s = settings_with_defaults(settings)
    kind = s["kind"]
    pub = cl.published(kind)
    ok = table.loc[table["status"] == "fitted"].reset_index(drop=True)
    skipped = {r["case"]: r.get("reason", "") for _, r in table.loc[table["status"] != "fitted"].iterrows()}
    if ok.empty:
        raise FitError(f"no fitted DNS case in the sweep ({len(table)} cases; skipped: {skipped}): no closure can be fitted")
    rng = s["search"]
    fits = {}
    for name, (label, m0, n0, powers0) in CLOSURES[kind].items():
        cfg = dict((s.get("collapse") or {}).get(name) or {})
        m, n, powers = cfg.get("m", m0), cfg.get("n", n0), tuple(cfg.get("powers", powers0))
        if name == "stage1":
            y, p = ok["V_b0_plus"], dict(pub.stage1)
        elif name == "stage1_geometric":
            y, p = ok["V_b0_plus"] / ok["V_bg_plus"], dict(pub.stage1_geometric or {})
        else:
            part = {"phi_m": "particle1", "phi_m1": "particle1", "phi_m2": "particle2"}[name]
            y = 0.5 * (ok["phi_m1"] + ok["phi_m2"]) if name == "phi_m" else ok[name]
            mob = pub.mobility[part]
            p = {"m": mob["m"], "n": mob["n"], "c0": mob["coeff"], "c1": mob["coeff"] * mob["k"], "c2": 0.0}
        fits[name] = fit_collapse(_sweep_frame(ok, y, kind), name, label, m, n, powers, p, tuple(rng["m"]), tuple(rng["n"]),
                                  rng["step"], relative=name.startswith("phi_m"))
    if kind == "mono":
        d_pub = pub.mobility["particle1"]["dh_coeff"] - pub.mobility["particle2"]["dh_coeff"]
        fits["delta_phi"] = fit_delta_phi(pd.DataFrame({"case": ok["case"], "dh": ok["dh_plus"], "dphi": ok["phi_m1"] - ok["phi_m2"]}), d_pub)

    # a: the filling rate the mobilities belong to
    a_mode = s["a"]["mode"]
    if a_mode == "fixed":
        a_val = float(s["a"]["value"]) if s["a"].get("value") is not None else PUBLISHED_A[kind]
        a_status = "fixed: published value (closures.a.mode = fixed)" if s["a"].get("value") is None else f"fixed: configured value {a_val:g}"
        a_ci = None
    elif a_mode == "shared":
        a_val = float(ok["a"].iloc[0])
        a_status, a_ci = "fitted (joint fit, shared by all cases)", (float(ok["a_lo"].iloc[0]), float(ok["a_hi"].iloc[0]))
    else:
        a_val = float(np.median(ok["a"]))
        a_status = f"fitted per case (free); the closure carries the median of {len(ok)} cases"
        a_ci = (float(np.min(ok["a"])), float(np.max(ok["a"]))) if len(ok) > 1 else (float(ok["a_lo"].iloc[0]), float(ok["a_hi"].iloc[0]))

    def block(f: CollapseFit):
        return {"m": f.m, "n": f.n, "c0": f.coeffs["c0"], "c1": f.coeffs["c1"], "c2": f.coeffs["c2"]}

    unc, status, rms = {}, {}, {}

    def note_block(prefix, f: CollapseFit, keys=("m", "n", "c0", "c1", "c2")):
        for k in keys:
            status[f"{prefix}.{k}"] = f.status[k]
            if f.fitted(k) and np.all(np.isfinite(f.ci.get(k, (np.nan, np.nan)))):
                unc[f"{prefix}.{k}"] = [float(x) for x in f.ci[k]]
        rms[prefix] = f.rms_rel

    def mobility_block(f: CollapseFit, prefix, dh_coeff):
        c0, c1 = f.coeffs["c0"], f.coeffs["c1"]
        k = c1 / c0 if c0 != 0 else float("nan")
        status[f"{prefix}.coeff"] = f.status["c0"]
        status[f"{prefix}.m"], status[f"{prefix}.n"] = f.status["m"], f.status["n"]
        status[f"{prefix}.k"] = f.status["c1"]
        for q in ("m", "n"):
            if f.fitted(q) and np.all(np.isfinite(f.ci[q])):
                unc[f"{prefix}.{q}"] = [float(x) for x in f.ci[q]]
        if f.fitted("c0") and np.all(np.isfinite(f.ci["c0"])):
            unc[f"{prefix}.coeff"] = [float(x) for x in f.ci["c0"]]
        if f.fitted("c1") and f.dof > 0:
            var = (c1 / c0**2) ** 2 * f.cov[("c0", "c0")] + (1 / c0) ** 2 * f.cov[("c1", "c1")] - 2 * c1 / c0**3 * f.cov[("c0", "c1")]
            se = math.sqrt(max(var, 0.0))
            tq = stats.t.ppf(0.975, f.dof)
            unc[f"{prefix}.k"] = [k - tq * se, k + tq * se]
        rms[prefix] = f.rms_rel
        return {"coeff": c0, "m": f.m, "n": f.n, "k": k, "dh_coeff": dh_coeff}

    stage1 = block(fits["stage1"])
    note_block("stage1", fits["stage1"])
    geo = block(fits["stage1_geometric"])
    note_block("stage1_geometric", fits["stage1_geometric"])
    if kind == "mono":
        dfit = fits["delta_phi"]
        half = 0.5 * dfit.d
        mob1 = mobility_block(fits["phi_m"], "mobility.particle1", half)
        mob2 = dict(mob1, dh_coeff=-half)
        for q in ("coeff", "m", "n", "k"):
            status[f"mobility.particle2.{q}"] = status[f"mobility.particle1.{q}"]
            if f"mobility.particle1.{q}" in unc:
                unc[f"mobility.particle2.{q}"] = list(unc[f"mobility.particle1.{q}"])
        status["mobility.particle1.dh_coeff"] = status["mobility.particle2.dh_coeff"] = dfit.status
        if dfit.status == "fitted" and np.all(np.isfinite(dfit.ci)):
            unc["mobility.particle1.dh_coeff"] = [0.5 * dfit.ci[0], 0.5 * dfit.ci[1]]
            unc["mobility.particle2.dh_coeff"] = [-0.5 * dfit.ci[1], -0.5 * dfit.ci[0]]
        rms["mobility.particle2"] = rms["mobility.particle1"]
    else:
        mob1 = mobility_block(fits["phi_m1"], "mobility.particle1", 0.0)
        mob2 = mobility_block(fits["phi_m2"], "mobility.particle2", 0.0)
        for p_ in ("particle1", "particle2"):
            status[f"mobility.{p_}.dh_coeff"] = "fixed: 0 (equal films h1 = h2 in chapter 5)"
    status["a"] = a_status
    if a_ci is not None and np.all(np.isfinite(a_ci)):
        unc["a"] = [float(x) for x in a_ci]

    h0r = [float(ok["h0_plus"].min()), float(ok["h0_plus"].max())]
    sr = [float(ok["S_over_h0"].min()), float(ok["S_over_h0"].max())]
    rr = [float(ok["R_r"].min()), float(ok["R_r"].max())] if kind == "poly" else [1.0, 1.0]
    today = _dt.datetime.now(_dt.timezone.utc).date().isoformat()
    study = s.get("study", "")
    names = list(ok["case"])
    fixed = sorted(k for k, v in status.items() if v.startswith("fixed: published") and ("not identifiable" in v or "too few" in v))
    notes = [f"{name}: {n_}" for name, f in fits.items() if isinstance(f, CollapseFit) for n_ in f.notes]
    if fixed:
        notes.insert(0, f"too few / too similar cases for {len(fixed)} coefficient(s); fixed at the published values: {', '.join(fixed)}")
    source = (f"fitted by wetbridge.fitting on {today} to {len(names)} DNS case(s)"
              + (f" of study {study}" if study else "") + f": {', '.join(names)}"
              + f"; a {status['a']}; published reference: {pub.source}")
    extra = {"fit": {
        "date": today, "study": study, "cases": names, "skipped": skipped,
        "method": "per-case least squares of the analytical filling model (A.11-A.20) for t+ >= t_start; "
                  "closures y = R_r^m h0^n P(S/h0) with exponents searched on a grid (best collapse = smallest RMS relative deviation), "
                  "then relative least squares; 95% intervals from the Jacobian covariance (t distribution)",
        "t_start": s["t_start"], "t_end": s["t_end"], "a_mode": a_mode,
        "status": status, "rms_relative": {k: float(v) for k, v in rms.items()}, "notes": notes,
        "validity_dh_plus": [float(ok["dh_plus"].min()), float(ok["dh_plus"].max())],
    }}
    closure_dict = {"kind": kind, "source": source, "a": a_val,
                    "validity": {"h0_plus": h0r, "S_over_h0": sr, "R_r": rr},
                    "stage1": stage1, "stage1_geometric": geo,
                    "mobility": {"particle1": mob1, "particle2": mob2},
                    "uncertainty": unc, **extra}
    bad = [f"{k}={v}" for blk in ("stage1", "stage1_geometric") for k, v in closure_dict[blk].items() if not np.isfinite(v)]
    bad += [f"mobility.{p_}.{k}={v}" for p_ in ("particle1", "particle2") for k, v in closure_dict["mobility"][p_].items() if not np.isfinite(v)]
    if bad:
        raise FitError(f"closure fit gave non-finite coefficients ({', '.join(bad)}); the sweep data are listed in case_fits.csv")
    closure = cl.from_dict(closure_dict, where="fitted closure")
    comparison = comparison_table(closure, pub, kind, status, fits)
    return closure, fits, comparison


def comparison_table(fitted, pub, kind, status, fits) -> pd.DataFrame:
    """Each fitted constant beside the thesis's published one (comparison.csv)."""
    eq = EQUATIONS[kind]
    rows = []

    def add(key, fv, pv, equation):
        lo, hi = fitted.uncertainty.get(key, (float("nan"), float("nan")))
        rel = (fv - pv) / abs(pv) if pv not in (0, 0.0) else float("nan")
        inside = bool(lo <= pv <= hi) if np.isfinite(lo) and np.isfinite(hi) else None
        rows.append({"coefficient": key, "equation": equation, "fitted": fv, "ci95_lo": lo, "ci95_hi": hi,
                     "published": pv, "relative_difference": rel, "published_inside_ci": inside, "status": status.get(key, "")})

    add("a", fitted.a, pub.a, eq["a"])
    for blk in ("stage1", "stage1_geometric"):
        fb, pb = getattr(fitted, blk), getattr(pub, blk) or {}
        for k in ("m", "n", "c0", "c1", "c2"):
            add(f"{blk}.{k}", fb[k], pb.get(k, 0.0), eq[blk])
    for p_ in ("particle1", "particle2"):
        name = "phi_m" if kind == "mono" else ("phi_m1" if p_ == "particle1" else "phi_m2")
        for k in ("coeff", "m", "n", "k", "dh_coeff"):
            add(f"mobility.{p_}.{k}", fitted.mobility[p_][k], pub.mobility[p_][k], eq["delta_phi"] if k == "dh_coeff" and kind == "mono" else eq[name])
    if kind == "mono":
        f = fits["delta_phi"]
        rows.append({"coefficient": "delta_phi.d (|phi_m1-phi_m2| = d |h2-h1|)", "equation": eq["delta_phi"], "fitted": f.d,
                     "ci95_lo": f.ci[0], "ci95_hi": f.ci[1], "published": f.published,
                     "relative_difference": (f.d - f.published) / f.published,
                     "published_inside_ci": bool(f.ci[0] <= f.published <= f.ci[1]) if np.all(np.isfinite(f.ci)) else None,
                     "status": f.status})
    return pd.DataFrame(rows)


def collapse_table(fits) -> pd.DataFrame:
    rows = []
    for name, f in fits.items():
        if isinstance(f, CollapseFit):
            K = f.K() if len(f.data) else []
            pred = f.predict(f.data["h0"], f.data["s"], f.data["R_r"]) if len(f.data) else []
            for i, r in f.data.iterrows():
                rows.append({"closure": name, "case": r["case"], "h0_plus": r["h0"], "S_over_h0": r["s"], "R_r": r["R_r"],
                             "y": r["y"], "K": K[i], "y_fit": pred[i], "relative_deviation": pred[i] / r["y"] - 1.0, "m": f.m, "n": f.n})
        else:
            for _, r in f.data.iterrows():
                rows.append({"closure": name, "case": r["case"], "dh_plus": r["dh"], "y": r["dphi"], "y_fit": f.d * r["dh"]})
    return pd.DataFrame(rows)
