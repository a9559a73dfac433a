"""Real interFoam runs on tiny cases, shared by the tests through session fixtures (docs/physics.md §2-§3).

Checked together with the extractor (wetbridge.dns.extract): liquid conserved, the bridge
growing from its initial value, both necks found, L_p1 + L_p2 + V_b = total, the mirror-
symmetric half mesh reproducing the full mesh, a diverging case recorded as failed (and turned
into "failed" outputs and failures.csv), a run killed half-way resuming from its last written
time, and film rupture stopping a case built to rupture.
"""
import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pandas as pd
import pytest

from wetbridge.dns.case import initialise_case, render_case, render_mesh_case
from wetbridge.dns.foam import read_dat
from wetbridge.dns.run import run_case
from wetbridge.dns.solver import make_mesh
from wetbridge.dns.scene import Scene

pytestmark = [pytest.mark.openfoam,
              pytest.mark.skipif(shutil.which("interFoam") is None, reason="OpenFOAM not installed")]

TINY = dict(mesh_type="cartesian", h1=0.1, h2=0.1, S=0.01, dx_over_h=0.5, domain=2.0, t_end=1.0, sample_interval=0.05)
# TINY with the Scene defaults a config must state (wetbridge.dns.REQUIRED_KEYS), as a case row
TINY_STATED = {"R1": 1.0, "R2": 1.0, "Re": 1.0, "rho_ratio": 100.0, "mu_ratio": 50.0, "dt": 5.0e-3, **TINY}


def prepare(root, name, **kw):
    s = Scene(name=name, **kw)
    mesh = root / f"mesh_{s.mesh_key()}"
    if not (mesh / "constant/polyMesh/owner").exists():
        render_mesh_case(s, mesh)
        make_mesh(mesh)
    case = root / name
    render_case(s, case)
    initialise_case(s, case, mesh)
    return s, case


def log_time(case: Path) -> float:
    """Last ``Time =`` of the case's interFoam log (0 if none yet)."""
    try:
        lines = [ln for ln in (case / "log.interFoam").read_text(errors="replace").splitlines() if ln.startswith("Time = ")]
    except FileNotFoundError:
        return 0.0
    return float(lines[-1].split()[-1]) if lines else 0.0


@contextlib.contextmanager
def sigterm_when(cond, every=0.1):
    """SIGTERM to this process (the run's driver, as a batch system or a user sends it) once
    ``cond()`` holds: an interruption triggered by what the solver has written, not by the clock,
    so the run is interrupted at the same point whatever the machine's load. Outside
    :func:`wetbridge.procs.interruptible` (a signal after the run ended) SIGTERM is ignored."""
    done = threading.Event()
    old = signal.signal(signal.SIGTERM, lambda *_: None)

    def watch():
        while not done.wait(every):
            if cond():
                os.kill(os.getpid(), signal.SIGTERM)
                return

    th = threading.Thread(target=watch, daemon=True)
    th.start()
    try:
        yield
    finally:
        done.set()
        th.join()
        signal.signal(signal.SIGTERM, old)


def extract(case):
    from wetbridge.dns.extract import extract_case

    return extract_case(case, return_details=True)


@pytest.fixture(scope="session")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("dns")
    out = {}
    for name, kw in {"full": TINY, "half": {**TINY, "symmetric": True}}.items():
        s, case = prepare(root, name, **kw)
        st = run_case(case, poll=0.5)
        out[name] = (s, case, st, *extract(case))
    return out


def test_runs_finish(runs):
    for name, (s, case, st, df, det) in runs.items():
        assert st["status"] == "ok", st
        assert st["t_reached_plus"] == pytest.approx(s.t_end)
        assert len(df) >= 15


def test_liquid_conserved_and_budget_closes(runs):
    s, case, st, df, det = runs["full"]
    init = json.loads((case / "init.json").read_text())
    tot = df["liquid_total_plus"]
    assert (tot.max() - tot.min()) / tot.iloc[0] < 0.005
    # the solver's total is the initial field's liquid (within the wedge-volume convention)
    assert tot.iloc[0] == pytest.approx(init["liquid_initial"], rel=0.005)
    parts = df["V_b_plus"] + df["L_p1_plus"] + df["L_p2_plus"]
    assert ((parts - tot).abs() / tot).max() < 0.02


def test_bridge_grows_and_necks_found(runs):
    s, case, st, df, det = runs["full"]
    init = json.loads((case / "init.json").read_text())
    V0 = init["ring"]["V_overlap"]  # the ring liquid: a lower bound of the initial bridge
    assert df["V_b_plus"].iloc[-1] > df["V_b_plus"].iloc[0] > 0.5 * V0
    assert df["V_b_plus"].iloc[-1] > 1.5 * df["V_b_plus"].iloc[0]
    for k in (1, 2):
        ang = df[f"neck{k}_angle_deg"]
        assert ang.notna().all() and (ang > 5).all() and (ang < 90).all()
        # the film thins at the neck (before a dip forms the neck is the meniscus foot, at h1)
        assert (df[df["t_plus"] >= 0.25][f"h_neck{k}_plus"] < s.h1).all()
        assert df[f"h_neck{k}_plus"].iloc[-1] < 0.9 * s.h1
    assert det["rupture_time_plus"] is None


def test_symmetric_pair(runs):
    s, case, st, df, det = runs["full"]
    assert (df["L_p1_plus"] - df["L_p2_plus"]).abs().max() < 0.01 * df["L_p1_plus"].iloc[0]
    sh, caseh, sth, dfh, deth = runs["half"]
    m = df.merge(dfh, on="t_plus", suffixes=("", "_half"))
    assert len(m) >= 15
    # V_b(t) of both is noisy at this coarse grid (the neck jumps between neighbouring minima
    # during the fast stage): compare the last quarter of the run
    late = m[m["t_plus"] >= 0.75 * s.t_end]
    assert (late["V_b_plus"] - late["V_b_plus_half"]).abs().max() < 0.05 * late["V_b_plus"].max()
    assert (late["L_p1_plus"] - late["L_p1_plus_half"]).abs().max() < 0.02 * late["L_p1_plus"].max()
    assert (m["liquid_total_plus"] - m["liquid_total_plus_half"]).abs().max() < 0.005 * m["liquid_total_plus"].max()


def test_divergence_is_recorded_and_turned_into_failed_outputs(tmp_path):
    """The body-fitted mesh diverges with the STOCK interFoam: the run must say so, not raise."""
    s, case = prepare(tmp_path, "bad", **{**TINY, "mesh_type": "bodyfitted", "t_end": 0.2})
    st = run_case(case, poll=0.2, solver="/usr/bin/interFoam")
    assert st["status"] == "failed" and "diverged" in st["reason"]
    out = tmp_path / "results" / "bad"
    subprocess.run([sys.executable, "scripts/dns_finish.py", str(case), str(out)], check=True)
    assert pd.read_csv(out / "bridge.csv").empty
    assert (out / "bridge.png").exists() and (out / "case.json").exists()
    ok = tmp_path / "ok_status.json"
    ok.write_text(json.dumps({"status": "ok"}))
    subprocess.run([sys.executable, "scripts/dns_failures.py", str(tmp_path / "failures.csv"),
                    str(out / "status.json"), str(ok)], check=True)
    f = pd.read_csv(tmp_path / "failures.csv")
    assert list(f["case"]) == ["bad"] and "diverged" in f["reason"][0]


def test_killed_run_resumes_from_last_written_time(tmp_path):
    """SIGTERM to the driver once interFoam is past t+ 0.3 of 2 (the fields of 0.1-0.3 written):
    interrupted with its fields written at the stop, then resumed from there to the end."""
    s, case = prepare(tmp_path, "resume", **{**TINY, "t_end": 2.0, "write_interval": 0.1})
    with sigterm_when(lambda: log_time(case) >= 0.3):
        st = run_case(case, poll=0.2)
    assert st["status"] == "interrupted" and "got SIGTERM" in st["reason"], st    # not a result: resumable
    assert not (case / "run_status.json").exists() and (case / "run_interrupted.json").exists()
    t_kill = st["t_last_written_plus"]
    assert 0.3 <= t_kill < 2.0
    assert t_kill == pytest.approx(st["t_reached_plus"], abs=0.011)   # stopAt writeNow: fields at the stop
    st2 = run_case(case, poll=0.5)
    assert st2["status"] == "ok"
    assert st2["resumed_from_t_plus"] == pytest.approx(t_kill)
    assert st2["t_reached_plus"] == pytest.approx(2.0)
    log = (case / "log.interFoam").read_text()
    assert log.count("Starting time loop") == 2
    st3 = run_case(case, poll=0.2)  # a finished case run again (e.g. rerun by Snakemake) stays "ok"
    assert st3["status"] == "ok" and st3["resumed_from_t_plus"] == pytest.approx(2.0)


def test_wall_limit_interrupts_the_run(tmp_path):
    """The wall limit is an interruption, not a result. A limit of 0.5 s against a run of t+ 50
    (minutes of CPU on any machine): interrupted whatever the load, wherever the solver was."""
    s, case = prepare(tmp_path, "wall", **{**TINY, "t_end": 50.0})
    st = run_case(case, wall_limit=0.5, poll=0.2, stop_grace=10.0)
    assert st["status"] == "interrupted" and "wall time limit" in st["reason"], st
    assert not (case / "run_status.json").exists()
    assert json.loads((case / "run_interrupted.json").read_text())["status"] == "interrupted"
    assert st["t_reached_plus"] < 50.0


def test_rerendered_case_starts_afresh_and_a_foreign_field_is_an_error_not_a_divergence(tmp_path):
    """A case re-rendered with another mesh (its scene changed) must not resume from the old
    run's last time directory: render and initialise clear it. A field file that does not fit
    the mesh is reported as an interFoam error, not as a divergence."""
    s, case = prepare(tmp_path, "c", **{**TINY, "t_end": 0.1, "write_interval": 0.05})
    assert run_case(case, poll=0.2)["status"] == "ok"
    old = sorted(p.name for p in case.iterdir() if p.name not in ("0",) and p.name[0].isdigit())
    assert old, "the first run wrote time directories"
    stale = tmp_path / "stale"
    shutil.copytree(case / old[-1], stale)
    s2, case2 = prepare(tmp_path, "c", **{**TINY, "dx_over_h": 0.4, "t_end": 0.1})   # same dir, finer mesh
    assert not [p for p in case2.iterdir() if p.name[0].isdigit() and p.name != "0"]
    assert not (case2 / "log.interFoam").exists() and not (case2 / "postProcessing").exists()
    st = run_case(case2, poll=0.2)
    assert st["status"] == "ok" and st["resumed_from_t_plus"] is None
    shutil.copytree(stale, case2 / "0.5")          # an old-mesh field where a restart would read it
    st = run_case(case2, poll=0.2)
    assert st["status"] == "failed" and st["reason"].startswith("interFoam error at t+ = 0")
    assert "is not equal to the given value" in st["reason"] and "diverged" not in st["reason"]


def test_extending_t_end_continues_the_run_from_its_last_time(tmp_path):
    """Only t_end changed (dns.case.setup_key equal): render and initialise keep the time
    directories, the run resumes at the old end and the extracted series covers both parts."""
    s, case = prepare(tmp_path, "c", **{**TINY, "t_end": 0.1, "write_interval": 0.1})
    assert run_case(case, poll=0.2)["status"] == "ok"
    first = extract(case)[0]
    n1 = len(first)
    for out in ("case.json", "init.json", "run_status.json"):   # Snakemake deletes a job's outputs first
        (case / out).unlink()
    s2, case2 = prepare(tmp_path, "c", **{**TINY, "t_end": 0.2, "write_interval": 0.1})
    assert (case2 / "0.1").is_dir() and (case2 / "log.interFoam").exists()
    st = run_case(case2, poll=0.2)
    assert st["status"] == "ok" and st["resumed_from_t_plus"] == pytest.approx(0.1)
    assert st["t_reached_plus"] == pytest.approx(0.2)
    frame = extract(case2)[0]
    t = frame["t_plus"].to_numpy()
    assert t[0] == pytest.approx(first["t_plus"].iloc[0]) and t[-1] == pytest.approx(0.2) and (t[1:] > t[:-1]).all()
    assert len(frame) == 2 * n1               # (0, 0.1] and (0.1, 0.2] at the same sampling interval
    assert frame["V_b_plus"].iloc[:n1].to_numpy() == pytest.approx(first["V_b_plus"].to_numpy(), rel=1e-12)
    drift = frame["liquid_total_plus"].max() / frame["liquid_total_plus"].min() - 1
    assert drift < 1e-4


def test_rupture_stops_a_case_built_to_rupture(tmp_path):
    """Thin films (h+ = 0.04, two cells): the film at the neck ruptures within t+ ~ 2 and the
    monitor stops the run there (the thesis's grid-dependent early rupture, Fig. 4.19)."""
    from wetbridge.dns.extract import extract_case

    s, case = prepare(tmp_path, "rupture", h1=0.04, h2=0.04, S=0.0, dx_over_h=0.5, domain=2.0, t_end=8.0,
                      symmetric=True)
    st = run_case(case, poll=0.5, check_every=2.0)
    assert st["status"] == "ok" and st["stop"] == "rupture", st
    assert 0.3 < st["rupture_t_plus"] < 6.0
    assert st["t_reached_plus"] < s.t_end
    df, det = extract_case(case, return_details=True)
    assert det["rupture_time_plus"] is not None
    assert df["t_plus"].iloc[-1] == pytest.approx(det["rupture_time_plus"])  # data after rupture dropped


def test_growth_tolerance_stops_the_run(tmp_path):
    """With a tolerance above any filling rate the monitor stops at its first check."""
    s, case = prepare(tmp_path, "growth", **{**TINY, "t_end": 3.0})
    st = run_case(case, poll=0.3, check_every=1.0, growth_tol=10.0, growth_window=0.2)
    assert st["status"] == "ok" and st["stop"] == "growth", st
    assert st["t_reached_plus"] < 3.0


def test_failing_mesh_stage_is_carried_to_failures_csv(tmp_path):
    """A stage before the run that fails leaves 'failed' outputs, so the DAG (and the sweep) go on."""
    good = Scene(name="meshfail", **TINY)
    case, mesh = tmp_path / "meshfail", tmp_path / "mesh"
    py = sys.executable
    subprocess.run([py, "scripts/dns_prepare.py", "render", str(case), json.dumps(good.to_dict())], check=True)
    broken = {**good.to_dict(), "R1": 2.0}  # R1 > R2: the mesh stage cannot build it
    subprocess.run([py, "scripts/dns_prepare.py", "mesh", str(mesh), json.dumps(broken)], check=True)
    assert "failed" in json.loads((mesh / "mesh.json").read_text())
    subprocess.run([py, "scripts/dns_prepare.py", "init", str(case), str(mesh)], check=True)
    subprocess.run([py, "scripts/dns_run.py", str(case), "{}"], check=True)
    st = json.loads((case / "run_status.json").read_text())
    assert st["status"] == "failed" and st["reason"].startswith("mesh:") and "R1" in st["reason"]
    out = tmp_path / "out"
    subprocess.run([py, "scripts/dns_finish.py", str(case), str(out)], check=True)
    subprocess.run([py, "scripts/dns_failures.py", str(tmp_path / "f.csv"), str(out / "status.json")], check=True)
    f = pd.read_csv(tmp_path / "f.csv")
    assert list(f["stage"]) == ["mesh"]


# ------------------------------------------------------------------ body-fitted: the patched interFoam
# Debian's openfoam 1912.200626-1+b1 computes fvc::reconstruct wrongly in every second cell of a
# non-rectangular mesh (in-place tensor & vector product on a reused vector temporary);
# workflow/openfoam/patch_interfoam.sh makes Foam::reusable<vector, fvPatchField, volMesh> return
# false. The same patch applies to potentialFoam, whose U = fvc::reconstruct(phi) checks the defect
# and the fix directly.
from wetbridge.dns.solver import PATCH_SCRIPT, STOCK_INTERFOAM, patched_interfoam_problem  # noqa: E402

_HDR = "FoamFile { version 2.0; format ascii; class %s; object %s; }\n"


def _patched_copy(src, out):
    r = subprocess.run(["bash", str(PATCH_SCRIPT), src, str(out)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"this OpenFOAM build is not the one the patch is for: {r.stderr.strip()}")
    return out


def _foam_run(cmd, d):
    import os

    env = dict(os.environ, WM_PROJECT_DIR="/usr/share/openfoam")
    r = subprocess.run(cmd, cwd=d, env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-1500:]


def _uniform_flow_case(d, shift):
    """A 6 x 8 cell block, its top and bottom raised by ``shift`` at x = 1 (parallelogram cells)."""
    d.mkdir(parents=True)
    for sub in ("system", "0", "constant"):
        (d / sub).mkdir()
    (d / "system/blockMeshDict").write_text(_HDR % ("dictionary", "blockMeshDict") + f"""scale 1;
vertices ((0 0 0) (1 {shift} 0) (1 {1 + shift} 0) (0 1 0) (0 0 0.1) (1 {shift} 0.1) (1 {1 + shift} 0.1) (0 1 0.1));
blocks (hex (0 1 2 3 4 5 6 7) (6 8 1) simpleGrading (1 1 1));
boundary (inlet {{ type patch; faces ((0 4 5 1)); }} outlet {{ type patch; faces ((3 2 6 7)); }}
 sides {{ type patch; faces ((0 3 7 4) (1 5 6 2)); }} frontAndBack {{ type empty; faces ((0 1 2 3) (4 7 6 5)); }});
""")
    (d / "system/controlDict").write_text(_HDR % ("dictionary", "controlDict") + "application potentialFoam; "
        "startFrom startTime; startTime 0; stopAt endTime; endTime 1; deltaT 1; writeControl timeStep; "
        "writeInterval 1; writeFormat ascii; writePrecision 15;\n")
    (d / "system/fvSchemes").write_text(_HDR % ("dictionary", "fvSchemes") + "ddtSchemes { default steadyState; } "
        "gradSchemes { default Gauss linear; } divSchemes { default none; } laplacianSchemes { default Gauss "
        "linear corrected; } interpolationSchemes { default linear; } snGradSchemes { default corrected; }\n")
    (d / "system/fvSolution").write_text(_HDR % ("dictionary", "fvSolution") + "solvers { Phi { solver PCG; "
        "preconditioner DIC; tolerance 1e-12; relTol 0; } } potentialFlow { nNonOrthogonalCorrectors 3; }\n")
    (d / "0/U").write_text(_HDR % ("volVectorField", "U") + "dimensions [0 1 -1 0 0 0 0]; internalField uniform "
        "(0 0 0); boundaryField { inlet { type fixedValue; value uniform (0 1 0); } outlet { type zeroGradient; } "
        "sides { type slip; } frontAndBack { type empty; } }\n")
    (d / "0/p").write_text(_HDR % ("volScalarField", "p") + "dimensions [0 2 -2 0 0 0 0]; internalField uniform 0; "
        "boundaryField { inlet { type zeroGradient; } outlet { type fixedValue; value uniform 0; } sides { type "
        "zeroGradient; } frontAndBack { type empty; } }\n")
    _foam_run(["blockMesh"], d)


def _read_U(path):
    import re

    import numpy as np

    t = path.read_text()
    m = re.search(r"internalField\s+nonuniform List<vector>\s*(\d+)\s*\(", t)
    rows = t[m.end():].split("\n)\n")[0].split()
    return np.array([float(v.strip("()")) for v in rows]).reshape(-1, 3)


@pytest.mark.skipif(shutil.which("potentialFoam") is None, reason="potentialFoam not installed")
def test_reconstruct_defect_and_the_patch(tmp_path):
    import numpy as np

    patched = _patched_copy(shutil.which("potentialFoam"), tmp_path / "potentialFoam_patched")
    U = {}
    for shift in (0.0, 0.3):
        for exe in ("potentialFoam", str(patched)):
            d = tmp_path / f"c{shift}_{len(U)}"
            _uniform_flow_case(d, shift)
            _foam_run([exe], d)
            U[shift, exe == "potentialFoam"] = _read_U(d / "0/U")
    # rectangles: exact uniform flow, stock and patched bit-identical
    assert np.array_equal(U[0.0, True], U[0.0, False])
    assert np.abs(U[0.0, True] - [0, 1, 0]).max() < 1e-9
    # parallelograms: stock is wrong by O(1) in every second cell only; patched is smooth
    # (the remaining error is the potential-flow discretisation, equal in odd and even cells)
    err_s = np.linalg.norm(U[0.3, True] - [0, 1, 0], axis=1)
    err_p = np.linalg.norm(U[0.3, False] - [0, 1, 0], axis=1)
    assert err_s[1::2].max() > 5 * err_p.max()
    assert err_s[1::2].max() > 1.0
    assert np.allclose(U[0.3, True][0::2], U[0.3, False][0::2], atol=1e-9)  # even cells untouched
    assert err_p[1::2].max() < 1.5 * err_p[0::2].max() and err_p.max() < 0.5


BODYFIT = dict(h1=0.1, h2=0.1, S=0.01, dx_over_h=0.5, domain=2.0, rho_ratio=1000.0, mesh_type="bodyfitted",
               sample_interval=0.05)


def _umax_liquid(case):
    t_u, umax = read_dat(next((case / "postProcessing/wbUmax").glob("*/fieldMinMax.dat")), column=4)
    t_l, liq = read_dat(next((case / "postProcessing/wbLiquid").glob("*/volFieldValue.dat")))
    return umax, liq


@pytest.fixture(scope="session")
def bodyfit_run(tmp_path_factory):
    if patched_interfoam_problem():
        pytest.skip(f"patched interFoam unavailable: {patched_interfoam_problem()}")
    root = tmp_path_factory.mktemp("bodyfit")
    s, case = prepare(root, "bf", **BODYFIT, t_end=1.0)
    st = run_case(case, poll=0.5)
    return root, s, case, st


def test_stock_interfoam_blows_up_on_the_bodyfitted_mesh_patched_does_not(bodyfit_run, tmp_path):
    root, s, case, st = bodyfit_run
    stock = tmp_path / "stock"
    shutil.copytree(case, stock, ignore=shutil.ignore_patterns("postProcessing", "[1-9]*", "0.*", "log.*"))
    cd = stock / "system/controlDict"
    cd.write_text(cd.read_text().replace("endTime         1.0;", "endTime         0.05;"))
    assert "endTime         0.05;" in cd.read_text()
    r = subprocess.run([str(STOCK_INTERFOAM)], cwd=stock, capture_output=True, text=True,
                       env={**__import__("os").environ, "WM_PROJECT_DIR": "/usr/share/openfoam"})
    u_stock = _umax_liquid(stock)[0]
    u_patched = _umax_liquid(case)[0]
    # patched: bounded spurious currents; stock (measured: |U| 3e4 after one step, 4e11 after two,
    # then a floating point exception) blows up at once on the same case
    assert u_patched.max() < 1.0
    assert u_stock[0] > 1000 * u_patched.max()
    assert r.returncode != 0 or u_stock.max() > 1e6


def test_bodyfitted_run_conserves_liquid_and_records_the_solver(bodyfit_run):
    import hashlib

    root, s, case, st = bodyfit_run
    assert st["status"] == "ok" and st["t_reached_plus"] == pytest.approx(1.0), st
    umax, liq = _umax_liquid(case)
    assert abs(liq[-1] / liq[0] - 1) < 1e-4
    assert umax.max() < 1.0
    cj = json.loads((case / "case.json").read_text())["solver"]
    assert cj["binary"] == st["solver_binary"] and cj["binary"] != str(STOCK_INTERFOAM)
    assert cj["binary_sha256"] == hashlib.sha256(open(cj["binary"], "rb").read()).hexdigest()
    assert cj["laplacian"] == "Gauss linear limited corrected 0.5"
    assert "limited corrected 0.5" in (case / "system/fvSchemes").read_text()
    df, det = extract(case)
    assert df["V_b_plus"].iloc[-1] > df["V_b_plus"].iloc[0]


def test_bodyfitted_refused_without_the_patched_solver(tmp_path, monkeypatch):
    from wetbridge.dns import build_needs, check_config

    monkeypatch.setenv("WETBRIDGE_PATCHED_INTERFOAM", str(STOCK_INTERFOAM))  # not patched
    bf = {"enabled": True, "cases": [{**TINY_STATED, "name": "bf", "mesh_type": "bodyfitted"}]}
    assert check_config(bf) == []  # not a configuration error: a dry run plans without the build
    probs = build_needs(bf)
    assert len(probs) == 1 and "mesh_type bodyfitted needs the patched interFoam" in probs[0], probs
    assert build_needs({"enabled": True, "cases": [{**TINY_STATED, "name": "c", "mesh_type": "cartesian"}]}) == []
    s, case = prepare(tmp_path, "bf", **BODYFIT, t_end=0.05)
    st = run_case(case)
    assert st["status"] == "failed" and "needs the patched interFoam" in st["reason"]


def test_adaptive_time_step_varies_respects_maxco_and_samples_on_time(tmp_path):
    """max_co > 0: interFoam's adjustTimeStep on a coarse case (Co ~ 0.035 at dt+ = 0.0167, so
    max_co = 0.02 must cut the step). Measured: dt+ 0.0078 .. 0.0179; Co with the step's own dt
    mostly 0.017-0.020, up to 0.024 = 1.2 maxCo on the steps before a sampling time (v1912's
    function objects with adjustableRunTime stretch the step to land on it)."""
    from wetbridge.dns.foam import parse_log
    from wetbridge.dns.sampling import SET_NAME

    max_co, dt = 0.02, 0.02
    s, case = prepare(tmp_path, "adaptive", **{**TINY, "t_end": 0.5, "dt": dt, "max_co": max_co})
    cd = (case / "system/controlDict").read_text()
    assert "adjustTimeStep  yes;" in cd and f"maxCo           {max_co};" in cd
    st = run_case(case, poll=0.5)
    assert st["status"] == "ok" and st["t_reached_plus"] == pytest.approx(0.5), st
    log = parse_log((case / "log.interFoam").read_text(), deltaT0=dt)
    assert len(log) > 0.5 / dt + 5
    # the step varies; Courant number with each step's own dt at maxCo, exceeded only where
    # the step is stretched towards a sampling time (the steps just before one)
    assert log["deltaT"].max() > 1.5 * log["deltaT"].min()
    later = log.iloc[1:]
    assert (later["co_max_new"] <= 1.25 * max_co).all() and later["co_max_new"].median() <= max_co * 1.01
    assert (later["alpha_co_max_new"] <= 1.25 * max_co).all()
    assert (log["deltaT"] <= 1.25 * dt).all()
    times = [0.05 * k for k in range(1, 11)]
    # without the limit the step would stay at dt+ = 0.0167 (Co 0.035 there): it was cut
    assert log["co_max"].iloc[1] > max_co and log["deltaT"].iloc[2] < 0.75 * log["deltaT"].iloc[0]
    # samples at the requested solver times (adjustableRunTime), every 0.05 t+
    sampled = sorted(float(p.name) for p in (case / "postProcessing" / SET_NAME).iterdir())
    assert sampled == pytest.approx(times, abs=1e-9)
    df, det = extract(case)
    assert list(df["t_plus"]) == pytest.approx(times, abs=1e-9)
    assert (df["V_b_plus"] > 0).all() and df["V_b_plus"].iloc[-1] > df["V_b_plus"].iloc[0]
    assert df["neck1_angle_deg"].notna().all() and df["neck2_angle_deg"].notna().all()


def test_start_runs_at_its_own_time_step_then_at_dt_and_samples_on_time(tmp_path):
    """dt_start > 0: the start (t+ < dt_start_until) at dt_start, then dt (OpenFOAM's setTimeStep
    function object, which needs adjustTimeStep yes); the steps, the end time and the sampling
    times stay on the grids of the two steps (sampling every 0.02 t+, a whole number of steps of
    both: the adjustableRunTime sampling stretches the steps before a sampling time that is not;
    measured with 0.05: steps of 1/60 and 1/40 instead of 0.02)."""
    from wetbridge.dns.foam import parse_log
    from wetbridge.dns.sampling import SET_NAME

    dt, dt0, until, t_end = 0.02, 0.005, 0.1, 0.3
    s, case = prepare(tmp_path, "start", **{**TINY, "t_end": t_end, "dt": dt, "dt_start": dt0, "dt_start_until": until,
                                             "sample_interval": 0.02})
    cd = (case / "system/controlDict").read_text()
    assert "adjustTimeStep  yes;" in cd and "type            setTimeStep;" in cd and f"deltaT          {dt0};" in cd
    st = run_case(case, poll=0.5)
    assert st["status"] == "ok" and st["t_reached_plus"] == pytest.approx(t_end), st
    log = parse_log((case / "log.interFoam").read_text(), deltaT0=dt0)
    start, rest = log[log["time"] < until + 1e-9], log[log["time"] > until + 1e-9]
    # 20 steps of 0.005 to t+ 0.1, then 10 of 0.02 (the table sets the step)
    assert len(start) == round(until / dt0) and len(rest) == round((t_end - until) / dt)
    assert start["deltaT"].to_numpy() == pytest.approx(dt0, rel=1e-6)
    assert rest["deltaT"].to_numpy() == pytest.approx(dt, rel=1e-6)
    assert log["time"].iloc[-1] == pytest.approx(t_end, abs=1e-9)
    times = [0.02 * k for k in range(1, 16)]
    sampled = sorted(float(p.name) for p in (case / "postProcessing" / SET_NAME).iterdir())
    assert sampled == pytest.approx(times, abs=1e-9)
    df, det = extract(case)
    assert list(df["t_plus"]) == pytest.approx(times, abs=1e-9)
    assert (df["V_b_plus"] > 0).all()
    # the scene's record keeps the start (and a scene without one keeps the keys it had before)
    assert json.loads((case / "case.json").read_text())["dt_start"] == dt0
    assert "dt_start" not in Scene(name="plain", **TINY).to_dict()


def test_dry_wall_in_the_initial_field_is_a_fault_not_a_rupture(tmp_path):
    """A wall dry within the first steps (here: no liquid at all) is reported as a fault of the
    initial field (failed), not as a film rupture (ok, stop = rupture)."""
    import re

    s, case = prepare(tmp_path, "dry0", **TINY)
    f = case / "0" / "alpha.water"
    f.write_text(re.sub(r"internalField\s+nonuniform\s+List<scalar>\s*\d+\s*\([^)]*\)\s*;", "internalField uniform 0;",
                        f.read_text()))
    st = run_case(case, poll=0.2)
    assert st["status"] == "failed" and "initial field" in st["reason"] and st.get("stop") != "rupture", st


def test_run_killed_from_outside_is_not_a_divergence(tmp_path):
    """SIGTERM to interFoam (a user or the batch system) is an interruption named by its signal, not a
    divergence and not a result."""
    import os
    import signal
    import threading
    import time

    s, case = prepare(tmp_path, "term", **{**TINY, "t_end": 50.0})
    out = {}
    th = threading.Thread(target=lambda: out.update(st=run_case(case, poll=0.2)))
    th.start()
    pid, t0 = None, time.time()
    while pid is None and time.time() - t0 < 300:   # a wait (the run lasts to t+ 50), not a race
        time.sleep(0.5)
        log = case / "log.interFoam"
        if not (log.exists() and log.read_text(errors="replace").count("\nTime = ") > 3):
            continue
        for p in Path("/proc").iterdir():
            try:
                if p.name.isdigit() and os.readlink(p / "cwd") == str(case.resolve()) and "interFoam" in (p / "cmdline").read_text():
                    pid = int(p.name)
            except OSError:
                pass
    assert pid is not None
    os.kill(pid, signal.SIGTERM)
    th.join(60)
    st = out["st"]
    assert st["status"] == "interrupted" and "SIGTERM" in st["reason"] and "diverged" not in st["reason"], st
    assert not (case / "run_status.json").exists()
