# Run time against error: one reference scene, the Fig. 4.10 scene (h1+ 0.07,
# h2+ 0.1, S+ 0, R1 = R2 = 1, Re 1, rho_l/rho_g 100, mu_l/mu_g 50, cylinder), body-fitted graded
# mesh (patched interFoam), at dx/h1 = 0.33, 0.25, 0.2, 0.15 to t+ 50 and 0.12 to t+ 2, all at
# dt+ = 1e-2, plus dt+ = 2e-2 and 4e-2 at dx/h1 = 0.25 (three time steps at one level). Each case
# is fitted alone by the closures stage (a fixed at the published 0.025 so phi_m1/phi_m2 compare),
# and the convergence stage (wetbridge.convergence) Richardson-extrapolates V_b+ at t+ = 1, 10, 50
# and phi_m1, phi_m2, V_b0+ from the three finest levels that have the quantity ->
# results/convergence/convergence/ (convergence.csv, pareto.csv, pareto.png, recommended.json).
# Budget (measured, interFoam ExecutionTime at dt+ 5e-3 on a shared core): ~10 CPU-s per t+ at
# dx/h1 0.33 (6,696 cells), ~28 at 0.25, ~49 at 0.2 (18,032 cells), ~100 at 0.15 (31,630 cells),
# ~160 at 0.12. t+ 50 at dt+ 5e-3 for all levels would need ~5 h of one core, so the levels run at
# dt+ 1e-2 (at dx/h1 0.25 within 0.9% of dt+ 5e-3 up to t+ 10, at 2.8x less CPU, in the previous
# run of this study) and dx/h1 0.12 only to t+ 2 (a fourth level for V_b(t+ 1) and V_b0+).
# The thesis's setup (uniform mesh at dx/h1 = 0.1, dt+ 5e-3, t+ 100) is not run to t+ 100 (~2 days
# of one core): its CPU s per step is measured on a short run (thesis_uniform_dx0.1, 20 steps, the
# first 5 left out) and multiplied by its 20,000 steps; our graded mesh at the same dx/h1 is costed
# the same way (graded_dx0.1). uniform_dx0.33 against dx0.33 checks that grading does not change
# V_b(t) at the same film resolution (grading_check).
# Measured (2026-12-15; CPU s to t+ 50: dx0.25 615, dx0.2 1015, dx0.15 1880, dt 2e-2 357, dt 4e-2
# 154; dx0.33 ruptured its film at t+ 19.2, dx0.12 cost 146 to t+ 2): observed orders 3.1 (V_b at
# t+ 1, from 0.2/0.15/0.12), 1.5 (t+ 10), 2.2 (phi_m2); V_b(t+ 50), phi_m1 and V_b0+ fall back to
# p = 1 (orders 5-7 or non-monotone). Largest error per setting: dx0.25 8.5%, dx0.2 7.3%, dx0.15
# 3.6% (V_b0+; phi_m1 3.0%, phi_m2 1.0%); no setting is within 2% (recommended.json: setting null;
# by_tolerance: 5% -> dx0.15, 10% -> dx0.25 at dt+ 4e-2). Temporal error at dt+ 1e-2 (dt study
# 1e-2/2e-2/4e-2 at dx/h1 0.25): 1.6% on V_b(t+ 1), <= 0.9% on the other quantities. Thesis setup:
# 8.60 CPU s per step (259,450 cells) vs our graded mesh at dx/h1 0.1 1.49 (70,678 cells): x5.8 per
# step, x2 from dt+ 1e-2 -> x11.6 per simulated t+ at the same film resolution (its modelled error
# 2.4% rests partly on the p = 1 fallback).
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
             dt: 1.0e-2}
  cases:
    # the grid levels: the neck refinement scales with the mesh (neck_cells = h1/dx, so the neck
    # wall cell is 0.3 dx on sphere 1 at every level): every cell is refined by the same ratio
    - {name: dx0.33, dx_over_h: 0.3333333333, neck_cells: 3}
    - {name: dx0.25, dx_over_h: 0.25, neck_cells: 4}
    - {name: dx0.167, dx_over_h: 0.1666666667, neck_cells: 6}
    - {name: dx0.125, dx_over_h: 0.125, neck_cells: 8}
    - {name: dx0.25_dt0.02, dx_over_h: 0.25, neck_cells: 4, dt: 2.0e-2}
    - {name: dx0.25_dt0.04, dx_over_h: 0.25, neck_cells: 4, dt: 4.0e-2}
    # the thesis's setup (uniform mesh at dx/h1 0.1, dt+ 5e-3) and our graded mesh at the same
    # dx/h1: short runs for their CPU s per step only
    - {name: thesis_uniform_dx0.1, dx_over_h: 0.1, mesh_grading: uniform, dt: 5.0e-3, t_end: 0.2}
    - {name: graded_dx0.1, dx_over_h: 0.1, neck_cells: 10, dt: 5.0e-3, t_end: 0.1}
    # graded vs uniform at the same film resolution, over a short window (V_b(t) difference)
    - {name: uniform_dx0.33, dx_over_h: 0.3333333333, mesh_grading: uniform, t_end: 2.0}
  sweeps: []
  verification: {dx_over_h: []}   # no single-sphere check here
  run:
    recheck: {levels: 0}   # no rupture re-check: its levels are the grid study: each is measured at its own mesh (a re-check would replace a level's series)
    wall_alpha_dry: 0.05     # stop on film rupture (as the default study)
    growth_tol: 0.0          # no early stop: every level runs to t_end, so the series compare
    wall_limit: 2.0e+4       # s per run: dx/h1 0.15 to t+ 50 needs ~45 min of one core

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
  levels: [dx0.33, dx0.25, dx0.167, dx0.125]
  dt_variants: [dx0.25_dt0.02, dx0.25_dt0.04]
  order_range: [0.5, 4.0]    # observed orders outside: fallback_order from the two finest, flagged
  fallback_order: 1.0
  cost_t_end: 50.0           # CPU s up to t+ 50
  thesis: {case: thesis_uniform_dx0.1, t_end: 100.0, skip_steps: 5, graded_case: graded_dx0.1}
  grading_check: {graded: dx0.33, uniform: uniform_dx0.33}
