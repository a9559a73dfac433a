"""Bridge-volume time series of a DNS case from interFoam's sampled output: bridge.csv
(docs/physics.md §3; thesis 4.2.3, 5.2.2, Fig. 4.3; the method, its keywords and defaults,
measured accuracies and restrictions: docs/dns_postprocessing.md).

Per sampled time: film thickness profiles along the rays (:func:`film_thickness`), the neck on
each particle (:func:`locate_neck`), the liquid cross-section of each slice
(:func:`slice_liquid`) integrated between and beyond the neck planes into V_b, L_p1, L_p2,
the audit against the mesh total (:func:`read_total`) and rupture (a neck thinner than
``rupture_tol`` cells; later rows dropped). Normalised as in docs/physics.md §1 (t+ = t/t_ref,
volumes over R_eff^3, (5.1)-(5.2) for a polydisperse pair). Files are read through
:mod:`wetbridge.dns.foam`; the sampling plan is :mod:`wetbridge.dns.sampling`'s.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from ..contracts import BRIDGE_COLUMNS as COLUMNS  # the bridge.csv contract
from ..scaling import Scales
from ..vtkio import polyline_mesh, write_series
from . import foam, layouts, sampling


class ExtractError(ValueError):
    """Missing or inconsistent sampled data (names the file or quantity)."""


# --------------------------------------------------------------------------- profile maths
def film_thickness(alpha, offsets, level=0.5):
    """Film thickness along one ray from the solid surface (step 1 of the module doc).

    ``alpha``: samples at distances ``offsets`` beyond the surface, NaN where the point was
    not in the mesh. Returns the thickness, ``inf`` (ray inside the bridge) or ``0`` (dry),
    ``nan`` if the ray has no sample.
    """
    a = np.asarray(alpha, dtype=float)
    d = np.asarray(offsets, dtype=float)
    ok = np.flatnonzero(np.isfinite(a))
    if ok.size == 0:
        return math.nan
    j0 = ok[0]
    if a[j0] < level:
        # gas at the wall: dry, unless the next sample is liquid again (a single near-wall
        # sample below 0.5 is an interpolation artefact of the wall cell, not a dry spot)
        if j0 + 1 < a.size and np.isfinite(a[j0 + 1]) and a[j0 + 1] >= level:
            j0 += 1
        else:
            return 0.0
    for j in range(j0 + 1, a.size):
        if not np.isfinite(a[j]):
            return math.inf  # entered a solid (the other sphere): liquid all the way
        if a[j] < level:
            if j + 1 < a.size and not np.isfinite(a[j + 1]):
                return math.inf  # gas only in the last sample before the other solid: wall artefact
            f = (a[j - 1] - level) / (a[j - 1] - a[j])
            return float(d[j - 1] + f * (d[j] - d[j - 1]))
    return math.inf


def profile_noise(theta, h):
    """Grid noise of a thickness profile: robust std of the ray-to-ray differences over the
    film (all rays with a finite film), 1.4826 MAD / sqrt(2); 0 if too few rays. A smooth
    dip or the meniscus at the bridge edge hardly changes this median statistic."""
    far = h[np.isfinite(h)]
    if far.size < 8:
        return 0.0
    d = np.diff(far)
    return float(1.4826 * np.median(np.abs(d - np.median(d))) / math.sqrt(2.0))


def smooth_profile(theta, h, half=3):
    """Local least-squares quadratic of h(theta) over the finite rays within ``half`` rays of
    each ray (Savitzky-Golay-like; exact for a quadratic profile, so no bias at a smooth
    minimum), evaluated at the ray; inf/NaN rays stay as they are and are not used (a ray
    with fewer than 4 finite rays in its window is left as it is).

    Vectorised over the rays: the 3x3 normal equations of every window are assembled from
    masked moments of x = (theta_j - theta_k)/s (s = the median ray spacing, for conditioning)
    and solved in one batch; equal to :func:`numpy.polyfit` per window to round-off
    (tests/test_dns_extract.py)."""
    th = np.asarray(theta, dtype=float)
    h = np.asarray(h, dtype=float)
    out = h.copy()
    n = h.size
    fin = np.isfinite(h)
    if n == 0 or not fin.any():
        return out
    offs = np.arange(-half, half + 1)
    idx = np.arange(n)[:, None] + offs[None, :]
    inb = (idx >= 0) & (idx < n)
    idx_c = np.clip(idx, 0, n - 1)
    m = inb & fin[idx_c]
    steps = np.abs(np.diff(th))
    s = float(np.median(steps)) if steps.size and np.median(steps) > 0 else 1.0
    x = np.where(m, (th[idx_c] - th[:, None]) / s, 0.0)
    y = np.where(m, h[idx_c], 0.0)
    w = m.astype(float)
    P = [w.sum(1)] + [(w * x**p).sum(1) for p in range(1, 5)]
    T = [(w * y).sum(1), (w * x * y).sum(1), (w * x * x * y).sum(1)]
    use = fin & (P[0] >= 4)
    if not use.any():
        return out
    A = np.stack([np.stack([P[i + j][use] for j in range(3)], -1) for i in range(3)], -2)
    b = np.stack([t[use] for t in T], -1)
    out[use] = np.linalg.solve(A, b[..., None])[..., 0, 0]
    return out


def _walk(hs, k0, tol, h_ref):
    """First local minimum of ``hs`` from ray k0 on, accepted once the film has grown again
    by more than ``tol`` and only if it lies below the level h_ref (a dip, not a ripple
    of a uniform film); None if there is none."""
    m, km = math.inf, None
    for k in range(k0, hs.size):
        if not np.isfinite(hs[k]):
            continue
        if hs[k] < m:
            m, km = hs[k], k
        elif hs[k] > m + tol:
            if m < h_ref:
                return km
            m, km = hs[k], k  # a ripple at the film level: restart the search behind it
    return None


def _film_start(h):
    fin = np.flatnonzero(np.isfinite(h))
    if fin.size == 0:
        return None
    # the film starts at the first two consecutive rays that see a finite film (a single
    # finite ray among bridge rays is not the bridge edge)
    pairs = fin[:-1][np.diff(fin) == 1]
    return int(pairs[0] if pairs.size else fin[0])


def locate_neck(theta, h, tol, half=3):
    """Neck of a thickness profile ``h(theta)`` ordered away from the bridge (step 2).

    Returns (k, theta_n, h_n): the ray of the neck and the neck angle/thickness refined
    between rays, or None if no ray sees a finite film.

    * film level h_ref = median of the finite film; ``hs`` = :func:`smooth_profile`;
    * a dip: the first local minimum of ``hs`` going away from the bridge that the film
      leaves again by more than tol/2 and that lies below h_ref - tol/2. Its angle and
      thickness are the vertex of the least-squares parabola through ``hs`` on the
      rays within ``half`` of it (clipped to the neighbouring rays), so that the neck moves
      continuously between rays instead of jumping from ray to ray on a noisy profile;
    * no dip (uniform film, e.g. the initial state): the foot of the bridge meniscus, where
      ``hs`` first comes down to h_ref + tol (interpolated between the rays);
    * in between (a dip tol/2 ... 3 tol/2 below h_ref, just emerging from the noise)
      the neck lies between foot and dip in proportion to the depth, so that the bridge
      volume does not jump when the dip forms.

    The film level and the dip test keep a ripple of a uniform film (stair-stepped walls:
    +-0.1-0.25 dx) far from the bridge from being taken for the neck.
    """
    th = np.asarray(theta, dtype=float)
    h = np.asarray(h, dtype=float)
    k0 = _film_start(h)
    if k0 is None:
        return None
    film = h[k0:][np.isfinite(h[k0:])]
    h_ref = float(np.median(film))
    level = h_ref + tol
    # the foot of the meniscus on the raw profile; the smoothing and the dip search start
    # there (a parabola across the meniscus' kink would overshoot below the film)
    kf = next((k for k in range(k0, h.size) if np.isfinite(h[k]) and h[k] <= level), k0)
    hf = h.copy()
    hf[:kf] = np.nan
    hs = smooth_profile(th, hf, half)
    # the foot: where the meniscus comes down to the film level (interpolated between rays)
    if kf > k0 and np.isfinite(h[kf - 1]) and h[kf - 1] > level:
        f = (h[kf - 1] - level) / (h[kf - 1] - h[kf])
        foot = (float(th[kf - 1] + f * (th[kf] - th[kf - 1])), float(level))
    else:
        foot = (float(th[kf]), float(h[kf]))
    km = _walk(hs, kf, 0.5 * tol, h_ref - 0.5 * tol)
    if km is None:
        return kf, foot[0], foot[1]
    dip = _vertex(th, hs, km, kf, half)
    # a dip just emerging from the grid noise moves the neck continuously from the foot to
    # the dip as its depth below the film level grows from tol/2 to 3 tol/2 (no jump of the
    # bridge volume when the dip becomes significant)
    w = min(max((h_ref - hs[km] - 0.5 * tol) / tol, 0.0), 1.0)
    if w >= 1.0:
        return km, dip[0], dip[1]
    t_n = foot[0] + w * (dip[0] - foot[0])
    h_n = foot[1] + w * (dip[1] - foot[1])
    k = int(np.argmin(np.abs(th - t_n)))
    return k, float(t_n), float(h_n)


def _vertex(th, hs, km, kf, half, iters=8):
    """Minimum of ``hs`` near ray km between rays: the vertex of a least-squares parabola
    with weights (1 - (d/H)^2)^2 that taper to 0 at H = (half + 1) rays from the current
    estimate, iterated from ray km. The tapering makes the vertex a continuous function of
    the profile (a fit over a fixed set of rays jumps when the discrete minimum changes ray);
    the estimate stays within one ray of km."""
    dth = float(np.median(np.diff(th)))
    H = (half + 1) * dth
    j = np.arange(max(kf, km - half - 2), min(hs.size, km + half + 3))
    j = j[np.isfinite(hs[j])]
    tc, best = float(th[km]), (float(th[km]), float(hs[km]))
    if j.size < 3:
        return best
    lo = th[km - 1] if km - 1 >= kf else th[km]
    hi = th[km + 1] if km + 1 < hs.size else th[km]
    for _ in range(iters):
        w = np.clip(1.0 - ((th[j] - tc) / H) ** 2, 0.0, None) ** 2
        if np.count_nonzero(w) < 3:
            break
        c = np.polyfit(th[j] - tc, hs[j], 2, w=np.sqrt(w))
        if not c[0] > 0:
            break
        t_new = min(max(tc - c[1] / (2.0 * c[0]), lo), hi)
        best = (float(t_new), float(np.polyval(c, t_new - tc)))
        if abs(t_new - tc) < 1e-6 * dth:
            break
        tc = t_new
    return best


def find_neck(h, tol, theta=None):
    """Index of the neck ray in a thickness profile ``h`` ordered away from the bridge
    (:func:`locate_neck`; ``theta`` defaults to equally spaced rays). None if no ray sees a
    finite film."""
    h = np.asarray(h, dtype=float)
    if theta is None:
        theta = (np.arange(h.size) + 0.5) * (math.pi / max(h.size, 1))
    r = locate_neck(theta, h, tol)
    return None if r is None else r[0]


def _finite_line(alpha, y):
    """The samples of a line that are in the mesh (alpha finite): (alpha, y) arrays."""
    a = np.asarray(alpha, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = np.isfinite(a)
    return a[ok], y[ok]


def slice_area(alpha, y, r_solid, level=0.5):
    """Liquid cross-section pi sum (y_out^2 - y_in^2) on one slice line (step 3).

    Returns (area, clipped) where ``clipped`` says the line ended in liquid (the liquid
    region may extend beyond the sampled shell).
    """
    a, y = _finite_line(alpha, y)
    if a.size == 0:
        return 0.0, False
    area = 0.0
    wet = a[0] >= level
    y_in = r_solid if wet else None
    for j in range(1, a.size):
        now = a[j] >= level
        if now != wet:
            f = (a[j - 1] - level) / (a[j - 1] - a[j])
            yc = y[j - 1] + f * (y[j] - y[j - 1])
            if wet:
                area += yc * yc - y_in * y_in
            else:
                y_in = yc
            wet = now
    if wet:
        area += y[-1] ** 2 - y_in * y_in
    return math.pi * area, bool(wet)


def slice_liquid(alpha, y, r_in, level=0.5):
    """Liquid cross-section 2 pi int_{r_in} alpha y dy on one slice line (step 3).

    alpha is linear between the samples (integrated exactly with the weight y) and equal to
    the first sample between the wall r_in and that sample; nothing beyond the last sample.
    Equivalently pi (y_eq^2 - r_in^2) with y_eq the volume-equivalent interface radius of the
    line. Returns (area, clipped) where ``clipped`` says the line ended in liquid.
    """
    a, y = _finite_line(alpha, y)
    if a.size == 0:
        return 0.0, False
    yy = np.concatenate([[min(r_in, y[0])], y])
    aa = np.concatenate([[a[0]], a])
    y0, y1, a0, a1 = yy[:-1], yy[1:], aa[:-1], aa[1:]
    area = np.sum((y1 - y0) * (a0 * (2 * y0 + y1) + a1 * (y0 + 2 * y1)) / 3.0)
    return math.pi * float(area), bool(a[-1] >= level)


def film_volume_rays(theta, h, R, k_neck):
    """Film beyond the neck cone as a body of revolution about the centre (cross-check).

    2 pi int_{theta_n}^{pi} sin(theta) ((R + h)^3 - R^3) / 3 dtheta, trapezoidal over the
    rays from the neck ray on (f(pi) = 0). It differs from the slice value L_p (cut by the
    plane through the neck point) by the thin film wedge between the cone and that plane.
    """
    if k_neck is None:
        return math.nan
    th = np.append(theta[k_neck:], math.pi)
    hh = np.append(h[k_neck:], 0.0)
    if not np.all(np.isfinite(hh)):
        return math.nan
    f = 2.0 * math.pi * np.sin(th) * ((R + hh) ** 3 - R**3) / 3.0
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(th)))


def _integrate(x, A, a, b):
    """int_a^b A dx, trapezoidal on the stations, A linear between stations, 0 outside."""
    a, b = max(a, x[0] - 1.0), min(b, x[-1] + 1.0)  # A = 0 beyond the stations
    if b <= a:
        return 0.0
    xs = np.concatenate([[a], x[(x > a) & (x < b)], [b]])
    As = np.interp(xs, x, A, left=0.0, right=0.0)
    return float(np.sum(0.5 * (As[1:] + As[:-1]) * np.diff(xs)))


# --------------------------------------------------------------------------- file reading
def _read_raw(path: Path) -> np.ndarray:
    try:
        return foam.read_raw_set(path)
    except foam.FoamFormatError as exc:
        raise ExtractError(str(exc)) from None


def read_total(case_dir) -> pd.Series:
    """Mesh liquid volume (volIntegrate of alpha) by solver time; all restart folders."""
    root = Path(case_dir) / "postProcessing" / sampling.TOTAL_NAME
    # a resumed run writes a new <startTime>/ folder (or volFieldValue_<startTime>.dat next
    # to an existing file): files are read in the order written and each one supersedes the
    # rows of the earlier ones from its first time on (the later start wins where they
    # overlap, also when the same time is printed with other last digits)
    files = [(st, f.stat().st_mtime, f.name, f) for st, d in foam.time_dirs(root)
             for f in d.glob("volFieldValue*.dat")]
    rows = {}
    for _, _, _, f in sorted(files, key=lambda x: x[:3]):
        new = foam.dat_rows(f)
        if not new:
            continue
        first = min(new)
        tol = _same_time_tol(list(new) + list(rows))
        rows = {t: v for t, v in rows.items() if t < first - tol}
        rows.update(new)
    return pd.Series(rows, dtype=float).sort_index()


def wedge_angle_deg(case_dir, case: dict) -> float:
    """Wedge angle: case.json (``wedge_deg``) or measured from the mesh points."""
    for key in ("wedge_deg", "wedge_angle_deg", "wedge_angle"):
        if case.get(key) is not None:
            return float(case[key])
    mesh = Path(case_dir) / "constant" / "polyMesh"
    try:
        pts = foam.read_points(mesh)
    except (OSError, ValueError):  # none, binary, unreadable
        pts = None
    if pts is None:
        raise ExtractError(f"{case_dir}: no wedge_angle_deg in case.json and no readable {mesh}/points")
    y, z = pts[:, 1], pts[:, 2]
    sel = np.hypot(y, z) > 1e-3 * np.max(np.hypot(y, z))
    half = np.max(np.abs(np.arctan2(z[sel], np.abs(y[sel]))))
    lo = np.min(np.arctan2(z[sel], np.abs(y[sel])))
    hi = np.max(np.arctan2(z[sel], np.abs(y[sel])))
    ang = math.degrees(hi - lo) if lo < 0 < hi else math.degrees(half)
    if not 0 < ang < 90:
        raise ExtractError(f"{mesh}/points: measured wedge angle {ang} deg not in (0, 90)")
    return ang


def _load_case(case_dir: Path):
    f = case_dir / "case.json"
    if not f.exists():
        raise ExtractError(f"{f}: missing (written by the case renderer)")
    case = json.loads(f.read_text())
    scene = case.get("scene", case)
    opts = None
    cd = case_dir / "system" / "controlDict"
    if cd.exists():
        opts = sampling.plan_from_controldict(cd.read_text())
    if opts is None:
        opts = dict(scene.get("sampling") or case.get("sampling") or {})
    scene = {k: v for k, v in scene.items() if k != "sampling"}
    # the solver's length and time units as the case renderer wrote them (case.json "solver"),
    # over anything derived here
    solver = case.get("solver") or {}
    for key in ("length", "t_ref"):
        v = solver.get(key)
        if v is not None:
            v = float(v)
            if not (math.isfinite(v) and v > 0):
                raise ExtractError(f"{f}: solver.{key} = {v} must be a finite number > 0")
            scene[key] = v
    return case, scene, opts


def mesh_wall_radius(case_dir: Path, plan: sampling.Plan, scene: dict):
    """Solid radius at the slice stations from the case's own mesh walls on a body-fitted mesh
    (:func:`wetbridge.dns.sampling.wall_radius`); None (the exact spheres) for the Cartesian
    mesh, whose cut radius removes exactly the sphere volume, or without a readable ASCII mesh
    (synthetic cases)."""
    if not layouts.of(scene).faceted_walls:
        return None
    poly = Path(case_dir) / "constant" / "polyMesh"
    if not (poly / "faces").is_file():
        return None
    key = (str(poly.resolve()), (poly / "faces").stat().st_mtime_ns, (poly / "points").stat().st_mtime_ns,
           len(plan.x_stations), float(plan.x_stations[0]), float(plan.x_stations[-1]))
    if key in _WALL_CACHE:  # the run monitor extracts every few seconds; the mesh is static
        return _WALL_CACHE[key]
    try:
        walls = foam.patch_points_xr(case_dir, [f"sphere{num}" for num, *_ in plan.spheres])
    except (ValueError, IndexError) as exc:
        raise ExtractError(f"{poly}: cannot read the sphere walls ({exc})") from None
    if not walls:
        return None
    L = plan.geometry["length"]
    r = sampling.wall_radius(plan.x_stations, plan.geometry, {k: v / L for k, v in walls.items()})
    _WALL_CACHE.clear()
    _WALL_CACHE[key] = r
    return r


_WALL_CACHE: dict = {}


def _scales(scene: dict) -> Scales:
    """Scales in scene units (R2 = 1 as written in case.json; sigma = mu_l = 1)."""
    return Scales(R1=float(scene["R1"]), R2=float(scene["R2"]))


def _match(plan_pts, data, ds, label):
    """Map output rows to plan point numbers (nearest plan point, within 5% of spacing)."""
    tree = cKDTree(plan_pts[:, :2])
    dist, idx = tree.query(data[:, :2])
    bad = dist > 0.05 * ds
    if np.any(bad):
        raise ExtractError(f"{label}: {int(bad.sum())} sampled points are not in the sampling plan "
                           f"(controlDict and case.json disagree?)")
    return idx


# --------------------------------------------------------------------------- one sample
def analyse_sample(plan: sampling.Plan, sets: dict, neck_tol=0.25, level=0.5, r_wall=None, neck_len=0.0) -> dict:
    """Profiles, necks and volumes of one sampled time (solver units).

    ``sets``: set name -> alpha array aligned with ``plan.sets[name]`` (NaN = not sampled).
    ``neck_len`` > 0: the neck tolerance as this length instead of ``neck_tol`` cells.
    ``r_wall``: the solid radius at each slice station (the mesh's faceted wall,
    :func:`wetbridge.dns.sampling.wall_radius`); default the exact spheres
    (:func:`wetbridge.dns.sampling.solid_radius`).
    Returns thickness profiles, neck angles/thicknesses/planes and V_b, L_p1, L_p2 (liquid
    content of the slices, :func:`slice_liquid`) and ``V_b_iso`` (the same bridge from the
    alpha = 0.5 crossings, :func:`slice_area`; a diagnostic).
    """
    g = plan.geometry
    nr, no = plan.theta.size, plan.ray_offsets.size
    out = {"profiles": {}}
    for num, c, R, sgn in plan.spheres:
        al = np.full((nr, no), np.nan)
        ij = plan.index[f"rays{num}"]
        al[ij[:, 0], ij[:, 1]] = sets[f"rays{num}"]
        h = np.array([film_thickness(al[k], plan.ray_offsets, level) for k in range(nr)])
        out["profiles"][num] = h
        tol = max(neck_len or neck_tol * g["dx"], 5.0 * profile_noise(plan.theta, h))
        out[f"neck_tol{num}"] = tol
        nk = locate_neck(plan.theta, h, tol)
        if nk is None:
            k, th, th_fit, hn, xn = None, math.nan, math.nan, math.nan, math.nan
        else:
            k, th_fit, h_fit = nk
            th = float(plan.theta[k])  # reported: the neck ray; the plane: the refined neck
            xn = c + sgn * (R + h_fit) * math.cos(th_fit)
            # reported thickness (rupture test): not above the raw film on the neck ray and
            # its neighbours (the smoothed parabola would lift a sharp or dry neck)
            near = h[max(k - 1, 0):k + 2]
            near = near[np.isfinite(near)]
            hn = min(h_fit, float(near.min())) if near.size else h_fit
        out[f"neck{num}_angle"] = th
        out[f"neck{num}_fit_angle"] = th_fit
        out[f"h_neck{num}"] = hn
        # thinnest film beyond the neck: a film that breaks up away from the neck (under-resolved
        # films, Fig. 4.19) ends the model's validity just as a neck rupture does (docs/physics.md §3)
        beyond = h[k + 1:] if k is not None else h
        beyond = beyond[np.isfinite(beyond)]
        out[f"h_film_min{num}"] = float(beyond.min()) if beyond.size else math.nan
        out[f"x_neck{num}"] = xn
        out[f"L_rays{num}"] = film_volume_rays(plan.theta, h, R, k)
    xs = plan.x_stations
    ij = plan.index["slices"]
    pts = plan.sets["slices"]
    a_all = sets["slices"]
    A = np.zeros(xs.size)
    A_iso = np.zeros(xs.size)
    clipped = 0
    r_solid = sampling.solid_radius(xs, g) if r_wall is None else np.asarray(r_wall, dtype=float)
    order = np.lexsort((ij[:, 1], ij[:, 0]))
    bounds = np.searchsorted(ij[order, 0], np.arange(xs.size + 1))
    for k in range(xs.size):
        sel = order[bounds[k]:bounds[k + 1]]
        A[k], cl = slice_liquid(a_all[sel], pts[sel, 1], r_solid[k], level)
        A_iso[k] = slice_area(a_all[sel], pts[sel, 1], r_solid[k], level)[0]
        clipped += cl
    out["slice_area"] = A
    out["slice_area_iso"] = A_iso
    out["slice_r_solid"] = r_solid
    out["clipped_slices"] = clipped
    out.update(_bridge_parts(out, g, xs, A))
    out["V_b_iso"] = _bridge_parts(out, g, xs, A_iso)["V_b"]
    return out


def interface_curve(plan: sampling.Plan, r: dict):
    """The alpha = 0.5 interface of one sample (:func:`analyse_sample` output ``r``) in the meridian
    plane, from the far pole of particle 1 through the bridge to the far pole of particle 2:
    (points (n, 2) as (x, y) in solver units, region (n,) = 1 film of particle 1, 0 bridge,
    2 film of particle 2, film thickness h (n,), NaN in the bridge).

    Films: the ray crossings beyond each neck, (c + sgn (R + h) cos theta, (R + h) sin theta);
    dry rays (h = 0) have no interface. Bridge: on each slice between the neck planes (from the
    mid-plane x = 0 on a symmetric half domain) the interface radius sqrt(A_iso/pi + r_solid^2)
    of the alpha = 0.5 cross-section A_iso (:func:`slice_area`)."""
    g = plan.geometry
    xs_, ys_, reg_, h_ = [], [], [], []
    spheres = {num: (c, R, sgn) for num, c, R, sgn in plan.spheres}

    def film(num, ascending):
        c, R, sgn = spheres[num]
        h = np.asarray(r["profiles"][num], dtype=float)
        th = plan.theta
        ok = np.isfinite(h) & (h > 0)
        th_n = r.get(f"neck{num}_fit_angle", math.nan)
        if np.isfinite(th_n):
            ok &= th >= th_n
        k = np.flatnonzero(ok)
        k = k if ascending else k[::-1]
        rad = R + h[k]
        xs_.append(c + sgn * rad * np.cos(th[k]))
        ys_.append(rad * np.sin(th[k]))
        reg_.append(np.full(k.size, num))
        h_.append(h[k])

    if 1 in spheres:
        film(1, ascending=False)
    lo = r.get("x_neck1", math.nan) if 1 in spheres else (0.0 if g["symmetric"] else math.nan)
    hi = r.get("x_neck2", math.nan)
    if np.isfinite(lo) and np.isfinite(hi):
        xs = plan.x_stations
        A = np.asarray(r["slice_area_iso"], dtype=float)
        k = np.flatnonzero((xs >= lo) & (xs <= hi) & (A > 0))
        xs_.append(xs[k])
        ys_.append(np.sqrt(A[k] / math.pi + np.asarray(r["slice_r_solid"], dtype=float)[k] ** 2))
        reg_.append(np.zeros(k.size, dtype=int))
        h_.append(np.full(k.size, math.nan))
    if 2 in spheres:
        film(2, ascending=True)
    pts = np.column_stack([np.concatenate(xs_), np.concatenate(ys_)])
    return pts, np.concatenate(reg_).astype(np.int64), np.concatenate(h_)


def write_interface_series(outdir, curves, length: float = 1.0) -> Path:
    """``outdir/interface.pvd`` + ``outdir/interface/interface_NNNN.vtu``: the interface of each
    sample (``curves``: list of (t+, :func:`interface_curve` result)) as a line in the meridian
    plane z = 0 of the case (axis x, radius y; lengths over ``length``, i.e. R2), so that it
    overlays the wedge of ``<case>.foam`` in ParaView. Point data ``region`` (1 film of particle 1,
    0 bridge, 2 film of particle 2), ``h_plus`` (film thickness over R2, NaN in the bridge),
    ``r_plus`` (distance from the axis); the times t+ are in the collection."""
    def frames():
        for t, (pts, region, h) in curves:
            p = pts / length
            yield t, polyline_mesh(p, {"region": region, "h_plus": h / length, "r_plus": p[:, 1]})

    return write_series(outdir, "interface", frames())


def _bridge_parts(out: dict, g: dict, xs, A) -> dict:
    """V_b, L_p1, L_p2 of the cross-sections A at the stations xs, cut at the neck planes
    of ``out`` (single sphere: all is L_p2; symmetric half: V_b doubled, L_p1 = L_p2), with
    the particle-1 entries a single or symmetric scene fills in."""
    out = dict(out)
    if g["single"]:  # verification case: sphere 2 alone, all liquid is its film
        out.update(V_b=math.nan, L_p1=math.nan, L_p2=_integrate(xs, A, -math.inf, math.inf),
                   neck1_angle=math.nan, h_neck1=math.nan, x_neck1=math.nan, L_rays1=math.nan)
    elif g["symmetric"]:
        out["L_rays1"], out["x_neck1"] = out["L_rays2"], -out["x_neck2"]
        xs_i = np.concatenate([[0.0], xs])
        A_i = np.concatenate([[A[0]], A])
        out["neck1_angle"], out["h_neck1"] = out["neck2_angle"], out["h_neck2"]
        out["neck1_fit_angle"] = out["neck2_fit_angle"]
        xn2 = out["x_neck2"]
        if math.isnan(xn2):
            vb, l2 = math.nan, math.nan
        else:
            vb = 2.0 * _integrate(xs_i, A_i, 0.0, xn2)
            l2 = _integrate(xs_i, A_i, xn2, math.inf)
        out.update(V_b=vb, L_p1=l2, L_p2=l2)
    else:
        lo, hi = -math.inf, math.inf
        xn1, xn2 = out["x_neck1"], out["x_neck2"]
        if math.isnan(xn1) or math.isnan(xn2):
            out.update(V_b=math.nan, L_p1=math.nan, L_p2=math.nan)
        else:
            out.update(V_b=_integrate(xs, A, xn1, xn2), L_p1=_integrate(xs, A, lo, xn1),
                       L_p2=_integrate(xs, A, xn2, hi))
    return {k: out[k] for k in ("V_b", "L_p1", "L_p2", "neck1_angle", "h_neck1", "x_neck1", "L_rays1",
                                "neck1_fit_angle") if k in out}


_ROWS_CACHE: dict = {}


def _rows(f: Path) -> int:
    """Data rows of a raw set file (newline count; 0 if missing). Cached by (path, size,
    mtime): the run monitor asks again every few seconds while the solver writes new times."""
    try:
        st = f.stat()
    except FileNotFoundError:
        return 0
    key = (str(f), st.st_size, st.st_mtime_ns)
    n = _ROWS_CACHE.get(key)
    if n is None:
        try:
            b = f.read_bytes()
        except FileNotFoundError:
            return 0
        n = b.count(b"\n") + (1 if b and not b.endswith(b"\n") else 0)
        if len(_ROWS_CACHE) > 200000:
            _ROWS_CACHE.clear()
        _ROWS_CACHE[key] = n
    return n


def complete_times(case_dir: Path, plan: sampling.Plan):
    """(complete, incomplete) sampled times: a time is complete when every set file has the
    row count that most times have (the mesh is static, so all times sample the same points);
    a run still writing, or killed while writing, leaves an incomplete last time."""
    root = case_dir / "postProcessing" / sampling.SET_NAME
    times = foam.time_dirs(root)
    if not times:
        raise ExtractError(f"{root}: no sampled times (did the run include sampling.function_objects?)")
    counts = {name: [_rows(d / f"{name}_{sampling.FIELD}.xy") for _, d in times] for name in plan.sets}
    mode = {}
    for name, c in counts.items():
        vals, n = np.unique(np.asarray(c), return_counts=True)
        mode[name] = int(vals[np.argmax(n)])
    ok = [all(counts[name][k] == mode[name] and mode[name] > 0 for name in plan.sets)
          for k in range(len(times))]
    good = _merge_restarts([tp for tp, g in zip(times, ok) if g])
    return good, [tp[0] for tp, g in zip(times, ok) if not g]


def _same_time_tol(times) -> float:
    """Two solver times closer than 1e-3 of the typical sample spacing are the same time."""
    t = np.asarray(sorted(times), dtype=float)
    gaps = np.diff(t)
    gaps = gaps[gaps > 0]
    if gaps.size == 0:
        return 1e-9 * max(1e-300, float(np.max(np.abs(t))) if t.size else 1.0)
    return 1e-3 * float(np.median(gaps))


def _merge_restarts(times):
    """One folder per sampled time: a resumed run may write a time again under a name that
    differs in the last digits; the folder written later (the resumed run) wins."""
    if len(times) < 2:
        return list(times)
    tol = _same_time_tol([t for t, _ in times])
    out = []
    for t, d in times:
        if out and t - out[-1][0] <= tol:
            if d.stat().st_mtime >= out[-1][1].stat().st_mtime:
                out[-1] = (t, d)
            continue
        out.append((t, d))
    return out


def read_sets(case_dir: Path, plan: sampling.Plan, times=None):
    """Yield (solver time, {set: alpha aligned with the plan}) for every complete sampled time."""
    if times is None:
        times, _ = complete_times(case_dir, plan)
    L, fy = sampling.write_transform(plan.geometry)
    to_plan = np.array([1.0 / L, 1.0 / (L * fy), 1.0, 1.0])
    cache = {}
    for t, d in times:
        sets = {}
        for name, pts in plan.sets.items():
            f = d / f"{name}_{sampling.FIELD}.xy"
            a = np.full(len(pts), np.nan)
            data = _read_raw(f) * to_plan
            if len(data):
                key = (name, len(data), float(data[0, 0]), float(data[-1, 1]))
                if key not in cache:
                    cache[key] = _match(pts, data, plan.ds, str(f))
                a[cache[key]] = data[:, 3]
            sets[name] = a
        yield t, sets


# --------------------------------------------------------------------------- public API
def extract_case(case_dir, neck_tol=0.25, rupture_tol=0.5, return_details=False, after_t_plus=None,
                 interfaces=None, neck_tol_h=0.0):
    """Time series of one DNS case (columns :data:`COLUMNS`), truncated after rupture.

    ``neck_tol`` and ``rupture_tol`` are in cells (dx = dx_over_h * min(h1, h2) unless
    case.json gives ``dx``); ``neck_tol_h`` > 0 (the scene key of that name, passed by the
    dns_extract rule) makes the neck tolerance neck_tol_h * min(h1, h2), one length at every
    mesh, instead of ``neck_tol`` cells. With ``return_details`` also returns a dict with the
    rupture time, the particle that ruptured, slice clipping counts, the untruncated frame and
    ``diagnostics`` (per sample: the films beyond the neck cones from the ray profiles,
    :func:`film_volume_rays`, the neck planes x_neck1/2 and the clipped slices) and the
    solver times skipped as incomplete (``incomplete_times``, e.g. a run still writing).
    Safe to call on a running case. ``after_t_plus``: only the sampled times after this t+
    (the run monitor's incremental checks; the rupture time is then the first thin neck
    among those). ``interfaces``: a list that receives (t+, :func:`interface_curve`) per sample.
    """
    case_dir = Path(case_dir)
    case, scene, opts = _load_case(case_dir)
    plan = sampling.build_plan(scene, **opts)
    sc = _scales(scene)
    vol, length = sc.volume, sc.length
    t_ref = sampling.solver_t_ref(scene)
    g = plan.geometry
    wedge = wedge_angle_deg(case_dir, {**scene, **case})
    # mesh wedge (flat faces at +-w/2 through the vertex radii) -> body of revolution
    factor = 2.0 * math.pi / math.sin(math.radians(wedge)) * (2.0 if g["symmetric"] else 1.0)
    factor /= g["length"] ** 3
    total = read_total(case_dir)
    times, skipped = complete_times(case_dir, plan)
    if after_t_plus is not None:
        times = [(t, d) for t, d in times if t / t_ref > after_t_plus + 1e-9 * max(1.0, abs(after_t_plus))]
        if not times:
            frame = pd.DataFrame(columns=COLUMNS)
            return (frame, {"rupture_time_plus": None, "ruptured_particle": None, "clipped_slices": [],
                            "full": frame, "diagnostics": pd.DataFrame(), "wedge_angle_deg": wedge,
                            "incomplete_times": skipped}) if return_details else frame
    # same-time tolerance relative to the sample spacing (SI solver times are ~1e-6 s)
    t_tol = _same_time_tol([t for t, _ in times] + list(total.index.values))
    r_wall = mesh_wall_radius(case_dir, plan, scene)
    neck_len = neck_tol_h * min(g["h1"], g["h2"])
    rows, diag = [], []
    for t, sets in read_sets(case_dir, plan, times):
        r = analyse_sample(plan, sets, neck_tol=neck_tol, r_wall=r_wall, neck_len=neck_len)
        if interfaces is not None:
            interfaces.append((t / t_ref, interface_curve(plan, r)))
        tot = math.nan
        if len(total):
            near = total.index[np.argmin(np.abs(total.index.values - t))]
            if abs(near - t) <= t_tol:
                tot = total[near] * factor
        rows.append({
            "t_plus": t / t_ref, "V_b_plus": r["V_b"] / vol, "L_p1_plus": r["L_p1"] / vol,
            "L_p2_plus": r["L_p2"] / vol, "liquid_total_plus": tot / vol,
            "neck1_angle_deg": math.degrees(r["neck1_angle"]),
            "neck2_angle_deg": math.degrees(r["neck2_angle"]),
            "h_neck1_plus": r["h_neck1"] / length, "h_neck2_plus": r["h_neck2"] / length,
        })
        diag.append({"t_plus": t / t_ref, "V_b_iso_plus": r["V_b_iso"] / vol,
                     "L_p1_rays_plus": r["L_rays1"] / vol,
                     "L_p2_rays_plus": r["L_rays2"] / vol, "x_neck1": r["x_neck1"],
                     "x_neck2": r["x_neck2"], "clipped_slices": r["clipped_slices"],
                     "h_film_min1_plus": r.get("h_film_min1", math.nan) / length,
                     "h_film_min2_plus": r.get("h_film_min2", math.nan) / length})
    full = pd.DataFrame(rows, columns=COLUMNS)
    diagnostics = pd.DataFrame(diag)
    # half a wall-normal cell of each particle's film band (dx without the neck refinement)
    thr1, thr2 = (rupture_tol * g.get(f"dx_wall{i}", g["dx"]) / length for i in (1, 2))
    thin1 = (full["h_neck1_plus"] < thr1) | (diagnostics["h_film_min1_plus"] < thr1)
    thin2 = (full["h_neck2_plus"] < thr2) | (diagnostics["h_film_min2_plus"] < thr2)
    broken = thin1 | thin2
    t_rup, which = None, None
    if broken.any():
        k = int(np.flatnonzero(broken.values)[0])
        t_rup = float(full["t_plus"].iloc[k])
        which = 1 if thin1.iloc[k] else 2
        frame = full.iloc[: k + 1].reset_index(drop=True)
    else:
        frame = full
    if return_details:
        return frame, {"rupture_time_plus": t_rup, "ruptured_particle": which,
                       "clipped_slices": diagnostics["clipped_slices"].tolist(), "full": full,
                       "diagnostics": diagnostics, "wedge_angle_deg": wedge,
                       "incomplete_times": skipped}
    return frame


def conservation_error(frame: pd.DataFrame) -> float | None:
    """max |V_b + L_p1 + L_p2 - total| / total over the rows with a total (None if none)."""
    tot = frame["liquid_total_plus"]
    # NaN parts (no bridge in the single-sphere scene, no neck found) count as 0: the audit
    # then shows what is missing
    s = frame[["V_b_plus", "L_p1_plus", "L_p2_plus"]].sum(axis=1, min_count=1)
    ok = np.isfinite(tot) & np.isfinite(s) & (tot > 0)
    if not ok.any():
        return None
    return float(np.max(np.abs(s[ok] - tot[ok]) / tot[ok]))
