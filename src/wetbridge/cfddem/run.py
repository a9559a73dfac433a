"""Running a CFD-DEM case: :func:`wetbridge.dem.runner.run_chunked` (the project's chunked
LIGGGHTS runner) with the case's input: ``build/wetbridge-liggghts`` (under ``mpirun -np N`` when
the run asks for ranks), a restart file every ``restart_every`` t_ref (written to a temporary
name and renamed), one solver per case folder, a progress line (run, step, CPU s, time left) at
least once a minute. A killed run started again resumes from its restart file; a larger t_end
continues a finished run.
"""
from __future__ import annotations

from pathlib import Path

from ..dem.runner import run_chunked
from . import case as case_mod
from .scene import CfdDemError, Run


def advance(case, run: Run, impacts_fix: str | None = None, out=None) -> dict:
    """Bring the case to ``run.n_steps``; returns {resumed_from, steps, wall_s, cpu_s}."""
    case = Path(case)
    inp = case_mod.prepare(case, run, impacts_fix)
    progress = None
    if out is not None:
        def progress(line):
            print(line, file=out, flush=True)
    res = run_chunked(inp.name, steps=run.n_steps, cwd=case, restart_every=run.restart_steps, nprocs=run.nprocs,
                      label=f"cfddem {run.name}", progress=progress)
    if res["steps"] != run.n_steps:
        raise CfdDemError(f"cfddem {run.name}: the run stopped at step {res['steps']} of {run.n_steps}")
    return {"resumed_from": res["resumed_from"], "steps": res["steps"], "wall_s": res["wall_s"], "cpu_s": res["cpu_s"]}
