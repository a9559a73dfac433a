"""The cluster path against a real SLURM: a single-node cluster (Debian's slurm-wlm and munge,
installed by `workflow/install.sh system`) started by the fixture from its own configuration in a
temporary folder (munged, slurmctld -D, slurmd -D; no systemd, no accounting database), a study of
one DNS case, its closure fit and a 2-rank DEM bed submitted through workflow/profiles/slurm, and
the results compared with the same study run locally. The daemons are stopped at the end, also
when a test fails (their process groups, by the fixture's finalizer)."""
import functools
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

import pandas as pd
import pytest
import yaml
from pathlib import Path

from conftest import REPO

pytestmark = [pytest.mark.openfoam, pytest.mark.liggghts, pytest.mark.slurm, pytest.mark.slow]

DAEMONS = ("munged", "slurmctld", "slurmd")
MUNGE_SOCKET = Path("/run/munge/munge.socket.2")
BUILD = [REPO / "build" / f for f in ("libwetbridge_liggghts.so", "wetbridge-liggghts")]

#: the smallest scenes of each stage: a coarse Cartesian DNS case (stock interFoam, long enough for
#: a filling-model fit of 9 samples after t+ = 0.3), a 4^3 bed on 2 ranks
STUDY = {
    "study": {"name": "slurmcheck", "results": "res"},
    "analysis": {"enabled": False},
    "dns": {"enabled": True,
            "defaults": {"R1": 1.0, "R2": 1.0, "h1": 0.1, "h2": 0.1, "S": 0.01, "Re": 1.0, "rho_ratio": 100.0,
                         "mu_ratio": 50.0, "mesh_type": "cartesian", "dx_over_h": 0.5, "dt": 5.0e-3,
                         "domain": 2.0, "t_end": 0.7, "sample_interval": 0.05},
            "cases": [{"name": "tiny"}],
            "run": {"wall_limit": 600}},
    "closures": {"enabled": True, "kind": "mono", "t_start": 0.3, "min_points": 5},
    "dem": {"enabled": True,
            "bed": {"enabled": True, "model": "C", "n_side": 4, "steps": 400, "vtk_every": 0, "nprocs": 2}},
}
TARGETS = ["res/dns/tiny/bridge.csv", "res/dns/tiny/case.json", "res/closures/case_fits.csv",
           "res/dem/bed/bed_totals.csv", "res/dem/bed/bed_summary.json"]
#: the jobs that would build the native parts: never run here (the test uses the build in place)
BUILD_RULES = ("dem_build", "dns_solver")


def _missing():
    if os.geteuid() != 0:
        return "not root: the test starts munged, slurmctld and slurmd itself"
    absent = [d for d in DAEMONS + ("sbatch", "squeue") if shutil.which(d) is None]
    if absent:
        return f"{', '.join(absent)} not installed (workflow/install.sh system installs slurm-wlm and munge)"
    if not all(f.is_file() for f in BUILD):
        return "the LIGGGHTS extension is not built (workflow/install.sh native)"
    return None


def _free_ports(n):
    socks = [socket.socket() for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def _write_config(root, accounting):
    host = socket.gethostname().split(".")[0]
    ctld_port, d_port = _free_ports(2)
    mem_mb = int(int(re.search(r"MemTotal:\s+(\d+)", open("/proc/meminfo").read()).group(1)) / 1024 * 0.8)
    for d in ("state", "spool", "log", "munge"):
        (root / d).mkdir(mode=0o700, exist_ok=True)
    lines = [
        "ClusterName=wetbridgeci", f"SlurmctldHost={host}(127.0.0.1)", "SlurmUser=root", "SlurmdUser=root",
        "AuthType=auth/munge", "CredType=cred/munge",
        f"SlurmctldPort={ctld_port}", f"SlurmdPort={d_port}",
        f"StateSaveLocation={root}/state", f"SlurmdSpoolDir={root}/spool",
        f"SlurmctldPidFile={root}/slurmctld.pid", f"SlurmdPidFile={root}/slurmd.pid",
        f"SlurmctldLogFile={root}/log/slurmctld.log", f"SlurmdLogFile={root}/log/slurmd.log",
        # no cgroups (a container may not delegate them): processes tracked by their parent ids
        "ProctrackType=proctrack/linuxproc", "TaskPlugin=task/none",
        "SelectType=select/cons_tres", "SelectTypeParameters=CR_Core_Memory",
        "MpiDefault=pmix", "SlurmdParameters=config_overrides", "ReturnToService=2",
        # finished jobs stay visible to squeue for 5 min (the plugin uses squeue only if >= 120 s)
        "MinJobAge=300",
        # slurmd fetches this file from slurmctld and links it at /run/slurm/conf: the srun of a job
        # step finds it there (the executor's job step drops SLURM_CONF from the job's environment)
        "SlurmctldParameters=enable_configless",
        "JobAcctGatherType=jobacct_gather/none", "JobCompType=jobcomp/none",
        f"AccountingStorageType={'accounting_storage/slurmdbd' if accounting else 'accounting_storage/none'}",
        # 4 CPUs at least (oversubscribed on a 2-core machine): the DNS job and the 2-rank bed run at once
        f"NodeName={host} NodeAddr=127.0.0.1 CPUs={max(4, os.cpu_count() or 1)} RealMemory={mem_mb} State=UNKNOWN",
        "PartitionName=ci Nodes=ALL Default=YES MaxTime=INFINITE State=UP",
    ]
    (root / "slurm.conf").write_text("\n".join(lines) + "\n")
    (root / "cgroup.conf").write_text("CgroupPlugin=autodetect\nIgnoreSystemd=yes\n")  # unused (linuxproc)
    return root / "slurm.conf", ctld_port


class Cluster:
    """The daemons of one single-node cluster, each in its own process group."""

    def __init__(self, root):
        self.root, self.procs = root, []
        self.conf, self.port = _write_config(root, accounting=False)
        self.env = {**os.environ, "SLURM_CONF": str(self.conf)}

    def _start(self, name, cmd, env=None):
        log = open(self.root / "log" / f"{name}.out", "w")
        self.procs.append((name, subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env or self.env,
                                                  start_new_session=True)))

    def start(self):
        r = self.root
        # munge's default socket: slurmd asks slurmctld for its configuration before it has read one
        MUNGE_SOCKET.parent.mkdir(mode=0o755, parents=True, exist_ok=True)
        if MUNGE_SOCKET.exists():
            MUNGE_SOCKET.unlink()  # a stale socket (a munged of ours would be running: none is)
        self._start("munged", ["munged", "-F", "--force", f"--pid-file={r}/munge/munged.pid",
                               f"--log-file={r}/log/munged.log", f"--seed-file={r}/munge/munged.seed"])
        _wait(MUNGE_SOCKET.exists, 20, "munged's socket")
        self._start("slurmctld", ["slurmctld", "-D", "-f", str(self.conf)])
        self._start("slurmd", ["slurmd", "-D", "--conf-server", f"127.0.0.1:{self.port}"],
                    env={k: v for k, v in self.env.items() if k != "SLURM_CONF"})
        _wait(lambda: self.run(["sinfo", "-h", "-o", "%t"]).stdout.strip() == "idle", 60, "an idle node")

    def run(self, cmd, **kw):
        return subprocess.run(cmd, env=self.env, capture_output=True, text=True, timeout=60, **kw)

    def stop(self):
        if shutil.which("scancel"):
            try:
                self.run(["scancel", "--user", "root"])
            except (subprocess.SubprocessError, OSError):
                pass
        for _, p in reversed(self.procs):
            _killpg(p, signal.SIGTERM)
        deadline = time.monotonic() + 15
        for _, p in reversed(self.procs):
            try:
                p.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                _killpg(p, signal.SIGKILL)
                p.wait(timeout=10)
        link = Path("/run/slurm/conf")  # slurmd's link to the configuration it fetched (ours)
        if link.is_symlink() and str(self.root) in os.readlink(link):
            link.unlink()

    def alive(self):
        return [n for n, p in self.procs if p.poll() is None]

    def logs(self):
        return "\n".join(f"--- {f.name}\n" + f.read_text()[-2000:] for f in sorted((self.root / "log").iterdir()))


def _killpg(p, sig):
    try:
        os.killpg(p.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def _wait(cond, timeout, what):
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            raise TimeoutError(f"no {what} after {timeout} s")
        time.sleep(0.5)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory, request):
    why = _missing()
    if why:
        pytest.skip(why)
    c = Cluster(tmp_path_factory.mktemp("slurm"))
    request.addfinalizer(c.stop)  # also when start() or a test fails
    try:
        c.start()
    except TimeoutError as exc:
        pytest.fail(f"{exc}\n{c.logs()}")
    yield c


def _snakemake_cmd(cwd, args):
    """snakemake on the study of ``cwd`` for TARGETS, without the rules that build the native parts."""
    return [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), *TARGETS, *args,
            "--allowed-rules", *[r for r in _rules() if r not in BUILD_RULES], "--config", f"study={cwd / 'study.yaml'}"]


@functools.lru_cache(maxsize=None)
def _rules():
    with tempfile.TemporaryDirectory() as d:
        out = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "--list-rules"],
                             cwd=d, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    return tuple(ln.strip() for ln in out.stdout.splitlines() if re.fullmatch(r"\s*\w+\s*", ln))


def _study_dir(path):
    path.mkdir()
    (path / "study.yaml").write_text(yaml.safe_dump(STUDY, sort_keys=False))
    return path


def _same_tables(a, b, rtol):
    ta, tb = pd.read_csv(a), pd.read_csv(b)
    assert list(ta.columns) == list(tb.columns) and len(ta) == len(tb), (a, b)
    num = ta.select_dtypes("number").columns
    pd.testing.assert_frame_equal(ta[num], tb[num], rtol=rtol, atol=0.0, check_dtype=False)
    rest = [c for c in ta.columns if c not in num]
    assert ta[rest].astype(str).equals(tb[rest].astype(str)), (a, rest)


def test_study_through_slurm_equals_the_local_run(cluster, tmp_path):
    """Through the profile as it is (its status command: squeue, on a cluster without accounting)."""
    local = _study_dir(tmp_path / "local")
    slurm = _study_dir(tmp_path / "slurm")
    env = {**cluster.env, "PYTHONPATH": str(REPO / "src")}
    # the local run beside the cluster's (its jobs have the same inputs, code and build)
    loc = subprocess.Popen(_snakemake_cmd(local, ["--cores", "2"]), cwd=local, env=env, stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True)
    t0 = time.monotonic()
    proc = subprocess.run(_snakemake_cmd(slurm, [
        "--profile", str(REPO / "workflow/profiles/slurm"), "--slurm-no-account",
        "--slurm-init-seconds-before-status-checks", "5", "--slurm-keep-successful-logs", "--latency-wait", "5",
        "--verbose"]), cwd=slurm, env=env, capture_output=True, text=True, timeout=900)
    wall = time.monotonic() - t0
    out = proc.stdout + proc.stderr
    loc_out = loc.communicate(timeout=600)[0]
    assert loc.returncode == 0, loc_out[-3000:]
    assert proc.returncode == 0, out[-4000:] + cluster.logs()
    print(f"SLURM run: {wall:.0f} s wall")

    # every job went through sbatch: the DNS chain as one group job, the fit, the 2-rank bed
    sbatch = [ln.strip() for ln in out.splitlines() if "sbatch " in ln and "--parsable" in ln]
    for ln in sbatch:
        print(ln)
    bed = [ln for ln in sbatch if "rule_dem_bed" in ln]
    assert len(bed) == 1 and "--ntasks=2" in bed[0] and "--cpus-per-task=1" in bed[0], sbatch
    dns = [ln for ln in sbatch if "group_dns_case" in ln or "dns_case" in ln]
    assert len(dns) == 1, sbatch  # render, mesh, initialise, run, extract: one job
    assert re.search(r" -t '?(\d+)", dns[0]) and int(re.search(r" -t '?(\d+)", dns[0]).group(1)) > 600 / 60
    assert any("rule_closures_fit_cases" in ln for ln in sbatch), sbatch
    assert "squeue" in out and "Falling back to 'sacct'" not in out  # the profile's status command

    # the bed ran on 2 MPI ranks started by srun (the job's tasks), not by mpirun
    bed_log = (slurm / "res/dem/bed/case/log.liggghts")
    log_text = bed_log.read_text() if bed_log.exists() else ""
    assert "2 by 1 by 1 MPI processor grid" in log_text or "1 by 1 by 2 MPI processor grid" in log_text \
        or "1 by 2 by 1 MPI processor grid" in log_text, log_text[-1500:]

    # results equal the local run's. Same binaries, inputs and rank count on the same CPU type: the
    # solvers are deterministic, so only round-off of a different CPU (x86-64 libm) could differ;
    # rtol 1e-9 allows that and nothing else
    for f in ("res/dns/tiny/bridge.csv", "res/closures/case_fits.csv", "res/dem/bed/bed_totals.csv"):
        _same_tables(local / f, slurm / f, rtol=1e-9)
    for f in ("res/dem/bed/bed_summary.json",):
        a, b = json.loads((local / f).read_text()), json.loads((slurm / f).read_text())
        assert a.keys() == b.keys()
        for k in set(a) - {"cpu_s", "wall_s", "particle_steps_per_s"}:  # not the timings
            if isinstance(a[k], float):
                assert b[k] == pytest.approx(a[k], rel=1e-9), k
    assert (slurm / ".snakemake/slurm_logs").is_dir()


def test_the_daemons_are_stopped_by_the_finalizer(tmp_path):
    """A cluster started and stopped: no daemon of it is left (the module fixture stops the same way)."""
    why = _missing()
    if why:
        pytest.skip(why)
    c = Cluster(tmp_path)
    try:
        c.start()
        assert c.alive() == list(DAEMONS)
    finally:
        c.stop()
    assert c.alive() == []
    pids = {p.pid for _, p in c.procs}
    leftover = subprocess.run(["pgrep", "-f", str(c.conf)], capture_output=True, text=True).stdout.split()
    assert not (pids & {int(x) for x in leftover})
