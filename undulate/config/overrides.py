"""The ``--set key.path=value`` engine: dotted overrides applied to a raw YAML document.

A value is parsed as YAML (with the loader's limits). A path that goes through a reference
(a shipped name, a path or a stiffness label) inlines the referenced file first, so that any
field of the resolved config can be set.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import yaml

from undulate.config.loader import YamlRefused, parse_yaml, plain_data, short_repr
from undulate.config.resolution import resolve_material, resolve_reference
from undulate.errors import ConfigError

REFERENCE_KINDS = {
    "substrate": "substrates",
    "substrates": "substrates",
    "actuation": "actuation",
    "body": "body",
    "joints": "materials",
    "materials": "materials",
    "joint_sets": "materials",
}


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"actuation.omega_rad_s=12"`` -> ``(["actuation", "omega_rad_s"], 12)``; value is YAML."""
    if "=" not in text:
        raise ConfigError(f"--set {text!r}: expected key.path=value")
    key, raw = text.split("=", 1)
    path = key.strip().split(".")
    if not all(path):
        raise ConfigError(f"--set {text!r}: empty part in key path {key!r}")
    try:
        value = parse_yaml(raw) if raw.strip() else ""
    except YamlRefused as exc:
        raise ConfigError(f"--set {short_repr(text)}: {exc.problem}") from None
    except yaml.YAMLError:
        raise ConfigError(
            f"--set {short_repr(text)}: value {short_repr(raw)} is not valid YAML"
        ) from None
    return path, plain_data(value, f"--set {text!r}")


def apply_overrides(doc: dict[str, Any], overrides: list[str], base_dir: Path) -> dict[str, Any]:
    """Apply dotted ``key.path=value`` overrides to a raw document (returns a new document).

    A path that goes through a reference (``substrate.normal.mu0`` where ``substrate`` is a
    name, ``joints.0.damping_N_m_s_per_rad`` where the joint is a label) first inlines the
    referenced file, so any field of a resolved config can be set.
    """
    doc = json.loads(json.dumps(doc))  # deep copy of plain YAML data
    for text in overrides:
        path, value = parse_override(text)
        node: Any = doc
        for part in path[:-1]:
            child = _get_child(node, part, text)
            kind = REFERENCE_KINDS.get(path[0])
            if kind and isinstance(child, (str, int)) and not isinstance(child, bool):
                chosen = doc.get("parameter_set")
                child = _inline_reference(kind, child, base_dir, text, chosen)
            elif child is None:
                child = {}
            _set_child(node, part, child, text)
            node = child
        _set_child(node, path[-1], value, text)
    return doc


class _Context:
    """Stands in for pydantic's ValidationInfo when resolving outside validation."""

    def __init__(self, base_dir: Path, parameter_set: Any = None) -> None:
        self.context = {"base_dir": str(base_dir)}
        self.data = {"parameter_set": parameter_set} if parameter_set is not None else {}


def _inline_reference(
    kind: str, ref: str | int, base_dir: Path, text: str, parameter_set: Any = None
) -> Any:
    info: Any = _Context(base_dir, parameter_set)
    try:
        return (
            resolve_material(ref, info)
            if kind == "materials"
            else resolve_reference(kind, ref, info)
        )
    except ValueError as exc:
        raise ConfigError(f"--set {text!r}: {exc}") from None


def _get_child(node: Any, part: str, text: str) -> Any:
    if isinstance(node, dict):
        return node.get(part)
    if isinstance(node, list):
        index = _index(node, part, text)
        return node[index]
    raise ConfigError(
        f"--set {text!r}: cannot descend into {part!r} (its parent is a {type(node).__name__})"
    )


def _set_child(node: Any, part: str, value: Any, text: str) -> None:
    if isinstance(node, dict):
        node[part] = value
    elif isinstance(node, list):
        node[_index(node, part, text)] = value
    else:
        raise ConfigError(f"--set {text!r}: cannot set {part!r} on a {type(node).__name__}")


def _index(node: list[Any], part: str, text: str) -> int:
    if not part.lstrip("-").isdigit() or not -len(node) <= int(part) < len(node):
        raise ConfigError(
            f"--set {text!r}: {part!r} is not an index of a list of {len(node)} items"
        )
    return int(part)
