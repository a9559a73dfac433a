# dem stage (docs/physics.md §5-§7, §9; thesis ch. 6, App. E): LIGGGHTS with fix wet/bridge.
# Stage module: wetbridge.dem (check_config for cross-key checks).
type: object
default: {enabled: false}
additionalProperties: false
properties:
  enabled: {type: boolean, default: false}
  binary:
    description: binary wet collisions of the Table 6.2 pair (Figs. 6.1-6.2), D(0) = D_rup, approach at u_t
    type: object
    default: {}
    additionalProperties: false
    properties:
      models:
        type: array
        items: {enum: [A, B, C]}
        minItems: 1
        uniqueItems: true
        default: [A, B, C]
      h0_plus: {type: number, exclusiveMinimum: 0.0, maximum: 0.2, default: 0.1}
      Bo: {type: number, exclusiveMinimum: 0.0, maximum: 10000.0, default: 200.0}
      BoCa: {type: number, exclusiveMinimum: 0.0, maximum: 100000.0, default: 90.0}
      contact_angle_deg: {type: number, minimum: 0.0, exclusiveMaximum: 90.0, default: 0.0, description: "contact angle of the liquid on the particles [deg]: the rupture distance (6.13) and the capillary force (6.14), in fix wet/bridge and the Python reference"}
      steps_per_crossing: {type: integer, minimum: 100, maximum: 1000000, default: 3000}
      max_crossings: {type: number, minimum: 1.0, maximum: 1000.0, default: 12.0}
      vtk_every: {type: integer, minimum: 0, maximum: 100000000, default: 0}
      closure:
        description: published | poly | fitted (results/closures/closures.yaml) | a path to a closures.yaml
        type: string
        default: published
  bed:
    description: small periodic wet bed (cubic lattice, random velocities), VTK snapshots
    type: object
    default: {}
    additionalProperties: false
    properties:
      enabled: {type: boolean, default: false}
      model: {enum: [A, B, C], default: C}
      n_side: {type: integer, minimum: 2, maximum: 100, default: 10}
      h0_plus: {type: number, exclusiveMinimum: 0.0, maximum: 0.2, default: 0.05}
      Bo: {type: number, exclusiveMinimum: 0.0, maximum: 10000.0, default: 1.0}
      BoCa: {type: number, exclusiveMinimum: 0.0, maximum: 100000.0, default: 1.0}
      contact_angle_deg: {type: number, minimum: 0.0, exclusiveMaximum: 90.0, default: 0.0, description: "contact angle of the liquid on the particles [deg]: the rupture distance (6.13) and the capillary force (6.14) in fix wet/bridge"}
      v_rms: {type: number, minimum: 0.0, maximum: 10.0, default: 0.5}
      dt: {type: number, exclusiveMinimum: 0.0, maximum: 1.0e-4, default: 1.0e-6}
      steps: {type: integer, minimum: 1, maximum: 100000000, default: 5000}
      nprocs: {type: integer, minimum: 1, maximum: 64, default: 1}
      vtk_every: {type: integer, minimum: 0, maximum: 100000000, default: 1000}
      periodic: {type: boolean, default: true}
      restart_every: {type: integer, minimum: 0, maximum: 100000000, default: 0, description: "steps between restart files (0: steps/20); an interrupted run resumes from the last one"}
      closure: {type: string, default: published}
