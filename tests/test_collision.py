"""Collision dynamics (4.25-4.29, 6.20-6.21) against analytic limits, energy balances and the thesis's statements.

Measured with the defaults (d_p = 10 um, rho_p = 2000, V_b+ = 0.1, contact at S+ = 1e-3;
Table 6.2 with Bo = 200, BoCa = 90, reduced mass, e = 0.9):
  approach, water:      impact 0.0128 u_ref (0.0182 without viscous force), contact at t+ = 12.3
  approach, glycerine:  impact 1.3e-3 u_ref with viscous force (contact t+ = 3.2), 22 u_ref without;
                        its speed peaks at 0.21 u_ref right after release (overdamped:
                        4/3 S0+/X_v(S0+)), above the thesis's "< 0.1 u_ref", then decays.
  binary, h0+ = 0.01:   all models impact at 1.05-1.06 u_t and rupture after the rebound.
  binary, h0+ = 0.1:    peak speeds 1.10 (A), 1.13 (B, C), 1.21 (C_inf) u_t, impact 0.89-0.94 u_t,
                        all captured after the rebound.
The thesis's Re = 730 (water) and 6.34e-4 (glycerine) in 4.5.2 correspond to R = 10 um, i.e.
d_p = 20 um; Fig. 4.26's caption and docs/physics.md §8 say d_p = 10 um, which we use (Re = 365).
"""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from wetbridge import collision as col
from wetbridge.forces import mikami_force, pitois_force, pitois_xv
from wetbridge.scaling import film_to_liquid
from wetbridge.timescales import LIQUIDS, reynolds, t_acc_plus


# ----------------------------------------------------------------------------- integrator, analytic limits
def test_constant_force_is_uniformly_accelerated_with_rebound_capture_and_rupture():
    m, F, x0, v0 = 3.0, -2.0, 1.0, -0.3
    a = F / m
    tc = (-v0 - math.sqrt(v0**2 - 2 * a * x0)) / a  # x0 + v0 t + a t^2/2 = 0
    vc = v0 + a * tc
    tr = col.integrate_gap(m, lambda t, x, v: F, x0, v0, 10.0)
    assert tr.outcome == "contact"
    _, t_ev, x_ev, v_ev = tr.event("contact")
    assert t_ev == pytest.approx(tc, rel=1e-9) and v_ev == pytest.approx(vc, rel=1e-9)
    assert np.allclose(tr.x, x0 + v0 * tr.t + 0.5 * a * tr.t**2, atol=1e-9)
    # rebound with e = 0.5: apex h = (e vc)^2 / (2|a|)
    e = 0.5
    vr = -e * vc
    h = vr**2 / (2 * -a)
    cap = col.integrate_gap(m, lambda t, x, v: F, x0, v0, 10.0, restitution=e, rupture=lambda t: 2 * h)
    assert cap.outcome == "capture"
    _, t_cap, x_cap, _ = cap.event("capture")
    assert t_cap == pytest.approx(tc + vr / -a, rel=1e-8) and x_cap == pytest.approx(h, rel=1e-8)
    rup = col.integrate_gap(m, lambda t, x, v: F, x0, v0, 10.0, restitution=e, rupture=lambda t: 0.75 * h)
    assert rup.outcome == "rupture"
    _, t_r, _, v_r = rup.event("rupture")
    assert v_r == pytest.approx(math.sqrt(vr**2 + 2 * a * 0.75 * h), rel=1e-8)
    assert t_r == pytest.approx(tc + (v_r - vr) / a, rel=1e-8)


def test_lubrication_only_is_the_exact_solution():
    """m x'' = -c x'/x: first integral v(x) = v0 - (c/m) ln(x/x0), time by quadrature of 1/|v|."""
    m, c, x0, v0, x1 = 2.0, 0.7, 1.0, -1.0, 0.2
    tr = col.integrate_gap(m, lambda t, x, v: -c * v / x, x0, v0, 50.0, x_contact=x1)
    v_exact = lambda x: v0 - (c / m) * np.log(x / x0)  # noqa: E731
    assert np.allclose(tr.v, v_exact(tr.x), rtol=1e-7, atol=1e-9)
    t1, _ = quad(lambda x: 1.0 / abs(v_exact(x)), x1, x0, epsrel=1e-12)
    _, t_ev, _, v_ev = tr.event("contact")
    assert t_ev == pytest.approx(t1, rel=1e-7)
    assert v_ev == pytest.approx(v_exact(x1), rel=1e-7)


# ----------------------------------------------------------------------------- approach (4.29)
def _X(S, Vb=0.1):
    return 1.0 - 1.0 / math.sqrt(1.0 + 2.0 * Vb / (math.pi * S * S))


def test_approach_without_viscous_force_is_the_energy_integral():
    """(4/3 pi t_acc+) v^2/2 = int_S^S0 2 pi X_v ds; t = int dS/|v| (substitution S = S0 - u^2)."""
    tacc, S0 = 730.0, 0.1
    m = 4 / 3 * math.pi * tacc
    W = lambda S: quad(lambda s: 2 * math.pi * _X(s), S, S0, epsrel=1e-12, points=[0.0])[0]  # noqa: E731
    tr = col.approach(tacc, 0.1, S0, viscous=False)
    _, t_c, S_c, v_c = tr.event("contact")
    assert S_c == pytest.approx(0.0, abs=1e-12)
    assert -v_c == pytest.approx(math.sqrt(2 * W(1e-12) / m), rel=1e-7)
    t_exact, _ = quad(lambda u: 2 * u / math.sqrt(2 * W(S0 - u * u) / m) if u > 0 else 2 / math.sqrt(2 * 2 * math.pi * _X(S0) / m),
                      0.0, math.sqrt(S0), epsrel=1e-10)
    assert t_c == pytest.approx(t_exact, rel=1e-6)


def test_approach_of_glycerine_is_the_overdamped_solution():
    """t_acc+ -> 0: 0 = -2 X_v - 3/2 X_v^2 S'/S, so S' = -4 S/(3 X_v) and t(S) = int 3 X_v/(4 s) ds."""
    g = LIQUIDS["glycerine"]
    tacc = float(t_acc_plus(5e-6, 2000.0, g.sigma, g.mu_l))
    assert tacc == pytest.approx(5.03e-4, rel=1e-3)
    Sc = 1e-3
    tr = col.approach(tacc, 0.1, 0.1, viscous=True, S_contact_plus=Sc)
    t_od, _ = quad(lambda s: 3 * _X(s) / (4 * s), Sc, 0.1, epsrel=1e-12)
    _, t_c, _, v_c = tr.event("contact")
    assert t_c == pytest.approx(t_od, rel=2e-3)  # inertia delays by ~ t_acc+-scale lags only
    assert -v_c == pytest.approx(4 * Sc / (3 * _X(Sc)), rel=2e-3)
    # peak speed: the overdamped speed at release, 4 S0/(3 X_v(S0)) = 0.21 u_ref
    assert -tr.v.min() == pytest.approx(4 * 0.1 / (3 * _X(0.1)), rel=1e-2)


def test_approach_within_the_thesis_ranges():
    rows = {}
    for key in ("water", "glycerine"):
        lq = LIQUIDS[key]
        tacc = float(t_acc_plus(5e-6, 2000.0, lq.sigma, lq.mu_l))
        for viscous in (True, False):
            tr = col.approach(tacc, 0.1, 0.1, viscous=viscous, S_contact_plus=1e-3)
            _, t_c, _, v_c = tr.event("contact")
            rows[key, viscous] = (t_c, -v_c, -tr.v.min(), tacc)
    # water: impact speed of order 0.01 u_ref, never above u_ref, lubrication slows it a little
    t_w, u_w, umax_w, _ = rows["water", True]
    assert 0.005 < u_w < 0.05 and umax_w < 1.0
    assert rows["water", False][1] > u_w > 0.5 * rows["water", False][1]
    assert t_w > rows["water", False][0] and 5.0 < t_w < 50.0
    # glycerine: beyond u_ref without viscous forces; impact below 0.1 u_ref with them; contact later than t_acc+
    assert rows["glycerine", False][1] > 1.0
    t_g, u_g, _, tacc_g = rows["glycerine", True]
    assert u_g < 0.1 and t_g > tacc_g


def test_thesis_reynolds_numbers_correspond_to_R_10um():
    w, g = LIQUIDS["water"], LIQUIDS["glycerine"]
    assert reynolds(1e-5, w.mu_l, w.sigma, w.rho_l) == pytest.approx(730, rel=1e-3)
    assert reynolds(1e-5, g.mu_l, g.sigma, g.rho_l) == pytest.approx(6.34e-4, rel=2e-3)
    assert reynolds(5e-6, w.mu_l, w.sigma, w.rho_l) == pytest.approx(365, rel=1e-3)


# ----------------------------------------------------------------------------- binary collision (6.20-6.21)
def test_pair_parameters_from_Bo_and_BoCa():
    p = col.pair_parameters(200.0, 90.0)
    d, rho, g, vt = 1.45e-4, 1600.0, 9.81, 0.5
    assert 6 * p.sigma / (d**2 * rho * g) == pytest.approx(200.0, rel=1e-13)
    assert 6 * p.mu_l * vt / (d**2 * rho * g) == pytest.approx(90.0, rel=1e-13)
    assert p.Ca == pytest.approx(0.45, rel=1e-13)
    assert p.h_eps == pytest.approx(7.25e-6, rel=1e-13)  # as stated below 6.16
    assert p.mass == pytest.approx(0.5 * 4 / 3 * math.pi * (d / 2) ** 3 * rho, rel=1e-13)
    assert col.pair_parameters(200.0, 90.0, inertia="single").mass == pytest.approx(2 * p.mass, rel=1e-14)


def test_bridge_volume_models_against_their_definitions():
    h0 = 0.1
    L = 4 / 3 * math.pi * ((1 + h0) ** 3 - 1)
    assert col.bridge_volume_model("A", h0)(0.0) == pytest.approx(L * (1 - math.sqrt(3) / 2), rel=1e-12)  # 6.5, R_i = R_j
    assert col.bridge_volume_model("B", h0)(0.0) == pytest.approx(10.5 * h0**1.5, rel=1e-12)  # 6.10
    # model C starts at model B, tends to C_inf; C_inf: phi L = V_b/2 with phi = 5 h0+, total 2 L conserved
    vc = col.bridge_volume_model("C", h0, t_ref=1.0)
    assert vc(0.0) == pytest.approx(10.5 * h0**1.5, rel=1e-12)
    phi = 5 * h0
    v_inf = 2 * L * phi / (1 + phi)
    assert col.bridge_volume_model("C_inf", h0)(0.0) == pytest.approx(v_inf, rel=1e-10)
    assert vc(1e5) == pytest.approx(v_inf, rel=1e-8)
    assert vc(0.0) < vc(1.0) < vc(10.0) < v_inf


@pytest.mark.parametrize("model, h0", [("B", 0.1), ("C", 0.1), ("A", 0.01)])
def test_binary_collision_energy_balance(model, h0):
    """Kinetic energy change = capillary work (quadrature in D) - viscous dissipation (quadrature in t)."""
    tr, p, vb, d_rup = col.binary_collision(model, h0)
    for seg in tr.segments:
        ta, tb = seg.t[0], seg.t[-1]
        Da, Db = seg.sol(ta)[0], seg.sol(tb)[0]
        va, vb_ = seg.y[1, 0], seg.y[1, -1]
        dKE = 0.5 * p.mass * (vb_**2 - va**2)
        if model == "C":  # V_b changes with time: capillary work along the path
            w_cap = quad(lambda t: -mikami_force(vb(t) * p.R**3, seg.sol(t)[0], p.R, p.sigma) * seg.sol(t)[1],
                         ta, tb, epsrel=1e-10, limit=200)[0]
        else:
            V = vb(0.0) * p.R**3
            w_cap = quad(lambda D: mikami_force(V, D, p.R, p.sigma), Db, Da, epsrel=1e-12)[0]
        hit = [p.h_eps] if min(Da, Db) < p.h_eps < max(Da, Db) else None

        def diss(t):
            D, v = seg.sol(t)
            return -pitois_force(vb(t) * p.R**3, D, p.R, p.mu_l, -v, p.h_eps) * v  # power on the gap coordinate

        t_h = None
        if hit:  # the time at which D crosses h_eps (kink of the viscous force)
            ts = np.linspace(ta, tb, 20001)
            Ds = seg.sol(ts)[0]
            t_h = [ts[np.argmin(abs(Ds - p.h_eps))]]
        w_vis = quad(diss, ta, tb, epsrel=1e-10, limit=400, points=t_h)[0]
        scale = 0.5 * p.mass * p.v_t**2
        # residuals measured: ~1e-8 of the initial kinetic energy (A, B), 1.4e-5 for C (time quadrature
        # of the capillary work with the moving bridge volume); the terms themselves are 0.1-0.9
        assert dKE == pytest.approx(w_cap + w_vis, abs=(3e-5 if model == "C" else 1e-6) * scale)
        assert w_vis < 0  # viscous forces only dissipate


def test_reduced_mass_doubles_the_capillary_speed_gain():
    """Capillary only, static bridge: (v_c^2 - u_t^2) = 2 W_cap/m; reduced mass m/2 doubles it."""
    out = {}
    for inertia in ("reduced", "single"):
        tr, p, vb, _ = col.binary_collision("B", 0.1, inertia=inertia, viscous=False)
        out[inertia] = tr.event("contact")[3] ** 2 - p.v_t**2
        V = vb(0.0) * p.R**3
        W = quad(lambda D: mikami_force(V, D, p.R, p.sigma), 0.0, tr.x[0], epsrel=1e-12)[0]
        assert out[inertia] == pytest.approx(2 * W / p.mass, rel=1e-7)
    assert out["reduced"] == pytest.approx(2 * out["single"], rel=1e-7)


def test_binary_collision_matches_the_thesis_statements():
    res = {}
    for h0 in (0.01, 0.1):
        for m in col.MODELS:
            tr, p, vb, d_rup = col.binary_collision(m, h0)
            a = tr.phase == "approach"
            res[h0, m] = dict(vmax=-tr.v[a].min() / p.v_t, Drup=d_rup(0.0) / p.R, out=tr.outcome,
                              vimp=-tr.event("contact")[3] / p.v_t, D0=tr.x[0])
            assert tr.x[0] == pytest.approx(d_rup(0.0), rel=1e-12)  # starts at the rupture distance
    # thin films: speed nearly u_t; model A (largest volume at h0+ = 0.01) the largest separation
    for m in col.MODELS:
        assert 1.0 <= res[0.01, m]["vmax"] < 1.1
    assert max(col.MODELS, key=lambda m: res[0.01, m]["Drup"]) == "A"
    # thick films: peak ~1.2 u_t; C (long-time volume) the largest speed and rupture distance, A the smallest
    for m in col.MODELS:
        assert 1.05 < res[0.1, m]["vmax"] < 1.3
    assert max(col.MODELS, key=lambda m: res[0.1, m]["vmax"]) == "C_inf"
    assert max(col.MODELS, key=lambda m: res[0.1, m]["Drup"]) == "C_inf"
    assert min(col.MODELS, key=lambda m: res[0.1, m]["Drup"]) == "A"
    # dynamic filling during one approach (~1 t_ref) hardly changes the result: C ~ B within 1 %
    assert res[0.1, "C"]["vimp"] == pytest.approx(res[0.1, "B"]["vimp"], rel=1e-2)
    # outcomes measured with Bo = 200, BoCa = 90, e = 0.9: thin films separate, thick films stick
    assert {res[0.01, m]["out"] for m in col.MODELS} == {"rupture"}
    assert {res[0.1, m]["out"] for m in col.MODELS} == {"capture"}


def test_bad_inputs_name_the_quantity():
    with pytest.raises(ValueError, match="bridge model"):
        col.bridge_volume_model("D", 0.05)
    with pytest.raises(ValueError, match="Bo"):
        col.pair_parameters(-1.0, 90.0)
    with pytest.raises(ValueError, match="inertia"):
        col.pair_parameters(200.0, 90.0, inertia="double")
    with pytest.raises(ValueError, match="S_contact_plus"):
        col.approach(1.0, 0.1, 0.1, S_contact_plus=0.5)


def test_analysis_writes_its_outputs_and_config_is_checked(tmp_path):
    import pandas as pd

    from wetbridge.analysis import PRODUCT_OUTPUTS, run
    from wetbridge.config import ConfigError, validate

    settings = dict(col.COLLISION_DEFAULTS, h0_plus=[0.05], models=["A", "C"], approach_liquids=["water"])
    run("collisions", settings, tmp_path)
    for f in PRODUCT_OUTPUTS["collisions"]:
        assert (tmp_path / f).stat().st_size > 0
    bc = pd.read_csv(tmp_path / "binary_collision.csv")
    assert set(bc["model"]) == {"A", "C"} and set(bc["phase"]) == {"approach", "separation"}
    assert np.all(bc["D_plus"] >= -1e-9)
    ap = pd.read_csv(tmp_path / "approach.csv")
    assert set(ap["viscous"]) == {True, False}
    cfg = validate({"analysis": {}})
    assert cfg["analysis"]["collisions"]["inertia"] == "reduced"
    with pytest.raises(ConfigError, match="analysis.collisions.restitution"):
        validate({"analysis": {"collisions": {"restitution": 1.5}}})
    with pytest.raises(ConfigError, match="analysis.collisions.models"):
        validate({"analysis": {"collisions": {"models": ["Z"]}}})


def test_rebounds_after_capture_follow_the_run_to_its_end():
    """max_rebounds > 1 (the reference curves of the DEM binary figure): the first approach,
    rebound and capture are those of the default run; afterwards the bridge pulls the pair back,
    the bounces die out and the pair rests in contact until t_end, never overlapping."""
    one, p, _, _ = col.binary_collision("C", 0.1)
    many, _, _, _ = col.binary_collision("C", 0.1, t_end=1.2e-3, max_rebounds=1000)
    assert one.outcome == many.outcome == "capture"
    for a, b in zip(one.events, many.events[:3]):
        assert a[0] == b[0]
        # same ODE up to the first capture; the solver steps depend on the integration span (t_end),
        # so the events agree to a few solver tolerances (rtol 1e-9), not bitwise
        assert b[1] == pytest.approx(a[1], rel=1e-6) and b[3] == pytest.approx(a[3], rel=1e-6, abs=1e-9 * p.v_t)
    names = [e[0] for e in many.events]
    assert names.count("rebound") > 3 and names[-1] == "rest"
    assert many.t[-1] == pytest.approx(1.2e-3, rel=1e-12)
    assert many.x.min() > -1e-9 * p.R
    # each rebound is slower than the one before (restitution 0.9 and viscous losses)
    speeds = [e[3] for e in many.events if e[0] == "rebound"]
    assert all(b < a for a, b in zip(speeds, speeds[1:]))
