# The two commands of the README:
#   make demo   installs what is missing, then runs the default study (config.yaml) on 2 cores
#   make test   installs what is missing, then runs the test suite
CORES ?= 2
SNAKEMAKE = .venv/bin/snakemake
export WM_PROJECT_DIR ?= /usr/share/openfoam
export PYTHONUTF8 = 1
export OMPI_ALLOW_RUN_AS_ROOT = 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM = 1

.PHONY: demo test install dryrun clean bench

install:
	@bash workflow/install.sh system venv openfoam native

demo: install
	$(SNAKEMAKE) --cores $(CORES) --profile workflow/profiles/local

dryrun: install
	$(SNAKEMAKE) -n --cores $(CORES) --profile workflow/profiles/local

# as root (CI) the test also installs SLURM for tests/test_slurm.py (install.sh slurmtest)
test: install
	@bash workflow/install.sh slurmtest
	.venv/bin/python -m pytest -q

# Benchmarks print their tables and write results/{dns,dem}/bench*
bench: install
	.venv/bin/python scripts/bench_dns.py
	.venv/bin/python scripts/bench_dem.py

clean:
	rm -rf results/* build .snakemake
	touch results/.gitkeep
