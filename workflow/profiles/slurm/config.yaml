# SLURM profile: `snakemake --profile workflow/profiles/slurm [--config study=FILE]` on the login
# node (needs snakemake-executor-plugin-slurm, pinned in requirements.txt). Each job asks for what
# its rule declares from its scene (workflow/rules/common.smk, wetbridge.cluster):
#   runtime (sbatch -t, min)  DNS runs: dns.run.wall_limit + 5 min, so a run always reaches its own
#                             wall limit (fields written, resumable) before SLURM would kill it;
#                             DEM beds / CFD-DEM runs: particles x steps x CPU s per particle-step
#                             (cfddem.cost_per_particle_step); the short set-up jobs 10 min
#   mem_mb (sbatch --mem)     from the cell count (DNS) or the particle count and ranks (DEM)
#   tasks + mpi               dem.bed.nprocs / cfddem runs' nprocs > 1: that many tasks of one CPU
#                             (may span nodes), started with `srun` inside the job
# Small jobs (analysis products, failures, summaries, figures, the builds) run on the login node
# (localrule); a DNS case's chain render -> mesh -> initialise -> run -> extract is one SLURM job
# (group dns_case below; cases sharing a mesh share that job).
executor: slurm
jobs: 100
keep-going: true
rerun-incomplete: true
latency-wait: 60
default-resources:
  runtime: 30
  mem_mb: 2000
  # Fill in where the cluster needs them (no default partition / an account to charge), here or
  # per run with `--set-resources RULE:slurm_partition=NAME`; `--default-resources` on the command
  # line REPLACES this list (runtime and mem_mb back to Snakemake's defaults), so don't use it.
  # slurm_partition: "compute"
  # slurm_account: "my-project"
groups:
  - dns_render=dns_case
  - dns_mesh=dns_case
  - dns_initialise=dns_case
  - dns_run=dns_case
  - dns_extract=dns_case
# The job status from squeue: works with and without accounting (slurmdbd), where sacct, the
# plugin's default, never sees a job finish without it ("Slurm accounting storage is disabled").
# squeue needs finished jobs kept for 120 s (`scontrol show config | grep MinJobAge`, default
# 300 s); below that the plugin falls back to sacct by itself.
slurm-status-command: squeue
# Without accounting there is no account to look up either (else every submission warns):
# slurm-no-account: true
# An MPI run's launcher, when srun needs the MPI type named (no MpiDefault on the cluster):
# set-resources:
#   dem_bed:
#     mpi: "srun --mpi=pmix"
# SLURM's own log of each job: .snakemake/slurm_logs/rule_<rule>/<wildcards>/<jobid>.log in the
# working directory (kept for failed jobs; successful ones are deleted unless
# slurm-keep-successful-logs: true). The rules' own logs: <results>/logs/.
