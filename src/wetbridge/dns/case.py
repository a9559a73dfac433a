"""Render an interFoam case for a :class:`~wetbridge.dns.scene.Scene` and initialise its fields
(docs/physics.md §2; thesis 4.2.1-4.2.2, eqs. (4.1)-(4.5) solved by interFoam).

* :func:`render_case` - the case dictionaries from templates/openfoam (physical properties of
  the dimensionless scene, time step and end time, fvSchemes of the mesh layout, the sampling
  and run-monitor function objects) and case.json; :func:`render_mesh_case` - the shared mesh
  case (blockMeshDict from :mod:`wetbridge.dns.mesh`, topoSetDicts of a Cartesian cut).
* :func:`initialise_case` - the mesh copied from the shared mesh directory and 0/alpha.water
  from the initial liquid of :mod:`wetbridge.dns.liquid` (films + ring, sub-sampled cell
  fractions), with its error against the analytic liquid.
* :func:`write_hand_run_files` - ``<case>.foam`` for ParaView and an executable ``Allrun`` that
  reruns the case by hand with the solver and environment the pipeline uses.

Files are written through :mod:`wetbridge.dns.foam`; the solver comes from
:mod:`wetbridge.dns.solver` (the interFoam of the scene's mesh layout).
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import shlex
import shutil
from dataclasses import fields
from pathlib import Path

import numpy as np

from ..contracts import FILM_PROBE_ANGLES_DEG
from ..io import atomic_path, copy_tree, write_json, write_text
from ..templating import render_tree
from . import foam, sampling
from .foam import OPENFOAM_TEMPLATES
from .liquid import analytic_liquid, cell_centre_fraction, liquid_fraction, ring_geometry
from .mesh import block_mesh_dict, layout, mesh_cell_count, topo_set_dict
from .scene import Scene
from .solver import FOAM_ENV, PATCHED_INTERFOAM, STOCK_INTERFOAM, SolverUnavailable, interfoam_binary, sha256_file


# ----------------------------------------------------------------------------- rendering
def numerics(scene: Scene) -> dict:
    """Laplacian / snGrad schemes of the scene's mesh layout (system/fvSchemes; the registry
    :mod:`wetbridge.dns.layouts` says why each layout has its own)."""
    lay = scene.mesh_layout
    return {"laplacian": lay.laplacian, "snGrad": lay.sn_grad}


def solver_values(scene: Scene, function_objects: str = "") -> dict:
    ph = scene.physical()
    t_ref = ph["t_ref"]
    end = scene.t_end * t_ref
    write = (scene.write_interval if scene.write_interval > 0 else scene.t_end) * t_ref
    adaptive = scene.max_co > 0
    start = scene.dt_start > 0   # the time step set by the function object of time_step_function_objects
    return dict(
        name=scene.name,
        sigma=ph["sigma"], rho_l=ph["rho_l"], rho_g=ph["rho_g"], nu_l=ph["nu_l"], nu_g=ph["nu_g"],
        deltaT=(scene.dt_start if start else scene.dt) * t_ref, endTime=end, writeInterval=write,
        sampleInterval=scene.sample_interval * t_ref,
        adjustTimeStep="yes" if adaptive or start else "no",
        maxCo=scene.max_co if adaptive else 1.0, maxAlphaCo=scene.max_co if adaptive else 1.0,
        maxDeltaT=scene.dt * t_ref,
        functions=function_objects,
        **numerics(scene),
        wallPatches="sphere2" if (scene.symmetric or scene.single) else "sphere1|sphere2",
    )


def time_step_function_objects(scene: Scene) -> str:
    """The start's time step (``dt_start`` up to ``dt_start_until``, then ``dt``): OpenFOAM's
    setTimeStep function object with a table of solver time (it needs adjustTimeStep yes and sets
    the step of every time step; the Courant limits then never act). Empty without a start."""
    if not scene.dt_start > 0:
        return ""
    t_ref = scene.physical()["t_ref"]
    until = scene.dt_start_until * t_ref
    # the step that begins at `until` (to round-off) already takes dt
    return foam.entry("functions/startStep", dt_start=scene.dt_start * t_ref, dt=scene.dt * t_ref,
                      before=until * (1.0 - 1e-9), until=until)


def monitor_function_objects(scene: Scene) -> str:
    """wetbridge's own run monitors: min alpha on each sphere wall (film rupture) and liquid total."""
    patches = ["sphere2"] if (scene.symmetric or scene.single) else ["sphere1", "sphere2"]
    blocks = [foam.entry("functions/wallAlpha", patch=p) for p in patches]
    blocks += [foam.entry("functions/liquid"), foam.entry("functions/umax")]
    if scene.single:  # verification: film pressure at mid-film at 7 angles, gas pressure far away
        R, h = scene.R2, scene.h2
        pts = [(-(R + 0.5 * h) * math.cos(a), (R + 0.5 * h) * math.sin(a), 0.0)
               for a in np.radians(FILM_PROBE_ANGLES_DEG)]
        pts.append((0.0, 0.9 * scene.domain * R, 0.0))
        body = "\n".join(f"            ({x!r} {y!r} {z!r})" for x, y, z in pts)
        blocks.append(foam.entry("functions/filmPressure", points=body))
    return "\n".join(blocks)


def sampling_text(scene: Scene) -> str:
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
                 or name in ("run_status.json", SETUP_RECORD, LEVELS_FILE)
                 or (name.startswith("refine") and p.is_dir()) or (initial and name in ("0", "init.json")))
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
    d = {k: v for k, v in scene.to_dict().items() if k not in RUN_LENGTH_KEYS}
    return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:16]


#: the rupture re-check's record of the levels a case finished (wetbridge.dns.recheck); its
#: refined levels live in the case's ``refine<k>`` folders. Both go with the run they belong to.
LEVELS_FILE = "rupture_levels.json"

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
    functions = "\n".join(t for t in (time_step_function_objects(scene), sampling_text(scene), monitor_function_objects(scene)) if t)
    render_tree(OPENFOAM_TEMPLATES / "case", case_dir, solver_values(scene, functions))
    write_case_json(scene, case_dir, extra)
    write_hand_run_files(scene, case_dir)
    return case_dir


def hand_run_solver(scene: Scene) -> Path:
    """The interFoam executable the pipeline runs ``scene`` with (:func:`wetbridge.dns.solver.interfoam_binary`);
    when it is missing, the path it would have (so that Allrun names it and says what to build)."""
    try:
        return interfoam_binary(scene.mesh_type)
    except SolverUnavailable:
        return PATCHED_INTERFOAM if scene.mesh_layout.solver == "patched" else STOCK_INTERFOAM


def allrun_text(scene: Scene, case_name: str) -> str:
    """Bash script that reruns the case by hand with the pipeline's solver and environment."""
    solver = hand_run_solver(scene)
    which = scene.mesh_layout.solver_note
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
    echo "Allrun: $SOLVER is missing; build it with 'make' (workflow/install.sh openfoam) first" >&2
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
    foam.write_field(case_dir, "alpha.water", alpha)


def initialise_case(scene: Scene, case_dir: str | Path, mesh_dir: str | Path, n_sub: int = 32) -> dict:
    """Copy the mesh, write 0/alpha.water (sub-sampled cell fractions), report the liquid.

    The report compares the liquid of the initial field with the analytic film + ring volume
    (the cost of the discretisation) and with the cell-centre stair step that setFields gives.
    """
    case_dir, mesh_dir = Path(case_dir), Path(mesh_dir)
    old, key = _recorded_setup(case_dir), setup_key(scene)
    copy_mesh(mesh_dir, case_dir)
    ring = ring_geometry(scene)
    quads = foam.read_back_faces(case_dir)
    walls = foam.wall_cell_mask(case_dir, len(quads)) if scene.mesh_layout.faceted_walls else None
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
    names = {f.name for f in fields(Scene)}
    return Scene.from_dict({k: v for k, v in d.items() if k in names})
