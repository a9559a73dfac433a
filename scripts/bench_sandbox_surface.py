"""Benchmark of the sandbox surface reconstructions (wetbridge.sandbox.surface) on the synthetic
TUG landscape, clean and noisy scans: height RMS/max error and area error against the true
surface, wall and CPU seconds (whole build_surface, and its reconstruction step), triangles; and the 10^7-point path (binary PLY, voxel
down-sampling).

    PYTHONPATH=src .venv/bin/python scripts/bench_sandbox_surface.py [--methods heightfield,poisson]
        [--big 10000000] [--out /tmp/bench_sandbox_surface]
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from wetbridge.sandbox import scan as S
from wetbridge.sandbox import surface as SF

CLEAN = {"noise": 0.0, "outliers": 0.0, "holes": 0, "dropout": 0.0}


def run(method, scan_settings, out):
    t, c = time.perf_counter(), time.process_time()
    r = SF.build_surface({"method": method, "synthetic": scan_settings}, out)
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    tr = r["truth"]
    return {"method": method, "height_rms_mm": tr["height_rms"] * 1e3, "height_max_mm": tr["height_max"] * 1e3,
            "area_error_pct": tr["area_error"] * 100, "wall_s": wall, "cpu_s": cpu,
            "reconstruct_s": r["seconds"]["reconstruct"], "reconstruct_cpu_s": r["cpu_seconds"]["reconstruct"],
            "triangles": r["triangles"],
            "checks_ok": r["checks"]["watertight"] and r["checks"]["manifold"] and r["checks"]["outward"]}


def big(n, out):
    """n points over the default patch (random xy, true height + 0.1 mm noise, tilted), as binary PLY."""
    rng = np.random.default_rng(3)
    land = S.Landscape()
    x = rng.random(n) * land.width
    y = rng.random(n) * land.length
    z = land(x, y) + rng.normal(0, 1e-4, n)
    R = S.rotation_tilt(5.0, 30.0)
    p = np.column_stack([x, y, z]) @ R.T
    path = Path(out) / "big.ply"
    S.write_ply(path, p)
    t, c = time.perf_counter(), time.process_time()
    r = SF.build_surface({"input": str(path)}, Path(out) / "big")
    return {"points": n, "wall_s": time.perf_counter() - t, "cpu_s": time.process_time() - c,
            "seconds": r["seconds"], "counts": r["counts"], "triangles": r["triangles"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--methods", default="heightfield,poisson")
    ap.add_argument("--big", type=int, default=0, help="also time a cloud of this many points")
    ap.add_argument("--out", default="/tmp/bench_sandbox_surface")
    a = ap.parse_args()
    rows = []
    for label, settings in (("clean", CLEAN), ("noisy", {})):
        for m in a.methods.split(","):
            row = {"scan": label, **run(m, settings, Path(a.out) / f"{label}_{m}")}
            rows.append(row)
            print(json.dumps(row), flush=True)
    print("| scan | method | height RMS [mm] | max [mm] | area error [%] | wall [s] | CPU [s] "
          "| reconstruction CPU [s] | triangles |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['scan']} | {r['method']} | {r['height_rms_mm']:.4f} | {r['height_max_mm']:.3f} | "
              f"{r['area_error_pct']:+.2f} | {r['wall_s']:.1f} | {r['cpu_s']:.1f} | {r['reconstruct_cpu_s']:.2f} "
              f"| {r['triangles']} |")
    if a.big:
        print(json.dumps(big(a.big, a.out)), flush=True)


if __name__ == "__main__":
    main()
