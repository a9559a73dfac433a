# Analysis stage (docs/physics.md §4, §7, §8): no external solver, one job per product.
# Stage module: wetbridge.analysis; product P runs wetbridge.<module>.analysis_P.
import json

from wetbridge.analysis import PRODUCT_OUTPUTS

A = config["analysis"]
ANALYSIS_DIR = f"{RESULTS}/analysis"
PY = sys.executable

if A["enabled"]:
    for _p in A["products"]:
        ALL.extend(f"{ANALYSIS_DIR}/{f}" for f in PRODUCT_OUTPUTS[_p])

for _product, _files in PRODUCT_OUTPUTS.items():

    rule:
        name:
            f"analysis_{_product}"
        output:
            [f"{ANALYSIS_DIR}/{f}" for f in _files],
        params:
            product=_product,
            settings=json.dumps(A.get(_product, {})),
        log:
            f"{RESULTS}/logs/analysis/{_product}.log",
        shell:
            "{PY:q} {SCRIPTS}/run_analysis.py {params.product} {ANALYSIS_DIR:q} {params.settings:q} > {log:q} 2>&1"
