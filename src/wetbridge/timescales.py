"""Particle-interaction time scales: is bridge filling quasi-static? (thesis 4.5.1, 5.5; docs/physics.md §8)

Two conditions justify the "particles at rest" assumption of the DNS (4.5.1): the particles
must need longer than the filling time scale t_ref (i) to accelerate to the liquid speed
u_ref = sigma/mu_l and (ii) to cross the film at a typical relative speed (the Stokes
settling velocity). Both are made dimensionless with t_ref:

Monodisperse (chapter 4, t_ref = R mu_l/sigma)::

    t_acc+   = R rho_p sigma / mu_l^2                                        (4.23)
    t_cross+ = 9 h0+ mu_g sigma / (2 R^2 mu_l (rho_p - rho_g) g)             (4.24)

Polydisperse (chapter 5, §5.5; particle 1 is the smaller, R_r = R1/R2, R_eff = 2 R1/(R_r + 1),
t_ref = R_eff mu_l/sigma, h0+ = h0/R2)::

    t_acc+   = R1^2 rho_p sigma / (R_eff mu_l^2) = R1 rho_p sigma (R_r + 1) / (2 mu_l^2)
    t_cross+ = 9 h0 mu_g sigma / (2 R1^2 R_eff mu_l (rho_p - rho_g) g)
             = 9 h0+ mu_g sigma (R_r + 1) / (4 R1^2 R_r mu_l (rho_p - rho_g) g)

(the second form of t_cross+ follows from the first with h0 = h0+ R2 = h0+ R1/R_r), and
``Oh = Re^-1/2`` with ``Re = sigma R_eff rho_l / mu_l^2`` (R_eff = R for R_r = 1). All
forms reduce to 4.23-4.24 at R_r = 1.

The gas is not specified in chapters 4-5; the default is air at 20 degC
(:data:`MU_AIR`, :data:`RHO_AIR`). ``tests/test_timescales.py`` documents which printed rows
of Tables 4.2, 4.3 and 5.3 need other property values and which are misprints.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

from .io import save_figure, write_csv

#: gas (air, 20 degC) and gravity used unless given otherwise
MU_AIR = 1.81e-5  # Pa s
RHO_AIR = 1.2  # kg/m^3
G = 9.81  # m/s^2

#: columns of :func:`timescale_table`, in this order
TABLE_COLUMNS = ["table", "liquid", "R1_m", "R_r", "rho_p", "h0_plus", "t_ref_s", "t_acc_plus", "t_cross_plus", "Oh"]


class TimescaleError(ValueError):
    """A time-scale input outside its physical range."""


@dataclass(frozen=True)
class Liquid:
    """Liquid properties (Tables 4.4 / 5.2): viscosity [Pa s], density [kg/m^3], surface tension [N/m]."""

    name: str
    mu_l: float
    rho_l: float
    sigma: float

    @property
    def u_ref(self):
        """Capillary speed u_ref = sigma/mu_l [m/s]."""
        return self.sigma / self.mu_l


def _data_lines(name):
    text = resources.files("wetbridge").joinpath("data", name).read_text()
    return [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]


def _load_liquids():
    out = {}
    for row in csv.DictReader(_data_lines("liquids.csv")):
        out[row["liquid"]] = Liquid(row["name"], float(row["mu_l"]), float(row["rho_l"]), float(row["sigma"]))
    return out


#: liquid id -> :class:`Liquid` (Tables 4.4 and 5.2 as printed; the two tables are identical)
LIQUIDS: dict[str, Liquid] = _load_liquids()


def printed_tables() -> pd.DataFrame:
    """Rows of Tables 4.2, 4.3 and 5.3 as printed (all columns as strings, to keep the digits)."""
    return pd.DataFrame(list(csv.DictReader(_data_lines("timescale_tables.csv"))))


def _positive(**kw):
    for k, v in kw.items():
        v = np.asarray(v, dtype=float)
        if np.any(~np.isfinite(v)) or np.any(v <= 0):
            raise TimescaleError(f"{k} must be finite and > 0, got {v}")


def _ratio(R_r):
    R_r = np.asarray(R_r, dtype=float)
    if np.any(~(R_r > 0)) or np.any(R_r > 1):
        raise TimescaleError(f"size ratio R_r = R1/R2 must satisfy 0 < R_r <= 1, got {R_r}")
    return R_r


def effective_radius(R1, R_r=1.0):
    """R_eff = 2 R1 R2/(R1 + R2) = 2 R1/(R_r + 1) (5.1)."""
    _positive(R1=R1)
    return 2.0 * np.asarray(R1, float) / (_ratio(R_r) + 1.0)


def t_ref(R1, mu_l, sigma, R_r=1.0):
    """Reference time t_ref = R_eff mu_l/sigma [s] (4.1; 5.2 with R_eff)."""
    _positive(mu_l=mu_l, sigma=sigma)
    return effective_radius(R1, R_r) * mu_l / sigma


def t_acc_plus(R1, rho_p, sigma, mu_l, R_r=1.0):
    """Dimensionless acceleration time t_acc+ = R1 rho_p sigma (R_r + 1)/(2 mu_l^2) (4.23; §5.5).

    At R_r = 1 this is R rho_p sigma/mu_l^2 (4.23): the time t_acc = R^2 rho_p/mu_l a
    particle pulled by a capillary force ~ sigma R needs to reach u_ref, over t_ref.
    """
    _positive(R1=R1, rho_p=rho_p, sigma=sigma, mu_l=mu_l)
    return R1 * rho_p * sigma * (_ratio(R_r) + 1.0) / (2.0 * mu_l**2)


def stokes_velocity(R, rho_p, mu_g=MU_AIR, rho_g=RHO_AIR, g=G):
    """Stokes settling velocity u = 2 R^2 (rho_p - rho_g) g/(9 mu_g) [m/s] (used in 4.24)."""
    _positive(R=R, mu_g=mu_g, g=g)
    if np.any(np.asarray(rho_p) <= np.asarray(rho_g)):
        raise TimescaleError(f"particle density rho_p must exceed the gas density rho_g={rho_g}, got {rho_p}")
    return 2.0 * R**2 * (rho_p - rho_g) * g / (9.0 * mu_g)


def t_cross_plus(h0_plus, R1, rho_p, sigma, mu_l, R_r=1.0, mu_g=MU_AIR, rho_g=RHO_AIR, g=G):
    """Dimensionless film-crossing time (4.24; §5.5).

    t_cross+ = 9 h0+ mu_g sigma (R_r + 1)/(4 R1^2 R_r mu_l (rho_p - rho_g) g), i.e.
    t_cross = h0/u_Stokes(R1) over t_ref(R_eff); h0+ = h0/R2. At R_r = 1 this is 4.24.
    """
    _positive(h0_plus=h0_plus, R1=R1, sigma=sigma, mu_l=mu_l)
    R_r = _ratio(R_r)
    u_rel = stokes_velocity(R1, rho_p, mu_g, rho_g, g)
    h0 = h0_plus * R1 / R_r
    return h0 / u_rel / t_ref(R1, mu_l, sigma, R_r)


def reynolds(R1, mu_l, sigma, rho_l, R_r=1.0):
    """Re = sigma R_eff rho_l/mu_l^2 (docs/physics.md §1; R_eff = R for a monodisperse pair)."""
    _positive(rho_l=rho_l, mu_l=mu_l, sigma=sigma)
    return sigma * effective_radius(R1, R_r) * rho_l / mu_l**2


def ohnesorge(R1, mu_l, sigma, rho_l, R_r=1.0):
    """Oh = Re^-1/2 = mu_l/sqrt(sigma R_eff rho_l)."""
    return reynolds(R1, mu_l, sigma, rho_l, R_r) ** -0.5


def capillary_number_stokes(R, rho_p, mu_l, sigma, mu_g=MU_AIR, rho_g=RHO_AIR, g=G):
    """Ca = mu_l u_rel/sigma with the Stokes settling velocity of radius R as u_rel (4.5.2)."""
    _positive(mu_l=mu_l, sigma=sigma)
    return mu_l * stokes_velocity(R, rho_p, mu_g, rho_g, g) / sigma


def _liquid(liquids, key):
    lq = liquids[key]
    return lq if isinstance(lq, Liquid) else Liquid(key, *lq)


def timescale_table(liquids=None, mu_g=MU_AIR, rho_g=RHO_AIR, g=G, rows=None) -> pd.DataFrame:
    """One row per printed row of Tables 4.2, 4.3 and 5.3, computed from that row's inputs.

    Columns exactly :data:`TABLE_COLUMNS`: ``table, liquid, R1_m, R_r, rho_p, h0_plus,
    t_ref_s, t_acc_plus, t_cross_plus, Oh``. Inputs per row (liquid, R1, R_r, rho_p, h0+) are
    those printed; liquid properties come from ``liquids`` (default :data:`LIQUIDS`, a
    mapping id -> :class:`Liquid` or (mu_l, rho_l, sigma)); ``mu_g`` may be a number or a
    mapping table -> number (the gas is not printed in the thesis). t_cross+ is computed for
    Table 4.2 too, although the thesis shows it only as Fig. 4.25.
    """
    liquids = {**LIQUIDS, **(liquids or {})}
    printed = printed_tables() if rows is None else rows
    out = []
    for _, r in printed.iterrows():
        lq = _liquid(liquids, r["liquid"])
        R1, R_r, rho_p, h0 = (float(r[k]) for k in ("R1_m", "R_r", "rho_p", "h0_plus"))
        mg = mu_g[r["table"]] if isinstance(mu_g, dict) else mu_g
        out.append(
            {
                "table": r["table"],
                "liquid": r["liquid"],
                "R1_m": R1,
                "R_r": R_r,
                "rho_p": rho_p,
                "h0_plus": h0,
                "t_ref_s": float(t_ref(R1, lq.mu_l, lq.sigma, R_r)),
                "t_acc_plus": float(t_acc_plus(R1, rho_p, lq.sigma, lq.mu_l, R_r)),
                "t_cross_plus": float(t_cross_plus(h0, R1, rho_p, lq.sigma, lq.mu_l, R_r, mg, rho_g, g)),
                "Oh": float(ohnesorge(R1, lq.mu_l, lq.sigma, lq.rho_l, R_r)),
            }
        )
    return pd.DataFrame(out, columns=TABLE_COLUMNS)


def printed_half_unit(text: str) -> float:
    """Half a unit in the last significant printed digit of ``text`` ("130" -> 5, "6.55e-3" -> 5e-6).

    Trailing zeros of an integer without a decimal point are taken as not significant.
    """
    s = text.strip().lower()
    mant, _, exp = s.partition("e")
    e = int(exp) if exp else 0
    if "." in mant:
        place = -len(mant.split(".")[1])
    else:
        digits = mant.lstrip("+-")
        place = len(digits) - len(digits.rstrip("0")) if digits.strip("0") else 0
    return 0.5 * 10.0 ** (place + e)


def matches_printed(value: float, text: str, units: float = 1.0) -> bool:
    """True if ``value`` rounds to the printed ``text`` (within ``units`` half-units of its last digit)."""
    return abs(value - float(text)) <= units * printed_half_unit(text) * (1 + 1e-9)


def analysis_timescales(settings: dict, outdir) -> None:
    """Write timescales.csv (Tables 4.2, 4.3, 5.3 recomputed) and Fig. 4.25 (t_cross+ for water/glycerine).

    ``settings`` (analysis.timescales) is accepted for the common interface; the product has
    no options (defaults: air at 20 degC, g = 9.81 m/s^2).
    """
    from .io import pyplot

    plt = pyplot()

    outdir = Path(outdir)
    write_csv(outdir / "timescales.csv", timescale_table())

    R = np.logspace(-6, -3, 200)  # particle radius [m]
    fig, ax = plt.subplots(figsize=(6, 4.5))
    styles = {"water": "-", "glycerine": "--"}
    colours = {1000: "C0", 2500: "C1", 5000: "C3"}
    for key, ls in styles.items():
        lq = LIQUIDS[key]
        for rho_p, c in colours.items():
            for h0, lw in ((0.01, 1.0), (0.1, 2.2)):
                y = t_cross_plus(h0, R, rho_p, lq.sigma, lq.mu_l)
                ax.loglog(R * 1e6, y, ls, color=c, lw=lw, label=f"{lq.name}, rho_p={rho_p}, h0+={h0}")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.text(600, 1.5, "t+ = 1", fontsize=8, ha="right")
    ax.set_xlabel("particle radius R [um]")
    ax.set_ylabel("t_cross+ (4.24)")
    ax.set_title("Fig. 4.25: film-crossing time, Stokes settling in air")
    ax.set_ylim(1e-6, 1e8)
    ax.legend(fontsize=6, ncol=2, loc="upper right")
    ax.grid(True, which="both", alpha=0.3)
    save_figure(fig, outdir / "figures" / "fig4_25_t_cross.png")
