# convergence stage: run time against error of the DNS + closures chain.
# Module wetbridge.convergence (check_config: cross-key checks; check_cases: against the dns cases).
type: object
additionalProperties: false
default: {enabled: false}
properties:
  enabled: {type: boolean, default: false}
  tolerance:
    type: number
    exclusiveMinimum: 0
    exclusiveMaximum: 1
    default: 0.02
    description: "largest relative error (over the quantities) of the recommended setting (0.02 = 2%)"
  times:
    type: array
    default: [1.0, 10.0, 20.0]
    items: {type: number, exclusiveMinimum: 0, maximum: 100000}
    description: "t+ at which V_b+ is compared (interpolated in bridge.csv); each <= the cases' t_end"
  quantities:
    type: array
    uniqueItems: true
    default: [V_b, phi_m1, phi_m2, V_b0]
    items: {enum: [V_b, phi_m1, phi_m2, V_b0]}
    description: "V_b at each of times (bridge.csv); phi_m1, phi_m2, V_b0 (V_b0_plus) from closures case_fits.csv"
  levels:
    type: array
    default: []
    items: {$ref: "#/$defs/name"}
    description: "DNS case names of the grid levels (same scene, different dx_over_h, neck_cells x dx_over_h the same at every level, dt as dt_exponent says; at least 3)"
  dt_exponent:
    type: number
    minimum: 0
    maximum: 3
    default: 0
    description: "the levels' dt+ = k (dx_over_h)^dt_exponent with one k: 0 one dt at every level (the extrapolation is in dx at that dt); 1 a constant Courant number; 2 a constant viscous number nu dt/dx^2 (dx and dt refined together: the extrapolated value is that of dx, dt -> 0)"
  dt_variants:
    type: array
    default: []
    items: {$ref: "#/$defs/name"}
    description: "DNS case names at the dx_over_h of a level with another dt"
  order_range:
    type: array
    minItems: 2
    maxItems: 2
    default: [0.5, 4.0]
    items: {type: number, exclusiveMinimum: 0, maximum: 20}
    description: "observed Richardson orders accepted; outside it the fallback order is used and flagged"
  fallback_order: {type: number, exclusiveMinimum: 0, maximum: 20, default: 1.0}
  cost_t_end: {type: [number, "null"], exclusiveMinimum: 0, maximum: 100000, default: null, description: "CPU s of each run up to this t+ only (null: the whole run); runs that went further are costed over the same window"}
  thesis:
    type: object
    additionalProperties: false
    default: {}
    description: "the thesis's setup (uniform mesh, dx/h 0.1, dt+ 5e-3, t+ 100): a short run of it, costed per step"
    properties:
      case: {$ref: "#/$defs/name_or_null", default: null}
      t_end: {type: number, exclusiveMinimum: 0, maximum: 100000, default: 100.0, description: "t+ the thesis ran to (its cost = steps of this t_end x CPU s per step)"}
      skip_steps: {type: integer, minimum: 0, maximum: 10000, default: 5, description: "start-up steps left out of the CPU s per step"}
      graded_case: {$ref: "#/$defs/name_or_null", default: null, description: "a short run of our graded mesh at the thesis's dx/h: its CPU s per step costs ours at equal resolution when no measured setting reaches the thesis setup's error"}
  grading_check:
    type: object
    additionalProperties: false
    default: {}
    description: "graded vs uniform mesh at the same dx/h: max relative V_b(t) difference over the uniform case's window"
    properties:
      graded: {$ref: "#/$defs/name_or_null", default: null}
      uniform: {$ref: "#/$defs/name_or_null", default: null}
