"""Reference scales and dimensionless groups (docs/physics.md §1; thesis eqs. 4.1-4.3, 5.1-5.2, 6.6-6.9).

Monodisperse (chapter 4): lengths over R, volumes over R^3,
``t_ref = R mu_l / sigma``, ``u_ref = sigma / mu_l``, ``p_ref = sigma / R``,
``Re = sigma R rho_l / mu_l^2``, ``Oh = Re^-1/2``.

Polydisperse (chapter 5, eqs. 5.1-5.2): R1 < R2, ``R_eff = 2 R1 R2 / (R1 + R2)``,
``t_ref = R_eff mu_l / sigma``, ``p_ref = sigma / R_eff``; lengths (h, S) over R2 but
volumes (L_p, V_b) over R_eff^3, exactly as the thesis prints it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def film_to_liquid(h_plus, radius=1.0):
    """Liquid volume of a uniform film of height ``h = h_plus * radius`` (eq. 6.6).

    ``L = 4/3 pi R^3 ((1 + h+)^3 - 1)``; with ``radius=1`` this is L+ = L/R^3.
    """
    h_plus = np.asarray(h_plus, dtype=float)
    if np.any(h_plus < 0):
        raise ValueError(f"film height h+ must be >= 0, got {h_plus}")
    out = 4.0 / 3.0 * math.pi * radius**3 * ((1.0 + h_plus) ** 3 - 1.0)
    return out.item() if out.ndim == 0 else out


def liquid_to_film(L_plus):
    """Film height h+ that carries liquid L+ = L/R^3 (eq. 6.7, inverse of 6.6)."""
    L_plus = np.asarray(L_plus, dtype=float)
    if np.any(L_plus < 0):
        raise ValueError(f"liquid content L+ must be >= 0, got {L_plus}")
    out = np.cbrt(3.0 * L_plus / (4.0 * math.pi) + 1.0) - 1.0
    return out.item() if out.ndim == 0 else out


def effective_radius(R1, R2):
    """R_eff = 2 R1 R2 / (R1 + R2) (eq. 5.1)."""
    return 2.0 * R1 * R2 / (R1 + R2)


@dataclass(frozen=True)
class Scales:
    """Reference scales of a particle pair (eq. 4.1-4.3 mono, 5.1-5.2 poly).

    ``R1 = R2 = R`` gives the monodisperse scales of chapter 4 (R_eff = R).
    ``length`` is the scale of h and S (R2), ``volume`` the scale of L_p and V_b (R_eff^3).
    """

    R1: float
    R2: float
    sigma: float = 1.0
    mu_l: float = 1.0
    rho_l: float = 1.0

    def __post_init__(self):
        for name in ("R1", "R2", "sigma", "mu_l", "rho_l"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.R1 > self.R2:
            raise ValueError(f"R1 <= R2 required (particle 1 is the smaller), got R1={self.R1}, R2={self.R2}")

    @property
    def R_r(self):
        return self.R1 / self.R2

    @property
    def R_eff(self):
        return effective_radius(self.R1, self.R2)

    @property
    def length(self):
        return self.R2

    @property
    def volume(self):
        return self.R_eff**3

    @property
    def t_ref(self):
        return self.R_eff * self.mu_l / self.sigma

    @property
    def u_ref(self):
        return self.sigma / self.mu_l

    @property
    def p_ref(self):
        return self.sigma / self.R_eff

    @property
    def Re(self):
        """Re = sigma R rho_l / mu_l^2 (chapter 4; R_eff for a polydisperse pair)."""
        return self.sigma * self.R_eff * self.rho_l / self.mu_l**2

    @property
    def Oh(self):
        return self.Re**-0.5


def liquid_loading(V_b, V_p):
    """Girardi's Lambda = V_b / V_p (6.8) and lambda = V_b / (2 V_p) (6.9)."""
    return V_b / V_p, V_b / (2.0 * V_p)
