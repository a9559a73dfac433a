# stability stage: stress test of the DNS runs. Module wetbridge.stability.
# Each DNS case of the folders `dns_dirs` is classified stable / unstable / diverged / failed and
# summarised (blow-up time, liquid drift, max|U|, Courant numbers) with a map figure.
type: object
additionalProperties: false
default: {enabled: false}
properties:
  enabled: {type: boolean, default: false}
  dns_dirs:
    type: array
    default: [dns]
    minItems: 1
    items: {$ref: "#/$defs/relpath"}
    description: "folders relative to study.results holding work/<case>/ (the dns stage's layout)"
  u_stable_max:
    type: number
    exclusiveMinimum: 0
    maximum: 1000
    default: 1.0
    description: "max|U| in sigma/mu_l above which a completed run is unstable (capillary flow is O(0.1))"
  liquid_drift_max:
    type: number
    exclusiveMinimum: 0
    maximum: 1
    default: 1.0e-3
    description: "largest relative change of the liquid volume over the run for a stable case"
  alpha_tol:
    type: number
    minimum: 0
    maximum: 1
    default: 1.0e-3
    description: "alpha.water may leave [0, 1] by this much (solver log Min/Max) in a stable case"
  reference_dt:
    type: number
    exclusiveMinimum: 0
    maximum: 1
    default: 0.005
    description: "dt+ at which the map's marker shows stable / not stable (thesis Table 4.1)"
