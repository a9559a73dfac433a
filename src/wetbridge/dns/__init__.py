"""DNS stage (docs/physics.md §2-§3): axisymmetric interFoam cases of two coated spheres.

scene (Scene) -> mesh (blockMeshDict) -> case (templates, initial alpha) -> run (interFoam with
a monitor) -> extract (bridge.csv; the post-processing engineer's module).
"""
from __future__ import annotations


def check_config(section: dict) -> list[str]:
    """Cross-key checks of the ``dns`` section (each scene: R1 <= R2, S >= 0, films, dx/h ...)."""
    from .scene import SceneError, expand_cases

    if not section.get("enabled", False) and not (section.get("cases") or section.get("sweeps")):
        return []
    try:
        scenes = expand_cases(section)
    except SceneError as exc:
        return [f"dns: {exc}"]
    except TypeError as exc:
        return [f"dns: {exc}"]
    problems = []
    if section.get("enabled", False) and not scenes:
        problems.append("dns: enabled but no cases: give dns.cases (a table) or dns.sweeps (grids)")
    from .mesh import MeshError, layout

    from .run import SolverUnavailable, interfoam_binary

    for s in scenes:
        if s.mesh_type == "bodyfitted":
            try:
                interfoam_binary("bodyfitted")
            except SolverUnavailable as exc:
                problems.append(f"dns: case {s.name!r}: {exc}")
        try:
            layout(s)
        except (MeshError, ValueError) as exc:
            problems.append(f"dns: case {s.name!r}: {exc}")
    return problems
