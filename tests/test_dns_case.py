"""DNS case set-up: scene checks, config messages, initial liquid, meshes (docs/physics.md §2).

Independent references: spherical-cap lens volume against a 2-D quadrature, the ring volume
of wetbridge.geometry against this module's own quadrature, the film volume (6.6) against the
sub-sampled cell fractions on a synthetic grid; meshes are checked by OpenFOAM's checkMesh.

Measured (not a test, recorded here): the installed interFoam v1912 diverges within ~10 steps
on any mesh with non-rectangular cells - the unmodified capillaryRise tutorial diverges after
two of its vertices are moved to make a 0.8-degree trapezoid, while icoFoam is fine on the same
mesh - hence the body-fitted meshes run with the patched interFoam (wetbridge.dns.solver,
chosen by the mesh-layout registry wetbridge.dns.layouts).
"""
import gzip
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from wetbridge.config import ConfigError, validate
from wetbridge.dns import check_config
from wetbridge.dns.liquid import (analytic_liquid, lens_volume, liquid_fraction, liquid_indicator, ring_geometry,
                                  _ring_volume_cyl)
from wetbridge.dns.mesh import cell_count, layout, uniform_cell_count
from wetbridge.dns.scene import Scene, SceneError, expand_cases
from wetbridge.scaling import film_to_liquid

needs_foam = pytest.mark.skipif(shutil.which("blockMesh") is None, reason="OpenFOAM not installed")


# ----------------------------------------------------------------------------- scene / config
def test_scene_roundtrip_and_mesh_key():
    s = Scene(name="a", h1=0.07, h2=0.1, S=0.02, Re=100.0)
    assert Scene.from_dict(s.to_dict()) == s
    # fluid properties and the initial shape do not change the mesh; the gap does
    assert s.mesh_key() == Scene(name="b", h1=0.07, h2=0.1, S=0.02, Re=1.0, rho_ratio=10,
                                 initial_shape="none").mesh_key()
    assert s.mesh_key() != Scene(name="c", h1=0.07, h2=0.1, S=0.03).mesh_key()


@pytest.mark.parametrize("kw, word", [
    (dict(R1=1.2, R2=1.0), "R1"),
    (dict(S=0.2, h1=0.1, h2=0.1), "S="),
    (dict(dx_over_h=0.9), "dx_over_h"),
    (dict(initial_shape="cone"), "initial_shape"),
    (dict(symmetric=True, h1=0.07, h2=0.1), "symmetric"),
    (dict(mesh_type="bodyfitted", S=0.0, flatten=0.0), "flatten"),
    (dict(mesh_grading="even"), "mesh_grading"),
])
def test_scene_errors_name_the_key(kw, word):
    with pytest.raises(SceneError) as e:
        Scene(**kw)
    assert word in str(e.value)
    assert isinstance(e.value, ValueError)


def _probe_scene(key, v):
    """A scene with ``key = v`` whose other keys leave v free up to the schema bounds."""
    if key in ("R1", "R2"):
        return dict(R1=v, R2=v, h1=0.1 * min(v, 1.0), h2=0.1 * min(v, 1.0), S=0.0)
    if key == "S":
        return dict(S=v, single=True)           # S up to 0.5 needs no bridge (a single sphere)
    if key == "dt_start" and v > 0:             # the start: one step of v, dt and the sampling at least v
        return dict(h1=0.1, h2=0.1, S=0.01, dt_start=v, dt_start_until=v, dt=max(v, 1.0), sample_interval=max(v, 1.0))
    return {**dict(h1=0.1, h2=0.1, S=0.01), key: v}


def test_scene_limits_are_the_schema_limits():
    """One statement of the scene ranges: Scene.problems applies the schema's numbers
    (workflow/schemas/dns.schema.yaml), and its own rules (R1 <= R2, h_i <= R_i/2, S below the
    film overlap) never contradict them: at each bound of every numeric key the scene is
    accepted just inside and rejected just outside, naming the key (the config validation reads
    the same file). (Widening the schema's h1 maximum alone makes h1 = the new
    maximum pass the schema and fail Scene's h1 <= R1/2 here.) The enums are the schema's too."""
    from wetbridge import config
    from wetbridge.dns.scene import GRADINGS, SHAPES, schema_ranges

    ranges = schema_ranges()
    assert {"h1", "h2", "S", "dx_over_h", "dt", "Re"} <= set(ranges)
    for key, (lo, hi, lo_open, hi_open) in ranges.items():
        for bound, is_open, side in ((lo, lo_open, 1.0), (hi, hi_open, -1.0)):
            step = 1e-9 * max(1.0, abs(bound))
            inside = bound + side * step if is_open else bound
            outside = bound if is_open else bound - side * step
            Scene(**_probe_scene(key, inside))
            with pytest.raises(SceneError, match=f"{key}="):
                Scene(**_probe_scene(key, outside))
    props = config.read_yaml(config.SCHEMA_DIR / "dns.schema.yaml")["$defs"]["scene"]["properties"]
    assert set(props["initial_shape"]["enum"]) == set(SHAPES) and set(props["mesh_grading"]["enum"]) == set(GRADINGS)


def test_mesh_layout_registry_is_the_schema_enum_with_one_default():
    """One registry of mesh layouts (wetbridge.dns.layouts): its names are the schema's
    ``mesh_type`` enum, its default is the one the schema and config.yaml state and the one a
    Scene and a case.json without ``mesh_type`` get, and every stage reads its properties."""
    from wetbridge import config
    from wetbridge.dns import layouts, sampling
    from wetbridge.dns.case import numerics
    from wetbridge.dns.solver import PATCHED_INTERFOAM, SolverUnavailable, interfoam_binary

    props = config.read_yaml(config.SCHEMA_DIR / "dns.schema.yaml")["$defs"]["scene"]["properties"]
    assert set(props["mesh_type"]["enum"]) == set(layouts.NAMES)
    assert props["mesh_type"]["description"].startswith(f"{layouts.DEFAULT} (config.yaml default)")
    assert config.read_yaml(config.REPO / "config.yaml")["dns"]["defaults"]["mesh_type"] == layouts.DEFAULT
    assert Scene().mesh_type == layouts.DEFAULT == sampling.DEFAULT_MESH_TYPE
    assert layouts.of({"R1": 1.0}).name == layouts.DEFAULT
    with pytest.raises(SceneError, match="mesh_type='hex' not allowed; allowed: one of \\['cartesian', 'bodyfitted'\\]"):
        Scene(mesh_type="hex")
    for name, lay in layouts.LAYOUTS.items():
        s = Scene(mesh_type=name, S=0.0)
        import wetbridge.dns.mesh as M

        assert callable(getattr(M, lay.builder)) and M.layout(s).info["mesh_type"] == name
        assert numerics(s) == {"laplacian": lay.laplacian, "snGrad": lay.sn_grad}
        assert (s.flat_gap > 0) == lay.flattens_contact  # touching spheres: cut flat only if the layout says so
        try:
            assert (interfoam_binary(name) == Path(os.environ.get("WETBRIDGE_PATCHED_INTERFOAM", PATCHED_INTERFOAM))) \
                == (lay.solver == "patched")
        except SolverUnavailable:
            pass


def _cfg(dns):
    return {"analysis": {"enabled": False}, "dns": dns}


#: the keys every case of a study states (wetbridge.dns.REQUIRED_KEYS), for config-level tests
STATED = {"R1": 1.0, "R2": 1.0, "h1": 0.1, "h2": 0.1, "S": 0.0, "Re": 1.0, "rho_ratio": 100.0, "mu_ratio": 50.0,
          "dx_over_h": 0.33, "dt": 0.005, "t_end": 2.0}


def test_si_scene_renders_its_dimensionless_twin(tmp_path):
    """Dynamic similarity: an SI scene (glycerol-like liquid, R2 = 0.5 mm, R1 = 0.65 R2) and the
    dimensionless scene with the same Re (sigma R_eff rho_l / mu_l^2, R_eff in metres), ratios
    and geometry render identical dictionaries and mesh, only case.json differs (si, si_scales)."""
    from wetbridge.dns.case import render_case, render_mesh_case

    si = {"sigma": 0.063, "mu_l": 0.05, "rho_l": 1260.0, "R2": 5.0e-4}
    geo = dict(name="x", R1=0.65, h1=0.06, h2=0.06, S=0.018, t_end=1.0)
    s = Scene(si=si, **geo)
    R_eff_m = 2 * 0.65 * 1.0 / 1.65 * 5.0e-4
    Re = 0.063 * R_eff_m * 1260.0 / 0.05**2
    assert s.Re == pytest.approx(Re, rel=1e-12)   # the formula, to round-off (other operation order)
    # the twin takes the SI scene's Re as it is: the rendered text is then bitwise the same (one
    # code path on equal inputs is the property), whatever the last bit of the Re formula
    twin = Scene(Re=s.Re, **geo)
    assert s.mesh_key() == twin.mesh_key()
    files = {}
    for name, sc in (("si", s), ("twin", twin)):
        render_case(sc, tmp_path / name)
        render_mesh_case(sc, tmp_path / name / "mesh")
        files[name] = {p.relative_to(tmp_path / name): p.read_text() for p in sorted((tmp_path / name).rglob("*"))
                       if p.is_file() and p.name not in ("case.json", "mesh.json", "Allrun") and p.suffix != ".foam"}
    assert files["si"].keys() == files["twin"].keys() and len(files["si"]) > 8
    for rel, text in files["si"].items():
        assert text == files["twin"][rel], rel
    import json

    cj = json.loads((tmp_path / "si" / "case.json").read_text())
    sc = cj["si_scales"]
    assert sc["t_ref_s"] == pytest.approx(R_eff_m * 0.05 / 0.063, rel=1e-12)
    assert sc["u_ref_m_per_s"] == pytest.approx(0.063 / 0.05) and sc["volume_m3"] == pytest.approx(R_eff_m**3)
    assert cj["solver"]["length"] == 1.0 and cj["solver"]["t_ref"] == pytest.approx(2 * 0.65 / 1.65)
    assert json.loads((tmp_path / "twin" / "case.json").read_text())["si_scales"] is None
    # a given Re must agree with the SI values; a default Re does not apply to an SI row
    with pytest.raises(SceneError, match="Re=1.0 conflicts with si"):
        Scene(si=si, Re=1.0, **geo)
    rows = expand_cases({"defaults": {"Re": 1.0}, "cases": [{**geo, "si": si}, {**geo, "name": "y"}]})
    assert rows[0].Re == pytest.approx(Re) and rows[1].Re == 1.0


def test_config_schema_range_message():
    with pytest.raises(ConfigError) as e:
        validate(_cfg({"enabled": True, "defaults": {"dx_over_h": 0.9}, "cases": [{"name": "a"}]}))
    msg = str(e.value)
    assert "dns.defaults.dx_over_h" in msg and "0.5" in msg


def test_config_unknown_key_message():
    with pytest.raises(ConfigError) as e:
        validate(_cfg({"enabled": True, "cases": [{"name": "a", "hh": 0.1}]}))
    assert "dns.cases[0]" in str(e.value) and "hh" in str(e.value)


def test_config_cross_key_checks():
    probs = check_config({"enabled": True, "defaults": {**STATED, "R1": 1.0, "R2": 0.8}, "cases": [{"name": "a"}]})
    assert probs and "R1" in probs[0]
    with pytest.raises(ConfigError) as e:
        validate(_cfg({"enabled": True, "defaults": STATED, "cases": [{"name": "a", "S": 0.09, "h1": 0.05, "h2": 0.1}]}))
    assert "films do not touch" in str(e.value)
    assert check_config({"enabled": True}) and "no cases" in check_config({"enabled": True})[0]
    assert check_config({"enabled": False}) == []


def test_sweep_expansion_names_and_duplicates():
    scenes = expand_cases({"defaults": {"h2": 0.1}, "sweeps": [{"name": "g", "S": [0.0, 0.02], "h1": [0.07, 0.1]}]})
    names = sorted(s.name for s in scenes)
    assert names == ["g_S-0.02_h1-0.07", "g_S-0.02_h1-0.1", "g_S-0_h1-0.07", "g_S-0_h1-0.1"]
    with pytest.raises(SceneError, match="twice"):
        expand_cases({"cases": [{"name": "x"}, {"name": "x"}]})


# ----------------------------------------------------------------------------- geometry of the initial state
def _axisym_quadrature(fun, xlo, xhi, yhi, n=3000):
    x = np.linspace(xlo, xhi, n + 1)
    y = np.linspace(0, yhi, n // 2 + 1)
    xm, ym = 0.5 * (x[1:] + x[:-1]), 0.5 * (y[1:] + y[:-1])
    X, Y = np.meshgrid(xm, ym)
    return 2 * math.pi * float((fun(X, Y) * Y).sum()) * (x[1] - x[0]) * (y[1] - y[0])


@pytest.mark.parametrize("R1, h1, h2, S", [(1.0, 0.1, 0.1, 0.0), (1.0, 0.07, 0.1, 0.02), (0.65, 0.06, 0.06, 0.018)])
def test_lens_volume_against_quadrature(R1, h1, h2, S):
    s = Scene(R1=R1, h1=h1, h2=h2, S=S)
    c1, c2 = -(R1 + S), 1.0 + S

    def lens(X, Y):
        return (((X - c1) ** 2 + Y**2 <= (R1 + h1) ** 2) & ((X - c2) ** 2 + Y**2 <= (1 + h2) ** 2)).astype(float)

    q = _axisym_quadrature(lens, -0.3, 0.3, 0.8)
    assert lens_volume(s) == pytest.approx(q, rel=5e-3)


def test_ring_region_matches_geometry_overlap_volume():
    """The ring {y <= R_cyl, x_a <= x <= x_b} outside the films holds geometry's V_overlap."""
    for kw in (dict(h1=0.1, h2=0.1, S=0.0), dict(h1=0.07, h2=0.1, S=0.02), dict(R1=0.65, h1=0.06, h2=0.06, S=0.018)):
        s = Scene(**kw)
        ring = ring_geometry(s, "cylinder")
        assert _ring_volume_cyl(s, ring["R_cyl"])[0] == pytest.approx(ring["V_overlap"], rel=2e-3)


def test_large_cylinder_and_circle_shapes():
    s = Scene(h1=0.1, h2=0.1, S=0.0, mesh_type="bodyfitted")  # exact solids in the indicator
    cyl, big, circ = (ring_geometry(s, k) for k in ("cylinder", "large-cylinder", "circle"))
    assert big["R_cyl"] == pytest.approx(1.2 * cyl["R_cyl"])
    assert analytic_liquid(s, big)["ring"] > 1.2 * analytic_liquid(s, cyl)["ring"]
    # the circular-arc meniscus holds the same displaced liquid as the cylinder
    def ind(X, Y):
        return liquid_indicator(s, circ, X, Y)

    q = _axisym_quadrature(ind, -2.3, 2.3, 1.3, n=4000)
    assert q == pytest.approx(analytic_liquid(s, circ)["total"], rel=3e-3)
    none = ring_geometry(s, "none")
    caps = 2 * math.pi * s.flat_gap**2 * (1 - s.flat_gap / 3)  # flattened contact (S = 0)
    assert analytic_liquid(s, none)["total"] == pytest.approx(2 * film_to_liquid(0.1) - lens_volume(s) + caps)


def test_flattened_contact_changes_bridge_volume_below_one_percent():
    """S = 0 on the body-fitted mesh: spheres cut flat at +-flatten*dx; the cut caps become liquid."""
    from wetbridge.geometry import type2_volume

    for h in (0.04, 0.07, 0.1):
        for dxh in (0.12, 0.33):
            s = Scene(h1=h, h2=h, S=0.0, dx_over_h=dxh, mesh_type="bodyfitted")
            caps = analytic_liquid(s, ring_geometry(s))["caps"]
            k = s.flat_gap
            assert caps == pytest.approx(2 * math.pi * k**2 * (1 - k / 3))
            assert caps / type2_volume(1.0, h, 1.0, h, 0.0) < 0.01


def test_subsampled_fraction_of_a_film_on_a_synthetic_grid():
    """alpha by sub-sampling on a skewed quadrilateral grid integrates to the film volume (6.6)."""
    s = Scene(single=True, h2=0.1, mesh_type="bodyfitted")
    ring = ring_geometry(s)
    xs = np.linspace(-1.5, 1.5, 91)
    ys = np.linspace(0, 1.5, 46)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    X = X + 0.01 * np.sin(7 * Y)  # not aligned with anything
    quads = np.stack([np.stack([X[:-1, :-1], Y[:-1, :-1]], -1), np.stack([X[1:, :-1], Y[1:, :-1]], -1),
                      np.stack([X[1:, 1:], Y[1:, 1:]], -1), np.stack([X[:-1, 1:], Y[:-1, 1:]], -1)], axis=2)
    quads = quads.reshape(-1, 4, 2)
    alpha, area = liquid_fraction(s, ring, quads, n_sub=32)
    assert 2 * math.pi * alpha @ area == pytest.approx(film_to_liquid(0.1), rel=2e-3)
    assert 2 * math.pi * area.sum() == pytest.approx(math.pi * 1.5**2 * 3.0, rel=1e-2)  # r-weighted cell volumes
    assert ((alpha >= 0) & (alpha <= 1)).all() and ((alpha > 0) & (alpha < 1)).any()


# ----------------------------------------------------------------------------- meshes (OpenFOAM utilities)
@pytest.mark.parametrize("mesh_type", ["bodyfitted", "cartesian"])
def test_graded_mesh_has_far_fewer_cells_than_uniform(mesh_type):
    s = Scene(h1=0.1, h2=0.1, S=0.01, dx_over_h=0.2, mesh_type=mesh_type)
    assert cell_count(layout(s)) < 0.5 * uniform_cell_count(s)


@needs_foam
@pytest.mark.openfoam
@pytest.mark.parametrize("kw", [
    dict(h1=0.1, h2=0.1, S=0.0, mesh_type="bodyfitted"),
    dict(h1=0.07, h2=0.1, S=0.02, mesh_type="bodyfitted"),
    dict(R1=0.65, h1=0.06, h2=0.06, S=0.018, mesh_type="bodyfitted"),
    dict(h1=0.1, h2=0.1, S=0.01, symmetric=True, mesh_type="bodyfitted"),
    dict(single=True, h2=0.1, mesh_type="bodyfitted"),
    dict(h1=0.1, h2=0.1, S=0.01, mesh_type="cartesian"),
    dict(h1=0.1, h2=0.1, S=0.01, symmetric=True, mesh_type="cartesian"),
    dict(R1=0.65, h1=0.06, h2=0.06, S=0.018, dx_over_h=0.5, mesh_type="cartesian"),
])
def test_mesh_checkmesh_clean(tmp_path, kw):
    from wetbridge.dns.case import render_mesh_case
    from wetbridge.dns.solver import make_mesh

    s = Scene(name="m", dx_over_h=kw.pop("dx_over_h", 0.5), **kw)
    info = render_mesh_case(s, tmp_path)
    res = make_mesh(tmp_path)
    assert res["mesh_ok"]
    text = (tmp_path / "log.checkMesh").read_text()
    assert "***" not in text  # no failed check at all
    boundary = (tmp_path / "constant/polyMesh/boundary").read_text()
    for patch in (["sphere2"] if (s.symmetric or s.single) else ["sphere1", "sphere2"]):
        assert patch in boundary
    if s.symmetric:
        assert "symmetryPlane" in boundary
    # integers, exact by construction: the blocks' cell numbers are written from the layout and
    # the Cartesian cut radius keeps every centroid CUT_CLEARANCE * R away (mesh.cartesian_layout)
    assert res["cells"] == info["cells"]


@needs_foam
@pytest.mark.openfoam
@pytest.mark.parametrize("mesh_type", ["cartesian", "bodyfitted"])
def test_uniform_grading_meshes_clean_and_counts_agree(tmp_path, mesh_type):
    """mesh_grading uniform (Fig. 4.10 scene, dx/h 0.33): checkMesh clean, the predicted cell
    count is checkMesh's, no cell of the Cartesian mesh is wider than dx (no outward grading)
    and uniform_cell_count is exactly the cell count of that mesh."""
    from wetbridge.dns.case import render_mesh_case
    from wetbridge.dns.foam import read_back_faces
    from wetbridge.dns.solver import make_mesh

    kw = dict(name="u", h1=0.07, h2=0.1, S=0.0, dx_over_h=0.33, mesh_type=mesh_type)
    cells = {}
    for grading in ("graded", "uniform"):
        s = Scene(mesh_grading=grading, **kw)
        d = tmp_path / grading
        info = render_mesh_case(s, d)
        res = make_mesh(d)
        assert res["mesh_ok"] and "***" not in (d / "log.checkMesh").read_text()
        assert res["cells"] == info["cells"]
        cells[grading] = res["cells"]
    assert cells["graded"] < 0.6 * cells["uniform"]
    quads = read_back_faces(tmp_path / "uniform")
    sides = np.linalg.norm(np.roll(quads, -1, axis=1) - quads, axis=2)
    s = Scene(mesh_grading="uniform", **kw)
    if mesh_type == "cartesian":
        assert sides.max() <= s.dx * (1 + 1e-6)
        assert uniform_cell_count(s) == cells["uniform"]
    else:  # radial cells at dx everywhere; only the tangential size grows with the radius
        assert np.median(sides.min(axis=1)) <= s.dx * (1 + 1e-6)
    assert Scene(mesh_grading="uniform", **kw).mesh_key() != Scene(**kw).mesh_key()


@needs_foam
@pytest.mark.openfoam
@pytest.mark.parametrize("mesh_type", ["cartesian", "bodyfitted"])
@pytest.mark.parametrize("dx_over_h", [0.25, 0.33])
def test_scene_dx_is_the_cell_size_of_films_and_bridge(tmp_path, mesh_type, dx_over_h):
    """Scene.dx = dx_over_h * min(h1, h2), and the generated mesh (read back from polyMesh) has
    that cell size in the films and the bridge: Cartesian, every cell of both films and of the
    bridge region is dx wide in x and r (n = ceil(length/dx) cells on each fine edge: within 2%
    below dx); body-fitted, every film-shell cell outside the gap block is dx deep radially
    (within 10% below: ~18 cells over the shell, measured 0.946 and 0.992) and no bridge cell is
    wider than dx (measured 0.985 dx)."""
    from wetbridge.dns.case import render_mesh_case
    from wetbridge.dns.foam import read_back_faces
    from wetbridge.dns.liquid import ring_geometry
    from wetbridge.dns.mesh import layout
    from wetbridge.dns.solver import make_mesh

    s = Scene(name="d", h1=0.07, h2=0.1, S=0.0, dx_over_h=dx_over_h, mesh_type=mesh_type)
    assert s.dx == pytest.approx(dx_over_h * 0.07, rel=1e-15)
    assert Scene(h1=0.1, h2=0.06, dx_over_h=dx_over_h).dx == pytest.approx(dx_over_h * 0.06, rel=1e-15)
    render_mesh_case(s, tmp_path)
    assert make_mesh(tmp_path)["mesh_ok"]
    q = read_back_faces(tmp_path)
    c = q.mean(axis=1)
    sides = np.linalg.norm(np.roll(q, -1, axis=1) - q, axis=2) / s.dx
    lay = layout(s)
    for i, (cx, R, h, sign) in {1: (-(s.R1 + s.S), s.R1, s.h1, 1.0), 2: (s.R2 + s.S, s.R2, s.h2, -1.0)}.items():
        r = np.hypot(c[:, 0] - cx, c[:, 1])
        film = (r > R) & (r < R + h)
        if mesh_type == "cartesian":
            assert film.sum() > 100 and np.all((sides[film] > 0.98) & (sides[film] <= 1 + 1e-6)), i
        else:   # polar angle from the pole facing the gap, beyond the gap block
            th = np.degrees(np.arctan2(c[:, 1], sign * (c[:, 0] - cx)))
            shell = film & (th > lay.info["theta_a_deg"][i])
            rq = np.hypot(q[shell][:, :, 0] - cx, q[shell][:, :, 1])
            depth = (rq.max(axis=1) - rq.min(axis=1)) / s.dx
            assert shell.sum() > 100 and np.all((depth > 0.9) & (depth <= 1 + 1e-6)), (i, depth.min(), depth.max())
    outside = (np.hypot(c[:, 0] + s.R1 + s.S, c[:, 1]) > s.R1) & (np.hypot(c[:, 0] - s.R2 - s.S, c[:, 1]) > s.R2)
    bridge = (np.abs(c[:, 0]) < 0.5 * s.h) & (c[:, 1] < ring_geometry(s)["R_cyl"]) & outside
    assert bridge.sum() > 20
    widest = sides[bridge].max()
    assert 0.9 < widest <= 1 + 1e-6, widest
    if mesh_type == "cartesian":
        assert sides[bridge].min() > 0.98


def test_first_cell_grading_against_the_geometric_sum():
    from wetbridge.dns.mesh import first_cell_grading

    for L, n, d1 in ((3.0, 22, 0.0164), (2.0, 10, 0.05), (1.0, 5, 0.1)):
        G = first_cell_grading(L, n, d1)
        q = G ** (1.0 / (n - 1))
        assert sum(d1 * q**k for k in range(n)) == pytest.approx(L, rel=1e-9)
    assert first_cell_grading(1.0, 5, 0.3) == 1.0  # never graded down


def _foam_field(path):
    import re

    t = path.read_text()
    m = re.search(r"internalField\s+nonuniform List<scalar>\s*(\d+)\s*\(", t)
    return np.array(t[m.end():].split(")")[0].split(), float)


@needs_foam
@pytest.mark.openfoam
@pytest.mark.parametrize("h, S", [(0.05, 0.0), (0.04, 0.02)])
def test_thin_film_bodyfitted_mesh_graded_clean(tmp_path, monkeypatch, h, S):
    """Thin films: the gas cells above each sphere centre are graded (mesh.GAS_CELL_RATIO_MAX,
    GRADE_TOP_EDGE). Without it (h = 0.05, far_cell 0.25) neighbouring cells there differed 8x in
    volume (checkMesh cellVolumeRatio 0.125), where interFoam blew up at t+ ~ 0.6."""
    import wetbridge.dns.mesh as M
    from wetbridge.dns.case import render_mesh_case
    from wetbridge.dns.solver import make_mesh, run_utility

    def quality(d, s):
        info = render_mesh_case(s, d)
        res = make_mesh(d)
        assert res["mesh_ok"] and "***" not in (d / "log.checkMesh").read_text()
        run_utility("checkMesh -writeFields '(cellVolumeRatio)'", d, "log.checkMesh.fields")
        from wetbridge.dns.foam import read_back_faces

        c = read_back_faces(d).mean(axis=1)
        cvr = _foam_field(d / "constant/cellVolumeRatio")
        top = c[:, 1] > 2.0  # outer gas, above the spheres
        return info, float(cvr[top].min())

    s = Scene(name="m", h1=h, h2=h, S=S, mesh_type="bodyfitted")
    info, cvr_new = quality(tmp_path / "new", s)
    assert info["far_cell_used"] <= M.GAS_CELL_RATIO_MAX * min(
        abs(c) for c in (s.R1 + S, s.R2 + S)) / 30  # the OA top width is < 1/30 here
    assert cvr_new > 0.3
    if h == 0.05:
        monkeypatch.setattr(M, "GAS_CELL_RATIO_MAX", 0.0)
        monkeypatch.setattr(M, "GRADE_TOP_EDGE", False)
        _, cvr_old = quality(tmp_path / "old", s)
        assert cvr_old < 0.15


@needs_foam
@pytest.mark.openfoam
@pytest.mark.parametrize("kw, tol", [(dict(h1=0.1, h2=0.1, S=0.01, mesh_type="cartesian"), 0.004),
                                     (dict(h1=0.1, h2=0.1, S=0.0, mesh_type="bodyfitted"), 0.002)])
def test_initial_liquid_against_analytic(tmp_path, kw, tol):
    """Sub-sampled alpha holds the analytic film + ring liquid; the stair step of setFields does not."""
    from wetbridge.dns.case import initialise_case, render_case, render_mesh_case
    from wetbridge.dns.solver import make_mesh

    s = Scene(name="i", dx_over_h=0.33, **kw)
    render_mesh_case(s, tmp_path / "m")
    make_mesh(tmp_path / "m")
    render_case(s, tmp_path / "c")
    rep = initialise_case(s, tmp_path / "c", tmp_path / "m")
    assert abs(rep["init_error_rel"]) < tol
    if s.mesh_type == "bodyfitted":
        assert abs(rep["stair_step_error_rel"]) > 5 * abs(rep["init_error_rel"])
    text = (tmp_path / "c/0/alpha.water").read_text()
    assert f"{rep['cells']}\n(" in text


@pytest.mark.parametrize("h1,h2,S,R1", [(0.1, 0.1, 0.01, 1.0), (0.07, 0.1, 0.0, 1.0), (0.06, 0.06, 0.018, 0.65)])
def test_initial_films_and_ring_hold_exactly_the_nominal_liquid(h1, h2, S, R1):
    """The ring takes the whole film lens, so films + ring = L1 + L2 (+ flattened-contact caps)."""
    s = Scene(R1=R1, h1=h1, h2=h2, S=S, mesh_type="bodyfitted")
    budget = analytic_liquid(s, ring_geometry(s))
    nominal = film_to_liquid(h1 / R1, radius=R1) + film_to_liquid(h2)
    assert budget["total"] - budget["caps"] == pytest.approx(nominal, rel=1e-7)  # ring by quadrature


def test_wall_cell_inside_the_exact_sphere_starts_wet():
    """The contact cusp at S = 0 on a fine body-fitted mesh (Fig. 4.10 scene, dx/h 0.15): cells
    on sphere 1's wall lie wholly inside the exact sphere (vertices 3e-4 deep, measured). As
    wall cells they take the liquid of the bridge (a dry wall cell would stop the run as a
    rupture); a cell that is not on a wall and inside the solid stays dry."""
    s = Scene(h1=0.07, h2=0.1, S=0.0, dx_over_h=0.15, mesh_type="bodyfitted")
    ring = ring_geometry(s)
    quad = np.array([[[-0.0041, 0.08741], [-0.00496, 0.09611], [-0.00479, 0.09677], [-0.00396, 0.088]]])
    dry, _ = liquid_fraction(s, ring, quad)
    wet, _ = liquid_fraction(s, ring, quad, wall_cells=np.array([True]))
    assert dry[0] == 0.0 and wet[0] == 1.0
    deep = np.array([[[-0.5, 0.1], [-0.49, 0.1], [-0.49, 0.11], [-0.5, 0.11]]])  # inside sphere 1
    assert liquid_fraction(s, ring, deep, wall_cells=np.array([False]))[0][0] == 0.0


@needs_foam
@pytest.mark.openfoam
def test_fine_bodyfitted_contact_cusp_wall_cells_start_wet(tmp_path):
    """The real mesh of the Fig. 4.10 scene at dx/h 0.15 (S = 0): no sphere-wall cell starts
    dry (measured before the fix: 3 per sphere below alpha 0.05; one of them still at 0 when
    the round-off of W - w_sol was taken for liquid-free samples)."""
    from wetbridge.dns.case import initialise_case, render_case, render_mesh_case
    from wetbridge.dns.foam import read_back_faces, wall_cell_mask
    from wetbridge.dns.solver import make_mesh

    s = Scene(name="cusp", h1=0.07, h2=0.1, S=0.0, dx_over_h=0.15, mesh_type="bodyfitted")
    render_mesh_case(s, tmp_path / "mesh")
    make_mesh(tmp_path / "mesh")
    render_case(s, tmp_path / "case")
    rep = initialise_case(s, tmp_path / "case", tmp_path / "mesh")
    quads = read_back_faces(tmp_path / "case")
    walls = wall_cell_mask(tmp_path / "case", len(quads))
    alpha, _ = liquid_fraction(s, ring_geometry(s), quads, wall_cells=walls)
    assert alpha[walls].min() > 0.5
    assert abs(rep["init_error_rel"]) < 1e-3


def test_resolution_from_a_recommended_json_sets_the_defaults_dx_and_dt(tmp_path):
    """dns.resolution.from: the convergence stage's recommended setting replaces the defaults'
    dx_over_h and dt; a row that sets its own keeps it; no setting / a bad file is a clear error."""
    import json

    rec = tmp_path / "recommended.json"
    rec.write_text(json.dumps({"tolerance": 0.02, "status": "ok", "setting": {"case": "dx0.2", "dx_over_h": 0.2, "dt": 0.01}}))
    section = {"enabled": True, "resolution": {"from": str(rec)},
               "defaults": {**STATED, "h1": 0.07, "h2": 0.1, "S": 0.0, "dx_over_h": 0.33, "dt": 0.005},
               "cases": [{"name": "a"}, {"name": "b", "dx_over_h": 0.25}]}
    a, b = expand_cases(section)
    assert (a.dx_over_h, a.dt) == (0.2, 0.01)
    assert (b.dx_over_h, b.dt) == (0.25, 0.01)
    cfg = validate({"dns": section, "analysis": {"enabled": False}})
    assert cfg["dns"]["resolution"]["from"] == str(rec)
    rec.write_text(json.dumps({"status": "no setting reaches the tolerance 0.02; finest: dx0.15", "setting": None}))
    with pytest.raises(ConfigError) as e:
        validate({"dns": section, "analysis": {"enabled": False}})
    assert "resolution.from" in str(e.value) and "recommends no setting (no setting reaches the tolerance 0.02" in str(e.value)
    rec.write_text(json.dumps({"setting": {"dx_over_h": 0.9, "dt": 0.01}}))
    with pytest.raises(SceneError, match=r"setting.dx_over_h=0.9 out of range; allowed: 0.02 <= dx_over_h <= 0.5"):
        expand_cases(section)
    with pytest.raises(SceneError, match="no such file"):
        expand_cases({**section, "resolution": {"from": str(tmp_path / "missing.json")}})


def test_points_reader_reads_ascii_and_gzip_and_names_a_binary_file(tmp_path):
    """wetbridge.dns.foam.read_points, the one points reader (mesh set-up and the extractor's wedge
    angle): the numbers written here come back exactly from ``points`` and ``points.gz``; a binary
    file is an error naming it, a missing one FileNotFoundError."""
    from wetbridge.dns import foam

    pts = np.array([[0.0, 0.0, 0.0], [1.5, -2.25e-3, 3.0], [-0.125, 1e-12, 7.0]])
    body = "\n".join(f"({x!r} {y!r} {z!r})" for x, y, z in pts.tolist())
    text = (f"FoamFile\n{{\n    version 2.0;\n    format ascii;\n    class vectorField;\n    object points;\n}}\n"
            f"// note\n\n{len(pts)}\n(\n{body}\n)\n")
    a, b, c = (tmp_path / n for n in ("a", "b", "c"))
    for d in (a, b, c):
        d.mkdir()
    (a / "points").write_text(text)
    with gzip.open(b / "points.gz", "wt") as fh:
        fh.write(text)
    assert np.array_equal(foam.read_points(a), pts) and np.array_equal(foam.read_points(b), pts)
    (c / "points").write_text(text.replace("format ascii", "format binary"))
    with pytest.raises(foam.FoamFormatError, match="binary"):
        foam.read_points(c)
    with pytest.raises(FileNotFoundError):
        foam.read_points(tmp_path)
