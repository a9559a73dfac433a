# Chapter 6 study (wet fluidized bed, thesis ch. 6 and the regime map of 6.4, Fig. 6.17, App. C):
# CFD-DEM of a fully periodic 8 x 32 x 8 mm box (18 x 72 x 18 gas cells) with 64150 particles (d_p
# 145 um, phi_p 0.05), linear spring-dashpot contacts (k_n 2.05 N/m, e 0.9, mu 0.5), gas rho_g 2.28,
# mu_g 2.5e-5, v_t 0.5 m/s, dt_p 1e-6 s, dt_g 1e-5 s, up to 100 t_ref (t_ref = v_t/g = 0.051 s):
# 5.1e6 DEM steps per run. Complete on its own (every section given; no key taken from config.yaml).
# Runs (315): the map sweep Bo {1, 10, 50, 100, 150, 220} x BoCa {1, 10, 100, 1000} x h0+ {0.0037,
# 0.0154, 0.036, 0.1} x models {A, B, C} (288), non-uniform initial liquid for the retention verdict
# (24), a dry reference and two freely sedimenting suspensions with impact logs (App. C: dry, wet).
# -> results/thesis-ch6/cfddem/<run>/, results/thesis-ch6/regime/ (regime_map.csv/png at h0+ 0.0037,
# regime_map_h0+<h0>.csv for each h0+, slip_vs_Bo/BoCa.png, slip_vs_Bo_h0.png, liquid_partition_<k>.png,
# impacts.csv, runs.csv, regime.json).
# Each run stops when the 95% half-width of its steady slip is <= 3% of the mean (checked every 2
# t_ref after t = 10 t_ref, batches >= 10 autocorrelation times) or at 100 t_ref.
# Cost, measured 2026-12-17 on one core of a loaded 2-core machine: a 0.1 t_ref run of
# map_Bo10_BoCa10_h0_plus0.036_modelC at this scale (5100 steps, two output intervals, the bed still
# nearly without bridges: 0.003 per particle) took 42.4 s CPU in LIGGGHTS (8.3 ms per step = 1.30e-7
# s per particle-step; gas 4.7 s, coupling 8.0 s) + 9.6 s in Python (placement, two agglomerate
# probes of 64150 particles, outputs); 240 s wall there. In the demo beds of config.yaml the cost
# per step grows up to ~2.7x once bridges and agglomerates form, hence cost_per_particle_step 3.5e-7
# below. The stop rule's typical stop: the slip series of small beds (1565 particles, model C, Bo 50,
# BoCa 10, 3 t_ref; 330 dry particles, 8 t_ref) have an integrated autocorrelation time of ~0.6 t_ref
# (tau 63-64 samples of 0.01 t_ref; the demo map's 382-particle beds: 0.66-0.87 t_ref, 30 t_ref
# each, none stopped), so with batches of >= 10 tau
# the rule needs ~120 t_ref of steady series: at this correlation time a run goes to t_end (100 t_ref)
# and the stop saves nothing; it saves time only where the bed's correlation time is shorter.
# One run: 11.8 h CPU without bridges, ~32 h with (100 t_ref); the study (315 runs x 3.3e11
# particle-steps): 3700-10000 CPU h. SLURM: each run asks for runtime = 1.5 x that estimate / nprocs
# and mem_mb from the particle count (wetbridge.cfddem.resources); nprocs > 1 runs it on MPI ranks.
# Run: snakemake --profile workflow/profiles/slurm --configfile workflow/studies/thesis-ch6.yaml
study:
  name: thesis-ch6
  results: results/thesis-ch6

analysis: {enabled: false}
dns: {enabled: false}
closures: {enabled: false}
dem: {enabled: false}
convergence: {enabled: false}
stability: {enabled: false}

cfddem:
  enabled: true
  regime_map: true            # results/thesis-ch6/regime/ (workflow/rules/regime.smk)
  cost_per_particle_step: 3.5e-7   # CPU s per particle-step with bridges (header): SLURM runtime
  defaults:                   # Table 6.2 (the values of wetbridge.cfddem.scene.Run, stated here in full)
    box: [0.008, 0.032, 0.008]
    box_unit: m
    cells: [18, 72, 18]
    phi_p: 0.05
    d_p: 1.45e-4
    rho_p: 1600.0
    k_n: 2.05                 # N/m (printed as kg/s^2); gamma_n = 3.43e-6 kg/s follows from e = 0.9
    restitution: 0.9
    friction: 0.5
    rho_g: 2.28
    mu_g: 2.5e-5
    v_t: 0.5
    dt_p: 1.0e-6
    couple_every: 10          # dt_g = 1e-5 s
    t_end: 100.0              # t_ref
    sample_every: 0.05
    vtk_every: 2.0            # output interval: VTK, agglomerates and a stop-rule check every 2 t_ref
    restart_every: 1.0        # t_ref between restart files
    steady: {stop: true, tol: 0.03, relative: true, min_time: 10.0}   # 95% half-width <= 3% of the slip
    h0_plus: 0.036
    Bo: 10.0
    BoCa: 10.0
    liquid: uniform
    seed: 1
    nprocs: 1
  runs:
    - {name: ch6_dry, model: dry}                                   # dry reference (Bo = BoCa = 0)
    - {name: ch6_sediment_dry, model: dry, impacts: true}           # App. C: impact statistics of a
    - {name: ch6_sediment_wet, model: C, Bo: 10.0, BoCa: 10.0, impacts: true}   # freely sedimenting suspension
  sweeps:
    # the regime map (Figs. 6.6-6.17): 6 Bo x 4 BoCa x 4 h0+ x 3 models = 288 runs, named
    # map_Bo<Bo>_BoCa<BoCa>_h0_plus<h0>_model<m>. Model C needs sigma > 0 and mu_l > 0 (its time scale
    # R mu_l/sigma, 6.12): Bo = 0 / BoCa = 0 is the dry run above, the smallest wet values are 1.
    - {name: map, model: [A, B, C], Bo: [1.0, 10.0, 50.0, 100.0, 150.0, 220.0], BoCa: [1.0, 10.0, 100.0, 1000.0],
       h0_plus: [0.0037, 0.0154, 0.036, 0.1]}
    # non-uniform initial liquid (retention regime): a quarter of the particles wet, at random or as
    # one wet spot; 3 models x 2 modes x 2 Bo x 2 BoCa = 24 runs
    - {name: ret, model: [A, B, C], liquid: [wetted_fraction, wet_spot], wet_fraction: 0.25, Bo: [10.0, 100.0],
       BoCa: [10.0, 100.0], h0_plus: 0.036}
