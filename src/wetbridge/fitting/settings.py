"""Settings of the closures stage: the defaults of the ``closures`` config section (from
workflow/schemas/closures.schema.yaml), the published filling rate a per kind (from
data/published_closures.yaml, via :mod:`wetbridge.closures`), the closures fitted per kind with
their thesis equations, and the cross-key checks the schema cannot express.

To add a closure formula: its block in the closure-file format (:mod:`wetbridge.closures`) and
its published constants (data/published_closures.yaml); here a row in :data:`CLOSURES` and
:data:`EQUATIONS`; its y and block in :func:`wetbridge.fitting.tables.fit_closures`; its figure in
:data:`wetbridge.fitting.runner.CLOSURE_FIGURES` (drawn by :mod:`wetbridge.fitting.plots`).
"""
from __future__ import annotations

import json

from .. import closures
from ..schema_defaults import stage_defaults

#: published filling rate a_i per kind: 0.025 (chapter 4, sec. 4.4.2), 0.01 (chapter 5, sec. 5.4.2)
PUBLISHED_A = {kind: closures.published(kind).a for kind in closures.KINDS}

#: defaults of the closures config section that the fits use (the case list and folder are the rules')
DEFAULTS = stage_defaults("closures", drop=("enabled", "cases", "dns_dir"))

#: the closures fitted across a sweep, per kind: name -> (label, default m, n, powers)
CLOSURES = {
    "mono": {
        "stage1": ("K_V1 = V_b0+/(h0+)^n", 0.0, "search", (0, 1)),
        "stage1_geometric": ("V_b0+/V_bgII+ = (h0+)^n K_V2", 0.0, "search", (0, 1)),
        "phi_m": ("phi_m = (phi_m1+phi_m2)/2 = c (h0+)^n (1 + k s)", 0.0, "search", (0, 1)),
    },
    "poly": {
        "stage1": ("K_v1 = V_b0+/(R_r^m (h0+)^n)", "search", "search", (0, 1)),
        "stage1_geometric": ("V_b0+/V_bg+ = R_r^m (h0+)^n K_v2", "search", "search", (0, 2)),
        "phi_m1": ("K_phi_m1 = phi_m1/(R_r^m (h0+)^n)", "search", "search", (0, 1)),
        "phi_m2": ("K_phi_m2 = phi_m2/(R_r^m (h0+)^n)", "search", "search", (0, 1)),
    },
}

#: thesis equations of each closure, per kind
EQUATIONS = {
    "mono": {"stage1": "4.14-4.15", "stage1_geometric": "4.16-4.17", "phi_m": "4.18-4.19, 4.21-4.22", "delta_phi": "4.20", "a": "sec. 4.4.2"},
    "poly": {"stage1": "5.10-5.12", "stage1_geometric": "5.14-5.16", "phi_m1": "5.18-5.20", "phi_m2": "5.21-5.23", "a": "sec. 5.4.2"},
}


def settings_with_defaults(settings: dict | None) -> dict:
    out = json.loads(json.dumps(DEFAULTS))
    for k, v in (settings or {}).items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k].update(v)
        else:
            out[k] = v
    return out


def check_config(section: dict) -> list[str]:
    """Cross-key checks of the ``closures`` config section that the schema cannot express."""
    s = settings_with_defaults(section)
    p = []
    if s.get("t_end") is not None and s["t_end"] <= s["t_start"]:
        p.append(f"closures.t_end: must be above t_start ({s['t_end']} <= {s['t_start']})")
    for key in ("m", "n"):
        r = s["search"].get(key)
        if r is not None and (len(r) != 2 or r[0] >= r[1]):
            p.append(f"closures.search.{key}: must be [low, high] with low < high, got {r}")
        elif r is not None and s["search"]["step"] > (r[1] - r[0]):
            p.append(f"closures.search.step: {s['search']['step']} is larger than the range of search.{key} {r}")
    a = s["a"]
    if a.get("mode") in ("free", "shared") and a.get("value") is not None:
        p.append(f"closures.a.value: only used with a.mode = fixed (a.mode is {a['mode']!r}); remove it")
    kind = s["kind"]
    for name, block in (s.get("collapse") or {}).items():
        if name not in CLOSURES.get(kind, {}):
            p.append(f"closures.collapse.{name}: not a {kind} closure; allowed: {sorted(CLOSURES.get(kind, {}))}")
            continue
        powers = block.get("powers")
        if powers is not None and 0 not in powers:
            p.append(f"closures.collapse.{name}.powers: must include 0 (the constant term), got {powers}")
        if kind == "mono" and block.get("m") not in (None, 0, 0.0):
            p.append(f"closures.collapse.{name}.m: must be 0 for kind mono (R_r = 1), got {block.get('m')!r}")
    return p
