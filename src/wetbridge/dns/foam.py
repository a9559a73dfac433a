"""OpenFOAM files in and out: the one place that knows their formats (docs/physics.md §2-§3).

Writing
    Dictionaries and function-object entries from templates/openfoam (``dicts/``, ``functions/``,
    the case and mesh trees; :mod:`wetbridge.templating`, ``${name}`` placeholders), fields
    (:func:`write_field`: a nonuniform scalar internal field), and single entries of a written
    dictionary (:func:`set_entry`: the run monitor's stopAt / writeInterval). Every file is
    written atomically (wetbridge.io): the solver never reads a half-written one.
Reading
    ASCII polyMesh (points, optionally gzipped; faces, owner, boundary): :func:`read_points`,
    :func:`read_poly_mesh`, the wedge's back-face quadrilaterals and the sphere-wall patches;
    time directories (:func:`time_dirs`: of a case or of a function object's output);
    function-object tables (``.dat`` of surfaceFieldValue, volFieldValue, fieldMinMax; probes);
    ``setFormat raw`` sets; the interFoam log (time steps, CPU and wall seconds, Courant numbers,
    alpha bounds).

foamlib 1.7.10 was measured against these readers (scripts/bench_foam_io.py, 2026-12-17, shared
2-core machine): the same numbers from the ASCII points, faces, owner and alpha.water, but the
polyMesh 1.4-2.5x slower (Fig. 4.10 scene, 11.8k cells: 109 vs 275 ms; 70.7k cells: 1.40 vs
2.33 s), the points alone 0.9-1.5x; it reads binary meshes and fields (this module does
not: the cases are written ASCII), but not the surfaceFieldValue / volFieldValue tables or the
log (decode errors), gives fieldMinMax tables and raw sets as flat token tuples, and drops the
sampling plan's comment line of controlDict. It is therefore not used.
"""
from __future__ import annotations

import gzip
import math
import os
import re
from pathlib import Path

import numpy as np
import pandas as pd

from ..io import write_text
from ..templating import TEMPLATES, render_text

OPENFOAM_TEMPLATES = TEMPLATES / "openfoam"


class FoamFormatError(ValueError):
    """An OpenFOAM file this module cannot read (binary, truncated, wrong columns)."""


# ----------------------------------------------------------------------------- writing
def render(template: str, /, **values) -> str:
    """templates/openfoam/``template``.tmpl with ``values`` substituted."""
    path = OPENFOAM_TEMPLATES / f"{template}.tmpl"
    return render_text(path.read_text(), values, str(path.relative_to(TEMPLATES)))


def entry(template: str, /, **values) -> str:
    """A dictionary entry (function object, set) from templates/openfoam/``template``.tmpl,
    without the file's final newline (entries are joined with newlines)."""
    text = render(template, **values)
    return text[:-1] if text.endswith("\n") else text


def scalar_list(values) -> str:
    """``nonuniform List<scalar>`` of ``values`` (10 significant digits)."""
    body = "\n".join(f"{a:.10g}" for a in values)
    return f"nonuniform List<scalar>\n{len(values)}\n(\n{body}\n)"


def write_field(case_dir: str | Path, field: str, values, time: str = "0") -> Path:
    """``<time>/<field>`` of a case from templates/openfoam/``<field>``.tmpl with the internal
    field ``values`` (one per cell)."""
    path = Path(case_dir) / time / field
    write_text(path, render(field, internalField=scalar_list(values)))
    return path


def set_entry(path: str | Path, key: str, value: str, count: int = 0) -> bool:
    """Set the top-level entry ``key`` of the dictionary at ``path`` to ``value`` (the line
    becomes ``key`` padded to 16 columns, ``value;``); True if the file changed."""
    path = Path(path)
    text = path.read_text()
    new = re.sub(rf"^{re.escape(key)}\s+[^;]+;", f"{key:<15} {value};", text, count=count, flags=re.M)
    if new != text:
        write_text(path, new)
    return new != text


# ----------------------------------------------------------------------------- time directories
def time_dirs(root: str | Path) -> list[tuple[float, Path]]:
    """(time, directory) of the directories of ``root`` named by a number, in time order: the
    time directories of a case, or the start-time folders of a function object's output
    (``postProcessing/<name>/<startTime>``); [] if ``root`` is no directory."""
    root = Path(root)
    out = []
    if root.is_dir():
        for p in root.iterdir():
            if p.is_dir():
                try:
                    out.append((float(p.name), p))
                except ValueError:
                    continue
    return sorted(out)


# ----------------------------------------------------------------------------- polyMesh
def _text(path: Path) -> str:
    return gzip.open(path, "rt").read() if path.name.endswith(".gz") else path.read_text(errors="replace")


def read_list(path: str | Path, text: str | None = None) -> tuple[int, str]:
    """(count, body text) of an ASCII OpenFOAM list file (points, faces, owner, a field's list)."""
    text = _text(Path(path)) if text is None else text
    i = text.index("FoamFile")
    j = text.index("}", i)
    body = text[j + 1:]
    k = 0  # the list starts with the count followed by '('
    while True:
        k = body.index("(", k)
        head = body[:k].split()
        if head and head[-1].isdigit():
            break
        k += 1
    n = int(body[:k].split()[-1])
    end = body.rindex(")")
    return n, body[k + 1:end]


def read_points(poly_dir: str | Path) -> np.ndarray:
    """The points (n, 3) of ``constant/polyMesh`` (``points`` or ``points.gz``, ASCII);
    FileNotFoundError without one, :class:`FoamFormatError` for a binary one."""
    poly_dir = Path(poly_dir)
    for name in ("points", "points.gz"):
        p = poly_dir / name
        if p.exists():
            text = _text(p)
            if "binary" in text[:2000]:
                raise FoamFormatError(f"{p}: binary (only ASCII meshes are read)")
            _, body = read_list(p, text)
            return np.array(body.replace("(", " ").replace(")", " ").split(), float).reshape(-1, 3)
    raise FileNotFoundError(f"{poly_dir}/points: missing")


def read_poly_mesh(case_dir: str | Path):
    """(points (n, 3), faces (lists of point numbers), owner, boundary text) of a case's ASCII polyMesh."""
    poly = Path(case_dir) / "constant" / "polyMesh"
    pts = read_points(poly)
    _, ftxt = read_list(poly / "faces")
    faces = []
    for tok in ftxt.split(")"):
        tok = tok.strip()
        if not tok:
            continue
        _, rest = tok.split("(")
        faces.append([int(v) for v in rest.split()])
    _, otxt = read_list(poly / "owner")
    owner = np.array(otxt.split(), int)
    return pts, faces, owner, (poly / "boundary").read_text()


def patch_range(btxt: str, patch: str):
    """(nFaces, startFace) of ``patch`` in a polyMesh boundary file, None if absent."""
    m = re.search(patch + r"\s*\{[^}]*nFaces\s+(\d+);\s*startFace\s+(\d+);", btxt)
    return (int(m.group(1)), int(m.group(2))) if m else None


def patch_points_xr(case_dir: str | Path, patches) -> dict:
    """(x, r) of the points of each wall patch (r = distance from the axis), e.g. the faceted
    sphere walls of a body-fitted mesh; patches that the mesh lacks are left out."""
    pts, faces, _, btxt = read_poly_mesh(case_dir)
    out = {}
    for patch in patches:
        rng = patch_range(btxt, patch)
        if rng is None or rng[0] == 0:
            continue
        ids = sorted({v for f in faces[rng[1]:rng[1] + rng[0]] for v in f})
        out[patch] = np.column_stack([pts[ids, 0], np.hypot(pts[ids, 1], pts[ids, 2])])
    return out


def read_back_faces(case_dir: str | Path):
    """Per cell, the (x, r) corners of its back wedge face (one per cell): array (nCells, 4, 2)."""
    pts, faces, owner, btxt = read_poly_mesh(case_dir)
    rng = patch_range(btxt, "back")
    if rng is None:
        raise ValueError(f"{Path(case_dir) / 'constant' / 'polyMesh'}/boundary: no wedge patch 'back'")
    nb, sb = rng
    ncells = int(owner.max()) + 1
    quads = np.zeros((ncells, 4, 2))
    seen = np.zeros(ncells, bool)
    for f in range(sb, sb + nb):
        fv = faces[f]
        xy = np.column_stack([pts[fv, 0], np.hypot(pts[fv, 1], pts[fv, 2])])
        if len(fv) == 3:
            xy = np.vstack([xy, xy[-1:]])
        elif len(fv) != 4:
            raise ValueError(f"back face {f} has {len(fv)} points")
        quads[owner[f]] = xy
        seen[owner[f]] = True
    if not seen.all():
        raise ValueError(f"{(~seen).sum()} cells without a back face: not a one-layer wedge mesh")
    return quads


def wall_cell_mask(case_dir: str | Path, n_cells: int, patches=("sphere1", "sphere2")) -> np.ndarray:
    """True for the cells that own a face of a sphere wall patch."""
    _, _, owner, btxt = read_poly_mesh(case_dir)
    mask = np.zeros(n_cells, bool)
    for patch in patches:
        rng = patch_range(btxt, patch)
        if rng is not None:
            nf, sf = rng
            mask[np.asarray(owner[sf:sf + nf], dtype=int)] = True
    return mask


# ----------------------------------------------------------------------------- function objects
def read_dat(path: str | Path, column: int = 1):
    """(times, values) of column ``column`` of a function-object .dat file.

    Columns are tab-separated: a vector entry such as fieldMinMax's ``location(min)`` holds
    spaces, so ``max`` of ``mag(U)`` is column 4 (splitting at white space would give the y
    coordinate of the minimum's location there).
    """
    rows = [ln.split("\t") for ln in Path(path).read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    t = np.array([float(r[0]) for r in rows])
    v = np.array([float(r[column]) for r in rows])
    return t, v


def dat_rows(path: str | Path) -> dict:
    """{time: value} of the first two white-space separated columns of a .dat file (a scalar
    function object); rows that do not parse (a half-written last line) are skipped."""
    new = {}
    for line in Path(path).read_text().splitlines():
        s = line.split()
        if not s or s[0].startswith("#"):
            continue
        try:
            new[float(s[0])] = float(s[1])
        except (ValueError, IndexError):
            continue
    return new


def last_dat_value(dat_files: list[Path], column: int = 1) -> tuple[float, float] | None:
    """Last (time, value) row of function-object .dat files (the latest start folder)."""
    best = None
    for f in dat_files:
        try:  # the last few kB only: these files grow by a row every time step
            with open(f, "rb") as fh:
                size = fh.seek(0, os.SEEK_END)
                fh.seek(max(0, size - 8192))
                tail = fh.read().decode(errors="replace")
        except FileNotFoundError:
            continue
        lines = [ln for ln in tail.splitlines()[(1 if size > 8192 else 0):] if ln and not ln.startswith("#")]
        if not lines:
            continue
        parts = lines[-1].split("\t") if column > 1 else lines[-1].split()
        try:
            row = (float(parts[0]), float(parts[column]))
        except (ValueError, IndexError):
            continue
        if best is None or row[0] > best[0]:
            best = row
    return best


def read_probes(path: str | Path):
    """OpenFOAM probes output: (times, values[n_times, n_probes])."""
    rows = [ln.split() for ln in Path(path).read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    data = np.array(rows, float)
    return data[:, 0], data[:, 1:]


def read_raw_set(path: str | Path) -> np.ndarray:
    """A ``setFormat raw`` file with ``axis xyz``: rows x y z value."""
    try:
        data = np.loadtxt(path, comments="#", ndmin=2)
    except ValueError as exc:
        raise FoamFormatError(f"{path}: unreadable raw set ({exc})") from None
    if data.size == 0:
        return np.empty((0, 4))
    if data.shape[1] != 4:
        raise FoamFormatError(f"{path}: expected 4 columns x y z alpha, got {data.shape[1]}")
    return data


# ----------------------------------------------------------------------------- the solver log
_ALPHA_BOUNDS = re.compile(r"^(?:Time = (\S+)|.*Min\(alpha\.water\) = (\S+)\s+Max\(alpha\.water\) = (\S+))", re.M)
LAST_TIME = re.compile(r"^Time = ([-+\d.eE]+)\s*$", re.M)
LAST_CPU = re.compile(r"^ExecutionTime = ([-+\d.eE]+) s", re.M)
_STEP_TIMES = re.compile(r"^Time = ([-+\d.eE]+)\s*$|^ExecutionTime = ([-+\d.eE]+) s\s+ClockTime = ([-+\d.eE]+) s", re.M)
_LOG_LINE = re.compile(r"^(?:(Courant Number mean: (\S+) max: (\S+))|(Interface Courant Number mean: (\S+) max: (\S+))"
                       r"|(deltaT = (\S+))|(Time = (\S+)))\s*$", re.M)


def alpha_extremes(text: str) -> tuple[float, float, float] | None:
    """(time, min, max) of the Min/Max(alpha.water) lines interFoam logs in ``text``: the lowest
    min and highest max over the steps (NaN, once logged, stays: it counts as out of bounds),
    with the time of the last step that set one; None if there is no such line."""
    worst, t = None, float("nan")
    for m in _ALPHA_BOUNDS.finditer(text):
        if m.group(1):
            try:
                t = float(m.group(1))
            except ValueError:
                pass
            continue
        lo, hi = float(m.group(2)), float(m.group(3))
        if worst is None:
            worst = (t, lo, hi)
        elif math.isnan(lo) or math.isnan(hi) or lo < worst[1] or hi > worst[2]:
            worst = (t, lo if (math.isnan(lo) or lo < worst[1]) else worst[1],
                     hi if (math.isnan(hi) or hi > worst[2]) else worst[2])
    return worst


def solver_steps(text: str) -> list[list[tuple[float, float, float]]]:
    """Per run segment of an interFoam log (a resumed run appends a new banner), the list of
    (simulation time, ExecutionTime, ClockTime) after each time step. ExecutionTime is the
    solver's CPU time, ClockTime its wall time, both counted from the segment's start."""
    segments = re.split(r"^(?=/\*-+\*\\\s*$)", text, flags=re.M) if "/*-" in text else [text]
    out = []
    for seg in segments:
        steps, t = [], None
        for m in _STEP_TIMES.finditer(seg):
            if m.group(1) is not None:
                t = float(m.group(1))
            elif t is not None:
                steps.append((t, float(m.group(2)), float(m.group(3))))
                t = None
        if steps:
            out.append(steps)
    return out


def cpu_seconds(text: str) -> float:
    """Solver CPU seconds of an interFoam log: the last ExecutionTime of each run segment, summed
    (nan if no step finished)."""
    segs = solver_steps(text)
    return float(sum(s[-1][1] for s in segs)) if segs else float("nan")


def parse_log(text: str, deltaT0: float | None = None):
    """Per time step of an interFoam log: a DataFrame with columns ``time``, ``deltaT``,
    ``co_max``, ``alpha_co_max`` (the Courant numbers printed before the step, i.e. of the
    velocities at its start with the PREVIOUS deltaT), ``deltaT_prev`` and ``co_max_new`` /
    ``alpha_co_max_new`` (the same velocities with the step's own deltaT: the number the
    adjustable time step limits to maxCo / maxAlphaCo).

    With a fixed time step interFoam prints no ``deltaT =`` line; the step is then the time
    difference (first step: ``deltaT0``). Non-finite Courant numbers ("nan") are kept as NaN.
    Lines of a resumed run's earlier part are included (the log is appended).
    """
    rows, cur = [], {}
    for m in _LOG_LINE.finditer(text):
        if m.group(1):
            cur = {"co_max": float(m.group(3))}
        elif m.group(4):
            cur["alpha_co_max"] = float(m.group(6))
        elif m.group(7):
            cur["deltaT"] = float(m.group(8))
        else:
            try:
                cur["time"] = float(m.group(10))
            except ValueError:
                continue
            rows.append(cur)
            cur = {}
    df = pd.DataFrame(rows, columns=["time", "deltaT", "co_max", "alpha_co_max"])
    if df.empty:
        return df.assign(deltaT_prev=[], co_max_new=[], alpha_co_max_new=[])
    dt_from_t = df["time"].diff()
    dt_from_t.iloc[0] = deltaT0 if deltaT0 is not None else np.nan
    df["deltaT"] = df["deltaT"].fillna(dt_from_t)
    df["deltaT_prev"] = df["deltaT"].shift(1)
    df.loc[df.index[0], "deltaT_prev"] = deltaT0 if deltaT0 is not None else df["deltaT"].iloc[0]
    df["co_max_new"] = df["co_max"] * df["deltaT"] / df["deltaT_prev"]
    df["alpha_co_max_new"] = df["alpha_co_max"] * df["deltaT"] / df["deltaT_prev"]
    return df
