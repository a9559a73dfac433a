"""VTK output for ParaView through meshio: unstructured grids (.vtu) and time series (.pvd).

* :func:`write_vtu` - one meshio mesh, written atomically (:func:`wetbridge.io.atomic_path`).
* :func:`write_series` - a series of meshes ``<stem>/<stem>_NNNN.vtu`` and the ParaView
  collection ``<stem>.pvd`` that names each file with its time; every file atomic, the
  collection written last (a reader never sees a series entry whose file is missing).
* :func:`polyline_mesh` - a curve as line cells (the DNS interface, wetbridge.dns.extract).
* :func:`dem_snapshots` - LIGGGHTS ``dump custom/vtk`` particle snapshots as .vtu with the
  fix wet/bridge per-atom outputs under their own names (:data:`WET_BRIDGE_FIELDS`).
"""
from __future__ import annotations

import re
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from .io import atomic_path, write_text

#: fix wet/bridge per-atom outputs f_ID[1..3] (src/liggghts/fix_wet_bridge.cpp, docs/physics.md §9)
WET_BRIDGE_FIELDS = ("surface_liquid", "bridge_liquid", "bridges")


def write_vtu(path, mesh) -> None:
    """Write a :class:`meshio.Mesh` as VTK XML unstructured grid, atomically."""
    import meshio

    with atomic_path(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtu")


def write_series(outdir, stem: str, frames) -> Path:
    """Write ``frames`` (iterable of (time, meshio.Mesh)) as ``outdir/stem/stem_NNNN.vtu`` and
    the collection ``outdir/stem.pvd``; returns the .pvd path. Files of an earlier, longer
    series with the same stem are removed."""
    outdir = Path(outdir)
    sub = outdir / stem
    entries = []
    for k, (t, mesh) in enumerate(frames):
        name = f"{stem}_{k:04d}.vtu"
        write_vtu(sub / name, mesh)
        entries.append((float(t), f"{stem}/{name}"))
    keep = {Path(f).name for _, f in entries}
    if sub.is_dir():
        for old in sub.glob(f"{stem}_*.vtu"):
            if old.name not in keep:
                old.unlink()
    lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    lines += [f'    <DataSet timestep="{t:.17g}" group="" part="0" file={quoteattr(f)}/>' for t, f in entries]
    lines += ["  </Collection>", "</VTKFile>", ""]
    pvd = outdir / f"{stem}.pvd"
    write_text(pvd, "\n".join(lines))
    return pvd


def read_series(pvd) -> list[tuple[float, Path]]:
    """(time, file) of each entry of a .pvd collection, in file order."""
    import xml.etree.ElementTree as ET

    pvd = Path(pvd)
    root = ET.parse(pvd).getroot()
    return [(float(d.get("timestep")), pvd.parent / d.get("file")) for d in root.iter("DataSet")]


def polyline_mesh(points, point_data: dict | None = None):
    """meshio mesh of the curve through ``points`` ((n, 2) or (n, 3); z = 0 for 2-D) as n - 1 lines."""
    import meshio

    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] not in (2, 3):
        raise ValueError(f"points must be (n, 2) or (n, 3), got shape {p.shape}")
    if p.shape[1] == 2:
        p = np.column_stack([p, np.zeros(len(p))])
    n = len(p)
    cells = [("line", np.column_stack([np.arange(n - 1), np.arange(1, n)]))] if n > 1 else [("vertex", np.arange(n)[:, None])]
    pd_ = {k: np.asarray(v) for k, v in (point_data or {}).items()}
    for k, v in pd_.items():
        if len(v) != n:
            raise ValueError(f"point data {k!r} has {len(v)} values for {n} points")
    return meshio.Mesh(p, cells, point_data=pd_)


def read_liggghts_vtk(path) -> tuple[np.ndarray, dict]:
    """Points and point arrays of a LIGGGHTS ``dump custom/vtk`` legacy ASCII POLYDATA file
    (meshio reads no POLYDATA): (points (n, 3), {name: (n,) or (n, k) array})."""
    tok = Path(path).read_text().split()
    try:
        i = tok.index("POINTS")
        n = int(tok[i + 1])
        points = np.array(tok[i + 3:i + 3 + 3 * n], dtype=float).reshape(n, 3)
        j = tok.index("POINT_DATA")
        if int(tok[j + 1]) != n:
            raise ValueError(f"POINT_DATA {tok[j + 1]} for {n} points")
        data = {}
        if tok[j + 2] == "FIELD":
            k, pos = int(tok[j + 4]), j + 5
            for _ in range(k):
                name, ncomp, ntup = tok[pos], int(tok[pos + 1]), int(tok[pos + 2])
                kind = int if tok[pos + 3] in ("int", "long", "vtktypeint64", "vtktypeint32") else float
                vals = np.array(tok[pos + 4:pos + 4 + ncomp * ntup], dtype=float).astype(kind)
                data[name] = vals.reshape(ntup, ncomp) if ncomp > 1 else vals
                pos += 4 + ncomp * ntup
    except (ValueError, IndexError) as exc:
        raise ValueError(f"{path}: not a LIGGGHTS VTK particle dump ({exc})") from None
    return points, data


def _rename(data: dict, fix_id: str) -> dict:
    """The fix's columns f_ID[1..3] (one array ``f_ID[a-b]`` or one per column) under
    :data:`WET_BRIDGE_FIELDS`; other arrays unchanged."""
    out = {}
    for name, v in data.items():
        m = re.fullmatch(rf"f_{re.escape(fix_id)}\[(\d)(?:-(\d))?\]", name)
        if not m:
            out[name] = v
            continue
        lo = int(m.group(1))
        cols = v.reshape(len(v), -1)
        for c in range(cols.shape[1]):
            k = lo + c
            name = WET_BRIDGE_FIELDS[k - 1] if 1 <= k <= len(WET_BRIDGE_FIELDS) else f"f_{fix_id}_{k}"
            # the bridge count is an integer that the fix stores as a double
            out[name] = np.rint(cols[:, c]).astype(np.int64) if name == "bridges" else cols[:, c]
    return out


def particle_mesh(snapshot, fix_id: str = "wb"):
    """Particles of one LIGGGHTS VTK dump as a meshio mesh of vertex cells, the fix's per-atom
    outputs renamed :data:`WET_BRIDGE_FIELDS` (docs/physics.md §9)."""
    import meshio

    points, data = read_liggghts_vtk(snapshot)
    n = len(points)
    return meshio.Mesh(points, [("vertex", np.arange(n)[:, None])], point_data=_rename(data, fix_id))


def dem_snapshots(post_dir, outdir, stem: str, dt: float, prefix: str, fix_id: str = "wb") -> Path | None:
    """Convert the LIGGGHTS dumps ``post_dir/<prefix><step>.vtk`` to the series ``outdir/stem.pvd``
    + ``outdir/stem/*.vtu`` with times step * dt; None if there is no dump."""
    pat = re.compile(rf"{re.escape(prefix)}(\d+)\.vtk")
    found = [(int(m.group(1)), f) for f in Path(post_dir).glob(f"{prefix}*.vtk") if (m := pat.fullmatch(f.name))]
    if not found:
        return None
    found.sort()
    return write_series(outdir, stem, ((step * dt, particle_mesh(f, fix_id)) for step, f in found))
