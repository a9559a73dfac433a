# The three fitted monodisperse scenes of Figs. 4.10, 4.11 and 4.13 (R = 1), for the closing note
# of the closures issue: fitted phi_m1, phi_m2 and V_b0+ = V_b+(t+ = 1) beside the thesis's values
# (Fig. 4.10: 0.49/0.38; Fig. 4.11: 0.45/0.43; Fig. 4.13: 0.42/0.39; a = 0.025).
# Budget-limited: the thesis ran to t+ = 100 at dx/h1 = 0.10-0.12; this study runs body-fitted
# meshes at dx/h1 = 0.33 (cell size over the thinner film h1) to t+ = 20.
# Measured (2026-12-15, shared 2-core machine): 343/187/229 s interFoam CPU, 18.5 min wall for the
# study; phi_m1/phi_m2 = 0.750/0.609, 0.814/0.699, 0.661/0.594 (R^2 0.81-0.87), V_b0+ 0.274, 0.356,
# 0.229. These are coarse-grid numbers: the convergence study (convergence.yaml, the Fig. 4.10
# scene) shows the fitted phi_m1 falling by 14-16% per refinement level from dx/h1 0.33 to 0.2,
# so they are upper estimates, not converged values. (The Cartesian stair-step mesh gave
# 0.577/0.508, 0.642/0.620, 0.563/0.515 in an earlier run; its film pressure is 9-11% low.)
# Fluid: Re = 1, rho_l/rho_g = 100, mu_l/mu_g = 50, dt+ = 5e-3 as in thesis-ch4.yaml (Table 4.1).
# Run: snakemake --cores 2 --profile workflow/profiles/local --configfile workflow/studies/thesis-figs.yaml
study:
  name: thesis-figs
  results: results/thesis-figs

analysis:
  enabled: false

dns:
  enabled: true
  defaults: {R1: 1.0, R2: 1.0, Re: 1.0, rho_ratio: 100.0, mu_ratio: 50.0, initial_shape: cylinder,
             mesh_type: bodyfitted, dx_over_h: 0.33, t_end: 20.0, dt: 0.005}
  cases:
    - {name: fig4_10, h1: 0.07, h2: 0.10, S: 0.0}     # thesis phi_m1 0.49, phi_m2 0.38
    - {name: fig4_11, h1: 0.09, h2: 0.10, S: 0.0}     # thesis 0.45 / 0.43
    - {name: fig4_13, h1: 0.09, h2: 0.10, S: 0.045}   # thesis 0.42 / 0.39
  verification: {dx_over_h: []}   # no single-sphere check here (config.yaml's would be merged in)
  run:
    wall_alpha_dry: 0.05     # stop on film rupture (as the default study)
    wall_limit: 3600         # s per run: the loaded machine gives ~60 s wall per t+ at this grid

closures:
  enabled: true
  kind: mono
  t_start: 1.0               # end of stage I (sec. 4.2.4)
  t_end: 100.0               # all of the (short) run is fitted
  min_points: 10
  ic_window: 0.5             # initial state from a line over 1 <= t+ <= 1.5 (coarse grid: neck jumps)
  a: {mode: fixed, value: 0.025}   # the thesis's filling rate (sec. 4.4.1)
  bootstrap: {n: 50, block: 20}    # block-bootstrap intervals beside the Jacobian ones
  collapse:                  # three cases (h0+ 0.085/0.095) cannot fix an exponent: the thesis's n,
    stage1: {n: published, powers: [0, 1]}            # so the constants compare (K_V1 = 10.5 - 8 s, 4.15)
    stage1_geometric: {n: published, powers: [0, 1]}  # K_V2 = 2.2 + 0.7 s (4.17)
    phi_m: {n: published, powers: [0, 1]}             # phi_m = c h0+ (1 + k s) (4.19-4.22)

dem:
  enabled: false
