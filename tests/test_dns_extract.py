"""DNS post-processing (docs/physics.md §3; thesis 4.2.3, 5.2.2): sampled output -> bridge volume.

Synthetic cases are written in exactly the file layout interFoam v1912 writes (measured on
this machine with the damBreak tutorial: ``postProcessing/bridgeSampling/<t>/<set>_alpha.water.xy``
rows ``x \\ty \\tz \\talpha`` with 6 significant digits, only points inside the mesh;
``postProcessing/liquidTotal/0/volFieldValue.dat``). The liquid is an analytic body: two
coated spheres whose films have a Gaussian dip (the neck, at a known angle and depth) plus a
cylindrical bridge; alpha is a linear ramp over 2.5 cells across its surface. The expected
volumes are computed independently: the films in spherical coordinates about each centre by
scipy quad, the cylinder and the spherical caps in closed form.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

from wetbridge.dns import extract, outputs, sampling, solver
from wetbridge.dns.scene import Scene, SceneError

WEDGE = 2.0


# --------------------------------------------------------------------------- analytic body
class Body:
    """Two coated spheres (film h_i(theta) with a dip) and a cylinder r < Rc between them."""

    def __init__(self, R1, R2, h1, h2, S, Rc, dips):
        self.R = {1: R1, 2: R2}
        self.h = {1: h1, 2: h2}
        self.c = {1: -(R1 + S), 2: R2 + S}
        self.sgn = {1: 1.0, 2: -1.0}
        self.S, self.Rc = S, Rc
        self.dips = dips  # {i: (theta0, depth, width)}
        self.Xc = min(R1 + S, R2 + S)

    def film(self, i, theta):
        h = self.h[i]
        if i in self.dips:
            t0, d, w = self.dips[i]
            h = h - d * np.exp(-(((theta - t0) / w) ** 2))
        return h

    def polar(self, i, x, r):
        dx = self.sgn[i] * (x - self.c[i])
        return np.hypot(dx, r), np.arctan2(r, dx)

    def phi(self, x, r):
        out = np.maximum(r - self.Rc, np.abs(x) - self.Xc)
        for i in (1, 2):
            rho, th = self.polar(i, x, r)
            out = np.minimum(out, rho - (self.R[i] + self.film(i, th)))
        return out

    def in_solid(self, x, r):
        s = np.zeros(np.shape(x), bool)
        for i in (1, 2):
            rho, _ = self.polar(i, x, r)
            s |= rho < self.R[i]
        return s

    # independent volumes --------------------------------------------------------------
    def film_volume(self, i, x_cut=None):
        """Film of sphere i, optionally only beyond the plane through x_cut (away from the gap)."""
        R, c, sg = self.R[i], self.c[i], self.sgn[i]

        def f(th):
            top = R + self.film(i, th)
            if x_cut is not None and math.cos(th) > 0:
                top = min(top, sg * (x_cut - c) / math.cos(th))
            return 2 * math.pi * math.sin(th) * max(top**3 - R**3, 0.0) / 3.0

        pts = [self.dips[i][0]] if i in self.dips else None
        return quad(f, 0.0, math.pi, points=pts, limit=400, epsabs=1e-12, epsrel=1e-11)[0]

    def total(self):
        def cap(r, k):  # spherical cap of a sphere of radius r, height k
            return math.pi * k * k * (3 * r - k) / 3.0

        add = 0.0
        xj = {}
        for i in (1, 2):
            Rf = self.R[i] + self.h[i]
            a = math.sqrt(Rf**2 - self.Rc**2)
            xj[i] = self.c[i] + self.sgn[i] * a
            add -= cap(Rf, Rf - a)
        add += math.pi * self.Rc**2 * (xj[2] - xj[1])
        return self.film_volume(1) + self.film_volume(2) + add

    def neck_x(self, i):
        t0, d, _ = self.dips[i]
        return self.c[i] + self.sgn[i] * (self.R[i] + self.h[i] - d) * math.cos(t0)


def write_case(tmp, scene, bodies, w_cells=2.5, total_factor=1.0, drop=None):
    """A case folder with case.json, controlDict and sampled output for bodies {t_solver: Body}."""
    case = tmp
    (case / "system").mkdir(parents=True, exist_ok=True)
    (case / "case.json").write_text(json.dumps({**scene, "solver": {"application": "interFoam"}}))
    text = sampling.function_objects(scene)
    (case / "system" / "controlDict").write_text("application interFoam;\nfunctions\n{\n" + text + "}\n")
    plan = sampling.build_plan(scene)
    g = plan.geometry
    L, fy = sampling.write_transform(g)
    w = w_cells * plan.ds
    vols = []
    half = math.radians(scene.get("wedge_deg", WEDGE))
    for t, body in bodies.items():
        d = case / "postProcessing" / sampling.SET_NAME / f"{t:.10g}"
        d.mkdir(parents=True)
        for name, pts in plan.sets.items():
            x, r = pts[:, 0], pts[:, 1]
            keep = ~body.in_solid(x, r)
            if g["symmetric"]:
                keep &= x > 0
            if drop is not None:
                keep &= ~drop(x, r)
            a = np.clip(0.5 - body.phi(x, r) / w, 0.0, 1.0)
            lines = [f"{L * xi:.6g} \t{L * fy * ri:.6g} \t0 \t{ai:.6g}"
                     for xi, ri, ai in zip(x[keep], r[keep], a[keep])]
            (d / f"{name}_alpha.water.xy").write_text("\n".join(lines) + "\n")
        v = body.total() * total_factor * math.sin(half) / (2 * math.pi) * L**3
        vols.append((t, v / 2 if g["symmetric"] else v))
    dv = case / "postProcessing" / sampling.TOTAL_NAME / "0"
    dv.mkdir(parents=True)
    rows = "".join(f"{t:<18.10g}\t{v:.10e}\n" for t, v in vols)
    (dv / "volFieldValue.dat").write_text(
        "# Region      : all region0\n# Cells       : 1000\n# Volume      : 1.0e-01\n"
        "# Time        \tvolIntegrate(alpha.water)\n" + rows)
    return case, plan


def mono_scene(**kw):
    d = dict(name="t", R1=1.0, R2=1.0, h1=0.07, h2=0.1, S=0.01, dx_over_h=0.1, dt=0.005,
             sample_interval=0.1, wedge_deg=WEDGE, flatten=0.25, symmetric=False)
    d.update(kw)
    return d


def dip_body(plan, R1=1.0, R2=1.0, h1=0.07, h2=0.1, S=0.01, Rc=0.45, depth=0.5, k_off=(40, 30)):
    """Body whose necks sit exactly on rays k_junction + k_off (theta0 = a plan ray angle)."""
    th = plan.theta
    dips = {}
    for i, (R, h, ko) in zip((1, 2), ((R1, h1, k_off[0]), (R2, h2, k_off[1]))):
        tj = math.asin(Rc / (R + h))
        k0 = int(np.searchsorted(th, tj)) + ko
        dips[i] = (float(th[k0]), depth * h, 0.08)
    return Body(R1, R2, h1, h2, S, Rc, dips)


# --------------------------------------------------------------------------- unit pieces
def test_film_thickness_crossing_and_special_rays():
    d = np.arange(10) * 0.01
    a = np.clip(0.5 - (d - 0.0437) / 0.025, 0, 1)
    assert extract.film_thickness(a, d) == pytest.approx(0.0437, abs=1e-12)
    assert extract.film_thickness(np.ones(10), d) == math.inf  # inside the bridge
    a2 = np.ones(10)
    a2[6:] = np.nan  # ray runs into the other sphere
    assert extract.film_thickness(a2, d) == math.inf
    assert extract.film_thickness(np.zeros(10), d) == 0.0  # dry
    # wall-cell artefacts (seen in real v1912 samples at touching spheres): one gas sample
    # right before the other sphere, or at the own wall followed by liquid
    a3 = np.array([1.0, 0.001] + [np.nan] * 8)
    assert extract.film_thickness(a3, d) == math.inf
    a4 = a.copy()
    a4[0] = 0.3
    assert extract.film_thickness(a4, d) == pytest.approx(0.0437, abs=1e-12)
    a5 = np.array([0.3, 0.2, 0.1] + [0.0] * 7)
    assert extract.film_thickness(a5, d) == 0.0
    assert math.isnan(extract.film_thickness(np.full(10, np.nan), d))


def test_find_neck_ignores_noise_below_tolerance():
    th = np.linspace(0, math.pi, 181)
    h = 0.05 - 0.03 * np.exp(-(((th - 1.2) / 0.1) ** 2))
    h[:20] = np.inf
    rng = np.random.default_rng(1)
    noisy = h + rng.uniform(-1e-3, 1e-3, h.size)  # grid noise, below tol = 4e-3
    k = extract.find_neck(noisy, tol=4e-3)
    assert abs(th[k] - 1.2) <= 3 * (th[1] - th[0])
    flat = np.full(181, 0.05)
    flat[:30] = np.inf
    assert extract.find_neck(flat, tol=1e-3) == 30  # flat film: first ray beyond the bridge
    assert extract.find_neck(np.full(5, np.inf), tol=1e-3) is None
    spurious = h.copy()
    spurious[5] = 1e-3  # one ray inside the bridge sees a bogus thin film
    assert extract.find_neck(spurious, tol=4e-3) == extract.find_neck(h, tol=4e-3)


class RippledBody(Body):
    """Body whose films carry a static ripple (the stair-step wall's +-0.1-0.25 dx noise)."""

    def __init__(self, *a, amp, k, **kw):
        super().__init__(*a, **kw)
        self.amp, self.k = amp, k

    def film(self, i, theta):
        return super().film(i, theta) + self.amp * np.sin(self.k * theta + i)


def test_moving_neck_on_a_rippled_film_gives_a_smooth_accurate_bridge_volume(tmp_path):
    """Necks that move by 0.8 ray per sample under a static ripple of 0.2 dx (period 2.3
    rays) at dx/h = 0.165: V_b(t) within 1% of the split at the smooth dips' centres (film
    volumes by quadrature) and its second difference close to that of the exact series, far
    below one ray's worth of film (the step a ray-to-ray neck jump makes)."""
    scene = mono_scene(dx_over_h=0.165)
    plan = sampling.build_plan(scene)
    dth = plan.theta[1] - plan.theta[0]
    amp, k = 0.2 * plan.geometry["dx"], 2 * math.pi / (2.3 * dth)
    base = dip_body(plan, depth=0.4, k_off=(25, 20))
    bodies = {}
    for n in range(12):
        dips = {i: (t0 + 0.8 * n * dth, d, w) for i, (t0, d, w) in base.dips.items()}
        bodies[1.0 + 0.1 * n] = RippledBody(1.0, 1.0, 0.07, 0.1, 0.01, 0.45, dips, amp=amp, k=k)
    case, _ = write_case(tmp_path / "r", scene, bodies)
    vb = extract.extract_case(case).V_b_plus.to_numpy()
    exact = np.array([b.total() - b.film_volume(1, b.neck_x(1)) - b.film_volume(2, b.neck_x(2))
                      for b in bodies.values()])
    assert np.max(np.abs(vb / exact - 1)) < 0.01
    rms_d2 = math.sqrt(np.mean(np.diff(vb, 2) ** 2))
    one_ray = 2 * math.pi * 1.07**2 * 0.07 * math.sin(base.dips[1][0]) * dth  # dV_b per ray, sphere 1
    assert rms_d2 < 0.2 * one_ray
    assert rms_d2 < 3 * math.sqrt(np.mean(np.diff(exact, 2) ** 2))


def test_uniform_rippled_film_neck_at_the_meniscus_foot():
    """A uniform film with grid noise (no dip): the neck is the foot of the bridge meniscus,
    not a ripple far from the bridge (the polydisperse demo's initial state)."""
    th = (np.arange(104) + 0.5) * math.pi / 104
    rng = np.random.default_rng(3)
    h = 0.06 + rng.normal(0, 0.0012, th.size)  # +-0.1 dx at dx = 0.0198
    h[:17] = np.inf
    h[17], h[18] = 0.074, 0.062  # meniscus
    tol = 5 * extract.profile_noise(th, h)
    h += 1.3 * tol * np.exp(-(((th - th[70]) / 0.05) ** 2))  # a thicker patch far away
    tol = 5 * extract.profile_noise(th, h)
    k, t_n, h_n = extract.locate_neck(th, h, tol)
    assert k in (18, 19)
    assert th[17] < t_n <= th[19]
    # a dip 0.3 h deep 20 rays beyond the foot is the neck, to a fraction of a ray
    dip = h - 0.018 * np.exp(-(((th - th[38]) / 0.12) ** 2))
    k, t_n, h_n = extract.locate_neck(th, dip, tol)
    assert abs(t_n - th[38]) < 0.5 * (th[1] - th[0])
    assert h_n == pytest.approx(0.042, abs=0.002)


def test_neck_tolerance_as_a_length_is_the_same_at_every_mesh(tmp_path):
    """neck_tol_h (the scene key the dns_extract rule passes): the neck tolerance is neck_tol_h
    min(h1, h2), not neck_tol cells. At dx/h 0.125, neck_tol_h 0.0625 extracts as 0.5 cells (the
    same length) and ignores the cells argument; shallow dips 0.4 dx deep are necks at 0.25 cells
    but only partly at 0.5 cells, so the two lengths give different bridges. The case renders
    without the key (Scene.EXTRACT_KEYS), so a change of it reruns the extraction only."""
    dx = 0.125 * 0.07
    body = Body(1.0, 1.0, 0.07, 0.1, 0.01, 0.45, {1: (0.70, 0.4 * dx, 0.12), 2: (0.65, 0.4 * dx, 0.12)})
    b, _ = write_case(tmp_path / "b", mono_scene(dx_over_h=0.125), {0.5: body, 0.6: body})
    va = extract.extract_case(b, neck_tol_h=0.0625).V_b_plus.to_numpy()
    vb_same = extract.extract_case(b, neck_tol=0.5).V_b_plus.to_numpy()
    vb_cells = extract.extract_case(b, neck_tol=0.25).V_b_plus.to_numpy()
    assert np.max(np.abs(va - vb_same)) < 1e-12 * np.max(va)
    assert np.max(np.abs(extract.extract_case(b, neck_tol=0.9, neck_tol_h=0.0625).V_b_plus.to_numpy() - va)) < 1e-12 * np.max(va)
    assert np.min(np.abs(vb_cells - vb_same)) > 1e-3 * np.max(va)   # the tolerance matters on these profiles
    sc = Scene.from_dict({**mono_scene(dx_over_h=0.125), "neck_tol_h": 0.0625})
    assert "neck_tol_h" in Scene.EXTRACT_KEYS and sc.to_dict()["neck_tol_h"] == 0.0625
    assert "neck_tol_h" not in Scene.from_dict(mono_scene()).to_dict()
    with pytest.raises(SceneError, match="neck_tol_h"):
        Scene.from_dict({**mono_scene(), "neck_tol_h": 0.6})


def test_slice_area_two_liquid_intervals_and_solid_limit():
    y = np.linspace(0.5, 1.5, 201)
    a = ((y < 0.8012) | ((y > 1.0012) & (y < 1.2012))).astype(float)
    area, clipped = extract.slice_area(a, y, r_solid=0.45)
    # crossings at the midpoints of the bracketing samples (sharp steps)
    exp = math.pi * ((0.8025**2 - 0.45**2) + (1.2025**2 - 1.0025**2))
    assert area == pytest.approx(exp, rel=1e-12)
    assert not clipped


def test_slice_liquid_integrates_the_volume_fraction():
    """Liquid content of a line: alpha linear between samples, weight 2 pi y, against quad."""
    y = np.linspace(0.6, 1.4, 41)
    a = np.clip((1.2 - y) / 0.1, 0.0, 1.0) * 0.9 + 0.05
    area, clipped = extract.slice_liquid(a, y, r_in=0.5)
    exp = 2 * math.pi * (a[0] * (0.6**2 - 0.5**2) / 2
                         + quad(lambda v: np.interp(v, y, a) * v, 0.6, 1.4, points=[1.1, 1.2], limit=200)[0])
    assert area == pytest.approx(exp, rel=1e-10)
    assert not clipped
    assert extract.slice_liquid(np.full(5, np.nan), y[:5], 0.5) == (0.0, False)


def _facets(c, R, n, sgn):
    """(x, r) vertices of a sphere cut into n straight faces (vertices on the sphere)."""
    th = np.linspace(0.0, math.pi, n + 1)
    return np.column_stack([c + sgn * R * np.cos(th), R * np.sin(th)])


def _in_polygon_body(x, r, P):
    """Inside the body of revolution of the (x, r) polyline P (from pole to pole)."""
    o = np.argsort(P[:, 0])
    return r < np.interp(x, P[o, 0], P[o, 1], left=-1.0, right=-1.0)


def test_faceted_wall_budget_closes_against_frustum_volumes():
    """A body-fitted mesh's walls are straight faces between vertices on the sphere: the fluid
    (and the film) reaches into the sliver between those faces and the sphere. Synthetic case:
    the analytic body with its solids cut to 24 faces per sphere (sliver ~1.5% of the liquid),
    points inside the faceted solids dropped. Expected liquid: the body's volume plus the
    slivers, each the sphere minus the frustums of its faces (closed form). With the inner limit
    at the faceted wall (sampling.wall_radius) the budget closes; at the exact sphere it does not."""
    scene = mono_scene(mesh_type="bodyfitted")
    plan = sampling.build_plan(scene)
    body = dip_body(plan)
    g = plan.geometry
    walls = {f"sphere{i}": _facets(body.c[i], body.R[i], 24, body.sgn[i]) for i in (1, 2)}
    sliver = 0.0
    for i, P in zip((1, 2), walls.values()):
        (x0, r0), (x1, r1) = P[:-1].T, P[1:].T
        frustums = np.sum(math.pi / 3 * np.abs(x1 - x0) * (r0**2 + r0 * r1 + r1**2))
        sliver += 4 / 3 * math.pi * body.R[i] ** 3 - frustums
    expected = body.total() + sliver
    assert sliver > 0.01 * expected  # the test is sensitive to the wall treatment
    w = 2.5 * plan.ds
    sets = {}
    for name, pts in plan.sets.items():
        x, r = pts[:, 0], pts[:, 1]
        solid = _in_polygon_body(x, r, walls["sphere1"]) | _in_polygon_body(x, r, walls["sphere2"])
        phi = body.phi(x, r)
        phi = np.where(body.in_solid(x, r), -1.0, phi)  # the sliver is film liquid
        a = np.clip(0.5 - phi / w, 0.0, 1.0)
        sets[name] = np.where(solid, np.nan, a)
    r_wall = sampling.wall_radius(plan.x_stations, g, walls)
    # wall_radius against the polygon itself (inside every station's facet)
    xs = plan.x_stations
    ref = np.maximum(*[np.interp(xs, P[np.argsort(P[:, 0]), 0], P[np.argsort(P[:, 0]), 1], left=0, right=0)
                       for P in walls.values()])
    assert np.allclose(r_wall, ref, atol=1e-12)
    faceted = extract.analyse_sample(plan, sets, r_wall=r_wall)
    exact = extract.analyse_sample(plan, sets)
    total = lambda r: r["V_b"] + r["L_p1"] + r["L_p2"]  # noqa: E731
    assert total(faceted) == pytest.approx(expected, rel=2e-3)
    assert abs(total(exact) / expected - 1) > 0.008
    # the sliver inside the bridge (between the neck planes) is bridge liquid
    assert faceted["V_b"] > exact["V_b"]


# --------------------------------------------------------------------------- synthetic cases
def test_mono_unequal_films_bridge_and_films_match_quadrature(tmp_path):
    scene = mono_scene()
    plan = sampling.build_plan(scene)
    body = dip_body(plan)
    case, plan = write_case(tmp_path / "c", scene, {0.5: body, 1.0: body})
    df = extract.extract_case(case)
    assert list(df.columns) == extract.COLUMNS
    assert len(df) == 2
    L1 = body.film_volume(1, body.neck_x(1))
    L2 = body.film_volume(2, body.neck_x(2))
    Vb = body.total() - L1 - L2
    row = df.iloc[-1]
    assert row.t_plus == pytest.approx(1.0)
    assert row.V_b_plus == pytest.approx(Vb, rel=2e-3)
    assert row.L_p1_plus == pytest.approx(L1, rel=2e-3)
    assert row.L_p2_plus == pytest.approx(L2, rel=2e-3)
    assert row.neck1_angle_deg == pytest.approx(math.degrees(body.dips[1][0]), abs=1e-9)
    assert row.neck2_angle_deg == pytest.approx(math.degrees(body.dips[2][0]), abs=1e-9)
    assert row.h_neck1_plus == pytest.approx(0.035, abs=2e-4)
    assert row.h_neck2_plus == pytest.approx(0.05, abs=2e-4)
    assert row.liquid_total_plus == pytest.approx(body.total(), rel=1e-5)
    assert extract.conservation_error(df) < 2e-3
    # cross-check: films beyond the neck cones from the ray profiles
    _, det = extract.extract_case(case, return_details=True)
    dg = det["diagnostics"].iloc[-1]
    for i, col in ((1, "L_p1_rays_plus"), (2, "L_p2_rays_plus")):
        R, c = body.R[i], body.dips[i][0]
        cone = quad(lambda th: 2 * math.pi * math.sin(th) * ((R + body.film(i, th)) ** 3 - R**3) / 3,
                    c, math.pi, limit=200)[0]
        assert dg[col] == pytest.approx(cone, rel=2e-3)


def test_film_volume_rays_uniform_film_is_the_shell():
    th = (np.arange(180) + 0.5) * math.pi / 180
    h = np.full(180, 0.08)
    shell = 4 / 3 * math.pi * (1.08**3 - 1)
    assert extract.film_volume_rays(th, h, 1.0, 0) == pytest.approx(shell, rel=1e-4)
    part = extract.film_volume_rays(th, h, 1.0, 90)  # beyond the cone theta_90 = 90.5 deg
    assert part == pytest.approx(shell * (1 + math.cos(th[90])) / 2, rel=1e-4)


def test_polydisperse_volumes_over_Reff_cubed(tmp_path):
    R1, h, S = 0.65, 0.06, 0.018
    scene = mono_scene(R1=R1, h1=h, h2=h, S=S, dx_over_h=0.12)
    plan = sampling.build_plan(scene)
    body = dip_body(plan, R1=R1, h1=h, h2=h, S=S, Rc=0.35, k_off=(30, 30))
    case, _ = write_case(tmp_path / "p", scene, {1.0: body})
    df = extract.extract_case(case)
    Reff = 2 * R1 / (1 + R1)
    L1 = body.film_volume(1, body.neck_x(1))
    L2 = body.film_volume(2, body.neck_x(2))
    Vb = body.total() - L1 - L2
    row = df.iloc[0]
    assert row.t_plus == pytest.approx(1.0 / Reff)  # t_ref = R_eff mu_l / sigma
    assert row.V_b_plus == pytest.approx(Vb / Reff**3, rel=3e-3)
    assert row.L_p1_plus == pytest.approx(L1 / Reff**3, rel=3e-3)
    assert row.L_p2_plus == pytest.approx(L2 / Reff**3, rel=3e-3)


def test_si_scene_is_read_as_its_dimensionless_twin(tmp_path):
    """An SI scene runs its dimensionless twin (wetbridge.dns.scene, dynamic similarity): the same
    sampling plan and the same rows; its si_scales convert them (t_ref = R mu_l / sigma, 4.1)."""
    from wetbridge.dns.scene import Scene

    si = {"sigma": 0.07, "mu_l": 1e-3, "rho_l": 1000.0, "R2": 1e-4}
    keys = ("R1", "R2", "h1", "h2", "S", "dx_over_h", "dt", "sample_interval", "wedge_deg", "flatten")
    s_si = Scene(name="t", si=si, **{k: mono_scene()[k] for k in keys})
    assert s_si.Re == pytest.approx(0.07 * 1e-4 * 1000.0 / 1e-6, rel=1e-12)   # the formula, to round-off
    # the twin takes the SI scene's Re as it is: plan and rows are then bitwise the same (one code
    # path on equal inputs is the property), whatever the last bit of the Re formula
    twin = Scene(name="t", Re=s_si.Re, **{k: mono_scene()[k] for k in keys})
    assert sampling.function_objects(s_si) == sampling.function_objects(twin)
    plan = sampling.build_plan(s_si)
    body = dip_body(plan)
    rows = []
    for name, s in (("si", s_si), ("twin", twin)):
        case, _ = write_case(tmp_path / name, {**s.to_dict(), "si_scales": s.si_scales()}, {2.0: body})
        rows.append(extract.extract_case(case).iloc[0])
    assert rows[0].equals(rows[1])
    assert rows[0].t_plus == pytest.approx(2.0, rel=1e-9)
    sc = s_si.si_scales()
    assert sc["t_ref_s"] == pytest.approx(1e-4 * 1e-3 / 0.07, rel=1e-12)
    assert sc["volume_m3"] == pytest.approx(1e-12, rel=1e-12) and sc["length_m"] == 1e-4
    L1 = body.film_volume(1, body.neck_x(1))
    L2 = body.film_volume(2, body.neck_x(2))
    assert rows[0].V_b_plus == pytest.approx(body.total() - L1 - L2, rel=2e-3)


def test_si_case_json_solver_length_and_t_ref_are_used(tmp_path):
    """A case whose solver units are metres and seconds (case.json "solver": length = R2 [m],
    t_ref [s]; coordinates in metres) is read through those two keys and must not give NaN
    rows. (The pipeline writes SI scenes as their dimensionless twin, length 1.)"""
    L, t_ref = 2e-4, 3.5e-6
    scene = mono_scene(length=L)
    plan = sampling.build_plan(scene)
    body = dip_body(plan)
    case, _ = write_case(tmp_path / "si2", scene, {1.5 * t_ref: body, 3.0 * t_ref: body})
    cj = json.loads((case / "case.json").read_text())
    cj["si"] = None
    cj["solver"].update(length=L, t_ref=t_ref)
    (case / "case.json").write_text(json.dumps(cj))
    df = extract.extract_case(case)
    assert np.all(np.isfinite(df.values))
    assert list(df.t_plus) == pytest.approx([1.5, 3.0], rel=1e-9)
    L1 = body.film_volume(1, body.neck_x(1))
    L2 = body.film_volume(2, body.neck_x(2))
    assert df.V_b_plus.iloc[0] == pytest.approx(body.total() - L1 - L2, rel=2e-3)
    assert df.L_p1_plus.iloc[0] == pytest.approx(L1, rel=2e-3)
    assert df.liquid_total_plus.iloc[0] == pytest.approx(body.total(), rel=1e-5)
    assert df.h_neck2_plus.iloc[0] == pytest.approx(0.05, abs=2e-4)
    cj["solver"]["length"] = float("nan")
    (case / "case.json").write_text(json.dumps(cj))
    with pytest.raises(extract.ExtractError, match="solver.length"):
        extract.extract_case(case)


def test_symmetric_half_domain_doubles_bridge_and_mirrors_film(tmp_path):
    scene_full = mono_scene(h1=0.08, h2=0.08)
    plan = sampling.build_plan(scene_full)
    body = dip_body(plan, h1=0.08, h2=0.08, k_off=(35, 35))
    full, _ = write_case(tmp_path / "full", scene_full, {1.0: body})
    half, _ = write_case(tmp_path / "half", mono_scene(h1=0.08, h2=0.08, symmetric=True), {1.0: body})
    a = extract.extract_case(full).iloc[0]
    b = extract.extract_case(half).iloc[0]
    L = body.film_volume(2, body.neck_x(2))
    Vb = body.total() - 2 * L
    assert b.V_b_plus == pytest.approx(Vb, rel=2e-3)
    assert b.L_p1_plus == b.L_p2_plus == pytest.approx(L, rel=2e-3)
    assert b.liquid_total_plus == pytest.approx(a.liquid_total_plus, rel=1e-5)
    assert b.V_b_plus == pytest.approx(a.V_b_plus, rel=2e-3)


def test_rupture_detected_and_later_data_discarded(tmp_path):
    scene = mono_scene()
    plan = sampling.build_plan(scene)
    base = dip_body(plan)
    h1, dx = 0.07, 0.1 * 0.07
    bodies = {}
    depth_of = {}
    for k in range(8):  # the neck on particle 1 thins by 0.01 per sample
        t = 0.5 * (k + 1)
        depth = 0.02 + 0.01 * k
        dips = dict(base.dips)
        dips[1] = (base.dips[1][0], depth, 0.08)
        bodies[t] = Body(1.0, 1.0, h1, 0.1, 0.01, base.Rc, dips)
        depth_of[t] = depth
    # first sample with h_neck = h1 - depth < 0.5 dx (or dry)
    t_rup = min(t for t, d in depth_of.items() if h1 - d < 0.5 * dx)
    case, _ = write_case(tmp_path / "r", scene, bodies)
    summary = outputs.write_outputs(case, tmp_path / "out")
    df = extract.extract_case(case)
    assert summary["rupture_time_plus"] == pytest.approx(t_rup)
    assert summary["ruptured_particle"] == 1
    assert df.t_plus.max() == pytest.approx(t_rup)
    assert summary["n_samples"] == len(df) == sorted(bodies).index(t_rup) + 1
    ok = df.iloc[:-1]
    assert np.allclose(ok.h_neck1_plus, [h1 - depth_of[t] for t in ok.t_plus], atol=2e-4)
    assert (tmp_path / "out" / "bridge.csv").exists() and (tmp_path / "out" / "bridge.png").exists()
    back = __import__("pandas").read_csv(tmp_path / "out" / "bridge.csv")
    assert list(back.columns) == extract.COLUMNS and len(back) == len(df)


def test_incomplete_last_sample_of_a_running_case_is_skipped(tmp_path):
    scene = mono_scene()
    plan = sampling.build_plan(scene)
    body = dip_body(plan)
    case, _ = write_case(tmp_path / "c", scene, {0.5: body, 1.0: body, 1.5: body})
    last = case / "postProcessing" / sampling.SET_NAME / "1.5"
    f = last / "slices_alpha.water.xy"
    f.write_text("".join(f.read_text().splitlines(keepends=True)[:100]))  # still being written
    (last / "rays2_alpha.water.xy").unlink()
    df, det = extract.extract_case(case, return_details=True)
    assert list(df.t_plus) == [0.5, 1.0]
    assert det["incomplete_times"] == [1.5]


def test_resumed_run_folders_are_merged_later_start_wins(tmp_path):
    """A run killed after t = 1.5 and resumed from t = 1.0: liquidTotal/0/ (times 0.5..1.5,
    the killed run's 1.5 wrong) and liquidTotal/1/ (1.5, 2.0), plus the resumed run's sample
    of t = 1.5 under a name differing in the last digits, written later with another body:
    one row per time, the resumed run's values."""
    import os
    import time

    scene = mono_scene()
    plan = sampling.build_plan(scene)
    old, new = dip_body(plan, depth=0.5), dip_body(plan, depth=0.3)
    bodies = {0.5: old, 1.0: old, 1.5: old, 2.0: new}
    case, _ = write_case(tmp_path / "r", scene, bodies)
    tot = case / "postProcessing" / sampling.TOTAL_NAME
    lines = (tot / "0" / "volFieldValue.dat").read_text().splitlines()
    head, rows = lines[:4], lines[4:]
    v = {float(r.split()[0]): float(r.split()[1]) for r in rows}
    vnew = new.total() * math.sin(math.radians(WEDGE)) / (2 * math.pi)
    (tot / "0" / "volFieldValue.dat").write_text("\n".join(
        head + [f"{t:<18.10g}\t{x:.10e}" for t, x in ((0.5, v[0.5]), (1.0, v[1.0]), (1.5, 1.1 * v[1.5]))]) + "\n")
    (tot / "1").mkdir()
    (tot / "1" / "volFieldValue.dat").write_text("\n".join(
        head + [f"{t:<18.10g}\t{x:.10e}" for t, x in ((1.5, vnew), (2.0, vnew))]) + "\n")
    sets = case / "postProcessing" / sampling.SET_NAME
    src = sets / "2"
    dup = sets / "1.50000000001"
    dup.mkdir()
    for f in src.iterdir():
        (dup / f.name).write_text(f.read_text())
    later = time.time() + 10
    for p in [dup, *dup.iterdir(), tot / "1", *(tot / "1").iterdir()]:
        os.utime(p, (later, later))
    df = extract.extract_case(case)
    assert list(df.t_plus) == pytest.approx([0.5, 1.0, 1.5, 2.0], rel=1e-9)
    assert df.liquid_total_plus.iloc[2] == pytest.approx(new.total(), rel=1e-5)
    assert df.liquid_total_plus.iloc[1] == pytest.approx(old.total(), rel=1e-5)
    assert df.h_neck1_plus.iloc[2] == pytest.approx(0.07 * 0.7, abs=2e-4)  # the resumed sample
    assert df.h_neck1_plus.iloc[1] == pytest.approx(0.07 * 0.5, abs=2e-4)
    assert extract.conservation_error(df) < 2e-3


def test_single_coated_sphere_film_is_the_shell(tmp_path):
    """Verification scene (docs/physics.md §2): sphere 2 alone; all liquid is its film, 6.6."""
    from wetbridge.scaling import film_to_liquid

    class Single(Body):
        def phi(self, x, r):
            rho, _ = self.polar(2, x, r)
            return rho - (self.R[2] + self.h[2])

        def in_solid(self, x, r):
            return self.polar(2, x, r)[0] < self.R[2]

        def total(self):
            return film_to_liquid(self.h[2])

    scene = mono_scene(h1=0.1, h2=0.1, single=True)
    body = Single(1.0, 1.0, 0.1, 0.1, 0.01, 0.3, {})
    body.c[2] = 0.0  # the lone sphere is centred at the origin
    case, _ = write_case(tmp_path / "s", scene, {1.0: body})
    row = extract.extract_case(case).iloc[0]
    assert row.L_p2_plus == pytest.approx(film_to_liquid(0.1), rel=1e-3)
    assert math.isnan(row.V_b_plus) and math.isnan(row.L_p1_plus)
    assert extract.conservation_error(extract.extract_case(case)) < 1e-3


def test_conservation_audit_sees_missing_liquid(tmp_path):
    scene = mono_scene()
    plan = sampling.build_plan(scene)
    body = dip_body(plan)
    # the mesh holds 4% more liquid than the sampled interface encloses
    case, _ = write_case(tmp_path / "c", scene, {1.0: body}, total_factor=1.04)
    df = extract.extract_case(case)
    assert extract.conservation_error(df) == pytest.approx(0.04 / 1.04, rel=0.05)


def test_mismatched_plan_is_an_error(tmp_path):
    scene = mono_scene()
    plan = sampling.build_plan(scene)
    case, _ = write_case(tmp_path / "c", scene, {1.0: dip_body(plan)})
    (case / "system" / "controlDict").write_text(
        sampling.function_objects(scene, spacing_over_dx=0.7))
    with pytest.raises(extract.ExtractError, match="not in the sampling plan"):
        extract.extract_case(case)


def test_wedge_angle_measured_from_mesh_points(tmp_path):
    mesh = tmp_path / "constant" / "polyMesh"
    mesh.mkdir(parents=True)
    h = math.radians(2.5) / 2
    pts = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0)]
    for y in (0.5, 1.0, 2.0):
        for s in (-1, 1):
            pts.append((0.3, y * math.cos(h), s * y * math.sin(h)))
    body = "\n".join(f"({x} {y} {z})" for x, y, z in pts)
    (mesh / "points").write_text(
        "FoamFile\n{\n    version 2.0;\n    format ascii;\n    class vectorField;\n}\n\n"
        f"{len(pts)}\n(\n{body}\n)\n")
    assert extract.wedge_angle_deg(tmp_path, {}) == pytest.approx(2.5, rel=1e-9)


def test_function_objects_text_is_v1912_syntax():
    text = sampling.function_objects(mono_scene())
    assert "type    sets;" in text and "type    cloud;" in text and "volIntegrate" in text
    assert "writeControl  timeStep;\n        writeInterval 20;" in text  # 0.1 t+ / dt+ 0.005
    # adaptive time step: fixed solver times, t_ref = R_eff = 2 * 0.5 / 1.5 (R2 = mu = sigma = 1)
    poly = sampling.function_objects(mono_scene(R1=0.5, h1=0.05, h2=0.05, max_co=0.2))
    assert f"writeControl  adjustableRunTime;\n        writeInterval {0.1 * 2 / 3!r};" in poly
    assert sampling.plan_from_controldict(text)["spacing_over_dx"] == 1.0
    with pytest.raises(sampling.SamplingError, match="spacing_over_dx"):
        sampling.function_objects(mono_scene(), spacing_over_dx=50)


# --------------------------------------------------------------------------- real OpenFOAM
@pytest.mark.openfoam
@pytest.mark.parametrize("mesh_type, tol", [("bodyfitted", 0.005), ("cartesian", 0.006)])
def test_real_interfoam_initial_field_sampled_and_conserved(tmp_path, mesh_type, tol):
    """The case engineer's mesh and initial field, sampled by interFoam v1912 itself.

    Independent values: the liquid of the initial alpha field as the case initialiser
    integrates it (init.json) and the analytic film + ring volume; the slice integration
    must close the liquid balance to 0.5% (body-fitted: inner limit at the faceted mesh wall)
    at dx/h = 0.33, on the initial field and on a short real run.
    """
    import shutil

    case_mod = pytest.importorskip("wetbridge.dns.case")
    run_mod = pytest.importorskip("wetbridge.dns.run")
    from wetbridge.dns.scene import Scene

    if shutil.which("blockMesh") is None or shutil.which("interFoam") is None:
        pytest.skip("OpenFOAM not installed")
    sc = Scene(name="x", h1=0.07, h2=0.1, S=0.01, dx_over_h=0.33, t_end=0.1, sample_interval=0.05,
               mesh_type=mesh_type)
    md, cd = tmp_path / "mesh", tmp_path / "case"
    case_mod.render_mesh_case(sc, md)
    solver.make_mesh(md)  # blockMesh (+ topoSet/subsetMesh for the stair-step spheres)
    case_mod.render_case(sc, cd)
    rep = case_mod.initialise_case(sc, cd, md)
    sampling.sample_initial(cd, str(solver.interfoam_binary(mesh_type)))
    df = extract.extract_case(cd)
    row = df.iloc[0]
    assert row.t_plus == 0.0
    assert row.liquid_total_plus == pytest.approx(rep["liquid_initial"], rel=1e-6)
    parts = row.V_b_plus + row.L_p1_plus + row.L_p2_plus
    assert parts == pytest.approx(rep["analytic"]["total"], rel=tol)
    assert extract.conservation_error(df) < tol
    # uniform initial films: the necks (thinnest film) have the film heights
    assert row.h_neck1_plus == pytest.approx(0.07, abs=0.33 * 0.07)
    assert row.h_neck2_plus == pytest.approx(0.1, abs=0.33 * 0.07)
    # a short real run (t+ = 0.1, 20 steps): the balance still closes on evolving fields
    status = run_mod.run_case(cd)
    assert status["status"] == "ok", status
    df = extract.extract_case(cd)
    assert list(df.t_plus.round(6)) == [0.0, 0.05, 0.1]
    assert extract.conservation_error(df) < tol
    assert np.all(np.isfinite(df[["V_b_plus", "L_p1_plus", "L_p2_plus"]].values))


def test_smooth_profile_equals_polyfit_per_window():
    """The batched normal-equation smoother against numpy.polyfit on each window (an
    independent least-squares solver), with inf (bridge) and NaN (no sample) rays."""
    rng = np.random.default_rng(7)
    for trial in range(60):
        n = int(rng.integers(5, 120))
        th = np.sort(rng.uniform(0, math.pi, n)) if trial % 2 else np.linspace(0, math.pi, n)
        h = 0.05 + 0.01 * np.cos(3 * th) + 1e-3 * rng.standard_normal(n)
        h[rng.random(n) < 0.1] = np.inf
        h[rng.random(n) < 0.05] = np.nan
        ref = h.copy()
        fin = np.isfinite(h)
        for k in np.flatnonzero(fin):
            j = np.arange(max(0, k - 3), min(n, k + 4))
            j = j[fin[j]]
            if j.size >= 4:
                ref[k] = np.polyfit(th[j] - th[k], h[j], 2)[2]
        got = extract.smooth_profile(th, h)
        assert np.array_equal(np.isfinite(got), np.isfinite(ref))
        assert np.array_equal(np.isinf(got), np.isinf(ref))
        assert np.allclose(got[fin], ref[fin], rtol=0, atol=1e-12)


def test_incremental_extraction_after_a_time_matches_the_full_series(tmp_path):
    """The run monitor extracts only the samples after its last one (after_t_plus)."""
    scene = mono_scene()
    plan = sampling.build_plan(scene)
    body = dip_body(plan)
    case, _ = write_case(tmp_path / "c", scene, {0.5: body, 1.0: body, 1.5: body})
    full = extract.extract_case(case)
    part = extract.extract_case(case, after_t_plus=0.5)
    assert list(part.t_plus) == [1.0, 1.5]
    assert np.allclose(part.V_b_plus.values, full.V_b_plus.values[1:])
    none, det = extract.extract_case(case, return_details=True, after_t_plus=1.5)
    assert len(none) == 0 and det["rupture_time_plus"] is None
