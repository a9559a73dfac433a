# DNS stage (docs/physics.md §2-§3): per case the physics chain
#   dns_render (dictionaries, case.json) -> dns_mesh (blockMesh + checkMesh, shared by cases that
#   differ only in fluid properties or initial shape) -> dns_initialise (films + ring, alpha per
#   cell) -> dns_run (interFoam + monitor: rupture / growth / end time) -> dns_extract
#   (bridge.csv, case.json, bridge.png) ; all cases -> dns_failures (results/dns/failures.csv).
# A run that fails still writes run_status.json ("failed" + reason), and dns_extract then writes
# its outputs in a failed form, so the DAG goes on without checkpoints.
import json

from wetbridge.dns.scene import expand_cases

D = config["dns"]
DNS_DIR = f"{RESULTS}/dns"
DNS_WORK = f"{DNS_DIR}/work"
DNS_MESH = f"{DNS_DIR}/meshes"
PY = sys.executable
DNS_SCENES = {s.name: s for s in expand_cases(D)} if D["enabled"] else {}
DNS_RUN_SETTINGS = json.dumps(D.get("run", {}))

if DNS_SCENES:
    ALL.extend(f"{DNS_DIR}/{c}/{f}" for c in DNS_SCENES for f in ("bridge.csv", "case.json", "bridge.png"))
    ALL.append(f"{DNS_DIR}/failures.csv")
DNS_VERIFY = D.get("verification", {})
if D["enabled"] and DNS_VERIFY.get("dx_over_h"):
    ALL.append(f"{DNS_DIR}/verification/verification_single_sphere.csv")

wildcard_constraints:
    case="[A-Za-z0-9_.+-]+",
    mesh="m[0-9a-f]{10}",


def _scene_json(name):
    return json.dumps(DNS_SCENES[name].to_dict())


def _mesh_scene(key):
    for s in DNS_SCENES.values():
        if s.mesh_key() == key:
            return json.dumps(s.to_dict())
    raise ValueError(f"no scene has mesh {key}")


rule dns_render:
    output:
        f"{DNS_WORK}/{{case}}/case.json",
    params:
        scene=lambda w: _scene_json(w.case),
    log:
        f"{RESULTS}/logs/dns/{{case}}.render.log",
    shell:
        "{PY:q} {SCRIPTS}/dns_prepare.py render {DNS_WORK}/{wildcards.case} {params.scene:q} > {log:q} 2>&1"


rule dns_mesh:
    output:
        owner=f"{DNS_MESH}/{{mesh}}/constant/polyMesh/owner",
        info=f"{DNS_MESH}/{{mesh}}/mesh.json",
    params:
        scene=lambda w: _mesh_scene(w.mesh),
    log:
        f"{RESULTS}/logs/dns/{{mesh}}.mesh.log",
    shell:
        "{PY:q} {SCRIPTS}/dns_prepare.py mesh {DNS_MESH}/{wildcards.mesh} {params.scene:q} > {log:q} 2>&1"


rule dns_initialise:
    input:
        case=f"{DNS_WORK}/{{case}}/case.json",
        mesh=lambda w: f"{DNS_MESH}/{DNS_SCENES[w.case].mesh_key()}/constant/polyMesh/owner",
    output:
        f"{DNS_WORK}/{{case}}/init.json",
    params:
        mesh=lambda w: f"{DNS_MESH}/{DNS_SCENES[w.case].mesh_key()}",
    log:
        f"{RESULTS}/logs/dns/{{case}}.init.log",
    shell:
        "{PY:q} {SCRIPTS}/dns_prepare.py init {DNS_WORK}/{wildcards.case} {params.mesh:q} > {log:q} 2>&1"


rule dns_run:
    input:
        f"{DNS_WORK}/{{case}}/init.json",
    output:
        f"{DNS_WORK}/{{case}}/run_status.json",
    params:
        settings=DNS_RUN_SETTINGS,
    log:
        f"{RESULTS}/logs/dns/{{case}}.run.log",
    shell:
        "{PY:q} {SCRIPTS}/dns_run.py {DNS_WORK}/{wildcards.case} {params.settings:q} > {log:q} 2>&1"


rule dns_extract:
    input:
        f"{DNS_WORK}/{{case}}/run_status.json",
    output:
        csv=f"{DNS_DIR}/{{case}}/bridge.csv",
        case=f"{DNS_DIR}/{{case}}/case.json",
        png=f"{DNS_DIR}/{{case}}/bridge.png",
        status=f"{DNS_DIR}/{{case}}/status.json",
    log:
        f"{RESULTS}/logs/dns/{{case}}.extract.log",
    shell:
        "{PY:q} {SCRIPTS}/dns_finish.py {DNS_WORK}/{wildcards.case} {DNS_DIR}/{wildcards.case} > {log:q} 2>&1"


rule dns_failures:
    input:
        [f"{DNS_DIR}/{c}/status.json" for c in DNS_SCENES],
    output:
        f"{DNS_DIR}/failures.csv",
    shell:
        "{PY:q} {SCRIPTS}/dns_failures.py {output:q} {input}"


rule dns_verification:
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
