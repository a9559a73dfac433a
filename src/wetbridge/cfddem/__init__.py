"""CFD-DEM stage: wet fluidized beds in a fully periodic box (thesis ch. 6, Tables 6.1-6.2).

LIGGGHTS with ``fix wet/bridge`` (models A, B, C; or dry) and the gas phase ``fix wetbridge/gas``
(src/liggghts), whose drag law has its Python reference in :mod:`.drag`. A run of the ``cfddem`` configuration section (:mod:`.scene`: parameters, derived
values, particle placement) is rendered into a case folder (:mod:`.case`), run in restartable
chunks with progress lines, the stop rule and the agglomerates of every output interval
(:mod:`.run`) and turned into its outputs (:mod:`.post`). :func:`resources` estimates a run's
SLURM resources from its scene; the regime stage (:mod:`wetbridge.regime.collect`) reads the runs.
:func:`run_stage` does all of it for one run; :func:`check_config` checks the section.
"""
from __future__ import annotations

from pathlib import Path

from .scene import CfdDemError, Run, expand_runs, run_from_dict

#: per-run outputs under results/cfddem/<run>/
OUTPUTS = ["slip.csv", "liquid.csv", "snapshot.png", "slip.png", "agglomerates.csv", "agglomerates.png", "summary.json"]

__all__ = ["CfdDemError", "OUTPUTS", "Run", "check_config", "expand_runs", "resources", "run_from_dict", "run_stage", "summary_table"]


def run_stage(run, outdir, impacts_fix: str | None = None, out=None) -> dict:
    """Run (or resume) one CFD-DEM run in ``outdir/case`` and write its outputs to ``outdir``."""
    from . import post
    from .run import advance

    run = run if isinstance(run, Run) else run_from_dict(run)
    outdir = Path(outdir)
    case = outdir / "case"
    timing = advance(case, run, impacts_fix=impacts_fix, out=out)
    return post.write_outputs(case, outdir, run, timing)


#: CPU s per particle and DEM step when the config does not give cfddem.cost_per_particle_step
COST_PER_PARTICLE_STEP = 5.0e-7


def resources(run, cost_per_particle_step: float = COST_PER_PARTICLE_STEP) -> dict:
    """SLURM resources of one run estimated from its scene (:func:`wetbridge.cluster.dem_job`, the
    DEM beds' formula): ranks (threads), memory (as a DEM bed, + 1 kB per gas cell) and run time in
    minutes (N x steps to t_end x the measured CPU cost per particle-step / ranks, x 1.5, + the
    margin; the stop rule may end it sooner)."""
    import math

    from ..cluster import dem_job

    n, ranks = run.n_particles, int(run.nprocs)
    cells = math.prod(run.cells) if run.gas else 0
    job = dem_job(n, run.n_steps, ranks, cpu_s_per_particle_step=cost_per_particle_step, extra_mb=cells / 1000.0)
    return {"threads": ranks, "mem_mb": job["mem_mb"], "runtime": job["runtime"], "cpu_h": job["cpu_min"] / 60.0}


def check_config(section: dict) -> list[str]:
    """What the schema cannot say: finite numbers, run names, particle count, cell size against
    d_p, the contact time resolved by dt_p, the closure file; each message names the key."""
    from .scene import problems

    if not section or not section.get("enabled", False):
        return []
    try:
        runs = expand_runs(section)
    except (CfdDemError, TypeError) as exc:
        return [f"cfddem: {exc}"]
    if not runs:
        return ["cfddem: enabled but no runs (give cfddem.runs or cfddem.sweeps)"]
    import jsonschema

    from ..config import describe, load_schema

    # one run against the run schema, its "#/$defs/..." references resolved in the whole schema
    root = load_schema()
    validator = jsonschema.Draft202012Validator({**root["$defs"]["cfddem_run"], "$defs": root["$defs"]})
    out = []
    for r in runs:
        where = f"cfddem.runs[{r.name}]"
        # a sweep's values are checked here, as one run each (the schema sees only its lists)
        errs = [describe(e) for e in validator.iter_errors({**r.to_dict(), **r.extra})]
        out += [f"{where}: {m[len('<top level>: '):]}" if m.startswith("<top level>") else f"{where}.{m}"
                for m in errs]
        if not errs:
            out += problems(r, where)
    return out


def summary_table(summaries, out_csv):
    """One row per run (its summary.json): the parameters that vary in the thesis, the late-time
    slip over v_t, bridges per particle, conservation checks and the cost."""
    import json

    import pandas as pd

    from ..io import write_csv

    rows = []
    for path in summaries:
        s = json.loads(Path(path).read_text())
        r = s["run"]
        rows.append({"run": r["name"], "model": r["model"], "Bo": r["Bo"], "BoCa": r["BoCa"], "h0_plus": r["h0_plus"],
                     "liquid": r["liquid"], "n_particles": s["derived"]["n_particles"],
                     "t_over_tref_end": s["t_over_tref_end"], "slip_over_vt_late_mean": s["slip_over_vt_late_mean"],
                     "bridges_per_particle_final": s["bridges_per_particle_final"],
                     "bridge_liquid_fraction_final": s["bridge_liquid_fraction_final"],
                     "liquid_drift_rel_max": s["liquid_drift_rel_max"],
                     "momentum_over_scale_max": s["momentum_over_scale_max"],
                     "wall_s": s["timing"]["wall_s"], "gas_cpu_s": s["gas_cpu_s"], "coupling_cpu_s": s["coupling_cpu_s"]})
    df = pd.DataFrame(rows)
    write_csv(out_csv, df)
    return df
