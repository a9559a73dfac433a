"""The regime map end to end: the thesis-ch6 study's dry run, a tiny sweep through snakemake
(real LIGGGHTS, fix wet/bridge + wetbridge/gas), the stop rule ending a run early, bad sweep
input stopped before any job."""
import copy
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from wetbridge.cfddem import Run, expand_runs, run_from_dict, run_stage
from wetbridge.config import ConfigError, read_yaml, validate
from wetbridge.dem import runner
from wetbridge.regime.verdict import VERDICTS

REPO = Path(__file__).resolve().parents[1]
needs_ext = pytest.mark.skipif(not runner.extension_available(), reason="LIGGGHTS extension not built")
# a small wet bed: 330 particles in 12 x 24 x 12 d_p, 3 x 6 x 3 gas cells
TINY = dict(box=[12, 24, 12], box_unit="d_p", cells=[3, 6, 3], h0_plus=0.036, v_rms=0.05, t_end=0.2,
            sample_every=0.01, vtk_every=0.1, restart_every=0.1)


def _snakemake(cfg: dict, tmp_path, *args, timeout=600):
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return subprocess.run([sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "-d", str(tmp_path),
                           "--configfile", str(path), *args], capture_output=True, text=True, timeout=timeout)


def _only_cfddem(cfddem: dict) -> dict:
    cfg = read_yaml(REPO / "workflow" / "studies" / "thesis-ch6.yaml")
    cfg["study"] = {"name": "t", "results": "results"}
    cfg["cfddem"] = cfddem
    return cfg


def test_thesis_ch6_dry_run_lists_every_run():
    """The study file alone (complete: every section given) lists one cfddem_run per run of its
    runs and sweeps (Bo x BoCa x h0+ x model map, retention, sedimentation), one summary, one map."""
    study = REPO / "workflow" / "studies" / "thesis-ch6.yaml"
    cfg = read_yaml(study)
    runs = expand_runs(cfg["cfddem"])
    models = {r.model for r in runs}
    h0s = {r.h0_plus for r in runs if r.name.startswith("map_")}
    assert models == {"A", "B", "C", "dry"} and h0s == {0.0037, 0.0154, 0.036, 0.1}
    assert max(r.Bo for r in runs) == 220.0 and max(r.BoCa for r in runs) == 1000.0
    assert sum(r.name.startswith("map_") for r in runs) == 6 * 4 * 4 * 3
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "-n", "-d", str(REPO),
                           "--configfile", str(study)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    counts = dict(re.findall(r"^(\w+)\s+(\d+)$", proc.stdout, flags=re.M))
    assert int(counts["cfddem_run"]) == len(runs) == 315
    assert int(counts["regime_map"]) == 1 and int(counts["cfddem_summary"]) == 1
    for r in runs:
        assert f"results/thesis-ch6/cfddem/{r.name}/summary.json" in proc.stdout
    # per-run SLURM resources from the scene: 64150 particles x 5.1e6 steps
    assert re.search(r"runtime=\d{4,}, .*mem_mb=\d+", proc.stdout)


@pytest.mark.parametrize("sweep, key", [
    ({"name": "s", "Bo": [10.0, -1.0]}, "Bo"),
    ({"name": "s", "BoCa": []}, "BoCa"),
    ({"name": "s", "model": ["A", "E"]}, "model"),
    ({"name": "s", "h0_plus": [0.036, 0.5]}, "h0_plus"),
    ({"name": "bad name", "Bo": [1.0, 2.0]}, "name"),
    ({"name": "s", "Boo": [1.0]}, "Boo"),
])
def test_bad_sweep_input_names_the_key(sweep, key):
    cfg = _only_cfddem({"enabled": True, "defaults": dict(TINY), "sweeps": [sweep]})
    with pytest.raises(ConfigError) as exc:
        validate(cfg)
    msg = str(exc.value)
    assert key in msg and "cfddem" in msg, msg


def test_bad_sweep_stops_snakemake_before_any_job(tmp_path):
    cfg = _only_cfddem({"enabled": True, "defaults": dict(TINY), "sweeps": [{"name": "s", "Bo": [10.0, 0.0]}]})
    proc = _snakemake(cfg, tmp_path, "--cores", "1")
    assert proc.returncode != 0
    assert "Bo" in proc.stderr and "s_Bo0" in proc.stderr, proc.stderr[-2000:]
    assert "rule cfddem_run" not in proc.stdout + proc.stderr and not (tmp_path / "results").exists()


@needs_ext
def test_tiny_sweep_writes_the_map(tmp_path):
    """2 cells (Bo 10, BoCa 1 and 100) x models A and C through snakemake: regime_map.csv has one row
    per cell with the slip of each model equal to its run's steady estimate, a verdict of the rule,
    and the figures exist."""
    cfg = _only_cfddem({"enabled": True, "defaults": dict(TINY), "runs": [],
                        "sweeps": [{"name": "m", "model": ["A", "C"], "Bo": 10.0, "BoCa": [1.0, 100.0]}]})
    proc = _snakemake(cfg, tmp_path, "--cores", "2")
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = tmp_path / "results" / "regime"
    cells = pd.read_csv(out / "regime_map.csv")
    for col in ("Bo", "BoCa", "slip_A", "slip_A_hw", "slip_C", "slip_C_hw", "spanning_A", "spanning_C", "verdict",
                "reason", "retention"):
        assert col in cells.columns, col
    assert sorted(cells.BoCa) == [1.0, 100.0] and set(cells.Bo) == {10.0}
    assert set(cells.verdict) <= set(VERDICTS)
    for row in cells.itertuples():
        for m in ("A", "C"):
            boca = f"{row.BoCa:g}"
            s = json.loads((tmp_path / "results" / "cfddem" / f"m_BoCa{boca}_model{m}" / "summary.json").read_text())
            # the map's slip (m/s) is the run's steady mean over v_t times v_t (0.5 m/s): written %.6g
            assert getattr(row, f"slip_{m}") == pytest.approx(s["steady"]["mean"] * 0.5, rel=1e-5)
            assert s["stop"]["reason"] in ("tolerance", "t_end")
    for f in ("regime_map.png", "slip_vs_Bo.png", "slip_vs_BoCa.png", "liquid_partition.png"):
        assert (out / f).stat().st_size > 5000, f
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 4 and (runs.t_stop <= runs.t_end + 1e-9).all()
    d = tmp_path / "results" / "cfddem" / "m_BoCa1_modelC"
    run = run_from_dict(json.loads((d / "summary.json").read_text())["run"])
    agg = pd.read_csv(d / "agglomerates.csv")
    assert agg.step.tolist() == list(range(run.vtk_steps, run.n_steps + 1, run.vtk_steps))   # one per output
    assert (agg.largest >= 1).all() and (agg.clusters <= 330).all()


@needs_ext
def test_stop_rule_ends_a_run_early(tmp_path):
    """A dry suspension with the gas phase reaches its steady slip within about a t_ref (its slip
    series has a correlation time of ~0.6 t_ref, a few samples 0.2 t_ref apart); with a loose
    absolute tolerance (0.5 v_t) and batches of one autocorrelation time the stop rule ends it
    once it has its 100 samples (~20 t_ref), long before t_end, records why, and a second call
    (the rule rebuilt from the series on disk) runs nothing more and gives the same record."""
    run = Run(**{**TINY, "box": (12, 24, 12), "cells": (3, 6, 3), "name": "stop", "model": "dry", "dt_p": 5.0e-6,
                 "t_end": 80.0, "sample_every": 0.2, "vtk_every": 2.0, "restart_every": 2.0,
                 "steady": {"stop": True, "tol": 0.5, "relative": False, "min_batch_tau": 1.0}})
    s = run_stage(run, tmp_path / "out")
    st = s["stop"]
    assert st["reason"] == "tolerance" and st["stopped"], st
    assert s["t_over_tref_end"] < 0.5 * s["t_over_tref_t_end"], (s["t_over_tref_end"], s["t_over_tref_t_end"])
    assert st["halfwidth"] <= 0.5 and st["n_used"] / st["batches"] >= st["tau"] and st["steady"]
    df = pd.read_csv(tmp_path / "out" / "slip.csv")
    assert df.t_over_tref.iloc[-1] == pytest.approx(s["t_over_tref_end"], rel=1e-12)
    again = run_stage(run, tmp_path / "out")
    assert again["timing"]["cpu_s"] == 0.0 and again["stop"]["t_stop"] == st["t_stop"]
    assert again["stop"]["mean"] == pytest.approx(st["mean"], rel=1e-12)


@needs_ext
def test_agglomerates_of_a_two_rank_run_are_its_bridges(tmp_path):
    """The agglomerates come from the restart file read serially: a 2-rank run gives the bonds of the
    serial run (the same placement and, over 0.1 t_ref, the same bridges), and every bridge the fix
    counts is a bond (bonds = bridges + touching pairs without a bridge >= bridges)."""
    base = dict(box=(12, 24, 12), box_unit="d_p", cells=(3, 6, 3), model="C", Bo=100.0, BoCa=1.0, v_rms=0.3,
                t_end=0.1, sample_every=0.01, vtk_every=0.05, restart_every=0.05)
    out = [run_stage(Run(name=f"r{n}", nprocs=n, **base), tmp_path / f"r{n}") for n in (1, 2)]
    for s in out:
        bridges = round(s["bridges_per_particle_final"] * s["derived"]["n_particles"] / 2)
        assert bridges > 100 and s["agglomerates_final"]["bonds"] >= bridges
    assert out[1]["agglomerates_final"]["bonds"] == out[0]["agglomerates_final"]["bonds"]
    assert out[1]["agglomerates_final"]["clusters"] == out[0]["agglomerates_final"]["clusters"]
