# Analysis stage (docs/physics.md §4, §7, §8: time scales, bridge geometry, rupture work, collisions): no
# external solver, one job per product. Stage module: wetbridge.analysis; product P runs
# wetbridge.<module>.analysis_P (PRODUCT_MODULE), which is what its job depends on.
from wetbridge.analysis import PRODUCT_MODULE, PRODUCT_OUTPUTS

S_ANALYSIS = config["analysis"]
ANALYSIS_DIR = f"{RESULTS}/analysis"

if S_ANALYSIS["enabled"]:
    for _p in S_ANALYSIS["products"]:
        ALL.extend(f"{ANALYSIS_DIR}/{f}" for f in PRODUCT_OUTPUTS[_p])

for _product, _files in PRODUCT_OUTPUTS.items():

    rule:
        name:
            f"analysis_{_product}"
        localrule: True
        input:
            code("run_analysis.py", modules=[PRODUCT_MODULE[_product]]),
        output:
            reported([f"{ANALYSIS_DIR}/{f}" for f in _files], "analysis.rst", "analysis", _product),
        params:
            product=_product,
            settings=canonical(S_ANALYSIS.get(_product, {})),
        log:
            f"{RESULTS}/logs/analysis/{_product}.log",
        shell:
            "{PY:q} {SCRIPTS}/run_analysis.py {params.product} {ANALYSIS_DIR:q} {params.settings:q} > {log:q} 2>&1"
