"""Thin entry point of rule sandbox_dem: sandbox_dem.py OUTDIR SECTION_JSON.

Pour and settle on OUTDIR/surface/surface.stl, liquid, spreading, outputs (wetbridge.sandbox.run_stage).
A case that does not settle by settle.t_max is a result (summary.json status failed, with the reason).
A run interrupted from outside (a signal, a dead parent) exits 3 without outputs: the same command
resumes it from its last restart file; another live solver in a case folder: exit 4."""
import json
import sys

from wetbridge.dem.runner import FolderBusy, RunInterrupted
from wetbridge.sandbox import run_stage

if __name__ == "__main__":
    try:
        s = run_stage(json.loads(sys.argv[2]), sys.argv[1], out=sys.stdout)
    except RunInterrupted as exc:
        print(f"sandbox_dem: {exc}", file=sys.stderr, flush=True)
        raise SystemExit(3)
    except FolderBusy as exc:
        print(f"sandbox_dem: {exc}", file=sys.stderr, flush=True)
        raise SystemExit(4)
    keep = ("name", "status", "reason", "bed", "conservation", "front_final_m", "wet_fraction_final")
    print(json.dumps({k: s.get(k) for k in keep}, indent=2))
