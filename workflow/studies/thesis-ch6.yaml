# Chapter 6 study (wet fluidized bed, thesis ch. 6, Tables 6.1-6.2): CFD-DEM of a fully periodic
# 8 x 32 x 8 mm box (18 x 72 x 18 gas cells) with 64150 particles (d_p 145 um, phi_p 0.05), linear
# spring-dashpot contacts (k_n 2.05 N/m, e 0.9, mu 0.5), gas rho_g 2.28, mu_g 2.5e-5, v_t 0.5 m/s,
# dt_p 1e-6 s, dt_g 1e-5 s, 100 t_ref (t_ref = v_t/g = 0.051 s): 5.1e6 DEM steps per run.
# One run per bridge model (A, B, C) and a dry reference at one point of the thesis's range; the
# regime map's (Bo, BoCa, h0+) sweep is added as `sweeps` (results/thesis-ch6/cfddem/<run>/).
# Heavy. Cost, measured on a short run of model C at this scale (1020 steps, 2026-12-17, one core,
# the bed still without contacts; fix wetbridge/gas of 2930501): 8.6 s CPU including the set-up, of
# which gas 0.9 s and coupling 1.4 s (pure DEM alone: 5.5 s) -> <= 8.4 ms per step -> ~12 h CPU per
# 100 t_ref run on one core, more once bridges and clusters form (the demo bed of config.yaml, model
# C: 0.31 ms per step over its first 0.5 t_ref, 0.84 ms per step near 2 t_ref, with > 2.6 bridges
# per particle). nprocs > 1 runs each on that many MPI ranks.
# Run: snakemake --cores 2 --configfile workflow/studies/thesis-ch6.yaml
study:
  name: thesis-ch6
  results: results/thesis-ch6

analysis: {enabled: false}
dns: {enabled: false}
closures: {enabled: false}
dem: {enabled: false}

cfddem:
  enabled: true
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
    vtk_every: 10.0
    restart_every: 1.0         # t_ref between restart files (~8 min of CPU at this scale)
    h0_plus: 0.036
    Bo: 10.0
    BoCa: 10.0
    liquid: uniform
    seed: 1
    nprocs: 1
  runs:
    - {name: ch6_A_Bo10_BoCa10, model: A}
    - {name: ch6_B_Bo10_BoCa10, model: B}
    - {name: ch6_C_Bo10_BoCa10, model: C}
    - {name: ch6_dry, model: dry}
  sweeps: []                  # the regime map (Bo 0.1-100, BoCa 0.1-1e4, h0+ 0.0037-0.1): added by the regime study
