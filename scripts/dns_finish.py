"""Thin entry point: dns_finish.py CASE_DIR OUTDIR [--neck-tol-h H] -> OUTDIR/{bridge.csv, case.json,
bridge.png, status.json}. H: the scene's neck_tol_h (the extraction's neck tolerance over
min(h1, h2); 0: 0.25 cells), handed to scripts/dns_extract.py.

A successful run is post-processed by scripts/dns_extract.py (wetbridge.dns.extract); a failed
run (or a failing extraction) gets the same files in a "failed" form (empty bridge.csv with the
contract's columns, a figure saying why), so that the rest of the sweep goes on.
"""
import argparse
import json
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from wetbridge.dns.case import load_scene  # noqa: E402
from wetbridge.contracts import BRIDGE_FILE_COLUMNS, BRIDGE_RUPTURE_COLUMN, RUN_FAILED, RUN_OK  # noqa: E402
from wetbridge.io import save_figure, write_csv, write_json  # noqa: E402


def _case_record(case_dir: Path, status: dict) -> dict:
    """case.json of the rendered case, or (render failed, file unreadable) the case's name and reason."""
    try:
        d = json.loads((case_dir / "case.json").read_text())
        if isinstance(d, dict):
            return d
    except (OSError, ValueError):
        pass
    return {"name": case_dir.name, "failed": status.get("reason", "")}


def failed(case_dir: Path, outdir: Path, status: dict) -> None:
    write_csv(outdir / "bridge.csv", pd.DataFrame(columns=BRIDGE_FILE_COLUMNS))
    write_json(outdir / "case.json", _case_record(case_dir, status))
    fig, ax = plt.subplots(figsize=(5, 2))
    ax.axis("off")
    ax.text(0.5, 0.5, f"{case_dir.name}: FAILED\n{status.get('reason', '')}"[:300], ha="center", va="center", wrap=True)
    save_figure(fig, outdir / "bridge.png")
    write_json(outdir / "status.json", status)


def run_status(case_dir: Path) -> dict:
    """run_status.json, or a failed status saying why it cannot be read."""
    try:
        st = json.loads((case_dir / "run_status.json").read_text())
        if isinstance(st, dict):
            return st
        raise ValueError("not a JSON object")
    except (OSError, ValueError) as exc:
        return {"case": case_dir.name, "status": RUN_FAILED,
                "reason": f"run error: run_status.json unreadable: {type(exc).__name__}: {exc}"[:500]}


#: what case.json gets from the run status: the rupture classification and its levels
#: (wetbridge.dns.recheck), the folder the series comes from, the cost
RUN_KEYS = ("rupture", "rupture_levels", "result_dir", "cpu_s", "cpu_s_per_t_plus", "cpu_s_all_levels",
            "t_reached_plus", "stop", "rupture_t_plus")


def finish(case_dir: Path, outdir: Path, neck_tol_h: float = 0.0) -> None:
    status = run_status(case_dir)
    if status.get("status") == RUN_OK:
        # the series of the level the rupture re-check kept (wetbridge.dns.recheck; "." = the case itself)
        source = (case_dir / status.get("result_dir", ".")).resolve()
        if case_dir.resolve() not in (source, *source.parents):
            status = {**status, "status": RUN_FAILED, "reason": f"result_dir {status.get('result_dir')!r} outside the case"}
            failed(case_dir, outdir, status)
            return
        # next to this script, not relative to the working directory (snakemake -d <dir> runs elsewhere)
        extract = Path(__file__).resolve().parent / "dns_extract.py"
        r = subprocess.run([sys.executable, str(extract), str(source), str(outdir), "--copy-case-json",
                            "--summary", str(outdir / "summary.json"), "--neck-tol-h", repr(float(neck_tol_h))],
                           capture_output=True, text=True)
        sys.stdout.write(r.stdout)
        sys.stderr.write(r.stderr)
        if r.returncode == 0:
            frame = pd.read_csv(outdir / "bridge.csv")
            frame[BRIDGE_RUPTURE_COLUMN] = status.get("rupture") or ("unchecked" if status.get("stop") == "rupture" else "none")
            write_csv(outdir / "bridge.csv", frame)
            rec = json.loads((outdir / "case.json").read_text())
            rec.update({k: status[k] for k in RUN_KEYS if k in status})
            rec.setdefault("rupture", frame[BRIDGE_RUPTURE_COLUMN].iloc[0] if len(frame) else "none")
            scene = load_scene(source)
            if scene.neck_cells:  # the wall cell of each film band (the fitting's rupture threshold)
                rec["neck_dx"] = [scene.neck_dx(1), scene.neck_dx(2)]
            # the criterion, measured: each particle's neck film at the last sample over its wall cell
            # (the criterion's unit; the graded band holds fewer, growing cells across that thickness)
            if len(frame):
                ends = [float(frame[f"h_neck{i}_plus"].iloc[-1]) * scene.R2 / scene.neck_dx(i) for i in (1, 2)]
                rec["neck_film_over_wall_cell_end"] = [v if v == v else None for v in ends]  # (NaN: no neck found)
            write_json(outdir / "case.json", rec)
            write_json(outdir / "status.json", status)
            return
        status = {**status, "status": RUN_FAILED, "reason": "extraction failed: " + (r.stderr.strip().splitlines() or ["?"])[-1]}
    failed(case_dir, outdir, status)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case_dir")
    ap.add_argument("outdir")
    ap.add_argument("--neck-tol-h", type=float, default=0.0, help="neck tolerance over min(h1, h2) (0: 0.25 cells)")
    a = ap.parse_args()
    finish(Path(a.case_dir), Path(a.outdir), a.neck_tol_h)
