# convergence stage: filled in by its engineer (issue 4). Module: wetbridge.convergence.
S_CONVERGENCE = config["convergence"]
