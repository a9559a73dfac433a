# stability stage (issue 4, item 5): stress test of the DNS runs.
# Owned by the stability engineer; filled in by them.
type: object
additionalProperties: true
default: {enabled: false}
properties:
  enabled: {type: boolean, default: false}
