"""Running a CFD-DEM case: :func:`wetbridge.dem.runner.run_chunked` (the project's chunked
LIGGGHTS runner) with the case's input: ``build/wetbridge-liggghts`` (under ``mpirun -np N`` when
the run asks for ranks), a restart file every ``restart_every`` t_ref (written to a temporary
name and renamed), one solver per case folder, a progress line (run, step, CPU s, time left) at
least once a minute. A killed run started again resumes from its restart file; a larger t_end
continues a finished run.

**Output intervals and the stop rule.** The run advances one output interval (``vtk_every``) per
call of run_chunked (each call after the first resumes from the restart file written at the end
of the previous one). After every interval:

* the slip series (slip velocity over v_t against t/t_ref) is fed to
  :class:`wetbridge.regime.steady.StopRule` (settings ``steady``: tol, relative, min_time; no
  check before min_time). The run ends as soon as the rule stops (``tolerance``) or at t_end;
  a resumed run rebuilds the rule from the series in its log, interval by interval, so it
  reaches the decision an uninterrupted run would have reached;
* the agglomerates of the current state (:func:`probe`): the restart file just written is read
  by a serial in-process LIGGGHTS (:class:`wetbridge.dem.runner.Liggghts`, fix wet/bridge only),
  and :func:`wetbridge.regime.agglomerates.find` joins the pairs of the fix's liquid bridges and
  the touching pairs. A run on several MPI ranks is gathered the same way (the restart file holds
  every rank's atoms and bridges): the bridges are exact, not a distance criterion.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..dem import runner
from ..dem.runner import run_chunked
from . import case as case_mod
from .scene import CfdDemError, Run

#: columns of agglomerates.csv besides those of Agglomerates.summary()
AGG_COLUMNS = ["step", "t_over_tref"]


def stop_rule(run: Run):
    """The run's StopRule (None when ``steady.stop`` is false); times in t/t_ref, slip over v_t."""
    from ..regime.steady import StopRule

    st = run.steady
    if not st["stop"]:
        return None
    return StopRule(tol=float(st["tol"]), t_end=run.n_steps * run.dt_p / run.t_ref, relative=bool(st["relative"]),
                    min_batch_tau=float(st["min_batch_tau"]))


def _resumable_step(case: Path, inp: Path) -> int:
    """The step run_chunked would resume from (0: it would start afresh)."""
    return runner.resumable_step(case, inp)


def probe(case, run: Run) -> dict:
    """The state in ``case/restart.liggghts``: step, ids, positions, radii, surface liquid and the
    agglomerates (bridged or touching pairs, periodic box)."""
    from ..regime import agglomerates as agg_mod

    case = Path(case).resolve()
    text = runner.resume_script((case / "in.liggghts").read_text(), str(case / runner.RESTART))
    lines = []
    for line in text.splitlines():
        if line.startswith("fix gravi"):
            break                        # gravity, gas, impacts, integration, outputs: not needed
        if line.startswith("include contact.in"):     # (include does not work through the library)
            lines += (case / "contact.in").read_text().splitlines()
            continue
        lines.append(line)
    lines += [f"timestep {float(run.dt_p)!r}", "run 0"]
    with runner.Liggghts() as lmp:
        lmp.commands(lines)
        ids = lmp.atom_array("id").copy()
        x = lmp.atom_array("x").copy()
        r = lmp.atom_array("radius").copy()
        p = lmp._lib.lammps_extract_global(lmp.ptr, b"ntimestep")
        import ctypes

        step = int(ctypes.cast(p, ctypes.POINTER(ctypes.c_int64))[0])
        if run.wet:
            tags, _ = agg_mod.bridge_pairs(lmp, case_mod.FIX_WB)
            liquid = lmp.fix_peratom(case_mod.FIX_WB)[:, 0]
        else:
            tags, liquid = np.zeros((0, 2), int), np.zeros(len(ids))
    order = np.argsort(ids)
    ids, x, r, liquid = ids[order], x[order], r[order], liquid[order]
    agg = agg_mod.find(x, r, run.box_m, pairs=tags, ids=ids, gap=0.0)
    return {"step": step, "ids": ids, "x": x, "radius": r, "liquid": liquid, "agglomerates": agg}


def agglomerate_row(pr: dict, run: Run) -> dict:
    from ..regime.verdict import liquid_spread

    return {"step": pr["step"], "t_over_tref": pr["step"] * run.dt_p / run.t_ref, **pr["agglomerates"].summary(),
            "liquid_spread": liquid_spread(pr["liquid"]) if run.wet else math.nan}


def advance(case, run: Run, impacts_fix: str | None = None, out=None) -> dict:
    """Bring the case to the stop rule's stop or ``run.n_steps``, one output interval at a time.
    Returns {resumed_from, steps, steps_t_end, wall_s, cpu_s, stop, probe} (stop: the rule's
    record; probe: the final state of :func:`probe`); writes ``case/agglomerates.csv``."""
    from ..io import write_csv
    from ..regime.steady import SteadyError
    from .post import read_series

    case = Path(case)
    inp = case_mod.prepare(case, run, impacts_fix)
    last = _resumable_step(case, inp)
    if last == 0:
        for f in (case / "post").glob("impacts.*"):   # a fresh start: no onsets of an earlier run
            f.unlink()
    say = (lambda line: print(line, file=out, flush=True)) if out is not None else (lambda line: None)
    progress = say if out is not None else None
    V, N = run.vtk_steps, run.n_steps
    rule = stop_rule(run)
    pending_t: list = []
    pending_y: list = []
    agg_csv = case / "agglomerates.csv"
    rows = []
    if last and agg_csv.exists():
        old = pd.read_csv(agg_csv)
        rows = old[old.step <= last].to_dict("records")
    done_steps = {int(r["step"]) for r in rows}
    fed, cpu, wall, k, final = -1, 0.0, 0.0, 0, None
    resumed_from = last or None
    while True:
        k += 1
        target = min(k * V, N)
        if target > last:
            res = run_chunked(inp.name, steps=target, cwd=case, restart_every=min(run.restart_steps, V),
                              nprocs=run.nprocs, label=f"cfddem {run.name}", progress=progress)
            if res["steps"] != target:
                raise CfdDemError(f"cfddem {run.name}: the run stopped at step {res['steps']} of {target}")
            cpu, wall, last = cpu + res["cpu_s"], wall + res["wall_s"], target
        raw = read_series(case)
        new = raw[(raw.step > fed) & (raw.step <= target)]
        fed = target
        pending_t += (new.step * run.dt_p / run.t_ref).tolist()
        pending_y += (new.slip / run.v_t).tolist()
        if target not in done_steps or target == N:
            final = probe(case, run)
            if final["step"] != target:
                raise CfdDemError(f"cfddem {run.name}: the restart file is at step {final['step']}, not {target}")
            if target not in done_steps:
                rows.append(agglomerate_row(final, run))
                done_steps.add(target)
                write_csv(agg_csv, pd.DataFrame(rows))
        t_now = target * run.dt_p / run.t_ref
        status = ""
        if rule is not None and pending_t and (t_now >= float(run.steady["min_time"]) or target >= N):
            try:
                d = rule.update(pending_t, pending_y)
            except SteadyError as exc:
                raise CfdDemError(f"cfddem {run.name}: stop rule: {exc}") from None
            pending_t, pending_y = [], []
            e = d.estimate
            if e is not None and math.isfinite(e.halfwidth):
                status = f", slip/v_t {e.mean:.4f} +- {e.halfwidth:.4f} (steady {e.steady})"
            if d.stop:
                say(f"progress cfddem {run.name}: t/t_ref {t_now:.4g} of {N * run.dt_p / run.t_ref:.4g}: "
                    f"stopped ({d.reason}){status}")
                break
        say(f"progress cfddem {run.name}: t/t_ref {t_now:.4g} of {N * run.dt_p / run.t_ref:.4g}, "
            f"CPU {cpu:.1f} s{status}, largest agglomerate {rows[-1]['largest']} of {rows[-1]['particles']}")
        if target >= N:
            break
    if final is None or final["step"] != last:
        final = probe(case, run)
    if rule is not None:
        stop = rule.record()
    else:
        stop = {"stopped": True, "reason": "t_end", "t_stop": last * run.dt_p / run.t_ref, "rule": "off"}
    return {"resumed_from": resumed_from, "steps": last, "steps_t_end": N, "wall_s": wall, "cpu_s": cpu,
            "stop": stop, "probe": final}
