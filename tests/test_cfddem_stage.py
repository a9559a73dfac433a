"""The CFD-DEM pipeline stage (wetbridge.cfddem) with the real LIGGGHTS: placement, derived
parameters, rendering, liquid conservation in a wet periodic bed, resume after a kill, the
coupled gas-particle run (momentum balance), the outputs, the config checks and the rule."""
import copy
import json
import math
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from conftest import REPO
from wetbridge.cfddem import OUTPUTS, check_config, run_stage
from wetbridge.cfddem import case as case_mod
from wetbridge.cfddem.scene import MIN_CENTRE_DISTANCE, Run, expand_runs, place_particles, wet_mask
from wetbridge.config import ConfigError, read_yaml, validate
from wetbridge.dem import runner

needs_ext = pytest.mark.skipif(not runner.extension_available(), reason="LIGGGHTS extension not built")


def _gas_fix_built() -> bool:
    lib = runner.LIBRARY
    return lib.exists() and b"wetbridge/gas" in lib.read_bytes()


needs_gas = pytest.mark.skipif(not _gas_fix_built(), reason="fix wetbridge/gas is not in the extension")

#: a small wet bed: 330 particles in 12 x 24 x 12 d_p, phi_p 0.05, random velocities so that
#: bridges form and rupture within a few thousand steps
SMALL = dict(name="small", box=(12, 24, 12), box_unit="d_p", cells=(3, 6, 3), phi_p=0.05, model="C", Bo=10.0,
             BoCa=10.0, h0_plus=0.036, v_rms=0.3, t_end=0.1, sample_every=0.002, vtk_every=0.05)


def _min_image_distances(pos, box):
    """All pair distances with the minimum-image convention (brute force, independent of cKDTree)."""
    d = pos[:, None, :] - pos[None, :, :]
    d -= box * np.round(d / box)
    r = np.sqrt((d**2).sum(-1))
    r[np.diag_indices(len(pos))] = np.inf
    return r


# ------------------------------------------------------------------ scene
def test_placement_periodic_no_overlap_deterministic():
    run = Run(**{**SMALL, "phi_p": 0.2})
    pos = place_particles(run)
    box = np.array(run.box_m)
    # N = phi_p V_box / V_p, rounded: 0.2 * 12*24*12 / (pi/6) = 1320.2
    assert len(pos) == round(0.2 * 12 * 24 * 12 / (math.pi / 6)) == 1320
    assert (pos >= 0).all() and (pos < box).all()
    assert _min_image_distances(pos, box).min() >= MIN_CENTRE_DISTANCE * run.d_p * (1 - 1e-12)
    assert np.array_equal(pos, place_particles(run))
    other = place_particles(Run(**{**SMALL, "phi_p": 0.2, "seed": 2}))
    assert not np.allclose(pos, other)
    # homogeneous: each half of the long side holds half the particles within 5 sigma of binomial
    n_low = (pos[:, 1] < 0.5 * box[1]).sum()
    assert abs(n_low - 660) < 5 * math.sqrt(1320 * 0.25)


def test_derived_values_at_table_6_2():
    run = Run(Bo=10.0, BoCa=100.0)
    d = run.derived()
    # Table 6.2 prints the normal damping 3.43e-6 kg/s for k_n 2.05 N/m and e 0.9 (3 digits)
    assert d["gamma_n"] == pytest.approx(3.43e-6, rel=2e-3)
    # sigma = Bo d_p^2 rho_p g / 6, mu_l = BoCa d_p^2 rho_p g / (6 v_t), numbers worked by hand
    assert d["sigma"] == pytest.approx(10 * 1.45e-4**2 * 1600 * 9.81 / 6, rel=1e-14)
    assert d["sigma"] == pytest.approx(5.50014e-4, rel=1e-6)
    assert d["mu_l"] == pytest.approx(100 * 5.50014e-5 / 0.5, rel=1e-6)
    # Table 6.2: Re_p 6.61, Fr 176, ~64k particles in 8 x 32 x 8 mm at phi_p 0.05, t_ref 0.051 s
    assert d["Re_p"] == pytest.approx(6.61, abs=0.01)
    assert d["Fr"] == pytest.approx(176, abs=0.5)
    assert d["n_particles"] == pytest.approx(64150, abs=5)
    assert d["t_ref"] == pytest.approx(0.0509684, rel=1e-5)
    # the restitution coefficient of the damped oscillator with that damping is e again
    m = 0.5 * d["m_p"]
    w = math.sqrt(run.k_n / m - (d["gamma_n"] / (2 * m)) ** 2)
    assert math.exp(-d["gamma_n"] / (2 * m) * math.pi / w) == pytest.approx(0.9, rel=1e-12)


def test_wet_share_and_spot():
    run = Run(**{**SMALL, "liquid": "wetted_fraction", "wet_fraction": 0.25})
    pos = place_particles(run)
    m = wet_mask(run, pos)
    assert m.sum() == round(0.25 * len(pos))
    spot = wet_mask(Run(**{**SMALL, "liquid": "wet_spot", "wet_fraction": 0.25}), pos)
    assert spot.sum() == m.sum()
    box = np.array(run.box_m)
    d = pos - 0.5 * box
    r = np.sqrt(((d - box * np.round(d / box)) ** 2).sum(1))
    assert r[spot].max() <= r[~spot].min()                    # the spot is the ball nearest the centre
    assert wet_mask(Run(**SMALL), pos).all()
    assert not wet_mask(Run(**{**SMALL, "model": "dry"}), pos).any()


def test_rendered_input_has_the_physics(tmp_path):
    run = Run(**SMALL)
    inp = case_mod.prepare(tmp_path, run).read_text()
    d = run.derived()
    assert "boundary p p p" in inp and "read_data data.lmp" in inp
    assert "fix gravi all gravity 9.81 vector 0.0 -1.0 0.0" in inp
    assert "wet/bridge model C" in inp and "film_type 0.036 0.0" in inp
    assert "wetbridge/gas grid 3 6 3 rho_g 2.28 mu_g 2.5e-05 couple_every 10 gravity 0.0 -9.81 0.0" in inp
    contact = (tmp_path / "contact.in").read_text()
    assert "hooke/stiffness" in contact and repr(d["gamma_n"]) in contact
    data = (tmp_path / "data.lmp").read_text()
    assert f"{run.n_particles} atoms" in data
    assert "# wetbridge: fresh\nread_data data.lmp\n# wetbridge: end" in inp and "\nrun " not in inp
    # the input does not depend on t_end: a longer run continues the same case
    case_mod.prepare(tmp_path, Run(**{**SMALL, "t_end": 0.5}))
    assert (tmp_path / "in.liggghts").read_text() == inp
    # a resumed case may not change its physics
    with pytest.raises(ValueError, match="Bo"):
        case_mod.prepare(tmp_path, Run(**{**SMALL, "Bo": 11.0}))


# ------------------------------------------------------------------ pure DEM (no gas)
@needs_ext
def test_liquid_conserved_in_wet_periodic_bed_under_gravity(tmp_path):
    """Model C, 330 particles, 5100 steps: hundreds of bridges form and rupture; the total liquid
    stays the initial film liquid N 4/3 pi R^3 ((1+h0+)^3 - 1) (6.6) to 1e-12 (relative; the series
    prints 15 digits, round-off of the fix's transfers is ~1e-15)."""
    run = Run(**{**SMALL, "gas": False})
    s = run_stage(run, tmp_path / "out")
    df = pd.read_csv(tmp_path / "out" / "slip.csv")
    R = 0.5 * run.d_p
    L0 = run.n_particles * 4.0 / 3.0 * math.pi * R**3 * ((1 + 0.036) ** 3 - 1)
    assert s["liquid_initial_m3"] == pytest.approx(L0, rel=1e-13)
    assert np.abs(df.total_liquid_m3 / L0 - 1).max() < 1e-12
    assert df.bridges_formed.iloc[-1] > 200 and df.bridges_ruptured.iloc[-1] > 150, df.iloc[-1]
    assert df.bridge_liquid_m3.max() > 0
    # free fall of the whole bed: the mean particle velocity is -g t (no gas, no walls)
    assert df.v_part_y.to_numpy() == pytest.approx(-9.81 * df.t_s.to_numpy(), rel=1e-9)
    for f in OUTPUTS:
        assert (tmp_path / "out" / f).stat().st_size > 0


@needs_ext
def test_killed_run_resumes_from_its_last_restart(tmp_path):
    """The stage script killed (SIGKILL, LIGGGHTS dies with it) after its first restart file; the
    same command resumes from it and ends with the series of an uninterrupted run: every sample
    step once, liquid conserved to 1e-12 across the resume, wet/bridge's counters continued."""
    run = Run(**{**SMALL, "gas": False, "t_end": 1.0, "sample_every": 0.01, "vtk_every": 0.1, "restart_every": 0.05})
    out = tmp_path / "out"
    cmd = [sys.executable, "-u", str(REPO / "scripts" / "cfddem_run.py"), "run", str(out), json.dumps(run.to_dict())]
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env, text=True)
    restart = out / "case" / "restart.liggghts"
    t0 = time.time()
    while time.time() - t0 < 120 and proc.poll() is None and not restart.exists():
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be killed: make it longer"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    time.sleep(0.5)                                            # the solver follows its parent
    assert not (out / "summary.json").exists()
    res = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    resumed = re.search(r"resuming from the restart file at step (\d+)", res.stdout)
    assert resumed and 0 < int(resumed.group(1)) < run.n_steps, res.stdout[-2000:]
    assert re.search(r"step \d+ of \d+ .*CPU .* s", res.stdout)
    s = json.loads((out / "summary.json").read_text())
    assert s["timing"]["resumed_from"] is not None
    df = pd.read_csv(out / "slip.csv")
    assert df.step.tolist() == list(range(0, run.n_steps + 1, run.sample_steps))
    assert np.abs(df.total_liquid_m3 / s["liquid_initial_m3"] - 1).max() < 1e-12
    assert (np.diff(df.bridges_formed) >= 0).all() and df.bridges_formed.iloc[-1] > 100


# ------------------------------------------------------------------ coupled gas + particles
@needs_ext
@needs_gas
def test_coupled_run_momentum_liquid_outputs(tmp_path):
    """The coupled run: the mean pressure gradient balances the weight, so the total momentum of gas
    plus particles stays at its initial zero: |P| below 1e-10 of sum m|v| + sum rho_g eps |u| V
    (round-off of ~10^5 force additions); liquid conserved to 1e-12 while bridges form and rupture;
    the particles settle relative to the gas (slip > 0); the outputs exist and parse."""
    run = Run(**SMALL)
    out = tmp_path / "out"
    s = run_stage(run, out)
    df = pd.read_csv(out / "slip.csv")
    assert s["momentum_over_scale_max"] < 1e-10, s["momentum_over_scale_max"]
    assert (df.momentum_scale > 0).all()
    L0 = s["liquid_initial_m3"]
    assert np.abs(df.total_liquid_m3 / L0 - 1).max() < 1e-12
    assert df.bridges_formed.iloc[-1] > 50 and df.bridges_ruptured.iloc[-1] > 20
    assert df.slip_m_s.iloc[-1] > 0
    # the phase velocities carry the momentum balance: (1 - phi) rho_g U + phi rho_p V = 0, with the
    # fix's particle mean one coupling interval behind its gas mean: checked at the end, where V
    # changes by < 1e-3 per gas step (early on, while the bed accelerates, the lag is ~10%)
    phi = run.n_particles * math.pi / 6 * run.d_p**3 / math.prod(run.box_m)
    end = df.iloc[-1]
    assert abs(df.v_part_y.iloc[-1] - df.v_part_y.iloc[-2]) < 1e-2 * abs(end.v_part_y)
    assert (1 - phi) * run.rho_g * end.u_gas_y == pytest.approx(-phi * run.rho_p * end.v_part_y, rel=1e-3)
    part = pd.read_csv(out / "liquid.csv")
    assert part.particles.sum() == run.n_particles
    assert (part.surface_liquid_m3.sum() + part.bridge_liquid_m3.sum()) == pytest.approx(L0, rel=1e-5)  # dump: 6 digits
    import meshio

    gas = meshio.read(out / s["vtk_gas"])                     # legacy STRUCTURED_POINTS, cell centres
    assert gas.points.shape == (3 * 6 * 3, 3) and {"eps", "U"} <= set(gas.point_data)
    # the trilinear deposit keeps the particle volume: mean eps = 1 - phi (file: 10 digits)
    assert gas.point_data["eps"].mean() == pytest.approx(1 - phi, abs=1e-9)
    assert (out / s["vtk_particles"]).read_text(errors="replace").startswith("# vtk DataFile")


# ------------------------------------------------------------------ configuration and rule
def _cfg(section):
    cfg = read_yaml(REPO / "config.yaml")
    cfg["cfddem"] = section
    return cfg


@pytest.mark.parametrize("row,key", [({"Bo": float("nan")}, "Bo"), ({"Bo": 2.0e4}, "Bo"),
                                     ({"name": "bad name"}, "name"), ({"t_end": float("inf")}, "t_end"),
                                     ({"cells": [100, 8, 4]}, "cells[0]"), ({"model": "D"}, "model"),
                                     ({"dt_p": 5.0e-5}, "dt_p")])
def test_bad_cfddem_input_names_the_key(row, key):
    section = {"enabled": True, "defaults": {"box": [12, 24, 12], "box_unit": "d_p", "cells": [3, 6, 3]},
               "runs": [{"name": "r", **row}]}
    with pytest.raises(ConfigError) as err:
        validate(_cfg(section))
    msg = " ".join(err.value.problems)
    assert f".{key}" in msg and "cfddem" in msg, msg


def test_sweep_values_are_checked_and_named():
    section = {"enabled": True, "defaults": {}, "sweeps": [{"name": "s", "model": ["A", "C"], "Bo": [1.0, -2.0]}]}
    probs = check_config(section)
    assert any("s_Bo-2_modelA" in p and ".Bo" in p for p in probs), probs
    section["sweeps"][0]["Bo"] = [1.0, 100.0]
    names = [r.name for r in expand_runs(section)]
    assert names == ["s_Bo1_modelA", "s_Bo1_modelC", "s_Bo100_modelA", "s_Bo100_modelC"]
    assert check_config(section) == []


def test_dry_run_lists_the_cfddem_jobs(tmp_path):
    cfg = read_yaml(REPO / "config.yaml")
    for sec in ("analysis", "dns", "closures", "dem"):
        cfg[sec]["enabled"] = False
    cfg["cfddem"] = copy.deepcopy(cfg["cfddem"])
    cfg["cfddem"]["sweeps"] = [{"name": "bo", "model": ["A", "dry"], "Bo": [1.0, 100.0]}]
    path = tmp_path / "c.yaml"
    import yaml

    path.write_text(yaml.safe_dump(cfg))
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "-n", "-d", str(tmp_path),
                           "--configfile", str(path)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    for name in [r["name"] for r in cfg["cfddem"]["runs"]] + ["bo_Bo1_modelA", "bo_Bo100_modeldry"]:
        assert f"results/cfddem/{name}/slip.csv" in proc.stdout
    assert "cfddem_summary" in proc.stdout


@needs_ext
def test_two_ranks_follow_the_serial_run(tmp_path):
    """nprocs 2 (mpirun) and 1: the same placement (one data file) and, over 2500 steps, the same
    series to round-off (1e-9 relative, 1e-12 of the largest value near zero: the ranks sum forces
    and means in another order)."""
    out = {}
    for n in (1, 2):
        run = Run(**{**SMALL, "gas": False, "t_end": 0.02, "nprocs": n})
        run_stage(run, tmp_path / f"np{n}")
        out[n] = pd.read_csv(tmp_path / f"np{n}" / "slip.csv")
    assert (tmp_path / "np1/case/data.lmp").read_text() == (tmp_path / "np2/case/data.lmp").read_text()
    a, b = out[1], out[2]
    assert a.step.tolist() == b.step.tolist()
    assert a.bridges_formed.iloc[-1] > 10
    assert np.array_equal(a.bridges_per_particle, b.bridges_per_particle)
    for col in ("v_part_y", "total_liquid_m3", "bridge_liquid_m3"):
        assert np.allclose(a[col], b[col], rtol=1e-9, atol=1e-12 * np.abs(b[col]).max()), col


def test_thesis_ch6_study_is_table_6_2():
    """The chapter 6 study validates and runs Table 6.2 beds of every model: 64150 particles in
    8 x 32 x 8 mm on 18 x 72 x 18 cells, 100 t_ref = 5.1e6 steps of 1e-6 s."""
    cfg = validate(read_yaml(REPO / "workflow" / "studies" / "thesis-ch6.yaml"))
    runs = expand_runs(cfg["cfddem"])
    assert sorted({r.model for r in runs}) == ["A", "B", "C", "dry"]
    for r in runs:
        assert r.box_m == pytest.approx((0.008, 0.032, 0.008), rel=1e-15) and tuple(r.cells) == (18, 72, 18)
        assert r.n_particles == 64150 and r.n_steps == 5_100_000
        assert r.derived()["gamma_n"] == pytest.approx(3.43e-6, rel=2e-3)


@needs_ext
def test_wet_spot_starts_with_its_share_of_the_liquid(tmp_path):
    """wet_spot 0.3: type 2 (dry) particles start without liquid (film_type h0+ 0), so the bed's
    liquid at step 0 is 0.3 N film liquids (6.6), and it is conserved while bridges form."""
    run = Run(**{**SMALL, "gas": False, "liquid": "wet_spot", "wet_fraction": 0.3, "t_end": 0.05, "vtk_every": 0.05})
    s = run_stage(run, tmp_path / "out")
    df = pd.read_csv(tmp_path / "out" / "slip.csv")
    R = 0.5 * run.d_p
    n_wet = round(0.3 * run.n_particles)
    assert s["wet_particles"] == n_wet
    L0 = n_wet * 4.0 / 3.0 * math.pi * R**3 * ((1 + 0.036) ** 3 - 1)
    assert df.total_liquid_m3.iloc[0] == pytest.approx(L0, rel=1e-13)
    assert np.abs(df.total_liquid_m3 / L0 - 1).max() < 1e-12
    assert df.bridges_formed.iloc[-1] > 0
