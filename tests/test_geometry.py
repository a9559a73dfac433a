"""Geometric bridge volumes (docs/physics.md §4; eqs. 4.11-4.13, B.1-B.8, 6.5) against independent values.

Reference values come from 1-D quadratures of cross-section areas (every region here is
axisymmetric, so its volume is the integral over x of pi * (outer radius^2 - inner radius^2)),
from the printed B.1 polynomial, trigonometric identities and a solid-angle quadrature.
"""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from wetbridge import geometry as g
from wetbridge.scaling import film_to_liquid

# (R1, h1, R2, h2, S): equal, unequal films, polydisperse, polydisperse + unequal films
CASES = [
    (1.0, 0.1, 1.0, 0.1, 0.0),
    (1.0, 0.06, 1.0, 0.06, 0.02),
    (1.0, 0.08, 1.0, 0.08, 0.079),
    (1.0, 0.07, 1.0, 0.1, 0.0),
    (1.0, 0.07, 1.0, 0.1, 0.013),
    (1.0, 0.09, 1.0, 0.1, 0.045),
    (0.5, 0.06, 1.0, 0.06, 0.01),
    (0.65, 0.05, 1.0, 0.08, 0.02),
    (0.3, 0.04, 1.0, 0.02, 0.0),
]


# ----------------------------------------------------------------------- quadrature helpers
def _r2(a, c, x):
    """Squared cross-section radius at x of a ball of radius a centred at c (< 0: outside)."""
    return a * a - (x - c) ** 2


def _scene(R1, h1, R2, h2, S):
    return dict(a1=R1 + h1, a2=R2 + h2, c1=-(R1 + S), c2=R2 + S, R1=R1, R2=R2)


def _solid2(sc, x):
    return max(_r2(sc["R1"], sc["c1"], x), _r2(sc["R2"], sc["c2"], x), 0.0)


def _kinks(sc):
    """x where two of the four spheres have equal cross-sections, and where each one ends."""
    balls = [(sc["a1"], sc["c1"]), (sc["a2"], sc["c2"]), (sc["R1"], sc["c1"]), (sc["R2"], sc["c2"])]
    out = [c + s * a for a, c in balls for s in (-1.0, 1.0)]
    for i, (a, c) in enumerate(balls):
        for b, e in balls[i + 1:]:
            if c != e:  # a^2 - (x-c)^2 = b^2 - (x-e)^2 is linear in x
                out.append((a * a - b * b - c * c + e * e) / (2.0 * (e - c)))
    return out


def _integrate(f, lo, hi, points, sc=None):
    points = list(points) + (_kinks(sc) if sc is not None else [])
    tol = 1e-9 * (hi - lo)  # merge breakpoints that differ by round-off only
    edges = [lo]
    for p in sorted(p for p in points if lo + tol < p < hi - tol):
        if p - edges[-1] > tol:
            edges.append(p)
    edges.append(hi)
    return sum(quad(f, a, b, epsabs=1e-16, epsrel=1e-13, limit=200)[0] for a, b in zip(edges, edges[1:]) if b > a)


def _radical_x(sc):
    # x where both film spheres have the same radius (linear equation)
    a1, a2, c1, c2 = sc["a1"], sc["a2"], sc["c1"], sc["c2"]
    return (a1 * a1 - a2 * a2 - c1 * c1 + c2 * c2) / (2.0 * (c2 - c1))


def quad_overlap(R1, h1, R2, h2, S):
    """|(F1 ∩ F2) minus both solids| by quadrature."""
    sc = _scene(R1, h1, R2, h2, S)

    def area(x):
        lens = min(_r2(sc["a1"], sc["c1"], x), _r2(sc["a2"], sc["c2"], x))
        return math.pi * max(lens - _solid2(sc, x), 0.0)

    lo, hi = sc["c2"] - sc["a2"], sc["c1"] + sc["a1"]
    if hi <= lo:
        return 0.0
    return _integrate(area, lo, hi, [_radical_x(sc), -S, S], sc)


def quad_ring(Rc, R1, h1, R2, h2, S):
    """|{r < Rc} minus (F1 ∪ F2)| between the two film surfaces, by quadrature."""
    sc = _scene(R1, h1, R2, h2, S)
    xa = sc["c1"] + math.sqrt(sc["a1"] ** 2 - Rc * Rc)
    xb = sc["c2"] - math.sqrt(sc["a2"] ** 2 - Rc * Rc)

    def area(x):
        return math.pi * max(Rc * Rc - max(_r2(sc["a1"], sc["c1"], x), _r2(sc["a2"], sc["c2"], x), 0.0), 0.0)

    return _integrate(area, xa, xb, [_radical_x(sc)], sc)


def _W2(sc, Rc, x):
    """Squared radius of the type II region: cones of half-angle beta_i from the centres, and the
    cylinder r < Rc between the planes where the film spheres have radius Rc."""
    t1 = Rc / math.sqrt(sc["a1"] ** 2 - Rc * Rc)  # tan(beta_1)
    t2 = Rc / math.sqrt(sc["a2"] ** 2 - Rc * Rc)
    xa = sc["c1"] + math.sqrt(sc["a1"] ** 2 - Rc * Rc)
    xb = sc["c2"] - math.sqrt(sc["a2"] ** 2 - Rc * Rc)
    if x < xa:
        return ((x - sc["c1"]) * t1) ** 2
    if x > xb:
        return ((sc["c2"] - x) * t2) ** 2
    return Rc * Rc


def _W_extent(sc, Rc):
    cb1 = math.sqrt(sc["a1"] ** 2 - Rc * Rc) / sc["a1"]
    cb2 = math.sqrt(sc["a2"] ** 2 - Rc * Rc) / sc["a2"]
    lo, hi = sc["c1"] + sc["R1"] * cb1, sc["c2"] - sc["R2"] * cb2
    xa = sc["c1"] + sc["a1"] * cb1
    xb = sc["c2"] - sc["a2"] * cb2
    return lo, hi, [xa, xb, -0.0, _radical_x(sc)]


def quad_type2(Rc, R1, h1, R2, h2, S):
    """Everything that is not solid inside the type II region, by quadrature."""
    sc = _scene(R1, h1, R2, h2, S)
    lo, hi, pts = _W_extent(sc, Rc)
    return _integrate(lambda x: math.pi * max(_W2(sc, Rc, x) - _solid2(sc, x), 0.0), lo, hi, pts, sc)


def quad_film_in_W(Rc, R1, h1, R2, h2, S):
    """Film liquid (F1 ∪ F2 minus solids) that lies inside the type II region."""
    sc = _scene(R1, h1, R2, h2, S)
    lo, hi, pts = _W_extent(sc, Rc)

    def area(x):
        film = max(_r2(sc["a1"], sc["c1"], x), _r2(sc["a2"], sc["c2"], x), 0.0)
        return math.pi * max(min(_W2(sc, Rc, x), film) - _solid2(sc, x), 0.0)

    return _integrate(area, lo, hi, pts, sc)


def quad_initial_liquid(p, R1, h1, R2, h2, S):
    """Liquid of the DNS initial field {films or (r < R_cyl, x_a <= x <= x_b)} minus solids."""
    sc = _scene(R1, h1, R2, h2, S)
    Rc, xa, xb = p["R_cyl"], p["x_a"], p["x_b"]

    def area(x):
        out = max(_r2(sc["a1"], sc["c1"], x), _r2(sc["a2"], sc["c2"], x), 0.0)
        if xa <= x <= xb:
            out = max(out, Rc * Rc)
        return math.pi * max(out - _solid2(sc, x), 0.0)

    lo, hi = sc["c1"] - sc["a1"], sc["c2"] + sc["a2"]
    return _integrate(area, lo, hi, [xa, xb, -S, S], sc)


# ----------------------------------------------------------------------- overlap (B.1 erratum)
@pytest.mark.parametrize("case", CASES)
def test_overlap_volume_matches_quadrature(case):
    exact = g.overlap_volume(*case)
    ref = quad_overlap(*case)
    assert ref > 0
    assert exact == pytest.approx(ref, rel=1e-8)


def test_overlap_volume_zero_when_films_apart_and_vectorised():
    # zero once S >= (h1 + h2)/2, also for unequal films and radii
    assert g.overlap_volume(1.0, 0.07, 1.0, 0.1, 0.085) == 0.0
    assert g.overlap_volume(0.5, 0.04, 1.0, 0.06, 0.06) == 0.0
    assert g.overlap_volume(1.0, 0.07, 1.0, 0.1, 0.0849) > 0.0
    S = np.array([0.0, 0.02, 0.06, 0.1])
    v = g.overlap_volume(1.0, 0.06, 1.0, 0.06, S)
    assert v.shape == (4,)
    # array and scalar calls may take different numpy loops (SIMD on arrays): round-off, 1e-14
    np.testing.assert_allclose(v, [g.overlap_volume(1.0, 0.06, 1.0, 0.06, s) for s in S], rtol=1e-14, atol=1e-17)
    assert v[-1] == 0.0 and v[-2] == 0.0 and np.all(np.diff(v) <= 0)


def test_printed_B1_is_the_solid_intrusion_not_the_overlap():
    """The printed B.1 polynomial equals |P1∩F2| + |P2∩F1|, not the displaced overlap."""
    R, S = 1.0, 0.013
    for h1, h2 in ((0.1, 0.1), (0.07, 0.1), (0.09, 0.04)):
        b1 = math.pi / (24 * (R + S)) * (
            12 * h1**2 * R**2 - 24 * h1**2 * S**2 + 4 * R * h1**3 + 16 * h1**3 * S - 3 * h1**4
            - 48 * R**2 * h1 * S - 48 * R * h1 * S**2 + 96 * R**2 * S**2 + 128 * R * S**3 + 32 * S**4
            + 12 * R**2 * h2**2 - 24 * h2**2 * S**2 + 4 * R * h2**3 + 16 * h2**3 * S - 3 * h2**4
            - 48 * R**2 * h2 * S - 48 * R * h2 * S**2)
        assert g.solid_intrusion_volume(R, h1, R, h2, S) == pytest.approx(b1, rel=1e-12)
        assert abs(g.overlap_volume(R, h1, R, h2, S) - b1) > 1e-3 * b1
    # the intrusion vanishes at S = h/2 (where B.1 as printed "vanishes"), the overlap does not
    assert g.solid_intrusion_volume(1.0, 0.1, 1.0, 0.1, 0.05) == 0.0
    assert g.overlap_volume(1.0, 0.1, 1.0, 0.1, 0.05) > 0.0


def test_film_intersection_radius_solves_B2():
    for R1, h1, R2, h2, S in CASES:
        Ri = g.film_intersection_radius(R1, h1, R2, h2, S)
        lhs = math.sqrt((R1 + h1) ** 2 - Ri**2) + math.sqrt((R2 + h2) ** 2 - Ri**2)
        assert lhs == pytest.approx(R1 + R2 + 2 * S, rel=1e-13)


# ----------------------------------------------------------------------- ring and type II
@pytest.mark.parametrize("case", CASES)
def test_ring_conserves_the_overlap_and_type2_matches_quadrature(case):
    p = g.type2_parts(*case)
    Rc = p["R_cyl"]
    assert p["R_i"] < Rc < min(case[0] + case[1], case[2] + case[3])
    # conservation: the ring at R_cyl holds V_overlap (module's B.3 and an independent quadrature)
    assert p["V_ring"] == pytest.approx(p["V_overlap"], rel=1e-10)
    assert quad_ring(Rc, *case) == pytest.approx(p["V_overlap"], rel=1e-8)
    # B.4-B.8 summed = non-solid volume of the cone + cylinder region
    assert p["V_total"] == pytest.approx(quad_type2(Rc, *case), rel=1e-8)
    assert p["V1"] + p["V2"] == p["V_total"]
    # type II = displaced liquid (ring) + film liquid inside the region
    assert p["V_total"] == pytest.approx(p["V_overlap"] + quad_film_in_W(Rc, *case), rel=1e-8)
    # ring extent: x_a, x_b are where the film spheres have radius R_cyl
    R1, h1, R2, h2, S = case
    assert (p["x_a"] + R1 + S) ** 2 + Rc**2 == pytest.approx((R1 + h1) ** 2, rel=1e-12)
    assert (p["x_b"] - R2 - S) ** 2 + Rc**2 == pytest.approx((R2 + h2) ** 2, rel=1e-12)
    assert p["x_a"] < p["x_b"]


@pytest.mark.parametrize("displaced", ["overlap", "lens", "printed_B1"])
@pytest.mark.parametrize("case", CASES)
def test_dns_initial_field_liquid_budget(case, displaced):
    """films ∪ cylinder(R_cyl, x_a..x_b) minus solids: L1 + L2 minus what the ring does not hold."""
    R1, h1, R2, h2, S = case
    p = g.type2_parts(*case, displaced=displaced)
    total = film_to_liquid(h1 / R1, R1) + film_to_liquid(h2 / R2, R2)
    lost = {"overlap": p["V_intrusion"], "lens": 0.0, "printed_B1": p["V_overlap"]}[displaced]
    assert quad_initial_liquid(p, *case) == pytest.approx(total - lost, rel=1e-8)
    assert p["V_ring"] == pytest.approx(p["V_displaced"], rel=1e-9, abs=1e-15)
    assert p["V_total"] == pytest.approx(quad_type2(p["R_cyl"], *case), rel=1e-8)


def test_displaced_variants():
    # printed B.1 holds nothing once S >= h/2: the ring collapses onto the film intersection
    p = g.type2_parts(1.0, 0.08, 1.0, 0.08, 0.05, displaced="printed_B1")
    assert p["V_displaced"] == 0.0 and p["R_cyl"] == p["R_i"] > 0
    # ordering of the three at contact: intrusion <= overlap < lens
    V = {k: g.type2_volume(1.0, 0.1, 1.0, 0.1, 0.0, displaced=k) for k in g.DISPLACED}
    assert V["printed_B1"] <= V["overlap"] < V["lens"]
    with pytest.raises(g.GeometryError, match="displaced"):
        g.type2_parts(1.0, 0.1, 1.0, 0.1, 0.0, displaced="torus")


def test_units_and_normalisations():
    case = (0.65, 0.05, 1.0, 0.08, 0.02)
    lam = 2.5e-4  # dimensional: R2 = 250 um
    V = g.type2_volume(*case)
    assert g.type2_volume(*(lam * c for c in case)) == pytest.approx(V * lam**3, rel=1e-9)
    assert g.ring_radius(*(lam * c for c in case)) == pytest.approx(g.ring_radius(*case) * lam, rel=1e-9)
    # thesis ch. 5: volumes over R_eff^3 = (2 R1 R2/(R1+R2))^3
    R_eff = 2 * 0.65 / 1.65
    assert g.type2_volume_plus(0.05, 0.08, 0.02, R_r=0.65) == pytest.approx(V / R_eff**3, rel=1e-12)
    assert g.type2_volume_plus(0.07, 0.07, 0.01) == pytest.approx(g.type2_volume(1, 0.07, 1, 0.07, 0.01), rel=1e-14)


def test_ring_radius_vectorised():
    h = np.array([0.04, 0.07, 0.1])
    Rc = g.ring_radius(1.0, h, 1.0, h, 0.0)
    assert Rc.shape == (3,) and np.all(np.diff(Rc) > 0)
    for hi, r in zip(h, Rc):
        assert g.ring_radius(1.0, hi, 1.0, hi, 0.0) == r


def test_type2_vanishes_at_S_equal_h0_and_decreases():
    h = 0.08
    S = np.linspace(0.0, h, 41)
    V = np.array([g.type2_volume(1.0, h, 1.0, h, s) for s in S])
    assert np.all(np.diff(V) < 0)
    assert V[-1] == 0.0
    assert g.type2_volume(1.0, h, 1.0, h, 1.5 * h) == 0.0
    assert g.ring_radius(1.0, h, 1.0, h, 1.5 * h) == 0.0
    # continuous approach to zero
    near = g.type2_parts(1.0, h, 1.0, h, h * (1 - 1e-4))
    assert 0.0 < near["V_total"] < 1e-3 * V[0]
    assert near["V_ring"] == pytest.approx(near["V_overlap"], rel=1e-6)
    # unequal films: zero from S = (h1 + h2)/2 on
    assert g.type2_volume(1.0, 0.06, 1.0, 0.1, 0.08) == 0.0
    assert g.type2_volume(1.0, 0.06, 1.0, 0.1, 0.0799) > 0.0


def test_type2_at_least_type1_at_contact():
    for h in np.linspace(0.04, 0.1, 13):
        v1, v2 = g.type1_volume(h), g.type2_volume(1.0, h, 1.0, h, 0.0)
        assert v1 < v2 < 1.5 * v1  # "slightly above" (Fig. 4.5): ratio 1.35-1.41 here


# ----------------------------------------------------------------------- type I
def test_type1_identity_and_thin_film_limit():
    h = np.array([1e-4, 0.01, 0.05, 0.1])
    # arccos(1/(1+h)) = arctan(sqrt((1+h)^2 - 1))
    b = (1 + h) * np.arctan(np.sqrt(h * (2 + h)))
    np.testing.assert_allclose(g.type1_volume(h), 2 * np.pi * h * b**2, rtol=1e-12)
    assert g.type1_volume(1e-6) / (4 * np.pi * 1e-12) == pytest.approx(1.0, rel=1e-5)
    assert np.all(np.diff(g.type1_volume(np.linspace(0, 0.2, 30))) > 0)
    with pytest.raises(g.GeometryError, match="h0_plus"):
        g.type1_volume(-0.1)


# ----------------------------------------------------------------------- limits
def test_immersion_limit():
    # R_r = 0.05 < h2+ - 2 S+ = 0.1
    with pytest.raises(g.GeometryError, match="immersion limit") as e:
        g.type2_parts(0.05, 0.1, 1.0, 0.1, 0.0)
    assert "R_r" in str(e.value) and "h2+ - 2 S+" in str(e.value)
    with pytest.raises(ValueError, match="immersion"):
        g.type2_volume_plus(0.04, 0.04, 0.0, R_r=0.04)
    # R_r = 0.05 > h2+ - 2 S+ = 0.04 - 0.06 with a ring that fits: defined
    assert g.type2_volume_plus(0.04, 0.04, 0.03, R_r=0.05) > 0


def test_ring_radius_limit():
    with pytest.raises(g.GeometryError, match="ring radius limit") as e:
        g.type2_parts(0.03, 0.02, 1.0, 0.02, 0.0)
    assert "R1 + h1" in str(e.value) and "V_overlap" in str(e.value)
    with pytest.raises(g.GeometryError, match="ring radius limit"):
        g.ring_radius(0.03, 0.02, 1.0, 0.02, 0.0)


def test_bad_inputs_raise():
    with pytest.raises(g.GeometryError, match="S must be >= 0"):
        g.overlap_volume(1.0, 0.1, 1.0, 0.1, -0.01)
    with pytest.raises(g.GeometryError, match="R1 must be > 0"):
        g.type2_volume(0.0, 0.1, 1.0, 0.1, 0.0)
    with pytest.raises(g.GeometryError, match="h2"):
        g.type2_volume(1.0, 0.1, 1.0, float("nan"), 0.0)


# ----------------------------------------------------------------------- Shi & McCarthy
def test_shi_mccarthy_symmetric_and_hand_values():
    # equal radii: each particle gives L (1 - cos 30 deg)/2
    assert g.shi_mccarthy_volume(0.3, 0.3, 1.0, 1.0) == pytest.approx(0.3 * (1 - math.sqrt(3) / 2), rel=1e-14)
    # R_i = 1, R_j = 2: sin a_i = 2/3, sin a_j = 1/3
    ref = 0.2 / 2 * (1 - math.sqrt(5) / 3) + 0.5 / 2 * (1 - math.sqrt(8) / 3)
    assert g.shi_mccarthy_volume(0.2, 0.5, 1.0, 2.0) == pytest.approx(ref, rel=1e-14)
    assert g.shi_mccarthy_volume(0.5, 0.2, 2.0, 1.0) == pytest.approx(ref, rel=1e-14)
    # geometric meaning: particle i gives the liquid on the part of its surface inside the cone
    # from its centre tangent to sphere j (surface fraction by solid-angle quadrature)
    Ri, Rj, L = 0.7, 1.3, 1.0
    alpha = math.asin(Rj / (Ri + Rj))
    cap_fraction = quad(lambda t: 0.5 * math.sin(t), 0.0, alpha)[0]
    assert g.shi_mccarthy_volume(L, 0.0, Ri, Rj) == pytest.approx(L * cap_fraction, rel=1e-12)
    v = g.shi_mccarthy_volume(np.array([0.1, 0.2]), 0.1, 1.0, np.array([1.0, 0.5]))
    assert v.shape == (2,)


# ----------------------------------------------------------------------- figure trends
def test_trends_of_figures():
    h = np.linspace(0.01, 0.1, 10)
    V2 = np.array([g.type2_volume(1, x, 1, x, 0.0) for x in h])
    assert np.all(np.diff(V2) > 0) and np.all(np.diff(g.type1_volume(h)) > 0)  # Fig. 4.5
    # non-linear (super-linear) growth with liquid content
    L = film_to_liquid(h)
    assert np.all(np.diff(V2 / L) > 0)
    for x in (0.04, 0.07, 0.1):  # Fig. 4.7: decreasing with S+/h0+ at every film height
        V = [g.type2_volume(1, x, 1, x, q * x) for q in (0, 0.25, 0.5, 0.75, 1.0)]
        assert np.all(np.diff(V) < 0) and V[-1] == 0
    Rr = np.linspace(0.2, 1.0, 9)  # Fig. 5.4: smaller R_r -> larger V_bg / R_eff^3
    for x, q in ((0.02, 0.0), (0.04, 0.0), (0.04, 0.5)):
        V = [g.type2_volume_plus(x, x, q * x, R_r=r) for r in Rr]
        assert np.all(np.diff(V) < 0)


def test_analysis_geometry_writes_products(tmp_path):
    from wetbridge.analysis import PRODUCT_OUTPUTS, run

    settings = {"n_points": 6, "n_map": 5, "R_r": [0.5, 1.0], "poly_h0_plus": [0.02]}
    run("geometry", settings, tmp_path)
    for f in PRODUCT_OUTPUTS["geometry"]:
        assert (tmp_path / f).stat().st_size > 0
    import pandas as pd

    df = pd.read_csv(tmp_path / "geometry.csv", keep_default_na=False, na_values=[""])
    assert list(df.columns) == g.GEOMETRY_COLUMNS
    assert set(df.figure.astype(str)) == {"4.5", "4.6", "4.7", "5.3", "5.4a", "5.4b", "5.4c"}
    f46 = df[df.figure.astype(str) == "4.6"]
    assert np.all(f46[f46.S_plus >= f46.h0_plus].V_typeII_plus == 0)
    bad = df[~df.valid]
    assert len(bad) and set(bad.reason) <= {"immersion limit", "ring radius limit"}
    assert bad.V_typeII_plus.isna().all()
    mono = df[df.R_r == 1.0]
    np.testing.assert_allclose(mono.V_bg_plus_Reff3, mono.V_typeII_plus, rtol=1e-12)


def test_defaults_match_the_schema():
    from wetbridge.config import load_schema

    schema = load_schema()["properties"]["analysis"]["properties"]["geometry"]["properties"]
    assert {k: v["default"] for k, v in schema.items()} == g.GEOMETRY_DEFAULTS
