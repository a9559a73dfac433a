"""Interrupted runs are not results and resume; one solver per folder; the solver dies with its
driver. Real interFoam and LIGGGHTS on tiny cases (wetbridge.procs, wetbridge.dns.run,
wetbridge.dem.runner.run_chunked)."""
import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import REPO
from test_dem import _dump
from test_dns_run import TINY, TINY_STATED, log_time, prepare, sigterm_when

from wetbridge import procs
from wetbridge.dem import inputs, runner, scenes
from wetbridge.dns.run import run_case

HAVE_FOAM = Path("/usr/bin/interFoam").exists()
needs_foam = pytest.mark.skipif(not HAVE_FOAM, reason="OpenFOAM not installed")
needs_dem = pytest.mark.skipif(not runner.extension_available(), reason="LIGGGHTS extension not built")
# a resumed interFoam run against an uninterrupted one: the restart fields are ASCII with 10
# significant digits (writePrecision 10), including the old-time fields of the backward scheme;
# measured up to 5.7e-7 on V_b+ here (tiny cases, t+ <= 1): a tenfold margin
RESTART_REL = 5e-6
ENV = dict(os.environ, PYTHONPATH=str(REPO / "src") + os.pathsep + os.environ.get("PYTHONPATH", ""))


def _pids_in(folder: Path, name: str) -> list[int]:
    """PIDs of live processes named ``name`` whose working directory is ``folder``."""
    out = []
    for p in Path("/proc").iterdir():
        try:
            if (p.name.isdigit() and os.readlink(p / "cwd") == str(folder.resolve())
                    and name in (p / "cmdline").read_bytes().decode(errors="replace")
                    and procs.alive(int(p.name), None)):
                out.append(int(p.name))
        except OSError:
            pass
    return out


def _wait_for(cond, timeout=60.0, every=0.2):
    t0 = time.time()
    while time.time() - t0 < timeout:
        v = cond()
        if v:
            return v
        time.sleep(every)
    return None


# ------------------------------------------------------------------ DNS through Snakemake
# a study states every physical key of a case (wetbridge.dns.REQUIRED_KEYS): TINY_STATED, the
# Scene defaults that prepare() gets implicitly written out, so that both runs have the same scene
DNS_DEFAULTS = {**TINY_STATED, "t_end": 0.5, "sample_interval": 0.05}


def _study(tmp_path, run=None, t_end=DNS_DEFAULTS["t_end"]):
    study = {"study": {"name": "resume", "results": "res"}, "analysis": {"enabled": False},
             "closures": {"enabled": False}, "dem": {"enabled": False},
             "dns": {"enabled": True, "cases": [{"name": "c"}], "verification": {"dx_over_h": []},
                     "defaults": {**DNS_DEFAULTS, "t_end": t_end},
                     "run": {"poll": 0.2, "restart_every": 0.3, "progress_every": 1.0, **(run or {})}}}
    cfg = tmp_path / "study.yaml"
    cfg.write_text(yaml.safe_dump(study))
    return ["-m", "snakemake", "-s", str(REPO / "Snakefile"), "--cores", "1", "-d", str(tmp_path),
            "--configfile", str(cfg), "--rerun-incomplete"]


def _restarts(case: Path) -> list[str]:
    """Time directories after 0 written completely: uniform/time and the fields of 0/ there, and
    every file of the directory and of its uniform/ closed by OpenFOAM's footer line."""
    from wetbridge.dns.run import FOAM_FOOTER

    if not (case / "0").is_dir():
        return []
    fields = [f.name for f in (case / "0").iterdir() if f.is_file()]
    out = []
    for p in case.iterdir():
        if p.name[0].isdigit() and p.name != "0" and p.is_dir():
            files = [f for sub in (p, p / "uniform") if sub.is_dir() for f in sub.iterdir() if f.is_file()]
            with contextlib.suppress(OSError):
                if (p / "uniform/time").is_file() and all((p / f).is_file() for f in fields) and all(
                        f.read_bytes().rstrip().endswith(FOAM_FOOTER) for f in files):
                    out.append(p.name)
    return out


@needs_foam
def test_killed_interfoam_resumes_with_the_same_snakemake_command(tmp_path):
    """SIGKILL to interFoam once it has written a restart point (every restart_every = 0.3 CPU s,
    t+ ~0.05 here; a trigger on the solver's output, not on the clock), before t+ 0.4 of 0.5:
    the job fails (no run_status.json, the reason in run_interrupted.json), the same
    snakemake command resumes from the last restart fields and the extracted series is continuous
    and equal to an uninterrupted run of the same scene, V_b and the film liquids within RESTART_REL."""
    cmd = [sys.executable] + _study(tmp_path)
    case = tmp_path / "res/dns/work/c"
    runlog_path = tmp_path / "res/logs/dns/c.run.log"
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert _wait_for(lambda: case.is_dir() and _restarts(case), timeout=300, every=0.05), "no restart point"
        assert log_time(case) < 0.4, "the trigger came too late to leave a resumed part"
        pids = _pids_in(case, "interFoam")
        assert len(pids) == 1
        os.kill(pids[0], signal.SIGKILL)
        out = proc.communicate(timeout=60)[0]
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode != 0, out[-2000:]
    assert not (case / "run_status.json").exists()
    intr = json.loads((case / "run_interrupted.json").read_text())
    assert intr["status"] == "interrupted" and "SIGKILL" in intr["reason"], intr
    assert 0 < intr["t_last_written_plus"] < 0.4
    # the resume point: the last time written completely (a later one the kill cut short is dropped)
    t_restart = max(float(n) for n in _restarts(case))     # t_ref = 1 here
    assert t_restart <= intr["t_last_written_plus"]
    # the run's lines reach the rule's log (the progress lines themselves, at least one per
    # progress_every wall s, are checked in test_cpu_budget_is_a_result_and_progress_lines_are_written)
    assert "c: interrupted: interFoam stopped by SIGKILL" in runlog_path.read_text()
    failures = tmp_path / "res/dns/failures.csv"
    assert not failures.exists()          # an interrupted case is no result: no summary without it
    again = subprocess.run(cmd, cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=120)
    assert again.returncode == 0, again.stderr[-3000:]
    assert "Nothing to be done" not in again.stdout + again.stderr
    st = json.loads((tmp_path / "res/dns/c/status.json").read_text())
    assert st["status"] == "ok" and st["resumed_from_t_plus"] == pytest.approx(t_restart), st
    assert not (case / "run_interrupted.json").exists()
    assert pd.read_csv(failures).empty    # written once the resumed case has its result (ok)
    frame = pd.read_csv(tmp_path / "res/dns/c/bridge.csv")
    t = frame["t_plus"].to_numpy()
    assert t[-1] == pytest.approx(0.5) and (np.diff(t) > 0).all()
    assert np.diff(t) == pytest.approx(0.05, abs=1e-6)       # continuous: every sample once
    # the same scene run without interruption (on the same mesh)
    import shutil

    from wetbridge.dns.extract import extract_case
    from wetbridge.dns.scene import Scene

    key = Scene(name="c", **DNS_DEFAULTS).mesh_key()
    shutil.copytree(tmp_path / "res/dns/meshes" / key, tmp_path / "ref" / f"mesh_{key}")
    s, ref_case = prepare(tmp_path / "ref", "c", **DNS_DEFAULTS)
    assert run_case(ref_case, poll=0.2, restart_every=0)["status"] == "ok"
    ref = extract_case(ref_case)
    assert len(ref) == len(frame)
    for col in ("V_b_plus", "L_p1_plus", "L_p2_plus"):
        assert frame[col].to_numpy() == pytest.approx(ref[col].to_numpy(), rel=RESTART_REL), col


@needs_foam
def test_second_run_in_a_folder_is_refused_and_the_solver_dies_with_its_driver(tmp_path):
    """While dns_run.py runs a case, a second dns_run.py on that folder stops at once naming the
    owner's PID (exit 4, no solver started); SIGKILL to the first driver takes its interFoam
    with it (PR_SET_PDEATHSIG), and the folder is free again (a stale lock is taken over)."""
    s, case = prepare(tmp_path, "c", **{**TINY, "t_end": 50.0})
    args = [sys.executable, str(REPO / "scripts/dns_run.py"), str(case), json.dumps({"poll": 0.2})]
    first = subprocess.Popen(args, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        solver = _wait_for(lambda: _pids_in(case, "interFoam"), timeout=120)
        assert solver and len(solver) == 1
        second = subprocess.run(args, env=ENV, capture_output=True, text=True, timeout=30)
        assert second.returncode == 4, second.stdout + second.stderr
        assert f"PID {first.pid}" in second.stderr
        assert _pids_in(case, "interFoam") == solver                 # no second solver
        first.send_signal(signal.SIGKILL)
        first.wait(10)
        assert _wait_for(lambda: not _pids_in(case, "interFoam"), timeout=30), "interFoam outlived its driver"
    finally:
        if first.poll() is None:
            first.kill()
    assert not (case / "run_status.json").exists()


@needs_foam
def test_cpu_budget_is_a_result_and_progress_lines_are_written(tmp_path, capsys):
    """cpu_budget counts the solver's CPU seconds over all runs of a case (the log's ExecutionTime
    of the earlier segments plus this run): exceeded, the case is recorded as failed (a result,
    unlike an interruption: a signal or the wall limit), with its fields written. Meanwhile progress lines name the case, t+
    of t_end, the CPU seconds and the time left."""
    from wetbridge.dns.run import cpu_seconds

    s, case = prepare(tmp_path, "c", **{**TINY, "t_end": 50.0})
    with sigterm_when(lambda: log_time(case) >= 0.3):            # interrupted: its fields written
        st = run_case(case, poll=0.2)
    assert st["status"] == "interrupted" and "got SIGTERM" in st["reason"], st
    before = cpu_seconds((case / "log.interFoam").read_text())
    assert before > 0
    capsys.readouterr()
    st = run_case(case, poll=0.2, cpu_budget=before + 3.0, progress_every=0.5)
    assert st["status"] == "failed" and "CPU budget" in st["reason"], st
    assert st["resumed_from_t_plus"] >= 0.3                      # from the fields the interrupted run wrote
    assert json.loads((case / "run_status.json").read_text())["status"] == "failed"
    assert not (case / "run_interrupted.json").exists()
    total = cpu_seconds((case / "log.interFoam").read_text())
    assert before + 3.0 <= total < before + 3.0 + 1.0           # stopped within a poll (0.2 s) and a step
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("progress c: t+ ")]
    assert len(lines) >= 2, lines
    assert " of 50 (" in lines[-1] and ", CPU " in lines[-1] and ", left ~" in lines[-1]
    cpu_logged = float(lines[-1].split(", CPU ")[1].split(" s")[0])
    assert before < cpu_logged <= total + 0.5                   # CPU so far: earlier runs included


@needs_foam
def test_killed_snakemake_takes_the_solver_with_it(tmp_path):
    """snakemake killed with SIGKILL (its jobs are not told): the driver sees its snakemake die,
    stops interFoam with its fields written, records the interruption and leaves no result."""
    cmd = [sys.executable] + _study(tmp_path, run={"restart_every": 0}, t_end=5.0)   # killed long before its end
    case = tmp_path / "res/dns/work/c"
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert _wait_for(lambda: log_time(case) >= 0.3, timeout=300)   # a wait, not a race: the run lasts to t+ 5
        assert len(_pids_in(case, "interFoam")) == 1
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        assert _wait_for(lambda: not _pids_in(case, "interFoam"), timeout=60), "interFoam outlived snakemake"
    finally:
        if proc.poll() is None:
            proc.kill()
    intr = _wait_for(lambda: (case / "run_interrupted.json").exists() and json.loads(
        (case / "run_interrupted.json").read_text()), timeout=60)
    assert intr and "snakemake" in intr["reason"], intr
    assert intr["t_last_written_plus"] > 0.2          # stopAt writeNow: the fields at the stop
    assert not (case / "run_status.json").exists()


@needs_foam
def test_a_time_killed_while_written_or_before_its_sample_is_no_restart_point(tmp_path):
    """A kill while interFoam writes a time (a field without its closing line, also one 0/ does
    not have, such as alphaPhi0.water) or after it wrote
    the fields of a sampled time but before it sampled it (interFoam samples at the start of the
    next step, never at the time it starts from) must not be resumed from: the run goes back to
    the time before, and the series stays complete."""
    from wetbridge.dns.extract import extract_case
    from wetbridge.dns.run import _restart_point

    s, case = prepare(tmp_path, "c", **{**TINY, "t_end": 0.3, "write_interval": 0.1})
    assert run_case(case, poll=0.2)["status"] == "ok"
    full = extract_case(case)
    assert sorted(p.name for p in case.iterdir() if p.name[0].isdigit()) == ["0", "0.2", "0.3"]   # purgeWrite 2
    scene = json.loads((case / "case.json").read_text())
    u = (case / "0.3/U").read_bytes()
    (case / "0.3/U").write_bytes(u[: len(u) // 2])                  # killed while writing 0.3
    st = run_case(case, poll=0.2)
    assert st["status"] == "ok" and st["resumed_from_t_plus"] == pytest.approx(0.2)
    again = extract_case(case)
    assert again["t_plus"].tolist() == pytest.approx(full["t_plus"].tolist(), abs=1e-9)
    # restart fields are 10-digit ASCII (writePrecision 10): measured 5.7e-7 after t+ 0.1
    assert again["V_b_plus"].to_numpy() == pytest.approx(full["V_b_plus"].to_numpy(), rel=RESTART_REL)
    sample = case / "postProcessing/bridgeSampling/0.3"
    f = sorted(sample.iterdir())[0]
    f.write_bytes(f.read_bytes()[: f.stat().st_size // 3])          # 0.3 written, its sample cut short
    assert _restart_point(case, scene) == pytest.approx(0.2)
    assert not (case / "0.3").exists() and (case / "0.2").is_dir()
    # a field that 0/ does not have (the flux a restart reads; written after U): killed there
    flux = case / "0.2/alphaPhi0.water"
    flux.write_bytes(flux.read_bytes()[: flux.stat().st_size // 2])
    assert _restart_point(case, scene) is None and not (case / "0.2").exists()


# ------------------------------------------------------------------ DEM
def _bed(case, n=6):
    sig, mu = inputs.liquid_from_groups(1.0, 1.0)
    inp = scenes.bed_case(case, model="C", n_side=(n, n, n), h0=0.05, sigma=sig, mu=mu, dt=1e-6, v_rms=0.5,
                          thermo_every=200)
    with open(inp, "a") as f:
        f.write("thermo_modify format float %.17g\n"
                "dump fin all custom 100 final.dump id x y z vx f_wb[1] f_wb[2] f_wb[3]\n"
                'dump_modify fin sort id format "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g"\n')
    return inp


@needs_dem
def test_killed_dem_run_names_the_signal_and_resumes_to_the_same_state(tmp_path):
    """A bed run (216 particles, model C, 12000 steps, restart every 1000) killed with SIGKILL
    mid-run raises RunInterrupted naming SIGKILL; the same call resumes from the last restart file
    (not from step 0) and ends in the state of an uninterrupted run: the same bridges per
    particle, positions to rel 1e-9 and liquids to rel 1e-8, and the fix's cumulative counters
    continue across the resume. (Measured here: bitwise equal, both runs write their restart files
    at the same steps; the tolerance leaves room for the round-off by which a restart read can
    perturb LIGGGHTS on another CPU, which a dense bed amplifies to ~1e-10 m in 300 steps, see
    tests/test_dem.py.)"""
    ref = tmp_path / "ref"
    r0 = runner.run_chunked(_bed(ref).name, 12000, cwd=ref, restart_every=1000, progress=lambda line: None)
    assert r0["resumed_from"] is None
    case = tmp_path / "killed"
    inp = _bed(case)
    out = {}

    def target():
        try:
            runner.run_chunked(inp.name, 12000, cwd=case, restart_every=1000, progress=lambda line: None)
        except runner.DemError as exc:
            out["exc"] = exc

    th = threading.Thread(target=target)
    th.start()
    # polled every 0.02 s: the kill lands well before step 12000 (this test, two runs of 12000
    # steps, took 7.5 s here at load ~9: some 3000 steps/s, 60 steps per poll)
    assert _wait_for(lambda: (runner._last_chunk(case / "log.liggghts") or 0) >= 4000, timeout=300, every=0.02)
    pids = _pids_in(case, "wetbridge-liggghts")
    assert len(pids) == 1
    os.kill(pids[0], signal.SIGKILL)
    th.join(30)
    exc = out["exc"]
    assert isinstance(exc, runner.RunInterrupted) and exc.signal == "SIGKILL", exc
    assert "killed by SIGKILL" in str(exc)
    last = runner._last_chunk(case / "log.liggghts")
    assert 4000 <= last < 12000
    lines = []
    r1 = runner.run_chunked(inp.name, 12000, cwd=case, restart_every=1000, progress=lines.append,
                            progress_every=0.1)
    assert r1["resumed_from"] == last
    assert lines[0] == f"progress killed: resuming from the restart file at step {last} of 12000"
    periodic = [ln for ln in lines[1:-1] if ln.startswith("progress killed: step ")]
    assert periodic and all(" of 12000 (" in ln and ", CPU " in ln and ", left ~" in ln for ln in periodic), lines
    assert lines[-1].startswith("progress killed: step 12000 of 12000 (100.0%)")
    a, b = _dump(case / "final.dump")[-216:], _dump(ref / "final.dump")[-216:]
    assert a[:, 7].sum() > 100 and np.array_equal(a[:, 7], b[:, 7])
    assert np.abs(a[:, 1:4] - b[:, 1:4]).max() <= 1e-9 * np.abs(b[:, 1:4]).max()
    assert np.all(np.abs(a[:, 5:7] - b[:, 5:7]) <= 1e-8 * np.abs(b[:, 5:7]) + 1e-25)
    cols = ("wb[4]", "wb[5]", "wb[6]")
    ta = runner.thermo_series((case / "log.liggghts").read_text(), cumulative=cols)
    tb = runner.thermo_series((ref / "log.liggghts").read_text(), cumulative=cols)
    assert ta["Step"].tolist() == tb["Step"].tolist()               # continuous: every thermo step once
    assert (ta["wb[4]"] == tb["wb[4]"]).all() and ta["wb[4]"].iloc[-1] > 500   # bridges formed, counted on


@needs_dem
def test_dem_folder_owned_by_a_live_run_is_refused_and_liggghts_dies_with_its_driver(tmp_path):
    """A second run_chunked in a folder where a run is live stops naming that run's PID; killing
    the Python driver (SIGKILL) takes LIGGGHTS with it."""
    case = tmp_path / "bed"
    inp = _bed(case, n=8)
    code = ("import sys; from wetbridge.dem import runner; "
            f"runner.run_chunked({inp.name!r}, 10**7, cwd={str(case)!r}, restart_every=10**6)")
    first = subprocess.Popen([sys.executable, "-c", code], env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert _wait_for(lambda: _pids_in(case, "wetbridge-liggghts"), timeout=120)
        with pytest.raises(runner.FolderBusy, match=f"PID {first.pid}"):
            runner.run_chunked(inp.name, 100, cwd=case)
        with pytest.raises(runner.FolderBusy, match=f"PID {first.pid}"):
            runner.run_driver(runner.RUN_INPUT, cwd=case)
        first.send_signal(signal.SIGKILL)
        first.wait(10)
        assert _wait_for(lambda: not _pids_in(case, "wetbridge-liggghts"), timeout=30), "LIGGGHTS outlived its driver"
    finally:
        if first.poll() is None:
            first.kill()


@needs_dem
def test_dem_error_is_a_failure_not_an_interruption(tmp_path):
    """A LIGGGHTS input error is a deterministic failure (DemError with the error line), and an
    input without the fresh-start markers is refused before LIGGGHTS starts."""
    case = tmp_path / "bad"
    inp = _bed(case)
    inp.write_text(inp.read_text() + "fix nonsense all no_such_style\n")
    with pytest.raises(runner.DemError, match="ERROR") as err:
        runner.run_chunked(inp.name, 100, cwd=case, progress=lambda line: None)
    assert not isinstance(err.value, runner.RunInterrupted)
    inp.write_text(inp.read_text().replace(runner.FRESH, "#").replace(runner.END, "#"))
    with pytest.raises(runner.DemError, match="no '# wetbridge: fresh'"):
        runner.run_chunked(inp.name, 100, cwd=case)


def test_progress_line_names_case_position_cpu_and_time_left():
    lines = []
    bar = procs.Progress("c", "t+", 10.0, start=2.0, every=0.0, out=lines.append)
    bar.t0 -= 30.0                      # 30 s for t+ 2 -> 5: 10 s per t+ -> 50 s left
    bar.maybe(5.0, 12.5)
    assert len(lines) == 1
    assert lines[0].startswith("progress c: t+ 5 of 10 (50.0%), CPU 12.5 s, elapsed 30 s, left ~5")
    assert "left ~50 s" in lines[0]


def test_signal_names_and_kinds():
    assert procs.signal_name(-9) == "SIGKILL" and procs.signal_name(15) == "SIGTERM"
    assert procs.is_interruption(-9) and procs.is_interruption(-15)
    assert not procs.is_interruption(-11) and not procs.is_interruption(1) and not procs.is_interruption(0)


def test_folder_lock_refuses_a_live_owner_and_takes_over_a_dead_one(tmp_path):
    """The lock names the live owner's PID (also a second lock in the same process); a lock whose
    owner is gone, or whose PID now belongs to another process (other start time), is taken over."""
    with procs.FolderLock(tmp_path, what="test") as lock:
        with pytest.raises(procs.FolderBusy, match=f"PID {os.getpid()} "):
            procs.FolderLock(tmp_path).acquire()
        child = subprocess.Popen(["sleep", "30"])
        try:
            lock.add(child.pid, role="solver")
            rec = json.loads((tmp_path / procs.LOCK_NAME).read_text())
            assert [o["pid"] for o in rec["owners"]] == [os.getpid(), child.pid]
            assert rec["owners"][1]["start_time"] == procs.start_time(child.pid)
        finally:
            child.kill()
            child.wait()
    assert not (tmp_path / procs.LOCK_NAME).exists()
    dead = subprocess.Popen(["true"])
    dead.wait()
    recycled = {"pid": os.getpid(), "start_time": procs.start_time(os.getpid()) - 1, "role": "driver"}
    (tmp_path / procs.LOCK_NAME).write_text(json.dumps({"host": __import__("socket").gethostname(), "owners": [
        {"pid": dead.pid, "start_time": 1, "role": "driver"}, recycled]}))
    with procs.FolderLock(tmp_path):
        pass
