# closures stage (docs/physics.md §5-§6; thesis 4.4.1-4.4.2, 5.4.1-5.4.2): filling-model fit per DNS case,
# then the closures across the sweep. Cross-key checks: wetbridge.fitting.check_config.
type: object
default: {enabled: false}
additionalProperties: false
properties:
  enabled: {type: boolean, default: false}
  kind:
    description: "mono (chapter 4, R1 = R2) or poly (chapter 5, R1 < R2)"
    enum: [mono, poly]
    default: mono
  cases:
    description: "DNS case names to fit (results/<dns_dir>/<case>/bridge.csv); empty: all cases of the dns stage"
    type: array
    default: []
    items: {$ref: "#/$defs/name"}
  dns_dir:
    description: "folder of the DNS case results, relative to the study's results folder"
    $ref: "#/$defs/relpath"
    default: dns
  t_start: {type: number, minimum: 0.0, maximum: 10.0, default: 1.0, description: "end of stage I (t+ = 1, sec. 4.2.4): fit for t+ >= t_start"}
  t_end: {type: [number, "null"], exclusiveMinimum: 0.0, maximum: 100000.0, default: 100.0, description: "last t+ fitted (thesis: t+ < 100, sec. 4.4.3); null: all"}
  min_points: {type: integer, minimum: 3, maximum: 100000, default: 10, description: "fewest samples with t+ >= t_start"}
  series:
    description: "DNS series fitted jointly"
    type: array
    minItems: 1
    uniqueItems: true
    items: {enum: [V_b, L_p1, L_p2]}
    default: [V_b, L_p1, L_p2]
  rupture_cells: {type: number, minimum: 0.0, maximum: 10.0, default: 0.5, description: "data from the first sample with a neck film thinner than this many cells on are discarded (0: off)"}
  max_conservation_error: {type: number, exclusiveMinimum: 0.0, maximum: 1.0, default: 0.05, description: "skip a case whose |V_b + L_p1 + L_p2 - total|/total exceeds this"}
  ic_window: {type: number, minimum: 0.0, maximum: 10.0, default: 0.0, description: "initial condition at t_start from a straight line fitted over t_start <= t+ <= t_start + ic_window (0: linear interpolation)"}
  skip_bad_cases: {type: boolean, default: false, description: "false: a malformed case stops the fit; true: it is skipped and listed"}
  a:
    type: object
    additionalProperties: false
    default: {}
    properties:
      mode:
        description: "fixed (value, or the published 0.025 mono / 0.01 poly), free (per case) or shared (one a, joint fit over the sweep)"
        enum: [fixed, free, shared]
        default: fixed
      value: {type: [number, "null"], exclusiveMinimum: 0.0, maximum: 10.0, default: null}
      compare_free: {type: boolean, default: false, description: "mode fixed: also fit each case with a free; case_fits.csv gets the *_free columns beside the fixed ones"}
  bootstrap:
    type: object
    additionalProperties: false
    default: {}
    properties:
      n: {type: integer, minimum: 0, maximum: 5000, default: 0, description: "moving-block residual bootstrap replicates per fit (0: Jacobian intervals only)"}
      block: {type: integer, minimum: 1, maximum: 100000, default: 10, description: "block length in samples"}
      seed: {type: integer, minimum: 0, default: 0}
  search:
    description: "grid of the exponent search (m on R_r, n on h0+)"
    type: object
    additionalProperties: false
    default: {}
    properties:
      m: {type: array, minItems: 2, maxItems: 2, items: {type: number, minimum: -5, maximum: 5}, default: [-3.0, 3.0]}
      n: {type: array, minItems: 2, maxItems: 2, items: {type: number, minimum: -5, maximum: 5}, default: [-1.0, 3.0]}
      step: {type: number, minimum: 0.001, maximum: 0.5, default: 0.01}
  collapse:
    description: "per closure: exponents and polynomial powers (defaults per kind in wetbridge.fitting.CLOSURES)"
    type: object
    additionalProperties: false
    default: {}
    properties:
      stage1: &closure
        type: object
        additionalProperties: false
        properties:
          m: &exponent
            description: "'search' (grid search for the best collapse), 'published' (the thesis's value) or a fixed number"
            oneOf:
              - {type: string, enum: [search, published]}
              - {type: number, minimum: -5, maximum: 5}
          n: *exponent
          powers:
            description: "powers of s = S+/h0+ in the polynomial K(s); must include 0"
            type: array
            minItems: 1
            maxItems: 4
            uniqueItems: true
            items: {type: integer, minimum: 0, maximum: 3}
      stage1_geometric: *closure
      phi_m: *closure
      phi_m1: *closure
      phi_m2: *closure
