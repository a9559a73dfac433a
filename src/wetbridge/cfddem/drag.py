"""Beetstra drag law (Beetstra, van der Hoef & Kuipers, AIChE J. 53 (2007) 489; thesis Table 6.1).

The Python reference of the drag kernel of ``fix wetbridge/gas`` (src/liggghts/cfd_kernels.h);
both are held equal by tests/vectors/drag.json.

Normalisation: ``F = f_drag / (3 pi mu_g d_p U)`` with ``U = (1 - phi) |u - v|`` the superficial
slip velocity. ``f_drag`` is the drag alone: the pressure-gradient (buoyancy) force
``-V_p grad p`` is NOT inside F and acts on the particle separately. The particle Reynolds
number is ``Re = (1 - phi) rho_g d_p |u - v| / mu_g``. Per particle

    f_drag = K (u - v),   K = 3 pi mu_g d_p (1 - phi) F(phi, Re)

(equivalently the thesis' ``V_p beta (u - v)`` with ``beta = 18 mu_g (1 - phi) F / d_p^2``).
"""
from __future__ import annotations

import numpy as np


def beetstra_F(phi, Re):
    """Dimensionless drag F(phi, Re) (array-friendly); Re = 0 gives the Stokes-flow limit.

    F = 10 phi/eps^2 + eps^2 (1 + 1.5 sqrt(phi))
        + 0.413 Re / (24 eps^2) (1/eps + 3 phi eps + 8.4 Re^-0.343) / (1 + 10^(3 phi) Re^-(1+4 phi)/2),
    eps = 1 - phi. The inertial term is evaluated with Re^b (b = (1 + 4 phi)/2) multiplied into its
    numerator and denominator, so that it is finite (0) at Re = 0.
    """
    phi = np.asarray(phi, dtype=float)
    Re = np.asarray(Re, dtype=float)
    e = 1.0 - phi
    F0 = 10.0 * phi / e**2 + e**2 * (1.0 + 1.5 * np.sqrt(phi))
    with np.errstate(divide="ignore", invalid="ignore"):
        b = 0.5 * (1.0 + 4.0 * phi)
        Reb = np.power(Re, b)
        num = (1.0 / e + 3.0 * phi * e) * Re + 8.4 * np.power(Re, 0.657)
        F1 = 0.413 / (24.0 * e**2) * num * Reb / (Reb + np.power(10.0, 3.0 * phi))
    F1 = np.where(Re > 0.0, F1, 0.0)
    out = F0 + F1
    return float(out) if out.ndim == 0 else out


def reynolds(phi, slip, d_p, rho_g, mu_g):
    """Re = (1 - phi) rho_g d_p |u - v| / mu_g."""
    return (1.0 - np.asarray(phi, dtype=float)) * rho_g * d_p * np.abs(slip) / mu_g


def drag_coefficient(phi, slip, d_p, rho_g, mu_g):
    """K of f_drag = K (u - v): 3 pi mu_g d_p (1 - phi) F(phi, Re(|slip|))."""
    phi = np.asarray(phi, dtype=float)
    return 3.0 * np.pi * mu_g * d_p * (1.0 - phi) * beetstra_F(phi, reynolds(phi, slip, d_p, rho_g, mu_g))


def drag_force(phi, slip, d_p, rho_g, mu_g):
    """Drag on one particle along the slip u - v (signed scalar slip): K slip."""
    return drag_coefficient(phi, slip, d_p, rho_g, mu_g) * np.asarray(slip, dtype=float)


# ---------------------------------------------------------------- shared test vectors
VECTOR_PHI = [0.0, 1e-4, 0.01, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
VECTOR_RE = [0.0, 1e-8, 1e-3, 0.1, 1.0, 6.61, 20.0, 100.0, 1000.0]


def make_test_vectors() -> dict:
    """F(phi, Re) on a grid spanning Stokes flow to Re 1000 and phi 0 to 0.6 (tests/vectors/drag.json)."""
    pts = [{"phi": p, "Re": r, "F": float(beetstra_F(p, r))} for p in VECTOR_PHI for r in VECTOR_RE]
    return {"law": "Beetstra, van der Hoef & Kuipers 2007: F = f_drag/(3 pi mu d (1-phi)|u-v|), "
                   "Re = (1-phi) rho_g d |u-v| / mu_g; pressure-gradient force not inside F",
            "points": pts}


def write_test_vectors(path=None):
    import json
    from pathlib import Path

    from ..io import write_text
    from ..templating import REPO

    path = Path(path) if path else REPO / "tests" / "vectors" / "drag.json"
    write_text(path, json.dumps(make_test_vectors(), indent=1) + "\n")
    return path
