"""Thin entry point of rule dem_bed: dem_bed.py OUTDIR SETTINGS_JSON.

A run interrupted from outside (a signal, a dead parent) exits 3 without outputs: the same
command resumes it from its last restart file (wetbridge.dem.runner.run_chunked)."""
import json
import sys

from wetbridge.dem.runner import RunInterrupted
from wetbridge.dem.study import bed

if __name__ == "__main__":
    try:
        print(json.dumps(bed(json.loads(sys.argv[2]), sys.argv[1]), indent=2))
    except RunInterrupted as exc:
        print(f"dem_bed: {exc}", file=sys.stderr, flush=True)
        raise SystemExit(3)
