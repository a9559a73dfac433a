"""DEM scenes for fix wet/bridge: a binary wet collision and a small wet bed.

``binary_case`` / ``bed_case`` render a case folder (in.liggghts + contact.in) from
``templates/liggghts``; ``run_binary`` runs a binary case in this process through the
library interface and samples the pair every few steps.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..scaling import film_to_liquid
from ..templating import fmt
from . import inputs
from .runner import DemError, Liggghts


def _common(case: Path, ntypes: int, contact: dict | None) -> dict:
    case.mkdir(parents=True, exist_ok=True)
    cv = inputs.contact_values(ntypes=ntypes, **(contact or {}))
    inputs.render("contact.in.tmpl", case / "contact.in", cv)
    return {"contact_file": "contact.in"}


def binary_case(case, model="C", h1=0.05, h2=0.05, R1=7.25e-5, R2=7.25e-5, D0=0.0, u_rel=0.0,
                sigma=0.0727, mu=1.0e-3, closure=None, dt=1.0e-7, integrate=True, vtk_every=0,
                form_gap=0.0, rho_p=1600.0, contact=None, capillary=True, viscous=True,
                thermo_every=1000, cutoff_factor=None, contact_angle=0.0) -> Path:
    """Two spheres (radii R1, R2, films h1+, h2+ over their own radius) on the x axis with the
    surface gap D0, approaching each other at the relative speed u_rel (each moves at
    u_rel/2 towards the other; u_rel < 0: separating). ``integrate=False`` keeps them fixed
    (bridge filling only). ``contact_angle`` [rad] enters the rupture distance (6.13) and
    Mikami's force (6.14)."""
    case = Path(case)
    if R1 <= 0 or R2 <= 0:
        raise DemError(f"radii must be > 0, got R1={R1}, R2={R2}")
    if dt <= 0:
        raise DemError(f"time step dt must be > 0, got {dt}")
    vals = _common(case, 2, contact)
    x1 = -(R1 + 0.5 * D0)
    x2 = R2 + 0.5 * D0
    ext = 4.0 * (R1 + R2) + abs(D0)
    vals.update(
        xlo=-ext, xhi=ext, ylo=-ext, yhi=ext, skin=0.1 * min(R1, R2), x1=x1, x2=x2, d1=2 * R1, d2=2 * R2,
        rho_p=rho_p, v1=0.5 * u_rel, v2=-0.5 * u_rel, dt=dt, thermo_every=thermo_every,
        integrate="fix integr all nve/sphere" if integrate else "# particles held fixed (no integration)",
        wetbridge_fix=inputs.fix_line(model, sigma, mu, film=[h1, h2], closure=closure, capillary=capillary,
                                      viscous=viscous, form_gap=form_gap, cutoff_factor=cutoff_factor,
                                      contact_angle=contact_angle),
        vtk_dump=(f"dump vtk all custom/vtk {int(vtk_every)} post/binary_*.vtk id type x y z vx vy vz fx fy fz radius "
                  "f_wb[1] f_wb[2] f_wb[3]") if vtk_every else "# no VTK dump",
    )
    inputs.render("binary.in.tmpl", case / "in.liggghts", vals)
    return case / "in.liggghts"


def run_binary(input_file, nsteps: int, sample_every: int = 1, log=None) -> pd.DataFrame:
    """Run a binary case in-process; one row per sample: step, t, gap D, relative speed
    (approach > 0), positions, bridge volume V_b (sum of the two half shares), liquids."""
    input_file = Path(input_file)
    rows = []
    with Liggghts(log=log) as lmp:
        import os

        cwd = os.getcwd()
        os.chdir(input_file.parent)
        try:
            lmp.file(input_file.name)
            dt = lmp.dt
            for k in range(0, nsteps + 1, sample_every):
                if k:
                    lmp.command(f"run {sample_every} pre no post no")
                ids = lmp.atom_array("id")
                order = np.argsort(ids)
                x = lmp.atom_array("x")[order]
                v = lmp.atom_array("v")[order]
                r = lmp.atom_array("radius")[order]
                pa = lmp.fix_peratom("wb")[order]
                D = (x[1, 0] - x[0, 0]) - r[0] - r[1]
                rows.append(dict(step=k, t=k * dt, D=D, u_approach=v[0, 0] - v[1, 0], x1=x[0, 0], x2=x[1, 0],
                                 V_b=pa[0, 1] + pa[1, 1], L1=pa[0, 0], L2=pa[1, 0], bridges=pa[0, 2]))
        finally:
            os.chdir(cwd)
    return pd.DataFrame(rows)


def bed_case(case, model="C", n_side=(10, 10, 10), d_p=1.45e-4, spacing_over_d=1.05, h0=0.05,
             sigma=0.0727, mu=1.0e-3, closure=None, v_rms=0.2, dt=1.0e-7, periodic=True,
             vtk_every=0, thermo_every=1000, capillary=True, viscous=True, max_bridges=8, contact=None,
             cutoff_factor=None, rho_p=1600.0, contact_angle=0.0) -> Path:
    """N = nx ny nz particles of diameter d_p on a cubic lattice (spacing_over_d * d_p),
    random velocities with rms speed v_rms; periodic box or fixed box with walls.
    ``contact_angle`` [rad] as in :func:`binary_case`."""
    case = Path(case)
    nx, ny, nz = (int(n) for n in n_side)
    if min(nx, ny, nz) < 1:
        raise DemError(f"n_side must be >= 1 particles per side, got {n_side}")
    if spacing_over_d <= 1.0:
        raise DemError(f"spacing_over_d must be > 1 (no initial overlap), got {spacing_over_d}")
    vals = _common(case, 1, contact)
    L = spacing_over_d * d_p
    if periodic:
        boundary, walls = "p p p", "# fully periodic"
    else:
        boundary = "f f f"
        wl = []
        for ax, n in zip("xyz", (nx, ny, nz)):
            lo, hi = 0.0, n * L
            wl.append(f"fix w{ax}lo all wall/gran model hooke/stiffness tangential history absolute_damping on primitive type 1 {ax}plane {fmt(lo)}")
            wl.append(f"fix w{ax}hi all wall/gran model hooke/stiffness tangential history absolute_damping on primitive type 1 {ax}plane {fmt(hi)}")
        walls = "\n".join(wl)
    vals.update(
        boundary=boundary, spacing=L, nx=nx, ny=ny, nz=nz, skin=0.1 * d_p, d_p=d_p, rho_p=rho_p,
        v_amp=v_rms, wall_fixes=walls, dt=dt, thermo_every=thermo_every,
        wetbridge_fix=inputs.fix_line(model, sigma, mu, film=h0, closure=closure, capillary=capillary,
                                      viscous=viscous, max_bridges=max_bridges, cutoff_factor=cutoff_factor,
                                      contact_angle=contact_angle)
        if model in ("A", "B", "C") else "# dry",
        thermo_fix="f_wb[1] f_wb[2] f_wb[3] f_wb[4] f_wb[5] f_wb[6]" if model in ("A", "B", "C") else "",
        vtk_dump=(f"dump vtk all custom/vtk {int(vtk_every)} post/bed_*.vtk id type x y z vx vy vz radius "
                  + ("f_wb[1] f_wb[2] f_wb[3]" if model in ("A", "B", "C") else "")) if vtk_every else "# no VTK dump",
    )
    inputs.render("bed.in.tmpl", case / "in.liggghts", vals)
    return case / "in.liggghts"


def liquid_of(h_plus, R):
    """Liquid volume of a film h+ on a sphere of radius R (6.6)."""
    return float(film_to_liquid(h_plus, R))
