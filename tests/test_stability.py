"""The stability stage (wetbridge.stability): classification of real interFoam runs.

A short real run (TINY scene, Cartesian, stock interFoam) is the stable reference; copies of it
with monitor rows appended in the solver's own formats (tab-separated fieldMinMax /
volFieldValue rows, the log's Min/Max(alpha.water) line) exceed each threshold in turn. The
stock interFoam on a body-fitted mesh (which blows up in the first steps, see test_dns_run.py)
is the real diverging run: the monitor of wetbridge.dns.run stops it and the stage reports it
as diverged, with the blow-up time and without conservation / velocity numbers. Huge time
steps do NOT blow this solver up (measured: dt+ = 5 on the TINY case at Re 1e-2 and 1e4 stays
bounded, max|U| < 0.7), so a large dt+ is no divergence test here.
"""
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from wetbridge.config import ConfigError, validate
from wetbridge.dns.case import initialise_case, render_case, render_mesh_case
from wetbridge.dns.run import run_case
from wetbridge.dns.solver import STOCK_INTERFOAM, make_mesh, patched_interfoam_problem
from wetbridge.dns.scene import Scene
from wetbridge.stability import (StabilityError, case_record, check_config, stability_map, summarise,
                                 thresholds)

openfoam = [pytest.mark.openfoam, pytest.mark.skipif(shutil.which("interFoam") is None, reason="OpenFOAM not installed")]
TINY = dict(h1=0.1, h2=0.1, S=0.01, dx_over_h=0.5, domain=2.0, t_end=0.2, sample_interval=0.05, symmetric=True)


def prepare(root, name, **kw):
    s = Scene(name=name, **kw)
    mesh = root / "meshes" / s.mesh_key()
    if not (mesh / "constant/polyMesh/owner").exists():
        render_mesh_case(s, mesh)
        make_mesh(mesh)
    case = root / "work" / name
    render_case(s, case)
    initialise_case(s, case, mesh)
    return s, case


@pytest.fixture(scope="module")
def stable_run(tmp_path_factory):
    if shutil.which("interFoam") is None:
        pytest.skip("OpenFOAM not installed")
    root = tmp_path_factory.mktemp("stab")
    s, case = prepare(root, "ref", **TINY)
    st = run_case(case, poll=0.2)
    assert st["status"] == "ok", st
    return root, s, case


def _append(path, line):
    with open(path, "a") as fh:
        fh.write(line)


def _copy(case, root, name):
    dst = root / "work" / name
    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(case, dst)
    return dst


@pytest.mark.openfoam
def test_real_run_is_stable_with_its_numbers(stable_run):
    root, s, case = stable_run
    r = case_record(case)
    assert r["status"] == "stable", r["reason"]
    # independent reading of the monitor files and the log
    rows = [ln.split("\t") for ln in (case / "postProcessing/wbUmax/0/fieldMinMax.dat").read_text().splitlines()
            if ln and not ln.startswith("#")]
    umax = [float(x[4]) for x in rows]
    assert r["umax_max"] == pytest.approx(max(umax)) and r["umax_end"] == pytest.approx(umax[-1])
    assert 1e-4 < r["umax_max"] < 1.0  # capillary flow O(0.1), not the y of the min location (0.087)
    liq = [float(ln.split("\t")[1]) for ln in (case / "postProcessing/wbLiquid/0/volFieldValue.dat").read_text().splitlines()
           if ln and not ln.startswith("#")]
    assert r["liquid_drift_rel"] == pytest.approx(max(abs(v / liq[0] - 1) for v in liq), abs=1e-15)
    assert r["n_steps"] == round(s.t_end / s.dt)
    log = (case / "log.interFoam").read_text()
    co = [float(ln.split()[-1]) for ln in log.splitlines() if ln.startswith("Courant Number mean")]
    assert r["co_max"] == pytest.approx(max(co))  # fixed dt: printed = own-step Courant number
    assert r["dt_min_plus"] == pytest.approx(s.dt) and r["dt_max_plus"] == pytest.approx(s.dt)
    assert r["t_reached_plus"] == pytest.approx(s.t_end) and r["cpu_s"] > 0
    assert -1e-6 < r["alpha_min"] <= 0 and 1 <= r["alpha_max"] < 1 + 1e-6


@pytest.mark.openfoam
def test_thresholds_make_a_completed_run_unstable(stable_run):
    root, s, case = stable_run
    # max|U| beyond u_stable_max at t = 0.25 (a fieldMinMax row as v1912 writes it)
    c = _copy(case, root, "fast")
    _append(c / "postProcessing/wbUmax/0/fieldMinMax.dat",
            "0.25              \tmag(U)            \t0.0000000000e+00\t(1.0e-01 2.0e-02 0.0e+00)\t"
            "3.5000000000e+00\t(1.1e+00 3.0e-01 1.0e-02)\n")
    r = case_record(c)
    assert r["status"] == "unstable" and "max|U| 3.5 > u_stable_max 1" in r["reason"]
    assert r["blowup_t_plus"] == pytest.approx(0.25)
    assert math.isnan(r["umax_max"]) and math.isnan(r["liquid_drift_rel"])  # no numbers from it
    assert case_record(c, thresholds({"u_stable_max": 5.0}))["status"] == "stable"
    # liquid lost: 0.2% of the first value
    c = _copy(case, root, "leak")
    f = c / "postProcessing/wbLiquid/0/volFieldValue.dat"
    v0 = float([ln for ln in f.read_text().splitlines() if ln and not ln.startswith("#")][0].split("\t")[1])
    _append(f, f"0.25              \t{0.998 * v0:.10e}\n")
    r = case_record(c)
    assert r["status"] == "unstable" and "liquid drift 0.002 > liquid_drift_max 0.001" in r["reason"]
    assert case_record(c, thresholds({"liquid_drift_max": 0.01}))["status"] == "stable"
    # alpha overshoot in the solver log
    c = _copy(case, root, "alpha")
    _append(c / "log.interFoam", "Phase-1 volume fraction = 0.04  Min(alpha.water) = -0.02  Max(alpha.water) = 1.001\n")
    r = case_record(c)
    assert r["status"] == "unstable" and "alpha.water in [-0.02, 1]" in r["reason"]
    assert r["alpha_min"] == pytest.approx(-0.02)


@pytest.mark.openfoam
def test_failed_runs_are_failed_or_diverged_by_reason(stable_run):
    root, s, case = stable_run
    c = _copy(case, root, "meshfail")
    (c / "run_status.json").write_text(json.dumps({"status": "failed", "reason": "mesh: checkMesh failed"}))
    r = case_record(c)
    assert r["status"] == "failed" and r["reason"] == "mesh: checkMesh failed" and math.isnan(r["liquid_drift_rel"])
    c = _copy(case, root, "fpe")
    (c / "run_status.json").write_text(json.dumps({"status": "failed", "t_reached_plus": 0.15, "reason":
                                                   "interFoam diverged (floating point exception) at t+ = 0.15"}))
    r = case_record(c)
    assert r["status"] == "diverged" and r["blowup_t_plus"] == pytest.approx(0.15)
    assert math.isnan(r["umax_max"]) and math.isnan(r["V_b_end_plus"])
    (c / "run_status.json").unlink()
    r = case_record(c)
    assert r["status"] == "failed" and "did not start" in r["reason"]
    # an interrupted run (wetbridge.dns.run: run_interrupted.json, no run_status.json) has no result yet
    (c / "run_interrupted.json").write_text(json.dumps({"status": "interrupted", "t_reached_plus": 0.3, "reason":
                                                        "wall time limit 900 s exceeded (at t+ = 0.3); run again to resume"}))
    r = case_record(c)
    assert r["status"] == "failed" and r["reason"].startswith("interrupted, no result yet: wall time limit 900 s")
    assert r["t_reached_plus"] == pytest.approx(0.3) and math.isnan(r["umax_max"])


@pytest.mark.openfoam
def test_real_diverging_run_is_classified_diverged(tmp_path):
    """The stock interFoam on a body-fitted mesh (measured: |U| 3e4 after one step)."""
    if patched_interfoam_problem():
        pytest.skip("body-fitted meshes need the patched interFoam build")
    s, case = prepare(tmp_path, "blowup", **{**TINY, "mesh_type": "bodyfitted", "rho_ratio": 1000.0})
    st = run_case(case, poll=0.2, solver=STOCK_INTERFOAM)
    assert st["status"] == "failed", st
    r = case_record(case)
    assert r["status"] == "diverged", r
    assert r["blowup_t_plus"] <= 0.05 and r["t_reached_plus"] < s.t_end
    assert math.isnan(r["liquid_drift_rel"]) and math.isnan(r["umax_max"])


@pytest.mark.openfoam
def test_summary_map_and_script(stable_run, tmp_path):
    root, s, case = stable_run
    for name in ("fast",):
        c = _copy(case, root, name)
        _append(c / "postProcessing/wbUmax/0/fieldMinMax.dat",
                "0.25\tmag(U)\t0\t(0 0 0)\t2.0e+01\t(0 0 0)\n")
    df = summarise([root])
    assert set(df["case"]) >= {"ref", "fast"}
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, str(Path(__file__).resolve().parents[1] / "scripts/stability_summary.py"), str(out), json.dumps({"u_stable_max": 1.0}),
                        str(root)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    summ = pd.read_csv(out / "summary.csv")
    assert summ.set_index("case").loc["fast", "status"] == "unstable"
    assert (out / "map.png").stat().st_size > 1000 and (out / "map.csv").exists()
    assert json.loads((out / "summary.json").read_text())["counts"]["unstable"] >= 1


def test_map_largest_stable_dt_of_a_ladder():
    base = dict(mesh_type="bodyfitted", h1=0.1, h2=0.1, S=0.01, dx_over_h=0.33, mu_ratio=50.0, max_co=0.0)
    rows = []
    for Re, statuses in ((1.0, ["stable", "stable", "diverged", "stable"]), (100.0, ["unstable", "stable", "stable", "stable"]),
                         (1e4, ["stable"] * 4)):
        for dt, st in zip([0.005, 0.01, 0.02, 0.05], statuses):
            rows.append({**base, "Re": Re, "rho_ratio": 100.0, "dt": dt, "status": st,
                         "V_b_end_plus": 0.1 + dt if st == "stable" else np.nan, "umax_max": 0.1, "liquid_drift_rel": 1e-9})
    m = stability_map(pd.DataFrame(rows)).set_index("Re")
    # a stable dt+ above a diverged one does not count: "every smaller dt+ stable"
    assert m.loc[1.0, "dt_stable_max"] == 0.01 and m.loc[1.0, "dt_first_not_stable"] == 0.02
    assert math.isnan(m.loc[100.0, "dt_stable_max"]) and m.loc[100.0, "reference_status"] == "unstable"
    assert m.loc[1e4, "dt_stable_max"] == 0.05 and math.isnan(m.loc[1e4, "dt_first_not_stable"])
    assert m.loc[1e4, "Vb_spread_rel"] == pytest.approx((0.15 - 0.105) / 0.105)


def test_bad_config_gives_clear_messages(tmp_path):
    with pytest.raises(ConfigError) as e:
        validate({"stability": {"enabled": True, "u_stable_max": -1}})
    assert "stability.u_stable_max: -1 is out of range; allowed: 0 < value <= 1000" in str(e.value)
    with pytest.raises(ConfigError) as e:
        validate({"stability": {"enabled": True, "u_blowup": 3}})
    assert "unknown key(s) ['u_blowup']" in str(e.value) and "u_stable_max" in str(e.value)
    with pytest.raises(ConfigError) as e:
        validate({"stability": {"enabled": True, "liquid_drift_max": 2.0}})
    assert "stability.liquid_drift_max" in str(e.value)
    assert any("no '..'" in m for m in check_config({"enabled": True, "dns_dirs": ["../other"]}))
    assert any("twice" in m for m in check_config({"enabled": True, "dns_dirs": ["dns", "dns"]}))
    assert check_config({"enabled": True, "dns_dirs": ["dns", "../x"]}) and not check_config({"enabled": False})
    with pytest.raises(StabilityError, match="stability.dns_dirs: .* holds no DNS runs"):
        summarise([tmp_path / "nothing"])


def test_stability_study_dry_run_has_the_stage(tmp_path):
    repo = Path(__file__).resolve().parents[1]
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(repo / "Snakefile"), "-n", "-d", str(tmp_path),
                           "--configfile", str(repo / "workflow/studies/stability.yaml")],
                          cwd=repo, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "stability_summary" in proc.stdout and "results/stability/stability/summary.csv" in proc.stdout
    assert "closures_" not in proc.stdout and "dem_" not in proc.stdout
    # every case of the study's grids, each its own chain
    from wetbridge.config import load
    from wetbridge.dns.scene import expand_cases

    n = len(expand_cases(load(repo / "workflow/studies/stability.yaml")["dns"]))
    assert n >= 90 and proc.stdout.count("rule dns_run:") == n
