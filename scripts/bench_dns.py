"""DNS benchmark: bench_dns.py [OUT_JSON] [--t-end T] [--dx-over-h 0.33 0.2 0.12]
[--mesh-type bodyfitted cartesian] [--scene equal|fig4_10] [--neck-cells 0 4] [--dt DT].

Reference scene: two equal spheres, h+ = 0.1, S+ = 0.01 (full mesh), Re 1, rho_l/rho_g 100,
mu_l/mu_g 50, dt+ 5e-3; by default both mesh layouts side by side (body-fitted with the patched
interFoam, Cartesian stair-step with the stock one), one solver run at a time. Per resolution
and layout: cells; the cells of the same layout with ``mesh_grading: uniform`` and of the
uniform Cartesian mesh (dx everywhere, the thesis's setup; wetbridge.dns.mesh.uniform_cell_count);
time steps; solver CPU time per unit t+ (interFoam's ExecutionTime, which is CPU time; its
clockTime is the wall time) and per cell-step (from the ExecutionTime increments after the
first step, i.e. without the start-up); the run's wall time. ``--neck-cells``: the neck
refinement (docs/physics.md §2.1) as a further variant (body-fitted only), side by side with
the unrefined mesh; ``--scene fig4_10``: the Fig. 4.10 scene (h1+ 0.07, h2+ 0.1, S+ 0) instead.
"""
import argparse
import dataclasses
import json
import tempfile

from wetbridge.dns.mesh import layout, mesh_cell_count, uniform_cell_count
from wetbridge.dns.foam import solver_steps
from wetbridge.dns.run import run_scene
from wetbridge.dns.scene import Scene
from wetbridge.io import write_json

SCENES = {"equal": dict(h1=0.1, h2=0.1, S=0.01), "fig4_10": dict(h1=0.07, h2=0.1, S=0.0)}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default="results/dns/benchmark.json")
    ap.add_argument("--t-end", type=float, default=0.5, help="t+ per run (0.25-0.5 suffices)")
    ap.add_argument("--dx-over-h", type=float, nargs="+", default=[0.33, 0.2, 0.12])
    ap.add_argument("--mesh-type", nargs="+", default=["bodyfitted", "cartesian"], choices=["bodyfitted", "cartesian"])
    ap.add_argument("--scene", default="equal", choices=sorted(SCENES))
    ap.add_argument("--neck-cells", type=float, nargs="+", default=[0.0])
    ap.add_argument("--dt", type=float, default=5.0e-3)
    a = ap.parse_args()
    rows = []
    variants = [(dxh, mt, nc) for dxh in a.dx_over_h for mt in a.mesh_type for nc in a.neck_cells
                if not (nc and mt != "bodyfitted")]
    with tempfile.TemporaryDirectory() as tmp:
        for dxh, mt, nc in variants:
            s = Scene(name=f"bench_{mt}_dxh{dxh:g}_neck{nc:g}", dx_over_h=dxh, t_end=a.t_end, mesh_type=mt,
                      dt=a.dt, neck_cells=nc, **SCENES[a.scene])
            case, init, st = run_scene(s, tmp, poll=0.5, check_every=1e9)
            seg = solver_steps((case / "log.interFoam").read_text())[-1]   # one segment: a fresh run
            steps, exe = len(seg), [e for _, e, _ in seg]
            cpu = exe[-1]
            per_step = (exe[-1] - exe[0]) / (len(exe) - 1) if len(exe) > 1 else float("nan")
            cells = init["cells"]
            rows.append({
                "mesh_type": mt, "dx_over_h": dxh, "neck_cells": nc, "dx_plus": s.dx, "cells": cells,
                "cells_uniform_same_layout": mesh_cell_count(layout(dataclasses.replace(s, mesh_grading="uniform"))),
                "cells_uniform_cartesian": uniform_cell_count(s), "steps": steps, "status": st["status"],
                "wall_s": st.get("wall_time_s"), "solver_cpu_s": cpu,
                "cpu_s_per_t_plus": cpu / a.t_end, "us_per_cell_step": 1e6 * per_step / cells})
            print(json.dumps(rows[-1]), flush=True)
    write_json(a.out, {"scene": f"{SCENES[a.scene]}, Re=1, rho_ratio=100, mu_ratio=50, dt+={a.dt:g}",
                       "t_end_plus": a.t_end, "cpu_time": "interFoam ExecutionTime (CPU s)", "rows": rows})
    print(f"{'mesh':>10} {'dx/h':>5} {'neck':>4} {'cells':>7} {'unif(same)':>10} {'unif(cart)':>10} {'steps':>5} "
          f"{'CPU s/t+':>9} {'us/cell-step':>12} {'wall s':>7}")
    for r in rows:
        print(f"{r['mesh_type']:>10} {r['dx_over_h']:5.2f} {r['neck_cells']:4g} {r['cells']:7d} {r['cells_uniform_same_layout']:10d} "
              f"{r['cells_uniform_cartesian']:10d} {r['steps']:5d} {r['cpu_s_per_t_plus']:9.1f} "
              f"{r['us_per_cell_step']:12.1f} {r['wall_s'] or float('nan'):7.1f}")
