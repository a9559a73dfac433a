# Sensitivity studies of sec. 4.4.3-4.4.5 on the thin-film case h1+ = 0.04, h2+ = 0.08, S+ = 0.02:
# grid (Fig. 4.19: dx/h1 0.17 ruptures near t+ = 175, 0.12 does not), Reynolds number 1/100/10^4
# (Figs. 4.20-4.21), density ratio 10/100/1000 (Fig. 4.22), initial bridge shape cylinder / none /
# cylinder +20% radius / circular arc (Figs. 4.23-4.24). Each case is fitted on its own
# (a free): compare phi_m1, phi_m2, a, V_b0+ in results/sensitivity/closures/case_fits.csv.
# The sweep-level closures are not identifiable from one geometry; closures.yaml says so.
# This file is the whole study (with the schema defaults; config.yaml is not read).
# Run: .venv/bin/snakemake --cores 2 --profile workflow/profiles/local --config study=workflow/studies/sensitivity.yaml
study:
  name: sensitivity
  results: results/sensitivity

analysis:
  enabled: false

dns:
  enabled: true
  defaults: {R1: 1.0, R2: 1.0, h1: 0.04, h2: 0.08, S: 0.02, Re: 1.0, rho_ratio: 100.0, mu_ratio: 50.0,
             initial_shape: cylinder, mesh_type: bodyfitted, mesh_grading: graded, dx_over_h: 0.12,
             t_end: 200.0, dt: 0.005}
  cases: []                    # only the grids below
  verification: {dx_over_h: []}
  run:
    recheck: {levels: 0}   # no rupture re-check: the grid sensitivity records each resolution's own rupture (Fig. 4.19)
    wall_alpha_dry: 0.05       # stop on film rupture (Fig. 4.19: dx/h1 0.17 ruptures near t+ 175)
    growth_tol: 0.0            # every case runs to t+ 200 or rupture
    wall_limit: 1.728e+5       # s per run (two days): t+ 200 at dx = 0.0048
  sweeps:
    - {name: grid, dx_over_h: [0.17, 0.12]}                                   # Fig. 4.19
    - {name: re, Re: [1.0, 100.0, 10000.0]}                                  # Figs. 4.20-4.21
    - {name: rho, rho_ratio: [10.0, 100.0, 1000.0]}                          # Fig. 4.22
    - {name: shape, initial_shape: [cylinder, none, large-cylinder, circle]}  # Figs. 4.23-4.24

closures:
  enabled: true
  kind: mono
  t_end: 200.0                 # up to rupture (data after rupture are discarded)
  a: {mode: free}              # per case: the sensitivity of a as well as of phi_m1, phi_m2
  bootstrap: {n: 100, block: 20}

dem:
  enabled: false
