# cfddem stage (thesis ch. 6, Tables 6.1-6.2): wet fluidized beds in a fully periodic box, CFD-DEM with
# LIGGGHTS (fix wet/bridge + fix wetbridge/gas, built into build/ by dem_build).
#   cfddem_run      one run: results/cfddem/<run>/case (LIGGGHTS case, restart files; a killed run
#                   resumes from the last one; ends by the stop rule or at t_end) -> slip.csv, liquid.csv,
#                   snapshot.png, slip.png, agglomerates.csv/png, summary.json (+ impacts.png with impacts)
#                   resources: threads = nprocs (MPI ranks: tasks, common.smk mpi_resources), mem_mb
#                   and runtime (min) from the scene (wetbridge.cfddem.resources, cost_per_particle_step)
#   cfddem_summary  results/cfddem/summary.csv, one row per run
# Stage module: wetbridge.cfddem (run_stage, summary_table).
from wetbridge.cfddem import OUTPUTS as CFDDEM_OUTPUTS
from wetbridge.cfddem import resources as cfddem_resources

S_CFDDEM = config.get("cfddem", {"enabled": False})
CFDDEM_COST = S_CFDDEM.get("cost_per_particle_step", 5.0e-7)  # CPU s per particle-step (measured: study header)
CFDDEM_RES = {n: cfddem_resources(r, CFDDEM_COST) for n, r in CFDDEM_RUNS.items()}
CFDDEM_EXT = NATIVE_EXT

for _r in CFDDEM_RUNS:  # each run's folder stays under the results (names: wetbridge.config.NAME_PATTERN)
    under_results(f"{CFDDEM_DIR}/{_r}")
if CFDDEM_RUNS:
    ALL.extend(f"{CFDDEM_DIR}/{r}/{f}" for r in CFDDEM_RUNS for f in CFDDEM_OUTPUTS)
    ALL.append(f"{CFDDEM_DIR}/summary.csv")


def _cfddem_closure_input(w):
    r = CFDDEM_RUNS[w.run]
    return closure_inputs(r.closure) if r.model in ("B", "C") else []


rule cfddem_run:
    input:
        CFDDEM_EXT,
        _cfddem_closure_input,
        code("cfddem_run.py"),
    output:
        reported([f"{CFDDEM_DIR}/{{run}}/{f}" for f in CFDDEM_OUTPUTS], "cfddem_run.rst", "cfddem"),
    wildcard_constraints:
        run=NAME,
    params:
        run=lambda w: with_closure_file(CFDDEM_RUNS[w.run].to_dict()),
    threads: lambda w: CFDDEM_RUNS[w.run].nprocs
    resources:
        mem_mb=lambda w: CFDDEM_RES[w.run]["mem_mb"],
        runtime=lambda w: CFDDEM_RES[w.run]["runtime"],
        **mpi_resources(lambda w: CFDDEM_RUNS[w.run].nprocs),
    log:
        f"{RESULTS}/logs/cfddem/{{run}}.log",
    shell:
        MPI_ENV + "{PY:q} -u {SCRIPTS}/cfddem_run.py run {CFDDEM_DIR}/{wildcards.run} {params.run:q} > {log:q} 2>&1"


rule cfddem_summary:
    localrule: True
    input:
        summaries=[f"{CFDDEM_DIR}/{r}/summary.json" for r in CFDDEM_RUNS],
        code=code("cfddem_run.py"),
    output:
        f"{CFDDEM_DIR}/summary.csv",
    shell:
        "{PY:q} {SCRIPTS}/cfddem_run.py summary {output:q} {input.summaries}"
