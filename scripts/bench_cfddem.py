"""Benchmark of fix wetbridge/gas: DEM, gas and coupling CPU time per coupling interval.

Scenes (Table 6.2 particles: d_p 145 um, rho_p 1600, linear spring-dashpot, dry; gas rho_g 2.28,
mu_g 2.5e-5; cell 0.444 mm; dt_p 1e-6 s, dt_g 1e-5 s (couple_every 10); gravity with the
balancing mean pressure gradient; particles on a cubic lattice of 2.19 d_p (phi_p 0.05) with
random velocities of 0.3 m/s):
  small   6 x 24 x 6 cells (2.7 x 10.7 x 2.7 mm), ~2.7k particles
  thesis  18 x 72 x 18 cells (8 x 32 x 8 mm, Table 6.2), ~63k particles
Each run: setup (first coupling) untimed, then STEPS timed DEM steps (timed.in through the driver's
WETBRIDGE_TIMED_INPUT: CPU time of the process). The fix counts its own CPU time (output vector
entries 15: gas solve, 16: coupling = deposit + allreduce + interpolation + forces, rank 0); DEM =
total - gas - coupling, total = the largest CPU time over the ranks. With several ranks every rank
solves the same gas problem, so the gas share grows with the ranks; the coupling time includes the
wait in the allreduce for the slower rank. MPI ranks yield while waiting. The machine is shared, so CPU
(not wall) time; best of --repeat runs.

    PYTHONPATH=src .venv/bin/python scripts/bench_cfddem.py [OUTDIR] [--steps 300] [--scenes small,thesis]
        [--repeat 2] [--ranks 1,2]
"""
import argparse
import math
import os
import re
from pathlib import Path

import pandas as pd

from wetbridge.dem import run_driver
from wetbridge.dem.runner import thermo_rows
from wetbridge.io import write_csv, write_text

D_P, RHO_P = 1.45e-4, 1600.0
H = 0.008 / 18
SCENES = {"small": (6, 24, 6), "thesis": (18, 72, 18)}
NVEC = 21


def scene_input(cells):
    box = [n * H for n in cells]
    s = D_P * (math.pi / 6 / 0.05) ** (1 / 3)
    return f"""# bench_cfddem: dry bed of Table 6.2 particles, phi_p 0.05 (lattice), {cells} gas cells
atom_style granular
atom_modify map array sort 1000 0.0
boundary p p p
newton off
communicate single vel yes
units si
region box block 0 {box[0]!r} 0 {box[1]!r} 0 {box[2]!r} units box
create_box 1 box
neighbor 5e-05 bin
neigh_modify delay 0
fix m1 all property/global kn peratomtypepair 1 2.05
fix m2 all property/global kt peratomtypepair 1 0.586
fix m3 all property/global gamman_abs peratomtypepair 1 3.43e-6
fix m4 all property/global gammat_abs peratomtypepair 1 1.7e-6
fix m5 all property/global coefficientFriction peratomtypepair 1 0.5
pair_style gran model hooke/stiffness tangential history absolute_damping on
pair_coeff * *
lattice sc {s!r}
create_atoms 1 box
set group all diameter {D_P!r} density {RHO_P!r}
variable ux atom sin((x*1.1+y*2.3+z*3.7)*1.0e5)*43758.5453
variable uy atom sin((x*2.9+y*1.3+z*0.7)*1.0e5)*43758.5453
variable uz atom sin((x*0.3+y*3.1+z*1.9)*1.0e5)*43758.5453
variable vx0 atom 0.3*(2.0*(v_ux-floor(v_ux))-1.0)
variable vy0 atom 0.3*(2.0*(v_uy-floor(v_uy))-1.0)
variable vz0 atom 0.3*(2.0*(v_uz-floor(v_uz))-1.0)
velocity all set v_vx0 v_vy0 v_vz0 units box
fix grav all gravity 9.81 vector 0 0 -1
fix gas all wetbridge/gas grid {cells[0]} {cells[1]} {cells[2]} rho_g 2.28 mu_g 2.5e-5 couple_every 10 gravity 0 0 -9.81
fix integr all nve/sphere
timestep 1e-6
thermo_style custom step atoms {" ".join(f"f_gas[{i}]" for i in range(1, NVEC + 1))}
thermo_modify format float %.17g
run 0
"""


def run_one(case, cells, steps, nprocs=1):
    case.mkdir(parents=True, exist_ok=True)
    write_text(case / "in.case", scene_input(cells))
    write_text(case / "timed.in", f"thermo {steps}\nrun {steps}\n")
    env_old = os.environ.get("WETBRIDGE_TIMED_INPUT")
    os.environ["WETBRIDGE_TIMED_INPUT"] = "timed.in"
    try:
        out = run_driver("in.case", cwd=case, nprocs=nprocs, log="log.liggghts", timeout=3600)
    finally:
        if env_old is None:
            os.environ.pop("WETBRIDGE_TIMED_INPUT", None)
        else:
            os.environ["WETBRIDGE_TIMED_INPUT"] = env_old
    m = re.search(r"wetbridge timed input: cpu_max (\S+) cpu_sum (\S+) wall (\S+)", out)
    rows = thermo_rows(out, NVEC + 2)   # step, atoms, the fix vector
    first, last = rows[-2], rows[-1]          # the timed run's setup row and its last row
    total = float(m.group(1))
    gas = last[1 + 15] - first[1 + 15]
    cpl = last[1 + 16] - first[1 + 16]
    ncpl = last[1 + 17] - first[1 + 17]
    return {"ranks": nprocs, "atoms": int(last[1]), "cells": cells[0] * cells[1] * cells[2], "steps": steps, "couplings": int(ncpl),
            "cpu_total_s": total, "cpu_gas_s": gas, "cpu_coupling_s": cpl, "cpu_dem_s": total - gas - cpl,
            "cg_iterations_last": int(last[1 + 18]), "wall_s": float(m.group(3))}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("outdir", nargs="?", default="results/bench_cfddem")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--scenes", default="small,thesis")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--ranks", default="1", help="MPI ranks to run, e.g. 1,2 (every rank solves the same gas problem)")
    a = ap.parse_args()
    # MPI ranks yield the core while they wait (as in bench_dem.py): with the cores shared, a
    # busy-polling rank would count other jobs' time as its own CPU time
    os.environ["OMPI_MCA_mpi_yield_when_idle"] = "1"
    out = Path(a.outdir)
    recs = []
    ranks = [int(x) for x in a.ranks.split(",")]
    if any(n < 1 for n in ranks):
        raise SystemExit("--ranks: each entry must be an integer >= 1")
    for name, nprocs in [(n, r) for n in a.scenes.split(",") for r in ranks]:
        if name not in SCENES:
            raise SystemExit(f"--scenes: unknown scene '{name}' (allowed: {', '.join(SCENES)})")
        best = None
        for k in range(a.repeat):
            r = run_one(out / f"{name}_np{nprocs}_{k}", SCENES[name], a.steps, nprocs)
            print(f"{name} {nprocs} rank(s) run {k + 1}/{a.repeat}: total {r['cpu_total_s']:.3f} s, gas "
                  f"{r['cpu_gas_s']:.3f} s, coupling {r['cpu_coupling_s']:.3f} s", flush=True)
            if best is None or r["cpu_total_s"] < best["cpu_total_s"]:
                best = r
        n = best["couplings"]
        best.update(scene=name, dem_per_coupling_ms=1e3 * best["cpu_dem_s"] / n,
                    gas_per_coupling_ms=1e3 * best["cpu_gas_s"] / n,
                    coupling_per_coupling_ms=1e3 * best["cpu_coupling_s"] / n,
                    gas_plus_coupling_over_dem=(best["cpu_gas_s"] + best["cpu_coupling_s"]) / best["cpu_dem_s"])
        recs.append(best)
    df = pd.DataFrame(recs)
    write_csv(out / "bench.csv", df, index=False)
    cols = ["scene", "ranks", "atoms", "cells", "steps", "dem_per_coupling_ms", "gas_per_coupling_ms",
            "coupling_per_coupling_ms", "gas_plus_coupling_over_dem", "cg_iterations_last"]
    text = df[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}")
    write_text(out / "bench.md", "CPU time per coupling interval (10 DEM steps), best of runs\n\n" + text + "\n")
    print(text)


if __name__ == "__main__":
    main()
