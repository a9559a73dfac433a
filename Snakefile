# wetbridge: the physics chain of M. Wu's thesis (TU Graz 2017) as one Snakemake pipeline.
#   analysis  -> time scales, geometric bridge volumes, forces, rupture work, collisions
#   dns       -> interFoam bridge filling -> bridge.csv per case
#   closures  -> filling-model fits per case -> closures across sweeps -> closures.yaml
#   dem       -> LIGGGHTS fix wet/bridge (models A, B, C) -> binary collisions, beds
#   convergence -> run time against error of the dns + closures chain (Richardson, Pareto)
#   cfddem    -> CFD-DEM wet fluidized beds (LIGGGHTS fix wet/bridge + wetbridge/gas), stop rule, agglomerates
#   regime    -> the regime map (Fig. 6.17), slip against Bo/BoCa, liquid partition, impact statistics
#   stability -> stress test of the dns runs (Re, density ratio, dt+, thin films) -> summary + map
import sys
from pathlib import Path

sys.path.insert(0, str(Path(workflow.basedir) / "src"))

from snakemake.exceptions import WorkflowError
from wetbridge.config import ConfigError, validate

configfile: str(Path(workflow.basedir) / "config.yaml")  # the default study; --configfile adds to it

try:
    _validated = validate(config)
except ConfigError as exc:
    raise WorkflowError(str(exc)) from None
config.clear()
config.update(_validated)

RESULTS = config["study"]["results"]
SCRIPTS = str(Path(workflow.basedir) / "scripts")  # thin entry points the rules call
ALL = []  # each rule file appends the targets of its stage


include: "workflow/rules/analysis.smk"
include: "workflow/rules/dns.smk"
include: "workflow/rules/closures.smk"
include: "workflow/rules/dem.smk"
include: "workflow/rules/convergence.smk"
include: "workflow/rules/stability.smk"
include: "workflow/rules/cfddem.smk"
include: "workflow/rules/regime.smk"


rule all:
    default_target: True
    input:
        ALL,
