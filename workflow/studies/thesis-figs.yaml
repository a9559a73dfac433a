# The three fitted monodisperse scenes of Figs. 4.10, 4.11 and 4.13 (R = 1), for a
# comparison with the thesis: fitted phi_m1, phi_m2 and V_b0+ = V_b+(t+ = 1) beside the thesis's values
# (Fig. 4.10: 0.49/0.38; Fig. 4.11: 0.45/0.43; Fig. 4.13: 0.42/0.39; a = 0.025).
# The thesis ran to t+ = 100 at dx/h1 = 0.10-0.12 and dt+ 5e-3. This study runs body-fitted graded
# meshes at dx/h1 = 0.25 (cell size over the thinner film h1) with the neck refinement (4 wall
# cells across 0.3 h_i, docs/physics.md §2.1) to t+ = 100 at dt+ 1e-2, fitted over the thesis's
# window 1 <= t+ <= 100 with a fixed at 0.025 and with a free (closures.a.compare_free).
# Measured (2026-12-17, shared 2-core machine at load 3-6): no film ruptured; 1281/745/879 s
# interFoam CPU for Figs. 4.10/4.11/4.13 (12.8/7.4/8.8 CPU s per t+; the unrefined Fig. 4.10 mesh
# ran 12.3-14.0 CPU s per t+); at t+ 100 the neck films were 5.9-6.3 wall cells thick. With
# a = 0.025 fixed: phi_m1/phi_m2 = 0.605/0.494, 0.654/0.611, 0.526/0.497 (R^2 0.96-0.97); with a
# free: a = 0.025, 0.025, 0.026 (the thesis's value, where the t+ <= 50 window gave 0.044-0.049)
# and phi_m1/phi_m2 0.604/0.491, 0.653/0.610, 0.521/0.490; the thesis's 0.49/0.38, 0.45/0.43,
# 0.42/0.39 lie below these fits' 95% intervals (results/thesis-figs/closures/case_fits.csv).
# The convergence study put the dx/h1 0.25 error of phi_m1 at 8.5% and of phi_m2 at 3.2%.
# Fluid: Re = 1, rho_l/rho_g = 100, mu_l/mu_g = 50 as in thesis-ch4.yaml (Table 4.1).
# This file is the whole study (with the schema defaults; config.yaml is not read).
# Run: .venv/bin/snakemake --cores 2 --profile workflow/profiles/local --config study=workflow/studies/thesis-figs.yaml
study:
  name: thesis-figs
  results: results/thesis-figs

analysis:
  enabled: false

dns:
  enabled: true
  defaults: {R1: 1.0, R2: 1.0, Re: 1.0, rho_ratio: 100.0, mu_ratio: 50.0, initial_shape: cylinder,
             mesh_type: bodyfitted, mesh_grading: graded, dx_over_h: 0.25, t_end: 100.0, dt: 1.0e-2,
             neck_cells: 4, neck_film: 0.3}   # neck refinement: 4 wall cells across 0.3 h_i (docs/physics.md §2.1)
  cases:
    - {name: fig4_10, h1: 0.07, h2: 0.10, S: 0.0}     # thesis phi_m1 0.49, phi_m2 0.38
    - {name: fig4_11, h1: 0.09, h2: 0.10, S: 0.0}     # thesis 0.45 / 0.43
    - {name: fig4_13, h1: 0.09, h2: 0.10, S: 0.045}   # thesis 0.42 / 0.39
  verification: {dx_over_h: []}   # no single-sphere check here
  run:
    wall_alpha_dry: 0.05     # stop on film rupture (as the default study)
    wall_limit: 2.0e+4       # s per job (all re-check levels of a case together)

closures:
  enabled: true
  kind: mono
  t_start: 1.0               # end of stage I (sec. 4.2.4)
  t_end: 100.0               # the thesis's window (sec. 4.4.3)
  min_points: 10
  ic_window: 0.5             # initial state from a line over 1 <= t+ <= 1.5 (coarse grid: neck jumps)
  a: {mode: fixed, value: 0.025, compare_free: true}   # the thesis's filling rate (sec. 4.4.1), and a free beside it
  bootstrap: {n: 50, block: 20}    # block-bootstrap intervals beside the Jacobian ones
  collapse:                  # three cases (h0+ 0.085/0.095) cannot fix an exponent: the thesis's n,
    stage1: {n: published, powers: [0, 1]}            # so the constants compare (K_V1 = 10.5 - 8 s, 4.15)
    stage1_geometric: {n: published, powers: [0, 1]}  # K_V2 = 2.2 + 0.7 s (4.17)
    phi_m: {n: published, powers: [0, 1]}             # phi_m = c h0+ (1 + k s) (4.19-4.22)

dem:
  enabled: false
