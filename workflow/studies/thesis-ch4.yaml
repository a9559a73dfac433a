# Chapter 4 study (Wu, Radl & Khinast, AIChE J. 62 (2016) 1877): monodisperse bridge filling
# over film heights h+ 0.04-0.1 with h1 != h2 and half gaps S+ 0-0.045 (S+/h0+ < 0.7), fitted
# to the filling model (4.6-4.7) and collapsed into the closures 4.14-4.22 (Figs. 4.8-4.17).
# Heavy: 28 interFoam runs to t+ = 100 at dx/h1 = 0.12 (the resolution that avoids spurious
# film rupture, sec. 4.4.3), ~4-9 h of one core each (convergence study: ~160 CPU s per t+ at dx/h1 0.12
# and dt+ 5e-3 for h1+ 0.07; thinner films have more cells). This file is the whole study (with the
# schema defaults; config.yaml is not read).
# Run: .venv/bin/snakemake --cores 2 --profile workflow/profiles/local --config study=workflow/studies/thesis-ch4.yaml
study:
  name: thesis-ch4
  results: results/thesis-ch4

analysis:
  enabled: false

dns:
  enabled: true
  defaults: {R1: 1.0, R2: 1.0, Re: 1.0, rho_ratio: 100.0, mu_ratio: 50.0, initial_shape: cylinder,
             mesh_type: bodyfitted, mesh_grading: graded, dx_over_h: 0.12, t_end: 100.0, dt: 0.005}
  verification: {dx_over_h: []}
  run:
    wall_alpha_dry: 0.05       # stop on film rupture
    growth_tol: 0.0            # every case runs to t+ 100
    wall_limit: 8.64e+4        # s per run (one day): the longest cases need ~9 h of one core
  cases:
    # the fitted cases shown in Figs. 4.10, 4.11, 4.13, 4.14 (h1/h2 of 4.14 chosen for its h0+) and 4.19
    - {name: fig4_10, h1: 0.07, h2: 0.10, S: 0.0}
    - {name: fig4_11, h1: 0.09, h2: 0.10, S: 0.0}
    - {name: fig4_13, h1: 0.09, h2: 0.10, S: 0.045}
    - {name: fig4_14a, h1: 0.055, h2: 0.075, S: 0.045}
    - {name: fig4_14b, h1: 0.07, h2: 0.09, S: 0.025}
    - {name: fig4_14c, h1: 0.09, h2: 0.10, S: 0.035}
    - {name: fig4_19, h1: 0.04, h2: 0.08, S: 0.02}
  sweeps:
    # equal films: the h0+ dependence at three separations each (Figs. 4.8, 4.9, 4.15, 4.17)
    - {name: eq05, h1: 0.05, h2: 0.05, S: [0.0, 0.015, 0.03], symmetric: true}
    - {name: eq07, h1: 0.07, h2: 0.07, S: [0.0, 0.02, 0.04], symmetric: true}
    - {name: eq09, h1: 0.09, h2: 0.09, S: [0.0, 0.025, 0.045], symmetric: true}
    # unequal films, dh+ = 0.02-0.06 at S+ = 0-0.045 (Fig. 4.16)
    - {name: uneq, h1: [0.04, 0.06, 0.08], h2: 0.10, S: [0.0, 0.015, 0.03, 0.045]}

closures:
  enabled: true
  kind: mono
  t_start: 1.0                 # end of stage I (sec. 4.2.4)
  t_end: 100.0                 # the model is fitted for t+ < 100 (sec. 4.4.3)
  a: {mode: shared}            # one filling rate for the sweep (joint fit); published 0.025
  bootstrap: {n: 100, block: 20}   # joint fit: ~3 s per replicate for ~30 cases
  collapse:
    stage1: {n: search, powers: [0, 1]}            # K_V1 (4.14-4.15), published n = 1.5
    stage1_geometric: {n: search, powers: [0, 1]}  # K_V2 (4.16-4.17), published n = 0.2
    phi_m: {n: search, powers: [0, 1]}             # phi_m = c h0^n (1 + k s) (4.19-4.22), published n = 1

dem:
  enabled: false
