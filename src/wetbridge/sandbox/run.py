"""Running the sandbox: pour and settle, then liquid spreading, each through
:func:`wetbridge.dem.runner.run_chunked` (restart files written atomically, one solver per case
folder, progress lines at least once a minute; a killed run started again resumes).

**Settling.** The pour runs in chunks of ``settle.check_every`` s (one ``run_chunked`` call
each; every call after the first resumes from the restart file of the previous one). After each
chunk the kinetic energy per particle of the last thermo row (``ke``, translational, over the
atoms) is compared with ``ke_threshold`` x m g d of the mean particle; no check before the free-fall
time of the pour layer (the particles start almost at rest). Settled: the pour's restart file is
the bed. ``t_max`` passed: the case is recorded as failed with that reason. A resumed stage replays
the same checks on the log, so it stops at the step an uninterrupted run stopped at; when they
stop before the restart file's step (``ke_threshold`` raised, ``t_max`` lowered), the pour starts
afresh and runs to that step, so the restart file is the bed at the settled step.

A run that starts afresh (another input: any setting, contact.in, the STL or the settled restart,
whose hashes the input carries) first deletes the VTK dumps of the old run in ``post/``.

**Spreading.** From the settled restart (a separate case folder), for ``spread.t_end`` s, in
chunks of ``output_every``; the thermo rows hold the fix's totals (surface liquid, bridge liquid,
bridges, formed, ruptured, lost) at full precision.
"""
from __future__ import annotations

import math
from pathlib import Path

from ..dem import runner
from ..dem.runner import run_chunked
from . import case as case_mod
from .case import SandboxError

#: thermo headers of fix wet/bridge's counters that restart from 0 at a resume
CUMULATIVE = ("wb[4]", "wb[5]", "wb[6]")


def series(case) -> "pd.DataFrame":
    """Thermo rows of the case's log as one series (resumes joined, counters offset)."""
    return runner.thermo_series((Path(case) / "log.liggghts").read_text(), cumulative=CUMULATIVE)


def _afresh(case: Path) -> None:
    """Make the next run_chunked in ``case`` start afresh, and delete the old run's VTK dumps."""
    (case / runner.RUN_STATE).unlink(missing_ok=True)
    for f in (case / "post").glob("*.vtk"):
        f.unlink()


def settle(case, s: dict, stl, out=None) -> dict:
    """Pour and settle in ``case``; returns {status, reason, step, t, ke_per_particle, threshold,
    t_min, cpu_s, wall_s, checks}. status "settled" or "failed"."""
    case = Path(case)
    inp = case_mod.prepare_settle(case, s, stl)
    say = (lambda line: print(line, file=out, flush=True)) if out is not None else (lambda line: None)
    c = case_mod.contact(s)
    dt = c["dt"]
    chunk = case_mod.steps(s, s["settle"]["check_every"])
    n_max = max(chunk, int(math.ceil(float(s["settle"]["t_max"]) / dt / chunk)) * chunk)
    mp = case_mod.mean_particle(s)
    thr = float(s["settle"]["ke_threshold"]) * mp["mass"] * float(s["g"]) * mp["d"]
    t_min = case_mod.geometry(s, case_mod.stl_bounds(stl))["t_fall"]
    last = runner.resumable_step(case, inp)
    if last == 0:
        _afresh(case)
    cpu = wall = 0.0
    checks = []
    k = 0
    while True:
        k += 1
        target = k * chunk
        if target > last:
            res = run_chunked(inp.name, steps=target, cwd=case, restart_every=chunk, nprocs=int(s["nprocs"]),
                              label=f"sandbox {s['name']} settle", progress=say if out is not None else None)
            cpu, wall, last = cpu + res["cpu_s"], wall + res["wall_s"], target
        ser = series(case)
        row = ser[ser.Step == target]
        if row.empty:
            raise SandboxError(f"sandbox {s['name']}: no thermo row at step {target} in {case / 'log.liggghts'}")
        n = float(row.Atoms.iloc[0])
        ke = float(row.KinEng.iloc[0]) / max(n, 1.0)
        t = target * dt
        checks.append({"step": target, "t": t, "atoms": int(n), "ke_per_particle": ke})
        say(f"progress sandbox {s['name']} settle: t {t:.4g} of at most {n_max * dt:.4g} s, {int(n)} particles, "
            f"KE/particle {ke:.3g} J (settled below {thr:.3g} J after t {t_min:.3g} s), CPU {cpu:.1f} s")
        if t >= t_min and ke < thr:
            status, reason = "settled", f"KE per particle {ke:.3g} J < {thr:.3g} J at t = {t:.4g} s"
            break
        if target >= n_max:
            status = "failed"
            reason = (f"not settled by settle.t_max = {s['settle']['t_max']} s: KE per particle {ke:.3g} J, "
                      f"threshold {thr:.3g} J (raise t_max or ke_threshold)")
            break
    if last > target:        # the restart file is beyond the step the checks stop at: rerun to it
        say(f"sandbox {s['name']} settle: the checks stop at step {target}, the restart file is at {last}; "
            "starting afresh")
        _afresh(case)
        return settle(case, s, stl, out=out)
    return {"status": status, "reason": reason, "step": target, "t": target * dt, "ke_per_particle": ke,
            "threshold": thr, "t_min": t_min, "atoms": int(n), "cpu_s": cpu, "wall_s": wall, "dt": dt,
            "checks": checks}


def spread(case, s: dict, stl, settled_restart, wet, start: int, out=None) -> dict:
    """Liquid spreading in ``case`` from the settled restart (at step ``start``: LIGGGHTS keeps
    the step count of a restart) with the film on ``wet`` (ids); returns {start, steps, dt,
    cpu_s, wall_s, resumed_from}, steps counted from ``start``."""
    case = Path(case)
    inp = case_mod.prepare_spread(case, s, stl, settled_restart, wet)
    say = (lambda line: print(line, file=out, flush=True)) if out is not None else (lambda line: None)
    dt = case_mod.contact(s)["dt"]
    every = case_mod.steps(s, s["spread"]["output_every"])
    n = max(every, int(round(float(s["spread"]["t_end"]) / dt / every)) * every)
    last = runner.resumable_step(case, inp)
    if last == 0 or last > start + n:     # another input, or spread.t_end lowered: start afresh
        _afresh(case)
        last = 0
    res = {"cpu_s": 0.0, "wall_s": 0.0}
    if last < start + n:
        res = run_chunked(inp.name, steps=start + n, cwd=case, restart_every=every, nprocs=int(s["nprocs"]),
                          label=f"sandbox {s['name']} spread", progress=say if out is not None else None)
    return {"start": int(start), "steps": n, "dt": dt, "cpu_s": res["cpu_s"], "wall_s": res["wall_s"], "resumed_from": last or None}
