"""The closures stage end to end (wetbridge.fitting.tables, .runner, .settings): case tables,
closure sets, config checks, the study configs, from synthetic DNS sweeps with known closures."""
import numpy as np
import pandas as pd
import pytest
import yaml

from wetbridge import closures, fitting
from fitting_helpers import synthetic_frame, meta, write_case, power_law, mono_truth, bad_case


def test_sweep_stops_on_malformed_case_and_skips_failed_ones(tmp_path):
    good = bad_case(tmp_path, "good", lambda f, m: (f, m))
    good2 = bad_case(tmp_path, "good2", lambda f, m: (f, dict(m, h1=0.09)))
    failed = bad_case(tmp_path, "crashed", lambda f, m: (f, dict(m, status="failed", reason="interFoam diverged")))
    short = bad_case(tmp_path, "early", lambda f, m: (f.assign(h_neck1_plus=np.where(f["t_plus"] >= 2.0, 0.0, 0.035)), m))
    broken = bad_case(tmp_path, "broken", lambda f, m: (f.drop(columns=["t_plus"]), m))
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
    poly = bad_case(tmp_path, "poly1", lambda f, m: (f, dict(m, R1=0.6)))
    mono = bad_case(tmp_path, "mono1", lambda f, m: (f, m))
    table, fits, _ = fitting.fit_cases({"poly1": poly, "mono1": mono}, {"kind": "mono"})
    assert set(fits) == {"mono1"}
    assert "not a mono case" in table.set_index("case").loc["poly1", "reason"]
    table, fits, _ = fitting.fit_cases({"poly1": poly, "mono1": mono}, {"kind": "poly"})
    assert set(fits) == {"poly1"}


def test_closure_fit_from_synthetic_dns_sweep_end_to_end(tmp_path):
    """Synthetic DNS cases (ODE) from a known closure -> case fits -> closures.yaml: the fitted
    closure reproduces the known exponents and coefficients, the file round-trips through
    wetbridge.closures.from_yaml, and comparison.csv lists the published values."""
    T = mono_truth()
    cases = {}
    i = 0
    for h0 in (0.05, 0.075, 0.1):
        for s in (0.0, 0.3, 0.6):
            for dh in (0.0, 0.02):
                h1, h2, S = h0 - dh / 2, h0 + dh / 2, s * h0
                vb0 = power_law(h0, s, 1.0, 0, T["n"], T["c0"], T["c1"])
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
                     "V_b0_plus": power_law(h0, s, rr, -1.0, 2.3, 40.0, -10.0) * e[0], "V_bg_plus": vbg,
                     "phi_m1": power_law(h0, s, rr, -1.5, 2.0, 80.0, -32.0) * e[1],
                     "phi_m2": power_law(h0, s, rr, 0.5, 2.0, 80.0, -32.0) * e[2]})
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
    geo["V_b0_plus"] = [power_law(r.h0_plus, r.S_over_h0, r.R_r, 0.5, 0.3, 2.0, 0.0, 1.2) * r.V_bg_plus * (1 + 0.015 * rng.standard_normal()) for r in table.itertuples()]
    _, fits, _ = fitting.fit_closures(geo, {"kind": "poly"})
    g = fits["stage1_geometric"]
    assert g.powers == (0, 2) and g.status["c1"].startswith("fixed: 0")
    for p, true in (("m", 0.5), ("n", 0.3), ("c0", 2.0), ("c2", 1.2)):
        assert g.ci[p][0] <= true <= g.ci[p][1], (p, true, g.ci[p])


STUDIES = ["thesis-ch4", "thesis-ch5", "sensitivity", "convergence", "stability"]


@pytest.mark.parametrize("study", STUDIES)
def test_study_configs_validate_and_cover_their_ranges(repo, study):
    """Each study config passes the schemas and the stage checks; the thesis studies span the
    ranges of chapters 4 and 5 (docs/physics.md §2: h+ 0.04-0.1, S+ 0-0.045, R_r 0.45-0.95)."""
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


def test_compare_free_and_the_thesis_figure_columns(tmp_path):
    """closures.a.compare_free: a series made with a = 0.04 (not the published 0.025) by the ODE
    (tests/fitting_helpers.py), fitted with a fixed at 0.025 and with a free over the same window.
    The free fit gets a back within 1% and phi_m1, phi_m2 within 1% (noise 1e-4 on 400 samples);
    the fixed fit, forced to the wrong a, misses phi_m by more than 5%. The Fig. 4.10 scene gets
    the thesis's fit of that figure (0.49 / 0.38) as columns; another scene gets none."""
    h1, h2 = 0.07, 0.10
    f = synthetic_frame(h1, h2, 0.25, 0.55, 0.45, 0.04, t_end=100.0, dt=0.25, noise=1e-4, seed=5)
    cases = {"fig": write_case(tmp_path, "fig", f, meta(h1, h2, 0.0)),
             "other": write_case(tmp_path, "other", synthetic_frame(0.08, 0.1, 0.3, 0.5, 0.45, 0.04, t_end=100.0, dt=0.25),
                                 meta(0.08, 0.1, 0.0))}
    table, fits, _ = fitting.fit_cases(cases, {"kind": "mono", "a": {"mode": "fixed", "value": 0.025, "compare_free": True}})
    row = table.set_index("case").loc["fig"]
    assert row["a"] == 0.025 and row["a_free"] == pytest.approx(0.04, rel=0.01)
    assert row["phi_m1_free"] == pytest.approx(0.55, rel=0.01) and row["phi_m2_free"] == pytest.approx(0.45, rel=0.01)
    assert row["phi_m1_free_lo"] <= row["phi_m1_free"] <= row["phi_m1_free_hi"]
    assert abs(row["phi_m1"] - 0.55) > 0.05 * 0.55 or abs(row["phi_m2"] - 0.45) > 0.05 * 0.45
    assert row["published_figure"] == "Fig. 4.10" and (row["phi_m1_published"], row["phi_m2_published"]) == (0.49, 0.38)
    assert pd.isna(table.set_index("case").loc["other"]["published_figure"])
    # without compare_free: no *_free columns
    t2, _, _ = fitting.fit_cases(cases, {"kind": "mono", "a": {"mode": "fixed", "value": 0.025}})
    assert "a_free" not in t2.columns
