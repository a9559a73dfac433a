"""Independent Young-Laplace solver for a pendular bridge between two equal spheres
(docs/physics.md §7; thesis 6.2.3-6.2.4 and App. D, where Mikami's fit 6.14/D.8 and Lian's rupture
distance 6.13/D.9 come from numerical solutions of this equation).

Geometry and units
------------------
Lengths over the sphere radius R, volumes over R^3, pressure over sigma/R, force over
sigma R. Spheres centred at x = -(1 + D/2) and x = +(1 + D/2) (D = full surface-to-surface
gap), the bridge is symmetric about x = 0. The meridian y(x) of the liquid surface, tangent
angle psi (dy/dx = tan psi), obeys the axisymmetric Young-Laplace equation

    Delta p = p_liquid - p_gas = H        (dimensionless, H = Delta p R / sigma)
    dpsi/ds = cos(psi)/y - H,   dx/ds = cos psi,   dy/ds = sin psi     (arc length s)

whose first integral (axial force balance on a slice) is

    k = y cos(psi) - H y^2 / 2 = const,      F = 2 pi k               (attractive positive)

i.e. the gorge (neck) force ``F = 2 pi r_n sigma + pi r_n^2 (-Delta p)`` equals the force at
the contact line. At the neck (x = 0, psi = 0, y = r_n) this gives k = r_n - H r_n^2/2; on
the sphere at filling angle beta (contact point (1 + D/2 - cos beta, sin beta)) the contact
angle theta requires psi = pi/2 - beta - theta, i.e. cos psi = sin(beta + theta).

Solution method
---------------
A profile is fixed by the neck radius r_n and the filling angle beta: equating the first
integral at the neck and at the contact gives the pressure explicitly,
H = 2 (sin(beta) sin(beta + theta) - r_n)/(sin^2(beta) - r_n^2); the half-length
x_c(r_n, beta) and the volume integral follow by Gauss-Legendre quadrature of
dx/dy = c/sqrt(1 - c^2), c = cos psi = k/y + H y/2, with y = r_n + (y_c - r_n) u^2 (removes
the inverse-square-root singularity at the neck). Then

    D = 2 (x_c - (1 - cos beta)),   V = 2 (pi int_0^{x_c} y^2 dx - V_cap(beta)),
    V_cap = pi (1 - cos beta)^2 (2 + cos beta) / 3.

For a given volume V: for each r_n the filling angle with V(r_n, beta) = V is found by
bracketing (V increases with beta at fixed neck), which gives the family D(r_n). The stable
branch is the large-neck side; the rupture distance is the fold, the maximum of D(r_n)
(:func:`young_laplace_rupture_distance`); the force at a gap D <= D_rup solves D(r_n) = D on
the stable branch. Only bridges with a neck (beta + theta < pi/2, concave or unduloid
meniscus between neck and contact) are covered; barrel-shaped bridges are not.
The tests check the solver against the exact catenoid (H = 0), the small-volume limit
F -> 2 pi sigma R cos(theta) and an independent arc-length ODE integration of the profile.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from .schema_defaults import stage_defaults

_U, _W = np.polynomial.legendre.leggauss(128)
_U = 0.5 * (_U + 1.0)
_W = 0.5 * _W
_BETA_MAX = 1.45  # largest filling angle searched (rad); V+ <= 0.3 stays far below it


class YoungLaplaceError(ValueError):
    """Invalid input or no bridge solution (names the quantity and the allowed range)."""


@dataclass
class BridgeSolution:
    """One Young-Laplace bridge (dimensionless: R = sigma = 1)."""

    volume: float
    gap: float
    contact_angle: float
    neck_radius: float
    pressure: float  #: H = Delta p R / sigma (negative: suction)
    filling_angle: float  #: beta (rad)
    force: float  #: F / (sigma R), attractive positive
    x: np.ndarray = field(repr=False, default=None)  #: meridian from the neck (x = 0) to the contact
    y: np.ndarray = field(repr=False, default=None)


def _bmax(theta):
    return min(_BETA_MAX, 0.5 * math.pi - theta - 1e-9)


def _profile(r, beta, theta, with_curve=False):
    """(H, D, V, F[, x, y]) of the bridge with neck radius r and filling angle beta, or None.

    The first integral at the neck and at the contact fixes the pressure explicitly:
    H = 2 (sin(beta) sin(beta + theta) - r) / (sin^2(beta) - r^2). None if the profile has
    another vertical/horizontal turning point between neck and contact (c = cos psi reaching
    +-1), i.e. is not a single neck-to-contact arc.
    """
    yc = math.sin(beta)
    if not (0.0 < r < yc):
        return None
    H = 2.0 * (yc * math.sin(beta + theta) - r) / (yc * yc - r * r)
    k = r - 0.5 * H * r * r
    y = r + (yc - r) * _U * _U
    dy = 2.0 * (yc - r) * _U
    c = k / y + 0.5 * H * y
    s2 = 1.0 - c * c
    if np.any(s2 <= 0.0):
        return None
    g = c / np.sqrt(s2) * dy
    xc = float(np.dot(_W, g))
    Q = float(np.dot(_W, g * y * y))
    cb = math.cos(beta)
    D = 2.0 * (xc - (1.0 - cb))
    V = 2.0 * (math.pi * Q - math.pi * (1.0 - cb) ** 2 * (2.0 + cb) / 3.0)
    out = (H, D, V, 2.0 * math.pi * k)
    if with_curve:
        out = out + _curve(r, H, k, yc)
    return out


def _curve(r, H, k, yc, n=200):
    """Meridian samples x(y) from the neck to the contact (cumulative Gauss-Legendre)."""
    ue = np.linspace(0.0, 1.0, n)
    xs = np.zeros(n)
    for i in range(1, n):
        a, b = ue[i - 1], ue[i]
        uu = a + (b - a) * _U
        y = r + (yc - r) * uu * uu
        c = k / y + 0.5 * H * y
        xs[i] = xs[i - 1] + (b - a) * np.dot(_W, c / np.sqrt(np.maximum(1 - c * c, 1e-300)) * 2 * (yc - r) * uu)
    return xs, r + (yc - r) * ue**2


def _beta_for_volume(r, V, theta):
    """Filling angle beta with V(r, beta) = V (V increases with beta at fixed neck), or None."""
    bmax = _bmax(theta)
    if r >= math.sin(bmax):
        return None

    def f(b):
        p = _profile(r, b, theta)
        return None if p is None else p[2] - V

    hi = bmax
    fhi = f(hi)
    lo = math.asin(r) * (1 + 1e-12) + 1e-14
    if fhi is None:  # largest valid beta below bmax
        a = lo
        for _ in range(60):
            m = 0.5 * (a + hi)
            if f(m) is None:
                hi = m
            else:
                a = m
        hi = a
        fhi = f(hi)
        if fhi is None:
            return None
    if fhi < 0:
        return None
    flo = f(lo)
    if flo is None or flo > 0:
        # approach the neck geometrically until a valid profile with too little volume
        b0, span = math.asin(r), hi - math.asin(r)
        for j in range(1, 80):
            b = b0 + span * 2.0**-j
            fb = f(b)
            if fb is not None and fb < 0:
                lo = b
                break
        else:
            return None
    return brentq(lambda b: f(b), lo, hi, xtol=1e-15, rtol=1e-14, maxiter=200)


def _D_of_neck(r, V, theta):
    b = _beta_for_volume(r, V, theta)
    if b is None:
        return None
    p = _profile(r, b, theta)
    return None if p is None else (p[1], b, p)


def _check(volume, radius, contact_angle):
    if not (np.isfinite(volume) and volume > 0):
        raise YoungLaplaceError(f"bridge volume must be > 0, got {volume}")
    if not (np.isfinite(radius) and radius > 0):
        raise YoungLaplaceError(f"sphere radius must be > 0, got {radius}")
    if not (0.0 <= contact_angle <= math.radians(80.0)):
        raise YoungLaplaceError(f"contact angle must be in [0, 80 deg] (radians), got {contact_angle}")
    vp = volume / radius**3
    if not (1e-9 <= vp <= 0.3):
        raise YoungLaplaceError(f"dimensionless bridge volume V/R^3 must be in [1e-9, 0.3], got {vp}")
    return vp


def _neck_at_contact(V, theta):
    """Neck radius of the bridge between touching spheres (D = 0), largest neck of the family."""
    lo = 1e-7
    hi = min(0.999 * math.sin(_bmax(theta)), 0.95)

    def f(r):
        d = _D_of_neck(r, V, theta)
        return -1.0 if d is None else d[0]

    if f(hi) > 0:
        raise YoungLaplaceError(f"no touching-sphere bridge found for V+={V}, theta={theta}")
    # start from the small-bridge estimate V ~ pi beta^4 / 2 and walk down until D > 0
    r = min(hi, 0.9 * (2 * V / math.pi) ** 0.25)
    while f(r) <= 0:
        hi = r
        r *= 0.7
        if r < lo:
            raise YoungLaplaceError(f"no touching-sphere bridge found for V+={V}, theta={theta}")
    return brentq(f, r, hi, xtol=1e-15, rtol=1e-13)


def _fold(V, theta):
    """(D_rup, r_n at rupture, r_n at contact) for volume V."""
    r0 = _neck_at_contact(V, theta)

    def negD(r):
        d = _D_of_neck(r, V, theta)
        return 1.0 if d is None else -d[0]

    # bracket the maximum of D(r) on (0, r0): D(r0) = 0, D > 0 just below r0
    rs = r0 * np.geomspace(1e-3, 1.0, 25)[:-1]
    vals = np.array([negD(r) for r in rs])
    i = int(np.argmin(vals))
    a = rs[max(i - 1, 0)] if i > 0 else rs[0] * 0.5
    b = rs[i + 1] if i + 1 < len(rs) else r0
    res = minimize_scalar(negD, bounds=(a, b), method="bounded", options={"xatol": 1e-10 * r0})
    return -res.fun, res.x, r0


def bridge_solution(volume, gap, contact_angle=0.0, curve=False):
    """Stable Young-Laplace bridge of dimensionless volume V+ and gap D+ (R = sigma = 1).

    Raises :class:`YoungLaplaceError` if ``gap`` exceeds the rupture distance.
    """
    V = _check(volume, 1.0, contact_angle)
    if not (np.isfinite(gap) and gap >= 0):
        raise YoungLaplaceError(f"gap D/R must be >= 0, got {gap}")
    theta = float(contact_angle)
    if gap == 0.0:
        r = _neck_at_contact(V, theta)
    else:
        Drup, rstar, r0 = _fold(V, theta)
        if gap > Drup:
            raise YoungLaplaceError(f"gap D/R={gap} beyond the rupture distance {Drup:.6g} for V+={V}")
        f = lambda rr: _D_of_neck(rr, V, theta)[0] - gap
        r = rstar if gap == Drup else brentq(f, rstar, r0, xtol=1e-15, rtol=1e-13)
    b = _beta_for_volume(r, V, theta)
    p = _profile(r, b, theta, with_curve=curve)
    sol = BridgeSolution(volume=V, gap=float(gap), contact_angle=theta, neck_radius=r, pressure=p[0], filling_angle=b, force=p[3])
    if curve:
        sol.x, sol.y = p[4], p[5]
    return sol


def _force_one(volume, gap, radius, surface_tension, contact_angle):
    V = _check(volume, radius, contact_angle)
    Dp = max(gap, 0.0) / radius
    try:
        sol = bridge_solution(V, Dp, contact_angle)
    except YoungLaplaceError:
        if Dp > 0 and Dp > _fold(V, contact_angle)[0]:
            return math.nan
        raise
    return sol.force * surface_tension * radius


def young_laplace_force(volume, gap, radius=1.0, surface_tension=1.0, contact_angle=0.0):
    """Capillary force of a pendular bridge between two equal spheres (attractive positive).

    Exact (numerical) Young-Laplace solution on the stable branch for bridge ``volume`` and
    full surface gap ``gap`` (``gap <= 0``: touching), sphere ``radius``, ``surface_tension``,
    ``contact_angle`` in rad. Returns ``F = 2 pi sigma r_n + pi r_n^2 (-Delta p)`` (gorge
    method, = force at the contact line), NaN beyond the rupture distance. Vectorised.
    """
    f = np.vectorize(_force_one, otypes=[float])
    out = f(volume, gap, radius, surface_tension, contact_angle)
    return out.item() if out.ndim == 0 else out


def _rupture_one(volume, radius, contact_angle):
    V = _check(volume, radius, contact_angle)
    return _fold(V, float(contact_angle))[0] * radius


def young_laplace_rupture_distance(volume, radius=1.0, contact_angle=0.0):
    """Largest gap with a (stable) Young-Laplace bridge of this volume: the fold of D(r_neck)."""
    f = np.vectorize(_rupture_one, otypes=[float])
    out = f(volume, radius, contact_angle)
    return out.item() if out.ndim == 0 else out


CAPILLARY_CHECK_DEFAULTS = stage_defaults("analysis", "capillary_check")


def capillary_check_table(settings=None):
    """Mikami's fit (6.14) against this solver over V+ (log spaced) and D+ in [0, D_rup,YL]."""
    import pandas as pd

    from .forces import mikami_force, rupture_distance

    s = dict(CAPILLARY_CHECK_DEFAULTS)
    s.update(settings or {})
    theta = math.radians(s["contact_angle_deg"])
    rows = []
    for V in np.geomspace(s["V_plus_min"], s["V_plus_max"], int(s["n_V"])):
        Dr = float(young_laplace_rupture_distance(V, contact_angle=theta))
        for D in np.linspace(0.0, Dr, int(s["n_D"])):
            F_yl = float(young_laplace_force(V, D, contact_angle=theta)) / (2 * math.pi)
            F_mk = float(mikami_force(V, D, 1.0, 1.0, theta)) / (2 * math.pi)
            rows.append(
                {
                    "V_plus": V,
                    "D_plus": D,
                    "D_over_D_rup_yl": D / Dr,
                    "contact_angle_deg": s["contact_angle_deg"],
                    "F_mikami_plus": F_mk,
                    "F_yl_plus": F_yl,
                    "rel_dev": F_mk / F_yl - 1.0,
                    "D_rup_lian_plus": float(rupture_distance(V, theta)),
                    "D_rup_yl_plus": Dr,
                }
            )
    return pd.DataFrame(rows)


def analysis_capillary_check(settings, outdir):
    """capillary_check.csv and figures/capillary_check.png (forces over 2 pi sigma R)."""
    from pathlib import Path

    from .io import pyplot, save_figure, write_csv

    plt = pyplot()

    outdir = Path(outdir)
    df = capillary_check_table(settings)
    write_csv(outdir / "capillary_check.csv", df)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    cmap = plt.get_cmap("viridis")
    Vs = sorted(df["V_plus"].unique())
    for i, V in enumerate(Vs):
        g = df[df["V_plus"] == V]
        col = cmap(i / max(len(Vs) - 1, 1))
        a1.plot(g["D_plus"], g["F_yl_plus"], "-", color=col, label=f"V+ = {V:.1e}")
        a1.plot(g["D_plus"], g["F_mikami_plus"], "--", color=col)
        a1.axvline(g["D_rup_lian_plus"].iloc[0], color=col, ls=":", lw=0.8)
        a2.plot(g["D_over_D_rup_yl"], 100 * g["rel_dev"], "o-", ms=3, color=col, label=f"V+ = {V:.1e}")
    a1.set_xscale("symlog", linthresh=1e-2)
    a1.set_xlim(left=0.0)
    a1.set_xlabel("D/R")
    a1.set_ylabel(r"$F/(2\pi\sigma R)$")
    a1.set_title("Young-Laplace (solid) vs Mikami 6.14 (dashed); Lian D_rup dotted", fontsize=8)
    a1.legend(fontsize=6)
    a2.axhline(0, color="k", lw=0.6)
    a2.set_xlabel(r"$D / D_{rup,YL}$")
    a2.set_ylabel("Mikami / Young-Laplace - 1  [%]")
    save_figure(fig, outdir / "figures" / "capillary_check.png")
    return df
