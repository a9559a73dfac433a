"""The neck refinement and the rupture re-check (docs/physics.md §2.1; wetbridge.dns.mesh.film_band,
wetbridge.dns.recheck): the wall-normal cells of the film bands read back from the mesh, the
scene keys and their messages, the classification, and the real interFoam: a thin-film case that
ruptures at a coarse neck resolution runs past that time at the refined level, and the case's
files say the rupture was numerical."""
import json
import math
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from wetbridge import config
from wetbridge.contracts import RUN_INTERRUPTED
from wetbridge.dns import recheck
from wetbridge.dns.case import LEVELS_FILE
from wetbridge.dns.run import INTERRUPTED_RECORD
from wetbridge.dns.mesh import film_band, graded, layout, mesh_cell_count
from wetbridge.dns.scene import Scene, SceneError

needs_foam = pytest.mark.skipif(shutil.which("blockMesh") is None, reason="OpenFOAM not installed")

FIG4_10 = dict(h1=0.07, h2=0.1, S=0.0, dx_over_h=0.25)


def test_film_band_cells_against_the_geometric_sum():
    """The band's cells grow geometrically from the wall cell: the sum of the n1 cells
    d_wall r^k (r = ratio^(1/(n1-1))) is the band, the last is at most dx, and the rest of the
    edge is cells of dx (one cell more at most)."""
    length, band, d_wall, dx = 0.3, 0.07, 0.004, 0.0175
    n, g = film_band(length, band, d_wall, dx)
    (lf1, cf1, r1), (lf2, cf2, r2) = g
    n1, n2 = round(cf1 * n), round(cf2 * n)
    assert n1 + n2 == n and lf1 == pytest.approx(band / length, rel=1e-12) and r2 == 1.0
    q = r1 ** (1.0 / (n1 - 1))
    cells = d_wall * q ** np.arange(n1)
    assert cells.sum() == pytest.approx(band, rel=1e-9)   # the bisection's tolerance
    assert cells[-1] <= dx * (1 + 1e-9)
    assert (length - band) / n2 <= dx < (length - band) / (n2 - 1)
    assert film_band(length, band, dx, dx) == (math.ceil(length / dx - 1e-9), 1.0)  # no refinement: uniform


def test_scene_keys_without_refinement_keep_setups_and_meshes():
    """A scene without the neck refinement has the keys (to_dict, mesh_dict) and so the mesh key
    and case setup it had before the keys existed; with it, the mesh key changes."""
    s = Scene(name="a", **FIG4_10)
    assert "neck_cells" not in s.to_dict() and "neck_cells" not in s.mesh_dict()
    r = Scene(name="a", neck_cells=4, **FIG4_10)
    assert r.mesh_key() != s.mesh_key() and r.to_dict()["neck_cells"] == 4
    assert Scene.from_dict(r.to_dict()) == r
    # the criterion: neck_cells across neck_film h_i; never coarser than dx
    assert r.neck_dx(1) == pytest.approx(0.3 * 0.07 / 4, rel=1e-15)
    assert r.neck_dx(2) == pytest.approx(0.3 * 0.1 / 4, rel=1e-15)
    assert Scene(neck_cells=0.5, **FIG4_10).neck_dx(1) == pytest.approx(s.dx, rel=1e-15)


@pytest.mark.parametrize("kw, words", [
    (dict(neck_cells=4, mesh_type="cartesian"), ["neck_cells", "bodyfitted"]),
    (dict(neck_cells=50), ["neck_cells", "<= 40"]),
    (dict(neck_cells=4, neck_film=0.01), ["neck_film", "0.02"]),
])
def test_bad_neck_keys_name_the_key_and_range(kw, words):
    with pytest.raises(SceneError) as e:
        Scene(**{**FIG4_10, **kw})
    for w in words:
        assert w in str(e.value)


def test_config_rejects_a_bad_recheck_before_any_job():
    with pytest.raises(config.ConfigError) as e:
        config.validate({"dns": {"enabled": True, "run": {"recheck": {"levels": 9}}}}, stage_checks=False)
    assert "levels" in str(e.value) and "4" in str(e.value)


def test_refined_levels_halve_the_wall_cells():
    s = Scene(name="a", **FIG4_10)
    r1, r2 = recheck.refined_scene(s, 1, 2.0), recheck.refined_scene(s, 2, 2.0)
    assert r1.neck_dx(1) == pytest.approx(s.dx / 2, rel=1e-12) and r2.neck_dx(1) == pytest.approx(s.dx / 4, rel=1e-12)
    # the thicker film (h2/h1 = 1.43 < 2): refined too, in proportion to its height
    assert r1.neck_dx(2) == pytest.approx(s.dx / 2 * 0.1 / 0.07, rel=1e-12)
    with pytest.raises(ValueError, match="neck_cells"):
        recheck.refined_scene(s, 6, 2.0)


@pytest.mark.parametrize("t_prev, t_new, stop, tol, want", [
    (20.0, None, "end", 0.1, "numerical"), (20.0, None, "growth", 0.1, "numerical"),
    (20.0, 21.5, "rupture", 0.1, "physical"), (20.0, 18.5, "rupture", 0.1, "physical"),
    (20.0, 35.0, "rupture", 0.1, None), (20.0, 12.0, "rupture", 0.1, None)])
def test_classification(t_prev, t_new, stop, tol, want):
    assert recheck.classify(t_prev, t_new, stop, tol) == want


@needs_foam
@pytest.mark.openfoam
def test_refined_mesh_has_the_wall_cells_of_the_criterion(tmp_path):
    """blockMesh + checkMesh of the Fig. 4.10 scene with neck_cells 4: clean, the predicted cell
    count, and the radial depth of the wall cells of each film shell (read back from polyMesh)
    equal to neck_film h_i / neck_cells (within 1%: the arc faceting), growing to at most dx."""
    from wetbridge.dns.case import render_mesh_case
    from wetbridge.dns.foam import read_back_faces
    from wetbridge.dns.solver import make_mesh

    s = Scene(name="n", neck_cells=4, **FIG4_10)
    info = render_mesh_case(s, tmp_path)
    res = make_mesh(tmp_path)
    assert res["mesh_ok"] and res["cells"] == info["cells"] == mesh_cell_count(layout(s))
    assert "***" not in (tmp_path / "log.checkMesh").read_text()
    q = read_back_faces(tmp_path)
    c = q.mean(axis=1)
    lay = layout(s)
    for i, (cx, R, sign) in {1: (-(s.R1 + s.S), s.R1, 1.0), 2: (s.R2 + s.S, s.R2, -1.0)}.items():
        th = np.degrees(np.arctan2(c[:, 1], sign * (c[:, 0] - cx)))
        r = np.hypot(c[:, 0] - cx, c[:, 1])
        rq = np.hypot(q[:, :, 0] - cx, q[:, :, 1])
        depth = rq.max(axis=1) - rq.min(axis=1)
        shell = (th > lay.info["theta_a_deg"][i] + 1) & (th < 170)
        wall = shell & (rq.min(axis=1) < R + 1e-6 * R)
        assert wall.sum() > 30
        np.testing.assert_allclose(depth[wall], s.neck_dx(i), rtol=0.01)
        band = shell & (r > R) & (r < R + getattr(s, f"h{i}"))
        assert depth[band].max() <= s.dx * 1.01
        # cells across the initial film: the band's count (a grid line at R + h_i), 1.5-1.8x the
        # unrefined mesh's h_i / dx here (the wall cell is dx/3.3 and dx/2.3)
        h = getattr(s, f"h{i}")
        n1 = graded(h, s.neck_dx(i), s.dx)[0]
        assert band.sum() == n1 * wall.sum() and n1 >= 1.5 * h / s.dx


@needs_foam
@pytest.mark.openfoam
def test_coarse_rupture_is_rechecked_and_found_numerical(tmp_path):
    """Films h1+ 0.05 / h2+ 0.1 at dx/h1 0.5 (2 cells across the thinner film): the neck of film 1
    ruptures at t+ ~ 4 (measured 3.96). The re-check runs the case again with wall cells twice
    finer (refine1; interrupted once by the job's wall limit and resumed by the next call); that
    run passes the coarse rupture time and reaches t+ 8, so the rupture was numerical, and
    dns_finish writes the refined run's series with rupture = numerical in bridge.csv and
    case.json (with both levels and their costs)."""
    from wetbridge.dns.case import initialise_case, render_case, render_mesh_case
    from wetbridge.dns.run import run_case
    from wetbridge.dns.solver import make_mesh

    s = Scene(name="thin", h1=0.05, h2=0.1, S=0.0, dx_over_h=0.5, dt=0.02, t_end=8.0)
    mesh, case = tmp_path / "mesh", tmp_path / "thin"
    render_mesh_case(s, mesh)
    make_mesh(mesh)
    render_case(s, case)
    initialise_case(s, case, mesh)
    kw = {"factor": 2.0, "tol": 0.1, "poll": 0.5, "check_every": 2.0}
    # 1. the coarse run alone (re-check off): its rupture stays unchecked
    st0 = recheck.run_with_recheck(case, run_case, levels=0, **kw)
    assert st0["rupture"] == "unchecked" and st0["rupture_levels"][0]["stop"] == "rupture", st0
    cpu0 = st0["rupture_levels"][0]["cpu_s"]
    # 2. the re-check level, stopped by the job's wall limit (its mesh made first, so that the limit
    # falls on the run; the level needs well over 6 s here): the case is interrupted, not classified
    recheck._prepare(recheck.refined_scene(s, 1, 2.0), case / "refine1")
    st1 = recheck.run_with_recheck(case, run_case, levels=1, wall_limit=6.0, **kw)
    assert st1["status"] == RUN_INTERRUPTED and "re-check level 1" in st1["reason"], st1
    assert (case / INTERRUPTED_RECORD).exists() and not (case / "run_status.json").exists()
    # 3. the same call again: level 0 is not run again, level 1 resumes from its restart point
    st = recheck.run_with_recheck(case, run_case, levels=1, **kw)
    lv = st["rupture_levels"]
    assert lv[0]["cpu_s"] == pytest.approx(cpu0, rel=1e-12)
    run1 = json.loads((case / LEVELS_FILE).read_text())["levels"][1]["run"]
    assert run1["resumed_from_t_plus"] is not None and run1["resumed_from_t_plus"] > 0, run1
    assert not (case / INTERRUPTED_RECORD).exists()
    assert lv[0]["stop"] == "rupture" and 1.0 < lv[0]["rupture_t_plus"] < 7.0, lv[0]
    assert lv[1]["stop"] == "end" and lv[1]["t_reached_plus"] == pytest.approx(8.0, abs=0.05), lv[1]
    assert lv[1]["neck_dx"][0] == pytest.approx(s.dx / 2, rel=1e-12)
    assert st["rupture"] == "numerical" and st["result_dir"] == "refine1"
    assert st["cpu_s_per_t_plus"] > 0 and st["cpu_s_all_levels"] > lv[1]["cpu_s"]
    # the files: the refined series, classified
    out = tmp_path / "out"
    repo = __import__("pathlib").Path(__file__).resolve().parents[1]
    r = subprocess.run([sys.executable, str(repo / "scripts" / "dns_finish.py"), str(case), str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    df = pd.read_csv(out / "bridge.csv")
    assert set(df["rupture"]) == {"numerical"} and df["t_plus"].iloc[-1] > lv[0]["rupture_t_plus"] + 2
    rec = json.loads((out / "case.json").read_text())
    assert rec["rupture"] == "numerical" and rec["neck_cells"] > 0 and len(rec["rupture_levels"]) == 2
    # the measured criterion: the neck film at the end over the wall cell, above the half cell of a rupture
    assert rec["neck_film_over_wall_cell_end"][0] == pytest.approx(df["h_neck1_plus"].iloc[-1] / (s.dx / 2), rel=1e-9)
    assert min(rec["neck_film_over_wall_cell_end"]) > 0.5
    # the fit over a configured window, on this real series (the refined level, past the coarse
    # rupture): the window's last sample is the configured t_end (samples every 0.05 t+)
    from wetbridge import fitting
    for t_end in (5.0, 8.0):
        table, _, _ = fitting.fit_cases({"thin": out}, {"kind": "mono", "t_start": 1.0, "t_end": t_end,
                                                        "a": {"mode": "fixed", "value": 0.025, "compare_free": True}})
        row = table.iloc[0]
        assert row["status"] == "fitted", row.get("reason")
        assert row["t_first"] >= 1.0 and t_end - 0.06 <= row["t_last"] <= t_end + 1e-9
        assert row["phi_m1_lo"] <= row["phi_m1"] <= row["phi_m1_hi"] and row["a_free"] > 0
    # a second call (a resumed job) runs no level again
    cpu = st["cpu_s_all_levels"]
    again = recheck.run_with_recheck(case, run_case, levels=1, factor=2.0, tol=0.1, poll=0.5, check_every=2.0)
    assert again["rupture"] == "numerical" and again["cpu_s_all_levels"] == pytest.approx(cpu, rel=1e-12)
