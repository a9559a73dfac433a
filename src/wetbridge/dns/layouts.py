"""The DNS mesh layouts (``Scene.mesh_type``): one registry that every stage asks.

Each :class:`MeshLayout` says what the rest of the chain needs to know about a layout: the
function of :mod:`wetbridge.dns.mesh` that builds its blocks, the interFoam it runs with, its
fvSchemes corrections, whether its sphere walls are faceted mesh faces (body-fitted: the
exact sphere is the solid, the wall radius is measured from the mesh) or stair-stepped cut
cells (Cartesian), and whether touching spheres are cut flat (docs/physics.md §2).
:data:`DEFAULT` is the layout the schema (workflow/schemas/dns.schema.yaml, ``mesh_type``)
and config.yaml state: ``bodyfitted``.

Adding a layout: one entry in :data:`LAYOUTS`, its builder in :mod:`wetbridge.dns.mesh`, and
its name in the schema's ``mesh_type`` enum (tests/test_dns_case.py holds the two lists equal).
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class MeshLayout:
    name: str
    builder: str            # function of wetbridge.dns.mesh: (scene, ring_radius) -> Layout
    solver: str             # "patched" (build/openfoam/bin/interFoam) | "stock" (/usr/bin/interFoam)
    solver_note: str        # the solver line of the hand-run Allrun
    faceted_walls: bool     # walls are mesh faces on the spheres (else stair-stepped cut cells)
    flattens_contact: bool  # touching spheres (S < flatten dx) are cut flat at x = -+flatten dx
    laplacian: str          # fvSchemes laplacianSchemes default
    sn_grad: str            # fvSchemes snGradSchemes default


#: the layouts, in the order error messages list them
LAYOUTS: dict[str, MeshLayout] = {m.name: m for m in (
    # rectangles, orthogonal: no non-orthogonal correction
    MeshLayout("cartesian", builder="cartesian_layout", solver="stock",
               solver_note="the stock interFoam (Cartesian mesh)", faceted_walls=False,
               flattens_contact=False, laplacian="Gauss linear corrected", sn_grad="corrected"),
    # up to ~74 deg non-orthogonality at the multi-block junctions: ``limited corrected 0.5``
    # keeps it stable with 3x lower spurious currents than the fully corrected scheme
    # (measured on the two-sphere wedge, t+ = 2)
    MeshLayout("bodyfitted", builder="bodyfitted_layout", solver="patched",
               solver_note="the patched interFoam (body-fitted mesh; README, Known limits)", faceted_walls=True,
               flattens_contact=True, laplacian="Gauss linear limited corrected 0.5",
               sn_grad="limited corrected 0.5"),
)}

#: the one default layout (the schema's and config.yaml's)
DEFAULT = "bodyfitted"
NAMES = tuple(LAYOUTS)


def problem(name) -> str | None:
    """Why ``name`` is not a mesh layout, or None."""
    if name in LAYOUTS:
        return None
    return f"mesh_type={name!r} not allowed; allowed: one of {list(NAMES)}"


def get(name: str | None = None) -> MeshLayout:
    """The layout ``name`` (None: :data:`DEFAULT`); ValueError naming the allowed ones."""
    name = DEFAULT if name is None else name
    why = problem(name)
    if why:
        raise ValueError(why)
    return LAYOUTS[name]


def of(scene) -> MeshLayout:
    """The layout of a Scene or of a scene dict (case.json; a dict without ``mesh_type``: the default)."""
    name = scene.get("mesh_type", DEFAULT) if isinstance(scene, dict) else scene.mesh_type
    return get(name)
