# wetbridge default study: a small demo of every stage (measured: 9 min 08 s for `make demo` in a fresh clone on the
# 2-core machine, packages installed; most of it the regime demo's 11 CFD-DEM runs, see the cfddem section).
# Used only when no study file is given. A study file (`--config study=FILE` or `--configfile FILE`,
# e.g. a copy of this file or of workflow/studies/*.yaml) is the whole study with the schema
# defaults: nothing of this file is merged into it. `.venv/bin/snakemake -n` shows what would run.
# Every key is checked against workflow/schemas/ before any job starts.
study:
  name: demo
  results: results            # output folder (git-ignored)

# Analysis (no solver): time scales (Tables 4.2/4.3/5.3), geometric bridge volumes
# (Figs. 4.5-4.7, 5.3-5.4), rupture work (Fig. 6.4), collisions (Figs. 4.26-4.27, 6.1-6.3),
# Mikami fit against the Young-Laplace solver.
analysis:
  enabled: true
  products: [timescales, geometry, rupture_work, collisions, capillary_check]
  geometry:
    h0_plus_max: 0.1          # largest film height of Figs. 4.5/4.7/5.3 and the Fig. 5.4a map
    n_points: 60              # points per curve
    h0_plus_fixed: 0.08       # film height of Fig. 4.6 (separation sweep)
    R_r: [0.5, 0.65, 0.8, 1.0]           # size ratios of Fig. 5.3
    S_over_h0: [0.0, 0.25, 0.5, 0.75]    # separations S+/h0+ of Fig. 4.7
    poly_S_over_h0: [0.0, 0.5]           # separations S+/h0+ of Fig. 5.3
    poly_h0_plus: [0.01, 0.02, 0.04]     # film heights of Fig. 5.4b/c
    tiny_S_over_h0: 0.75      # separation of Fig. 5.4c (R_r 0.02-0.05)
    n_map: 30                 # grid per axis of the Fig. 5.4a validity map
  rupture_work:
    h0_plus_min: 0.002
    h0_plus_max: 0.1
    n_points: 25
    Bo: 200.0
    BoCa: 90.0
  collisions:
    h0_plus: [0.01, 0.1]      # the two panels of Figs. 6.1-6.2
    Bo: 200.0                 # Table 6.2 pair: sigma = Bo d_p^2 rho_p g/6
    BoCa: 90.0                # mu_l = BoCa d_p^2 rho_p g/(6 v_t), Ca = BoCa/Bo = 0.45
    models: [A, B, C, C_inf]  # C_inf = long-time limit of model C (6.17)
    restitution: 0.9          # dry rebound at contact (Table 6.2)
    inertia: reduced          # gap D driven with the reduced mass m/2 (single: the thesis's m)
    approach_liquids: [water, glycerine]   # Figs. 4.26-4.27 (Table 4.4 properties)
    approach_d_p_m: 1.0e-5    # d_p = 10 um, rho_p = 2000, V_b+ = 0.1 as in Fig. 4.26
    approach_rho_p: 2000.0
    approach_Vb_plus: 0.1
    approach_S_contact_plus: 1.0e-3   # "contact" with lubrication, which diverges as 1/S
  capillary_check:
    V_plus_min: 1.0e-4
    V_plus_max: 1.0e-1
    n_V: 7
    n_D: 12
    contact_angle_deg: 0.0

# DNS (docs/physics.md §2-§3): interFoam bridge filling between two coated spheres, one chain of jobs per
# case (render -> mesh -> initialise -> run -> extract); failed cases go to results/dns/failures.csv
# (written once every case has a result: an interrupted one is resumed by the same command first).
# Lengths over R2 (S is HALF the gap), times in t+. Demo: three coarse body-fitted cases (dx/h = 0.33), 1 min 45 s on 2 cores.
dns:
  enabled: true
  defaults:
    R1: 1.0
    R2: 1.0
    Re: 1.0                   # rho_l = Re / R_eff with sigma = mu_l = R2 = 1 (a row with si: {sigma, mu_l, rho_l, R2} derives Re and runs the same dimensionless case)
    rho_ratio: 100.0          # rho_l / rho_g
    mu_ratio: 50.0            # mu_l / mu_g
    dx_over_h: 0.33           # cell size over the thinner film (thesis 0.05-0.33)
    dt: 5.0e-3                # fixed dt+ as Table 4.1
    t_end: 3.0
    mesh_type: bodyfitted     # curved blocks, patched interFoam (README); cartesian: stair-stepped spheres (stock interFoam)
    mesh_grading: graded      # dx at the films and bridge, coarser outward; uniform: dx over the whole domain (thesis)
    neck_cells: 0             # neck refinement: the thinnest film expected at the end of the window (neck_film h_i,
                              #   default 0.3) is this many wall cells thick; 0: off (docs/physics.md §2.1)
  cases:                      # a table: each row overrides the defaults
    - {name: mono_S0.01_sym, h1: 0.1, h2: 0.1, S: 0.01, symmetric: true}   # mirror-symmetric half mesh
    - {name: mono_h0.07-0.1_S0, h1: 0.07, h2: 0.1, S: 0.0}                 # Fig. 4.10 scene
    - {name: poly_Rr0.65, R1: 0.65, h1: 0.06, h2: 0.06, S: 0.018, t_end: 2.0}  # Fig. 5.8a scene
  sweeps: []                  # grids, e.g. {name: grid, S: [0.0, 0.02], h1: [0.07, 0.1], h2: 0.1}
  resolution:                 # from: a convergence study's recommended.json -> its setting (the cheapest within
    from: null                #   its tolerance) replaces dx_over_h and dt above; the 2026-12-18 study's (dx/h1 1/4,
                              #   dt+ 4e-2) is within 2% only against assumed-order values (its status says so)
  verification:               # single coated sphere: film pressure vs 2 sigma/(R+h), spurious currents
    dx_over_h: [0.33, 0.2]    # (thesis: -4.6% vs 2 sigma/R at dx/h 0.10, where the exact value is -9.1%)
    t_end: 0.5
  run:
    wall_alpha_dry: 0.05      # stop on film rupture: a dry sphere wall cell, or (every check_every s)
    check_every: 5.0          #   a neck thinner than half a cell in wetbridge.dns.extract
    growth_tol: 0.0           # stop when |dV_b+/dt+| < growth_tol over growth_window (0: off)
    growth_window: 5.0
    wall_limit: 900           # wall s per job: then stopped with its fields written, the job fails and
                              #   the same command continues it (an interruption, not a result)
    restart_every: 300        # CPU s of interFoam between restart fields (0: none; the last two kept)
    recheck: {levels: 2, factor: 2.0, tol: 0.1}  # a ruptured case runs again with wall cells 2x finer (refine<k>):
                              #   numerical if that run gets past, physical if it ruptures within 10% of the time
    # cpu_budget: 0           # CPU s per case over all its runs; beyond: recorded as failed (0: none)

# Closures (thesis 4.4, 5.4): the filling model (4.6-4.7) fitted to each DNS case for t+ >= 1
# (phi_m1, phi_m2; the stage-I volume V_b0+ = V_b+(t+ = 1)), then the closures across the cases
# (K_V1, K_V2, phi_m, dphi_m; exponents searched) -> results/closures/closures.yaml (read by DEM
# models B and C), comparison.csv (fitted vs published), Figs. 4.8-4.17 / 5.6-5.11.
# With the demo's few short cases, what the data cannot identify is fixed at the published
# values and flagged in closures.yaml (fit.status).
closures:
  enabled: true               # needs DNS cases (dns section, or closures.cases with existing results)
  kind: mono                  # mono (chapter 4, R1 = R2) or poly (chapter 5, R1 < R2)
  t_start: 1.0                # end of stage I (sec. 4.2.4)
  t_end: 100.0                # fit up to this t+ (the model holds for t+ < 100, sec. 4.4.3)
  min_points: 10              # fewest samples after t_start (fewer: the case is skipped)
  ic_window: 0.5              # initial state from a line over 1 <= t+ <= 1.5 (coarse demo grid: neck jumps)
  a: {mode: fixed}            # filling rate: fixed (published 0.025 mono / 0.01 poly), free or shared
  bootstrap: {n: 0}           # block-bootstrap replicates per fit (0: Jacobian intervals only)

# DEM: LIGGGHTS 3.8 with fix wet/bridge (models A, B, C of ch. 6; build/ by `make install`).
# Binary wet collisions of the Table 6.2 pair (Figs. 6.1-6.2; D(0) = D_rup, approach at u_t),
# compared with the Python solution of 6.20-6.21; a small wet bed with VTK snapshots.
# About 15 s in total.
dem:
  enabled: true
  binary:
    models: [A, B, C]
    h0_plus: 0.1              # thick film of Fig. 6.1a
    Bo: 200.0
    BoCa: 90.0
    contact_angle_deg: 0.0    # [deg], 0 <= value < 90: rupture distance (6.13) and capillary force (6.14)
    steps_per_crossing: 3000  # time step = D_rup/(u_t * this)
    closure: published        # or fitted (results/closures/closures.yaml), poly, a path
  bed:
    enabled: true
    model: C
    n_side: 10                # 1000 particles on a cubic lattice, periodic box
    h0_plus: 0.05
    Bo: 1.0
    BoCa: 1.0
    contact_angle_deg: 0.0    # [deg], 0 <= value < 90 (as in binary)
    v_rms: 0.5                # m/s, initial random velocities
    steps: 5000               # dt = 1e-6 s (Table 6.2)
    vtk_every: 1000           # results/dem/bed/case/post/bed_*.vtk
    # restart_every: 0        # steps between restart files (0: steps/20); a killed run resumes from the last one

# CFD-DEM (thesis ch. 6, Tables 6.1-6.2): a wet fluidized bed in a fully periodic box, LIGGGHTS with
# fix wet/bridge and the gas phase fix wetbridge/gas (Beetstra drag, mean pressure gradient balancing
# the weight). Keys left out take the Table 6.2 values (workflow/schemas/cfddem.schema.yaml); times in
# t_ref = v_t/g = 0.051 s. results/cfddem/<run>/: slip.csv, liquid.csv, snapshot.png, slip.png,
# agglomerates.csv/png, summary.json, case/post/*.vtk. A run ends when the stop rule (steady) finds the
# 95% interval of the steady slip narrow enough, or at t_end. The regime rule collects the runs into
# results/regime/ (regime_map.csv/png, slip_vs_Bo/BoCa.png, liquid_partition.png, impacts.csv).
# Demo: a coarse map, Bo {10, 100} x BoCa {1, 100} x models {A, C} in a small box (10 x 40 x 10 d_p,
# 382 particles, dt_p 5e-6 s), a wet-spot pair (retention) and a dry sedimenting suspension with its
# impact log (App. C). Measured 2026-12-17 in `make demo` on an idle 2-core machine: 12-64 s CPU per
# run. In this 10 d_p wide box every wet
# run's largest agglomerate spans the periodic box (every cell: false fluidization), and no run is
# stopped by tolerance (slip correlation time 0.7-1.1 t_ref: the 20 batches stay shorter than 2 tau).
cfddem:
  enabled: true
  regime_map: true            # results/regime/ (workflow/rules/regime.smk)
  cost_per_particle_step: 5.0e-7   # CPU s (measured on the demo beds; sets the SLURM runtime)
  defaults:
    box: [10, 40, 10]         # in d_p (Table 6.2: 55 x 221 x 55 d_p = 8 x 32 x 8 mm)
    box_unit: d_p
    cells: [2, 8, 2]          # 5 d_p per cell (Table 6.2: 3.1 d_p)
    dt_p: 5.0e-6              # 16 steps per contact (Table 6.2: 1e-6 s)
    h0_plus: 0.036
    v_rms: 0.05
    t_end: 30.0               # t_ref; the stop rule may end a run sooner
    sample_every: 0.1         # slip series: the correlation time of the slip is ~0.6 t_ref
    vtk_every: 2.0            # output interval: VTK, agglomerates, a stop-rule check
    restart_every: 2.0
    steady: {stop: true, tol: 0.05, relative: true, min_time: 5.0, min_batch_tau: 2.0}   # demo: batches of
                              # >= 2 autocorrelation times (default 10: ~130 t_ref at this correlation time)
  runs:
    - {name: demo_sediment_dry, model: dry, impacts: true, box: [16, 64, 16], cells: [4, 16, 4], t_end: 6.0,
       steady: {stop: false}}                 # App. C: impact speeds at contact onset, dry suspension
    - {name: demo_spot_A, model: A, Bo: 100.0, BoCa: 1.0, liquid: wet_spot, wet_fraction: 0.25}   # retention:
    - {name: demo_spot_C, model: C, Bo: 100.0, BoCa: 1.0, liquid: wet_spot, wet_fraction: 0.25}   # a wet spot
  sweeps:                     # the coarse map: 2 x 2 cells, models A and C (demo_Bo10_BoCa1_modelA, ...)
    - {name: demo, model: [A, C], Bo: [10.0, 100.0], BoCa: [1.0, 100.0]}

# Virtual sandbox (thesis ch. 7, docs/physics.md §12; keys: workflow/schemas/sandbox.schema.yaml): a scanned
# sand surface -> closed surface results/sandbox/<name>/surface/surface.stl (surface: settings of
# wetbridge.sandbox.surface.build_surface; the demo's synthetic 40 x 30 mm landscape, 4 mm relief) ->
# LIGGGHTS pours 1200 glass beads (1.8/2.2 mm) onto it and settles them (KE per particle < ke_threshold x
# m g d, checked every check_every s) -> a film on the top layers of a spot over the lake -> spreading
# through fix wet/bridge (model C) bridges while the surface vibrates (0.5 mm, 29 Hz: 1.6 g).
# Outputs: summary.json, bed.json, front.csv, saturation.png, front.png, particles.pvd. The LIGGGHTS cost
# grows with the mesh's triangles (every particle checks the triangles near it, and the vibrating mesh
# moves them all each step): 15k triangles cost 5x the CPU of 2k, hence max_triangles 2000.
# Measured 2026-12-17 in `make demo` (fresh clone): surface 2 s, LIGGGHTS 28 s wall (CPU 6.1 s settling,
# 11.7 s spreading); settled at t = 0.24 s, bed top 7.96 mm vs 6.5-8.3 mm for phi 0.64-0.50, liquid
# error 1.3e-15.
sandbox:
  enabled: true
  name: demo
  surface: {max_triangles: 2000}
  particles:
    count: 1200
    diameters: [0.0018, 0.0022]   # m, two size classes
    fractions: [0.5, 0.5]     # mass fractions
    density: 2500.0
  contact: {k_n: 100.0, restitution: 0.5, friction: 0.5}   # 20 steps per contact: dt ~ 3.6e-5 s
  settle: {ke_threshold: 1.0e-4, check_every: 0.03, t_max: 2.0}
  liquid:
    model: C
    surface_tension: 0.065    # N/m, viscosity 0.1 Pa s (glycerol-water): filling time R mu/sigma ~ 1.5 ms
    viscosity: 0.1
    h0_plus: 0.05
    region: spot              # or rain (the band x <= x0 + rain_share Lx)
    centre: [0.52, 0.27]      # fractions of the footprint: the demo landscape's lake
    radius: 0.006             # m
    depth: 2.0                # the film goes to the particles within 2 mean diameters of the bed top
  spread:
    t_end: 0.3
    output_every: 0.03
    vibration: {amplitude: 0.0005, period: 0.035}
