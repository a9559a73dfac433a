"""DNS stage (docs/physics.md §2-§3): axisymmetric interFoam cases of two coated spheres.

Modules, each importing only those listed before it:

* ``layouts``  the mesh layouts (bodyfitted, cartesian) and the one default;
* ``foam``     every OpenFOAM file read or written (dictionaries, fields, polyMesh, sets,
  function-object tables, the solver log, time directories);
* ``scene``    the Scene (geometry, fluid, numerics; dimensionless units of eqs. (5.1)-(5.2));
* ``solver``   the interFoam of a layout, the OpenFOAM environment, blockMesh + checkMesh;
* ``liquid``   the initial films and ring (thesis 4.2.1 / App. B) and alpha per cell;
* ``sampling`` the rays and slices interFoam samples; ``mesh`` the blockMesh layouts;
* ``case``     rendering and initialising a case; ``extract`` bridge.csv from the samples
  (docs/dns_postprocessing.md); ``run`` interFoam with its monitor; ``outputs`` the files
  of a finished case.

This file: the config checks of the ``dns`` section (before any job starts).
"""
from __future__ import annotations

from ..config import name_problem
from .mesh import MAX_CELLS, MeshError, cell_count, layout
from .scene import SceneError, expand_cases
from .solver import SolverUnavailable, interfoam_binary

#: what every case of a study states (in dns.defaults or its row / grid): its physics and
#: numerics; none of them falls back to a silent value (Re may instead come from ``si``)
REQUIRED_KEYS = ("R1", "R2", "h1", "h2", "S", "Re", "rho_ratio", "mu_ratio", "dx_over_h", "dt", "t_end")


def missing_keys(section: dict) -> list[str]:
    """A message per case row or sweep grid of ``section`` that leaves a :data:`REQUIRED_KEYS` unset."""
    base = set(section.get("defaults") or {})
    if (section.get("resolution") or {}).get("from"):
        base |= {"dx_over_h", "dt"}
    out = []
    for where, entries in (("cases", section.get("cases") or []), ("sweeps", section.get("sweeps") or [])):
        for i, entry in enumerate(entries):
            given = base | set(entry if isinstance(entry, dict) else {})
            missing = [k for k in REQUIRED_KEYS if k not in given and not (k == "Re" and "si" in given)]
            if missing:
                label = f" ({entry['name']})" if isinstance(entry, dict) and entry.get("name") else ""
                out.append(f"dns.{where}[{i}]{label}: missing {', '.join(missing)}; every case states "
                           f"{', '.join(REQUIRED_KEYS)} (in dns.defaults or its row; Re or si)")
    return out


def check_config(section: dict) -> list[str]:
    """Cross-key checks of the ``dns`` section (each scene: R1 <= R2, S >= 0, films, dx/h ...)."""
    if not section.get("enabled", False) and not (section.get("cases") or section.get("sweeps")):
        return []
    problems = missing_keys(section)
    if problems:
        return problems
    try:
        scenes = expand_cases(section)
    except SceneError as exc:
        return [f"dns: {exc}"]
    except TypeError as exc:
        return [f"dns: {exc}"]
    problems = [m for m in (name_problem(f"dns: case name", s.name) for s in scenes) if m]
    if section.get("enabled", False) and not scenes:
        problems.append("dns: enabled but no cases: give dns.cases (a table) or dns.sweeps (grids)")
    from .recheck import problem as recheck_problem  # (the run chain's modules: only when checking a config)

    rc = (section.get("run") or {}).get("recheck") or {}
    levels, factor = int(rc.get("levels", 2)), float(rc.get("factor", 2.0))
    for s in scenes:
        why = recheck_problem(s, levels, factor)
        if why:
            problems.append(f"dns: {why}")
        try:
            n = cell_count(layout(s))
        except (MeshError, ValueError, ArithmeticError) as exc:
            problems.append(f"dns: case {s.name!r}: {exc}")
            continue
        if n > MAX_CELLS:
            problems.append(
                f"dns: case {s.name!r}: the mesh would have {n:.3g} cells, more than {MAX_CELLS:,} "
                f"(wetbridge.dns.mesh.MAX_CELLS): cells of dx = dx_over_h * min(h1, h2) = {s.dx_over_h:g} * "
                f"{s.h:g} over spheres R1 = {s.R1:g}, R2 = {s.R2:g} and domain = {s.domain:g}; raise dx_over_h "
                f"(at most 0.5) or the films h1, h2, or lower R1, R2 (lengths are over R2)")
    return problems


def build_needs(section: dict) -> list[str]:
    """What a run of the section needs of the native build and is missing: the patched interFoam
    of its body-fitted cases (not a configuration error: a dry run plans without it, and the
    workflow's rule dns_solver builds it before the first such run)."""
    if not section or not section.get("enabled", False):
        return []
    try:
        scenes = expand_cases(section)
    except (SceneError, TypeError):
        return []
    patched = [s for s in scenes if s.mesh_layout.solver == "patched"]
    if not patched:
        return []
    try:
        interfoam_binary(patched[0].mesh_type)
    except SolverUnavailable as exc:
        return [f"dns: cases {', '.join(s.name for s in patched)}: {exc}"]
    return []
