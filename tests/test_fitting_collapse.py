"""wetbridge.fitting.collapse: closures y = R_r^m h0^n P(s) across a sweep (4.14-4.22, 5.10-5.23)
and the delta-phi line (4.20), from sweeps made with known closures."""
import numpy as np
import pandas as pd
import pytest

from wetbridge import fitting
from fitting_helpers import sweep_table, power_law


def test_exponent_search_picks_the_true_exponent_over_neighbours():
    """Data from K = V/h0^1.7 = 9 - 6 s: the collapse score is smallest at n = 1.7 and larger
    at the neighbours 1.6 and 1.8 (and at the published 1.5); the grid minimum is within one step."""
    rows = [{"case": f"c{i}", "h0": h0, "s": s, "R_r": 1.0, "y": power_law(h0, s, 1.0, 0, 1.7, 9.0, -6.0)}
            for i, (h0, s) in enumerate((h, s) for h in (0.04, 0.06, 0.08, 0.1) for s in (0.0, 0.3, 0.6))]
    d = sweep_table(rows, noise=0.01, seed=2)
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
    rows = [{"case": f"c{i}", "h0": h0, "s": s, "R_r": rr, "y": power_law(h0, s, rr, -1.0, 2.3, 40.0, -10.0)}
            for i, (h0, s, rr) in enumerate((h, s, r) for h in (0.04, 0.06, 0.1) for s in (0.0, 0.2, 0.4) for r in (0.45, 0.7, 0.95))]
    d = sweep_table(rows, noise=0.02, seed=4)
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


def test_mobility_closure_keeps_the_published_k_when_s_is_not_varied():
    """phi_m = c h0 (1 + k s) from cases at one separation: k cannot be fitted, so it keeps the
    published k = -0.32 (the ratio c1/c0, 4.22) while c is fitted: c = phi_m/(h0 (1 - 0.32 s))."""
    rows = [{"case": c, "h0": h0, "s": 0.2, "R_r": 1.0, "y": 4.0 * h0 * (1 - 0.32 * 0.2)} for c, h0 in (("a", 0.05), ("b", 0.08), ("c", 0.1))]
    pub = {"m": 0.0, "n": 1.0, "c0": 5.0, "c1": -1.6}
    f = fitting.fit_collapse(pd.DataFrame(rows), "phi_m", m=0.0, n="published", published=pub, relative=True)
    assert f.coeffs["c0"] == pytest.approx(4.0, rel=1e-9)
    assert f.coeffs["c1"] / f.coeffs["c0"] == pytest.approx(-0.32, rel=1e-12)
    assert "c1/c0 = -0.32" in f.status["c1"]
