"""Regime-map analytics (thesis 6.4, Fig. 6.17, App. C): steady state, agglomerates, verdict,
impact statistics.

Independent references: AR(1) series with a known mean and transient (coverage counted
against the binomial distribution of the nominal 95%), built particle configurations whose
agglomerates and winding are known by construction, the Poisson pair count of a random
dilute gas, and made-up cells whose verdicts follow from the stated rule by hand.
"""
import math
import re

import numpy as np
import pandas as pd
import pytest
from scipy.signal import lfilter

from wetbridge import forces
from wetbridge.regime import agglomerates, plots, steady, verdict


# ------------------------------------------------------------------ steady state
def _ar1(rng, reps, n, phi, sigma=1.0):
    """AR(1) with stationary start: marginal standard deviation sigma."""
    e = rng.normal(size=(reps, n)) * sigma * math.sqrt(1 - phi**2)
    e[:, 0] = rng.normal(size=reps) * sigma
    return lfilter([1.0], [1.0, -phi], e, axis=1)


MU, PHI, T0, RAMP = 2.0, 0.9, 1000, 8.0


def _with_transient(x):
    t = np.arange(x.shape[-1], dtype=float)
    return t, MU + x + np.where(t < T0, RAMP * (1.0 - t / T0), 0.0)


def test_interval_coverage_on_ar1_with_transient():
    """1000 replicates: the count of 95% intervals that hold the true mean is Binomial(1000, 0.95)
    if the interval is right: 950 +- 6.9; accepted within 3 standard deviations."""
    R, n = 1000, 8000
    t, y = _with_transient(_ar1(np.random.default_rng(0), R, n, PHI))
    hits, ends, hw = 0, [], []
    for yy in y:
        est = steady.estimate(t, yy, with_tau=False)
        hits += est.low <= MU <= est.high
        ends.append(est.i_transient)
        hw.append(est.halfwidth)
        assert est.steady
    sd = math.sqrt(R * 0.95 * 0.05)
    assert abs(hits - 0.95 * R) <= 3 * sd, hits
    # the half-width is the one of the mean of n - T0 samples of an AR(1): 1.96 sigma sqrt(tau/n)
    tau = (1 + PHI) / (1 - PHI)
    assert np.median(hw) == pytest.approx(2.09 * math.sqrt(tau / (n - T0)), rel=0.2)


def test_transient_end_detected_near_the_true_one():
    """MSER stops truncating where the left-over ramp is about as large as the noise of its
    5-sample batch means (about 1 sigma here): 1 - 1/8 of the ramp's length; the true end 1000."""
    t, y = _with_transient(_ar1(np.random.default_rng(1), 200, 5000, PHI))
    ends = np.array([steady.mser(yy)[0] for yy in y])
    assert 0.75 * T0 <= np.median(ends) <= 1.05 * T0
    assert np.percentile(ends, 95) <= 1.2 * T0
    # no transient: hardly anything is cut
    x = _ar1(np.random.default_rng(2), 200, 5000, PHI)
    ends0 = np.array([steady.mser(MU + xx)[0] for xx in x])
    assert np.median(ends0) <= 0.05 * 5000


def test_trend_is_not_steady_and_the_stop_rule_runs_to_t_end():
    t = np.arange(2000.0)
    y = 1.0 + 1e-3 * t + 0.01 * np.random.default_rng(3).normal(size=t.size)
    assert not steady.estimate(t, y).steady
    rp = steady.stop_time(t, y, tol=0.5, t_end=t[-1], chunk=100)
    assert rp.reason == "t_end" and rp.t_stop == t[-1] and rp.saved == 0.0


def test_stop_rule_fires_when_the_interval_is_narrow_enough():
    """tol 5% of |mean| = 0.1: the half-width 2.1 sigma sqrt(tau/n) (tau = 19) reaches it near
    n = 8400 samples after the transient; fed in chunks of 200, the rule stops there (a little
    later: the interval must stay narrow over the last 10% of the samples)."""
    n = 40000
    t, y = _with_transient(_ar1(np.random.default_rng(4), 1, n, PHI))
    y = y[0]
    rule = steady.StopRule(tol=0.05, t_end=t[-1], relative=True)
    d = None
    for k in range(0, n, 200):
        d = rule.update(t[k:k + 200], y[k:k + 200])
        if d.stop:
            break
    assert d.reason == "tolerance" and rule.stopped
    est = d.estimate
    assert est.halfwidth <= 0.05 * abs(est.mean)
    assert abs(est.mean - MU) <= 2 * est.halfwidth
    assert est.tau == pytest.approx(19.0, rel=0.25)          # (1 + phi)/(1 - phi)
    expected = T0 + 2.09**2 * 19 / 0.1**2
    assert 0.5 * expected <= d.t <= 2.0 * expected
    rec = rule.record()
    assert rec["reason"] == "tolerance" and rec["t_stop"] == d.t
    with pytest.raises(steady.SteadyError, match="already stopped"):
        rule.update([t[-1] + 1], [1.0])
    # the replay on the full series stops at the same sample; the rest of the run is saved
    rp = steady.stop_time(t, y, tol=0.05, chunk=200)
    assert rp.reason == "tolerance" and rp.t_stop == d.t
    assert rp.saved == pytest.approx((t[-1] - d.t) / (t[-1] - t[0]))
    # absolute tolerance 0.1 is the same rule here (|mean| ~ 2 x 0.05)
    ra = steady.stop_time(t, y, tol=0.1, relative=False, chunk=200)
    assert ra.reason == "tolerance" and abs(ra.t_stop - d.t) <= 0.2 * d.t


def test_interval_at_the_adaptive_stop_covers_the_mean():
    """The interval the stop rule stops with (tol 6%: about 5800 samples after the transient,
    checks every 500 samples) holds the true mean in 95% of 150 replicates, within 3 binomial
    standard deviations (2.7 counts each). Without the batch-length condition this fell to ~60%."""
    R, n = 150, 20000
    t, y = _with_transient(_ar1(np.random.default_rng(9), R, n, PHI))
    hits, stops, early = 0, [], 0
    for yy in y:
        rp = steady.stop_time(t, yy, tol=0.06, chunk=500)
        early += rp.reason == "tolerance"
        hits += rp.estimate.low <= MU <= rp.estimate.high
        stops.append(rp.t_stop)
    assert abs(hits - 0.95 * R) <= 3 * math.sqrt(R * 0.95 * 0.05), hits
    assert early >= 0.9 * R
    assert 0.5 * n > np.median(stops) > T0 + 2.09**2 * 19 / 0.12**2 * 0.7


def test_stop_rule_ends_at_t_end_if_never_converged():
    t, y = _with_transient(_ar1(np.random.default_rng(5), 1, 3000, PHI))
    rule = steady.StopRule(tol=1e-4, t_end=2999.0)
    for k in range(0, 3000, 500):
        d = rule.update(t[k:k + 500], y[0, k:k + 500])
    assert d.stop and d.reason == "t_end" and d.t == 2999.0


@pytest.mark.parametrize("kw, key", [(dict(tol=0.0, t_end=1.0), "tol"), (dict(tol=0.1, t_end=math.inf), "t_end"),
                                     (dict(tol=0.1, t_end=1.0, alpha=1.5), "alpha"),
                                     (dict(tol=0.1, t_end=1.0, min_samples=5), "min_samples"),
                                     (dict(tol=0.1, t_end=1.0, confirm=2.0), "confirm")])
def test_stop_rule_bad_settings_named(kw, key):
    with pytest.raises(steady.SteadyError, match=key):
        steady.StopRule(**kw)


# ------------------------------------------------------------------ agglomerates
L, R = 10.0, 0.5


def _chain(n, start=(5.3, 2.0, 3.0), step=(1.0, 0.0, 0.0)):
    """n spheres of radius R, centres 1.0 apart (touching), wrapped into the box."""
    x = np.asarray(start) + np.outer(np.arange(n), step)
    return np.mod(x, L)


def test_chain_wrapping_across_a_face_spans():
    """10 touching spheres at spacing 1 in a box of 10: the 10th touches the 1st through the
    periodic face: one loop with winding (1, 0, 0)."""
    x = _chain(10)
    a = agglomerates.find(x, R, (L, L, L), gap=1e-9)
    assert a.n_clusters == 1 and a.largest == 10 and a.bonds.shape == (10, 2)
    assert a.false_fluidization and a.span_dim[0] == 1
    assert np.array_equal(np.abs(a.windings[0]), [[1, 0, 0]])
    # the same along y
    a2 = agglomerates.find(_chain(10, step=(0, 1.0, 0)), R, (L, L, L), gap=1e-9)
    assert a2.false_fluidization and np.array_equal(np.abs(a2.windings[0]), [[0, 1, 0]])


def test_cluster_crossing_a_face_does_not_span():
    """9 of the 10: extent 8 of 10 and across the x face, but no loop: no span. A ring that
    crosses a face (loop with zero winding) does not span either."""
    a = agglomerates.find(_chain(9), R, (L, L, L), gap=1e-9)
    assert a.largest == 9 and not a.false_fluidization
    # a square ring of 4 x 4 touching spheres (12 spheres) centred on the x = 0 face
    ring = [(i, 0) for i in range(4)] + [(3, j) for j in range(1, 4)] + [(i, 3) for i in (2, 1, 0)] + [(0, j) for j in (2, 1)]
    x = np.mod(np.array([(i - 1.5, 4.0 + j, 5.0) for i, j in ring]), L)
    a = agglomerates.find(x, R, (L, L, L), gap=1e-9)
    assert a.largest == 12 and a.bonds.shape[0] == 12 and not a.false_fluidization


def test_non_periodic_axis_does_not_wrap():
    x = _chain(10)
    a = agglomerates.find(x, R, {"lo": (0, 0, 0), "hi": (L, L, L), "periodic": (False, True, True)}, gap=1e-9)
    # the bond through the x face (centres 9.3 and 0.3) is gone; the chain is still one piece
    assert a.largest == 10 and a.bonds.shape[0] == 9 and not a.false_fluidization
    assert not any(set(b) == {4, 5} for b in a.bonds.tolist())


def test_simple_cubic_lattice_spans_in_three_directions():
    g = np.arange(10) + 0.5
    x = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
    a = agglomerates.find(x, R, (L, L, L), gap=1e-9)
    assert a.n_clusters == 1 and a.bonds.shape[0] == 3 * 1000
    assert a.false_fluidization and a.span_dim[0] == 3
    # one layer of it (z = 0.5): a sheet wrapped along x and y, not z
    s = agglomerates.find(x[x[:, 2] == 0.5], R, (L, L, L), gap=1e-9)
    assert s.n_clusters == 1 and s.span_dim[0] == 2 and not np.any(s.windings[0][:, 2])


def test_random_dilute_gas_small_clusters():
    """2000 random points in a periodic box of 40: pairs closer than d = 1 are Poisson with mean
    N(N-1)/2 (4/3 pi d^3)/V = 130.8; accepted within 4 standard deviations. Clusters stay small."""
    rng = np.random.default_rng(7)
    N, Lb = 2000, 40.0
    x = rng.uniform(0, Lb, (N, 3))
    a = agglomerates.find(x, 0.5, (Lb,) * 3)
    mean = N * (N - 1) / 2 * (4 / 3 * math.pi) / Lb**3
    assert abs(a.bonds.shape[0] - mean) <= 4 * math.sqrt(mean)
    assert a.largest <= 6 and not a.false_fluidization
    sd = a.size_distribution()
    assert sd.sum() == a.n_clusters and (np.arange(sd.size) * sd).sum() == N
    # brute-force check of the pairs (all minimum-image distances)
    d = x[:, None, :] - x[None, :, :]
    d -= Lb * np.round(d / Lb)
    close = np.argwhere(np.triu((d**2).sum(-1) <= 1.0, 1))
    assert np.array_equal(close, a.bonds)


def test_pairs_by_tag_and_rupture_distance():
    """Bridged pairs given by atom tags; the same bonds from the distance criterion with the
    Lian rupture distance of the bridge volume (6.13)."""
    rng = np.random.default_rng(8)
    x = _chain(10)
    ids = rng.permutation(np.arange(101, 111))
    V_b = 1e-3                                      # bridge volume (R = 0.5 units)
    D = float(forces.rupture_distance(V_b))        # 0.1
    x = x.copy()
    box = (10 * (1.0 + 0.5 * D),) + (L, L)        # gaps D/2 < D_rup: all bridged, also across x
    x[:, 0] = np.mod(5.3 + np.arange(10) * (1.0 + 0.5 * D), box[0])
    by_gap = agglomerates.find(x, R, box, gap=D)
    assert by_gap.false_fluidization and by_gap.bonds.shape[0] == 10
    tags = np.array([[ids[i], ids[(i + 1) % 10]] for i in range(10)])
    by_tag = agglomerates.find(x, R, box, pairs=tags, ids=ids)
    assert np.array_equal(by_tag.bonds, by_gap.bonds) and by_tag.false_fluidization
    # without the bond that closes the loop: a chain, no span
    open_chain = agglomerates.find(x, R, box, pairs=tags[:-1], ids=ids)
    assert open_chain.largest == 10 and not open_chain.false_fluidization
    with pytest.raises(agglomerates.AgglomerateError, match="tag 999"):
        agglomerates.find(x, R, box, pairs=[[ids[0], 999]], ids=ids)


def test_box_too_small_is_refused():
    with pytest.raises(agglomerates.AgglomerateError, match="too small"):
        agglomerates.find(np.zeros((2, 3)) + 0.1, 0.5, (1.5, 10, 10))


# ------------------------------------------------------------------ verdict
def test_compare_rule_by_hand():
    # r = 0.3, h_r = sqrt(0.01^2 + 1.3^2 0.02^2) = 0.02835: differs
    out, r, h = verdict.compare(1.3, 0.01, 1.0, 0.02)
    assert out == "differs" and r == pytest.approx(0.3) and h == pytest.approx(math.hypot(0.01, 1.3 * 0.02))
    assert verdict.compare(1.05, 0.01, 1.0, 0.01)[0] == "similar"      # 0.05 + 0.0145 <= 0.1
    assert verdict.compare(1.15, 0.1, 1.0, 0.1)[0] == "unresolved"     # 0.15 - 0.152 < 0.1 < 0.15 + 0.152
    assert verdict.compare(1.15, math.nan, 1.0, 0.1)[0] == "unresolved"


def _runs(cells):
    rows = []
    for (bo, boca), models in cells.items():
        for m, (v, h, *span) in models.items():
            rows.append(dict(Bo=bo, BoCa=boca, model=m, slip=v, slip_hw=h, spanning=span[0] if span else 0.0))
    return pd.DataFrame(rows)


CELLS = {
    (1.0, 0.0): {"A": (0.50, 0.01), "B": (0.49, 0.01), "C": (0.51, 0.01)},        # similar
    (20.0, 1.0): {"A": (0.60, 0.01), "B": (0.58, 0.01), "C": (0.75, 0.01)},       # C differs
    (20.0, 10.0): {"A": (0.60, 0.08), "B": (0.58, 0.08), "C": (0.70, 0.08)},      # undecided
    (220.0, 1000.0): {"A": (1.2, 0.05, 0.9), "B": (1.1, 0.05, 0.2), "C": (1.3, 0.05, 0.8)},   # false fl.
    (20.0, 100.0): {"A": (0.70, 0.01), "B": (0.60, 0.01), "C": (0.72, 0.01)},     # similar to A only
}


def test_each_verdict_reachable_and_undecided_under_large_uncertainty(tmp_path):
    cells = verdict.map_cells(_runs(CELLS))
    got = {(r.Bo, r.BoCa): r.verdict for r in cells.itertuples()}
    assert got == {(1.0, 0.0): "similar", (20.0, 1.0): "C differs", (20.0, 10.0): "undecided",
                   (220.0, 1000.0): "false fluidization", (20.0, 100.0): "similar"}
    row = cells.set_index(["Bo", "BoCa"]).loc[(20.0, 1.0)]
    assert row.slip_C == 0.75 and row.slip_C_hw == 0.01 and "C vs A: +25.0%" in row.reason
    # the same differences with small intervals are resolved: the undecided cell becomes C differs
    sharp = {k: {m: (v[0], 0.005) + tuple(v[2:]) for m, v in ms.items()} for k, ms in CELLS.items()}
    assert verdict.map_cells(_runs(sharp)).set_index(["Bo", "BoCa"]).loc[(20.0, 10.0)].verdict == "C differs"
    path = tmp_path / "regime" / "regime_map.csv"
    verdict.write_map(cells, path)
    back = pd.read_csv(path)
    assert len(back) == 5 and list(back.columns[:2]) == ["Bo", "BoCa"] and set(back.verdict) == set(verdict.VERDICTS)
    fig = tmp_path / "regime" / "regime_map.png"
    plots.regime_map(cells, fig)
    assert fig.stat().st_size > 5000


def test_a_run_without_a_usable_interval_leaves_its_cell_undecided():
    """C differs from A by 25% with narrow intervals (C differs), but C's batches are shorter than
    its stop rule asks: collect marks its half-width infinite and the cell is undecided, saying why."""
    from wetbridge.regime.collect import _map_input

    runs = pd.DataFrame([
        {"run": "a", "model": "A", "Bo": 20.0, "BoCa": 1.0, "h0": 0.036, "liquid": "uniform", "slip": 0.60,
         "slip_hw": 0.01, "batch_over_tau": 12.0, "min_batch_tau": 10.0},
        {"run": "c", "model": "C", "Bo": 20.0, "BoCa": 1.0, "h0": 0.036, "liquid": "uniform", "slip": 0.75,
         "slip_hw": 0.01, "batch_over_tau": 1.5, "min_batch_tau": 10.0}])
    assert verdict.map_cells(runs).verdict.iloc[0] == "C differs"
    cell = verdict.map_cells(_map_input(runs)).iloc[0]
    assert cell.verdict == "undecided" and "no usable interval" in cell.reason and "+25.0%" in cell.reason
    runs.loc[1, "batch_over_tau"] = 10.0   # long enough: the verdict stands
    assert verdict.map_cells(_map_input(runs)).verdict.iloc[0] == "C differs"


def test_retention_verdict():
    ret = pd.DataFrame([
        dict(Bo=20.0, BoCa=1.0, model="A", statistic="liquid_spread", value=0.30, value_hw=0.01),
        dict(Bo=20.0, BoCa=1.0, model="B", statistic="liquid_spread", value=0.31, value_hw=0.01),
        dict(Bo=20.0, BoCa=1.0, model="C", statistic="liquid_spread", value=0.45, value_hw=0.01),
        dict(Bo=1.0, BoCa=0.0, model="A", statistic="liquid_spread", value=0.30, value_hw=0.005),
        dict(Bo=1.0, BoCa=0.0, model="C", statistic="liquid_spread", value=0.31, value_hw=0.005),
    ])
    cells = verdict.map_cells(_runs(CELLS), retention=ret).set_index(["Bo", "BoCa"])
    assert cells.loc[(20.0, 1.0)].retention == "retention"
    assert cells.loc[(1.0, 0.0)].retention == "no retention"
    assert pd.isna(cells.loc[(20.0, 10.0)].retention) or cells.loc[(20.0, 10.0)].retention == ""


def test_liquid_spread():
    """A fraction f of the particles wetted equally, the rest dry: std/mean = sqrt(1/f - 1)."""
    L = np.zeros(1000)
    L[:250] = 3.0
    assert verdict.liquid_spread(L) == pytest.approx(math.sqrt(1 / 0.25 - 1), rel=1e-12)
    assert verdict.liquid_spread(np.full(10, 2.0)) == 0.0


def test_map_cells_refuses_bad_input():
    with pytest.raises(verdict.VerdictError, match="model must be one of"):
        verdict.map_cells(pd.DataFrame([dict(Bo=1, BoCa=1, model="D", slip=1, slip_hw=0.1)]))
    with pytest.raises(verdict.VerdictError, match="lack columns"):
        verdict.map_cells(pd.DataFrame([dict(Bo=1, BoCa=1, model="C", slip=1)]))


def test_slip_and_partition_figures(tmp_path):
    runs = _runs(CELLS).assign(h0=0.0037)
    t = np.linspace(0, 1, 50)
    series = {f"run{k}": pd.DataFrame(dict(t=t, surface_liquid=1 - 0.3 * t, bridge_liquid=0.3 * t)) for k in range(3)}
    a = agglomerates.find(_chain(10), R, (L, L, L), gap=1e-9)
    plots.snapshot(_chain(10), a, tmp_path / "snap.png")
    assert (tmp_path / "snap.png").stat().st_size > 3000
    # all products of a study with two film heights: the map at the smaller one
    runs2 = pd.concat([runs, runs.assign(h0=0.036, slip=runs.slip * 1.5)], ignore_index=True)
    out = verdict.write_outputs(runs2, tmp_path / "regime", series=series)
    assert set(out) == {"regime_map_csv", "regime_map", "slip_vs_Bo", "slip_vs_BoCa", "slip_vs_Bo_h0", "liquid_partition"}
    back = pd.read_csv(out["regime_map_csv"])
    assert len(back) == 5 and back.slip_A.max() == pytest.approx(1.2)
    assert all(p.stat().st_size > 3000 for k, p in out.items() if k != "regime_map_csv")


# ------------------------------------------------------------------ impacts (real LIGGGHTS)
from wetbridge.dem import inputs, runner, scenes   # noqa: E402
from wetbridge.regime import impacts   # noqa: E402

RP, DT = 7.25e-5, 1.0e-6      # Table 6.2: d_p 145 um, dt_p 1e-6 s

needs_liggghts = pytest.mark.skipif(not runner.extension_available(), reason="LIGGGHTS extension not built")


def _pair_input(case, x1, x2, v1, v2, periodic=False, ext=1e-3, procs=None):
    """Two dry spheres (radius RP) at x1, x2 with velocities v1, v2 (3-vectors), linear
    spring-dashpot contact (Table 6.2), no gravity; fix wetbridge/impacts logging to case/imp."""
    case.mkdir(parents=True, exist_ok=True)
    inputs.render("contact.in.tmpl", case / "contact.in", inputs.contact_values(ntypes=1))
    f = lambda a: " ".join(repr(float(c)) for c in a)   # noqa: E731
    lines = ["atom_style granular", "atom_modify map array", f"boundary {'p' if periodic else 'f'} f f", "newton off",
             "communicate single vel yes", "units si"]
    if procs:
        lines.append(f"processors {procs}")
    lines += [f"region box block {-ext} {ext} {-ext} {ext} {-ext} {ext} units box", "create_box 1 box",
              f"neighbor {0.1 * RP} bin", "neigh_modify delay 0", "include contact.in",
              f"create_atoms 1 single {f(x1)} units box", f"create_atoms 1 single {f(x2)} units box",
              f"set group all diameter {2 * RP} density 1600", "velocity all set 0 0 0 units box",
              "set atom 1 vx {} vy {} vz {}".format(*v1), "set atom 2 vx {} vy {} vz {}".format(*v2),
              "fix imp all wetbridge/impacts file imp", "fix integr all nve/sphere", f"timestep {DT}"]
    (case / "in.pair").write_text("\n".join(lines) + "\n")
    return case / "in.pair"


def _run_inprocess(inp, steps, omega1=None):
    import os
    cwd = os.getcwd()
    os.chdir(inp.parent)
    try:
        with runner.Liggghts() as lmp:
            lmp.file(inp.name)
            if omega1 is not None:
                ids = lmp.atom_array("id")
                lmp.atom_array("omega")[np.flatnonzero(ids == 1)[0]] = omega1
            lmp.command(f"run {steps}")
    finally:
        os.chdir(cwd)
    return impacts.read(inp.parent / "imp")


def _first_contact_step(x1, x2, v1, v2):
    """Step k >= 1 at which |x2 - x1| first drops below 2 RP, positions x + k dt v (no force
    acts before contact), and the centre line then."""
    x1, x2, v1, v2 = (np.asarray(a, float) for a in (x1, x2, v1, v2))
    for k in range(1, 100000):
        d = (x2 + k * DT * v2) - (x1 + k * DT * v1)
        if d @ d < (2 * RP) ** 2:
            dp = d - DT * (v2 - v1)            # the step before: clear of the contact distance, and
            margin = 1e-3 * DT * np.linalg.norm(v2 - v1)   # this one clearly inside (no tie)
            assert math.sqrt(dp @ dp) - 2 * RP > margin and 2 * RP - math.sqrt(d @ d) > margin
            return k, d
    raise AssertionError("no contact")


U = 0.05   # relative approach speed (m/s): 10% of the Table 6.2 terminal velocity


@needs_liggghts
@pytest.mark.liggghts
@pytest.mark.parametrize("spin", [0.0, 200.0])
def test_impacts_head_on_one_onset_at_the_approach_speed(tmp_path, spin):
    """Head-on at relative speed U, gap crossed in the middle of step 290 -> 291: one onset at
    step 291 with v_n = U and v_t = 0; with particle 1 spinning at w about z, the contact point
    moves tangentially at R w. No force acts before the contact, so the logged velocities are the
    initial ones: only subtractions round (tolerance 1e-12 relative). The pair bounces (e = 0.9)
    and separates: no second onset."""
    gap = 290.5 * U * DT
    x1, x2 = (-(RP + gap / 2), 0, 0), (RP + gap / 2, 0, 0)
    v1, v2 = (U / 2, 0, 0), (-U / 2, 0, 0)
    inp = _pair_input(tmp_path, x1, x2, v1, v2)
    df = _run_inprocess(inp, 800, omega1=(0.0, 0.0, spin))
    k, _ = _first_contact_step(x1, x2, v1, v2)
    assert k == 291 and len(df) == 1
    row = df.iloc[0]
    assert (row.step, row.tag_a, row.tag_b) == (291, 1, 2)
    assert row.t == pytest.approx(291 * DT, rel=1e-12)
    assert row.v_n == pytest.approx(U, rel=1e-12)
    assert abs(row.v_t - RP * spin) <= 1e-12 * U


@needs_liggghts
@pytest.mark.liggghts
def test_impacts_oblique_onset_speeds_from_the_contact_normal(tmp_path):
    """Impact parameter b = R (30 degrees off head-on at touching): at the onset step the centre
    line is d = x2 - x1 of the free flight; v_n = U d_x/|d|, v_t = U b/|d| (relative 1e-9: the
    solver's positions are sums of k increments, the reference k * dt * v)."""
    b = RP
    x1, x2 = (-1.2 * RP, 0, 0), (1.2 * RP + 0.37 * U * DT, b, 0)
    v1, v2 = (U / 2, 0, 0), (-U / 2, 0, 0)
    inp = _pair_input(tmp_path, x1, x2, v1, v2)
    df = _run_inprocess(inp, 1500)
    k, d = _first_contact_step(x1, x2, v1, v2)
    assert len(df) == 1 and df.step.iloc[0] == k
    r = math.sqrt(d @ d)
    assert df.v_n.iloc[0] == pytest.approx(U * d[0] / r, rel=1e-9)
    assert df.v_t.iloc[0] == pytest.approx(U * b / r, rel=1e-9)
    assert math.degrees(math.atan2(df.v_t.iloc[0], df.v_n.iloc[0])) == pytest.approx(30.0, abs=0.5)


@needs_liggghts
@pytest.mark.liggghts
def test_impacts_across_a_periodic_face_and_a_process_boundary_logged_once(tmp_path):
    """The pair meets through the periodic x face (one rank: both ghost images are in the list),
    and on two ranks with the pair split between them: one onset in all the rank logs, v_n = U."""
    ext = 1e-3
    gap = 120.5 * U * DT
    x1, x2 = (ext - RP - gap / 2, 0, 0), (-ext + RP + gap / 2, 0, 0)   # 1 near x_hi, 2 near x_lo
    inp = _pair_input(tmp_path / "periodic", x1, x2, (U / 2, 0, 0), (-U / 2, 0, 0), periodic=True, ext=ext)
    df = _run_inprocess(inp, 500)
    assert len(df) == 1 and df.step.iloc[0] == 121 and df.v_n.iloc[0] == pytest.approx(U, rel=1e-12)
    gap = 290.5 * U * DT
    inp2 = _pair_input(tmp_path / "mpi", (-(RP + gap / 2), 0, 0), (RP + gap / 2, 0, 0), (U / 2, 0, 0), (-U / 2, 0, 0),
                       procs="2 1 1")
    with open(inp2, "a") as fh:
        fh.write("run 800\n")
    runner.run_driver(inp2, cwd=inp2.parent, nprocs=2)
    files = impacts.log_files(inp2.parent / "imp")
    assert [p.name for p in files] == ["imp.0", "imp.1"]
    df2 = impacts.read(inp2.parent / "imp")
    assert len(df2) == 1 and df2.step.iloc[0] == 291 and df2.v_n.iloc[0] == pytest.approx(U, rel=1e-12)


def _bed(case, **kw):
    inp = scenes.bed_case(case, model="dry", n_side=(4, 4, 4), spacing_over_d=1.05, v_rms=0.2, dt=DT,
                          thermo_every=10000, **kw)
    with open(inp, "a") as fh:
        fh.write("fix imp all wetbridge/impacts file imp\n")
    return inp


@needs_liggghts
@pytest.mark.liggghts
def test_impacts_in_a_bed_equal_the_onsets_seen_from_outside(tmp_path):
    """64 dry particles in a periodic box, random velocities: the contact pairs, computed in
    Python from the positions after every step (minimum image, gap < 0), change from not touching
    to touching exactly at the logged (step, tag_a, tag_b) onsets, among them onsets through the
    periodic faces and after particles moved across them."""
    import os
    inp = _bed(tmp_path)
    steps = 1500
    cwd = os.getcwd()
    os.chdir(tmp_path)
    seen, across = set(), set()
    try:
        with runner.Liggghts() as lmp:
            lmp.file(inp.name)
            lmp.command("run 0")
            L = 4 * 1.05 * 2 * RP

            def touching():
                ids = lmp.atom_array("id").copy()
                x = lmp.atom_array("x").copy()
                p = agglomerates.contact_pairs(x, lmp.atom_array("radius").copy(), (L,) * 3)
                t = np.sort(ids[p], axis=1)
                face = np.any(np.abs(x[p[:, 1]] - x[p[:, 0]]) > 0.5 * L, axis=1)   # through a periodic face
                return {(int(a), int(b)) for a, b in t}, {(int(a), int(b)) for a, b in t[face]}

            before, _ = touching()
            for k in range(1, steps + 1):
                lmp.command("run 1 pre no post no")
                now, face = touching()
                seen |= {(k, a, b) for a, b in now - before}
                across |= {(k, a, b) for a, b in (now - before) & face}
                before = now
    finally:
        os.chdir(cwd)
    df = impacts.read(tmp_path / "imp")
    logged = {(int(s), int(a), int(b)) for s, a, b in zip(df.step, df.tag_a, df.tag_b)}
    assert len(seen) > 50 and len(across) > 3
    assert logged == seen
    assert (df.v_n > 0).mean() > 0.99


@needs_liggghts
@pytest.mark.liggghts
def test_impacts_one_and_two_ranks_log_the_same_onsets(tmp_path):
    """The same bed on 1 and 2 ranks (particles migrate between them): the same onsets, once each;
    impact speeds equal to 1e-9 relative (the ranks' force sums differ by round-off)."""
    out = {}
    for n in (1, 2):
        inp = _bed(tmp_path / f"np{n}")
        with open(inp, "a") as fh:
            fh.write("run 1500\n")
        runner.run_driver(inp, cwd=inp.parent, nprocs=n)
        out[n] = impacts.read(inp.parent / "imp")
    a, b = out[1], out[2]
    assert len(a) > 50 and len(impacts.log_files(tmp_path / "np2" / "imp")) == 2
    assert a[["step", "tag_a", "tag_b"]].equals(b[["step", "tag_a", "tag_b"]])
    assert np.allclose(a.v_n, b.v_n, rtol=1e-9, atol=0) and np.allclose(a.v_t, b.v_t, rtol=1e-9, atol=1e-12 * U)
    st = impacts.statistics(a, u_t=0.5)
    assert st["n"] == len(a) and 0 < st["mean_vn"] < 2 and st["fraction_vt_gt_vn"] + st["fraction_vt_lt_vn"] <= 1
    impacts.figure(st, tmp_path / "impacts.png")
    assert (tmp_path / "impacts.png").stat().st_size > 3000


@needs_liggghts
@pytest.mark.liggghts
def test_impacts_resumed_from_a_restart_lose_and_double_no_onset(tmp_path):
    """700 steps, write_restart, then a second process reads it and runs 300 more steps with the
    fix appending to the same logs: the contacts present at the restart are not logged again and
    the onsets are those of one 1000-step run (LIGGGHTS's restart perturbs positions at round-off;
    the onset steps and pairs are compared, and v_n to 1e-6 relative)."""
    ref = _bed(tmp_path / "ref")
    with open(ref, "a") as fh:
        fh.write("run 700\nrun 300\n")
    runner.run_driver(ref.name, cwd=ref.parent)
    first = _bed(tmp_path / "first")
    with open(first, "a") as fh:
        fh.write("run 700\nwrite_restart state.restart\n")
    runner.run_driver(first.name, cwd=first.parent)
    keep = ("neighbor", "neigh_modify", "include", "fix ", "timestep")
    body = [ln.replace("wetbridge/impacts file imp", "wetbridge/impacts file imp append yes")
            for ln in first.read_text().splitlines() if ln.startswith(keep)]
    (first.parent / "in.second").write_text("newton off\ncommunicate single vel yes\nunits si\n"
                                            "read_restart state.restart\n" + "\n".join(body) + "\nrun 300\n")
    runner.run_driver("in.second", cwd=first.parent)
    a, b = impacts.read(tmp_path / "ref" / "imp"), impacts.read(tmp_path / "first" / "imp")
    assert (a.step > 700).sum() > 20 and (a.step <= 700).sum() > 20
    assert a[["step", "tag_a", "tag_b"]].equals(b[["step", "tag_a", "tag_b"]])
    assert np.allclose(a.v_n, b.v_n, rtol=1e-6, atol=0)


@needs_liggghts
@pytest.mark.liggghts
def test_agglomerates_from_the_bridges_of_fix_wet_bridge(tmp_path, monkeypatch):
    """A wet bed (model A, 216 particles, periodic): the bridged pairs read from the fix are as
    many as its bridge total, each within the Lian rupture distance of its own volume (6.13), and
    their agglomerates are unions of the agglomerates of all pairs within the largest rupture
    distance (a bridge is such a pair; tolerance 1e-9 of the radius for the positions' round-off)."""
    inp = scenes.bed_case(tmp_path, model="A", n_side=(6, 6, 6), spacing_over_d=1.05, h0=0.05, dt=1e-7,
                          v_rms=0.5, thermo_every=100000)
    monkeypatch.chdir(tmp_path)
    with runner.Liggghts() as lmp:
        lmp.file(inp.name)
        lmp.command("run 3000")
        tags, vol = agglomerates.bridge_pairs(lmp)
        n_total = lmp.totals()["bridges"]
        ids = lmp.atom_array("id").copy()
        x = lmp.atom_array("x").copy()
        r = lmp.atom_array("radius").copy()
    L = 6 * 1.05 * 2 * RP
    assert len(tags) > 20 and len(tags) == n_total and np.all(tags[:, 0] < tags[:, 1])
    a = agglomerates.find(x, r, (L,) * 3, pairs=tags, ids=ids)
    assert a.bonds.shape[0] == len(tags)
    idx = np.searchsorted(ids, tags, sorter=np.argsort(ids))
    idx = np.argsort(ids)[idx]
    d = x[idx[:, 1]] - x[idx[:, 0]]
    d -= L * np.round(d / L)
    gap = np.sqrt((d * d).sum(1)) - r[idx[:, 0]] - r[idx[:, 1]]
    assert np.all(gap <= forces.rupture_distance(vol) + 1e-9 * RP)
    wide = agglomerates.find(x, r, (L,) * 3, gap=float(forces.rupture_distance(vol.max())) + 1e-9 * RP)
    # every bridged agglomerate lies inside one agglomerate of the distance criterion
    for c in range(a.n_clusters):
        assert np.unique(wide.labels[a.labels == c]).size == 1


@needs_liggghts
@pytest.mark.liggghts
@pytest.mark.parametrize("args, message", [("max_contacts 8", "keyword file PATH is required"),
                                           ("file imp max_contacts 0", r"max_contacts must be in \[1, 256\]"),
                                           ("file imp append maybe", "append must be yes or no")])
def test_impacts_bad_fix_arguments_named(tmp_path, args, message):
    inp = _pair_input(tmp_path, (-2 * RP, 0, 0), (2 * RP, 0, 0), (0, 0, 0), (0, 0, 0))
    inp.write_text(inp.read_text().replace("wetbridge/impacts file imp", f"wetbridge/impacts {args}") + "run 1\n")
    # the driver directly: LIGGGHTS's error exit may print a few non-UTF-8 bytes after the message
    import subprocess
    res = subprocess.run([str(runner.DRIVER), "-in", inp.name, "-log", "none"], cwd=tmp_path, capture_output=True)
    out = res.stdout.decode(errors="replace")
    assert res.returncode != 0 and re.search("ERROR: fix wetbridge/impacts: " + message, out)
