"""Sandbox stage, LIGGGHTS part (thesis ch. 7, docs/physics.md §12): the real LIGGGHTS with fix
wet/bridge on small cases (a few hundred particles, seconds each).

The surface is the small analytic height field of tests/sandbox_stl.py (the true surface is
known, and it is built in milliseconds; the stage itself reads the surface.stl that build_surface
writes, tests/test_sandbox_surface.py checks that one)."""
from __future__ import annotations

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO
from sandbox_stl import heightfield_stl, hill
from wetbridge.config import ConfigError
from wetbridge.dem.runner import extension_available
from wetbridge.sandbox import case as case_mod
from wetbridge.sandbox import OUTPUTS, post, run_stage, settings
from wetbridge.sandbox.run import series, settle, spread

pytestmark = pytest.mark.skipif(not extension_available(), reason="LIGGGHTS extension not built")

#: a small case: 300 beads of 3.6 and 4.4 mm (mass fractions 1/2) on the hill, 60 x 40 mm
SMALL = {"name": "t", "particles": {"count": 300, "diameters": [0.0036, 0.0044], "fractions": [0.5, 0.5]},
         "settle": {"t_max": 1.5}, "liquid": {"radius": 0.015, "depth": 2.0},
         "spread": {"t_end": 0.15, "output_every": 0.05}}


@pytest.fixture(scope="module")
def bed(tmp_path_factory):
    out = tmp_path_factory.mktemp("sandbox")
    (out / "surface").mkdir()
    stl = out / "surface" / "surface.stl"
    heightfield_stl(stl)
    s = settings(SMALL)
    st = settle(out / "settle", s, stl)
    return out, s, stl, st


def test_surface_height_ray_test_matches_the_height_field_at_the_vertices():
    """The ray test on the STL's triangles gives the analytic height at the grid vertices (to
    rounding: 1e-12 m) and a value between the vertex heights inside a triangle."""
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        stl = Path(d) / "s.stl"
        heightfield_stl(stl)
        v, f = case_mod.read_stl(stl)
    gx, gy = np.meshgrid(np.linspace(0.0, 0.06, 31)[1:-1], np.linspace(0.0, 0.04, 21)[1:-1], indexing="ij")
    h = case_mod.surface_height(v, f, gx.ravel(), gy.ravel())
    # binary STL stores float32 coordinates: 1e-7 relative of 0.06 m
    assert np.max(np.abs(h - hill(gx.ravel(), gy.ravel()))) < 1e-8
    # between vertices: linear interpolation of a smooth hill, error <= curvature x cell^2 / 8
    xm, ym = gx.ravel() + 0.001, gy.ravel() + 0.0005
    hm = case_mod.surface_height(v, f, xm, ym)
    assert np.max(np.abs(hm - hill(xm, ym))) < 2.0e-4
    assert np.isnan(case_mod.surface_height(v, f, [0.1], [0.02])[0])   # outside the footprint


def test_expected_bed_top_of_a_flat_surface_is_the_volume_over_the_area(tmp_path):
    """Flat sand at 5 mm: the level that V_s/phi fills is 5 mm + V_s/(phi A), exactly (bisection
    to 1e-12 m)."""
    stl = tmp_path / "flat.stl"
    heightfield_stl(stl, height=lambda x, y: 0.005 + 0 * x, n=(5, 4))
    v, f = case_mod.read_stl(stl)
    H = case_mod.expected_bed_top(v, f, [[0.0, 0.06], [0.0, 0.04]], 1.2e-5, 0.6, n=50)
    assert abs(H - (0.005 + 1.2e-5 / (0.6 * 0.06 * 0.04))) < 1e-9


def test_liggghts_reads_the_stl_and_no_particle_ends_below_the_surface(bed):
    """Every poured particle is in the settled bed, and none lies below the surface: the clearance
    z - r - h(x, y) (h by the ray test on the STL) >= -0.05 d. Tolerance: the elastic overlap under
    the bed's weight, m g N_layers / k_n ~ 0.5% d for 5 layers at k_n = 200 N/m, force chains up to
    10 times that; a particle through the mesh would be at least a radius below."""
    out, s, stl, st = bed
    assert st["status"] == "settled", st["reason"]
    b = post.bed_report(out / "settle", s, stl, st)
    assert b["particles"] == b["poured"] == 300
    assert b["below_surface_rays_missed"] == 0
    assert b["clearance_min_over_d"] > -0.05, b
    # on the hill's flank (surface 10.6-12.7 mm high) the particles rest on the mesh, not on the 6 mm base
    df = post.settled_state(out / "settle", st)
    rho = np.hypot(df.x - 0.02, df.y - 0.02)
    flank = (rho > 0.005) & (rho < 0.009)
    assert flank.sum() >= 3 and (df.z[flank] - df.radius[flank]).min() > 0.010


def test_settled_count_and_bed_height_against_the_poured_volume(bed):
    """The bed top (mean over bins of 2 d of the highest particle top) lies between the level the
    poured solids volume fills at phi = 0.64 (random close packing) and at phi = 0.50 (a loose bed
    beside walls 10-15 d apart) plus 0.5 d (the highest top of a bin stands above the mean level by
    up to about a radius). The settled KE per particle is below the threshold."""
    out, s, stl, st = bed
    b = post.bed_report(out / "settle", s, stl, st)
    d = b["mean_diameter_m"]
    lo, hi = b["top_expected_m"]["0.64"], b["top_expected_m"]["0.5"]
    assert lo < b["top_mean_m"] < hi + 0.5 * d, b
    assert st["ke_per_particle"] < st["threshold"] and st["t"] >= st["t_min"]


def test_settling_resumes_from_the_log_without_rerunning(bed):
    """The same call again replays the checks on the log: the same step, no LIGGGHTS run."""
    out, s, stl, st = bed
    again = settle(out / "settle", s, stl)
    assert again["step"] == st["step"] and again["cpu_s"] == 0.0


def test_bed_that_does_not_settle_by_t_max_is_recorded_as_failed(tmp_path):
    """The stage writes every output, summary.json with status failed and the reason."""
    (tmp_path / "surface").mkdir()
    heightfield_stl(tmp_path / "surface" / "surface.stl")
    summary = run_stage({**SMALL, "settle": {"t_max": 0.05}}, tmp_path)
    assert summary["status"] == "failed"
    assert "settle.t_max" in summary["reason"] and "KE per particle" in summary["reason"]
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "failed"
    for f in OUTPUTS:
        assert (tmp_path / f).is_file(), f


def test_wet_region_spot_and_rain_take_the_top_layers_inside():
    """Spot: inside the disc; rain: x <= x0 + share L_x; both only the particles whose top is within
    depth (0.5 d here) of the local bed top: the top layer of a two-layer lattice."""
    s = settings({"particles": {"diameters": [0.004]}, "liquid": {"region": "spot", "radius": 0.01, "depth": 0.5}})
    fp = [[0.0, 0.06], [0.0, 0.04]]
    # two layers on a 2 mm lattice: z = 0.002 (bottom) and 0.006 (top)
    g = np.arange(0.002, 0.06, 0.004)
    X, Y = np.meshgrid(g, np.arange(0.002, 0.04, 0.004), indexing="ij")
    xy = np.c_[X.ravel(), Y.ravel()]
    pos = np.vstack([np.c_[xy, np.full(len(xy), 0.002)], np.c_[xy, np.full(len(xy), 0.006)]])
    ids, r = np.arange(1, len(pos) + 1), np.full(len(pos), 0.002)
    wet = case_mod.wet_ids(s, fp, ids, pos, r)
    sel = pos[wet - 1]
    assert np.all(sel[:, 2] == 0.006) and np.all(np.hypot(sel[:, 0] - 0.03, sel[:, 1] - 0.02) <= 0.01)
    inside_top = (pos[:, 2] == 0.006) & (np.hypot(pos[:, 0] - 0.03, pos[:, 1] - 0.02) <= 0.01)
    assert len(wet) == inside_top.sum() > 0
    s["liquid"].update(region="rain", rain_share=0.25)
    wet = case_mod.wet_ids(s, fp, ids, pos, r)
    assert len(wet) == ((pos[:, 2] == 0.006) & (pos[:, 0] <= 0.015)).sum() > 0


def test_liquid_spreads_and_is_conserved_to_1e_12(bed):
    """Spot of film on the top layers, vibrating surface: bridges form and rupture, the wet
    fraction grows, and film + bridge liquid equals the liquid put in (sum of film_to_liquid over
    the wet particles, computed here) to 1e-12 relative in every thermo row (printed with 17
    digits; the fix moves liquid by transfers that sum to zero)."""
    out, s, stl, st = bed
    wet = post.wet_set(out / "settle", s, stl, st)
    assert 5 <= len(wet) < 300
    sp = spread(out / "spread", s, stl, out / "settle" / "restart.liggghts", wet, st["step"])
    df = post.settled_state(out / "settle", st).set_index("id")
    r = df.loc[wet, "radius"].to_numpy()
    put_in = float(np.sum(4.0 / 3.0 * math.pi * r**3 * ((1.0 + 0.05) ** 3 - 1.0)))
    ser = series(out / "spread")
    ser = ser[ser.Step > st["step"]]
    assert len(ser) >= 3
    err = np.abs(ser["wb[1]"] + ser["wb[2]"] - put_in) / put_in
    assert err.max() < 1e-12, err.max()
    assert ser["wb[4]"].iloc[-1] > 0 and ser["wb[5]"].iloc[-1] > 0          # formed, ruptured
    front, frames = post.front_rows(out / "spread", s, stl, sp["dt"], put_in, sp["start"])
    assert front.wet_particles.iloc[-1] > front.wet_particles.iloc[0] >= len(wet) * 0.9
    assert np.all(np.abs(front.liquid_rel_error) < 1e-12)
    # the whole stage on the same folders: both runs found finished (no LIGGGHTS run), outputs written
    summary = run_stage(SMALL, out)
    assert summary["status"] == "ok" and summary["conservation"]["liquid_rel_error_max"] < 1e-12
    assert summary["spread"]["cpu_s"] == 0.0 and summary["spread"]["resumed_from"] == st["step"] + sp["steps"]
    for f in OUTPUTS + ["particles.pvd"]:
        assert (out / f).is_file(), f


@pytest.mark.parametrize("section, key", [
    ({"particles": {"diameters": [0.004, 0.005], "fractions": [0.5]}}, "sandbox.particles.fractions"),
    ({"particles": {"diameters": [0.004, 0.005], "fractions": [0.5, 0.6]}}, "sandbox.particles.fractions"),
    ({"particles": {"diameters": [0.001, 0.005], "fractions": [0.5, 0.5]}}, "sandbox.particles.diameters"),
    ({"settle": {"ke_threshold": -1.0}}, "sandbox.settle.ke_threshold"),
    ({"liquid": {"region": "lake"}}, "sandbox.liquid.region"),
    ({"liquid": {"centre": [0.5, 1.5]}}, "sandbox.liquid.centre[1]"),
    ({"liquid": {"radius": 0.0}}, "sandbox.liquid.radius"),
    ({"name": "../x"}, "sandbox.name"),
    ({"spread": {"vibration": {"period": 0.0}}}, "sandbox.spread.vibration.period"),
    ({"pour": {"fill_fraction": 0.5}}, "sandbox.pour.fill_fraction"),
])
def test_bad_config_names_the_key_and_the_allowed_range(section, key):
    with pytest.raises(ConfigError) as exc:
        settings(section)
    msg = str(exc.value)
    assert key in msg and "allowed" in msg, msg


def test_rendered_inputs_use_the_project_fix_line_and_the_mesh(bed):
    out, s, stl, st = bed
    text = (out / "settle" / "in.liggghts").read_text()
    assert f"fix surf all mesh/surface file {stl.resolve()} type 1" in text
    assert "particledistribution/discrete" in text and text.count("particletemplate/sphere") == 2
    seeds = [int(x) for x in re.findall(r"(?:seed|sphere|discrete) (\d{5,})", text)]
    assert len(set(seeds)) == len(seeds) == 4 and min(seeds) > 10000
    assert case_mod.wetbridge_fix_line(s) in case_mod.prepare_spread(out / "render", s, stl, "x", [1, 2]).read_text()


def test_dry_run_of_the_default_study_plans_the_sandbox(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "-n", "-d", str(tmp_path),
                           "results/sandbox/demo/summary.json"], cwd=REPO, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "sandbox_surface" in proc.stdout and "sandbox_dem" in proc.stdout
    cfg = json.loads(json.dumps(__import__("wetbridge.config", fromlist=["load"]).load(REPO / "config.yaml")["sandbox"]))
    assert cfg["enabled"] and cfg["liquid"]["model"] == "C"


def test_a_static_bed_spreads_only_to_the_first_neighbours(bed):
    """Without vibration the contacts of the settled bed stay closed: the bridges of the wet
    particles form once (no rupture beyond a stray one), their neighbours count as wet through
    the bridge share, and then the wet set stops growing (docs/physics.md §12)."""
    out, s, stl, st = bed
    s = {**s, "spread": {**s["spread"], "t_end": 0.2, "vibration": {"amplitude": 0.0, "period": 0.05}}}
    wet = post.wet_set(out / "settle", s, stl, st)
    sp = spread(out / "static", s, stl, out / "settle" / "restart.liggghts", wet, st["step"])
    assert "fix shake" not in (out / "static" / "in.liggghts").read_text()
    ser = series(out / "static")
    assert ser["wb[4]"].iloc[-1] > len(wet)            # the wet particles' contacts became bridges
    assert ser["wb[5]"].iloc[-1] <= 0.02 * ser["wb[4]"].iloc[-1]
    df = post.settled_state(out / "settle", st).set_index("id")
    put_in = float(np.sum(4.0 / 3.0 * math.pi * df.loc[wet, "radius"].to_numpy() ** 3 * (1.05**3 - 1.0)))
    front, _ = post.front_rows(out / "static", s, stl, sp["dt"], put_in, sp["start"])
    assert front.wet_particles.iloc[-1] - front.wet_particles.iloc[-2] <= 1


def test_surface_settings_are_checked_before_any_job():
    """A wrong surface key stops the configuration with a message naming sandbox.surface (the
    surface module's own check)."""
    with pytest.raises(ConfigError) as exc:
        settings({"surface": {"no_such_key": 1}})
    assert "sandbox.surface" in str(exc.value) and "no_such_key" in str(exc.value)


def _copy_case(src, dst):
    import shutil

    shutil.copytree(src, dst)
    return dst


def test_a_friction_or_surface_change_starts_the_settling_afresh(bed, tmp_path):
    """contact.in (friction) and the STL are files the input reads: their hashes are in
    in.liggghts, so a change makes the run start afresh (resumable step 0) while the same
    settings resume at the settled step."""
    from wetbridge.dem.runner import resumable_step

    out, s, stl, st = bed
    case = _copy_case(out / "settle", tmp_path / "settle")
    assert resumable_step(case, case_mod.prepare_settle(case, s, stl)) == st["step"]
    s2 = {**s, "contact": {**s["contact"], "friction": 0.05}}
    assert resumable_step(case, case_mod.prepare_settle(case, s2, stl)) == 0
    stl2 = tmp_path / "surface.stl"
    heightfield_stl(stl2, height=lambda x, y: hill(x, y, amp=0.007))
    assert resumable_step(case, case_mod.prepare_settle(case, s, stl2)) == 0


def test_a_raised_ke_threshold_reruns_the_pour_to_the_earlier_settled_step(bed, tmp_path):
    """Raising settle.ke_threshold after a run: the replayed checks stop at an earlier check;
    the pour is rerun afresh to that step, so its restart file (the last chunk of the log) is the
    bed at the settled step that spread() starts from."""
    from wetbridge.dem.runner import resumable_step

    out, s, stl, st = bed
    mp = case_mod.mean_particle(s)
    early = [c for c in st["checks"][:-1] if c["t"] >= st["t_min"]]
    if not early:
        pytest.skip("the bed settled at its first check after the free fall")
    thr = 1.01 * early[0]["ke_per_particle"] / (mp["mass"] * s["g"] * mp["d"])
    s2 = {**s, "settle": {**s["settle"], "ke_threshold": thr}}
    case = _copy_case(out / "settle", tmp_path / "settle")
    st2 = settle(case, s2, stl)
    assert st2["status"] == "settled" and st2["step"] <= early[0]["step"] < st["step"]
    assert st2["cpu_s"] > 0.0
    assert resumable_step(case, case / "in.liggghts") == st2["step"]
    assert max(k for k, _ in post.dumps(case / "post", "settle_")) == st2["step"]


def test_dumps_reads_only_the_steps_of_the_run(tmp_path):
    for k in (0, 100, 200, 300):
        (tmp_path / f"spread_{k}.vtk").write_text("")
    assert [k for k, _ in post.dumps(tmp_path, "spread_", 100, 200)] == [100, 200]


def test_a_lowered_t_end_reruns_the_spreading_without_the_old_dumps(bed, tmp_path):
    """After a spreading run of 0.15 s, spread.t_end = 0.05 s runs afresh (the resumed run would
    end past t_end): the dumps and thermo rows end at start + t_end."""
    out, s, stl, st = bed
    wet = post.wet_set(out / "settle", s, stl, st)
    case = tmp_path / "spread"
    sp = spread(case, s, stl, out / "settle" / "restart.liggghts", wet, st["step"])
    s2 = {**s, "spread": {**s["spread"], "t_end": 0.05}}
    sp2 = spread(case, s2, stl, out / "settle" / "restart.liggghts", wet, st["step"])
    assert sp2["steps"] < sp["steps"] and sp2["cpu_s"] > 0.0
    steps = [k for k, _ in post.dumps(case / "post", "spread_")]
    assert max(steps) == st["step"] + sp2["steps"]
    assert series(case).Step.max() == st["step"] + sp2["steps"]


def test_every_allowed_seed_gives_distinct_primes_below_the_int_limit():
    """LIGGGHTS reads the seeds as int and wants primes > 10000: at the schema's largest seed the
    seeds of the insertion, the distribution and 10 templates (maxItems) are distinct primes
    (Miller-Rabin with the bases that are exact below 3.4e14) below 2^31; one more is refused."""
    from wetbridge.config import load_schema

    top = load_schema()["properties"]["sandbox"]["properties"]["seed"]["maximum"]
    seeds = [case_mod._prime(top, k) for k in range(12)]

    def prime(n):
        d, r = n - 1, 0
        while d % 2 == 0:
            d, r = d // 2, r + 1
        for a in (2, 3, 5, 7, 11, 13, 17):
            x = pow(a, d, n)
            if x in (1, n - 1):
                continue
            for _ in range(r - 1):
                x = pow(x, 2, n)
                if x == n - 1:
                    break
            else:
                return False
        return True

    assert len(set(seeds)) == 12 and all(prime(n) and 10000 < n < 2**31 for n in seeds)
    with pytest.raises(ConfigError) as exc:
        settings({"seed": top + 1})
    assert "sandbox.seed" in str(exc.value)


def test_a_wet_region_without_particles_is_recorded_as_failed(bed, tmp_path):
    """A tiny spot in the footprint's corner (inside the walls' half-diameter gap, so no particle
    centre lies within 0.1 mm of it): known only after settling; the stage records it as failed
    with the reason, every output written, instead of raising."""
    out, s, stl, st = bed
    _copy_case(out / "settle", tmp_path / "settle")
    (tmp_path / "surface").symlink_to(out / "surface")      # the same resolved STL path: the pour resumes
    summary = run_stage({**SMALL, "liquid": {"centre": [0.0, 0.0], "radius": 1e-4}}, tmp_path)
    assert summary["status"] == "failed" and "holds no particle" in summary["reason"], summary["reason"]
    assert summary["settle"]["step"] == st["step"] and summary["settle"]["cpu_s"] == 0.0
    for f in OUTPUTS:
        assert (tmp_path / f).is_file(), f


def test_job_size_scales_with_the_triangle_bound():
    """The sandbox_dem runtime bound follows the mesh: measured ~1.3e-6 CPU s per particle-step
    at 2000 triangles and ~5x that at 15000 (the demo); the estimate is at least the former and
    its ratio is 5 within 20% (the measurement's spread)."""
    from wetbridge.sandbox import job_size
    from wetbridge.sandbox.case import steps

    sec = {"particles": {"count": 1000}, "settle": {"t_max": 1.0}, "spread": {"t_end": 0.5}}
    small, large = (job_size({**sec, "surface": {"max_triangles": t}}) for t in (2000, 15000))
    n_steps = steps(settings(sec), 1.5)
    assert small["cpu_min"] * 60.0 / (1000 * n_steps) >= 1.3e-6 * (1.0 - 1e-12)   # rounding of the products
    assert 4.0 <= large["cpu_min"] / small["cpu_min"] <= 6.0
    assert large["runtime"] > small["runtime"]
