"""Defaults of a config section, read from its schema (workflow/schemas/<stage>.schema.yaml).

The schemas are the one place a default is written; a stage module that needs its section's
defaults outside a validated config (a direct call, a test) asks :func:`stage_defaults`, which
fills them the way :func:`wetbridge.config.validate` does.
"""
from __future__ import annotations

import copy
import functools

from .config import _fill_defaults, load_schema


@functools.lru_cache(maxsize=1)
def _schema() -> dict:
    return load_schema()


def _resolve(sub: dict) -> dict:
    """``sub`` with a ``{"$ref": "#/$defs/<name>"}`` replaced by that definition (its own keys, such
    as ``default``, kept)."""
    ref = sub.get("$ref") if isinstance(sub, dict) else None
    if not ref:
        return sub
    name = ref.removeprefix("#/$defs/")
    return {**_schema()["$defs"][name], **{k: v for k, v in sub.items() if k != "$ref"}}


def stage_defaults(section: str, *path: str, drop=()) -> dict:
    """The defaults of config ``section`` (or of its sub-object ``section.path...``) as a new dict;
    keys in ``drop`` are left out. A ``$ref`` on the way (e.g. ``cfddem.defaults`` -> ``$defs/cfddem_run``)
    is followed. A KeyError names a section or key the schema does not have."""
    sub = _resolve(_schema()["properties"][section])
    where = section
    for key in path:
        where += f".{key}"
        props = sub.get("properties", {})
        if key not in props:
            raise KeyError(f"the schema of {section} has no object {where}")
        sub = _resolve(props[key])
    out = copy.deepcopy(sub.get("default", {}))
    if not isinstance(out, dict):
        out = {}
    _fill_defaults(out, sub)
    return {k: v for k, v in out.items() if k not in drop}
