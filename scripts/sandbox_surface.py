"""Thin entry point of rule sandbox_surface: sandbox_surface.py OUTDIR SETTINGS_JSON.

The scan and surface reconstruction of the sandbox (wetbridge.sandbox.surface.build_surface):
surface.stl, surface.vtk, surface.json, contours.png in OUTDIR."""
import json
import sys

from wetbridge.sandbox.surface import build_surface

if __name__ == "__main__":
    print(json.dumps(build_surface(json.loads(sys.argv[2]), sys.argv[1]), indent=2, default=str))
