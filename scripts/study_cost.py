"""What the DNS of a study costs, before it runs: study_cost.py STUDY.yaml [STUDY.yaml ...] [--t-plus T]
[--us-per-cell-step U] [--measured RESULTS_DIR ...]

Per study: its DNS cases, their cells (wetbridge.dns.mesh, as blockMesh makes them) and time
steps, and the interFoam CPU time to the study's own t_end and to ``--t-plus`` (default 100) at
``--us-per-cell-step`` CPU microseconds per cell and step (default: wetbridge.cluster's
DNS_US_PER_CELL_STEP, the conservative number the SLURM jobs are sized with). "one core": all
cases one after the other; "SLURM": one job per case, all at once (the longest case), with the
number of wall-limit resumptions the longest case needs. Re-check levels (dns.run.recheck) of
cases that rupture are not included: each costs about one more run at its finer mesh.
``--measured``: the DNS results folders of finished studies (``results/<study>/dns``); their
cases' ``cpu_s_per_t_plus`` (``<case>/status.json``) are printed beside the estimate.
"""
import argparse
import json
from pathlib import Path

from wetbridge import config
from wetbridge.cluster import DNS_US_PER_CELL_STEP, dns_job
from wetbridge.dns.mesh import layout, mesh_cell_count
from wetbridge.dns.scene import expand_cases


def fmt_h(s: float) -> str:
    return f"{s / 3600:.2f} h" if s >= 3600 else f"{s / 60:.1f} min"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("studies", nargs="+")
    ap.add_argument("--t-plus", type=float, default=100.0)
    ap.add_argument("--us-per-cell-step", type=float, default=DNS_US_PER_CELL_STEP)
    ap.add_argument("--measured", nargs="*", default=[])
    a = ap.parse_args()
    measured = {}
    for d in a.measured:
        for st in Path(d).glob("*/status.json"):
            v = json.loads(st.read_text()).get("cpu_s_per_t_plus")
            if v:
                measured[st.parent.name] = float(v)
    print("| study | cases | cells (sum) | CPU to its t_end, one core | CPU to t+ %g, one core | SLURM wall to t+ %g (longest case, resumptions) |"
          % (a.t_plus, a.t_plus))
    print("|---|---|---|---|---|---|")
    for path in a.studies:
        cfg = config.validate(config.read_study(path), stage_checks=False)
        dns = cfg.get("dns", {})
        if not dns.get("enabled"):
            continue
        wall = float(dns["run"]["wall_limit"])
        scenes = expand_cases(dns)
        cells = {s.name: mesh_cell_count(layout(s)) for s in scenes}

        def job(s, t_end):  # the SLURM profile's own cost model (wetbridge.cluster.dns_job)
            return dns_job(cells[s.name], t_end, s.dt, wall, a.us_per_cell_step)

        per_t = {s.name: 60.0 * job(s, 1.0)["cpu_min"] for s in scenes}
        own = sum(60.0 * job(s, s.t_end)["cpu_min"] for s in scenes)
        to_t = sum(60.0 * job(s, a.t_plus)["cpu_min"] for s in scenes)
        slow = max(scenes, key=lambda s: per_t[s.name])
        slow_job = job(slow, a.t_plus)
        longest, resum = 60.0 * slow_job["cpu_min"], slow_job["resumptions"]
        print(f"| {Path(path).stem} | {len(scenes)} | {sum(cells.values()):,} | {fmt_h(own)} | {fmt_h(to_t)} | "
              f"{fmt_h(longest)} ({resum}) |")
        for s in scenes:
            m = measured.get(s.name)
            if m is not None:
                print(f"|   {s.name} | measured | {cells[s.name]:,} | {m:.1f} CPU s per t+ | estimate {per_t[s.name]:.1f} CPU s per t+ | |")


if __name__ == "__main__":
    main()
