"""Case templating with the Python standard library only (no PyFoam).

Templates are text files in ``templates/`` with ``${name}`` placeholders
(:class:`string.Template`). A missing value is an error that names the file and the
placeholder; ``$$`` writes a literal ``$`` (OpenFOAM's ``$var`` macros need it).
"""
from __future__ import annotations

import string
from pathlib import Path

from .io import copy_file, write_text

REPO = Path(__file__).resolve().parents[2]
TEMPLATES = REPO / "templates"


class TemplateError(KeyError):
    pass


def fmt(value) -> str:
    """Format a number for a dictionary: floats with full precision, no ``#calc``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def render_text(text: str, values: dict, name: str = "<string>") -> str:
    try:
        return string.Template(text).substitute({k: fmt(v) for k, v in values.items()})
    except KeyError as exc:
        raise TemplateError(f"template {name}: no value for placeholder ${{{exc.args[0]}}}") from None
    except ValueError as exc:
        raise TemplateError(f"template {name}: {exc}") from None


def render_file(src: str | Path, dst: str | Path, values: dict) -> Path:
    src, dst = Path(src), Path(dst)
    write_text(dst, render_text(src.read_text(), values, str(src)))  # atomic (a solver may read it)
    return dst


def render_tree(src_dir: str | Path, dst_dir: str | Path, values: dict, suffix: str = ".tmpl") -> list[Path]:
    """Copy ``src_dir`` to ``dst_dir``; files ending in ``suffix`` are rendered (suffix dropped)."""
    src_dir, dst_dir = Path(src_dir), Path(dst_dir)
    written = []
    for src in sorted(src_dir.rglob("*")):
        if src.is_dir():
            continue
        rel = src.relative_to(src_dir)
        if src.name.endswith(suffix):
            dst = dst_dir / rel.with_name(src.name[: -len(suffix)])
            render_file(src, dst, values)
        else:
            dst = dst_dir / rel
            copy_file(src, dst)
        written.append(dst)
    return written
