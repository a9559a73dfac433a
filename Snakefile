# wetbridge: the physics chain of M. Wu's thesis (TU Graz 2017) as one Snakemake pipeline.
#   analysis  -> time scales, geometric bridge volumes, forces, rupture work, collisions
#   dns       -> interFoam bridge filling -> bridge.csv per case
#   closures  -> filling-model fits per case -> closures across sweeps -> closures.yaml
#   dem       -> LIGGGHTS fix wet/bridge (models A, B, C) -> binary collisions, beds
#   convergence -> run time against error of the dns + closures chain (Richardson, Pareto)
#   cfddem    -> CFD-DEM wet fluidized beds (LIGGGHTS fix wet/bridge + wetbridge/gas), stop rule, agglomerates
#   regime    -> the regime map (Fig. 6.17), slip against Bo/BoCa, liquid partition, impact statistics
#   stability -> stress test of the dns runs (Re, density ratio, dt+, thin films) -> summary + map
#   sandbox   -> the virtual sandbox (ch. 7): scanned surface -> STL -> LIGGGHTS pour, settle, liquid spreading
#
# The study: a study file given as `--config study=FILE` (read by wetbridge.config: a YAML syntax
# error names the file and line) or `--configfile FILE` (read by Snakemake) is the whole study,
# with the schema's defaults for what it leaves out; config.yaml (the demo) is read only when no
# study file is given. Other `--config key=value` pairs apply on top of either. Validation and a
# dry run need no native build (build/): what a run would need is printed, and the jobs that use
# it depend on rules that build it (dns_solver, dem_build).
import sys
from pathlib import Path

sys.path.insert(0, str(Path(workflow.basedir) / "src"))

from snakemake.exceptions import WorkflowError
from snakemake.utils import update_config
from snakemake.logging import logger
from wetbridge.config import ConfigError, build_needs, read_study, validate

_cli_configfiles = list(getattr(workflow, "overwrite_configfiles", None) or workflow.config_settings.configfiles or [])
_study_file = config.get("study") if isinstance(config.get("study"), str) else None
if _study_file is None and not _cli_configfiles:

    configfile: str(Path(workflow.basedir) / "config.yaml")  # the default study (the demo)


try:
    if _study_file is not None:
        if _cli_configfiles:
            raise ConfigError([f"study: give the study either as --config study=FILE or as --configfile, "
                               f"not both (got {_study_file} and {', '.join(map(str, _cli_configfiles))})"])
        _path = Path(_study_file)
        if not _path.is_absolute() and not _path.exists():
            _path = Path(workflow.basedir) / _path  # relative to the working directory, then the repository
        _raw = read_study(_path)
        update_config(_raw, {k: v for k, v in config.items() if k != "study"})
    else:
        _raw = dict(config)
    _validated = validate(_raw)
except ConfigError as exc:
    raise WorkflowError(str(exc)) from None
config.clear()
config.update(_validated)
for _need in build_needs(config):  # not an error: planning works without the build; its rules make it
    logger.warning(f"wetbridge: not built yet: {_need}")

ALL = []  # each rule file appends the targets of its stage


include: "workflow/rules/common.smk"
include: "workflow/rules/analysis.smk"
include: "workflow/rules/dns.smk"
include: "workflow/rules/closures.smk"
include: "workflow/rules/dem.smk"
include: "workflow/rules/convergence.smk"
include: "workflow/rules/stability.smk"
include: "workflow/rules/cfddem.smk"
include: "workflow/rules/regime.smk"
include: "workflow/rules/sandbox.smk"


rule all:
    default_target: True
    input:
        ALL,
