"""LIGGGHTS as a library with ``fix wet/bridge`` registered (ctypes), and the MPI driver.

:class:`Liggghts` opens Debian's ``libliggghts.so`` with ``lammps_open_no_mpi``, registers
the fix through ``wetbridge_register`` of ``build/libwetbridge_liggghts.so`` and exposes the
per-atom arrays as numpy views (no copies): positions, velocities, forces, radii, ids and
the fix's surface liquid (writable, to scatter an initial liquid distribution) and its
per-atom output (surface liquid, bridge liquid, bridges). This is the path a CFD-DEM
coupling uses to exchange per-atom arrays with a gas solver.

:func:`run_driver` runs an input script with the ``build/wetbridge-liggghts`` executable,
optionally under ``mpirun -np N``; :func:`run_chunked` runs a long one in chunks with atomic
restart files, progress lines and resume (the API the bed and CFD-DEM runs use).
"""
from __future__ import annotations

import contextlib
import ctypes
import hashlib
import json
import locale
import math
import os
import re
import shlex
import shutil
import subprocess
import threading
import time
from pathlib import Path

import numpy as np

from .. import procs
from ..procs import FolderBusy  # noqa: F401  (raised by run_driver / run_chunked)
from ..templating import REPO

BUILD = Path(os.environ.get("WETBRIDGE_BUILD", REPO / "build"))
LIBRARY = BUILD / "libwetbridge_liggghts.so"
DRIVER = BUILD / "wetbridge-liggghts"


class DemError(ValueError):
    """A DEM setting or run problem (names the quantity and what is allowed)."""


class ExtensionMissing(DemError):
    pass


def extension_available() -> bool:
    return LIBRARY.exists() and DRIVER.exists()


def _require_extension():
    if not extension_available():
        raise ExtensionMissing(
            f"the LIGGGHTS extension is not built ({LIBRARY} / {DRIVER} missing); run `bash workflow/install.sh native`"
        )


_LIBS = {}


def _libs():
    if not _LIBS:
        _require_extension()
        mode = ctypes.RTLD_GLOBAL
        _LIBS["mpi"] = ctypes.CDLL("libmpi.so.40", mode=mode)
        lmp = ctypes.CDLL("libliggghts.so.3", mode=mode)
        wb = ctypes.CDLL(str(LIBRARY), mode=mode)
        vp, cp, ip, dp = ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.POINTER(ctypes.c_double)
        lmp.lammps_open_no_mpi.argtypes = [ip, ctypes.POINTER(cp), ctypes.POINTER(vp)]
        lmp.lammps_close.argtypes = [vp]
        lmp.lammps_command.argtypes = [vp, cp]
        lmp.lammps_command.restype = cp
        lmp.lammps_file.argtypes = [vp, cp]
        lmp.lammps_extract_global.argtypes = [vp, cp]
        lmp.lammps_extract_global.restype = vp
        lmp.lammps_extract_atom.argtypes = [vp, cp]
        lmp.lammps_extract_atom.restype = vp
        lmp.lammps_extract_fix.argtypes = [vp, cp, ip, ip, ip, ip]
        lmp.lammps_extract_fix.restype = vp
        lmp.lammps_get_natoms.argtypes = [vp]
        lmp.lammps_get_natoms.restype = ip
        wb.wetbridge_register.argtypes = [vp]
        wb.wetbridge_liquid.argtypes = [vp, cp]
        wb.wetbridge_liquid.restype = dp
        wb.wetbridge_totals.argtypes = [vp, cp, dp]
        wb.wetbridge_totals.restype = ip
        d = ctypes.c_double
        for name, nargs in (("rupture_distance", 2), ("mikami", 5), ("pitois", 6), ("shi_mccarthy", 4)):
            f = getattr(wb, f"wetbridge_k_{name}")
            f.argtypes = [d] * nargs
            f.restype = d
        wb.wetbridge_k_filling_step.argtypes = [d] * 8 + [dp]
        wb.wetbridge_k_stage1.argtypes = [dp, d, d, d]
        wb.wetbridge_k_stage1.restype = d
        wb.wetbridge_k_mobilities.argtypes = [dp, d, d, d, d, dp]
        _LIBS["lmp"], _LIBS["wb"] = lmp, wb
    return _LIBS["lmp"], _LIBS["wb"]


class Liggghts:
    """One LIGGGHTS instance in this process (serial) with fix wet/bridge available.

    >>> with Liggghts(log="log.liggghts") as lmp:
    ...     lmp.file("in.binary"); x = lmp.atom_array("x")
    """

    def __init__(self, log: str | os.PathLike | None = None, screen: bool = False, args=()):
        lib, wb = _libs()
        self._lib, self._wb = lib, wb
        argv = ["liggghts", "-log", str(log) if log else "none"]
        if not screen:
            argv += ["-screen", "none"]
        argv += list(args)
        arr = (ctypes.c_char_p * len(argv))(*[a.encode() for a in argv])
        self.ptr = ctypes.c_void_p()
        ctype = locale.setlocale(locale.LC_CTYPE)
        lib.lammps_open_no_mpi(len(argv), arr, ctypes.byref(self.ptr))
        # LIGGGHTS resets the C locale; Python's default text encoding follows LC_CTYPE
        locale.setlocale(locale.LC_CTYPE, ctype)
        wb.wetbridge_register(self.ptr)

    # -- commands (LIGGGHTS/MPI may reset the C locale; Python's default text encoding follows
    #    LC_CTYPE, so it is restored after every call)
    def command(self, line: str) -> None:
        ctype = locale.setlocale(locale.LC_CTYPE)
        try:
            for ln in line.splitlines():
                if ln.strip():
                    self._lib.lammps_command(self.ptr, ln.encode())
        finally:
            locale.setlocale(locale.LC_CTYPE, ctype)

    def commands(self, lines) -> None:
        for ln in lines:
            self.command(ln)

    def file(self, path) -> None:
        ctype = locale.setlocale(locale.LC_CTYPE)
        try:
            self._lib.lammps_file(self.ptr, str(path).encode())
        finally:
            locale.setlocale(locale.LC_CTYPE, ctype)

    def close(self) -> None:
        if self.ptr:
            self._lib.lammps_close(self.ptr)
            self.ptr = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- data access (numpy views of the owned atoms; valid until the next run/reneighbour)
    @property
    def nlocal(self) -> int:
        p = self._lib.lammps_extract_global(self.ptr, b"nlocal")
        return ctypes.cast(p, ctypes.POINTER(ctypes.c_int))[0]

    @property
    def natoms(self) -> int:
        return self._lib.lammps_get_natoms(self.ptr)

    @property
    def dt(self) -> float:
        p = self._lib.lammps_extract_global(self.ptr, b"dt")
        return ctypes.cast(p, ctypes.POINTER(ctypes.c_double))[0]

    def atom_array(self, name: str) -> np.ndarray:
        """Per-atom quantity of LIGGGHTS: 'x', 'v', 'f', 'omega' (n x 3), 'radius', 'rmass' (n),
        'id', 'type', 'mask' (int, n). Writable view: assigning scatters into LIGGGHTS."""
        n = self.nlocal
        p = self._lib.lammps_extract_atom(self.ptr, name.encode())
        if not p:
            raise DemError(f"atom quantity {name!r} not available")
        if name in ("id", "type", "mask"):
            return np.ctypeslib.as_array(ctypes.cast(p, ctypes.POINTER(ctypes.c_int)), shape=(n,))
        if name in ("radius", "rmass", "density"):
            return np.ctypeslib.as_array(ctypes.cast(p, ctypes.POINTER(ctypes.c_double)), shape=(n,))
        rows = ctypes.cast(p, ctypes.POINTER(ctypes.POINTER(ctypes.c_double)))
        if n == 0:
            return np.zeros((0, 3))
        return np.ctypeslib.as_array(rows[0], shape=(n, 3))

    def liquid(self, fix_id: str = "wb") -> np.ndarray:
        """Writable view of the surface liquid (volume) of each owned atom of fix wet/bridge."""
        p = self._wb.wetbridge_liquid(self.ptr, fix_id.encode())
        if not p:
            raise DemError(f"no fix wet/bridge with id {fix_id!r}")
        return np.ctypeslib.as_array(p, shape=(self.nlocal,))

    def fix_peratom(self, fix_id: str = "wb") -> np.ndarray:
        """Copy of the fix's per-atom array: columns surface liquid, bridge liquid, bridges."""
        p = self._lib.lammps_extract_fix(self.ptr, fix_id.encode(), 1, 2, 0, 0)
        if not p:
            raise DemError(f"fix {fix_id!r} has no per-atom array")
        rows = ctypes.cast(p, ctypes.POINTER(ctypes.POINTER(ctypes.c_double)))
        n = self.nlocal
        return np.ctypeslib.as_array(rows[0], shape=(n, 3)).copy() if n else np.zeros((0, 3))

    def totals(self, fix_id: str = "wb") -> dict:
        """Global totals of fix wet/bridge (summed over processes)."""
        out = (ctypes.c_double * 6)()
        if self._wb.wetbridge_totals(self.ptr, fix_id.encode(), out) != 0:
            raise DemError(f"no fix wet/bridge with id {fix_id!r}")
        keys = ("surface_liquid", "bridge_liquid", "bridges", "formed", "ruptured", "lost")
        return dict(zip(keys, list(out)))


# ---------------------------------------------------------------- C++ kernels (test vectors)
def cxx_kernels():
    """The C++ kernels of the fix, callable from Python (one point per call)."""
    _, wb = _libs()

    def closure_array(c: dict) -> ctypes.Array:
        from .inputs import closure_values

        vals = closure_values(c)
        return (ctypes.c_double * len(vals))(*([1.0 if vals[0] == "poly" else 0.0] + [float(v) for v in vals[1:]]))

    def filling_step(L1, L2, V, a1, a2, phi1, phi2, dtp):
        out = (ctypes.c_double * 3)()
        wb.wetbridge_k_filling_step(L1, L2, V, a1, a2, phi1, phi2, dtp, out)
        return tuple(out)

    def stage1(closure, h0p, Sp, Rr):
        return wb.wetbridge_k_stage1(closure_array(closure), h0p, Sp, Rr)

    def mobilities(closure, h1p, h2p, Sp, Rr):
        out = (ctypes.c_double * 2)()
        wb.wetbridge_k_mobilities(closure_array(closure), h1p, h2p, Sp, Rr, out)
        return tuple(out)

    return {
        "rupture_distance": wb.wetbridge_k_rupture_distance,
        "mikami_force": wb.wetbridge_k_mikami,
        "pitois_force": wb.wetbridge_k_pitois,
        "shi_mccarthy_volume": wb.wetbridge_k_shi_mccarthy,
        "filling_step": filling_step,
        "stage1_volume": stage1,
        "mobilities": mobilities,
    }


# ---------------------------------------------------------------- MPI driver
RESTART = "restart.liggghts"
RUN_STATE = "run_state.json"
RUN_INPUT = "in.wetbridge-run"
FRESH, END = "# wetbridge: fresh", "# wetbridge: end"
_CHUNK = re.compile(r"^wetbridge-chunk (\d+)\s*$", re.M)


class RunInterrupted(DemError):
    """A LIGGGHTS run stopped from outside (a signal to LIGGGHTS or to its Python driver, the death
    of the driver's parent or of the snakemake above it, a time limit): not a result. Run the same
    command again: :func:`run_chunked` resumes from the last restart file. ``signal``: the
    signal's name (or None), ``step``: the last step seen (or None)."""

    def __init__(self, message: str, signal: str | None = None, step: int | None = None):
        super().__init__(message)
        self.signal, self.step = signal, step


def _driver_command(input_file, nprocs: int, log) -> list[str]:
    _require_extension()
    if nprocs < 1:
        raise DemError(f"nprocs must be >= 1, got {nprocs}")
    cmd = [str(DRIVER), "-in", str(input_file), "-log", str(log)]
    if nprocs > 1:
        return mpi_launcher(nprocs) + cmd
    return cmd


def mpi_launcher(nprocs: int) -> list[str]:
    """The command that starts ``nprocs`` ranks: inside a SLURM job (SLURM_JOB_ID set) the launcher
    the workflow passes as WETBRIDGE_MPI (the rule's ``mpi`` resource, e.g. ``srun`` or
    ``srun --mpi=pmix``), so the ranks are the job's tasks and may span its nodes; otherwise
    ``mpirun --oversubscribe -np N`` on this machine."""
    launcher = os.environ.get("WETBRIDGE_MPI", "").strip()
    if launcher and os.environ.get("SLURM_JOB_ID"):
        return shlex.split(launcher) + ["-n", str(nprocs)]
    mpirun = shutil.which("mpirun")
    if not mpirun:
        raise DemError("mpirun not found (package openmpi-bin)")
    return [mpirun, "--oversubscribe", "-np", str(nprocs)]


class _Output(threading.Thread):
    """Collects the driver's stdout; ``step`` is the latest step it printed (thermo rows, the
    chunk lines of :func:`run_chunked`), ``first_step`` the first thermo row's."""

    def __init__(self, stream):
        super().__init__(daemon=True)
        self.stream, self.lines, self.step, self.first_step = stream, [], None, None

    def run(self):
        thermo = False
        for line in self.stream:
            self.lines.append(line)
            parts = line.split()
            if parts[:1] == ["Step"]:
                thermo = True
                continue
            if thermo and parts and parts[0].isdigit():
                self.step = int(parts[0])
                if self.first_step is None:
                    self.first_step = self.step
                continue
            thermo = False
            m = _CHUNK.match(line)
            if m:
                self.step = int(m.group(1))

    def text(self) -> str:
        return "".join(self.lines)


def _launch(cmd, cwd, lock, *, timeout=None, label="", steps=None, start_step=0, progress=None,
            progress_every=60.0):
    """Run ``cmd`` (the driver, or mpirun and the driver) in ``cwd`` in its own process group, dying
    with this process; returns (returncode, stdout, cpu_s, wall_s, reader). Raises
    :class:`RunInterrupted` (the group killed) on a signal to this process, a dead parent or
    ``timeout``."""
    import resource

    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    guard = procs.Guard(timeout)
    t0 = time.time()
    proc = procs.spawn(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       errors="replace")
    lock.add(proc.pid, role="LIGGGHTS")
    out = _Output(proc.stdout)
    out.start()
    bar = procs.Progress(label, "step", steps, start=start_step, every=progress_every, out=progress) if (
        progress and steps) else None
    poll = min(0.5, 0.5 * progress_every)
    try:
        with procs.interruptible():
            while proc.poll() is None:
                time.sleep(poll)
                guard.check()  # a dead parent / snakemake, the time limit
                if bar is not None:
                    bar.maybe(out.step if out.step is not None else start_step,
                              lambda: procs.group_cpu_seconds(proc.pid))
    except procs.Interrupted as exc:
        procs.kill_group(proc)
        proc.wait()
        out.join(5)
        raise RunInterrupted(f"LIGGGHTS run in {cwd} interrupted: {exc.reason} (at step {out.step}); "
                             "run the same command again to resume",
                             signal=procs.signal_name(exc.signum) if exc.signum else None, step=out.step) from None
    finally:
        if proc.poll() is None:
            procs.kill_group(proc)
            proc.wait()
    out.join(10)
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
    return proc.returncode, out.text(), cpu, time.time() - t0, out


def _check(cmd, rc: int, stdout: str, log_path: Path | None, step=None) -> None:
    """Raise for a failed driver run: :class:`RunInterrupted` when a signal from outside ended it,
    :class:`DemError` otherwise; the message names the signal and ends with the output's tail
    (stdout, else the LIGGGHTS log: a killed process's buffered stdout is lost)."""
    if rc == 0 and "ERROR" not in stdout:
        return
    text = stdout
    if not text.strip() and log_path is not None and log_path.exists():
        text = log_path.read_text(errors="replace")
    tail = "\n".join(text.splitlines()[-20:]) or "(no output)"
    if rc is not None and rc < 0:
        name = procs.signal_name(rc)
        how = (f"killed by {name} (a signal from outside: run the same command again to resume)"
               if procs.is_interruption(rc) else f"crashed with {name}")
        msg = f"LIGGGHTS failed ({' '.join(cmd)}): {how}; last step {step}\n{tail}"
        if procs.is_interruption(rc):
            raise RunInterrupted(msg, signal=name, step=step)
        raise DemError(msg)
    raise DemError(f"LIGGGHTS failed ({' '.join(cmd)}): exit code {rc}\n{tail}")


def run_driver(input_file, cwd=None, nprocs: int = 1, log="log.liggghts", timeout: float = 3600.0):
    """Run ``wetbridge-liggghts -in input_file`` (under mpirun when nprocs > 1); returns stdout.

    One run per folder (``cwd``: :class:`wetbridge.procs.FolderLock`, :class:`FolderBusy` naming
    the PID of a live owner); the driver runs in its own process group and dies with this process.
    Raises :class:`DemError` when LIGGGHTS fails (an ERROR line, a non-zero exit, a crash: the
    signal is named) and :class:`RunInterrupted` when it was killed from outside or ``timeout``
    (wall s) passed."""
    cmd = _driver_command(input_file, nprocs, log)
    folder = Path(cwd or ".")
    with procs.FolderLock(folder, what="LIGGGHTS run (wetbridge.dem.runner)") as lock:
        rc, stdout, _, _, out = _launch(cmd, folder, lock, timeout=timeout)
    _check(cmd, rc, stdout, folder / str(log), out.step)
    return stdout


def _sha256(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def resume_script(text: str, restart: str = RESTART) -> str:
    """The input of a resumed run: the first ``# wetbridge: fresh`` ... ``# wetbridge: end``
    block replaced by ``read_restart <restart>``, the later blocks dropped."""
    out, inside, blocks = [], False, 0
    for line in text.splitlines():
        key = line.strip()
        if key == FRESH:
            if inside:
                raise DemError(f"input script: {FRESH!r} inside a fresh block (missing {END!r})")
            inside = True
            blocks += 1
            if blocks == 1:
                out.append(f"read_restart {restart}")
            continue
        if key == END:
            if not inside:
                raise DemError(f"input script: {END!r} without {FRESH!r}")
            inside = False
            continue
        if not inside:
            out.append(line)
    if inside:
        raise DemError(f"input script: a {FRESH!r} block without {END!r}")
    if not blocks:
        raise DemError(f"input script has no {FRESH!r} ... {END!r} block: run_chunked cannot resume it "
                       "(wrap the lines that create the box and the atoms in those marker lines)")
    return "\n".join(out) + "\n"


def _last_chunk(log_path: Path) -> int | None:
    try:
        found = _CHUNK.findall(log_path.read_text(errors="replace"))
    except FileNotFoundError:
        return None
    return int(found[-1]) if found else None


def resumable_step(case, input_file) -> int:
    """The step :func:`run_chunked` would resume ``case`` (input ``input_file``) from; 0: it
    would start afresh (no restart file, no run state, or another input script)."""
    case = Path(case)
    try:
        state = json.loads((case / RUN_STATE).read_text())
    except (OSError, ValueError):
        return 0
    if not (case / RESTART).is_file() or state.get("input_sha256") != _sha256(Path(input_file).read_text()):
        return 0
    return _last_chunk(case / "log.liggghts") or 0


def run_chunked(input_file, steps: int, cwd=None, restart_every: int | None = None, nprocs: int = 1,
                log: str = "log.liggghts", label: str | None = None, progress=None,
                progress_every: float = 60.0, timeout: float | None = None) -> dict:
    """Run the LIGGGHTS case ``input_file`` to step ``steps`` in chunks of ``restart_every``
    steps, writing a restart file after each chunk, and resume from the last one when called
    again after an interruption. Used by the bed runs (wetbridge.dem.study.bed) and CFD-DEM.

    The input script (one file for the fresh start and every resume) has no ``run`` command;
    the lines that create the system (``create_box``, ``create_atoms``, ``read_data``, ``set``,
    ``velocity``) stand between marker lines ``# wetbridge: fresh`` and ``# wetbridge: end``. On
    a resume the first such block becomes ``read_restart restart.liggghts`` and later blocks are
    dropped (:func:`resume_script`); everything else (settings before the first block; pair
    style, fixes with the same ids -- LIGGGHTS restores a fix's per-atom state, e.g. fix
    wet/bridge's liquid and bridges, by id --, timestep, thermo, dumps after it) runs in both.

    The helper writes ``<cwd>/in.wetbridge-run``: ``log <log> append``, the (resume) script,
    ``thermo_modify flush yes`` and ``run <steps> upto every <restart_every>`` whose commands write
    ``restart.tmp``, rename it to ``restart.liggghts`` (atomic: a kill never leaves a half file;
    one after the final step too) and print ``wetbridge-chunk <step>``. A resumed run prints
    ``wetbridge-resume <step>`` first; :func:`thermo_series` joins the log's segments.

    A run resumes when ``restart.liggghts`` exists, ``run_state.json`` records the same input
    script (sha256) and the last chunk is not beyond ``steps``; otherwise it starts afresh (the
    old log, restart and state removed). A larger ``steps`` later continues a finished run.
    Dumps with a ``*`` pattern are rewritten from the restart step on; a single-file dump is
    reopened (truncated) by the resumed run. Both runs write their restart files at the same
    steps; the resumed one reads its state back from the file, which can differ from the
    uninterrupted run at round-off (bitwise equal on the beds of tests/test_resume.py).

    ``restart_every``: steps per chunk (None: ceil(steps / 20)); ``nprocs`` > 1: mpirun;
    ``label``: case name in the progress lines (default the folder's name); ``progress``:
    callable(str) for the progress lines (default: print to stdout, flushed), one at least every
    ``progress_every`` s: ``progress <label>: step <n> of <steps> (p%), CPU <s> s, elapsed <t>,
    left ~<t>``; ``timeout``: wall seconds of this call.

    Returns {"steps", "resumed_from" (step or None), "restart" (path), "log" (path), "cpu_s"
    (CPU s of this call, all ranks), "wall_s", "stdout"}. Raises :class:`RunInterrupted` (killed
    from outside, a dead parent, the timeout: resumable, not a result), :class:`DemError` (a
    LIGGGHTS error or crash: deterministic), :class:`FolderBusy` (wetbridge.procs, a
    RuntimeError, not a DemError: a live run owns the folder; the message names its PID).
    """
    input_file = Path(input_file)
    folder = Path(cwd) if cwd is not None else (input_file.parent if input_file.parent != Path("") else Path("."))
    src = input_file if input_file.is_absolute() else folder / input_file
    steps = int(steps)
    if steps < 0:
        raise DemError(f"steps must be >= 0, got {steps}")
    every = int(restart_every) if restart_every else max(1, math.ceil(steps / 20))
    if every < 1:
        raise DemError(f"restart_every must be >= 1 step, got {restart_every}")
    text = src.read_text()
    if re.search(r"^\s*run\s", text, flags=re.M):
        raise DemError(f"{src}: the input script has a `run` command; run_chunked appends the runs itself")
    resume_text = resume_script(text)  # checks the markers before anything runs
    label = label or folder.resolve().name
    cmd = _driver_command(RUN_INPUT, nprocs, "none")
    log_path = folder / log
    with procs.FolderLock(folder, what="LIGGGHTS run (wetbridge.dem.runner.run_chunked)") as lock:
        try:
            state = json.loads((folder / RUN_STATE).read_text())
        except (OSError, ValueError):
            state = {}
        last = _last_chunk(log_path)
        resume = ((folder / RESTART).is_file() and state.get("input_sha256") == _sha256(text)
                  and last is not None and last <= steps)
        if not resume:
            for name in (RESTART, "restart.tmp", log, RUN_STATE):
                with contextlib.suppress(FileNotFoundError):
                    (folder / name).unlink()
        from ..io import write_json, write_text

        write_json(folder / RUN_STATE, {"input": str(src), "input_sha256": _sha256(text), "steps": steps,
                                        "restart_every": every})
        head = [f"log {log} append"] + ([f'print "wetbridge-resume {last}"'] if resume else [])
        tail = ["thermo_modify flush yes", "variable wbstep equal step",
                f'run {steps} upto every {every} "write_restart restart.tmp" "shell mv restart.tmp {RESTART}" '
                "\"print 'wetbridge-chunk ${wbstep}'\""]
        write_text(folder / RUN_INPUT, "\n".join(head) + "\n" + (resume_text if resume else text).rstrip("\n")
                   + "\n" + "\n".join(tail) + "\n")
        out = progress or (lambda line: print(line, flush=True))
        if resume:
            out(f"progress {label}: resuming from the restart file at step {last} of {steps}")
        rc, stdout, cpu, wall, reader = _launch(cmd, folder, lock, timeout=timeout, label=label, steps=steps,
                                                start_step=last if resume else 0, progress=out,
                                                progress_every=progress_every)
    _check(cmd, rc, stdout, log_path, reader.step)
    out(f"progress {label}: step {steps} of {steps} (100.0%), CPU {cpu:.1f} s, elapsed "
        f"{procs.fmt_seconds(wall)}, done")
    return {"steps": steps, "resumed_from": (reader.first_step if resume else None),
            "restart": str(folder / RESTART), "log": str(log_path), "cpu_s": cpu, "wall_s": wall, "stdout": stdout}


def thermo_rows(text: str, ncols: int) -> list[list[float]]:
    """Every thermo row of ``ncols`` numbers printed after a ``Step ...`` header in a LIGGGHTS log
    or screen output, in print order (each run's first step included, unlike :func:`thermo_series`)."""
    rows, on = [], False
    for line in text.splitlines():
        s = line.split()
        if s and s[0] == "Step":
            on = True
            continue
        if on:
            try:
                vals = [float(x) for x in s]
            except ValueError:
                on = False
                continue
            if len(vals) == ncols:
                rows.append(vals)
            else:
                on = False
    return rows


def thermo_series(log_text: str, cumulative=()) -> "pd.DataFrame":
    """The thermo rows of a LIGGGHTS log as one series over all its runs and resumed segments:
    columns from the ``Step ...`` header (the last header's names), for each step the row printed
    last (a run repeats its first step; a resumed run repeats steps after its restart point).
    ``cumulative``: header names of counters that restart from 0 at a resume (fix wet/bridge's
    formed / ruptured / lost, headed ``wb[4]`` ... ``wb[6]``: not in LIGGGHTS restart files); after
    each ``wetbridge-resume`` line they are offset by their value at the resume step before it."""
    import pandas as pd

    rows: dict[int, list[float]] = {}
    cols: list[str] | None = None
    thermo, pending, offset = False, False, {}
    for line in log_text.splitlines():
        parts = line.split()
        if line.startswith("wetbridge-resume"):
            pending = True
            continue
        if parts[:1] == ["Step"]:
            cols, thermo = parts, True
            continue
        if not thermo or not parts or len(parts) != len(cols):
            thermo = False
            continue
        try:
            vals = [float(x) for x in parts]
        except ValueError:
            thermo = False
            continue
        step = int(vals[0])
        if pending:  # first row after a resume: the counters restarted
            pending = False
            before = rows.get(step)
            offset = {}
            for c in cumulative:
                if c in cols and before is not None:
                    k = cols.index(c)
                    offset[k] = before[k] - vals[k]
        for k, d in offset.items():
            vals[k] += d
        for s in [s for s in rows if s > step]:  # a resumed run redoes the steps after its restart
            del rows[s]
        rows[step] = vals
    if cols is None:
        raise DemError("no thermo output in the LIGGGHTS log")
    return pd.DataFrame([rows[s] for s in sorted(rows)], columns=cols)
