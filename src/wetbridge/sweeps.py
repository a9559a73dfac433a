"""Sweep grids of the config sections (``dns.sweeps``, ``cfddem.sweeps``), expanded once.

A grid is a mapping of keys to a value or a list of values (the Cartesian product of the lists)
with an optional ``name`` prefix. :func:`grid_points` yields the name and the values of every
point; the stage names the point from the keys it varies (its own naming function) and turns
the values into its scene or run. :func:`duplicate_name` finds a name given twice.
"""
from __future__ import annotations

import itertools


def _listed(key, value) -> list:
    return value if isinstance(value, list) else [value]


def grid_points(grid: dict, name_of, as_list=_listed):
    """(name, values) of every point of ``grid``, keys sorted. ``name_of(values, varied)`` names a
    point from the keys that take more than one value; the grid's ``name`` is a prefix (alone
    when nothing varies). ``as_list(key, value)``: the values a key takes (default: a list as
    given, anything else as one value)."""
    grid = dict(grid)
    prefix = grid.pop("name", None)
    keys = sorted(grid)
    lists = [as_list(k, grid[k]) for k in keys]
    varied = [k for k, lst in zip(keys, lists) if len(lst) > 1]
    for combo in itertools.product(*lists):
        values = dict(zip(keys, combo))
        name = name_of(values, varied)
        if prefix:
            name = f"{prefix}_{name}" if varied else prefix
        yield name, values


def duplicate_name(names) -> str | None:
    """The first name that appears twice, or None."""
    seen = set()
    for n in names:
        if n in seen:
            return n
        seen.add(n)
    return None
