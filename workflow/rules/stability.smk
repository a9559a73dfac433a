# stability stage: stress test of the DNS runs. Module: wetbridge.stability.
#   stability_summary: every run of the folders stability.dns_dirs (under study.results; "dns" is
#   this study's dns stage) -> stability/summary.csv (stable / unstable / diverged / failed, blow-up
#   time, liquid drift, max|U|, Courant numbers), map.csv (largest stable dt+ per Re x density
#   ratio), map.png, summary.json.
S_STABILITY = config["stability"]
STABILITY_DIR = f"{RESULTS}/stability"
STABILITY_THRESHOLDS = canonical(pick(S_STABILITY, ("u_stable_max", "liquid_drift_max", "alpha_tol", "reference_dt")))


def _stability_inputs(wildcards):
    """This study's DNS cases when dns_dirs has the dns stage's folder (other folders are read as they are)."""
    if "dns" in S_STABILITY["dns_dirs"]:
        return [f"{DNS_DIR}/{c}/status.json" for c in DNS_SCENES]
    return []


if S_STABILITY["enabled"]:
    ALL.extend(f"{STABILITY_DIR}/{f}" for f in ("summary.csv", "map.csv", "map.png", "summary.json"))


rule stability_summary:
    localrule: True
    input:
        _stability_inputs,
        code("stability_summary.py"),
    output:
        csv=f"{STABILITY_DIR}/summary.csv",
        map=f"{STABILITY_DIR}/map.csv",
        png=report(f"{STABILITY_DIR}/map.png", caption=str(REPORT / "stability.rst"), category="stability"),
        json=f"{STABILITY_DIR}/summary.json",
    params:
        thr=STABILITY_THRESHOLDS,
        dirs=" ".join(under_results(f"{RESULTS}/{d}") for d in S_STABILITY["dns_dirs"]),
    log:
        f"{RESULTS}/logs/stability/summary.log",
    shell:
        "{PY:q} {SCRIPTS}/stability_summary.py {STABILITY_DIR} {params.thr:q} {params.dirs} > {log:q} 2>&1"
