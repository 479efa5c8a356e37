"""The ``--set key.path=value`` engine: each text is one :class:`~undulate.config.assign.Assignment`
applied to a raw YAML document by :func:`undulate.config.assign.apply` (the path grammar, the
value rule and the order of application are there)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from undulate.config.assign import REFERENCE_KINDS, apply, parse_assignment

__all__ = ["REFERENCE_KINDS", "apply_overrides", "parse_override"]


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"actuation.omega_rad_s=12"`` -> ``(["actuation", "omega_rad_s"], 12)``; value is YAML."""
    item = parse_assignment(text)
    return item.parts, item.value


def apply_overrides(doc: dict[str, Any], overrides: list[str], base_dir: Path) -> dict[str, Any]:
    """Apply ``--set`` texts to a raw document (returns a new document)."""
    return apply(doc, [parse_assignment(text) for text in overrides], base_dir)
