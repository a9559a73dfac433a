"""Virtual sandbox, part 1 (wetbridge.sandbox.scan, wetbridge.sandbox.surface): the reconstructed
sand body against the known synthetic landscape, the mesh checks, the readers and the refusals.

Tolerances of the reconstruction come from scripts/bench_sandbox_surface.py (default synthetic
TUG scan, relief 4 mm, 0.2 mm ray spacing, grid 0.4 mm): height field clean RMS 0.032 mm,
max 0.37 mm, area -1.04 %; noisy (0.1 mm depth noise, holes, 1 % flying pixels, 5 degree tilt)
RMS 0.064 mm, max 0.79 mm, area +1.44 %. The bounds below are those with a margin of ~1.5x
(the scan is seeded, but the RANSAC and median steps differ in the last bits between CPUs).
"""
import json
import math

import numpy as np
import pytest

from wetbridge.sandbox import scan as S
from wetbridge.sandbox import surface as SF
from wetbridge.sandbox.scan import CloudError

CLEAN = {"noise": 0.0, "outliers": 0.0, "holes": 0, "dropout": 0.0}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = {}
    for label, syn in (("clean", CLEAN), ("noisy", {})):
        d = tmp_path_factory.mktemp(label)
        out[label] = (SF.build_surface({"synthetic": syn}, d), d)
    return out


@pytest.mark.parametrize("label, rms, hmax, area", [("clean", 0.05e-3, 0.6e-3, 0.02),
                                                    ("noisy", 0.09e-3, 1.2e-3, 0.025)])
def test_reconstruction_matches_the_true_landscape(built, label, rms, hmax, area):
    r, d = built[label]
    t = r["truth"]
    assert t["height_uncovered"] == 0
    assert t["height_rms"] < rms, t
    assert t["height_max"] < hmax, t
    assert abs(t["area_error"]) < area, t
    # the relief is resolved at all: the errors are small against the relief itself
    assert t["height_rms"] < 0.03 * t["relief"]
    assert json.loads((d / "surface.json").read_text())["truth"] == t   # JSON keeps repr floats


def test_noisy_scan_cleaning_counts_and_tilt(built):
    r, _ = built["noisy"]
    c = r["counts"]
    assert c["statistical_outliers"] > 0 and c["local_outliers"] > 0
    # the flying pixels (1 % of the rays) are mostly removed: at most 1.5 % of the points go
    assert c["statistical_outliers"] + c["local_outliers"] < 0.015 * c["points_read"] + 50
    # 5 degree tilt recovered to 0.15 degree (measured 0.09: the hills' feet bias the plane)
    assert r["clean"]["tilt_deg"] == pytest.approx(5.0, abs=0.15)


@pytest.mark.parametrize("label", ["clean", "noisy"])
def test_surface_files_closed_outward_bounded(built, label):
    r, d = built[label]
    ch = r["checks"]
    assert ch["watertight"] and ch["manifold"] and ch["oriented"] and ch["outward"]
    assert r["triangles"] <= SF.SURFACE_DEFAULTS["max_triangles"]
    V, F, N = SF.read_stl(d / "surface.stl")
    assert len(F) == r["triangles"]
    # merge the STL's corner copies back to vertices: closed and outward again from the file
    uv, inv = np.unique(V.astype(np.float32), axis=0, return_inverse=True)
    back = SF.mesh_checks(uv, inv.reshape(-1, 3))
    assert back["watertight"] and back["outward"] and back["manifold"]
    # the stored facet normals agree with the vertex order (float32: 1e-4)
    tri = V[F]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1)[:, None]
    assert np.abs(n - N).max() < 1e-4
    # volume = the integral of the top minus the bottom over the footprint (midpoint rule on
    # the grid's triangles is exact for the piecewise-linear top)
    s = SF.load_surface(d)
    x0, x1, y0, y1 = s.footprint
    cells = (s.grid_z[:-1, :-1] + s.grid_z[1:, 1:]) / 3 + (s.grid_z[1:, :-1] + s.grid_z[:-1, 1:]) / 6
    vol = ((cells - s.z_bottom).sum() * (x1 - x0) * (y1 - y0) / cells.size)
    assert back["volume"] == pytest.approx(vol, rel=1e-5)  # float32 coordinates in the STL
    import meshio

    m = meshio.read(d / "surface.vtk")
    assert len(m.cells_dict["triangle"]) == r["triangles"]
    assert (d / "contours.png").stat().st_size > 10_000


def test_height_at(built):
    _, d = built["noisy"]
    s = SF.load_surface(d)
    X, Y = np.meshgrid(s.grid_x, s.grid_y)
    # at the nodes: the node heights (the node coordinate's rounding, 1e-16 relative, moves it
    # along a slope of order 1: 1e-12 m is far above that and far below any height step)
    assert np.abs(SF.height_at(s, X, Y) - s.grid_z).max() < 1e-12
    assert np.array_equal(SF.height_at(d, X, Y), SF.height_at(s, X, Y))
    # in the cell: on the triangle's plane (00, 10, 11): the mean of the three corners at the centroid
    i, j = 7, 5
    dx, dy = s.grid_x[1] - s.grid_x[0], s.grid_y[1] - s.grid_y[0]
    xc, yc = s.grid_x[i] + 2 * dx / 3, s.grid_y[j] + dy / 3
    want = (s.grid_z[j, i] + s.grid_z[j, i + 1] + s.grid_z[j + 1, i + 1]) / 3
    assert SF.height_at(s, xc, yc) == pytest.approx(want, rel=1e-12, abs=1e-15)
    out = SF.height_at(s, [-1e-3, s.grid_x[-1] + 1e-3], [1e-3, 1e-3])
    assert np.isnan(out).all()
    assert SF.height_at(s, np.zeros((2, 3)) + 0.01, 0.01).shape == (2, 3)


def test_triangle_bound_and_settings_checked(tmp_path):
    syn = {"rays": [80, 60], "holes": 1}
    r = SF.build_surface({"synthetic": syn, "max_triangles": 2000}, tmp_path)
    assert 1000 < r["triangles"] <= 2000
    assert r["checks"]["watertight"] and r["checks"]["outward"]
    for bad, word in (({"max_triangles": 10}, "max_triangles"), ({"method": "marching"}, "method"),
                      ({"cell": -1}, "cell"), ({"depth": 3}, "unknown key"),
                      ({"synthetic": {"nois": 1}}, "unknown synthetic key"),
                      ({"input": str(tmp_path / "none.ply")}, "input"), ({"up": [0, 0, 0]}, "up"),
                      ({"poisson_depth": 20}, "poisson_depth"),
                      ({"synthetic": {"width": -0.01}}, r"synthetic\.width"),
                      ({"synthetic": {"rays": [5, 5]}}, r"synthetic\.rays"),
                      ({"synthetic": {"dropout": 1.0}}, r"synthetic\.dropout"),
                      ({"heightmap_nodata": -3}, "heightmap_nodata")):
        with pytest.raises(CloudError, match=word):
            SF.build_surface(bad, tmp_path / "bad")


def test_mesh_checks_can_fail():
    V, F = SF.heightfield_mesh(np.linspace(0, 1, 4), np.linspace(0, 1, 3), np.ones((3, 4)), 0.0)
    ok = SF.mesh_checks(V, F)
    assert ok["watertight"] and ok["manifold"] and ok["outward"]
    assert ok["volume"] == pytest.approx(1.0, rel=1e-12)
    flipped = F.copy()
    flipped[0] = flipped[0, ::-1]
    assert not SF.mesh_checks(V, flipped)["oriented"]
    assert not SF.mesh_checks(V, F[1:])["watertight"]
    assert not SF.mesh_checks(V, F[:, ::-1])["outward"]       # all inward: closed, volume < 0
    # two boxes sharing one corner vertex: closed and oriented but not a manifold there
    V2 = np.vstack([V, V + [1.0, 1.0, 1.0]])
    F2 = np.vstack([F, F + len(V)])
    corner = np.flatnonzero((np.abs(V2 - [1.0, 1.0, 1.0]) < 1e-12).all(axis=1))
    F2[F2 == corner[1]] = corner[0]
    c2 = SF.mesh_checks(V2, F2)
    assert c2["watertight"] and c2["oriented"] and not c2["manifold"]


def test_hole_filling_is_harmonic():
    x = np.linspace(0, 1, 21)
    X, Y = np.meshgrid(x, x)
    z = 2 * X - Y + 0.5           # linear: harmonic, the fill must reproduce it
    holed = z.copy()
    holed[5:12, 6:15] = np.nan
    holed[0, 0] = np.nan          # a corner hole (zero-gradient edge condition)
    filled = SF.fill_holes(holed)
    assert np.abs(filled[5:12, 6:15] - z[5:12, 6:15]).max() < 1e-12
    assert np.isfinite(filled).all()
    with pytest.raises(CloudError, match="all holes"):
        SF.fill_holes(np.full((3, 3), np.nan))


def test_plane_fit_recovers_a_known_tilt():
    rng = np.random.default_rng(4)
    n = 20000
    p = np.column_stack([rng.random(n) * 0.05, rng.random(n) * 0.03, rng.normal(0, 1e-4, n)])
    bump = rng.random(n) < 0.3            # 30 % of the points on a raised block: not the ground
    p[bump, 2] += 0.003
    R = S.rotation_tilt(7.0, 120.0)
    q = p @ R.T + [0.1, 0.2, 0.3]
    nrm, c, inl = S.fit_plane_ransac(q, threshold=4e-4, iterations=200, seed=2)
    want = R @ [0, 0, 1]
    angle = math.degrees(math.acos(min(1.0, float(nrm @ want))))
    assert angle < 0.02                  # 0.1 mm noise over 50 mm: ~3e-3 degree expected
    assert c == pytest.approx(float(want @ [0.1, 0.2, 0.3]), abs=2e-5)
    assert inl.sum() == pytest.approx((~bump).sum(), rel=0.01)
    assert np.allclose(S.rotation_onto_z(want) @ want, [0, 0, 1], atol=1e-12)
    # up picks the side: the opposite up gives the opposite normal
    nrm2, c2, _ = S.fit_plane_ransac(q, 4e-4, 200, 2, up=(0, 0, -1))
    assert np.allclose(nrm2, -nrm) and c2 == pytest.approx(-c)


# ------------------------------------------------------------------------------------------
# readers and refusals
# ------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def cloud():
    rng = np.random.default_rng(5)
    return np.column_stack([rng.random(500) * 0.04, rng.random(500) * 0.03, rng.normal(0, 1e-3, 500)])


def test_csv_round_trip(tmp_path, cloud):
    S.write_csv(tmp_path / "a.csv", cloud)
    S.write_csv(tmp_path / "b.csv", cloud, header=False)
    # %.9g: 9 significant digits
    assert np.allclose(S.read_cloud(tmp_path / "a.csv"), cloud, rtol=1e-8, atol=0)
    assert np.allclose(S.read_cloud(tmp_path / "b.csv"), cloud, rtol=1e-8, atol=0)
    (tmp_path / "c.xyz").write_text("\n".join(" ".join(f"{v:.17g}" for v in row) for row in cloud) + "\n")
    assert np.array_equal(S.read_cloud(tmp_path / "c.xyz"), cloud)
    (tmp_path / "d.csv").write_text("intensity,Z,y,X\n" + "\n".join(
        f"7,{float(z)!r},{float(y)!r},{float(x)!r}" for x, y, z in cloud) + "\n")
    assert np.array_equal(S.read_cloud(tmp_path / "d.csv"), cloud)


@pytest.mark.parametrize("binary", [True, False])
def test_ply_round_trip(tmp_path, cloud, binary):
    S.write_ply(tmp_path / "a.ply", cloud, binary=binary)
    got = S.read_cloud(tmp_path / "a.ply")
    assert np.allclose(got, cloud, rtol=1e-7, atol=1e-12)     # float32 in the file


def test_ply_with_extra_properties_and_faces(tmp_path, cloud):
    # what a camera exports: double coordinates, colours, then a face element
    n = len(cloud)
    rec = np.zeros(n, dtype=[("nx", ">f4"), ("x", ">f8"), ("y", ">f8"), ("z", ">f8"), ("red", "u1")])
    rec["x"], rec["y"], rec["z"] = cloud.T
    head = (f"ply\nformat binary_big_endian 1.0\ncomment camera\nelement vertex {n}\nproperty float nx\n"
            "property double x\nproperty double y\nproperty double z\nproperty uchar red\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n")
    (tmp_path / "cam.ply").write_bytes(head.encode() + rec.tobytes() + b"\x03" + np.array([0, 1, 2], ">i4").tobytes())
    assert np.array_equal(S.read_cloud(tmp_path / "cam.ply"), cloud)


def test_heightmap_round_trip(tmp_path):
    land = S.Landscape()
    pix, h = 2e-4, 8e-3
    rows, cols = int(land.length / pix) + 1, int(land.width / pix) + 1
    X, Y = np.meshgrid(np.arange(cols) * pix, (rows - 1 - np.arange(rows)) * pix)
    z = land(X, Y) + 4e-3                    # grey levels are >= 0: lift the lake above 0
    S.write_heightmap(tmp_path / "h.png", z, height=h)
    pts = S.read_cloud(tmp_path / "h.png", heightmap_pixel=pix, heightmap_height=h)
    assert len(pts) == rows * cols
    want = land(pts[:, 0], pts[:, 1]) + 4e-3
    assert np.abs(pts[:, 2] - want).max() <= 0.5 * h / 65535 + 1e-12   # 16-bit quantisation
    S.write_heightmap(tmp_path / "h8.png", z, height=h, bits=8)
    pts8 = S.read_cloud(tmp_path / "h8.png", heightmap_pixel=pix, heightmap_height=h, heightmap_nodata=0)
    assert np.abs(pts8[:, 2] - (land(pts8[:, 0], pts8[:, 1]) + 4e-3)).max() <= 0.5 * h / 255 + 1e-12


def test_malformed_clouds_refused_with_reasons(tmp_path, cloud):
    (tmp_path / "empty.csv").write_text("")
    (tmp_path / "head.csv").write_text("x,y,z\n")
    (tmp_path / "two.csv").write_text("1,2\n3,4\n")
    (tmp_path / "noz.csv").write_text("x,y,w\n1,2,3\n")
    (tmp_path / "a.obj").write_text("v 1 2 3\n")
    (tmp_path / "bad.ply").write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n2\n3\n")
    S.write_ply(tmp_path / "cut.ply", cloud)
    data = (tmp_path / "cut.ply").read_bytes()
    (tmp_path / "cut.ply").write_bytes(data[:-100])
    for name, word in (("empty.csv", "empty"), ("head.csv", "empty"), ("two.csv", "2 columns"),
                       ("noz.csv", r"\['z'\]"), ("a.obj", "unknown format"), ("bad.ply", r"\['y', 'z'\]"),
                       ("cut.ply", "the file has"), ("missing.csv", "no such file")):
        with pytest.raises(CloudError, match=word):
            S.read_cloud(tmp_path / name)
    # NaN/inf rows: dropped and counted, or refused
    bad = cloud.copy()
    bad[[3, 10, 11], 1] = np.nan
    bad[20, 2] = np.inf
    pts, rep = S.check_cloud(bad)
    assert rep == {"points_read": 500, "nonfinite_dropped": 4} and len(pts) == 496
    with pytest.raises(CloudError, match="4 of 500 rows have NaN/inf"):
        S.check_cloud(bad, nonfinite="refuse")
    with pytest.raises(CloudError, match="needs at least min_points = 100"):
        S.check_cloud(cloud[:99])
    with pytest.raises(CloudError, match="empty"):
        S.check_cloud(np.zeros((0, 3)))
    with pytest.raises(CloudError, match=r"shape \(500, 2\)"):
        S.check_cloud(cloud[:, :2])
    t = np.linspace(0, 1, 300)[:, None]
    with pytest.raises(CloudError, match="one line"):
        S.check_cloud(np.array([0.1, 0.2, 0.3]) + t * [1.0, 2.0, 0.5])
    with pytest.raises(CloudError, match="one place"):
        S.check_cloud(np.tile([0.1, 0.2, 0.3], (300, 1)))
    # a vertical line seen from above has no footprint: refused by the pipeline as well
    S.write_csv(tmp_path / "line.csv", np.array([0.0, 0.0, 0.0]) + t * [0.0, 0.0, 1.0])
    with pytest.raises(CloudError, match="one line"):
        SF.build_surface({"input": str(tmp_path / "line.csv")}, tmp_path / "o")


def test_voxel_downsampling_bounds_the_cloud():
    rng = np.random.default_rng(6)
    n = 1_000_000
    p = np.column_stack([rng.random(n) * 0.04, rng.random(n) * 0.03, rng.normal(0, 1e-4, n)])
    out, voxel = S.reduce_cloud(p, 50_000)
    assert 20_000 < len(out) <= 50_000 and voxel > 0
    # voxel means stay on the surface and cover the footprint
    assert np.abs(out[:, 2]).max() < 7e-4   # 7 sigma of the noise: a voxel may hold one point
    assert out[:, 0].min() < voxel and out[:, 0].max() > 0.04 - voxel
    same, v = S.reduce_cloud(p[:1000], 50_000)
    assert v is None and same is not None and len(same) == 1000


def test_ten_million_points_are_reduced_and_reconstructed(tmp_path):
    """A camera-size cloud of 10^7 points (binary PLY, as a depth camera exports it: a tilted
    noisy hill field) goes through build_surface: voxel down-sampled to at most max_points
    first, then cleaned and reconstructed to a closed surface whose heights follow the field.
    Its cost is measured in scripts/bench_sandbox_surface.py (13 s CPU here), not here."""
    rng = np.random.default_rng(11)
    n = 10_000_000
    x, y = rng.random(n) * 0.04, rng.random(n) * 0.03
    truth = lambda x, y: 2e-3 * np.exp(-((x - 0.02) ** 2 + (y - 0.015) ** 2) / (2 * 0.006 ** 2))
    p = np.column_stack([x, y, truth(x, y) + rng.normal(0, 5e-5, n)])
    del x, y
    R = S.rotation_tilt(3.0, 40.0)
    path = tmp_path / "camera.ply"
    S.write_ply(path, p @ R.T + np.array([0.01, 0.02, 0.1]), binary=True)
    del p
    res = SF.build_surface({"input": str(path), "max_triangles": 5000}, tmp_path / "out")
    assert res["checks"]["watertight"] and res["checks"]["outward"] and res["triangles"] <= 5000
    assert res["counts"]["points_read"] == n and res["counts"]["points_after_downsample"] <= 200_000
    # the hill's top and the flat ground come back (within 0.2 mm: a 5000-triangle grid of 0.8 mm
    # cells under a 2 mm hill of 6 mm width; measured 0.07 mm); the levelled footprint starts at
    # (0, 0), where the untilted field started
    h = SF.height_at(tmp_path / "out", np.array([0.02, 0.002]), np.array([0.015, 0.002]))
    assert abs(h[0] - 2e-3) < 2e-4 and abs(h[1]) < 2e-4


@pytest.mark.slow
def test_poisson_is_selectable(tmp_path):
    pytest.importorskip("pymeshlab")
    syn = {"rays": [60, 45], "holes": 0, "letters": ""}
    r = SF.build_surface({"synthetic": syn, "method": "poisson", "poisson_depth": 6,
                          "max_triangles": 4000}, tmp_path)
    ch = r["checks"]
    assert ch["watertight"] and ch["manifold"] and ch["outward"] and r["triangles"] <= 4000
    # coarse (60 x 45 rays, depth 6): within 0.1 relief RMS of the truth
    assert r["truth"]["height_rms"] < 0.1 * r["truth"]["relief"]


def test_flat_tilted_plane_gives_a_slab(tmp_path):
    # a flat sandbox (a plane cloud is not degenerate: it has a footprint): the body is the slab
    # footprint x base_depth; the plane is exact, so only rounding separates the volumes
    x, y = np.meshgrid(np.linspace(0, 0.03, 61), np.linspace(0, 0.02, 41))
    p = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)]) @ S.rotation_tilt(3.0, 10.0).T + [1.0, 2.0, 0.5]
    S.write_csv(tmp_path / "flat.csv", p)
    r = SF.build_surface({"input": str(tmp_path / "flat.csv"), "base_depth": 0.004}, tmp_path / "o")
    x0, x1, y0, y1 = r["footprint"]
    assert (x1 - x0, y1 - y0) == pytest.approx((0.03, 0.02), rel=1e-6)   # %.9g in the CSV
    assert r["checks"]["volume"] == pytest.approx((x1 - x0) * (y1 - y0) * 0.004, rel=1e-5)
    assert r["clean"]["tilt_deg"] == pytest.approx(3.0, abs=1e-4)
    assert "truth" not in r


def _dry_run(workdir, surface):
    import subprocess
    import sys

    from conftest import REPO

    (workdir / "c.json").write_text(json.dumps({"sandbox": {"enabled": True, "surface": surface}}))
    return subprocess.run([sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "-n", "-d", str(workdir),
                           "results/sandbox/demo/surface/surface.stl", "--configfile", str(workdir / "c.json")],
                          cwd=REPO, capture_output=True, text=True, timeout=600)


def test_a_scan_file_is_an_input_of_the_surface_rule_and_a_missing_one_is_refused(tmp_path, cloud):
    """surface.input = a scan file: the sandbox_surface job lists it as input (so a new scan
    reruns the reconstruction); a path that does not exist stops the dry run with a message
    naming the key, before any job."""
    S.write_csv(tmp_path / "scan.csv", cloud)
    proc = _dry_run(tmp_path, {"input": "scan.csv"})
    assert proc.returncode == 0, proc.stderr[-2000:]
    job = proc.stdout[proc.stdout.index("rule sandbox_surface:"):]
    assert "scan.csv" in job[:job.index("output:")], job[:600]
    proc = _dry_run(tmp_path, {"input": "nothing.csv"})
    assert proc.returncode != 0
    msg = proc.stdout + proc.stderr
    assert "sandbox.surface" in msg and "'nothing.csv'" in msg and "allowed" in msg, msg[-2000:]
