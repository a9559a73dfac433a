# Chapter 5 study (Wu, Radl & Khinast, Powder Technol. 309 (2017) 95): bridge filling between
# unequal spheres, R_r = R1/R2 0.45-0.95, equal films h1 = h2 = h0 (over R2) 0.04-0.1, half gaps
# S+/h0+ 0-0.5; closures 5.10-5.23 with the exponents m (on R_r) and n (on h0+) searched
# (Figs. 5.6-5.11). Volumes over R_eff^3, t_ref with R_eff (5.1-5.2). Heavy: 29 interFoam runs to
# t+ = 100 at dx/h = 0.1 (sec. 5.4.2). This file is the whole study (with the schema defaults;
# config.yaml is not read).
# Run: .venv/bin/snakemake --cores 2 --profile workflow/profiles/local --config study=workflow/studies/thesis-ch5.yaml
study:
  name: thesis-ch5
  results: results/thesis-ch5

analysis:
  enabled: false

dns:
  enabled: true
  defaults: {R2: 1.0, Re: 1.0, rho_ratio: 100.0, mu_ratio: 50.0, initial_shape: cylinder,
             mesh_type: bodyfitted, mesh_grading: graded, dx_over_h: 0.1, t_end: 100.0, dt: 0.005}
  verification: {dx_over_h: []}
  run:
    wall_alpha_dry: 0.05       # stop on film rupture
    growth_tol: 0.0            # every case runs to t+ 100
    wall_limit: 1.728e+5       # s per run (two days): dx = 0.004 at h0+ 0.04
  cases:
    # the fitted cases of Fig. 5.8
    - {name: fig5_8a, R1: 0.65, h1: 0.06, h2: 0.06, S: 0.018}
    - {name: fig5_8b, R1: 0.85, h1: 0.04, h2: 0.04, S: 0.012}
  sweeps:
    # S+/h0+ = 0, 0.3, 0.5 at each film height, three size ratios
    - {name: h04, R1: [0.45, 0.7, 0.95], h1: 0.04, h2: 0.04, S: [0.0, 0.012, 0.02]}
    - {name: h06, R1: [0.45, 0.7, 0.95], h1: 0.06, h2: 0.06, S: [0.0, 0.018, 0.03]}
    - {name: h10, R1: [0.45, 0.7, 0.95], h1: 0.10, h2: 0.10, S: [0.0, 0.03, 0.05]}

closures:
  enabled: true
  kind: poly
  t_start: 1.0
  t_end: 100.0                 # data to t+ = 100 (sec. 5.4.2)
  a: {mode: shared}            # joint fit; published 0.01
  bootstrap: {n: 100, block: 20}   # joint fit: ~3 s per replicate for ~30 cases
  collapse:
    stage1: {m: search, n: search, powers: [0, 1]}            # 5.10-5.12: published m -1.25, n 2.15
    stage1_geometric: {m: search, n: search, powers: [0, 2]}  # 5.14-5.16: published m 0.4, n 0.2
    phi_m1: {m: search, n: search, powers: [0, 1]}            # 5.18-5.20: published m -2, n 2
    phi_m2: {m: search, n: search, powers: [0, 1]}            # 5.21-5.23: published m 0.62, n 2

dem:
  enabled: false
