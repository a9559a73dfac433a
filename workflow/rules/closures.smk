# closures stage (docs/physics.md §5-§6; thesis 4.4.1-4.4.2, 5.4.1-5.4.2). Stage module: wetbridge.fitting.
#   closures_fit_cases: filling-model fit of every DNS case -> case_fits.csv, fit figures (4.10-4.14, 5.8-5.9)
#   closures_fit_sweep: closures across the sweep -> closures.yaml (closure-file format, read by DEM
#                       models B and C), comparison.csv, collapse figures (4.8-4.9, 4.15-4.17, 5.6-5.7, 5.10-5.11)
from wetbridge.fitting import case_outputs, closure_outputs

C = config["closures"]
CLOSURES_DIR = f"{RESULTS}/closures"
CLOSURES_DNS_DIR = under_results(f"{RESULTS}/{C['dns_dir']}")
# what the fits use of the section (the case list and the folder are the rules' inputs)
CLOSURE_SETTINGS = canonical({k: v for k, v in C.items() if k not in ("enabled", "cases", "dns_dir")})


def _dns_config_cases(dns):
    """Case names from config['dns'] when dns.smk exposes no DNS_CASES: the scenes of its
    `cases` table and `sweeps` grids (wetbridge.dns.scene.expand_cases names them)."""
    dns = dns or {}
    if not (dns.get("cases") or dns.get("sweeps")):
        return []
    from wetbridge.dns.scene import expand_cases

    return [s.name for s in expand_cases(dns)]


def closure_cases():
    """The DNS cases this study fits: closures.cases if given, else all cases of the dns stage
    (DNS_SCENES of dns.smk, or the scenes of config['dns'] when that stage is disabled)."""
    if C["cases"]:
        return list(C["cases"])
    names = globals().get("DNS_CASES") or list(globals().get("DNS_SCENES") or [])
    if not names:
        names = _dns_config_cases(config.get("dns"))
    return list(names)


CLOSURE_CASES = closure_cases()

if C["enabled"]:
    if not CLOSURE_CASES:
        raise WorkflowError("closures.enabled is true but there are no DNS cases: list them in dns (cases) or closures.cases")
    ALL.extend(f"{CLOSURES_DIR}/{f}" for f in case_outputs(C["kind"], CLOSURE_CASES) + closure_outputs(C["kind"]))

    rule closures_fit_cases:
        input:
            bridge=expand(f"{CLOSURES_DNS_DIR}/{{case}}/bridge.csv", case=CLOSURE_CASES),
            meta=expand(f"{CLOSURES_DNS_DIR}/{{case}}/case.json", case=CLOSURE_CASES),
            code=code("closures_fit_cases.py"),
        output:
            reported([f"{CLOSURES_DIR}/{f}" for f in case_outputs(C["kind"], CLOSURE_CASES)], "closures_fits.rst",
                     "closures", "fits"),
        params:
            settings=CLOSURE_SETTINGS,
            cases=" ".join(CLOSURE_CASES),
        resources:
            runtime=SMALL_JOB_MIN + len(CLOSURE_CASES),  # a few s per case (more with bootstrap.n)
        log:
            f"{RESULTS}/logs/closures/fit_cases.log",
        shell:
            "{PY:q} {SCRIPTS}/closures_fit_cases.py {CLOSURES_DIR:q} {params.settings:q} {CLOSURES_DNS_DIR:q} {params.cases} > {log:q} 2>&1"

    rule closures_fit_sweep:
        localrule: True
        input:
            fits=f"{CLOSURES_DIR}/case_fits.csv",
            code=code("closures_fit_sweep.py"),
        output:
            reported([f"{CLOSURES_DIR}/{f}" for f in closure_outputs(C["kind"])], "closures_sweep.rst", "closures",
                     "closures"),
        params:
            settings=CLOSURE_SETTINGS,
            study=config["study"]["name"],
        log:
            f"{RESULTS}/logs/closures/fit_sweep.log",
        shell:
            "{PY:q} {SCRIPTS}/closures_fit_sweep.py {input.fits:q} {CLOSURES_DIR:q} {params.settings:q} {params.study:q} > {log:q} 2>&1"
