# dns stage (docs/physics.md §2): scenes of two coated spheres, run with interFoam.
# Each scene = defaults overridden by one row of `cases` (a table) or one point of a `sweeps` grid.
# Lengths over R2 (h, S over R2; R1 <= R2 = 1 by default), times in t+ (t_ref = R_eff mu_l / sigma).
type: object
additionalProperties: false
default: {enabled: false}
$defs:
  scene:
    type: object
    additionalProperties: false
    properties:
      name: {$ref: "#/$defs/name"}
      R1: {type: number, exclusiveMinimum: 0, maximum: 1.0e9}
      R2: {type: number, exclusiveMinimum: 0, maximum: 1.0e9}
      h1: {type: number, exclusiveMinimum: 0, maximum: 0.5, description: "film on particle 1 (less liquid / smaller)"}
      h2: {type: number, exclusiveMinimum: 0, maximum: 0.5}
      S: {type: number, minimum: 0, maximum: 0.5, description: "HALF the surface gap"}
      rho_ratio: {type: number, minimum: 1, maximum: 10000}
      mu_ratio: {type: number, minimum: 1, maximum: 10000}
      Re: {type: number, minimum: 0.001, maximum: 100000, description: "sigma R_eff rho_l / mu_l^2 (derived for an si scene)"}
      initial_shape: {enum: [cylinder, none, large-cylinder, circle]}
      dx_over_h: {type: number, minimum: 0.02, maximum: 0.5, description: "cell size over the thinner film"}
      t_end: {type: number, exclusiveMinimum: 0, maximum: 100000}
      dt: {type: number, exclusiveMinimum: 0, maximum: 1.0, description: "time step in t+ (thesis 5e-3; stability study: stable to 0.1 on body-fitted meshes, accuracy limits it)"}
      symmetric: {type: boolean, description: "mesh the half x >= 0 (R1 = R2, h1 = h2)"}
      single: {type: boolean, description: "verification: one coated sphere"}
      wedge_deg: {type: number, minimum: 0.5, maximum: 10}
      domain: {type: number, minimum: 1.5, maximum: 20}
      far_cell: {type: number, minimum: 0.01, maximum: 1}
      angular_far: {type: number, minimum: 1, maximum: 10}
      flatten: {type: number, minimum: 0, maximum: 1}
      write_interval: {type: number, minimum: 0, maximum: 100000}
      sample_interval: {type: number, exclusiveMinimum: 0, maximum: 10000}
      max_co: {type: number, minimum: 0, maximum: 1}
      dt_start: {type: number, minimum: 0, maximum: 1.0, description: "time step in t+ of the start (t+ < dt_start_until), where the initial shape relaxes; 0: dt from the start (thesis). Measured: most of the time-step error of V_b(t+ >= 5) is made there"}
      dt_start_until: {type: number, exclusiveMinimum: 0, maximum: 100, description: "t+ at which the start ends and dt takes over (a whole number of dt_start steps)"}
      mesh_grading: {enum: [graded, uniform], description: "graded: dx at the films and bridge, coarser outward; uniform: dx over the whole domain (the thesis's meshes)"}
      neck_cells: {type: number, minimum: 0, maximum: 40, description: "neck refinement (bodyfitted): the thinnest film expected at the end of the window (neck_film h_i) is this many wall cells thick; 0: off"}
      neck_film: {type: number, minimum: 0.02, maximum: 1, description: "thinnest film expected at the end of the window over the initial film h_i (sets the wall cell: neck_film h_i / neck_cells)"}
      neck_tol_h: {type: number, minimum: 0, maximum: 0.5, description: "neck tolerance of the extraction over min(h1, h2), one length at every mesh (a grid study's levels share one neck definition); 0: 0.25 cells"}
      mesh_type: {enum: [bodyfitted, cartesian], description: "bodyfitted (config.yaml default): arc blocks, patched interFoam; cartesian: stair-stepped spheres, stock interFoam"}
      si:
        type: object
        description: "SI values (sigma N/m, mu_l Pa s, rho_l kg/m3, R2 m): the scene runs its dimensionless twin with Re = sigma R_eff rho_l / mu_l^2 derived (leave Re out); case.json si_scales convert the results"
        additionalProperties: false
        required: [sigma, mu_l, rho_l, R2]
        properties:
          sigma: {type: number, exclusiveMinimum: 0}
          mu_l: {type: number, exclusiveMinimum: 0}
          rho_l: {type: number, exclusiveMinimum: 0}
          R2: {type: number, exclusiveMinimum: 0}
properties:
  enabled: {type: boolean, default: false}
  defaults: {$ref: "#/$defs/scene", default: {}}
  cases:
    type: array
    default: []
    items: {$ref: "#/$defs/scene"}
  sweeps:
    type: array
    default: []
    items:
      type: object
      description: "a grid: each key a scene key with a list of values (Cartesian product); optional name prefix"
      properties:
        name: {$ref: "#/$defs/name"}
  resolution:
    type: object
    additionalProperties: false
    default: {}
    description: "where the defaults' dx_over_h and dt come from: a recommended.json of the convergence stage (its cheapest setting within its tolerance); rows that set dx_over_h or dt keep theirs"
    properties:
      from: {type: [string, "null"], default: null, description: "path (relative: working directory, then the repository)"}
  verification:
    type: object
    additionalProperties: false
    default: {}
    description: "single coated sphere (film pressure vs Laplace, spurious currents, conservation)"
    properties:
      dx_over_h: {type: array, default: [], items: {type: number, minimum: 0.05, maximum: 0.5}}
      t_end: {type: number, exclusiveMinimum: 0, maximum: 100, default: 0.5}
  run:
    type: object
    additionalProperties: false
    default: {}
    properties:
      wall_alpha_dry: {type: number, minimum: 0.0, maximum: 0.99, default: 0.05}
      check_every: {type: number, minimum: 0.5, maximum: 600, default: 5.0}
      growth_tol: {type: number, minimum: 0, maximum: 1, default: 0.0}
      growth_window: {type: number, exclusiveMinimum: 0, maximum: 1000, default: 5.0}
      wall_limit: {type: number, exclusiveMinimum: 0, maximum: 1.0e6, default: 1800, description: "wall seconds per job: the run stops with its fields written and the job fails (an interruption, not a result); the same command continues it for another wall_limit"}
      poll: {type: number, minimum: 0.1, maximum: 60, default: 1.0}
      cpu_budget: {type: number, minimum: 0, maximum: 1.0e7, default: 0, description: "interFoam CPU seconds per case over all its runs (0: none); beyond: recorded as failed (a result, unlike wall_limit)"}
      progress_every: {type: number, minimum: 1, maximum: 3600, default: 60, description: "seconds between progress lines in the run's log"}
      recheck:
        type: object
        additionalProperties: false
        default: {}
        description: "numerical against physical film rupture (docs/physics.md §2.1): a run that ruptures runs again from t+ 0 with wall cells `factor` times finer, up to `levels` times, in <case>/refine<k>; physical when a level ruptures within `tol` (relative) of the coarser one's time, numerical when it runs past it"
        properties:
          levels: {type: integer, minimum: 0, maximum: 4, default: 2}
          factor: {type: number, minimum: 1.2, maximum: 4, default: 2.0}
          tol: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.1}
      restart_every: {type: number, minimum: 0, maximum: 1.0e6, default: 300, description: "CPU seconds of interFoam between restart points (its fields written, the last two kept; 0: none): a killed run resumes from the last one"}
