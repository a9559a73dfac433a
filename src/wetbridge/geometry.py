"""Geometric bridge volumes (docs/physics.md §4; thesis 4.3, App. B, 5.3; eqs. 4.11-4.13, B.1-B.8, 6.5).

Scene and conventions
---------------------
Two solid spheres on the x axis, film-coated with uniform films: particle 1 (radius R1,
film h1) centred at ``x = -(R1 + S)``, particle 2 (R2, h2) at ``x = +(R2 + S)``, so that the
contact (symmetry) plane is ``x = 0`` and **S is HALF the surface-to-surface gap**.
``F_i`` is the film sphere of particle i (radius ``a_i = R_i + h_i``), ``P_i`` its solid;
``d = R1 + R2 + 2 S`` the centre distance.

Units: every function here takes lengths in ANY consistent unit and returns volumes in
that unit cubed. The thesis normalisations are obtained as follows:

* monodisperse (chapter 4): pass ``R1 = R2 = 1`` and ``h+ = h/R``, ``S+ = S/R``; the
  result is ``V_b+ = V_b/R^3`` directly;
* polydisperse (chapter 5, eq. 5.2): lengths are over R2, volumes over ``R_eff^3``: pass
  ``R1 = R_r``, ``R2 = 1``, ``h+ = h/R2``, ``S+ = S/R2``; the result is ``V/R2^3``; divide
  by :func:`poly_volume_scale` ``(R_r) = (R_eff/R2)^3`` to get the thesis's ``V_b+``.
  :func:`type2_volume_plus` does both in one call.

Type II construction (4.13, App. B), as implemented
---------------------------------------------------
1. The displaced overlap volume (**erratum B.1**, see :func:`overlap_volume`) is the part of
   the film-sphere lens ``F1 ∩ F2`` that is not solid: ``|F1∩F2| - |P1∩F2| - |P2∩F1|``
   (closed form from spherical lenses). The printed B.1 polynomial is, in fact, exactly
   ``|P1∩F2| + |P2∩F1|`` (film liquid that would lie inside the other solid) for R1 = R2;
   it is available as :func:`solid_intrusion_volume`.
   Note on the liquid budget: films + a ring holding V_overlap contain
   ``L1 + L2 - V_intrusion`` (the film liquid that would sit inside the other solid is lost);
   only a ring holding the whole lens ``|F1∩F2| = V_overlap + V_intrusion`` conserves
   ``L1 + L2``. ``displaced="lens"`` (or ``"printed_B1"``: the thesis as printed) selects those
   alternatives in :func:`type2_parts`; the default follows erratum B.1 (docs/physics.md §4).
2. The displaced liquid fills a ring ``{r < R_cyl} \\ (F1 ∪ F2)`` between the two film
   surfaces; its volume as a function of ``R_cyl`` (B.3, generalised) is
   :func:`ring_volume`, strictly increasing from 0 at the film-intersection radius ``R_i``
   (B.2, solved in closed form by :func:`film_intersection_radius`). ``R_cyl`` is found by a
   bracketed root find (:func:`scipy.optimize.brentq`) on ``[R_i, min(a1, a2)]``.
3. Per particle i (B.4-B.8 with R replaced by the particle's own radius, so that the
   contact plane lies at distance radius_i + S from centre i): ``V_i = pi R_cyl^2 h_cyl,i + frustum_i - V_cap,i``; ``V_total = V1 + V2`` is the
   volume of everything that is not solid inside the cone of half-angle ``beta_i`` of each
   particle (between its solid and the plane ``x`` where its film sphere has radius
   ``R_cyl``) plus the cylinder ``r < R_cyl`` between those two planes.

Validity limits (thesis 5.3): the "immersion limit" ``R1 + 2S > h2`` (``R_r > h2+ - 2 S+``;
checked symmetrically, also ``R2 + 2S > h1``) and the "ring radius limit"
``R_cyl < R1 + h1`` (generally ``R_cyl < min(R1 + h1, R2 + h2)``). Violations raise
:class:`GeometryError` naming the limit and the numbers.

Vectorisation: :func:`type1_volume`, :func:`overlap_volume`, :func:`solid_intrusion_volume`,
:func:`film_intersection_radius` and :func:`shi_mccarthy_volume` are numpy-vectorised
closed forms. :func:`ring_radius`, :func:`type2_parts`, :func:`type2_volume` broadcast their
arguments and solve element by element; they raise on the first invalid element.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from .schema_defaults import stage_defaults

__all__ = [
    "GeometryError",
    "type1_volume",
    "lens_volume",
    "overlap_volume",
    "solid_intrusion_volume",
    "film_intersection_radius",
    "ring_volume",
    "ring_radius",
    "type2_parts",
    "type2_volume",
    "type2_volume_plus",
    "poly_volume_scale",
    "shi_mccarthy_volume",
    "analysis_geometry",
]

PI = math.pi


class GeometryError(ValueError):
    """A geometric bridge volume is undefined for the given radii, films and separation."""


def _out(x):
    x = np.asarray(x, dtype=float)
    return x.item() if x.ndim == 0 else x


def _check_inputs(R1, h1, R2, h2, S):
    arrs = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (R1, h1, R2, h2, S)))
    for name, v, strict in zip(("R1", "h1", "R2", "h2", "S"), arrs, (True, False, True, False, False)):
        bad = ~(v > 0) if strict else ~(v >= 0)
        if np.any(bad):
            rng = "> 0" if strict else ">= 0"
            raise GeometryError(f"{name} must be {rng} (finite), got {v[bad].ravel()[0]!r}")
        if np.any(~np.isfinite(v)):
            raise GeometryError(f"{name} must be finite, got {v!r}")
    return arrs


# ----------------------------------------------------------------------------- type I
def type1_volume(h0_plus):
    """Type I geometric bridge volume ``V_b,g,I / R^3`` (eqs. 4.11-4.12), monodisperse.

    ``V = 2 h0 b^2 pi`` with ``b/R = (1 + h0+) arccos(1/(1 + h0+))``, independent of the
    separation. ``h0_plus = h0/R`` (mean film height over the radius); vectorised.
    For thin films ``V/R^3 -> 4 pi h0+^2``.
    """
    h = np.asarray(h0_plus, dtype=float)
    if np.any(~(h >= 0)) or np.any(~np.isfinite(h)):
        raise GeometryError(f"h0_plus must be finite and >= 0, got {h0_plus!r}")
    b = (1.0 + h) * np.arccos(1.0 / (1.0 + h))
    return _out(2.0 * h * b * b * PI)


# ----------------------------------------------------------------------------- lenses
def lens_volume(r1, r2, d):
    """Volume of the intersection of two balls of radii r1, r2 whose centres are d apart.

    ``pi (r1 + r2 - d)^2 (d^2 + 2 d (r1 + r2) - 3 (r1 - r2)^2) / (12 d)`` for
    ``|r1 - r2| < d < r1 + r2`` (sum of two spherical caps); the smaller ball if one
    contains the other; 0 if they are apart. Vectorised.
    """
    r1, r2, d = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (r1, r2, d)))
    out = np.zeros(r1.shape)
    inside = d <= np.abs(r1 - r2)
    part = (d < r1 + r2) & ~inside
    rmin = np.minimum(r1, r2)
    out[inside] = 4.0 / 3.0 * PI * rmin[inside] ** 3
    a, b, c = r1[part], r2[part], d[part]
    out[part] = PI * (a + b - c) ** 2 * (c * c + 2.0 * c * (a + b) - 3.0 * (a - b) ** 2) / (12.0 * c)
    return _out(out)


def overlap_volume(R1, h1, R2, h2, S):
    """Displaced overlap volume ``V_overlap`` (App. B, **erratum B.1**), exact.

    The film liquid of each particle that lies inside the other particle's film sphere,
    excluding both solids: the region ``(F1 ∩ F2) \\ (P1 ∪ P2)``. Since ``P_i ⊂ F_i`` and the
    solids are disjoint (S >= 0), ``V = L(a1, a2, d) - L(R1, a2, d) - L(a1, R2, d)`` with
    :func:`lens_volume` ``L``, ``a_i = R_i + h_i``, ``d = R1 + R2 + 2S``. Zero for
    ``S >= (h1 + h2)/2`` (films at most touching). Any consistent units; vectorised.
    """
    R1, h1, R2, h2, S = _check_inputs(R1, h1, R2, h2, S)
    a1, a2, d = R1 + h1, R2 + h2, R1 + R2 + 2.0 * S
    v = lens_volume(a1, a2, d) - lens_volume(R1, a2, d) - lens_volume(a1, R2, d)
    return _out(np.maximum(v, 0.0))


def solid_intrusion_volume(R1, h1, R2, h2, S):
    """Film liquid that would lie inside the OTHER solid: ``|P1 ∩ F2| + |P2 ∩ F1|``.

    For R1 = R2 this is exactly the polynomial printed as B.1 (it vanishes for
    ``S >= h/2``). It is not part of :func:`overlap_volume` (erratum B.1, docs/physics.md §4); a DNS
    initial field built from the films plus the ring therefore holds
    ``L1 + L2 - solid_intrusion_volume`` of liquid. Vectorised.
    """
    R1, h1, R2, h2, S = _check_inputs(R1, h1, R2, h2, S)
    a1, a2, d = R1 + h1, R2 + h2, R1 + R2 + 2.0 * S
    return _out(lens_volume(R1, a2, d) + lens_volume(a1, R2, d))


def film_intersection_radius(R1, h1, R2, h2, S):
    """Radius ``R_i`` of the circle where the two film spheres intersect (B.2, closed form).

    Solves ``sqrt(a1^2 - R_i^2) + sqrt(a2^2 - R_i^2) = d`` (B.2 generalised to R1 != R2)
    exactly: the radical plane lies at ``p1 = (d^2 + a1^2 - a2^2)/(2d)`` from centre 1 and
    ``R_i = sqrt(a1^2 - p1^2)``. Returns 0 where the films do not overlap. Where one film
    sphere lies inside the other (no intersection circle) a GeometryError is raised.
    Vectorised.
    """
    R1, h1, R2, h2, S = _check_inputs(R1, h1, R2, h2, S)
    a1, a2, d = R1 + h1, R2 + h2, R1 + R2 + 2.0 * S
    if np.any(d <= np.abs(a1 - a2)):
        raise GeometryError("immersion limit: one film sphere contains the other (d <= |a1 - a2|), "
                            "no film intersection circle")
    p1 = (d * d + a1 * a1 - a2 * a2) / (2.0 * d)
    ri2 = np.where(d < a1 + a2, a1 * a1 - p1 * p1, 0.0)
    return _out(np.sqrt(np.maximum(ri2, 0.0)))


# ----------------------------------------------------------------------------- ring
def _ring_volume_scalar(Rc, R1, h1, R2, h2, S):
    a1, a2, d = R1 + h1, R2 + h2, R1 + R2 + 2.0 * S
    p1 = math.sqrt(max(a1 * a1 - Rc * Rc, 0.0))
    p2 = math.sqrt(max(a2 * a2 - Rc * Rc, 0.0))
    gap = d - p1 - p2  # x_b - x_a
    H1 = Rc * Rc / (a1 + p1)  # cap heights of the film spheres beyond x_a / before x_b
    H2 = Rc * Rc / (a2 + p2)
    cap1 = PI * H1 * H1 * (3.0 * a1 - H1) / 3.0
    cap2 = PI * H2 * H2 * (3.0 * a2 - H2) / 3.0
    return PI * Rc * Rc * gap - cap1 - cap2 + float(lens_volume(a1, a2, d))


def ring_volume(R_cyl, R1, h1, R2, h2, S):
    """Volume of the ring ``{r < R_cyl} \\ (F1 ∪ F2)`` between the film surfaces (B.3).

    ``V_cyl = V_cyl,1 + V_cyl,2 = pi R_cyl^2 (x_b - x_a) - cap1 - cap2 + |F1 ∩ F2|`` where
    ``x_a = -(R1 + S) + sqrt(a1^2 - R_cyl^2)`` and ``x_b = (R2 + S) - sqrt(a2^2 - R_cyl^2)``
    are where the film spheres have radius R_cyl and cap_i are the film-sphere caps beyond
    those planes. Valid for ``R_i <= R_cyl <= min(a1, a2)``; its derivative is
    ``2 pi R_cyl (x_b - x_a) > 0``. Broadcasts (scalar loop).
    """
    Rc = np.asarray(R_cyl, dtype=float)
    R1, h1, R2, h2, S = _check_inputs(R1, h1, R2, h2, S)
    Rc, R1, h1, R2, h2, S = np.broadcast_arrays(Rc, R1, h1, R2, h2, S)
    out = np.empty(Rc.shape)
    for idx in np.ndindex(Rc.shape):
        rc = float(Rc[idx])
        amin = min(R1[idx] + h1[idx], R2[idx] + h2[idx])
        if not 0.0 <= rc <= amin:
            raise GeometryError(f"R_cyl must lie in [0, min(R1+h1, R2+h2)] = [0, {amin:.6g}], got {rc!r}")
        out[idx] = _ring_volume_scalar(rc, float(R1[idx]), float(h1[idx]), float(R2[idx]), float(h2[idx]), float(S[idx]))
    return _out(out)


def _check_immersion(R1, h1, R2, h2, S):
    if not R1 + 2.0 * S > h2:
        raise GeometryError(
            f"immersion limit: R_r = R1/R2 = {R1 / R2:.6g} must exceed h2+ - 2 S+ = {(h2 - 2.0 * S) / R2:.6g} "
            f"(R1 + 2S = {R1 + 2.0 * S:.6g} <= h2 = {h2:.6g}): particle 1 is immersed in the film of particle 2")
    if not R2 + 2.0 * S > h1:
        raise GeometryError(
            f"immersion limit: R2/R1 = {R2 / R1:.6g} must exceed h1/R1 - 2 S/R1 = {(h1 - 2.0 * S) / R1:.6g} "
            f"(R2 + 2S = {R2 + 2.0 * S:.6g} <= h1 = {h1:.6g}): particle 2 is immersed in the film of particle 1")


def _ring_radius_scalar(R1, h1, R2, h2, S, V_ov):
    a1, a2, d = R1 + h1, R2 + h2, R1 + R2 + 2.0 * S
    if d >= a1 + a2:  # films apart or just touching: no ring
        return 0.0, 0.0
    p1 = (d * d + a1 * a1 - a2 * a2) / (2.0 * d)
    Ri = math.sqrt(max(a1 * a1 - p1 * p1, 0.0))
    if V_ov <= 0.0:
        return Ri, Ri
    Rmax = min(a1, a2)
    vmax = _ring_volume_scalar(Rmax, R1, h1, R2, h2, S)
    if not vmax > V_ov:
        small = "R1 + h1" if a1 <= a2 else "R2 + h2"
        raise GeometryError(
            f"ring radius limit: R_cyl must stay below {small} = {Rmax:.6g}, but a ring of that radius holds "
            f"only {vmax:.6g} < V_overlap (displaced volume) = {V_ov:.6g}")
    f = lambda rc: _ring_volume_scalar(rc, R1, h1, R2, h2, S) - V_ov  # noqa: E731
    if f(Ri) >= 0.0:  # round-off at a vanishing overlap
        return Ri, Ri
    Rc = brentq(f, Ri, Rmax, xtol=1e-15 * max(Rmax, 1.0), rtol=4.0 * np.finfo(float).eps, maxiter=200)
    return Rc, Ri


def ring_radius(R1, h1, R2, h2, S, displaced="overlap"):
    """Ring radius ``R_cyl`` that holds the displaced volume (B.2-B.3, generalised to R1 != R2).

    Solves ``ring_volume(R_cyl) = V_displaced`` (default: :func:`overlap_volume`) by :func:`scipy.optimize.brentq`, bracketed
    on ``[R_i, min(a1, a2)]`` (the ring volume is 0 at the film-intersection radius R_i and
    strictly increasing). Returns 0 where the films do not overlap (``S >= h0``).
    Raises :class:`GeometryError` for the immersion limit and the ring radius limit.
    ``displaced``: which volume the ring holds, see :func:`type2_parts`.
    Broadcasts (scalar loop).
    """
    return _out(type2_parts(R1, h1, R2, h2, S, displaced=displaced)["R_cyl"])


#: what the ring holds: see type2_parts
DISPLACED = ("overlap", "lens", "printed_B1")


def _type2_scalar(R1, h1, R2, h2, S, displaced="overlap"):
    _check_immersion(R1, h1, R2, h2, S)
    V_ov = float(overlap_volume(R1, h1, R2, h2, S))
    V_in = float(solid_intrusion_volume(R1, h1, R2, h2, S))
    V_disp = {"overlap": V_ov, "lens": V_ov + V_in, "printed_B1": V_in}[displaced]
    Rc, Ri = _ring_radius_scalar(R1, h1, R2, h2, S, V_disp)
    out = {"V_overlap": V_ov, "V_intrusion": V_in, "V_displaced": V_disp, "R_i": Ri, "R_cyl": Rc}
    xs = {}
    for k, (R, h, sign) in enumerate(((R1, h1, -1.0), (R2, h2, 1.0)), start=1):
        a = R + h
        beta = math.asin(min(Rc / a, 1.0))  # B.4
        c, s = math.cos(beta), math.sin(beta)
        h_cyl = (R + S) - a * c  # B.5
        V_cap = PI * R**3 / 3.0 * (1.0 - c) ** 2 * (2.0 + c)  # B.6
        V_b1 = PI * Rc * Rc * h_cyl + PI * h * c * s * s * (R * R + a * a + R * a) / 3.0  # B.7
        out[f"beta{k}"] = beta
        out[f"h_cyl{k}"] = h_cyl
        out[f"V_cap{k}"] = V_cap
        out[f"V{k}"] = V_b1 - V_cap  # B.8
        xs[k] = sign * h_cyl  # plane where film sphere k has radius R_cyl
    out["x_a"], out["x_b"] = (xs[1], xs[2]) if Rc > 0 else (0.0, 0.0)
    out["V_total"] = out["V1"] + out["V2"]
    out["V_ring"] = _ring_volume_scalar(Rc, R1, h1, R2, h2, S) if Rc > 0 else 0.0
    return out


def type2_parts(R1, h1, R2, h2, S, displaced="overlap"):
    """All pieces of the type II geometric bridge volume (4.13, B.1-B.8; 5.3 for R1 != R2).

    Axis along x, particle 1 centred at ``x = -(R1+S)``, particle 2 at ``x = +(R2+S)``,
    contact plane ``x = 0``. Returns a dict (floats for scalar input, arrays otherwise):

    * ``V_overlap``: :func:`overlap_volume` (what the ring holds by default); ``V_ring``: volume
      of the ring at the solved radius;
    * ``V_intrusion``: :func:`solid_intrusion_volume` (liquid NOT conserved by the default ring);
    * ``V_displaced``: what the ring holds, chosen by ``displaced``: ``"overlap"`` (default,
      erratum B.1 of docs/physics.md §4: V_overlap), ``"lens"`` (the whole film lens ``V_overlap +
      V_intrusion``: the only choice that keeps the total liquid L1 + L2 in films + ring),
      ``"printed_B1"`` (V_intrusion only, the thesis's printed B.1, clipped at 0 for S >= h/2);
      ``V_ring`` equals V_displaced to round-off;
    * ``R_i``: film-intersection radius (B.2); ``R_cyl``: ring radius (B.3);
    * ``x_a``, ``x_b``: axial extent of the ring: the planes where film sphere 1 resp. 2 has
      radius R_cyl (``x_a = -(R1+S) + sqrt(a1^2 - R_cyl^2)``, ``x_b = (R2+S) -
      sqrt(a2^2 - R_cyl^2)``). The initial liquid (films + ring) is exactly
      ``{(r < R_cyl and x_a <= x <= x_b) or inside F1 or inside F2} minus the solids``;
    * ``beta1/2`` (B.4), ``h_cyl1/2`` (B.5; ``x_a = -h_cyl1``, ``x_b = h_cyl2``), ``V_cap1/2``
      (B.6), ``V1``, ``V2`` (B.8, split at the contact plane as printed; for unequal films
      one h_cyl may be negative, only the sum is a region volume), ``V_total = V1 + V2``.

    Where the films do not overlap (``S >= (h1+h2)/2``) R_cyl, x_a, x_b and all volumes are 0.
    Raises :class:`GeometryError` for the immersion and ring radius limits.
    """
    if displaced not in DISPLACED:
        raise GeometryError(f"displaced must be one of {DISPLACED}, got {displaced!r}")
    R1, h1, R2, h2, S = _check_inputs(R1, h1, R2, h2, S)
    shape = R1.shape
    rows = {}
    for idx in np.ndindex(shape):
        part = _type2_scalar(float(R1[idx]), float(h1[idx]), float(R2[idx]), float(h2[idx]), float(S[idx]),
                             displaced)
        for k, v in part.items():
            rows.setdefault(k, np.empty(shape))[idx] = v
    return {k: _out(v) for k, v in rows.items()}


def type2_volume(R1, h1, R2, h2, S, displaced="overlap"):
    """Type II geometric bridge volume ``V_b,g,II = V1 + V2`` (4.13, B.8 summed), any units.

    ``displaced`` selects what the ring holds (default: V_overlap, docs/physics.md §4), see
    :func:`type2_parts`.
    """
    return type2_parts(R1, h1, R2, h2, S, displaced=displaced)["V_total"]


def poly_volume_scale(R_r):
    """``(R_eff/R2)^3`` with ``R_eff = 2 R1 R2/(R1 + R2)`` (eq. 5.1): V/R_eff^3 = (V/R2^3) / this."""
    R_r = np.asarray(R_r, dtype=float)
    if np.any(~(R_r > 0)):
        raise GeometryError(f"R_r must be > 0, got {R_r!r}")
    return _out((2.0 * R_r / (1.0 + R_r)) ** 3)


def type2_volume_plus(h1_plus, h2_plus, S_plus, R_r=1.0, displaced="overlap"):
    """Type II volume in the thesis's normalisation: ``V_b,g / R_eff^3`` (5.2; R^3 for R_r = 1).

    Lengths ``h1_plus, h2_plus, S_plus`` are over R2 (= R for R_r = 1); ``R_r = R1/R2``.
    """
    V = type2_volume(R_r, h1_plus, 1.0, h2_plus, S_plus, displaced=displaced)
    return _out(np.asarray(V) / np.asarray(poly_volume_scale(R_r)))


# ----------------------------------------------------------------------------- Shi & McCarthy
def shi_mccarthy_volume(L_i, L_j, R_i, R_j):
    """Shi & McCarthy bridge volume, model A (eq. 6.5 = D.1).

    ``V_b = L_i/2 (1 - sqrt(1 - R_j^2/(R_i+R_j)^2)) + L_j/2 (1 - sqrt(1 - R_i^2/(R_i+R_j)^2))``:
    each particle gives half of the liquid on the cap that particle j subtends seen from the
    centre of i. Any consistent units; vectorised; symmetric under (i <-> j).
    """
    L_i, L_j, R_i, R_j = (np.asarray(v, dtype=float) for v in (L_i, L_j, R_i, R_j))
    if np.any(~(R_i > 0)) or np.any(~(R_j > 0)):
        raise GeometryError(f"radii must be > 0, got R_i={R_i!r}, R_j={R_j!r}")
    if np.any(~(L_i >= 0)) or np.any(~(L_j >= 0)):
        raise GeometryError(f"liquid contents must be >= 0, got L_i={L_i!r}, L_j={L_j!r}")
    s = R_i + R_j
    v = 0.5 * L_i * (1.0 - np.sqrt(1.0 - (R_j / s) ** 2)) + 0.5 * L_j * (1.0 - np.sqrt(1.0 - (R_i / s) ** 2))
    return _out(v)


# ----------------------------------------------------------------------------- analysis
#: defaults of the ``analysis.geometry`` settings (workflow/schemas/analysis.schema.yaml)
GEOMETRY_DEFAULTS = stage_defaults("analysis", "geometry")

#: columns of geometry.csv (long format, one row per evaluated point)
GEOMETRY_COLUMNS = [
    "figure", "curve", "R_r", "h1_plus", "h2_plus", "h0_plus", "S_plus", "S_over_h0",
    "L_p0_plus", "L_p0_plus_Reff3", "V_typeI_plus", "V_typeII_plus", "V_bg_plus_Reff3",
    "V_SM_plus", "V_overlap_plus", "R_cyl_plus", "V_typeII_lens_plus", "valid", "reason",
]


def _row(figure, curve, R_r, h0, S):
    """One geometry.csv row: equal films h1 = h2 = h0 (lengths over R2, see GEOMETRY_COLUMNS)."""
    scale = float(poly_volume_scale(R_r))
    L1 = 4.0 / 3.0 * PI * ((R_r + h0) ** 3 - R_r**3)
    L2 = 4.0 / 3.0 * PI * ((1.0 + h0) ** 3 - 1.0)
    Lp0 = 0.5 * (L1 + L2)
    row = {
        "figure": figure, "curve": curve, "R_r": R_r, "h1_plus": h0, "h2_plus": h0, "h0_plus": h0,
        "S_plus": S, "S_over_h0": S / h0, "L_p0_plus": Lp0, "L_p0_plus_Reff3": Lp0 / scale,
        "V_typeI_plus": float(type1_volume(h0)) if R_r == 1.0 else math.nan,
        "V_SM_plus": float(shi_mccarthy_volume(L1, L2, R_r, 1.0)),
        "V_typeII_plus": math.nan, "V_bg_plus_Reff3": math.nan, "V_overlap_plus": math.nan,
        "R_cyl_plus": math.nan, "V_typeII_lens_plus": math.nan, "valid": True, "reason": "",
    }
    try:
        row["V_typeII_lens_plus"] = float(type2_volume(R_r, h0, 1.0, h0, S, displaced="lens"))
    except GeometryError:
        pass
    try:
        p = type2_parts(R_r, h0, 1.0, h0, S)
    except GeometryError as exc:
        row["valid"] = False
        row["reason"] = str(exc).split(":")[0]
        return row
    row.update(V_typeII_plus=p["V_total"], V_bg_plus_Reff3=p["V_total"] / scale,
               V_overlap_plus=p["V_overlap"], R_cyl_plus=p["R_cyl"])
    return row


def geometry_table(settings=None):
    """The long-format table behind the geometry figures (see :func:`analysis_geometry`)."""
    import pandas as pd

    s = dict(GEOMETRY_DEFAULTS)
    s.update(settings or {})
    n, hmax = int(s["n_points"]), float(s["h0_plus_max"])
    h_grid = np.linspace(hmax / n, hmax, n)
    rows = []
    for h in h_grid:  # Fig. 4.5: S = 0, type I vs type II vs liquid content
        rows.append(_row("4.5", "S+=0", 1.0, h, 0.0))
    h = float(s["h0_plus_fixed"])  # Fig. 4.6: fixed film, vary the separation up to beyond h0
    for S in np.linspace(0.0, 1.2 * h, n):
        rows.append(_row("4.6", f"h0+={h:g}", 1.0, h, float(S)))
    for q in s["S_over_h0"]:  # Fig. 4.7: type II vs liquid content at several S+/h0+
        for h in h_grid:
            rows.append(_row("4.7", f"S+/h0+={q:g}", 1.0, h, q * h))
    for Rr in s["R_r"]:  # Fig. 5.3: poly, vs liquid content, separation and size
        for q in s["poly_S_over_h0"]:
            for h in h_grid:
                rows.append(_row("5.3", f"R_r={Rr:g} S+/h0+={q:g}", float(Rr), h, q * h))
    for h in s["poly_h0_plus"]:  # Fig. 5.4b: vs R_r at S = 0; 5.4c: tiny R_r, larger separation
        for Rr in np.linspace(0.1, 1.0, n):
            rows.append(_row("5.4b", f"h0+={h:g} S+=0", float(Rr), float(h), 0.0))
        q = float(s["tiny_S_over_h0"])
        for Rr in np.linspace(0.02, 0.05, n):
            rows.append(_row("5.4c", f"h0+={h:g} S+/h0+={q:g}", float(Rr), float(h), q * float(h)))
    m = int(s["n_map"])  # Fig. 5.4a: where the geometric volume is defined
    for q in (0.0, 0.5):
        for Rr in np.geomspace(0.01, 1.0, m):
            for h in np.linspace(hmax / m, hmax, m):
                rows.append(_row("5.4a", f"S+/h0+={q:g}", float(Rr), float(h), q * float(h)))
    return pd.DataFrame(rows, columns=GEOMETRY_COLUMNS)


def analysis_geometry(settings, outdir):
    """Geometric bridge volumes: ``geometry.csv`` and Figs. 4.5-4.7, 5.3, 5.4.

    geometry.csv is long format, one row per point; films are equal (h1 = h2 = h0).
    Columns: ``figure`` ("4.5", "4.6", "4.7", "5.3", "5.4a/b/c"), ``curve`` (label),
    ``R_r = R1/R2``, ``h1_plus, h2_plus, h0_plus, S_plus`` (over R2; R for R_r = 1),
    ``S_over_h0``, ``L_p0_plus`` (mean liquid per particle over R2^3), ``L_p0_plus_Reff3``
    (the same over R_eff^3, thesis ch. 5), ``V_typeI_plus`` (4.11-4.12 over R^3, R_r = 1
    only), ``V_typeII_plus`` (type II over R2^3), ``V_bg_plus_Reff3`` (type II over R_eff^3,
    thesis ch. 5; equal to V_typeII_plus for R_r = 1), ``V_SM_plus`` (Shi & McCarthy 6.5 over
    R2^3), ``V_overlap_plus`` (displaced volume over R2^3), ``R_cyl_plus`` (over R2),
    ``V_typeII_lens_plus`` (type II over R2^3 with the ring holding the whole film lens, the
    liquid-conserving variant ``displaced="lens"``; empty where undefined),
    ``valid`` and ``reason`` ("immersion limit" / "ring radius limit" where type II is
    undefined; its columns are then empty).
    """
    from pathlib import Path

    from .io import pyplot, save_figure, write_csv

    plt = pyplot()

    outdir = Path(outdir)
    df = geometry_table(settings)
    write_csv(outdir / "geometry.csv", df)
    figdir = outdir / "figures"

    def curves(fig_id):
        sub = df[df.figure == fig_id]
        return [(c, sub[sub.curve == c]) for c in dict.fromkeys(sub.curve)]

    # Fig. 4.5
    fig, ax = plt.subplots(figsize=(5.5, 4))
    d = df[df.figure == "4.5"]
    ax.plot(d.L_p0_plus, d.V_typeI_plus, "-", label="type I (4.11-4.12)")
    ax.plot(d.L_p0_plus, d.V_typeII_plus, "--", label="type II (App. B)")
    ax.plot(d.L_p0_plus, d.V_typeII_lens_plus, "-.", lw=0.8, label="type II, ring = whole lens")
    ax.plot(d.L_p0_plus, d.V_SM_plus, ":", label="Shi & McCarthy (6.5)")
    ax.set(xlabel=r"$L_{p0}^+$", ylabel=r"$V_{b,g}^+$", title=r"Fig. 4.5: $S^+ = 0$")
    ax.legend()
    save_figure(fig, figdir / "fig4_5_typeI_vs_typeII.png", bbox_inches="tight")

    # Fig. 4.6
    fig, ax = plt.subplots(figsize=(5.5, 4))
    d = df[df.figure == "4.6"]
    ax.plot(d.S_plus, d.V_typeI_plus, "-", label="type I")
    # beyond S+ ~ 0.04 the two type-II variants coincide: the lens one wide and translucent underneath
    ax.plot(d.S_plus, d.V_typeII_lens_plus, "-", color="tab:green", lw=5, alpha=0.35, zorder=1,
            label="type II, ring = whole lens")
    ax.plot(d.S_plus, d.V_typeII_plus, "--", color="tab:orange", zorder=3, label="type II (App. B)")
    ax.set(xlabel=r"$S^+$", ylabel=r"$V_{b,g}^+$", title=f"Fig. 4.6: $h_0^+ = {d.h0_plus.iloc[0]:g}$")
    ax.legend()
    save_figure(fig, figdir / "fig4_6_separation.png", bbox_inches="tight")

    # Fig. 4.7
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for c, d in curves("4.7"):
        ax.plot(d.L_p0_plus, d.V_typeII_plus, label=c)
    ax.set(xlabel=r"$L_{p0}^+$", ylabel=r"$V_{b,g,II}^+$", title="Fig. 4.7: type II vs separation")
    ax.legend()
    save_figure(fig, figdir / "fig4_7_typeII_separation.png", bbox_inches="tight")

    # Fig. 5.3
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for c, d in curves("5.3"):
        ax.plot(d.L_p0_plus_Reff3, d.V_bg_plus_Reff3, marker=".", ms=3, label=c)
    ax.set(xlabel=r"$L_{p0}^+ = L_{p0}/R_{eff}^3$", ylabel=r"$V_{bg}^+ = V_{bg}/R_{eff}^3$",
           title="Fig. 5.3: polydisperse type II")
    ax.legend(fontsize=7)
    save_figure(fig, figdir / "fig5_3_poly_liquid.png", bbox_inches="tight")

    # Fig. 5.4
    fig, axes = plt.subplots(1, 4, figsize=(17, 4))
    for ax, (c, d) in zip(axes[:2], curves("5.4a")):
        for reason, col in (("", "tab:green"), ("immersion limit", "tab:red"), ("ring radius limit", "tab:orange")):
            e = d[d.reason == reason]
            if len(e):
                ax.scatter(e.R_r, e.h0_plus, s=6, color=col, label=reason or "defined")
        q = d.S_over_h0.iloc[0]
        if q < 0.5:  # immersion limit R_r = h2+ - 2 S+ = h0+ (1 - 2 q)
            rr = np.geomspace(0.01, 1.0, 200)
            ax.plot(rr, rr / (1.0 - 2.0 * q), "k-", lw=1, label=r"$R_r = h_2^+ - 2S^+$")
        ax.set(xscale="log", xlabel=r"$R_r$", ylabel=r"$h_0^+$", ylim=(0, d.h0_plus.max() * 1.02),
               title=f"(a) type II defined? {c}")
        ax.legend(fontsize=7)
    for ax, fid, title in ((axes[2], "5.4b", "(b) $S^+ = 0$"), (axes[3], "5.4c", "(c) small $R_r$, larger $S^+$")):
        for c, d in curves(fid):
            ax.plot(d.R_r, d.V_bg_plus_Reff3, label=c)
        ax.set(xlabel=r"$R_r$", ylabel=r"$V_{bg}^+ = V_{bg}/R_{eff}^3$", title=title)
        ax.legend(fontsize=7)
    axes[3].set_yscale("log")
    fig.tight_layout()
    save_figure(fig, figdir / "fig5_4_poly_Rr.png", bbox_inches="tight")
    return df
