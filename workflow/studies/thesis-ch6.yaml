# HEADER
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
  cost_per_particle_step: 5.0e-7   # CPU s, measured (header): SLURM runtime of each run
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
