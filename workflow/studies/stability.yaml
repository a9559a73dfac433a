# Stability stress study: which DNS settings stay stable, how well liquid is
# conserved, how large max|U| gets, from Re 0.01 to 1e4, density ratio 10 to 1000, dt+ from the
# thesis's 5e-3 (Table 4.1) up to 1, and thin films (h+ = 0.02).
# Coarse meshes (dx/h = 0.33), short runs (t+ = 1), mirror-symmetric half meshes; 96 cases.
# Not a full factorial: the Re x density-ratio map is the dt+ ladder on the body-fitted mesh
# (cheap, 1.7k cells; dt+ 0.3 and 1 at density ratio 1000); the Cartesian stair-step mesh checks
# the map's corners at two dt+; the thin film (29k / 46k cells) runs a short ladder at Re = 1 and
# the stiffest corner.
# This file is the whole study (with the schema defaults; config.yaml is not read).
# Run: .venv/bin/snakemake --cores 1 --profile workflow/profiles/local --config study=workflow/studies/stability.yaml
# Results: results/stability/stability/{summary.csv, map.csv, map.png}; per case results/stability/dns/.
# Measured (one core, machine shared by 4-5 engineers): 96 cases, interFoam CPU (ExecutionTime)
# 621 s in total (the first 88 took 57 min wall). 94 stable, 2 unstable (thin film, Cartesian,
# dt+ = 0.1, Courant 6.9: alpha down to -0.0047), none diverged: every body-fitted map point is
# stable up to the largest dt+ tested (0.1; 1 at density ratio 1000, Courant up to 4.8 at 0.3);
# the time step is limited by accuracy: V_b+ at t+ = 1 is 6-9% below the dt+ = 0.005 value at
# dt+ = 0.1 and 43-44% below at dt+ = 1 for Re <= 100 (10% at Re = 1e4); see Vb_dev_rel.
study:
  name: stability
  results: results/stability

analysis:
  enabled: false

dns:
  enabled: true
  defaults: {R1: 1.0, R2: 1.0, h1: 0.1, h2: 0.1, S: 0.01, Re: 1.0, rho_ratio: 100.0, mu_ratio: 50.0,
             initial_shape: cylinder, dx_over_h: 0.33, t_end: 1.0, dt: 0.005, symmetric: true,
             mesh_type: bodyfitted, mesh_grading: graded}
  cases: []                   # only the grids below
  verification: {dx_over_h: []}
  sweeps:
    # the map: Re x density ratio x dt+ ladder, body-fitted mesh (patched interFoam)
    - {name: map, Re: [0.01, 1.0, 100.0, 1.0e+4], rho_ratio: [10.0, 100.0, 1000.0],
       dt: [0.005, 0.01, 0.02, 0.05, 0.1]}
    # beyond the thesis's range: dt+ 0.3 and 1 (Courant >> 1) at density ratio 1000, every Re
    - {name: map, Re: [0.01, 1.0, 100.0, 1.0e+4], rho_ratio: 1000.0, dt: [0.3, 1.0]}
    # the Cartesian stair-step layout (stock interFoam) at the map's corners
    - {name: cart, mesh_type: cartesian, Re: [0.01, 1.0, 100.0, 1.0e+4], rho_ratio: [10.0, 1000.0],
       dt: [0.005, 0.05]}
    # thin films h+ = 0.02 (dx = 0.0066): Cartesian ladder at Re = 1, the stiffest corner, body-fitted
    - {name: thin, mesh_type: cartesian, h1: 0.02, h2: 0.02, S: 0.005, rho_ratio: [100.0, 1000.0],
       dt: [0.005, 0.02, 0.1]}
    - {name: thinhi, mesh_type: cartesian, h1: 0.02, h2: 0.02, S: 0.005, Re: 1.0e+4, rho_ratio: 1000.0,
       dt: [0.02, 0.1]}
    - {name: thinbf, h1: 0.02, h2: 0.02, S: 0.005, rho_ratio: 1000.0, dt: [0.005, 0.02]}
    # Courant-adaptive stepping (max_co 0.25, dt+ at most 0.1) at the two Re extremes
    - {name: adaptive, Re: [0.01, 1.0e+4], rho_ratio: 1000.0, dt: 0.1, max_co: 0.25}
  run:
    recheck: {levels: 0}   # no rupture re-check: the map records what each setting does, rupture included
    cpu_budget: 900           # CPU s per run; beyond: failed (not a divergence)
    check_every: 5.0
    growth_tol: 0.0

closures:
  enabled: false

dem:
  enabled: false

stability:
  enabled: true
  dns_dirs: [dns]             # folders under results/stability whose work/<case> runs are summarised
  u_stable_max: 1.0           # max|U| (sigma/mu_l) above which a completed run is "unstable"
  liquid_drift_max: 1.0e-3    # relative change of the solver's liquid volume (volIntegrate)
  alpha_tol: 1.0e-3           # alpha.water outside [-tol, 1 + tol] anywhere (solver log): unstable
  reference_dt: 0.005         # the map's marker: stable at this dt+ (the thesis's, Table 4.1)
