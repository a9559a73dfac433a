# convergence stage: run time against error. Module: wetbridge.convergence. Uses the dns stage's
# DNS_DIR, DNS_WORK and the closures stage's CLOSURES_DIR (common.smk).
#   convergence_study: the grid levels and dt variants of one scene (dns cases, fitted by the
#   closures stage) -> Richardson extrapolation per quantity, errors, Pareto table, the
#   recommended setting and the speed-up against the thesis's setup ->
#   <results>/convergence/{convergence.csv, pareto.csv, pareto.png, recommended.json}
from wetbridge.convergence import output_files, settings_with_defaults

S_CONVERGENCE = config["convergence"]
CONV_DIR = f"{RESULTS}/convergence"

if S_CONVERGENCE["enabled"]:
    # its checks against the dns and closures stages: wetbridge.config.cross_stage_problems
    _conv = settings_with_defaults(S_CONVERGENCE)
    _fitted = [q for q in _conv["quantities"] if q != "V_b"]
    _conv_cases = list(dict.fromkeys(_conv["levels"] + _conv["dt_variants"] + [
        n for n in (_conv["thesis"]["case"], _conv["thesis"]["graded_case"], _conv["grading_check"]["graded"],
                    _conv["grading_check"]["uniform"]) if n]))
    ALL.extend(f"{CONV_DIR}/{f}" for f in output_files())

    rule convergence_study:
        localrule: True
        input:
            bridge=[f"{DNS_DIR}/{c}/bridge.csv" for c in _conv_cases],
            meta=[f"{DNS_DIR}/{c}/case.json" for c in _conv_cases],
            status=[f"{DNS_WORK}/{c}/run_status.json" for c in _conv_cases],
            fits=f"{CLOSURES_DIR}/case_fits.csv" if _fitted else [],
            code=code("convergence_study.py"),
        output:
            reported([f"{CONV_DIR}/{f}" for f in output_files()], "convergence.rst", "convergence"),
        params:
            settings=canonical(_conv),
            fits=f"{CLOSURES_DIR}/case_fits.csv" if _fitted else "-",
        log:
            f"{RESULTS}/logs/convergence/study.log",
        shell:
            "{PY:q} {SCRIPTS}/convergence_study.py {CONV_DIR:q} {params.settings:q} {DNS_DIR:q} {DNS_WORK:q} {params.fits:q} > {log:q} 2>&1"
