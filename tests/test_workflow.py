"""The Snakemake workflow from the outside: dry run of the default study, one analysis target and
its report, a DNS case run from another directory and extended in t_end, a study file that is the
whole study, failed cases in failures.csv whatever stage failed, reruns exactly when what a rule
uses changes (code, data, params)."""
import copy
import json
import os
import re
import shutil
import subprocess
import sys
import time

import pandas as pd
import pytest
import yaml

from conftest import REPO

SNAKEMAKE = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile")]


def _run(args, cwd, snakefile=None):
    cmd = SNAKEMAKE if snakefile is None else [sys.executable, "-m", "snakemake", "-s", str(snakefile)]
    return subprocess.run(cmd + args, cwd=cwd, capture_output=True, text=True, timeout=600)


def _planned(proc) -> dict:
    """{rule: number of jobs} of a dry run's job table ({} for "Nothing to be done")."""
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = proc.stdout + proc.stderr
    if "Nothing to be done" in out:
        return {}
    table = out.split("Job stats:", 1)[1].split("total", 1)[0]
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)\s*$", table, flags=re.M)}


#: a complete tiny DNS case (every key a case must state, wetbridge.dns.REQUIRED_KEYS): a coarse
#: Cartesian mesh, a few seconds of the stock interFoam
TINY_CASE = {"R1": 1.0, "R2": 1.0, "h1": 0.1, "h2": 0.1, "S": 0.01, "Re": 1.0, "rho_ratio": 100.0, "mu_ratio": 50.0,
             "mesh_type": "cartesian", "dx_over_h": 0.5, "dt": 5.0e-3, "domain": 2.0, "t_end": 0.1,
             "sample_interval": 0.05}


def _dns_study(name, cases, **sections):
    study = {"study": {"name": name, "results": "res"}, "analysis": {"enabled": False},
             "dns": {"enabled": True, "defaults": dict(TINY_CASE), "cases": cases}}
    study.update(sections)
    return study


def _write(path, study):
    path.write_text(yaml.safe_dump(study, sort_keys=False))
    return path


def test_dry_run_of_the_default_study_lists_every_stage(tmp_path):
    proc = _run(["-n", "-d", str(tmp_path)], REPO)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = proc.stdout
    for rule in ("analysis_timescales", "analysis_geometry", "analysis_rupture_work", "analysis_collisions",
                 "analysis_capillary_check"):
        assert rule in out
    assert "dns_" in out and "closures_" in out and "dem_" in out


def test_timescales_target_writes_the_table(tmp_path):
    proc = _run(["results/analysis/timescales.csv", "--cores", "1", "-d", str(tmp_path)], REPO)
    assert proc.returncode == 0, proc.stderr[-2000:]
    table = pd.read_csv(tmp_path / "results/analysis/timescales.csv")
    assert list(table.columns) == ["table", "liquid", "R1_m", "R_r", "rho_p", "h0_plus", "t_ref_s", "t_acc_plus",
                                   "t_cross_plus", "Oh"]
    assert table.groupby("table").size().to_dict() == {4.2: 20, 4.3: 5, 5.3: 15}
    # no temporary or partial file is left beside the result
    assert not [p for p in (tmp_path / "results/analysis").iterdir() if p.name.startswith(".")]


def test_report_holds_the_study_figures_with_captions(tmp_path):
    """`snakemake --report` on a finished one-product study: the figure is in it, with its caption."""
    cfg = _write(tmp_path / "s.yaml", {"study": {"name": "rep", "results": "res"},
                                       "analysis": {"products": ["timescales"]}})
    proc = _run(["--cores", "1", "-d", str(tmp_path), "--config", f"study={cfg}"], REPO)
    assert proc.returncode == 0, proc.stderr[-2000:]
    proc = _run(["--report", str(tmp_path / "report.html"), "-d", str(tmp_path), "--config", f"study={cfg}"], REPO)
    assert proc.returncode == 0, proc.stderr[-2000:]
    html = (tmp_path / "report.html").read_text()
    assert "fig4_25_t_cross.png" in html
    assert "Analysis product" in html  # workflow/report/analysis.rst


def test_every_stage_with_figures_marks_them_for_the_report():
    """Dry check: each rule file that writes a figure marks it with report() (common.smk: reported)."""
    for smk in ("analysis", "dns", "closures", "dem", "convergence", "stability"):
        text = (REPO / "workflow/rules" / f"{smk}.smk").read_text()
        assert "report(" in text or "reported(" in text, smk
    for rst in re.findall(r'"(\w+\.rst)"', "".join(p.read_text() for p in (REPO / "workflow/rules").glob("*.smk"))):
        assert (REPO / "workflow/report" / rst).is_file(), rst


def test_dns_case_run_from_another_directory_and_extended_in_t_end(tmp_path):
    """snakemake -d <elsewhere> with the real interFoam: the case is extracted (dns_finish finds
    its extractor next to itself), and raising t_end continues the run from its last fields."""
    if shutil.which("interFoam") is None:
        pytest.skip("OpenFOAM not installed")
    study = _dns_study("ext", [{"name": "c"}])
    for t_end, resumed in ((0.1, None), (0.2, 0.1)):
        study["dns"]["defaults"]["t_end"] = t_end
        cfg = tmp_path / f"study_{t_end:g}.yaml"
        cfg.write_text(yaml.safe_dump(study))
        proc = _run(["--cores", "1", "-d", str(tmp_path), "--configfile", str(cfg)], REPO)
        assert proc.returncode == 0, proc.stderr[-3000:]
        st = json.loads((tmp_path / "res/dns/c/status.json").read_text())
        assert st["status"] == "ok", st
        assert st["resumed_from_t_plus"] == (pytest.approx(resumed) if resumed else None)
        frame = pd.read_csv(tmp_path / "res/dns/c/bridge.csv")
        assert frame["t_plus"].iloc[-1] == pytest.approx(t_end)
    assert frame["t_plus"].round(6).tolist() == [0.05, 0.1, 0.15, 0.2]
    assert (tmp_path / "res/dns/work/c/log.interFoam").read_text().count("Starting time loop") == 2


def test_a_study_file_is_the_whole_study(tmp_path):
    """A study file (--configfile or --config study=FILE) plus the schema defaults is the study:
    config.yaml's DEM, analysis, verification spheres and wall_limit 900 are not merged in."""
    cfg = _write(tmp_path / "s.yaml", _dns_study("whole", [{"name": "c"}]))
    for how in (["--configfile", str(cfg)], ["--config", f"study={cfg}"]):
        plan = _planned(_run(["-n", "-p", "-d", str(tmp_path)] + how, REPO))
        assert set(plan) == {"dns_render", "dns_mesh", "dns_initialise", "dns_run", "dns_extract", "dns_failures",
                             "all"}, plan
    out = _run(["-n", "-p", "-d", str(tmp_path), "--config", f"study={cfg}"], REPO).stdout
    assert '"wall_limit":1800' in out  # the schema default, not the demo's 900
    demo = _planned(_run(["-n", "-d", str(tmp_path)], REPO))  # no study file: config.yaml
    assert "dem_binary" in demo and "dns_verification" in demo


def _script(name, *args, cwd):
    proc = subprocess.run([sys.executable, str(REPO / "scripts" / name), *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, f"{name} exited {proc.returncode}: {proc.stderr[-2000:]}"
    return proc


def test_every_failing_stage_writes_its_failed_form_and_reaches_failures_csv(tmp_path):
    """Render, mesh, initialisation and extraction failures: each script exits 0 with its outputs in
    a failed form, the next stages pass the reason on, and failures.csv names the stage (the run
    stage: the real-solver test below)."""
    scene = json.dumps({"name": "x", **TINY_CASE})
    work, out, mesh = tmp_path / "work", tmp_path / "out", tmp_path / "meshes"
    # render: a scene the Scene class refuses
    _script("dns_prepare.py", "render", work / "render", json.dumps({"h1": -1.0}), cwd=tmp_path)
    # mesh: blockMesh cannot run a scene the mesh layout refuses (its case renders fine)
    _script("dns_prepare.py", "mesh", mesh / "bad", json.dumps({"h1": 0.75}), cwd=tmp_path)
    for case in ("mesh", "initialise", "extract"):
        _script("dns_prepare.py", "render", work / case, scene, cwd=tmp_path)
    (mesh / "empty").mkdir(parents=True)
    (mesh / "empty" / "mesh.json").write_text("{}")  # a mesh record without a mesh: initialisation fails
    for case, m in (("render", "bad"), ("mesh", "bad"), ("initialise", "empty")):
        _script("dns_prepare.py", "init", work / case, mesh / m, cwd=tmp_path)
        _script("dns_run.py", work / case, "{}", cwd=tmp_path)
    (work / "extract" / "run_status.json").write_text(json.dumps({"case": "extract", "status": "ok"}))  # no fields
    for case in ("render", "mesh", "initialise", "extract"):
        _script("dns_finish.py", work / case, out / case, cwd=tmp_path)
        for f in ("bridge.csv", "case.json", "bridge.png", "status.json"):
            assert (out / case / f).is_file(), (case, f)
    _script("dns_failures.py", out / "failures.csv", *[out / c / "status.json" for c in ("render", "mesh",
                                                                                          "initialise", "extract")],
            cwd=tmp_path)
    table = pd.read_csv(out / "failures.csv").set_index("case")
    assert table["stage"].to_dict() == {"render": "render", "mesh": "mesh", "initialise": "initialise",
                                        "extract": "extract"}
    assert "h1=-1.0" in table.loc["render", "reason"] and "h1=0.75" in table.loc["mesh", "reason"]


def test_failed_job_in_failures_csv_and_reruns_exactly_on_used_changes(tmp_path):
    """Two cases with the real interFoam; b's init.json is corrupt before its run (dns_run.py then
    failed outside its handler): the sweep goes on, failures.csv lists b. Then the plans: the same
    study restated (other key order, a default written out) has nothing to do; a longer t_end
    reruns exactly the chain after the mesh (render, initialise, run, extract, failures) per case,
    not blockMesh."""
    if shutil.which("interFoam") is None:
        pytest.skip("OpenFOAM not installed")
    study = _dns_study("fail", [{"name": "a"}, {"name": "b", "h1": 0.09}])
    cfg = _write(tmp_path / "s.yaml", study)
    base = ["-d", str(tmp_path), "--config", f"study={cfg}"]
    proc = _run(["--cores", "1", "res/dns/work/b/init.json"] + base, REPO)
    assert proc.returncode == 0, proc.stderr[-3000:]
    (tmp_path / "res/dns/work/b/init.json").write_text('{"cells": 12')  # corrupt
    proc = _run(["--cores", "1", "--keep-going"] + base, REPO)
    assert proc.returncode == 0, proc.stderr[-3000:]
    fails = pd.read_csv(tmp_path / "res/dns/failures.csv")
    assert fails["case"].tolist() == ["b"] and fails["stage"].tolist() == ["run"]
    assert "init.json" in fails["reason"][0] or "JSONDecodeError" in fails["reason"][0]
    assert json.loads((tmp_path / "res/dns/a/status.json").read_text())["status"] == "ok"

    assert _planned(_run(["-n"] + base, REPO)) == {}
    restated = copy.deepcopy(study)
    restated["dns"]["defaults"] = dict(reversed(list(study["dns"]["defaults"].items())))
    restated["dns"]["run"] = {"wall_limit": 1800, "check_every": 5.0}  # the schema defaults, written out
    restated = {k: restated[k] for k in reversed(list(restated))}
    cfg2 = _write(tmp_path / "restated.yaml", restated)
    assert _planned(_run(["-n", "-d", str(tmp_path), "--config", f"study={cfg2}"], REPO)) == {}

    longer = copy.deepcopy(study)
    longer["dns"]["defaults"]["t_end"] = 0.2
    cfg3 = _write(tmp_path / "longer.yaml", longer)
    plan = _planned(_run(["-n", "-d", str(tmp_path), "--config", f"study={cfg3}"], REPO))
    assert plan == {"dns_render": 2, "dns_initialise": 2, "dns_run": 2, "dns_extract": 2, "dns_failures": 1, "all": 1}


def _copy_repo(dst):
    """What the workflow reads of a checkout (the build linked, not copied)."""
    dst.mkdir()
    for name in ("Snakefile", "config.yaml"):
        shutil.copy2(REPO / name, dst / name)
    for name in ("workflow", "scripts", "src", "templates"):
        shutil.copytree(REPO / name, dst / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    if (REPO / "build").exists():
        os.symlink((REPO / "build").resolve(), dst / "build")
    return dst


def test_code_and_data_edits_rerun_exactly_their_dependents(tmp_path):
    """In a copy of the checkout with every output in place (newer than the code): nothing to do; an
    edit of src/wetbridge/fitting/collapse.py reruns the two closures jobs; an edit of
    src/wetbridge/data/timescale_tables.csv (read by wetbridge.timescales) reruns
    analysis_timescales only; an edit of the published closures reruns the closures jobs."""
    repo = _copy_repo(tmp_path / "repo")
    study = _dns_study("deps", [{"name": "a"}, {"name": "b", "h1": 0.09}],
                       analysis={"enabled": True, "products": ["timescales", "geometry"]}, closures={"enabled": True})
    cfg = _write(tmp_path / "s.yaml", study)
    wd = tmp_path / "wd"
    base = ["-d", str(wd), "--config", f"study={cfg}"]
    summary = _run(["--summary"] + base, repo, repo / "Snakefile")
    assert summary.returncode == 0, summary.stderr[-3000:]
    now = time.time()
    for f in repo.rglob("*"):  # the checkout older than every output; outputs all of one age
        if f.is_file() and not f.is_symlink():
            os.utime(f, (now - 1000, now - 1000))
    for line in summary.stdout.splitlines()[1:]:
        f = wd / line.split("\t")[0]
        f.parent.mkdir(parents=True, exist_ok=True)
        f.touch()
        os.utime(f, (now, now))

    def plan_after(edit=None):
        if edit is None:
            return _planned(_run(["-n"] + base, repo, repo / "Snakefile"))
        path = repo / edit
        text = path.read_text()
        path.write_text(text + "\n# edited\n")
        try:
            return _planned(_run(["-n"] + base, repo, repo / "Snakefile"))
        finally:
            path.write_text(text)
            os.utime(path, (now - 1000, now - 1000))

    assert plan_after() == {}
    assert plan_after("src/wetbridge/fitting/collapse.py") == {"closures_fit_cases": 1, "closures_fit_sweep": 1, "all": 1}
    assert plan_after("src/wetbridge/data/timescale_tables.csv") == {"analysis_timescales": 1, "all": 1}
    # the published closures: the fits, and bridge.png of each case (it draws their prediction,
    # wetbridge.dns.outputs), not the meshes or the runs
    assert plan_after("src/wetbridge/data/published_closures.yaml") == {"dns_extract": 2, "dns_failures": 1,
                                                                         "closures_fit_cases": 1,
                                                                         "closures_fit_sweep": 1, "all": 1}


def test_a_checkout_without_the_build_validates_and_plans(tmp_path):
    """A checkout without build/ (a login node, a fresh clone): validation passes and says what a run
    would need, `snakemake -n` plans the default study with the jobs that build the patched interFoam
    and the LIGGGHTS extension first; the jobs that use them depend on them, the others do not."""
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=REPO, capture_output=True,
                           text=True, check=True).stdout.split()
    checkout = tmp_path / "checkout"
    for f in files:
        if f.startswith(("build/", "results/", ".venv/")) or not (REPO / f).is_file():
            continue
        (checkout / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / f, checkout / f)
    assert not (checkout / "build").exists()
    env = {k: v for k, v in os.environ.items() if k not in ("WETBRIDGE_PATCHED_INTERFOAM", "PYTHONPATH")}
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-n", "-d", str(tmp_path / "work")], cwd=checkout,
                          env=env, capture_output=True, text=True, timeout=600)
    plan = _planned(proc)
    out = proc.stdout + proc.stderr
    assert "not built yet: dns: cases mono_S0.01_sym, mono_h0.07-0.1_S0, poly_Rr0.65" in out, out[-3000:]
    assert "not built yet: dem, cfddem and sandbox: the runs need" in out
    assert plan["dns_solver"] == 1 and plan["dem_build"] == 1, plan
    # the same jobs as with the build (config.yaml's 42) plus the two that make it
    assert sum(plan.values()) - plan["dns_solver"] - plan["dem_build"] == 42, plan
    # the DAG: the body-fitted runs wait for dns_solver, the DEM runs for dem_build
    dag = subprocess.run([sys.executable, "-m", "snakemake", "--rulegraph", "-d", str(tmp_path / "work")],
                         cwd=checkout, env=env, capture_output=True, text=True, timeout=600)
    assert dag.returncode == 0, dag.stderr[-2000:]
    ids = dict(re.findall(r'(\d+)\[label = "(\w+)"', dag.stdout))
    edges = {(ids[a], ids[b]) for a, b in re.findall(r"(\d+) -> (\d+)", dag.stdout)}
    assert ("dns_solver", "dns_run") in edges and ("dem_build", "dem_bed") in edges
    assert ("dem_build", "cfddem_run") in edges
    assert not any(a in ("dns_solver", "dem_build") and b.startswith(("analysis_", "dns_render", "dns_mesh"))
                   for a, b in edges)
