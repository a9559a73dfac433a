"""Thin entry point: dns_failures.py OUT_CSV STATUS_JSON... -> the cases that failed, with the
stage that failed (render, mesh, initialise, run, extract) and the reason.

Every stage of a case writes its outputs in a failed form instead of exiting non-zero
(scripts/dns_prepare.py, dns_run.py, dns_finish.py), so each case has a status.json here; one
that cannot be read is listed as failed too.
"""
import json
import sys
from pathlib import Path

import pandas as pd

from wetbridge.io import write_csv

STAGES = ("render", "mesh", "initialise")


def stage_of(reason: str) -> str:
    head = reason.split(":", 1)[0]
    if head in STAGES:
        return head
    return "extract" if reason.startswith("extraction") else "run"


def row(path: Path):
    """The failures.csv row of one status.json, or None for a case that succeeded."""
    try:
        st = json.loads(path.read_text())
        if not isinstance(st, dict):
            raise ValueError("not a JSON object")
    except (OSError, ValueError) as exc:
        return {"case": path.parent.name, "stage": "extract",
                "reason": f"extraction failed: {path.name} unreadable: {type(exc).__name__}: {exc}"}
    if st.get("status") == "ok":
        return None
    reason = str(st.get("reason", "") or f"status {st.get('status')!r}")
    return {"case": path.parent.name, "stage": stage_of(reason), "reason": reason}


if __name__ == "__main__":
    rows = [r for r in (row(Path(f)) for f in sys.argv[2:]) if r]
    write_csv(sys.argv[1], pd.DataFrame(rows, columns=["case", "stage", "reason"]))
