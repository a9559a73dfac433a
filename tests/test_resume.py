"""Interrupted runs are not results and resume; one solver per folder; the solver dies with its
driver. Real interFoam and LIGGGHTS on tiny cases (wetbridge.procs, wetbridge.dns.run,
wetbridge.dem.runner.run_chunked)."""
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
from test_dns_run import TINY, prepare

from wetbridge import procs
from wetbridge.dem import inputs, runner, scenes
from wetbridge.dns.run import run_case

HAVE_FOAM = Path("/usr/bin/interFoam").exists()
needs_foam = pytest.mark.skipif(not HAVE_FOAM, reason="OpenFOAM not installed")
needs_dem = pytest.mark.skipif(not runner.extension_available(), reason="LIGGGHTS extension not built")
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


def _log_time(case: Path) -> float:
    """Last ``Time =`` of the case's interFoam log (0 if none yet)."""
    try:
        lines = [ln for ln in (case / "log.interFoam").read_text(errors="replace").splitlines() if ln.startswith("Time = ")]
    except FileNotFoundError:
        return 0.0
    return float(lines[-1].split()[-1]) if lines else 0.0


# ------------------------------------------------------------------ DNS through Snakemake
DNS_DEFAULTS = {**{k: v for k, v in TINY.items()}, "t_end": 2.0, "sample_interval": 0.05}


def _study(tmp_path, run=None):
    study = {"study": {"name": "resume", "results": "res"}, "analysis": {"enabled": False},
             "closures": {"enabled": False}, "dem": {"enabled": False},
             "dns": {"enabled": True, "cases": [{"name": "c"}], "verification": {"dx_over_h": []},
                     "defaults": DNS_DEFAULTS, "run": {"poll": 0.2, "restart_every": 1.0, **(run or {})}}}
    cfg = tmp_path / "study.yaml"
    cfg.write_text(yaml.safe_dump(study))
    return ["-m", "snakemake", "-s", str(REPO / "Snakefile"), "--cores", "1", "-d", str(tmp_path),
            "--configfile", str(cfg), "--rerun-incomplete"]


@needs_foam
def test_killed_interfoam_resumes_with_the_same_snakemake_command(tmp_path):
    """SIGKILL to interFoam at t+ >= 1 of 2: the job fails (no run_status.json, the reason in
    run_interrupted.json), the same snakemake command resumes from the last restart fields
    (written every restart_every = 1 CPU s) and the extracted series is continuous and equal to an
    uninterrupted run of the same scene. Tolerance: rel 1e-6 on V_b and the film liquids: the
    restart fields are ASCII with 10 significant digits (writePrecision 10), so the resumed run
    starts 1e-10 off and the tiny case does not amplify that beyond ~1e-8 (measured)."""
    cmd = [sys.executable] + _study(tmp_path)
    case = tmp_path / "res/dns/work/c"
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert _wait_for(lambda: _log_time(case) >= 1.0, timeout=90), "interFoam did not reach t+ 1"
        pids = _pids_in(case, "interFoam")
        assert len(pids) == 1
        restarts = [p.name for p in case.iterdir() if p.name[0].isdigit() and p.name != "0"]
        assert restarts, "no restart fields written before the kill"
        os.kill(pids[0], signal.SIGKILL)
        out = proc.communicate(timeout=60)[0]
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode != 0, out[-2000:]
    assert not (case / "run_status.json").exists()
    intr = json.loads((case / "run_interrupted.json").read_text())
    assert intr["status"] == "interrupted" and "SIGKILL" in intr["reason"], intr
    assert 0 < intr["t_last_written_plus"] < 2.0
    again = subprocess.run(cmd, cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=120)
    assert again.returncode == 0, again.stderr[-3000:]
    assert "Nothing to be done" not in again.stdout + again.stderr
    st = json.loads((tmp_path / "res/dns/c/status.json").read_text())
    assert st["status"] == "ok" and st["resumed_from_t_plus"] == pytest.approx(intr["t_last_written_plus"]), st
    assert not (case / "run_interrupted.json").exists()
    frame = pd.read_csv(tmp_path / "res/dns/c/bridge.csv")
    t = frame["t_plus"].to_numpy()
    assert t[-1] == pytest.approx(2.0) and (np.diff(t) > 0).all()
    assert np.diff(t) == pytest.approx(0.05, abs=1e-6)       # continuous: every sample once
    # the same scene run without interruption
    from wetbridge.dns.extract import extract_case

    s, ref_case = prepare(tmp_path / "ref", "c", **DNS_DEFAULTS)
    assert run_case(ref_case, poll=0.2, restart_every=0)["status"] == "ok"
    ref = extract_case(ref_case)
    assert len(ref) == len(frame)
    for col in ("V_b_plus", "L_p1_plus", "L_p2_plus"):
        assert frame[col].to_numpy() == pytest.approx(ref[col].to_numpy(), rel=1e-6), col


@needs_foam
def test_second_run_in_a_folder_is_refused_and_the_solver_dies_with_its_driver(tmp_path):
    """While dns_run.py runs a case, a second dns_run.py on that folder stops at once naming the
    owner's PID (exit 4, no solver started); SIGKILL to the first driver takes its interFoam
    with it (PR_SET_PDEATHSIG), and the folder is free again (a stale lock is taken over)."""
    s, case = prepare(tmp_path, "c", **{**TINY, "t_end": 50.0})
    args = [sys.executable, str(REPO / "scripts/dns_run.py"), str(case), json.dumps({"poll": 0.2})]
    first = subprocess.Popen(args, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        solver = _wait_for(lambda: _pids_in(case, "interFoam"), timeout=30)
        assert solver and len(solver) == 1
        second = subprocess.run(args, env=ENV, capture_output=True, text=True, timeout=30)
        assert second.returncode == 4, second.stdout + second.stderr
        assert f"PID {first.pid}" in second.stderr
        assert _pids_in(case, "interFoam") == solver                 # no second solver
        first.send_signal(signal.SIGKILL)
        first.wait(10)
        assert _wait_for(lambda: not _pids_in(case, "interFoam"), timeout=5), "interFoam outlived its driver"
    finally:
        if first.poll() is None:
            first.kill()
    assert not (case / "run_status.json").exists()
    st = run_case(case, poll=0.2, wall_limit=3)                    # the stale lock does not block
    assert st["status"] == "interrupted" and st["resumed_from_t_plus"] is None or st["resumed_from_t_plus"] >= 0


@needs_foam
def test_killed_snakemake_takes_the_solver_with_it(tmp_path):
    """snakemake killed with SIGKILL (its jobs are not told): the driver sees its snakemake die,
    stops interFoam with its fields written, records the interruption and leaves no result."""
    cmd = [sys.executable] + _study(tmp_path, run={"restart_every": 0})
    case = tmp_path / "res/dns/work/c"
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert _wait_for(lambda: _log_time(case) >= 0.3, timeout=90)
        assert len(_pids_in(case, "interFoam")) == 1
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        assert _wait_for(lambda: not _pids_in(case, "interFoam"), timeout=20), "interFoam outlived snakemake"
    finally:
        if proc.poll() is None:
            proc.kill()
    intr = _wait_for(lambda: (case / "run_interrupted.json").exists() and json.loads(
        (case / "run_interrupted.json").read_text()), timeout=10)
    assert intr and "snakemake" in intr["reason"], intr
    assert intr["t_last_written_plus"] > 0.2          # stopAt writeNow: the fields at the stop
    assert not (case / "run_status.json").exists()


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
    assert _wait_for(lambda: (runner._last_chunk(case / "log.liggghts") or 0) >= 4000, timeout=60)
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
    r1 = runner.run_chunked(inp.name, 12000, cwd=case, restart_every=1000, progress=lines.append)
    assert r1["resumed_from"] == last
    assert any(f"resuming from the restart file at step {last}" in ln for ln in lines)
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
        assert _wait_for(lambda: _pids_in(case, "wetbridge-liggghts"), timeout=30)
        with pytest.raises(runner.FolderBusy, match=f"PID {first.pid}"):
            runner.run_chunked(inp.name, 100, cwd=case)
        with pytest.raises(runner.FolderBusy, match=f"PID {first.pid}"):
            runner.run_driver(runner.RUN_INPUT, cwd=case)
        first.send_signal(signal.SIGKILL)
        first.wait(10)
        assert _wait_for(lambda: not _pids_in(case, "wetbridge-liggghts"), timeout=5), "LIGGGHTS outlived its driver"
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
