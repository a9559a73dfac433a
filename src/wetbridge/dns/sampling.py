"""Run-time sampling of the DNS for the bridge-volume post-processing (docs/physics.md §3; thesis
4.2.3, 5.2.2, Fig. 4.3).

:func:`function_objects` returns OpenFOAM v1912 function-object entries (the text that goes
inside ``functions { ... }`` of ``system/controlDict``) that write every
``scene.sample_interval`` t+ (option ``every_t_plus``; 0.1 without either) as a number of
time steps (fixed dt+), or at fixed solver times (adjustableRunTime) when the scene has an
adaptive time step (``max_co`` > 0); ``every_steps`` forces a step count:

``bridgeSampling`` (type ``sets``, ``cloud`` sets, ``setFormat raw``, ``axis xyz``,
``interpolationScheme cellPoint``): alpha.water at

* ``rays1`` / ``rays2``: rays from each sphere centre at angles theta = 0..180 deg through its
  film (theta measured from the line of centres, 0 = towards the other particle). The first
  alpha = 0.5 crossing along a ray gives the film thickness profile h(theta) directly; its
  minimum is the neck (thesis 4.2.3, "the angular position where the film is thinnest").
* ``slices``: lines normal to the axis at stations x_k (interval dx) from the far pole of
  particle 1 to the far pole of particle 2 (Fig. 4.3 b: "sampling between O1 and O2 with an
  interval dx and a large enough sample distance in the y direction"), each covering the
  shell between the solid surface and ``R_i + shell``. They give the liquid cross-section
  A(x) for the direct (trapezoidal) integration of the bridge and film volumes (the
  extractor integrates alpha along each line from the mesh's own wall,
  :func:`wall_radius` on a body-fitted mesh, whose straight faces lie inside the sphere).

``liquidTotal`` (type ``volFieldValue``, ``operation volIntegrate``): the liquid volume of
the mesh (the wedge; the extractor scales it by 360/wedge angle and by 2 for a symmetric
half domain).

Measured output layout of v1912 (interFoam, this machine): ``postProcessing/bridgeSampling/
<time>/<set>_alpha.water.xy`` with whitespace separated ``x y z alpha`` rows, only for the
points found inside the mesh (points inside the solids or outside the domain are dropped,
order kept); ``postProcessing/liquidTotal/<startTime>/volFieldValue.dat`` with ``#`` header
lines and rows ``time volIntegrate(alpha.water)``. Neither writes the initial time 0.

The sampling plan (points, options) is deterministic given the scene and the options; the
options are also written as a one-line JSON comment (``// wetbridge-sampling {...}``) into
the text so that the extractor can rebuild the plan from ``system/controlDict``. The entries
are templates/openfoam/functions/{sampling,cloudSet}.tmpl (:mod:`wetbridge.dns.foam`).

Scene coordinates (DNS common contract): axis = x, radial = y, wedge about the x axis,
sample points in the wedge's mid-plane z = 0 at y = r cos(wedge/2) (the flat wedge faces put
the vertex radius r there, see :func:`write_transform`); lengths in the solver's unit (R2 = 1;
SI scenes run their dimensionless twin, wetbridge.dns.scene); touching spheres cut flat at x = -+delta;
sphere 1 centred at x = -(R1 + S), sphere 2 at x = +(R2 + S); dimensionless lengths
(R2 = 1).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import shlex
from pathlib import Path

import numpy as np

from . import foam, layouts
from .scene import Scene, neck_wall_cell
from .solver import run_utility

SET_NAME = "bridgeSampling"
TOTAL_NAME = "liquidTotal"
FIELD = "alpha.water"
PLAN_TAG = "// wetbridge-sampling "

#: default options of the sampling plan (see :func:`plan_options`)
DEFAULTS = {
    "every_t_plus": None,  # sampling interval in t+ (None: scene.sample_interval, else 0.1)
    "every_steps": None,  # or an explicit number of time steps
    "spacing_over_dx": 1.0,  # sample spacing along rays/lines and between stations, in cells
    "n_rays": None,  # rays per sphere over 0..180 deg (None: from the spacing at the surface)
    "max_rays": 360,
    "max_points": 40000,  # per set; spacing is coarsened to stay below
    "shell": None,  # radial extent sampled beyond the surfaces between the equators (None: auto)
    "film_shell": None,  # the same beyond the equators (far sides; None: 3 max(h1, h2))
    "station_spacing": 2.0,  # distance of the slice stations, in units of the point spacing
    "z_plane": 0.0,
}


#: mesh layout of a scene dict without ``mesh_type`` (wetbridge.dns.scene.Scene's default)
DEFAULT_MESH_TYPE = layouts.DEFAULT  # a scene dict without mesh_type (wetbridge.dns.layouts)


class SamplingError(ValueError):
    """A sampling option or scene quantity out of its allowed range."""


def _scene_dict(scene) -> dict:
    if isinstance(scene, dict):
        return dict(scene)
    if hasattr(scene, "to_dict"):
        return dict(scene.to_dict())
    return dict(vars(scene))


def _get(d, *names, default=None):
    for n in names:
        if n in d and d[n] is not None:
            return d[n]
    return default


def scene_geometry(scene) -> dict:
    """R1, R2, h1, h2, S, centres c1 < 0 < c2, symmetric flag and the cell size dx."""
    d = _scene_dict(scene)
    try:
        R1, R2 = float(d["R1"]), float(d["R2"])
        h1, h2, S = float(d["h1"]), float(d["h2"]), float(d["S"])
    except KeyError as exc:
        raise SamplingError(f"scene lacks {exc.args[0]} (need R1, R2, h1, h2, S)") from None
    for name, v in (("R1", R1), ("R2", R2)):
        if not v > 0:
            raise SamplingError(f"{name} must be > 0, got {v}")
    for name, v in (("h1", h1), ("h2", h2)):
        if not v > 0:
            raise SamplingError(f"film height {name} must be > 0, got {v}")
    if S < 0:
        raise SamplingError(f"half gap S must be >= 0, got {S}")
    dx = _get(d, "dx")
    if dx is None:
        dxh = float(_get(d, "dx_over_h", default=0.1))
        dx = dxh * min(h1, h2)
    dx = float(dx)
    if not 0 < dx < min(h1, h2) * 2:
        raise SamplingError(f"cell size dx must be in (0, 2 min(h1, h2)) = (0, {2 * min(h1, h2)}), got {dx}")
    # touching spheres are cut flat at x = -+delta (DNS case mesh, ``flatten``)
    flatten = float(_get(d, "flatten", default=0.0))
    single = bool(_get(d, "single", default=False))
    # only the body-fitted mesh (the default) cuts touching spheres flat; the
    # Cartesian (stair-step) mesh keeps them whole
    flattens = layouts.get(_get(d, "mesh_type", default=DEFAULT_MESH_TYPE)).flattens_contact
    delta = flatten * dx if (S < flatten * dx and not single and flattens) else 0.0
    # the wall-normal cell of each film band (neck refinement; dx without it)
    nc = float(_get(d, "neck_cells", default=0.0))
    nf = float(_get(d, "neck_film", default=Scene.__dataclass_fields__["neck_film"].default))
    dx_wall = {i: neck_wall_cell(dx, h, nc, nf) for i, h in ((1, h1), (2, h2))}
    return {
        "R1": R1, "R2": R2, "h1": h1, "h2": h2, "S": S,
        # the verification scene ``single`` meshes sphere 2 alone, centred at the origin
        "c1": -(R1 + S), "c2": 0.0 if single else R2 + S, "dx": dx, "delta": delta,
        "dx_wall1": dx_wall[1], "dx_wall2": dx_wall[2],
        "symmetric": bool(_get(d, "symmetric", default=False)),
        "single": single,
        "wedge_deg": float(_get(d, "wedge_deg", "wedge_angle_deg", default=2.0)),
        # solver length unit: 1 (dimensionless, also for SI scenes); an explicit ``length``
        # (case.json's solver.length, see extract) wins
        "length": float(_get(d, "length", default=1.0)),
    }


def plan_options(scene, **options) -> dict:
    """Options of the plan: DEFAULTS, then ``scene.sampling`` (if any), then ``options``."""
    d = _scene_dict(scene)
    out = dict(DEFAULTS)
    extra = d.get("sampling") or {}
    for src in (extra, options):
        for k, v in src.items():
            if k not in DEFAULTS:
                raise SamplingError(f"unknown sampling option {k!r}; allowed: {sorted(DEFAULTS)}")
            out[k] = v
    if out["every_t_plus"] is not None and not float(out["every_t_plus"]) > 0:
        raise SamplingError(f"every_t_plus must be > 0, got {out['every_t_plus']}")
    if out["every_steps"] is not None and int(out["every_steps"]) < 1:
        raise SamplingError(f"every_steps must be >= 1, got {out['every_steps']}")
    if not 0.1 <= float(out["spacing_over_dx"]) <= 10:
        raise SamplingError(f"spacing_over_dx must be in [0.1, 10], got {out['spacing_over_dx']}")
    return out


@dataclass
class Plan:
    """Sample points of one scene: rays about each centre and slice lines normal to the axis."""

    geometry: dict
    options: dict
    ds: float  # spacing along rays and lines, and between slice stations
    shell: float  # radial extent beyond each sphere surface
    theta: np.ndarray  # ray angles (rad), same for both spheres
    ray_offsets: np.ndarray  # distance beyond the sphere surface of the ray points
    x_stations: np.ndarray
    sets: dict = field(default_factory=dict)  # set name -> (n, 3) points
    index: dict = field(default_factory=dict)  # set name -> (n, 2) int (line/ray number, point number)

    @property
    def spheres(self):
        return _spheres(self.geometry)


def solid_radius(x, geometry) -> np.ndarray:
    """Radius of the solid spheres' cross-section at axial position(s) x (0 outside)."""
    x = np.asarray(x, dtype=float)
    g = geometry
    r2 = np.zeros_like(x)
    for num, c, R, _ in _spheres(g):
        inside = np.abs(x) >= g["delta"]  # flat cut of touching spheres
        r2 = np.maximum(r2, np.where(inside, R**2 - (x - c) ** 2, 0.0))
    return np.sqrt(np.maximum(r2, 0.0))


def wall_radius(x, geometry, walls) -> np.ndarray:
    """Radius of the mesh's solid walls at axial position(s) x (0 outside): the polygon through
    the wall vertices of each sphere patch (``walls``: patch name -> (n, 2) array of (x, r) in
    plan units, e.g. :func:`wetbridge.dns.case.patch_points_xr`), i.e. the faceted wall of a
    body-fitted mesh, whose straight faces lie inside the exact sphere (up to the sagitta
    R (1 - cos(d_theta/2)) of a face spanning d_theta). Vertices are joined in the order of
    their polar angle about the sphere centre; the flat cut of touching spheres (a face at
    constant x) is a vertical segment and ends the wall there."""
    x = np.asarray(x, dtype=float)
    r = np.zeros_like(x)
    centres = {f"sphere{num}": c for num, c, _, _ in _spheres(geometry)}
    for patch, xr in walls.items():
        if patch not in centres:
            continue
        xr = np.unique(np.round(np.asarray(xr, dtype=float), 12), axis=0)
        ang = np.arctan2(xr[:, 1], xr[:, 0] - centres[patch])
        P = xr[np.argsort(ang)]
        for (x0, r0), (x1, r1) in zip(P[:-1], P[1:]):
            if x1 == x0:
                continue
            m = (x >= min(x0, x1)) & (x <= max(x0, x1))
            r[m] = np.maximum(r[m], r0 + (x[m] - x0) * (r1 - r0) / (x1 - x0))
    return r


def _spheres(g):
    """(number, centre x, radius, direction of theta = 0 along x) of the meshed spheres."""
    out = [(2, g["c2"], g["R2"], -1.0)]
    if not g["symmetric"] and not g.get("single"):
        out.insert(0, (1, g["c1"], g["R1"], +1.0))
    return out


def shell_radius(x, geometry, shell, film_shell=None) -> np.ndarray:
    """Outer radius of the sampled region at x: the union of the shells R_i + shell between
    the equators (x between the centres), R_i + film_shell beyond them."""
    x = np.asarray(x, dtype=float)
    g = geometry
    film_shell = shell if film_shell is None else film_shell
    between = (x >= g["c1"]) & (x <= g["c2"])
    r2 = np.zeros_like(x)
    for _, c, R, _ in _spheres(g):
        sh = np.where(between, shell, film_shell)
        r2 = np.maximum(r2, (R + sh) ** 2 - (x - c) ** 2)
    return np.sqrt(np.maximum(r2, 0.0))


def build_plan(scene, **options) -> Plan:
    g = scene_geometry(scene)
    opt = plan_options(scene, **options)
    hmax = max(g["h1"], g["h2"])
    shell = opt["shell"]
    if shell is None:
        # reach 0.6 R1 from the axis at the mid-gap plane (bridges stay well inside), and
        # at least three film heights
        shell = max(3.0 * hmax, math.hypot(g["R1"] + g["S"], 0.6 * g["R1"]) - g["R1"])
    shell = float(shell)
    if not hmax < shell <= 2 * g["R2"]:
        raise SamplingError(f"sampling shell must be in (max film {hmax}, 2 R2], got {shell}")
    film_shell = float(opt["film_shell"] if opt["film_shell"] is not None else min(shell, 3.0 * hmax))
    if not hmax < film_shell <= shell:
        raise SamplingError(f"film_shell must be in (max film {hmax}, shell {shell}], got {film_shell}")
    opt = {**opt, "_film_shell": film_shell}
    if not 0.5 <= float(opt["station_spacing"]) <= 10:
        raise SamplingError(f"station_spacing must be in [0.5, 10], got {opt['station_spacing']}")
    ds = float(opt["spacing_over_dx"]) * g["dx"]
    zp = float(opt["z_plane"])
    for _ in range(40):
        plan = _points(g, opt, ds, shell, zp)
        if max(len(p) for p in plan.sets.values()) <= int(opt["max_points"]):
            return plan
        ds *= 1.25
    raise SamplingError(f"cannot fit the sampling into max_points = {opt['max_points']}")


def _points(g, opt, ds, shell, zp) -> Plan:
    Rmin = min(g["R1"], g["R2"])
    n_rays = opt["n_rays"]
    if n_rays is None:
        n_rays = min(int(opt["max_rays"]), max(36, int(math.ceil(math.pi * Rmin / ds))))
    n_rays = int(n_rays)
    if not 8 <= n_rays <= 5000:
        raise SamplingError(f"n_rays must be in [8, 5000], got {n_rays}")
    theta = (np.arange(n_rays) + 0.5) * (math.pi / n_rays)
    n_off = max(4, int(math.ceil(shell / ds)))
    offsets = (np.arange(n_off) + 0.25) * (shell / n_off)
    # neck refinement: the film band (1.5 film heights) sampled at the wall cell's spacing, so
    # that a film thinner than a cell of dx is still seen across its cells
    dsw = ds * min(g["dx_wall1"], g["dx_wall2"]) / g["dx"]
    band = min(1.5 * max(g["h1"], g["h2"]), 0.5 * shell)
    if dsw < ds * (1 - 1e-12):
        n_b = int(math.ceil(band / dsw))
        n_o = max(2, int(math.ceil((shell - band) / ds)))
        offsets = np.concatenate([(np.arange(n_b) + 0.25) * (band / n_b),
                                  band + (np.arange(n_o) + 0.25) * ((shell - band) / n_o)])
        n_off = offsets.size
    plan = Plan(geometry=g, options=opt, ds=ds, shell=shell, theta=theta, ray_offsets=offsets,
                x_stations=np.empty(0))
    fs = opt["_film_shell"]
    for num, c, R, sgn in plan.spheres:
        rr = R + offsets
        T, D = np.meshgrid(theta, rr, indexing="ij")
        I, J = np.meshgrid(np.arange(n_rays), np.arange(n_off), indexing="ij")
        keep = ((T <= 0.5 * math.pi) | (D - R <= fs)).ravel()  # far side: film_shell only
        pts = np.column_stack([(c + sgn * D * np.cos(T)).ravel(), (D * np.sin(T)).ravel(),
                               np.full(T.size, zp)])
        plan.sets[f"rays{num}"] = pts[keep]
        plan.index[f"rays{num}"] = np.column_stack([I.ravel(), J.ravel()])[keep]
    x_hi = g["c2"] + g["R2"] + fs
    x_lo = 0.0 if g["symmetric"] else g["c1"] - g["R1"] - fs
    if g["single"]:
        x_lo = g["c2"] - g["R2"] - fs
    dxs = float(opt["station_spacing"]) * ds
    n_x = max(8, int(math.ceil((x_hi - x_lo) / dxs)))
    xs = x_lo + (np.arange(n_x) + 0.5) * ((x_hi - x_lo) / n_x)
    plan.x_stations = xs
    r_in = solid_radius(xs, g)
    r_out = shell_radius(xs, g, shell, fs)
    pts, idx = [], []
    for k, (x, a, b) in enumerate(zip(xs, r_in, r_out)):
        n = max(2, int(math.ceil((b - a) / ds)))
        ys = a + (np.arange(n) + 0.25) * ((b - a) / n)
        pts.append(np.column_stack([np.full(n, x), ys, np.full(n, zp)]))
        idx.append(np.column_stack([np.full(n, k), np.arange(n)]))
    plan.sets["slices"] = np.vstack(pts)
    plan.index["slices"] = np.vstack(idx)
    return plan


def every_steps(scene, options: dict) -> int:
    """Time steps between samples: ``every_steps`` or ``every_t_plus`` / dt+ (at least 1)."""
    if options.get("every_steps"):
        return int(options["every_steps"])
    d = _scene_dict(scene)
    dt = float(_get(d, "dt", default=5e-3))  # dt+ (Scene.dt is in t+)
    every = options.get("every_t_plus") or _get(d, "sample_interval", default=0.1)
    if not float(every) > 0:
        raise SamplingError(f"sampling interval must be > 0 (t+), got {every}")
    return max(1, int(round(float(every) / dt)))


def solver_t_ref(scene) -> float:
    """t_ref = R_eff mu_l / sigma in the solver's time unit (``Scene.physical()`` if possible)."""
    d = _scene_dict(scene)
    if d.get("t_ref") is not None:  # case.json's solver.t_ref, as the case was written
        return float(d["t_ref"])
    try:
        names = set(Scene.__dataclass_fields__)
        return float(Scene.from_dict({k: v for k, v in d.items() if k in names}).physical()["t_ref"])
    except (ImportError, ValueError, TypeError, KeyError):
        R1, R2 = float(d["R1"]), float(d["R2"])
        return 2.0 * R1 * R2 / (R1 + R2)  # dimensionless: sigma = mu_l = 1


def write_control(scene, options: dict) -> tuple[str, str]:
    """(writeControl, writeInterval) of the sampling: every n time steps with a fixed dt; with
    an adaptive time step (``max_co`` > 0) or a start at its own step (``dt_start`` > 0) at fixed
    solver times (adjustableRunTime)."""
    d = _scene_dict(scene)
    variable = float(_get(d, "max_co", default=0.0)) > 0 or float(_get(d, "dt_start", default=0.0)) > 0
    if variable and not options.get("every_steps"):
        every = options.get("every_t_plus") or _get(d, "sample_interval", default=0.1)
        return "adjustableRunTime", repr(float(every) * solver_t_ref(scene))
    return "timeStep", str(every_steps(scene, options))


def write_transform(geometry) -> tuple[float, float]:
    """(length unit, y factor): a plan point (x, r) is written at (L x, L r cos(w/2), 0).

    The wedge's mid-plane z = 0 lies at cos(w/2) of the vertex radius (flat wedge faces), so
    the sample at radius r of the body of revolution is taken there.
    """
    return geometry["length"], math.cos(math.radians(geometry["wedge_deg"]) / 2.0)


def _fmt_points(pts) -> str:
    return "\n".join(f"                    ({x:.9g} {y:.9g} {z:.9g})" for x, y, z in pts)


def function_objects(scene, **options) -> str:
    """Function-object entries for ``controlDict``'s ``functions`` block (v1912 syntax).

    ``options`` override :data:`DEFAULTS` (and ``scene.sampling``). The text carries the
    plan options as a JSON comment line for :func:`plan_from_controldict`.
    """
    plan = build_plan(scene, **options)
    wc, n = write_control(scene, plan.options)
    L, fy = write_transform(plan.geometry)
    sets = [foam.entry("functions/cloudSet", name=name, points=_fmt_points(pts * np.array([L, L * fy, 1.0])))
            for name, pts in plan.sets.items()]
    opts = {k: v for k, v in plan.options.items() if not k.startswith("_")}
    return foam.render("functions/sampling", plan_tag=PLAN_TAG.strip(), plan=json.dumps(opts, sort_keys=True),
                       set_name=SET_NAME, total_name=TOTAL_NAME, field=FIELD, write_control=wc, write_interval=n,
                       sets="\n".join(sets))


def plan_from_controldict(text: str) -> dict | None:
    """The plan options written by :func:`function_objects`, or None if absent."""
    for line in text.splitlines():
        s = line.strip()
        if s.startswith(PLAN_TAG.strip()):
            return json.loads(s[len(PLAN_TAG.strip()):])
    return None


def sample_initial(case_dir, application: str = "interFoam") -> None:
    """Run the sampling function objects once on the initial fields (time 0).

    ``<application> -postProcess -time 0`` (v1912). The run's own output does not include
    time 0; call this after initialising 0/alpha.water and before the run. The volFieldValue
    file of time 0 is then ``volFieldValue.dat`` and the run's ``volFieldValue_0.dat`` (both
    read by the extractor). Log: ``<case>/log.sampleInitial``.
    """
    case_dir = Path(case_dir)
    log = case_dir / "log.sampleInitial"
    r = run_utility(f"{shlex.quote(application)} -postProcess -time 0", case_dir, log.name)
    if r.returncode != 0:
        raise SamplingError(f"{application} -postProcess -time 0 failed (exit {r.returncode}); see {log}")
