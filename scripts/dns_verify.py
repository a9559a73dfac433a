"""Verification scenes (docs/physics.md §2): dns_verify.py OUTDIR [DX_OVER_H ...] [--t-end T] [--mesh-type M ...].

A single coated sphere (R = 1, h+ = 0.1, sigma = 1), on each mesh layout and resolution asked:

* film pressure: p_rgh (= p, there is no gravity) at mid-film, radius R + h/2, at 7 polar
  angles (15 .. 165 deg), minus p_rgh of a gas probe far from the film (0.9 domain above the
  centre), compared with the Laplace value of the film's outer surface 2 sigma/(R+h) (the film
  is at rest: its pressure is the outer surface's, whatever the wall) and with the thesis's
  reference 2 sigma/R (sec. 4.2.2: -4.6% at dx/h = 0.10). Both the mean over the 7 probes and
  the probe with the largest deviation are reported, and the drift of the mean over the last
  20% of the run (equilibrium).
* the same run is the film at rest: spurious currents (max |U| over the domain, in
  u_ref = sigma/mu_l) and liquid conservation (the solver's volIntegrate of alpha.water).

Measured (t+ = 0.5, rho_l/rho_g = 100, mean over the 7 probes, vs 2 sigma/(R+h); dx/h = 0.33,
0.2, 0.1): the Cartesian layout (sphere cut out of rectangular cells, so the film surface
crosses the grid lines) -11.0%, -9.4%, -9.8%, single probes down to -18% (the equator probe,
where the surface is aligned with the grid, is within 1%); spurious max |U| 0.028, 0.028, 0.025.
Neither shrinks with resolution: interFoam's curvature from the gradient of alpha across cells
that the surface cuts at varying angles does not converge. The body-fitted layout (the film
shell between two arc edges, surface along the cell faces): +0.37%, -0.02%, +0.02% (every probe
within 0.7%), spurious max |U| at the end 3.2e-3, 1.2e-3, 2.2e-4. Against the thesis's 2 sigma/R
the exact film pressure 2 sigma/(R+h) is itself -9.1% (h/R = 0.1): the thesis's -4.6% cannot be
an error against the exact value unless its reference or film height differ from this scene.
Liquid change below 3e-8 in all cases. p_rgh equals p (no gravity; checked on the fields).

A failed or diverged run is reported with its status and reason, without numbers.
Writes OUTDIR/verification_single_sphere.csv (one row per mesh type and dx/h) and .json
(the rows with the per-probe values).
"""
import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from wetbridge.contracts import FILM_PROBE_ANGLES_DEG as ANGLES  # the probes of wetbridge.dns.case
from wetbridge.dns.run import read_dat, read_probes, run_scene
from wetbridge.dns.scene import Scene
from wetbridge.io import write_csv, write_json

R, H = 1.0, 0.1


def measure(case: Path, init: dict, st: dict, mesh_type: str, dxh: float, t_end: float) -> dict:
    row = {"mesh_type": mesh_type, "dx_over_h": dxh, "cells": init.get("cells"), "status": st["status"],
           "reason": st.get("reason", ""), "t_end_plus": t_end, "wall_time_s": st.get("wall_time_s")}
    if st["status"] != "ok":
        return row
    pp = case / "postProcessing"
    t, p = read_probes(pp / "wbFilmPressure/0/p_rgh")
    _, al = read_probes(pp / "wbFilmPressure/0/alpha.water")
    dp_t = p[:, :-1] - p[:, -1:]  # film probes minus the far gas probe, every step
    dp = dp_t[-1]
    late = t >= t[0] + 0.8 * (t[-1] - t[0])
    ref_out, ref_r = 2.0 / (R + H), 2.0 / R
    worst = int(np.argmax(np.abs(dp / ref_out - 1)))
    _, liq = read_dat(pp / "wbLiquid/0/volFieldValue.dat")
    _, umax = read_dat(pp / "wbUmax/0/fieldMinMax.dat", column=4)
    row.update({
        "dp_film_mean": float(dp.mean()), "dp_film_min": float(dp.min()), "dp_film_max": float(dp.max()),
        "err_vs_2sigma_over_R_plus_h": float(dp.mean() / ref_out - 1),
        "err_vs_2sigma_over_R": float(dp.mean() / ref_r - 1),
        "worst_probe_deg": ANGLES[worst], "worst_probe_err_vs_2sigma_over_R_plus_h": float(dp[worst] / ref_out - 1),
        "dp_mean_drift_last20pct_rel": float((dp_t[late].mean(axis=1).max() - dp_t[late].mean(axis=1).min()) / ref_out),
        "probes_in_liquid": bool((al[-1, :-1] > 0.99).all()), "gas_probe_alpha": float(al[-1, -1]),
        "spurious_umax_end": float(umax[-1]), "spurious_umax_max": float(umax.max()),
        "liquid_change_rel": float(liq[-1] / liq[0] - 1),
        "init_error_rel": init["init_error_rel"],
    })
    row["dp_probes"] = {f"{a}": float(v) for a, v in zip(ANGLES, dp)}
    return row


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("outdir")
    ap.add_argument("dx_over_h", nargs="*", type=float, default=[0.33, 0.2])
    ap.add_argument("--t-end", type=float, default=0.5)
    ap.add_argument("--mesh-type", nargs="+", default=["bodyfitted", "cartesian"],
                    choices=["bodyfitted", "cartesian"])
    ap.add_argument("--work", default=None, help="case folder (default: a temporary one)")
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(a.work or tmp)
        for mesh_type in a.mesh_type:
            for dxh in a.dx_over_h:
                s = Scene(name=f"single_{mesh_type}_dxh{dxh:g}", single=True, h2=H, dx_over_h=dxh, t_end=a.t_end,
                          domain=2.5, write_interval=a.t_end, mesh_type=mesh_type)
                case, init, st = run_scene(s, work, poll=0.5)
                if st["status"] == "interrupted":  # not a result: no outputs, the job fails
                    print(f"dns_verify: {st['reason']}", file=sys.stderr)
                    raise SystemExit(3)
                rows.append(measure(case, init, st, mesh_type, dxh, a.t_end))
                print(json.dumps(rows[-1]), file=sys.stderr)
    df = pd.DataFrame([{k: v for k, v in r.items() if k != "dp_probes"} for r in rows])
    out = Path(a.outdir)
    write_csv(out / "verification_single_sphere.csv", df)
    write_json(out / "verification_single_sphere.json", {
        "rows": rows, "references": {"2sigma_over_R_plus_h": 2.0 / (R + H), "2sigma_over_R": 2.0 / R},
        "probe_angles_deg": list(ANGLES), "note": __doc__})
    with pd.option_context("display.width", 250, "display.max_columns", 30):
        print(df.drop(columns=["reason"]).to_string(index=False))
