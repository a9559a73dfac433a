"""Impact statistics at contact onset (thesis 4.5.3, App. C, Fig. 4.28, Fig. 5.13).

``fix ID group wetbridge/impacts file PATH`` (src/liggghts/fix_wetbridge_impacts.cpp) writes
one line per contact onset to ``PATH.<rank>``: step, t, tag_a, tag_b, v_n (normal approach
speed of the contact points, > 0 approaching), v_t (tangential speed of the contact points,
rotation included), R_a, R_b. Each onset is in exactly one rank's file.

:func:`read` gathers the ranks' files (a resumed run that appended to them may repeat the
steps after its restart point: the last copy of each (step, tag_a, tag_b) is kept);
:func:`statistics` gives the means, medians and histograms of v_n/u_t and v_t/u_t and the
obliqueness, to set against the thesis's statement that impact speeds are of order 10% of
the terminal settling velocity u_t and that collisions are mostly oblique. (The thesis's own
wording of "oblique" is not consistent: 4.5.3 says the tangential relative speed is smaller
than the normal one, 5.5 says it is greater; both fractions are reported here.)
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd

from ..io import pyplot, save_figure

COLUMNS = ["step", "t", "tag_a", "tag_b", "v_n", "v_t", "R_a", "R_b"]


class ImpactError(ValueError):
    pass


def log_files(path) -> list[Path]:
    """The per-rank logs PATH.<rank> of one fix, by rank."""
    path = Path(path)
    pat = re.compile(re.escape(path.name) + r"\.(\d+)$")
    found = [(int(m.group(1)), p) for p in path.parent.glob(path.name + ".*") if (m := pat.match(p.name))]
    return [p for _, p in sorted(found)]


def read(path) -> pd.DataFrame:
    """All onsets logged by the fix with ``file PATH`` (every rank), sorted by step and tags."""
    files = log_files(path)
    if not files:
        raise ImpactError(f"no impact logs {path}.<rank> found")
    frames = [pd.read_csv(f, sep=r"\s+", comment="#", names=COLUMNS, header=None) for f in files]
    df = pd.concat(frames, ignore_index=True)
    df = df.drop_duplicates(["step", "tag_a", "tag_b"], keep="last")
    return df.sort_values(["step", "tag_a", "tag_b"], ignore_index=True)


def statistics(df: pd.DataFrame, u_t: float, t_min: float | None = None, bins: int = 40,
               range_max: float = 1.0) -> dict:
    """Impact statistics of the onsets at t >= t_min (e.g. the end of the transient), speeds over
    the terminal settling velocity ``u_t``. Histograms: densities on [0, range_max] u_t."""
    if not u_t > 0:
        raise ImpactError(f"u_t must be > 0, got {u_t}")
    d = df if t_min is None else df[df["t"] >= t_min]
    n = len(d)
    vn = d["v_n"].to_numpy() / u_t
    vt = d["v_t"].to_numpy() / u_t
    speed = np.hypot(vn, vt)
    angle = np.degrees(np.arctan2(vt, vn))          # 0: head-on, 90: grazing
    edges = np.linspace(0.0, range_max, bins + 1)

    def hist(a):
        return np.histogram(a, bins=edges, density=True)[0] if n else np.zeros(bins)

    def m(a, f):
        return float(f(a)) if n else math.nan

    return dict(
        n=n, u_t=u_t, t_min=t_min,
        mean_vn=m(vn, np.mean), mean_vt=m(vt, np.mean), median_vn=m(vn, np.median), median_vt=m(vt, np.median),
        mean_speed=m(speed, np.mean), mean_angle_deg=m(angle, np.mean), median_angle_deg=m(angle, np.median),
        fraction_vt_gt_vn=m(vt > vn, np.mean), fraction_vt_lt_vn=m(vt < vn, np.mean),
        edges=edges, hist_vn=hist(vn), hist_vt=hist(vt),
    )


def figure(st: dict, path, title: str = "") -> None:
    """Histograms of v_n/u_t and v_t/u_t (Fig. 4.28 / C1-like), means marked."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(4.8, 3.4))
    e = st["edges"]
    c = 0.5 * (e[1:] + e[:-1])
    ax.step(c, st["hist_vn"], where="mid", label=f"normal, mean {st['mean_vn']:.3f}", color="#1f77b4")
    ax.step(c, st["hist_vt"], where="mid", label=f"tangential, mean {st['mean_vt']:.3f}", color="#d62728")
    for k, col in (("mean_vn", "#1f77b4"), ("mean_vt", "#d62728")):
        if math.isfinite(st[k]):
            ax.axvline(st[k], color=col, ls="--", lw=0.8)
    ax.axvline(0.1, color="0.5", ls=":", lw=0.8, label="0.1 $u_t$ (thesis)")
    ax.set_xlabel("relative speed at contact onset / $u_t$")
    ax.set_ylabel("density")
    ax.set_title(title or f"{st['n']} impacts; v_t > v_n in {100 * st['fraction_vt_gt_vn']:.0f}%", fontsize=9)
    ax.legend(fontsize=7)
    save_figure(fig, path, bbox_inches="tight")
