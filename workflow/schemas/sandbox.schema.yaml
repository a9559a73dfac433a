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
    additionalProperties: false
    description: "scan and surface reconstruction (wetbridge.sandbox.surface.build_surface, which also checks the ranges and names the key)"
    properties:
      input: {type: string, default: "synthetic", description: "'synthetic' or the path of a .csv/.xyz/.txt/.ply/.png scan"}
      up: {type: array, items: {type: number}, minItems: 3, maxItems: 3, default: [0.0, 0.0, 1.0], description: "rough up direction (towards the camera) in the input's frame"}
      heightmap_pixel: {type: number, default: 0.0001, description: "PNG height map: pixel pitch [m]"}
      heightmap_height: {type: number, default: 0.005, description: "PNG height map: height of the full grey level [m]"}
      heightmap_nodata: {type: ["number", "null"], default: null, description: "PNG height map: grey level meaning 'no data' (or null)"}
      nonfinite: {enum: ["drop", "refuse"], default: "drop", description: "rows with NaN/inf: 'drop' (counted in surface.json) or 'refuse'"}
      min_points: {type: integer, default: 100, description: "fewer finite points: refused"}
      max_points: {type: integer, default: 200000, description: "more: voxel down-sampled to at most this many first"}
      neighbours: {type: integer, default: 16, description: "k nearest neighbours for outliers and normals"}
      outlier_std_ratio: {type: number, default: 3.0, description: "statistical outlier removal threshold"}
      local_mad_ratio: {type: number, default: 4.0, description: "local median filter threshold (robust standard deviations)"}
      plane_threshold: {type: ["number", "null"], default: null, description: "RANSAC inlier distance [m]; null: 3 x the local noise"}
      ransac_iterations: {type: integer, default: 300, description: "RANSAC draws of the ground plane"}
      seed: {type: integer, default: 1, description: "RANSAC random draws"}
      method: {enum: ["heightfield", "poisson"], default: "heightfield", description: "'heightfield' or 'poisson'"}
      cell: {type: ["number", "null"], default: null, description: "height-field grid spacing [m]; null: 2 x mean point spacing"}
      min_points_per_cell: {type: integer, default: 3, description: "fewer points around a node: a hole, filled"}
      max_triangles: {type: integer, default: 20000, description: "bound on the triangle count of the closed surface"}
      base_depth: {type: number, default: 0.004, description: "bottom of the sand body below the ground plane [m]"}
      poisson_depth: {type: integer, default: 8, description: "octree depth of the screened Poisson reconstruction"}
      contour_interval: {type: number, default: 0.0005, description: "height between contour lines in contours.png [m]"}
      synthetic:
        type: object
        default: {}
        additionalProperties: false
        description: "the demo's synthetic depth-camera scan (wetbridge.sandbox.scan.synthetic_scan), used when input is synthetic"
        properties:
          width: {type: number, default: 0.04, description: "patch extent along x [m]"}
          length: {type: number, default: 0.03, description: "patch extent along y [m]"}
          relief: {type: number, default: 0.004, description: "hill height [m]; lake depth and letter height are fractions of it"}
          letters: {type: string, default: "TUG", description: "raised letters (T, U, G available), '' for none"}
          rays: {type: array, items: {type: integer}, minItems: 2, maxItems: 2, default: [200, 150], description: "camera pixels along x, y"}
          camera_height: {type: number, default: 0.12, description: "camera above the ground [m]"}
          noise: {type: number, default: 0.0001, description: "depth noise along the ray, standard deviation [m]"}
          holes: {type: integer, default: 4, description: "dropped circular patches"}
          hole_radius: {type: number, default: 0.05, description: "their radius, fraction of the smaller extent"}
          dropout: {type: number, default: 0.02, description: "fraction of rays without a return"}
          outliers: {type: number, default: 0.01, description: "fraction of flying pixels"}
          outlier_range: {type: number, default: 1.0, description: "flying-pixel displacement along the ray, up to this x relief [m/m]"}
          tilt_deg: {type: number, default: 5.0, description: "tilt of the ground plane in the cloud's frame"}
          tilt_azimuth_deg: {type: number, default: 30.0, description: "direction of the tilt axis in the ground plane"}
          offset: {type: array, items: {type: number}, minItems: 3, maxItems: 3, default: [0.013, -0.007, 0.05], description: "translation of the cloud's frame [m]"}
          seed: {type: integer, default: 7, description: "random draws of the synthetic scan (noise, holes, drop-outs, outliers)"}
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
