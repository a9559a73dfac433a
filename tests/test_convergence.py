"""Convergence stage: Richardson extrapolation, Pareto table and recommendation,
config messages, and the rule on files in the formats the dns and closures stages write."""
import json
import math
import os
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import REPO
from wetbridge import convergence as cv
from wetbridge.config import ConfigError, validate
from wetbridge.dns.scene import SceneError, expand_cases
from wetbridge.fitting import model_series


# --------------------------------------------------------------------------- Richardson
@pytest.mark.parametrize("p", [0.8, 1.0, 1.7, 2.0, 3.2])
def test_richardson_recovers_order_and_limit_of_a_power_law(p):
    f0, C = 0.3127, -0.45
    h = [0.33, 0.25, 0.2, 0.15]  # unequal ratios (1.32, 1.25, 1.33)
    f = [f0 + C * x**p for x in h]
    r = cv.richardson(h, f)
    assert r.flag == "ok"
    assert r.p == pytest.approx(p, rel=1e-8)
    assert r.f0 == pytest.approx(f0, rel=1e-10)
    assert r.C == pytest.approx(C, rel=1e-8)
    assert r.h == (0.25, 0.2, 0.15)  # the three finest
    # the model error at another h is the power law's
    assert r.error_model(0.1) == pytest.approx(abs(C) * 0.1**p / f0, rel=1e-7)


def test_observed_order_with_a_constant_ratio_matches_the_closed_form():
    # r = 2: p = ln((f1 - f2)/(f2 - f3)) / ln 2 (the textbook formula, independent of the solver)
    f = [1.0 + 0.1 * 0.4**1.3 + 0.02 * 0.4**2.5, 1.0 + 0.1 * 0.2**1.3 + 0.02 * 0.2**2.5, 1.0 + 0.1 * 0.1**1.3 + 0.02 * 0.1**2.5]
    p_ref = math.log((f[0] - f[1]) / (f[1] - f[2])) / math.log(2.0)
    assert cv.observed_order((0.4, 0.2, 0.1), f) == pytest.approx(p_ref, rel=1e-9)


def test_order_outside_the_range_falls_back_and_is_flagged():
    h = [0.33, 0.25, 0.2]
    f = [1.0 + 2.0 * x**6 for x in h]  # order 6: outside [0.5, 4]
    r = cv.richardson(h, f, order_range=(0.5, 4.0), fallback_order=1.0)
    assert r.flag == "order_out_of_range"
    assert r.p_observed == pytest.approx(6.0, rel=1e-6)
    assert r.p == 1.0
    # f0 from the two finest with p = 1: f3 + (f3 - f2)/(h2/h3 - 1)
    assert r.f0 == pytest.approx(f[2] + (f[2] - f[1]) / (0.25 / 0.2 - 1.0), rel=1e-12)
    assert "outside" in r.note and "fallback" in r.note


def test_non_monotone_sequence_is_flagged_and_missing_values_are_left_out():
    r = cv.richardson([0.33, 0.25, 0.2], [1.0, 1.1, 1.05], fallback_order=2.0)
    assert r.flag == "oscillatory" and math.isnan(r.p_observed) and r.p == 2.0
    # same sign but growing changes (1.0 -> 1.01 -> 1.03): no order p > 0 fits
    r = cv.richardson([0.33, 0.25, 0.2], [1.0, 1.01, 1.03])
    assert r.flag == "no_order" and r.p == 1.0 and "asymptotic" in r.note
    # a level without a value (nan) is skipped: the three finest finite ones are used
    f0, C, p = 2.0, 1.0, 1.5
    h = [0.33, 0.25, 0.2, 0.15]
    f = [f0 + C * x**p for x in h]
    f[-1] = float("nan")
    r = cv.richardson(h, f)
    assert r.h == (0.33, 0.25, 0.2) and r.f0 == pytest.approx(f0, rel=1e-9)
    assert cv.richardson([0.33, 0.25], [1.0, 1.1]).flag == "missing"


# --------------------------------------------------------------------------- Pareto
def test_pareto_flags_and_recommendation_on_a_small_table():
    t = pd.DataFrame({
        "case": ["a", "b", "c", "d", "e"],
        "cpu_s": [100.0, 200.0, 150.0, 400.0, 50.0],
        "max_rel_error": [0.05, 0.01, 0.06, 0.005, float("inf")],
    })
    # c is dominated by a (cheaper and more accurate); e has no error (a quantity missing): dominated
    assert cv.pareto_flags(t["cpu_s"], t["max_rel_error"]) == [True, True, False, True, False]
    assert t.loc[cv.recommend(t, 0.02), "case"] == "b"      # cheapest within 2%
    assert t.loc[cv.recommend(t, 0.06), "case"] == "a"
    assert t.loc[cv.recommend(t, 0.008), "case"] == "d"
    assert cv.recommend(t, 0.001) is None


def test_cost_model_recovers_a_power_law():
    h = np.array([0.33, 0.25, 0.2, 0.15])
    A, q = cv.cost_model(h, 3.0 * h**-2.4)
    assert A == pytest.approx(3.0, rel=1e-9) and q == pytest.approx(2.4, rel=1e-9)


# --------------------------------------------------------------------------- config
def _cfg(**conv):
    return {"convergence": {"enabled": True, **conv}}


def test_too_few_levels_and_bad_keys_give_clear_messages():
    with pytest.raises(ConfigError) as e:
        validate(_cfg(levels=["a", "b"]))
    assert "convergence.levels" in str(e.value) and "at least 3" in str(e.value)
    with pytest.raises(ConfigError) as e:
        validate(_cfg(levels=["a", "b", "c"], tolerance=1.5))
    assert "convergence.tolerance" in str(e.value) and "0 < value < 1" in str(e.value)
    with pytest.raises(ConfigError) as e:
        validate(_cfg(levels=["a", "b", "c"], quantities=["V_b", "phi"]))
    assert "convergence.quantities" in str(e.value) and "phi_m1" in str(e.value)
    with pytest.raises(ConfigError) as e:
        validate(_cfg(levels=["a", "b", "c"], dt_variants=["c"], order_range=[4.0, 1.0]))
    msg = str(e.value)
    assert "convergence.dt_variants" in msg and "also grid levels" in msg and "convergence.order_range" in msg
    # the study needs the DNS stage that runs its levels, named in the message
    with pytest.raises(ConfigError) as e:
        validate(_cfg(levels=["a", "b", "c"]))
    assert "convergence.enabled is true but dns.enabled is false" in str(e.value)
    # a valid section passes the schema, defaults filled in
    ok = validate(_cfg(levels=["a", "b", "c"]), stage_checks=False)["convergence"]
    assert ok["tolerance"] == 0.02 and ok["times"] == [1.0, 10.0, 20.0]


def test_check_cases_names_unknown_cases_and_inconsistent_levels():
    scenes = {s.name: s.to_dict() for s in expand_cases({
        "defaults": {"h1": 0.07, "h2": 0.1, "S": 0.0, "t_end": 20.0},
        "cases": [{"name": "c1", "dx_over_h": 0.33}, {"name": "c2", "dx_over_h": 0.25},
                  {"name": "c3", "dx_over_h": 0.2, "h1": 0.08}, {"name": "c4", "dx_over_h": 0.25, "dt": 0.01},
                  {"name": "c5", "dx_over_h": 0.3, "dt": 0.01}]})}
    p = cv.check_cases({"levels": ["c1", "c2", "x9"]}, scenes)
    assert len(p) == 1 and "'x9' is not a DNS case" in p[0] and "c1" in p[0]
    p = " | ".join(cv.check_cases({"levels": ["c1", "c2", "c3"], "dt_variants": ["c4", "c5"], "times": [1.0, 30.0]}, scenes))
    assert "'c3' differs from 'c1' in ['h1']" in p
    assert "'c5' has dx_over_h 0.3, not that of a level" in p
    assert "t+ 30 is reached (t_end) by 0 grid level(s) []" in p
    assert "t+ [30.0] beyond t_end 20.0 of dt variant 'c4'" in p
    assert "dt_variants: 'c4'" not in p  # c4 is a valid dt variant (dx of c2, another dt)
    # a fine level that stops early is allowed when three others reach the time
    scenes2 = {s.name: s.to_dict() for s in expand_cases({
        "defaults": {"h1": 0.07, "h2": 0.1, "S": 0.0, "t_end": 50.0},
        "cases": [{"name": f"d{i}", "dx_over_h": dx} for i, dx in enumerate((0.33, 0.25, 0.2))]
                 + [{"name": "d3", "dx_over_h": 0.12, "t_end": 10.0}]})}
    assert cv.check_cases({"levels": ["d0", "d1", "d2", "d3"], "times": [1.0, 10.0, 50.0]}, scenes2) == []
    p = cv.check_cases({"levels": ["d0", "d1", "d3"], "times": [1.0, 50.0]}, scenes2)
    assert p == ["convergence.times: t+ 50 is reached (t_end) by 2 grid level(s) ['d0', 'd1']; Richardson extrapolation needs 3"]
    # the graded cost run must sit at the thesis setup's dx/h on a graded mesh
    scenes2["T"] = {**scenes2["d0"], "name": "T", "dx_over_h": 0.1, "mesh_grading": "uniform"}
    scenes2["G"] = {**scenes2["d0"], "name": "G", "dx_over_h": 0.12}
    p = cv.check_cases({"levels": ["d0", "d1", "d2"], "times": [1.0], "thesis": {"case": "T", "graded_case": "G"}}, scenes2)
    assert p == ["convergence.thesis.graded_case: 'G' has dx_over_h 0.12, the thesis setup 'T' 0.1; it is our mesh at the "
                 "thesis's film resolution"]
    # with the neck refinement the levels are a systematic refinement when neck_cells x dx_over_h
    # is the same at every level (neck wall cell a fixed fraction of dx); a dt variant keeps its level's
    scenes3 = {s.name: s.to_dict() for s in expand_cases({
        "defaults": {"h1": 0.07, "h2": 0.1, "S": 0.0, "t_end": 50.0},
        "cases": [{"name": "n4", "dx_over_h": 0.25, "neck_cells": 4}, {"name": "n6", "dx_over_h": 1 / 6, "neck_cells": 6},
                  {"name": "n8", "dx_over_h": 0.125, "neck_cells": 8}, {"name": "n8b", "dx_over_h": 0.125, "neck_cells": 4},
                  {"name": "n0", "dx_over_h": 0.2}, {"name": "n4dt", "dx_over_h": 0.25, "neck_cells": 4, "dt": 0.02},
                  {"name": "n5dt", "dx_over_h": 0.25, "neck_cells": 5, "dt": 0.02}]})}
    assert cv.check_cases({"levels": ["n4", "n6", "n8"], "dt_variants": ["n4dt"], "times": [1.0, 50.0]}, scenes3) == []
    for bad in (["n4", "n6", "n8b"], ["n4", "n6", "n0"]):
        p = cv.check_cases({"levels": bad, "times": [1.0]}, scenes3)
        assert any("neck_cells x dx_over_h must be the same at every level" in m for m in p), p
    p = cv.check_cases({"levels": ["n4", "n6", "n8"], "dt_variants": ["n5dt"], "times": [1.0]}, scenes3)
    assert p == ["convergence.dt_variants: 'n5dt' has neck_cells 5, the level with its dx_over_h 4; a dt variant "
                 "differs from that level in dt only"]
    # the levels' dt: one dt (dt_exponent 0), or dt = k dx_over_h^e with one k (dt refined with dx);
    # a dt variant needs another dt than the level with its dx
    scenes4 = {s.name: s.to_dict() for s in expand_cases({
        "defaults": {"h1": 0.07, "h2": 0.1, "S": 0.0, "t_end": 50.0},
        "cases": [{"name": "q4", "dx_over_h": 0.25, "dt": 0.01}, {"name": "q6", "dx_over_h": 1 / 6, "dt": 0.01 * (2 / 3) * (2 / 3)},
                  {"name": "q8", "dx_over_h": 0.125, "dt": 0.0025}, {"name": "q8c", "dx_over_h": 0.125, "dt": 0.005},
                  {"name": "q8dt", "dx_over_h": 0.125, "dt": 0.00125}, {"name": "q8same", "dx_over_h": 0.125, "dt": 0.0025}]})}
    q = {"levels": ["q4", "q6", "q8"], "times": [1.0]}
    assert cv.check_cases({**q, "dt_exponent": 2, "dt_variants": ["q8dt"]}, scenes4) == []
    p = cv.check_cases({**q, "dt_exponent": 0}, scenes4)
    assert len(p) == 1 and p[0].startswith("convergence.levels: the levels share one dt (dt_exponent 0), got q4: 0.01, q6: 0.00444"), p
    assert p[0].endswith(", q8: 0.0025"), p
    p = cv.check_cases({"levels": ["q4", "q6", "q8c"], "times": [1.0], "dt_exponent": 2}, scenes4)
    assert len(p) == 1 and "dt / dx_over_h^2 (dt_exponent 2) must be the same at every level" in p[0], p
    assert p[0].endswith("q8c: 0.005; from 'q4': q4: 0.01, q6: 0.004444444444, q8c: 0.0025"), p
    p = cv.check_cases({**q, "dt_exponent": 2, "dt_variants": ["q8same"]}, scenes4)
    assert p == ["convergence.dt_variants: 'q8same' has the dt 0.0025 of the level with its dx_over_h; a dt variant "
                 "needs another dt"]
    assert cv.level_dt([scenes4[n] for n in ("q4", "q6", "q8")], 2.0, 0.1) == pytest.approx(0.0016, rel=1e-12)
    assert cv.level_dt([scenes4[n] for n in ("q4", "q8c")], 0.0, 0.1) == pytest.approx(0.005, rel=1e-12)
    assert cv.check_config({"enabled": True, "levels": ["a", "b", "c"], "thesis": {"graded_case": "G"}}) == [
        "convergence.thesis.graded_case: 'G' needs thesis.case set to another (the thesis setup's) short run"]


def test_value_at_interpolates_and_reaches_an_end_time_the_sampling_falls_short_of():
    """A run to t+ 50 at dt+ 0.0044444 samples every 22 steps (0.09778 t+): its last sample is at
    49.96; the value at 50 is the line through the last two samples, not nan; a time further than
    one sample spacing beyond the series, or before it, stays nan."""
    dt_s = 22 * 0.0044444444
    t = np.arange(0, int(50 / dt_s) + 1) * dt_s
    frame = pd.DataFrame({"t_plus": t, "V_b_plus": 0.3 + 0.01 * t})
    assert t[-1] < 50 and 50 - t[-1] < dt_s
    assert cv.value_at(frame, 50.0) == pytest.approx(0.3 + 0.5, rel=1e-12)
    assert cv.value_at(frame, 10.0) == pytest.approx(0.3 + 0.1, rel=1e-12)
    assert math.isnan(cv.value_at(frame, t[-1] + 1.01 * dt_s))
    assert math.isnan(cv.value_at(frame.iloc[3:], 0.0))
    assert math.isnan(cv.value_at(frame.iloc[-1:], 50.0))


def test_levels_with_dt_refined_as_dx_squared_extrapolate_together_and_cost_the_thesis_dx_at_its_dt():
    """dt = k dx^2 at every level (dt_exponent 2): V_b = V + c h^2 (a temporal error O(dt) = O(h^2))
    gives order 2 and V; the graded mesh at the thesis's dx/h 0.1 is costed at the levels' dt there,
    k 0.1^2 = 0.0016 (not the finest level's dt)."""
    k, c, V = 0.16, 0.3, 0.5
    dxs = {"q4": 0.25, "q6": 1 / 6, "q8": 0.125}
    cases = {}
    for n, dx in dxs.items():
        dt = k * dx * dx
        frame = pd.DataFrame({"t_plus": [0.0, 10.0, 20.0], "V_b_plus": [V + c * dx * dx] * 3})
        steps = int(round(20.0 / dt))
        cases[n] = {"scene": {"name": n, "dx_over_h": dx, "dt": dt}, "frame": frame,
                    "cost": {"cpu_s": 0.1 * steps, "clock_s": 0.1 * steps, "steps": steps, "t_reached": 20.0, "cells": 1000}}
    step = {"cpu_per_step_s": 2.0, "measured_steps": 30, "steps_run": 36}
    cases["T"] = {"scene": {"name": "T", "dx_over_h": 0.1, "dt": 0.005, "mesh_grading": "uniform"}, "frame": pd.DataFrame(),
                  "cost": {"cells": 250000}, "step": step}
    cases["G"] = {"scene": {"name": "G", "dx_over_h": 0.1, "dt": 0.005}, "frame": pd.DataFrame(),
                  "cost": {"cells": 70000}, "step": {**step, "cpu_per_step_s": 0.4}}
    s = {"levels": list(dxs), "dt_exponent": 2, "quantities": ["V_b"], "times": [10.0], "tolerance": 1e-6,
         "thesis": {"case": "T", "graded_case": "G", "t_end": 100.0}}
    out = cv.analyse(cases, pd.DataFrame(), s)
    rich = out["recommended"]["richardson"]["V_b(t+=10)"]
    assert rich["p_observed"] == pytest.approx(2.0, rel=1e-6) and rich["f0"] == pytest.approx(V, rel=1e-9)
    assert out["recommended"]["dt_exponent"] == 2.0
    assert out["recommended"]["levels_dt"]["q8"] == pytest.approx(k / 64, rel=1e-12)
    # a setting within tolerance of a value that rests on the fallback order says so
    wavy = {n: {**c, "frame": c["frame"].assign(V_b_plus=V + (0.01 if n == "q6" else 0.0))} for n, c in cases.items()}
    rec = cv.analyse(wavy, pd.DataFrame(), {**s, "tolerance": 0.5})["recommended"]
    assert rec["setting"] is not None and rec["status"].startswith(
        "within tolerance against Richardson values of which ['V_b(t+=10)'] have no observed order"), rec["status"]
    th = out["recommended"]["thesis"]
    # no level reaches the modelled error at dx/h 0.1: ours is G at the levels' dt at dx/h 0.1
    assert th["our_cpu_s_per_t_plus"] == pytest.approx(0.4 / (k * 0.01), rel=1e-9)
    assert th["speedup_equal_error"] == pytest.approx((2.0 / 0.005) / (0.4 / 0.0016), rel=1e-9)
    assert th["factors"]["steps"] == pytest.approx(0.0016 / 0.005, rel=1e-9)


# --------------------------------------------------------------------------- the rule, real formats
BANNER = r"""/*---------------------------------------------------------------------------*\
| =========                 |                                                 |
| \\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox           |
|  \\    /   O peration     | Version:                                        |
|   \\  /    A nd           | Website:  www.openfoam.com                      |
|    \\/     M anipulation  |                                                 |
\*---------------------------------------------------------------------------*/
Build  : OPENFOAM=1912 patch=200626
Exec   : interFoam
Time   : 07:58:12

// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //
Create time

Starting time loop

"""
STEP = """Courant Number mean: 1.016853914e-05 max: 0.03879821553
Interface Courant Number mean: 2.117046128e-06 max: 0.03516718874
Time = {t:g}

PIMPLE: iteration 1
smoothSolver:  Solving for alpha.water, Initial residual = 3.43e-06, Final residual = 4.56e-15, No Iterations 2
DICPCG:  Solving for p_rgh, Initial residual = 7.36e-05, Final residual = 6.68e-07, No Iterations 14
time step continuity errors : sum local = 2.0e-08, global = -1.6e-09, cumulative = -1.6e-09
ExecutionTime = {cpu:.2f} s  ClockTime = {clock:.0f} s

"""


def interfoam_log(dt, n, cpu0, per_step, t_start=0.0):
    """A log in interFoam's layout: banner, then per step Courant, Time, solver lines, ExecutionTime."""
    text = BANNER
    for k in range(1, n + 1):
        text += STEP.format(t=t_start + k * dt, cpu=cpu0 + k * per_step, clock=2 * (cpu0 + k * per_step))
    return text + "End\n\n"


def test_log_parsing_sums_restarted_segments_and_measures_the_step_cost(tmp_path):
    (tmp_path / "log.interFoam").write_text(interfoam_log(0.005, 40, 1.0, 0.25) + interfoam_log(0.005, 20, 0.5, 0.25, 0.2))
    c = cv.run_cost(tmp_path)
    assert c["segments"] == 2 and c["steps"] == 60
    assert c["cpu_s"] == pytest.approx((1.0 + 40 * 0.25) + (0.5 + 20 * 0.25), abs=0.011)
    assert c["t_reached"] == pytest.approx(0.3)
    early = cv.run_cost(tmp_path, t_plus_until=0.1)  # costed to t+ 0.1: 20 steps of the first segment
    assert early["steps"] == 20 and early["cpu_s"] == pytest.approx(1.0 + 20 * 0.25, abs=0.011)
    assert early["t_reached"] == pytest.approx(0.1)
    s = cv.step_cost(tmp_path, skip_steps=5)  # last segment: 20 steps
    assert s["cpu_per_step_s"] == pytest.approx(0.25, abs=1e-3) and s["measured_steps"] == 14
    with pytest.raises(cv.ConvergenceError, match="skip_steps"):
        cv.step_cost(tmp_path, skip_steps=19)
    # the one reader of interFoam's CPU time, shared with the stability stage and bench_dns
    from wetbridge.dns.run import cpu_seconds
    text = (tmp_path / "log.interFoam").read_text()
    assert cpu_seconds(text) == pytest.approx(c["cpu_s"], abs=1e-12)
    assert cpu_seconds("no steps here") != cpu_seconds("no steps here")   # nan


def _write(path, text, mtime):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    os.utime(path, (mtime, mtime))


def test_rule_runs_on_files_in_the_real_formats(tmp_path):
    """Files as dns_run / dns_extract / closures write them; V_b(t; h) = V_model(t) + c h^p with the
    liquid conserved, so the Richardson value of V_b+ at t+ 10 is V_model(10) and the order p."""
    p_true, c = 1.6, 0.02
    study = {
        "study": {"name": "conv-test", "results": "res"},
        "analysis": {"enabled": False}, "dem": {"enabled": False},
        "dns": {"enabled": True, "verification": {"dx_over_h": []},
                "defaults": {"R1": 1.0, "R2": 1.0, "h1": 0.07, "h2": 0.1, "S": 0.0, "Re": 1.0, "rho_ratio": 100.0,
                             "mu_ratio": 50.0, "mesh_type": "bodyfitted", "t_end": 20.0, "dt": 0.005},
                "cases": [{"name": "L1", "dx_over_h": 0.33}, {"name": "L2", "dx_over_h": 0.25}, {"name": "L3", "dx_over_h": 0.2},
                          {"name": "T1", "dx_over_h": 0.25, "dt": 0.01},
                          {"name": "thesis", "dx_over_h": 0.1, "mesh_grading": "uniform", "t_end": 0.2},
                          {"name": "G", "dx_over_h": 0.1, "t_end": 0.2}]},
        "closures": {"enabled": True, "a": {"mode": "fixed", "value": 0.025}, "cases": ["L1", "L2", "L3", "T1"],
                     "collapse": {k: {"n": "published", "powers": [0]} for k in ("stage1", "stage1_geometric", "phi_m")}},
        "convergence": {"enabled": True, "levels": ["L1", "L2", "L3"], "dt_variants": ["T1"], "tolerance": 0.05,
                        "thesis": {"case": "thesis", "t_end": 100.0, "skip_steps": 5, "graded_case": "G"}},
    }
    cfg_path = tmp_path / "study.yaml"
    cfg_path.write_text(yaml.safe_dump(study))
    scenes = {s.name: s for s in expand_cases(study["dns"])}
    t = np.round(np.arange(0.0, 20.0001, 0.05), 10)
    y0 = {"V_b": 0.048, "L_p1": 0.943, "L_p2": 1.386}
    m = model_series(t, 0.0, y0, 0.025, 0.49, 0.38)
    shift = {"L1": c * 0.33**p_true, "L2": c * 0.25**p_true, "L3": c * 0.2**p_true, "T1": c * 0.25**p_true * 1.01}
    cells = {"L1": 6696, "L2": 11000, "L3": 18032, "T1": 11000, "thesis": 262000, "G": 70000}
    per_step = {"L1": 0.06, "L2": 0.1, "L3": 0.17, "T1": 0.1, "thesis": 2.5, "G": 0.5}
    T0 = time.time() - 60  # newer than the code they depend on (common.smk: code()), none in the future
    for name, sc in scenes.items():
        work, out = tmp_path / "res/dns/work" / name, tmp_path / "res/dns" / name
        meta = {**sc.to_dict(), "solver": {"t_ref": 1.0, "deltaT": sc.dt, "endTime": sc.t_end}}
        _write(work / "case.json", json.dumps(meta), T0)
        _write(tmp_path / "res/dns/meshes" / sc.mesh_key() / "constant/polyMesh/owner", "", T0 + 10)
        _write(tmp_path / "res/dns/meshes" / sc.mesh_key() / "mesh.json", json.dumps({"cells": cells[name]}), T0 + 10)
        _write(work / "init.json", json.dumps({"cells": cells[name]}), T0 + 20)
        n = int(round(sc.t_end / sc.dt))
        _write(work / "log.interFoam", interfoam_log(sc.dt, n, 0.8, per_step[name]), T0 + 30)
        status = {"case": name, "status": "ok", "reason": "end time reached", "stop": "end", "wall_time_s": 2.1 * n * per_step[name]}
        _write(work / "run_status.json", json.dumps(status), T0 + 40)
        tt = t[t <= sc.t_end + 1e-9]
        d = shift.get(name, 0.0)
        frame = pd.DataFrame({"t_plus": tt, "V_b_plus": m["V_b"][: len(tt)] + d, "L_p1_plus": m["L_p1"][: len(tt)] - d / 2,
                              "L_p2_plus": m["L_p2"][: len(tt)] - d / 2})
        frame["liquid_total_plus"] = frame[["V_b_plus", "L_p1_plus", "L_p2_plus"]].sum(axis=1)
        frame["neck1_angle_deg"], frame["neck2_angle_deg"] = 30.0, 30.0
        frame["h_neck1_plus"], frame["h_neck2_plus"] = 0.05, 0.07
        _write(out / "bridge.csv", frame.to_csv(index=False), T0 + 50)
        _write(out / "case.json", json.dumps({**meta, "status": "ok"}), T0 + 50)
        _write(out / "status.json", json.dumps(status), T0 + 50)
        _write(out / "bridge.png", "", T0 + 50)
    targets = [f"res/convergence/{f}" for f in cv.output_files()]
    cmd = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "-d", str(tmp_path), "--cores", "1",
           *targets, "--configfile", str(cfg_path)]
    dry = subprocess.run(cmd + ["-n"], capture_output=True, text=True, timeout=300)
    assert dry.returncode == 0, dry.stderr[-3000:]
    assert "rule dns_run:" not in dry.stdout and "rule convergence_study:" in dry.stdout, dry.stdout[-3000:]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]

    conv = pd.read_csv(tmp_path / "res/convergence/convergence.csv")
    vb10 = conv[conv["quantity"] == "V_b(t+=10)"].set_index("case")
    v_model = float(np.interp(10.0, t, m["V_b"]))
    assert vb10["extrapolated"].iloc[0] == pytest.approx(v_model, rel=1e-6)
    assert vb10["order"].iloc[0] == pytest.approx(p_true, rel=1e-4)
    assert vb10.loc["L1", "rel_error"] == pytest.approx(c * 0.33**p_true / v_model, rel=1e-4)
    assert vb10.loc["T1", "rel_error"] == pytest.approx(1.01 * c * 0.25**p_true / v_model, rel=1e-4)
    assert set(conv["quantity"]) == {"V_b(t+=1)", "V_b(t+=10)", "V_b(t+=20)", "phi_m1", "phi_m2", "V_b0"}
    phi = conv[conv["quantity"] == "phi_m1"]
    assert np.all(np.isfinite(phi["value"]))  # fitted by the closures stage from the files above

    par = pd.read_csv(tmp_path / "res/convergence/pareto.csv").set_index("case")
    assert par.loc["L1", "cpu_s"] == pytest.approx(0.8 + 4000 * 0.06, abs=0.01)   # last ExecutionTime of the log
    assert par.loc["L3", "cells"] == 18032
    rec = json.loads((tmp_path / "res/convergence/recommended.json").read_text())
    within = par[par["max_rel_error"] <= 0.05]
    for tol, choice in rec["by_tolerance"].items():   # the cheapest setting at each listed tolerance
        ok = par[par["max_rel_error"] <= float(tol)]
        assert (choice is None) == ok.empty and (choice is None or choice["case"] == ok["cpu_s"].idxmin())
    assert set(rec["by_tolerance"]) == {"0.01", "0.02", "0.05", "0.1"}
    # the file the DNS stage reads with dns.resolution.from
    section = {"defaults": {"h1": 0.07, "h2": 0.1, "S": 0.0}, "cases": [{"name": "x"}],
               "resolution": {"from": str(tmp_path / "res/convergence/recommended.json")}}
    if within.empty:
        assert rec["setting"] is None
        with pytest.raises(SceneError, match="recommends no setting"):
            expand_cases(section)
    else:
        assert rec["setting"]["case"] == within["cpu_s"].idxmin()
        (x,) = expand_cases(section)
        assert (x.dx_over_h, x.dt) == (par.loc[rec["setting"]["case"], "dx_over_h"], par.loc[rec["setting"]["case"], "dt"])
    th = rec["thesis"]
    assert th["cpu_per_step_s"] == pytest.approx(2.5, abs=1e-3) and th["steps"] == 20000
    assert th["cpu_s_extrapolated"] == pytest.approx(2.5 * 20000, rel=1e-3)
    assert th["measured_steps"] == 40 - 1 - 5
    assert th["cpu_s_per_t_plus"] == pytest.approx(2.5 / 0.005, rel=1e-3)
    # the levels (finest dx/h 0.2) cannot reach the modelled error at dx/h 0.1: ours is G, the
    # graded mesh at dx/h 0.1, costed per step from its short run, at the levels' dt 0.005
    assert th["speedup_equal_error_flag"].startswith("per-step cost measured")
    assert th["our_cpu_s_per_t_plus"] == pytest.approx(0.5 / 0.005, rel=1e-3)
    assert th["speedup_equal_error"] == pytest.approx(2.5 / 0.5, rel=1e-3)
    assert th["our_cells"] == 70000
    assert (tmp_path / "res/convergence/pareto.png").stat().st_size > 1000
    assert not [q for q in (tmp_path / "res/convergence").iterdir() if q.name.startswith(".")]
