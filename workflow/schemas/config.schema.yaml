# Top-level schema of config.yaml. Each stage's section is its own file (owned by that stage).
# "#/$defs/name", "#/$defs/name_or_null" and "#/$defs/relpath" (names that become files or enter solver
# files; relative output folders) are the patterns of wetbridge.config (NAME_PATTERN), added on load.
$schema: "https://json-schema.org/draft/2020-12/schema"
type: object
additionalProperties: false
properties:
  study:
    type: object
    additionalProperties: false
    default: {}
    properties:
      name: {$ref: "#/$defs/name", default: demo}
      results: {$ref: "#/$defs/relpath", default: results, description: "output folder, relative to the working directory (no .., not absolute)"}
  analysis: {$ref: analysis.schema.yaml}
  dns: {$ref: dns.schema.yaml}
  closures: {$ref: closures.schema.yaml}
  dem: {$ref: dem.schema.yaml}
  convergence: {$ref: convergence.schema.yaml}
  stability: {$ref: stability.schema.yaml}
  cfddem: {$ref: cfddem.schema.yaml}
  sandbox: {$ref: sandbox.schema.yaml}
