"""LIGGGHTS inputs for fix wet/bridge: the fix line from a closure, and scene templates.

Templates live in ``templates/liggghts/`` (``${name}`` placeholders, see
:mod:`wetbridge.templating`). Units are SI throughout. The contact law is the linear
spring-dashpot with Coulomb slider of chapter 6 (6.3-6.4: ``hooke/stiffness`` with absolute
damping, Table 6.2 values by default); no rolling friction.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

from .. import closures
from ..templating import TEMPLATES, fmt, render_file
from .runner import DemError

TEMPLATE_DIR = TEMPLATES / "liggghts"

#: the one list of the closure constants' names (keys of ``Closure.dem_constants()``), shared with
#: the C++ fix: src/liggghts/closure_keys.def, which the fix's keyword parser and its kernels'
#: ``Closure`` struct include as an X-macro
CLOSURE_KEYS_FILE = Path(__file__).resolve().parents[2] / "liggghts" / "closure_keys.def"
CLOSURE_KEYS = re.findall(r"^WB_CLOSURE_KEY\((\w+)\)", CLOSURE_KEYS_FILE.read_text(), re.M)


def closure_values(closure) -> list:
    """[kind, then the values in the order of CLOSURE_KEYS] from a
    :class:`wetbridge.closures.Closure` (via ``dem_constants()``) or from a dict with the keys
    of ``dem_constants()`` plus ``kind``."""
    if hasattr(closure, "dem_constants"):
        kind, d = closure.kind, closure.dem_constants()
    else:
        d = dict(closure)
        kind = d.get("kind", "mono")
    if kind not in ("mono", "poly"):
        raise DemError(f"closure kind must be mono or poly, got {kind!r}")
    missing = [k for k in CLOSURE_KEYS if k not in d]
    if missing:
        raise DemError(f"closure constants missing {missing}")
    return [kind] + [float(d[k]) for k in CLOSURE_KEYS]


def fix_line(
    model: str,
    surface_tension: float,
    viscosity: float,
    film=None,
    closure=None,
    contact_angle: float = 0.0,
    roughness: float = 0.05,
    capillary: bool = True,
    viscous: bool = True,
    max_bridges: int = 8,
    cutoff_factor: float | None = None,
    form_gap: float = 0.0,
    fix_id: str = "wb",
    group: str = "all",
) -> str:
    """The ``fix ... wet/bridge`` command. ``film``: h0+ for all atoms, or a list (one per type).
    ``closure``: Closure or dem_constants dict (models B and C; default: the published mono closure,
    data/published_closures.yaml), written as ``closure KIND NAME VALUE ...`` by CLOSURE_KEYS."""
    if model not in ("A", "B", "C"):
        raise DemError(f"dem model must be A, B or C, got {model!r}")
    if surface_tension < 0 or viscosity < 0:
        raise DemError("surface_tension and viscosity must be >= 0")
    if model == "C" and (surface_tension <= 0 or viscosity <= 0):
        raise DemError("model C needs surface_tension > 0 and viscosity > 0 (t_ref = R mu/sigma, 6.12)")
    if not 0.0 <= contact_angle <= math.pi / 2:
        raise DemError(f"contact_angle must be in [0, pi/2] rad, got {contact_angle}")
    parts = [f"fix {fix_id} {group} wet/bridge model {model}",
             f"surface_tension {fmt(float(surface_tension))}", f"viscosity {fmt(float(viscosity))}",
             f"contact_angle {fmt(float(contact_angle))}", f"roughness {fmt(float(roughness))}",
             f"capillary {'yes' if capillary else 'no'}", f"viscous {'yes' if viscous else 'no'}",
             f"max_bridges {int(max_bridges)}", f"form_gap {fmt(float(form_gap))}"]
    if film is not None:
        if isinstance(film, (list, tuple)):
            parts.append("film_type " + " ".join(fmt(float(h)) for h in film))
        else:
            parts.append(f"film {fmt(float(film))}")
    if model in ("B", "C"):
        vals = closure_values(closure if closure is not None else closures.published("mono"))
        parts.append("closure " + vals[0] + " " + " ".join(f"{k} {fmt(v)}" for k, v in zip(CLOSURE_KEYS, vals[1:])))
    if cutoff_factor is not None:
        parts.append(f"cutoff_factor {fmt(float(cutoff_factor))}")
    return " ".join(parts)


#: Table 6.2 contact parameters (SI)
TABLE_6_2 = {
    "d_p": 1.45e-4, "rho_p": 1600.0, "kn": 2.05, "gamma_n": 3.43e-6, "friction": 0.5,
    "g": 9.81, "v_t": 0.5, "dt": 1.0e-6, "h_eps_over_dp": 0.05,
}


def liquid_from_groups(Bo: float, BoCa: float, d_p: float = TABLE_6_2["d_p"], rho_p: float = TABLE_6_2["rho_p"],
                       v_t: float = TABLE_6_2["v_t"], g: float = TABLE_6_2["g"]) -> tuple[float, float]:
    """(sigma, mu_l) from Bo = 6 sigma/(d_p^2 rho_p g) and BoCa = 6 mu_l v_t/(d_p^2 rho_p g) (6.2.1)."""
    if Bo < 0 or BoCa < 0:
        raise DemError(f"Bo and BoCa must be >= 0, got {Bo}, {BoCa}")
    base = d_p * d_p * rho_p * g / 6.0
    return Bo * base, BoCa * base / v_t


def contact_values(kn=TABLE_6_2["kn"], gamma_n=TABLE_6_2["gamma_n"], friction=TABLE_6_2["friction"], ntypes=1) -> dict:
    """Placeholders of the contact law (k_t = 2/7 k_n, gamma_t = gamma_n)."""
    def pair(v):
        return " ".join([fmt(float(v))] * (ntypes * ntypes))
    return {"ntypes": ntypes, "kn": pair(kn), "kt": pair(2.0 / 7.0 * kn), "gn": pair(gamma_n),
            "gt": pair(gamma_n), "friction": pair(friction)}


def render(template: str, dst, values: dict) -> Path:
    """Render ``templates/liggghts/<template>`` to ``dst``."""
    src = TEMPLATE_DIR / template
    if not src.exists():
        raise DemError(f"no LIGGGHTS template {template!r} in {TEMPLATE_DIR}")
    return render_file(src, dst, values)
