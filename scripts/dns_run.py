"""Thin entry point: dns_run.py CASE_DIR SETTINGS_JSON -> CASE_DIR/run_status.json.

SETTINGS_JSON: the dns section's ``run`` keys (wetbridge.dns.run.run_case); its ``recheck``
(levels, factor, tol) re-runs a ruptured case at finer neck resolution (wetbridge.dns.recheck).

run_status.json is written for every result, "ok" or "failed" (deterministic failures: the sweep
goes on). An interrupted run (a signal, the wall limit, a dead parent; wetbridge.dns.run) writes
CASE_DIR/run_interrupted.json instead and exits 3, and a case folder in use by another live run
exits 4 naming its PID: the job fails without an output, and the same command resumes the case.
"""
import json
import sys
import traceback
from pathlib import Path

from wetbridge.dns.recheck import run_with_recheck
from wetbridge.dns.run import failed_status, run_case
from wetbridge.procs import FolderBusy

if __name__ == "__main__":
    case_dir, settings = sys.argv[1], json.loads(sys.argv[2])
    try:
        init = json.loads((Path(case_dir) / "init.json").read_text())  # inside: a corrupt init.json is a failed case
        if "failed" in init:  # an earlier stage failed: record it, do not run
            st = failed_status(case_dir, init["failed"])
        else:
            recheck = settings.pop("recheck", None) or {}
            st = run_with_recheck(case_dir, run_case, **recheck, **settings)
    except FolderBusy as exc:  # another run owns the folder: not this case's result
        print(f"dns_run: {exc}", file=sys.stderr, flush=True)
        raise SystemExit(4)
    except Exception as exc:  # record, do not stop the sweep
        traceback.print_exc()
        st = failed_status(case_dir, f"run error: {type(exc).__name__}: {exc}")
    print(json.dumps(st), flush=True)
    if st.get("status") == "interrupted":
        print(f"dns_run: {st['reason']}", file=sys.stderr, flush=True)
        raise SystemExit(3)
