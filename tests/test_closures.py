"""Published closures (docs/physics.md §6) against the numbers printed in the thesis, and the closure
file format (round trip, malformed files)."""
import math
import warnings

import numpy as np
import pytest
import yaml

from wetbridge import closures as cl
from wetbridge.closures import (
    ClosureError,
    ClosureFileError,
    ClosureRangeError,
    ClosureRangeWarning,
    dump,
    from_yaml,
    load_all,
    published,
)


@pytest.fixture(scope="module")
def mono():
    return published("mono")


@pytest.fixture(scope="module")
def poly():
    return published("poly")


def test_metadata(mono, poly):
    assert mono.a == 0.025 and poly.a == 0.01  # sec. 4.4.2, sec. 5.4.2
    assert "1877" in mono.source and "309" in poly.source
    assert mono.validity["S_over_h0"] == (0.0, 0.7)  # 4.15 stated for S+/h0+ < 0.7
    assert mono.validity["R_r"] == (1.0, 1.0)


@pytest.mark.parametrize("h0", [0.04, 0.065, 0.08, 0.1])
def test_mono_stage1_kv1(mono, h0):
    # 4.15: K_V1 = V_b0+/(h0+)^1.5 = 10.5 at S = 0, slope -8.0 in S+/h0+
    assert mono.stage1_volume(h0, 0.0) / h0**1.5 == pytest.approx(10.5, rel=1e-14)
    assert mono.stage1_volume(h0, 0.5 * h0) / h0**1.5 == pytest.approx(10.5 - 4.0, rel=1e-14)
    # model B of chapter 6 (6.10): 10.5 (h0+)^1.5, separation neglected
    assert mono.model_b_volume(h0) == pytest.approx(10.5 * h0**1.5, rel=1e-14)


def test_mono_kv2_about_1p3_at_contact(mono):
    # 4.17 with n = 0.2: "K_V2 (h0+)^n ~ 1.3 for zero separation" over the studied h0+ 0.04-0.1
    r = mono.stage1_geometric_ratio(np.array([0.04, 0.06, 0.08, 0.1]), 0.0)
    assert np.all(np.abs(r - 1.3) < 0.15), r
    # K_V2 rises with separation, 0.7 per unit S+/h0+
    assert mono.stage1_geometric_ratio(0.08, 0.04) / 0.08**0.2 == pytest.approx(2.2 + 0.35, rel=1e-14)


# Fitted mobilities shown in the thesis (h1+, h2+, S+) -> (phi_m1, phi_m2)
MONO_FITS = {
    "Fig. 4.10": ((0.07, 0.10, 0.0), (0.49, 0.38)),
    "Fig. 4.11": ((0.09, 0.10, 0.0), (0.45, 0.43)),
    "Fig. 4.13": ((0.09, 0.10, 0.045), (0.42, 0.39)),
}


@pytest.mark.parametrize("fig", list(MONO_FITS))
def test_mono_mobilities_vs_fitted_cases(mono, fig):
    (h1, h2, S), fitted = MONO_FITS[fig]
    p1, p2 = mono.mobilities(h1, h2, S)
    # the correlations 4.19-4.22 vs single-case fits: the thesis shows ~10% scatter about
    # its lines (Figs. 4.15-4.17); the closure gives 0.469/0.382, 0.490/0.461, 0.418/0.388
    assert p1 == pytest.approx(fitted[0], rel=0.10)
    assert p2 == pytest.approx(fitted[1], rel=0.10)
    assert p1 > p2  # particle 1 (less liquid) has the larger mobility, as in every fit


def test_mono_mobility_structure(mono):
    h1, h2, S = 0.06, 0.095, 0.02
    h0 = 0.5 * (h1 + h2)
    p1, p2 = mono.mobilities(h1, h2, S)
    assert 0.5 * (p1 + p2) == pytest.approx(5 * h0 * (1 - 0.32 * S / h0), rel=1e-14)  # 4.19, 4.22
    assert abs(p1 - p2) == pytest.approx(2.9 * (h2 - h1), rel=1e-13)  # 4.20
    # swapping the labels swaps the mobilities (signed dh)
    assert mono.mobilities(h2, h1, S) == pytest.approx((p2, p1), rel=1e-14)


# Fig. 5.8: (R_r, S+, h0+) -> fitted (phi_m1, phi_m2)
POLY_FITS = {
    "Fig. 5.8a": ((0.65, 0.018, 0.06), (0.66, 0.22)),
    "Fig. 5.8b": ((0.85, 0.012, 0.04), (0.20, 0.14)),
}


@pytest.mark.parametrize("fig", list(POLY_FITS))
def test_poly_mobilities_vs_fitted_cases(poly, fig):
    (rr, S, h0), fitted = POLY_FITS[fig]
    p1, p2 = poly.mobilities(h0, h0, S, rr)
    # 5.20/5.23 have "about 13%" error (Figs. 5.10-5.11); the closure gives 0.729/0.236 and
    # 0.190/0.124 (largest deviation 11.5%): 15% tolerance
    assert p1 == pytest.approx(fitted[0], rel=0.15)
    assert p2 == pytest.approx(fitted[1], rel=0.15)


def test_poly_forms_and_mono_limit(poly):
    h0, S, rr = 0.06, 0.018, 0.65
    s = S / h0
    assert poly.stage1_volume(h0, S, rr) == pytest.approx(rr**-1.25 * h0**2.15 * (50.8 - 8.2 * s), rel=1e-14)
    assert poly.stage1_geometric_ratio(h0, S, rr) == pytest.approx(rr**0.4 * h0**0.2 * (1.4 * s**2 + 2.4), rel=1e-14)
    # R_r = 1: 5.13, and phi_m1 = phi_m2 (consistency of 5.20 and 5.23 stated in sec. 5.4.2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ClosureRangeWarning)
        p1, p2 = poly.mobilities(h0, h0, S, 1.0)
        assert p1 == pytest.approx(p2, rel=1e-14)
        assert poly.stage1_volume(h0, 0.0, 1.0) == pytest.approx(50.8 * h0**2.15, rel=1e-14)  # D.2 at R_r = 1


def test_stage1_geometric_volume_uses_type2(mono, poly):
    geometry = pytest.importorskip("wetbridge.geometry")
    h0 = 0.08
    v0 = mono.stage1_volume_geometric(h0, 0.0)
    assert v0 == pytest.approx(2.2 * h0**0.2 * geometry.type2_volume(1.0, h0, 1.0, h0, 0.0), rel=1e-12)
    # type II volume vanishes as S -> h0 (films just touch), so does this stage-I form
    assert mono.stage1_volume_geometric(h0, 0.999 * h0, check="ignore") < 0.05 * v0
    # poly: normalised by R_eff^3 (5.2)
    rr, S = 0.65, 0.018
    reff = 2 * rr / (1 + rr)
    expected = poly.stage1_geometric_ratio(0.06, S, rr) * geometry.type2_volume(rr, 0.06, 1.0, 0.06, S) / reff**3
    assert poly.stage1_volume_geometric(0.06, S, rr) == pytest.approx(expected, rel=1e-12)


def test_validity_warnings(mono):
    assert mono.in_range(0.08, 0.02) and not mono.in_range(0.2, 0.0)
    with pytest.warns(ClosureRangeWarning, match="h0_plus"):
        mono.stage1_volume(0.2, 0.0)
    with pytest.warns(ClosureRangeWarning, match="S_over_h0"):
        mono.mobilities(0.08, 0.08, 0.07)
    with pytest.raises(ClosureRangeError, match="R_r"):
        mono.stage1_volume(0.08, 0.0, R_r=0.5, check="raise")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mono.stage1_volume(0.01, 0.0, check="ignore")  # DEM loops: no warning
        mono.stage1_volume(0.05, np.array([0.0, 0.01, 0.02]))
    # far outside: clipped at zero, never negative
    assert mono.stage1_volume(0.05, 0.1, check="ignore") == 0.0
    with pytest.raises(ClosureError, match="h0"):
        mono.stage1_volume(0.0, 0.0)
    with pytest.raises(ClosureError, match="S"):
        mono.mobilities(0.05, 0.05, -0.01)


def test_dem_constants_reproduce_closure(mono, poly):
    for c, (h1, h2, S, rr) in ((mono, (0.07, 0.1, 0.01, 1.0)), (poly, (0.06, 0.06, 0.018, 0.65))):
        d = c.dem_constants()
        assert all(isinstance(v, float) for v in d.values())
        h0, s = 0.5 * (h1 + h2), S / (0.5 * (h1 + h2))
        v = rr ** d["stage1_m"] * h0 ** d["stage1_n"] * (d["stage1_c0"] + d["stage1_c1"] * s + d["stage1_c2"] * s * s)
        assert v == pytest.approx(c.stage1_volume(h0, S, rr), rel=1e-14)
        phis = [d[f"mob{i}_coeff"] * rr ** d[f"mob{i}_m"] * h0 ** d[f"mob{i}_n"] * (1 + d[f"mob{i}_k"] * s)
                + d[f"mob{i}_dh_coeff"] * (h2 - h1) for i in (1, 2)]
        assert phis == pytest.approx(list(c.mobilities(h1, h2, S, rr)), rel=1e-14)
        assert d["a"] == c.a and d["valid_s_max"] == 0.7


def test_yaml_round_trip(tmp_path, mono, poly):
    both = tmp_path / "closures.yaml"
    dump({"mono": mono, "poly": poly}, both)
    loaded = load_all(both)
    assert loaded["mono"] == mono and loaded["poly"] == poly
    assert from_yaml(both, "poly") == poly
    # the published file itself is in this format
    assert yaml.safe_load(both.read_text()) == yaml.safe_load(cl.PUBLISHED.read_text())
    # a fitted single closure with uncertainty, odd floats and an extra provenance key
    fitted = cl.from_dict(mono.to_dict() | {
        "source": "DNS cases mono_h0.08_S0, mono_h0.06_S0.02; fitted 2026-12-14",
        "stage1": {"m": 0.0, "n": 1.4731, "c0": 10.123456789012345, "c1": -7.9, "c2": 0.1 + 0.2},
        "uncertainty": {"stage1.c0": [9.9, 10.3], "a": [0.02, 0.03]},
        "fit": {"cases": 12, "rms": 0.0123},
    })
    one = tmp_path / "fitted.yaml"
    text = fitted.to_yaml(one)
    back = from_yaml(one)
    assert back == fitted and back.stage1["c2"] == 0.1 + 0.2
    assert back.uncertainty["stage1.c0"] == (9.9, 10.3) and back.extra == {"fit": {"cases": 12, "rms": 0.0123}}
    assert text.startswith("kind: mono\nsource: ") and "stage1: {m: 0.0, n: 1.4731," in text


def _mono_dict():
    return yaml.safe_load(cl.PUBLISHED.read_text())["mono"]


def _without(d, dotted):
    *head, last = dotted.split(".")
    for k in head:
        d = d[k]
    del d[last]


def _set(d, dotted, value):
    *head, last = dotted.split(".")
    for k in head:
        d = d[k]
    d[last] = value


MALFORMED = [
    ("drop", "stage1.c0", "stage1.c0"),
    ("drop", "a", "'a'"),
    ("drop", "mobility.particle2", "mobility.particle2"),
    ("drop", "validity.R_r", "validity.R_r"),
    ("set", "a", "abc", "'a'"),
    ("set", "a", -0.01, "'a'"),
    ("set", "kind", "bidisperse", "'kind'"),
    ("set", "stage1.cc", 1.0, "stage1.cc"),
    ("set", "mobility.particle1.k", None, "mobility.particle1.k"),
    ("set", "validity.h0_plus", [0.1, 0.04], "validity.h0_plus"),
    ("set", "validity.S_over_h0", 0.7, "validity.S_over_h0"),
    ("set", "uncertainty", {"stage1.c0": 10.1}, "uncertainty.stage1.c0"),
    ("set", "stage1", [10.5, -8.0], "'stage1'"),
]


@pytest.mark.parametrize("op", MALFORMED, ids=[f"{m[0]}-{m[1]}" for m in MALFORMED])
def test_malformed_file_names_the_key(tmp_path, op):
    d = _mono_dict()
    if op[0] == "drop":
        _without(d, op[1])
    else:
        _set(d, op[1], op[2])
    path = tmp_path / "closures.yaml"
    path.write_text(yaml.safe_dump(d))
    with pytest.raises(ClosureFileError) as exc:
        from_yaml(path)
    assert op[-1] in str(exc.value) and str(path) in str(exc.value)
    assert isinstance(exc.value, ValueError)


def test_malformed_file_level(tmp_path, mono):
    p = tmp_path / "c.yaml"
    p.write_text("kind: [mono\n")
    with pytest.raises(ClosureFileError, match="YAML"):
        from_yaml(p)
    p.write_text("- 1\n- 2\n")
    with pytest.raises(ClosureFileError, match="mapping"):
        from_yaml(p)
    dump({"mono": mono, "poly": published("poly")}, p)
    with pytest.raises(ClosureFileError, match="pass kind"):
        from_yaml(p)
    with pytest.raises(ClosureFileError, match="cannot read"):
        from_yaml(tmp_path / "missing.yaml")
    with pytest.raises(ClosureError, match="kind"):
        published("tri")


def test_filling_prediction_of_the_published_mono_closure():
    """Fig. 4.10 scene (S = 0, h1+ 0.07, h2+ 0.1): V_b0+ = 10.5 h0+^1.5 at t+ = 1 (4.15), half from
    each film (6.6), then the ODE (4.6-4.7) with phi = 5 h0+ -+ 1.45 dh (4.19-4.20), a = 0.025,
    against solve_ivp of the ODE itself; liquid conserved; NaN before t+ = 1."""
    from scipy.integrate import solve_ivp

    c = published("mono")
    h1, h2 = 0.07, 0.1
    h0 = 0.085
    t = np.array([0.5, 1.0, 5.0, 20.0, 50.0, 100.0])
    pred = c.filling_prediction(t, h1, h2, 0.0)
    assert np.isnan(pred["V_b"][0]) and np.isnan(pred["L_p1"][0])
    assert pred["V_b"][1] == pytest.approx(10.5 * h0**1.5, rel=1e-12)
    L = [4.0 / 3.0 * math.pi * ((1 + h) ** 3 - 1) for h in (h1, h2)]
    total = L[0] + L[1]
    np.testing.assert_allclose(pred["V_b"][1:] + pred["L_p1"][1:] + pred["L_p2"][1:], total, rtol=1e-12)
    phi1, phi2, a = 5 * h0 + 1.45 * (h2 - h1), 5 * h0 - 1.45 * (h2 - h1), 0.025

    def rhs(_, y):
        d1 = -a * (phi1 * y[0] - y[2] / 2)
        d2 = -a * (phi2 * y[1] - y[2] / 2)
        return [d1, d2, -(d1 + d2)]

    vb0 = 10.5 * h0**1.5
    sol = solve_ivp(rhs, (1.0, 100.0), [L[0] - vb0 / 2, L[1] - vb0 / 2, vb0], t_eval=t[1:], rtol=1e-11, atol=1e-13)
    # both are accurate to ~1e-10 (closed form vs rtol 1e-11 integration)
    np.testing.assert_allclose(pred["L_p1"][1:], sol.y[0], rtol=1e-8)
    np.testing.assert_allclose(pred["L_p2"][1:], sol.y[1], rtol=1e-8)
    np.testing.assert_allclose(pred["V_b"][1:], sol.y[2], rtol=1e-8)


def test_predict_scene_picks_the_closure_by_the_radii_and_names_what_is_out_of_range():
    """A DNS scene dict (lengths in any unit, here R2 = 2): poly for R1 < R2 with the lengths over
    R2; None for a single sphere or before t+ = 1; out-of-validity quantities named."""
    t = np.array([1.0, 10.0])
    pred, note = cl.predict_scene({"R1": 1.3, "R2": 2.0, "h1": 0.12, "h2": 0.12, "S": 0.036}, t)
    ref = published("poly").filling_prediction(t, 0.06, 0.06, 0.018, 0.65, check="ignore")
    for k in ("V_b", "L_p1", "L_p2"):
        np.testing.assert_allclose(pred[k], ref[k], rtol=1e-12)
    assert note == ""
    assert cl.predict_scene({"R1": 1.0, "R2": 1.0, "h1": 0.1, "h2": 0.1, "S": 0.0, "single": True}, t) == (None, "")
    assert cl.predict_scene({"R1": 1.0, "R2": 1.0, "h1": 0.1, "h2": 0.1, "S": 0.0}, [0.0, 0.5]) == (None, "")
    pred, note = cl.predict_scene({"R1": 1.0, "R2": 1.0, "h1": 0.15, "h2": 0.15, "S": 0.0}, t)
    assert pred is not None and "h0_plus = 0.15" in note
