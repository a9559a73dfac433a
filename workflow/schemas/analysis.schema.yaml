# Analysis stage (docs/physics.md §4, §7, §8): geometry, time scales, forces, rupture work, collisions.
type: object
additionalProperties: false
default: {}
properties:
  enabled: {type: boolean, default: true}
  products:
    description: which analysis products to make
    type: array
    uniqueItems: true
    items: {enum: [timescales, geometry, rupture_work, collisions, capillary_check]}
    default: [timescales, geometry, rupture_work, collisions, capillary_check]
  geometry:
    type: object
    additionalProperties: false
    default: {}
    properties:
      h0_plus_max: {type: number, exclusiveMinimum: 0, maximum: 0.2, default: 0.1, description: "largest h0+ of Figs. 4.5/4.7/5.3 and of the Fig. 5.4a map"}
      n_points: {type: integer, minimum: 5, maximum: 2000, default: 60, description: "points per curve"}
      h0_plus_fixed: {type: number, exclusiveMinimum: 0, maximum: 0.2, default: 0.08, description: "h0+ of Fig. 4.6"}
      R_r: {type: array, items: {type: number, exclusiveMinimum: 0, maximum: 1}, minItems: 1, default: [0.5, 0.65, 0.8, 1.0], description: "size ratios R1/R2 of Fig. 5.3"}
      S_over_h0: {type: array, items: {type: number, minimum: 0, maximum: 1.5}, minItems: 1, default: [0.0, 0.25, 0.5, 0.75], description: "separations S+/h0+ of the Fig. 4.7 curves"}
      poly_S_over_h0: {type: array, items: {type: number, minimum: 0, maximum: 1.5}, minItems: 1, default: [0.0, 0.5], description: "separations S+/h0+ of the Fig. 5.3 curves"}
      poly_h0_plus: {type: array, items: {type: number, exclusiveMinimum: 0, maximum: 0.2}, minItems: 1, default: [0.01, 0.02, 0.04], description: "film heights h0+ of the Fig. 5.4b/c curves"}
      tiny_S_over_h0: {type: number, minimum: 0, maximum: 1, default: 0.75, description: "S+/h0+ of Fig. 5.4c (R_r 0.02-0.05)"}
      n_map: {type: integer, minimum: 5, maximum: 200, default: 30, description: "grid points per axis of the Fig. 5.4a validity map"}
  rupture_work:
    type: object
    additionalProperties: false
    default: {}
    properties:
      h0_plus_min: {type: number, exclusiveMinimum: 0, maximum: 0.2, default: 0.002}
      h0_plus_max: {type: number, exclusiveMinimum: 0, maximum: 0.2, default: 0.1}
      n_points: {type: integer, minimum: 3, maximum: 500, default: 25}
      Bo: {type: number, exclusiveMinimum: 0, default: 200.0}
      BoCa: {type: number, exclusiveMinimum: 0, default: 90.0}
      d_p: {type: number, exclusiveMinimum: 0, maximum: 0.01, default: 1.45e-4, description: "particle diameter [m] (Table 6.2)"}
      rho_p: {type: number, exclusiveMinimum: 0, maximum: 20000, default: 1600.0, description: "particle density [kg/m^3] (Table 6.2)"}
      v_t: {type: number, exclusiveMinimum: 0, maximum: 100, default: 0.5, description: "terminal velocity = separation speed [m/s] (Table 6.2)"}
      g: {type: number, exclusiveMinimum: 0, maximum: 100, default: 9.81}
      h_eps_over_dp: {type: number, exclusiveMinimum: 0, maximum: 0.5, default: 0.05, description: "roughness cutoff h_eps/d_p (Table 6.2)"}
      contact_angle_deg: {type: number, minimum: 0, maximum: 60, default: 0.0}
  collisions:
    type: object
    additionalProperties: false
    default: {}
    properties:
      h0_plus: {type: array, items: {type: number, exclusiveMinimum: 0, maximum: 0.2}, minItems: 1, maxItems: 6, default: [0.01, 0.1], description: "h0+ panels of Figs. 6.1-6.2"}
      Bo: {type: number, exclusiveMinimum: 0, maximum: 1.0e5, default: 200.0, description: "Bo = 6 sigma/(d_p^2 rho_p g), Table 6.2 pair"}
      BoCa: {type: number, exclusiveMinimum: 0, maximum: 1.0e5, default: 90.0, description: "BoCa = 6 mu_l v_t/(d_p^2 rho_p g)"}
      models:
        description: "bridge-volume models: A (6.5), B (6.10), C (6.11, dynamic), C_inf (6.17, long-time limit of C)"
        type: array
        uniqueItems: true
        minItems: 1
        items: {enum: [A, B, C, C_inf]}
        default: [A, B, C, C_inf]
      restitution: {type: number, minimum: 0, maximum: 1, default: 0.9, description: "dry restitution at contact (Table 6.2)"}
      inertia: {enum: [reduced, single], default: reduced, description: "inertia of the gap D: reduced mass m/2 or the thesis's literal m"}
      approach_liquids:
        type: array
        uniqueItems: true
        minItems: 1
        items: {enum: [water, gly60, gly79, gly90, glycerine]}
        default: [water, glycerine]
      approach_d_p_m: {type: number, minimum: 1.0e-7, maximum: 1.0e-2, default: 1.0e-5, description: "particle diameter of Figs. 4.26-4.27 [m]"}
      approach_rho_p: {type: number, minimum: 100, maximum: 2.0e4, default: 2000.0}
      approach_Vb_plus: {type: number, exclusiveMinimum: 0, maximum: 1.0, default: 0.1}
      approach_S_contact_plus: {type: number, minimum: 1.0e-6, maximum: 0.05, default: 1.0e-3, description: "S+ taken as contact when viscous forces are on (they diverge as 1/S)"}
  capillary_check:
    type: object
    additionalProperties: false
    default: {}
    properties:
      V_plus_min: {type: number, minimum: 1.0e-6, maximum: 1.0, default: 1.0e-4}
      V_plus_max: {type: number, minimum: 1.0e-6, maximum: 1.0, default: 1.0e-1}
      n_V: {type: integer, minimum: 2, maximum: 100, default: 7}
      n_D: {type: integer, minimum: 2, maximum: 200, default: 12}
      contact_angle_deg: {type: number, minimum: 0, maximum: 60, default: 0.0}
