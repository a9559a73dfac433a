# convergence stage: run time against error. Module: wetbridge.convergence.
#   convergence_study: the grid levels and dt variants of one scene (dns cases, fitted by the
#   closures stage) -> Richardson extrapolation per quantity, errors, Pareto table, the
#   recommended setting and the speed-up against the thesis's setup ->
#   <results>/convergence/{convergence.csv, pareto.csv, pareto.png, recommended.json}
from wetbridge.convergence import check_cases, output_files, settings_with_defaults

S_CONVERGENCE = config["convergence"]
CONV_DIR = f"{RESULTS}/convergence"

if S_CONVERGENCE["enabled"]:
    _conv = settings_with_defaults(S_CONVERGENCE)
    if not config["dns"]["enabled"]:
        raise WorkflowError("convergence.enabled is true but dns.enabled is false: the study runs its grid levels as dns cases")
    _problems = check_cases(_conv, {n: s.to_dict() for n, s in DNS_SCENES.items()})
    _fitted = [q for q in _conv["quantities"] if q != "V_b"]
    if _fitted and not config["closures"]["enabled"]:
        _problems.append(f"convergence.quantities {_fitted} come from the closures fits: set closures.enabled: true")
    if _problems:
        raise WorkflowError("invalid configuration:\n  - " + "\n  - ".join(_problems))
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
