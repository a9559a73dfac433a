"""The OpenFOAM executables and environment a DNS case runs with (docs/physics.md §2).

* :func:`interfoam_binary` - the interFoam of a mesh layout (:mod:`wetbridge.dns.layouts`):
  stock /usr/bin/interFoam, or for the body-fitted layout the patched copy
  build/openfoam/bin/interFoam made by workflow/openfoam/patch_interfoam.sh (Debian's v1912
  build miscomputes fvc::reconstruct on non-rectangular cells, see that script), checked byte
  for byte by :func:`patched_interfoam_problem`;
* :data:`FOAM_ENV` / :func:`run_utility` - the environment (no etc/bashrc) and a utility run in a case;
* :func:`make_mesh` - blockMesh (+ topoSet/subsetMesh of a Cartesian cut) + checkMesh.

No OpenFOAM file is read or written here (:mod:`wetbridge.dns.foam`) but checkMesh's log.
"""
from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
from pathlib import Path

from ..templating import REPO
from . import layouts

STOCK_INTERFOAM = Path("/usr/bin/interFoam")
PATCHED_INTERFOAM = REPO / "build" / "openfoam" / "bin" / "interFoam"
PATCH_SCRIPT = REPO / "workflow" / "openfoam" / "patch_interfoam.sh"
PATCH_BYTES = b"\x31\xc0\xc3"  # xor eax,eax; ret at Foam::reusable<vector, fvPatchField, volMesh>
REUSABLE_VECTOR = ("bool Foam::reusable<Foam::Vector<double>, Foam::fvPatchField, Foam::volMesh>"
                   "(Foam::tmp<Foam::GeometricField<Foam::Vector<double>, Foam::fvPatchField, Foam::volMesh> > const&)")


class SolverUnavailable(ValueError):
    """The interFoam executable a scene needs is missing (mesh_type bodyfitted without the patch)."""


_SHA: dict = {}


def sha256_file(path: str | Path) -> str:
    path = Path(path)
    key = (str(path), path.stat().st_mtime_ns, path.stat().st_size)
    if key not in _SHA:
        h = hashlib.sha256()
        with open(path, "rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
        _SHA[key] = h.hexdigest()
    return _SHA[key]


def patched_interfoam_problem(path: str | Path | None = None) -> str | None:
    """None when ``path`` (default build/openfoam/bin/interFoam) is the patched interFoam, else why not.

    Checks: the file exists and is executable, has the size of /usr/bin/interFoam, and differs
    from it in at most the 3 patched bytes, which hold ``31 c0 c3``.
    """
    path = Path(path or os.environ.get("WETBRIDGE_PATCHED_INTERFOAM", PATCHED_INTERFOAM))
    fix = f"run `bash {PATCH_SCRIPT.relative_to(REPO)}` (or `make install`)"
    if not path.is_file() or not os.access(path, os.X_OK):
        return f"{path} not found; {fix}"
    if not STOCK_INTERFOAM.is_file():
        return f"{STOCK_INTERFOAM} not found (OpenFOAM v1912 not installed)"
    if path.stat().st_mtime < STOCK_INTERFOAM.stat().st_mtime:
        return f"{path} is older than {STOCK_INTERFOAM} (OpenFOAM updated?); {fix}"
    a, b = STOCK_INTERFOAM.read_bytes(), path.read_bytes()
    if len(a) != len(b):
        return f"{path} is not a patched copy of {STOCK_INTERFOAM} (size differs); {fix}"
    diff = [i for i in range(0, len(a), 4096) if a[i:i + 4096] != b[i:i + 4096]]
    pos = [i + j for i in diff for j in range(min(4096, len(a) - i)) if a[i + j] != b[i + j]]
    if not pos or max(pos) - min(pos) > 2 or b[min(pos):min(pos) + 3] != PATCH_BYTES:
        return f"{path} is not the patched interFoam ({len(pos)} bytes differ from the stock binary); {fix}"
    return None


def interfoam_binary(mesh_type: str = layouts.DEFAULT) -> Path:
    """The interFoam executable for a mesh layout (its registry entry's ``solver``); raises
    :class:`SolverUnavailable` if missing."""
    if layouts.get(mesh_type).solver == "patched":
        why = patched_interfoam_problem()
        if why:
            raise SolverUnavailable(f"mesh_type {mesh_type} needs the patched interFoam: {why}")
        return Path(os.environ.get("WETBRIDGE_PATCHED_INTERFOAM", PATCHED_INTERFOAM))
    if not STOCK_INTERFOAM.is_file():
        raise SolverUnavailable(f"{STOCK_INTERFOAM} not found (OpenFOAM v1912 not installed)")
    return STOCK_INTERFOAM

FOAM_ENV = {"WM_PROJECT_DIR": "/usr/share/openfoam", "OMPI_ALLOW_RUN_AS_ROOT": "1",
            "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}


def foam_env() -> dict:
    env = dict(os.environ)
    for k, v in FOAM_ENV.items():
        env.setdefault(k, v)
    return env


def run_utility(cmd: str, case_dir: str | Path, log: str, timeout: float | None = None) -> subprocess.CompletedProcess:
    """Run an OpenFOAM utility in ``case_dir`` writing ``log``; returns the completed process."""
    case_dir = Path(case_dir)
    with open(case_dir / log, "w") as fh:
        return subprocess.run(cmd, shell=True, cwd=case_dir, env=foam_env(), stdout=fh,
                              stderr=subprocess.STDOUT, timeout=timeout)


def make_mesh(mesh_dir: str | Path) -> dict:
    """blockMesh + checkMesh in ``mesh_dir``; raises RuntimeError unless checkMesh says 'Mesh OK'."""
    mesh_dir = Path(mesh_dir)
    r = run_utility("blockMesh", mesh_dir, "log.blockMesh")
    if r.returncode != 0:
        raise RuntimeError(f"blockMesh failed in {mesh_dir}: {_tail(mesh_dir / 'log.blockMesh')}")
    for d in sorted((mesh_dir / "system").glob("topoSetDict.*")):
        patch = d.name.split(".", 1)[1]
        for cmd, log in ((f"topoSet -dict system/{d.name}", f"log.topoSet.{patch}"),
                         (f"subsetMesh keep_{patch} -patch {patch} -overwrite", f"log.subsetMesh.{patch}")):
            r = run_utility(cmd, mesh_dir, log)
            if r.returncode != 0:
                raise RuntimeError(f"{cmd} failed in {mesh_dir}: {_tail(mesh_dir / log)}")
    for stale in (mesh_dir / "constant" / "polyMesh" / "sets",):
        if stale.exists():
            shutil.rmtree(stale)
    run_utility("checkMesh", mesh_dir, "log.checkMesh")
    text = (mesh_dir / "log.checkMesh").read_text()
    ok = "Mesh OK." in text
    cells = re.search(r"cells:\s+(\d+)", text)
    nonortho = re.search(r"non-orthogonality Max:\s+([\d.eE+-]+)", text)
    info = {"mesh_ok": ok, "cells": int(cells.group(1)) if cells else None,
            "non_orthogonality_max": float(nonortho.group(1)) if nonortho else None}
    if not ok:
        raise RuntimeError(f"checkMesh failed in {mesh_dir}: {_tail(mesh_dir / 'log.checkMesh')}")
    return info


def _tail(path: Path, n: int = 6) -> str:
    try:
        return " | ".join(path.read_text(errors="replace").strip().splitlines()[-n:])
    except FileNotFoundError:
        return "(no log)"
