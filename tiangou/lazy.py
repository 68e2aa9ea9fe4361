"""Package attributes imported on first use, so that reading a config section imports no simulator or solver."""

from __future__ import annotations

import importlib
from typing import Any


def lazy_attribute(package: str, table: dict[str, str], namespace: dict[str, Any], name: str) -> Any:
    """Attribute ``name`` of ``package`` from the module ``table`` maps it to, kept in the package's
    ``namespace`` (its ``globals()``) once imported; an AttributeError names the package otherwise."""
    if name in table:
        value = getattr(importlib.import_module(table[name]), name)
        namespace[name] = value
        return value
    raise AttributeError(f"module {package!r} has no attribute {name!r}")
