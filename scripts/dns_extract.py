"""Thin entry point: dns_extract.py CASE_DIR OUTDIR [--summary FILE] [--copy-case-json]
[--neck-tol CELLS] [--neck-tol-h H] [--rupture-tol CELLS].

Writes OUTDIR/bridge.csv and OUTDIR/bridge.png (wetbridge.dns.outputs.write_outputs) and
prints the summary (rupture time, conservation error, samples) as JSON.
"""
import argparse
import json
import sys
from pathlib import Path

from wetbridge.dns.outputs import write_outputs
from wetbridge.io import write_json

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case_dir")
    ap.add_argument("outdir")
    ap.add_argument("--summary", help="also write the summary to this JSON file")
    ap.add_argument("--copy-case-json", action="store_true", help="copy CASE_DIR/case.json to OUTDIR")
    ap.add_argument("--neck-tol", type=float, default=0.25, help="neck hysteresis, in cells (floor)")
    ap.add_argument("--neck-tol-h", type=float, default=0.0,
                    help="neck tolerance as a length, over min(h1, h2) (> 0: instead of --neck-tol)")
    ap.add_argument("--rupture-tol", type=float, default=0.5, help="rupture thickness, in cells")
    a = ap.parse_args()
    summary = write_outputs(a.case_dir, a.outdir, neck_tol=a.neck_tol, rupture_tol=a.rupture_tol, neck_tol_h=a.neck_tol_h)
    if a.copy_case_json:
        write_json(Path(a.outdir) / "case.json", json.loads((Path(a.case_dir) / "case.json").read_text()))
    if a.summary:
        write_json(a.summary, summary)
    json.dump(summary, sys.stdout, indent=2)
    print()
