"""The convergence stage (issue 4): filled in by its engineer."""
from __future__ import annotations


def check_config(section: dict) -> list[str]:
    """Cross-key checks of config['convergence'] (the schema checks types and ranges)."""
    return []
