# cfddem stage (thesis ch. 6, Tables 6.1-6.2): wet fluidized beds in a fully periodic box, LIGGGHTS with
# fix wet/bridge and the gas phase fix wetbridge/gas. Stage module: wetbridge.cfddem (check_config:
# finite numbers, run names, particle count, cell size, contact time against dt_p, closure files).
# A run = `defaults` overridden by one row of `runs` or one point of a `sweeps` grid. A key left out
# everywhere takes the Table 6.2 value of wetbridge.cfddem.scene.Run (given in each description).
type: object
additionalProperties: false
default: {enabled: false}
$defs:
  cfddem_run:
    type: object
    additionalProperties: false
    properties:
      name: {$ref: "#/$defs/name", description: "run folder results/cfddem/<name> (the project's name pattern of wetbridge.config)"}
      model: {enum: [A, B, C, dry], description: "bridge model A (6.5), B (6.10), C (6.11) or dry particles; C"}
      Bo: {type: number, exclusiveMinimum: 0.0, maximum: 10000.0, description: "6 sigma/(d_p^2 rho_p g), thesis 0.1-100; 10"}
      BoCa: {type: number, exclusiveMinimum: 0.0, maximum: 100000.0, description: "6 mu_l v_t/(d_p^2 rho_p g), thesis 0.1-1e4; 10"}
      h0_plus: {type: number, exclusiveMinimum: 0.0, maximum: 0.2, description: "initial film h0/R of a wet particle (thesis 0.0037, 0.0154, 0.036, 0.1); 0.036"}
      closure: {type: string, description: "models B, C: published | poly | fitted (results/closures/closures.yaml) | a closures.yaml; published"}
      box:
        type: array
        items: {type: number, exclusiveMinimum: 0.0, maximum: 1.0e5}
        minItems: 3
        maxItems: 3
        description: "box sides x, y, z (gravity along -y) in box_unit; [0.008, 0.032, 0.008] m"
      box_unit: {enum: [m, d_p], description: "unit of box; m"}
      cells:
        type: array
        items: {type: integer, minimum: 1, maximum: 1000}
        minItems: 3
        maxItems: 3
        description: "gas grid cells per side; [18, 72, 18]"
      phi_p: {type: number, exclusiveMinimum: 0.0, maximum: 0.35, description: "solids fraction (random sequential placement: at most 0.35); 0.05"}
      d_p: {type: number, exclusiveMinimum: 0.0, maximum: 0.01, description: "particle diameter, m; 1.45e-4"}
      rho_p: {type: number, exclusiveMinimum: 0.0, maximum: 20000.0, description: "kg/m3; 1600"}
      k_n: {type: number, exclusiveMinimum: 0.0, maximum: 1.0e7, description: "normal spring stiffness of 6.3, N/m (Table 6.2 prints kg/s^2); 2.05"}
      restitution: {type: number, exclusiveMinimum: 0.0, maximum: 1.0, description: "dry restitution coefficient; sets the normal damping; 0.9"}
      friction: {type: number, minimum: 0.0, maximum: 10.0, description: "Coulomb friction coefficient of 6.4; 0.5"}
      rho_g: {type: number, exclusiveMinimum: 0.0, maximum: 2000.0, description: "gas density, kg/m3; 2.28"}
      mu_g: {type: number, exclusiveMinimum: 0.0, maximum: 1.0, description: "gas viscosity, Pa s; 2.5e-5"}
      v_t: {type: number, exclusiveMinimum: 0.0, maximum: 100.0, description: "terminal settling velocity, m/s: t_ref = v_t/g, sigma and mu_l from Bo, BoCa; 0.5"}
      g: {type: number, exclusiveMinimum: 0.0, maximum: 1000.0, description: "gravity along -y, m/s2; 9.81"}
      dt_p: {type: number, exclusiveMinimum: 0.0, maximum: 1.0e-3, description: "DEM time step, s; 1e-6"}
      couple_every: {type: integer, minimum: 1, maximum: 10000, description: "DEM steps per gas step (dt_g/dt_p); 10"}
      t_end: {type: number, exclusiveMinimum: 0.0, maximum: 100000.0, description: "run length in t_ref = v_t/g (rounded to whole vtk_every intervals); a larger t_end continues a finished run; 100"}
      sample_every: {type: number, exclusiveMinimum: 0.0, maximum: 1000.0, description: "slip-series interval in t_ref; 0.05"}
      vtk_every: {type: number, exclusiveMinimum: 0.0, maximum: 100000.0, description: "particle + gas VTK interval in t_ref (whole sample intervals; the last one is the final state); 10"}
      liquid: {enum: [uniform, wetted_fraction, wet_spot], description: "initial liquid: every particle has the film h0_plus | a random share wet_fraction has it | the wet_fraction share nearest the box centre has it; uniform"}
      wet_fraction: {type: number, exclusiveMinimum: 0.0, maximum: 1.0, description: "share of wet particles for wetted_fraction / wet_spot; 1"}
      seed: {type: integer, minimum: 0, maximum: 4294967295, description: "placement, velocities, wet share; 1"}
      v_rms: {type: number, minimum: 0.0, maximum: 100.0, description: "initial random particle velocity (rms, m/s), zero mean; 0"}
      gas: {type: boolean, description: "false: pure DEM under gravity (no gas phase); true"}
      nprocs: {type: integer, minimum: 1, maximum: 1024, description: "MPI ranks (1: in-process serial LIGGGHTS); 1"}
      max_bridges: {type: integer, minimum: 1, maximum: 64, description: "bridges per particle that fix wet/bridge holds; 12"}
      restart_every: {type: number, exclusiveMinimum: 0.0, maximum: 100000.0, description: "t_ref between restart files (a killed run resumes from the last one); 1"}
      impacts: {type: boolean, description: "log every contact onset with fix wetbridge/impacts -> impacts.json, impacts.png (App. C); false"}
      steady:
        type: object
        additionalProperties: false
        description: "stop rule (wetbridge.regime.steady.StopRule on the slip series, checked after every vtk_every interval): the run ends when the 95% interval of the steady mean is narrow enough, or at t_end; a row's steady keys override the defaults' one by one"
        properties:
          stop: {default: true, type: boolean, description: "false: always run to t_end; true"}
          tol: {default: 0.05, type: number, exclusiveMinimum: 0.0, maximum: 10.0, description: "half-width of the 95% interval: a fraction of |mean| (relative) or in units of v_t; 0.05"}
          relative: {default: true, type: boolean, description: "tol relative to |mean| (true) or absolute in v_t (false); true"}
          min_time: {default: 0.0, type: number, minimum: 0.0, maximum: 100000.0, description: "no stop by tolerance before this t/t_ref; 0"}
          min_batch_tau: {default: 10.0, type: number, minimum: 1.0, maximum: 1000.0, description: "each of the 20 batches at least this many integrated autocorrelation times of the slip series long (below 10 the 95% interval at the stop covers the mean less often: AR(1) tests in wetbridge.regime.steady); 10"}
properties:
  enabled: {type: boolean, default: false}
  regime_map: {type: boolean, default: true, description: "the regime rule (workflow/rules/regime.smk) collects the runs into results/<study>/regime/"}
  cost_per_particle_step: {type: number, exclusiveMinimum: 0.0, maximum: 1.0e-3, default: 5.0e-7, description: "CPU s per particle and DEM step (gas and bridges included), measured (study header): sets each run's SLURM runtime = N x steps to t_end x this / nprocs, x 1.5 margin"}
  defaults: {$ref: "#/$defs/cfddem_run", default: {}}
  runs:
    type: array
    default: []
    items: {$ref: "#/$defs/cfddem_run"}
  sweeps:
    type: array
    default: []
    items:
      type: object
      description: "a grid: each key a run key with a list of values (Cartesian product; box and cells as lists of lists); optional name prefix"
