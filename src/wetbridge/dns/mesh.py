"""Structured multi-block axisymmetric wedge meshes for blockMesh (docs/physics.md §2).

Two layouts (``Scene.mesh_type``; their properties and the default are the registry
:mod:`wetbridge.dns.layouts`, whose ``builder`` names the function here: :func:`cartesian_layout`,
:func:`bodyfitted_layout`); the dictionaries are written from templates/openfoam/dicts:

``cartesian`` (opt-in)
    Rectangular blocks in (x, r): uniform dx in a box around both films and the bridge, graded
    to ``far_cell`` towards the open boundary; the spheres are cut out by topoSet sphereToCell +
    subsetMesh (stair-stepped walls, patches sphere1/sphere2). Every cell is a rectangle. The
    cut radius is chosen so that the removed cells (by their 3-D centroids, as sphereToCell
    tests them) have exactly the sphere's volume: the initial liquid then matches the analytic
    film + ring volume to ~0.2% of the total (the cell-centre stair step alone: up to 1.4%).
    A grid line lies on the mid-gap plane x = 0 (the full mesh mirrors the half mesh). Touching
    spheres need no special treatment: the stair step leaves a gap of about half a cell.
    The stock /usr/bin/interFoam is used (the patched one agrees to round-off on these cells:
    max |dU| 1e-12 at |U| 0.09 after 20 steps; the wedge faces make the tensor not diagonal).

``bodyfitted`` (default)
    Hexahedral blocks whose edges follow the spheres (arc edges); checkMesh clean. Debian's
    openfoam 1912.200626-1+b1 miscomputes fvc::reconstruct on every non-rectangular cell (an
    in-place tensor & vector product on a reused vector temporary; wrong y component in every
    second cell), so interFoam, interIsoFoam and multiphaseInterFoam blow up in the first steps
    on such meshes. These meshes therefore run with the patched copy
    build/openfoam/bin/interFoam (workflow/openfoam/patch_interfoam.sh; chosen by
    wetbridge.dns.run.interfoam_binary) and fvSchemes ``limited corrected 0.5`` (up to ~74 deg
    non-orthogonality at the block junctions). Thin films: see GAS_CELL_RATIO_MAX below.
    The 2-D layout in the
(x, y >= 0) half plane, per sphere i (angle theta measured from the pole that faces the gap):

* ``G``   the gap block: sphere arc theta in [0, theta_a] -> mid-gap plane x = 0, y in [0, Y_a]
* ``SA``  film shell theta in [theta_a, 90 deg], radius R_i .. R_f,i (neck region)
* ``SB1`` film shell 90 .. 135 deg, ``SB2`` film shell 135 .. 180 deg (far side, coarser
  tangentially)
* ``OA``, ``OB1``, ``OB2`` gas blocks from the shell radius R_f,i to the outer box
  (top y = L, side x = c_i +- L), graded from dx to ``far_cell``.

R_f,i = sqrt(Y_a^2 + c_i^2) makes the corner of G and SA lie on the plane x = 0, so both
spheres' blocks meet there (or the symmetryPlane of the half mesh). The film shells and the
gap block are uniform at dx = dx_over_h * min(h1, h2); Y_a covers the initial ring and the
neck (1.4 R_cyl, at least R_cyl + 4 dx).

Touching spheres (S < flatten*dx): the spheres are cut flat at x = -+delta, delta =
flatten*dx, so that the gap block keeps a finite thickness at the axis; the solid caps
removed (2 pi k^2 (R - k/3) each, k = delta - S) become liquid. The effect on the bridge volume
is below 1% for the default flatten = 0.25 (tests/test_dns_case.py measures it).

Grading (``Scene.mesh_grading``): ``graded`` (default) as above; ``uniform`` keeps the film
cell size dx over the whole domain, the thesis's setup (for convergence comparisons): the
Cartesian layout has every block at dx (no cell wider than dx; :func:`uniform_cell_count` is
its cell count after the cut), the body-fitted layout has radial cells at dx up to the outer
box and the far-side shells at dx tangentially (no ``far_cell``/``angular_far`` coarsening;
the tangential size of the O-grid still grows with the radius). Fig. 4.10 scene (h1 0.07,
h2 0.1, S 0) at dx/h 0.33, measured with checkMesh (clean): Cartesian 11,703 graded vs
39,591 uniform cells, body-fitted 6,696 graded vs 24,048 uniform.

The axis is a degenerate edge (the axis vertices are shared by the two wedge sides, the
collapsed faces form the ``axis`` patch of type empty), as in OpenFOAM's wedge tutorials.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import dataclasses

import numpy as np

from . import foam, layouts
from .liquid import ring_geometry
from .scene import Scene


class MeshError(ValueError):
    pass


def graded(length: float, d1: float, d2: float) -> tuple[int, float]:
    """Cells and expansion ratio (last/first) for a line of ``length`` from size d1 to d2."""
    if length <= 0:
        raise MeshError(f"edge length must be > 0, got {length}")
    if abs(d2 - d1) < 1e-9 * d1:
        return max(1, math.ceil(length / d1 - 1e-9)), 1.0
    n = length * math.log(d2 / d1) / (d2 - d1)
    n = max(1, math.ceil(n - 1e-9))
    return n, (d2 / d1 if n > 1 else 1.0)


def first_cell_grading(length: float, n: int, d1: float) -> float:
    """Expansion ratio (last/first) of ``n`` geometrically graded cells of total ``length``
    whose first cell is ``d1`` (1 when n*d1 >= length: never graded down)."""
    if n <= 1 or n * d1 >= length:
        return 1.0
    lo, hi = 1.0 + 1e-12, 2.0
    if (n - 1) * math.log(hi) > 700.0:  # 2**n would overflow (n > ~1000 cells): start from a
        # ratio whose last cell alone spans ``length`` (n*d1 < length, so it lies above 1)
        hi = (length / d1) ** (1.0 / (n - 1))
    while d1 * (hi**n - 1) / (hi - 1) < length:
        hi *= 2.0
    for _ in range(100):
        q = 0.5 * (lo + hi)
        if d1 * (q**n - 1) / (q - 1) < length:
            lo = q
        else:
            hi = q
    return (0.5 * (lo + hi)) ** (n - 1)


# Body-fitted gas blocks (thin films): the gas block OA above the gap keeps the tangential cell
# count of the film shell (about dx wide up to the outer box), so grading its radial cells to
# the default far_cell = 0.25 makes cells of aspect ratio ~15 at h = 0.05, next to the much wider
# cells of OB1 (8x volume jump across the line above each sphere centre); interFoam blew up
# there at t+ ~ 0.6. Cure (both applied, bodyfitted only): radial far cells at most
# GAS_CELL_RATIO_MAX times the OA top width, and the top edge of OB1 graded from that width.
# Measured with the patched interFoam, dx/h = 0.33, rho_l/rho_g = 1000, t+ = 0..2: h = 0.04, 0.05
# (S = 0 and 0.02), 0.07 (S = 0.02), 0.1 (S = 0.01, 0.02), 0.07/0.1 (S = 0), poly R_r = 0.65
# (h = 0.06, S = 0.018) all stable: max|U| <= 0.32 (start-up), 0.03-0.05 at t+ = 2, liquid change
# <= 3.5e-7 (13-21k cells for h = 0.05-0.04). Without the grading h = 0.05 reached |U| ~ 1e4.
GAS_CELL_RATIO_MAX = 6.0
GRADE_TOP_EDGE = True
# smallest gap (over R) between the centroid distances on either side of a Cartesian cut radius:
# far above the 1e-12 by which sphereToCell's centroids (vertices written with 12 digits, %.12g)
# differ from those computed here, far below the cell size (cartesian_layout.cut_radius)
CUT_CLEARANCE = 1e-9


#: the most cells a DNS case may have (checked with the config, before any job): an interFoam
#: wedge of 2e6 cells runs for weeks on a workstation core; the thesis-scale cases have ~1e5
MAX_CELLS = 2_000_000


def uniform(length: float, d: float) -> tuple[int, float]:
    return max(1, math.ceil(length / d - 1e-9)), 1.0


@dataclass
class Edge:
    a: str
    b: str
    n: int
    # last/first in the direction a -> b; or a multi-grading: ((length fraction, cell fraction,
    # last/first), ...) in the direction a -> b (blockMesh's gradingDescriptors)
    grading: float | tuple = 1.0
    kind: str = "line"              # line | arc | poly
    centre: tuple | None = None     # for arcs
    points: list = field(default_factory=list)  # for poly (interior points, 2-D)


@dataclass
class Layout:
    points: dict          # name -> (x, y)
    edges: dict           # frozenset(a, b) -> Edge
    blocks: list          # list of (name, [p0, p1, p2, p3]) counter-clockwise
    patches: dict         # patch -> list of (a, b) 2-D boundary edges
    info: dict


def _ring_radius(scene: Scene) -> float:
    if scene.single:
        return 0.0
    return ring_geometry(scene, "cylinder")["R_cyl"]


def cartesian_layout(scene: Scene, ring_radius: float | None = None) -> Layout:
    """Rectangular blocks: uniform dx around the spheres, graded to ``far_cell`` outside.

    The spheres are cut out afterwards (topoSet sphereToCell + subsetMesh in
    :func:`wetbridge.dns.run.make_mesh`): every cell is a rectangle in (x, r), the only cell
    shape on which interFoam v1912 as installed here stays stable (see the module docstring).
    """
    dx = scene.dx
    R_cyl = _ring_radius(scene) if ring_radius is None else ring_radius
    L = scene.domain * scene.R2
    hmax = max(scene.h1, scene.h2)
    m = max(2.0 * hmax, 4 * dx)
    if scene.single:
        c1, c2 = None, 0.0
    else:
        c1, c2 = -(scene.R1 + scene.S), scene.R2 + scene.S
    x_hi_f = c2 + scene.R2 + scene.h2 + m
    x_lo_f = (c1 - scene.R1 - scene.h1 - m) if c1 is not None else -(scene.R2 + scene.h2 + m)
    y_f = max(scene.R2 + scene.h2, R_cyl) + m
    x_hi, y_hi = c2 + L, L
    x_lo = (c1 - L) if c1 is not None else -L
    if min(x_hi - x_hi_f, y_hi - y_f, x_lo_f - x_lo) < 2 * dx:
        raise MeshError(f"domain={scene.domain} too small for the film region (needs > {(y_f / scene.R2) + 0.1:.2f})")
    if scene.symmetric:
        xs, fine_cols = [0.0, x_hi_f, x_hi], (0,)
    else:  # a grid line on the mid-gap plane x = 0, as in the half mesh
        xs, fine_cols = [x_lo, x_lo_f, 0.0, x_hi_f, x_hi], (1, 2)
    fine_col = fine_cols[0]
    ys = [0.0, y_f, y_hi]
    pts, edges, blocks = {}, {}, []
    patches = {"sphere1": [], "sphere2": [], "atmosphere": [], "axis": [], "midPlane": []}
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            pts[f"p{i}_{j}"] = (x, y)

    def count(lo, hi, fine, far_at_lo):
        if fine or scene.mesh_grading == "uniform":
            return uniform(hi - lo, dx)
        n, g = graded(hi - lo, dx, scene.far_cell)
        return (n, 1.0 / g) if far_at_lo else (n, g)

    for i in range(len(xs) - 1):
        fine = i in fine_cols
        n, g = count(xs[i], xs[i + 1], fine, far_at_lo=(i < fine_col))
        for j in range(len(ys)):
            edges[frozenset((f"p{i}_{j}", f"p{i + 1}_{j}"))] = Edge(f"p{i}_{j}", f"p{i + 1}_{j}", n, g)
    for j in range(len(ys) - 1):
        n, g = count(ys[j], ys[j + 1], j == 0, far_at_lo=False)
        for i in range(len(xs)):
            edges[frozenset((f"p{i}_{j}", f"p{i}_{j + 1}"))] = Edge(f"p{i}_{j}", f"p{i}_{j + 1}", n, g)
    for i in range(len(xs) - 1):
        for j in range(len(ys) - 1):
            blocks.append((f"B{i}{j}", [f"p{i}_{j}", f"p{i + 1}_{j}", f"p{i + 1}_{j + 1}", f"p{i}_{j + 1}"]))
        patches["axis"].append((f"p{i}_0", f"p{i + 1}_0"))
        patches["atmosphere"].append((f"p{i}_{len(ys) - 1}", f"p{i + 1}_{len(ys) - 1}"))
    last = len(xs) - 1
    for j in range(len(ys) - 1):
        patches["atmosphere"].append((f"p{last}_{j}", f"p{last}_{j + 1}"))
        patches["midPlane" if scene.symmetric else "atmosphere"].append((f"p0_{j}", f"p0_{j + 1}"))
    keep = {"sphere2", "atmosphere", "axis"} | ({"midPlane"} if scene.symmetric else set()) | (
        set() if (scene.symmetric or scene.single) else {"sphere1"})
    # the cut radius that removes exactly the sphere's volume (cell-centre criterion of
    # sphereToCell on the uniform fine grid), so that the stair step neither adds nor loses fluid
    ny = edges[frozenset(("p0_0", "p0_1"))].n
    hy = y_f / ny
    cys = hy * (np.arange(ny) + 0.5)
    cxs, hxs = [], []
    for i in fine_cols:
        nx = edges[frozenset((f"p{i}_0", f"p{i + 1}_0"))].n
        hx = (xs[i + 1] - xs[i]) / nx
        cxs.append(xs[i] + hx * (np.arange(nx) + 0.5))
        hxs.append(np.full(nx, hx))
    # sphereToCell tests the 3-D cell centroid: radius 2/3 (y2^3 - y1^3)/(y2^2 - y1^2) cos(w/2)
    y1, y2 = cys - 0.5 * hy, cys + 0.5 * hy
    cyc = 2.0 / 3.0 * (y2**3 - y1**3) / (y2**2 - y1**2) * math.cos(math.radians(scene.wedge_deg) / 2)
    CX, CY = np.meshgrid(np.concatenate(cxs), cyc, indexing="ij")
    _, CYM = np.meshgrid(np.concatenate(cxs), cys, indexing="ij")
    HX, _ = np.meshgrid(np.concatenate(hxs), cys, indexing="ij")
    wvol = 2 * math.pi * CYM * HX * hy  # volume of revolution of each cell

    def cut_radius(c, R):
        """(radius, cells removed): the removed volume is a step function of the radius (whole
        cells go by centroid), so a radius found by bisection lies ON a centroid distance, where
        sphereToCell (its own centroids, from vertices written to 12 digits) and a count here
        can decide that cell differently (one cell of the Fig. 4.10 scene on another CPU). The
        radius is put in the middle of a gap between the sorted centroid distances at least
        CUT_CLEARANCE * R wide, and the count is the number of distances below it: every
        centroid is at least CUT_CLEARANCE R / 2 from the cut, far beyond round-off, so
        sphereToCell and this count make the same decision for every cell."""
        d = np.sqrt((CX - c) ** 2 + CY**2).ravel()
        order = np.argsort(d, kind="stable")
        d, cum = d[order], np.cumsum(wvol.ravel()[order])
        target = 4.0 / 3.0 * math.pi * R**3
        # candidates: remove the first k cells, k near the volume match, with a wide enough gap
        k0 = int(np.searchsorted(cum, target))
        best = None
        for k in range(max(1, k0 - 50), min(d.size - 1, k0 + 50) + 1):
            if d[k] - d[k - 1] < CUT_CLEARANCE * R:
                continue
            err = abs(cum[k - 1] - target)
            if best is None or err < best[0]:
                best = (err, k)
        if best is None:
            raise MeshError(f"no cut radius for the sphere at x = {c:g}: no gap of {CUT_CLEARANCE:g} R "
                            "between cell centroid distances near R")
        k = best[1]
        return 0.5 * (d[k - 1] + d[k]), k

    cuts, removed = {}, 0
    for patch, c, R in (("sphere2", c2, scene.R2), ("sphere1", c1, scene.R1)):
        if c is None or (patch == "sphere1" and scene.symmetric):
            continue
        r, k = cut_radius(c, R)
        cuts[patch] = [c, float(r)]
        removed += k  # cells subsetMesh removes (centroid inside the cut; the spheres lie in the fine box)
    info = {"dx": dx, "L": L, "R_cyl": R_cyl, "flat_gap": 0.0, "fine_box": [x_lo_f, x_hi_f, y_f],
            "mesh_type": "cartesian", "mesh_grading": scene.mesh_grading, "cut": cuts, "cells_cut": removed}
    return Layout(pts, edges, blocks, {k: v for k, v in patches.items() if k in keep}, info)


def layout(scene: Scene, ring_radius: float | None = None) -> Layout:
    """Block layout of the scene (2-D): the builder its mesh layout names
    (:mod:`wetbridge.dns.layouts`); see the module docstring."""
    build = globals()[layouts.get(scene.mesh_type).builder]
    return build(scene, ring_radius)


def bodyfitted_layout(scene: Scene, ring_radius: float | None = None) -> Layout:
    """Arc blocks following the spheres: G, SA, SB1, SB2 and the gas blocks (module docstring)."""
    dx = scene.dx
    R_cyl = _ring_radius(scene) if ring_radius is None else ring_radius
    if scene.single:
        Y_a = max(scene.R2 * 0.6, 4 * scene.h2)
    else:
        Y_a = max(1.4 * R_cyl, R_cyl + 4 * dx, 2.0 * math.sqrt(2 * scene.R1 * scene.h1))
    L = scene.domain * scene.R2
    delta = scene.flat_gap
    pts: dict = {}
    edges: dict = {}
    blocks: list = []
    patches: dict = {"sphere1": [], "sphere2": [], "atmosphere": [], "axis": [], "midPlane": []}
    info = {"Y_a": Y_a, "L": L, "dx": dx, "R_cyl": R_cyl, "flat_gap": delta,
            "mesh_type": "bodyfitted", "mesh_grading": scene.mesh_grading}
    uniform_grid = scene.mesh_grading == "uniform"

    def add_edge(a, b, n, g=1.0, kind="line", centre=None, points=None):
        key = frozenset((a, b))
        if key in edges:
            e = edges[key]
            if e.n != n:
                raise MeshError(f"edge {a}-{b}: {e.n} cells from one block, {n} from another")
            return
        edges[key] = Edge(a, b, n, g, kind, centre, list(points or []))

    spheres = [2] if (scene.symmetric or scene.single) else [1, 2]
    if scene.single:
        # a lone sphere centred at the origin; the "gap" side is meshed like the far side
        geo = {2: dict(c=0.0, R=scene.R2, d=-1.0)}
    else:
        geo = {1: dict(c=-(scene.R1 + scene.S), R=scene.R1, d=+1.0),
               2: dict(c=+(scene.R2 + scene.S), R=scene.R2, d=-1.0)}

    def P(i, r, th):
        g = geo[i]
        return (g["c"] + g["d"] * r * math.cos(th), r * math.sin(th))

    # angular counts in the gap block must agree between the two spheres (shared x = 0 edge)
    th_a, R_f = {}, {}
    for i in spheres:
        c, R = abs(geo[i]["c"]), geo[i]["R"]
        if scene.single:
            th_a[i] = None
            R_f[i] = R + Y_a * 0.5
            continue
        R_f[i] = math.hypot(Y_a, c)
        th_a[i] = math.atan2(Y_a, c)
        if th_a[i] > math.radians(80):
            raise MeshError(f"sphere {i}: gap block reaches {math.degrees(th_a[i]):.0f} deg > 80 deg; "
                            "the ring is too wide for this layout (R_cyl close to R1)")
    far_cell = dx if uniform_grid else scene.far_cell
    w_top = {}
    if not scene.single:
        for i in spheres:  # OA top cell width (the OA block keeps the shell's tangential count)
            w_top[i] = abs(geo[i]["c"]) / uniform(geo[i]["R"] * (math.pi / 2 - th_a[i]), dx)[0]
        if GAS_CELL_RATIO_MAX:
            far_cell = max(min(far_cell, GAS_CELL_RATIO_MAX * min(w_top.values())), dx)
    info["far_cell_used"] = far_cell
    if not scene.single:
        n_G = max(uniform(geo[i]["R"] * th_a[i], dx)[0] for i in spheres)
        n_G = max(n_G, uniform(Y_a, dx)[0])
        n_r2, g_r2 = graded(L - Y_a, dx, far_cell)
        pts["m0"] = (0.0, 0.0)
        pts["ma"] = (0.0, Y_a)
        pts["top0"] = (0.0, L)
        add_edge("m0", "ma", n_G)
        add_edge("ma", "top0", n_r2, g_r2)
        mid = "midPlane" if scene.symmetric else None
        if mid:
            patches[mid] += [("m0", "ma"), ("ma", "top0")]
    else:
        n_r2, g_r2 = graded(L - R_f[2], dx, far_cell)

    for i in spheres:
        g = geo[i]
        c, R, d = g["c"], g["R"], g["d"]
        s = f"{i}_"
        Rf = R_f[i]
        # wall-normal edges of the film shells and the gap block (neck refinement: film_band)
        d_wall, band = scene.neck_dx(i), scene.h1 if i == 1 else scene.h2
        n_r1, g_r1 = film_band(Rf - R, band, d_wall, dx)
        info.setdefault("neck_dx", {})[i] = d_wall
        info.setdefault("radial_cells", {})[i] = n_r1
        far = dx if uniform_grid else scene.angular_far * dx
        nB1, gB1 = graded(R * math.pi / 4, dx, far)
        nB2, gB2 = uniform(R * math.pi / 4, far)
        # points
        pts[s + "t_in"], pts[s + "t_out"] = P(i, R, math.pi / 2), P(i, Rf, math.pi / 2)
        pts[s + "c_in"], pts[s + "c_out"] = P(i, R, 0.75 * math.pi), P(i, Rf, 0.75 * math.pi)
        pts[s + "f_in"], pts[s + "f_out"] = (c - d * R, 0.0), (c - d * Rf, 0.0)
        pts[s + "topc"] = (c, L)
        pts[s + "corner"] = (c - d * L, L)
        pts[s + "side"] = (c - d * L, 0.0)
        ctr = (c, 0.0)
        if not scene.single:
            pts[s + "a_in"] = P(i, R, th_a[i])
            pole = s + "pole"
            if delta > 0:
                xf = -d * delta
                pts[pole] = (xf, 0.0)
                yf = math.sqrt(max(R**2 - (xf - c) ** 2, 0.0))
                th_f = math.asin(min(yf / R, 1.0))
                arc = [(xf, yf)] + [P(i, R, th_f + (th_a[i] - th_f) * k / 12) for k in range(1, 12)]
                add_edge(pole, s + "a_in", n_G, kind="poly", points=arc)
            else:
                pts[pole] = (c + d * R, 0.0)
                add_edge(pole, s + "a_in", n_G, kind="arc", centre=ctr)
            nA = uniform(R * (math.pi / 2 - th_a[i]), dx)[0]
            # G: pole -> a_in -> ma -> m0
            add_edge(s + "a_in", "ma", n_r1, g_r1)
            add_edge(pole, "m0", n_r1, g_r1)  # (the axis edge: length S or the flat gap, same fractions)
            blocks.append((f"G{i}", [pole, s + "a_in", "ma", "m0"]))
            patches["axis"].append(("m0", pole))
            patches[f"sphere{i}"].append((pole, s + "a_in"))
            # SA: a_in -> t_in -> t_out -> ma
            add_edge(s + "a_in", s + "t_in", nA, kind="arc", centre=ctr)
            add_edge("ma", s + "t_out", nA, kind="arc", centre=ctr)
            add_edge(s + "t_in", s + "t_out", n_r1, g_r1)
            blocks.append((f"SA{i}", [s + "a_in", s + "t_in", s + "t_out", "ma"]))
            patches[f"sphere{i}"].append((s + "a_in", s + "t_in"))
            # OA: ma -> t_out -> topc -> top0
            add_edge(s + "t_out", s + "topc", n_r2, g_r2)
            add_edge("top0", s + "topc", nA)
            blocks.append((f"OA{i}", ["ma", s + "t_out", s + "topc", "top0"]))
            patches["atmosphere"].append((s + "topc", "top0"))
        else:
            # lone sphere: the front half (0..90 deg) mirrors the back half
            nA = uniform(R * math.pi / 4, dx)[0]
            pts[s + "p_in"], pts[s + "p_out"] = P(i, R, 0.0), P(i, Rf, 0.0)
            pts[s + "q_in"], pts[s + "q_out"] = P(i, R, math.pi / 4), P(i, Rf, math.pi / 4)
            pts[s + "pside"] = (c + d * L, 0.0)
            pts[s + "pcorner"] = (c + d * L, L)
            add_edge(s + "p_in", s + "p_out", n_r1, g_r1)
            add_edge(s + "q_in", s + "q_out", n_r1, g_r1)
            add_edge(s + "t_in", s + "t_out", n_r1, g_r1)
            add_edge(s + "p_in", s + "q_in", nB2, kind="arc", centre=ctr)
            add_edge(s + "p_out", s + "q_out", nB2, kind="arc", centre=ctr)
            add_edge(s + "q_in", s + "t_in", nB1, 1.0 / gB1, kind="arc", centre=ctr)
            add_edge(s + "q_out", s + "t_out", nB1, 1.0 / gB1, kind="arc", centre=ctr)
            blocks.append(("SP", [s + "p_in", s + "p_out", s + "q_out", s + "q_in"]))
            blocks.append(("SQ", [s + "q_in", s + "q_out", s + "t_out", s + "t_in"]))
            add_edge(s + "p_out", s + "pside", n_r2, g_r2)
            add_edge(s + "q_out", s + "pcorner", n_r2, g_r2)
            add_edge(s + "t_out", s + "topc", n_r2, g_r2)
            add_edge(s + "pside", s + "pcorner", nB2)
            add_edge(s + "pcorner", s + "topc", nB1)
            blocks.append(("OP", [s + "p_out", s + "pside", s + "pcorner", s + "q_out"]))
            blocks.append(("OQ", [s + "q_out", s + "pcorner", s + "topc", s + "t_out"]))
            patches["axis"] += [(s + "p_in", s + "p_out"), (s + "p_out", s + "pside")]
            patches["atmosphere"] += [(s + "pside", s + "pcorner"), (s + "pcorner", s + "topc")]
            patches[f"sphere{i}"] += [(s + "p_in", s + "q_in"), (s + "q_in", s + "t_in")]
        # SB1: t_in -> c_in -> c_out -> t_out
        add_edge(s + "t_in", s + "c_in", nB1, gB1, kind="arc", centre=ctr)
        add_edge(s + "t_out", s + "c_out", nB1, gB1, kind="arc", centre=ctr)
        add_edge(s + "c_in", s + "c_out", n_r1, g_r1)
        blocks.append((f"SB1{i}", [s + "t_in", s + "c_in", s + "c_out", s + "t_out"]))
        # SB2: c_in -> f_in -> f_out -> c_out
        add_edge(s + "c_in", s + "f_in", nB2, gB2, kind="arc", centre=ctr)
        add_edge(s + "c_out", s + "f_out", nB2, gB2, kind="arc", centre=ctr)
        add_edge(s + "f_in", s + "f_out", n_r1, g_r1)
        blocks.append((f"SB2{i}", [s + "c_in", s + "f_in", s + "f_out", s + "c_out"]))
        # OB1: t_out -> c_out -> corner -> topc ; OB2: c_out -> f_out -> side -> corner
        add_edge(s + "c_out", s + "corner", n_r2, g_r2)
        if GRADE_TOP_EDGE and i in w_top:  # OB1 top cells start at the OA top width (no jump)
            add_edge(s + "topc", s + "corner", nB1, first_cell_grading(L, nB1, w_top[i]))
        else:
            add_edge(s + "topc", s + "corner", nB1)
        add_edge(s + "f_out", s + "side", n_r2, g_r2)
        add_edge(s + "corner", s + "side", nB2)
        blocks.append((f"OB1{i}", [s + "t_out", s + "c_out", s + "corner", s + "topc"]))
        blocks.append((f"OB2{i}", [s + "c_out", s + "f_out", s + "side", s + "corner"]))
        patches[f"sphere{i}"] += [(s + "t_in", s + "c_in"), (s + "c_in", s + "f_in")]
        patches["axis"] += [(s + "f_in", s + "f_out"), (s + "f_out", s + "side")]
        patches["atmosphere"] += [(s + "topc", s + "corner"), (s + "corner", s + "side")]
    info["R_f"] = R_f
    info["theta_a_deg"] = {i: (math.degrees(t) if t is not None else None) for i, t in th_a.items()}
    return Layout(pts, edges, blocks, {k: v for k, v in patches.items() if v}, info)


def topo_set_dict(centre_x: float, radius: float, name: str) -> str:
    """topoSetDict selecting the cells whose centres lie OUTSIDE a sphere (to keep)."""
    return foam.render("dicts/topoSetDict", centre_x=centre_x, radius=radius, name=name)


def reverse_grading(g):
    """The grading of an edge read the other way: 1/g, or the multi-grading's sections reversed."""
    if isinstance(g, tuple):
        return tuple((lf, cf, 1.0 / r) for lf, cf, r in reversed(g))
    return 1.0 / g


def _edge(lay: Layout, a: str, b: str) -> tuple[int, float | tuple]:
    e = lay.edges.get(frozenset((a, b)))
    if e is None:
        raise MeshError(f"no edge {a}-{b} defined")
    return e.n, (e.grading if e.a == a else reverse_grading(e.grading))


def film_band(length: float, band: float, d_wall: float, dx: float):
    """(cells, grading) of a wall-normal edge of ``length`` (the shell thickness R_f - R) from the
    sphere wall outward with the neck refinement: a film band of thickness ``band`` whose cells
    grow geometrically from ``d_wall`` at the wall to at most ``dx``, then cells of ``dx``
    (docs/physics.md §2.1). The grading is in fractions of the edge, so an edge of another length
    in the same block (the gap block's edge on the axis, of length S or the flat gap) gets the
    same fractions, i.e. proportionally smaller cells. ``d_wall >= dx``: uniform at dx."""
    if d_wall >= dx * (1 - 1e-12):
        return uniform(length, dx)
    band = min(band, 0.8 * length)
    n1, _ = graded(band, d_wall, dx)
    r1 = first_cell_grading(band, n1, d_wall)
    n2 = uniform(length - band, dx)[0]
    n = n1 + n2
    return n, ((band / length, n1 / n, r1), (1.0 - band / length, n2 / n, 1.0))


def _grading_text(g) -> str:
    if isinstance(g, tuple):
        return "(" + " ".join(f"({lf:.12g} {cf:.12g} {r:.12g})" for lf, cf, r in g) + ")"
    return f"{g:.12g}"


def cell_count(lay: Layout) -> int:
    """Cells of the blocks (before the spheres are cut out of a Cartesian layout)."""
    n = 0
    for _, c in lay.blocks:
        n += _edge(lay, c[0], c[1])[0] * _edge(lay, c[1], c[2])[0]
    return n


def mesh_cell_count(lay: Layout) -> int:
    """Cells of the finished mesh: the blocks minus the cells a Cartesian layout cuts out."""
    return cell_count(lay) - int(lay.info.get("cells_cut", 0))


def block_mesh_dict(scene: Scene, lay: Layout | None = None, axis_eps: float = 0.0, planar: bool = False) -> str:
    """The text of system/blockMeshDict for ``scene`` (no #calc: every number is written)."""
    lay = layout(scene) if lay is None else lay
    half = math.radians(scene.wedge_deg) / 2.0
    cs, sn = math.cos(half), math.sin(half)
    # 3-D vertices: axis points once, others back (z<0) and front (z>0)
    vid: dict = {}
    verts = []

    def v3(name, side):
        x, y = lay.points[name]
        if planar:
            key = (name, side)
            if key not in vid:
                vid[key] = len(verts)
                verts.append((x, y, side * 0.05))
            return vid[key]
        if y <= 1e-14 and axis_eps > 0:
            y = axis_eps
        if y <= 1e-14:
            key = (name, 0)
            z, yy = 0.0, 0.0
        else:
            key = (name, side)
            yy, z = y * cs, side * y * sn
        if key not in vid:
            vid[key] = len(verts)
            verts.append((x, yy, z))
        return vid[key]

    def p3(xy, side):
        x, y = xy
        if planar:
            return (x, y, side * 0.05)
        return (x, y * cs, side * y * sn)

    def num(v):
        return f"{v:.12g}"

    def vec(p):
        return "(" + " ".join(num(c) for c in p) + ")"

    block_lines = []
    for name, c in lay.blocks:
        (x0, y0), (x1, y1), (x2, y2), (x3, y3) = (lay.points[k] for k in c)
        area = 0.5 * ((x0 * y1 - x1 * y0) + (x1 * y2 - x2 * y1) + (x2 * y3 - x3 * y2) + (x3 * y0 - x0 * y3))
        if area < 0:
            c = [c[0], c[3], c[2], c[1]]
        elif area == 0:
            raise MeshError(f"block {name}: degenerate (zero area)")
        on_axis = [lay.points[k][1] <= 1e-14 for k in c]
        for i in range(4):  # collapsed edge first (v0-v1), as in OpenFOAM's wedge tutorials
            if on_axis[i] and on_axis[(i + 1) % 4]:
                c = c[i:] + c[:i]
                break
        back = [v3(k, -1) for k in c]
        front = [v3(k, +1) for k in c]
        n1, g01 = _edge(lay, c[0], c[1])
        n1b, g32 = _edge(lay, c[3], c[2])
        n2, g03 = _edge(lay, c[0], c[3])
        n2b, g12 = _edge(lay, c[1], c[2])
        if n1 != n1b or n2 != n2b:
            raise MeshError(f"block {name}: opposite edges have {n1}/{n1b} and {n2}/{n2b} cells")
        gr = [g01, g32, g32, g01, g03, g12, g12, g03, 1, 1, 1, 1]
        block_lines.append(
            f"    hex ({' '.join(map(str, back + front))}) ({n1} {n2} 1) edgeGrading ({' '.join(_grading_text(g) for g in gr)})  // {name}"
        )
    edge_lines = []
    for e in lay.edges.values():
        if e.kind == "line":
            continue
        for side in (-1, 1):
            a, b = v3(e.a, side), v3(e.b, side)
            if e.kind == "arc":
                (xa, ya), (xb, yb) = lay.points[e.a], lay.points[e.b]
                cx, cy = e.centre
                r = math.hypot(xa - cx, ya - cy)
                ta, tb = math.atan2(ya - cy, xa - cx), math.atan2(yb - cy, xb - cx)
                if abs(tb - ta) > math.pi:
                    tb += 2 * math.pi if tb < ta else -2 * math.pi
                tm = 0.5 * (ta + tb)
                mid = (cx + r * math.cos(tm), cy + r * math.sin(tm))
                edge_lines.append(f"    arc {a} {b} {vec(p3(mid, side))}")
            else:
                inner = " ".join(vec(p3(p, side)) for p in e.points)
                edge_lines.append(f"    polyLine {a} {b} ({inner})")
    faces_by_patch = {}
    for patch, segs in lay.patches.items():
        fl = []
        for a, b in segs:
            fl.append(f"({v3(a, -1)} {v3(b, -1)} {v3(b, 1)} {v3(a, 1)})")
        faces_by_patch[patch] = fl
    back_faces = [f"({' '.join(str(v3(k, -1)) for k in c)})" for _, c in lay.blocks]
    front_faces = [f"({' '.join(str(v3(k, 1)) for k in c)})" for _, c in lay.blocks]
    ptype = {"sphere1": "wall", "sphere2": "wall", "atmosphere": "patch",
             "axis": "empty" if (axis_eps == 0 and not planar) else "symmetryPlane",
             "midPlane": "symmetryPlane"}

    def patch_text(name, typ, faces):
        body = "\n".join(f"            {f}" for f in faces) if faces else ""
        return f"    {name}\n    {{\n        type {typ};\n        faces\n        (\n{body}\n        );\n    }}"

    boundary = [patch_text(p, ptype[p], f) for p, f in faces_by_patch.items()]
    boundary.append(patch_text("back", "empty" if planar else "wedge", back_faces))
    boundary.append(patch_text("front", "empty" if planar else "wedge", front_faces))
    nl = "\n"
    return foam.render("dicts/blockMeshDict", scene=scene.name, cells=cell_count(lay), dx=num(lay.info["dx"]),
                       vertices=nl.join("    " + vec(p) for p in verts), blocks=nl.join(block_lines),
                       edges=nl.join(edge_lines), boundary=nl.join(boundary))


def uniform_cell_count(scene: Scene) -> int:
    """Cells of the uniform mesh at the film resolution dx over the same domain: the Cartesian
    layout with ``mesh_grading: uniform`` after the spheres are cut out (what checkMesh counts
    for that mesh, by construction: the cut radius keeps every cell centroid CUT_CLEARANCE * R
    away, so sphereToCell removes exactly the cells counted here)."""
    u = dataclasses.replace(scene, mesh_type="cartesian", mesh_grading="uniform", neck_cells=0.0)
    return mesh_cell_count(cartesian_layout(u))
