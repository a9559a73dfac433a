"""Configuration: schema validation with messages that name the key and the allowed range.

The schema lives in ``workflow/schemas/``: ``config.schema.yaml`` lists the top-level
sections; a section given as ``{"$ref": "<stage>.schema.yaml"}`` is read from that file,
so that each stage owns its part. After the schema, each stage module may check what a
schema cannot say (e.g. R1 <= R2, S < h0) through a function ``check_config(section)``
returning a list of messages; see :data:`STAGE_CHECKS`.

All problems are collected and raised together as one :class:`ConfigError` before any job
starts.
"""
from __future__ import annotations

import copy
import importlib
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
}


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads ``1e4`` / ``1.0e6`` as numbers (YAML 1.2), as people write them."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)$|^[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?$"),
    list("-+0123456789."),
)


def read_yaml(path: str | Path):
    return yaml.load(Path(path).read_text(encoding="utf-8"), Loader=_Loader)


class ConfigError(ValueError):
    """One or more problems in the configuration, each naming its key."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("invalid configuration:\n  - " + "\n  - ".join(self.problems))


def load_schema(schema_dir: Path = SCHEMA_DIR) -> dict:
    schema = read_yaml(schema_dir / "config.schema.yaml")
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
    out = ""
    for p in error.absolute_path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "<top level>"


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
        return f"{key}: {inst!r} does not match the pattern {s.get('pattern')!r}"
    return f"{key}: {error.message}"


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
    _fill_defaults(cfg, schema)
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(cfg), key=lambda e: (list(map(str, e.absolute_path)), e.validator))
    problems = [describe(e) for e in errors]
    if not problems and stage_checks:
        for section, target in STAGE_CHECKS.items():
            if section not in cfg:
                continue
            mod_name, func_name = target.split(":")
            try:
                mod = importlib.import_module(mod_name)
            except ModuleNotFoundError as exc:
                if exc.name and mod_name.startswith(exc.name):
                    continue  # that stage is not built (yet); the schema alone applies
                raise
            check = getattr(mod, func_name, None)
            if check is not None:
                problems += [f"{section}.{m}" if not m.startswith(section) else m for m in check(cfg[section])]
    if problems:
        raise ConfigError(problems)
    return cfg


def load(path: str | Path) -> dict:
    """Read a YAML config file and validate it."""
    path = Path(path)
    try:
        raw = read_yaml(path)
    except yaml.YAMLError as exc:
        raise ConfigError([f"{path}: not valid YAML: {exc}"]) from None
    return validate(raw or {})
