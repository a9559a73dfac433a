# dem stage (docs/physics.md §5-§7, §9): LIGGGHTS 3.8 with fix wet/bridge (src/liggghts, built into build/).
#   dem_build   the extension (workflow/install.sh native)
#   dem_binary  binary wet collisions, models A/B/C vs the Python solution of 6.20-6.21
#   dem_bed     a small wet bed: totals, liquid conservation, VTK snapshots (ParaView); with
#               nprocs > 1 an MPI job of that many tasks (common.smk: mpi_resources)
# Stage module: wetbridge.dem (study.binary_collisions, study.bed).
from wetbridge.cluster import dem_job
from wetbridge.dem.study import BED_OUTPUTS, binary_outputs

S_DEM = config["dem"]
DEM_DIR = f"{RESULTS}/dem"
DEM_BIN = S_DEM.get("binary", {})
DEM_BED = S_DEM.get("bed", {})
DEM_SRC = Path(workflow.basedir) / "src" / "liggghts"
DEM_EXT = NATIVE_EXT
DEM_BED_RANKS = max(1, int(DEM_BED.get("nprocs", 1)))
# cluster resources (wetbridge.cluster.dem_job): particles x steps; ranks as MPI tasks (mpi_resources)
DEM_BED_JOB = dem_job(int(DEM_BED.get("n_side", 10)) ** 3, int(DEM_BED.get("steps", 5000)), DEM_BED_RANKS)


if S_DEM["enabled"]:
    ALL.extend(f"{DEM_DIR}/binary/{f}" for f in binary_outputs(DEM_BIN["models"]))
    if DEM_BED.get("enabled"):
        ALL.extend(f"{DEM_DIR}/bed/{f}" for f in BED_OUTPUTS)


rule dem_build:
    input:
        sorted(str(p) for p in DEM_SRC.rglob("*") if p.is_file()),
    output:
        DEM_EXT,
    localrule: True
    log:
        f"{RESULTS}/logs/dem/build.log",
    shell:
        "bash {workflow.basedir}/workflow/install.sh native > {log:q} 2>&1"


rule dem_binary:
    input:
        DEM_EXT,
        closure_inputs(DEM_BIN.get("closure")),
        code("dem_binary.py"),
    output:
        reported([f"{DEM_DIR}/binary/{f}" for f in binary_outputs(DEM_BIN.get("models", ["A", "B", "C"]))],
                 "dem_binary.rst", "dem"),
    params:
        settings=with_closure_file(DEM_BIN),
    resources:
        runtime=SMALL_JOB_MIN,
    log:
        f"{RESULTS}/logs/dem/binary.log",
    shell:
        "{PY:q} {SCRIPTS}/dem_binary.py {DEM_DIR:q}/binary {params.settings:q} > {log:q} 2>&1"


rule dem_bed:
    input:
        DEM_EXT,
        closure_inputs(DEM_BED.get("closure")),
        code("dem_bed.py"),
    output:
        [f"{DEM_DIR}/bed/{f}" for f in BED_OUTPUTS],
    params:
        settings=with_closure_file(DEM_BED),
    threads: DEM_BED_RANKS
    resources:
        runtime=DEM_BED_JOB["runtime"],
        mem_mb=DEM_BED_JOB["mem_mb"],
        **mpi_resources(DEM_BED_RANKS),
    log:
        f"{RESULTS}/logs/dem/bed.log",
    shell:
        MPI_ENV + "{PY:q} {SCRIPTS}/dem_bed.py {DEM_DIR:q}/bed {params.settings:q} > {log:q} 2>&1"
