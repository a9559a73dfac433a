"""The cluster path against a real SLURM: a single-node cluster (Debian's slurm-wlm and munge,
installed by `workflow/install.sh slurmtest`, which `make test` runs as root) started by the fixture from its own configuration in a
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
from wetbridge.cluster import dem_job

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


def _missing(accounting=False):
    if os.geteuid() != 0:
        return "not root: the test starts munged, slurmctld and slurmd itself"
    absent = [d for d in DAEMONS + ("sbatch", "squeue") if shutil.which(d) is None]
    if absent:
        return f"{', '.join(absent)} not installed (as root, `make test` installs them: workflow/install.sh slurmtest)"
    if accounting:
        absent = [d for d in ("slurmdbd", "sacctmgr", "mariadbd", "mariadb-install-db") if shutil.which(d) is None]
        if absent:
            return f"{', '.join(absent)} not installed (as root, `make test` installs them: workflow/install.sh slurmtest)"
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
    """slurm.conf (+ slurmdbd.conf with ``accounting``) in ``root``; returns its path and ports."""
    host = socket.gethostname().split(".")[0]
    ctld_port, d_port, dbd_port, db_port = _free_ports(4)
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
        "AccountingStorageType=accounting_storage/none" if not accounting else
        f"AccountingStorageType=accounting_storage/slurmdbd\nAccountingStorageHost=localhost\n"
        f"AccountingStoragePort={dbd_port}",
        # 4 CPUs at least (oversubscribed on a 2-core machine): the DNS job and the 2-rank bed run at once
        f"NodeName={host} NodeAddr=127.0.0.1 CPUs={max(4, os.cpu_count() or 1)} RealMemory={mem_mb} State=UNKNOWN",
        "PartitionName=ci Nodes=ALL Default=YES MaxTime=INFINITE State=UP",
    ]
    (root / "slurm.conf").write_text("\n".join(lines) + "\n")
    (root / "cgroup.conf").write_text("CgroupPlugin=autodetect\nIgnoreSystemd=yes\n")  # unused (linuxproc)
    if accounting:  # slurmdbd on a MariaDB server of its own (TCP on 127.0.0.1, root without password)
        dbd = root / "slurmdbd.conf"
        dbd.write_text("\n".join([
            "AuthType=auth/munge", "DbdHost=localhost", f"DbdPort={dbd_port}", "SlurmUser=root",
            f"LogFile={root}/log/slurmdbd.log", f"PidFile={root}/slurmdbd.pid",
            "StorageType=accounting_storage/mysql", "StorageHost=127.0.0.1", f"StoragePort={db_port}",
            "StorageUser=root", "StorageLoc=slurm_acct_db"]) + "\n")
        dbd.chmod(0o600)  # slurmdbd refuses a readable one
    return root / "slurm.conf", {"ctld": ctld_port, "db": db_port}


class Cluster:
    """The daemons of one single-node cluster, each in its own process group."""

    def __init__(self, root, accounting=False):
        self.root, self.procs, self.accounting = root, [], accounting
        self.conf, self.ports = _write_config(root, accounting)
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
        if self.accounting:
            self._start_accounting()
        self._start("slurmctld", ["slurmctld", "-D", "-f", str(self.conf)])
        self._start("slurmd", ["slurmd", "-D", "--conf-server", f"127.0.0.1:{self.ports['ctld']}"],
                    env={k: v for k, v in self.env.items() if k != "SLURM_CONF"})
        _wait(lambda: self.run(["sinfo", "-h", "-o", "%t"]).stdout.strip() == "idle", 60, "an idle node")

    def _start_accounting(self):
        r, db = self.root, self.root / "db"
        init = subprocess.run(["mariadb-install-db", f"--datadir={db}", "--user=root", "--skip-test-db",
                               "--auth-root-authentication-method=normal"], capture_output=True, text=True,
                              timeout=120)
        assert init.returncode == 0, init.stdout[-2000:] + init.stderr[-2000:]
        self._start("mariadbd", ["mariadbd", "--no-defaults", f"--datadir={db}", "--user=root",
                                 f"--socket={r}/mysql.sock", f"--port={self.ports['db']}", "--bind-address=127.0.0.1",
                                 f"--pid-file={r}/mysqld.pid", f"--log-error={r}/log/mariadbd.log"])
        _wait(lambda: (r / "mysql.sock").exists(), 60, "MariaDB's socket")
        self._start("slurmdbd", ["slurmdbd", "-D"], env={**self.env, "SLURM_CONF": str(self.conf)})
        # the cluster, an account and root in it (the plugin finds the account with sacctmgr)
        for cmd in (["sacctmgr", "-i", "add", "cluster", "wetbridgeci"],
                    ["sacctmgr", "-i", "add", "account", "ci", "Cluster=wetbridgeci"],
                    ["sacctmgr", "-i", "add", "user", "root", "Account=ci", "DefaultAccount=ci"]):
            _wait(lambda: _added(self.run(cmd)), 60, f"slurmdbd answering {' '.join(cmd)}")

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


def _added(proc):
    """sacctmgr added it (or had it already: a retry after slurmdbd came up)."""
    return proc.returncode == 0 or "Nothing new added" in proc.stdout + proc.stderr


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


def _cluster(tmp_path_factory, request, accounting):
    why = _missing(accounting)
    if why:
        pytest.skip(why)
    c = Cluster(tmp_path_factory.mktemp("slurmdb" if accounting else "slurm"), accounting)
    request.addfinalizer(c.stop)  # also when start() or a test fails
    try:
        c.start()
    except (TimeoutError, AssertionError) as exc:
        pytest.fail(f"{exc}\n{c.logs()}")
    return c


@pytest.fixture
def cluster(tmp_path_factory, request):
    """A cluster without accounting (no slurmdbd): sacct cannot tell a job's state."""
    return _cluster(tmp_path_factory, request, accounting=False)


@pytest.fixture
def accounting_cluster(tmp_path_factory, request):
    """A cluster with accounting: slurmdbd on a MariaDB server of its own, sacct answers."""
    return _cluster(tmp_path_factory, request, accounting=True)


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    """The study run locally (started when first asked for; the cluster runs go on beside it)."""
    why = _missing()
    if why:
        pytest.skip(why)
    local = _study_dir(tmp_path_factory.mktemp("local") / "local")
    proc = subprocess.Popen(_snakemake_cmd(local, ["--cores", "2"]), cwd=local,
                            env={**os.environ, "PYTHONPATH": str(REPO / "src")}, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    done = {}

    def wait():
        if not done:
            done["out"] = proc.communicate(timeout=900)[0]
            assert proc.returncode == 0, done["out"][-3000:]
        return local

    yield wait
    if proc.poll() is None:
        _killpg(proc, signal.SIGTERM)
        proc.kill()


def _snakemake_cmd(cwd, args, targets=TARGETS):
    """snakemake on the study of ``cwd`` for ``targets``, without the rules that build the native parts."""
    return [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), *targets, *args,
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


def _through_slurm(c, workdir, targets, extra=()):
    """The targets through the profile on cluster ``c``: (completed process, its output, wall s, sbatch lines)."""
    env = {**c.env, "PYTHONPATH": str(REPO / "src")}
    t0 = time.monotonic()
    proc = subprocess.run(_snakemake_cmd(workdir, [
        "--profile", str(REPO / "workflow/profiles/slurm"), *extra, "--slurm-init-seconds-before-status-checks", "5",
        "--slurm-keep-successful-logs", "--latency-wait", "5", "--verbose"], targets), cwd=workdir, env=env,
        capture_output=True, text=True, timeout=900)
    wall = time.monotonic() - t0
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-4000:] + c.logs()
    sbatch = [ln.split("sbatch call: ", 1)[1].strip() for ln in out.splitlines() if "sbatch call: sbatch " in ln]
    print(f"through SLURM: {wall:.0f} s wall")
    for ln in sbatch:
        print(ln)
    return out, sbatch


def _same_bed(local, slurm):
    _same_tables(local / "res/dem/bed/bed_totals.csv", slurm / "res/dem/bed/bed_totals.csv", rtol=1e-9)
    a, b = (json.loads((d / "res/dem/bed/bed_summary.json").read_text()) for d in (local, slurm))
    assert a.keys() == b.keys()
    for k in set(a) - {"cpu_s", "wall_s", "particle_steps_per_s"}:  # not the timings
        assert b[k] == (pytest.approx(a[k], rel=1e-9) if isinstance(a[k], float) else a[k]), k
    # 2 MPI ranks, started by srun as the job's tasks (not by mpirun inside one task)
    log = (slurm / "res/dem/bed/case/log.liggghts").read_text()
    assert re.search(r"\b(2 by 1 by 1|1 by 2 by 1|1 by 1 by 2) MPI processor grid", log), log[-1500:]


def test_study_through_slurm_without_accounting_equals_the_local_run(cluster, local_run, tmp_path):
    """No slurmdbd: the profile's status command (squeue) sees every job finish. A DNS case (its
    chain one job), its closure fit and a 2-rank bed, equal to the local run."""
    slurm = _study_dir(tmp_path / "slurm")
    out, sbatch = _through_slurm(cluster, slurm, TARGETS, ["--slurm-no-account"])
    assert "command=squeue" in out and "Falling back to 'sacct'" not in out
    bed = [ln for ln in sbatch if "rule_dem_bed" in ln]
    assert len(bed) == 1 and "--ntasks=2" in bed[0] and "--cpus-per-task=1" in bed[0], sbatch
    dns = [ln for ln in sbatch if "group_dns_case" in ln]
    assert len(dns) == 1 and len(sbatch) == 3, sbatch  # render, mesh, initialise, run, extract: one job
    minutes = int(re.search(r" -t '?(\d+)", dns[0]).group(1))
    assert minutes > STUDY["dns"]["run"]["wall_limit"] / 60 + 1  # the run's own limit comes first
    assert any("rule_closures_fit_cases" in ln for ln in sbatch), sbatch
    assert list((slurm / ".snakemake/slurm_logs").iterdir())

    # results equal the local run's. Same binaries, inputs and rank count: the solvers are
    # deterministic, so only the round-off of another CPU type (x86-64 libm) could differ on a
    # real cluster; rtol 1e-9 allows that and nothing else
    local = local_run()
    for f in ("res/dns/tiny/bridge.csv", "res/closures/case_fits.csv"):
        _same_tables(local / f, slurm / f, rtol=1e-9)
    _same_bed(local, slurm)


def test_bed_through_slurm_with_accounting_and_sacct_equals_the_local_run(accounting_cluster, local_run, tmp_path):
    """With slurmdbd: the plugin's sacct status path; the account given as the README says, with
    --set-resources (the plugin's own guess runs `sacct -1`, which SLURM 22.05 does not know), and
    the profile's other resources kept."""
    slurm = _study_dir(tmp_path / "slurm")
    out, sbatch = _through_slurm(accounting_cluster, slurm, TARGETS[3:], [
        "--slurm-status-command", "sacct", "--set-resources", "dem_bed:slurm_account=ci"])
    line = sbatch[0].replace("'", "")
    bed = STUDY["dem"]["bed"]
    job = dem_job(bed["n_side"] ** 3, bed["steps"], bed["nprocs"])  # the profile's sizes, not replaced
    assert len(sbatch) == 1 and "-A ci" in line, sbatch
    assert f" -t {job['runtime']} " in line and f"--mem {job['mem_mb']} " in line, sbatch
    assert "command=sacct" in out
    assert accounting_cluster.run(["sacct", "-X", "-n", "-o", "State"]).stdout.split() == ["COMPLETED"]
    _same_bed(local_run(), slurm)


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
