"""The LIGGGHTS case folder of a CFD-DEM run, rendered from ``templates/liggghts/cfddem.in.tmpl``.

Layout of ``<case>/``: ``run.json`` (the run), ``data.lmp`` (the placed particles, written once),
``contact.in`` (linear spring-dashpot, 6.3-6.4), ``in.start`` (from the data file) and
``in.resume`` (from ``restart/restart.<step>``, rewritten at each resume), ``restart/``,
``post/`` (VTK of particles and gas, the final dump), ``series.<step>.dat`` (the slip series of
the segment that started at that step), ``log.liggghts``.

Contact: ``hooke/stiffness`` with absolute damping (Table 6.2 k_n, gamma_n from e, k_t = 2/7 k_n,
Coulomb friction mu); the two atom types (1 wet, 2 dry) share it. Liquid: fix wet/bridge with
``film_type h0+ 0`` (type 2 starts dry). Gas: ``fix wetbridge/gas`` on the run's grid with the
mean pressure gradient balancing the weight (``pgrad balance``), coupled every ``couple_every``
DEM steps.
"""
from __future__ import annotations

from pathlib import Path

from ..dem import inputs
from ..templating import fmt
from .scene import CfdDemError, Run, place_particles, wet_mask, write_data_file

FIX_WB, FIX_GAS = "wb", "gas"
#: run keys that a resumed case may change (the physics and the particles stay those it started with)
RESUMABLE = {"t_end", "sample_every", "vtk_every", "restart_every_s", "nprocs"}

#: columns of the slip series as LIGGGHTS prints them (and the name of each in series files)
SERIES_RAW = ["step", "u_gx", "u_gy", "u_gz", "v_px", "v_py", "v_pz", "slip", "mom_x", "mom_y", "mom_z",
              "mom_scale", "surface_liquid", "bridge_liquid", "bridges", "formed", "ruptured", "lost",
              "gas_cpu_s", "coupling_cpu_s"]


def _series(run: Run) -> tuple[list[str], str]:
    """(variable lines, the print string) of the slip series."""
    gas = [f"f_{FIX_GAS}[{i}]" for i in (1, 2, 3, 4, 5, 6, 7, 11, 12, 13, 14)] if run.gas else \
        ["0", "0", "0", "c_vp[1]", "c_vp[2]", "c_vp[3]", "-c_vp[2]", "0", "0", "0", "0"]
    wb = [f"f_{FIX_WB}[{i}]" for i in range(1, 7)] if run.wet else ["0"] * 6
    cpu = [f"f_{FIX_GAS}[15]", f"f_{FIX_GAS}[16]"] if run.gas else ["0", "0"]
    names = SERIES_RAW[1:]
    exprs = gas + wb + cpu
    lines = [f"variable s_{n} equal {e}" for n, e in zip(names, exprs)]
    text = " ".join("${s_" + n + "}" for n in ["step"] + names)
    return lines, text


def gas_fix_line(run: Run) -> str:
    if not run.gas:
        return "# no gas phase (pure DEM under gravity)"
    nx, ny, nz = (int(c) for c in run.cells)
    vtk = f" vtk {run.vtk_steps} post/gas"
    return (f"fix {FIX_GAS} all wetbridge/gas grid {nx} {ny} {nz} rho_g {fmt(float(run.rho_g))} "
            f"mu_g {fmt(float(run.mu_g))} couple_every {int(run.couple_every)} "
            f"gravity 0.0 {fmt(-float(run.g))} 0.0 pgrad balance init_gas zero_momentum{vtk}")


def wetbridge_fix_line(run: Run) -> str:
    if not run.wet:
        return "# dry particles: no fix wet/bridge"
    from ..dem.study import load_closure

    d = run.derived()
    closure = load_closure(run.closure) if run.model in ("B", "C") else None
    return inputs.fix_line(run.model, d["sigma"], d["mu_l"], film=[run.h0_plus, 0.0], closure=closure,
                           roughness=0.05, max_bridges=run.max_bridges, fix_id=FIX_WB)


def values(run: Run, read_state: str, kind: str, series_file: str, impacts_fix: str | None = None) -> dict:
    lines, text = _series(run)
    per_atom = " ".join(f"f_{FIX_WB}[{i}]" for i in (1, 2, 3)) if run.wet else ""
    if run.gas:
        per_atom += " " + " ".join(f"f_{FIX_GAS}[{i}]" for i in (1, 2, 3))
    vtk = (f"dump vtk all custom/vtk {run.vtk_steps} post/particles_*.vtk id type x y z vx vy vz "
           f"radius {per_atom}")
    return {
        "state_kind": kind, "read_state": read_state, "skin": 0.1 * run.d_p, "g": float(run.g),
        "wetbridge_fix": wetbridge_fix_line(run), "gas_fix": gas_fix_line(run),
        "impacts_fix": impacts_fix or "# (no impact log)", "dt": float(run.dt_p),
        "sample_steps": run.sample_steps, "series_variables": "\n".join(lines),
        "series_line": text, "series_file": series_file, "series_title": "# " + " ".join(SERIES_RAW),
        "thermo_every": run.sample_steps, "vtk_dump": vtk, "final_every": run.n_steps,
        "peratom_columns": per_atom.strip(),
    }


def prepare(case, run: Run, impacts_fix: str | None = None) -> Path:
    """Write run.json, data.lmp (placement from the seed), contact.in and in.start; returns
    in.start. The data file is written once: a resumed case keeps its particles."""
    from ..io import write_text
    from .scene import run_json

    import json

    case = Path(case)
    (case / "post").mkdir(parents=True, exist_ok=True)
    (case / "restart").mkdir(exist_ok=True)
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
    return render_input(case, run, None, impacts_fix)


def render_input(case, run: Run, start_step: int | None, impacts_fix: str | None = None) -> Path:
    """in.start (start_step None: read_data) or in.resume (read_restart restart/restart.<step>)."""
    case = Path(case)
    if start_step is None:
        name, state, kind = "in.start", "read_data data.lmp", "start from data.lmp"
        series = "series.0.dat"
    else:
        name, state, kind = "in.resume", f"read_restart restart/restart.{start_step}", f"resume at step {start_step}"
        series = f"series.{start_step}.dat"
    inputs.render("cfddem.in.tmpl", case / name, values(run, state, kind, series, impacts_fix))
    return case / name
