"""Analysis stage: tables and figures that need no external solver (docs/physics.md §4, §7, §8).

Each product is made by ``wetbridge.<module>.analysis_<product>(settings, outdir)``, which
writes exactly the files listed in :data:`PRODUCT_OUTPUTS` (relative to ``outdir``)
atomically through :mod:`wetbridge.io`.
"""
from __future__ import annotations

import importlib
from pathlib import Path

#: product -> files it writes below results/analysis/
PRODUCT_OUTPUTS = {
    "timescales": ["timescales.csv", "figures/fig4_25_t_cross.png"],
    "geometry": [
        "geometry.csv",
        "figures/fig4_5_typeI_vs_typeII.png",
        "figures/fig4_6_separation.png",
        "figures/fig4_7_typeII_separation.png",
        "figures/fig5_3_poly_liquid.png",
        "figures/fig5_4_poly_Rr.png",
    ],
    "rupture_work": ["rupture_work.csv", "figures/fig6_3_contact_force.png", "figures/fig6_4_rupture_work.png"],
    "collisions": [
        "approach.csv",
        "binary_collision.csv",
        "figures/fig4_26_approach_distance.png",
        "figures/fig4_27_approach_velocity.png",
        "figures/fig6_1_binary_collision.png",
        "figures/fig6_2_bridge_forces.png",
    ],
    "capillary_check": ["capillary_check.csv", "figures/capillary_check.png"],
}

#: product -> module that implements analysis_<product>
PRODUCT_MODULE = {
    "timescales": "wetbridge.timescales",
    "geometry": "wetbridge.geometry",
    "rupture_work": "wetbridge.forces",
    "collisions": "wetbridge.collision",
    "capillary_check": "wetbridge.young_laplace",
}


def run(product: str, settings: dict, outdir: str | Path) -> list[Path]:
    if product not in PRODUCT_MODULE:
        raise ValueError(f"unknown analysis product {product!r}; allowed: {sorted(PRODUCT_MODULE)}")
    outdir = Path(outdir)
    module = importlib.import_module(PRODUCT_MODULE[product])
    getattr(module, f"analysis_{product}")(settings, outdir)
    missing = [f for f in PRODUCT_OUTPUTS[product] if not (outdir / f).exists()]
    if missing:
        raise RuntimeError(f"analysis {product} did not write {missing}")
    return [outdir / f for f in PRODUCT_OUTPUTS[product]]


def check_config(section: dict) -> list[str]:
    """Cross-key checks the schema cannot express."""
    problems = []
    for name in ("rupture_work",):
        s = section.get(name, {})
        if s.get("h0_plus_min", 0) >= s.get("h0_plus_max", 1):
            problems.append(f"analysis.{name}.h0_plus_min: must be below h0_plus_max ({s['h0_plus_min']} >= {s['h0_plus_max']})")
    c = section.get("capillary_check", {})
    if c.get("V_plus_min", 0) >= c.get("V_plus_max", 1):
        problems.append(f"analysis.capillary_check.V_plus_min: must be below V_plus_max ({c['V_plus_min']} >= {c['V_plus_max']})")
    return problems
