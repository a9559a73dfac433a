"""Liquid-bridge forces, rupture distance and rupture work (docs/physics.md §7; thesis 6.2.3-6.2.4, 6.3,
App. D; eqs. 6.13-6.16, 6.22-6.25, D.8-D.9).

Conventions
-----------
* Units: any consistent set (SI in the analyses). ``D`` is the FULL surface-to-surface gap
  (not the half gap S of chapters 4-5); ``D <= 0`` means touching or overlapping.
* Sign: a force is positive when it is ATTRACTIVE (pulls the two particles together).
  The capillary force (6.14) is therefore >= 0. The viscous force (6.15) is written with
  ``v_n`` = normal APPROACH speed (``v_n = -dD/dt``, positive while the gap closes); as printed,
  ``F_vis = -3/2 pi mu_l R^2 X_v^2 v_n / D`` is then repulsive (< 0) during approach and
  attractive (> 0) during separation (``v_n < 0``).
* Radius: the formulas are for two equal spheres of radius ``R``. For unequal spheres pass
  the effective radius ``R = 2 R1 R2/(R1 + R2)`` (:func:`pair_radius`, eq. 5.1, harmonic mean,
  = R for equal spheres). Note that the thesis's D.8 uses the larger radius R_2 instead.
* ``theta`` (contact angle) is in radians.

Erratum (docs/physics.md §7): 6.14 and D.8 print ``B = (...) theta^2 - 0.019 V_b+ + 0.48``; Mikami et
al. (1998) have ``-0.019 ln V_b+``, which is what :func:`mikami_force` uses.

Rupture work (6.22-6.25)
------------------------
:func:`rupture_work` integrates the forces numerically over the separation from contact to
rupture at constant speed ``v_n = -u_t`` (separation at the terminal velocity): capillary
(Mikami) from D = 0 to D_rup (limits of 6.22), viscous (Pitois) from h_eps to D_rup (limits of
6.23). Work is positive when done AGAINST the bridge (energy taken from the particles). The
closed forms printed as 6.22-6.24 are in :func:`w_cap_closed_printed` and
:func:`w_vis_closed_printed`; what they are exactly:

* 6.22 is not the integral of Mikami's force but of Pitois's capillary model
  ``F = 2 pi sigma R cos(theta) X_v`` (4.28). Its exact integral is
  ``2 pi cos(theta) [D_rup+ (1 - A') + sqrt(2 V+/pi)]`` with
  ``A' = sqrt(1 + 2 V+/(pi D_rup+^2))`` (:func:`w_cap_pitois_exact`); with D_rup+ from 6.13,
  ``D_rup+ (1 - A') = (1 + theta/2) V+^(1/3) (1 - A')``, i.e. the printed ``(1 - A) V_b+``
  lacks the power 1/3, and the printed ``A`` carries ``(1 + theta/2)^2`` in the numerator
  where the derivation has it in the denominator (equal at theta = 0).
* 6.23-6.24 are the exact integral of Pitois's viscous force from h_eps to D_rup (normalised
  by sigma R^2, Ca = mu_l u_t/sigma) at theta = 0; for theta > 0 the same ``A`` problem applies.
  The integral of Mikami's capillary force itself also has a closed form,
  ``pi [e^B (e^(A D_rup+) - 1)/A + C D_rup+]`` (:func:`w_cap_mikami_exact`).
"""
from __future__ import annotations

import math

import numpy as np

from .schema_defaults import stage_defaults

H_EPS_OVER_DP = 0.05  #: relative roughness h_eps/d_p of Table 6.2


class ForceError(ValueError):
    """Invalid input to a bridge-force model (names the quantity and the allowed range)."""


def _arr(x, name, lo=None, lo_open=False, hi=None):
    a = np.asarray(x, dtype=float)
    if np.any(~np.isfinite(a)):
        raise ForceError(f"{name} must be finite, got {x}")
    if lo is not None:
        bad = a <= lo if lo_open else a < lo
        if np.any(bad):
            raise ForceError(f"{name} must be {'>' if lo_open else '>='} {lo}, got {x}")
    if hi is not None and np.any(a > hi):
        raise ForceError(f"{name} must be <= {hi}, got {x}")
    return a


def _out(a):
    a = np.asarray(a, dtype=float)
    return a.item() if a.ndim == 0 else a


def pair_radius(R1, R2):
    """Radius to use in the equal-sphere force models for a pair R1, R2: R_eff = 2 R1 R2/(R1+R2) (5.1)."""
    R1 = _arr(R1, "R1", 0, True)
    R2 = _arr(R2, "R2", 0, True)
    return _out(2.0 * R1 * R2 / (R1 + R2))


def rupture_distance(V_b, theta=0.0):
    """Rupture distance of Lian et al. (6.13 = D.9): ``D_rup = (1 + theta/2) V_b^(1/3)``.

    ``V_b`` a volume (length^3, or V_b+ = V_b/R^3 to get D_rup+ = D_rup/R); theta in rad.
    """
    V = _arr(V_b, "bridge volume V_b", 0.0)
    th = _arr(theta, "contact angle theta [rad]", 0.0, hi=math.pi / 2)
    return _out((1.0 + 0.5 * th) * np.cbrt(V))


def mikami_coefficients(V_plus, theta=0.0):
    """Coefficients A, B, C of Mikami's fit (6.14 = D.8 with the ln erratum in B), V+ = V_b/R^3 > 0."""
    V = _arr(V_plus, "dimensionless bridge volume V_b+", 0.0, True)
    th = _arr(theta, "contact angle theta [rad]", 0.0, hi=math.pi / 2)
    lnV = np.log(V)
    A = -1.1 * V**-0.53
    B = (-0.34 * lnV - 0.96) * th**2 - 0.019 * lnV + 0.48
    C = 0.0042 * lnV + 0.078
    return _out(A), _out(B), _out(C)


def mikami_force(V_b, D, R, sigma, theta=0.0):
    """Capillary force of Mikami et al. (1998), eq. 6.14 = D.8 with the ln erratum.

    ``F = pi R sigma (exp(A D+ + B) + C)``, ``D+ = max(D, 0)/R``, ``V+ = V_b/R^3``;
    A = -1.1 V+^-0.53, B = (-0.34 ln V+ - 0.96) theta^2 - 0.019 ln V+ + 0.48,
    C = 0.0042 ln V+ + 0.078. Attractive magnitude (>= 0 in the fit's range); 0 where V_b = 0.
    The force is NOT cut at the rupture distance (compare with :func:`rupture_distance`).
    Vectorised over all arguments (numpy broadcasting).
    """
    V = _arr(V_b, "bridge volume V_b", 0.0)
    D = _arr(D, "surface gap D")
    R = _arr(R, "particle radius R", 0.0, True)
    sigma = _arr(sigma, "surface tension sigma", 0.0)
    th = _arr(theta, "contact angle theta [rad]", 0.0, hi=math.pi / 2)
    V, D, R, sigma, th = np.broadcast_arrays(V, D, R, sigma, th)
    Vp = V / R**3
    has = Vp > 0
    Vs = np.where(has, Vp, 1.0)
    A, B, C = (np.asarray(c) for c in mikami_coefficients(Vs, th))
    Dp = np.maximum(D, 0.0) / R
    F = np.pi * R * sigma * (np.exp(A * Dp + B) + C)
    return _out(np.where(has, F, 0.0))


def pitois_xv(V_b, D, R):
    """Pitois's volume correction X_v = 1 - 1/sqrt(1 + 2 V_b/(pi R D^2)) (6.16 = 4.27), D > 0."""
    V = _arr(V_b, "bridge volume V_b", 0.0)
    D = _arr(D, "surface gap D", 0.0, True)
    R = _arr(R, "particle radius R", 0.0, True)
    return _out(1.0 - 1.0 / np.sqrt(1.0 + 2.0 * V / (np.pi * R * D**2)))


def pitois_force(V_b, D, R, mu_l, v_n, h_eps):
    """Viscous bridge force of Pitois et al. (2000), eqs. 6.15-6.16 (= 4.26-4.27).

    ``F = -3/2 pi mu_l R^2 X_v^2 v_n / D_c`` with ``D_c = max(D, h_eps)`` (roughness cutoff,
    h_eps > 0; 6.15's "D+" is this dimensional gap), ``X_v = 1 - 1/sqrt(1 + 2 V_b/(pi R D_c^2))``.
    ``v_n`` = approach speed (-dD/dt); attractive positive, so F < 0 (repulsive) while the
    particles approach and F > 0 while they separate. X_v -> 1 for V_b >> R D^2 (full
    lubrication, Reynolds' 3/2 pi mu R^2 v/D) and X_v -> V_b/(pi R D^2) -> 0 for a small bridge.
    Vectorised over all arguments.
    """
    V = _arr(V_b, "bridge volume V_b", 0.0)
    D = _arr(D, "surface gap D")
    R = _arr(R, "particle radius R", 0.0, True)
    mu = _arr(mu_l, "liquid viscosity mu_l", 0.0)
    v = _arr(v_n, "normal approach speed v_n")
    he = _arr(h_eps, "roughness cutoff h_eps", 0.0, True)
    Dc = np.maximum(D, he)
    X = 1.0 - 1.0 / np.sqrt(1.0 + 2.0 * V / (np.pi * R * Dc**2))
    return _out(-1.5 * np.pi * mu * R**2 * X**2 * v / Dc)


# ----------------------------------------------------------------------------- rupture work
def groups_to_properties(Bo, BoCa, d_p=1.45e-4, rho_p=1600.0, v_t=0.5, g=9.81):
    """(sigma, mu_l, Ca) from Bo = 6 sigma/(d_p^2 rho_p g) and BoCa = 6 mu_l v_t/(d_p^2 rho_p g)
    (chapter 6, Table 6.2 defaults); Ca = mu_l v_t/sigma = BoCa/Bo."""
    for name, v in (("Bo", Bo), ("BoCa", BoCa), ("d_p", d_p), ("rho_p", rho_p), ("v_t", v_t), ("g", g)):
        if not (np.isfinite(v) and v > 0):
            raise ForceError(f"{name} must be > 0, got {v}")
    scale = d_p**2 * rho_p * g / 6.0
    sigma = Bo * scale
    mu_l = BoCa * scale / v_t
    return sigma, mu_l, mu_l * v_t / sigma


def w_cap_mikami_exact(V_plus, theta=0.0):
    """Exact integral of Mikami's force (6.14) from D = 0 to D_rup (6.13), over sigma R^2:
    ``pi [e^B (e^(A D_rup+) - 1)/A + C D_rup+]``."""
    A, B, C = mikami_coefficients(V_plus, theta)
    Dr = rupture_distance(V_plus, theta)
    return _out(np.pi * (np.exp(B) * np.expm1(np.asarray(A) * Dr) / A + np.asarray(C) * Dr))


def w_cap_pitois_exact(V_plus, theta=0.0):
    """Exact integral of Pitois's capillary force 2 pi sigma R cos(theta) X_v (4.28) from 0 to
    D_rup (6.13), over sigma R^2: ``2 pi cos(theta) [D_rup+ - sqrt(D_rup+^2 + 2V+/pi) + sqrt(2V+/pi)]``."""
    V = _arr(V_plus, "V_b+", 0.0)
    th = _arr(theta, "contact angle theta [rad]", 0.0, hi=math.pi / 2)
    Dr = rupture_distance(V, th)
    a2 = 2.0 * V / np.pi
    return _out(2 * np.pi * np.cos(th) * (Dr - np.sqrt(Dr**2 + a2) + np.sqrt(a2)))


def _A_printed(V_plus, theta):
    return np.sqrt(1.0 + 2.0 * (1.0 + theta / 2) ** 2 * np.cbrt(V_plus) / np.pi)


def w_cap_closed_printed(V_plus, theta=0.0):
    """Eq. 6.22 exactly as printed, over sigma R^2:
    ``2 pi cos(theta) [(1 + theta/2)(1 - A) V_b+ + sqrt(2 V_b+/pi)]``, A = (1 + 2(1+theta/2)^2 V_b+^(1/3)/pi)^0.5."""
    V = _arr(V_plus, "V_b+", 0.0)
    th = _arr(theta, "contact angle theta [rad]", 0.0, hi=math.pi / 2)
    A = _A_printed(V, th)
    return _out(2 * np.pi * np.cos(th) * ((1 + 0.5 * th) * (1 - A) * V + np.sqrt(2 * V / np.pi)))


def _f_printed(h, V):
    """Eq. 6.24: f(h) = ln h - 2 ln(h + sqrt(h^2 + 2V/pi)) + 0.5 ln(pi h^2 + 2V)."""
    return np.log(h) - 2 * np.log(h + np.sqrt(h * h + 2 * V / np.pi)) + 0.5 * np.log(np.pi * h * h + 2 * V)


def w_vis_closed_printed(V_plus, Ca, h_eps_plus, theta=0.0):
    """Eqs. 6.23-6.24 exactly as printed, over sigma R^2 (h_eps+ = h_eps/R, Ca = mu_l u_t/sigma):
    ``1.5 pi Ca [ln(A sqrt(pi)/(1 + A)^2) - f(h_eps)]``. This is the signed integral from h_eps
    to D_rup; :func:`rupture_work` sets the viscous work to 0 when D_rup <= h_eps."""
    V = _arr(V_plus, "V_b+", 0.0, True)
    he = _arr(h_eps_plus, "h_eps+", 0.0, True)
    th = _arr(theta, "contact angle theta [rad]", 0.0, hi=math.pi / 2)
    A = _A_printed(V, th)
    return _out(1.5 * np.pi * Ca * (np.log(A * np.sqrt(np.pi) / (1 + A) ** 2) - _f_printed(he, V)))


def rupture_work(V_plus, Ca, h_eps_plus, theta=0.0):
    """Work against the bridge while two spheres separate from contact to rupture at constant
    relative speed u_t, over sigma R^2 (Pitois 2001; 6.22-6.25 by quadrature).

    Capillary: Mikami (6.14) integrated from D = 0 to D_rup (6.13); viscous: Pitois (6.15-6.16)
    with ``v_n = -u_t`` (separating, so the force is attractive and the work positive)
    integrated from h_eps to D_rup (0 if D_rup <= h_eps). Returns a dict with W_cap, W_vis,
    W_tot, D_rup (all over R), plus the Pitois-capillary integral W_cap_pitois for comparison
    with 6.22, all by adaptive quadrature (scipy.integrate.quad).
    """
    from scipy.integrate import quad

    V = float(V_plus)
    if not V > 0:
        raise ForceError(f"V_b+ must be > 0, got {V_plus}")
    if not (Ca >= 0 and h_eps_plus > 0):
        raise ForceError(f"Ca must be >= 0 and h_eps+ > 0, got Ca={Ca}, h_eps+={h_eps_plus}")
    Dr = float(rupture_distance(V, theta))
    kw = dict(epsabs=0.0, epsrel=1e-11, limit=200)
    w_cap = quad(lambda D: mikami_force(V, D, 1.0, 1.0, theta), 0.0, Dr, **kw)[0]
    w_pit = quad(lambda D: 2 * np.pi * np.cos(theta) * pitois_xv(V, D, 1.0), 0.0, Dr, **kw)[0] if Dr > 0 else 0.0
    if Dr > h_eps_plus:
        w_vis = quad(lambda D: pitois_force(V, D, 1.0, Ca, -1.0, h_eps_plus), h_eps_plus, Dr, **kw)[0]
    else:
        w_vis = 0.0
    return {"W_cap": w_cap, "W_vis": w_vis, "W_tot": w_cap + w_vis, "W_cap_pitois": w_pit, "D_rup": Dr}


def bridge_volume_model(model, h0_plus, closure=None):
    """Bridge volume V_b+ of chapter 6's models for two equal spheres with film h0+ (S = 0).

    * ``"A"``: Shi & McCarthy (6.5) with L+ from the film (6.6): V+ = L+ (1 - sqrt(3)/2).
    * ``"B"``: the stage-I closure at S = 0 (6.10): 10.5 (h0+)^1.5 for the published mono set.
    * ``"C"``: the filling model at t+ -> infinity (6.17 = D.3, as in thesis 6.3), started from
      V_b0+ of model B and L_i0+ = L+(h0+) - V_b0+/2 on each particle (liquid conserved), with
      the closure's mobilities phi_m1 = phi_m2 (4.18-4.22 at S = 0; 5 h0+ for the published set).
    The closures are used outside their fitted h0+ range (0.04-0.1) for thin films, as in 6.3.
    """
    from . import closures, filling, geometry
    from .scaling import film_to_liquid

    c = closure if closure is not None else closures.published("mono")
    h0 = float(h0_plus)
    L = float(film_to_liquid(h0))
    if model == "A":
        return float(geometry.shi_mccarthy_volume(L, L, 1.0, 1.0))
    vb0 = float(c.model_b_volume(h0, check="ignore"))
    if model == "B":
        return vb0
    if model == "C":
        phi1, phi2 = c.mobilities(h0, h0, 0.0, 1.0, check="ignore")
        L0 = L - 0.5 * vb0
        return float(filling.long_time_limit(L0, L0, vb0, c.a, c.a, float(phi1), float(phi2))[2])
    raise ForceError(f"bridge model must be 'A', 'B' or 'C', got {model!r}")


RUPTURE_WORK_DEFAULTS = stage_defaults("analysis", "rupture_work")


def rupture_work_table(settings=None):
    """Rows of rupture_work.csv: per h0+ and model, volumes, contact force and works.

    ``*_plus`` works are over the kinetic energy ``m v_t^2/2`` of one particle
    (m = rho_p pi d_p^3/6, Fig. 6.4); ``F_contact_plus`` is F_cap(D = 0)/(2 pi sigma R) (Fig. 6.3).
    """
    import pandas as pd

    s = dict(RUPTURE_WORK_DEFAULTS)
    s.update(settings or {})
    sigma, mu_l, Ca = groups_to_properties(s["Bo"], s["BoCa"], s["d_p"], s["rho_p"], s["v_t"], s["g"])
    R = 0.5 * s["d_p"]
    theta = math.radians(s["contact_angle_deg"])
    h_eps_plus = s["h_eps_over_dp"] * s["d_p"] / R
    E_kin = 0.5 * s["rho_p"] * math.pi * s["d_p"] ** 3 / 6.0 * s["v_t"] ** 2
    wscale = sigma * R**2 / E_kin  # work over sigma R^2 -> over E_kin
    rows = []
    for h0 in np.geomspace(s["h0_plus_min"], s["h0_plus_max"], int(s["n_points"])):
        for model in ("A", "B", "C"):
            V = bridge_volume_model(model, h0)
            w = rupture_work(V, Ca, h_eps_plus, theta)
            wc_printed = float(w_cap_closed_printed(V, theta))
            wv_printed = float(w_vis_closed_printed(V, Ca, h_eps_plus, theta)) if w["D_rup"] > h_eps_plus else 0.0
            rows.append(
                {
                    "h0_plus": h0,
                    "model": model,
                    "V_b_plus": V,
                    "D_rup_plus": w["D_rup"],
                    "h_eps_plus": h_eps_plus,
                    "F_contact_plus": float(mikami_force(V, 0.0, 1.0, 1.0, theta)) / (2 * math.pi),
                    "W_cap_quad_plus": w["W_cap"] * wscale,
                    "W_vis_quad_plus": w["W_vis"] * wscale,
                    "W_quad_plus": w["W_tot"] * wscale,
                    "W_cap_closed_plus": wc_printed * wscale,
                    "W_vis_closed_plus": wv_printed * wscale,
                    "W_closed_plus": (wc_printed + wv_printed) * wscale,
                    "W_cap_mikami_exact_plus": float(w_cap_mikami_exact(V, theta)) * wscale,
                    "W_cap_pitois_quad_plus": w["W_cap_pitois"] * wscale,
                    "W_cap_pitois_exact_plus": float(w_cap_pitois_exact(V, theta)) * wscale,
                    "rel_dev_closed_vs_quad": (wc_printed + wv_printed) / w["W_tot"] - 1.0,
                    "sigma": sigma,
                    "mu_l": mu_l,
                    "Ca": Ca,
                    "E_kin": E_kin,
                }
            )
    return pd.DataFrame(rows)


def analysis_rupture_work(settings, outdir):
    """rupture_work.csv, figures/fig6_3_contact_force.png, figures/fig6_4_rupture_work.png."""
    from pathlib import Path

    from .io import pyplot, save_figure, write_csv

    plt = pyplot()

    outdir = Path(outdir)
    df = rupture_work_table(settings)
    write_csv(outdir / "rupture_work.csv", df)
    s = dict(RUPTURE_WORK_DEFAULTS)
    s.update(settings or {})
    label = f"Bo = {s['Bo']:g}, BoCa = {s['BoCa']:g}"
    styles = {"A": ("tab:blue", "o"), "B": ("tab:orange", "s"), "C": ("tab:green", "^")}

    fig, ax = plt.subplots(figsize=(5.5, 4))
    for m, g in df.groupby("model"):
        ax.plot(g["h0_plus"], g["F_contact_plus"], color=styles[m][0], marker=styles[m][1], ms=4, label=f"model {m}")
    ax.set_xlabel(r"$h_0^+$")
    ax.set_ylabel(r"$F_{cap}(D=0)/(2\pi\sigma R)$ (Mikami 6.14)")
    ax.set_title(f"Fig. 6.3: capillary force at contact, {label}", fontsize=9)
    ax.legend()
    save_figure(fig, outdir / "figures" / "fig6_3_contact_force.png")

    fig, ax = plt.subplots(figsize=(5.5, 4))
    for m, g in df.groupby("model"):
        c, mk = styles[m]
        ax.plot(g["h0_plus"], g["W_quad_plus"], color=c, marker=mk, ms=4, label=f"model {m} (quadrature)")
        ax.plot(g["h0_plus"], g["W_closed_plus"], color=c, ls=":", label=f"model {m} (6.22-6.24 as printed)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$h_0^+$")
    ax.set_ylabel(r"$W_{tot} / (m v_t^2/2)$")
    ax.set_title(f"Fig. 6.4: rupture work, {label}", fontsize=9)
    ax.legend(fontsize=7)
    save_figure(fig, outdir / "figures" / "fig6_4_rupture_work.png")
    return df


# ----------------------------------------------------------------------------- test vectors
VECTORS_FILE = "tests/vectors/forces.json"


def make_test_vectors():
    """Shared test vectors (tests/vectors/forces.json) for the Python and C++ (DEM) force models.

    SI-like dimensional inputs of the chapter-6 scale (R = 72.5 um, sigma = 0.011 N/m,
    mu_l = 0.0099 Pa s, v_n = 0.5 m/s) plus edge cases: D = 0, D < 0 (overlap), D < h_eps,
    D near and beyond rupture, theta > 0, V_b = 0, v_n < 0 (separating).
    """
    R, sigma, mu, he = 72.5e-6, 0.011, 0.0099, 7.25e-6
    cases_r, cases_m, cases_p = [], [], []
    for Vp in (1e-4, 1e-3, 1e-2, 0.1, 0.3):
        for th in (0.0, math.radians(20.0), math.radians(40.0)):
            V = Vp * R**3
            cases_r.append({"V_b": V, "theta": th, "D_rup": rupture_distance(V, th)})
    for Vp in (1e-4, 1e-3, 1e-2, 0.1):
        V = Vp * R**3
        Dr = rupture_distance(V)
        for D in (-1e-6, 0.0, 0.5 * he, 0.25 * Dr, 0.999 * Dr, 1.2 * Dr):
            cases_m.append({"V_b": V, "D": D, "R": R, "sigma": sigma, "theta": 0.0})
        cases_m.append({"V_b": V, "D": 0.5 * Dr, "R": R, "sigma": sigma, "theta": math.radians(20.0)})
    cases_m.append({"V_b": 0.0, "D": 0.0, "R": R, "sigma": sigma, "theta": 0.0})
    cases_m.append({"V_b": 1e-3, "D": 0.05, "R": 1.0, "sigma": 1.0, "theta": 0.0})
    for c in cases_m:
        c["F"] = mikami_force(c["V_b"], c["D"], c["R"], c["sigma"], c["theta"])
    for Vp in (1e-3, 1e-2, 0.1):
        V = Vp * R**3
        Dr = rupture_distance(V)
        for D in (0.0, 0.5 * he, he, 2 * he, Dr):
            cases_p.append({"V_b": V, "D": D, "R": R, "mu_l": mu, "v_n": 0.5, "h_eps": he})
        cases_p.append({"V_b": V, "D": 2 * he, "R": R, "mu_l": mu, "v_n": -0.5, "h_eps": he})
    cases_p.append({"V_b": 0.0, "D": 2 * he, "R": R, "mu_l": mu, "v_n": 0.5, "h_eps": he})
    cases_p.append({"V_b": 1e6, "D": 1e-3, "R": 1.0, "mu_l": 1.0, "v_n": 1.0, "h_eps": 1e-4})
    for c in cases_p:
        c["F"] = pitois_force(c["V_b"], c["D"], c["R"], c["mu_l"], c["v_n"], c["h_eps"])
    return {
        "description": (
            "wetbridge.forces test vectors, generated by wetbridge.forces.make_test_vectors(). "
            "Units consistent (SI). D = full surface gap; force > 0 attractive. "
            "rupture_distance: D_rup = (1 + theta/2) V_b^(1/3) (6.13). "
            "mikami_force: F = pi R sigma (exp(A D+ + B) + C), D+ = max(D,0)/R, V+ = V_b/R^3, "
            "A = -1.1 V+^-0.53, B = (-0.34 ln V+ - 0.96) theta^2 - 0.019 ln V+ + 0.48, "
            "C = 0.0042 ln V+ + 0.078 (6.14 with the ln erratum), F = 0 if V_b = 0, not cut at D_rup. "
            "pitois_force: F = -3/2 pi mu_l R^2 X_v^2 v_n / Dc, Dc = max(D, h_eps), "
            "X_v = 1 - 1/sqrt(1 + 2 V_b/(pi R Dc^2)) (6.15-6.16), v_n = approach speed (-dD/dt). "
            "theta in radians. Compare with relative tolerance 1e-12."
        ),
        "rupture_distance": cases_r,
        "mikami_force": cases_m,
        "pitois_force": cases_p,
    }


def write_test_vectors(path=None):
    """Write :func:`make_test_vectors` to tests/vectors/forces.json (atomically)."""
    from .io import write_json
    from .templating import REPO

    path = REPO / VECTORS_FILE if path is None else path
    write_json(path, make_test_vectors())
    return path
