# stability stage: filled in by its engineer (issue 4). Module: wetbridge.stability.
S_STABILITY = config["stability"]
