"""Filling-model fits per case and closure fits across sweeps (wetbridge.fitting).

Independent references: the synthetic DNS series are made by integrating the ODEs 4.6-4.7
(A.1-A.3) numerically with scipy's DOP853 (not with the analytical solution A.11-A.20 that
the fit uses), with known phi_m1, phi_m2, a; the synthetic sweeps come from known closures
of the form R_r^m h0^n (c0 + c1 s) with exponents that differ from the published ones.
"""
import json
import math

import numpy as np
import pandas as pd
import pytest
import yaml
from scipy.integrate import solve_ivp

from wetbridge import closures, fitting
from wetbridge.scaling import film_to_liquid


# ------------------------------------------------------------------------------ helpers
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


# --------------------------------------------------------------- per-case fit (4.6-4.7)
def test_noise_free_fit_recovers_the_ode_parameters():
    """Fig. 4.10's case (phi 0.49/0.38, a 0.025): the analytical model fitted to a numerical
    ODE solution recovers the parameters to the ODE tolerance, with a free or fixed."""
    f = synthetic_frame(0.07, 0.10, 0.25, 0.49, 0.38, 0.025)
    s = series_of(f, meta(0.07, 0.10, 0.0))
    free = fitting.fit_case(s, a="free")
    assert free.phi_m1 == pytest.approx(0.49, rel=1e-6)
    assert free.phi_m2 == pytest.approx(0.38, rel=1e-6)
    assert free.a == pytest.approx(0.025, rel=1e-6)
    assert free.quality["r2"] > 1 - 1e-10
    fixed = fitting.fit_case(s, a=0.025)
    assert (fixed.phi_m1, fixed.phi_m2) == (pytest.approx(0.49, rel=1e-6), pytest.approx(0.38, rel=1e-6))
    assert fixed.V_b0 == pytest.approx(0.25, rel=1e-9)  # stage-I volume: the data at t+ = 1


@pytest.mark.parametrize("phi1, phi2, a", [(0.49, 0.38, 0.025), (0.66, 0.22, 0.01)])
def test_noisy_fit_recovers_parameters_within_bootstrap_interval(phi1, phi2, a):
    """Noise 1e-3 (about 0.5 % of V_b): the true values lie inside the 95 % block-bootstrap
    intervals (which include the noise of the initial condition at t+ = 1), and the estimates
    are within 3 % (tolerance: ~5 bootstrap half-widths of a few 1e-3 each)."""
    f = synthetic_frame(0.07, 0.10, 0.25, phi1, phi2, a, noise=1e-3, seed=3)
    s = series_of(f, meta(0.07, 0.10, 0.0))
    fit = fitting.fit_case(s, a="free", n_bootstrap=60, bootstrap_block=10, seed=1)
    for name, true in (("phi_m1", phi1), ("phi_m2", phi2), ("a", a)):
        lo, hi = fit.ci[name]
        assert lo <= true <= hi, (name, true, lo, hi)
        assert getattr(fit, name) == pytest.approx(true, rel=0.03)
        assert fit.se[name] > 0
    # the RMS is the noise level
    assert fit.quality["rms"] == pytest.approx(1e-3, rel=0.2)


def _interval_shape(fit, name):
    """(tail counts below lo and above hi, width over 2 x 1.96 bootstrap SE, (hi - est - (est - lo)) / width)."""
    d, (lo, hi), est = fit.draws[name], fit.ci[name], getattr(fit, name)
    se_boot = d.std(ddof=1)
    return (int(np.sum(d < lo)), int(np.sum(d > hi))), (hi - lo) / (2 * 1.96 * se_boot), ((hi - est) - (est - lo)) / (hi - lo)


def test_bootstrap_interval_width_and_symmetry_for_gaussian_noise():
    """Gaussian noise 1e-3 on 1000 samples (near-linear regime): the bootstrap standard error
    (SD of the replicates) is the estimator's sampling SD, measured over 30 independent noise
    realisations (within 30%: 13% sampling error of a 30-sample SD plus the bootstrap's own);
    the 95% interval holds the central 95% of the replicates (2.5% in each tail, +-1 replicate of
    the percentile interpolation), so its width is 2 x 1.96 bootstrap SE (replicates ~normal:
    within 10%, measured 0.94-0.98) and it is symmetric about the estimate (measured within 12% of
    the width, allowed 15%). A 95th instead of a 97.5th percentile puts 5% in the upper tail.
    Measured: bootstrap SE / sampling SD 0.88-1.00; the Jacobian SE is 0.13-0.15 of the sampling
    SD (it ignores the noise of the initial condition, which the data at t+ = 1 carry)."""
    args = (0.07, 0.10, 0.25, 0.49, 0.38, 0.025)
    kw = dict(noise=1e-3, t_end=100.0, dt=0.1)
    s = series_of(synthetic_frame(*args, seed=3, **kw), meta(0.07, 0.10, 0.0))
    B = 300
    fit = fitting.fit_case(s, a="free", n_bootstrap=B, bootstrap_block=10, seed=1)
    mc = np.array([[getattr(f, n) for n in ("phi_m1", "phi_m2", "a")] for f in (
        fitting.fit_case(series_of(synthetic_frame(*args, seed=100 + k, **kw), meta(0.07, 0.10, 0.0)), a="free")
        for k in range(30))])
    for i, name in enumerate(("phi_m1", "phi_m2", "a")):
        tails, width, asym = _interval_shape(fit, name)
        assert fit.draws[name].size == B
        assert all(abs(n - 0.025 * B) <= 1 for n in tails), (name, tails)
        assert 0.9 < width < 1.1, (name, width)
        assert abs(asym) < 0.15, (name, asym)
        ratio = fit.draws[name].std(ddof=1) / mc[:, i].std(ddof=1)
        assert 0.7 < ratio < 1.3, (name, ratio)
        assert fit.se[name] < 0.3 * mc[:, i].std(ddof=1)


def test_joint_bootstrap_interval_width_and_symmetry_for_gaussian_noise():
    """The joint fit's percentile interval (shared a, phi per case): 2.5% of the replicates in
    each tail (+-1), width 2 x 1.96 bootstrap SE (within 15%: 100 replicates) and symmetric about
    the estimate (within 20% of the width)."""
    frames = [(0.07, 0.10, 0.25, 0.49, 0.38), (0.09, 0.10, 0.28, 0.45, 0.43)]
    series = [series_of(synthetic_frame(h1, h2, vb, p1, p2, 0.02, noise=1e-3, seed=i, t_end=100.0, dt=0.25),
                        meta(h1, h2, 0.0), name=f"c{i}") for i, (h1, h2, vb, p1, p2) in enumerate(frames)]
    B = 100
    fits, a, _, a_ci = fitting.fit_joint(series, a_published=0.025, n_bootstrap=B, bootstrap_block=10, seed=2)
    assert a_ci == fits[0].ci["a"]
    for f in fits:
        for name in ("a", "phi_m1", "phi_m2"):
            tails, width, asym = _interval_shape(f, name)
            assert all(abs(n - 0.025 * B) <= 1 for n in tails), (f.case, name, tails)
            assert 0.85 < width < 1.15, (f.case, name, width)
            assert abs(asym) < 0.2, (f.case, name, asym)


def test_jacobian_interval_covers_truth_when_initial_condition_is_exact():
    """Noise only after t+ = 1 (exact initial condition): the Jacobian covariance is the
    right uncertainty; the true phi lie within 3 standard errors."""
    f = synthetic_frame(0.09, 0.10, 0.28, 0.45, 0.43, 0.025, noise=1e-3, seed=5)
    clean = synthetic_frame(0.09, 0.10, 0.28, 0.45, 0.43, 0.025)
    at1 = f["t_plus"] == 1.0
    f.loc[at1, ["V_b_plus", "L_p1_plus", "L_p2_plus"]] = clean.loc[at1, ["V_b_plus", "L_p1_plus", "L_p2_plus"]].values
    fit = fitting.fit_case(series_of(f, meta(0.09, 0.10, 0.0)), a=0.025)
    for name, true in (("phi_m1", 0.45), ("phi_m2", 0.43)):
        assert abs(getattr(fit, name) - true) < 3 * fit.se[name]


def test_joint_fit_recovers_a_shared_filling_rate():
    frames = [(0.07, 0.10, 0.25, 0.49, 0.38), (0.09, 0.10, 0.28, 0.45, 0.43), (0.05, 0.07, 0.12, 0.30, 0.25)]
    series = [series_of(synthetic_frame(h1, h2, vb, p1, p2, 0.02, noise=5e-4, seed=i), meta(h1, h2, 0.0), name=f"c{i}")
              for i, (h1, h2, vb, p1, p2) in enumerate(frames)]
    fits, a, a_se, a_ci = fitting.fit_joint(series, a_published=0.025)
    assert a == pytest.approx(0.02, rel=0.02)
    assert a_ci[0] < a < a_ci[1] and a_se > 0
    for f, (_, _, _, p1, p2) in zip(fits, frames):
        assert f.a_mode == "shared" and f.a == a
        assert f.phi_m1 == pytest.approx(p1, rel=0.03)
        assert f.phi_m2 == pytest.approx(p2, rel=0.03)


def test_rupture_truncates_the_fitted_window():
    f = synthetic_frame(0.04, 0.08, 0.1, 0.3, 0.2, 0.025)
    f.loc[f["t_plus"] >= 60.0, "h_neck1_plus"] = 0.0  # below 0.5 cells: ruptured at t+ = 60
    s = series_of(f, meta(0.04, 0.08, 0.02))
    assert s.t_rupture == 60.0
    assert s.t[-1] < 60.0
    fit = fitting.fit_case(s, a=0.025)
    assert fit.phi_m1 == pytest.approx(0.3, rel=1e-6)


# --------------------------------------------------------------------- input checks
def _bad(root, name, mutate, m=None):
    f = synthetic_frame(0.07, 0.10, 0.25, 0.49, 0.38, 0.025, t_end=20.0)
    m = m or meta(0.07, 0.10, 0.0)
    f, m = mutate(f, m)
    return write_case(root, name, f, m)


@pytest.mark.parametrize("name, mutate, message", [
    ("nocol", lambda f, m: (f.drop(columns=["L_p2_plus"]), m), "lacks the column(s) ['L_p2_plus']"),
    ("nan", lambda f, m: (f.assign(V_b_plus=np.where(f["t_plus"] == 5.0, np.nan, f["V_b_plus"])), m), "V_b_plus is NaN or not a number at t+ = 5"),
    ("short", lambda f, m: (f[f["t_plus"] <= 3.0], m), "only 5 samples with t+ >= 1"),
    ("late", lambda f, m: (f[f["t_plus"] >= 2.0], m), "series starts at t+ = 2"),
    ("order", lambda f, m: (f.iloc[[0, 2, 1] + list(range(3, len(f)))], m), "t_plus must increase strictly"),
    ("nometa", lambda f, m: (f, {k: v for k, v in m.items() if k != "S"}), "case.json lacks the key(s) ['S']"),
    ("neg", lambda f, m: (f.assign(L_p1_plus=-f["L_p1_plus"]), m), "L_p1_plus is negative"),
    ("failed", lambda f, m: (f, dict(m, status="failed")), "status 'failed'"),
])
def test_malformed_or_short_series_stops_naming_the_case(tmp_path, name, mutate, message):
    d = _bad(tmp_path, name, mutate)
    with pytest.raises(fitting.FitInputError) as exc:
        fitting.fit_window(fitting.read_case(d), min_points=10)
    assert f"DNS case {name!r}" in str(exc.value)
    assert message in str(exc.value)


def test_sweep_stops_on_malformed_case_and_skips_failed_ones(tmp_path):
    good = _bad(tmp_path, "good", lambda f, m: (f, m))
    good2 = _bad(tmp_path, "good2", lambda f, m: (f, dict(m, h1=0.09)))
    failed = _bad(tmp_path, "crashed", lambda f, m: (f, dict(m, status="failed", reason="interFoam diverged")))
    short = _bad(tmp_path, "early", lambda f, m: (f.assign(h_neck1_plus=np.where(f["t_plus"] >= 2.0, 0.0, 0.035)), m))
    broken = _bad(tmp_path, "broken", lambda f, m: (f.drop(columns=["t_plus"]), m))
    cases = {"good": good, "good2": good2, "crashed": failed, "early": short}
    table, fits, _ = fitting.fit_cases(cases, {"kind": "mono"})
    skipped = table.set_index("case").loc[["crashed", "early"]]
    assert list(skipped["status"]) == ["skipped", "skipped"]
    assert "interFoam diverged" in skipped.loc["crashed", "reason"]
    assert "ruptured" in skipped.loc["early", "reason"] and "min_points" in skipped.loc["early", "reason"]
    assert set(fits) == {"good", "good2"}
    with pytest.raises(fitting.FitInputError, match="DNS case 'broken'.*t_plus"):
        fitting.fit_cases(dict(cases, broken=broken), {"kind": "mono"})
    table, _, _ = fitting.fit_cases(dict(cases, broken=broken), {"kind": "mono", "skip_bad_cases": True})
    assert table.set_index("case").loc["broken", "reason"].startswith("malformed input")
    # the closure file lists the skipped cases with their reasons
    closure, _, _ = fitting.fit_closures(table, {"kind": "mono"})
    assert set(closure.extra["fit"]["skipped"]) == {"crashed", "early", "broken"}


def test_case_of_the_other_kind_is_skipped_with_its_reason(tmp_path):
    poly = _bad(tmp_path, "poly1", lambda f, m: (f, dict(m, R1=0.6)))
    mono = _bad(tmp_path, "mono1", lambda f, m: (f, m))
    table, fits, _ = fitting.fit_cases({"poly1": poly, "mono1": mono}, {"kind": "mono"})
    assert set(fits) == {"mono1"}
    assert "not a mono case" in table.set_index("case").loc["poly1", "reason"]
    table, fits, _ = fitting.fit_cases({"poly1": poly, "mono1": mono}, {"kind": "poly"})
    assert set(fits) == {"poly1"}


# ------------------------------------------------------------- closures across a sweep
def _sweep_table(rows, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    d = pd.DataFrame(rows)
    d["y"] = d["y"] * (1 + noise * rng.standard_normal(len(d)))
    return d


def _power_law(h0, s, R_r, m, n, c0, c1=0.0, c2=0.0):
    return R_r**m * h0**n * (c0 + c1 * s + c2 * s * s)


def test_exponent_search_picks_the_true_exponent_over_neighbours():
    """Data from K = V/h0^1.7 = 9 - 6 s: the collapse score is smallest at n = 1.7 and larger
    at the neighbours 1.6 and 1.8 (and at the published 1.5); the grid minimum is within one step."""
    rows = [{"case": f"c{i}", "h0": h0, "s": s, "R_r": 1.0, "y": _power_law(h0, s, 1.0, 0, 1.7, 9.0, -6.0)}
            for i, (h0, s) in enumerate((h, s) for h in (0.04, 0.06, 0.08, 0.1) for s in (0.0, 0.3, 0.6))]
    d = _sweep_table(rows, noise=0.01, seed=2)
    score = {n: fitting.collapse_score(d, 0.0, n) for n in (1.5, 1.6, 1.7, 1.8)}
    assert score[1.7] < score[1.6] and score[1.7] < score[1.8] and score[1.7] < score[1.5]
    f = fitting.fit_collapse(d, "stage1", m=0.0, n="search", powers=(0, 1), published={"n": 1.5, "c0": 10.5, "c1": -8.0})
    grid = f.profile["n"]
    assert abs(grid[np.argmin(f.profile["score"].ravel())] - 1.7) <= 0.015
    assert f.status["n"] == "fitted"
    lo, hi = f.ci["n"]
    assert lo <= 1.7 <= hi and hi - lo < 0.1
    assert f.coeffs["c0"] == pytest.approx(9.0, rel=0.05)
    assert f.coeffs["c1"] == pytest.approx(-6.0, rel=0.05)


def test_two_exponent_search_recovers_poly_closure():
    """Poly form 5.10-5.12 with m = -1.0, n = 2.3, K = 40 - 10 s (2 % noise): m and n searched on
    the 2-D grid, the truth inside the 95 % intervals."""
    rows = [{"case": f"c{i}", "h0": h0, "s": s, "R_r": rr, "y": _power_law(h0, s, rr, -1.0, 2.3, 40.0, -10.0)}
            for i, (h0, s, rr) in enumerate((h, s, r) for h in (0.04, 0.06, 0.1) for s in (0.0, 0.2, 0.4) for r in (0.45, 0.7, 0.95))]
    d = _sweep_table(rows, noise=0.02, seed=4)
    f = fitting.fit_collapse(d, "stage1", m="search", n="search", powers=(0, 1),
                             published={"m": -1.25, "n": 2.15, "c0": 50.8, "c1": -8.2}, step=0.02)
    for p, true in (("m", -1.0), ("n", 2.3), ("c0", 40.0), ("c1", -10.0)):
        lo, hi = f.ci[p]
        assert lo <= true <= hi, (p, true, lo, hi)
    assert f.m == pytest.approx(-1.0, abs=0.05) and f.n == pytest.approx(2.3, abs=0.05)
    assert f.rms_rel == pytest.approx(0.02, rel=0.35)


def test_unidentifiable_exponents_are_fixed_at_published_values_and_flagged():
    """Two cases with one film height and one separation: n and c1 cannot be fitted; they are
    set to the published values and flagged; c0 is fitted from the data."""
    rows = [{"case": "a", "h0": 0.08, "s": 0.0, "R_r": 1.0, "y": 0.25}, {"case": "b", "h0": 0.08, "s": 0.0, "R_r": 1.0, "y": 0.24}]
    f = fitting.fit_collapse(pd.DataFrame(rows), "stage1", m=0.0, n="search", published={"n": 1.5, "c0": 10.5, "c1": -8.0})
    assert f.n == 1.5 and "not identifiable: one film height" in f.status["n"]
    assert f.coeffs["c1"] == -8.0 and "S+/h0+ not varied" in f.status["c1"]
    assert f.status["c0"] == "fitted"
    assert f.coeffs["c0"] == pytest.approx(0.245 / 0.08**1.5, rel=1e-3)
    # two film heights but only two cases: n and c0 would leave no degree of freedom
    rows[1]["h0"] = 0.06
    f = fitting.fit_collapse(pd.DataFrame(rows), "stage1", m=0.0, n="search", published={"n": 1.5, "c0": 10.5, "c1": -8.0})
    assert f.n == 1.5 and "too few cases" in f.status["n"]


def test_delta_phi_recovers_slope_and_sign():
    d = pd.DataFrame({"case": list("abcd"), "dh": [0.0, 0.01, 0.02, 0.03], "dphi": [0.0, 0.021, 0.039, 0.061]})
    f = fitting.fit_delta_phi(d, published=2.9)
    x, y = d["dh"].to_numpy(), d["dphi"].to_numpy()
    assert f.d == pytest.approx(float(x @ y / (x @ x)), rel=1e-12)
    assert f.ci[0] < 2.0 < f.ci[1]
    flat = fitting.fit_delta_phi(d.assign(dh=0.0), published=2.9)
    assert flat.d == 2.9 and flat.status.startswith("fixed: published")


def _mono_truth():
    """A known mono closure (not the published one): stage I K_V1 = 9 - 6 s with n = 1.7;
    phi_m = 4 h0^1.2 (1 - 0.4 s); phi_m1 - phi_m2 = 2.0 (h2 - h1)."""
    return {"n": 1.7, "c0": 9.0, "c1": -6.0, "phi_c": 4.0, "phi_n": 1.2, "k": -0.4, "d": 2.0}


def test_closure_fit_from_synthetic_dns_sweep_end_to_end(tmp_path):
    """Synthetic DNS cases (ODE) from a known closure -> case fits -> closures.yaml: the fitted
    closure reproduces the known exponents and coefficients, the file round-trips through
    wetbridge.closures.from_yaml, and comparison.csv lists the published values."""
    T = _mono_truth()
    cases = {}
    i = 0
    for h0 in (0.05, 0.075, 0.1):
        for s in (0.0, 0.3, 0.6):
            for dh in (0.0, 0.02):
                h1, h2, S = h0 - dh / 2, h0 + dh / 2, s * h0
                vb0 = _power_law(h0, s, 1.0, 0, T["n"], T["c0"], T["c1"])
                pm = T["phi_c"] * h0 ** T["phi_n"] * (1 + T["k"] * s)
                p1, p2 = pm + T["d"] * dh / 2, pm - T["d"] * dh / 2
                name = f"c{i:02d}"
                i += 1
                cases[name] = write_case(tmp_path / "dns", name, synthetic_frame(h1, h2, vb0, p1, p2, 0.025, t_end=60, dt=1.0, noise=2e-4, seed=i), meta(h1, h2, S))
    settings = {"kind": "mono", "a": {"mode": "fixed"}}
    out = tmp_path / "closures"
    table = fitting.run_case_fits(cases, settings, out)
    assert (table["status"] == "fitted").all()
    closure = fitting.run_closures(out / "case_fits.csv", dict(settings, study="synthetic"), out)
    for f in fitting.case_outputs("mono", cases) + fitting.closure_outputs("mono"):
        assert (out / f).exists(), f
    c = closures.from_yaml(out / "closures.yaml")
    assert c.kind == "mono" and c.a == 0.025
    assert c.stage1["n"] == pytest.approx(T["n"], abs=0.02)
    assert c.stage1["c0"] == pytest.approx(T["c0"], rel=0.03)
    assert c.stage1["c1"] == pytest.approx(T["c1"], rel=0.03)
    mob = c.mobility["particle1"]
    assert mob["n"] == pytest.approx(T["phi_n"], abs=0.02)
    assert mob["coeff"] == pytest.approx(T["phi_c"], rel=0.05)
    assert mob["k"] == pytest.approx(T["k"], rel=0.03)
    assert mob["dh_coeff"] == pytest.approx(T["d"] / 2, rel=0.03)
    assert c.mobility["particle2"]["dh_coeff"] == pytest.approx(-mob["dh_coeff"])
    lo, hi = c.uncertainty["stage1.n"]
    assert lo <= T["n"] <= hi
    assert c.validity["h0_plus"] == (0.05, 0.1) and c.validity["S_over_h0"][1] == pytest.approx(0.6)
    # the closure predicts the mobilities of a case inside the validity range
    p1, p2 = c.mobilities(0.06, 0.08, 0.021)
    pm = T["phi_c"] * 0.07 ** T["phi_n"] * (1 + T["k"] * 0.3)
    assert (p1, p2) == (pytest.approx(pm + 0.02, rel=0.03), pytest.approx(pm - 0.02, rel=0.03))
    assert c.extra["fit"]["study"] == "synthetic" and len(c.extra["fit"]["cases"]) == 18
    comp = pd.read_csv(out / "comparison.csv").set_index("coefficient")
    assert comp.loc["stage1.n", "published"] == 1.5 and comp.loc["mobility.particle1.k", "published"] == -0.32
    assert comp.loc["stage1.n", "status"] == "fitted"


def test_demo_sized_sweep_fits_what_is_identifiable(tmp_path):
    """Three cases like the thesis's Figs. 4.10, 4.11, 4.13 (two film heights, two separations):
    exponents fixed at the published values and flagged in closures.yaml, coefficients fitted."""
    pub = closures.published("mono")
    cases = {}
    for i, (h1, h2, S) in enumerate([(0.07, 0.1, 0.0), (0.09, 0.1, 0.0), (0.09, 0.1, 0.045)]):
        h0 = (h1 + h2) / 2
        p1, p2 = pub.mobilities(h1, h2, S)
        cases[f"d{i}"] = write_case(tmp_path / "dns", f"d{i}", synthetic_frame(h1, h2, pub.stage1_volume(h0, S), p1, p2, 0.025, t_end=20, dt=0.1), meta(h1, h2, S))
    out = tmp_path / "closures"
    fitting.run_case_fits(cases, {"kind": "mono"}, out)
    fitting.run_closures(out / "case_fits.csv", {"kind": "mono"}, out)
    d = yaml.safe_load((out / "closures.yaml").read_text())
    st = d["fit"]["status"]
    assert st["stage1.n"].startswith("fixed: published value")
    assert st["stage1.c0"] == "fitted" and st["stage1.c1"] == "fitted"
    assert any("fixed at the published values" in n for n in d["fit"]["notes"])
    # generated from the published closure, so the fitted coefficients are the published ones
    assert d["stage1"]["c0"] == pytest.approx(10.5, rel=1e-4) and d["stage1"]["c1"] == pytest.approx(-8.0, rel=1e-3)
    assert d["mobility"]["particle1"]["k"] == pytest.approx(-0.32, rel=1e-3)
    assert d["mobility"]["particle1"]["dh_coeff"] == pytest.approx(1.45, rel=1e-3)


def test_check_config_messages():
    assert fitting.check_config({}) == []
    msgs = fitting.check_config({"t_start": 5.0, "t_end": 2.0, "collapse": {"phi_m1": {}}, "search": {"n": [2.0, 1.0]}})
    assert any("closures.t_end" in m and "above t_start" in m for m in msgs)
    assert any("closures.collapse.phi_m1" in m and "not a mono closure" in m for m in msgs)
    assert any("closures.search.n" in m for m in msgs)
    assert any("must be 0 for kind mono" in m for m in fitting.check_config({"collapse": {"stage1": {"m": "search"}}}))


def test_poly_closures_from_case_table(tmp_path):
    """Poly sweep (chapter 5 form) from known closures, 1.5 % scatter on each fitted quantity:
    stage I m = -1.0, n = 2.3, K = 40 - 10 s; V_b0/V_bg = R_r^0.5 h0^0.3 (2 + 1.2 s^2);
    phi_m1 = 80 R_r^-1.5 h0^2 (1 - 0.4 s), phi_m2 = 80 R_r^0.5 h0^2 (1 - 0.4 s).
    Written as case_fits.csv and fitted by run_closures: exponents within 0.1, the truth inside
    the 95 % intervals of closures.yaml, all poly figures written."""
    from wetbridge import geometry

    rng = np.random.default_rng(7)
    rows = []
    for i, (h0, s, rr) in enumerate((h, s, r) for h in (0.04, 0.06, 0.1) for s in (0.0, 0.25, 0.5) for r in (0.45, 0.7, 0.95)):
        R_eff = 2 * rr / (1 + rr)
        vbg = geometry.type2_volume(rr, h0, 1.0, h0, s * h0) / R_eff**3
        e = 1 + 0.015 * rng.standard_normal(3)
        rows.append({"case": f"p{i:02d}", "status": "fitted", "reason": "", "R_r": rr, "h0_plus": h0, "dh_plus": 0.0,
                     "S_plus": s * h0, "S_over_h0": s, "a": 0.01, "a_lo": np.nan, "a_hi": np.nan,
                     "V_b0_plus": _power_law(h0, s, rr, -1.0, 2.3, 40.0, -10.0) * e[0], "V_bg_plus": vbg,
                     "phi_m1": _power_law(h0, s, rr, -1.5, 2.0, 80.0, -32.0) * e[1],
                     "phi_m2": _power_law(h0, s, rr, 0.5, 2.0, 80.0, -32.0) * e[2]})
    table = pd.DataFrame(rows)
    table.to_csv(tmp_path / "case_fits.csv", index=False)
    c = fitting.run_closures(tmp_path / "case_fits.csv", {"kind": "poly"}, tmp_path)
    for f in fitting.closure_outputs("poly"):
        assert (tmp_path / f).exists(), f
    for key, true in (("stage1.m", -1.0), ("stage1.n", 2.3), ("stage1.c0", 40.0), ("stage1.c1", -10.0),
                      ("mobility.particle1.m", -1.5), ("mobility.particle1.n", 2.0), ("mobility.particle1.k", -0.4),
                      ("mobility.particle2.m", 0.5), ("mobility.particle2.coeff", 80.0)):
        lo, hi = c.uncertainty[key]
        assert lo <= true <= hi, (key, true, lo, hi)
    assert c.stage1["m"] == pytest.approx(-1.0, abs=0.1) and c.stage1["n"] == pytest.approx(2.3, abs=0.1)
    assert c.mobility["particle2"]["m"] == pytest.approx(0.5, abs=0.1)
    assert c.validity["R_r"] == (0.45, 0.95)
    geo = table.copy()
    # a table whose stage-I volumes follow the geometric form instead (5.14-5.16 with other constants)
    geo["V_b0_plus"] = [_power_law(r.h0_plus, r.S_over_h0, r.R_r, 0.5, 0.3, 2.0, 0.0, 1.2) * r.V_bg_plus * (1 + 0.015 * rng.standard_normal()) for r in table.itertuples()]
    _, fits, _ = fitting.fit_closures(geo, {"kind": "poly"})
    g = fits["stage1_geometric"]
    assert g.powers == (0, 2) and g.status["c1"].startswith("fixed: 0")
    for p, true in (("m", 0.5), ("n", 0.3), ("c0", 2.0), ("c2", 1.2)):
        assert g.ci[p][0] <= true <= g.ci[p][1], (p, true, g.ci[p])


def test_failed_run_with_empty_series_is_skipped_not_an_error(tmp_path):
    d = tmp_path / "diverged"
    d.mkdir()
    (d / "bridge.csv").write_text("")
    (d / "case.json").write_text(json.dumps(meta(0.07, 0.1, 0.0, status="failed") | {"reason": "interFoam: floating point exception at t+ = 0.3"}))
    with pytest.raises(fitting.CaseSkipped, match="floating point exception"):
        fitting.read_case(d)


def test_status_from_status_json_of_the_dns_rules(tmp_path):
    """The DNS rules write the run status in status.json beside case.json: a failed run (empty
    bridge.csv with the header) is skipped with its reason; an ok run is read."""
    m = {k: v for k, v in meta(0.07, 0.1, 0.0).items() if k != "status"}
    bad = write_case(tmp_path, "div", synthetic_frame(0.07, 0.1, 0.25, 0.49, 0.38, 0.025, t_end=5).iloc[:0], m)
    (bad / "status.json").write_text(json.dumps({"status": "failed", "reason": "interFoam diverged (nan) at t+ = 0.01"}))
    with pytest.raises(fitting.CaseSkipped, match="diverged"):
        fitting.read_case(bad)
    good = write_case(tmp_path, "ok", synthetic_frame(0.07, 0.1, 0.25, 0.49, 0.38, 0.025, t_end=20), m)
    (good / "status.json").write_text(json.dumps({"status": "ok", "reason": "end time reached"}))
    assert fitting.read_case(good).meta["status"] == "ok"
    (good / "status.json").unlink()
    with pytest.raises(fitting.FitInputError, match="gives the run 'status'"):
        fitting.read_case(good)


def test_liquid_conservation_check():
    """V_b + L_p1 + L_p2 against liquid_total_plus: missing totals are allowed, a 10 % loss skips."""
    f = synthetic_frame(0.07, 0.1, 0.25, 0.49, 0.38, 0.025, t_end=20)
    f.loc[f.index % 3 == 0, "liquid_total_plus"] = np.nan
    s = series_of(f, meta(0.07, 0.1, 0.0), max_conservation_error=0.05)
    assert s.conservation_error < 1e-9
    f["liquid_total_plus"] *= 1.1
    with pytest.raises(fitting.CaseSkipped, match="liquid not conserved"):
        series_of(f, meta(0.07, 0.1, 0.0), max_conservation_error=0.05)


STUDIES = ["thesis-ch4", "thesis-ch5", "sensitivity", "convergence", "stability"]


@pytest.mark.parametrize("study", STUDIES)
def test_study_configs_validate_and_cover_their_ranges(repo, study):
    """Each study config passes the schemas and the stage checks; the thesis studies span the
    ranges of chapters 4 and 5 (SPEC §2: h+ 0.04-0.1, S+ 0-0.045, R_r 0.45-0.95)."""
    from wetbridge.config import load
    from wetbridge.dns.scene import expand_cases

    cfg = load(repo / "workflow" / "studies" / f"{study}.yaml")
    assert cfg["dns"]["enabled"]
    if study != "stability":  # the stability study classifies runs; it fits nothing
        assert cfg["closures"]["enabled"]
    scenes = expand_cases(cfg["dns"])
    assert len(scenes) >= 3
    h = [x for s in scenes for x in (s.h1, s.h2)]
    if study == "thesis-ch4":
        assert cfg["closures"]["kind"] == "mono"
        assert min(h) == pytest.approx(0.04) and max(h) == pytest.approx(0.1)
        assert max(s.S for s in scenes) == pytest.approx(0.045) and min(s.S for s in scenes) == 0.0
        assert sum(s.h1 != s.h2 for s in scenes) >= 10
        assert all(s.S < 0.7 * (s.h1 + s.h2) / 2 + 1e-12 for s in scenes)  # 4.15 holds for S+/h0+ < 0.7
    if study == "thesis-ch5":
        assert cfg["closures"]["kind"] == "poly"
        rr = {s.R1 / s.R2 for s in scenes}
        assert min(rr) == pytest.approx(0.45) and max(rr) == pytest.approx(0.95)
        assert all(s.h1 == s.h2 for s in scenes)
    if study == "sensitivity":
        assert {s.initial_shape for s in scenes} == {"cylinder", "none", "large-cylinder", "circle"}
        assert {s.Re for s in scenes} >= {1.0, 100.0, 1e4} and {s.rho_ratio for s in scenes} >= {10.0, 1000.0}


def test_study_dry_run(repo, tmp_path):
    import subprocess
    import sys

    # -d tmp_path: a fresh working directory, so existing results do not make it "nothing to be done"
    r = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--cores", "1", "-s", str(repo / "Snakefile"),
                        "-d", str(tmp_path), "--configfile", str(repo / "workflow/studies/thesis-ch4.yaml")],
                       cwd=repo, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "closures_fit_sweep" in r.stdout


def test_mobility_closure_keeps_the_published_k_when_s_is_not_varied():
    """phi_m = c h0 (1 + k s) from cases at one separation: k cannot be fitted, so it keeps the
    published k = -0.32 (the ratio c1/c0, 4.22) while c is fitted: c = phi_m/(h0 (1 - 0.32 s))."""
    rows = [{"case": c, "h0": h0, "s": 0.2, "R_r": 1.0, "y": 4.0 * h0 * (1 - 0.32 * 0.2)} for c, h0 in (("a", 0.05), ("b", 0.08), ("c", 0.1))]
    pub = {"m": 0.0, "n": 1.0, "c0": 5.0, "c1": -1.6}
    f = fitting.fit_collapse(pd.DataFrame(rows), "phi_m", m=0.0, n="published", published=pub, relative=True)
    assert f.coeffs["c0"] == pytest.approx(4.0, rel=1e-9)
    assert f.coeffs["c1"] / f.coeffs["c0"] == pytest.approx(-0.32, rel=1e-12)
    assert "c1/c0 = -0.32" in f.status["c1"]


def test_initial_condition_window_smooths_a_jump():
    """A coarse-grid jump of +0.02 in V_b at t+ = 1: the straight line over 1 <= t+ <= 2 (21
    samples; the jump's leverage on the intercept is 1/21 + 0.5^2/1.93 = 0.18, i.e. 0.0036) gives
    an initial condition much closer to the true V_b(1) than plain interpolation."""
    f = synthetic_frame(0.07, 0.1, 0.25, 0.49, 0.38, 0.025, t_end=10, dt=0.05)
    jump = (f["t_plus"] >= 0.999) & (f["t_plus"] < 1.05)
    f.loc[jump, "V_b_plus"] += 0.02
    plain = series_of(f, meta(0.07, 0.1, 0.0))
    smooth = series_of(f, meta(0.07, 0.1, 0.0), ic_window=1.0)
    assert abs(plain.y0["V_b"] - 0.25) == pytest.approx(0.02, rel=1e-6)
    assert abs(smooth.y0["V_b"] - 0.25) < 0.006
