"""Sandbox stage: the virtual sandbox of thesis chapter 7 (docs/physics.md §12).

A scanned sand surface is reconstructed into a closed surface ``surface.stl``
(:func:`wetbridge.sandbox.surface.build_surface`); LIGGGHTS pours particles onto it and lets them
settle (:mod:`.case`, :mod:`.run`); a film is put on the particles of a wet region (a spot or
"rain" over a part of the surface) and spreads through ``fix wet/bridge`` bridges while the
surface vibrates; :mod:`.post` writes the outputs under ``results/sandbox/<name>/``:
:data:`OUTPUTS` plus ``particles.pvd`` (ParaView series of the spreading) and the case folders
``settle/`` and ``spread/``. :func:`run_stage` does it for one configuration section (resuming
interrupted runs); :func:`check_config` checks what the schema cannot.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

#: outputs under results/sandbox/<name>/ (besides the surface/ folder)
OUTPUTS = ["summary.json", "bed.json", "front.csv", "saturation.png", "front.png"]
#: outputs of build_surface under results/sandbox/<name>/surface/
SURFACE_OUTPUTS = ["surface.stl", "surface.vtk", "surface.json", "contours.png"]

__all__ = ["OUTPUTS", "SURFACE_OUTPUTS", "check_config", "job_size", "run_stage", "settings"]


def settings(section: dict) -> dict:
    """The section with the schema's defaults filled in (validated; raises ConfigError)."""
    from ..config import validate

    return validate({"sandbox": dict(section, enabled=True)})["sandbox"]


def check_config(section: dict) -> list[str]:
    """Cross-key checks (each message names the key): the name, the size classes (one fraction
    per diameter, summing to 1, size ratio <= 3) and the surface settings. The wet spot's centre
    (fractions of the footprint in [0, 1]) and radius (> 0) are the schema's; whether the region
    holds a particle is known only after settling: :func:`run_stage` records it as failed."""
    from ..config import NAME_PATTERN

    if not section or not section.get("enabled", False):
        return []
    out = []
    name = section.get("name", "demo")
    if not re.fullmatch(NAME_PATTERN, str(name)):
        out.append(f"sandbox.name: {name!r} does not match the name pattern {NAME_PATTERN!r}")
    p = section.get("particles") or {}
    d, f = p.get("diameters", [0.004]), p.get("fractions", [1.0])
    if len(d) != len(f):
        out.append(f"sandbox.particles.fractions: {len(f)} fractions for {len(d)} diameters; allowed: one per diameter")
    elif abs(sum(f) - 1.0) > 1e-9:
        out.append(f"sandbox.particles.fractions: they sum to {sum(f):.12g}; allowed: a sum of 1 (mass fractions)")
    if d and max(d) > 3.0 * min(d):
        out.append(f"sandbox.particles.diameters: size ratio {max(d) / min(d):.3g}; allowed: <= 3 (the "
                   "neighbour skin and the ghost cutoff of fix wet/bridge follow the largest)")
    out += _surface_problems(section.get("surface") or {})
    return out


def _surface_problems(surface: dict) -> list[str]:
    """The surface settings checked by the surface module itself (its settings_with_defaults),
    before any job starts."""
    from .surface import settings_with_defaults

    try:
        settings_with_defaults(surface)
    except ValueError as exc:
        return [f"sandbox.surface: {exc}"]
    return []


#: mesh cost of the surface wall, CPU s per particle-step per triangle: measured on the demo,
#: ~1.3e-6 s per particle-step at 2000 triangles and ~5x that at 15000, i.e. the 5e-7 s of
#: wetbridge.cluster.dem_job plus 4e-10 s per triangle (a linear fit through both points)
MESH_CPU_S_PER_PARTICLE_STEP_TRIANGLE = 4.0e-10


def job_size(section: dict) -> dict:
    """Cluster resources of the sandbox_dem job (``runtime`` min, ``mem_mb``): its particles over
    the steps of the longest settling (settle.t_max) plus the spreading (spread.t_end), each step
    costing dem_job's particle-step plus the mesh cost at ``surface.max_triangles`` (the bound on
    the triangle count, so the runtime stays an upper bound)."""
    from ..cluster import DEM_CPU_S_PER_PARTICLE_STEP, dem_job
    from .case import steps
    from .surface import settings_with_defaults

    s = settings(section)
    n = int(s["particles"]["count"])
    tri = int(settings_with_defaults(s.get("surface") or {})["max_triangles"])
    factor = 1.0 + MESH_CPU_S_PER_PARTICLE_STEP_TRIANGLE * tri / DEM_CPU_S_PER_PARTICLE_STEP
    return dem_job(n, math.ceil(factor * steps(s, float(s["settle"]["t_max"]) + float(s["spread"]["t_end"]))),
                   ranks=int(s.get("nprocs", 1)))


def run_stage(section: dict, outdir, out=None) -> dict:
    """Surface -> pour and settle -> liquid -> spreading -> outputs, for one section; the
    surface is read from ``outdir/surface/surface.stl`` (the sandbox_surface rule)."""
    from . import post
    from .run import settle, spread

    s = settings(section)
    outdir = Path(outdir)
    stl = outdir / "surface" / "surface.stl"
    if not stl.is_file():
        raise FileNotFoundError(f"sandbox {s['name']}: {stl} is missing (the sandbox_surface rule writes it)")
    st = settle(outdir / "settle", s, stl, out=out)
    bed = post.bed_report(outdir / "settle", s, stl, st)
    if st["status"] != "settled":
        return post.write_failed(outdir, s, st, bed)
    wet = post.wet_set(outdir / "settle", s, stl, st)
    if not len(wet):
        q = s["liquid"]
        where = (f"spot centre {q['centre']} radius {q['radius']} m" if q["region"] == "spot"
                 else f"rain_share {q['rain_share']}")
        return post.write_failed(outdir, s, {**st, "status": "failed", "reason": (
            f"sandbox.liquid: the wet region ({where}) holds no particle of the settled bed "
            "(move liquid.centre, enlarge liquid.radius or liquid.rain_share)")}, bed)
    sp = spread(outdir / "spread", s, stl, outdir / "settle" / "restart.liggghts", wet, st["step"], out=out)
    return post.write_outputs(outdir, s, stl, st, bed, sp, wet)
