# regime stage (thesis 6.4, Fig. 6.17, App. C): the cfddem runs of the study -> results/<study>/regime/:
#   regime_map  runs.csv, regime_map.csv + regime_map.png (per (Bo, BoCa) cell: steady slip per model
#               with its 95% half-width, verdict and why), slip_vs_Bo.png, slip_vs_BoCa.png (per model
#               and h0+, error bars), liquid_partition.png, impacts.csv, regime.json (stop-rule savings)
# Stage module: wetbridge.regime.collect (write_stage). Needs cfddem enabled; off with cfddem.regime_map: false.
REGIME_DIR = f"{RESULTS}/regime"
REGIME_OUTPUTS = ["runs.csv", "regime_map.csv", "regime_map.png", "slip_vs_Bo.png", "slip_vs_BoCa.png",
                  "impacts.csv", "regime.json"]
REGIME_ON = bool(CFDDEM_RUNS) and config.get("cfddem", {}).get("regime_map", True)

if REGIME_ON:
    ALL.extend(f"{REGIME_DIR}/{f}" for f in REGIME_OUTPUTS)


rule regime_map:
    localrule: True
    input:
        [f"{CFDDEM_DIR}/{r}/{f}" for r in CFDDEM_RUNS for f in ("summary.json", "agglomerates.csv", "slip.csv")],
        code("regime_map.py"),
    output:
        reported([f"{REGIME_DIR}/{f}" for f in REGIME_OUTPUTS], "regime_map.rst", "regime"),
    log:
        f"{RESULTS}/logs/regime/regime_map.log",
    params:
        runs=[f"{CFDDEM_DIR}/{r}" for r in CFDDEM_RUNS],
    shell:
        "{PY:q} {SCRIPTS}/regime_map.py {REGIME_DIR:q} {params.runs} > {log:q} 2>&1"
