"""Point clouds of a sand surface for the virtual sandbox (thesis chapter 7, Sec. 7.2.2):
reading, checking, a synthetic depth-camera scan with a known truth, and cleaning.

* Readers (:func:`read_cloud` dispatches on the suffix): xyz text (``.csv``/``.xyz``/``.txt``,
  comma or whitespace separated, a header line optional; with a header the columns ``x, y, z``
  are used, without one exactly three numeric columns are required), PLY (``ascii``,
  ``binary_little_endian``, ``binary_big_endian``; the ``x y z`` properties of the ``vertex``
  element, other properties and elements ignored) and a height-map image (PNG, 8 or 16 bit grey:
  height = grey / max grey * ``heightmap_height`` m, pixel pitch ``heightmap_pixel`` m, image
  row 0 at the far edge y = max; a ``heightmap_nodata`` grey level marks holes).
  Writers for the same formats (:func:`write_csv`, :func:`write_ply`, :func:`write_heightmap`)
  serve the tests and users who want to export a synthetic scan.
* :func:`check_cloud`: non-finite rows dropped and counted (or refused), too few points refused,
  a degenerate cloud (no extent, or all points on one line: no footprint) refused, each with a
  message that says what was found. Large clouds are reduced by :func:`voxel_downsample`
  (the mean point of each occupied voxel; the voxel edge grows until at most ``max_points``
  remain), which is O(n log n) in numpy: 10^7 points from a binary PLY took 13 s CPU from the
  file to the written surface (69 s wall on the shared, loaded 2-core machine), of which the
  down-sampling ~10 s (scripts/bench_sandbox_surface.py --big 10000000); reading the same
  points from a 297 MB CSV takes 2.5 s CPU more (6.7 s wall), from the PLY 0.15 s.
* :func:`synthetic_scan`: a landscape height field over a rectangle (two hills, a lake basin,
  raised letters, as the "TUG" sand logo of Fig. 7.5) seen by a depth camera above it: a grid of
  perspective rays, the first hit of each ray on the surface, depth noise along the ray, dropped
  patches (holes) and random drop-outs, flying-pixel outliers along the ray, and the whole cloud
  tilted and offset (the camera is not aligned with the sandbox). Seeded: the same settings give
  the same cloud. The truth (height function, tilt, offset) is returned with it.
* Cleaning (:func:`clean`): statistical outlier removal (mean distance to the k nearest
  neighbours more than ``outlier_std_ratio`` standard deviations above the mean of all points,
  and more than twice their median, is an outlier), the ground plane fitted by RANSAC (plane through 3 random points, most points within
  the threshold wins; then a least-squares refit on its inliers), the cloud rotated (the smallest
  rotation taking the plane normal onto +z) and translated so that the ground is z = 0, z up, and
  the footprint's corner at x = y = 0; then a local median filter (points further than
  ``local_mad_ratio`` robust standard deviations, and further than the RANSAC threshold plus
  1.5 x the local slope's height change over a cell, from the median height of their cell are
  removed) and normals by PCA over the k nearest neighbours (scipy cKDTree), oriented up.

Length unit: metres everywhere. The ground plane is the dominant flat level of the sand: a
landscape must be flat over a good part of its area (the RANSAC plane is the one most points lie
on), as a sandbox is between its hills and basins.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io import atomic_path
from ..schema_defaults import stage_defaults


class CloudError(ValueError):
    """A point cloud that cannot be used, with the reason."""


# --------------------------------------------------------------------------------------------
# readers and writers
# --------------------------------------------------------------------------------------------

def read_cloud(path, *, heightmap_pixel: float = 1e-4, heightmap_height: float = 5e-3,
               heightmap_nodata: int | None = None) -> np.ndarray:
    """The points (n, 3) of a cloud file (format from the suffix: .csv .xyz .txt .ply .png)."""
    path = Path(path)
    if not path.is_file():
        raise CloudError(f"point cloud {path}: no such file")
    suffix = path.suffix.lower()
    if suffix in (".csv", ".xyz", ".txt"):
        return read_csv(path)
    if suffix == ".ply":
        return read_ply(path)
    if suffix == ".png":
        return read_heightmap(path, pixel=heightmap_pixel, height=heightmap_height,
                              nodata=heightmap_nodata)
    raise CloudError(f"point cloud {path}: unknown format {suffix!r} (allowed: .csv .xyz .txt .ply .png)")


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def read_csv(path) -> np.ndarray:
    """xyz text: comma or whitespace separated; a header line optional (then columns x, y, z).
    Entries that are not numbers become NaN (counted and dropped, or refused, by check_cloud)."""
    import pandas as pd

    path = Path(path)
    with open(path, "r", errors="replace") as f:
        first = ""
        for line in f:
            if line.strip() and not line.lstrip().startswith("#"):
                first = line.strip()
                break
    if not first:
        raise CloudError(f"point cloud {path}: empty (no data rows)")
    sep = "," if "," in first else r"\s+"
    tokens = [t.strip() for t in re.split(sep, first) if t.strip()]
    header = not all(_is_number(t) for t in tokens)
    try:
        frame = pd.read_csv(path, sep=sep, header=0 if header else None, comment="#",
                            engine="c",
                            skip_blank_lines=True, dtype=None if header else np.float64)
    except (ValueError, pd.errors.ParserError) as e:
        raise CloudError(f"point cloud {path}: not a table of numbers ({e})") from None
    if header:
        cols = {str(c).strip().lower(): c for c in frame.columns}
        missing = [c for c in "xyz" if c not in cols]
        if missing:
            raise CloudError(f"point cloud {path}: header {list(frame.columns)} has no column(s) "
                             f"{missing} (needs x, y, z)")
        frame = frame[[cols["x"], cols["y"], cols["z"]]]
    elif frame.shape[1] != 3:
        raise CloudError(f"point cloud {path}: {frame.shape[1]} columns without a header "
                         "(needs exactly 3: x y z, or a header naming x, y, z)")
    try:
        pts = frame.to_numpy(dtype=np.float64)
    except (ValueError, TypeError):
        pts = frame.apply(pd.to_numeric, errors="coerce").to_numpy(dtype=np.float64)
    if len(pts) == 0:
        raise CloudError(f"point cloud {path}: empty (header only)")
    return pts


_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2",
              "int16": "i2", "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4",
              "uint": "u4", "uint32": "u4", "float": "f4", "float32": "f4", "double": "f8",
              "float64": "f8"}


def read_ply(path) -> np.ndarray:
    """The x, y, z of the ``vertex`` element of a PLY file (ascii or binary)."""
    path = Path(path)
    with open(path, "rb") as f:
        if f.readline().strip() != b"ply":
            raise CloudError(f"point cloud {path}: not a PLY file (no 'ply' magic line)")
        fmt, elements, cur = None, [], None
        while True:
            line = f.readline()
            if not line:
                raise CloudError(f"point cloud {path}: PLY header without end_header")
            words = line.decode("ascii", "replace").split()
            if not words or words[0] in ("comment", "obj_info"):
                continue
            if words[0] == "format":
                fmt = words[1]
            elif words[0] == "element":
                cur = {"name": words[1], "count": int(words[2]), "props": []}
                elements.append(cur)
            elif words[0] == "property":
                if cur is None:
                    raise CloudError(f"point cloud {path}: PLY property before any element")
                if words[1] == "list":
                    cur["props"].append(("list", words[2], words[3], words[4]))
                else:
                    if words[1] not in _PLY_TYPES:
                        raise CloudError(f"point cloud {path}: PLY type {words[1]!r} unknown")
                    cur["props"].append((words[2], _PLY_TYPES[words[1]]))
            elif words[0] == "end_header":
                break
        offset = f.tell()
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise CloudError(f"point cloud {path}: PLY format {fmt!r} unknown")
    if not elements or elements[0]["name"] != "vertex":
        raise CloudError(f"point cloud {path}: PLY without a leading 'vertex' element")
    vert = elements[0]
    names = [p[0] for p in vert["props"]]
    missing = [c for c in "xyz" if c not in names]
    if missing:
        raise CloudError(f"point cloud {path}: PLY vertex has no propert(y/ies) {missing} "
                         f"(has {names})")
    if any(p[0] == "list" for p in vert["props"]):
        raise CloudError(f"point cloud {path}: PLY vertex with list properties is not supported")
    n = vert["count"]
    if n == 0:
        raise CloudError(f"point cloud {path}: empty (PLY with 0 vertices)")
    if fmt == "ascii":
        import pandas as pd

        frame = pd.read_csv(path, sep=r"\s+", header=None, skiprows=_header_lines(path),
                            nrows=n, usecols=range(len(names)), engine="c")
        if len(frame) < n:
            raise CloudError(f"point cloud {path}: PLY says {n} vertices, the file has {len(frame)}")
        frame.columns = names
        return frame[["x", "y", "z"]].to_numpy(dtype=np.float64)
    endian = "<" if fmt == "binary_little_endian" else ">"
    dtype = np.dtype([(name, endian + t) for name, t in vert["props"]])
    size = path.stat().st_size - offset
    if size < n * dtype.itemsize:
        raise CloudError(f"point cloud {path}: PLY says {n} vertices of {dtype.itemsize} bytes, "
                         f"the file has {size} bytes of data")
    rec = np.fromfile(path, dtype=dtype, count=n, offset=offset)
    return np.column_stack([rec["x"], rec["y"], rec["z"]]).astype(np.float64)


def _header_lines(path) -> int:
    with open(path, "rb") as f:
        for k, line in enumerate(f, 1):
            if line.strip() == b"end_header":
                return k
    return 0


def read_heightmap(path, *, pixel: float, height: float, nodata: int | None = None) -> np.ndarray:
    """Points of a grey height map: one per pixel (except ``nodata`` pixels)."""
    from PIL import Image

    if not (pixel > 0 and height > 0):
        raise CloudError(f"height map {path}: heightmap_pixel and heightmap_height must be > 0 "
                         f"(got {pixel}, {height})")
    with Image.open(path) as im:
        if im.mode in ("I;16", "I;16B", "I;16L", "I"):
            g = np.asarray(im, dtype=np.float64)
            full = 65535.0
        else:
            g = np.asarray(im.convert("L"), dtype=np.float64)
            full = 255.0
    if g.ndim != 2 or g.size == 0:
        raise CloudError(f"height map {path}: not a 2-D grey image")
    rows, cols = g.shape
    yy, xx = np.meshgrid((rows - 1 - np.arange(rows)) * pixel, np.arange(cols) * pixel, indexing="ij")
    keep = np.ones_like(g, dtype=bool) if nodata is None else g != nodata
    return np.column_stack([xx[keep], yy[keep], g[keep] / full * height])


def write_csv(path, points, header: bool = True) -> None:
    """xyz CSV, atomically (``x,y,z`` header unless ``header=False``)."""
    with atomic_path(path) as tmp:
        np.savetxt(tmp, np.asarray(points, float), delimiter=",", fmt="%.9g",
                   header="x,y,z" if header else "", comments="")


def write_ply(path, points, binary: bool = True) -> None:
    """PLY of the points (float32 x y z, binary little endian or ascii), atomically."""
    pts = np.asarray(points, dtype="<f4")
    head = ("ply\nformat {} 1.0\ncomment wetbridge.sandbox.scan\nelement vertex {}\n"
            "property float x\nproperty float y\nproperty float z\nend_header\n").format(
        "binary_little_endian" if binary else "ascii", len(pts))
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(head.encode("ascii"))
            if binary:
                f.write(pts.tobytes())
            else:
                np.savetxt(f, pts, fmt="%.9g")


def write_heightmap(path, z, *, height: float, bits: int = 16) -> None:
    """A grey PNG of the height grid ``z`` (row 0 = far edge), grey = z / height * max grey."""
    from PIL import Image

    full = 65535 if bits == 16 else 255
    g = np.clip(np.rint(np.asarray(z, float) / height * full), 0, full)
    im = Image.fromarray(g.astype(np.uint16 if bits == 16 else np.uint8))
    with atomic_path(path) as tmp:
        im.save(tmp, format="PNG")


# --------------------------------------------------------------------------------------------
# checks and down-sampling
# --------------------------------------------------------------------------------------------

def check_cloud(points, *, min_points: int = 100, nonfinite: str = "drop", name: str = "point cloud"):
    """Validate a cloud; returns (points (n, 3) float64, report dict).

    Non-finite rows are dropped and counted (``nonfinite="drop"``) or refused (``"refuse"``).
    Refused: not (n, 3); fewer than ``min_points`` finite points; no extent (all points within
    1e-9 of the largest coordinate of each other); all points on one line (second principal
    extent below 1e-6 of the first: the cloud has no footprint).
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise CloudError(f"{name}: needs an (n, 3) array of x, y, z, got shape {pts.shape}")
    n_read = len(pts)
    if n_read == 0:
        raise CloudError(f"{name}: empty (0 points)")
    finite = np.isfinite(pts).all(axis=1)
    n_bad = int(n_read - finite.sum())
    if n_bad:
        if nonfinite == "refuse":
            raise CloudError(f"{name}: {n_bad} of {n_read} rows have NaN/inf coordinates "
                             "(nonfinite: refuse)")
        if nonfinite != "drop":
            raise CloudError(f"nonfinite: {nonfinite!r} is not one of 'drop', 'refuse'")
        pts = pts[finite]
    if len(pts) < min_points:
        raise CloudError(f"{name}: {len(pts)} finite points (of {n_read} read, {n_bad} NaN/inf), "
                         f"needs at least min_points = {min_points}")
    sub = pts if len(pts) <= 200_000 else pts[np.random.default_rng(0).choice(len(pts), 200_000, replace=False)]
    centred = sub - sub.mean(axis=0)
    s = np.linalg.svd(centred / math.sqrt(len(sub)), compute_uv=False)
    scale = max(1.0, float(np.abs(pts).max()))
    if s[0] <= 1e-9 * scale:
        raise CloudError(f"{name}: degenerate, all {len(pts)} points at one place (no extent)")
    if s[1] <= 1e-6 * s[0]:
        raise CloudError(f"{name}: degenerate, all points on one line (principal extents "
                         f"{s[0]:.3g}, {s[1]:.3g}, {s[2]:.3g} m): no footprint to reconstruct")
    return pts, {"points_read": n_read, "nonfinite_dropped": n_bad}


def voxel_downsample(points, voxel: float) -> np.ndarray:
    """The mean point of each occupied cube of edge ``voxel``."""
    pts = np.asarray(points, dtype=np.float64)
    lo = pts.min(axis=0)
    idx = np.floor((pts - lo) / voxel).astype(np.int64)
    dims = idx.max(axis=0) + 1
    key = (idx[:, 0] * dims[1] + idx[:, 1]) * dims[2] + idx[:, 2]
    _, inv, counts = np.unique(key, return_inverse=True, return_counts=True)
    out = np.empty((len(counts), 3))
    for k in range(3):
        out[:, k] = np.bincount(inv, weights=pts[:, k], minlength=len(counts)) / counts
    return out


def reduce_cloud(points, max_points: int) -> tuple[np.ndarray, float | None]:
    """At most ``max_points`` points by :func:`voxel_downsample`. The first voxel edge is the mean
    spacing of ``max_points`` points over the cloud's footprint; while too many voxels remain,
    the edge is scaled by 1.05 sqrt(voxels / max_points) (a surface's voxel count falls as the
    edge squared), usually once. Returns (points, voxel edge, or None if already small enough)."""
    pts = np.asarray(points, dtype=np.float64)
    if len(pts) <= max_points:
        return pts, None
    ext = np.sort(pts.max(axis=0) - pts.min(axis=0))[::-1]
    voxel = math.sqrt(max(ext[0] * ext[1], 1e-300) / max_points)
    while True:
        out = voxel_downsample(pts, voxel)
        if len(out) <= max_points:
            return out, voxel
        voxel *= 1.05 * math.sqrt(len(out) / max_points)


# --------------------------------------------------------------------------------------------
# synthetic landscape and depth-camera scan
# --------------------------------------------------------------------------------------------

#: Settings of the synthetic scan (lengths in m, fractions of the patch, angles in degrees), from
#: the stage's schema (workflow/schemas/sandbox.schema.yaml ``surface.synthetic``, with each key's
#: meaning); checked by :func:`synthetic_settings`.
SCAN_DEFAULTS = stage_defaults("sandbox", "surface", "synthetic")

# letter strokes as rectangles (x0, x1, y0, y1) in a unit box
_GLYPHS = {
    "T": [(0.0, 1.0, 0.78, 1.0), (0.39, 0.61, 0.0, 1.0)],
    "U": [(0.0, 0.22, 0.0, 1.0), (0.78, 1.0, 0.0, 1.0), (0.0, 1.0, 0.0, 0.22)],
    "G": [(0.0, 0.22, 0.0, 1.0), (0.0, 1.0, 0.78, 1.0), (0.0, 1.0, 0.0, 0.22),
          (0.78, 1.0, 0.0, 0.52), (0.5, 1.0, 0.38, 0.56)],
}


def _smoothstep(t):
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


@dataclass
class Landscape:
    """The true sand surface z = h(x, y) over [0, width] x [0, length], ground level z = 0:
    two Gaussian hills, a lake basin (a smooth quartic bowl) and raised letters with smooth
    edges (smoothstep over ``edge`` of the stroke rectangles)."""
    width: float = SCAN_DEFAULTS["width"]
    length: float = SCAN_DEFAULTS["length"]
    relief: float = SCAN_DEFAULTS["relief"]
    letters: str = SCAN_DEFAULTS["letters"]

    def __post_init__(self):
        w, l, r = self.width, self.length, self.relief
        s = min(w, l)
        self.hills = [(0.25 * w, 0.3 * l, r, 0.11 * s), (0.78 * w, 0.32 * l, 0.6 * r, 0.08 * s)]
        self.lake = (0.52 * w, 0.27 * l, 0.65 * r, 0.17 * s)
        self.letter_height = 0.35 * r
        self.edge = 0.03 * s  # wall width of the letters: ~60 degrees at the default relief
        rects = []
        n = len(self.letters)
        if n:
            box_w, gap = 0.7 * w / n * 0.8, 0.7 * w / n * 0.2
            x = 0.15 * w + gap / 2
            y0, y1 = 0.62 * l, 0.9 * l
            for ch in self.letters.upper():
                if ch not in _GLYPHS:
                    raise CloudError(f"synthetic letters: {ch!r} not available (T, U, G)")
                for a, b, c, d in _GLYPHS[ch]:
                    rects.append((x + a * box_w, x + b * box_w, y0 + c * (y1 - y0), y0 + d * (y1 - y0)))
                x += box_w + gap
        self.rects = rects

    def __call__(self, x, y):
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        z = np.zeros(np.broadcast(x, y).shape)
        for cx, cy, a, sig in self.hills:
            z += a * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * sig * sig))
        cx, cy, d, rad = self.lake
        q = np.clip(1.0 - ((x - cx) ** 2 + (y - cy) ** 2) / rad ** 2, 0.0, None)
        z -= d * q * q
        if self.rects:
            m = np.zeros_like(z)
            e = self.edge
            for x0, x1, y0, y1 in self.rects:
                m = np.maximum(m, _smoothstep((x - x0) / e + 0.5) * _smoothstep((x1 - x) / e + 0.5)
                               * _smoothstep((y - y0) / e + 0.5) * _smoothstep((y1 - y) / e + 0.5))
            z += self.letter_height * m
        return z

    def area(self, n: int = 500, region=None) -> float:
        """Surface area over ``region`` (x0, x1, y0, y1; default the patch) by the midpoint rule
        on an n x n grid of the central-difference gradient (default landscape: n = 500 is within
        3e-4 relative of n = 2000, n = 1000 within 3e-6)."""
        x0, x1, y0, y1 = region or (0.0, self.width, 0.0, self.length)
        hx, hy = (x1 - x0) / n, (y1 - y0) / n
        xs = x0 + (np.arange(n) + 0.5) * hx
        d = 1e-3 * min(hx, hy)
        total = 0.0
        for k in range(0, n, 250):  # in blocks of rows (memory)
            ys = y0 + (np.arange(k, min(n, k + 250)) + 0.5) * hy
            X, Y = np.meshgrid(xs, ys)
            gx = (self(X + d, Y) - self(X - d, Y)) / (2 * d)
            gy = (self(X, Y + d) - self(X, Y - d)) / (2 * d)
            total += np.sqrt(1.0 + gx * gx + gy * gy).sum() * hx * hy
        return float(total)


def rotation_tilt(tilt_deg: float, azimuth_deg: float) -> np.ndarray:
    """Rotation by ``tilt_deg`` about the horizontal axis at ``azimuth_deg`` from x."""
    a = math.radians(azimuth_deg)
    return _axis_angle(np.array([math.cos(a), math.sin(a), 0.0]), math.radians(tilt_deg))


def _axis_angle(axis, angle) -> np.ndarray:
    axis = np.asarray(axis, float)
    axis = axis / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


@dataclass
class Scan:
    """A synthetic scan: ``points`` (n, 3) in the tilted/offset frame, the truth ``landscape``
    (world frame), and the world -> scan frame map p_scan = ``rotation`` @ p_world + ``offset``."""
    points: np.ndarray
    landscape: Landscape
    rotation: np.ndarray
    offset: np.ndarray
    settings: dict = field(default_factory=dict)

    def to_world(self, p_scan):
        return (np.asarray(p_scan, float) - self.offset) @ self.rotation


def synthetic_scan(settings: dict | None = None) -> Scan:
    """A depth-camera scan of :class:`Landscape` (keys and defaults: :data:`SCAN_DEFAULTS`).

    The camera sits ``camera_height`` above the patch centre; its rays go through a regular
    grid of ``rays`` target points on the ground rectangle. Each ray's first hit on the surface
    is found by marching down the ray (40 steps over 2.4 x relief in height) and bisecting the first
    sign change
    (so a letter hides what is behind it, as for a real camera). Hits outside the rectangle are
    cropped (the sandbox walls)."""
    s = synthetic_settings(settings)
    rng = np.random.default_rng(int(s["seed"]))
    land = Landscape(s["width"], s["length"], s["relief"], s["letters"])
    W, L, H = float(s["width"]), float(s["length"]), float(s["camera_height"])
    nx, ny = (int(v) for v in s["rays"])
    tx, ty = np.meshgrid((np.arange(nx) + 0.5) * W / nx, (np.arange(ny) + 0.5) * L / ny)
    tx, ty = tx.ravel(), ty.ravel()
    cam = np.array([W / 2, L / 2, H])
    d = np.column_stack([tx - cam[0], ty - cam[1], np.full_like(tx, -H)])
    d /= np.linalg.norm(d, axis=1)[:, None]
    zmax, zmin = 1.2 * land.relief, -1.2 * land.relief
    t0 = (cam[2] - zmax) / -d[:, 2]           # ray parameter where z = zmax (above everything)
    t1 = (cam[2] - zmin) / -d[:, 2]

    def f(t):
        p = cam + t[:, None] * d
        return p[:, 2] - land(p[:, 0], p[:, 1])

    steps = 40
    lo = t0.copy()
    hi = t1.copy()
    found = np.zeros(len(t0), bool)
    prev = f(lo)
    for k in range(1, steps + 1):
        t = t0 + (t1 - t0) * k / steps
        cur = f(t)
        hit = (~found) & (cur <= 0) & (prev > 0)
        hi[hit] = t[hit]
        lo[hit] = (t0 + (t1 - t0) * (k - 1) / steps)[hit]
        found |= hit
        prev = cur
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        above = f(mid) > 0
        lo = np.where(above, mid, lo)
        hi = np.where(above, hi, mid)
    t = 0.5 * (lo + hi)
    keep = found & (rng.random(len(t)) >= float(s["dropout"]))
    rad = float(s["hole_radius"]) * min(W, L)
    for _ in range(int(s["holes"])):
        hc = rng.random(2) * [W, L]
        keep &= (tx - hc[0]) ** 2 + (ty - hc[1]) ** 2 > rad * rad
    t = t + rng.normal(0.0, float(s["noise"]), len(t))
    n_out = int(round(float(s["outliers"]) * keep.sum()))
    out_idx = rng.choice(np.flatnonzero(keep), n_out, replace=False)
    t[out_idx] += rng.uniform(-1, 1, n_out) * float(s["outlier_range"]) * land.relief
    p = cam + t[:, None] * d
    inside = (p[:, 0] >= 0) & (p[:, 0] <= W) & (p[:, 1] >= 0) & (p[:, 1] <= L)
    p = p[keep & inside]
    R = rotation_tilt(float(s["tilt_deg"]), float(s["tilt_azimuth_deg"]))
    off = np.asarray(s["offset"], float)
    return Scan(p @ R.T + off, land, R, off, s)


def synthetic_settings(settings: dict | None) -> dict:
    """``settings`` over :data:`SCAN_DEFAULTS`, checked (:class:`CloudError` naming the key)."""
    s = dict(SCAN_DEFAULTS)
    unknown = set(settings or {}) - set(s)
    if unknown:
        raise CloudError(f"synthetic: unknown key(s) {sorted(unknown)} (allowed: {sorted(s)})")
    s.update(settings or {})
    _check_scan_settings(s)
    return s


def _check_scan_settings(s: dict) -> None:
    def num(key, lo, hi=None, lo_open=True):
        v = s[key]
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        ok = ok and (v > lo if lo_open else v >= lo) and (hi is None or v < hi)
        if not ok:
            rng = ("> " if lo_open else ">= ") + f"{lo}" + (f" and < {hi}" if hi is not None else "")
            raise CloudError(f"synthetic.{key} = {v!r} must be a number {rng}")

    for key in ("width", "length", "relief", "camera_height"):
        num(key, 0.0)
    for key in ("noise", "hole_radius", "outlier_range", "holes"):
        num(key, 0.0, lo_open=False)
    for key in ("dropout", "outliers"):
        num(key, 0.0, 1.0, lo_open=False)
    num("tilt_deg", -90.0, 90.0)
    num("tilt_azimuth_deg", -360.0, 360.0)
    r, o = s["rays"], s["offset"]
    if not (isinstance(r, (list, tuple)) and len(r) == 2 and all(isinstance(v, int) and v >= 10 for v in r)):
        raise CloudError(f"synthetic.rays = {r!r} must be two integers >= 10 (rays along x, y)")
    if not (isinstance(o, (list, tuple)) and len(o) == 3 and all(isinstance(v, (int, float)) for v in o)):
        raise CloudError(f"synthetic.offset = {o!r} must be three numbers (m)")
    if s["camera_height"] <= 1.2 * s["relief"]:
        raise CloudError(f"synthetic.camera_height = {s['camera_height']!r} must be above 1.2 x relief")
    if not isinstance(s["letters"], str):
        raise CloudError(f"synthetic.letters = {s['letters']!r} must be a string of T, U, G")


# --------------------------------------------------------------------------------------------
# cleaning
# --------------------------------------------------------------------------------------------

def statistical_outliers(points, k: int = 16, std_ratio: float = 3.0) -> np.ndarray:
    """Mask of outliers: mean distance to the k nearest neighbours above mean + std_ratio * std of
    all points' and above twice their median (the second condition keeps the edge of a regular
    scan, whose points see only half their neighbours, when the spread of the distances is tiny)."""
    from scipy.spatial import cKDTree

    dist, _ = cKDTree(points).query(points, k=k + 1)
    m = dist[:, 1:].mean(axis=1)
    return (m > m.mean() + std_ratio * m.std()) & (m > 2.0 * np.median(m))


def pca_normals(points, k: int = 16, up=(0.0, 0.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals (the covariance's smallest eigenvector over the k nearest neighbours),
    oriented with n . up > 0; and the local RMS distance to the neighbourhood's plane."""
    from scipy.spatial import cKDTree

    pts = np.asarray(points, float)
    _, idx = cKDTree(pts).query(pts, k=k)
    nb = pts[idx]
    nb = nb - nb.mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", nb, nb) / k
    w, v = np.linalg.eigh(cov)
    n = v[:, :, 0]
    n *= np.where(n @ np.asarray(up, float) < 0, -1.0, 1.0)[:, None]
    return n, np.sqrt(np.clip(w[:, 0], 0, None))


def fit_plane_ransac(points, threshold: float, iterations: int = 300, seed: int = 1,
                     up=(0.0, 0.0, 1.0)):
    """Ground plane n . p = c by RANSAC (3-point planes, most inliers within ``threshold``),
    refined by least squares on the inliers (twice). Returns (n, c, inlier mask); n . up > 0."""
    pts = np.asarray(points, float)
    rng = np.random.default_rng(seed)
    sub = pts if len(pts) <= 20000 else pts[rng.choice(len(pts), 20000, replace=False)]
    best, best_count = None, -1
    for _ in range(iterations):
        a, b, c = sub[rng.choice(len(sub), 3, replace=False)]
        n = np.cross(b - a, c - a)
        norm = np.linalg.norm(n)
        if norm == 0:
            continue
        n /= norm
        count = int((np.abs((sub - a) @ n) < threshold).sum())
        if count > best_count:
            best, best_count = (n, float(n @ a)), count
    if best is None:
        raise CloudError("ground plane: no three points span a plane")
    n, c = best
    for _ in range(2):
        inl = np.abs(pts @ n - c) < threshold
        q = pts[inl]
        centre = q.mean(axis=0)
        _, _, vt = np.linalg.svd(q - centre, full_matrices=False)
        n = vt[2]
        c = float(n @ centre)
    if n @ np.asarray(up, float) < 0:
        n, c = -n, -c
    return n, c, np.abs(pts @ n - c) < threshold


def rotation_onto_z(n) -> np.ndarray:
    """The smallest rotation taking the unit vector n onto +z."""
    n = np.asarray(n, float) / np.linalg.norm(n)
    ez = np.array([0.0, 0.0, 1.0])
    axis = np.cross(n, ez)
    s = np.linalg.norm(axis)
    if s < 1e-15:
        return np.eye(3) if n[2] > 0 else np.diag([1.0, -1.0, -1.0])
    return _axis_angle(axis, math.atan2(s, float(n @ ez)))


@dataclass
class CleanCloud:
    """The cleaned, aligned cloud: ``points`` (ground z = 0, z up, footprint from x = y = 0),
    ``normals``; ``transform`` (4 x 4) maps input-frame points to this frame;
    ``footprint`` (x0, x1, y0, y1) and a ``report`` of the counts and the fit."""
    points: np.ndarray
    normals: np.ndarray
    transform: np.ndarray
    footprint: tuple
    report: dict


def clean(points, *, up=(0.0, 0.0, 1.0), k: int = 16, outlier_std_ratio: float = 3.0,
          plane_threshold: float | None = None, ransac_iterations: int = 300, seed: int = 1,
          local_mad_ratio: float = 4.0, local_cell: float | None = None) -> CleanCloud:
    """Outliers out, ground plane to z = 0, footprint to the origin, normals (see module doc).

    ``plane_threshold`` (m) defaults to 3 x the median local RMS plane distance of the points
    (their noise), but at least 1e-4 of the cloud's extent. ``local_cell`` (m; default 4 x the
    mean point spacing) is the neighbourhood of the local median filter."""
    pts = np.asarray(points, float)
    n0 = len(pts)
    out = statistical_outliers(pts, k=k, std_ratio=outlier_std_ratio)
    pts = pts[~out]
    ext = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
    if plane_threshold is None:
        _, rms = pca_normals(pts[:: max(1, len(pts) // 20000)], k=k, up=up)
        plane_threshold = max(3.0 * float(np.median(rms)), 1e-4 * ext)
    n, c, inl = fit_plane_ransac(pts, plane_threshold, ransac_iterations, seed, up)
    R = rotation_onto_z(n)
    q = pts @ R.T
    q[:, 2] -= c
    lo = q[:, :2].min(axis=0)
    q[:, :2] -= lo
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = [-lo[0], -lo[1], -c]
    fp = (0.0, float(q[:, 0].max()), 0.0, float(q[:, 1].max()))
    area = fp[1] * fp[3]
    if area <= 0 or min(fp[1], fp[3]) < 1e-6 * max(fp[1], fp[3]):
        raise CloudError(f"point cloud: degenerate footprint {fp[1]:.3g} x {fp[3]:.3g} m after "
                         "levelling (the points lie on a line seen from above)")
    spacing = math.sqrt(area / len(q))
    cell = local_cell or 4.0 * spacing
    keep = _local_median_keep(q, cell, local_mad_ratio, floor=plane_threshold)
    q = q[keep]
    normals, _ = pca_normals(q, k=k, up=(0.0, 0.0, 1.0))
    tilt = math.degrees(math.acos(min(1.0, abs(float(n @ np.asarray(up, float)) / np.linalg.norm(up)))))
    report = {"points_in": n0, "statistical_outliers": int(out.sum()),
              "local_outliers": int((~keep).sum()), "points_out": int(len(q)),
              "plane_normal": n.tolist(), "plane_offset": c, "plane_threshold": plane_threshold,
              "plane_inlier_fraction": float(inl.mean()), "tilt_deg": tilt,
              "mean_spacing": spacing, "local_cell": cell}
    return CleanCloud(q, normals, T, fp, report)


def _local_median_keep(q, cell, ratio, floor):
    """Points within the tolerance of the median z of their cell: ratio x 1.4826 MAD of the
    cell, at least ``floor`` plus the height change over one cell of the slope of the cell
    medians (so that steep walls, where a cell mixes two levels, keep their points)."""
    ij = np.floor(q[:, :2] / cell).astype(np.int64)
    nj = int(ij[:, 1].max()) + 1
    ni = int(ij[:, 0].max()) + 1
    key = ij[:, 0] * nj + ij[:, 1]
    med, mad = grouped_median(key, q[:, 2], mad=True)
    ukey, inv = np.unique(key, return_inverse=True)
    grid = np.full(ni * nj, np.nan)
    grid[ukey] = med
    grid = grid.reshape(ni, nj)
    with np.errstate(invalid="ignore"):
        gi, gj = np.gradient(grid) if min(ni, nj) > 1 else (np.zeros_like(grid), np.zeros_like(grid))
    slope = np.nan_to_num(np.hypot(gi, gj)).ravel()[ukey]   # height change per cell
    tol = np.maximum(ratio * 1.4826 * mad, floor + 1.5 * slope)[inv]
    return np.abs(q[:, 2] - med[inv]) <= tol


def grouped_median(key, values, mad: bool = False):
    """Median (and median absolute deviation) of ``values`` per distinct ``key`` (sorted keys)."""
    order = np.lexsort((values, key))
    k, v = key[order], values[order]
    starts = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])
    counts = np.diff(np.r_[starts, len(k)])
    lo = starts + (counts - 1) // 2
    hi = starts + counts // 2
    med = 0.5 * (v[lo] + v[hi])
    if not mad:
        return med
    dev = np.abs(v - np.repeat(med, counts))
    return med, grouped_median(k, dev)
