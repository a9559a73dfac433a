"""Run interFoam on a rendered, initialised case with a small monitor (docs/physics.md §2-§3, §5).

The solver writes sampled data every step (function objects) and full fields rarely. While it
runs, :func:`run_case` polls the sampled output and stops the run (``stopAt writeNow`` in
system/controlDict, read because ``runTimeModifiable yes``) when

* a film ruptures: the extractor (wetbridge.dns.extract, read every ``check_every`` s while the
  solver runs) finds a neck thinner than half a cell, or a wall cell runs dry (minimum of
  alpha.water on a sphere wall below ``wall_alpha_dry``; the wall cells of the stair-stepped
  mesh stick out of a thin film, so only a low threshold is safe); data after rupture are
  discarded (thesis 4.2.2);
* the bridge stops growing: |dV_b+/dt+| < ``growth_tol`` over the last ``growth_window`` t+
  (the same extractor);
* the end time is reached (OpenFOAM's own stop).

The solver executable depends on the mesh layout (:func:`wetbridge.dns.solver.interfoam_binary`,
from the registry :mod:`wetbridge.dns.layouts`): stock /usr/bin/interFoam for the Cartesian
mesh, the patched build/openfoam/bin/interFoam for the body-fitted one. Its path and sha256
are recorded in case.json (solver.binary, solver.binary_sha256) and run_status.json. The
function-object tables, time directories and the log are read through :mod:`wetbridge.dns.foam`.

A run that diverges (solver exit code != 0, a floating point exception, NaN), crashes or stops
with a FOAM FATAL error is recorded as ``failed`` with the reason; :func:`run_case` never raises
for solver problems, so that a sweep continues (the Snakemake rule gets its outputs).

An interruption is not a result: interFoam killed from outside (SIGKILL, SIGTERM, ...), a signal
to the driver, its parent (or the snakemake above it) dying, or the wall time limit. The
solver is stopped with its fields written where it still can be, ``run_interrupted.json``
records why, no run_status.json is left, and scripts/dns_run.py exits non-zero: the job fails,
and the same command resumes the case from its last written time (``startFrom latestTime``).
Restart points are written every ``restart_every`` CPU seconds (SIGUSR1, ``writeNowSignal``).
One run per case folder (wetbridge.procs.FolderLock); interFoam dies with its driver.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pandas as pd

from .. import procs
from ..contracts import RUN_FAILED, RUN_INTERRUPTED, RUN_OK, RUN_RUNNING
from ..io import write_json, write_text
from . import foam, layouts
from .case import initialise_case, render_case, render_mesh_case
from .extract import extract_case
from .foam import cpu_seconds
from .sampling import SET_NAME as SAMPLE_DIR
from .solver import SolverUnavailable, foam_env, interfoam_binary, make_mesh, sha256_file

# re-exported for callers outside wetbridge.dns that still import them from here
# (workflow/rules/dns.smk, scripts/dns_verify.py); their home is wetbridge.dns.solver / .foam
from .foam import read_dat, read_probes  # noqa: F401,E402

def wall_alpha_min(case_dir: Path) -> dict:
    """Latest minimum alpha.water on each sphere wall: {patch: (t, value)}."""
    out = {}
    for d in sorted((case_dir / "postProcessing").glob("wbWallAlpha_*")):
        v = foam.last_dat_value(list(d.glob("*/surfaceFieldValue.dat")))
        if v is not None:
            out[d.name.split("_", 1)[1]] = v
    return out


def _log_news(logfile: Path, pos: int):
    """What the solver logged after byte ``pos`` (complete lines only): the new position,
    :func:`alpha_extremes` of it, the last ``Time =`` and the last ``ExecutionTime`` (the
    solver's CPU s in this run) in it (None if none)."""
    try:
        with open(logfile, "rb") as fh:
            fh.seek(pos)
            chunk = fh.read()
    except FileNotFoundError:
        return pos, None, None, None
    end = chunk.rfind(b"\n") + 1
    text = chunk[:end].decode(errors="replace")
    times, cpus = foam.LAST_TIME.findall(text[-20000:]), foam.LAST_CPU.findall(text[-20000:])
    return (pos + end, foam.alpha_extremes(text), (float(times[-1]) if times else None),
            (float(cpus[-1]) if cpus else None))


def _early_dry_wall(case_dir: Path, t_max: float, dry: float):
    """(checked, (patch, t, alpha) or None): the first rows (t <= t_max) of every wall-alpha
    monitor; checked once a row beyond t_max has been written for every patch."""
    files = sorted((case_dir / "postProcessing").glob("wbWallAlpha_*/0/surfaceFieldValue.dat"))
    if not files:
        return False, None
    done = True
    for f in files:
        patch = f.parent.parent.name.split("_", 1)[1]
        past = False
        with open(f, errors="replace") as fh:
            for ln in fh:
                parts = ln.split()
                if not parts or ln.startswith("#"):
                    continue
                try:
                    t, a = float(parts[0]), float(parts[1])
                except (ValueError, IndexError):
                    break
                if t > t_max:
                    past = True
                    break
                if t > 0 and a < dry:
                    return True, (patch, t, a)
        done &= past
    return done, None


def _set_stop(case_dir: Path) -> None:
    cd = case_dir / "system" / "controlDict"
    # atomically (interFoam never reads a half-written dictionary), with a fresh time stamp:
    # the case checks it by time stamp (fileModificationChecking timeStamp), not by inode
    foam.set_entry(cd, "stopAt", "writeNow")
    os.utime(cd)


def _reset_stop(case_dir: Path) -> None:
    foam.set_entry(case_dir / "system" / "controlDict", "stopAt", "endTime")


def time_dirs(case_dir: Path) -> list[float]:
    """The times of the case's time directories, in order (:func:`wetbridge.dns.foam.time_dirs`)."""
    return [t for t, _ in foam.time_dirs(case_dir)]


RESTART_SIGNAL = signal.SIGUSR1  # interFoam writes its fields at the end of the next step (writeNowSignal)
INTERRUPTED_RECORD = "run_interrupted.json"


def _ensure_write_now_signal(case_dir: Path) -> None:
    """``writeNowSignal`` in the case's OptimisationSwitches (cases rendered before it existed get
    it here): without it SIGUSR1 would end interFoam instead of making it write its fields."""
    cd = case_dir / "system" / "controlDict"
    text = cd.read_text()
    if re.search(r"^\s*writeNowSignal\s", text, flags=re.M):
        return
    line = f"    writeNowSignal {int(RESTART_SIGNAL)};  // the run monitor's restart points (SIGUSR1)\n"
    m = re.search(r"^OptimisationSwitches\s*\{\s*\n", text, flags=re.M)
    text = (text[:m.end()] + line + text[m.end():]) if m else (text + "\nOptimisationSwitches\n{\n" + line + "}\n")
    write_text(cd, text)


def _align_writes(case_dir: Path, scene: dict, t_start: float) -> None:
    """Make the end time a write time of this run. interFoam counts ``adjustableRunTime`` write
    times from the time it starts at; a run resumed from a restart point off the rendered grid
    (a signal write, a stop) would otherwise not write its end, and extending t_end or rerunning
    the case would repeat its last part. The interval becomes (t_end - t_start) / n, n the
    smallest count not coarser than the scene's write_interval (0: the whole run)."""
    t_ref, t_end = scene["solver"]["t_ref"], scene["solver"]["endTime"]
    span = t_end - t_start
    if span <= 0:
        return
    wi = float(scene.get("write_interval") or 0.0) * t_ref or t_end
    n = max(1, math.ceil(span / wi - 1e-9))
    foam.set_entry(case_dir / "system" / "controlDict", "writeInterval", repr(span / n), count=1)


FOAM_FOOTER = b"// ************************************************************************* //"


def _lines(path: Path) -> int:
    with open(path, "rb") as fh:
        return sum(1 for _ in fh)


def _restart_problem(case_dir: Path, name: str, t: float, sample_every: float) -> str | None:
    """Why time directory ``name`` cannot be a restart point, or None.

    A process killed while writing leaves a field without its closing line (or none at all); a
    process killed after writing the fields of a sampled time but before sampling it (interFoam
    samples at the start of the next step, and never at the time it starts from) leaves a hole in
    the series: that time is no restart point either (the run goes back to the one before)."""
    d = case_dir / name
    # the fields of 0/ and uniform/time must be there; every file written there must be complete,
    # the old-time and flux fields a restart reads as well (U_0, phi_0, alphaPhi0.water, ...)
    need = ["uniform/time"] + [p.name for p in (case_dir / "0").iterdir() if p.is_file()]
    written = [str(p.relative_to(d)) for sub in (d, d / "uniform") if sub.is_dir() for p in sub.iterdir() if p.is_file()]
    for f in need + sorted(set(written) - set(need)):
        try:
            with open(d / f, "rb") as fh:
                fh.seek(max(0, fh.seek(0, os.SEEK_END) - 200))
                if FOAM_FOOTER not in fh.read():
                    return f"{f} incomplete"
        except FileNotFoundError:
            return f"{f} missing"
    root = case_dir / "postProcessing" / SAMPLE_DIR
    if sample_every <= 0 or not root.is_dir():
        return None
    k = t / sample_every
    if abs(k - round(k)) > 1e-6 * max(1.0, k):
        return None  # not a sampled time
    sampled = dict(foam.time_dirs(root))
    tol = 1e-6 * sample_every
    before = [u for u in sampled if t - 1.5 * sample_every < u < t - tol]
    if not before:
        return None  # not a point of this series (e.g. a run of another scene): leave it to the solver
    here = [p for u, p in sampled.items() if abs(u - t) <= tol]
    if not here:
        return "its sample is missing"
    ref = sampled[max(before)]
    for f in ref.iterdir():
        if not (here[0] / f.name).is_file() or _lines(here[0] / f.name) != _lines(f):
            return f"its sample {f.name} is incomplete"
    return None


def _restart_point(case_dir: Path, scene: dict) -> float | None:
    """The latest time directory > 0 usable as a restart point (None: start from 0/); later,
    unusable ones (a run killed while writing them) are removed, so that interFoam's
    ``startFrom latestTime`` takes the usable one."""
    t_ref = scene["solver"]["t_ref"]
    every = float(scene.get("sample_interval") or 0.0) * t_ref
    for t, name in ((t, p.name) for t, p in reversed(foam.time_dirs(case_dir))):
        if t <= 0:
            return None
        why = _restart_problem(case_dir, name, t, every)
        if why is None:
            return t
        print(f"{scene.get('name')}: time {name} is no restart point ({why}); removed", flush=True)
        shutil.rmtree(case_dir / name)
    return None


def _stop_and_wait(proc, case_dir: Path, grace: float) -> None:
    """Ask interFoam to write its fields and stop (stopAt writeNow); kill it after ``grace`` s."""
    try:
        _set_stop(case_dir)
        t = time.time()
        while proc.poll() is None and time.time() - t < grace:
            time.sleep(0.2)
            if time.time() - t > 2.0 and int(time.time() - t) % 3 == 0:  # missed while starting: repeat
                _set_stop(case_dir)
    finally:
        if proc.poll() is None:
            procs.kill_group(proc)
        proc.wait()


def run_case(case_dir: str | Path, wall_alpha_dry: float = 0.05, growth_tol: float = 0.0,
             growth_window: float = 5.0, wall_limit: float | None = None, poll: float = 1.0,
             check_every: float = 5.0, solver: str | Path | None = None, u_blowup: float = 1.0e3,
             alpha_bound_tol: float = 0.5, restart_every: float = 300.0, progress_every: float = 60.0,
             stop_grace: float = 30.0, cpu_budget: float = 0.0) -> dict:
    """Run interFoam in ``case_dir`` under the monitor; writes and returns run_status.json.

    A wall alpha below -0.5, a max |U| above ``u_blowup`` (dimensionless velocities are
    O(0.1)) or alpha.water anywhere outside [-alpha_bound_tol, 1 + alpha_bound_tol] (the
    ``Min(alpha.water)`` / ``Max(alpha.water)`` the solver logs every step; MULES keeps them
    within ~1e-6 of [0, 1] in a healthy run) stops the run as diverged. ``solver`` overrides the executable chosen by :func:`interfoam_binary` (tests only: e.g. the
    stock interFoam on a body-fitted mesh, to show the defect).

    Restart points: every ``restart_every`` CPU seconds of the solver (its ExecutionTime; 0: none) the monitor makes
    interFoam write its fields (SIGUSR1, ``writeNowSignal``); ``purgeWrite`` keeps the last two
    written times (the extractor reads the sampled data in postProcessing/, not the fields).
    A progress line (case, t+ of t_end, CPU s, time left) goes to stdout every
    ``progress_every`` s.

    Interruptions are not results: a signal from outside to the solver (SIGKILL, SIGTERM, ...),
    SIGTERM/SIGHUP/SIGINT to this process, the death of its parent or of the snakemake above it,
    or ``wall_limit`` (wall seconds of this job: its run time depends on the machine's load)
    stop the solver (with ``stopAt writeNow`` when it
    still runs, killed after ``stop_grace`` s) and return status ``interrupted``: no
    run_status.json (an old one is removed), run_interrupted.json instead; the next run resumes
    from the last written fields. Deterministic failures (divergence, a FOAM FATAL error, a crash
    by SIGSEGV/SIGFPE/SIGABRT) are recorded as ``failed`` in run_status.json, and so is a case
    whose solver CPU seconds over all its runs (the log's ExecutionTime per segment plus this run)
    exceed ``cpu_budget`` (0: no budget): a property of the case, not of the moment it ran.

    The folder belongs to one run at a time: a live owner (.wetbridge.lock) raises
    :class:`wetbridge.procs.FolderBusy` naming its PID. interFoam runs in its own process group
    and dies with this process (PR_SET_PDEATHSIG).
    """
    case_dir = Path(case_dir)
    with procs.FolderLock(case_dir, what="interFoam run (wetbridge.dns.run)") as lock:
        return _run_locked(case_dir, lock, wall_alpha_dry=wall_alpha_dry, growth_tol=growth_tol,
                           growth_window=growth_window, wall_limit=wall_limit, poll=poll, check_every=check_every,
                           solver=solver, u_blowup=u_blowup, alpha_bound_tol=alpha_bound_tol,
                           restart_every=restart_every, progress_every=progress_every, stop_grace=stop_grace,
                           cpu_budget=cpu_budget)


def _run_locked(case_dir: Path, lock, *, wall_alpha_dry, growth_tol, growth_window, wall_limit, poll, check_every,
                solver, u_blowup, alpha_bound_tol, restart_every, progress_every, stop_grace, cpu_budget) -> dict:
    scene = json.loads((case_dir / "case.json").read_text())
    t_ref = scene["solver"]["t_ref"]
    t_end = scene["solver"]["endTime"]
    resumed_from = _restart_point(case_dir, scene)
    _reset_stop(case_dir)
    _ensure_write_now_signal(case_dir)
    _align_writes(case_dir, scene, resumed_from or 0.0)
    status = {"case": scene.get("name"), "status": RUN_RUNNING, "reason": "", "resumed_from_t_plus":
              (resumed_from / t_ref if resumed_from else None), "stop": None}
    try:
        binary = Path(solver) if solver else interfoam_binary(layouts.of(scene).name)
    except SolverUnavailable as exc:
        return failed_status(case_dir, str(exc))
    status["solver_binary"], status["solver_binary_sha256"] = str(binary), sha256_file(binary)
    rec = scene["solver"].get("binary_sha256")
    if rec and rec != status["solver_binary_sha256"]:
        status["solver_binary_note"] = f"binary changed since rendering (case.json sha256 {rec[:12]}...)"
    t0 = time.time()
    logfile = case_dir / "log.interFoam"
    offset = logfile.stat().st_size if logfile.exists() else 0
    cpu_before = cpu_seconds(logfile.read_text(errors="replace")) if offset else 0.0
    cpu_before = 0.0 if math.isnan(cpu_before) else cpu_before
    guard = procs.Guard(wall_limit)
    log = open(logfile, "a")
    proc = procs.spawn([str(binary)], cwd=case_dir, env=foam_env(), stdout=log, stderr=subprocess.STDOUT)
    lock.add(proc.pid, role="interFoam")
    last_check = time.time()
    # a wall dry within the first 5 steps was dry in the initial field (a rupture takes t+ ~ 10)
    t_init_check = 5.0 * float(scene["solver"].get("deltaT", 0.0))
    init_checked = t_init_check <= 0
    df = None  # the monitor's bridge series so far: each check extracts only the new samples
    stop_set_at = 0.0
    log_pos = offset
    stop = None
    t_now = resumed_from or 0.0
    progress = procs.Progress(status["case"] or case_dir.name, "t+", t_end / t_ref, start=t_now / t_ref,
                              every=progress_every)
    cpu_at_restart = cpu = 0.0

    try:
        with procs.interruptible():
            while proc.poll() is None:
                time.sleep(poll)
                guard.check()  # a dead parent / snakemake, the wall limit
                log_pos, bounds, t_log, cpu_log = _log_news(logfile, log_pos)
                t_now = t_log if t_log is not None else t_now
                cpu = cpu_log if cpu_log is not None else cpu  # ExecutionTime: as the earlier runs are counted
                if cpu_budget and cpu_before + cpu > cpu_budget and stop is None:
                    stop = (RUN_FAILED, f"CPU budget {cpu_budget:.0f} s exceeded ({cpu_before + cpu:.0f} CPU s over "
                                      f"all runs of the case, at t+ = {t_now / t_ref:.4g})")
                    _stop_and_wait(proc, case_dir, stop_grace)
                    break
                if restart_every and cpu - cpu_at_restart >= restart_every and stop is None:
                    cpu_at_restart = cpu
                    with contextlib.suppress(ProcessLookupError):
                        os.kill(proc.pid, RESTART_SIGNAL)
                if stop is not None:
                    # a change made while the solver was still starting may be missed: repeat it
                    if stop[0] == RUN_OK and time.time() - stop_set_at > 2.0:
                        _set_stop(case_dir)
                        stop_set_at = time.time()
                    continue
                # blow-up: unbounded alpha on a wall or velocities far beyond any capillary scale
                bad = [f"alpha.water {a:.3g} on {p} at t+ = {t / t_ref:.4g}" for p, (t, a) in wall_alpha_min(case_dir).items()
                       if not (a > -0.5)]
                um = foam.last_dat_value(list((case_dir / "postProcessing").glob("wbUmax/*/fieldMinMax.dat")), column=4)
                if um is not None and not (um[1] < u_blowup):
                    bad.append(f"max |U| {um[1]:.3g} at t+ = {um[0] / t_ref:.4g}")
                progress.maybe(t_now / t_ref, cpu_before + cpu)
                if bounds and not (-alpha_bound_tol <= bounds[1] and bounds[2] <= 1.0 + alpha_bound_tol):
                    bad.append(f"alpha.water out of bounds [{bounds[1]:.3g}, {bounds[2]:.3g}] at t+ = {bounds[0] / t_ref:.4g}")
                if bad:
                    procs.kill_group(proc)
                    proc.wait()
                    stop = (RUN_FAILED, "interFoam diverged (" + "; ".join(bad) + ")")
                    break
                # a wall dry within the first steps was dry in the initial field: a fault, not a rupture
                if not init_checked and resumed_from is None:
                    init_checked, dry0 = _early_dry_wall(case_dir, t_init_check, wall_alpha_dry)
                    if dry0:
                        patch, t, a = dry0
                        procs.kill_group(proc)
                        proc.wait()
                        stop = (RUN_FAILED, f"initial field: dry wall on {patch} within the first steps "
                                          f"(t+ = {t / t_ref:.4g}, min alpha {a:.3g}); not a rupture")
                        break
                # a dry wall cell anywhere (robust on stair-stepped walls only for a low threshold)
                for patch, (t, a) in wall_alpha_min(case_dir).items():
                    if a < wall_alpha_dry and t > 0:
                        stop = (RUN_OK, f"film rupture on {patch} at t+ = {t / t_ref:.4g} (dry wall, min alpha {a:.3g})")
                        status["stop"] = "rupture"
                        status["rupture_t_plus"] = t / t_ref
                        _set_stop(case_dir)
                        stop_set_at = time.time()
                        break
                # the extractor's neck thickness (rupture) and the bridge growth, every check_every s
                if stop is None and time.time() - last_check > check_every:
                    last_check = time.time()
                    after = float(df["t_plus"].iloc[-1]) if df is not None else None
                    try:
                        new, det = extract_case(case_dir, return_details=True, after_t_plus=after)
                    except Exception:  # partial output: try again later
                        continue
                    if len(new):
                        df = new if df is None else pd.concat([df, new], ignore_index=True)
                    if df is None:
                        continue
                    if det.get("rupture_time_plus") is not None:
                        tr = det["rupture_time_plus"]
                        stop = (RUN_OK, f"film rupture on particle {det.get('ruptured_particle')} at t+ = {tr:.4g}")
                        status.update(stop="rupture", rupture_t_plus=tr)
                        _set_stop(case_dir)
                        stop_set_at = time.time()
                    elif growth_tol > 0 and len(df) > 3 and df["t_plus"].iloc[-1] > growth_window:
                        late = df[df["t_plus"] >= df["t_plus"].iloc[-1] - growth_window]
                        rate = (late["V_b_plus"].iloc[-1] - late["V_b_plus"].iloc[0]) / (
                            late["t_plus"].iloc[-1] - late["t_plus"].iloc[0])
                        if abs(rate) < growth_tol:
                            stop = (RUN_OK, f"bridge growth {rate:.3g} < {growth_tol} per t+")
                            status["stop"] = "growth"
                            status["growth_stop_t_plus"] = float(df["t_plus"].iloc[-1])
                            _set_stop(case_dir)
                            stop_set_at = time.time()
    except procs.Interrupted as exc:
        stop = (RUN_INTERRUPTED, exc.reason)
        print(f"{status['case']}: {exc.reason}; stopping interFoam (PID {proc.pid}) with its fields written",
              flush=True)
        _stop_and_wait(proc, case_dir, stop_grace)
    finally:
        if proc.poll() is None:
            procs.kill_group(proc)
            proc.wait()
        log.close()
        _reset_stop(case_dir)
    rc = proc.returncode
    with open(logfile, "rb") as fh:  # this run's part of the (appended) log
        fh.seek(offset)
        tail = fh.read().decode(errors="replace")[-20000:]
    # the monitor's own restart signal can reach interFoam while it exits after its last step (its
    # writeNowSignal handler is gone then, so the signal ends it): a run that printed its final
    # "End" line has finished (seen in tests/test_resume.py: killed by SIGUSR1 after "End")
    if rc == -int(RESTART_SIGNAL) and re.search(r"^End\s*$", tail[-500:], flags=re.M):
        rc = 0
    times = time_dirs(case_dir)
    t_last = max(times) if times else 0.0
    status["wall_time_s"] = time.time() - t0
    # interFoam CPU seconds over all runs of the case (its ExecutionTime), and per simulated t+
    status["cpu_s"] = cpu_before + cpu
    status["t_last_written_plus"] = t_last / t_ref
    m = re.findall(r"^Time = ([\d.eE+-]+)", tail, flags=re.M)
    status["t_reached_plus"] = float(m[-1]) / t_ref if m else max(t_now / t_ref, 0.0)
    status["cpu_s_per_t_plus"] = status["cpu_s"] / status["t_reached_plus"] if status["t_reached_plus"] > 0 else None
    where = f"at t+ = {status['t_reached_plus']:.4g}, fields written at t+ = {status['t_last_written_plus']:.4g}"
    if stop and stop[0] == RUN_INTERRUPTED:
        status.update(status=RUN_INTERRUPTED, reason=f"{stop[1]} ({where}); run again to resume")
    elif stop and stop[0] == RUN_FAILED:
        status.update(status=RUN_FAILED, reason=stop[1])
    elif procs.is_interruption(rc) and "sigFpe::sigHandler" not in tail:
        status.update(status=RUN_INTERRUPTED, reason=f"interFoam stopped by {procs.signal_name(rc)} ({where}; killed "
                      "from outside: not a divergence); run again to resume")
    elif rc is not None and rc < 0 and "sigFpe::sigHandler" not in tail:
        status.update(status=RUN_FAILED, reason=f"interFoam crashed ({procs.signal_name(rc)}) at t+ = {status['t_reached_plus']:.4g}")
    elif rc != 0 and "FOAM FATAL" in tail and "sigFpe::sigHandler" not in tail:
        # an input/setup error (e.g. a field file of another mesh), not a blow-up of the solution
        fatal = tail[tail.rindex("FOAM FATAL"):].splitlines()
        msg = " ".join(x.strip() for x in fatal[1:4] if x.strip())[:300]
        status.update(status=RUN_FAILED, reason=f"interFoam error at t+ = {status['t_reached_plus']:.4g}: {msg}")
    elif rc != 0 or "sigFpe::sigHandler" in tail or re.search(r"^Courant Number mean: nan", tail, flags=re.M | re.I):
        why = "floating point exception" if "sigFpe::sigHandler" in tail else f"exit code {rc}"
        cou = re.findall(r"^Courant Number mean: \S+ max: (\S+)", tail, flags=re.M)
        status.update(status=RUN_FAILED, reason=f"interFoam diverged ({why}) at t+ = {status['t_reached_plus']:.4g}"
                      + (f", last max Courant {cou[-1]}" if cou else ""))
    else:
        status["status"] = RUN_OK
        status["reason"] = stop[1] if stop else "end time reached"
        if not stop:
            status["stop"] = "end"
    if status["status"] == RUN_INTERRUPTED:
        with contextlib.suppress(FileNotFoundError):
            (case_dir / "run_status.json").unlink()
        write_json(case_dir / INTERRUPTED_RECORD, status)
        print(f"{status['case']}: interrupted: {status['reason']}", flush=True)
        return status
    with contextlib.suppress(FileNotFoundError):
        (case_dir / INTERRUPTED_RECORD).unlink()
    write_json(case_dir / "run_status.json", status)
    return status


def failed_status(case_dir: str | Path, reason: str) -> dict:
    st = {"case": Path(case_dir).name, "status": RUN_FAILED, "reason": reason}
    write_json(Path(case_dir) / "run_status.json", st)
    return st


def run_scene(scene, root: str | Path, **run_kw) -> tuple[Path, dict, dict]:
    """Render, mesh, initialise and run ``scene`` below ``root`` (for scripts and benchmarks).

    Returns (case_dir, init report, run status).
    """
    root = Path(root)
    mesh = root / "meshes" / scene.mesh_key()
    if not (mesh / "constant" / "polyMesh" / "owner").exists():
        render_mesh_case(scene, mesh)
        make_mesh(mesh)
    case = root / scene.name
    if case.exists():
        shutil.rmtree(case)
    render_case(scene, case)
    init = initialise_case(scene, case, mesh)
    return case, init, run_case(case, **run_kw)
