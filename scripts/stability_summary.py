"""Thin entry point: stability_summary.py OUTDIR THRESHOLDS_JSON DNS_DIR... (wetbridge.stability).

Writes OUTDIR/summary.csv (one row per DNS run), OUTDIR/map.csv (per Re x density ratio group:
the largest stable dt+), OUTDIR/map.png and OUTDIR/summary.json (thresholds, counts per status).
"""
import json
import sys
from pathlib import Path

from wetbridge.io import write_csv, write_json
from wetbridge.stability import STATUSES, map_figure, stability_map, summarise, thresholds

if __name__ == "__main__":
    out, thr = Path(sys.argv[1]), thresholds(json.loads(sys.argv[2]))
    dirs = sys.argv[3:]
    df = summarise(dirs, thr)
    smap = stability_map(df, thr["reference_dt"])
    write_csv(out / "summary.csv", df)
    write_csv(out / "map.csv", smap)
    map_figure(smap, out / "map.png", thr["reference_dt"])
    counts = {s: int((df["status"] == s).sum()) for s in STATUSES}
    write_json(out / "summary.json", {"thresholds": thr, "dns_dirs": dirs, "counts": counts,
                                      "cpu_s_total": float(df["cpu_s"].sum())})
    print(json.dumps(counts))
