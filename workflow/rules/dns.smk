# DNS stage (docs/physics.md §2-§3): per case the physics chain
#   dns_render (dictionaries, case.json) -> dns_mesh (blockMesh + checkMesh, shared by cases that
#   differ only in fluid properties or initial shape) -> dns_initialise (films + ring, alpha per
#   cell) -> dns_run (interFoam + monitor: rupture / growth / end time) -> dns_extract
#   (bridge.csv, case.json, bridge.png) ; all cases -> dns_failures (results/dns/failures.csv).
# A stage that fails (render, mesh, initialise, run, extract) still writes its outputs in a failed
# form ("failed" + reason; scripts/dns_prepare.py, dns_run.py, dns_finish.py) and exits 0: the next
# stage passes the reason on, the DAG goes on without checkpoints, and failures.csv lists every
# failed case with its stage and reason. An interrupted run is no result: dns_run exits 3 without
# outputs (run_interrupted.json in the case folder), so failures.csv waits until the same command
# has resumed and finished it. Each job also depends on its code (common.smk: code()).
from wetbridge.cluster import dns_job
from wetbridge.dns.mesh import layout, mesh_cell_count
from wetbridge.dns.scene import Scene
from wetbridge.dns.solver import PATCHED_INTERFOAM

S_DNS = config["dns"]
DNS_MESH = f"{DNS_DIR}/meshes"
for _c in DNS_SCENES:  # each case's folders stay under the results (names: wetbridge.config.NAME_PATTERN)
    under_results(f"{DNS_DIR}/{_c}")
DNS_RUN_SETTINGS = canonical(S_DNS.get("run", {}))
DNS_PREPARE = code("dns_prepare.py")
# cluster resources of each case's run (wetbridge.cluster.dns_job: its wall limit + margin, memory per cell)
DNS_JOBS = {n: dns_job(mesh_cell_count(layout(s)), s.t_end, s.dt, S_DNS["run"]["wall_limit"]) for n, s in DNS_SCENES.items()}

if DNS_SCENES:
    ALL.extend(f"{DNS_DIR}/{c}/{f}" for c in DNS_SCENES for f in ("bridge.csv", "case.json", "bridge.png"))
    ALL.append(f"{DNS_DIR}/failures.csv")
DNS_VERIFY = S_DNS.get("verification", {})
if S_DNS["enabled"] and DNS_VERIFY.get("dx_over_h"):
    ALL.append(f"{DNS_DIR}/verification/verification_single_sphere.csv")

wildcard_constraints:
    case=NAME,
    mesh="m[0-9a-f]{10}",


def _scene_json(name):
    """The scene the case is rendered from: without the extraction's keys (dns_extract passes them)."""
    return canonical({k: v for k, v in DNS_SCENES[name].to_dict().items() if k not in Scene.EXTRACT_KEYS})


def _mesh_scene(key):
    """The mesh keys of the scenes with mesh ``key`` (Scene.mesh_dict): only they rerun blockMesh."""
    for s in DNS_SCENES.values():
        if s.mesh_key() == key:
            return canonical({**s.mesh_dict(), "name": key})
    raise ValueError(f"no scene has mesh {key}")


def _solver(wildcards):
    """The native build a run depends on: the patched interFoam of a body-fitted case (built by
    rule dns_solver when missing; the stock interFoam of a Cartesian case is a Debian package)."""
    return [str(PATCHED_INTERFOAM)] if DNS_SCENES[wildcards.case].mesh_layout.solver == "patched" else []


rule dns_render:
    input:
        DNS_PREPARE,
    output:
        f"{DNS_WORK}/{{case}}/case.json",
    params:
        scene=lambda w: _scene_json(w.case),
    resources:
        runtime=SMALL_JOB_MIN,
    log:
        f"{RESULTS}/logs/dns/{{case}}.render.log",
    shell:
        "{PY:q} {SCRIPTS}/dns_prepare.py render {DNS_WORK}/{wildcards.case} {params.scene:q} > {log:q} 2>&1"


rule dns_mesh:
    input:
        DNS_PREPARE,
    output:
        owner=f"{DNS_MESH}/{{mesh}}/constant/polyMesh/owner",
        info=f"{DNS_MESH}/{{mesh}}/mesh.json",
    params:
        scene=lambda w: _mesh_scene(w.mesh),
    resources:
        runtime=SMALL_JOB_MIN,
    log:
        f"{RESULTS}/logs/dns/{{mesh}}.mesh.log",
    shell:
        "{PY:q} {SCRIPTS}/dns_prepare.py mesh {DNS_MESH}/{wildcards.mesh} {params.scene:q} > {log:q} 2>&1"


rule dns_initialise:
    input:
        case=f"{DNS_WORK}/{{case}}/case.json",
        mesh=lambda w: f"{DNS_MESH}/{DNS_SCENES[w.case].mesh_key()}/constant/polyMesh/owner",
        code=DNS_PREPARE,
    output:
        f"{DNS_WORK}/{{case}}/init.json",
    params:
        mesh=lambda w: f"{DNS_MESH}/{DNS_SCENES[w.case].mesh_key()}",
    resources:
        runtime=SMALL_JOB_MIN,
    log:
        f"{RESULTS}/logs/dns/{{case}}.init.log",
    shell:
        "{PY:q} {SCRIPTS}/dns_prepare.py init {DNS_WORK}/{wildcards.case} {params.mesh:q} > {log:q} 2>&1"


rule dns_run:
    input:
        f"{DNS_WORK}/{{case}}/init.json",
        code("dns_run.py"),
        _solver,
    output:
        f"{DNS_WORK}/{{case}}/run_status.json",
    params:
        settings=DNS_RUN_SETTINGS,
    resources:
        runtime=lambda w: DNS_JOBS[w.case]["runtime"],
        mem_mb=lambda w: DNS_JOBS[w.case]["mem_mb"],
    log:
        f"{RESULTS}/logs/dns/{{case}}.run.log",
    shell:
        "{PY:q} {SCRIPTS}/dns_run.py {DNS_WORK}/{wildcards.case} {params.settings:q} > {log:q} 2>&1"


rule dns_extract:
    input:
        f"{DNS_WORK}/{{case}}/run_status.json",
        code("dns_finish.py"),
    output:
        csv=f"{DNS_DIR}/{{case}}/bridge.csv",
        case=f"{DNS_DIR}/{{case}}/case.json",
        png=report(f"{DNS_DIR}/{{case}}/bridge.png", caption=str(REPORT / "dns_bridge.rst"), category="dns",
                   subcategory="{case}"),
        status=f"{DNS_DIR}/{{case}}/status.json",
    params:
        neck_tol_h=lambda w: DNS_SCENES[w.case].neck_tol_h,
    resources:
        runtime=SMALL_JOB_MIN,
    log:
        f"{RESULTS}/logs/dns/{{case}}.extract.log",
    shell:
        "{PY:q} {SCRIPTS}/dns_finish.py {DNS_WORK}/{wildcards.case} {DNS_DIR}/{wildcards.case} --neck-tol-h {params.neck_tol_h} > {log:q} 2>&1"


rule dns_failures:
    localrule: True
    input:
        status=[f"{DNS_DIR}/{c}/status.json" for c in DNS_SCENES],
        code=code("dns_failures.py"),
    output:
        f"{DNS_DIR}/failures.csv",
    shell:
        "{PY:q} {SCRIPTS}/dns_failures.py {output:q} {input.status}"


rule dns_solver:
    output:
        str(PATCHED_INTERFOAM),
    localrule: True
    log:
        f"{RESULTS}/logs/dns/solver.log",
    shell:
        "bash {workflow.basedir}/workflow/install.sh openfoam > {log:q} 2>&1 && test -x {output:q}"


rule dns_verification:
    input:
        code("dns_verify.py"),
    output:
        f"{DNS_DIR}/verification/verification_single_sphere.csv",
    params:
        dxh=" ".join(str(v) for v in DNS_VERIFY.get("dx_over_h", [])),
        t_end=DNS_VERIFY.get("t_end", 0.5),
    log:
        f"{RESULTS}/logs/dns/verification.log",
    shell:
        "{PY:q} {SCRIPTS}/dns_verify.py {DNS_DIR}/verification {params.dxh} --t-end {params.t_end} "
        "--work {DNS_WORK}/verification > {log:q} 2>&1"
