"""Test fixture of the LIGGGHTS sandbox tests: a small closed sand surface from an analytic height
field (a known true surface, ~2600 triangles, built in milliseconds instead of a reconstructed
scan), written as binary STL like build_surface's surface.stl (metres, z up, watertight, outward
normals, ground at z = 0, rectangular footprint)."""
from __future__ import annotations

import numpy as np


def hill(x, y, L=(0.06, 0.04), base=0.006, amp=0.008, width=0.012):
    """A Gaussian hill on a flat base: h = base + amp exp(-((x - Lx/3)^2 + (y - Ly/2)^2) / width^2)."""
    return base + amp * np.exp(-((x - L[0] / 3.0) ** 2 + (y - L[1] / 2.0) ** 2) / width**2)


def heightfield_stl(path, height=hill, L=(0.06, 0.04), n=(31, 21)):
    """The solid under z = height(x, y) over [0, Lx] x [0, Ly] down to z = 0: top and bottom grids,
    four side walls; returns the trimesh mesh (checked watertight, normals out)."""
    import trimesh

    nx, ny = n
    gx, gy = np.linspace(0.0, L[0], nx), np.linspace(0.0, L[1], ny)
    X, Y = np.meshgrid(gx, gy, indexing="ij")
    top = np.c_[X.ravel(), Y.ravel(), height(X, Y).ravel()]
    bot = np.c_[X.ravel(), Y.ravel(), np.zeros(X.size)]
    v = np.vstack([top, bot])
    idx = np.arange(nx * ny).reshape(nx, ny)
    faces = []
    for i in range(nx - 1):
        for j in range(ny - 1):
            a, b, c, d = idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]
            faces += [[a, b, c], [a, c, d]]                      # top, up
            o = nx * ny
            faces += [[a + o, c + o, b + o], [a + o, d + o, c + o]]   # bottom, down
    ring = list(idx[:, 0]) + list(idx[-1, 1:]) + list(idx[-2::-1, -1]) + list(idx[0, -2:0:-1])
    o = nx * ny
    for k in range(len(ring)):
        p, q = ring[k], ring[(k + 1) % len(ring)]
        faces += [[p, p + o, q + o], [p, q + o, q]]
    mesh = trimesh.Trimesh(v, np.array(faces), process=True)
    mesh.fix_normals()
    assert mesh.is_watertight and mesh.volume > 0
    mesh.export(str(path), file_type="stl")
    return mesh
