# Top-level schema of config.yaml. Each stage's section is its own file (owned by that stage).
$schema: "https://json-schema.org/draft/2020-12/schema"
type: object
additionalProperties: false
properties:
  study:
    type: object
    additionalProperties: false
    default: {}
    properties:
      name: {type: string, pattern: "^[A-Za-z0-9_.-]+$", default: demo}
      results: {type: string, minLength: 1, default: results, description: "output folder, relative to the repository"}
  analysis: {$ref: analysis.schema.yaml}
  dns: {$ref: dns.schema.yaml}
  closures: {$ref: closures.schema.yaml}
  dem: {$ref: dem.schema.yaml}
  convergence: {$ref: convergence.schema.yaml}
  stability: {$ref: stability.schema.yaml}
  cfddem: {$ref: cfddem.schema.yaml}
