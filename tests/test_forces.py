"""Bridge forces, rupture distance and rupture work (docs/physics.md §7; 6.13-6.16, 6.22-6.25, D.8-D.9)."""
import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wetbridge import forces as fz
from wetbridge.forces import ForceError, mikami_force, pitois_force, rupture_distance
from wetbridge.templating import REPO


# ---------------------------------------------------------------- rupture distance
def test_rupture_distance_lian():
    assert rupture_distance(0.008) == pytest.approx(0.2, rel=1e-14)
    # theta = 0.4 rad: factor 1.2; scaling: D ~ V^(1/3)
    assert rupture_distance(27e-9, 0.4) == pytest.approx(1.2 * 3e-3, rel=1e-14)
    np.testing.assert_allclose(rupture_distance(np.array([0.0, 1.0])), [0.0, 1.0])
    with pytest.raises(ForceError, match="bridge volume"):
        rupture_distance(-1.0)


# ---------------------------------------------------------------- Mikami
def test_mikami_contact_limit_and_ln_erratum():
    """D = 0, theta = 0: F/(pi R sigma) = exp(B) + C with B = 0.48 - 0.019 ln V+ (ln form)."""
    R, sig = 1e-4, 0.07
    for Vp in (1e-4, 1e-2, 0.3):
        F = mikami_force(Vp * R**3, 0.0, R, sig)
        expected = math.exp(0.48 - 0.019 * math.log(Vp)) + 0.0042 * math.log(Vp) + 0.078
        assert F / (math.pi * R * sig) == pytest.approx(expected, rel=1e-13)
    # contact force of a small bridge close to the exact 2 pi R sigma (cf. test_young_laplace)
    assert mikami_force(1e-4, 0.0, 1.0, 1.0) / (2 * math.pi) == pytest.approx(1.0, abs=0.03)


def test_mikami_overlap_monotone_and_finite_at_rupture():
    V, R, sig = 1e-3, 1.0, 1.0
    assert mikami_force(V, -0.01, R, sig) == mikami_force(V, 0.0, R, sig)
    D = np.linspace(0, rupture_distance(V), 50)
    F = mikami_force(V, D, R, sig)
    assert np.all(np.diff(F) < 0)
    assert 0 < F[-1] < 0.1 * F[0] and np.isfinite(F[-1])
    # approaches C at large D (exp term decays): F/(pi R sigma) -> C
    assert mikami_force(V, 100.0, R, sig) / math.pi == pytest.approx(0.0042 * math.log(V) + 0.078, rel=1e-12)
    assert mikami_force(0.0, 0.0, R, sig) == 0.0
    # contact angle enters through B only
    th = 0.3
    ratio = mikami_force(V, 0.0, R, sig, th) - math.pi * (0.0042 * math.log(V) + 0.078)
    ratio /= mikami_force(V, 0.0, R, sig) - math.pi * (0.0042 * math.log(V) + 0.078)
    assert ratio == pytest.approx(math.exp((-0.34 * math.log(V) - 0.96) * th**2), rel=1e-12)


def test_mikami_scaling_with_radius():
    Vp, Dp = 1e-2, 0.1
    F1 = mikami_force(Vp, Dp, 1.0, 1.0)
    assert mikami_force(Vp * 8e-12, Dp * 2e-4, 2e-4, 0.05) == pytest.approx(F1 * 2e-4 * 0.05, rel=1e-12)


# ---------------------------------------------------------------- Pitois
def test_pitois_cutoff_and_sign():
    V, R, mu, he = 1e-3, 1.0, 0.01, 0.05
    F_he = pitois_force(V, he, R, mu, 1.0, he)
    for D in (-0.01, 0.0, 0.5 * he):
        assert pitois_force(V, D, R, mu, 1.0, he) == F_he
    assert F_he < 0  # approaching: repulsive
    assert pitois_force(V, 0.1, R, mu, -1.0, he) == -pitois_force(V, 0.1, R, mu, 1.0, he) > 0
    assert pitois_force(0.0, 0.1, R, mu, 1.0, he) == 0.0


def test_pitois_xv_limits():
    """Large bridge: X_v -> 1, Reynolds' sphere-sphere lubrication 6 pi mu (R/2)^2 v / D.
    Small bridge: X_v -> V/(pi R D^2)."""
    R, mu, v, D = 1e-4, 1e-3, 0.2, 1e-7
    reynolds = 6 * math.pi * mu * (R / 2) ** 2 * v / D
    assert -pitois_force(1e6 * R**3, D, R, mu, v, 1e-9) == pytest.approx(reynolds, rel=1e-5)
    Vs = 1e-9 * R * D**2
    assert fz.pitois_xv(Vs, D, R) == pytest.approx(Vs / (math.pi * R * D**2), rel=1e-6)
    with pytest.raises(ForceError, match="h_eps"):
        pitois_force(1e-3, 0.1, 1.0, 1.0, 1.0, 0.0)


# ---------------------------------------------------------------- rupture work
@pytest.mark.parametrize("V", [1e-3, 0.03, 0.3])
def test_work_quadrature_vs_closed_forms(V):
    Ca, he = 0.45, 0.1
    w = fz.rupture_work(V, Ca, he)
    # exact integrals derived independently of the printed ones
    assert w["W_cap"] == pytest.approx(fz.w_cap_mikami_exact(V), rel=1e-9)
    assert w["W_cap_pitois"] == pytest.approx(fz.w_cap_pitois_exact(V), rel=1e-9)
    if w["D_rup"] > he:
        # 6.23-6.24 as printed are exact at theta = 0
        assert w["W_vis"] == pytest.approx(fz.w_vis_closed_printed(V, Ca, he), rel=1e-9)
    else:
        assert w["W_vis"] == 0.0
    # 6.22 as printed is neither the Mikami integral nor (unless V^(1/3) replaces V) Pitois's
    printed = fz.w_cap_closed_printed(V)
    assert abs(printed / w["W_cap_pitois"] - 1) > 0.02
    A = math.sqrt(1 + 2 * V ** (1 / 3) / math.pi)
    corrected = 2 * math.pi * ((1 - A) * V ** (1 / 3) + math.sqrt(2 * V / math.pi))
    assert corrected == pytest.approx(w["W_cap_pitois"], rel=1e-9)


def test_work_closed_form_theta_factor():
    """For theta > 0 the printed A = (1 + 2 (1+theta/2)^2 V^(1/3)/pi)^0.5 does not integrate
    Pitois's forces (the derivation has (1+theta/2)^-2): 6.23 then misses the quadrature."""
    V, Ca, he, th = 0.1, 0.45, 0.05, 0.5
    w = fz.rupture_work(V, Ca, he, th)
    assert abs(fz.w_vis_closed_printed(V, Ca, he, th) / w["W_vis"] - 1) > 0.01


def test_bridge_volume_models():
    from wetbridge.filling import filling_rhs
    from wetbridge.scaling import film_to_liquid

    h0 = 0.05
    L = film_to_liquid(h0)
    assert fz.bridge_volume_model("A", h0) == pytest.approx(L * (1 - math.sqrt(3) / 2), rel=1e-12)
    assert fz.bridge_volume_model("B", h0) == pytest.approx(10.5 * h0**1.5, rel=1e-12)
    # model C: integrate the filling ODE (6.11) to long times (a = 0.025, phi = 5 h0)
    vb0 = 10.5 * h0**1.5
    y0 = [L - vb0 / 2, L - vb0 / 2, vb0]
    sol = solve_ivp(lambda t, y: filling_rhs(t, y, [0.025, 0.025], [5 * h0, 5 * h0]), (0, 5000), y0, rtol=1e-11, atol=1e-13, method="LSODA")
    assert fz.bridge_volume_model("C", h0) == pytest.approx(sol.y[2, -1], rel=1e-7)
    with pytest.raises(ForceError, match="model"):
        fz.bridge_volume_model("D", h0)


def test_groups_to_properties():
    sigma, mu, Ca = fz.groups_to_properties(200.0, 90.0)
    assert Ca == pytest.approx(0.45)  # thesis 6.3: Bo 200, BoCa 90 -> Ca 0.45
    assert 6 * sigma / (1.45e-4**2 * 1600 * 9.81) == pytest.approx(200.0)
    with pytest.raises(ForceError, match="Bo"):
        fz.groups_to_properties(0.0, 1.0)


def test_analysis_rupture_work(tmp_path):
    df = fz.analysis_rupture_work({"n_points": 4, "h0_plus_min": 0.002, "h0_plus_max": 0.1}, tmp_path)
    for f in ("rupture_work.csv", "figures/fig6_3_contact_force.png", "figures/fig6_4_rupture_work.png"):
        assert (tmp_path / f).exists()
    w = df.pivot(index="h0_plus", columns="model", values="W_quad_plus")
    # Fig. 6.4: model A largest for thin films, model C largest for thick films
    assert w["A"].iloc[0] > w["C"].iloc[0] and w["C"].iloc[-1] > 1.5 * w["A"].iloc[-1]
    assert np.all(np.diff(w.values, axis=0) > 0)
    # Fig. 6.3: contact force within ~15% over the range, all models
    f = df["F_contact_plus"]
    assert f.max() / f.min() < 1.15


# ---------------------------------------------------------------- shared vectors
def test_vectors_file_matches_functions():
    """The stored vectors are those the functions make now, to 1e-12 relative (not bitwise: the
    inputs and outputs come from libm's pow/exp/log, whose last bit depends on the CPU's code path,
    e.g. D_rup 9.78072741539178e-06 on an AMD EPYC against the stored 9.780727415391778e-06; a
    stale formula moves them by far more than 1e-12), and the functions reproduce the stored
    outputs from the stored inputs to the file's stated tolerance, 1e-12 relative."""
    on_disk = json.loads((REPO / fz.VECTORS_FILE).read_text())
    fresh = json.loads(json.dumps(fz.make_test_vectors()))
    stale = "tests/vectors/forces.json is stale: run wetbridge.forces.write_test_vectors()"
    assert on_disk.keys() == fresh.keys() and on_disk["description"] == fresh["description"], stale
    for key in (k for k in on_disk if k != "description"):
        assert len(on_disk[key]) == len(fresh[key]), (stale, key)
        for old, new in zip(on_disk[key], fresh[key]):
            assert old.keys() == new.keys(), (stale, key, old)
            for name in old:   # zeros (V_b = 0, F = 0) are exact: abs = 0
                assert new[name] == pytest.approx(old[name], rel=1e-12, abs=0), (stale, key, name, old)
    n = sum(len(v) for v in on_disk.values() if isinstance(v, list))
    assert n >= 50
    for c in on_disk["mikami_force"]:
        assert mikami_force(c["V_b"], c["D"], c["R"], c["sigma"], c["theta"]) == pytest.approx(c["F"], rel=1e-12, abs=0)
    for c in on_disk["pitois_force"]:
        assert pitois_force(c["V_b"], c["D"], c["R"], c["mu_l"], c["v_n"], c["h_eps"]) == pytest.approx(c["F"], rel=1e-12, abs=0)
    for c in on_disk["rupture_distance"]:
        assert rupture_distance(c["V_b"], c["theta"]) == pytest.approx(c["D_rup"], rel=1e-12)
