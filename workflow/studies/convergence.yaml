# Run time against error: one reference scene, the Fig. 4.10 scene (h1+ 0.07,
# h2+ 0.1, S+ 0, R1 = R2 = 1, Re 1, rho_l/rho_g 100, mu_l/mu_g 50, cylinder), body-fitted graded
# mesh (patched interFoam) with the neck refinement scaled with the mesh (neck_cells = h1/dx, so
# the neck wall cell is 0.3 dx at every level: a systematic refinement of every cell), at dx/h1 =
# 1/3, 1/4, 1/6, 1/8 to t+ 50, all at dt+ = 1e-2, plus dt+ = 2e-2 and 4e-2 at dx/h1 = 1/4 (three
# time steps at one level). Each case is fitted alone by the closures stage (a fixed at the
# published 0.025 so phi_m1/phi_m2 compare), and the convergence stage (wetbridge.convergence)
# Richardson-extrapolates V_b+ at t+ = 1, 10, 50 and phi_m1, phi_m2, V_b0+ from the three finest
# levels -> results/convergence/convergence/ (convergence.csv, pareto.csv, pareto.png,
# recommended.json).
# The thesis's setup (uniform mesh at dx/h1 = 0.1, dt+ 5e-3, t+ 100) is not run to t+ 100 (~37 h
# of one core): its CPU s per step is measured on a short run (thesis_uniform_dx0.1, the first 5
# steps left out) and multiplied by its 20,000 steps; our graded mesh at the same dx/h1 (with the
# neck refinement of the levels) is costed the same way (graded_dx0.1). uniform_dx0.33 against
# dx0.33 compares V_b(t) of a uniform mesh and of the graded, neck-refined one over t+ <= 2.
# Measured (2026-12-17, one core each, load ~2; CPU s to t+ 50 and cells): dx0.33 359 (7,074),
# dx0.25 677 (12,600), dx0.167 1,545 (27,456), dx0.125 3,045 (48,697); dt 2e-2 357, dt 4e-2 245.
# No level ruptured (neck films 5-7.5 wall cells thick at t+ 50; without the refinement dx/h1 0.33
# ruptured at t+ 19). Values at dx/h1 1/4, 1/6, 1/8: V_b(t+ 1) 0.2905/0.2804/0.2756, V_b(t+ 10)
# 0.4878/0.4813/0.4708, V_b(t+ 50) 0.7164/0.7116/0.7063, V_b0+ 0.2922/0.2793/0.2757, phi_m1
# 0.576/0.578/0.569, phi_m2 0.508/0.502/0.498. Observed orders: 1.21 (V_b(t+ 1)), 2.67 (V_b0+);
# V_b(t+ 10), V_b(t+ 50) (the change from 1/6 to 1/8 is larger than that from 1/4 to 1/6), phi_m1
# (non-monotone) and phi_m2 (order 0.07) have none in [0.5, 4] and fall back to p = 1, so their
# Richardson values are estimates under that assumption. Largest error per setting: dx0.125 7.2%,
# dx0.167 9.6%, dx0.25 11.0% (all V_b(t+ 10), against the p = 1 value); no setting is within 2% or
# 5% (recommended.json: setting null; by_tolerance 10% -> dx0.25 at dt+ 4e-2). The time step is
# part of the reason: at dx/h1 1/4 the dt study (4e-2/2e-2/1e-2, observed orders 0.5-1.5) puts
# the error of dt+ 1e-2 at 3.8% on V_b(t+ 1) and 4.2% on V_b0+ (0.6-0.7% on V_b(t+ 10), V_b(t+ 50),
# 0.05% on phi_m1), as large as the grid differences, and a fixed dt+ is not the same temporal
# error at every level. Thesis setup: 6.73 CPU s per step (259,450 cells) against 1.37 for our
# graded mesh at dx/h1 0.1 (75,894 cells): x4.9 per step, x2 from dt+ 1e-2 -> x9.8 per simulated
# t+ at the same film resolution (its modelled error 5.7% rests on the p = 1 fallback).
# This file is the whole study (with the schema defaults; config.yaml is not read).
# Run: .venv/bin/snakemake --cores 2 --profile workflow/profiles/local --config study=workflow/studies/convergence.yaml
study:
  name: convergence
  results: results/convergence

analysis:
  enabled: false

dns:
  enabled: true
  defaults: {R1: 1.0, R2: 1.0, h1: 0.07, h2: 0.10, S: 0.0, Re: 1.0, rho_ratio: 100.0, mu_ratio: 50.0,
             initial_shape: cylinder, mesh_type: bodyfitted, mesh_grading: graded, dx_over_h: 0.25, t_end: 50.0,
             dt: 1.0e-2,
             # one neck definition at every level: the extraction's neck tolerance 0.0625 h1 (0.25
             # cells at dx/h1 1/4) instead of 0.25 cells, which moves the meniscus foot with dx
             neck_tol_h: 0.0625}
  cases:
    # the grid levels: the neck refinement scales with the mesh (neck_cells = h1/dx, so the neck
    # wall cell is 0.3 dx on sphere 1 at every level) and the time step with its square (dt+ =
    # 0.16 (dx/h1)^2, a constant viscous number): dx and dt refined together (dt_exponent 2)
    - {name: dx0.33, dx_over_h: 0.3333333333, neck_cells: 3, dt: 1.7777777776e-2}
    - {name: dx0.25, dx_over_h: 0.25, neck_cells: 4, dt: 1.0e-2}
    - {name: dx0.167, dx_over_h: 0.1666666667, neck_cells: 6, dt: 4.4444444449e-3}
    - {name: dx0.125, dx_over_h: 0.125, neck_cells: 8, dt: 2.5e-3, t_end: 10.0}
    # two more time steps at dx/h1 1/4 (the temporal error at one level)
    - {name: dx0.25_dt0.02, dx_over_h: 0.25, neck_cells: 4, dt: 2.0e-2}
    - {name: dx0.25_dt0.04, dx_over_h: 0.25, neck_cells: 4, dt: 4.0e-2}
    # the thesis's setup (uniform mesh at dx/h1 0.1, dt+ 5e-3) and our graded mesh at the same
    # dx/h1: short runs for their CPU s per step only
    - {name: thesis_uniform_dx0.1, dx_over_h: 0.1, mesh_grading: uniform, dt: 5.0e-3, t_end: 0.2}
    - {name: graded_dx0.1, dx_over_h: 0.1, neck_cells: 10, dt: 5.0e-3, t_end: 0.1}
    # graded vs uniform at the same film resolution and time step, over a short window (V_b(t) difference)
    - {name: uniform_dx0.33, dx_over_h: 0.3333333333, mesh_grading: uniform, dt: 1.7777777776e-2, t_end: 2.0}
  sweeps: []
  verification: {dx_over_h: []}   # no single-sphere check here
  run:
    recheck: {levels: 0}   # no rupture re-check: its levels are the grid study: each is measured at its own mesh (a re-check would replace a level's series)
    wall_alpha_dry: 0.05     # stop on film rupture (as the default study)
    growth_tol: 0.0          # no early stop: every level runs to t_end, so the series compare
    wall_limit: 2.0e+4       # s per run: dx/h1 1/8 to t+ 50 took 58 min of one core

closures:
  enabled: true
  kind: mono
  cases: [dx0.33, dx0.25, dx0.167, dx0.125, dx0.25_dt0.02, dx0.25_dt0.04]   # the settings compared (the short cost runs are not fitted)
  t_start: 1.0               # end of stage I (sec. 4.2.4)
  t_end: 50.0                # 1 <= t+ <= 50 (phi_m of a run that stops earlier is left out)
  min_points: 10
  ic_window: 0.5             # initial state from a line over 1 <= t+ <= 1.5
  a: {mode: fixed, value: 0.025}   # the thesis's filling rate (sec. 4.4.1): phi_m1/phi_m2 compare across levels
  bootstrap: {n: 0}
  collapse:                  # one scene at several resolutions: no exponent can be fitted, so the published ones
    stage1: {n: published, powers: [0]}
    stage1_geometric: {n: published, powers: [0]}
    phi_m: {n: published, powers: [0]}

dem:
  enabled: false

# Run time against error (wetbridge.convergence): Richardson from the three finest levels, errors
# against it, Pareto table, the recommended setting (cheapest within tolerance), the speed-up.
convergence:
  enabled: true
  tolerance: 0.02            # 2%: the largest relative error over the quantities of the recommended setting
  times: [1.0, 10.0, 50.0]   # V_b+ compared at these t+
  quantities: [V_b, phi_m1, phi_m2, V_b0]
  levels: [dx0.33, dx0.25, dx0.167, dx0.125]   # dx0.125 to t+ 10 only: V_b(t+ 1), V_b(t+ 10), V_b0 from the finest three
  dt_exponent: 2             # the levels' dt+ = 0.16 (dx/h1)^2 (checked): the Richardson value is that of dx, dt -> 0
  dt_variants: [dx0.25_dt0.02, dx0.25_dt0.04]
  order_range: [0.5, 4.0]    # observed orders outside: fallback_order from the two finest, flagged
  fallback_order: 1.0
  cost_t_end: 50.0           # CPU s up to t+ 50
  thesis: {case: thesis_uniform_dx0.1, t_end: 100.0, skip_steps: 5, graded_case: graded_dx0.1}
  grading_check: {graded: dx0.33, uniform: uniform_dx0.33}
