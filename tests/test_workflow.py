"""The Snakemake workflow from the outside: dry run of the default study, one analysis target, a DNS
case run from another directory and extended in t_end."""
import json
import shutil
import subprocess
import sys

import pandas as pd
import pytest
import yaml

from conftest import REPO

SNAKEMAKE = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile")]


def _run(args, cwd):
    return subprocess.run(SNAKEMAKE + args, cwd=cwd, capture_output=True, text=True, timeout=600)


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


def test_dns_case_run_from_another_directory_and_extended_in_t_end(tmp_path):
    """snakemake -d <elsewhere> with the real interFoam: the case is extracted (dns_finish finds
    its extractor next to itself), and raising t_end continues the run from its last fields."""
    if shutil.which("interFoam") is None:
        pytest.skip("OpenFOAM not installed")
    study = {"study": {"name": "ext", "results": "res"}, "analysis": {"enabled": False},
             "closures": {"enabled": False}, "dem": {"enabled": False},
             "dns": {"enabled": True, "cases": [{"name": "c"}], "verification": {"dx_over_h": []},
                     "defaults": {"h1": 0.1, "h2": 0.1, "S": 0.01, "mesh_type": "cartesian", "dx_over_h": 0.5,
                                  "domain": 2.0, "t_end": 0.1, "sample_interval": 0.05}}}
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
