"""The initial liquid of a DNS case: films, the bridge ring, and alpha per cell (docs/physics.md §2).

* :func:`ring_geometry` - the initial bridge (thesis 4.2.1 / App. B, Fig. 4.1b): the film
  liquid that would overlap is displaced into a ring coaxial with the axis between the films.
  ``cylinder`` uses ``wetbridge.geometry.type2_parts`` (R_cyl, x_a, x_b); ``large-cylinder`` the
  same ring with a 20% larger radius; ``circle`` a concave circular-arc meniscus holding the
  same displaced volume as the cylinder; ``none`` the films alone.
* :func:`analytic_liquid` - the liquid the initial state holds: films L_i (eq. 6.6) minus their
  lens, plus the ring and the cut caps of a flattened contact.
* :func:`liquid_fraction` - alpha per cell by sub-sampling each (axisymmetric) cell with
  n x n points weighted by the radius (the volume element of the wedge), i.e. the exact
  cell fraction up to O(1/n^2) at the interface instead of setFields' stair step.

Below :mod:`wetbridge.dns.mesh` (which sizes its gap block on the ring radius) and
:mod:`wetbridge.dns.case` (which writes the field); it knows the mesh only through the cells'
back-face quadrilaterals and the layout's wall kind (:mod:`wetbridge.dns.layouts`).
"""
from __future__ import annotations

import math

import numpy as np
from scipy import integrate, optimize

from .. import geometry
from ..scaling import film_to_liquid
from .scene import Scene


def _centres(scene: Scene):
    if scene.single:
        return None, 0.0
    return -(scene.R1 + scene.S), +(scene.R2 + scene.S)


def _film_y(x, c, Rf):
    """Height of the film sphere (centre c on the axis, radius Rf) above x (0 outside)."""
    return np.sqrt(np.clip(Rf**2 - (np.asarray(x) - c) ** 2, 0.0, None))


def lens_volume(scene: Scene) -> float:
    """Volume of the intersection of the two film spheres (:func:`wetbridge.geometry.lens_volume`).

    Since the solids do not overlap, L1 + L2 minus the volume of the union of the two
    liquid shells is exactly this lens: it is the liquid that must be displaced into the ring
    for the total liquid to stay L1 + L2.
    """
    c1, c2 = _centres(scene)
    return float(geometry.lens_volume(scene.R1 + scene.h1, scene.R2 + scene.h2, c2 - c1))


def _ring_volume_cyl(scene: Scene, R_cyl: float):
    """Volume of {y <= R_cyl, x_a <= x <= x_b} outside both film spheres, and x_a, x_b."""
    c1, c2 = _centres(scene)
    a, b = scene.R1 + scene.h1, scene.R2 + scene.h2
    x_a = c1 + math.sqrt(max(a**2 - R_cyl**2, 0.0))
    x_b = c2 - math.sqrt(max(b**2 - R_cyl**2, 0.0))
    if x_b <= x_a:
        return 0.0, x_a, x_b

    def integrand(x):
        f = max(float(_film_y(x, c1, a)), float(_film_y(x, c2, b)))
        return max(R_cyl**2 - f**2, 0.0)

    v, _ = integrate.quad(integrand, x_a, x_b, limit=200, points=[0.0] if x_a < 0 < x_b else None)
    return math.pi * v, x_a, x_b


def ring_geometry(scene: Scene, shape: str | None = None) -> dict:
    """Initial bridge of ``shape`` (default: the scene's): dict with kind, R_cyl, x_a, x_b, ...

    ``V_overlap`` is the displaced liquid: the whole lens of the two film spheres
    (``wetbridge.geometry.type2_parts(..., displaced="lens")``), i.e. the overlap volume of docs/physics.md §4
    plus the film liquid that would lie inside the other solid, so that films + ring hold
    exactly L1 + L2 (``displaced="overlap"`` would lose up to ~half the ring's
    liquid at S = 0). R_cyl, x_a, x_b come from the same call.
    """
    shape = scene.initial_shape if shape is None else shape
    if scene.single or shape == "none":
        return {"kind": "none", "R_cyl": 0.0, "x_a": 0.0, "x_b": 0.0, "V_overlap": 0.0, "source": "none"}
    V_lens = lens_volume(scene)
    parts = geometry.type2_parts(scene.R1, scene.h1, scene.R2, scene.h2, scene.S, displaced="lens")
    out = {"R_cyl": float(parts["R_cyl"]), "x_a": float(parts["x_a"]), "x_b": float(parts["x_b"]),
           "V_overlap": float(parts["V_displaced"]), "source": "wetbridge.geometry.type2_parts(displaced='lens')"}
    out["V_lens"] = V_lens
    out["kind"] = "cylinder"
    if shape == "large-cylinder":
        R = 1.2 * out["R_cyl"]
        _, x_a, x_b = _ring_volume_cyl(scene, R)
        out.update(R_cyl=R, x_a=x_a, x_b=x_b, kind="cylinder")
    elif shape == "circle":
        out.update(_circle_ring(scene, out["V_overlap"]))
    out["shape"] = shape
    return out


def _intersection_radius(scene: Scene) -> float:
    c1, c2 = _centres(scene)
    a, b = scene.R1 + scene.h1, scene.R2 + scene.h2
    d = c2 - c1
    x = (d**2 - b**2 + a**2) / (2 * d)  # from c1
    return math.sqrt(max(a**2 - x**2, 0.0))


def _circle_ring(scene: Scene, V_target: float) -> dict:
    """A concave circular-arc meniscus y = Y(x) between the film spheres holding V_target.

    The arc passes through the film spheres at height Y_e and dips by a sagitta of a quarter
    of its chord at its middle (less, down to a tenth, when a quarter cannot hold V_target
    below the film radius); Y_e is found by root finding on the volume.
    """
    c1, c2 = _centres(scene)
    a, b = scene.R1 + scene.h1, scene.R2 + scene.h2

    def arc(Ye, sag_frac):
        x_a = c1 + math.sqrt(max(a**2 - Ye**2, 0.0))
        x_b = c2 - math.sqrt(max(b**2 - Ye**2, 0.0))
        chord = max(x_b - x_a, 1e-12)
        sag = sag_frac * chord
        rc = (chord**2 / 4 + sag**2) / (2 * sag)
        xm = 0.5 * (x_a + x_b)
        yc = Ye - sag + rc  # centre above the arc: concave meniscus
        return x_a, x_b, xm, yc, rc

    def volume(Ye, sag_frac):
        x_a, x_b, xm, yc, rc = arc(Ye, sag_frac)

        def integrand(x):
            Y = yc - math.sqrt(max(rc**2 - (x - xm) ** 2, 0.0))
            f = max(float(_film_y(x, c1, a)), float(_film_y(x, c2, b)))
            return max(Y**2 - f**2, 0.0)

        return math.pi * integrate.quad(integrand, x_a, x_b, limit=200)[0]

    lo = _intersection_radius(scene)
    hi = min(a, b) * 0.999
    for sag_frac in (0.25, 0.2, 0.15, 0.1):
        if volume(hi, sag_frac) >= V_target:
            break
    else:
        raise ValueError(f"initial_shape 'circle': no circular-arc meniscus below the film radius holds "
                         f"the displaced volume {V_target:.4g}; use 'cylinder'")
    Ye = optimize.brentq(lambda y: volume(y, sag_frac) - V_target, lo + 1e-9, hi, xtol=1e-12)
    x_a, x_b, xm, yc, rc = arc(Ye, sag_frac)
    return {"kind": "circle", "R_cyl": Ye, "x_a": x_a, "x_b": x_b, "arc_xm": xm, "arc_yc": yc, "arc_rc": rc}


def liquid_indicator(scene: Scene, ring: dict, x, y, exclude_solids: bool = True):
    """1 where the initial state is liquid: inside a film or the ring, outside the solids
    (``exclude_solids=False``: the solids are not subtracted)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    c1, c2 = _centres(scene)
    r2sq = (x - c2) ** 2 + y**2
    inside = r2sq <= (scene.R2 + scene.h2) ** 2
    solid = r2sq < scene.R2**2
    if c1 is not None:
        r1sq = (x - c1) ** 2 + y**2
        inside |= r1sq <= (scene.R1 + scene.h1) ** 2
        solid |= r1sq < scene.R1**2
    if scene.flat_gap > 0:
        solid &= np.abs(x) >= scene.flat_gap  # the cut caps are fluid (liquid: inside the films)
    if not scene.mesh_layout.faceted_walls or not exclude_solids:
        solid &= False  # stair-stepped walls: fluid cells reaching into a sphere hold film liquid
    if ring["kind"] == "cylinder":
        inside |= (y <= ring["R_cyl"]) & (x >= ring["x_a"]) & (x <= ring["x_b"])
    elif ring["kind"] == "circle":
        Y = ring["arc_yc"] - np.sqrt(np.clip(ring["arc_rc"] ** 2 - (x - ring["arc_xm"]) ** 2, 0, None))
        inside |= (y <= Y) & (x >= ring["x_a"]) & (x <= ring["x_b"])
    return (inside & ~solid).astype(float)


def analytic_liquid(scene: Scene, ring: dict) -> dict:
    """Liquid the initial state should hold (full revolution, not the wedge).

    L_i from (6.6); the ring volume by quadrature; for ``none`` the union of the shells
    (L1 + L2 - lens); for a flattened contact the cut solid caps (liquid) are added.
    """
    L2 = film_to_liquid(scene.h2 / scene.R2, scene.R2)
    if scene.single:
        return {"L1": 0.0, "L2": L2, "ring": 0.0, "caps": 0.0, "total": L2}
    L1 = film_to_liquid(scene.h1 / scene.R1, scene.R1)
    lens = lens_volume(scene)
    if ring["kind"] == "none":
        ring_v = 0.0
    elif ring["kind"] == "cylinder":
        ring_v = _ring_volume_cyl(scene, ring["R_cyl"])[0]
    else:
        ring_v = ring["V_overlap"]
    caps = 0.0
    if scene.flat_gap > 0:
        for R in (scene.R1, scene.R2):
            k = scene.flat_gap - scene.S
            caps += math.pi * k**2 * (R - k / 3)
    total = L1 + L2 - lens + ring_v + caps
    return {"L1": L1, "L2": L2, "lens": lens, "ring": ring_v, "caps": caps, "total": total}



# ----------------------------------------------------------------------------- cell fractions
def liquid_fraction(scene: Scene, ring: dict, quads: np.ndarray, n_sub: int = 32, chunk: int = 1000,
                    wall_cells: np.ndarray | None = None):
    """alpha per cell by n_sub^2 bilinear sub-samples weighted by r (wedge volume element).

    The sub-samples form a rank-1 lattice in the cell's (u, v) square, u = (k + 1/2)/m,
    v = frac((k + 1/2) / golden ratio), m = n_sub^2, not a tensor grid: a film surface or wall
    parallel to a cell face (the concentric shells of the body-fitted mesh) then cuts the
    samples at a fraction that converges as 1/m instead of 1/n_sub (a tensor grid gave an
    initial liquid of +0.155% at n_sub 32, +0.017% at 128 on the Fig. 4.10 scene, dx/h 0.33).

    On a body-fitted mesh the straight wall faces lie inside the sphere; the sliver between them
    and the sphere is gas here (the exact solid), so that the initial liquid is the nominal
    film + ring volume: measured on the three demo scenes at dx/h 0.33, n_sub 32: -0.002%,
    +0.017%, -0.002% (films filling the sliver would hold +0.26 to +0.44% more). A cell that
    lies mostly inside the exact sphere (the thin cells of the contact cusp at S = 0 on fine
    meshes, where the mesh wall lies inside the sphere by more than the cell; ``wall_cells``:
    the cells on a sphere wall, :func:`wall_cell_mask`) is fluid in the mesh: it takes the liquid
    fraction of its samples outside the solid (1 if none), so that no wall cell starts dry (a
    dry wall is a rupture; measured: Fig. 4.10 scene at dx/h 0.15 had 3 wall cells per sphere
    with alpha < 0.05, two of them 0).

    Returns (alpha, area_r): area_r = integral of r dA over each cell's (x, r) quadrilateral, so
    that 2 pi sum(alpha area_r) is the liquid volume of the full revolution.
    """
    m = n_sub * n_sub
    k = np.arange(m) + 0.5
    U, V = k / m, np.mod(k * (math.sqrt(5.0) - 1.0) / 2.0, 1.0)
    N = np.stack([(1 - U) * (1 - V), U * (1 - V), U * V, (1 - U) * V], axis=1)  # (m, 4)
    dNu = np.stack([-(1 - V), (1 - V), V, -V], axis=1)
    dNv = np.stack([-(1 - U), -U, U, (1 - U)], axis=1)
    alpha = np.empty(len(quads))
    area_r = np.empty(len(quads))
    for s in range(0, len(quads), chunk):
        q = quads[s:s + chunk]  # (k, 4, 2)
        X = N @ q[..., 0].T  # (m, k)
        Y = N @ q[..., 1].T
        J = (dNu @ q[..., 0].T) * (dNv @ q[..., 1].T) - (dNv @ q[..., 0].T) * (dNu @ q[..., 1].T)
        w = np.abs(J) * Y / m
        chi = liquid_indicator(scene, ring, X, Y)
        W = w.sum(axis=0)
        wall = np.flatnonzero(wall_cells[s:s + chunk]) if (wall_cells is not None and scene.mesh_layout.faceted_walls) else []
        if len(wall):
            # sub-samples of the wall cells inside an exact solid (all of them lie inside a film
            # sphere); a wall cell mostly inside one is a fluid cell of the contact cusp: alpha
            # over its other samples (liquid), or 1 if it has none
            cw, ww = chi[:, wall], w[:, wall]
            w_sol = ((liquid_indicator(scene, ring, X[:, wall], Y[:, wall], exclude_solids=False) - cw) * ww).sum(axis=0)
            buried = w_sol > 0.5 * W[wall]
            if buried.any():
                rest = W[wall][buried] - w_sol[buried]
                some = rest > 1e-9 * W[wall][buried]  # (not round-off of W - w_sol)
                liq = (cw[:, buried] * ww[:, buried]).sum(axis=0)
                chi[:, wall[buried]] = np.where(some, liq / np.where(some, rest, 1.0), 1.0)[None, :]
        # exact first moment of the straight-edged quad about the axis (the mesh's cell volume
        # over sin(wedge)): 1/6 sum (x_i y_j - x_j y_i)(y_i + y_j), j = i + 1
        xq, yq = q[..., 0], q[..., 1]
        xj, yj = np.roll(xq, -1, axis=1), np.roll(yq, -1, axis=1)
        area_r[s:s + chunk] = np.abs(np.sum((xq * yj - xj * yq) * (yq + yj), axis=1)) / 6.0
        alpha[s:s + chunk] = np.where(W > 0, (chi * w).sum(axis=0) / np.where(W > 0, W, 1), 0.0)
    return np.clip(alpha, 0.0, 1.0), area_r


def cell_centre_fraction(scene: Scene, ring: dict, quads: np.ndarray):
    """The setFields-like stair step: alpha = 1 where the cell centre is liquid."""
    c = quads.mean(axis=1)
    return liquid_indicator(scene, ring, c[:, 0], c[:, 1])
