"""Benchmark of fix wetbridge/gas: DEM, gas and coupling CPU time per coupling interval, side by side.

Scenes (Table 6.2 particles: d_p 145 um, rho_p 1600, linear spring-dashpot; gas rho_g 2.28,
mu_g 2.5e-5; cell 0.444 mm; dt_p 1e-6 s, dt_g 1e-5 s (couple_every 10); gravity with the
balancing mean pressure gradient; particles on a cubic lattice of 2.19 d_p (phi_p 0.05) with
random velocities of 0.3 m/s; the neighbour list of the cfddem stage, wetbridge.cfddem.case.neighbor_values):
  small       6 x 24 x 6 cells (2.7 x 10.7 x 2.7 mm), ~2.7k particles, dry
  thesis      18 x 72 x 18 cells (8 x 32 x 8 mm, Table 6.2), ~68k particles, dry
  thesis_wet  the same bed wet: fix wet/bridge model C (published mono closure, the fix's default),
              film h0+ 0.1, Bo 200, BoCa 90 (Table 6.2's liquid), as the cfddem stage's runs
Each run: setup (first coupling) untimed, then STEPS timed DEM steps (timed.in through the driver's
WETBRIDGE_TIMED_INPUT: CPU time of the process). The fix counts its own CPU time (output vector
entries 15: gas solve, 16: coupling = deposit + allreduce + interpolation + forces, rank 0); DEM =
total - gas - coupling, total = the largest CPU time over the ranks (the held gas force added to f
every step, fix wetbridge/gas's post_force outside couple(), counts as DEM). With several ranks every
rank solves the same gas problem, so the gas share grows with the ranks; the coupling time includes
the wait in the allreduce for the slower rank. MPI ranks yield while waiting. The machine is shared,
so CPU (not wall) time; the median of --repeat runs, the builds interleaved (new, before, before,
new, ...) so that a load change hits both alike.

--before DIR: also run another build's libwetbridge_liggghts.so (a folder; the driver's RUNPATH
yields to LD_LIBRARY_PATH) and report the ratios before/new from the same run, and the largest
difference of the domain slip (m/s) after the same run between the builds (0 when the builds give
bitwise the same trajectory).

--callgrind: instruction counts instead of CPU times (valgrind's callgrind; repeatable on a loaded
machine): two runs of STEPS and 2 STEPS timed steps, their difference (so without the setup) per
coupling interval: gas = gas_step() inclusive, coupling = couple() inclusive - gas, DEM = the
process total - couple(), summed over the ranks (the DEM side is then the sum, not the maximum,
over the ranks). Slow (about 50x): use --steps 30.

    PYTHONPATH=src .venv/bin/python scripts/bench_cfddem.py [OUTDIR] [--steps 300]
        [--scenes small,thesis,thesis_wet] [--repeat 3] [--ranks 1,2] [--before DIR] [--callgrind]
"""
import argparse
import math
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd

from wetbridge.cfddem.case import neighbor_values
from wetbridge.dem import inputs, run_driver
from wetbridge.dem.runner import DRIVER, thermo_rows
from wetbridge.io import write_csv, write_text

D_P, RHO_P = 1.45e-4, 1600.0
H = 0.008 / 18
SCENES = {"small": ((6, 24, 6), False), "thesis": ((18, 72, 18), False), "thesis_wet": ((18, 72, 18), True)}
H0_WET, BO, BOCA = 0.1, 200.0, 90.0
NVEC = 21


def wet_lines():
    """fix wet/bridge model C (the fix's default closure) and the bridges-per-particle column"""
    sigma, mu_l = inputs.liquid_from_groups(BO, BOCA, d_p=D_P, rho_p=RHO_P)
    return inputs.fix_line("C", sigma, mu_l, film=H0_WET, fix_id="wb") + "\ncompute wbn all reduce ave f_wb[3]\n"


def scene_input(cells, wet=False):
    box = [n * H for n in cells]
    s = D_P * (math.pi / 6 / 0.05) ** (1 / 3)
    nb = neighbor_values(D_P)        # the cfddem stage's neighbour list (skin, bins of the cutoff)
    return f"""# bench_cfddem: dry bed of Table 6.2 particles, phi_p 0.05 (lattice), {cells} gas cells
atom_style granular
atom_modify map array sort 1000 0.0
boundary p p p
newton off
communicate single vel yes
units si
region box block 0 {box[0]!r} 0 {box[1]!r} 0 {box[2]!r} units box
create_box 1 box
neighbor {nb["skin"]!r} bin
neigh_modify delay 0 binsize {nb["binsize"]!r}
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
{wet_lines() if wet else ""}fix grav all gravity 9.81 vector 0 0 -1
fix gas all wetbridge/gas grid {cells[0]} {cells[1]} {cells[2]} rho_g 2.28 mu_g 2.5e-5 couple_every 10 gravity 0 0 -9.81
fix integr all nve/sphere
timestep 1e-6
thermo_style custom step atoms {" ".join(f"f_gas[{i}]" for i in range(1, NVEC + 1))}{" c_wbn" if wet else ""}
thermo_modify format float %.17g
run 0
"""


def run_one(case, scene, steps, nprocs=1, libdir=None):
    """one timed run; libdir: another build's folder (LD_LIBRARY_PATH), None: this build"""
    cells, wet = SCENES[scene]
    case.mkdir(parents=True, exist_ok=True)
    write_text(case / "in.case", scene_input(cells, wet))
    write_text(case / "timed.in", f"thermo {steps}\nrun {steps}\n")
    saved = {k: os.environ.get(k) for k in ("WETBRIDGE_TIMED_INPUT", "LD_LIBRARY_PATH")}
    os.environ["WETBRIDGE_TIMED_INPUT"] = "timed.in"
    if libdir is not None:
        os.environ["LD_LIBRARY_PATH"] = str(Path(libdir).resolve())
    try:
        out = run_driver("in.case", cwd=case, nprocs=nprocs, log="log.liggghts", timeout=3600)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    m = re.search(r"wetbridge timed input: cpu_max (\S+) cpu_sum (\S+) wall (\S+)", out)
    rows = thermo_rows(out, NVEC + 2 + int(wet))   # step, atoms, the fix vector (, bridges per particle)
    first, last = rows[-2], rows[-1]          # the timed run's setup row and its last row
    total = float(m.group(1))
    gas = last[1 + 15] - first[1 + 15]
    cpl = last[1 + 16] - first[1 + 16]
    ncpl = last[1 + 17] - first[1 + 17]
    return {"ranks": nprocs, "atoms": int(last[1]), "cells": cells[0] * cells[1] * cells[2], "steps": steps,
            "couplings": int(ncpl), "cpu_total_s": total, "cpu_gas_s": gas, "cpu_coupling_s": cpl,
            "cpu_dem_s": total - gas - cpl, "cg_iterations_last": int(last[1 + 18]),
            "bridges_per_particle": float(last[-1]) if wet else 0.0, "wall_s": float(m.group(3)),
            "slip_m_s": last[1 + 7]}


def _callgrind_counts(case, nprocs, libdir):
    """instructions of one valgrind run (see parse_callgrind), summed over the ranks"""
    for f in case.glob("callgrind.out.*"):
        f.unlink()
    cmd = ["valgrind", "--tool=callgrind", "--callgrind-out-file=callgrind.out.%p", str(DRIVER), "-in", "in.case", "-log", "none"]
    if nprocs > 1:
        cmd = [shutil.which("mpirun"), "--oversubscribe", "-np", str(nprocs)] + cmd
    env = dict(os.environ, WETBRIDGE_TIMED_INPUT="timed.in")
    if libdir is not None:
        env["LD_LIBRARY_PATH"] = str(Path(libdir).resolve())
    subprocess.run(cmd, cwd=case, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=3600)
    return parse_callgrind(case)


def parse_callgrind(case):
    """(process total, couple() incl., gas_step() incl.) of the callgrind.out.* files in case"""
    tot = [0, 0, 0]
    for f in sorted(case.glob("callgrind.out.*")):
        text = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(f)],
                              capture_output=True, text=True, check=True).stdout
        for line in text.splitlines():
            m = re.match(r"\s*([\d,]+) \(.*?\)\s+(.*)$", line)
            if not m or "=>" in line:
                continue
            n, what = int(m.group(1).replace(",", "")), m.group(2)
            # a function's own entry names its object ([...so]) and includes its code inlined from
            # headers, which callgrind also lists on its own without the object: not counted twice
            if not what.startswith("PROGRAM TOTALS") and " [" not in what:
                continue
            if what.startswith("PROGRAM TOTALS"):
                tot[0] += n
            elif what.split(" [")[0].endswith("FixWetbridgeGas::couple()"):
                tot[1] += n
            elif what.split(" [")[0].endswith("FixWetbridgeGas::gas_step(double, double)"):
                tot[2] += n
    return tot


def callgrind_one(case, scene, steps, nprocs=1, libdir=None):
    """instructions per coupling interval: difference of a 2 STEPS and a STEPS run"""
    cells, wet = SCENES[scene]
    counts = []
    for n in (steps, 2 * steps):
        d = case / f"steps{n}"
        d.mkdir(parents=True, exist_ok=True)
        write_text(d / "in.case", scene_input(cells, wet))
        write_text(d / "timed.in", f"thermo {n}\nrun {n}\n")
        counts.append(_callgrind_counts(d, nprocs, libdir))
    ncpl = steps // 10
    tot, cpl, gas = (b - a for a, b in zip(*counts))
    return {"ranks": nprocs, "steps": steps, "couplings": ncpl, "dem_Minstr": (tot - cpl) / ncpl / 1e6,
            "gas_Minstr": gas / ncpl / 1e6, "coupling_Minstr": (cpl - gas) / ncpl / 1e6,
            "gas_plus_coupling_over_dem": cpl / (tot - cpl)}


def per_coupling(runs):
    """medians over the runs of one scene, rank count and build, per coupling interval"""
    n = runs[0]["couplings"]
    med = lambda k: float(np.median([r[k] for r in runs]))
    dem, gas, cpl = med("cpu_dem_s"), med("cpu_gas_s"), med("cpu_coupling_s")
    return {"dem_ms": 1e3 * dem / n, "gas_ms": 1e3 * gas / n, "coupling_ms": 1e3 * cpl / n,
            "gas_plus_coupling_over_dem": float(np.median([(r["cpu_gas_s"] + r["cpu_coupling_s"]) / r["cpu_dem_s"] for r in runs])),
            "ratio_range": f"{min((r['cpu_gas_s'] + r['cpu_coupling_s']) / r['cpu_dem_s'] for r in runs):.3f}-"
                           f"{max((r['cpu_gas_s'] + r['cpu_coupling_s']) / r['cpu_dem_s'] for r in runs):.3f}",
            "cg_iterations_last": runs[-1]["cg_iterations_last"], "bridges_per_particle": runs[-1]["bridges_per_particle"],
            "slip_m_s": runs[-1]["slip_m_s"],
            "atoms": runs[0]["atoms"], "cells": runs[0]["cells"], "steps": runs[0]["steps"], "repeats": len(runs)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("outdir", nargs="?", default="results/bench_cfddem")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--scenes", default="small,thesis,thesis_wet")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--ranks", default="1,2", help="MPI ranks to run, e.g. 1,2 (every rank solves the same gas problem)")
    ap.add_argument("--before", default=None, help="folder with another build's libwetbridge_liggghts.so, run alongside")
    ap.add_argument("--callgrind", action="store_true", help="instruction counts (valgrind callgrind) instead of CPU times")
    a = ap.parse_args()
    # MPI ranks yield the core while they wait (as in bench_dem.py): with the cores shared, a
    # busy-polling rank would count other jobs' time as its own CPU time
    os.environ["OMPI_MCA_mpi_yield_when_idle"] = "1"
    out = Path(a.outdir)
    ranks = [int(x) for x in a.ranks.split(",")]
    if any(n < 1 for n in ranks):
        raise SystemExit("--ranks: each entry must be an integer >= 1")
    scenes = a.scenes.split(",")
    for name in scenes:
        if name not in SCENES:
            raise SystemExit(f"--scenes: unknown scene '{name}' (allowed: {', '.join(SCENES)})")
    if a.before is not None and not (Path(a.before) / "libwetbridge_liggghts.so").is_file():
        raise SystemExit(f"--before: no libwetbridge_liggghts.so in {a.before}")
    if a.repeat < 1:
        raise SystemExit("--repeat must be >= 1")
    builds = [("new", None)] + ([("before", a.before)] if a.before else [])
    if a.callgrind:
        if shutil.which("valgrind") is None:
            raise SystemExit("--callgrind: valgrind not found (package valgrind)")
        if a.steps % 10:
            raise SystemExit("--callgrind: --steps must be a multiple of couple_every (10)")
        recs = []
        for name, nprocs in [(n, r) for n in scenes for r in ranks]:
            for build, lib in builds:
                r = callgrind_one(out / f"cg_{name}_np{nprocs}_{build}", name, a.steps, nprocs, lib)
                recs.append({"scene": name, "build": build, **r})
                print(f"{name} {nprocs} rank(s) {build}: DEM {r['dem_Minstr']:.1f}M, gas {r['gas_Minstr']:.1f}M, coupling "
                      f"{r['coupling_Minstr']:.1f}M instructions per coupling interval", flush=True)
        df = pd.DataFrame(recs)
        write_csv(out / "callgrind.csv", df, index=False)
        text = df.to_string(index=False, float_format=lambda v: f"{v:.4g}")
        write_text(out / "callgrind.md", "instructions per coupling interval (10 DEM steps), millions, callgrind\n\n" + text + "\n")
        print(text)
        return
    recs, runs = [], []
    for name, nprocs in [(n, r) for n in scenes for r in ranks]:
        got = {b: [] for b, _ in builds}
        for k in range(a.repeat):
            order = builds if k % 2 == 0 else builds[::-1]      # new before, before new, ...
            for build, lib in order:
                r = run_one(out / f"{name}_np{nprocs}_{build}_{k}", name, a.steps, nprocs, lib)
                r.update(scene=name, build=build, repeat=k)
                runs.append(r)
                got[build].append(r)
                print(f"{name} {nprocs} rank(s) {build} run {k + 1}/{a.repeat}: total {r['cpu_total_s']:.3f} s, gas "
                      f"{r['cpu_gas_s']:.3f} s, coupling {r['cpu_coupling_s']:.3f} s, CG iterations {r['cg_iterations_last']}", flush=True)
        for build, _ in builds:
            recs.append({"scene": name, "ranks": nprocs, "build": build, **per_coupling(got[build])})
        if a.before:
            new, old = recs[-2], recs[-1]
            recs.append({"scene": name, "ranks": nprocs, "build": "before/new", "dem_ms": old["dem_ms"] / new["dem_ms"],
                         "gas_ms": old["gas_ms"] / new["gas_ms"], "coupling_ms": old["coupling_ms"] / new["coupling_ms"],
                         "gas_plus_coupling_over_dem": old["gas_plus_coupling_over_dem"] / new["gas_plus_coupling_over_dem"],
                         # the same scene and steps: the builds' slip after the run, largest difference over the repeats
                         "slip_m_s": max(abs(a["slip_m_s"] - b["slip_m_s"]) for a, b in zip(got["new"], got["before"]))})
    write_csv(out / "runs.csv", pd.DataFrame(runs), index=False)
    df = pd.DataFrame(recs)
    for c in ("atoms", "cells"):
        df[c] = df[c].astype("Int64")
    write_csv(out / "bench.csv", df, index=False)
    cols = [c for c in ["scene", "ranks", "build", "atoms", "cells", "dem_ms", "gas_ms", "coupling_ms",
                        "gas_plus_coupling_over_dem", "ratio_range", "cg_iterations_last", "bridges_per_particle",
                        "slip_m_s"] if c in df]
    text = df[cols].to_string(index=False, na_rep="", float_format=lambda v: f"{v:.4g}")
    head = (f"CPU time per coupling interval (10 DEM steps), ms, medians of {a.repeat} runs of {a.steps} steps"
            + (f"; before = {a.before}, rows before/new: ratios (slip_m_s: the largest |slip new - slip before| "
               "after the same run)" if a.before else "") + "\n\n")
    write_text(out / "bench.md", head + text + "\n")
    print(text)


if __name__ == "__main__":
    main()
