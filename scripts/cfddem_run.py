"""Thin entry points of the cfddem rules.

cfddem_run.py run OUTDIR RUN_JSON       one run (resumes from its last restart file)
cfddem_run.py summary OUT_CSV SUMMARY_JSON...   one row per run
"""
import json
import sys

from wetbridge.cfddem import run_stage, summary_table

if __name__ == "__main__":
    if sys.argv[1] == "run":
        s = run_stage(json.loads(sys.argv[3]), sys.argv[2], out=sys.stdout)
        print(json.dumps({k: v for k, v in s.items() if k not in ("run", "derived", "impacts")}, indent=2))
    elif sys.argv[1] == "summary":
        print(summary_table(sys.argv[3:], sys.argv[2]).to_string())
    else:
        sys.exit(f"cfddem_run.py: unknown command {sys.argv[1]!r} (run, summary)")
