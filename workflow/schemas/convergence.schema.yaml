# convergence stage (issue 4, item 4): run time against error of the DNS + closures chain.
# Owned by the convergence engineer; filled in by them.
type: object
additionalProperties: true
default: {enabled: false}
properties:
  enabled: {type: boolean, default: false}
