# The two fitted polydisperse scenes of Fig. 5.8 (thesis chapter 5): R_r 0.65, S+ 0.018, h0+ 0.06
# (published phi_m1/phi_m2 0.66/0.22) and R_r 0.85, S+ 0.012, h0+ 0.04 (0.2/0.14), run to t+ 100
# and fitted over the thesis's window 1 <= t+ <= 100 with a fixed at the chapter's 0.01.
# Budget-limited: the thesis ran dx/h 0.1 and dt+ 5e-3; this study runs body-fitted graded meshes at
# dx/h 0.33 with the neck refinement (4 wall cells across 0.3 h0, docs/physics.md §2.1) and dt+ 1e-2.
# Measured (2026-12-17, shared 2-core machine at load 3-6): no film ruptured; 811 and 2337 s
# interFoam CPU (8.1 and 23.4 CPU s per t+); at t+ 100 the neck films were 4.8-6.5 wall cells
# thick. With a = 0.01 fixed the filling model fits poorly (R^2 0.66-0.68): phi_m1/phi_m2 =
# 0.875/0.368 (5.8a), 0.311/0.223 (5.8b). With a free: a = 0.034 and 0.035, phi_m1/phi_m2 =
# 0.581/0.224 and 0.201/0.142 (R^2 0.94-0.95), against the thesis's 0.66/0.22 and 0.2/0.14
# (results/thesis-figs-poly/closures/case_fits.csv).
# Fluid: Re = 1, rho_l/rho_g = 100, mu_l/mu_g = 50 (Table 5.1).
# This file is the whole study (with the schema defaults; config.yaml is not read).
# Run: .venv/bin/snakemake --cores 2 --profile workflow/profiles/local --config study=workflow/studies/thesis-figs-poly.yaml
study:
  name: thesis-figs-poly
  results: results/thesis-figs-poly

analysis:
  enabled: false

dns:
  enabled: true
  defaults: {R2: 1.0, Re: 1.0, rho_ratio: 100.0, mu_ratio: 50.0, initial_shape: cylinder,
             mesh_type: bodyfitted, mesh_grading: graded, dx_over_h: 0.33, t_end: 100.0, dt: 1.0e-2,
             neck_cells: 4, neck_film: 0.3}
  cases:
    - {name: fig5_8a, R1: 0.65, h1: 0.06, h2: 0.06, S: 0.018}   # thesis phi_m1 0.66, phi_m2 0.22
    - {name: fig5_8b, R1: 0.85, h1: 0.04, h2: 0.04, S: 0.012}   # thesis 0.2 / 0.14
  verification: {dx_over_h: []}
  run:
    wall_alpha_dry: 0.05     # stop on film rupture, then re-check it (run.recheck defaults)
    wall_limit: 2.0e+4       # s per job (all re-check levels of a case together)

closures:
  enabled: true
  kind: poly
  t_start: 1.0               # end of stage I (sec. 5.2.3)
  t_end: 100.0               # the thesis's window (sec. 5.4.2)
  min_points: 10
  ic_window: 0.5
  a: {mode: fixed, value: 0.01, compare_free: true}    # the thesis's chapter-5 filling rate, and a free beside it
  bootstrap: {n: 50, block: 20}
  collapse:                  # two cases cannot fix exponents: the thesis's m, n
    stage1: {m: published, n: published, powers: [0]}
    stage1_geometric: {m: published, n: published, powers: [0]}
    phi_m1: {m: published, n: published, powers: [0]}
    phi_m2: {m: published, n: published, powers: [0]}

dem:
  enabled: false
