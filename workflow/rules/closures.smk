# closures stage (docs/physics.md §5-§6; thesis 4.4.1-4.4.2, 5.4.1-5.4.2). Stage module: wetbridge.fitting.
#   closures_fit_cases: filling-model fit of every DNS case -> case_fits.csv, fit figures (4.10-4.14, 5.8-5.9)
#   closures_fit_sweep: closures across the sweep -> closures.yaml (closure-file format, read by DEM
#                       models B and C), comparison.csv, collapse figures (4.8-4.9, 4.15-4.17, 5.6-5.7, 5.10-5.11)
from wetbridge.fitting import case_outputs, closure_outputs

S_CLOSURES = config["closures"]
CLOSURES_DNS_DIR = under_results(f"{RESULTS}/{S_CLOSURES['dns_dir']}")
# what the fits use of the section (the case list (CLOSURE_CASES, common.smk) and the folder are the rules' inputs)
CLOSURE_SETTINGS = canonical({k: v for k, v in S_CLOSURES.items() if k not in ("enabled", "cases", "dns_dir")})

if S_CLOSURES["enabled"]:
    ALL.extend(f"{CLOSURES_DIR}/{f}" for f in case_outputs(S_CLOSURES["kind"], CLOSURE_CASES) + closure_outputs(S_CLOSURES["kind"]))

    rule closures_fit_cases:
        input:
            bridge=expand(f"{CLOSURES_DNS_DIR}/{{case}}/bridge.csv", case=CLOSURE_CASES),
            meta=expand(f"{CLOSURES_DNS_DIR}/{{case}}/case.json", case=CLOSURE_CASES),
            code=code("closures_fit_cases.py"),
        output:
            reported([f"{CLOSURES_DIR}/{f}" for f in case_outputs(S_CLOSURES["kind"], CLOSURE_CASES)], "closures_fits.rst",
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
            reported([f"{CLOSURES_DIR}/{f}" for f in closure_outputs(S_CLOSURES["kind"])], "closures_sweep.rst", "closures",
                     "closures"),
        params:
            settings=CLOSURE_SETTINGS,
            study=config["study"]["name"],
        log:
            f"{RESULTS}/logs/closures/fit_sweep.log",
        shell:
            "{PY:q} {SCRIPTS}/closures_fit_sweep.py {input.fits:q} {CLOSURES_DIR:q} {params.settings:q} {params.study:q} > {log:q} 2>&1"
