"""Render an interFoam case for a :class:`~wetbridge.dns.scene.Scene` and initialise its fields.

* :func:`ring_geometry` - the initial bridge (thesis 4.2.1 / App. B, Fig. 4.1b): the film
  liquid that would overlap is displaced into a ring coaxial with the axis between the films.
  ``cylinder`` uses ``wetbridge.geometry.type2_parts`` (R_cyl, x_a, x_b); ``large-cylinder`` the
  same ring with a 20% larger radius; ``circle`` a concave circular-arc meniscus holding the
  same displaced volume as the cylinder; ``none`` the films alone.
* :func:`liquid_fraction` - alpha per cell by sub-sampling each (axisymmetric) cell with
  n x n points weighted by the radius (the volume element of the wedge), i.e. the exact
  cell fraction up to O(1/n^2) at the interface instead of setFields' stair step.
* :func:`render_case` / :func:`initialise_case` - dictionaries from templates/openfoam with
  :mod:`wetbridge.templating`; the mesh is copied from the shared mesh directory.
* :func:`write_hand_run_files` - ``<case>.foam`` for ParaView and an executable ``Allrun`` that
  reruns the case by hand with the solver and environment the pipeline uses.
"""
from __future__ import annotations

import json
import math
import os
import shlex
import shutil
from pathlib import Path

import numpy as np
from scipy import integrate, optimize

from .. import geometry
from ..contracts import FILM_PROBE_ANGLES_DEG
from ..io import atomic_path, copy_tree, write_json, write_text
from ..templating import TEMPLATES, render_tree
from .scene import Scene
from .run import FOAM_ENV, PATCHED_INTERFOAM, STOCK_INTERFOAM, SolverUnavailable

OPENFOAM_TEMPLATES = TEMPLATES / "openfoam"


# ----------------------------------------------------------------------------- geometry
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
    if scene.mesh_type == "cartesian" or not exclude_solids:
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
    from ..scaling import film_to_liquid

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


# ----------------------------------------------------------------------------- polyMesh
def _read_foam_list(path: Path):
    """Read an ASCII OpenFOAM list file (points, faces, owner); returns the list body tokens."""
    text = Path(path).read_text()
    # strip FoamFile header
    i = text.index("FoamFile")
    j = text.index("}", i)
    body = text[j + 1:]
    # the list starts with the count followed by '('
    k = 0
    while True:
        k = body.index("(", k)
        head = body[:k].split()
        if head and head[-1].isdigit():
            break
        k += 1
    n = int(body[:k].split()[-1])
    end = body.rindex(")")
    return n, body[k + 1:end]


def _read_poly_mesh(mesh_dir: Path):
    """(points (n, 3), faces (lists of point numbers), owner, boundary text) of an ASCII polyMesh."""
    poly = Path(mesh_dir) / "constant" / "polyMesh"
    _, ptxt = _read_foam_list(poly / "points")
    pts = np.array(ptxt.replace("(", " ").replace(")", " ").split(), float).reshape(-1, 3)
    nf, ftxt = _read_foam_list(poly / "faces")
    faces = []
    for tok in ftxt.split(")"):
        tok = tok.strip()
        if not tok:
            continue
        cnt, rest = tok.split("(")
        faces.append([int(v) for v in rest.split()])
    _, otxt = _read_foam_list(poly / "owner")
    owner = np.array(otxt.split(), int)
    return pts, faces, owner, (poly / "boundary").read_text()


def _patch_range(btxt: str, patch: str, where="boundary"):
    """(nFaces, startFace) of ``patch`` in a polyMesh boundary file, None if absent."""
    import re

    m = re.search(patch + r"\s*\{[^}]*nFaces\s+(\d+);\s*startFace\s+(\d+);", btxt)
    return (int(m.group(1)), int(m.group(2))) if m else None


def patch_points_xr(mesh_dir: Path, patches) -> dict:
    """(x, r) of the points of each wall patch (r = distance from the axis), e.g. the faceted
    sphere walls of a body-fitted mesh; patches that the mesh lacks are left out."""
    pts, faces, _, btxt = _read_poly_mesh(mesh_dir)
    out = {}
    for patch in patches:
        rng = _patch_range(btxt, patch)
        if rng is None or rng[0] == 0:
            continue
        ids = sorted({v for f in faces[rng[1]:rng[1] + rng[0]] for v in f})
        out[patch] = np.column_stack([pts[ids, 0], np.hypot(pts[ids, 1], pts[ids, 2])])
    return out


def read_back_faces(mesh_dir: Path):
    """Per cell, the (x, r) corners of its back wedge face (one per cell): array (nCells, 4, 2)."""
    pts, faces, owner, btxt = _read_poly_mesh(mesh_dir)
    rng = _patch_range(btxt, "back")
    if rng is None:
        raise ValueError(f"{Path(mesh_dir) / 'constant' / 'polyMesh'}/boundary: no wedge patch 'back'")
    nb, sb = rng
    ncells = int(owner.max()) + 1
    quads = np.zeros((ncells, 4, 2))
    seen = np.zeros(ncells, bool)
    for f in range(sb, sb + nb):
        fv = faces[f]
        xy = np.column_stack([pts[fv, 0], np.hypot(pts[fv, 1], pts[fv, 2])])
        if len(fv) == 3:
            xy = np.vstack([xy, xy[-1:]])
        elif len(fv) != 4:
            raise ValueError(f"back face {f} has {len(fv)} points")
        quads[owner[f]] = xy
        seen[owner[f]] = True
    if not seen.all():
        raise ValueError(f"{(~seen).sum()} cells without a back face: not a one-layer wedge mesh")
    return quads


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
        wall = np.flatnonzero(wall_cells[s:s + chunk]) if (wall_cells is not None and scene.mesh_type == "bodyfitted") else []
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


def wall_cell_mask(mesh_dir: Path, n_cells: int) -> np.ndarray:
    """True for the cells that own a face of a sphere wall patch (sphere1, sphere2)."""
    _, _, owner, btxt = _read_poly_mesh(mesh_dir)
    mask = np.zeros(n_cells, bool)
    for patch in ("sphere1", "sphere2"):
        rng = _patch_range(btxt, patch)
        if rng is not None:
            nf, sf = rng
            mask[np.asarray(owner[sf:sf + nf], dtype=int)] = True
    return mask


def cell_centre_fraction(scene: Scene, ring: dict, quads: np.ndarray):
    """The setFields-like stair step: alpha = 1 where the cell centre is liquid."""
    c = quads.mean(axis=1)
    return liquid_indicator(scene, ring, c[:, 0], c[:, 1])


# ----------------------------------------------------------------------------- rendering
def numerics(scene: Scene) -> dict:
    """Laplacian / snGrad schemes per mesh layout (system/fvSchemes).

    The Cartesian mesh is orthogonal (no non-orthogonal correction): ``corrected`` as before.
    The body-fitted mesh has up to ~74 deg non-orthogonality at the multi-block junctions;
    ``limited corrected 0.5`` keeps it stable with 3x lower spurious currents than the fully
    corrected scheme (measured on the two-sphere wedge, t+ = 2).
    """
    if scene.mesh_type == "bodyfitted":
        return {"laplacian": "Gauss linear limited corrected 0.5", "snGrad": "limited corrected 0.5"}
    return {"laplacian": "Gauss linear corrected", "snGrad": "corrected"}


def solver_values(scene: Scene, function_objects: str = "") -> dict:
    ph = scene.physical()
    t_ref = ph["t_ref"]
    end = scene.t_end * t_ref
    write = (scene.write_interval if scene.write_interval > 0 else scene.t_end) * t_ref
    adaptive = scene.max_co > 0
    return dict(
        name=scene.name,
        sigma=ph["sigma"], rho_l=ph["rho_l"], rho_g=ph["rho_g"], nu_l=ph["nu_l"], nu_g=ph["nu_g"],
        deltaT=scene.dt * t_ref, endTime=end, writeInterval=write,
        sampleInterval=scene.sample_interval * t_ref,
        adjustTimeStep="yes" if adaptive else "no",
        maxCo=scene.max_co if adaptive else 1.0, maxAlphaCo=scene.max_co if adaptive else 1.0,
        maxDeltaT=scene.dt * t_ref,
        functions=function_objects,
        **numerics(scene),
        wallPatches="sphere2" if (scene.symmetric or scene.single) else "sphere1|sphere2",
    )


def monitor_function_objects(scene: Scene) -> str:
    """wetbridge's own run monitors: min alpha on each sphere wall (film rupture) and liquid total."""
    patches = ["sphere2"] if (scene.symmetric or scene.single) else ["sphere1", "sphere2"]
    blocks = []
    for p in patches:
        blocks.append(f"""    wbWallAlpha_{p}
    {{
        type            surfaceFieldValue;
        libs            ("libfieldFunctionObjects.so");
        writeControl    timeStep;
        writeInterval   1;
        log             false;
        writeFields     false;
        regionType      patch;
        name            {p};
        operation       min;
        fields          (alpha.water);
    }}""")
    blocks.append("""    wbLiquid
    {
        type            volFieldValue;
        libs            ("libfieldFunctionObjects.so");
        writeControl    timeStep;
        writeInterval   1;
        log             false;
        writeFields     false;
        regionType      all;
        operation       volIntegrate;
        fields          (alpha.water);
    }""")
    blocks.append("""    wbUmax
    {
        type            fieldMinMax;
        libs            ("libfieldFunctionObjects.so");
        writeControl    timeStep;
        writeInterval   1;
        log             false;
        mode            magnitude;
        fields          (U);
    }""")
    if scene.single:  # verification: film pressure at mid-film at 7 angles, gas pressure far away
        R, h = scene.R2, scene.h2
        pts = [(-(R + 0.5 * h) * math.cos(a), (R + 0.5 * h) * math.sin(a), 0.0)
               for a in np.radians(FILM_PROBE_ANGLES_DEG)]
        pts.append((0.0, 0.9 * scene.domain * R, 0.0))
        body = "\n".join(f"            ({x!r} {y!r} {z!r})" for x, y, z in pts)
        blocks.append(f"""    wbFilmPressure
    {{
        type            probes;
        libs            ("libsampling.so");
        writeControl    timeStep;
        writeInterval   1;
        log             false;
        fields          (p_rgh alpha.water);
        probeLocations
        (
{body}
        );
    }}""")
    return "\n".join(blocks)


def sampling_text(scene: Scene) -> str:
    try:
        from . import sampling
    except ImportError:
        return ""
    try:
        return sampling.function_objects(scene)
    except Exception as exc:  # the extractor's part must not stop the case from rendering
        raise RuntimeError(f"wetbridge.dns.sampling.function_objects failed for {scene.name}: {exc}") from exc


def clear_run_output(case_dir: str | Path, initial: bool = False) -> list[str]:
    """Remove what a run of an earlier scene or mesh left in ``case_dir``: time directories
    (other than 0), processor*, postProcessing, log.*, run_status.json; with ``initial`` also
    0/, init.json and constant/polyMesh. Without this a re-rendered case would resume from the
    old run's last time directory (dns.run resumes from the latest one). Returns the names removed."""
    case_dir = Path(case_dir)
    if not case_dir.is_dir():
        return []
    gone = []
    for p in sorted(case_dir.iterdir()):
        name = p.name
        try:
            numeric = float(name) >= 0 and name != "0"
        except ValueError:
            numeric = False
        stale = (numeric or name.startswith("processor") or name == "postProcessing" or name.startswith("log.")
                 or name in ("run_status.json", SETUP_RECORD) or (initial and name in ("0", "init.json")))
        if stale:
            shutil.rmtree(p) if p.is_dir() else p.unlink()
            gone.append(name)
    if initial and (case_dir / "constant" / "polyMesh").is_dir():
        shutil.rmtree(case_dir / "constant" / "polyMesh")
        gone.append("constant/polyMesh")
    return gone


#: scene keys that only lengthen or shorten a run: a case re-rendered with another t_end keeps
#: its time directories, and dns.run resumes from the last one (``startFrom latestTime``)
RUN_LENGTH_KEYS = ("t_end",)


def setup_key(scene: Scene) -> str:
    """Hash of everything in ``scene`` but :data:`RUN_LENGTH_KEYS`: equal keys mean an earlier
    run of the case is a valid start of this one."""
    import hashlib

    d = {k: v for k, v in scene.to_dict().items() if k not in RUN_LENGTH_KEYS}
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:16]


#: where initialise_case records the setup it prepared ({"setup_key", "cells"}). Not a Snakemake
#: output: Snakemake deletes a job's outputs (case.json, init.json) before it runs the job
SETUP_RECORD = "setup.json"


def _recorded_setup(case_dir: Path) -> dict:
    try:
        rec = json.loads((case_dir / SETUP_RECORD).read_text())
        return rec if isinstance(rec, dict) else {}
    except (OSError, ValueError):
        return {}


def render_case(scene: Scene, case_dir: str | Path, extra: dict | None = None) -> Path:
    """Write the case dictionaries (not the mesh, not 0/alpha.water) and case.json. An earlier
    run's fields and mesh are removed (:func:`clear_run_output`) unless that run had the same
    setup (:func:`setup_key`: only t_end differs), which the run then continues."""
    case_dir = Path(case_dir)
    if _recorded_setup(case_dir).get("setup_key") != setup_key(scene):
        clear_run_output(case_dir, initial=True)
    case_dir.mkdir(parents=True, exist_ok=True)
    functions = sampling_text(scene) + "\n" + monitor_function_objects(scene)
    render_tree(OPENFOAM_TEMPLATES / "case", case_dir, solver_values(scene, functions))
    write_case_json(scene, case_dir, extra)
    write_hand_run_files(scene, case_dir)
    return case_dir


def hand_run_solver(scene: Scene) -> Path:
    """The interFoam executable the pipeline runs ``scene`` with (:func:`wetbridge.dns.run.interfoam_binary`);
    when it is missing, the path it would have (so that Allrun names it and says what to build)."""
    from .run import interfoam_binary

    try:
        return interfoam_binary(scene.mesh_type)
    except SolverUnavailable:
        return PATCHED_INTERFOAM if scene.mesh_type == "bodyfitted" else STOCK_INTERFOAM


def allrun_text(scene: Scene, case_name: str) -> str:
    """Bash script that reruns the case by hand with the pipeline's solver and environment."""
    solver = hand_run_solver(scene)
    which = ("the patched interFoam (body-fitted mesh; README, Known limits)" if scene.mesh_type == "bodyfitted"
             else "the stock interFoam (Cartesian mesh)")
    exports = "\n".join(f'export {k}="${{{k}:-{v}}}"' for k, v in FOAM_ENV.items())
    return f"""#!/bin/bash
# Rerun the DNS case {case_name} by hand, as the pipeline runs it (written by wetbridge.dns.case).
# Solver: {which}.
# The run starts from the case's latest time directory (controlDict: startFrom latestTime);
# remove the time directories other than 0 to start afresh. Output is appended to log.interFoam.
# View the fields in ParaView: paraview {case_name}.foam
set -euo pipefail
cd "$(dirname "$0")"
{exports}
SOLVER={shlex.quote(str(solver))}
if [ ! -x "$SOLVER" ]; then
    echo "Allrun: $SOLVER is missing; build it with 'make' (workflow/install.sh native) first" >&2
    exit 1
fi
"$SOLVER" "$@" >> log.interFoam 2>&1
"""


def write_hand_run_files(scene: Scene, case_dir: str | Path) -> None:
    """``<case>.foam`` (empty: ParaView's OpenFOAM reader opens the case through it) and an executable
    ``Allrun`` (:func:`allrun_text`), both written atomically."""
    case_dir = Path(case_dir)
    name = case_dir.name
    write_text(case_dir / f"{name}.foam", "")
    umask = os.umask(0)
    os.umask(umask)
    with atomic_path(case_dir / "Allrun") as tmp:
        tmp.write_text(allrun_text(scene, name))
        os.chmod(tmp, 0o777 & ~umask | 0o100)


def solver_record(scene: Scene) -> dict:
    """The interFoam executable this scene runs with (path, sha256; None when unavailable)."""
    from .run import interfoam_binary, sha256_file

    try:
        b = interfoam_binary(scene.mesh_type)
    except SolverUnavailable as exc:
        return {"binary": None, "binary_sha256": None, "binary_problem": str(exc)}
    return {"binary": str(b), "binary_sha256": sha256_file(b)}


def write_case_json(scene: Scene, case_dir: Path, extra: dict | None = None) -> None:
    d = scene.to_dict()
    ph = scene.physical()
    d["solver"] = {
        "application": "interFoam", "version": "v1912", **ph,
        "deltaT": scene.dt * ph["t_ref"], "endTime": scene.t_end * ph["t_ref"],
        "ddt": "backward (ddt(alpha): Euler)", "div_U": "Gauss linear", "div_alpha": "Gauss vanLeer",
        **numerics(scene),
        "mesh_key": scene.mesh_key(), "flat_gap": scene.flat_gap,
        **solver_record(scene),
    }
    # SI scenes run their dimensionless twin (dynamic similarity, Scene docstring): the scales
    # that turn t+, V_b+, h+ ... into seconds, cubic metres, metres
    d["si_scales"] = scene.si_scales()
    if extra:
        d.update(extra)
    write_json(case_dir / "case.json", d)


def render_mesh_case(scene: Scene, mesh_dir: str | Path) -> dict:
    """A minimal case holding system/blockMeshDict for ``scene`` (shared by cases with this mesh)."""
    from .mesh import block_mesh_dict, layout, mesh_cell_count, topo_set_dict

    mesh_dir = Path(mesh_dir)
    lay = layout(scene)
    render_tree(OPENFOAM_TEMPLATES / "mesh", mesh_dir, {"name": scene.mesh_key()})
    write_text(mesh_dir / "system" / "blockMeshDict", block_mesh_dict(scene, lay))
    for patch, (cx, R) in lay.info.get("cut", {}).items():
        write_text(mesh_dir / "system" / f"topoSetDict.{patch}", topo_set_dict(cx, R, f"keep_{patch}"))
    info = {"mesh_key": scene.mesh_key(), "cells": mesh_cell_count(lay), "params": scene.mesh_dict(),
            **{k: v for k, v in lay.info.items()}}
    write_json(mesh_dir / "mesh.json", info)
    return info


def copy_mesh(mesh_dir: str | Path, case_dir: str | Path) -> None:
    copy_tree(Path(mesh_dir) / "constant" / "polyMesh", Path(case_dir) / "constant" / "polyMesh")


def write_alpha(case_dir: Path, alpha: np.ndarray, scene: Scene) -> None:
    src = (OPENFOAM_TEMPLATES / "alpha.water.tmpl").read_text()
    values = "\n".join(f"{a:.10g}" for a in alpha)
    field = f"nonuniform List<scalar>\n{len(alpha)}\n(\n{values}\n)"
    from ..templating import render_text

    text = render_text(src, {"internalField": field}, "alpha.water.tmpl")
    write_text(case_dir / "0" / "alpha.water", text)


def initialise_case(scene: Scene, case_dir: str | Path, mesh_dir: str | Path, n_sub: int = 32) -> dict:
    """Copy the mesh, write 0/alpha.water (sub-sampled cell fractions), report the liquid.

    The report compares the liquid of the initial field with the analytic film + ring volume
    (the cost of the discretisation) and with the cell-centre stair step that setFields gives.
    """
    case_dir, mesh_dir = Path(case_dir), Path(mesh_dir)
    old, key = _recorded_setup(case_dir), setup_key(scene)
    copy_mesh(mesh_dir, case_dir)
    ring = ring_geometry(scene)
    quads = read_back_faces(case_dir)
    walls = wall_cell_mask(case_dir, len(quads)) if scene.mesh_type == "bodyfitted" else None
    alpha, area_r = liquid_fraction(scene, ring, quads, n_sub=n_sub, wall_cells=walls)
    stair = cell_centre_fraction(scene, ring, quads)
    # an earlier run continues only if it had this setup on a mesh of this size (t_end extended);
    # otherwise (new mesh or field) its time directories do not apply
    if old.get("setup_key") != key or old.get("cells") != len(alpha):
        clear_run_output(case_dir)
    write_alpha(case_dir, alpha, scene)
    factor = 2.0 if scene.symmetric else 1.0
    V_cells = 2 * math.pi * factor * float(alpha @ area_r)
    V_stair = 2 * math.pi * factor * float(stair @ area_r)
    ana = analytic_liquid(scene, ring)
    report = {
        "cells": int(len(alpha)), "ring": ring, "analytic": ana,
        "liquid_initial": V_cells, "liquid_stair_step": V_stair,
        "init_error_rel": V_cells / ana["total"] - 1.0,
        "stair_step_error_rel": V_stair / ana["total"] - 1.0,
        "n_sub": n_sub,
    }
    write_json(case_dir / "init.json", report)
    write_json(case_dir / SETUP_RECORD, {"setup_key": key, "cells": int(len(alpha))})
    return report


def load_scene(case_dir: str | Path) -> Scene:
    d = json.loads((Path(case_dir) / "case.json").read_text())
    from dataclasses import fields

    names = {f.name for f in fields(Scene)}
    return Scene.from_dict({k: v for k, v in d.items() if k in names})
