"""DEM stage: liquid-bridge models A, B and C inside LIGGGHTS (fix wet/bridge).

SPEC sections 5-7 and 9; thesis chapter 6, App. D and E. The C++ fix lives in
``src/liggghts`` (built into ``build/`` by ``workflow/install.sh native``); this package
starts LIGGGHTS as a library with the fix registered (:mod:`.runner`), renders inputs
from ``templates/liggghts`` (:mod:`.inputs`, :mod:`.scenes`) and checks the ``dem:``
section of the configuration (:func:`check_config`). :mod:`.model_c` runs model C on a static
pair against its analytical solution and the App. E chain (DNS -> fitted closures -> DEM).
"""
from __future__ import annotations

from .runner import DemError, ExtensionMissing, Liggghts, cxx_kernels, extension_available, run_driver

__all__ = ["DemError", "ExtensionMissing", "Liggghts", "check_config", "cxx_kernels", "extension_available",
           "run_driver"]


def check_config(section: dict) -> list[str]:
    """Cross-key checks of ``dem:`` that the schema cannot express: the closure of models B/C
    is a known set (published, poly, fitted) or an existing closures.yaml."""
    from pathlib import Path

    problems = []
    if not section or not section.get("enabled", False):
        return problems
    for part in ("binary", "bed"):
        sub = section.get(part) or {}
        spec = sub.get("closure", "published")
        if spec not in ("published", "mono", "poly", "fitted") and not Path(spec).exists():
            problems.append(f"dem.{part}.closure: {spec!r} is neither published, poly, fitted nor an existing "
                            "closures.yaml")
    return problems
