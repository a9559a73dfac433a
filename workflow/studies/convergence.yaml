# Run time against error (issue 4, item 4): one reference scene, the Fig. 4.10 scene (h1+ 0.07,
# h2+ 0.1, S+ 0, R1 = R2 = 1, Re 1, rho_l/rho_g 100, mu_l/mu_g 50, cylinder), body-fitted graded
# mesh (patched interFoam), at dx/h1 = 0.33, 0.25, 0.2, 0.15 with the thesis's fixed dt+ = 5e-3,
# plus dt+ = 1e-2 at dx/h1 = 0.25 (dt+ 2.5e-3 was started and stopped at t+ 0.62 to give its CPU to
# dx0.15: ~50 CPU-s per t+, not affordable). Each case is fitted alone by the closures stage (a fixed
# at the published 0.025 so phi_m1/phi_m2 compare), and the convergence stage
# (wetbridge.convergence) Richardson-extrapolates V_b+ at t+ = 1, 5, 10 and phi_m1, phi_m2, V_b0+
# from the three finest levels -> results/convergence/convergence/ (convergence.csv, pareto.csv,
# pareto.png, recommended.json).
# Budget: the issue asks for t+ 50 and dx/h1 down to the finest affordable. On the 2 cores shared
# by 4-5 engineers (load 7-11) a solver got ~0.15-0.3 core: measured ExecutionTime ~10 CPU-s per t+
# at dx/h1 0.33 (6,696 cells), ~24 at 0.25, ~50 at 0.2 (18,032 cells); dx/h1 0.15 (31,630 cells)
# needs ~95 CPU-s per t+. So the cases were rendered with t_end 20 and dx0.25, dx0.2 were cut at
# t+ 10 and dx0.15 at t+ 5 through controlDict's endTime; the study compares t+ <= 10 (times,
# closures.t_end, cost_t_end), dx0.15 only at t+ 1 and 5 (V_b) and through V_b0+ (its phi_m,
# fitted over 1-5, does not compare). dx/h1 0.12 is left out; dx0.33 stops at t+ 19.35 anyway
# (film rupture at the coarse grid). dx0.15 and the thesis-setup run started with alpha 0 on a few
# wall faces in the contact wedge (initialisation), which the monitor's dry-wall check took for a
# rupture at the first step: both were continued with interFoam alone (no monitor). Fixed since
# (wetbridge.dns.case: wall cells inside the exact sphere start wet, min wall alpha 0.60 at dx0.15;
# the monitor reports a dry wall in the first steps as an initial-field fault).
# The thesis's setup (uniform mesh at dx/h1 = 0.1, dt+ 5e-3, t+ 100) is not run here to t+ 100:
# its cost per step is measured on a short run (case thesis_uniform_dx0.1, 259,450 cells, cut at
# 20 steps through controlDict's endTime, the first 5 left out) and multiplied by the 20,000
# steps of t+ 100 (convergence.thesis). uniform_dx0.33 ran to t+ 1 (cut the same way).
# Run: snakemake --cores 2 --profile workflow/profiles/local --configfile workflow/studies/convergence.yaml
study:
  name: convergence
  results: results/convergence

analysis:
  enabled: false

dns:
  enabled: true
  defaults: {R1: 1.0, R2: 1.0, h1: 0.07, h2: 0.10, S: 0.0, Re: 1.0, rho_ratio: 100.0, mu_ratio: 50.0,
             initial_shape: cylinder, mesh_type: bodyfitted, dx_over_h: 0.25, t_end: 20.0, dt: 5.0e-3}
  cases:
    - {name: dx0.33, dx_over_h: 0.33}
    - {name: dx0.25, dx_over_h: 0.25}
    - {name: dx0.2, dx_over_h: 0.2}
    - {name: dx0.15, dx_over_h: 0.15}
    - {name: dx0.25_dt0.01, dx_over_h: 0.25, dt: 1.0e-2}
    # the thesis's setup (uniform mesh at dx/h1 0.1, dt+ 5e-3): a short run for its cost per step only
    - {name: thesis_uniform_dx0.1, dx_over_h: 0.1, mesh_grading: uniform, t_end: 0.2}
    # graded vs uniform at the same film resolution, over a short window (V_b(t) difference)
    - {name: uniform_dx0.33, dx_over_h: 0.33, mesh_grading: uniform, t_end: 2.0}
  sweeps: []
  verification: {dx_over_h: []}   # no single-sphere check here (config.yaml's would be merged in)
  run:
    wall_alpha_dry: 0.05     # stop on film rupture (as the default study)
    growth_tol: 0.0          # no early stop: every level runs to t_end, so the series compare
    wall_limit: 1.0e+4       # s per run: the finest level needs ~25 min wall on the shared cores

closures:
  enabled: true
  kind: mono
  cases: [dx0.33, dx0.25, dx0.2, dx0.15, dx0.25_dt0.01]   # the settings compared (the thesis-setup and uniform runs are too short to fit)
  t_start: 1.0               # end of stage I (sec. 4.2.4)
  t_end: 10.0                # the window every level reaches (1 <= t+ <= 10)
  min_points: 10
  ic_window: 0.5             # initial state from a line over 1 <= t+ <= 1.5
  a: {mode: fixed, value: 0.025}   # the thesis's filling rate (sec. 4.4.1): phi_m1/phi_m2 compare across levels
  bootstrap: {n: 0}
  collapse:                  # one scene at six resolutions: no exponent can be fitted, so the published ones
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
  times: [1.0, 5.0, 10.0]    # V_b+ compared at these t+ (the issue's t+ 50: not affordable, see the top)
  quantities: [V_b, phi_m1, phi_m2, V_b0]
  levels: [dx0.33, dx0.25, dx0.2, dx0.15]
  dt_variants: [dx0.25_dt0.01]
  order_range: [0.5, 4.0]    # observed orders outside: fallback_order from the two finest, flagged
  fallback_order: 1.0
  cost_t_end: 10.0           # CPU s up to t+ 10 (dx0.33 and dx0.25_dt0.01 ran on to t+ 20)
  thesis: {case: thesis_uniform_dx0.1, t_end: 100.0, skip_steps: 5}
  grading_check: {graded: dx0.33, uniform: uniform_dx0.33}
