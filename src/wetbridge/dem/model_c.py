"""Model C of fix wet/bridge on a static pair, its analytical reference, and the chain of thesis
App. E: DNS -> fitted closures -> DEM model C -> the DNS's bridge-volume series again.

* :func:`static_pair` runs the real LIGGGHTS (fix wet/bridge model C) on two fixed coated
  spheres and returns V_b+(t+), L_p1+, L_p2+ over R_eff^3 from the bridge's birth (step 1).
* :func:`analytic_pair` is the independent reference: the stage-I volume of the closure (4.15 /
  5.12), the liquid left on each particle (film liquid 6.6 minus half of it) and the closed-form
  solution of the filling ODE (6.11, A.11-A.20) with the closure's a and mobilities (4.18-4.22).
* :func:`dns_chain` (App. E, Figs. E1-E2): fits the filling model to each DNS case and the
  closures across the cases (:mod:`wetbridge.fitting`), runs :func:`static_pair` with that
  closure for each case's scene and compares V_b+(t+) with the DNS series (t+ of the DNS minus
  the fit's t_start = the DEM's t+ from the bridge's birth) and with :func:`analytic_pair`.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from . import scenes

#: SI scale of the static pair (Table 6.2 particle, Bo = 200, BoCa = 90 liquid); the results
#: over R_eff^3 against t+ = t / t_ref do not depend on it (dynamic similarity)
R_PAIR = 7.25e-5


def _pair_scales(R1_plus, R2_plus):
    R1, R2 = R1_plus * R_PAIR, R2_plus * R_PAIR
    return R1, R2, 2 * R1 * R2 / (R1 + R2)


def static_pair(workdir, closure, h1_plus, h2_plus, R1_plus=1.0, R2_plus=1.0, t_end_plus=3.0, dt_plus=0.01):
    """DEM model C (real LIGGGHTS) on two touching, fixed spheres with films h1+, h2+ (over R2,
    R1 <= R2 as in the DNS scenes): DataFrame t_plus (0 at the bridge's birth, step 1), V_b_plus,
    L_p1_plus, L_p2_plus (over R_eff^3), one row per step."""
    from .inputs import liquid_from_groups

    sigma, mu = liquid_from_groups(200.0, 90.0)
    R1, R2, Reff = _pair_scales(R1_plus, R2_plus)
    t_ref = Reff * mu / sigma
    dt = dt_plus * t_ref
    # films over each sphere's own radius in the fix (film_type), over R2 in the DNS scene
    f1, f2 = h1_plus / R1_plus, h2_plus / R2_plus
    inp = scenes.binary_case(Path(workdir), model="C", h1=f1, h2=f2, R1=R1, R2=R2, D0=-1e-9 * R2, sigma=sigma, mu=mu,
                             closure=closure, dt=dt, integrate=False)
    n = int(round(t_end_plus / dt_plus)) + 1
    df = scenes.run_binary(inp, n, 1)
    live = df[df.step >= 1]
    s = Reff**3
    return pd.DataFrame({"t_plus": (live.step.values - 1) * dt_plus, "V_b_plus": live.V_b.values / s,
                         "L_p1_plus": live.L1.values / s, "L_p2_plus": live.L2.values / s})


def analytic_pair(closure, h1_plus, h2_plus, t_plus, R1_plus=1.0, R2_plus=1.0) -> pd.DataFrame:
    """The filling ODE's closed-form solution from the state model C starts in: V_b0+ of the
    closure's stage I at S = 0, L_pi+ = film liquid of sphere i minus V_b0+/2 (over R_eff^3)."""
    from ..filling import analytic_two_particle
    from ..scaling import film_to_liquid

    R1, R2, Reff = _pair_scales(R1_plus, R2_plus)
    Rr = R1_plus / R2_plus
    V0 = float(closure.stage1_volume(0.5 * (h1_plus + h2_plus), 0.0, Rr, check="ignore"))
    p1, p2 = (float(p) for p in closure.mobilities(h1_plus, h2_plus, 0.0, Rr, check="ignore"))
    L1 = float(film_to_liquid(h1_plus / R1_plus, R1)) / Reff**3 - V0 / 2
    L2 = float(film_to_liquid(h2_plus / R2_plus, R2)) / Reff**3 - V0 / 2
    a = float(np.atleast_1d(closure.a)[0])
    A1, A2, Vb = analytic_two_particle(np.asarray(t_plus, float), L1, L2, V0, a, a, p1, p2)
    return pd.DataFrame({"t_plus": np.asarray(t_plus, float), "V_b_plus": Vb, "L_p1_plus": A1, "L_p2_plus": A2})


def dns_chain(cases: dict, workdir, settings: dict | None = None):
    """App. E end to end. ``cases``: name -> DNS case result directory (bridge.csv, case.json)
    or :class:`wetbridge.fitting.CaseData`; ``settings``: the ``closures`` section (defaults:
    :data:`wetbridge.fitting.DEFAULTS`).

    Returns ``(closure, series, summary)``: the closure fitted to the cases; per case a DataFrame
    on the DNS sample times of the fitted window (t_plus of the DNS, t_dem_plus, V_b_dns,
    V_b_dem, V_b_analytic); per case the largest relative deviations of DEM from the DNS and
    from the analytical solution over that window.
    """
    from .. import fitting

    table, fits, data = fitting.fit_cases(cases, settings)
    closure, _, _ = fitting.fit_closures(table, settings)
    series, summary = {}, {}
    for name, fit in fits.items():
        m = data[name].meta
        R2 = float(m["R2"])
        h1, h2, R1 = float(m["h1"]) / R2, float(m["h2"]) / R2, float(m["R1"]) / R2
        t0 = float(fit.series.t0)
        t_dns = np.asarray(fit.series.t, float)
        v_dns = np.asarray(fit.series.y["V_b"], float)
        t_dem = t_dns - t0
        dt_plus = 0.01
        dem = static_pair(Path(workdir) / name, closure, h1, h2, R1, 1.0, float(t_dem[-1]) + dt_plus, dt_plus)
        k = np.rint(t_dem / dt_plus).astype(int)
        if np.max(np.abs(dem.t_plus.values[k] - t_dem)) > 1e-9:
            raise ValueError(f"{name}: DNS sample times {t_dns} are not on the DEM steps of dt+ = {dt_plus}")
        v_dem = dem.V_b_plus.values[k]
        v_an = analytic_pair(closure, h1, h2, dem.t_plus.values[k], R1, 1.0).V_b_plus.values
        series[name] = pd.DataFrame({"t_plus": t_dns, "t_dem_plus": t_dem, "V_b_dns": v_dns, "V_b_dem": v_dem,
                                     "V_b_analytic": v_an})
        summary[name] = {"max_rel_dem_vs_dns": float(np.max(np.abs(v_dem / v_dns - 1))),
                         "max_rel_dem_vs_analytic": float(np.max(np.abs(v_dem / v_an - 1))),
                         "t_window_plus": [float(t_dns[0]), float(t_dns[-1])]}
    return closure, series, summary
