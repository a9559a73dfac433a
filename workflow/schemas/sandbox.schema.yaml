# sandbox stage (thesis ch. 7, docs/physics.md §12): the virtual sandbox. A scanned sand surface
# (wetbridge.sandbox.surface.build_surface, settings `surface`) -> surface.stl -> LIGGGHTS pours
# particles onto it and settles them (kinetic energy per particle below a threshold, checked every
# check_every s; not by t_max: recorded as failed) -> a film on the particles of a wet region ->
# spreading through fix wet/bridge bridges while the surface vibrates. Stage module: wetbridge.sandbox
# (check_config: the name, fractions summing to 1, the size ratio, the surface settings; a wet region
# without particles is recorded as failed after settling).
# Units SI; gravity along -z; the footprint and heights come from the STL.
type: object
additionalProperties: false
default: {enabled: false}
properties:
  enabled: {type: boolean, default: false}
  name: {$ref: "#/$defs/name", default: demo, description: "case folder results/sandbox/<name>"}
  surface:
    type: object
    default: {}
    description: "settings of the scan and surface reconstruction, passed to wetbridge.sandbox.surface.build_surface (which checks them)"
  seed: {type: integer, minimum: 0, maximum: 2000000, default: 1, description: "insertion and template seeds (made primes > 10000 + 1000 seed; the maximum keeps them below LIGGGHTS' int limit 2^31)"}
  g: {type: number, exclusiveMinimum: 0.0, maximum: 1000.0, default: 9.81, description: "gravity along -z, m/s2"}
  nprocs: {type: integer, minimum: 1, maximum: 1024, default: 1, description: "MPI ranks of each LIGGGHTS run"}
  steps_per_contact: {type: number, minimum: 10.0, maximum: 1000.0, default: 20.0, description: "time step = contact time / this"}
  particles:
    type: object
    additionalProperties: false
    default: {}
    properties:
      count: {type: integer, minimum: 10, maximum: 2000000, default: 800, description: "particles poured"}
      diameters: {type: array, items: {type: number, exclusiveMinimum: 0.0, maximum: 0.1}, minItems: 1, maxItems: 10, default: [0.004], description: "m, one per size class"}
      fractions: {type: array, items: {type: number, exclusiveMinimum: 0.0, maximum: 1.0}, minItems: 1, maxItems: 10, default: [1.0], description: "mass fraction of each size class (particledistribution/discrete), summing to 1"}
      density: {type: number, exclusiveMinimum: 0.0, maximum: 20000.0, default: 2500.0, description: "kg/m3"}
  contact:
    type: object
    additionalProperties: false
    default: {}
    properties:
      k_n: {type: number, exclusiveMinimum: 0.0, maximum: 1.0e9, default: 200.0, description: "normal spring stiffness (6.3), N/m; particle-particle and particle-wall"}
      restitution: {type: number, exclusiveMinimum: 0.0, maximum: 1.0, default: 0.5, description: "dry restitution coefficient (sets gamma_n with the reduced mass of two mean particles)"}
      friction: {type: number, minimum: 0.0, maximum: 10.0, default: 0.5, description: "Coulomb friction (6.4)"}
  pour:
    type: object
    additionalProperties: false
    default: {}
    properties:
      fill_fraction: {type: number, exclusiveMinimum: 0.0, maximum: 0.3, default: 0.2, description: "solids fraction of the pour layer above the surface (its height follows; insert/pack places at most ~0.3)"}
      gap: {type: number, minimum: 0.0, maximum: 100.0, default: 1.0, description: "pour layer starts this many largest diameters above the surface's highest point"}
      speed: {type: number, minimum: 0.0, maximum: 100.0, default: 0.1, description: "initial downward speed, m/s"}
  settle:
    type: object
    additionalProperties: false
    default: {}
    properties:
      ke_threshold: {type: number, exclusiveMinimum: 0.0, maximum: 1.0, default: 1.0e-4, description: "settled when the kinetic energy per particle < this x m g d (mean particle), checked every check_every s after the free-fall time of the pour layer"}
      check_every: {type: number, exclusiveMinimum: 0.0, maximum: 100.0, default: 0.05, description: "s between kinetic-energy checks (and restart files, VTK)"}
      t_max: {type: number, exclusiveMinimum: 0.0, maximum: 10000.0, default: 3.0, description: "s; not settled by then: the case is recorded as failed"}
  liquid:
    type: object
    additionalProperties: false
    default: {}
    properties:
      model: {enum: [A, B, C], default: C, description: "bridge model of fix wet/bridge (6.5, 6.10, 6.11)"}
      surface_tension: {type: number, exclusiveMinimum: 0.0, maximum: 10.0, default: 0.065, description: "N/m (glycerol-water)"}
      viscosity: {type: number, exclusiveMinimum: 0.0, maximum: 1.0e4, default: 0.1, description: "Pa s (model C filling time t_ref = R mu/sigma, 6.12)"}
      contact_angle_deg: {type: number, minimum: 0.0, maximum: 89.0, default: 0.0, description: "deg"}
      h0_plus: {type: number, exclusiveMinimum: 0.0, maximum: 0.2, default: 0.05, description: "film h0/R given to each particle of the wet region (6.6)"}
      max_bridges: {type: integer, minimum: 1, maximum: 64, default: 12, description: "bridges per particle of fix wet/bridge"}
      region: {enum: [spot, rain], default: spot, description: "spot: a disc (centre, radius); rain: the band x <= x0 + rain_share (x1 - x0) of the surface"}
      centre: {type: array, items: {type: number, minimum: 0.0, maximum: 1.0}, minItems: 2, maxItems: 2, default: [0.5, 0.5], description: "spot centre as fractions of the footprint"}
      radius: {type: number, exclusiveMinimum: 0.0, maximum: 100.0, default: 0.01, description: "spot radius, m"}
      rain_share: {type: number, exclusiveMinimum: 0.0, maximum: 1.0, default: 0.25, description: "share of the footprint (in x) the rain falls on"}
      depth: {type: number, exclusiveMinimum: 0.0, maximum: 1000.0, default: 1.0, description: "the film goes to the particles whose top is within this many mean diameters of the local bed top"}
      wet_threshold: {type: number, exclusiveMinimum: 0.0, maximum: 1.0, default: 0.01, description: "a particle is wet when its saturation (film + half its bridges, over its volume) exceeds this share of the initial saturation of a wet particle"}
  spread:
    type: object
    additionalProperties: false
    default: {}
    properties:
      t_end: {type: number, exclusiveMinimum: 0.0, maximum: 10000.0, default: 0.5, description: "s of spreading"}
      output_every: {type: number, exclusiveMinimum: 0.0, maximum: 1000.0, default: 0.05, description: "s between front rows, maps, VTK and restart files"}
      vibration:
        type: object
        additionalProperties: false
        default: {}
        description: "vertical sinusoidal motion of the surface mesh (fix move/mesh wiggle); amplitude 0: a static bed"
        properties:
          amplitude: {type: number, minimum: 0.0, maximum: 1.0, default: 0.001, description: "m"}
          period: {type: number, exclusiveMinimum: 0.0, maximum: 100.0, default: 0.05, description: "s"}
  maps:
    type: object
    additionalProperties: false
    default: {}
    properties:
      bins: {type: integer, minimum: 2, maximum: 500, default: 20, description: "bins along the longer footprint side of the saturation maps"}
      panels: {type: integer, minimum: 1, maximum: 12, default: 4, description: "times shown in saturation.png (evenly spaced, first and last)"}
