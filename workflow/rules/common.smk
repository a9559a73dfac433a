# Shared definitions of the rule files; the Snakefile includes this file first.
#   PY, SCRIPTS, RESULTS        the interpreter, the entry points, the study's output folder
#   NAME                        the name pattern of wetbridge.config (wildcard constraints)
#   canonical(obj)              a rule's params as canonical JSON (sorted keys): restating an
#                               unchanged value changes nothing, so Snakemake's params trigger
#                               fires only when a value the rule uses changes
#   pick(section, keys)         the keys of a section a rule uses (the rest does not rerun it)
#   code(script, modules=...)   what a rule's result depends on besides its data: the script, every
#                               wetbridge module it imports (transitively, also inside functions;
#                               a parent package's __init__.py itself, not its re-exports), the
#                               files of src/wetbridge/data those modules name, the template
#                               folders they render (TEMPLATES / "<folder>") and the scripts a
#                               script runs (a scripts/<name>.py it names); declared as inputs, so
#                               Snakemake's mtime trigger sees an edit. The native build is an
#                               input where it is used (dns.smk: the patched interFoam; dem.smk:
#                               the LIGGGHTS extension, itself built from src/liggghts)
#   under_results(path)         a path check: the path stays under RESULTS
#   SMALL_JOB_MIN, mpi_resources(ranks), MPI_ENV
#                               cluster resources (workflow/profiles/slurm): the runtime (min) of a
#                               job of seconds; an MPI run's tasks and launcher, passed to the run as
#                               WETBRIDGE_MPI (wetbridge.dem.runner.mpi_launcher). The solver runs
#                               size theirs from their scenes (wetbridge.cluster)
#   NATIVE_EXT                  the LIGGGHTS extension (rule dem_build; the patched interFoam: rule
#                               dns_solver); a dry run needs neither
# The names more than one rule file uses (no rule file reads another's globals):
#   DNS_DIR, DNS_WORK, DNS_SCENES   the dns stage's folders and its scenes (name -> Scene; {} when off)
#   CLOSURES_DIR, CLOSURES_FILE     the closures stage's folder and closures.yaml (DEM models B, C)
#   CLOSURE_CASES                   the DNS cases the closures stage fits
#   CFDDEM_DIR, CFDDEM_RUNS         the cfddem stage's folder and runs (name -> Run; {} when off)
#   closure_inputs(closure), with_closure_file(settings)
#                                   a DEM/CFD-DEM run's input and settings for `closure: fitted`
# Cross-stage config checks (closures need DNS cases, convergence needs dns and closures) are
# wetbridge.config.cross_stage_problems, run with the other checks before any job starts.
import ast
import functools
import json
import re
import sys
from pathlib import Path

from snakemake.exceptions import WorkflowError
from wetbridge.cluster import MARGIN_MIN
from wetbridge.cfddem import expand_runs
from wetbridge.config import NAME_PATTERN, NATIVE_EXTENSION, dns_case_names
from wetbridge.dns.scene import expand_cases

REPO = Path(workflow.basedir)
SRC = REPO / "src"
PY = sys.executable
SCRIPTS = str(REPO / "scripts")
RESULTS = config["study"]["results"]
NAME = NAME_PATTERN[1:-1]
DATA_FILES = sorted(p for p in (SRC / "wetbridge" / "data").iterdir() if p.is_file())


def canonical(obj):
    return json.dumps(obj, sort_keys=True, separators=(",", ":"))


def pick(section, keys):
    return {k: section[k] for k in keys if k in section}


def _module_file(name):
    """src/ file of the module ``name`` (a package's __init__.py), or None outside wetbridge."""
    if not (name == "wetbridge" or name.startswith("wetbridge.")):
        return None
    base = SRC.joinpath(*name.split("."))
    for f in (base.with_suffix(".py"), base / "__init__.py"):
        if f.is_file():
            return f
    return None


@functools.lru_cache(maxsize=None)
def _text(path):
    return path.read_text()


@functools.lru_cache(maxsize=None)
def _imports(path):
    """The wetbridge modules ``path`` imports, at module level or inside a function (relative
    imports resolved against its package), as (module, explicit): explicit for the modules named
    by the import, not explicit for their parent packages (which Python imports first)."""
    tree = ast.parse(_text(path), str(path))
    # the package a relative import starts from (a module's or an __init__.py's folder)
    pkg = list(path.relative_to(SRC).parts[:-1]) if SRC in path.parents else None
    named = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            named += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level and pkg is not None:
                base = ".".join(pkg[: len(pkg) - node.level + 1] + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            subs = [f"{base}.{a.name}" for a in node.names if _module_file(f"{base}.{a.name}")]
            named += subs or [base]  # `from pkg import module` names the module, else the package
    out = []
    for name in named:
        parts = name.split(".")
        out += [(".".join(parts[:i]), False) for i in range(1, len(parts))] + [(name, True)]
    return out


@functools.lru_cache(maxsize=None)
def _closure(start, modules=()):
    """Files of the script ``start`` and of what it imports: the imports of every module reached
    explicitly are followed; a package reached only as a parent (its __init__.py runs first) is
    a dependency itself, but its own imports (re-exports) are not followed."""
    start = Path(start)
    explicit, implicit = {start}, set()
    todo = [start] + [f for m in modules for f in [_module_file(m)] if f]
    explicit |= set(todo)
    implicit |= {f for m in modules for n, _ in _imports_of(m) for f in [_module_file(n)] if f}
    seen = set()
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        for name, is_explicit in _imports(f):
            m = _module_file(name)
            if m is None:
                continue
            if is_explicit:
                explicit.add(m)
                todo.append(m)
            else:
                implicit.add(m)
        text = _text(f)
        for p in Path(SCRIPTS).glob("*.py"):  # a script it runs (named next to it)
            if p != f and f'"{p.name}"' in text:
                explicit.add(p)
                todo.append(p)
    files = explicit | implicit
    deps = set(files)
    for f in explicit:
        text = _text(f)
        deps |= {d for d in DATA_FILES if d.name in text}
        for folder in re.findall(r'\bTEMPLATES\s*/\s*"([^"]+)"', text):
            deps |= {p for p in (REPO / "templates" / folder).rglob("*") if p.is_file()}
    return tuple(sorted(str(p) for p in deps))


def _imports_of(name):
    """(parent package, False) of a module name given to :func:`code`."""
    parts = name.split(".")
    return [(".".join(parts[:i]), False) for i in range(1, len(parts))]


def code(script, modules=()):
    """The files a rule's result depends on besides its data (see the header)."""
    return list(_closure(str(Path(SCRIPTS) / script), tuple(modules)))


def under_results(path):
    """``path`` unchanged if it stays under RESULTS (no '..', not absolute), else a WorkflowError."""
    p = Path(path)
    if p.is_absolute() or ".." in p.parts or Path(RESULTS) not in (p, *p.parents):
        raise WorkflowError(f"{path}: an output path must stay under study.results ({RESULTS})")
    return str(p)


REPORT = REPO / "workflow" / "report"
FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def reported(files, caption, category, subcategory=None):
    """``files`` with each figure marked for `snakemake --report` (caption: workflow/report/<caption>)."""
    extra = {"subcategory": subcategory} if subcategory else {}
    return [report(f, caption=str(REPORT / caption), category=category, **extra)
            if Path(f).suffix in FIGURE_SUFFIXES else f for f in files]


SMALL_JOB_MIN = 2 * MARGIN_MIN  # a job of seconds to a few minutes (set-up, extraction, fits)
NATIVE_EXT = [str(REPO / "build" / f) for f in NATIVE_EXTENSION]
#: the launcher of an MPI run inside a SLURM job (the `mpi` resource; e.g. --set-resources
#: dem_bed:mpi="srun --mpi=pmix"); outside SLURM the run uses mpirun on this machine
MPI_LAUNCHER = "srun"
MPI_ENV = "WETBRIDGE_MPI={resources.mpi:q} "


def mpi_resources(ranks):
    """Resources of a run on ``ranks`` MPI ranks (an int, or a function of the wildcards): as many
    SLURM tasks of one CPU each, started by ``mpi`` (srun; "" for one rank: no MPI job)."""
    n = ranks if callable(ranks) else (lambda w: ranks)
    return {"tasks": lambda w: max(1, int(n(w))), "cpus_per_task": 1,
            "mpi": lambda w: MPI_LAUNCHER if int(n(w)) > 1 else ""}


DNS_DIR = f"{RESULTS}/dns"
DNS_WORK = f"{DNS_DIR}/work"
DNS_SCENES = {s.name: s for s in expand_cases(config["dns"])} if config["dns"]["enabled"] else {}
CLOSURES_DIR = f"{RESULTS}/closures"
CLOSURES_FILE = f"{CLOSURES_DIR}/closures.yaml"
CLOSURE_CASES = list(config["closures"]["cases"]) or dns_case_names(config)
CFDDEM_DIR = f"{RESULTS}/cfddem"
CFDDEM_RUNS = {r.name: r for r in expand_runs(config["cfddem"])} if config.get("cfddem", {}).get("enabled") else {}


def closure_inputs(closure):
    """closures.yaml as an input when a run's ``closure`` is "fitted" (the closures stage's result)."""
    return [CLOSURES_FILE] if closure == "fitted" else []


def with_closure_file(settings):
    """A run's settings as canonical JSON, `closure: fitted` replaced by the path of closures.yaml."""
    d = dict(settings)
    if d.get("closure") == "fitted":
        d["closure"] = CLOSURES_FILE
    return canonical(d)
