"""The DNS scene: two fully coated spheres on the x axis (docs/physics.md §2; thesis 4.2.1, 5.2.1).

Coordinates (DNS common contract): axisymmetric about x, y radial; sphere 1 (R1 <= R2, the
particle with less liquid / the smaller one) centred at x = -(R1 + S), sphere 2 at
x = +(R2 + S); S is HALF the surface gap, so the mid-gap plane is x = 0.

Units are dimensionless by default (thesis 4.2.2 and eqs. 5.1-5.2): sigma = mu_l = R2 = 1 and
``rho_l = Re / R_eff`` so that ``Re = sigma R_eff rho_l / mu_l^2`` holds for either the
monodisperse (R_eff = R) or the polydisperse definition; t_ref = R_eff mu_l / sigma. The gas
follows from the density and viscosity ratios. There is no gravity (constant/g is zero).

SI scenes (``si``: sigma [N/m], mu_l [Pa s], rho_l [kg/m^3], R2 [m]) use dynamic similarity:
the problem is fixed by Re, the two ratios and the geometry over R2, so an SI scene runs
exactly its dimensionless twin with Re = sigma R_eff rho_l / mu_l^2 (R_eff in metres, derived;
a given Re must agree) and records the scales that convert its results (:meth:`Scene.si_scales`:
length, t_ref, u_ref, p_ref, volume; case.json ``si_scales``). The solver dictionaries and
the mesh (and its key) are those of the twin: one code path for both.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from ..sweeps import duplicate_name, grid_points
from ..templating import REPO
from . import layouts

SHAPES = ("cylinder", "none", "large-cylinder", "circle")
GRADINGS = ("graded", "uniform")


class SceneError(ValueError):
    """A scene parameter outside its allowed range."""


SCHEMA_FILE = "workflow/schemas/dns.schema.yaml"


@functools.lru_cache(maxsize=None)
def schema_ranges() -> dict:
    """{key: (lo, hi, lo_open, hi_open)} of every numeric scene key of the dns schema
    ($defs/scene): the one statement of the scene ranges. Config validation applies them to the
    config; :meth:`Scene.problems` applies the same numbers to every scene, also to scenes made in
    Python that no config validation sees. What a schema cannot say (R1 <= R2, h_i <= R_i / 2,
    S below the film overlap) is checked in :meth:`Scene.problems` only."""
    props = yaml.safe_load((REPO / SCHEMA_FILE).read_text())["$defs"]["scene"]["properties"]
    out = {}
    for key, p in props.items():
        if p.get("type") != "number":
            continue
        lo_open, hi_open = "exclusiveMinimum" in p, "exclusiveMaximum" in p
        lo = p.get("exclusiveMinimum", p.get("minimum", -math.inf))
        hi = p.get("exclusiveMaximum", p.get("maximum", math.inf))
        out[key] = (float(lo), float(hi), lo_open, hi_open)
    return out


def range_problem(key: str, v) -> str | None:
    """The message for a value of the scene key ``key`` outside its schema range, else None."""
    lo, hi, lo_open, hi_open = schema_ranges()[key]
    ok = isinstance(v, (int, float)) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if ok:
        return None
    return (f"{key}={v!r} out of range; allowed: {lo:g} {'<' if lo_open else '<='} {key} "
            f"{'<' if hi_open else '<='} {hi:g} ({SCHEMA_FILE})")


def neck_wall_cell(dx: float, h_i: float, neck_cells: float, neck_film: float) -> float:
    """The neck refinement's criterion (docs/physics.md §2.1): the thinnest film expected at the
    end of the window, ``neck_film`` times the initial film h_i, is ``neck_cells`` wall cells
    thick, so the wall cell is neck_film h_i / neck_cells; ``dx`` when the refinement is off
    (neck_cells 0) or would make the wall cell larger than dx."""
    if not neck_cells:
        return dx
    return min(dx, neck_film * h_i / neck_cells)


def _whole(n: float) -> bool:
    """n is a whole number (to a relative 1e-6): a span holds a whole number of time steps."""
    return abs(n - round(n)) <= 1e-6 * max(1.0, n)


@dataclass(frozen=True)
class Scene:
    name: str = "case"
    R1: float = 1.0
    R2: float = 1.0
    h1: float = 0.1
    h2: float = 0.1
    S: float = 0.0
    rho_ratio: float = 100.0
    mu_ratio: float = 50.0
    Re: float | None = None     # None: 1.0, or derived from ``si``
    initial_shape: str = "cylinder"
    dx_over_h: float = 0.33
    t_end: float = 2.0          # in t+
    dt: float = 5.0e-3          # in t+ (Table 4.1)
    symmetric: bool = False     # mesh the half x >= 0 (needs R1 = R2 and h1 = h2)
    single: bool = False        # verification: sphere 2 alone (no sphere 1, no bridge)
    wedge_deg: float = 2.0
    domain: float = 3.0         # outer box reaches `domain * R2` beyond each centre and above the axis
    far_cell: float = 0.25      # cell size (over R2) at the outer box
    angular_far: float = 4.0    # tangential cell size on the far side of a sphere, in dx
    flatten: float = 0.25       # S < flatten*dx: spheres cut flat at x = +-flatten*dx (contact point)
    write_interval: float = 0.0  # full-field output every write_interval t+ (0: only at the end)
    sample_interval: float = 0.05  # sampled output every sample_interval t+
    # 0: fixed dt (thesis); > 0: adaptive with this max Courant number (measured: the sampling
    # times stretch the step before them, Courant up to 1.2x max_co; tests/test_dns_run.py)
    max_co: float = 0.0
    # the start (t+ < dt_start_until) at its own, smaller time step dt_start (0: off, dt throughout);
    # the run then has adjustTimeStep on, with the step set by a table (wetbridge.dns.case), and
    # samples at fixed times. Measured on the Fig. 4.10 scene at dx/h1 1/4: dt+ 2.5e-3 up to t+ 0.2,
    # then 1e-2, gives V_b(t+ 10) 0.4897 against 0.4878 at 1e-2 throughout and 0.4904 at 2.5e-3
    dt_start: float = 0.0
    dt_start_until: float = 0.2
    # bodyfitted (arc blocks, patched interFoam): film pressure within 0.4% of 2 sigma/(R+h) at
    # dx/h 0.33-0.1; cartesian (stair-stepped spheres, stock solver): -9 to -11%, not converging
    mesh_type: str = layouts.DEFAULT  # wetbridge.dns.layouts
    mesh_grading: str = "graded"  # graded (dx near films/bridge, coarser outward) | uniform (dx everywhere, the thesis's setup)
    # neck refinement (bodyfitted; docs/physics.md §2.1): the thinnest film expected at the end of
    # the window, ``neck_film`` times the film height h_i of each sphere, is ``neck_cells`` wall
    # cells thick; 0: off (the film band keeps dx)
    neck_cells: float = 0.0
    neck_film: float = 0.3
    # the neck tolerance of the extraction (wetbridge.dns.extract; docs/dns_postprocessing.md):
    # 0: neck_tol cells (0.25 dx, a length that shrinks with the mesh); > 0: this fraction of
    # min(h1, h2), one length at every dx (a grid study's levels then share one neck definition).
    # An extraction setting (EXTRACT_KEYS): the dns_extract rule passes it; the case renders without it
    neck_tol_h: float = 0.0
    si: dict | None = field(default=None, compare=False)

    def __post_init__(self):
        given = self.Re
        Re_si = self._si_Re()
        object.__setattr__(self, "Re", Re_si if Re_si is not None else (1.0 if given is None else given))
        if Re_si is not None and given is not None and not math.isclose(given, Re_si, rel_tol=1e-9):
            raise SceneError(f"scene {self.name!r}: Re={given!r} conflicts with si (Re = sigma R_eff rho_l / mu_l^2 "
                             f"= {Re_si!r} with R_eff in metres); leave Re out of an SI scene")
        problems = self.problems()
        if problems:
            raise SceneError(f"scene {self.name!r}: " + "; ".join(problems))

    # ------------------------------------------------------------------ checks
    def problems(self) -> list[str]:
        # the ranges of the schema (schema_ranges), then what a schema cannot say
        p = [m for m in (range_problem(k, getattr(self, k)) for k in schema_ranges()) if m]
        if self.R1 > self.R2:
            p.append(f"R1={self.R1} > R2={self.R2}; particle 1 must be the smaller (R1 <= R2)")
        for i in (1, 2):
            h, R = getattr(self, f"h{i}"), getattr(self, f"R{i}")
            if h > 0.5 * R:
                p.append(f"h{i}={h!r} > R{i}/2={0.5 * R!r}: a film at most half its sphere's radius")
        if not self.single and self.S >= 0.5 * (self.h1 + self.h2):
            p.append(f"S={self.S} >= (h1+h2)/2={(self.h1 + self.h2) / 2}: the films do not touch, no bridge")
        if self.initial_shape not in SHAPES:
            p.append(f"initial_shape={self.initial_shape!r} not allowed; allowed: one of {list(SHAPES)}")
        if self.symmetric and not (self.R1 == self.R2 and self.h1 == self.h2):
            p.append("symmetric=true needs R1 == R2 and h1 == h2 (mirror-symmetric pair)")
        if self.symmetric and self.single:
            p.append("symmetric and single exclude each other")
        if layouts.problem(self.mesh_type):
            p.append(layouts.problem(self.mesh_type))
        if self.mesh_grading not in GRADINGS:
            p.append(f"mesh_grading={self.mesh_grading!r} not allowed; allowed: one of {list(GRADINGS)}")
        if self.dt_start > 0:
            if self.dt_start > self.dt:
                p.append(f"dt_start={self.dt_start!r} > dt={self.dt!r}: the start's time step is the smaller one")
            if self.max_co > 0:
                p.append(f"dt_start={self.dt_start!r} and max_co={self.max_co!r} exclude each other (the start sets "
                         "the time step; an adaptive run has no fixed one); set one of them to 0")
            n = self.dt_start_until / self.dt_start
            if not _whole(n):
                p.append(f"dt_start_until={self.dt_start_until!r} is {n:.6g} steps of dt_start={self.dt_start!r}; "
                         "allowed: a whole number of them (the run's times then stay on the dt grid)")
            for key, step in (("dt_start", self.dt_start), ("dt", self.dt)):
                n = self.sample_interval / step
                if not _whole(n):
                    p.append(f"sample_interval={self.sample_interval!r} is {n:.6g} steps of {key}={step!r}; allowed "
                             "with dt_start: a whole number of steps of dt_start and of dt (the samples are taken at "
                             "their times, and a step before one would be stretched)")
        if self.neck_cells and not self.mesh_layout_faceted:
            p.append(f"neck_cells={self.neck_cells!r}: the neck refinement needs mesh_type bodyfitted "
                     "(wall-normal grading of the film shells); set neck_cells: 0 for a cartesian mesh")
        if self.flattens_contact and self.S == 0 and self.flatten == 0 and not self.single:
            p.append("S=0 (touching spheres) needs flatten > 0 (the contact point cannot be meshed)")
        if self.si is not None:
            for k in ("sigma", "mu_l", "rho_l", "R2"):
                v = self.si.get(k)
                if not isinstance(v, (int, float)) or not v > 0:
                    p.append(f"si.{k}={v!r}: must be a number > 0")
        return p

    # ------------------------------------------------------------------ derived
    @property
    def h(self) -> float:
        """Film height that sets the resolution: the thinner film (dx/h1 matters near rupture)."""
        return min(self.h1, self.h2)

    @property
    def dx(self) -> float:
        return self.dx_over_h * self.h

    @property
    def R_eff(self) -> float:
        return 2.0 * self.R1 * self.R2 / (self.R1 + self.R2)

    @property
    def poly(self) -> bool:
        return self.R1 != self.R2

    @property
    def mesh_layout(self) -> layouts.MeshLayout:
        """The mesh layout of ``mesh_type`` (:mod:`wetbridge.dns.layouts`)."""
        return layouts.get(self.mesh_type)

    @property
    def mesh_layout_faceted(self) -> bool:
        return self.mesh_type in layouts.LAYOUTS and self.mesh_layout.faceted_walls

    def neck_dx(self, i: int) -> float:
        """Wall-normal cell size at sphere ``i``'s wall in its film band (:func:`neck_wall_cell`)."""
        return neck_wall_cell(self.dx, getattr(self, f"h{i}"), self.neck_cells, self.neck_film)

    @property
    def flattens_contact(self) -> bool:
        return self.mesh_type in layouts.LAYOUTS and self.mesh_layout.flattens_contact

    @property
    def flat_gap(self) -> float:
        """Half gap at which the spheres are cut flat (0: not cut)."""
        if not self.flattens_contact or self.single:
            return 0.0
        d = self.flatten * self.dx
        return d if self.S < d else 0.0

    def _si(self):
        """(sigma, mu_l, rho_l, metres per scene length unit) of valid ``si`` values, else None."""
        if self.si is None:
            return None
        try:
            sigma, mu_l, rho_l, R2_m = (float(self.si[k]) for k in ("sigma", "mu_l", "rho_l", "R2"))
        except (KeyError, TypeError, ValueError):
            return None
        if not (min(sigma, mu_l, rho_l, R2_m) > 0 and self.R2 > 0 and self.R1 > 0):
            return None
        return sigma, mu_l, rho_l, R2_m / self.R2

    def _si_Re(self):
        v = self._si()
        if v is None:
            return None
        sigma, mu_l, rho_l, L = v
        return sigma * self.R_eff * L * rho_l / mu_l**2

    def physical(self) -> dict:
        """Solver values (dimensionless, sigma = mu_l = 1, also for SI scenes): sigma, rho and nu
        of both phases, time scale t_ref = R_eff, length unit 1, Re."""
        sigma, mu_l, length = 1.0, 1.0, 1.0
        rho_l = self.Re / self.R_eff
        t_ref = self.R_eff * length * mu_l / sigma
        rho_g, mu_g = rho_l / self.rho_ratio, mu_l / self.mu_ratio
        return dict(sigma=sigma, mu_l=mu_l, rho_l=rho_l, rho_g=rho_g, mu_g=mu_g,
                    nu_l=mu_l / rho_l, nu_g=mu_g / rho_g, length=length, t_ref=t_ref, Re=self.Re)

    def si_scales(self) -> dict | None:
        """SI values of the scales that convert the dimensionless results (None without ``si``):
        a scene length (h+, S+, x) times ``length_m``; t+ times ``t_ref_s`` = R_eff mu_l / sigma;
        velocities times ``u_ref_m_per_s`` = sigma / mu_l; pressures times ``p_ref_Pa`` =
        sigma / R_eff; V_b+, L_p+ (over R_eff^3) times ``volume_m3`` = R_eff^3 (docs/physics.md §1)."""
        v = self._si()
        if v is None:
            return None
        sigma, mu_l, rho_l, L = v
        R_eff = self.R_eff * L
        return {"length_m": L, "R1_m": self.R1 * L, "R2_m": self.R2 * L, "R_eff_m": R_eff,
                "t_ref_s": R_eff * mu_l / sigma, "u_ref_m_per_s": sigma / mu_l, "p_ref_Pa": sigma / R_eff,
                "volume_m3": R_eff**3, "sigma_N_per_m": sigma, "mu_l_Pa_s": mu_l, "rho_l_kg_per_m3": rho_l,
                "mu_g_Pa_s": mu_l / self.mu_ratio, "rho_g_kg_per_m3": rho_l / self.rho_ratio, "Re": self.Re}

    # ------------------------------------------------------------------ identity
    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        if not self.neck_cells:  # (a scene without the neck refinement keeps the keys, and so the
            del d["neck_cells"], d["neck_film"]  # case setup, it had before these keys existed)
        if not self.neck_tol_h:  # (likewise without a neck tolerance as a length)
            del d["neck_tol_h"]
        if not self.dt_start:  # (and without a start at its own time step)
            del d["dt_start"], d["dt_start_until"]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Scene":
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise SceneError(f"unknown scene key(s) {unknown}; allowed: {sorted(names)}")
        return cls(**d)

    #: keys only the extraction uses (not rendered into the case, so a change reruns dns_extract only)
    EXTRACT_KEYS = ("neck_tol_h",)

    MESH_KEYS = ("R1", "R2", "h1", "h2", "S", "dx_over_h", "symmetric", "single", "wedge_deg",
                 "domain", "far_cell", "angular_far", "flatten", "mesh_type")

    def mesh_dict(self) -> dict:
        """The parameters the mesh depends on (fluid properties and the initial shape do not)."""
        d = {k: getattr(self, k) for k in self.MESH_KEYS}
        if self.mesh_grading != "graded":  # (graded meshes keep the keys they had before this key existed)
            d["mesh_grading"] = self.mesh_grading
        if self.neck_cells:  # (meshes without the neck refinement keep their keys)
            d["neck_cells"], d["neck_film"] = self.neck_cells, self.neck_film
        return d

    def mesh_key(self) -> str:
        blob = json.dumps(self.mesh_dict(), sort_keys=True).encode()
        return "m" + hashlib.sha1(blob).hexdigest()[:10]


def _fmt(v) -> str:
    if isinstance(v, float):
        s = f"{v:g}"
        return s.replace("+", "")
    return str(v)


def case_name(values: dict, varied: list[str]) -> str:
    """A readable, file-system safe name from the varied keys, e.g. ``h1-0.07_S-0``."""
    parts = [f"{k}-{_fmt(values[k])}" for k in varied]
    name = "_".join(parts) or "case"
    return "".join(c if (c.isalnum() or c in "-_.") else "-" for c in name)


def recommended_resolution(path) -> dict:
    """{dx_over_h, dt} of the setting a convergence study recommends (its ``recommended.json``,
    wetbridge.convergence: the cheapest setting whose largest relative error is within the
    study's tolerance); {} for ``path`` None. A relative path is looked up in the working
    directory, then in the repository."""
    if path is None:
        return {}
    p = Path(path)
    if not p.is_absolute() and not p.exists():
        p = REPO / p
    if not p.exists():
        raise SceneError(f"resolution.from: {path}: no such file (the convergence stage writes "
                         "<results>/convergence/recommended.json)")
    try:
        rec = json.loads(p.read_text())
    except ValueError as exc:
        raise SceneError(f"resolution.from: {path}: not JSON ({exc})") from None
    setting = rec.get("setting") if isinstance(rec, dict) else None
    if not setting:
        status = rec.get("status", "no setting") if isinstance(rec, dict) else "not a recommended.json"
        raise SceneError(f"resolution.from: {path} recommends no setting ({status}); set dx_over_h and dt in "
                         "dns.defaults, or recommend one with a larger convergence.tolerance")
    out = {}
    for k in ("dx_over_h", "dt"):
        v = setting.get(k)
        msg = range_problem(k, v)
        if msg:
            raise SceneError(f"resolution.from: {path}: setting.{msg}")
        out[k] = float(v)
    return out


def expand_cases(section: dict) -> list[Scene]:
    """The scenes of the config section ``dns``: ``cases`` (a table) plus ``sweeps`` (grids).

    Each entry overrides ``defaults``; a grid is the Cartesian product of its lists. Names
    come from the entry (``name``) or from the keys it varies; a repeated name is an error.
    With ``resolution: {from: <recommended.json>}`` the defaults' dx_over_h and dt are the
    convergence study's recommended setting (:func:`recommended_resolution`).
    """
    defaults = {**dict(section.get("defaults", {})), **recommended_resolution((section.get("resolution") or {}).get("from"))}
    out: list[Scene] = []

    def merged(values):
        d = {**defaults, **values}
        if d.get("si") is not None and "Re" not in values:
            d.pop("Re", None)  # an SI scene derives Re: a default Re does not apply to it
        return d

    for row in section.get("cases", []) or []:
        row = dict(row)
        name = row.pop("name", None) or case_name(row, sorted(row))
        out.append(Scene(name=name, **merged(row)))
    for grid in section.get("sweeps", []) or []:
        for name, values in grid_points(grid, case_name):
            out.append(Scene(name=name, **merged(values)))
    dup = duplicate_name(s.name for s in out)
    if dup is not None:
        raise SceneError(f"dns: case name {dup!r} appears twice; give the entries distinct names")
    return out

