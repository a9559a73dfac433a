# Run time against error: one reference scene, the Fig. 4.10 scene (h1+ 0.07,
# h2+ 0.1, S+ 0, R1 = R2 = 1, Re 1, rho_l/rho_g 100, mu_l/mu_g 50, cylinder), body-fitted graded
# mesh (patched interFoam) with the neck refinement scaled with the mesh (neck_cells = h1/dx, so
# the neck wall cell is 0.3 dx at every level: a systematic refinement of every cell), at dx/h1 =
# 1/3, 1/4, 1/6 to t+ 50 and 1/8 to t+ 10, with dt+ = 0.16 (dx/h1)^2 (dt_exponent 2: dx and dt
# refined together), plus dt+ = 2e-2 and 4e-2 at dx/h1 = 1/4 (three time steps at one level). The
# extraction's neck tolerance is one length at every level (neck_tol_h 0.0625). Each case is fitted alone by the closures stage (a fixed at the
# published 0.025 so phi_m1/phi_m2 compare), and the convergence stage (wetbridge.convergence)
# Richardson-extrapolates V_b+ at t+ = 1, 10, 50 and phi_m1, phi_m2, V_b0+ from the three finest
# levels -> results/convergence/convergence/ (convergence.csv, pareto.csv, pareto.png,
# recommended.json).
# The thesis's setup (uniform mesh at dx/h1 = 0.1, dt+ 5e-3, t+ 100) is not run to t+ 100 (~37 h
# of one core): its CPU s per step is measured on a short run (thesis_uniform_dx0.1, the first 5
# steps left out) and multiplied by its 20,000 steps; our graded mesh at the same dx/h1 (with the
# neck refinement of the levels) is costed the same way (graded_dx0.1). uniform_dx0.33 against
# dx0.33 compares V_b(t) of a uniform mesh and of the graded, neck-refined one over t+ <= 2.
# Measured (2026-12-18, commit 4ecafad, i.e. without neck_tol_h; 2-4 runs on 2 cores, load 2-5;
# CPU s to t+ 50, cells): dx0.33 at dt+ 1.78e-2 170 (7,074), dx0.25 at 1e-2 555 (12,600), dx0.167 at
# 4.44e-3 2,609 (27,456), dx0.125 at 2.5e-3 1,879 to t+ 10 (48,697); dt 2e-2 290, dt 4e-2 176. No
# level ruptured. Values at dx/h1 1/4, 1/6, 1/8, re-extracted with the neck tolerance 0.0625 h1
# (what neck_tol_h gives): V_b(t+ 1) 0.2905/0.2840/0.2814 (order 1.70), V_b0+ 0.2922/0.2847/0.2813
# (order 1.31), V_b(t+ 10) 0.4878/0.4850/0.4813 (no order: the change grows). At 1/3, 1/4, 1/6:
# V_b(t+ 50) 0.7290/0.7164/0.7150 (order 8.0, out of range), phi_m1 0.604/0.576/0.578 (not
# monotone), phi_m2 0.5086/0.5079/0.5050 (no order). So four of the six quantities fall back to
# p = 1. recommended.json then names dx0.25 at dt+ 4e-2 (1.9% largest error), but only because
# its temporal error cancels its spatial one: at dx/h1 1/4 the dt study puts dt+ 4e-2 8.5% below
# the dt -> 0 value of V_b0+. Its status says the errors are estimates under the assumed order.
# Why there is no order, measured:
# - the time step dominates. Its order is 0.47-0.71 up to t+ 1.5 (V_b(t+ 1), V_b0+) and 0.40-1.2
#   at t+ 5-10. At one dt+ the error grows as dx shrinks: at dt+ 1e-2, V_b(t+ 10) is 0.8% below the
#   level's dt -> 0 value at 1/4, 1.8% at 1/6 and 3.4% at 1/8. dt+ = 0.16 (dx/h1)^2 does not hold it
#   constant either (0.8%, 1.0%, 1.2%);
# - at dt -> 0 (per level, from dt+ 1e-2/5e-3/2.5e-3 at 1/4, 6.67e-3/4.44e-3/3.33e-3 at 1/6,
#   1e-2/5e-3/2.5e-3 at 1/8, to t+ 10), V_b(t+ 10) is 0.4919/0.4899/0.4872. That is a spatial change
#   of 0.4-0.6% per level, and it does not shrink.
#   V_b(t+ 2) and V_b(t+ 5) change by 0.1-0.4% per level. These changes are not much larger than
#   V_b's own wiggle (the neck stepping between rays: about a cubic in t+ over t+ 6-10, rms
#   0.04-0.09%, at most 0.25%), so no order can be read from them;
# - the flat contact (cut at 0.25 dx, so the geometry changes with dx) is not a cause: the same
#   cut length at every level changes V_b by <= 0.03%.
# Thesis setup: 5.08 CPU s per step (259,450 cells; 1,015 CPU s per t+ at dt+ 5e-3).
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
