"""Thin entry point of the regime rule.

regime_map.py OUTDIR RUN_DIR...     the regime products of the runs (wetbridge.regime.collect)
"""
import json
import sys

from wetbridge.regime.collect import write_stage

if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit("usage: regime_map.py OUTDIR RUN_DIR...")
    print(json.dumps(write_stage(sys.argv[2:], sys.argv[1]), indent=2))
