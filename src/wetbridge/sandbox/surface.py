"""Closed surface of the sand body from a cleaned scan, and its files (thesis chapter 7,
Sec. 7.2.2 and Fig. 7.5: camera output -> triangle mesh -> STL/VTK for LIGGGHTS).

The sand body is the region between the measured top surface z = h(x, y) over the footprint
rectangle and a flat bottom at z = -``base_depth`` (the ground plane fitted by
:mod:`wetbridge.sandbox.scan` is z = 0): top + four side walls + bottom, so that the mesh is
closed (every edge shared by exactly two triangles, consistently oriented) and its normals point
out of the sand (signed volume > 0), as LIGGGHTS' ``fix mesh/surface`` + ``wall/gran`` needs.

Two reconstructions (``method``):

* ``heightfield`` (the default): robust gridding of z(x, y): the median height of the points
  around each node of a regular grid (nodes with fewer than ``min_points_per_cell`` points are
  holes), holes filled by the discrete Laplace equation (harmonic interpolation from the
  surrounding nodes), then the grid triangulated (two triangles per cell) and closed by walls and
  a bottom fan. The triangle count is 2 nx ny + 6 (nx + ny); the grid spacing is the larger of
  ``cell`` (default 2 x the mean point spacing) and the spacing that keeps the count within
  ``max_triangles``.
* ``poisson``: screened Poisson reconstruction (Kazhdan, Bolitho & Hoppe 2006, as used through
  CloudCompare in the thesis) by pymeshlab, at octree ``poisson_depth``, of the cleaned points
  with their PCA normals plus points on the side walls and the bottom (outward normals), so that
  the reconstructed surface closes around the sand body; then quadric edge-collapse decimation
  to ``max_triangles``.

Why the height field is the default (measured by scripts/bench_sandbox_surface.py on the
synthetic TUG landscape of :func:`wetbridge.sandbox.scan.synthetic_scan`: 40 x 30 mm, relief
4 mm, 200 x 150 rays; "noisy": 0.1 mm depth noise, 4 holes, 2 % drop-outs, 1 % flying pixels,
5 degree tilt):

    ============  =====  ==============  ========  ===========  ==========  ===========
    method        scan   height RMS, mm  max, mm   area error   CPU s       triangles
    ============  =====  ==============  ========  ===========  ==========  ===========
    heightfield   clean  0.032           0.37      -1.0 %       3.0         16050
    heightfield   noisy  0.064           0.79      +1.4 %       2.3         15334
    poisson (8)   clean  0.22            1.6       -0.6 %       22.8        20000
    poisson (8)   noisy  0.18            1.25      +10.6 %      19.4        20000
    open3d (8)    clean  0.088           2.6       -0.6 %       9.2         20000
    open3d (8)    noisy  0.053           0.67      +3.2 %       9.4         20000
    ============  =====  ==============  ========  ===========  ==========  ===========

(whole CPU: build_surface including the synthetic scan and the comparison; the height-field
reconstruction step itself takes 0.01 s CPU, Poisson's the difference, ~17-20 s. The open3d rows:
open3d 0.20.0's screened Poisson and quadric decimation on the same wall- and bottom-augmented
points, run in a separate environment, 6-7 s of its CPU; closed and outward too; it needs
Debian's libusb-1.0-0 and adds 907 MB. Measured 2026-12-17, not a dependency of the project.)

A sandbox seen from above by one camera is a height field, so the 2.5-D gridding loses nothing;
it is 3-7x more accurate in height than Poisson (whose implicit function smooths sharp features
and, on the noisy scan, follows the noise: +10.6 % area), closed and manifold by construction
(Poisson's output needs topology-preserving decimation to stay closed, and is checked), about
1000x cheaper, and needs no extra package (pymeshlab adds 280 MB to the venv, open3d 907 MB;
open3d's Poisson is 17% closer on the noisy scan in RMS but 7x worse in its largest error on
the clean one). Poisson stays
selectable (``method: poisson``) for scans that are not height fields.

Outputs of :func:`build_surface` (all written atomically through :mod:`wetbridge.io`):
``surface.stl`` (binary STL, metres, z up, closed, outward normals), ``surface.vtk`` (legacy VTK
polydata through meshio, for ParaView), ``surface.json`` (settings, counts, bounding box, the
checks, the timings, and for a synthetic scan the errors against the true surface),
``surface_grid.npz`` (the top surface as a height grid: what :func:`height_at` reads),
``contours.png`` (height contours over the footprint, as the sandbox projects them on the sand)
and, for a synthetic scan, ``scan.ply`` (the raw synthetic cloud).
"""
from __future__ import annotations

import contextlib
import copy
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io import atomic_path, pyplot, save_figure, write_json
from ..schema_defaults import stage_defaults
from . import scan as _scan
from .scan import CloudError

#: Settings of :func:`build_surface` and their defaults (lengths in m), from the stage's schema
#: (workflow/schemas/sandbox.schema.yaml ``surface``: the one place they are written, with each
#: key's meaning); checked, ranges included, by :func:`settings_with_defaults` (check_config calls
#: it before any job); ``synthetic`` holds :data:`wetbridge.sandbox.scan.SCAN_DEFAULTS`.
SURFACE_DEFAULTS = stage_defaults("sandbox", "surface")

_RANGES = {  # key: (kind, low, high) for the numeric settings; None = unbounded
    "heightmap_pixel": (float, 0.0, None), "heightmap_height": (float, 0.0, None),
    "min_points": (int, 4, None), "max_points": (int, 1000, None), "neighbours": (int, 4, 256),
    "outlier_std_ratio": (float, 0.0, None), "local_mad_ratio": (float, 0.0, None),
    "ransac_iterations": (int, 1, None), "min_points_per_cell": (int, 1, None),
    "max_triangles": (int, 1000, None), "base_depth": (float, 0.0, None),
    "poisson_depth": (int, 4, 12), "contour_interval": (float, 0.0, None),
}
METHODS = ("heightfield", "poisson")


def settings_with_defaults(settings: dict | None) -> dict:
    """``settings`` over :data:`SURFACE_DEFAULTS`, checked: a wrong key or value raises
    :class:`CloudError` naming the key and what is allowed."""
    s = copy.deepcopy(SURFACE_DEFAULTS)
    settings = dict(settings or {})
    unknown = set(settings) - set(s)
    if unknown:
        raise CloudError(f"sandbox surface: unknown key(s) {sorted(unknown)} (allowed: {sorted(s)})")
    syn = settings.pop("synthetic", None) or {}
    bad = set(syn) - set(_scan.SCAN_DEFAULTS)
    if bad:
        raise CloudError(f"sandbox surface: unknown synthetic key(s) {sorted(bad)} "
                         f"(allowed: {sorted(_scan.SCAN_DEFAULTS)})")
    s.update(settings)
    s["synthetic"].update(syn)
    for key, (kind, lo, hi) in _RANGES.items():
        v = s[key]
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        ok = ok and (kind is float or float(v).is_integer())
        ok = ok and v > lo and (hi is None or v <= hi)
        if not ok:
            rng = f"> {lo}" + (f" and <= {hi}" if hi is not None else "")
            raise CloudError(f"sandbox surface: {key} = {v!r} must be a{'n integer' if kind is int else ' number'} {rng}")
    for key in ("cell", "plane_threshold"):
        v = s[key]
        if v is not None and not (isinstance(v, (int, float)) and v > 0):
            raise CloudError(f"sandbox surface: {key} = {v!r} must be null (automatic) or a number > 0 (m)")
    if s["method"] not in METHODS:
        raise CloudError(f"sandbox surface: method = {s['method']!r} must be one of {METHODS}")
    if s["method"] == "poisson":
        import importlib.util

        if importlib.util.find_spec("pymeshlab") is None:
            raise CloudError("sandbox surface: method = 'poisson' needs pymeshlab, which is not in "
                             "requirements.txt (pip install pymeshlab==2025.7.post1, 280 MB), or use "
                             "method: heightfield")
    nd = s["heightmap_nodata"]
    if nd is not None and not (isinstance(nd, int) and not isinstance(nd, bool) and 0 <= nd <= 65535):
        raise CloudError(f"sandbox surface: heightmap_nodata = {nd!r} must be null or a grey level 0..65535")
    if s["input"] == "synthetic":
        _scan.synthetic_settings(s["synthetic"])
    if s["nonfinite"] not in ("drop", "refuse"):
        raise CloudError(f"sandbox surface: nonfinite = {s['nonfinite']!r} must be 'drop' or 'refuse'")
    up = np.asarray(s["up"], float) if isinstance(s["up"], (list, tuple)) else np.zeros(0)
    if up.shape != (3,) or not np.isfinite(up).all() or np.linalg.norm(up) == 0:
        raise CloudError(f"sandbox surface: up = {s['up']!r} must be a non-zero [x, y, z] vector")
    if s["input"] != "synthetic" and not Path(str(s["input"])).is_file():
        raise CloudError(f"sandbox surface: input = {s['input']!r} is neither 'synthetic' nor an existing file "
                         f"(allowed: 'synthetic', an absolute path or a path under the working directory {Path.cwd()})")
    return s


# --------------------------------------------------------------------------------------------
# the surface
# --------------------------------------------------------------------------------------------

@dataclass
class Surface:
    """A closed triangulated sand body and its top surface as a height grid.

    ``vertices`` (m, 3) and ``faces`` (n, 3) (counter-clockwise seen from outside);
    ``grid_x`` (nx+1,), ``grid_y`` (ny+1,), ``grid_z`` (ny+1, nx+1): the top surface sampled at
    the grid nodes, interpolated linearly on the triangles (x0, y0)-(x1, y0)-(x1, y1) and
    (x0, y0)-(x1, y1)-(x0, y1) of each cell by :func:`height_at`; for ``heightfield`` this is the
    mesh's top exactly, for ``poisson`` a resampling of it. ``z_bottom``: the bottom plane."""
    vertices: np.ndarray
    faces: np.ndarray
    grid_x: np.ndarray
    grid_y: np.ndarray
    grid_z: np.ndarray
    z_bottom: float
    method: str
    info: dict = field(default_factory=dict)

    @property
    def footprint(self):
        return (float(self.grid_x[0]), float(self.grid_x[-1]), float(self.grid_y[0]), float(self.grid_y[-1]))


def height_at(surface, x, y):
    """Top-surface height at (x, y) (vectorized, broadcast; NaN outside the footprint).

    ``surface``: a :class:`Surface`, or the path of a ``surface_grid.npz`` or of the folder
    holding it (the output folder of :func:`build_surface`)."""
    if not isinstance(surface, Surface):
        surface = load_surface(surface)
    gx, gy, gz = surface.grid_x, surface.grid_y, surface.grid_z
    x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
    dx = (gx[-1] - gx[0]) / (len(gx) - 1)
    dy = (gy[-1] - gy[0]) / (len(gy) - 1)
    u = (x - gx[0]) / dx
    v = (y - gy[0]) / dy
    tol = 1e-9
    inside = (u >= -tol) & (u <= len(gx) - 1 + tol) & (v >= -tol) & (v <= len(gy) - 1 + tol)
    i = np.clip(np.floor(u).astype(np.int64), 0, len(gx) - 2)
    j = np.clip(np.floor(v).astype(np.int64), 0, len(gy) - 2)
    fu = np.clip(u - i, 0.0, 1.0)
    fv = np.clip(v - j, 0.0, 1.0)
    z00, z10 = gz[j, i], gz[j, i + 1]
    z01, z11 = gz[j + 1, i], gz[j + 1, i + 1]
    lower = fu >= fv   # triangle (00, 10, 11)
    z = np.where(lower, z00 + fu * (z10 - z00) + fv * (z11 - z10),
                 z00 + fv * (z01 - z00) + fu * (z11 - z01))
    return np.where(inside, z, np.nan)


def load_surface(path) -> Surface:
    """The :class:`Surface` saved by :func:`build_surface` (``surface_grid.npz`` or its folder)."""
    path = Path(path)
    if path.is_dir():
        path = path / "surface_grid.npz"
    with np.load(path, allow_pickle=False) as d:
        return Surface(d["vertices"], d["faces"], d["grid_x"], d["grid_y"], d["grid_z"],
                       float(d["z_bottom"]), str(d["method"]))


def grid_heights(points, footprint, nx: int, ny: int, min_count: int = 3):
    """Median z of the points nearest to each node of the (nx+1) x (ny+1) grid over
    ``footprint`` (each point belongs to its nearest node); NaN where fewer than ``min_count``."""
    x0, x1, y0, y1 = footprint
    dx, dy = (x1 - x0) / nx, (y1 - y0) / ny
    i = np.clip(np.floor((points[:, 0] - x0) / dx + 0.5).astype(np.int64), 0, nx)
    j = np.clip(np.floor((points[:, 1] - y0) / dy + 0.5).astype(np.int64), 0, ny)
    key = j * (nx + 1) + i
    med = _scan.grouped_median(key, points[:, 2])
    ukey, counts = np.unique(key, return_counts=True)
    z = np.full((ny + 1) * (nx + 1), np.nan)
    good = counts >= min_count
    z[ukey[good]] = med[good]
    return np.linspace(x0, x1, nx + 1), np.linspace(y0, y1, ny + 1), z.reshape(ny + 1, nx + 1)


def fill_holes(z):
    """NaN nodes replaced by the solution of the 5-point Laplace equation with the known nodes as
    boundary values (zero normal gradient at the grid's edge)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.linalg import spsolve

    z = np.array(z, float)
    hole = np.isnan(z)
    if not hole.any():
        return z
    if hole.all():
        raise CloudError("surface: no grid node has enough points (all holes)")
    ny, nx = z.shape
    idx = -np.ones(z.shape, np.int64)
    idx[hole] = np.arange(hole.sum())
    rows, cols, vals = [], [], []
    rhs = np.zeros(hole.sum())
    diag = np.zeros(hole.sum())
    jj, ii = np.nonzero(hole)
    me = idx[jj, ii]
    for dj, di in ((0, 1), (0, -1), (1, 0), (-1, 0)):
        j2, i2 = jj + dj, ii + di
        ok = (j2 >= 0) & (j2 < ny) & (i2 >= 0) & (i2 < nx)
        diag[ok] += 1.0
        j2, i2, m = j2[ok], i2[ok], me[ok]
        unknown = hole[j2, i2]
        rows.append(m[unknown]); cols.append(idx[j2[unknown], i2[unknown]])
        vals.append(-np.ones(unknown.sum()))
        np.add.at(rhs, m[~unknown], z[j2[~unknown], i2[~unknown]])
    n = hole.sum()
    rows.append(np.arange(n)); cols.append(np.arange(n)); vals.append(diag)
    A = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()
    try:
        sol = spsolve(A, rhs)
    except RuntimeError as e:  # a hole region with no known node around it
        raise CloudError(f"surface: hole filling failed ({e})") from None
    if not np.isfinite(sol).all():
        raise CloudError("surface: a hole region has no measured node around it")
    z[hole] = sol
    return z


def heightfield_mesh(gx, gy, gz, z_bottom: float):
    """Closed mesh of the body under the grid surface down to ``z_bottom``: (vertices, faces).

    Vertices: the (ny+1)(nx+1) top nodes (row-major, y outer), then the boundary ring at
    z_bottom (counter-clockwise seen from above), then the bottom centre."""
    nx, ny = len(gx) - 1, len(gy) - 1
    X, Y = np.meshgrid(gx, gy)
    top = np.column_stack([X.ravel(), Y.ravel(), np.asarray(gz).ravel()])
    node = np.arange((ny + 1) * (nx + 1)).reshape(ny + 1, nx + 1)
    a, b = node[:-1, :-1].ravel(), node[:-1, 1:].ravel()
    c, d = node[1:, 1:].ravel(), node[1:, :-1].ravel()
    tri_top = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    ring = np.concatenate([node[0, :-1], node[:-1, -1], node[-1, :0:-1], node[:0:-1, 0]])  # CCW
    nring = len(ring)
    base0 = len(top)
    bottom = np.column_stack([top[ring, 0], top[ring, 1], np.full(nring, z_bottom)])
    centre = np.array([[0.5 * (gx[0] + gx[-1]), 0.5 * (gy[0] + gy[-1]), z_bottom]])
    k = np.arange(nring)
    k1 = (k + 1) % nring
    t0, t1 = ring[k], ring[k1]
    b0, b1 = base0 + k, base0 + k1
    walls = np.concatenate([np.column_stack([t0, b0, b1]), np.column_stack([t0, b1, t1])])
    fan = np.column_stack([np.full(nring, base0 + nring), b1, b0])
    return np.vstack([top, bottom, centre]), np.vstack([tri_top, walls, fan]).astype(np.int64)


def heightfield_triangles(nx: int, ny: int) -> int:
    return 2 * nx * ny + 6 * (nx + ny)


def grid_shape(footprint, cell: float, max_triangles: int):
    """(nx, ny) of the grid: spacing ``cell``, coarsened (x1.02 steps) to the triangle bound."""
    w, l = footprint[1] - footprint[0], footprint[3] - footprint[2]
    while True:
        nx, ny = max(2, int(round(w / cell))), max(2, int(round(l / cell)))
        if heightfield_triangles(nx, ny) <= max_triangles:
            return nx, ny
        cell *= 1.02


def reconstruct_heightfield(cloud, cell: float, max_triangles: int, base_depth: float,
                            min_count: int = 3) -> Surface:
    nx, ny = grid_shape(cloud.footprint, cell, max_triangles)
    gx, gy, gz = grid_heights(cloud.points, cloud.footprint, nx, ny, min_count)
    holes = int(np.isnan(gz).sum())
    gz = fill_holes(gz)
    zb = _bottom(gz.min(), base_depth)
    V, F = heightfield_mesh(gx, gy, gz, zb)
    return Surface(V, F, gx, gy, gz, zb, "heightfield",
                   {"nx": nx, "ny": ny, "cell_x": float(gx[1] - gx[0]), "cell_y": float(gy[1] - gy[0]),
                    "holes_filled": holes, "nodes": int(gz.size)})


def _bottom(top_min: float, base_depth: float) -> float:
    """The bottom at -base_depth, lowered if the top dips to within 10 % of base_depth of it."""
    return float(min(-base_depth, top_min - 0.1 * base_depth))


def reconstruct_poisson(cloud, cell: float, max_triangles: int, base_depth: float,
                        depth: int = 8, min_count: int = 3) -> Surface:
    """Screened Poisson (pymeshlab) of the points + wall and bottom samples, decimated."""
    import pymeshlab

    x0, x1, y0, y1 = cloud.footprint
    # wall heights from a coarse robust grid of the same points (where the walls meet the top)
    nx, ny = grid_shape(cloud.footprint, cell, 10 ** 9)
    gx, gy, gz = grid_heights(cloud.points, cloud.footprint, nx, ny, min_count)
    gz = fill_holes(gz)
    zb = _bottom(gz.min(), base_depth)
    h = 1.5 * cloud.report["mean_spacing"]  # wall and bottom samples, a little sparser than the top
    pts, nrm = [cloud.points], [cloud.normals]
    for side, (line, zline, normal) in {
        "y0": ((gx, np.full_like(gx, y0)), gz[0], (0, -1, 0)),
        "y1": ((gx, np.full_like(gx, y1)), gz[-1], (0, 1, 0)),
        "x0": ((np.full_like(gy, x0), gy), gz[:, 0], (-1, 0, 0)),
        "x1": ((np.full_like(gy, x1), gy), gz[:, -1], (1, 0, 0)),
    }.items():
        s = np.linspace(0, 1, len(line[0]))
        fine = np.linspace(0, 1, max(2, int(np.hypot(x1 - x0, y1 - y0) / h)))
        lx, ly = np.interp(fine, s, line[0]), np.interp(fine, s, line[1])
        lz = np.interp(fine, s, zline)
        for frac in np.arange(h, 1.0, h / max(1e-12, (lz.mean() - zb))):
            pts.append(np.column_stack([lx, ly, zb + frac * (lz - zb)]))
            nrm.append(np.tile(normal, (len(lx), 1)))
    bx, by = np.meshgrid(np.arange(x0, x1 + h / 2, h), np.arange(y0, y1 + h / 2, h))
    pts.append(np.column_stack([bx.ravel(), by.ravel(), np.full(bx.size, zb)]))
    nrm.append(np.tile((0, 0, -1), (bx.size, 1)))
    P, N = np.vstack(pts), np.vstack(nrm).astype(float)
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=P, v_normals_matrix=N))
    ms.generate_surface_reconstruction_screened_poisson(depth=int(depth), preclean=True, threads=1)
    ms.meshing_remove_unreferenced_vertices()
    if ms.current_mesh().face_number() > max_triangles:
        ms.meshing_decimation_quadric_edge_collapse(targetfacenum=int(max_triangles), preservenormal=True,
                                                    preservetopology=True, planarquadric=True)
    m = ms.current_mesh()
    V, F = np.asarray(m.vertex_matrix(), float), np.asarray(m.face_matrix(), np.int64)
    # the top as a height grid (for height_at): upward faces' vertices interpolated linearly
    gxf, gyf = np.linspace(x0, x1, nx + 1), np.linspace(y0, y1, ny + 1)
    gzf = top_grid(V, F, gxf, gyf, zb)
    return Surface(V, F, gxf, gyf, gzf, zb, "poisson",
                   {"poisson_points": int(len(P)), "poisson_depth": int(depth), "nx": nx, "ny": ny})


def top_faces(V, F, z_bottom: float, nz_min: float = 0.05):
    """Mask of the faces of the top surface: normal z > nz_min, not on the bottom plane."""
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    nz = n[:, 2] / np.maximum(np.linalg.norm(n, axis=1), 1e-300)
    zc = V[F].mean(axis=1)[:, 2]
    return (nz > nz_min) & (zc > z_bottom + 1e-9 + 1e-6 * abs(z_bottom))


def top_interpolate(V, Ft, x, y):
    """The height at (x, y) of the surface of the triangles ``Ft`` (the top faces, see
    :func:`top_faces`), linear on those triangles (matplotlib's
    trapezoid-map triangle finder); NaN outside them. If the top faces' projection is not a
    valid planar triangulation (a fold of a Poisson surface), the linear interpolation between
    the top vertices over their Delaunay triangulation is used instead."""
    from matplotlib.tri import LinearTriInterpolator, Triangulation

    vi, local = np.unique(Ft, return_inverse=True)
    p = V[vi]
    try:
        tri = Triangulation(p[:, 0], p[:, 1], local.reshape(-1, 3))
        z = LinearTriInterpolator(tri, p[:, 2])(x, y)
        return np.ma.filled(z.astype(float), np.nan)
    except (RuntimeError, ValueError):
        from scipy.interpolate import LinearNDInterpolator

        return LinearNDInterpolator(p[:, :2], p[:, 2])(x, y)


def top_grid(V, F, gx, gy, z_bottom: float):
    """Heights of the mesh's top at the grid nodes (:func:`top_interpolate`; the nearest top
    vertex where no top face lies above a node)."""
    from scipy.interpolate import NearestNDInterpolator

    X, Y = np.meshgrid(gx, gy)
    z = top_interpolate(V, F[top_faces(V, F, z_bottom)], X, Y)
    miss = np.isnan(z)
    if miss.any():
        p = V[np.unique(F[top_faces(V, F, z_bottom)])]
        z[miss] = NearestNDInterpolator(p[:, :2], p[:, 2])(X[miss], Y[miss])
    return z


# --------------------------------------------------------------------------------------------
# checks, comparison with the truth, files
# --------------------------------------------------------------------------------------------

def mesh_checks(V, F) -> dict:
    """Closedness and orientation of a triangle mesh, from its edges and its signed volume.

    watertight: every undirected edge belongs to exactly two faces; manifold: watertight and no
    vertex with more than one fan of faces (every vertex's faces form one closed cycle), and no
    degenerate (zero-area) face; oriented: every directed edge occurs once (neighbours traverse a
    shared edge in opposite directions); outward: signed volume > 0."""
    V, F = np.asarray(V, float), np.asarray(F, np.int64)
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    und = np.sort(e, axis=1)
    _, cnt = np.unique(und, axis=0, return_counts=True)
    watertight = bool((cnt == 2).all())
    _, dcnt = np.unique(e, axis=0, return_counts=True)
    oriented = bool((dcnt == 1).all())
    cr = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    area = 0.5 * np.linalg.norm(cr, axis=1)
    degenerate = int((area <= 1e-14 * max(area.max(), 1e-300)).sum())
    volume = float(np.einsum("ij,ij->i", V[F[:, 0]], cr).sum() / 6.0)
    single_fan = _single_fans(F, len(V)) if watertight and oriented else False
    return {"watertight": watertight, "oriented": oriented,
            "manifold": bool(watertight and oriented and single_fan and degenerate == 0),
            "degenerate_faces": degenerate, "outward": bool(oriented and volume > 0),
            "volume": volume, "area": float(area.sum()), "triangles": int(len(F)),
            "vertices": int(len(np.unique(F)))}


def _single_fans(F, nv: int) -> bool:
    """Every vertex's faces form one cycle (a disc, not two cones touching at the vertex).

    For a corner c (vertex v of a face, followed by a), the next face around v is the one with
    the directed edge a -> v, at its corner of v. The successor map's cycles are labelled by
    their smallest corner (pointer doubling); one cycle per vertex is a manifold vertex."""
    F = np.asarray(F, np.int64)
    v = F.ravel()
    nxt = np.roll(F, -1, axis=1).ravel()
    prv = np.roll(F, 1, axis=1).ravel()
    key_in = prv * nv + v                 # the edge into corner c
    order = np.argsort(key_in)
    want = nxt * nv + v                   # the twin of c's outgoing edge v -> a
    pos = np.clip(np.searchsorted(key_in[order], want), 0, len(order) - 1)
    succ = order[pos]
    if not (key_in[succ] == want).all():
        return False
    label = np.arange(len(v))
    step = succ.copy()
    for _ in range(int(np.ceil(np.log2(max(2, len(v))))) + 1):
        label = np.minimum(label, label[step])
        step = step[step]
    return len(np.unique(label)) == len(np.unique(v))


def compare_with_truth(surface: Surface, scan, transform, n: int = 200, margin: float | None = None) -> dict:
    """Errors of the reconstructed top against the true landscape of a synthetic scan.

    The mesh is mapped back into the true frame (the inverse of the cleaning ``transform`` and of
    the scan's tilt/offset), so alignment errors count. Height errors: the top faces
    (:func:`top_interpolate`) at an n x n grid over the footprint less ``margin`` (default 2 grid
    cells) minus the true height there; area error: the area of the top faces clipped to that
    region (:func:`clipped_area`) against the true area of the region (:meth:`Landscape.area`)."""
    T = np.asarray(transform, float)
    Vw = scan.to_world((surface.vertices - T[:3, 3]) @ T[:3, :3])
    top = top_faces(surface.vertices, surface.faces, surface.z_bottom)
    land = scan.landscape
    if margin is None:
        margin = 2.0 * float(max(np.diff(surface.grid_x)[0], np.diff(surface.grid_y)[0]))
    region = (margin, land.width - margin, margin, land.length - margin)
    X, Y = np.meshgrid(np.linspace(region[0], region[1], n), np.linspace(region[2], region[3], n))
    zr = top_interpolate(Vw, surface.faces[top], X, Y)
    err = zr - land(X, Y)
    area = clipped_area(Vw[surface.faces[top]], region)
    true_area = land.area(region=region)
    return {"height_rms": float(np.sqrt(np.nanmean(err ** 2))), "height_max": float(np.nanmax(np.abs(err))),
            "height_uncovered": int(np.isnan(err).sum()), "area": float(area), "area_true": true_area,
            "area_error": float(area / true_area - 1.0), "region": list(region), "relief": land.relief}


def clipped_area(tri, region) -> float:
    """Area of the triangles ``tri`` (n, 3, 3) inside the vertical prism over the rectangle
    ``region`` (x0, x1, y0, y1): each triangle's xy projection clipped to the rectangle
    (Sutherland-Hodgman), its area divided by |n_z| of the triangle's unit normal."""
    x0, x1, y0, y1 = region
    cr = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    full = 0.5 * np.linalg.norm(cr, axis=1)
    nz = np.abs(cr[:, 2]) / np.maximum(2.0 * full, 1e-300)
    xy = tri[:, :, :2]
    lo, hi = xy.min(axis=1), xy.max(axis=1)
    inside = (lo[:, 0] >= x0) & (hi[:, 0] <= x1) & (lo[:, 1] >= y0) & (hi[:, 1] <= y1)
    outside = (hi[:, 0] <= x0) | (lo[:, 0] >= x1) | (hi[:, 1] <= y0) | (lo[:, 1] >= y1)
    total = float(full[inside].sum())
    for k in np.flatnonzero(~inside & ~outside & (nz > 0)):
        poly = [tuple(p) for p in xy[k]]
        for axis, bound, keep_above in ((0, x0, True), (0, x1, False), (1, y0, True), (1, y1, False)):
            out, n = [], len(poly)
            for m in range(n):
                p, q = poly[m], poly[(m + 1) % n]
                pin = (p[axis] >= bound) if keep_above else (p[axis] <= bound)
                qin = (q[axis] >= bound) if keep_above else (q[axis] <= bound)
                if pin:
                    out.append(p)
                if pin != qin:
                    t = (bound - p[axis]) / (q[axis] - p[axis])
                    out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
            poly = out
            if not poly:
                break
        if len(poly) >= 3:
            a = np.asarray(poly)
            proj = 0.5 * abs(np.dot(a[:, 0], np.roll(a[:, 1], -1)) - np.dot(a[:, 1], np.roll(a[:, 0], -1)))
            total += proj / nz[k]
    return total


def write_stl(path, V, F) -> None:
    """Binary STL (metres), facet normals from the vertex order, atomically."""
    V = np.asarray(V, np.float32)
    F = np.asarray(F, np.int64)
    tri = V[F]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1), 1e-30)[:, None]
    rec = np.zeros(len(F), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    rec["n"], rec["v"] = n, tri
    header = b"wetbridge.sandbox.surface: sand body, metres, z up".ljust(80, b" ")
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(header)
            f.write(np.uint32(len(F)).tobytes())
            f.write(rec.tobytes())


def read_stl(path):
    """(vertices (3n, 3), faces (n, 3), normals (n, 3)) of a binary STL (no vertex merging)."""
    with open(path, "rb") as f:
        f.seek(80)
        n = int(np.frombuffer(f.read(4), "<u4")[0])
        rec = np.frombuffer(f.read(50 * n), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    return rec["v"].reshape(-1, 3).astype(float), np.arange(3 * n).reshape(n, 3), rec["n"].astype(float)


def write_vtk(path, V, F, point_data=None) -> None:
    import meshio

    mesh = meshio.Mesh(np.asarray(V, float), [("triangle", np.asarray(F, np.int64))],
                       point_data=point_data or {})
    with atomic_path(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtk", binary=True)


def contour_figure(surface: Surface, path, interval: float) -> None:
    """Height contours over the footprint (filled, colour by height, lines every ``interval``,
    half an interval off the ground level z = 0 so that the scan noise on the flat ground draws
    no lines)."""
    plt = pyplot()
    X, Y = np.meshgrid(surface.grid_x, surface.grid_y)
    Z = surface.grid_z
    lo = (math.floor(Z.min() / interval - 0.5) + 0.5) * interval
    hi = (math.ceil(Z.max() / interval + 0.5) - 0.5) * interval
    levels = np.arange(lo, hi + interval / 2, interval)
    if len(levels) < 2:
        levels = np.array([lo, lo + interval])
    w = surface.grid_x[-1] - surface.grid_x[0]
    l = surface.grid_y[-1] - surface.grid_y[0]
    fig, ax = plt.subplots(figsize=(6.4, 6.4 * l / w * 0.9 + 0.8))
    cf = ax.contourf(X * 1e3, Y * 1e3, Z * 1e3, levels=levels * 1e3, cmap="terrain")
    ax.contour(X * 1e3, Y * 1e3, Z * 1e3, levels=levels * 1e3, colors="k", linewidths=0.6)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title(f"sand height above the ground plane, contours every {interval * 1e3:g} mm", fontsize=10)
    fig.colorbar(cf, ax=ax, label="z [mm]", shrink=0.8)
    save_figure(fig, path, bbox_inches="tight")


def save_grid(path, surface: Surface, transform) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, vertices=surface.vertices, faces=surface.faces,
                                grid_x=surface.grid_x, grid_y=surface.grid_y, grid_z=surface.grid_z,
                                z_bottom=surface.z_bottom, method=surface.method,
                                transform=np.asarray(transform, float))


# --------------------------------------------------------------------------------------------
# the stage's entry point
# --------------------------------------------------------------------------------------------

def load_points(s: dict):
    """(points, scan or None, read report) for the ``input`` of settings ``s``."""
    scan = None
    if s["input"] == "synthetic":
        scan = _scan.synthetic_scan(s["synthetic"])
        pts, name = scan.points, "synthetic scan"
    else:
        pts = _scan.read_cloud(s["input"], heightmap_pixel=s["heightmap_pixel"],
                               heightmap_height=s["heightmap_height"], heightmap_nodata=s["heightmap_nodata"])
        name = f"point cloud {s['input']}"
    pts, rep = _scan.check_cloud(pts, min_points=int(s["min_points"]), nonfinite=s["nonfinite"], name=name)
    return pts, scan, rep


def reconstruct(cloud, s: dict) -> Surface:
    cell = s["cell"] or 2.0 * cloud.report["mean_spacing"]
    args = (cloud, float(cell), int(s["max_triangles"]), float(s["base_depth"]))
    if s["method"] == "poisson":
        return reconstruct_poisson(*args, depth=int(s["poisson_depth"]), min_count=int(s["min_points_per_cell"]))
    return reconstruct_heightfield(*args, min_count=int(s["min_points_per_cell"]))


def build_surface(settings: dict, out_dir) -> dict:
    """Scan -> cleaned cloud -> closed surface -> files in ``out_dir``; returns the summary
    (also written as ``surface.json``).

    ``settings`` keys (defaults: :data:`SURFACE_DEFAULTS`; lengths in m):

    * ``input``: ``"synthetic"`` (the demo: :func:`wetbridge.sandbox.scan.synthetic_scan` with the
      ``synthetic`` sub-dict, keys of :data:`wetbridge.sandbox.scan.SCAN_DEFAULTS`: width, length,
      relief, letters, rays, camera_height, noise, holes, hole_radius, dropout, outliers,
      outlier_range, tilt_deg, tilt_azimuth_deg, offset, seed) or a file path (.csv .xyz .txt
      .ply .png).
    * ``up``: rough up direction (towards the camera) in the input's frame; picks the side of the
      ground plane the sand is seen from. ``heightmap_pixel``, ``heightmap_height``,
      ``heightmap_nodata``: PNG height maps (pixel pitch, height of full grey, no-data grey).
    * ``nonfinite`` ("drop" | "refuse"), ``min_points`` (> 4), ``max_points`` (voxel
      down-sampling above it).
    * cleaning: ``neighbours`` (k), ``outlier_std_ratio``, ``local_mad_ratio``,
      ``plane_threshold`` (null: automatic), ``ransac_iterations``, ``seed``.
    * reconstruction: ``method`` ("heightfield" | "poisson"), ``cell`` (null: automatic),
      ``min_points_per_cell``, ``max_triangles`` (>= 1000), ``base_depth`` (bottom below the
      ground plane), ``poisson_depth`` (4..12).
    * ``contour_interval``: contour spacing of contours.png.

    The summary: ``files``, ``counts`` (read, NaN/inf dropped, down-sampled, outliers, used),
    ``clean`` (plane fit, tilt, spacing), ``grid``, ``bbox`` [[x0, y0, z0], [x1, y1, z1]],
    ``z_bottom``, ``footprint``, ``triangles``, ``checks`` (:func:`mesh_checks`), ``truth``
    (:func:`compare_with_truth`, synthetic input only), ``seconds`` and ``cpu_seconds`` per step
    (read, downsample, clean, reconstruct, compare, write), ``transform``
    (4 x 4, input frame -> sandbox frame).
    """
    s = settings_with_defaults(settings)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    sec, cpu = {}, {}

    @contextlib.contextmanager
    def step(name):  # wall and CPU seconds of one step
        t, c = time.perf_counter(), time.process_time()
        yield
        sec[name], cpu[name] = time.perf_counter() - t, time.process_time() - c

    with step("read"):
        pts, scan, counts = load_points(s)
    with step("downsample"):
        pts, voxel = _scan.reduce_cloud(pts, int(s["max_points"]))
    counts.update(downsample_voxel=voxel, points_after_downsample=int(len(pts)))
    with step("clean"):
        cloud = _scan.clean(pts, up=s["up"], k=int(s["neighbours"]), outlier_std_ratio=float(s["outlier_std_ratio"]),
                            plane_threshold=s["plane_threshold"], ransac_iterations=int(s["ransac_iterations"]),
                            seed=int(s["seed"]), local_mad_ratio=float(s["local_mad_ratio"]))
    with step("reconstruct"):
        surf = reconstruct(cloud, s)
    checks = mesh_checks(surf.vertices, surf.faces)
    if not (checks["watertight"] and checks["manifold"] and checks["outward"]):
        raise CloudError(f"surface ({s['method']}): the reconstructed mesh fails its checks {checks}; "
                         "try method: heightfield or a lower poisson_depth")
    if checks["triangles"] > int(s["max_triangles"]):
        raise CloudError(f"surface: {checks['triangles']} triangles > max_triangles = {s['max_triangles']}")
    files = {k: str(out / v) for k, v in {"stl": "surface.stl", "vtk": "surface.vtk", "json": "surface.json",
                                          "grid": "surface_grid.npz", "contours": "contours.png"}.items()}
    summary = {"method": surf.method, "settings": s, "counts": {**counts, **{k: cloud.report[k] for k in (
        "statistical_outliers", "local_outliers", "points_out")}}, "clean": cloud.report,
               "grid": surf.info, "z_bottom": surf.z_bottom, "footprint": list(surf.footprint),
               "bbox": [surf.vertices.min(axis=0).tolist(), surf.vertices.max(axis=0).tolist()],
               "triangles": checks["triangles"], "checks": checks, "transform": cloud.transform.tolist()}
    if scan is not None:
        with step("compare"):
            summary["truth"] = compare_with_truth(surf, scan, cloud.transform)
        files["scan"] = str(out / "scan.ply")
        _scan.write_ply(files["scan"], scan.points)
    with step("write"):
        write_stl(files["stl"], surf.vertices, surf.faces)
        write_vtk(files["vtk"], surf.vertices, surf.faces)
        save_grid(files["grid"], surf, cloud.transform)
        contour_figure(surf, files["contours"], float(s["contour_interval"]))
    summary["seconds"], summary["cpu_seconds"] = sec, cpu
    summary["files"] = files
    write_json(files["json"], summary)
    return summary
