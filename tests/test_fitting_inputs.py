"""wetbridge.fitting.inputs: reading and checking a DNS case, the fitted window (rupture, initial
condition, conservation), the run status. Synthetic series: tests/fitting_helpers.py."""
import json

import numpy as np
import pytest

from wetbridge import fitting
from fitting_helpers import synthetic_frame, meta, write_case, series_of, bad_case


def test_rupture_truncates_the_fitted_window():
    f = synthetic_frame(0.04, 0.08, 0.1, 0.3, 0.2, 0.025)
    f.loc[f["t_plus"] >= 60.0, "h_neck1_plus"] = 0.0  # below 0.5 cells: ruptured at t+ = 60
    s = series_of(f, meta(0.04, 0.08, 0.02))
    assert s.t_rupture == 60.0
    assert s.t[-1] < 60.0
    fit = fitting.fit_case(s, a=0.025)
    assert fit.phi_m1 == pytest.approx(0.3, rel=1e-6)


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
    d = bad_case(tmp_path, name, mutate)
    with pytest.raises(fitting.FitInputError) as exc:
        fitting.fit_window(fitting.read_case(d), min_points=10)
    assert f"DNS case {name!r}" in str(exc.value)
    assert message in str(exc.value)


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


def test_neck_refined_case_ruptures_at_half_its_wall_cell():
    """With the neck refinement (case.json neck_dx: the wall cell of each film band) the rupture
    threshold is half that cell, not half of dx: a neck film of 0.3 dx is kept when the wall
    cell is dx/4 and cut when it is dx."""
    f = synthetic_frame(0.07, 0.10, 0.25, 0.49, 0.38, 0.025, t_end=20.0)
    m = meta(0.07, 0.10, 0.0)
    dx = m["dx_over_h"] * 0.07
    f.loc[f["t_plus"] >= 10.0, "h_neck1_plus"] = 0.3 * dx
    cut = series_of(f, m)
    assert cut.t_rupture == pytest.approx(10.0) and cut.t[-1] < 10.0
    kept = series_of(f, {**m, "neck_dx": [dx / 4, dx / 4]})
    assert kept.t_rupture is None and kept.t[-1] == pytest.approx(20.0)
