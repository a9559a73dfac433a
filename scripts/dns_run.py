"""Thin entry point: dns_run.py CASE_DIR SETTINGS_JSON -> CASE_DIR/run_status.json (always written)."""
import json
import sys
import traceback
from pathlib import Path

from wetbridge.dns.run import failed_status, run_case

if __name__ == "__main__":
    case_dir, settings = sys.argv[1], json.loads(sys.argv[2])
    try:
        init = json.loads((Path(case_dir) / "init.json").read_text())  # inside: a corrupt init.json is a failed case
        if "failed" in init:  # an earlier stage failed: record it, do not run
            st = failed_status(case_dir, init["failed"])
        else:
            st = run_case(case_dir, **settings)
    except Exception as exc:  # record, do not stop the sweep
        traceback.print_exc()
        st = failed_status(case_dir, f"run error: {type(exc).__name__}: {exc}")
    print(json.dumps(st))
