"""Cluster resources of the pipeline's jobs, sized from their scenes (the SLURM profile,
workflow/profiles/slurm, passes them to sbatch as ``-t`` minutes and ``--mem`` MB).

* A DNS run stops itself at ``dns.run.wall_limit`` wall seconds (fields written, the job fails,
  the same command resumes it): its job asks for that plus :data:`MARGIN_MIN` minutes of set-up
  and output, so SLURM never kills a run before its own limit has recorded why it stopped. Its
  expected CPU time is cells x steps x :data:`DNS_US_PER_CELL_STEP` (the mesh's cell count from
  wetbridge.dns.mesh, steps t_end/dt); when it exceeds the wall limit the run needs resumptions.
* A DEM bed or a binary collision run has no wall limit: its job asks for 1.5 x particles x steps
  x :data:`DEM_CPU_S_PER_PARTICLE_STEP` / ranks plus the margin. (CFD-DEM runs:
  wetbridge.cfddem.resources, with the study's ``cfddem.cost_per_particle_step``.)
* Memory: :data:`BASE_MB` for the Python driver and the solver plus a per-cell (DNS) or
  per-particle and per-rank (DEM) amount, rounded up.
"""
from __future__ import annotations

import math

#: minutes added to every job's estimate: start-up, meshing, outputs, the scheduler's slack
MARGIN_MIN = 5
#: MB of a job before its mesh or particles: Python with numpy/matplotlib and the solver binary
BASE_MB = 1000
#: interFoam on the axisymmetric wedge meshes: CPU microseconds per cell and time step, from its
#: ExecutionTime on two demo cases (graded body-fitted, 600 steps; 2026-12-17, loaded 2-core VM):
#: 14.0 (mono_S0.01_sym, 1684 cells) and 10.9 (mono_h0.07-0.1_S0, 6696 cells); the larger one
DNS_US_PER_CELL_STEP = 15.0
#: MB per DNS cell (interFoam's fields, the sampled alpha history)
DNS_MB_PER_CELL = 0.004
#: LIGGGHTS with fix wet/bridge, CPU s per particle-step (bench_dem.py: ~0.3-0.5 us on bridged beds)
DEM_CPU_S_PER_PARTICLE_STEP = 5.0e-7
#: MB per DEM rank and per particle
DEM_MB_PER_RANK = 300
DEM_MB_PER_PARTICLE = 0.01


def minutes(seconds: float) -> int:
    """Whole minutes, rounded up (sbatch -t)."""
    return int(math.ceil(float(seconds) / 60.0))


def dns_job(cells: int, t_end: float, dt: float, wall_limit: float, us_per_cell_step: float = DNS_US_PER_CELL_STEP) -> dict:
    """Resources of one DNS run: ``runtime`` (min) = wall limit + margin, ``mem_mb``, and the
    expected CPU time ``cpu_min`` (how many wall limits it needs: ``resumptions``)."""
    steps = max(1, int(math.ceil(t_end / dt)))
    cpu_s = cells * steps * us_per_cell_step * 1e-6
    return {"runtime": minutes(wall_limit) + MARGIN_MIN, "mem_mb": int(BASE_MB + DNS_MB_PER_CELL * cells) + 1,
            "cpu_min": cpu_s / 60.0, "resumptions": max(0, int(math.ceil(cpu_s / wall_limit)) - 1)}


def dem_job(particles: int, steps: int, ranks: int = 1,
            cpu_s_per_particle_step: float = DEM_CPU_S_PER_PARTICLE_STEP, extra_mb: float = 0.0) -> dict:
    """Resources of one DEM run: ``runtime`` (min), ``mem_mb``, ``tasks`` (MPI ranks); a coupled
    run gives its own measured cost per particle-step and its gas phase's memory (``extra_mb``)."""
    ranks = max(1, int(ranks))
    cpu_s = particles * steps * float(cpu_s_per_particle_step)
    return {"runtime": minutes(1.5 * cpu_s / ranks) + MARGIN_MIN,
            "mem_mb": int(BASE_MB + DEM_MB_PER_RANK * ranks + DEM_MB_PER_PARTICLE * particles + extra_mb) + 1,
            "tasks": ranks, "cpu_min": cpu_s / 60.0}
