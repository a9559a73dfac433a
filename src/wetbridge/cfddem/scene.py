"""A CFD-DEM run of the wet fluidized bed (thesis ch. 6, Table 6.2): its parameters, the
quantities derived from them, the particle placement and the LIGGGHTS case folder.

A run is the ``cfddem.defaults`` of the configuration overridden by one row of ``runs`` or one
point of a ``sweeps`` grid (:func:`expand_runs`). Units are SI, except

* the box, in particle diameters (``box_unit: d_p``) or metres (``box_unit: m``);
* times (``t_end``, ``sample_every``, ``vtk_every``, ``restart_every``) in t_ref = v_t/g, the settling time scale
  of chapter 6 (Table 6.2: 0.051 s);
* the film height h0+ = h0/R (6.6-6.7).

Derived (:meth:`Run.derived`): the liquid from the two groups of 6.2.1, sigma = Bo d_p^2 rho_p g/6
and mu_l = BoCa d_p^2 rho_p g/(6 v_t); the normal damping of the linear spring-dashpot (6.3) from
the dry restitution coefficient e with the reduced mass m_p/2,
gamma_n = -2 ln(e) sqrt(k_n m_p/2)/sqrt(pi^2 + ln^2 e) (Table 6.2: k_n = 2.05 N/m (kg/s^2), e = 0.9
give its 3.43e-6 kg/s); the number of particles N = round(phi_p V_box/V_p).

Gravity points along -y, the long side of the box (Table 6.2: 8 x 32 x 8 mm).
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..schema_defaults import stage_defaults
from ..sweeps import duplicate_name, grid_points
from ..templating import fmt

MODELS = ("A", "B", "C", "dry")
LIQUID_MODES = ("uniform", "wetted_fraction", "wet_spot")
from ..config import NAME_PATTERN as _PROJECT_NAME  # the project's one name pattern

#: a run name (folder and wildcard), without the anchors
NAME_PATTERN = _PROJECT_NAME[1:-1]
#: placement: no two centres closer than this many diameters (no contact at t = 0)
MIN_CENTRE_DISTANCE = 1.001


#: the stop rule of a run (wetbridge.regime.steady.StopRule, checked after every output interval):
#: stop: use it; tol: half-width of the 95% interval of the steady slip velocity, relative to
#: |mean| (relative true) or in units of v_t; min_time: no stop by tolerance before this t/t_ref;
#: min_batch_tau: batches at least this many integrated autocorrelation times long (below 10 the
#: interval at the stop covers the mean less often than stated: see wetbridge.regime.steady)
STEADY_DEFAULTS = stage_defaults("cfddem", "defaults", "steady")


class CfdDemError(ValueError):
    """A CFD-DEM setting outside its allowed range (names the key)."""


@dataclass(frozen=True)
class Run:
    name: str = "run"
    model: str = "C"                 # A, B, C (6.5, 6.10, 6.11) or dry (no fix wet/bridge)
    Bo: float = 10.0                 # 6 sigma/(d_p^2 rho_p g)
    BoCa: float = 10.0               # 6 mu_l v_t/(d_p^2 rho_p g)
    h0_plus: float = 0.036           # initial film h0/R of a wet particle (Table 6.2 set)
    closure: str = "published"       # models B, C: published | poly | a closures.yaml path
    box: tuple = (0.008, 0.032, 0.008)
    box_unit: str = "m"              # m or d_p
    cells: tuple = (18, 72, 18)      # gas grid (Table 6.2)
    phi_p: float = 0.05
    d_p: float = 1.45e-4
    rho_p: float = 1600.0
    k_n: float = 2.05                # N/m (Table 6.2 prints kg/s^2)
    restitution: float = 0.9
    friction: float = 0.5
    rho_g: float = 2.28
    mu_g: float = 2.5e-5
    v_t: float = 0.5                 # terminal settling velocity: sets t_ref = v_t/g
    g: float = 9.81
    dt_p: float = 1.0e-6
    couple_every: int = 10           # DEM steps per gas step (dt_g/dt_p = 10 in Table 6.2)
    t_end: float = 100.0             # in t_ref
    sample_every: float = 0.05       # slip series interval, in t_ref
    vtk_every: float = 10.0          # particle + gas VTK interval in t_ref (t_end: whole intervals of it)
    liquid: str = "uniform"          # uniform | wetted_fraction | wet_spot
    wet_fraction: float = 1.0        # share of the particles that carry the film (non-uniform modes)
    seed: int = 1
    v_rms: float = 0.0               # initial random particle velocity (rms, m/s); gas at rest
    gas: bool = True                 # false: pure DEM under gravity (no gas phase)
    nprocs: int = 1                  # > 1: the MPI driver on that many ranks
    max_bridges: int = 12
    restart_every: float = 1.0       # t_ref between restart files
    impacts: bool = False            # log every contact onset (fix wetbridge/impacts, App. C)
    steady: dict = field(default_factory=dict, hash=False)   # stop rule settings (STEADY_DEFAULTS)
    extra: dict = field(default_factory=dict, compare=False, hash=False)

    def __post_init__(self):
        if not isinstance(self.steady or {}, dict):
            raise CfdDemError(f"cfddem.steady: {self.steady!r} is not a mapping; allowed keys: {sorted(STEADY_DEFAULTS)}")
        bad = sorted(set(self.steady or {}) - set(STEADY_DEFAULTS))
        if bad:
            raise CfdDemError(f"cfddem.steady: unknown keys {bad}; allowed: {sorted(STEADY_DEFAULTS)}")
        object.__setattr__(self, "steady", {**STEADY_DEFAULTS, **(self.steady or {})})

    # ---------------------------------------------------------------- derived quantities
    @property
    def t_ref(self) -> float:
        return self.v_t / self.g

    @property
    def box_m(self) -> tuple:
        f = self.d_p if self.box_unit == "d_p" else 1.0
        return tuple(float(b) * f for b in self.box)

    @property
    def n_particles(self) -> int:
        vol = math.prod(self.box_m)
        return int(round(self.phi_p * vol / (math.pi / 6.0 * self.d_p**3)))

    def steps_of(self, t_over_tref: float) -> int:
        """DEM steps in a time given in t_ref, a whole number of gas steps (>= one)."""
        k = int(self.couple_every)
        return max(k, int(round(t_over_tref * self.t_ref / self.dt_p / k)) * k)

    @property
    def sample_steps(self) -> int:
        return self.steps_of(self.sample_every)

    @property
    def vtk_steps(self) -> int:
        """Steps between VTK files (and particle dumps): a whole number of sample intervals."""
        s = self.sample_steps
        return max(s, int(round(self.vtk_every * self.t_ref / self.dt_p / s)) * s)

    @property
    def n_steps(self) -> int:
        """DEM steps to t_end, rounded to whole VTK intervals (the final state has its files)."""
        v = self.vtk_steps
        return max(v, int(round(self.t_end * self.t_ref / self.dt_p / v)) * v)

    @property
    def restart_steps(self) -> int:
        return self.steps_of(self.restart_every)

    @property
    def wet(self) -> bool:
        return self.model != "dry"

    def derived(self) -> dict:
        base = self.d_p**2 * self.rho_p * self.g / 6.0
        m_p = self.rho_p * math.pi / 6.0 * self.d_p**3
        ln_e = math.log(self.restitution)
        gamma_n = -2.0 * ln_e * math.sqrt(self.k_n * 0.5 * m_p) / math.sqrt(math.pi**2 + ln_e**2)
        return {
            "sigma": self.Bo * base, "mu_l": self.BoCa * base / self.v_t, "t_ref": self.t_ref,
            "m_p": m_p, "gamma_n": gamma_n, "n_particles": self.n_particles, "n_steps": self.n_steps,
            "box_m": list(self.box_m), "Re_p": self.rho_g * self.d_p * self.v_t / self.mu_g,
            "Fr": self.v_t**2 / (self.d_p * self.g),
            "contact_time": math.pi / math.sqrt(self.k_n / (0.5 * m_p) - (gamma_n / m_p) ** 2),
        }

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["box"], d["cells"] = list(self.box), list(self.cells)
        d.pop("extra")
        return d


def run_from_dict(d: dict) -> Run:
    d = dict(d)
    known = {f.name for f in dataclasses.fields(Run)}
    extra = {k: d.pop(k) for k in list(d) if k not in known}
    for k in ("box", "cells"):
        if k in d:
            d[k] = tuple(d[k])
    return Run(extra=extra, **d)


# ---------------------------------------------------------------- the configuration section
_VECTOR_KEYS = ("box", "cells")


def _fmt(v) -> str:
    if isinstance(v, (list, tuple)):
        return "x".join(_fmt(x) for x in v)
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def run_name(values: dict, varied: list[str]) -> str:
    """A file-system safe name from the varied keys, e.g. ``Bo10_modelC``."""
    name = "_".join(f"{k}{_fmt(values[k])}" for k in varied) or "run"
    return "".join(c if (c.isalnum() or c in "-_.+") else "-" for c in name)


def expand_runs(section: dict) -> list[Run]:
    """The runs of the section ``cfddem``: ``runs`` (a table) plus ``sweeps`` (grids: the
    Cartesian product of the keys given as lists; box and cells vary as lists of lists). Each
    entry overrides ``defaults``; a repeated name is an error."""
    defaults = dict(section.get("defaults") or {})

    def merged(row):   # a row's steady keys override the defaults' one by one
        d = {**defaults, **row}
        if isinstance(defaults.get("steady"), dict) and isinstance(row.get("steady"), dict):
            d["steady"] = {**defaults["steady"], **row["steady"]}
        return d

    out = []
    for row in section.get("runs") or []:
        row = dict(row)
        name = row.pop("name", None) or run_name(row, sorted(row))
        out.append(run_from_dict(merged({**row, "name": name})))
    def as_list(k, v):  # box and cells are vectors: a grid of them is a list of lists
        if k in _VECTOR_KEYS:
            return v if (isinstance(v, list) and v and isinstance(v[0], list)) else [v]
        return v if isinstance(v, list) else [v]

    for i, grid in enumerate(section.get("sweeps") or []):
        for k, v in grid.items():
            if k != "name" and isinstance(v, list) and not v:
                raise CfdDemError(f"cfddem.sweeps[{i}].{k}: an empty list (the grid would have no runs); "
                                  "give at least one value")
        for name, values in grid_points(grid, run_name, as_list):
            out.append(run_from_dict(merged({**values, "name": name})))
    dup = duplicate_name(r.name for r in out)
    if dup is not None:
        raise CfdDemError(f"cfddem: run name {dup!r} appears twice; give the entries distinct names")
    return out


def problems(run: Run, where: str) -> list[str]:
    """What the schema cannot say about one run (each message names the key)."""
    import re

    out = []
    for k, v in run.to_dict().items():
        vals = v if isinstance(v, list) else [v]
        for x in vals:
            if isinstance(x, float) and not math.isfinite(x):
                out.append(f"{where}.{k}: {v!r} is not a finite number")
    if not re.fullmatch(NAME_PATTERN, run.name):
        out.append(f"{where}.name: {run.name!r} does not match the run-name pattern {NAME_PATTERN!r}")
    if out:
        return out
    n = run.n_particles
    if n < 2:
        out.append(f"{where}.phi_p/box: {n} particles; a bed needs at least 2 (raise phi_p or the box)")
    if n > 2_000_000:
        out.append(f"{where}.phi_p/box: {n} particles; allowed: at most 2e6")
    lmin = min(run.box_m)
    if lmin < 4.0 * run.d_p:
        out.append(f"{where}.box: the smallest side is {lmin / run.d_p:.3g} d_p; allowed: >= 4 d_p")
    if run.gas:
        for ax, (L, nc) in enumerate(zip(run.box_m, run.cells)):
            if L / nc < run.d_p:
                out.append(f"{where}.cells[{ax}]: cell size {L / nc / run.d_p:.3g} d_p; allowed: >= 1 d_p "
                           f"(at most {int(L / run.d_p)} cells on that side)")
    if run.liquid != "uniform" and run.wet and round(run.wet_fraction * n) < 1:
        out.append(f"{where}.wet_fraction: {run.wet_fraction} of {n} particles wets none; allowed: >= 1/N")
    dcon = run.derived()["contact_time"]
    if run.dt_p > dcon / 10.0:
        out.append(f"{where}.dt_p: {run.dt_p:g} s resolves the contact time {dcon:.3g} s (k_n, e) in fewer than "
                   f"10 steps; allowed: dt_p <= {dcon / 10.0:.3g} s")
    if run.sample_every * run.t_ref < run.couple_every * run.dt_p:
        out.append(f"{where}.sample_every: shorter than one gas step ({run.couple_every} x dt_p)")
    if run.model in ("B", "C") and run.closure not in ("published", "mono", "poly", "fitted") \
            and not Path(run.closure).exists():
        out.append(f"{where}.closure: {run.closure!r} is neither published, poly, fitted nor an existing "
                   "closures.yaml")
    return out


# ---------------------------------------------------------------- placement
def place_particles(run: Run) -> np.ndarray:
    """N centres, random and without overlap in the periodic box (random sequential addition),
    deterministic from ``run.seed``: candidates in batches from numpy's PCG64, each accepted when
    no accepted centre (periodic images included) or earlier candidate of its batch is closer
    than MIN_CENTRE_DISTANCE d_p. The result does not depend on the number of ranks (it is
    written to the data file that every rank reads)."""
    from scipy.spatial import cKDTree

    box = np.array(run.box_m, dtype=float)
    n = run.n_particles
    dmin = MIN_CENTRE_DISTANCE * run.d_p
    rng = np.random.default_rng(int(run.seed))
    pos = np.empty((0, 3))
    rounds = 0
    while len(pos) < n:
        rounds += 1
        if rounds > 10_000:
            raise CfdDemError(f"cfddem: could not place {n} particles at phi_p {run.phi_p} (random sequential "
                              f"addition stalled at {len(pos)}); lower phi_p")
        need = n - len(pos)
        cand = rng.random((max(64, 2 * need), 3)) * box
        cand = np.minimum(cand, np.nextafter(box, 0))  # cKDTree's periodic box is half open
        ok = np.ones(len(cand), dtype=bool)
        if len(pos):
            dist, _ = cKDTree(pos, boxsize=box).query(cand, k=1, distance_upper_bound=dmin)
            ok &= ~np.isfinite(dist)
        idx = np.flatnonzero(ok)
        if len(idx) > 1:
            pairs = cKDTree(cand[idx], boxsize=box).query_pairs(dmin, output_type="ndarray")
            drop = np.zeros(len(idx), dtype=bool)
            # greedy in candidate order: a candidate is dropped when an earlier kept one is too close
            if len(pairs):
                pairs = np.sort(pairs, axis=1)
                pairs = pairs[np.lexsort((pairs[:, 0], pairs[:, 1]))]
                nbrs: dict[int, list[int]] = {}
                for a, b in pairs:
                    nbrs.setdefault(int(b), []).append(int(a))
                for b in sorted(nbrs):
                    if any(not drop[a] for a in nbrs[b]):
                        drop[b] = True
            idx = idx[~drop]
        pos = np.vstack([pos, cand[idx[:need]]])
    return pos


def wet_mask(run: Run, pos: np.ndarray) -> np.ndarray:
    """Which particles carry the film h0+: all (uniform), a random share wet_fraction
    (wetted_fraction, chosen from the seed), or the wet_fraction share nearest the box centre
    (wet_spot, periodic distance): one compact wet region."""
    n = len(pos)
    if not run.wet:
        return np.zeros(n, dtype=bool)
    if run.liquid == "uniform":
        return np.ones(n, dtype=bool)
    k = int(round(run.wet_fraction * n))
    mask = np.zeros(n, dtype=bool)
    if run.liquid == "wetted_fraction":
        rng = np.random.default_rng([int(run.seed), 1])
        mask[rng.permutation(n)[:k]] = True
    elif run.liquid == "wet_spot":
        box = np.array(run.box_m)
        d = pos - 0.5 * box
        d -= box * np.round(d / box)
        mask[np.argsort(np.einsum("ij,ij->i", d, d), kind="stable")[:k]] = True
    else:
        raise CfdDemError(f"cfddem.liquid: {run.liquid!r} is not allowed; allowed: {LIQUID_MODES}")
    return mask


def write_data_file(path, run: Run, pos: np.ndarray, wet: np.ndarray) -> Path:
    """LIGGGHTS data file (atom_style granular): type 1 wet, type 2 dry (a dry run: all type 1); velocities uniform in
    [-a, a] per component with a = v_rms (rms speed v_rms), zero mean, from the seed."""
    from ..io import write_text

    n = len(pos)
    box = run.box_m
    rng = np.random.default_rng([int(run.seed), 2])
    vel = np.zeros((n, 3))
    if run.v_rms > 0:
        vel = run.v_rms * (2.0 * rng.random((n, 3)) - 1.0)
        vel -= vel.mean(axis=0)
    lines = ["LIGGGHTS data file: wetbridge cfddem run " + run.name, "", f"{n} atoms", "2 atom types", ""]
    lines += [f"0 {fmt(float(box[k]))} {a}lo {a}hi" for k, a in enumerate("xyz")]
    lines += ["", "Atoms", ""]
    types = np.where(wet, 1, 2) if run.wet else np.ones(n, dtype=int)   # LIGGGHTS needs type 1 present
    d, rho = fmt(float(run.d_p)), fmt(float(run.rho_p))
    lines += [f"{i + 1} {types[i]} {d} {rho} {x:.17g} {y:.17g} {z:.17g}" for i, (x, y, z) in enumerate(pos.tolist())]
    lines += ["", "Velocities", ""]
    lines += [f"{i + 1} {x:.17g} {y:.17g} {z:.17g} 0 0 0" for i, (x, y, z) in enumerate(vel.tolist())]
    write_text(path, "\n".join(lines) + "\n")
    return Path(path)


def run_json(run: Run) -> str:
    return json.dumps(run.to_dict(), sort_keys=True)
