"""Running a CFD-DEM case: chunks of DEM steps, restart files, progress, resume.

Serial runs go through the ctypes :class:`wetbridge.dem.runner.Liggghts` (one LIGGGHTS in this
process, ``run n pre no post no`` per chunk); a run with ``nprocs > 1`` runs each chunk as one
``mpirun -np N build/wetbridge-liggghts`` process that reads the last restart file. After a chunk
the state goes to ``restart/restart.<step>`` (written to a temporary name, then renamed, so that
a restart file is complete or absent) when ``restart_every_s`` wall seconds have passed since the
last one, and always at the end. A killed run started again resumes from its newest restart file.
A progress line (run, step, t/t_end, CPU s, time left) is printed after every chunk; chunks are
sized from the measured speed to take about ``CHUNK_TARGET_S`` seconds (MPI: the driver's log is
read for progress while a chunk runs).
"""
from __future__ import annotations

import contextlib
import fcntl
import os
import re
import subprocess
import sys
import time
from pathlib import Path

from ..dem.runner import DemError, Liggghts
from . import case as case_mod
from .scene import CfdDemError, Run

CHUNK_TARGET_S = 20.0
PROGRESS_EVERY_S = 30.0
_RESTART = re.compile(r"^restart\.(\d+)$")


def restart_steps(case) -> list[int]:
    """Steps of the complete restart files of a case, ascending."""
    d = Path(case) / "restart"
    if not d.is_dir():
        return []
    return sorted(int(m.group(1)) for p in d.iterdir() if (m := _RESTART.match(p.name)))


@contextlib.contextmanager
def case_lock(case):
    """One solver per case folder: an exclusive lock on ``<case>/.lock`` (a second run of the same
    case stops with a message instead of writing into the same files)."""
    path = Path(case) / ".lock"
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise CfdDemError(f"cfddem: {case} is being run by another process (lock {path})") from None
        fh.write(f"{os.getpid()}\n")
        fh.flush()
        yield


@contextlib.contextmanager
def _chdir(path):
    old = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


class Progress:
    def __init__(self, run: Run, start_step: int, out=None):
        self.run, self.start_step, self.out = run, start_step, out or sys.stdout
        self.t0, self.cpu0 = time.perf_counter(), time.process_time()
        self.last = -1e9

    def __call__(self, step: int, force: bool = False, cpu: float | None = None):
        now = time.perf_counter()
        if not force and now - self.last < PROGRESS_EVERY_S * 0.5:
            return
        self.last = now
        n = self.run.n_steps
        done = step - self.start_step
        wall = now - self.t0
        left = wall / done * (n - step) if done > 0 else float("nan")
        cpu = time.process_time() - self.cpu0 if cpu is None else cpu
        print(f"cfddem {self.run.name}: step {step}/{n}, t/t_end {step / n:.4f} (t/t_ref {step * self.run.dt_p / self.run.t_ref:.4g}), "
              f"CPU {cpu:.1f} s, wall {wall:.1f} s, time left {left:.0f} s", file=self.out, flush=True)


def _publish_restart(case: Path, step: int, keep: int = 2) -> None:
    tmp = case / "restart" / ".tmp.restart"
    os.replace(tmp, case / "restart" / f"restart.{step}")
    for old in restart_steps(case)[:-keep]:
        with contextlib.suppress(FileNotFoundError):
            (case / "restart" / f"restart.{old}").unlink()


def _chunk(run: Run, sec_per_step: float | None, remaining: int, target: float) -> int:
    k = int(run.couple_every)
    if sec_per_step is None:
        n = 10 * k
    else:
        n = int(target / max(sec_per_step, 1e-12) / k) * k
    return max(k, min(remaining, n))


def _serial(case: Path, run: Run, start: int, inp: Path, progress: Progress) -> None:
    with _chdir(case), Liggghts(log=f"log.{start}.liggghts") as lmp:
        lmp.file(inp.name)
        step, first, sps = start, True, None
        last_restart = time.perf_counter()
        while step < run.n_steps:
            n = _chunk(run, sps, run.n_steps - step, min(CHUNK_TARGET_S, run.restart_every_s))
            t0 = time.perf_counter()
            # a full setup (pre yes) after a write_restart: `run pre no` after write_restart in a run
            # resumed from a restart file stops fix wet/bridge ("bridge count and entries disagree")
            lmp.command(f"run {n}" if first else f"run {n} pre no post no")
            dt = time.perf_counter() - t0
            # the first chunk includes the setup: it does not set the speed alone
            sps = dt / n if sps is None else 0.5 * (sps + dt / n)
            first = False
            step += n
            if step >= run.n_steps or time.perf_counter() - last_restart >= run.restart_every_s:
                lmp.command("write_restart restart/.tmp.restart")
                _publish_restart(case, step)
                last_restart = time.perf_counter()
                first = True
            progress(step, force=step >= run.n_steps)


def _log_step(log: Path) -> int | None:
    """Last thermo step in a LIGGGHTS log (None if none yet)."""
    try:
        text = log.read_text(errors="replace")
    except FileNotFoundError:
        return None
    for line in reversed(text.splitlines()[-200:]):
        parts = line.split()
        if len(parts) == 4 and parts[0].isdigit() and parts[1].isdigit():
            return int(parts[0])
    return None


def _mpi(case: Path, run: Run, start: int, progress: Progress, impacts_fix: str | None) -> None:
    from ..dem.runner import DRIVER, _require_extension

    _require_extension()
    step, sps = start, None
    cpu = 0.0
    while step < run.n_steps:
        inp = case_mod.render_input(case, run, step if step else None, impacts_fix)
        n = _chunk(run, sps, run.n_steps - step, max(CHUNK_TARGET_S, min(run.restart_every_s, 600.0)))
        chunk = case / "in.chunk"
        chunk.write_text(inp.read_text() + f"run {n}\nwrite_restart restart/.tmp.restart\n")
        log = case / f"log.{step}.liggghts"
        cmd = ["mpirun", "--oversubscribe", "-np", str(run.nprocs), str(DRIVER), "-in", chunk.name, "-log", log.name]
        env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
        t0 = time.perf_counter()
        with open(case / "driver.out", "w") as out:
            proc = subprocess.Popen(cmd, cwd=case, stdout=out, stderr=subprocess.STDOUT, env=env)
            try:
                while proc.poll() is None:
                    time.sleep(2.0)
                    s = _log_step(log)
                    if s is not None:
                        progress(s, cpu=cpu + run.nprocs * (time.perf_counter() - t0))
            except BaseException:
                proc.kill()
                proc.wait()
                raise
        dt = time.perf_counter() - t0
        text = (case / "driver.out").read_text(errors="replace")
        if proc.returncode != 0 or "ERROR" in text:
            tail = "\n".join(text.splitlines()[-15:])
            raise DemError(f"cfddem {run.name}: LIGGGHTS failed in the chunk from step {step}:\n{tail}")
        cpu += run.nprocs * dt
        sps = dt / n
        step += n
        _publish_restart(case, step)
        progress(step, force=True, cpu=cpu)


def advance(case, run: Run, impacts_fix: str | None = None, out=None) -> dict:
    """Bring the case to ``run.n_steps``: start from data.lmp or resume from the newest restart.
    Returns {start_step, steps_done, wall_s, cpu_s}."""
    case = Path(case).resolve()   # the serial run works inside the case folder
    with case_lock(case):
        inp = case_mod.prepare(case, run, impacts_fix)
        done = restart_steps(case)
        start = done[-1] if done else 0
        if start > run.n_steps:
            raise CfdDemError(f"cfddem {run.name}: the case is at step {start}, beyond t_end ({run.n_steps} steps); "
                              "raise t_end or remove the case folder")
        t0, c0 = time.perf_counter(), time.process_time()
        progress = Progress(run, start, out)
        if start:
            print(f"cfddem {run.name}: resuming from restart/restart.{start} (t/t_ref "
                  f"{start * run.dt_p / run.t_ref:.4g})", file=progress.out, flush=True)
        if start < run.n_steps:
            if run.nprocs > 1:
                _mpi(case, run, start, progress, impacts_fix)
            else:
                inp = case_mod.render_input(case, run, start or None, impacts_fix) if start else inp
                _serial(case, run, start, inp, progress)
        return {"start_step": start, "steps_done": run.n_steps - start, "wall_s": time.perf_counter() - t0,
                "cpu_s": time.process_time() - c0 if run.nprocs == 1 else None}
