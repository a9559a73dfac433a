"""Numerical against physical film rupture (docs/physics.md §2.1).

A film that breaks in a DNS may break because it is too thin for its cells (a numerical rupture:
the thesis's Fig. 4.19 shows rupture moving from t+ ~175 at dx/h 0.17 to never at 0.12) or because
the liquid really drains away (a physical one, which converges with the mesh). So a run that
ruptures is run again from t+ 0 with the wall-normal cells of its film bands (the neck
refinement, :func:`wetbridge.dns.scene.neck_wall_cell`) ``factor`` times finer, up to ``levels``
times, each in its own case folder ``<case>/refine<k>`` (one solver per folder):

* the refined run gets past the rupture time by more than ``tol`` and reaches its end (or stops
  on growth): the rupture was **numerical**; the refined run's series is the case's result;
* it ruptures within ``tol`` (relative) of the coarser level's rupture time: **physical**; the
  finest run's series (cut at its rupture) is the result;
* it ruptures at another time and no level is left (or it stops on growth before passing the
  coarse rupture): **unresolved**; the finest run's series is kept, and the classification says
  it is not converged.

A run that does not rupture is classified **none**; a rupture that no refined level has re-run
(``levels`` 0, or the refined level could not be prepared or failed; ``recheck_note`` says why)
**unchecked**. The rupture threshold is half a wall cell, so it falls with the wall cell: a film
that thins slowly is detected later on a finer level, and "physical" needs a breakup whose time
does not move with the mesh (an abrupt one, or a dry wall). The refined levels keep the case's
dt+; a divergence there is recorded as the level's failure (the rupture then stays unchecked). The levels done are recorded in
:data:`LEVELS_FILE` (not a Snakemake output: it survives an interrupted job), so a resumed job
does not run a finished level again. The whole chain shares the job's wall limit.
"""
from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

from ..contracts import RUN_FAILED, RUN_INTERRUPTED, RUN_OK
from ..io import write_json
from .case import LEVELS_FILE, initialise_case, load_scene, render_case, render_mesh_case
from .run import INTERRUPTED_RECORD
from .scene import Scene, schema_ranges
from .solver import make_mesh

# LEVELS_FILE (wetbridge.dns.case): the levels a case has finished, {"t_end": ..., "levels": [record, ...]}
#: the classifications (bridge.csv column ``rupture``, case.json / run_status.json ``rupture``)
CLASSES = ("none", "numerical", "physical", "unresolved", "unchecked")


def refined_scene(scene: Scene, level: int, factor: float) -> Scene:
    """``scene`` with wall cells ``factor**level`` times finer than its own: ``neck_cells`` scaled
    (a scene without the refinement starts from the cells its thinner film has at dx)."""
    if level == 0:
        return scene
    if not scene.mesh_layout_faceted:
        raise ValueError(f"mesh_type {scene.mesh_type} has no neck refinement (body-fitted film shells only): "
                         "the rupture is not re-checked")
    why = problem(scene, level, factor)
    if why:
        raise ValueError(why)
    return dataclasses.replace(scene, neck_cells=_cells(scene, level, factor))


def _cells(scene: Scene, level: int, factor: float) -> float:
    # the level's wall cell is factor**level times the scene's own (which may have been clipped to dx)
    return max(scene.neck_cells, scene.neck_film * scene.h / scene.dx) * factor**level


def problem(scene: Scene, levels: int, factor: float) -> str | None:
    """Why ``scene`` cannot be re-checked to ``levels`` (checked with the config, before any job), or None."""
    if levels <= 0 or not scene.mesh_layout_faceted:  # (a cartesian case is not re-checked: see refined_scene)
        return None
    cells, hi = _cells(scene, levels, factor), schema_ranges()["neck_cells"][1]
    if cells > hi:
        return (f"case {scene.name!r}: dns.run.recheck: level {levels} would need neck_cells {cells:.3g} > {hi:g} "
                f"(the schema's limit; factor {factor:g}); use fewer levels or a smaller factor")
    return None


def _record(level: int, scene: Scene, st: dict, folder: str) -> dict:
    return {"level": level, "folder": folder, "neck_cells": scene.neck_cells,
            "neck_dx": [scene.neck_dx(1), scene.neck_dx(2)], "status": st.get("status"),
            "stop": st.get("stop"), "rupture_t_plus": st.get("rupture_t_plus"),
            "t_reached_plus": st.get("t_reached_plus"), "cpu_s": st.get("cpu_s"),
            "cpu_s_per_t_plus": st.get("cpu_s_per_t_plus"), "reason": st.get("reason"), "run": st}


def _load_levels(case_dir: Path, t_end) -> list[dict]:
    try:
        d = json.loads((case_dir / LEVELS_FILE).read_text())
    except (OSError, ValueError):
        return []
    if not isinstance(d, dict) or d.get("t_end") != t_end:  # another run length: the levels resume
        return []
    return list(d.get("levels") or [])


def _prepare(scene: Scene, sub: Path) -> None:
    """Render, mesh and initialise the refined case in ``sub`` (skipped when its setup is there)."""
    render_case(scene, sub)  # keeps an earlier run of the same setup (it then resumes)
    if (sub / "init.json").exists() and (sub / "constant" / "polyMesh" / "owner").exists():
        return
    mesh = sub / "mesh"
    render_mesh_case(scene, mesh)
    make_mesh(mesh)  # (raises unless checkMesh says the mesh is OK)
    initialise_case(scene, sub, mesh)  # (writes init.json)


def classify(t_prev: float, t_new: float | None, stop: str | None, tol: float, t_reached: float | None = None) -> str | None:
    """The classification after a refined level (None: undecided, refine again).

    ``t_prev``: the coarser level's rupture time; ``t_new``/``stop``/``t_reached``: the refined
    level's rupture time, stop reason and last time. Numerical only when the refined run got
    past the coarse rupture by more than ``tol`` (a growth stop before that decides nothing)."""
    if stop != "rupture":
        reached = t_reached if t_reached is not None else float("inf")
        return "numerical" if reached > t_prev * (1 + tol) else None
    if abs(t_new - t_prev) <= tol * t_prev:
        return "physical"
    return None


def run_with_recheck(case_dir: str | Path, run, levels: int = 2, factor: float = 2.0, tol: float = 0.1,
                     wall_limit: float | None = None, cpu_budget: float = 0.0, **run_kw) -> dict:
    """Run the case (``run(case_dir, wall_limit=..., **run_kw)``, i.e. :func:`wetbridge.dns.run.run_case`)
    and, after a rupture, its refined levels; write and return the case's run_status.json with
    ``rupture`` (one of :data:`CLASSES`), ``rupture_levels`` and ``result_dir`` (the folder,
    relative to the case, whose series is the result)."""
    case_dir = Path(case_dir)
    t0 = time.time()
    scene = load_scene(case_dir)
    t_end = scene.t_end
    done = _load_levels(case_dir, t_end)

    def left():
        return None if wall_limit is None else max(1.0, wall_limit - (time.time() - t0))

    def budget():  # the CPU budget is the case's, over all its levels (0: none)
        return max(1.0, cpu_budget - sum(float(r.get("cpu_s") or 0.0) for r in done)) if cpu_budget else 0.0

    def save():
        write_json(case_dir / LEVELS_FILE, {"t_end": t_end, "levels": done})

    if done and done[0]["status"] == RUN_OK and isinstance(done[0].get("run"), dict):
        base = done[0]["run"]  # (run_status.json may hold the classified result by now)
    else:
        done = []
        base = run(case_dir, wall_limit=left(), cpu_budget=budget(), **run_kw)
        if base.get("status") != RUN_OK:
            return base  # failed or interrupted: no classification
        done.append(_record(0, scene, base, "."))
        save()
    cls, result, st = "none", ".", base
    if base.get("stop") == "rupture":
        cls = "unchecked"  # until a refined level has run
        for k in range(1, levels + 1):
            sub = case_dir / f"refine{k}"
            try:
                sc = refined_scene(scene, k, factor)
            except ValueError as exc:
                st = {**st, "recheck_note": str(exc)}
                break
            reuse = (len(done) > k and isinstance(done[k].get("run"), dict) and done[k]["status"] in (RUN_OK, RUN_FAILED)
                     and abs(float(done[k].get("neck_cells") or 0.0) - sc.neck_cells) <= 1e-9 * sc.neck_cells)
            if reuse:  # this level, at these wall cells, finished in an earlier job (a failure is its result too)
                rec = done[k]
                st_k = rec["run"]
            else:
                del done[k:]
                try:
                    _prepare(sc, sub)
                except Exception as exc:  # a refined mesh that cannot be built: the coarse rupture stays open
                    st = {**st, "recheck_note": f"level {k} not prepared: {type(exc).__name__}: {exc}"[:400]}
                    break
                print(f"{case_dir.name}: film rupture at t+ = {done[-1]['rupture_t_plus']:.4g}; re-checking at level {k} "
                      f"(wall cells {sc.neck_dx(1):.3g} / {sc.neck_dx(2):.3g})", flush=True)
                st_k = run(sub, wall_limit=left(), cpu_budget=budget(), **run_kw)
                if st_k.get("status") == RUN_INTERRUPTED:  # no result yet: the case says so, as run_case does
                    st_k = {**st_k, "reason": f"rupture re-check level {k}: {st_k.get('reason', '')}"}
                    (case_dir / "run_status.json").unlink(missing_ok=True)
                    write_json(case_dir / INTERRUPTED_RECORD, st_k)
                    return st_k
                rec = _record(k, sc, st_k, sub.name)
                done.append(rec)
                save()
            if rec["status"] == RUN_FAILED:
                st = {**st, "recheck_note": f"level {k} failed: {rec.get('reason')}"}
                del done[k + 1:]
                break
            result, st, cls = sub.name, st_k, "unresolved"
            c = classify(done[k - 1]["rupture_t_plus"], rec["rupture_t_plus"], rec["stop"], tol, rec.get("t_reached_plus"))
            if c is not None:
                cls = c
                del done[k + 1:]  # (levels of an earlier, undecided chain)
                break
            if rec["stop"] != "rupture":
                st = {**st, "recheck_note": f"level {k} stopped ({rec['stop']}) at t+ = {rec.get('t_reached_plus')} before "
                                            f"passing the coarser rupture by tol"}
                del done[k + 1:]
                break
    levels_out = [{k: v for k, v in r.items() if k != "run"} for r in done]
    out = {**st, "case": base.get("case"), "rupture": cls, "rupture_levels": levels_out, "result_dir": result,
           "cpu_s_all_levels": sum(float(r.get("cpu_s") or 0.0) for r in done)}
    (case_dir / INTERRUPTED_RECORD).unlink(missing_ok=True)  # (an earlier interrupted level's record)
    write_json(case_dir / "run_status.json", out)
    return out
