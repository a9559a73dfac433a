"""fix wet/bridge in the real LIGGGHTS 3.8 (docs/physics.md §5-§7, §9; thesis ch. 6, App. E).

Independent references: the Python analytic filling solution (A.11-A.20, App. E), the
Python collision ODE (6.20-6.21, scipy), the shared test vectors generated from the Python
physics, exact liquid bookkeeping, and 1 vs 2 MPI ranks.
"""
import json
import re
import math
import subprocess

import numpy as np
import pytest

from wetbridge import closures, filling, forces, geometry
from wetbridge.dem import inputs, runner, scenes
from wetbridge.dem.inputs import CLOSURE_KEYS

pytestmark = pytest.mark.liggghts

SIGMA, MU = inputs.liquid_from_groups(200.0, 90.0)   # Bo = 200, BoCa = 90 (Figs. 6.1-6.2)
R = 7.25e-5


@pytest.fixture(scope="session", autouse=True)
def extension(repo):
    """Build the extension if needed (make test does it too)."""
    if not runner.extension_available():
        subprocess.run(["bash", "workflow/install.sh", "native"], cwd=repo, check=True)
    assert runner.extension_available()


def _close(a, b, rtol=1e-12, atol=0.0):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.all(np.abs(a - b) <= rtol * np.abs(b) + atol)


# ------------------------------------------------------------------ shared vectors
def test_vectors_forces_cxx_equals_python(repo):
    k = runner.cxx_kernels()
    vec = json.loads((repo / "tests/vectors/forces.json").read_text())
    for r in vec["rupture_distance"]:
        assert _close(k["rupture_distance"](r["V_b"], r["theta"]), r["D_rup"])
    for r in vec["mikami_force"]:
        assert _close(k["mikami_force"](r["V_b"], r["D"], r["R"], r["sigma"], r["theta"]), r["F"])
    for r in vec["pitois_force"]:   # C++ returns the repulsive-positive value
        assert _close(-k["pitois_force"](r["V_b"], r["D"], r["R"], r["mu_l"], r["v_n"], r["h_eps"]), r["F"], atol=1e-300)
    assert len(vec["mikami_force"]) > 3 and len(vec["pitois_force"]) > 3


def test_vectors_dem_kernels_cxx_and_python(repo):
    k = runner.cxx_kernels()
    vec = json.loads((repo / "tests/vectors/dem_kernels.json").read_text())
    for r in vec["filling_step"]:
        args = (r["L1"], r["L2"], r["V_b"], r["a1"], r["a2"], r["phi1"], r["phi2"])
        T = r["L1"] + r["L2"] + r["V_b"]
        py = filling.step_two_particle(r["L1"], r["L2"], r["V_b"], r["dt"], *args[3:])
        cx = k["filling_step"](*args, r["dt"])
        assert _close(cx, r["out"], atol=1e-15 * T), (r, cx)
        assert _close(py, r["out"], atol=1e-15 * T), (r, py)
    for r in vec["shi_mccarthy_volume"]:
        assert _close(k["shi_mccarthy_volume"](r["L_i"], r["L_j"], r["R_i"], r["R_j"]), r["V_b"])
        assert _close(geometry.shi_mccarthy_volume(r["L_i"], r["L_j"], r["R_i"], r["R_j"]), r["V_b"])
    for r in vec["stage1_volume"]:
        c = closures.published(r["closure"]["kind"])
        assert _close(k["stage1_volume"](r["closure"], r["h0_plus"], r["S_plus"], r["R_r"]), r["V_b0"])
        assert _close(c.stage1_volume(r["h0_plus"], r["S_plus"], r["R_r"], check="ignore"), r["V_b0"])
    for r in vec["mobilities"]:
        c = closures.published(r["closure"]["kind"])
        assert _close(k["mobilities"](r["closure"], r["h1_plus"], r["h2_plus"], r["S_plus"], r["R_r"]), r["phi"])
        assert _close(c.mobilities(r["h1_plus"], r["h2_plus"], r["S_plus"], r["R_r"], check="ignore"), r["phi"])
    # the rendered closure constants are those of the Python closure
    c = closures.published("poly")
    assert inputs.closure_values(c)[1:] == [c.dem_constants()[key] for key in CLOSURE_KEYS]


# ------------------------------------------------------------------ model C = analytic (App. E)
@pytest.mark.parametrize("kind,h1,h2,R1,R2", [
    ("mono", 0.08, 0.08, R, R),          # Fig. E1
    ("mono", 0.065, 0.08, R, R),         # unequal films (h0+ of Fig. E2 on particle 1)
    ("poly", 0.06, 0.06, 0.65 * R, R),   # unequal particles, Fig. 5.8 R_r
])
def test_model_c_bridge_equals_analytic(tmp_path, kind, h1, h2, R1, R2):
    clo = closures.published(kind)
    Reff = 2 * R1 * R2 / (R1 + R2)
    dt = 0.015 * Reff * MU / SIGMA          # dt+ = 0.015: t+ = 45 in 3000 steps
    inp = scenes.binary_case(tmp_path, model="C", h1=h1, h2=h2, R1=R1, R2=R2, D0=-1e-9, sigma=SIGMA, mu=MU,
                             closure=clo, dt=dt, integrate=False)
    df = scenes.run_binary(inp, 3000, 50)
    # independent: Python stage I + analytic two-particle solution from the bridge's birth (step 1)
    R2_, Reff = max(R1, R2), 2 * R1 * R2 / (R1 + R2)
    L1, L2 = scenes.liquid_of(h1, R1), scenes.liquid_of(h2, R2)
    f1, f2 = h1 * R1 / R2_, h2 * R2 / R2_                  # film heights over R2
    Rr = min(R1, R2) / R2_
    V0 = float(clo.stage1_volume(0.5 * (f1 + f2), 0.0, Rr, check="ignore")) * Reff**3
    # particle 1 = the one with less liquid (mono) / the smaller one (poly): particle 1 here
    p1, p2 = clo.mobilities(f1, f2, 0.0, Rr, check="ignore")
    t_ref = Reff * MU / SIGMA
    live = df.step.values >= 1
    tp = (df.step.values[live] - 1) * dt / t_ref
    s = Reff**3
    A1, A2, Vb = filling.analytic_two_particle(tp, (L1 - V0 / 2) / s, (L2 - V0 / 2) / s, V0 / s, clo.a, clo.a,
                                               float(p1), float(p2))
    assert tp[-1] > 20.0 and Vb[-1] > 1.3 * Vb[0]          # real filling happened
    err = np.max(np.abs(df.V_b.values[live] / s - Vb) / Vb)
    assert err < 1e-8, err
    assert np.max(np.abs(df.L1.values[live] / s - A1) / A1) < 1e-8
    assert np.max(np.abs(df.L2.values[live] / s - A2) / A2) < 1e-8


@pytest.mark.openfoam
def test_app_e_chain_dns_closures_dem_reproduce_the_dns(tmp_path):
    """App. E end to end (Figs. E1-E2): the real interFoam on the two S = 0 scenes (h0+ 0.08 and
    0.065 on both spheres, R1 = R2; coarse: body-fitted dx/h 0.5, dt+ 0.02, t+ 0..3, about 30 s),
    the filling model fitted per case and the closures across the two cases (a fixed at the
    published 0.025, the closures' default), then DEM model C (static pair, real LIGGGHTS) with
    that closure (wetbridge.dem.model_c.dns_chain). DEM = the analytical solution of the filling
    ODE from its own initial state to round-off (measured 2.9e-15 and 1.8e-15; allowed 1e-12);
    DEM against the DNS V_b+ over t+ 1..3 (largest relative deviation): measured 7.1% (0.08)
    and 6.0% (0.065), from the two-case closure (n fixed at the published 1.5: two cases leave
    no degree of freedom for it, so its stage-I volume is 6-7% off each case's) and the coarse
    DNS; allowed 15%."""
    import shutil as sh

    from wetbridge.dem.model_c import dns_chain
    from wetbridge.dns.case import initialise_case, render_case, render_mesh_case
    from wetbridge.dns.outputs import write_outputs
    from wetbridge.dns.run import make_mesh, run_case
    from wetbridge.dns.scene import Scene

    if sh.which("interFoam") is None:
        pytest.skip("OpenFOAM not installed")
    cases = {}
    for h0 in (0.08, 0.065):
        s = Scene(name=f"E{h0}", h1=h0, h2=h0, S=0.0, dx_over_h=0.5, dt=0.02, domain=2.0, t_end=3.0, sample_interval=0.1)
        mesh, case, out = tmp_path / f"mesh{h0}", tmp_path / f"case{h0}", tmp_path / "dns" / s.name
        render_mesh_case(s, mesh)
        assert make_mesh(mesh)["mesh_ok"]
        render_case(s, case)
        initialise_case(s, case, mesh)
        assert run_case(case, poll=0.5)["status"] == "ok"
        write_outputs(case, out)
        sh.copy(case / "case.json", out / "case.json")
        sh.copy(case / "run_status.json", out / "status.json")
        cases[s.name] = out
    closure, series, summary = dns_chain(cases, tmp_path / "dem")
    assert closure.a == 0.025 and set(summary) == set(cases)
    for name, res in summary.items():
        assert res["t_window_plus"] == [1.0, pytest.approx(3.0)]
        assert len(series[name]) >= 20 and series[name].V_b_dem.iloc[-1] > 1.2 * series[name].V_b_dem.iloc[0]
        assert res["max_rel_dem_vs_analytic"] < 1e-12, (name, res)
        assert res["max_rel_dem_vs_dns"] < 0.15, (name, res)


@pytest.mark.parametrize("model", ["A", "B"])
def test_models_a_b_volume_at_contact(tmp_path, model):
    h1, h2, R1, R2 = 0.03, 0.05, 0.8 * R, R
    inp = scenes.binary_case(tmp_path, model=model, h1=h1, h2=h2, R1=R1, R2=R2, D0=-1e-9, sigma=SIGMA, mu=MU,
                             dt=1e-8, integrate=False)
    df = scenes.run_binary(inp, 20, 10)
    L1, L2 = scenes.liquid_of(h1, R1), scenes.liquid_of(h2, R2)
    if model == "A":
        expect = float(geometry.shi_mccarthy_volume(L1, L2, R1, R2))
    else:
        Reff = 2 * R1 * R2 / (R1 + R2)
        h0 = 0.5 * (h1 * R1 + h2 * R2) / R2
        expect = float(closures.published("mono").stage1_volume(h0, 0.0, R1 / R2, check="ignore")) * Reff**3
    assert df.V_b.iloc[-1] == pytest.approx(expect, rel=1e-12)
    assert df.V_b.iloc[-1] == df.V_b.iloc[1]                   # static model: the value is held, bitwise
    assert df.L1.iloc[-1] + df.L2.iloc[-1] + df.V_b.iloc[-1] == pytest.approx(L1 + L2, rel=1e-14)


# ------------------------------------------------------------------ binary collision (6.20-6.21)
@pytest.mark.parametrize("model", ["A", "B", "C"])
def test_binary_collision_follows_python(tmp_path, model):
    from wetbridge import collision

    h0 = 0.1
    traj, p, vb, d_rup = collision.binary_collision(model, h0, Bo=200.0, BoCa=90.0)
    D0 = d_rup(0.0)
    dt = D0 / p.v_t / 3000.0
    inp = scenes.binary_case(tmp_path, model=model, h1=h0, h2=h0, R1=p.R, R2=p.R, D0=D0 * (1 - 1e-9),
                             u_rel=p.v_t, sigma=p.sigma, mu=p.mu_l, dt=dt, form_gap=D0, rho_p=p.rho_p)
    n = int(0.98 * traj.event("contact")[1] / dt)
    df = scenes.run_binary(inp, n, 25)
    sol = traj.segments[0].sol
    Dpy, vpy = sol(df.t.values)
    # O(dt) start offset (the bridge acts from step 1): compare to 2e-3 of the scales
    assert np.max(np.abs(df.D.values - Dpy)) < 2e-3 * D0
    assert np.max(np.abs(df.u_approach.values + vpy)) < 2e-3 * p.v_t
    assert df.bridges.iloc[-1] == 1
    if model == "C":     # the bridge fills while the particles approach
        assert df.V_b.iloc[-1] > df.V_b.iloc[1]
        assert df.V_b.iloc[-1] / p.R**3 == pytest.approx(vb(df.t.iloc[-1] - dt), rel=1e-6)


# ------------------------------------------------------------------ rupture (6.13)
def _bridge_life(df):
    """(index of the last sample with the bridge, index of the first without it after that)."""
    has = df.bridges.values > 0
    born = int(np.argmax(has))
    assert has[born], "no bridge formed"
    gone = born + int(np.argmax(~has[born:]))
    assert not has[gone], "the bridge never ruptured"
    return gone - 1, gone


@pytest.mark.parametrize("theta", [0.0, 0.5])
@pytest.mark.parametrize("model", ["A", "B", "C"])
def test_separating_pair_ruptures_at_the_lian_distance(tmp_path, model, theta):
    """Two touching spheres separate at constant speed (bridge forces off, so the gap is known
    exactly): the bridge is still present at the last step with D <= D_rup and gone at the first
    with D > D_rup, D_rup = forces.rupture_distance(V_b, theta) of the volume the bridge had
    (model C: still filling), i.e. the rupture happens exactly at D_rup within one step's
    travel; the bridge liquid goes back to the particles."""
    h0 = 0.05
    V_max = forces.bridge_volume_model(model, h0) * R**3         # model C: its long-time volume
    dt = 0.015 * R * MU / SIGMA
    u = float(forces.rupture_distance(V_max, theta)) / (1500 * dt)  # D_rup(V_max) in 1500 steps
    inp = scenes.binary_case(tmp_path, model=model, h1=h0, h2=h0, D0=0.0, u_rel=-u, sigma=SIGMA, mu=MU, dt=dt,
                             capillary=False, viscous=False, form_gap=2 * u * dt, contact_angle=theta)
    df = scenes.run_binary(inp, 1700, 1)
    last, gone = _bridge_life(df)
    V = df.V_b.values[last]                    # the volume the rupture test of the next step uses
    d_rup = float(forces.rupture_distance(V, theta))
    if model == "C":
        assert V > 1.05 * df.V_b.values[last - 1000]               # filled while separating
    D = df.D.values
    assert D[gone] - D[last] == pytest.approx(u * dt, rel=1e-6)   # one step's travel
    # 1e-9 relative: D from the positions here and in the fix differ by round-off only
    assert D[last] <= d_rup * (1 + 1e-9), (D[last], d_rup)
    assert D[gone] > d_rup * (1 - 1e-9), (D[gone], d_rup)
    L = 2 * scenes.liquid_of(h0, R)
    assert df.V_b.values[gone] == 0.0
    assert df.L1.values[gone] + df.L2.values[gone] == pytest.approx(L, rel=1e-13)   # liquid back, round-off


@pytest.mark.parametrize("model,h0", [("A", 0.01), ("B", 0.01), ("C", 0.01), ("C", 0.1)])
def test_binary_collision_through_rupture_follows_python(tmp_path, model, h0):
    """The whole collision (approach, contact, rebound, separation) against
    collision.binary_collision: same outcome (h0+ 0.01: the bridge ruptures; 0.1: capture) and,
    after rupture, the same separation speed and rupture time. The Python model rebounds
    instantly with e = 0.9; here a stiff spring-dashpot with the same e (dry) and a contact time
    of 1% of the approach time D_rup/u_t stands in for it, and the bridge forces act during that
    contact as well: measured 0.10-0.18% on the rupture speed (0.09% at a third of that contact
    time), so 0.5%. The rupture time is resolved to the sampling (25 steps = 0.8% of D_rup/u_t)."""
    from wetbridge import collision

    traj, p, vb, d_rup = collision.binary_collision(model, h0, Bo=200.0, BoCa=90.0)
    D0 = d_rup(0.0)
    m_eff, e = 0.5 * p.particle_mass, collision.TABLE_6_2["restitution"]
    c = -math.log(e) / math.pi                           # e = exp(-beta pi / omega_d), beta = c omega_d
    t_c = 0.01 * D0 / p.v_t
    wd = math.pi / t_c
    contact = {"kn": m_eff * wd**2 * (1 + c * c), "gamma_n": 2 * m_eff * c * wd}
    dt = t_c / 30
    end = traj.events[-1]                                # rupture or capture
    assert traj.outcome == end[0] == ("rupture" if h0 == 0.01 else "capture")
    n = int(1.3 * end[1] / dt)
    inp = scenes.binary_case(tmp_path, model=model, h1=h0, h2=h0, R1=p.R, R2=p.R, D0=D0 * (1 - 1e-9), u_rel=p.v_t,
                             sigma=p.sigma, mu=p.mu_l, dt=dt, form_gap=D0, rho_p=p.rho_p, contact=contact)
    df = scenes.run_binary(inp, n, 25)
    assert df.D.min() < 0                                # contact happened
    if traj.outcome == "rupture":
        last, gone = _bridge_life(df)
        assert df.bridges.values[gone:].max() == 0 and df.V_b.iloc[-1] == 0.0
        assert df.t.values[last] <= end[1] + 25 * dt and df.t.values[gone] >= end[1] - 25 * dt
        assert -df.u_approach.iloc[-1] == pytest.approx(end[3], rel=5e-3)   # free flight after rupture
    else:                                                # held: the bridge pulls the pair back together
        assert df.bridges.values[np.flatnonzero(df.bridges.values)[0]:].min() == 1
        after = df[df.t > traj.event("rebound")[1]]
        # the widest gap after the rebound is the Python one (v = 0 at the capture), below D_rup;
        # it integrates the rebound speed's deviation over the whole deceleration: measured -0.50%, so 2%
        assert after.D.max() == pytest.approx(end[2], rel=2e-2) and after.D.max() < d_rup(end[1])
        assert df.u_approach.iloc[-1] > 0


# ------------------------------------------------------------------ bed: conservation, MPI, restart
def _bed(tmp, model="C", n=8, steps=0, extra="", **kw):
    sig, mu = inputs.liquid_from_groups(1.0, 1.0)
    inp = scenes.bed_case(tmp, model=model, n_side=(n, n, n), h0=0.05, sigma=sig, mu=mu, dt=1e-6, v_rms=0.5,
                          thermo_every=max(steps, 1), **kw)
    with open(inp, "a") as f:
        f.write(extra)
        if steps:
            f.write(f"run {steps}\n")
    return inp


def test_liquid_conserved_in_bed(tmp_path, monkeypatch):
    """Thousands of bridges form and rupture; total liquid constant to 1e-12 (scripts/dem_conservation.py
    runs the full 10^6 steps)."""
    inp = _bed(tmp_path, "C", n=8)
    monkeypatch.chdir(tmp_path)
    with runner.Liggghts() as lmp:
        lmp.file(inp.name)
        lmp.command("run 0")
        t0 = lmp.totals()
        total0 = t0["surface_liquid"] + t0["bridge_liquid"]
        assert total0 == pytest.approx(512 * scenes.liquid_of(0.05, 0.5 * 1.45e-4), rel=1e-13)
        worst = 0.0
        for _ in range(6):
            lmp.command("run 1000")
            t = lmp.totals()
            worst = max(worst, abs(t["surface_liquid"] + t["bridge_liquid"] - total0) / total0)
    assert t["formed"] > 1000 and t["ruptured"] > 1000, t
    assert t["bridges"] > 100
    assert worst < 1e-12, worst


def _dump(path):
    """Last snapshot of a LIGGGHTS text dump."""
    lines = path.read_text().splitlines()
    start = max(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS")) + 1
    return np.array([l.split() for l in lines[start:]], dtype=float)


def test_mpi_one_and_two_ranks_agree(tmp_path):
    out = {}
    for nproc in (1, 2):
        case = tmp_path / f"np{nproc}"
        extra = ("dump fin all custom 300 final.dump id x y z vx f_wb[1] f_wb[2] f_wb[3]\n"
                 'dump_modify fin sort id format "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g"\n')
        inp = _bed(case, "C", n=8, steps=300, extra=extra)
        runner.run_driver(inp.name, cwd=case, nprocs=nproc)
        out[nproc] = _dump(case / "final.dump")[-512:]
    a, b = out[1], out[2]
    assert a.shape == b.shape == (512, 8)
    assert np.array_equal(a[:, 7], b[:, 7])                    # same bridges per particle
    assert a[:, 7].sum() > 500
    assert _close(a[:, 1:4], b[:, 1:4], rtol=1e-10)
    assert _close(a[:, 5:7], b[:, 5:7], rtol=1e-9, atol=1e-25)
    assert (a[:, 5] + a[:, 6]).sum() == pytest.approx((b[:, 5] + b[:, 6]).sum(), rel=1e-13)


def _has_avx2():
    try:
        return " avx2" in open("/proc/cpuinfo").read()
    except OSError:
        return False


@pytest.mark.skipif(not _has_avx2(), reason="the batched model C forces (simd yes) need AVX2")
def test_simd_forces_equal_scalar_kernels(tmp_path):
    """Model C's batched forces (glibc's vector exp/log, simd yes) against the scalar kernels that the
    shared vectors tie to Python (simd no): the same bridges, positions and velocities to round-off
    after 300 steps of a bed where ~5 bridges per particle form, fill and rupture."""
    out = {}
    for simd in ("yes", "no"):
        case = tmp_path / simd
        extra = ("dump fin all custom 300 final.dump id x y z vx vy vz f_wb[1] f_wb[2] f_wb[3]\n"
                 'dump_modify fin sort id format "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"\n')
        inp = _bed(case, "C", n=8, steps=300, extra=extra)
        text = inp.read_text()
        assert "wet/bridge model C" in text
        inp.write_text(text.replace("wet/bridge model C", f"wet/bridge simd {simd} model C"))
        runner.run_driver(inp.name, cwd=case)
        out[simd] = _dump(case / "final.dump")[-512:]
    a, b = out["yes"], out["no"]
    assert np.array_equal(a[:, 9], b[:, 9]) and a[:, 9].sum() > 500
    assert _close(a[:, 1:4], b[:, 1:4], rtol=1e-12)
    vscale = np.abs(b[:, 4:7]).max()
    assert np.abs(a[:, 4:7] - b[:, 4:7]).max() < 1e-9 * vscale
    assert not np.array_equal(a[:, 4:7], b[:, 4:7])            # the two paths did run
    assert _close(a[:, 7:9], b[:, 7:9], rtol=1e-9, atol=1e-25)


def test_totals_read_mid_run_leave_run_unchanged(tmp_path):
    """The global totals read every 7 steps (thermo of f_wb: the bridges are written back from the
    pair entries to the per-atom records each time) leave the run as it was, on 2 ranks where atoms
    also migrate: same bridges, positions and liquid to round-off as the run that reads them every
    300 steps. (Restart files written during a run are not compared: LIGGGHTS's own restart output
    perturbs a run at round-off, which this dense bed amplifies to ~1e-10 m within 300 steps, with
    the fix before the pair entries as well.)"""
    out = {}
    dump = ("dump fin all custom 300 final.dump id x y z f_wb[1] f_wb[2] f_wb[3]\n"
            'dump_modify fin sort id format "%d %.17g %.17g %.17g %.17g %.17g %.17g"\n')
    for name, extra in (("plain", ""), ("reads", "thermo 7\n")):
        case = tmp_path / name
        inp = _bed(case, "C", n=8, extra=extra + dump + "run 300\n")
        runner.run_driver(inp.name, cwd=case, nprocs=2)
        out[name] = _dump(case / "final.dump")[-512:]
    assert re.search(r"^\s+287\s", (tmp_path / "reads" / "log.liggghts").read_text(), re.M)   # thermo every 7 steps
    a, b = out["reads"], out["plain"]
    assert np.array_equal(a[:, 6], b[:, 6]) and a[:, 6].sum() > 500
    assert _close(a[:, 1:4], b[:, 1:4], rtol=1e-10)
    assert _close(a[:, 4:6], b[:, 4:6], rtol=1e-9, atol=1e-25)


def test_run_pre_no_continues_bridges(tmp_path):
    """A second run with "pre no" (no exchange, no neighbour build, no pre_exchange at its setup)
    continues the bridges the first one left in the pair entries: same bridges and liquid, to
    round-off, as the same steps done as one run. The thermo output does not read the fix (its
    totals would write the records back at the end of the first run)."""
    out = {}
    dump = ("thermo_style custom step atoms ke\n"
            "dump fin all custom 350 final.dump id x y z f_wb[1] f_wb[2] f_wb[3]\n"
            'dump_modify fin sort id format "%d %.17g %.17g %.17g %.17g %.17g %.17g"\n')
    for name, runs in (("one", "run 350\n"), ("split", "run 250\nrun 100 pre no post no\n")):
        case = tmp_path / name
        inp = _bed(case, "C", n=8, extra=dump + runs)
        runner.run_driver(inp.name, cwd=case)
        out[name] = _dump(case / "final.dump")[-512:]
    a, b = out["split"], out["one"]
    assert np.array_equal(a[:, 6], b[:, 6]) and a[:, 6].sum() > 500
    assert _close(a[:, 1:4], b[:, 1:4], rtol=1e-10)
    assert _close(a[:, 4:6], b[:, 4:6], rtol=1e-9, atol=1e-25)


def test_restart_keeps_bridges(tmp_path):
    dump = ("dump fin all custom 200 final.dump id x f_wb[1] f_wb[2] f_wb[3]\n"
            'dump_modify fin sort id format "%d %.17g %.17g %.17g %.17g"\n')
    ref = tmp_path / "ref"
    inp = _bed(ref, "C", n=6, extra="run 200\n" + dump + "run 200\n")
    runner.run_driver(inp.name, cwd=ref)
    first = tmp_path / "first"
    inp = _bed(first, "C", n=6, extra="run 200\nwrite_restart state.restart\n")
    runner.run_driver(inp.name, cwd=first)
    keep = ("neighbor", "neigh_modify", "include", "fix ", "timestep")
    body = [l for l in inp.read_text().splitlines() if l.startswith(keep)]
    (first / "in.second").write_text("newton off\ncommunicate single vel yes\nunits si\nread_restart state.restart\n"
                                     + "\n".join(body) + "\n" + dump + "run 200\n")
    runner.run_driver("in.second", cwd=first)
    a, b = _dump(ref / "final.dump")[-216:], _dump(first / "final.dump")[-216:]
    assert a[:, 4].sum() > 100                                 # bridges exist at the restart
    assert np.array_equal(a[:, 4], b[:, 4])
    assert _close(b[:, 2:4], a[:, 2:4], rtol=1e-9, atol=1e-25)


@pytest.mark.parametrize("atom_map", ["", "atom_modify map array\n"])
def test_restart_write_then_run_pre_no_continues(tmp_path, atom_map):
    """A resumed run that writes a restart file and goes on with "run N pre no post no" (LIGGGHTS
    3.8 does no setup then, while write_restart exchanged the atoms and rebuilt the ghosts) runs
    on (it stopped with "bridge count and entries disagree" before the fix made that step a
    neighbour build) and keeps the liquid: the total at the end equals the total before the
    write to round-off, with bridges through it. The trajectory itself is not the uninterrupted
    one (pair gran's contact history is not rebuilt without setup: docs/fix_wet_bridge.md).
    Without an atom map the fix widens pair gran's list (bridge partners cannot be found by tag),
    with it the list stays narrow: both modes."""
    first = tmp_path / "first"
    inp = _bed(first, "C", n=6, extra="run 200\nwrite_restart state.restart\n")
    runner.run_driver(inp.name, cwd=first)
    keep = ("neighbor", "neigh_modify", "include", "fix ", "timestep")
    body = [l for l in inp.read_text().splitlines() if l.startswith(keep)]
    dump = ("dump fin all custom 50 final.dump id x y z f_wb[1] f_wb[2] f_wb[3]\n"
            'dump_modify fin sort id format "%d %.17g %.17g %.17g %.17g %.17g %.17g"\n')
    (first / "in.written").write_text(
        "newton off\ncommunicate single vel yes\nunits si\n" + atom_map + "read_restart state.restart\n"
        + "\n".join(body) + "\nthermo_style custom step atoms ke\n" + dump
        + "run 100\nwrite_restart again.restart\nrun 50 pre no post no\n")
    runner.run_driver("in.written", cwd=first)              # raises on the fix's internal error
    lines = (first / "final.dump").read_text().splitlines()
    heads = [i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS")]
    frames = [np.array([l.split() for l in lines[i + 1:i + 217]], dtype=float) for i in heads]
    assert len(frames) == 4                                  # steps 200, 250, 300 (the write), 350
    at_write, end = frames[2], frames[3]
    assert at_write[:, 6].sum() > 100 and end[:, 6].sum() > 100   # bridges through the write
    # liquid (film + the particle's share of its bridges) is conserved across the pre-no run:
    # sums of ~1e3 terms of one order of magnitude, so round-off stays below 1e-12 relative
    total = lambda fr: fr[:, 4].sum() + fr[:, 5].sum()
    assert _close(total(end), total(at_write), rtol=1e-12)


# ------------------------------------------------------------------ Python access, VTK
def test_python_scatter_liquid_and_read_arrays(tmp_path, monkeypatch):
    """Scatter per-atom liquid from numpy; model A then uses exactly those values (6.5)."""
    inp = scenes.binary_case(tmp_path, model="A", h1=0.05, h2=0.05, D0=-1e-9, dt=1e-8, integrate=False,
                             sigma=SIGMA, mu=MU)
    monkeypatch.chdir(tmp_path)
    with runner.Liggghts() as lmp:
        lmp.file(inp.name)
        lmp.command("run 0")
        liq = lmp.liquid()
        assert liq.shape == (2,)
        new = np.array([1.0e-13, 4.0e-13])
        liq[:] = new
        lmp.command("run 1")
        pa = lmp.fix_peratom()
        x = lmp.atom_array("x")
        assert x.shape == (2, 3) and lmp.natoms == 2
    V = float(geometry.shi_mccarthy_volume(new[0], new[1], R, R))
    assert pa[:, 1].sum() == pytest.approx(V, rel=1e-13)
    assert pa[:, 0].sum() + pa[:, 1].sum() == pytest.approx(new.sum(), rel=1e-14)


def test_vtk_dump_readable(tmp_path):
    """LIGGGHTS's custom/vtk dumps: legacy VTK POLYDATA (ParaView's legacy reader); parsed here."""
    inp = scenes.binary_case(tmp_path, model="B", D0=1e-7, u_rel=0.5, dt=1e-7, vtk_every=50, sigma=SIGMA, mu=MU)
    scenes.run_binary(inp, 100, 100)
    files = sorted(f for f in (tmp_path / "post").glob("binary_*.vtk") if "boundingBox" not in f.name)
    assert [f.name for f in files] == ["binary_0.vtk", "binary_100.vtk", "binary_50.vtk"]
    tok = files[1].read_text().split()
    assert tok[:4] == ["#", "vtk", "DataFile", "Version"]
    assert tok[tok.index("DATASET") + 1] == "POLYDATA"
    i = tok.index("POINTS")
    assert tok[i + 1] == "2"
    pts = np.array(tok[i + 3:i + 9], dtype=float).reshape(2, 3)
    assert pts[1, 0] - pts[0, 0] < 2 * R + 1e-7                    # moved towards each other
    j = tok.index("f_wb[1-3]")
    ncomp, n = int(tok[j + 1]), int(tok[j + 2])
    vals = np.array(tok[j + 4:j + 4 + ncomp * n], dtype=float).reshape(n, ncomp)
    assert (ncomp, n) == (3, 2)
    assert vals[:, 2].tolist() == [1.0, 1.0]                       # one bridge each


def test_fix_line_errors():
    with pytest.raises(runner.DemError, match="model"):
        inputs.fix_line("D", 0.07, 1e-3)
    with pytest.raises(runner.DemError, match="model C needs"):
        inputs.fix_line("C", 0.07, 0.0)
    line = inputs.fix_line("C", 0.07, 1e-3, film=[0.05, 0.08], closure=closures.published("mono"))
    assert "film_type 0.05 0.08" in line and "closure mono a 0.025 stage1_m 0.0" in line
    assert line.split("closure mono ")[1].split()[::2][:len(CLOSURE_KEYS)] == list(CLOSURE_KEYS)


@pytest.mark.parametrize("edit,message", [
    (lambda l: l.replace(" mob2_k -0.32", ""), "closure constant mob2_k missing"),
    (lambda l: l.split(" closure ")[0], "models B and C need the closure keyword"),
])
def test_fix_closure_keyword_errors_name_the_key(tmp_path, edit, message):
    """The fix reads the closure constants by the names of closure_keys.def: a missing one, or no
    closure for model C, stops LIGGGHTS before the run with a message naming it."""
    inp = _bed(tmp_path, "C", n=2, steps=1)
    lines = inp.read_text().splitlines()
    k = next(i for i, l in enumerate(lines) if " wet/bridge " in l)
    assert "mob2_k -0.32" in lines[k]
    lines[k] = edit(lines[k])
    inp.write_text("\n".join(lines) + "\n")
    with pytest.raises(runner.DemError) as err:
        runner.run_driver(inp.name, cwd=tmp_path)
    assert message in str(err.value) + (tmp_path / "log.liggghts").read_text(errors="replace")


# ------------------------------------------------------------------ configuration
def test_dem_config_schema_and_checks():
    from wetbridge import config

    base = {"dem": {"enabled": True, "binary": {"models": ["A", "C"]}}}
    cfg = config.validate(base)
    assert cfg["dem"]["binary"]["steps_per_crossing"] == 3000 and cfg["dem"]["bed"]["enabled"] is False
    with pytest.raises(config.ConfigError, match=r"dem.binary.models\[0\]"):
        config.validate({"dem": {"enabled": True, "binary": {"models": ["D"]}}})
    with pytest.raises(config.ConfigError, match="dem.bed.n_side.*allowed: 2 <= value <= 100"):
        config.validate({"dem": {"enabled": True, "bed": {"n_side": 1}}})
    with pytest.raises(config.ConfigError, match="dem.binary.closure: 'nowhere.yaml' is neither"):
        config.validate({"dem": {"enabled": True, "binary": {"closure": "nowhere.yaml"}}})


def test_solver_output_that_is_not_utf8_is_read_with_replacement(tmp_path):
    """LIGGGHTS echoes its input and names the failing command in its error; bytes there that are
    not UTF-8 reach the runner's stdout reader and the log: read with U+FFFD in their place, the
    error is reported (DemError with the message), not a UnicodeDecodeError."""
    case = tmp_path / "c"
    case.mkdir()
    (case / "in.print").write_bytes(b'units si\nprint "caf\xe9 \xff done"\n')  # Latin-1, then a stray byte
    out = runner.run_driver("in.print", cwd=case)
    assert "caf\ufffd \ufffd done" in out, out[-500:]
    (case / "in.bad").write_bytes(b"units si\nbad_\xff\xfe_command 1\n")
    with pytest.raises(runner.DemError) as info:
        runner.run_driver("in.bad", cwd=case)
    msg = str(info.value)
    assert "Unknown command" in msg and "bad_\ufffd\ufffd_command" in msg, msg
    log = case / "log.liggghts"
    assert b"bad_\xff\xfe_command" in log.read_bytes()
    with pytest.raises(runner.DemError) as info:   # no stdout (a killed run's is lost): the log's tail
        runner._check(["wetbridge-liggghts"], 1, "", log)
    assert "bad_\ufffd\ufffd_command" in str(info.value)


def test_stage_contact_angle_reaches_the_fix(tmp_path):
    """dem.binary.contact_angle_deg = 20 (study.binary_collisions, model A, h0+ 0.01: ruptures
    after the rebound): the approach follows the Python solution at 20 deg (its forces, 6.14)
    within 1e-3 of the scales (measured 1.3e-5), and the bridge breaks where
    forces.rupture_distance(V_b, 20 deg) lies, 1.17 times its 0 deg value: between the last
    sample with the bridge and the first without (5 steps apart). dem.bed.contact_angle_deg
    reaches the bed's fix line (study.bed)."""
    import pandas as pd

    from wetbridge.dem import study

    theta = math.radians(20.0)
    s = study.binary_collisions({"models": ["A"], "h0_plus": 0.01, "contact_angle_deg": 20.0,
                                 "steps_per_crossing": 1000}, tmp_path / "binary")
    m = s["models"]["A"]
    assert m["outcome_dem"] == m["outcome_python"] == "rupture"
    assert m["approach_max_dev_D_over_Drup"] < 1e-3 and m["approach_max_dev_u_over_ut"] < 1e-3
    df = pd.read_csv(tmp_path / "binary/binary_A.csv")
    touched = int(np.flatnonzero(df.D.values < 0)[0])
    gone = touched + int(np.argmax(df.bridges.values[touched:] == 0))
    assert df.bridges.values[gone] == 0 and df.bridges.values[gone - 1] == 1
    V = df.V_b.values[gone - 1]
    d20, d0 = float(forces.rupture_distance(V, theta)), float(forces.rupture_distance(V, 0.0))
    assert d20 > 1.15 * d0
    # 1e-9 relative: the gap here and in the fix differ by round-off only
    assert df.D.values[gone - 1] <= d20 * (1 + 1e-9) < df.D.values[gone] * (1 + 2e-9)
    study.bed({"n_side": 3, "steps": 20, "vtk_every": 0, "contact_angle_deg": 20.0}, tmp_path / "bed")
    fix = [ln for ln in (tmp_path / "bed/case/in.liggghts").read_text().splitlines() if "wet/bridge" in ln]
    got = re.search(r"contact_angle (\S+)", fix[0])
    assert got and float(got.group(1)) == pytest.approx(theta, rel=1e-12), fix
