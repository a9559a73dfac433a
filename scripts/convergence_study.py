"""Thin entry point of rule convergence_study:
convergence_study.py OUTDIR SETTINGS_JSON DNS_DIR DNS_WORK CASE_FITS_CSV|-"""
import json
import sys

from wetbridge.convergence import run_study, summary_text

if __name__ == "__main__":
    outdir, settings, dns_dir, work, fits = sys.argv[1], json.loads(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5]
    res = run_study(settings, dns_dir, work, None if fits == "-" else fits, outdir)
    print(summary_text(res))
