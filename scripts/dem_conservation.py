"""Liquid conservation in a wet bed over many steps.

Runs a periodic bed (n_side^3 particles, Bo = BoCa = 1, v_rms 0.5 m/s, model C by default)
for STEPS steps (default 10^6) with fix wet/bridge, where thousands of bridges form and
rupture, and reports the largest relative change of the total liquid (surface + bridges).

    .venv/bin/python scripts/dem_conservation.py [OUTDIR] [--steps N] [--n-side n] [--model C] [--nprocs 1]
"""
import argparse
import json

from wetbridge.dem.study import bed

if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("outdir", nargs="?", default="results/dem/conservation")
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--n-side", type=int, default=8)
    ap.add_argument("--model", default="C", choices=["A", "B", "C"])
    ap.add_argument("--nprocs", type=int, default=1)
    a = ap.parse_args()
    s = bed({"steps": a.steps, "n_side": a.n_side, "model": a.model, "nprocs": a.nprocs, "vtk_every": 0}, a.outdir)
    s["pass_1e-12"] = s["liquid_drift_rel"] < 1e-12
    print(json.dumps(s, indent=2))
