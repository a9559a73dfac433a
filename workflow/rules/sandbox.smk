# sandbox stage (thesis ch. 7, docs/physics.md §12): the virtual sandbox.
#   sandbox_surface  scan -> cleaned cloud -> closed sand surface: results/sandbox/<name>/surface/
#                    surface.stl, surface.vtk, surface.json, contours.png (wetbridge.sandbox.surface)
#   sandbox_dem      LIGGGHTS on surface.stl (fix wet/bridge, built into build/ by dem_build): pour and
#                    settle (settle/), a film on the wet region and spreading while the surface vibrates
#                    (spread/; both resume from their restart files) -> summary.json, bed.json, front.csv,
#                    saturation.png, front.png (+ particles.pvd for ParaView); a bed that does not settle
#                    by settle.t_max is recorded as failed in summary.json
# Stage module: wetbridge.sandbox (run_stage).
from wetbridge.sandbox import OUTPUTS as SANDBOX_OUTPUTS
from wetbridge.sandbox import SURFACE_OUTPUTS as SANDBOX_SURFACE_OUTPUTS
from wetbridge.sandbox import job_size as sandbox_job_size

S_SANDBOX = config.get("sandbox", {"enabled": False})
SANDBOX_DIR = under_results(f"{RESULTS}/sandbox/{S_SANDBOX.get('name', 'demo')}")
# a scan file (surface.input not "synthetic"; checked to exist by check_config) is an input of
# sandbox_surface: a new scan reruns the reconstruction
SANDBOX_SCAN = [] if (S_SANDBOX.get("surface") or {}).get("input", "synthetic") == "synthetic" else [str(S_SANDBOX["surface"]["input"])]
SANDBOX_RANKS = max(1, int(S_SANDBOX.get("nprocs", 1)))
# cluster resources (wetbridge.cluster.dem_job): particles x (settle t_max + spreading) steps
SANDBOX_JOB = sandbox_job_size(S_SANDBOX) if S_SANDBOX.get("enabled") else {"runtime": SMALL_JOB_MIN, "mem_mb": 1000}

if S_SANDBOX.get("enabled"):
    ALL.extend(f"{SANDBOX_DIR}/{f}" for f in SANDBOX_OUTPUTS)


rule sandbox_surface:
    input:
        code("sandbox_surface.py"),
        SANDBOX_SCAN,
    output:
        reported([f"{SANDBOX_DIR}/surface/{f}" for f in SANDBOX_SURFACE_OUTPUTS], "sandbox_surface.rst", "sandbox"),
    params:
        settings=canonical(S_SANDBOX.get("surface", {})),
    resources:
        runtime=SMALL_JOB_MIN,
    log:
        f"{RESULTS}/logs/sandbox/surface.log",
    shell:
        "{PY:q} {SCRIPTS}/sandbox_surface.py {SANDBOX_DIR:q}/surface {params.settings:q} > {log:q} 2>&1"


rule sandbox_dem:
    input:
        NATIVE_EXT,
        f"{SANDBOX_DIR}/surface/surface.stl",
        code("sandbox_dem.py"),
    output:
        reported([f"{SANDBOX_DIR}/{f}" for f in SANDBOX_OUTPUTS], "sandbox_dem.rst", "sandbox"),
    params:
        section=canonical({k: v for k, v in S_SANDBOX.items() if k not in ("enabled", "surface")}),
    threads: SANDBOX_RANKS
    resources:
        runtime=SANDBOX_JOB["runtime"],
        mem_mb=SANDBOX_JOB["mem_mb"],
        **mpi_resources(SANDBOX_RANKS),
    log:
        f"{RESULTS}/logs/sandbox/dem.log",
    shell:
        MPI_ENV + "{PY:q} -u {SCRIPTS}/sandbox_dem.py {SANDBOX_DIR:q} {params.section:q} > {log:q} 2>&1"
