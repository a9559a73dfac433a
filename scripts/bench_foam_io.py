"""Benchmark: wetbridge.dns.foam against foamlib (FoamFile / FoamFieldFile / FoamCase) on real cases.

    bench_foam_io.py CASE [CASE ...] [--run RUN_CASE] [--repeat N]

CASE: an initialised case (constant/polyMesh, 0/alpha.water), e.g. results/dns/work/<case>;
RUN_CASE: a case interFoam has run (postProcessing/, log.interFoam). Prints, per file kind, the
best-of-N read time of each reader side by side (ratio foamlib/own), whether both give the same
numbers, and what foamlib reads at all: binary and gzipped copies of the first CASE
(foamFormatConvert), the function-object tables (.dat), the raw sets, controlDict's sampling
plan line, the time directories and the solver log. Not a test: numbers for the README/docs.
foamlib is optional (pip install foamlib); without it only the own readers are timed.
"""
import argparse
import os
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from wetbridge.dns import foam, sampling

try:
    from foamlib import FoamCase, FoamFieldFile, FoamFile
except ImportError:  # pragma: no cover
    FoamFile = FoamFieldFile = FoamCase = None


def best(f, n):
    ts, out = [], None
    for _ in range(n):
        t = time.perf_counter()
        out = f()
        ts.append(time.perf_counter() - t)
    return min(ts), out


def trial(f):
    try:
        return "reads", f()
    except Exception as exc:  # what foamlib does with a file it is not made for
        return f"fails ({type(exc).__name__})", None


def internal_field(path: Path) -> np.ndarray:
    """The nonuniform internal field of a scalar field file, split from its list (own, for the
    comparison only: the project writes fields, it does not read them)."""
    t = path.read_text()
    k = t.index("(", t.index("internalField"))
    return np.array(t[k + 1:t.index(")", k)].split(), float)


def lib_mesh(case: Path):
    poly = case / "constant" / "polyMesh"
    return (np.asarray(FoamFile(poly / "points")[None]), FoamFile(poly / "faces")[None],
            np.asarray(FoamFile(poly / "owner")[None]), FoamFile(poly / "boundary")[None])


def compare(case: Path, n: int) -> None:
    poly = case / "constant" / "polyMesh"
    cells = len(foam.read_back_faces(case))
    tag = f"{case.name} ({cells} cells)"
    t_own, p_own = best(lambda: foam.read_points(poly), n)
    t_lib, p_lib = best(lambda: np.asarray(FoamFile(poly / "points")[None]), n)
    print(f"| points, ascii, {tag} | {t_own * 1e3:.1f} ms | {t_lib * 1e3:.1f} ms | {t_lib / t_own:.2f} | "
          f"equal: {np.array_equal(p_own, p_lib)} |")
    t_own, m_own = best(lambda: foam.read_poly_mesh(case), n)
    t_lib, m_lib = best(lambda: lib_mesh(case), n)
    same = np.array_equal(m_own[0], m_lib[0]) and np.array_equal(m_own[2], m_lib[2]) and \
        all(list(a) == list(b) for a, b in zip(m_own[1], m_lib[1]))
    print(f"| polyMesh points+faces+owner+boundary, ascii, {tag} | {t_own * 1e3:.1f} ms | {t_lib * 1e3:.1f} ms | "
          f"{t_lib / t_own:.2f} | equal: {same} |")
    alpha = case / "0" / "alpha.water"
    t_own, a_own = best(lambda: internal_field(alpha), n)
    t_lib, a_lib = best(lambda: np.asarray(FoamFieldFile(alpha).internal_field), n)
    print(f"| field 0/alpha.water, {tag} | {t_own * 1e3:.1f} ms (list split; not a project reader) | "
          f"{t_lib * 1e3:.1f} ms | {t_lib / t_own:.2f} | equal: {np.array_equal(a_own, a_lib)} |")


def formats(case: Path, n: int) -> None:
    env = dict(os.environ)
    env.setdefault("WM_PROJECT_DIR", "/usr/share/openfoam")
    with tempfile.TemporaryDirectory() as tmp:
        for fmt, comp in (("binary", "off"), ("ascii", "on")):
            dst = Path(tmp) / f"{fmt}_{comp}"
            shutil.copytree(case, dst, ignore=shutil.ignore_patterns("processor*", "postProcessing", "[1-9]*"))
            cd = dst / "system" / "controlDict"
            text = re.sub(r"^writeFormat\s+\w+;", f"writeFormat     {fmt};", cd.read_text(), flags=re.M)
            cd.write_text(re.sub(r"^writeCompression\s+\w+;", f"writeCompression {comp};", text, flags=re.M))
            r = subprocess.run(["foamFormatConvert", "-time", "0"], cwd=dst, env=env, capture_output=True)
            poly = dst / "constant" / "polyMesh"
            pts = next(poly.glob("points*"))
            print(f"\n{fmt}, compression {comp} (foamFormatConvert exit {r.returncode}, {pts.name}):")
            for name, f in (("own read_points", lambda: foam.read_points(poly)),
                            ("own read_poly_mesh", lambda: foam.read_poly_mesh(dst)),
                            ("foamlib points", lambda: np.asarray(FoamFile(pts)[None])),
                            ("foamlib faces", lambda: FoamFile(next(poly.glob("faces*")))[None]),
                            ("foamlib alpha.water", lambda: np.asarray(
                                FoamFieldFile(next((dst / "0").glob("alpha.water*"))).internal_field))):
                verdict, _ = trial(f)
                t = best(f, n)[0] * 1e3 if verdict == "reads" else float("nan")
                print(f"  {name}: {verdict}, {t:.1f} ms")


def run_outputs(case: Path, n: int) -> None:
    pp = case / "postProcessing"
    kinds = {"surfaceFieldValue.dat (wbWallAlpha)": ("wbWallAlpha_sphere2/*/surfaceFieldValue.dat", foam.read_dat),
             "volFieldValue.dat (liquidTotal)": ("liquidTotal/*/volFieldValue*.dat", foam.dat_rows),
             "fieldMinMax.dat (wbUmax)": ("wbUmax/*/fieldMinMax.dat", lambda f: foam.read_dat(f, 4)),
             "raw set (bridgeSampling rays)": ("bridgeSampling/*/rays2_alpha.water.xy", foam.read_raw_set)}
    print("\n| run output | own | foamlib |\n|---|---|---|")
    for label, (pattern, own) in kinds.items():
        f = sorted(pp.glob(pattern))[-1]
        t = best(lambda: own(f), n)[0]
        verdict, _ = trial(lambda: FoamFile(f)[None])
        print(f"| {label}, {sum(1 for _ in open(f))} lines | {t * 1e3:.2f} ms | {verdict} |")
    cd = case / "system" / "controlDict"
    plan = sampling.plan_from_controldict(cd.read_text())
    verdict, fns = trial(lambda: FoamFile(cd)["functions"])
    kept = fns is not None and sampling.PLAN_TAG.strip() in str(fns)
    print(f"| controlDict sampling plan (comment line) | {'reads' if plan else 'none'} | {verdict}, "
          f"plan line kept: {kept} |")
    t_own, own = best(lambda: [t for t, _ in foam.time_dirs(case)], n)
    t_lib, lib = best(lambda: [float(t.time) for t in FoamCase(case)], n)
    print(f"| time directories | {t_own * 1e3:.2f} ms {own} | {t_lib * 1e3:.2f} ms {lib} |")
    log = case / "log.interFoam"
    t = best(lambda: foam.cpu_seconds(log.read_text()), n)[0]
    verdict, _ = trial(lambda: FoamFile(log)[None])
    print(f"| log.interFoam ({log.stat().st_size} B) | {t * 1e3:.2f} ms | {verdict} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="+", type=Path)
    ap.add_argument("--run", type=Path, help="a case interFoam has run")
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    if FoamFile is None:
        raise SystemExit("foamlib is not installed: nothing to compare")
    print("| file | own (wetbridge.dns.foam) | foamlib | foamlib/own | same numbers |\n|---|---|---|---|---|")
    for case in a.cases:
        compare(case, a.repeat)
    formats(a.cases[0], a.repeat)
    if a.run:
        run_outputs(a.run, a.repeat)


if __name__ == "__main__":
    main()
