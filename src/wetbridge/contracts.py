"""Contracts between stages, each written once: the columns of a DNS case's ``bridge.csv``
(docs/physics.md §3), the angles of the film-pressure probes of a single-particle DNS case,
and the run-status vocabulary of ``run_status.json`` / ``status.json``.

Writers and readers import these names; nothing here reads a file.
"""
from __future__ import annotations

#: columns of bridge.csv, in order (written by wetbridge.dns.extract, read by wetbridge.fitting):
#: time t+, bridge volume and the liquid on each particle (over R_eff^3), the total liquid, the
#: neck angles on each particle and the film height at each neck (over R2). A list, as pandas and
#: the writers take it; never modified in place.
BRIDGE_COLUMNS = [
    "t_plus",
    "V_b_plus",
    "L_p1_plus",
    "L_p2_plus",
    "liquid_total_plus",
    "neck1_angle_deg",
    "neck2_angle_deg",
    "h_neck1_plus",
    "h_neck2_plus",
]

#: the column bridge.csv carries after :data:`BRIDGE_COLUMNS` (scripts/dns_finish.py): the case's
#: film-rupture classification (wetbridge.dns.recheck.CLASSES: none, numerical, physical,
#: unresolved, unchecked), the same in every row; empty in the failed form
BRIDGE_RUPTURE_COLUMN = "rupture"
BRIDGE_FILE_COLUMNS = BRIDGE_COLUMNS + [BRIDGE_RUPTURE_COLUMN]

#: polar angles (degrees) of the mid-film pressure probes of a single-particle (verification) case
FILM_PROBE_ANGLES_DEG = (15, 40, 65, 90, 115, 140, 165)

#: the run status a DNS case's run_status.json / status.json carries
RUN_OK = "ok"  # the run finished (end time, rupture or steady bridge): its series is usable
RUN_FAILED = "failed"  # the run or its extraction failed; "reason" says why
RUN_INTERRUPTED = "interrupted"  # stopped from outside; running the same command again resumes it
RUN_RUNNING = "running"  # written at the start of a run, replaced when it ends
RUN_STATUSES = (RUN_OK, RUN_FAILED, RUN_INTERRUPTED, RUN_RUNNING)

#: status strings that results written before the vocabulary above may carry, and what they mean
LEGACY_RUN_STATUS = {
    "done": RUN_OK, "complete": RUN_OK, "completed": RUN_OK, "finished": RUN_OK, "success": RUN_OK,
    "converged": RUN_OK, "ruptured": RUN_OK,
    "error": RUN_FAILED, "crashed": RUN_FAILED, "diverged": RUN_FAILED, "aborted": RUN_FAILED,
    "incomplete": RUN_FAILED, "pending": RUN_RUNNING,
}


def run_status(value) -> str | None:
    """``value`` (any case, surrounding blanks ignored) as one of :data:`RUN_STATUSES`; a legacy
    string is mapped through :data:`LEGACY_RUN_STATUS`; None for anything else."""
    s = str(value).strip().lower()
    return s if s in RUN_STATUSES else LEGACY_RUN_STATUS.get(s)


#: every string :func:`run_status` reads as :data:`RUN_OK`
OK_STRINGS = tuple(sorted(s for s in RUN_STATUSES + tuple(LEGACY_RUN_STATUS) if run_status(s) == RUN_OK))
