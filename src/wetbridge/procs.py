"""Solver processes of a case folder: one owner per folder, the solver dies with its driver,
interruptions told apart from results, progress lines.

Used by the DNS monitor (wetbridge.dns.run) and the LIGGGHTS runs (wetbridge.dem.runner):

* :class:`FolderLock` -- ``<folder>/.wetbridge.lock`` holds the PID and the /proc start time of
  the driver (and, once started, of its solver). A second run in the same folder finds a live
  owner (``os.kill(pid, 0)`` succeeds and ``/proc/<pid>/stat`` gives the same start time, so a
  recycled PID does not count) and stops with :class:`FolderBusy` naming the PID; a lock whose
  owners are all gone (a killed run) is taken over.
* :func:`spawn` -- Popen in a new process group with ``PR_SET_PDEATHSIG = SIGKILL``: the solver
  (or mpirun) is killed by the kernel when the driver dies, even by SIGKILL;
  :func:`kill_group` ends the whole group (mpirun and its ranks).
* :func:`interruptible` -- SIGTERM, SIGHUP and SIGINT to the driver raise :class:`Interrupted`
  in the main thread, so the driver stops its solver and records nothing as a result.
* :class:`AncestorWatch` -- the driver's parent and the snakemake process above it (if any):
  when one of them dies (snakemake killed with SIGKILL leaves its jobs running otherwise),
  ``dead()`` says which, and the driver stops as interrupted; :class:`Guard` checks that and a
  wall time limit.
* :func:`signal_name`, :func:`group_cpu_seconds`, :class:`Progress`.
"""
from __future__ import annotations

import contextlib
import ctypes
import json
import os
import signal
import socket
import subprocess
import time
from pathlib import Path

LOCK_NAME = ".wetbridge.lock"
PR_SET_PDEATHSIG = 1
# signals that interrupt a run from outside (a user, the batch system, the OOM killer, a dead
# parent): the run resumes; SIGSEGV, SIGFPE, SIGABRT, SIGBUS, SIGILL are crashes of the solver
INTERRUPTING = {signal.SIGKILL, signal.SIGTERM, signal.SIGINT, signal.SIGHUP, signal.SIGQUIT,
                signal.SIGUSR1, signal.SIGUSR2, signal.SIGPIPE, signal.SIGXCPU, signal.SIGALRM}


class FolderBusy(RuntimeError):
    """Another live process runs in this case folder."""


class Interrupted(Exception):
    """The run was interrupted from outside (a signal to the driver, a dead parent, a time limit)."""

    def __init__(self, reason: str, signum: int | None = None):
        super().__init__(reason)
        self.reason = reason
        self.signum = signum


def signal_name(signum: int) -> str:
    """'SIGKILL' for 9 (and for -9, a Popen returncode)."""
    try:
        return signal.Signals(abs(signum)).name
    except ValueError:
        return f"signal {abs(signum)}"


def is_interruption(returncode: int | None) -> bool:
    """A negative Popen returncode by a signal from outside (not a crash of the program)."""
    return returncode is not None and returncode < 0 and -returncode in {int(s) for s in INTERRUPTING}


def start_time(pid: int) -> int | None:
    """Start time of ``pid`` in clock ticks since boot (/proc/<pid>/stat field 22); None if gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return int(text[text.rindex(")") + 2:].split()[19])


def alive(pid: int, started: int | None) -> bool:
    """``pid`` exists and is the same process (same start time; not a zombie)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    rest = text[text.rindex(")") + 2:].split()
    if rest[0] == "Z":
        return False
    return started is None or int(rest[19]) == started


class FolderLock:
    """``with FolderLock(folder, what="interFoam"):`` -- this process owns ``folder``.

    ``add(pid)`` records a child (the solver) as a second owner: if the driver is killed and the
    solver somehow outlives it, a new run still refuses the folder while the solver writes there.
    """

    def __init__(self, folder: str | Path, what: str = "run"):
        self.path = Path(folder) / LOCK_NAME
        self.what = what
        self.owners: list[dict] = []

    def _record(self) -> dict:
        return {"host": socket.gethostname(), "what": self.what, "started_at": time.strftime("%Y-%m-%dT%H:%M:%S"),
                "owners": self.owners}

    def _write(self) -> None:
        tmp = self.path.with_name(f"{LOCK_NAME}.{os.getpid()}")
        tmp.write_text(json.dumps(self._record(), indent=1))
        os.replace(tmp, self.path)

    def live_owner(self) -> dict | None:
        """The first live owner recorded in the lock file (None if none or no file)."""
        try:
            rec = json.loads(self.path.read_text())
        except (OSError, ValueError):
            return None
        if rec.get("host") not in (None, socket.gethostname()):
            return {"pid": None, "host": rec.get("host"), "what": rec.get("what")}
        for o in rec.get("owners", []):
            if alive(int(o["pid"]), o.get("start_time")):
                return {**o, "what": rec.get("what"), "since": rec.get("started_at")}
        return None

    def acquire(self) -> "FolderLock":
        import fcntl

        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.owners = [{"pid": os.getpid(), "start_time": start_time(os.getpid()), "role": "driver"}]
        # check and take under an flock, so that two runs starting at once cannot both take over
        # a stale lock (the guard file is held only for these few lines)
        with open(self.path.with_name(LOCK_NAME + ".guard"), "a") as guard:
            fcntl.flock(guard, fcntl.LOCK_EX)
            owner = self.live_owner()
            if owner is not None:
                who = f"PID {owner['pid']}" if owner.get("pid") else f"host {owner.get('host')}"
                raise FolderBusy(f"{self.path.parent} is in use by {who} ({owner.get('role', owner.get('what'))}"
                                 f"{', since ' + owner['since'] if owner.get('since') else ''}); "
                                 f"stop that process or wait for it; remove {self.path} only if it is not running")
            self._write()  # no lock file, or its owners are gone (a killed run): take it over
        return self

    def add(self, pid: int, role: str = "solver") -> None:
        self.owners.append({"pid": pid, "start_time": start_time(pid), "role": role})
        self._write()

    def release(self) -> None:
        with contextlib.suppress(OSError, ValueError):
            rec = json.loads(self.path.read_text())
            if any(o.get("pid") == os.getpid() for o in rec.get("owners", [])):
                self.path.unlink()

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()


_PRCTL = ctypes.CDLL(None, use_errno=True).prctl  # resolved here: no dlopen between fork and exec


def _die_with_parent():  # runs in the child between fork and exec
    _PRCTL(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)


def spawn(cmd, **popen_kw) -> subprocess.Popen:
    """Popen ``cmd`` in its own process group, killed by the kernel when this process dies."""
    return subprocess.Popen(cmd, preexec_fn=_die_with_parent, process_group=0, **popen_kw)


def kill_group(proc: subprocess.Popen, sig: int = signal.SIGKILL) -> None:
    """Send ``sig`` to the process group of ``proc`` (a solver, or mpirun and its ranks)."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, sig)


def group_cpu_seconds(pgid: int) -> float:
    """User + system CPU seconds of the live processes of process group ``pgid`` (/proc)."""
    tick = os.sysconf("SC_CLK_TCK")
    total = 0
    for p in Path("/proc").iterdir():
        if not p.name.isdigit():
            continue
        try:
            text = (p / "stat").read_text()
        except OSError:
            continue
        rest = text[text.rindex(")") + 2:].split()
        if int(rest[2]) == pgid:
            total += int(rest[11]) + int(rest[12])
    return total / tick


@contextlib.contextmanager
def interruptible():
    """SIGTERM / SIGHUP / SIGINT raise :class:`Interrupted` (main thread only; else a no-op)."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Interrupted(f"the run's driver got {signal_name(signum)}", signum)

    old = {s: signal.signal(s, handler) for s in (signal.SIGTERM, signal.SIGHUP, signal.SIGINT)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _ppid_cmd(pid: int) -> tuple[int, list[str]] | None:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace").split("\0")
    except OSError:
        return None
    return int(text[text.rindex(")") + 2:].split()[1]), argv


def _is_snakemake(argv: list[str]) -> bool:
    """``snakemake ...``, ``python .../bin/snakemake ...`` or ``python -m snakemake ...``."""
    head = argv[:3]
    return any(a.rsplit("/", 1)[-1] == "snakemake" for a in head) or (
        "-m" in head and argv[head.index("-m") + 1:head.index("-m") + 2] == ["snakemake"])


class AncestorWatch:
    """The parent of this process and, up the chain, the first process whose command line names
    snakemake: ``dead()`` returns a description of the first of them that has died (None while all
    live). Without a snakemake ancestor only the parent is watched (a run started by hand from a
    shell that exits under ``nohup`` keeps running only if its parent, nohup's shell, lives)."""

    def __init__(self):
        self.watch: list[tuple[int, int | None, str]] = []
        pid = os.getppid()
        chain = []
        for _ in range(12):
            if pid <= 1:
                break
            info = _ppid_cmd(pid)
            if info is None:
                break
            chain.append((pid, start_time(pid), info[1]))
            if _is_snakemake(info[1]):
                break
            pid = info[0]
        self.watch = chain if chain and _is_snakemake(chain[-1][2]) else chain[:1]

    def dead(self) -> str | None:
        for pid, st, argv in self.watch:
            if not alive(pid, st):
                name = "snakemake" if _is_snakemake(argv) else (argv[0].rsplit("/", 1)[-1] or "parent")
                return f"the driver's parent {name} (PID {pid}) died"
        return None


class Guard:
    """What interrupts a run besides signals: ``check()`` raises :class:`Interrupted` when the
    driver's parent (or the snakemake above it, :class:`AncestorWatch`) has died or when
    ``wall_limit`` seconds have passed since the guard was made."""

    def __init__(self, wall_limit: float | None = None):
        self.watch, self.wall_limit, self.t0 = AncestorWatch(), wall_limit, time.time()

    def check(self) -> None:
        gone = self.watch.dead()
        if gone:
            raise Interrupted(gone)
        if self.wall_limit and time.time() - self.t0 > self.wall_limit:
            raise Interrupted(f"wall time limit {self.wall_limit:g} s exceeded")


def fmt_seconds(s: float) -> str:
    if s != s or s == float("inf"):
        return "?"
    s = int(round(s))
    if s < 120:
        return f"{s} s"
    if s < 7200:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {(s % 3600) // 60:02d} min"


class Progress:
    """Progress lines ``progress <case>: <what> <x> of <end> (p%), CPU c s, elapsed w s, left ~r``
    at most every ``every`` seconds (the first after ``every`` seconds), via ``out`` (default:
    print to stdout, flushed: the rule's log). The time left is the remaining amount at the rate
    of this run so far (from where it started or resumed)."""

    def __init__(self, label: str, what: str, end: float, start: float = 0.0, every: float = 60.0, out=None):
        self.label, self.what, self.end, self.start, self.every = label, what, end, start, every
        self.out = out or (lambda line: print(line, flush=True))
        self.t0 = self.last = time.time()

    def line(self, x: float, cpu_s: float) -> str:
        el = time.time() - self.t0
        done = x - self.start
        rate = done / el if el > 0 and done > 0 else 0.0
        left = (self.end - x) / rate if rate > 0 else float("nan")
        pct = 100.0 * x / self.end if self.end else 100.0
        num = (lambda v: f"{v:.4g}") if self.what == "t+" else (lambda v: f"{int(v)}")
        return (f"progress {self.label}: {self.what} {num(x)} of {num(self.end)} ({pct:.1f}%), CPU {cpu_s:.1f} s, "
                f"elapsed {fmt_seconds(el)}, left ~{fmt_seconds(left)}")

    def maybe(self, x: float, cpu_s) -> None:
        """Write a line if ``every`` seconds passed since the last one (``cpu_s``: a number or a
        callable giving it)."""
        now = time.time()
        if now - self.last >= self.every:
            self.last = now
            self.out(self.line(x, cpu_s() if callable(cpu_s) else cpu_s))
