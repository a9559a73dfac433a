"""Thin entry point: dns_prepare.py render|mesh|init ... (wetbridge.dns.case / run).

  render CASE_DIR SCENE_JSON           write the case dictionaries and case.json
  mesh   MESH_DIR SCENE_JSON           blockMeshDict + blockMesh (+ cut) + checkMesh (mesh.json)
  init   CASE_DIR MESH_DIR             copy the mesh, write 0/alpha.water, init.json

A failing stage does not stop the sweep: its outputs are written with ``"failed": reason``
(the reason starts with the stage: render, mesh, initialise), the next stage passes it on,
and the run stage turns it into a failed run_status.json, so the case ends up in
results/dns/failures.csv while the other cases go on.
"""
import json
import sys
import traceback
from pathlib import Path

from wetbridge.dns.case import initialise_case, load_scene, render_case, render_mesh_case
from wetbridge.dns.solver import make_mesh
from wetbridge.dns.scene import Scene
from wetbridge.io import write_json, write_text


def _reason(stage: str, exc: Exception) -> str:
    traceback.print_exc()
    return f"{stage}: {type(exc).__name__}: {exc}"[:500]


def _read_failed(path: Path, stage: str):
    """The ``failed`` reason recorded in ``path`` (an earlier stage's output), or the reason it cannot be read."""
    try:
        d = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        return f"{stage}: {path.name} unreadable: {type(exc).__name__}: {exc}"[:500]
    return d.get("failed") if isinstance(d, dict) else f"{stage}: {path.name} is not a JSON object"


def render(case: Path, scene_json: str) -> None:
    try:
        render_case(Scene.from_dict(json.loads(scene_json)), case)
    except Exception as exc:
        write_json(case / "case.json", {"name": case.name, "failed": _reason("render", exc)})


def mesh(mesh_dir: Path, scene_json: str) -> None:
    try:
        info = render_mesh_case(Scene.from_dict(json.loads(scene_json)), mesh_dir)
        info.update(make_mesh(mesh_dir))
    except Exception as exc:
        info = {"failed": _reason("mesh", exc)}
        owner = mesh_dir / "constant" / "polyMesh" / "owner"
        if not owner.exists():
            write_text(owner, "// mesh failed, see mesh.json\n")
    write_json(mesh_dir / "mesh.json", info)


def init(case: Path, mesh_dir: Path) -> None:
    failed = _read_failed(case / "case.json", "initialise") or _read_failed(mesh_dir / "mesh.json", "initialise")
    if failed:
        write_json(case / "init.json", {"failed": failed})
        return
    try:
        rep = initialise_case(load_scene(case), case, mesh_dir)
        print(json.dumps({k: rep[k] for k in ("cells", "init_error_rel", "stair_step_error_rel")}))
    except Exception as exc:
        write_json(case / "init.json", {"failed": _reason("initialise", exc)})


if __name__ == "__main__":
    cmd = sys.argv[1]
    if cmd == "render":
        render(Path(sys.argv[2]), sys.argv[3])
    elif cmd == "mesh":
        mesh(Path(sys.argv[2]), sys.argv[3])
    elif cmd == "init":
        init(Path(sys.argv[2]), Path(sys.argv[3]))
    else:
        raise SystemExit(f"unknown command {cmd!r}; allowed: render, mesh, init")
