"""Benchmark of fix wet/bridge: steps/s and particle-steps/s, side by side.

Scenes: periodic boxes of ~20k (28 x 28 x 26 = 20,384) and 64k (40^3) particles of Table 6.2
(d_p 145 um, random velocities 0.5 m/s, Bo = BoCa = 1, h0+ = 0.05) on a cubic lattice. The main
block are the bridged beds "20k_dense" and "64k_dense" (lattice 1.05 d_p, phi_p = 0.45: every
particle carries ~5 bridges; the prototype's numbers, plain contact = 4x easo, describe such
a bed); the secondary block the dilute "20k" and "64k" (lattice 2.19 d_p, phi_p = 0.05 of Table
6.2: almost no bridges, they show the fixed per-step cost of neighbour list, integration and the
fix). bench.md gives the bridges per particle of each scene (mean of the fix's per-atom output
f_wb[3] after the timed steps).
Clustered bed "20k_clustered" (and "64k_clustered"): the same particles and box as "20k"
("64k"), phi_p = 0.05 of Table 6.2, but as a wet fluidized bed forms them: compact agglomerates of
CLUSTER particles (grown one particle at a time, each touching a random one of the agglomerate,
at the closest to its centre of 8 random tries: a compact, touching, loosely packed agglomerate
as collisions build it, whose bridges form at once; touching pairs overlap by 1e-4 d_p),
each turned at random and placed at random in the
periodic box without overlap, each moving as one body with a random velocity (components uniform
in [-0.5, 0.5] m/s, as the dilute bed's particles). Built here rather than restarted from a CFD-DEM
state: the bench then needs no coupled run, is the same on every machine (seeded), and its bridges
per particle (bench.md) are fixed by the construction, not by how long a bed ran.
Variants: plain contact (pair gran hooke/stiffness only), wet/bridge model A, B, C, model C
with its forces one pair at a time (C_scalar: simd no, the scalar kernels instead of 4 pairs per
AVX2 vector), model C with forces switched off (bookkeeping cost), and LIGGGHTS's built-in
easo/capillary/viscous cohesion with the same liquid; each with 1 and 2 MPI ranks. Each run: WARM
steps (bridges form), then STEPS timed steps (timed.in, run by the driver with
WETBRIDGE_TIMED_INPUT; the dilute scenes 4 x STEPS unless --dilute-steps). The
machine is shared with other jobs, so the cost is the CPU time of the timed steps (largest over
the ranks; the driver measures it): particle-steps per CPU second. LIGGGHTS's loop time (wall)
is kept in bench.csv. The variants are interleaved and each reports the median of its N runs (bench.csv: best and all). MPI ranks
yield the core while they wait for a message (OMPI_MCA_mpi_yield_when_idle=1, every variant): with
the cores shared, a rank that busy-polls while its partner is descheduled would count the other
jobs' time as its own CPU time (measured on 20k_dense model C, 2 ranks, load ~6: 8.3 and 8.7 CPU s
busy-polling, 6.4 and 5.6 s yielding).

Bridge reach (default ``--cutoff common``): one contact distance factor F, the one fix wet/bridge
needs for model C (largest bridge: the (6.11) fixed point of two equal films, D.3, D_rup (6.13)
+ 10%). easo gets maxSeparationDistanceRatio = F/1.1 (it registers 1.1 x that ratio as the factor
of pair gran's list, (R_i + R_j) F + skin), i.e. its bridges break at a gap of about model A's
D_rup. fix wet/bridge at its default keeps pair gran's list narrow (F = 1, as plain) and finds
bridge partners beyond it by tag among the ghosts, whose cutoff it raises to 2 R_max F + skin (the
same ghost shell as easo's). ``--cutoff wide``: wet/bridge also widens the list to F (cutoff_factor
F, the behaviour before the narrow mode). ``--cutoff own``: easo ratio 1.1, wet/bridge default. ``--before LIBDIR``: also runs A, B and C with another build of
libwetbridge_liggghts.so (e.g. an older commit), for a before/after comparison in the same run
(for a library from before the named closure keywords, which has not their error message, the
closure keyword written without the constants' names, as it reads it).

``--callgrind``: also counts the instructions of each variant's timed steps (valgrind callgrind,
1 rank, collection only inside the driver's wetbridge_timed_input, which runs timed_cg.in):
repeatable on a loaded machine, unlike its CPU time. bench.md then gives the instructions and their
ratio to plain. The CPU tables give the median over the repeats (and bench.csv the best and all).

    .venv/bin/python scripts/bench_dem.py [OUTDIR] [--steps 300] [--warm 200] [--scenes 20k_dense,64k]
        [--ranks 1,2] [--repeat 3] [--repeat-64k 2]
"""
import argparse
import functools
import os
import re
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from wetbridge.closures import published
from wetbridge.dem import inputs, run_driver, runner, scenes
from wetbridge.forces import rupture_distance
from wetbridge.scaling import film_to_liquid
from wetbridge.io import write_csv, write_text

#: scene -> (particles per side, lattice spacing / d_p): "*_dense" bridged packings (phi_p = 0.45,
#: spacing 1.05 d_p), "20k"/"64k" at the solids fraction of Table 6.2 (phi_p = 0.05: spacing 2.19 d_p)
SCENES = {"20k_dense": ((28, 28, 26), 1.05), "64k_dense": ((40, 40, 40), 1.05),
          "20k": ((28, 28, 26), 2.19), "64k": ((40, 40, 40), 2.19),
          "20k_clustered": ((28, 28, 26), 2.19), "64k_clustered": ((40, 40, 40), 2.19)}
CLUSTER = 30          # particles per agglomerate of the clustered scenes
D_P = 1.45e-4
DEFAULT_SCENES = "20k_dense,64k_dense,20k,64k"   # bridged beds first, the dilute ones as a second block
VARIANTS = ["plain", "easo", "A", "B", "C", "C_scalar", "C_noforce"]
BEFORE = ["A_before", "B_before", "C_before"]
H0 = 0.05


def common_factor(h0=H0):
    """Contact distance factor of fix wet/bridge's default for model C (published mono closure):
    1 + 1.1 D_rup/(2R) for the fixed-point volume 2 L phi/(1 + phi) of two equal films."""
    L = film_to_liquid(h0, 1.0)
    phi = max(published("mono").mobilities(h0, h0, 0.0))
    return 1.0 + 0.5 * 1.1 * float(rupture_distance(2.0 * L * phi / (1.0 + phi)))


@functools.lru_cache(maxsize=4)
def clusters(n_side, spacing, size=CLUSTER, d_p=D_P, v_amp=0.5, seed=12):
    """(positions, velocities) of the clustered scene: n = nx ny nz particles in the box of the
    lattice scene (n_side, spacing) as compact agglomerates of ``size`` touching particles (see
    the docstring); the last agglomerate takes the remainder. Zero total momentum."""
    rng = np.random.default_rng(seed)
    n = int(np.prod(n_side))
    box = np.asarray(n_side, float) * spacing * d_p
    touch = d_p * (1.0 - 1e-4)           # neighbours overlap by 1e-4 d_p: D <= 0, a bridge at once
    pos, vel = [], []
    left = n
    while left > 0:
        m = min(size, left)
        sites = [np.zeros(3)]
        while len(sites) < m:            # the next particle touching a random one, closest to the centre of 8 tries
            s_ = np.asarray(sites)
            best = None
            for _ in range(8):
                u = rng.normal(size=3)
                cand = s_[rng.integers(len(s_))] + touch * u / np.linalg.norm(u)
                if np.all(np.linalg.norm(s_ - cand, axis=1) >= touch * (1.0 - 1e-9)):
                    r = np.linalg.norm(cand - s_.mean(axis=0))
                    if best is None or r < best[0]:
                        best = (r, cand)
            if best is not None:
                sites.append(best[1])
        sites = np.asarray(sites)
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))                 # random rotation
        sites = (sites - sites.mean(axis=0)) @ q.T
        placed = cKDTree(np.concatenate(pos), boxsize=box) if pos else None
        for _ in range(10000):                                        # 1.5 d_p from every earlier particle
            c = np.mod(sites + rng.uniform(0.0, 1.0, 3) * box, box)
            if placed is None or np.isinf(placed.query(c, distance_upper_bound=1.5 * d_p)[0]).all():
                break
        else:
            raise RuntimeError("no room for the next agglomerate")
        pos.append(c)
        vel.append(np.repeat(rng.uniform(-v_amp, v_amp, (1, 3)), m, axis=0))
        left -= m
    v = np.concatenate(vel)
    return np.concatenate(pos), v - v.mean(axis=0), box


def clustered_input(text: str, d: Path, scene: str, rho_p=1600.0) -> str:
    """The lattice scene's input with its atoms replaced by the agglomerates of :func:`clusters`
    (a data file read instead of create_box / create_atoms / velocity)."""
    n_side, spacing = SCENES[scene]
    x, v, box = clusters(n_side, spacing)
    x, v, box = x.tolist(), v.tolist(), box.tolist()      # Python floats: repr round-trips
    lines = [f"wetbridge bench: {len(x)} particles in agglomerates of {CLUSTER}", "",
             f"{len(x)} atoms", "1 atom types", ""]
    lines += [f"0 {box[a]!r} {lo}lo {lo}hi" for a, lo in enumerate("xyz")]
    lines += ["", "Atoms", ""]
    lines += [f"{i + 1} 1 {D_P!r} {rho_p!r} {p[0]!r} {p[1]!r} {p[2]!r}" for i, p in enumerate(x)]
    lines += ["", "Velocities", ""]
    lines += [f"{i + 1} {u[0]!r} {u[1]!r} {u[2]!r} 0 0 0" for i, u in enumerate(v)]
    write_text(d / "clusters.data", "\n".join(lines) + "\n")
    out, skip = [], False
    for line in text.splitlines():
        if line.startswith("create_box"):
            out.append("read_data clusters.data")
        elif line.startswith("create_atoms"):
            skip = True
        elif skip and line.startswith("# wetbridge: end"):
            skip = False
            out.append(line)
        elif not skip:
            out.append(line)
    return "\n".join(out) + "\n"


def named_closure(libdir) -> bool:
    """Whether the library in libdir reads the closure constants by name (its message for a
    missing one is in the binary)."""
    return b"closure constant %s missing" in (Path(libdir) / "libwetbridge_liggghts.so").read_bytes()


def case(root: Path, scene, variant, steps, warm, factor=None, wet_factor=None, cg_steps=100, named=True):
    sig, mu = inputs.liquid_from_groups(1.0, 1.0)
    h0 = H0
    base = variant.replace("_before", "")
    model = {"plain": "dry", "easo": "dry", "A": "A", "B": "B", "C": "C", "C_scalar": "C", "C_noforce": "C"}[base]
    d = root / f"{scene}_{variant}"
    n_side, spacing = SCENES[scene]
    inp = scenes.bed_case(d, model=model, n_side=n_side, spacing_over_d=spacing, h0=h0, sigma=sig, mu=mu, v_rms=0.5, dt=1e-6,
                          thermo_every=steps, capillary=base != "C_noforce", viscous=base != "C_noforce",
                          cutoff_factor=wet_factor if model != "dry" else None)
    text = inp.read_text()
    if scene.endswith("_clustered"):
        text = clustered_input(text, d, scene)
    if variant.endswith("_before") and not named:   # a library from before the closure keywords: the values only
        names = "|".join(inputs.CLOSURE_KEYS)
        text = re.sub(rf"closure (mono|poly)((?: (?:{names}) \S+)+)",
                      lambda m: "closure " + m.group(1) + " " + " ".join(m.group(2).split()[1::2]), text)
    if base == "C_scalar":     # model C's forces one pair at a time (the scalar kernels)
        assert "wet/bridge model C" in text
        text = text.replace("wet/bridge model C", "wet/bridge simd no model C")
    if variant == "easo":
        liquid_percent = 100.0 * ((1 + h0) ** 3 - 1)           # surface liquid in % of solid volume (6.6)
        contact = (d / "contact.in").read_text().replace(
            "tangential history absolute_damping on",
            "tangential history cohesion easo/capillary/viscous absolute_damping on")
        props = "\n".join([
            "fix e1 all property/global minSeparationDistanceRatio scalar 1.01",
            f"fix e2 all property/global maxSeparationDistanceRatio scalar {(factor / 1.1 if factor else 1.1)!r}",
            f"fix e3 all property/global surfaceLiquidContentInitial scalar {liquid_percent!r}",
            f"fix e4 all property/global surfaceTension scalar {sig!r}",
            f"fix e5 all property/global fluidViscosity scalar {mu!r}",
            "fix e6 all property/global contactAngle peratomtype 0.0"])
        (d / "contact.in").write_text(props + "\n" + contact)
    if model != "dry":   # bridges per particle: mean of the per-atom bridge count, at thermo steps only
        text += "compute wbn all reduce ave f_wb[3]\nthermo_style custom step atoms ke f_wb[1] f_wb[2] f_wb[3] c_wbn\n"
    inp.write_text(text + f"run {warm}\n")
    (d / "timed.in").write_text(f"run {steps}\n")
    (d / "timed_cg.in").write_text(f"run {cg_steps}\n")
    return inp


def loop_time(log: str):
    m = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", log)
    t, p, s, n = m[-1]
    return float(t), int(p), int(s), int(n)


def timed_cpu(stdout: str):
    """(cpu_max, cpu_sum, wall) of the driver's timed input (see driver.cpp)."""
    m = re.findall(r"wetbridge timed input: cpu_max ([0-9.eE+-]+) cpu_sum ([0-9.eE+-]+) wall ([0-9.eE+-]+)", stdout)
    if not m:
        raise RuntimeError("the driver printed no timed-input line (rebuild: cmake --build build)")
    return tuple(float(v) for v in m[-1])


def thermo_last(log: str, column: str):
    """The value of a thermo column at the last thermo line of the log (NaN if absent)."""
    lines = log.splitlines()
    heads = [i for i, l in enumerate(lines) if l.split()[:2] == ["Step", "Atoms"]]
    if not heads or column not in lines[heads[-1]].split():
        return float("nan")
    cols = lines[heads[-1]].split()
    last = None
    for l in lines[heads[-1] + 1:]:
        if len(l.split()) != len(cols):
            break
        last = l.split()
    return float(last[cols.index(column)])


def bridges(log: str):
    """Bridges (global count, f_wb[3]) after the timed steps."""
    return thermo_last(log, "wb[3]")   # LIGGGHTS heads f_wb[3] as wb[3]


def bridges_per_particle(log: str):
    """Mean of the fix's per-atom bridge count (f_wb[3] per atom, via compute reduce ave) after the timed steps."""
    return thermo_last(log, "wbn")


def callgrind_instructions(inp: Path, before=None) -> int:
    """Instructions executed in the timed input timed_cg.in (--callgrind-steps steps, 1 rank) under
    valgrind callgrind."""
    env = dict(os.environ, WETBRIDGE_TIMED_INPUT="timed_cg.in")
    if before:
        env["LD_LIBRARY_PATH"] = str(Path(before).resolve())
    out = inp.parent / "callgrind.out"
    driver = runner.DRIVER
    cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", "--collect-atstart=no",
           "--toggle-collect=wetbridge_timed_input", str(driver), "-in", inp.name, "-log", "log.callgrind"]
    subprocess.run(cmd, cwd=inp.parent, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    m = re.search(r"^summary:\s+(\d+)", out.read_text(errors="replace"), re.M)
    if not m:
        raise RuntimeError(f"no callgrind summary in {out}")
    return int(m.group(1))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("outdir", nargs="?", default="results/dem/bench")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--dilute-steps", type=int, default=None,
                    help="timed steps on the dilute scenes (default 4 x --steps: their runs are short, the noise large)")
    ap.add_argument("--warm", type=int, default=200)
    ap.add_argument("--scenes", default=DEFAULT_SCENES)
    ap.add_argument("--ranks", default="1,2")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--repeat", type=int, default=3, help="N interleaved runs per variant, median reported (the machine is shared)")
    ap.add_argument("--repeat-64k", type=int, default=None, help="N runs for the 64k scenes (default: --repeat)")
    ap.add_argument("--cutoff", choices=["common", "wide", "own"], default="common",
                    help="common: one neighbour contact factor for wet/bridge and easo (see the docstring)")
    ap.add_argument("--before", default=None, help="folder with another libwetbridge_liggghts.so: adds A_before, B_before, C_before")
    ap.add_argument("--callgrind", action="store_true", help="also count each variant's instructions (1 rank)")
    ap.add_argument("--callgrind-steps", type=int, default=100, help="timed steps under callgrind (after --warm)")
    a = ap.parse_args()
    os.environ.setdefault("OMPI_MCA_mpi_yield_when_idle", "1")   # see the docstring
    root = Path(a.outdir)
    factor = common_factor() if a.cutoff in ("common", "wide") else None
    wet_factor = factor if a.cutoff == "wide" else None
    variants = a.variants.split(",") + (BEFORE if a.before else [])
    named = named_closure(a.before) if a.before else True
    dilute_steps = a.dilute_steps or 4 * a.steps
    rows, loads = [], []
    for scene in a.scenes.split(","):
        for ranks in [int(r) for r in a.ranks.split(",")]:
            steps = dilute_steps if scene in ("20k", "64k") else a.steps   # bridged (dense, clustered) or dilute
            cases = {v: case(root / "cases", scene, v, steps, a.warm, factor, wet_factor, a.callgrind_steps, named) for v in variants}
            best, runs = {}, {}
            nrep = a.repeat_64k if (a.repeat_64k and scene.startswith("64k")) else a.repeat
            for rep in range(nrep):              # interleaved repetitions, median and best kept
                for variant, inp in cases.items():
                    load = os.getloadavg()[0]
                    t0 = time.perf_counter()
                    saved = {k: os.environ.get(k) for k in ("LD_LIBRARY_PATH", "WETBRIDGE_TIMED_INPUT")}
                    os.environ["WETBRIDGE_TIMED_INPUT"] = "timed.in"
                    if variant.endswith("_before"):            # the driver's RUNPATH yields to this
                        os.environ["LD_LIBRARY_PATH"] = str(Path(a.before).resolve())
                    try:
                        out = run_driver(inp.name, cwd=inp.parent, nprocs=ranks)
                    finally:
                        for k, v in saved.items():
                            if v is None:
                                os.environ.pop(k, None)
                            else:
                                os.environ[k] = v
                    wall = time.perf_counter() - t0
                    log = (inp.parent / "log.liggghts").read_text(errors="replace")
                    t, p, s_, n = loop_time(log)
                    cpu, cpu_sum, _ = timed_cpu(out)
                    loads.append(load)
                    runs.setdefault(variant, []).append(cpu)
                    if variant not in best or cpu < best[variant]["cpu_s"]:
                        best[variant] = dict(scene=scene, variant=variant, ranks=p, atoms=n, steps=s_, cpu_s=cpu,
                                             cpu_sum_s=cpu_sum, loop_s=t, steps_per_s=s_ / cpu,
                                             particle_steps_per_s=n * s_ / cpu, particle_steps_per_wall_s=n * s_ / t,
                                             bridges=bridges(log), bridges_per_particle=bridges_per_particle(log),
                                             repeats=nrep, wall_s=wall, load_before=load)
                    print(scene, ranks, rep, variant, f"{n * s_ / cpu:.3g} particle-steps/CPU s",
                          f"(loop {n * s_ / t:.3g}/s, load {load:.1f})", flush=True)
            for variant, r in best.items():
                cpus = runs[variant]
                r.update(cpu_best_s=min(cpus), cpu_median_s=statistics.median(cpus), cpu_all_s=" ".join(f"{c:.4g}" for c in cpus))
                r["particle_steps_per_s"] = r["atoms"] * r["steps"] / r["cpu_median_s"]
                if a.callgrind and ranks == 1:
                    r["instructions"] = callgrind_instructions(cases[variant], a.before if variant.endswith("_before") else None)
                    print(scene, variant, f"{r['instructions']:.4g} instructions", flush=True)
            rows.extend(best.values())
    df = pd.DataFrame(rows)
    base = df[df.variant == "easo"].set_index(["scene", "ranks"]).particle_steps_per_s
    df["vs_easo"] = [r.particle_steps_per_s / base.get((r.scene, r.ranks), float("nan")) for r in df.itertuples()]
    plain = df[df.variant == "plain"].set_index(["scene", "ranks"])
    df["cpu_vs_plain"] = [r.cpu_median_s / plain.cpu_median_s.get((r.scene, r.ranks), float("nan")) for r in df.itertuples()]
    if "instructions" in df:
        df["instr_vs_plain"] = [r.instructions / plain.instructions.get((r.scene, r.ranks), float("nan")) for r in df.itertuples()]
    write_csv(root / "bench.csv", df)
    cols = [v for v in VARIANTS + BEFORE if v in set(df.variant)]
    order = [(sc, int(r)) for sc in a.scenes.split(",") for r in a.ranks.split(",")]   # bridged beds first

    def pivot(values, fmt):
        t = df.pivot_table(index=["scene", "ranks"], columns="variant", values=values)
        return t.reindex([o for o in order if o in t.index])[cols].map(fmt).to_markdown()

    skin = "skin 0.1 d_p"
    if a.cutoff == "wide":
        cut = (f"pair gran's list (R_i + R_j) F + skin, {skin}: F = {factor:.4f} for every wet/bridge variant and easo "
               f"(easo maxSeparationDistanceRatio {factor / 1.1:.4f}), F = 1 for plain")
    elif a.cutoff == "common":
        cut = (f"bridge reach F = {factor:.4f} for every variant with liquid, {skin}: easo's list (R_i + R_j) F + skin "
               f"(maxSeparationDistanceRatio {factor / 1.1:.4f}); wet/bridge: pair gran's list F = 1 as plain, "
               f"ghosts to 2 R F + skin, bridge partners by tag")
    else:
        cut = f"{skin}: easo maxSeparationDistanceRatio 1.1 (list F = 1.21), wet/bridge default, plain F = 1"
    reps = f"{a.repeat} runs" + (f" (64k scenes: {a.repeat_64k})" if a.repeat_64k and a.repeat_64k != a.repeat else "")
    wet = [v for v in cols if v not in ("plain", "easo")]
    bpp = df[df.variant.isin(wet)].pivot_table(index="scene", columns="variant", values="bridges_per_particle", aggfunc="mean")
    bpp = bpp.reindex([sc for sc in a.scenes.split(",") if sc in bpp.index])[[v for v in wet if v in bpp.columns]]
    md = [f"particle-steps per CPU second (largest over the ranks; median of {a.repeat} interleaved runs), "
          f"{a.steps} timed steps on the bridged beds and {dilute_steps} on the dilute ones, after "
          f"{a.warm} warm-up steps, dt 1e-6 s; same lattice, dt, steps, skin and "
          "contact model for every variant of a scene",
          f"shared machine: 1-min load average before the runs {min(loads):.1f} to {max(loads):.1f} "
          f"(median {sorted(loads)[len(loads) // 2]:.1f}; per run in bench.csv, with LIGGGHTS's wall loop time); "
          f"MPI ranks yield while waiting (OMPI_MCA_mpi_yield_when_idle={os.environ['OMPI_MCA_mpi_yield_when_idle']})",
          "", cut,
          "(*_before: the same cases with the library given by --before)" if a.before else "", "",
          "bridges per particle after the timed steps (mean of the fix's per-atom bridge count f_wb[3]; "
          "mean over the rank counts): what each scene tests", "",
          bpp.map(lambda x: f"{x:.2f}").to_markdown(), "",
          pivot("particle_steps_per_s", lambda x: f"{x:.3g}"), "",
          "ratio to easo (target for wet/bridge: >= 1.2 on the bridged beds *_dense, the scene of the target: a box "
          "with bridges where plain contact is ~4x easo). On the dilute beds almost nothing is bridged and plain contact "
          "itself is only slightly faster than easo: its ratio (column plain) is the ceiling for any model that adds "
          "work to plain contact.", ""]
    if "easo" in set(df.variant):
        md.append(pivot("vs_easo", lambda x: f"{x:.2f}"))
    if "plain" in set(df.variant):
        md += ["", "median CPU time of the timed steps over plain contact's (same scene, ranks)", "",
               pivot("cpu_vs_plain", lambda x: f"{x:.3f}")]
    if "instructions" in df:
        one = df[df.ranks == 1]
        t = one.pivot_table(index="scene", columns="variant", values="instructions")
        t = t.reindex([sc for sc in a.scenes.split(",") if sc in t.index])[[c for c in cols if c in t.columns]]
        md += ["", f"instructions of {a.callgrind_steps} timed steps after the warm-up (callgrind, 1 rank)", "", t.map(lambda x: f"{x:.4g}").to_markdown()]
        t = one.pivot_table(index="scene", columns="variant", values="instr_vs_plain")
        t = t.reindex([sc for sc in a.scenes.split(",") if sc in t.index])[[c for c in cols if c in t.columns]]
        md += ["", "instructions over plain contact's", "", t.map(lambda x: f"{x:.4f}").to_markdown()]
    write_text(root / "bench.md", "\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
