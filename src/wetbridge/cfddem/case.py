"""The LIGGGHTS case folder of a CFD-DEM run, rendered from ``templates/liggghts/cfddem.in.tmpl``.

Layout of ``<case>/``: ``run.json`` (the run), ``data.lmp`` (the placed particles, written once),
``contact.in`` (linear spring-dashpot, 6.3-6.4), ``in.liggghts`` (one input for the fresh start
and every resume, see :func:`wetbridge.dem.runner.run_chunked`), ``restart.liggghts``,
``log.liggghts`` (its thermo rows are the slip series), ``post/`` (VTK of particles and gas,
``particles.dump``).

The input does not depend on t_end, so a larger t_end continues a finished run. Contact:
``hooke/stiffness`` with absolute damping (Table 6.2 k_n, gamma_n from e, k_t = 2/7 k_n, Coulomb
friction mu); the two atom types (1 wet, 2 dry) share it. Liquid: fix wet/bridge with
``film_type h0+ 0`` (type 2 starts dry). Gas: ``fix wetbridge/gas`` on the run's grid with the
mean pressure gradient balancing the weight (``pgrad balance``) and the gas velocity that makes
the total momentum zero at the start (``init_gas zero_momentum``), coupled every ``couple_every``
DEM steps. Neighbour list: skin ``SKIN_D_P`` d_p, bins as large as its cutoff (:func:`neighbor_values`).
"""
from __future__ import annotations

import json
from pathlib import Path

from ..dem import inputs
from ..templating import fmt
from .scene import CfdDemError, Run, place_particles, run_json, wet_mask, write_data_file

FIX_WB, FIX_GAS = "wb", "gas"
#: the impact log of a run with ``impacts: true``: post/impacts.<rank>, appended to across resumes
#: (the fresh start removes old logs; wetbridge.regime.impacts.read drops repeated onsets)
IMPACTS_FIX = "fix impacts all wetbridge/impacts file post/impacts append yes"
#: run keys that a resumed case may change (the physics and the particles stay those it started with)
RESUMABLE = {"t_end", "restart_every", "nprocs", "steady"}
#: the slip series as printed (thermo columns after step and atoms): name -> expression with gas /
#: without gas (None: the same), per fix
_GAS_SERIES = [("u_gx", "f_gas[1]", "0"), ("u_gy", "f_gas[2]", "0"), ("u_gz", "f_gas[3]", "0"),
               ("v_px", "f_gas[4]", "c_vp[1]"), ("v_py", "f_gas[5]", "c_vp[2]"), ("v_pz", "f_gas[6]", "c_vp[3]"),
               ("slip", "f_gas[7]", "-c_vp[2]"), ("mom_x", "f_gas[11]", "0"), ("mom_y", "f_gas[12]", "0"),
               ("mom_z", "f_gas[13]", "0"), ("mom_scale", "f_gas[14]", "0"), ("gas_cpu_s", "f_gas[15]", "0"),
               ("coupling_cpu_s", "f_gas[16]", "0")]
_WB_SERIES = [("surface_liquid", 1), ("bridge_liquid", 2), ("bridges", 3), ("formed", 4), ("ruptured", 5), ("lost", 6)]
SERIES = [n for n, _, _ in _GAS_SERIES] + [n for n, _ in _WB_SERIES]
#: counters of fix wet/bridge that restart from zero at a resume (not in LIGGGHTS restart files)
CUMULATIVE = ("formed", "ruptured", "lost")
#: neighbour-list skin in particle diameters, and bins as large as the list cutoff (d_p + skin: a
#: 27-bin stencil, instead of LIGGGHTS's default of half the cutoff, 125 mostly empty bins in a bed
#: at phi_p 0.05). The list is checked every step (neigh_modify delay 0), so both change the cost
#: only, not which contacts are found. Measured CPU s on one core (2026-12-18):
#: - the Table 6.2 CFD-DEM bed of scripts/bench_cfddem.py (68k particles, 300 steps): skin 0.1 d_p
#:   3.12 with the default bins, 1.83 with bins of the cutoff; skin 0.34 d_p 1.62 and 1.28-1.30;
#:   with bins of the cutoff, skin 0.2/0.5/0.7 d_p 1.45/1.27/1.25;
#: - a clustered wet bed (bench_dem.py's 20k_clustered, 1.96 bridges per particle, 600 steps,
#:   bins of the cutoff), skin 0.1/0.2/0.34/0.5 d_p: plain contact 1.06/0.87/0.85/0.89, model C
#:   2.95/2.93/2.93/3.04.
#: 0.35 is about the clustered bed's best; the dilute bed gains little beyond it.
SKIN_D_P = 0.35


def neighbor_values(d_p: float) -> dict:
    """``skin`` and ``binsize`` (m) of the neighbour list of a bed of diameter d_p (SKIN_D_P)."""
    skin = SKIN_D_P * d_p
    return {"skin": skin, "binsize": d_p + skin}


def _series(run: Run) -> tuple[list[str], str]:
    """(variable lines, thermo columns) of the slip series: variable s_<name> for each column."""
    exprs = [(n, g if run.gas else dry) for n, g, dry in _GAS_SERIES]
    exprs += [(n, f"f_{FIX_WB}[{i}]" if run.wet else "0") for n, i in _WB_SERIES]
    lines = [f"variable s_{n} equal {e}" for n, e in exprs]
    return lines, " ".join(f"v_s_{n}" for n, _ in exprs)


def gas_fix_line(run: Run) -> str:
    if not run.gas:
        return "# no gas phase (pure DEM under gravity)"
    nx, ny, nz = (int(c) for c in run.cells)
    return (f"fix {FIX_GAS} all wetbridge/gas grid {nx} {ny} {nz} rho_g {fmt(float(run.rho_g))} "
            f"mu_g {fmt(float(run.mu_g))} couple_every {int(run.couple_every)} "
            f"gravity 0.0 {fmt(-float(run.g))} 0.0 pgrad balance init_gas zero_momentum vtk {run.vtk_steps} post/gas")


def wetbridge_fix_line(run: Run) -> str:
    if not run.wet:
        return "# dry particles: no fix wet/bridge"
    from ..dem.study import load_closure

    d = run.derived()
    closure = load_closure(run.closure) if run.model in ("B", "C") else None
    return inputs.fix_line(run.model, d["sigma"], d["mu_l"], film=[run.h0_plus, 0.0], closure=closure,
                           roughness=0.05, max_bridges=run.max_bridges, fix_id=FIX_WB)


def values(run: Run, impacts_fix: str | None = None) -> dict:
    lines, columns = _series(run)
    per_atom = " ".join(f"f_{FIX_WB}[{i}]" for i in (1, 2, 3)) if run.wet else ""
    if run.gas:
        per_atom += " " + " ".join(f"f_{FIX_GAS}[{i}]" for i in (1, 2, 3))
    return {
        **neighbor_values(run.d_p), "g": float(run.g), "wetbridge_fix": wetbridge_fix_line(run), "gas_fix": gas_fix_line(run),
        "impacts_fix": impacts_fix or (IMPACTS_FIX if run.impacts else "# (no impact log)"), "dt": float(run.dt_p), "sample_steps": run.sample_steps,
        "series_variables": "\n".join(lines), "series_columns": columns, "vtk_steps": run.vtk_steps,
        "peratom_columns": per_atom.strip(),
    }


def prepare(case, run: Run, impacts_fix: str | None = None) -> Path:
    """Write run.json, data.lmp (placement from the seed; once: a resumed case keeps its
    particles), contact.in and in.liggghts; returns in.liggghts. A case that holds a run with
    other physics stops with a message (only the keys of RESUMABLE may change)."""
    from ..io import write_text

    case = Path(case)
    (case / "post").mkdir(parents=True, exist_ok=True)
    if (case / "run.json").exists() and (case / "data.lmp").exists():
        old = json.loads((case / "run.json").read_text())
        new = run.to_dict()
        changed = sorted(k for k in set(old) | set(new) if k not in RESUMABLE and old.get(k) != new.get(k))
        if changed:
            raise CfdDemError(f"cfddem {run.name}: {case} holds a run with other {changed} "
                              f"(a resume may change only {sorted(RESUMABLE)}); remove that folder to start anew")
    write_text(case / "run.json", run_json(run) + "\n")
    if not (case / "data.lmp").exists():
        pos = place_particles(run)
        write_data_file(case / "data.lmp", run, pos, wet_mask(run, pos))
    d = run.derived()
    inputs.render("contact.in.tmpl", case / "contact.in",
                  inputs.contact_values(kn=run.k_n, gamma_n=d["gamma_n"], friction=run.friction, ntypes=2))
    inputs.render("cfddem.in.tmpl", case / "in.liggghts", values(run, impacts_fix))
    return case / "in.liggghts"
