"""Synthetic DNS series and sweeps for the tests of wetbridge.fitting (tests/test_fitting_*.py).

Independent references: the series are made by integrating the ODEs 4.6-4.7 (A.1-A.3)
numerically with scipy's DOP853 (not with the analytical solution A.11-A.20 that the fit uses),
with known phi_m1, phi_m2, a; the sweeps come from known closures of the form
R_r^m h0^n (c0 + c1 s) with exponents that differ from the published ones.
"""
import json

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from wetbridge import fitting
from wetbridge.scaling import film_to_liquid


def ode_solution(L10, L20, Vb0, a, phi1, phi2, t):
    """(L1, L2, Vb) on t by numerical integration of A.1-A.3 from the state at t[0]."""

    def rhs(_, y):
        d1 = -a * (phi1 * y[0] - y[2] / 2)
        d2 = -a * (phi2 * y[1] - y[2] / 2)
        return [d1, d2, -d1 - d2]

    sol = solve_ivp(rhs, (t[0], t[-1]), [L10, L20, Vb0], t_eval=t, rtol=1e-12, atol=1e-14, method="DOP853")
    return sol.y


def synthetic_frame(h1, h2, Vb0, phi1, phi2, a, R1=1.0, t_end=100.0, dt=0.5, noise=0.0, seed=0):
    """bridge.csv of a case: a stage-I ramp to Vb0 at t+ = 1, then the ODE; Gaussian noise on
    V_b, L_p1, L_p2 (the total is exact). Volumes over R_eff^3 as the DNS writes them."""
    R_eff = 2 * R1 / (R1 + 1.0)
    L1f = film_to_liquid(h1 / R1, R1) / R_eff**3
    L2f = film_to_liquid(h2) / R_eff**3
    t = np.round(np.arange(0.0, t_end + 1e-9, dt), 10)
    late = t >= 1.0
    L1, L2, Vb = ode_solution(L1f - Vb0 / 2, L2f - Vb0 / 2, Vb0, a, phi1, phi2, t[late])
    ramp = t[~late]
    Vb = np.concatenate([Vb0 * ramp, Vb])
    L1 = np.concatenate([L1f - Vb0 * ramp / 2, L1])
    L2 = np.concatenate([L2f - Vb0 * ramp / 2, L2])
    rng = np.random.default_rng(seed)
    n = t.size
    return pd.DataFrame({
        "t_plus": t, "V_b_plus": Vb + noise * rng.standard_normal(n),
        "L_p1_plus": L1 + noise * rng.standard_normal(n), "L_p2_plus": L2 + noise * rng.standard_normal(n),
        "liquid_total_plus": np.full(n, L1f + L2f), "neck1_angle_deg": 30.0, "neck2_angle_deg": 30.0,
        "h_neck1_plus": 0.5 * h1, "h_neck2_plus": 0.5 * h2,
    })


def meta(h1, h2, S, R1=1.0, status="ok"):
    return {"R1": R1, "R2": 1.0, "h1": h1, "h2": h2, "S": S, "Re": 10.0, "rho_ratio": 100.0,
            "mu_ratio": 50.0, "dx_over_h": 0.1, "status": status}


def write_case(root, name, frame, m):
    d = root / name
    d.mkdir(parents=True, exist_ok=True)
    frame.to_csv(d / "bridge.csv", index=False)
    (d / "case.json").write_text(json.dumps(m))
    return d


def series_of(frame, m, name="syn", **kw):
    return fitting.fit_window(fitting.check_case(name, frame, m), **kw)


def bad_case(root, name, mutate, m=None):
    f = synthetic_frame(0.07, 0.10, 0.25, 0.49, 0.38, 0.025, t_end=20.0)
    m = m or meta(0.07, 0.10, 0.0)
    f, m = mutate(f, m)
    return write_case(root, name, f, m)


def sweep_table(rows, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    d = pd.DataFrame(rows)
    d["y"] = d["y"] * (1 + noise * rng.standard_normal(len(d)))
    return d


def power_law(h0, s, R_r, m, n, c0, c1=0.0, c2=0.0):
    return R_r**m * h0**n * (c0 + c1 * s + c2 * s * s)


def mono_truth():
    """A known mono closure (not the published one): stage I K_V1 = 9 - 6 s with n = 1.7;
    phi_m = 4 h0^1.2 (1 - 0.4 s); phi_m1 - phi_m2 = 2.0 (h2 - h1)."""
    return {"n": 1.7, "c0": 9.0, "c1": -6.0, "phi_c": 4.0, "phi_n": 1.2, "k": -0.4, "d": 2.0}
