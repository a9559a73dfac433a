"""The LIGGGHTS case folders of the virtual sandbox (thesis ch. 7, docs/physics.md §12).

Two folders under ``results/sandbox/<name>/``, one solver each:

* ``settle/``: ``in.liggghts`` from ``templates/liggghts/sandbox_settle.in.tmpl``: the sand surface
  ``surface.stl`` as a wall (``fix mesh/surface`` + ``fix wall/gran``), four side walls on the
  footprint's edges (``primitive xplane/yplane``), spheres of a discrete size distribution
  (``particletemplate/sphere`` + ``particledistribution/discrete``, mass fractions) inserted at
  once, at rest plus a downward speed, in a layer above the surface's highest point
  (``fix insert/pack``) and poured under gravity (-z).
* ``spread/``: ``in.liggghts`` from ``sandbox_spread.in.tmpl``: the settled bed read from the pour's
  restart file, the particles of the wet region made type 2, ``fix wet/bridge`` (written by
  :func:`wetbridge.dem.inputs.fix_line`) giving type 2 the film h0+ and type 1 none, and the
  surface mesh vibrated vertically (``fix move/mesh wiggle``).

Contact: the linear spring-dashpot with Coulomb friction of chapter 6 (``hooke/stiffness``,
absolute damping from the restitution coefficient with the reduced mass of two mean particles),
the same law for particle-particle and particle-wall contacts.

Geometry helpers: :func:`stl_bounds` (footprint and heights of the STL), :func:`surface_height`
(a vertical ray test on the STL's triangles: the highest surface point above (x, y), i.e. what
LIGGGHTS's wall sees), :func:`expected_bed_top` (the level that the poured solids volume fills at
a packing fraction) and :func:`wet_ids` (the particles that get the film).
"""
from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np

from ..dem import inputs
from ..templating import fmt

FIX_WB = "wb"
SETTLE, SPREAD = "settle", "spread"


class SandboxError(ValueError):
    """A sandbox setting outside its allowed range, or a case that cannot be built (names the key)."""


# ---------------------------------------------------------------- the STL
def read_stl(path):
    """(vertices (3m, 3), faces (m, 3)) of the binary STL that build_surface writes, through
    :func:`wetbridge.sandbox.surface.read_stl` (the one STL reader; vertices not merged)."""
    from .surface import read_stl as _read

    v, f, _ = _read(path)
    if len(f) == 0:
        raise SandboxError(f"sandbox: {path} holds no triangles")
    return v, f


def stl_bounds(path) -> dict:
    """Footprint [x0, x1] x [y0, y1], the lowest and highest z of the STL."""
    v, _ = read_stl(path)
    lo, hi = v.min(axis=0), v.max(axis=0)
    return {"x": [float(lo[0]), float(hi[0])], "y": [float(lo[1]), float(hi[1])], "z": [float(lo[2]), float(hi[2])]}


def surface_height(vertices, faces, x, y, cell: float | None = None) -> np.ndarray:
    """The highest point of the triangulated surface above each (x, y): a vertical ray from
    above, intersected with every triangle whose projection contains the point (barycentric
    coordinates >= -1e-12, so a point on a shared edge finds either triangle). Triangles are
    bucketed on a grid of ``cell`` (default: twice the mean projected triangle size). NaN where
    no triangle lies below."""
    x, y = np.atleast_1d(np.asarray(x, float)), np.atleast_1d(np.asarray(y, float))
    tri = vertices[faces]                                   # (m, 3, 3)
    a, b, c = tri[:, 0, :2], tri[:, 1, :2], tri[:, 2, :2]
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    keep = np.abs(det) > 1e-30                              # vertical walls have no projection
    tri, a, b, c, det = tri[keep], a[keep], b[keep], c[keep], det[keep]
    lo, hi = np.minimum(np.minimum(a, b), c), np.maximum(np.maximum(a, b), c)
    if cell is None:
        cell = 2.0 * float(np.sqrt(np.mean(np.abs(det)))) + 1e-300
    origin = lo.min(axis=0)
    nx, ny = (np.floor((hi.max(axis=0) - origin) / cell).astype(int) + 1)
    buckets: dict[int, list[int]] = {}
    i0, i1 = np.floor((lo - origin) / cell).astype(int), np.floor((hi - origin) / cell).astype(int)
    for t in range(len(tri)):
        for ix in range(i0[t, 0], i1[t, 0] + 1):
            for iy in range(i0[t, 1], i1[t, 1] + 1):
                buckets.setdefault(ix * ny + iy, []).append(t)
    out = np.full(len(x), np.nan)
    qx = np.clip(np.floor((x - origin[0]) / cell).astype(int), 0, nx - 1)
    qy = np.clip(np.floor((y - origin[1]) / cell).astype(int), 0, ny - 1)
    for k in np.unique(qx * ny + qy):
        cand = np.asarray(buckets.get(int(k), []), dtype=np.int64)
        if not len(cand):
            continue
        sel = np.flatnonzero(qx * ny + qy == k)
        px, py = x[sel, None], y[sel, None]
        A, B, C, D = a[cand], b[cand], c[cand], det[cand]
        l1 = ((B[:, 0] - px) * (C[:, 1] - py) - (C[:, 0] - px) * (B[:, 1] - py)) / D
        l2 = ((C[:, 0] - px) * (A[:, 1] - py) - (A[:, 0] - px) * (C[:, 1] - py)) / D
        l3 = 1.0 - l1 - l2
        inside = (l1 >= -1e-12) & (l2 >= -1e-12) & (l3 >= -1e-12)
        z = l1 * tri[cand, 0, 2] + l2 * tri[cand, 1, 2] + l3 * tri[cand, 2, 2]
        z = np.where(inside, z, -np.inf)
        best = z.max(axis=1)
        out[sel] = np.where(np.isfinite(best), best, np.nan)
    return out


def expected_bed_top(vertices, faces, footprint, solids_volume: float, phi: float, n: int = 200) -> float:
    """The level H at which the volume between the surface and H over the footprint,
    sum over an n x n grid of max(H - h(x, y), 0) dA, equals solids_volume / phi (bisection)."""
    (x0, x1), (y0, y1) = footprint
    gx = x0 + (np.arange(n) + 0.5) * (x1 - x0) / n
    gy = y0 + (np.arange(n) + 0.5) * (y1 - y0) / n
    X, Y = np.meshgrid(gx, gy, indexing="ij")
    h = surface_height(vertices, faces, X.ravel(), Y.ravel())
    h = h[np.isfinite(h)]
    dA = (x1 - x0) * (y1 - y0) / (n * n)
    target = solids_volume / phi
    lo, hi = float(h.min()), float(h.max()) + target / ((x1 - x0) * (y1 - y0)) + 1e-12
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if np.maximum(mid - h, 0.0).sum() * dA < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


# ---------------------------------------------------------------- derived quantities
def mean_particle(s: dict) -> dict:
    """Number-mean diameter, mass and volume of the distribution (mass fractions f_k of
    diameters d_k: number fractions f_k/d_k^3, normalised)."""
    p = s["particles"]
    d = np.asarray(p["diameters"], float)
    w = np.asarray(p["fractions"], float) / d**3
    w /= w.sum()
    v = float(np.sum(w * math.pi / 6.0 * d**3))
    return {"d": float(np.sum(w * d)), "d_max": float(d.max()), "volume": v, "mass": v * float(p["density"]),
            "number_fractions": w.tolist()}


def contact(s: dict) -> dict:
    """k_n, gamma_n (absolute, reduced mass of two mean particles), the contact time and dt."""
    m = mean_particle(s)["mass"]
    c = s["contact"]
    kn, e = float(c["k_n"]), float(c["restitution"])
    ln_e = math.log(e)
    gamma_n = -2.0 * ln_e * math.sqrt(kn * 0.5 * m) / math.sqrt(math.pi**2 + ln_e**2)
    t_c = math.pi / math.sqrt(kn / (0.5 * m) - (gamma_n / m) ** 2)
    return {"k_n": kn, "gamma_n": gamma_n, "contact_time": t_c, "dt": t_c / float(s["steps_per_contact"])}


def steps(s: dict, seconds: float) -> int:
    return max(1, int(round(float(seconds) / contact(s)["dt"])))


def geometry(s: dict, bounds: dict) -> dict:
    """Box, pour layer, side walls from the STL bounds and the settings."""
    mp = mean_particle(s)
    (x0, x1), (y0, y1), (z0, z1) = bounds["x"], bounds["y"], bounds["z"]
    n = int(s["particles"]["count"])
    area = (x1 - x0) * (y1 - y0)
    gap = 0.5 * mp["d_max"]
    layer = n * mp["volume"] / (float(s["pour"]["fill_fraction"]) * area) + 2.0 * mp["d_max"]
    pz0 = z1 + mp["d_max"] * float(s["pour"]["gap"])
    pz1 = pz0 + layer
    m = 2.0 * mp["d_max"]   # box margin: the mesh and the walls stay inside the domain
    top = pz1 + 5.0 * mp["d_max"]
    return {"box": [x0 - m, x1 + m, y0 - m, y1 + m, z0 - m, top],
            "pour": [x0 + gap, x1 - gap, y0 + gap, y1 - gap, pz0, pz1], "footprint": [[x0, x1], [y0, y1]],
            "t_fall": math.sqrt(2.0 * (pz1 - z0) / float(s["g"]))}


# ---------------------------------------------------------------- rendering
def _side_walls(footprint) -> str:
    (x0, x1), (y0, y1) = footprint
    law = "wall/gran model hooke/stiffness tangential history primitive type 1"
    planes = [("xlo", "xplane", x0), ("xhi", "xplane", x1), ("ylo", "yplane", y0), ("yhi", "yplane", y1)]
    return "\n".join(f"fix {n} all {law} {p} {fmt(float(v))} absolute_damping on" for n, p, v in planes)


def _templates(s: dict) -> str:
    p = s["particles"]
    seed = int(s["seed"])
    lines, names = [], []
    for k, (d, f) in enumerate(zip(p["diameters"], p["fractions"])):
        lines.append(f"fix pts{k + 1} all particletemplate/sphere {_prime(seed, k + 2)} atom_type 1 "
                     f"density constant {fmt(float(p['density']))} radius constant {fmt(0.5 * float(d))}")
        names.append(f"pts{k + 1} {fmt(float(f))}")
    lines.append(f"fix pdd all particledistribution/discrete {_prime(seed, 1)} {len(names)} " + " ".join(names))
    return "\n".join(lines)


def _prime(seed: int, k: int = 0) -> int:
    """The k-th prime above 10000 + 1000 seed: distinct prime seeds above 10000 for the insertion,
    the distribution and each template (LIGGGHTS asks for that)."""
    n, found = 10000 + 1000 * int(seed), -1
    while found < k:
        n += 1
        if all(n % q for q in range(2, int(n**0.5) + 1)):
            found += 1
    return n


def _inputs_line(case: Path, files: dict) -> str:
    """``name=sha256 ...`` of the files the input reads besides itself (contact.in, the STL, the
    settled restart): rendered into in.liggghts, whose hash decides a resume
    (wetbridge.dem.runner.resumable_step), so a friction or surface change starts afresh."""
    return " ".join(f"{k}={hashlib.sha256(Path(f).read_bytes()).hexdigest() if Path(f).is_file() else 'absent'}"
                    for k, f in files.items())


def _contact_file(case: Path, s: dict) -> None:
    c = contact(s)
    inputs.render("contact.in.tmpl", case / "contact.in",
                  inputs.contact_values(kn=c["k_n"], gamma_n=c["gamma_n"], friction=float(s["contact"]["friction"]),
                                        ntypes=2))


def prepare_settle(case, s: dict, stl) -> Path:
    """Write ``case/contact.in`` and ``case/in.liggghts`` of the pour; returns in.liggghts."""
    case = Path(case)
    (case / "post").mkdir(parents=True, exist_ok=True)
    geo = geometry(s, stl_bounds(stl))
    c = contact(s)
    chunk = steps(s, s["settle"]["check_every"])
    _contact_file(case, s)
    values = {
        "box": " ".join(fmt(float(v)) for v in geo["box"]), "skin": 0.5 * mean_particle(s)["d_max"],
        "stl": str(Path(stl).resolve()), "side_walls": _side_walls(geo["footprint"]), "g": float(s["g"]),
        "templates": _templates(s), "pour_region": " ".join(fmt(float(v)) for v in geo["pour"]),
        "seed": _prime(int(s["seed"]), 0), "v_pour": -float(s["pour"]["speed"]), "count": int(s["particles"]["count"]),
        "dt": c["dt"], "thermo_steps": chunk, "vtk_steps": chunk,
        "inputs": _inputs_line(case, {"contact.in": case / "contact.in", "stl": stl}),
    }
    return inputs.render("sandbox_settle.in.tmpl", case / "in.liggghts", values)


def wetbridge_fix_line(s: dict) -> str:
    q = s["liquid"]
    return inputs.fix_line(q["model"], float(q["surface_tension"]), float(q["viscosity"]),
                           film=[0.0, float(q["h0_plus"])], contact_angle=math.radians(float(q["contact_angle_deg"])),
                           max_bridges=int(q["max_bridges"]), fix_id=FIX_WB)


def prepare_spread(case, s: dict, stl, settled_restart, wet: np.ndarray) -> Path:
    """Write ``case/contact.in`` and ``case/in.liggghts`` of the spreading run from the pour's
    restart file and the ids that get the film (``group wet id`` lines of at most 50 ids)."""
    case = Path(case)
    (case / "post").mkdir(parents=True, exist_ok=True)
    geo = geometry(s, stl_bounds(stl))
    c = contact(s)
    every = steps(s, s["spread"]["output_every"])
    wet = [int(i) for i in np.asarray(wet).ravel()]
    if not wet:
        raise SandboxError("sandbox.liquid: the wet region holds no particle (move liquid.centre or enlarge it)")
    groups = [f"group wet id {' '.join(map(str, wet[k:k + 50]))}" for k in range(0, len(wet), 50)]
    v = s["spread"]["vibration"]
    vib = "# no vibration: a static bed"
    if float(v["amplitude"]) > 0.0:
        vib = (f"fix shake all move/mesh mesh surf wiggle amplitude 0.0 0.0 {fmt(float(v['amplitude']))} "
               f"period {fmt(float(v['period']))}")
    _contact_file(case, s)
    values = {
        "settled": str(Path(settled_restart).resolve()), "skin": 0.5 * mean_particle(s)["d_max"],
        "wet_groups": "\n".join(groups), "stl": str(Path(stl).resolve()), "vibration": vib,
        "side_walls": _side_walls(geo["footprint"]), "g": float(s["g"]), "wetbridge_fix": wetbridge_fix_line(s),
        "dt": c["dt"], "thermo_steps": every, "vtk_steps": every,
        "inputs": _inputs_line(case, {"contact.in": case / "contact.in", "stl": stl, "settled": settled_restart}),
    }
    return inputs.render("sandbox_spread.in.tmpl", case / "in.liggghts", values)


# ---------------------------------------------------------------- the wet region
def in_region(s: dict, footprint, x, y) -> np.ndarray:
    """Whether (x, y) lies in the wet region: a disc (``spot``: centre as fractions of the
    footprint, radius in m) or a band x <= x0 + share Lx (``rain`` over that part)."""
    q = s["liquid"]
    (x0, x1), (y0, y1) = footprint
    if q["region"] == "spot":
        cx, cy = x0 + q["centre"][0] * (x1 - x0), y0 + q["centre"][1] * (y1 - y0)
        return np.hypot(x - cx, y - cy) <= float(q["radius"])
    return x <= x0 + float(q["rain_share"]) * (x1 - x0)


def front_of(s: dict, footprint, x, y) -> np.ndarray:
    """The front coordinate of each point: distance from the spot centre, or x - x0 (rain)."""
    q = s["liquid"]
    (x0, x1), (y0, y1) = footprint
    if q["region"] == "spot":
        return np.hypot(x - (x0 + q["centre"][0] * (x1 - x0)), y - (y0 + q["centre"][1] * (y1 - y0)))
    return x - x0


def local_top(x, y, top, footprint, cell: float) -> np.ndarray:
    """Per particle, the highest particle top (z + r) in its x-y bin of size ``cell``."""
    (x0, _), (y0, _) = footprint
    ix, iy = np.floor((x - x0) / cell).astype(int), np.floor((y - y0) / cell).astype(int)
    key = ix * 1_000_003 + iy
    out = np.empty(len(x))
    for k in np.unique(key):
        sel = key == k
        out[sel] = top[sel].max()
    return out


def wet_ids(s: dict, footprint, ids, x, radius) -> np.ndarray:
    """Ids of the particles that get the film: in the region and with their top within
    ``liquid.depth`` mean diameters of the local bed top (bins of 2 mean diameters)."""
    d = mean_particle(s)["d"]
    top = x[:, 2] + radius
    lt = local_top(x[:, 0], x[:, 1], top, footprint, 2.0 * d)
    sel = in_region(s, footprint, x[:, 0], x[:, 1]) & (top >= lt - float(s["liquid"]["depth"]) * d)
    return np.sort(np.asarray(ids)[sel])
