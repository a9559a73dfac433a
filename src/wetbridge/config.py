"""Configuration: schema validation with messages that name the key and the allowed range.

The schema lives in ``workflow/schemas/``: ``config.schema.yaml`` lists the top-level
sections; a section given as ``{"$ref": "<stage>.schema.yaml"}`` is read from that file,
so that each stage owns its part. After the schema, each stage module may check what a
schema cannot say (e.g. R1 <= R2, S < h0) through a function ``check_config(section)``
returning a list of messages; see :data:`STAGE_CHECKS`.

Before the schema, every number is checked to be finite (NaN and infinities pass a
JSON-schema range, since every comparison with NaN is false). Every config string that becomes
a file name or enters an OpenFOAM or LIGGGHTS file matches :data:`NAME_PATTERN`, a relative
output folder :data:`RELPATH_PATTERN`; the schema files refer to them as ``#/$defs/name``,
``#/$defs/name_or_null`` and ``#/$defs/relpath`` (:func:`load_schema` puts them there).

All problems are collected and raised together as one :class:`ConfigError` before any job
starts. What a run needs of the native build (the patched interFoam, the LIGGGHTS extension) is
not a configuration problem: :func:`build_needs` lists what is missing, so that a checkout without
``build/`` (a login node, a fresh clone) still validates and plans a study; the workflow builds it
(rules dns_solver, dem_build) before the first job that uses it.
"""
from __future__ import annotations

import copy
import importlib
import math
import re
from pathlib import Path

import jsonschema
import yaml

from .templating import REPO

SCHEMA_DIR = REPO / "workflow" / "schemas"

#: stage section -> "module:function" returning a list of error messages for that section
STAGE_CHECKS = {
    "analysis": "wetbridge.analysis:check_config",
    "dns": "wetbridge.dns:check_config",
    "closures": "wetbridge.fitting:check_config",
    "dem": "wetbridge.dem:check_config",
    "convergence": "wetbridge.convergence:check_config",
    "stability": "wetbridge.stability:check_config",
    "cfddem": "wetbridge.cfddem:check_config",
    "sandbox": "wetbridge.sandbox:check_config",
}

#: stage section -> "module:function" returning what a run of that section needs of the native
#: build and is missing (messages; see :func:`build_needs`)
STAGE_NEEDS = {"dns": "wetbridge.dns:build_needs"}
#: the LIGGGHTS extension (workflow/install.sh native) that the DEM and CFD-DEM runs load
NATIVE_EXTENSION = ("libwetbridge_liggghts.so", "wetbridge-liggghts")


#: the one pattern for a name that becomes a file or folder name or enters a solver dictionary:
#: a letter or digit first (no ".", "..", "-x"), then letters, digits and _ . + -, never ".."
NAME_PATTERN = r"^(?!.*\.\.)[A-Za-z0-9][A-Za-z0-9_.+-]*$"
_NAME = NAME_PATTERN[1:-1]
#: a relative folder under the working directory: names of NAME_PATTERN joined by "/"
RELPATH_PATTERN = rf"^{_NAME}(?:/{_NAME})*$"
NAME_RULE = "a name: letters, digits and _ . + - (a letter or digit first, no '..')"
RELPATH_RULE = "a relative folder: names of letters, digits and _ . + - joined by '/' (no '..', not absolute)"
PATTERN_DEFS = {
    "name": {"type": "string", "pattern": NAME_PATTERN},
    "name_or_null": {"type": ["string", "null"], "pattern": NAME_PATTERN},
    "relpath": {"type": "string", "pattern": RELPATH_PATTERN},
}
_RULES = {NAME_PATTERN: NAME_RULE, RELPATH_PATTERN: RELPATH_RULE}


def name_problem(key: str, value) -> str | None:
    """A message naming ``key`` when ``value`` is not a name of :data:`NAME_PATTERN`, else None."""
    if isinstance(value, str) and re.fullmatch(NAME_PATTERN, value):
        return None
    return f"{key}: {value!r} is not allowed; allowed: {NAME_RULE}"


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads ``1e4`` / ``1.0e6`` as numbers (YAML 1.2), as people write them."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)$|^[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?$"),
    list("-+0123456789."),
)


def read_yaml(path: str | Path):
    return yaml.load(Path(path).read_text(encoding="utf-8"), Loader=_Loader)


def read_study(path: str | Path) -> dict:
    """A study file as a dict; a YAML syntax error is a :class:`ConfigError` naming the file and line."""
    path = Path(path)
    try:
        raw = read_yaml(path)
    except OSError as exc:
        raise ConfigError([f"{path}: cannot read the study file ({exc.strerror or exc})"]) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark is not None else str(path)
        what = " ".join(str(x) for x in (getattr(exc, "context", None), getattr(exc, "problem", None)) if x) or str(exc)
        raise ConfigError([f"{where}: not valid YAML (line {mark.line + 1 if mark else '?'}): {what}"]) from None
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise ConfigError([f"{path}: a study file is a mapping of sections, got {type(raw).__name__}"])
    return raw


class ConfigError(ValueError):
    """One or more problems in the configuration, each naming its key."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("invalid configuration:\n  - " + "\n  - ".join(self.problems))


def load_schema(schema_dir: Path = SCHEMA_DIR) -> dict:
    schema = read_yaml(schema_dir / "config.schema.yaml")
    schema.setdefault("$defs", {}).update(copy.deepcopy(PATTERN_DEFS))
    for key, sub in list(schema.get("properties", {}).items()):
        ref = sub.get("$ref", "") if isinstance(sub, dict) else ""
        if ref.endswith(".yaml"):
            sub_schema = read_yaml(schema_dir / ref)
            # a stage file's own "#/$defs/..." references resolve against the root
            for name, definition in sub_schema.pop("$defs", {}).items():
                if name in schema.setdefault("$defs", {}):
                    raise ValueError(f"schema {ref}: $defs/{name} is defined twice")
                schema["$defs"][name] = definition
            schema["properties"][key] = sub_schema
    return schema


def _path(error) -> str:
    return _key(tuple(error.absolute_path))


def _range(schema: dict) -> str:
    lo = schema.get("minimum", schema.get("exclusiveMinimum"))
    hi = schema.get("maximum", schema.get("exclusiveMaximum"))
    lo_op = "<" if "exclusiveMinimum" in schema else "<="
    hi_op = "<" if "exclusiveMaximum" in schema else "<="
    if lo is not None and hi is not None:
        return f"{lo} {lo_op} value {hi_op} {hi}"
    if lo is not None:
        return f"value {'>' if lo_op == '<' else '>='} {lo}"
    if hi is not None:
        return f"value {hi_op} {hi}"
    return ""


def describe(error) -> str:
    """One line naming the key, what was given and what is allowed."""
    key = _path(error)
    s = error.schema if isinstance(error.schema, dict) else {}
    v = error.validator
    inst = error.instance
    if v in ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum"):
        return f"{key}: {inst!r} is out of range; allowed: {_range(s)}"
    if v == "type":
        allowed = s.get("type")
        rng = _range(s)
        hint = ""
        if isinstance(inst, str) and re.fullmatch(r"[-+]?[0-9.]+[eE][0-9]+", inst):
            hint = " (YAML reads 1e4 as text: write 1.0e+4)"
        return f"{key}: {inst!r} has type {type(inst).__name__}; allowed: {allowed}" + (f" with {rng}" if rng else "") + hint
    if v == "enum":
        return f"{key}: {inst!r} is not allowed; allowed: one of {s.get('enum')}"
    if v == "additionalProperties":
        extra = sorted(set(inst) - set(s.get("properties", {})))
        return f"{key}: unknown key(s) {extra}; allowed keys: {sorted(s.get('properties', {}))}"
    if v == "required":
        return f"{key}: missing required key; {error.message}"
    if v in ("minItems", "maxItems"):
        return f"{key}: {error.message}; allowed: {v} {s.get(v)}"
    if v == "pattern":
        rule = _RULES.get(s.get("pattern"), f"the pattern {s.get('pattern')!r}")
        return f"{key}: {inst!r} does not match the pattern; allowed: {rule}"
    return f"{key}: {error.message}"


def _key(path) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "<top level>"


def non_finite(instance, path=()) -> list[str]:
    """Messages naming every NaN or infinite number in ``instance`` (nested dicts and lists)."""
    if isinstance(instance, float) and not math.isfinite(instance):
        return [f"{_key(path)}: {instance!r} is not a finite number; allowed: a finite number"]
    if isinstance(instance, dict):
        return [m for k, v in instance.items() for m in non_finite(v, path + (k,))]
    if isinstance(instance, list):
        return [m for i, v in enumerate(instance) for m in non_finite(v, path + (i,))]
    return []


def _fill_defaults(instance, schema):
    if not isinstance(schema, dict):
        return
    if isinstance(instance, dict):
        for key, sub in schema.get("properties", {}).items():
            if isinstance(sub, dict) and "default" in sub and key not in instance:
                instance[key] = copy.deepcopy(sub["default"])
            if key in instance:
                _fill_defaults(instance[key], sub)
    elif isinstance(instance, list) and isinstance(schema.get("items"), dict):
        for item in instance:
            _fill_defaults(item, schema["items"])


def validate(config: dict, schema: dict | None = None, stage_checks: bool = True) -> dict:
    """Return a copy of ``config`` with defaults filled in; raise :class:`ConfigError` on any problem."""
    schema = load_schema() if schema is None else schema
    cfg = copy.deepcopy(config) if config is not None else {}
    if not isinstance(cfg, dict):
        raise ConfigError([f"<top level>: the configuration must be a mapping, got {type(cfg).__name__}"])
    problems = non_finite(cfg)
    _fill_defaults(cfg, schema)
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(cfg), key=lambda e: (list(map(str, e.absolute_path)), e.validator))
    bad = {m.split(":", 1)[0] for m in problems}  # a NaN or infinity is reported once, as such
    problems += [describe(e) for e in errors if _path(e) not in bad]
    if not problems and stage_checks:
        for section, target in STAGE_CHECKS.items():
            if section not in cfg:
                continue
            mod_name, func_name = target.split(":")
            mod = importlib.import_module(mod_name)
            check = getattr(mod, func_name, None)
            if check is not None:
                problems += [f"{section}.{m}" if not m.startswith(section) else m for m in check(cfg[section])]
    if not problems and stage_checks:
        problems += cross_stage_problems(cfg)
    if problems:
        raise ConfigError(problems)
    return cfg


def dns_case_names(cfg: dict) -> list[str]:
    """The DNS cases of the study's dns section (its `cases` table and `sweeps` grids), whether or
    not that stage runs (a closures stage may fit the results of an earlier one)."""
    from .dns.scene import expand_cases

    dns = cfg.get("dns") or {}
    return [s.name for s in expand_cases(dns)] if dns.get("cases") or dns.get("sweeps") else []


def cross_stage_problems(cfg: dict) -> list[str]:
    """What one stage needs of another (after each section's own checks): the closures stage needs
    DNS cases; the convergence stage runs its levels as DNS cases of this study, fitted by the
    closures stage for every quantity but V_b."""
    out = []
    clo = cfg.get("closures") or {}
    if clo.get("enabled") and not (clo.get("cases") or dns_case_names(cfg)):
        out.append("closures.enabled is true but there are no DNS cases: list them in dns (cases) or closures.cases")
    conv = cfg.get("convergence") or {}
    if conv.get("enabled"):
        from .convergence import check_cases, settings_with_defaults
        from .dns.scene import expand_cases

        s = settings_with_defaults(conv)
        if not (cfg.get("dns") or {}).get("enabled"):
            return out + ["convergence.enabled is true but dns.enabled is false: the study runs its grid levels as dns cases"]
        out += check_cases(s, {sc.name: sc.to_dict() for sc in expand_cases(cfg["dns"])})
        fitted = [q for q in s["quantities"] if q != "V_b"]
        if fitted and not clo.get("enabled"):
            out.append(f"convergence.quantities {fitted} come from the closures fits: set closures.enabled: true")
    return out


def load(path: str | Path) -> dict:
    """Read a YAML config file and validate it."""
    return validate(read_study(path))


def build_needs(cfg: dict, build_dir: str | Path | None = None) -> list[str]:
    """What a run of the validated study ``cfg`` needs of the native build and is missing, one
    message per stage (empty when everything is built). ``build_dir``: the LIGGGHTS extension's
    folder (default: the repository's build/)."""
    out = []
    for section, target in STAGE_NEEDS.items():
        if cfg.get(section, {}).get("enabled"):
            mod_name, func_name = target.split(":")
            out += getattr(importlib.import_module(mod_name), func_name)(cfg[section])
    build = Path(build_dir) if build_dir is not None else REPO / "build"
    missing = [f for f in NATIVE_EXTENSION if not (build / f).is_file()]
    users = [s for s in ("dem", "cfddem", "sandbox") if cfg.get(s, {}).get("enabled")]
    if missing and users:
        out.append(f"{', '.join(users[:-1]) + ' and ' if len(users) > 1 else ''}{users[-1]}: the runs need {', '.join(str(build / f) for f in missing)} "
                   f"(the LIGGGHTS extension: rule dem_build, or `bash workflow/install.sh native`)")
    return out
